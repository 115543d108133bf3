//! Inserting the singular state between two observed states that are not neighbours in the
//! graph of contact states.
//!
//! Two consecutive states are neighbours when one's cone is a face of the other's at the later
//! one's pose: the move only added contacts, or only removed them (`cone::Geometry::contained`).
//! Otherwise contacts were removed *and* others added at once, which a continuous motion does
//! only through a configuration where both sets touch: on a convex edge or vertex of the
//! C-obstacle, a singular contact (the paper's Fig. 6). It lasts an instant and is rarely in any
//! frame, so it is found from the geometry:
//! 1. the feature pairs of both boundary frames (the source's last, the target's first) are
//!    evaluated along the demonstrated motion between the two poses (screw interpolation); the
//!    pose where the largest gap is smallest is the start;
//! 2. pose correction drives every pair of both states to zero gap from there (Gauss–Newton,
//!    minimal-norm steps, so it moves as little as the constraints require; its limits are
//!    widened to the distance between the two poses);
//! 3. that pose is analysed like an observed one (contacts within the tolerance, corrected onto,
//!    detected exactly, singular groups included), so that a contact a noisy boundary frame
//!    missed is not missing from the singular state either; the state is singular when it has a
//!    group, and its indices (restricted counts from the groups' alternatives) come from the
//!    analyzer.

use std::collections::BTreeSet;

use crate::analysis::Analyzer;
use crate::contact::{self, Contact, ContactSet, CorrectionLimits};
use crate::dof::{DofError, DofIndices};
use crate::geom::Pose;

use super::cone::Configuration;

/// Interpolation steps along the demonstrated motion when looking for the start pose.
const STEPS: usize = 20;

/// A singular configuration between two states.
#[derive(Debug, Clone)]
pub(crate) struct Singular {
    pub pose: Pose,
    pub contacts: ContactSet,
    pub indices: DofIndices,
}

/// The singular state joining `source` (its last frame) and `target` (its first), if the
/// geometry has one.
pub(crate) fn find(
    analyzer: &mut Analyzer,
    source: Configuration,
    target: Configuration,
) -> Result<Option<Singular>, DofError> {
    let mut pairs = BTreeSet::new();
    let mut union = ContactSet::default();
    for c in source
        .contacts
        .contacts
        .iter()
        .chain(&target.contacts.contacts)
    {
        if pairs.insert(c.pair()) {
            union.contacts.push(Contact {
                group: None,
                ..c.clone()
            });
        }
    }
    if union.contacts.is_empty() {
        return Ok(None);
    }
    let (held, environment) = (analyzer.held(), analyzer.environment());
    let worst_gap = |pose: &Pose| {
        union
            .contacts
            .iter()
            .map(|c| {
                contact::evaluate(held, environment, pose, c.pair())
                    .map_or(f64::INFINITY, |at| at.gap.abs())
            })
            .fold(0.0, f64::max)
    };
    let start = (0..=STEPS)
        .map(|k| source.pose.lerp_slerp(target.pose, k as f64 / STEPS as f64))
        .min_by(|a, b| worst_gap(a).total_cmp(&worst_gap(b)))
        .unwrap_or(*target.pose);

    let tolerance = analyzer.settings().tolerance;
    let moved = target.pose * source.pose.inverse();
    let limits = CorrectionLimits {
        max_translation: analyzer.limits().max_translation
            + (target.pose.translation.vector - source.pose.translation.vector).norm()
            + 3.0 * tolerance,
        max_rotation: analyzer.limits().max_rotation + moved.rotation.angle(),
        ..*analyzer.limits()
    };
    let correction = contact::correct(held, environment, &start, &union, &limits);
    let kept = |set: &ContactSet| {
        set.contacts.is_empty()
            || set
                .contacts
                .iter()
                .any(|c| correction.kept.contains(&c.pair()))
    };
    if !kept(source.contacts) || !kept(target.contacts) {
        return Ok(None);
    }
    // Settle the configuration like any observed one: everything within the tolerance there
    // (a noisy boundary frame may have missed a contact the singular state has) is made exact.
    let settled = analyzer.analyze(&correction.pose)?;
    if settled.contacts.groups.is_empty() {
        return Ok(None);
    }
    // Computed afresh, not from the analyzer's per-relation cache: a noisy frame with the same
    // relation at a slightly tilted pose can have other ranks (see the report).
    let indices = crate::analysis::indices_of(&settled.contacts)?;
    let (pose, contacts) = (settled.corrected, settled.contacts);
    Ok(Some(Singular {
        pose,
        contacts,
        indices,
    }))
}

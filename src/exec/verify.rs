//! `-> state` verification: the contact state reached, recomputed by the contact analysis at the
//! reached pose, against the expected state (its declared pose analysed once).
//!
//! The rule: two contact states are the same when
//! 1. their DOF indices are equal (`t(m,d,c)`, `r(m,d,c)`, restricted and singular counts), and
//! 2. they touch the same *contact planes*: every contact is reduced to the plane it lies in —
//!    its unit normal and the offset `n · p` of its point — and the two sets of planes are equal
//!    (normals within the plane angle, offsets within the contact tolerance). A plane that
//!    turns with the held object is also the same when it lies on the same held face (FV,
//!    compared in the held object's frame) or passes through the same two edges (EE): the held
//!    object may turn within a state (a peg rocking on two edges), and its faces with it.
//!
//! A singular expected state (a configuration, not a region) is reached when the reached state
//! is singular, its planes are all the expected state's, and the part is within the singular
//! angle of the declared orientation. It is *passed through* when the part has left the state it
//! came from, is within the singular distance and angle of the declared pose, and every plane
//! it touches is one of the singular state's (whose alternatives include the planes of the
//! states on either side of it), or it touches nothing: a slide that ends a little past the
//! corner it was to reach, or that let go there, has still reached it.
//!
//! Planes rather than feature pairs make the comparison tolerant to the variants of one face
//! contact: an edge lying on a face gives two VF contacts, or a VF and an EE when the edge
//! overhangs the face's boundary (a shift along an extrusion), and all of them lie in the face's
//! plane with its normal. The indices keep what planes alone would merge apart (one corner on a
//! face against an edge on it). A contact of the reached state is *intended* when its plane is
//! one of the expected state's, *unintended* otherwise (recovery removes those).

use crate::contact::{Contact, ContactKind, ContactSet, ContactSettings, Feature};
use crate::dof::DofIndices;
use crate::geom::{Pose, Vector};

/// How two contact states are compared.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// mm: plane offsets this close are the same plane; features this close are in contact.
    pub tolerance: f64,
    /// mm: features this deep into each other are in contact (the real parts may be smaller
    /// than their models by that much).
    pub penetration: f64,
    /// rad: normals this close are the same plane's.
    pub plane_angle: f64,
    /// rad: a singular state is reached within this turn of its declared orientation: it is a
    /// configuration, not a region, and its features can be singular at other orientations too
    /// (a rocking peg's corner touches the tower edge degrees before the peg is upright).
    pub singular_angle: f64,
    /// mm: a singular state is passed through within this distance of its declared position.
    pub singular_distance: f64,
}

impl Comparison {
    /// The contact detection that verifies states.
    pub fn contact_settings(&self) -> ContactSettings {
        ContactSettings {
            penetration_tolerance: self.penetration,
            ..ContactSettings::new(self.tolerance)
        }
    }
}

/// The plane a contact lies in, in the environment frame, and what the contact keeps when the
/// held object turns within the state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPlane {
    pub normal: Vector,
    pub offset: f64,
    pub owner: PlaneOwner,
}

/// What a contact plane is fixed to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlaneOwner {
    /// A VF contact: an environment face, fixed in the environment frame.
    Environment,
    /// An FV contact: a held face, whose plane turns with the held object; here in its frame.
    Held { normal: Vector, offset: f64 },
    /// An EE contact: the plane of two edges, which turns with the held object; the edges, and
    /// the plane in the held object's frame (an edge of a held face crossing an environment
    /// edge lies in that face's plane, as the FV contacts at the edge's ends do).
    Edges {
        held: Feature,
        environment: Feature,
        normal: Vector,
        offset: f64,
    },
}

impl PlaneOwner {
    /// The plane in the held object's frame, for planes that turn with it.
    fn held_plane(&self) -> Option<(Vector, f64)> {
        match *self {
            PlaneOwner::Environment => None,
            PlaneOwner::Held { normal, offset } | PlaneOwner::Edges { normal, offset, .. } => {
                Some((normal, offset))
            }
        }
    }

    /// The two edges of an EE contact's plane.
    fn edges(&self) -> Option<(Feature, Feature)> {
        match *self {
            PlaneOwner::Edges {
                held, environment, ..
            } => Some((held, environment)),
            _ => None,
        }
    }
}

/// Two planes (unit normal, offset) within the comparison's angle and tolerance of each other.
fn close(a: (Vector, f64), b: (Vector, f64), comparison: &Comparison) -> bool {
    a.0.dot(&b.0) >= comparison.plane_angle.cos() && (a.1 - b.1).abs() <= comparison.tolerance
}

impl ContactPlane {
    /// The plane of `contact` with the held object at `pose`.
    pub fn of(contact: &Contact, pose: &Pose) -> ContactPlane {
        let normal = contact.normal.into_inner();
        let held_normal = pose.rotation.inverse() * normal;
        let held_offset = held_normal.dot(&pose.inverse_transform_point(&contact.point).coords);
        let owner = match contact.kind {
            ContactKind::VF => PlaneOwner::Environment,
            ContactKind::FV => PlaneOwner::Held {
                normal: held_normal,
                offset: held_offset,
            },
            ContactKind::EE => PlaneOwner::Edges {
                held: contact.held_feature,
                environment: contact.env_feature,
                normal: held_normal,
                offset: held_offset,
            },
        };
        ContactPlane {
            normal,
            offset: normal.dot(&contact.point.coords),
            owner,
        }
    }

    /// The same plane: on the same held face, or through the same two edges, or else the same
    /// plane in the environment frame (which also matches the variants of one face contact).
    pub fn same(&self, other: &ContactPlane, comparison: &Comparison) -> bool {
        let same_edges = self.owner.edges().is_some() && self.owner.edges() == other.owner.edges();
        let same_held_plane = match (self.owner.held_plane(), other.owner.held_plane()) {
            (Some(a), Some(b)) => close(a, b, comparison),
            _ => false,
        };
        same_edges
            || same_held_plane
            || close(
                (self.normal, self.offset),
                (other.normal, other.offset),
                comparison,
            )
    }

    /// The same plane owned the same way: a duplicate, which a plane set keeps once. (Merging
    /// planes that are only [`ContactPlane::same`] would drop what an owner lets match later.)
    fn duplicate(&self, other: &ContactPlane, comparison: &Comparison) -> bool {
        match (self.owner, other.owner) {
            (PlaneOwner::Environment, PlaneOwner::Environment)
            | (PlaneOwner::Held { .. }, PlaneOwner::Held { .. }) => self.same(other, comparison),
            (PlaneOwner::Edges { .. }, PlaneOwner::Edges { .. }) => {
                self.owner.edges() == other.owner.edges()
            }
            _ => false,
        }
    }
}

/// What identifies a contact state for verification.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSignature {
    pub indices: DofIndices,
    pub planes: Vec<ContactPlane>,
    pub contacts: ContactSet,
    /// The corrected pose the contacts were found at.
    pub pose: Pose,
    /// The pose before correction (a correction may turn the object by degrees).
    pub observed: Pose,
}

/// The distinct planes of a contact set's contacts (singular alternatives included).
pub fn contact_planes(
    contacts: &ContactSet,
    pose: &Pose,
    comparison: &Comparison,
) -> Vec<ContactPlane> {
    let mut planes: Vec<ContactPlane> = Vec::new();
    for c in &contacts.contacts {
        let plane = ContactPlane::of(c, pose);
        if !planes.iter().any(|p| p.duplicate(&plane, comparison)) {
            planes.push(plane);
        }
    }
    planes
}

/// Whether every plane of `a` is a plane of `b`.
fn covered(a: &[ContactPlane], b: &[ContactPlane], comparison: &Comparison) -> bool {
    a.iter().all(|p| b.iter().any(|q| p.same(q, comparison)))
}

/// Whether two plane sets are the same (each plane of one is a plane of the other).
fn same_planes(a: &[ContactPlane], b: &[ContactPlane], comparison: &Comparison) -> bool {
    covered(a, b, comparison) && covered(b, a, comparison)
}

impl StateSignature {
    pub fn new(
        contacts: ContactSet,
        indices: DofIndices,
        pose: Pose,
        observed: Pose,
        comparison: &Comparison,
    ) -> StateSignature {
        let planes = contact_planes(&contacts, &pose, comparison);
        StateSignature {
            indices,
            planes,
            contacts,
            pose,
            observed,
        }
    }

    /// Whether `self` (reached) is the same contact state as `expected`.
    pub fn matches(&self, expected: &StateSignature, comparison: &Comparison) -> bool {
        if expected.is_singular() {
            return self.is_singular() && self.near_singular(expected, comparison);
        }
        self.indices == expected.indices && same_planes(&self.planes, &expected.planes, comparison)
    }

    /// Whether `self` (reached, coming from `source`) has passed through the singular state
    /// `singular`: it left `source`, is within the singular distance and angle of the declared
    /// configuration, and touches only planes of `singular`, or nothing (a slide whose support
    /// ended has let go there).
    pub fn passed_through(
        &self,
        singular: &StateSignature,
        source: &StateSignature,
        comparison: &Comparison,
    ) -> bool {
        !self.matches(source, comparison) && self.beside_singular(singular, comparison)
    }

    /// Whether `singular` is singular and `self`, within the singular distance and angle of
    /// its declared configuration, touches only its planes (or nothing). Where a slide last
    /// stood on its support, this is its passing through `singular`: giving way is its leaving
    /// the start state (a part a few tenths smaller than its model drops off an edge the model
    /// still covers).
    pub fn beside_singular(&self, singular: &StateSignature, comparison: &Comparison) -> bool {
        let moved =
            (self.observed.translation.vector - singular.observed.translation.vector).norm();
        singular.is_singular()
            && moved <= comparison.singular_distance
            && self.near_singular(singular, comparison)
    }

    /// Every plane one of `singular`'s, the part within the singular angle of its orientation.
    fn near_singular(&self, singular: &StateSignature, comparison: &Comparison) -> bool {
        let turned = (self.observed.rotation.inverse() * singular.observed.rotation).angle();
        turned <= comparison.singular_angle && covered(&self.planes, &singular.planes, comparison)
    }

    /// Whether the state has a singular contact.
    pub fn is_singular(&self) -> bool {
        !self.contacts.groups.is_empty()
    }

    /// The reached contacts split into (intended, unintended) against `expected`.
    pub fn split<'a>(
        &'a self,
        expected: &StateSignature,
        comparison: &Comparison,
    ) -> (Vec<&'a Contact>, Vec<&'a Contact>) {
        self.contacts.contacts.iter().partition(|c| {
            let plane = ContactPlane::of(c, &self.pose);
            expected.planes.iter().any(|p| p.same(&plane, comparison))
        })
    }

    /// `t(…) r(…)` and the planes' count, for diagnostics.
    pub fn describe(&self) -> String {
        let mut planes: Vec<String> = Vec::new();
        for p in &self.planes {
            let text = format!(
                "[{:.2}, {:.2}, {:.2}]·x = {:.2}",
                p.normal.x, p.normal.y, p.normal.z, p.offset
            );
            if !planes.contains(&text) {
                planes.push(text);
            }
        }
        format!(
            "{} with {} contact{}{}{}",
            self.indices,
            self.contacts.contacts.len(),
            if self.contacts.contacts.len() == 1 {
                ""
            } else {
                "s"
            },
            if planes.is_empty() { "" } else { " on " },
            planes.join(", ")
        )
    }
}

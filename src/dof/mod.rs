//! Degrees of freedom of a contact set (docs/dof.md: the paper's §3.2 made exact): cone
//! dimensions, ranks and the paper's maintaining / detaching / constraining indices in
//! translation and rotation, the restricted and singular counts, and the spaces of maintaining
//! motions that the static checker and the recognizer query.
//!
//! Everything is in the environment frame: a contact at `p` with unit normal `n` (from the
//! environment towards the held body) constrains twists `t = (v, ω)` — `v` the velocity of the
//! held body's point at the frame origin — by `(n, p × n) · t ≥ 0`.
//!
//! - [`analyze`] gives the [`DofIndices`] of regular contacts plus singular groups.
//! - [`motion_spaces`] gives orthonormal bases of the maintaining twists and translations.
//!
//! Internally rows are re-centred and scaled (see `rows`); ranks use [`RANK_TOLERANCE`]. Cone
//! dimensions come from the implicit equalities of `N` and `A` (see `cone`): one clarabel LP
//! each at most, skipped when opposing rows and a clearly detaching twist settle them exactly
//! (walls, floors, holes — the common case: a 20-contact seated peg takes ~10 µs, a set that
//! needs both LPs ~170 µs).
//!
//! Files: `rows` (validation, scaling, frames), `linalg` (row spaces, ranks, null spaces),
//! `cone` (implicit equalities), `indices` ([`analyze`]), `motion` ([`motion_spaces`]),
//! `notation` (reading `t(..) r(..)` back).

mod cone;
mod indices;
mod linalg;
mod motion;
mod notation;
mod rows;

#[cfg(test)]
mod fixtures;
#[cfg(test)]
mod proptests;
#[cfg(test)]
mod tests;

use std::fmt;

use serde::Serialize;

use crate::geom::{na, Point, Vector};

pub use indices::analyze;
pub use linalg::RANK_TOLERANCE;
pub use motion::{motion_spaces, MotionSpaces, Twist, MOTION_TOLERANCE};
pub use notation::ParseIndicesError;

/// One first-order contact constraint: a point contact at `point` with unit `normal` pointing
/// from the environment towards the held body; its row is `a = (n, p × n)`, constraint `a·t ≥ 0`
/// on twists `t = (v, ω)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PointContact {
    pub point: Point,
    pub normal: na::Unit<Vector>,
}

impl PointContact {
    /// A contact from a point and any non-zero normal direction (normalised here).
    pub fn new(point: Point, normal: Vector) -> Self {
        Self {
            point,
            normal: na::Unit::new_normalize(normal),
        }
    }
}

/// Alternatives of one singular group (disjunction: feasible if any one row is).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SingularGroup {
    pub alternatives: Vec<PointContact>,
}

/// Maintaining, detaching and constraining DOF counts of one component (they sum to 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize)]
pub struct Triple {
    pub maintaining: usize,
    pub detaching: usize,
    pub constraining: usize,
}

impl Triple {
    pub const fn new(maintaining: usize, detaching: usize, constraining: usize) -> Self {
        Self {
            maintaining,
            detaching,
            constraining,
        }
    }
}

impl fmt::Display for Triple {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "({},{},{})",
            self.maintaining, self.detaching, self.constraining
        )
    }
}

/// A state's indices (docs/dof.md): `t(m,d,c) r(m,d,c) restricted(t_r,r_r)` plus `singular`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub struct DofIndices {
    pub translation: Triple,
    pub rotation: Triple,
    /// `[t_r, r_r]`: restricted DOF in translation and rotation.
    pub restricted: [usize; 2],
    /// `[s_t, s_r]`: DOF counted as maintaining only because singular alternatives were ignored.
    pub singular: [usize; 2],
}

impl fmt::Display for DofIndices {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "t{} r{} restricted({},{})",
            self.translation, self.rotation, self.restricted[0], self.restricted[1]
        )?;
        if self.singular != [0, 0] {
            write!(f, " singular({},{})", self.singular[0], self.singular[1])?;
        }
        Ok(())
    }
}

/// Which input contact a diagnostic is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum ContactRef {
    /// `regular[index]`.
    Regular { index: usize },
    /// `singular[group].alternatives[alternative]`.
    Alternative { group: usize, alternative: usize },
}

impl fmt::Display for ContactRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ContactRef::Regular { index } => write!(f, "regular contact {index}"),
            ContactRef::Alternative { group, alternative } => {
                write!(f, "alternative {alternative} of singular group {group}")
            }
        }
    }
}

/// Why a contact set could not be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error, miette::Diagnostic)]
pub enum DofError {
    #[error("{at} has a non-finite point or normal")]
    #[diagnostic(
        code(apo::dof::non_finite),
        help("a pose or a contact normal became NaN or infinite upstream; check the recorded pose of this frame")
    )]
    NonFinite { at: ContactRef },

    #[error("{at} has a zero normal (length {norm:e})")]
    #[diagnostic(
        code(apo::dof::zero_normal),
        help("a contact needs a unit normal from the environment towards the held body; degenerate (zero-area or zero-length) features give none")
    )]
    ZeroNormal { at: ContactRef, norm: f64 },

    #[error("the cone LP over {rows} constraint rows failed: solver status {status}")]
    #[diagnostic(
        code(apo::dof::solver),
        help("the contact set is numerically degenerate for the LP solver; correcting the pose onto the contact surface first usually removes near-duplicate, nearly opposite rows")
    )]
    Solver { status: String, rows: usize },

    #[error("numerical failure in the DOF analysis: {reason}")]
    #[diagnostic(
        code(apo::dof::numerical),
        help("the contact rows sit exactly at the rank tolerance; a slightly different (corrected) pose avoids it")
    )]
    Numerical { reason: String },
}

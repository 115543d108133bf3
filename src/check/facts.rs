//! What the checker needs to know about a contact state, and the trait that provides it.
//!
//! The DOF replay is written against [`StateGeometry`] only, so that it can be tested with
//! hand-written facts and wired to the real contact analysis (`crate::analysis`) by an adapter.
//! All lengths are in millimetres, in the environment object's frame.

use crate::geom::{na, Point, Pose, Vector};

pub use crate::contact::ContactKind;
pub use crate::dof::{DofIndices, Triple};

/// One point contact of a state: `normal` points from the environment towards the held object.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactFact {
    pub point: Point,
    pub normal: na::Unit<Vector>,
    /// The singular group this row is an alternative of; `None` for a regular contact.
    pub group: Option<usize>,
    /// Identifies the contact across states: (held feature, environment feature).
    pub features: (String, String),
    /// Vertex–face, face–vertex or edge–edge.
    pub kind: ContactKind,
    /// The signed distance along the normal at the state's (corrected) pose, mm: positive
    /// apart, negative penetrating.
    pub gap: f64,
}

/// The analysed facts of one state.
#[derive(Debug, Clone, PartialEq)]
pub struct StateFacts {
    pub indices: DofIndices,
    pub contacts: Vec<ContactFact>,
}

/// Why a state could not be analysed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{reason}")]
pub struct GeometryFailure {
    pub reason: String,
}

impl GeometryFailure {
    pub fn new(reason: impl Into<String>) -> GeometryFailure {
        GeometryFailure {
            reason: reason.into(),
        }
    }
}

/// The contact analysis of a scene, as the checker sees it.
pub trait StateGeometry {
    /// Analyses the held object at `pose` (held frame in the environment frame, millimetres).
    fn analyze(&mut self, pose: &Pose) -> Result<StateFacts, GeometryFailure>;
}

impl<G: StateGeometry + ?Sized> StateGeometry for Box<G> {
    fn analyze(&mut self, pose: &Pose) -> Result<StateFacts, GeometryFailure> {
        (**self).analyze(pose)
    }
}

/// A [`StateGeometry`] made of hand-written facts, looked up by pose (for tests and benches).
#[derive(Debug, Clone, Default)]
pub struct FactTable {
    entries: Vec<(Pose, StateFacts)>,
}

impl FactTable {
    pub fn new() -> FactTable {
        FactTable::default()
    }
    /// Adds the facts of the state at `pose`.
    pub fn insert(&mut self, pose: Pose, facts: StateFacts) {
        self.entries.push((pose, facts));
    }
    pub fn with(mut self, pose: Pose, facts: StateFacts) -> FactTable {
        self.insert(pose, facts);
        self
    }
}

impl StateGeometry for FactTable {
    fn analyze(&mut self, pose: &Pose) -> Result<StateFacts, GeometryFailure> {
        self.entries
            .iter()
            .find(|(known, _)| {
                (known.translation.vector - pose.translation.vector).norm() < 1e-6
                    && known.rotation.angle_to(&pose.rotation) < 1e-9
            })
            .map(|(_, facts)| facts.clone())
            .ok_or_else(|| {
                let t = pose.translation.vector;
                GeometryFailure::new(format!(
                    "no facts for the pose at [{}, {}, {}] mm",
                    t.x, t.y, t.z
                ))
            })
    }
}

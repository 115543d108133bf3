//! Contact detection between the held polyhedron and its environment (docs/dof.md): VF, FV and EE
//! point contacts within a distance tolerance, with penetration pruning and singular groups, all
//! in the environment frame.

mod correct;
mod detect;
mod features;

use std::fmt;

use serde::Serialize;

use crate::dof::PointContact;
use crate::geom::{na, Point, Vector};

pub use correct::{correct, correct_onto, Correction, CorrectionLimits};
pub use detect::{detect, detect_prepared, EnvironmentGeometry};
pub use features::PlacedHeld;

/// The geometry (point, normal, gap) of a known feature pair with the held body at `pose`,
/// without any tolerance or validity test (`None` when the pair has no geometry there, e.g. an
/// EE pair whose edges are parallel). The recognizer evaluates one state's contacts at another
/// state's pose with it.
pub fn evaluate(
    held: &crate::geom::Polyhedron,
    environment: &crate::geom::Polyhedron,
    pose: &crate::geom::Pose,
    pair: (ContactKind, Feature, Feature),
) -> Option<Contact> {
    detect::evaluate(held, environment, pose, pair)
}

/// The three kinds of polyhedral point contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum ContactKind {
    /// A held vertex on an environment face.
    VF,
    /// An environment vertex on a held face.
    FV,
    /// A held edge crossing an environment edge.
    EE,
}

/// A vertex, edge or face of one polyhedron, by index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Feature {
    Vertex(usize),
    Edge(usize),
    Face(usize),
}

impl fmt::Display for Feature {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Feature::Vertex(i) => write!(f, "v{i}"),
            Feature::Edge(i) => write!(f, "e{i}"),
            Feature::Face(i) => write!(f, "f{i}"),
        }
    }
}

impl Serialize for Feature {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_str(self)
    }
}

/// One point contact, in the environment frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Contact {
    pub kind: ContactKind,
    pub held_feature: Feature,
    pub env_feature: Feature,
    pub point: Point,
    /// Unit normal pointing from the environment towards the held body.
    pub normal: na::Unit<Vector>,
    /// Signed distance along `normal`: positive apart, negative penetrating.
    pub gap: f64,
    /// The singular group this contact is one alternative of, if any.
    pub group: Option<usize>,
}

impl Contact {
    /// The feature pair that identifies this contact across frames.
    pub fn pair(&self) -> (ContactKind, Feature, Feature) {
        (self.kind, self.held_feature, self.env_feature)
    }

    pub fn point_contact(&self) -> PointContact {
        PointContact {
            point: self.point,
            normal: self.normal,
        }
    }
}

/// How a singular contact sits on a convex vertex or edge of the C-obstacle (the paper's Fig. 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub enum SingularKind {
    /// A held vertex on an environment vertex.
    VertexVertex,
    /// A held vertex on an environment convex edge.
    VertexEdge,
    /// An environment vertex on a held convex edge.
    EdgeVertex,
}

/// A singular contact: its constraint is the disjunction of its alternatives' rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SingularGroup {
    pub kind: SingularKind,
    pub held_feature: Feature,
    pub env_feature: Feature,
    pub point: Point,
}

/// The contacts of one configuration.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ContactSet {
    pub contacts: Vec<Contact>,
    pub groups: Vec<SingularGroup>,
}

impl ContactSet {
    /// Contacts that are not part of a singular group.
    pub fn regular(&self) -> impl Iterator<Item = &Contact> {
        self.contacts.iter().filter(|c| c.group.is_none())
    }

    /// The alternatives of singular group `group`.
    pub fn alternatives(&self, group: usize) -> impl Iterator<Item = &Contact> {
        self.contacts.iter().filter(move |c| c.group == Some(group))
    }

    /// Keeps the contacts `keep` accepts; a singular group left with fewer than two
    /// alternatives is no longer a disjunction, so what remains of it becomes regular.
    pub fn retain(&mut self, keep: impl Fn(&Contact) -> bool) {
        self.contacts.retain(|c| keep(c));
        let mut renumber = vec![None; self.groups.len()];
        let mut groups = Vec::new();
        for (g, group) in self.groups.iter().enumerate() {
            if self.contacts.iter().filter(|c| c.group == Some(g)).count() >= 2 {
                renumber[g] = Some(groups.len());
                groups.push(group.clone());
            }
        }
        for c in &mut self.contacts {
            c.group = c.group.and_then(|g| renumber[g]);
        }
        self.groups = groups;
    }

    /// The contact relation: which feature pairs touch, and how they are grouped. Two
    /// configurations with the same relation have the same DOF indices.
    pub fn relation(&self) -> ContactRelation {
        let mut regular: Vec<_> = self.regular().map(Contact::pair).collect();
        regular.sort_unstable();
        regular.dedup();
        let mut groups: Vec<(SingularKind, Feature, Feature)> = self
            .groups
            .iter()
            .map(|g| (g.kind, g.held_feature, g.env_feature))
            .collect();
        groups.sort_unstable();
        ContactRelation { regular, groups }
    }
}

/// Which feature pairs are in contact: the identity of a contact state.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ContactRelation {
    pub regular: Vec<(ContactKind, Feature, Feature)>,
    pub groups: Vec<(SingularKind, Feature, Feature)>,
}

/// mm: the widest contact tolerance a run verifies the states it reaches at; a scene's wider
/// tolerance absorbs a tracker's noise, and an arm measures its pose far better.
pub const STATE_TOLERANCE_MM: f64 = 0.5;

/// Tolerances of contact detection, in scene units and radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSettings {
    /// Features closer than this along the contact normal are in contact.
    pub tolerance: f64,
    /// Features up to this deep into each other are in contact too: parts cannot
    /// interpenetrate, so a depth is the error of the pose or of the models (a verified run
    /// allows the real parts' difference from their models here, wider than its tolerance).
    pub penetration_tolerance: f64,
    /// How far outside a face or an edge's ends a contact point may lie and still count; also
    /// how close a vertex must be to a convex edge or vertex to make a singular contact.
    pub boundary_tolerance: f64,
    /// Slack in the neighbourhood (penetration) tests, to absorb tracking noise in orientation.
    pub angle_tolerance: f64,
}

impl ContactSettings {
    /// The defaults for a distance tolerance: boundary tolerance a tenth of it, 8° of angle slack.
    pub fn new(tolerance: f64) -> ContactSettings {
        ContactSettings {
            tolerance,
            penetration_tolerance: tolerance,
            boundary_tolerance: tolerance * 0.1,
            angle_tolerance: 8f64.to_radians(),
        }
    }

    /// Whether a pair at signed distance `gap` (negative: into each other) is in contact.
    pub fn within(&self, gap: f64) -> bool {
        (-self.penetration_tolerance..=self.tolerance).contains(&gap)
    }

    /// How far from each other, either way, features may be and be tested.
    pub fn reach(&self) -> f64 {
        self.tolerance.max(self.penetration_tolerance) + self.boundary_tolerance
    }
}

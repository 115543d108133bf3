//! Geometry: rigid poses, triangle meshes as imported, and the polyhedra the contact analysis
//! works on (polygon faces with holes, edges with their two faces and convexity).

pub mod convex;
pub mod import;
pub mod offset;
mod polyhedron;
pub mod shapes;

pub(crate) use polyhedron::any_perpendicular;
pub use polyhedron::{Edge, Face, GeometryError, Polyhedron};

/// The project's one math type family (parry's re-export, so that types match parry's).
pub use parry3d_f64::na;

pub type Point = na::Point3<f64>;
pub type Vector = na::Vector3<f64>;
/// A rigid transform: a pose of one frame in another.
pub type Pose = na::Isometry3<f64>;

/// A triangle soup as read from a model file, in the object's own frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriangleMesh {
    pub vertices: Vec<Point>,
    pub triangles: Vec<[usize; 3]>,
}

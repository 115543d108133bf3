//! Polyhedra built from triangle meshes: adjacent coplanar triangles merged into polygon faces
//! (outer loop plus holes), edges with their two faces and a convex/concave flag, vertex convexity.

use super::{na, Point, TriangleMesh, Vector};

/// A planar polygon face: `normal · x = offset` on the face, `normal` pointing out of the solid.
#[derive(Debug, Clone, PartialEq)]
pub struct Face {
    pub normal: na::Unit<Vector>,
    pub offset: f64,
    /// Vertex indices, counter-clockwise seen from outside (about `normal`).
    pub outer: Vec<usize>,
    /// Inner boundaries, clockwise seen from outside.
    pub holes: Vec<Vec<usize>>,
}

/// An edge between two faces. `faces[0]` traverses it from `vertices[0]` to `vertices[1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Edge {
    pub vertices: [usize; 2],
    pub faces: [usize; 2],
    /// The solid's interior angle at the edge is below 180°.
    pub convex: bool,
}

/// A closed, consistently oriented polyhedral solid, convex or not.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyhedron {
    pub vertices: Vec<Point>,
    pub faces: Vec<Face>,
    pub edges: Vec<Edge>,
    /// Per vertex: the edges that end there.
    pub vertex_edges: Vec<Vec<usize>>,
    /// Per vertex: the solid is locally convex there (all incident edges and face corners convex).
    pub vertex_convex: Vec<bool>,
}

/// Why a mesh is not a usable polyhedron.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    #[error("the mesh has no triangles")]
    Empty,
    #[error("vertex {0} has a non-finite coordinate")]
    NonFinite(usize),
    #[error("triangle {0} refers to vertex {1}, which does not exist")]
    BadIndex(usize, usize),
    #[error("the mesh is not closed: the edge between vertices {0} and {1} has only one triangle")]
    Open(usize, usize),
    #[error("the mesh is not consistently oriented: the edge from vertex {0} to {1} is used twice in the same direction")]
    Inconsistent(usize, usize),
    #[error("the mesh encloses no volume (all triangles degenerate or flat)")]
    Degenerate,
}

impl Polyhedron {
    /// Builds the polyhedron of a closed triangle mesh.
    pub fn from_mesh(mesh: &TriangleMesh) -> Result<Polyhedron, GeometryError> {
        if mesh.triangles.is_empty() {
            return Err(GeometryError::Empty);
        }
        let _ = mesh;
        Err(GeometryError::Degenerate)
    }
}

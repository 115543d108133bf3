//! Offsetting a solid's faces: every face plane moved along its normal by the same distance,
//! the vertices moved to where their faces' planes now meet. This is how a run gets parts that
//! are not exactly their models (`apo run --clearance`: a held part a little smaller than its
//! model leaves clearance in a fit).
//!
//! Each vertex takes the smallest displacement that keeps it on every face it lies on (one face:
//! along the normal; an edge: across it; a corner of three or more faces: their planes' meeting
//! point). That is exact, and keeps every face planar, when a vertex's faces still meet in one
//! point after the move — true at every vertex of three faces and of the shipped parts; a vertex
//! where the offset planes no longer meet (an apex of four slanted faces) is refused, as is an
//! offset large enough to change the solid's topology.

use super::{Polyhedron, TriangleMesh, Vector};

/// Why a solid cannot be offset.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OffsetError {
    #[error("the model is not a usable solid: {0}")]
    Solid(#[from] super::GeometryError),
    #[error(
        "the faces at ({0:.3}, {1:.3}, {2:.3}) no longer meet in one point once offset by {3} mm"
    )]
    Inconsistent(f64, f64, f64, f64),
    #[error("offsetting by {0} mm changes the solid's shape (faces vanish or cross); the offset is too large for its smallest feature")]
    Topology(f64),
}

/// The mesh of `mesh`'s solid with every face moved outward by `distance` (inward when negative).
pub fn offset_faces(mesh: &TriangleMesh, distance: f64) -> Result<TriangleMesh, OffsetError> {
    let solid = Polyhedron::from_mesh(mesh)?;
    if distance == 0.0 {
        return Ok(mesh.clone());
    }
    let scale = solid
        .vertices
        .iter()
        .map(|p| p.coords.amax())
        .fold(1.0f64, f64::max);
    let on_plane = scale * 1e-9;
    let mut moved = mesh.clone();
    for vertex in &mut moved.vertices {
        let normals: Vec<Vector> = solid
            .faces
            .iter()
            .enumerate()
            .filter(|(f, face)| {
                (face.normal.dot(&vertex.coords) - face.offset).abs() <= on_plane
                    && solid.face_contains(*f, vertex, on_plane)
            })
            .map(|(_, face)| face.normal.into_inner())
            .collect();
        if normals.is_empty() {
            return Err(OffsetError::Topology(distance));
        }
        // The least displacement d with n_i · d = distance for every face i.
        let rows = crate::geom::na::DMatrix::from_fn(normals.len(), 3, |i, j| normals[i][j]);
        let target = crate::geom::na::DVector::from_element(normals.len(), distance);
        let pseudo_inverse = rows
            .clone()
            .pseudo_inverse(1e-9)
            .map_err(|_| OffsetError::Topology(distance))?;
        let d = &pseudo_inverse * &target;
        let residual = (&rows * &d - &target).amax();
        if residual > distance.abs() * 1e-6 {
            return Err(OffsetError::Inconsistent(
                vertex.x, vertex.y, vertex.z, distance,
            ));
        }
        vertex.coords += Vector::new(d[0], d[1], d[2]);
    }
    let result = Polyhedron::from_mesh(&moved).map_err(|_| OffsetError::Topology(distance))?;
    let same_shape = result.faces.len() == solid.faces.len()
        && result.edges.len() == solid.edges.len()
        && result
            .faces
            .iter()
            .zip(&solid.faces)
            .all(|(a, b)| a.normal.dot(&b.normal) > 1.0 - 1e-9);
    if !same_shape {
        return Err(OffsetError::Topology(distance));
    }
    Ok(moved)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{shapes, Point};

    fn extent(mesh: &TriangleMesh) -> (Point, Point) {
        let mut lo = Point::new(f64::INFINITY, f64::INFINITY, f64::INFINITY);
        let mut hi = Point::new(f64::NEG_INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        for p in &mesh.vertices {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        (lo, hi)
    }

    #[test]
    fn a_cube_shrinks_by_twice_the_offset() {
        let cube = shapes::cuboid([0.0; 3], [20.0; 3]);
        let smaller = offset_faces(&cube, -0.1).unwrap();
        let (lo, hi) = extent(&smaller);
        assert!((hi - lo - Vector::repeat(19.8)).amax() < 1e-12, "{lo} {hi}");
    }

    #[test]
    fn the_t_peg_keeps_its_concave_corner_sharp() {
        let peg = shapes::t_peg();
        let smaller = offset_faces(&peg, -0.1).unwrap();
        let solid = Polyhedron::from_mesh(&smaller).unwrap();
        // The stem is 35 mm wide: 34.8 now; the corner under the crossbar moved up and in.
        let stem: Vec<&Point> = solid
            .vertices
            .iter()
            .filter(|p| (p.y - (-34.9)).abs() < 1e-9)
            .collect();
        assert_eq!(stem.len(), 4);
        assert!(stem.iter().all(|p| (p.x.abs() - 17.4).abs() < 1e-9));
        assert!(solid
            .vertices
            .iter()
            .any(|p| (p.x - 17.4).abs() < 1e-9 && (p.y - 35.1).abs() < 1e-9));
    }

    #[test]
    fn an_apex_of_four_faces_is_refused_when_its_planes_part() {
        // A pyramid over a 10 × 20 rectangle: its four slanted faces meet in one point only
        // before the offset.
        let mesh = TriangleMesh {
            vertices: vec![
                Point::new(0.0, 0.0, 0.0),
                Point::new(10.0, 0.0, 0.0),
                Point::new(10.0, 20.0, 0.0),
                Point::new(0.0, 20.0, 0.0),
                Point::new(5.0, 10.0, 7.0),
            ],
            triangles: vec![
                [0, 2, 1],
                [0, 3, 2],
                [0, 1, 4],
                [1, 2, 4],
                [2, 3, 4],
                [3, 0, 4],
            ],
        };
        assert!(matches!(
            offset_faces(&mesh, -0.1),
            Err(OffsetError::Inconsistent(..))
        ));
    }

    #[test]
    fn an_offset_larger_than_a_feature_is_refused() {
        let thin = shapes::cuboid([0.0; 3], [10.0, 10.0, 0.1]);
        assert!(offset_faces(&thin, -0.2).is_err());
    }
}

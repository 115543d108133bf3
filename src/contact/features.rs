//! Feature geometry of the held polyhedron placed in the environment frame, and the exact
//! per-pair tests (distance, containment, neighbourhood) that contact detection is built from.

use crate::geom::{na, Face, Point, Polyhedron, Pose, Vector};

/// The held polyhedron's vertices, face planes and edges in the environment frame.
pub struct PlacedHeld<'a> {
    pub shape: &'a Polyhedron,
    pub pose: Pose,
    pub vertices: Vec<Point>,
    pub face_normals: Vec<na::Unit<Vector>>,
    pub face_offsets: Vec<f64>,
}

impl<'a> PlacedHeld<'a> {
    pub fn new(shape: &'a Polyhedron, pose: &Pose) -> PlacedHeld<'a> {
        let vertices = shape.vertices.iter().map(|v| pose * v).collect();
        let face_normals: Vec<_> = shape
            .faces
            .iter()
            .map(|f| PlacedHeld::face_normal(f, pose))
            .collect();
        let face_offsets = shape
            .faces
            .iter()
            .zip(&face_normals)
            .map(|(f, n)| PlacedHeld::face_offset(f, n, pose))
            .collect();
        PlacedHeld {
            shape,
            pose: *pose,
            vertices,
            face_normals,
            face_offsets,
        }
    }

    /// The outward normal of held face `face` at `pose`.
    pub fn face_normal(face: &Face, pose: &Pose) -> na::Unit<Vector> {
        na::Unit::new_unchecked(pose.rotation * face.normal.into_inner())
    }

    /// The plane offset of held face `face` at `pose`, whose normal there is `normal`.
    pub fn face_offset(face: &Face, normal: &na::Unit<Vector>, pose: &Pose) -> f64 {
        face.offset + normal.dot(&pose.translation.vector)
    }

    /// Whether an environment-frame point projects into held face `face` (within `margin`).
    pub fn face_contains(&self, face: usize, point: &Point, margin: f64) -> bool {
        let local = self.pose.inverse_transform_point(point);
        self.shape.face_contains(face, &local, margin)
    }

    pub fn edge_direction_from(&self, edge: usize, vertex: usize) -> Vector {
        self.pose.rotation * self.shape.edge_direction_from(edge, vertex)
    }
}

/// A polyhedron's edge as a segment with its two face normals, in some frame.
#[derive(Debug, Clone, Copy)]
pub struct EdgeGeometry {
    pub start: Point,
    pub end: Point,
    pub normals: [Vector; 2],
    /// The unit direction from `start` to `end` and the edge's length, worked out once per edge
    /// rather than once per pair of edges tested.
    pub unit: Vector,
    pub length: f64,
}

impl EdgeGeometry {
    fn new(start: Point, end: Point, normals: [Vector; 2]) -> EdgeGeometry {
        let vector = end - start;
        let length = vector.norm();
        EdgeGeometry {
            start,
            end,
            normals,
            unit: vector / length,
            length,
        }
    }

    pub fn of_environment(env: &Polyhedron, edge: usize) -> EdgeGeometry {
        let e = &env.edges[edge];
        EdgeGeometry::new(
            env.vertices[e.vertices[0]],
            env.vertices[e.vertices[1]],
            e.faces.map(|f| env.faces[f].normal.into_inner()),
        )
    }

    pub fn of_held(held: &PlacedHeld, edge: usize) -> EdgeGeometry {
        let e = &held.shape.edges[edge];
        EdgeGeometry::new(
            held.vertices[e.vertices[0]],
            held.vertices[e.vertices[1]],
            e.faces.map(|f| held.face_normals[f].into_inner()),
        )
    }

    /// [`Self::of_held`] for one edge of `held` at `pose`, without placing the rest.
    pub fn of_held_at(held: &Polyhedron, pose: &Pose, edge: usize) -> EdgeGeometry {
        let e = &held.edges[edge];
        EdgeGeometry::new(
            pose * held.vertices[e.vertices[0]],
            pose * held.vertices[e.vertices[1]],
            e.faces
                .map(|f| PlacedHeld::face_normal(&held.faces[f], pose).into_inner()),
        )
    }

    /// Distance from `p` to the edge's line and the parameter (length units from `start`) of
    /// the closest point on it.
    pub fn point_line(&self, p: &Point) -> (f64, f64) {
        let s = (p - self.start).dot(&self.unit);
        let closest = self.start + self.unit * s;
        ((p - closest).norm(), s)
    }

    /// The unit axis of the edge's normal cone (`normals[0] × normals[1]`); `None` when the
    /// normals are parallel. [`in_normal_cone`] takes it.
    pub fn cone_axis(&self) -> Option<Vector> {
        let [a, b] = &self.normals;
        a.cross(b).try_normalize(1e-12)
    }
}

/// Whether unit `x` lies in the cone spanned by the unit normals `[a, b]` of a convex edge, whose
/// axis is `axis` ([`EdgeGeometry::cone_axis`]), within `slack` (the sine of the angle
/// tolerance). All three are perpendicular to the edge.
pub fn in_normal_cone(x: &Vector, [a, b]: &[Vector; 2], axis: Option<&Vector>, slack: f64) -> bool {
    let Some(axis) = axis else {
        // Parallel normals cannot happen on a real edge; accept only x along them.
        return x.dot(a) >= 1.0 - slack;
    };
    a.cross(x).dot(axis) >= -slack && x.cross(b).dot(axis) >= -slack && x.dot(&(a + b)) > 0.0
}

/// The closest points of two edges' lines, as parameters along each (in length units from each
/// start), and the unit common normal `held × env`; `None` for (nearly) parallel edges.
pub struct EdgeCrossing {
    pub held_parameter: f64,
    pub env_parameter: f64,
    pub held_point: Point,
    pub env_point: Point,
    pub normal: na::Unit<Vector>,
}

pub fn edge_crossing(
    held: &EdgeGeometry,
    env: &EdgeGeometry,
    parallel_sine: f64,
) -> Option<EdgeCrossing> {
    let (lh, le) = (held.length, env.length);
    let (uh, ue) = (held.unit, env.unit);
    let cross = uh.cross(&ue);
    let sine = cross.norm();
    if sine < parallel_sine {
        return None;
    }
    // The same division as `normalize`, without taking the norm a second time.
    let mut normal = cross / sine;
    // Oriented away from the environment: along the sum of the environment edge's face normals.
    if normal.dot(&(env.normals[0] + env.normals[1])) < 0.0 {
        normal = -normal;
    }
    // Solve start_h + s uh ≈ start_e + t ue in the least-squares sense.
    let w = held.start - env.start;
    let b = uh.dot(&ue);
    let denominator = 1.0 - b * b;
    let (d, e) = (uh.dot(&w), ue.dot(&w));
    let s = (b * e - d) / denominator;
    let t = (e - b * d) / denominator;
    Some(EdgeCrossing {
        held_parameter: s,
        env_parameter: t,
        held_point: held.start + uh * s,
        env_point: env.start + ue * t,
        normal: na::Unit::new_unchecked(normal),
    })
    .filter(|c| c.held_parameter.is_finite() && lh > 0.0 && le > 0.0 && c.env_parameter.is_finite())
}

//! Point-contact sets for the tests, built directly from points and normals (mm-scale, as the
//! real scenes are). "A face" means its 4 corner contacts.

use crate::geom::{Point, Vector};

use super::{PointContact, SingularGroup};

pub(crate) fn contact(p: [f64; 3], n: [f64; 3]) -> PointContact {
    PointContact::new(Point::from(p), Vector::from(n))
}

/// The 4 corners of an axis-aligned rectangle in the plane `axis = at`, spanning `[lo, hi]` in
/// the other two axes (in increasing axis order), all with normal `n`.
pub(crate) fn face(
    axis: usize,
    at: f64,
    lo: [f64; 2],
    hi: [f64; 2],
    n: [f64; 3],
) -> Vec<PointContact> {
    let mut out = Vec::with_capacity(4);
    for a in [lo[0], hi[0]] {
        for b in [lo[1], hi[1]] {
            let mut p = [0.0; 3];
            let others: Vec<usize> = (0..3).filter(|&i| i != axis).collect();
            p[axis] = at;
            p[others[0]] = a;
            p[others[1]] = b;
            out.push(contact(p, n));
        }
    }
    out
}

/// A 40 mm cube `[0,40]³` and the faces of its surroundings that it can touch.
const S: f64 = 40.0;

pub(crate) fn floor() -> Vec<PointContact> {
    face(2, 0.0, [0.0, 0.0], [S, S], [0.0, 0.0, 1.0])
}
pub(crate) fn ceiling() -> Vec<PointContact> {
    face(2, S, [0.0, 0.0], [S, S], [0.0, 0.0, -1.0])
}
pub(crate) fn wall_x_low() -> Vec<PointContact> {
    face(0, 0.0, [0.0, 0.0], [S, S], [1.0, 0.0, 0.0])
}
pub(crate) fn wall_x_high() -> Vec<PointContact> {
    face(0, S, [0.0, 0.0], [S, S], [-1.0, 0.0, 0.0])
}
pub(crate) fn wall_y_low() -> Vec<PointContact> {
    face(1, 0.0, [0.0, 0.0], [S, S], [0.0, 1.0, 0.0])
}
pub(crate) fn wall_y_high() -> Vec<PointContact> {
    face(1, S, [0.0, 0.0], [S, S], [0.0, -1.0, 0.0])
}

fn union(parts: &[Vec<PointContact>]) -> Vec<PointContact> {
    parts.concat()
}

pub(crate) fn one_vertex_on_a_face() -> Vec<PointContact> {
    vec![contact([30.0, -20.0, 0.0], [0.0, 0.0, 1.0])]
}

pub(crate) fn edge_on_a_face() -> Vec<PointContact> {
    vec![
        contact([0.0, 10.0, 0.0], [0.0, 0.0, 1.0]),
        contact([40.0, 10.0, 0.0], [0.0, 0.0, 1.0]),
    ]
}

pub(crate) fn face_on_face() -> Vec<PointContact> {
    floor()
}

pub(crate) fn floor_and_wall() -> Vec<PointContact> {
    union(&[floor(), wall_x_low()])
}

pub(crate) fn three_face_corner() -> Vec<PointContact> {
    union(&[floor(), wall_x_low(), wall_y_low()])
}

pub(crate) fn between_two_parallel_walls() -> Vec<PointContact> {
    union(&[wall_x_low(), wall_x_high()])
}

pub(crate) fn slot_with_bottom() -> Vec<PointContact> {
    union(&[floor(), wall_x_low(), wall_x_high()])
}

pub(crate) fn slot_with_bottom_and_end_wall() -> Vec<PointContact> {
    union(&[floor(), wall_x_low(), wall_x_high(), wall_y_low()])
}

/// A 20 mm square peg along z in a square hole: its 4 side faces on the 4 walls, z ∈ [0, 50].
pub(crate) fn square_peg_in_through_hole() -> Vec<PointContact> {
    let (a, z) = (10.0, [0.0, 50.0]);
    union(&[
        face(0, a, [-a, z[0]], [a, z[1]], [-1.0, 0.0, 0.0]),
        face(0, -a, [-a, z[0]], [a, z[1]], [1.0, 0.0, 0.0]),
        face(1, a, [-a, z[0]], [a, z[1]], [0.0, -1.0, 0.0]),
        face(1, -a, [-a, z[0]], [a, z[1]], [0.0, 1.0, 0.0]),
    ])
}

/// The same peg at the bottom of a blind hole: the peg's end face on the hole's bottom too.
pub(crate) fn square_peg_in_blind_hole() -> Vec<PointContact> {
    let a = 10.0;
    union(&[
        square_peg_in_through_hole(),
        face(2, 0.0, [-a, -a], [a, a], [0.0, 0.0, 1.0]),
    ])
}

/// A triangular prism peg along z in a matching through hole: 3 walls at 120°, each a face of
/// 4 contacts (no two rows oppose, so both cone LPs run).
pub(crate) fn triangular_peg_in_through_hole() -> Vec<PointContact> {
    let (d, a) = (10.0, 15.0);
    let mut out = Vec::new();
    for k in 0..3 {
        let theta = (90.0 + 120.0 * f64::from(k)).to_radians();
        let n = [theta.cos(), theta.sin(), 0.0];
        let tangent = [-theta.sin(), theta.cos(), 0.0];
        for s in [-a, a] {
            for z in [0.0, 50.0] {
                let p = [-d * n[0] + s * tangent[0], -d * n[1] + s * tangent[1], z];
                out.push(contact(p, n));
            }
        }
    }
    out
}

pub(crate) fn fully_enclosed() -> Vec<PointContact> {
    union(&[
        floor(),
        ceiling(),
        wall_x_low(),
        wall_x_high(),
        wall_y_low(),
        wall_y_high(),
    ])
}

/// A 40 mm cube tilted 20° about y, wedged between two walls x = ±W/2 (W its tilted width)
/// along two of its edges parallel to y: each edge gives its 2 endpoints; the left edge touches
/// at height −h, the right one at +h.
pub(crate) fn tilted_cube_wedged() -> Vec<PointContact> {
    let (c, s) = (20f64.to_radians().cos(), 20f64.to_radians().sin());
    let half_width = S / 2.0 * (c + s);
    let h = S / 2.0 * (c - s);
    let y = S / 2.0;
    vec![
        contact([-half_width, -y, -h], [1.0, 0.0, 0.0]),
        contact([-half_width, y, -h], [1.0, 0.0, 0.0]),
        contact([half_width, -y, h], [-1.0, 0.0, 0.0]),
        contact([half_width, y, h], [-1.0, 0.0, 0.0]),
    ]
}

/// The recording's T-peg: stem x∈[-17.5,17.5], y∈[-35,35]; bar x∈[-35,35], y∈[35,53]; extruded
/// z∈[-17.5,17.5]; raised by `lift` along +y in a U-slot (slot x∈[-17.5,17.5], bottom at y=-35,
/// towers' tops at y=35). Returns the contacts of the stem's sides on the slot's walls.
fn t_peg_walls(lift: f64) -> Vec<PointContact> {
    let (half, z) = (17.5, 17.5);
    let y = [-35.0 + lift, 35.0];
    union(&[
        face(0, -half, [y[0], -z], [y[1], z], [1.0, 0.0, 0.0]),
        face(0, half, [y[0], -z], [y[1], z], [-1.0, 0.0, 0.0]),
    ])
}

/// The T-peg seated: stem bottom on the slot bottom, stem sides on both walls, the bar's
/// underside on both towers' tops.
pub(crate) fn t_peg_seated() -> Vec<PointContact> {
    let z = 17.5;
    union(&[
        face(1, -35.0, [-17.5, -z], [17.5, z], [0.0, 1.0, 0.0]),
        t_peg_walls(0.0),
        face(1, 35.0, [-35.0, -z], [-17.5, z], [0.0, 1.0, 0.0]),
        face(1, 35.0, [17.5, -z], [35.0, z], [0.0, 1.0, 0.0]),
    ])
}

/// The T-peg upright in the slot part-way down (20 mm above the bottom): only the two walls.
pub(crate) fn t_peg_part_way_down() -> Vec<PointContact> {
    t_peg_walls(20.0)
}

/// Two non-parallel line contacts along z (each its 2 endpoints), normals in the x-y plane:
/// a bar resting in a V-groove.
pub(crate) fn two_line_contacts() -> Vec<PointContact> {
    let r = 0.5f64.sqrt();
    vec![
        contact([-10.0, 0.0, -17.5], [r, r, 0.0]),
        contact([-10.0, 0.0, 17.5], [r, r, 0.0]),
        contact([10.0, 0.0, -17.5], [-r, r, 0.0]),
        contact([10.0, 0.0, 17.5], [-r, r, 0.0]),
    ]
}

pub(crate) fn group(point: [f64; 3], normals: &[[f64; 3]]) -> SingularGroup {
    SingularGroup {
        alternatives: normals.iter().map(|&n| contact(point, n)).collect(),
    }
}

/// Every reference set with its expected `t(..) r(..) restricted(..)` notation (docs/dof.md's
/// table, the ten translational classes and the recording's T-peg states).
pub(crate) fn reference_sets() -> Vec<(&'static str, Vec<PointContact>, &'static str)> {
    vec![
        ("none", vec![], "t(3,0,0) r(3,0,0) restricted(0,0)"),
        (
            "one vertex on a face",
            one_vertex_on_a_face(),
            "t(2,1,0) r(3,0,0) restricted(1,0)",
        ),
        (
            "edge on a face",
            edge_on_a_face(),
            "t(2,1,0) r(2,1,0) restricted(1,1)",
        ),
        (
            "face on face",
            face_on_face(),
            "t(2,1,0) r(1,2,0) restricted(1,2)",
        ),
        (
            "floor and wall",
            floor_and_wall(),
            "t(1,2,0) r(0,3,0) restricted(2,3)",
        ),
        (
            "three-face corner",
            three_face_corner(),
            "t(0,3,0) r(0,3,0) restricted(3,3)",
        ),
        (
            "between two parallel walls",
            between_two_parallel_walls(),
            "t(2,0,1) r(1,0,2) restricted(1,2)",
        ),
        (
            "slot with bottom",
            slot_with_bottom(),
            "t(1,1,1) r(0,1,2) restricted(2,3)",
        ),
        (
            "slot with bottom and end wall",
            slot_with_bottom_and_end_wall(),
            "t(0,2,1) r(0,1,2) restricted(3,3)",
        ),
        (
            "square peg in a through hole",
            square_peg_in_through_hole(),
            "t(1,0,2) r(0,0,3) restricted(2,3)",
        ),
        (
            "square peg in a blind hole",
            square_peg_in_blind_hole(),
            "t(0,1,2) r(0,0,3) restricted(3,3)",
        ),
        (
            "triangular peg in a through hole",
            triangular_peg_in_through_hole(),
            "t(1,0,2) r(0,0,3) restricted(2,3)",
        ),
        (
            "fully enclosed",
            fully_enclosed(),
            "t(0,0,3) r(0,0,3) restricted(3,3)",
        ),
        (
            "tilted cube wedged",
            tilted_cube_wedged(),
            "t(2,0,1) r(1,2,0) restricted(1,2)",
        ),
        (
            "T-peg seated",
            t_peg_seated(),
            "t(1,1,1) r(0,1,2) restricted(2,3)",
        ),
        (
            "T-peg part-way down",
            t_peg_part_way_down(),
            "t(2,0,1) r(1,0,2) restricted(1,2)",
        ),
        (
            "two line contacts",
            two_line_contacts(),
            "t(1,2,0) r(1,2,0) restricted(2,2)",
        ),
    ]
}

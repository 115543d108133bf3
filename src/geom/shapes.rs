//! Closed triangle meshes of simple solids, written in code: boxes, extruded profiles and
//! rectilinear cell unions. Tests, benchmarks and the shipped example generators build their
//! models with these instead of keeping mesh files.

use std::collections::HashMap;

use super::{Point, TriangleMesh};

/// The real recording's T-shaped peg (profile in x–y, mm), extruded over z in [-17.5, 17.5].
pub const T_PEG_PROFILE: [[f64; 2]; 8] = [
    [-17.5, -35.0],
    [-17.5, 35.0],
    [-35.0, 35.0],
    [-35.0, 53.0],
    [35.0, 53.0],
    [35.0, 35.0],
    [17.5, 35.0],
    [17.5, -35.0],
];

/// The real recording's U-block with its 35 mm slot (profile in x–y, mm), same extrusion.
pub const U_BLOCK_PROFILE: [[f64; 2]; 12] = [
    [-70.0, -53.0],
    [-70.0, -35.0],
    [-52.5, -35.0],
    [-52.5, 35.0],
    [-17.5, 35.0],
    [-17.5, -35.0],
    [17.5, -35.0],
    [17.5, 35.0],
    [52.5, 35.0],
    [52.5, -35.0],
    [70.0, -35.0],
    [70.0, -53.0],
];

/// The T-peg of the real recording (`T_PEG_PROFILE` extruded 35 mm).
pub fn t_peg() -> TriangleMesh {
    extrude(&T_PEG_PROFILE, -17.5, 17.5)
}

/// The U-block of the real recording (`U_BLOCK_PROFILE` extruded 35 mm).
pub fn u_block() -> TriangleMesh {
    extrude(&U_BLOCK_PROFILE, -17.5, 17.5)
}

/// An axis-aligned box from `min` to `max`.
pub fn cuboid(min: [f64; 3], max: [f64; 3]) -> TriangleMesh {
    rectilinear(
        &[min[0], max[0]],
        &[min[1], max[1]],
        &[min[2], max[2]],
        |_, _, _| true,
    )
}

/// A prism: the simple polygon `profile` (x, y; either orientation, convex or not) extruded over
/// `z0..z1`.
pub fn extrude(profile: &[[f64; 2]], z0: f64, z1: f64) -> TriangleMesh {
    let mut profile = profile.to_vec();
    if polygon_area(&profile) < 0.0 {
        profile.reverse();
    }
    let n = profile.len();
    let mut vertices = Vec::with_capacity(2 * n);
    for z in [z0, z1] {
        vertices.extend(profile.iter().map(|p| Point::new(p[0], p[1], z)));
    }
    let mut triangles = Vec::new();
    for [a, b, c] in ear_clip(&profile) {
        triangles.push([c, b, a]); // bottom cap faces -z
        triangles.push([a + n, b + n, c + n]);
    }
    for i in 0..n {
        let j = (i + 1) % n;
        triangles.push([i, j, j + n]);
        triangles.push([i, j + n, i + n]);
    }
    TriangleMesh {
        vertices,
        triangles,
    }
}

/// The union of the filled cells of a rectilinear grid with cell boundaries `xs`, `ys`, `zs`
/// (increasing). Cells that touch only along an edge or at a corner make a non-manifold mesh.
pub fn rectilinear(
    xs: &[f64],
    ys: &[f64],
    zs: &[f64],
    filled: impl Fn(usize, usize, usize) -> bool,
) -> TriangleMesh {
    let (nx, ny, nz) = (
        xs.len().saturating_sub(1),
        ys.len().saturating_sub(1),
        zs.len().saturating_sub(1),
    );
    let is_filled = |i: isize, j: isize, k: isize| {
        i >= 0
            && j >= 0
            && k >= 0
            && (i as usize) < nx
            && (j as usize) < ny
            && (k as usize) < nz
            && filled(i as usize, j as usize, k as usize)
    };
    let mut index: HashMap<[usize; 3], usize> = HashMap::new();
    let mut mesh = TriangleMesh::default();
    let mut corner = |g: [usize; 3], mesh: &mut TriangleMesh| {
        *index.entry(g).or_insert_with(|| {
            mesh.vertices.push(Point::new(xs[g[0]], ys[g[1]], zs[g[2]]));
            mesh.vertices.len() - 1
        })
    };
    for i in 0..nx {
        for j in 0..ny {
            for k in 0..nz {
                if !filled(i, j, k) {
                    continue;
                }
                let (ii, jj, kk) = (i as isize, j as isize, k as isize);
                for axis in 0..3 {
                    for side in [0usize, 1] {
                        let mut neighbour = [ii, jj, kk];
                        neighbour[axis] += if side == 1 { 1 } else { -1 };
                        if is_filled(neighbour[0], neighbour[1], neighbour[2]) {
                            continue;
                        }
                        // The quad's corners, counter-clockwise seen from outside.
                        let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
                        let mut quad = [[0usize; 3]; 4];
                        for (q, (du, dw)) in [(0, 0), (1, 0), (1, 1), (0, 1)].iter().enumerate() {
                            let mut g = [i, j, k];
                            g[axis] += side;
                            g[u] += du;
                            g[w] += dw;
                            quad[q] = g;
                        }
                        if side == 0 {
                            quad.reverse();
                        }
                        let ids = quad.map(|g| corner(g, &mut mesh));
                        mesh.triangles.push([ids[0], ids[1], ids[2]]);
                        mesh.triangles.push([ids[0], ids[2], ids[3]]);
                    }
                }
            }
        }
    }
    mesh
}

fn polygon_area(p: &[[f64; 2]]) -> f64 {
    (0..p.len())
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % p.len()]);
            a[0] * b[1] - a[1] * b[0]
        })
        .sum::<f64>()
        / 2.0
}

/// Triangulates a counter-clockwise simple polygon by ear clipping.
fn ear_clip(p: &[[f64; 2]]) -> Vec<[usize; 3]> {
    let cross = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    let mut remaining: Vec<usize> = (0..p.len()).collect();
    let mut triangles = Vec::new();
    while remaining.len() > 3 {
        let n = remaining.len();
        let ear = (0..n).find(|&i| {
            let (a, b, c) = (
                remaining[(i + n - 1) % n],
                remaining[i],
                remaining[(i + 1) % n],
            );
            cross(p[a], p[b], p[c]) > 0.0
                && remaining.iter().all(|&q| {
                    q == a
                        || q == b
                        || q == c
                        || cross(p[a], p[b], p[q]) < 0.0
                        || cross(p[b], p[c], p[q]) < 0.0
                        || cross(p[c], p[a], p[q]) < 0.0
                })
        });
        // A polygon with no ear is not simple; clip anyway rather than loop forever.
        let i = ear.unwrap_or(0);
        triangles.push([
            remaining[(i + n - 1) % n],
            remaining[i],
            remaining[(i + 1) % n],
        ]);
        remaining.remove(i);
    }
    if remaining.len() == 3 {
        triangles.push([remaining[0], remaining[1], remaining[2]]);
    }
    triangles
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Polyhedron;

    fn counts(mesh: &TriangleMesh) -> (usize, usize, usize, usize) {
        let p = Polyhedron::from_mesh(mesh).expect("valid polyhedron");
        let concave = p.edges.iter().filter(|e| !e.convex).count();
        (p.vertices.len(), p.faces.len(), p.edges.len(), concave)
    }

    #[test]
    fn cube_has_eight_vertices_six_faces_twelve_convex_edges() {
        assert_eq!(counts(&cuboid([0.0; 3], [1.0, 2.0, 3.0])), (8, 6, 12, 0));
    }

    #[test]
    fn t_peg_profile_extrusion_matches_the_recorded_model() {
        assert_eq!(counts(&t_peg()), (16, 10, 24, 2));
    }

    #[test]
    fn clockwise_profiles_are_reoriented() {
        let mut reversed = T_PEG_PROFILE;
        reversed.reverse();
        assert_eq!(counts(&extrude(&reversed, 0.0, 1.0)), (16, 10, 24, 2));
    }

    #[test]
    fn plate_with_square_hole_has_a_face_with_a_hole() {
        let plate = rectilinear(
            &[0.0, 1.0, 2.0, 3.0],
            &[0.0, 1.0, 2.0, 3.0],
            &[0.0, 0.5],
            |i, j, _| !(i == 1 && j == 1),
        );
        let p = Polyhedron::from_mesh(&plate).expect("valid polyhedron");
        // Top, bottom, four outer sides, four hole walls.
        assert_eq!(p.faces.len(), 10);
        assert_eq!(p.vertices.len(), 16);
        let holed: Vec<_> = p.faces.iter().filter(|f| !f.holes.is_empty()).collect();
        assert_eq!(holed.len(), 2);
        assert!(holed
            .iter()
            .all(|f| f.outer.len() == 4 && f.holes[0].len() == 4));
        // The hole's four vertical corner edges are concave.
        assert_eq!(p.edges.iter().filter(|e| !e.convex).count(), 4);
        let top = p
            .faces
            .iter()
            .position(|f| f.normal.z > 0.5)
            .expect("top face");
        assert!(p.face_contains(top, &Point::new(0.5, 0.5, 0.5), 0.0));
        assert!(!p.face_contains(top, &Point::new(1.5, 1.5, 0.5), 0.0));
        assert!(p.face_contains(top, &Point::new(1.5, 1.05, 0.5), 0.1));
    }
}

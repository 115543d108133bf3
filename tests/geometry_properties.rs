//! Property tests of polyhedron construction and contact detection: the result does not depend
//! on where the model sits, how its triangles are ordered or numbered, or which way round the
//! file has them.

use apo::analysis::Analyzer;
use apo::contact::{detect, ContactKind, ContactSettings};
use apo::geom::{na, shapes, Polyhedron, Pose, TriangleMesh};
use proptest::prelude::*;

fn models() -> Vec<(&'static str, TriangleMesh)> {
    let w = [-5.0, -1.0, 1.0, 5.0];
    vec![
        ("T-peg", shapes::t_peg()),
        ("U-block", shapes::u_block()),
        (
            "plate with a square hole",
            shapes::rectilinear(&w, &w, &[0.0, 1.0], |i, j, _| !(i == 1 && j == 1)),
        ),
        (
            "block with a cavity",
            shapes::rectilinear(&w, &w, &w, |i, j, k| !(i == 1 && j == 1 && k == 1)),
        ),
    ]
}

/// Counts that describe a polyhedron's combinatorics and convexity.
fn signature(p: &Polyhedron) -> [usize; 6] {
    [
        p.vertices.len(),
        p.faces.len(),
        p.edges.len(),
        p.edges.iter().filter(|e| !e.convex).count(),
        p.faces.iter().map(|f| f.holes.len()).sum(),
        p.vertex_convex.iter().filter(|&&c| c).count(),
    ]
}

/// Twice the enclosed volume times three, from the faces: positive iff normals point out.
fn outward_volume(p: &Polyhedron) -> f64 {
    p.faces
        .iter()
        .map(|f| {
            let loops = std::iter::once(&f.outer).chain(&f.holes);
            let area: f64 = loops
                .map(|lp| {
                    (0..lp.len())
                        .map(|i| {
                            p.vertices[lp[i]]
                                .coords
                                .cross(&p.vertices[lp[(i + 1) % lp.len()]].coords)
                        })
                        .sum::<na::Vector3<f64>>()
                        .dot(&f.normal)
                        / 2.0
                })
                .sum();
            area * f.offset
        })
        .sum::<f64>()
        / 3.0
}

fn rigid_transform() -> impl Strategy<Value = Pose> {
    (
        prop::array::uniform3(-500.0..500.0f64),
        prop::array::uniform3(-std::f64::consts::PI..std::f64::consts::PI),
    )
        .prop_map(|(t, r)| {
            Pose::from_parts(
                na::Translation3::new(t[0], t[1], t[2]),
                na::UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
            )
        })
}

fn transformed(mesh: &TriangleMesh, pose: &Pose) -> TriangleMesh {
    TriangleMesh {
        vertices: mesh.vertices.iter().map(|v| pose * v).collect(),
        triangles: mesh.triangles.clone(),
    }
}

#[test]
fn the_leaning_peg_touches_along_the_towers_edge() {
    let peg = Polyhedron::from_mesh(&shapes::t_peg()).expect("peg");
    let block = Polyhedron::from_mesh(&shapes::u_block()).expect("block");
    let mut analyzer = Analyzer::new(peg, block, ContactSettings::new(0.5));
    let analysis = analyzer
        .analyze(&leaning_on_the_right_tower())
        .expect("analysis");
    // The tower's corner vertices on the peg's side face; where the peg's end caps are flush with
    // the block's, the caps' edges also cross the tower's edge at those corners: same row.
    let contacts = &analysis.contacts.contacts;
    assert_eq!(
        contacts
            .iter()
            .filter(|c| c.kind == ContactKind::FV)
            .count(),
        2
    );
    assert!(contacts.iter().all(|c| c.kind != ContactKind::VF));
    let n = contacts[0].normal;
    assert!(contacts.iter().all(|c| c.normal.dot(&n) > 1.0 - 1e-12));
    assert_eq!(
        analysis.indices.to_string(),
        "t(2,1,0) r(2,1,0) restricted(1,1)"
    );
}

#[test]
fn the_models_have_the_expected_structure() {
    let expected = [
        [16, 10, 24, 2, 0, 12],
        [24, 14, 36, 4, 0, 16],
        [16, 10, 24, 4, 2, 8],
        [16, 12, 24, 12, 0, 8],
    ];
    for ((name, mesh), want) in models().iter().zip(expected) {
        let p = Polyhedron::from_mesh(mesh).expect("valid");
        assert_eq!(signature(&p), want, "{name}");
        assert!(outward_volume(&p) > 0.0, "{name}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn structure_is_independent_of_placement_ordering_and_orientation(
        pose in rigid_transform(),
        seed in any::<u64>(),
        inside_out in any::<bool>(),
    ) {
        for (name, mesh) in models() {
            let reference = signature(&Polyhedron::from_mesh(&mesh).expect("valid"));
            let mut moved = transformed(&mesh, &pose);
            // Renumber the vertices and shuffle the triangles with a seeded permutation.
            let n = moved.vertices.len();
            let permutation: Vec<usize> = {
                let mut p: Vec<usize> = (0..n).collect();
                let mut state = seed | 1;
                for i in (1..n).rev() {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    p.swap(i, (state % (i as u64 + 1)) as usize);
                }
                p
            };
            let mut vertices = vec![moved.vertices[0]; n];
            for (old, &new) in permutation.iter().enumerate() {
                vertices[new] = moved.vertices[old];
            }
            moved.vertices = vertices;
            for t in &mut moved.triangles {
                *t = t.map(|v| permutation[v]);
                if inside_out {
                    t.swap(1, 2);
                }
            }
            moved.triangles.rotate_left((seed % 7) as usize);
            let p = Polyhedron::from_mesh(&moved).expect("valid");
            prop_assert_eq!(signature(&p), reference, "{}", name);
            prop_assert!(outward_volume(&p) > 0.0, "{} normals point out", name);
        }
    }

    #[test]
    fn contacts_are_independent_of_the_world_frame(world in rigid_transform()) {
        let peg = Polyhedron::from_mesh(&shapes::t_peg()).expect("peg");
        let block = shapes::u_block();
        let settings = ContactSettings::new(0.5);
        // Seated; upright part-way down; leaning on the right tower's inner edge.
        let poses = [
            Pose::identity(),
            Pose::translation(0.0, 20.0, 0.0),
            leaning_on_the_right_tower(),
        ];
        let local = Polyhedron::from_mesh(&block).expect("block");
        let moved = Polyhedron::from_mesh(&transformed(&block, &world)).expect("moved block");
        for pose in poses {
            let kinds = |set: &apo::contact::ContactSet| {
                let mut k: Vec<ContactKind> = set.contacts.iter().map(|c| c.kind).collect();
                k.sort_unstable();
                k
            };
            let here = detect(&peg, &local, &pose, &settings);
            let there = detect(&peg, &moved, &(world * pose), &settings);
            prop_assert!(!here.contacts.is_empty(), "each configuration touches");
            prop_assert_eq!(kinds(&here), kinds(&there));
            prop_assert_eq!(here.groups.len(), there.groups.len());
            for (a, b) in here.contacts.iter().zip(&there.contacts) {
                prop_assert!(((world * a.point) - b.point).norm() < 1e-6);
                prop_assert!(((world.rotation * a.normal.into_inner()) - b.normal.into_inner()).norm() < 1e-9);
                prop_assert!((a.gap - b.gap).abs() < 1e-6);
            }
            let mut analyzer = Analyzer::new(peg.clone(), moved.clone(), settings);
            let mut reference = Analyzer::new(peg.clone(), local.clone(), settings);
            prop_assert_eq!(
                analyzer.analyze(&(world * pose)).expect("analysis").indices,
                reference.analyze(&pose).expect("analysis").indices
            );
        }
    }
}

/// The peg turned -45° about z, its right side face on the right tower's inner top edge
/// (x = 17.5, y = 35), as in scenes 20–22 of the real recording.
fn leaning_on_the_right_tower() -> Pose {
    let angle = -45f64.to_radians();
    let normal = na::Vector2::new(angle.cos(), angle.sin());
    let y = 60.0;
    // normal · (edge − t) = 17.5 (the face's offset in the peg frame), solved for t.x.
    let x = (normal.dot(&na::Vector2::new(17.5, 35.0)) - 17.5 - normal.y * y) / normal.x;
    Pose::from_parts(
        na::Translation3::new(x, y, 0.0),
        na::UnitQuaternion::from_axis_angle(&na::Vector3::z_axis(), angle),
    )
}

#[test]
fn a_noisy_pose_is_corrected_onto_its_contacts() {
    // The seated peg, tilted 3° out of plane and shifted: correction brings it back upright.
    let peg = Polyhedron::from_mesh(&shapes::t_peg()).expect("peg");
    let block = Polyhedron::from_mesh(&shapes::u_block()).expect("block");
    let mut analyzer = Analyzer::new(peg, block, ContactSettings::new(3.0));
    let noisy = Pose::from_parts(
        na::Translation3::new(0.6, 0.8, 2.0),
        na::UnitQuaternion::from_euler_angles(
            0.3f64.to_radians(),
            3f64.to_radians(),
            -0.5f64.to_radians(),
        ),
    );
    let analysis = analyzer.analyze(&noisy).expect("analysis");
    assert_eq!(
        analysis.indices.to_string(),
        "t(1,1,1) r(0,1,2) restricted(2,3)"
    );
    assert!(analysis.corrected.rotation.angle() < 1e-7);
    let t = analysis.corrected.translation.vector;
    assert!(t.x.abs() < 1e-7 && t.y.abs() < 1e-7, "{t:?}");
    // The shift along the extrusion is a maintaining motion: left as observed.
    assert!((t.z - 2.0).abs() < 0.5, "{t:?}");
    assert!(analysis
        .contacts
        .contacts
        .iter()
        .all(|c| c.gap.abs() < 3e-3));
}

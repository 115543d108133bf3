//! DOF indices of real meshes in contact: every row of docs/dof.md's reference table and all ten
//! translational classes, built from code-made polyhedra, in the identity frame and under random
//! rigid transforms of the whole world.

use apo::analysis::Analyzer;
use apo::contact::ContactSettings;
use apo::dof::DofIndices;
use apo::geom::{na, shapes, Polyhedron, Pose, TriangleMesh};
use proptest::prelude::*;

/// One contact configuration: held and environment meshes and the held pose.
struct Case {
    name: &'static str,
    held: TriangleMesh,
    environment: TriangleMesh,
    pose: Pose,
    expected: &'static str,
}

fn at(x: f64, y: f64, z: f64) -> Pose {
    Pose::translation(x, y, z)
}

/// The 2 × 2 × 2 cube about the origin.
fn cube() -> TriangleMesh {
    shapes::cuboid([-1.0; 3], [1.0; 3])
}

/// A table top: z in [-1, 0], wide.
fn table() -> TriangleMesh {
    shapes::cuboid([-5.0, -5.0, -1.0], [5.0, 5.0, 0.0])
}

/// A rectilinear environment on a grid; `filled(i, j, k)` says which cells are solid.
fn grid(
    xs: &[f64],
    ys: &[f64],
    zs: &[f64],
    filled: impl Fn(usize, usize, usize) -> bool,
) -> TriangleMesh {
    shapes::rectilinear(xs, ys, zs, filled)
}

const WIDE: [f64; 4] = [-5.0, -1.0, 1.0, 5.0];

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "free",
            held: cube(),
            environment: table(),
            pose: at(0.0, 0.0, 4.0),
            expected: "t(3,0,0) r(3,0,0) restricted(0,0)",
        },
        Case {
            name: "one vertex on a face",
            held: cube(),
            environment: table(),
            // Rotated so that one corner points straight down onto the table.
            pose: Pose::from_parts(
                na::Translation3::new(0.0, 0.0, 3f64.sqrt()),
                na::UnitQuaternion::rotation_between(
                    &na::Vector3::new(-1.0, -1.0, -1.0),
                    &na::Vector3::new(0.0, 0.0, -1.0),
                )
                .expect("rotation"),
            ),
            expected: "t(2,1,0) r(3,0,0) restricted(1,0)",
        },
        Case {
            name: "edge on a face",
            held: cube(),
            environment: table(),
            pose: Pose::from_parts(
                na::Translation3::new(0.0, 0.0, 2f64.sqrt()),
                na::UnitQuaternion::from_axis_angle(&na::Vector3::x_axis(), 45f64.to_radians()),
            ),
            expected: "t(2,1,0) r(2,1,0) restricted(1,1)",
        },
        Case {
            name: "face on a table",
            held: cube(),
            environment: table(),
            pose: at(0.0, 0.0, 1.0),
            expected: "t(2,1,0) r(1,2,0) restricted(1,2)",
        },
        Case {
            name: "floor and wall",
            held: cube(),
            environment: grid(
                &[-5.0, -1.0, 5.0],
                &[-5.0, 5.0],
                &[-1.0, 0.0, 5.0],
                |i, _, k| k == 0 || i == 0,
            ),
            pose: at(0.0, 0.0, 1.0),
            expected: "t(1,2,0) r(0,3,0) restricted(2,3)",
        },
        Case {
            name: "three-face corner",
            held: cube(),
            environment: grid(
                &[-5.0, -1.0, 5.0],
                &[-5.0, -1.0, 5.0],
                &[-1.0, 0.0, 5.0],
                |i, j, k| k == 0 || i == 0 || j == 0,
            ),
            pose: at(0.0, 0.0, 1.0),
            expected: "t(0,3,0) r(0,3,0) restricted(3,3)",
        },
        Case {
            name: "between two parallel walls",
            held: cube(),
            environment: grid(&WIDE, &[-5.0, 5.0], &[-10.0, -5.0, 5.0], |i, _, k| {
                k == 0 || i != 1
            }),
            pose: at(0.0, 0.0, 1.0),
            expected: "t(2,0,1) r(1,0,2) restricted(1,2)",
        },
        Case {
            name: "slot with bottom",
            held: cube(),
            environment: grid(&WIDE, &[-5.0, 5.0], &[-10.0, -5.0, 5.0], |i, _, k| {
                k == 0 || i != 1
            }),
            pose: at(0.0, 0.0, -4.0),
            expected: "t(1,1,1) r(0,1,2) restricted(2,3)",
        },
        Case {
            name: "slot with bottom and end wall",
            held: cube(),
            environment: grid(&WIDE, &[-5.0, -1.0, 5.0], &[-10.0, -5.0, 5.0], |i, j, k| {
                k == 0 || i != 1 || j == 0
            }),
            pose: at(0.0, 0.0, -4.0),
            expected: "t(0,2,1) r(0,1,2) restricted(3,3)",
        },
        Case {
            name: "square peg in a through hole (a plate whose faces have a hole)",
            held: shapes::cuboid([-1.0, -1.0, -3.0], [1.0, 1.0, 3.0]),
            environment: grid(&WIDE, &WIDE, &[0.0, 1.0], |i, j, _| !(i == 1 && j == 1)),
            pose: at(0.0, 0.0, 0.5),
            expected: "t(1,0,2) r(0,0,3) restricted(2,3)",
        },
        Case {
            name: "square peg in a blind hole, at the bottom",
            held: shapes::cuboid([-1.0, -1.0, 0.0], [1.0, 1.0, 6.0]),
            environment: grid(&WIDE, &WIDE, &[-2.0, 0.0, 3.0], |i, j, k| {
                k == 0 || !(i == 1 && j == 1)
            }),
            pose: at(0.0, 0.0, 0.0),
            expected: "t(0,1,2) r(0,0,3) restricted(3,3)",
        },
        Case {
            name: "fully enclosed",
            held: cube(),
            // A solid block with a cube-shaped cavity exactly around the held cube.
            environment: grid(&WIDE, &WIDE, &WIDE, |i, j, k| !(i == 1 && j == 1 && k == 1)),
            pose: at(0.0, 0.0, 0.0),
            expected: "t(0,0,3) r(0,0,3) restricted(3,3)",
        },
        Case {
            name: "cube tilted 20 degrees about y, wedged between two walls along two edges",
            held: cube(),
            environment: {
                // Walls at x = ±w, where w is the tilted cube's half-width.
                let w = 20f64.to_radians().cos() + 20f64.to_radians().sin();
                grid(
                    &[-5.0, -w, w, 5.0],
                    &[-5.0, 5.0],
                    &[-10.0, -5.0, 5.0],
                    |i, _, k| k == 0 || i != 1,
                )
            },
            pose: Pose::from_parts(
                na::Translation3::new(0.0, 0.0, 1.0),
                na::UnitQuaternion::from_axis_angle(&na::Vector3::y_axis(), 20f64.to_radians()),
            ),
            expected: "t(2,0,1) r(1,2,0) restricted(1,2)",
        },
    ]
}

fn indices(case: &Case, world: &Pose) -> DofIndices {
    let held = Polyhedron::from_mesh(&case.held).expect("held mesh");
    let moved = TriangleMesh {
        vertices: case
            .environment
            .vertices
            .iter()
            .map(|v| world * v)
            .collect(),
        triangles: case.environment.triangles.clone(),
    };
    let environment = Polyhedron::from_mesh(&moved).expect("environment mesh");
    let mut analyzer = Analyzer::new(held, environment, ContactSettings::new(0.01));
    analyzer
        .analyze(&(world * case.pose))
        .unwrap_or_else(|e| panic!("{}: {e}", case.name))
        .indices
}

#[test]
fn every_reference_configuration_has_its_indices() {
    let mut wrong = Vec::new();
    for case in cases() {
        let got = indices(&case, &Pose::identity()).to_string();
        if got != case.expected {
            wrong.push(format!(
                "{}: got {got}, expected {}",
                case.name, case.expected
            ));
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

#[test]
fn all_ten_translational_classes_are_reached() {
    let mut classes: Vec<[usize; 3]> = cases()
        .iter()
        .map(|case| {
            let t = indices(case, &Pose::identity()).translation;
            [t.maintaining, t.detaching, t.constraining]
        })
        .collect();
    classes.sort_unstable();
    classes.dedup();
    assert_eq!(classes.len(), 10, "classes reached: {classes:?}");
}

fn rigid_transform() -> impl Strategy<Value = Pose> {
    (
        prop::array::uniform3(-1000.0..1000.0f64),
        prop::array::uniform3(-std::f64::consts::PI..std::f64::consts::PI),
    )
        .prop_map(|(t, r)| {
            Pose::from_parts(
                na::Translation3::new(t[0], t[1], t[2]),
                na::UnitQuaternion::from_euler_angles(r[0], r[1], r[2]),
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn indices_do_not_depend_on_the_world_frame(world in rigid_transform()) {
        for case in cases() {
            let got = indices(&case, &world).to_string();
            prop_assert_eq!(&got, case.expected, "{}", case.name);
        }
    }
}

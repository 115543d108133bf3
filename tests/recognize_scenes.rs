//! Recognition on code-built scenes (geom::shapes): a box lowered onto a table and lifted off
//! (make_contact, depart), slid along the table and off its edge down its side (slide into the
//! singular edge-on-edge state, move, depart), and tipped from an edge down onto its face
//! (make_contact_rot).

use std::path::PathBuf;

use apo::analysis::{Analyzer, Scene};
use apo::contact::ContactSettings;
use apo::geom::{na, shapes, Polyhedron, Pose, TriangleMesh};
use apo::observe::{Demonstration, Frame, SceneObject, Units};
use apo::recognize::{recognize, DofTransition, Recognition, RecognizerSettings, Statement};

fn scene(held: TriangleMesh, environment: TriangleMesh, poses: &[Pose]) -> Scene {
    let tolerance = 0.5;
    let polyhedron = |mesh: &TriangleMesh| Polyhedron::from_mesh(mesh).expect("a closed solid");
    let analyzer = Analyzer::new(
        polyhedron(&held),
        polyhedron(&environment),
        ContactSettings::new(tolerance),
    );
    let object = |name: &str, mesh: TriangleMesh| SceneObject {
        name: name.to_string(),
        model: PathBuf::from(format!("{name}.obj")),
        mesh,
    };
    let frames = poses
        .iter()
        .enumerate()
        .map(|(i, pose)| Frame {
            number: i + 1,
            time: None,
            held_world: *pose,
            environment_world: Pose::identity(),
            held_in_environment: *pose,
        })
        .collect();
    Scene {
        demonstration: Demonstration {
            source: PathBuf::from("code-built"),
            units: Units::Millimetres,
            tolerance: Some(tolerance),
            friction: None,
            held: object("box", held),
            environment: object("table", environment),
            frames,
            compile: toml::Table::new(),
        },
        analyzer,
    }
}

fn at(x: f64, y: f64, z: f64) -> Pose {
    Pose::translation(x, y, z)
}

/// A 20 mm cube centred on its frame, and a 200 × 200 mm table whose top is z = 0.
fn cube() -> TriangleMesh {
    shapes::cuboid([-10.0, -10.0, -10.0], [10.0, 10.0, 10.0])
}

fn table() -> TriangleMesh {
    shapes::cuboid([-100.0, -100.0, -40.0], [100.0, 100.0, 0.0])
}

fn run(mut scene: Scene) -> Recognition {
    recognize(&mut scene, &RecognizerSettings::default()).expect("recognition succeeds")
}

#[test]
fn lowered_onto_the_table_and_lifted_off() {
    let mut poses: Vec<Pose> = [40.0, 34.0, 28.0, 22.0, 16.0]
        .iter()
        .map(|&z| at(0.0, 0.0, z))
        .collect();
    poses.extend([10.0, 10.0, 10.0].map(|z| at(0.0, 0.0, z)));
    poses.extend([16.0, 25.0, 35.0].map(|z| at(0.0, 0.0, z)));
    let r = run(scene(cube(), table(), &poses));
    assert_eq!(r.statements(), [Statement::MakeContact, Statement::Depart]);
    assert_eq!(r.transitions[0].frame, 6);
    assert_eq!(r.transitions[1].frame, 9);
    assert_eq!(
        [r.transitions[0].translation, r.transitions[0].rotation],
        [DofTransition::MaintainingToDetaching; 2]
    );
    let down = r.transitions[0].parameters.direction.expect("a direction");
    assert!(down.z < -0.999, "{down:?}");
    // Face on face: t(2,1,0) r(1,2,0).
    assert_eq!(
        r.states[1].indices.to_string(),
        "t(2,1,0) r(1,2,0) restricted(1,2)"
    );
    assert!(r.merged.is_empty());
}

#[test]
fn slid_off_the_table_edge_and_down_its_side() {
    let mut poses: Vec<Pose> = [40.0, 25.0].map(|z| at(0.0, 0.0, z)).to_vec();
    // Sliding along +x: the contact region shrinks as the cube overhangs the edge, the cone
    // does not change.
    poses.extend((0..=10).map(|i| at(10.0 * i as f64, 0.0, 10.0)));
    // Past the edge, its face slides down the table's side.
    poses.extend([5.0, 0.0, -5.0, -10.0, -15.0].map(|z| at(110.0, 0.0, z)));
    // And away.
    poses.extend([120.0, 135.0].map(|x| at(x, 0.0, -15.0)));
    let r = run(scene(cube(), table(), &poses));
    assert_eq!(
        r.statements(),
        [
            Statement::MakeContact,
            Statement::Slide,
            Statement::Move,
            Statement::Depart
        ],
        "{:#}",
        r.report_json()
    );
    let inserted: Vec<_> = r.states.iter().filter(|s| s.inserted).collect();
    assert_eq!(inserted.len(), 1);
    // The singular state: the cube's bottom edge on the table's edge.
    let singular = inserted[0];
    assert!(!singular.contacts.groups.is_empty());
    let p = singular.pose.translation.vector;
    assert!(
        (p - na::Vector3::new(110.0, p.y, 10.0)).norm() < 1e-6,
        "{p:?}"
    );
    let slide = r.transitions[1].parameters.direction.expect("a direction");
    assert!(slide.x > 0.999, "{slide:?}");
    let down = r.transitions[2].parameters.direction.expect("a direction");
    assert!(down.z < -0.99, "{down:?}");
    // The shrinking contact region is one state: frames 3..=13.
    assert_eq!(r.states[1].frames, Some([3, 13]));
}

#[test]
fn tipped_from_an_edge_down_onto_its_face() {
    // A box whose bottom edge along y passes through its frame origin, tilted about that edge.
    let held = shapes::cuboid([0.0, -10.0, 0.0], [20.0, 10.0, 20.0]);
    let tilted = |degrees: f64, z: f64| {
        Pose::from_parts(
            na::Translation3::new(0.0, 0.0, z),
            na::UnitQuaternion::from_axis_angle(&na::Vector3::y_axis(), -degrees.to_radians()),
        )
    };
    let mut poses = vec![tilted(20.0, 30.0), tilted(20.0, 15.0)];
    poses.extend([20.0, 15.0, 10.0, 5.0].map(|a| tilted(a, 0.0)));
    poses.extend([0.0, 0.0, 0.0].map(|a| tilted(a, 0.0)));
    let r = run(scene(held, table(), &poses));
    assert_eq!(
        r.statements(),
        [Statement::MakeContact, Statement::MakeContactRot],
        "{:#}",
        r.report_json()
    );
    let tip = &r.transitions[1];
    assert_eq!(
        [tip.translation, tip.rotation],
        [
            DofTransition::Unchanged,
            DofTransition::MaintainingToDetaching
        ]
    );
    let axis = tip.parameters.rotation_axis.expect("an axis");
    assert!(axis.y.abs() > 0.999, "{axis:?}");
    // It turns about the edge it rests on.
    let centre = tip.parameters.rotation_centre.expect("a centre");
    assert!(centre.x.abs() < 1e-6 && centre.z.abs() < 1e-6, "{centre:?}");
}

#[test]
fn frames_analysed_in_runs_on_threads_are_analysed_as_one_after_another() {
    // A box tipping on the table and sliding, 6 000 poses: split into runs, the analysis
    // must give each frame what the frames in order give it, the DOF indices of a relation
    // included (taken at the relation's first frame in the whole sequence, not in a core's run).
    let polyhedron = |mesh: &TriangleMesh| Polyhedron::from_mesh(mesh).expect("a closed solid");
    let analyzer = Analyzer::new(
        polyhedron(&cube()),
        polyhedron(&table()),
        ContactSettings::new(0.5),
    );
    let poses: Vec<Pose> = (0..6000)
        .map(|i| {
            let t = i as f64 / 6000.0;
            let tilt = 0.2 * (t * 37.0).sin().max(0.0);
            let rotation = na::UnitQuaternion::from_scaled_axis(na::Vector3::new(0.0, tilt, 0.0));
            let lowest = rotation * na::Vector3::new(10.0, 0.0, -10.0);
            let height = -lowest
                .z
                .min((rotation * na::Vector3::new(-10.0, 0.0, -10.0)).z)
                + 0.8
                + (t * 91.0).sin();
            Pose::from_parts(na::Translation3::new(50.0 * t, 0.0, height), rotation)
        })
        .collect();
    let mut in_order = analyzer.clone();
    let one_after_another: Vec<_> = poses
        .iter()
        .map(|pose| in_order.analyze(pose).expect("analysis"))
        .collect();
    // Three threads whatever this machine's cores, so that the split is tested everywhere.
    let mut split = analyzer;
    let all = split
        .analyze_on_threads(&poses, 3, &mut |_| {})
        .expect("analysis");
    assert!(split
        .analyze_all(&[], &mut |_| {})
        .expect("none")
        .is_empty());
    assert_eq!(all.len(), poses.len());
    let relations: std::collections::HashSet<_> =
        all.iter().map(|a| a.contacts.relation()).collect();
    assert!(relations.len() >= 3, "{} relations", relations.len());
    for (index, (split, in_order)) in all.iter().zip(&one_after_another).enumerate() {
        assert_eq!(split, in_order, "frame {index}");
    }
}

//! Loading valid demonstrations: scenes with plain and Motive trajectories, fixed poses, APO pose
//! lists (the hand-written fixture and the real recording), with the poses worked out by hand.

use std::f64::consts::FRAC_PI_2;
use std::path::{Path, PathBuf};

use apo::geom::{na, Pose};
use apo::observe::{load, Demonstration, Units};

fn fixture(name: &str) -> PathBuf {
    Path::new("tests/fixtures/observe").join(name)
}

fn load_fixture(name: &str) -> Demonstration {
    load(&fixture(name)).unwrap_or_else(|error| panic!("{name}: {error:?}"))
}

fn rotation_z(degrees: f64) -> na::UnitQuaternion<f64> {
    na::UnitQuaternion::from_axis_angle(&na::Vector3::z_axis(), degrees.to_radians())
}

fn rotation_y(degrees: f64) -> na::UnitQuaternion<f64> {
    na::UnitQuaternion::from_axis_angle(&na::Vector3::y_axis(), degrees.to_radians())
}

/// Position within `tolerance`, rotation within 1e-6 rad.
fn assert_pose(
    actual: &Pose,
    translation: [f64; 3],
    rotation: na::UnitQuaternion<f64>,
    tolerance: f64,
) {
    let expected = na::Vector3::from(translation);
    assert!(
        (actual.translation.vector - expected).norm() <= tolerance,
        "translation {:?} != {expected:?}",
        actual.translation.vector
    );
    assert!(
        actual.rotation.angle_to(&rotation) <= 1e-6,
        "rotation {:?} != {rotation:?}",
        actual.rotation
    );
}

#[test]
fn scene_with_a_trajectory_and_a_fixed_environment() {
    let demonstration = load_fixture("fixed_environment.toml");
    assert_eq!(demonstration.source, fixture("fixed_environment.toml"));
    assert_eq!(demonstration.units, Units::Millimetres);
    assert_eq!(demonstration.tolerance, Some(0.5));
    assert_eq!(demonstration.held.name, "cube");
    assert_eq!(demonstration.held.model, fixture("cube.obj"));
    assert_eq!(demonstration.held.mesh.triangles.len(), 12);
    assert_eq!(demonstration.environment.name, "block");
    assert_eq!(demonstration.environment.model, fixture("block.stl"));
    assert_eq!(demonstration.environment.mesh.triangles.len(), 12);

    let frames = &demonstration.frames;
    assert_eq!(
        frames.iter().map(|f| f.number).collect::<Vec<_>>(),
        [1, 2, 3]
    );
    assert_eq!(
        frames.iter().map(|f| f.time).collect::<Vec<_>>(),
        [Some(0.0), Some(0.5), Some(1.0)]
    );
    // The block sits at (10, 0, 0) turned 90° about z: world (a, b, c) relative to its origin
    // is (b, -a, c) in its frame.
    for frame in frames {
        assert_pose(
            &frame.environment_world,
            [10.0, 0.0, 0.0],
            rotation_z(90.0),
            1e-12,
        );
    }
    assert_pose(
        &frames[0].held_world,
        [10.0, 5.0, 0.0],
        rotation_z(0.0),
        1e-12,
    );
    assert_pose(
        &frames[0].held_in_environment,
        [5.0, 0.0, 0.0],
        rotation_z(-90.0),
        1e-6,
    );
    assert_pose(
        &frames[1].held_in_environment,
        [6.0, 0.0, 0.0],
        rotation_z(-45.0),
        1e-6,
    );
    // Row 3's quaternion (0, 0, 0, 1.005) is within 1% of unit and normalised.
    assert_pose(
        &frames[2].held_world,
        [12.0, 5.0, 1.0],
        rotation_z(0.0),
        1e-12,
    );
    assert!((frames[2].held_world.rotation.quaternion().norm() - 1.0).abs() < 1e-15);
    assert_pose(
        &frames[2].held_in_environment,
        [5.0, -2.0, 1.0],
        rotation_z(-90.0),
        1e-6,
    );

    // The [compile] table is kept as written.
    let compile = &demonstration.compile;
    assert_eq!(compile["min_state_frames"].as_integer(), Some(2));
    assert_eq!(compile["thresholds"]["force"].as_float(), Some(5.0));
}

#[test]
fn scene_with_two_trajectories() {
    let demonstration = load_fixture("moving_environment.toml");
    assert_eq!(demonstration.units, Units::Metres);
    assert_eq!(demonstration.tolerance, None);
    assert!(demonstration.compile.is_empty());
    let frames = &demonstration.frames;
    assert_eq!(frames.len(), 3);
    // The block moves along x by 0, 1, 2 without turning.
    assert_pose(
        &frames[0].held_in_environment,
        [10.0, 5.0, 0.0],
        rotation_z(0.0),
        1e-12,
    );
    assert_pose(
        &frames[1].held_in_environment,
        [9.0, 6.0, 0.0],
        rotation_z(45.0),
        1e-6,
    );
    assert_pose(
        &frames[2].held_in_environment,
        [10.0, 5.0, 1.0],
        rotation_z(0.0),
        1e-12,
    );
    assert_eq!(frames[1].time, Some(0.5));
}

#[test]
fn scene_with_fixed_poses_only_is_one_frame() {
    let demonstration = load_fixture("static.toml");
    assert_eq!(demonstration.frames.len(), 1);
    let frame = &demonstration.frames[0];
    assert_eq!((frame.number, frame.time), (1, None));
    assert_pose(
        &frame.held_in_environment,
        [1.0, 2.0, 3.0],
        rotation_z(0.0),
        1e-12,
    );
}

#[test]
fn scene_from_a_motive_export_converts_metres_and_skips_occluded_frames() {
    let demonstration = load_fixture("motive.toml");
    assert_eq!(demonstration.held.name, "peg");
    assert_eq!(demonstration.environment.name, "fixture");
    let frames = &demonstration.frames;
    // Row 3 has the peg occluded: frames keep their row numbers.
    assert_eq!(
        frames.iter().map(|f| f.number).collect::<Vec<_>>(),
        [1, 2, 4]
    );
    assert_eq!(
        frames.iter().map(|f| f.time).collect::<Vec<_>>(),
        [Some(0.0), Some(0.008333), Some(0.025)]
    );
    // The fixture is at (200, 0, 100) mm turned 90° about y: world (a, b, c) relative to it is
    // (-c, b, a) in its frame.
    for frame in frames {
        assert_pose(
            &frame.environment_world,
            [200.0, 0.0, 100.0],
            rotation_y(90.0),
            1e-9,
        );
    }
    assert_pose(
        &frames[0].held_world,
        [210.0, 50.0, 100.0],
        rotation_y(0.0),
        1e-9,
    );
    assert_pose(
        &frames[0].held_in_environment,
        [0.0, 50.0, 10.0],
        rotation_y(-90.0),
        1e-4,
    );
    assert_pose(
        &frames[1].held_in_environment,
        [0.0, 40.0, 10.0],
        rotation_y(-90.0),
        1e-4,
    );
    assert_pose(
        &frames[2].held_in_environment,
        [5.0, 30.0, 0.0],
        rotation_y(0.0),
        1e-4,
    );
}

#[test]
fn pose_list_fixture_with_axis_angle_rotations() {
    let demonstration = load_fixture("cubes.pose.list");
    assert_eq!(demonstration.units, Units::Millimetres);
    assert_eq!(demonstration.tolerance, None);
    assert_eq!(demonstration.held.name, "cube");
    assert_eq!(demonstration.held.model, fixture("cube.obj"));
    assert_eq!(demonstration.environment.name, "block");
    assert_eq!(demonstration.environment.model, fixture("block.stl"));
    let frames = &demonstration.frames;
    assert_eq!(
        frames
            .iter()
            .map(|f| (f.number, f.time))
            .collect::<Vec<_>>(),
        [(1, None), (2, None)]
    );
    // Scene 1: the axis (0, 0, 2) is normalised; the block turns 90° about z.
    let quarter = na::UnitQuaternion::from_axis_angle(&na::Vector3::z_axis(), FRAC_PI_2);
    assert_pose(
        &frames[0].environment_world,
        [10.0, 0.0, 0.0],
        quarter,
        1e-12,
    );
    assert_pose(
        &frames[0].held_in_environment,
        [5.0, 0.0, 0.0],
        quarter.inverse(),
        1e-12,
    );
    // Scene 2: a zero axis with a zero angle is no rotation.
    assert_pose(
        &frames[1].held_in_environment,
        [0.0, 0.0, 0.0],
        rotation_z(0.0),
        0.0,
    );
}

#[test]
fn real_pose_list_loads_with_the_peg_seated_at_the_end() {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/apo-viewer/peg_in_hole.pose.list"
    ));
    let demonstration = load(path).expect("the real pose list loads");
    assert_eq!(demonstration.held.name, "peg");
    assert_eq!(demonstration.environment.name, "hole");
    assert_eq!(demonstration.units, Units::Millimetres);
    assert_eq!(demonstration.frames.len(), 41);
    assert_eq!(
        demonstration
            .frames
            .iter()
            .map(|f| f.number)
            .collect::<Vec<_>>(),
        (1..=41).collect::<Vec<_>>()
    );
    assert_eq!(demonstration.held.mesh.triangles.len(), 28);
    assert_eq!(demonstration.environment.mesh.triangles.len(), 44);

    // Scene 1's first line: "2 -27.240726 999.618286 1429.929565  -0.049679 0.001101 0.998765 3.140531".
    let first = &demonstration.frames[0];
    let axis = na::Unit::new_normalize(na::Vector3::new(-0.049679, 0.001101, 0.998765));
    assert_pose(
        &first.held_world,
        [-27.240726, 999.618286, 1429.929565],
        na::UnitQuaternion::from_axis_angle(&axis, 3.140531),
        1e-9,
    );

    // Scenes 38-41: seated at the bottom of the slot. The stem's bottom (y = -35 in the peg frame)
    // rests on the slot floor (y = -35 in the hole frame), so the peg origin is near the hole
    // origin and the peg is upright (no turn about z).
    for frame in &demonstration.frames[37..] {
        let relative = frame.held_in_environment;
        let origin = relative.translation.vector;
        assert!(
            origin.y.abs() < 3.0,
            "scene {}: y = {}",
            frame.number,
            origin.y
        );
        assert!(
            origin.x.abs() < 3.0,
            "scene {}: x = {}",
            frame.number,
            origin.x
        );
        let stem_bottom = relative * na::Point3::new(0.0, -35.0, 0.0);
        assert!(
            (stem_bottom.y + 35.0).abs() < 3.0,
            "scene {}: {stem_bottom:?}",
            frame.number
        );
        let (_, _, about_z) = relative.rotation.euler_angles();
        assert!(
            about_z.to_degrees().abs() < 5.0,
            "scene {}: {about_z}",
            frame.number
        );
    }
    // Scene 1: free, well to the right of the hole (x ≈ 134 mm), upright within a degree.
    let start = demonstration.frames[0]
        .held_in_environment
        .translation
        .vector;
    assert!(
        (start.x - 134.0).abs() < 1.0 && (start.y + 18.6).abs() < 1.0,
        "{start:?}"
    );
    // Scenes 14-19: tilted about -45° about z on the tower top.
    for frame in &demonstration.frames[13..19] {
        let (_, _, about_z) = frame.held_in_environment.rotation.euler_angles();
        assert!(
            (about_z.to_degrees() + 47.0).abs() < 3.0,
            "scene {}: {about_z}",
            frame.number
        );
    }
}

#[test]
fn unknown_demonstration_kind_is_rejected() {
    let error = load(&fixture("cube.obj")).expect_err("not a demonstration");
    assert!(matches!(
        error,
        apo::observe::ObserveError::UnknownKind { .. }
    ));
}

//! Robustness of recognition on the real recording: every scene repeated with fresh noise on the
//! relative pose (seeded), and the whole world moved by a rigid transform, give the same seven
//! statements at the same scenes.

use std::path::PathBuf;

use apo::analysis::Scene;
use apo::geom::{na, Pose};
use apo::observe::Frame;
use apo::recognize::{recognize, RecognizerSettings, Statement};
use apo::synth::Gaussian;

fn recording() -> Scene {
    let path = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/apo-viewer/peg_in_hole.pose.list"
    ));
    Scene::load(&path, Some(3.0)).expect("recording loads")
}

/// A random rigid transform: rotation about a random axis by up to π, translation up to ~a metre.
fn rigid(noise: &mut Gaussian) -> Pose {
    let axis = noise.vector(1.0);
    let angle = (noise.next().abs() * 1.5).min(std::f64::consts::PI);
    Pose::from_parts(
        na::Translation3::from(noise.vector(500.0)),
        na::UnitQuaternion::from_scaled_axis(axis.normalize() * angle),
    )
}

/// A frame with the given relative pose, the environment where the original one was.
fn frame(original: &Frame, number: usize, time: f64, relative: Pose) -> Frame {
    Frame {
        number,
        time: Some(time),
        held_world: original.environment_world * relative,
        environment_world: original.environment_world,
        held_in_environment: relative,
    }
}

/// Each scene `repeats` times, one scene per `period` seconds, with Gaussian noise of
/// `millimetres` and `degrees` on the relative pose (translation, and rotation about the held
/// frame's origin).
fn repeated(
    scene: &mut Scene,
    repeats: usize,
    period: f64,
    millimetres: f64,
    degrees: f64,
    seed: u64,
) {
    let mut noise = Gaussian::new(seed);
    let original = std::mem::take(&mut scene.demonstration.frames);
    for (s, f) in original.iter().enumerate() {
        for j in 0..repeats {
            let shift = na::Translation3::from(noise.vector(millimetres));
            let turn = na::UnitQuaternion::from_scaled_axis(noise.vector(degrees.to_radians()));
            let relative = shift * f.held_in_environment * turn;
            let index = s * repeats + j;
            let time = period * index as f64 / repeats as f64;
            scene
                .demonstration
                .frames
                .push(frame(f, index + 1, time, relative));
        }
    }
}

/// Both world poses moved by one rigid transform; the relative pose recomputed from them.
fn moved_world(scene: &mut Scene, transform: &Pose) {
    for f in &mut scene.demonstration.frames {
        f.held_world = transform * f.held_world;
        f.environment_world = transform * f.environment_world;
        f.held_in_environment = f.environment_world.inverse() * f.held_world;
    }
}

const STATEMENTS: [Statement; 7] = [
    Statement::MakeContact,
    Statement::Slide,
    Statement::Move,
    Statement::MakeContact,
    Statement::SlideRot,
    Statement::MovePrecise,
    Statement::MakeContact,
];
/// The first scene of each statement's target state (docs/recognition.md).
const SCENES: [usize; 7] = [13, 20, 20, 23, 33, 33, 38];

/// Recognises and checks the statements, and that each lands within a scene of the design's.
fn check(scene: &mut Scene, repeats: usize) {
    let r = recognize(scene, &RecognizerSettings::default()).expect("recognition succeeds");
    assert_eq!(r.statements(), STATEMENTS.to_vec(), "{:#}", r.report_json());
    assert_eq!(r.states.iter().filter(|s| s.inserted).count(), 2);
    for (t, scene_number) in r.transitions.iter().zip(SCENES) {
        let scene_of_frame = (t.frame - 1) / repeats + 1;
        assert!(
            scene_of_frame.abs_diff(scene_number) <= 1,
            "{:?} at frame {} (scene {scene_of_frame}), expected scene {scene_number}",
            t.statement,
            t.frame
        );
    }
}

/// With scenes 60 ms apart, a one-scene flicker is shorter than the default 0.1 s persistence and a
/// two-scene state is not.
const PERIOD: f64 = 0.06;

#[test]
fn repeated_noisy_scenes_give_the_same_statements() {
    for seed in [1, 2, 3] {
        let mut scene = recording();
        repeated(&mut scene, 4, PERIOD, 0.3, 0.3, seed);
        check(&mut scene, 4);
    }
}

#[test]
fn a_moved_world_gives_the_same_statements() {
    for seed in [11, 12] {
        let mut scene = recording();
        let transform = rigid(&mut Gaussian::new(seed));
        moved_world(&mut scene, &transform);
        check(&mut scene, 1);
    }
}

#[test]
fn a_moved_world_with_repeated_noisy_scenes_gives_the_same_statements() {
    let mut scene = recording();
    repeated(&mut scene, 3, PERIOD, 0.3, 0.3, 21);
    moved_world(&mut scene, &rigid(&mut Gaussian::new(22)));
    check(&mut scene, 3);
}

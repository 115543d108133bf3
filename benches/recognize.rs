//! Recognition throughput (frames/s) on long streams of the real recording, recognised end to
//! end (analysis of every frame, contacts chosen with their neighbours in time, segmentation,
//! singular states, classification):
//!
//! - its relative poses interpolated (screw motion between consecutive scenes) to 100 000 frames
//!   at 360 Hz, with 0.05 mm / 0.05° Gaussian noise, at 3 mm;
//! - dense: every scene held for 2 500 frames with fresh 0.05 mm / 0.03° noise on both parts
//!   (102 500 frames, no times, as the dense pose list `apo compile` reads; the stream of
//!   `tests/recording_variants.rs` holds 300), at the tolerance estimated from its penetrations.
//!   It is checked to give the paper's seven statements before it is timed.

use std::path::PathBuf;
use std::time::Duration;

use apo::analysis::Scene;
use apo::geom::{na, Pose};
use apo::observe::Frame;
use apo::recognize::{recognize, RecognizerSettings};
use apo::synth::Gaussian;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

const FRAMES: usize = 100_000;
const RATE: f64 = 360.0;

fn long_stream() -> Scene {
    let path = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/apo-viewer/peg_in_hole.pose.list"
    ));
    let mut scene = Scene::load(&path, Some(3.0)).expect("the recording loads");
    let scenes: Vec<Pose> = scene
        .demonstration
        .frames
        .iter()
        .map(|f| f.held_in_environment)
        .collect();
    let environment = scene.demonstration.frames[0].environment_world;
    let mut noise = Gaussian::new(7);
    let segments = (scenes.len() - 1) as f64;
    scene.demonstration.frames = (0..FRAMES)
        .map(|i| {
            let s = i as f64 / (FRAMES - 1) as f64 * segments;
            let k = (s.floor() as usize).min(scenes.len() - 2);
            let pose = scenes[k].lerp_slerp(&scenes[k + 1], s - k as f64);
            let relative = na::Translation3::from(noise.vector(0.05))
                * pose
                * na::UnitQuaternion::from_scaled_axis(noise.vector(0.05f64.to_radians()));
            Frame {
                number: i + 1,
                time: Some(i as f64 / RATE),
                held_world: environment * relative,
                environment_world: environment,
                held_in_environment: relative,
            }
        })
        .collect();
    scene
}

const HOLD: usize = 2_500;

/// The dense held-scene stream, with the tolerance estimated as `apo compile` estimates it.
fn dense_stream() -> Scene {
    let path = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/apo-viewer/peg_in_hole.pose.list"
    ));
    let mut demonstration = apo::observe::load(&path).expect("the recording loads");
    let mut random = Gaussian::new(11);
    let mut frames = Vec::with_capacity(HOLD * demonstration.frames.len());
    for scene in &demonstration.frames {
        for _ in 0..HOLD {
            let held_world = random.pose(&scene.held_world, 0.05, 0.03);
            let environment_world = random.pose(&scene.environment_world, 0.05, 0.03);
            frames.push(Frame {
                number: frames.len() + 1,
                time: None,
                held_world,
                environment_world,
                held_in_environment: environment_world.inverse() * held_world,
            });
        }
    }
    demonstration.frames = frames;
    Scene::from_demonstration(demonstration, None)
        .expect("the stream loads")
        .0
}

fn bench(c: &mut Criterion) {
    let scene = long_stream();
    let settings = RecognizerSettings::default();
    let mut group = c.benchmark_group("recognize");
    group.throughput(Throughput::Elements(FRAMES as u64));
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(60));
    group.bench_function("real_recording_interpolated_100k_frames", |b| {
        b.iter(|| {
            // A fresh analyzer each time: its per-relation cache starts empty, as in `apo compile`.
            let mut scene = scene.clone();
            recognize(&mut scene, &settings).expect("recognition succeeds")
        })
    });
    group.finish();

    let scene = dense_stream();
    let frames = scene.demonstration.frames.len() as u64;
    let statements = recognize(&mut scene.clone(), &settings)
        .expect("recognition succeeds")
        .statements();
    let names: Vec<&str> = statements.iter().map(|s| s.as_str()).collect();
    assert_eq!(
        names.join(" "),
        "make_contact slide move make_contact slide_rot move_precise make_contact",
        "the paper's seven statements"
    );
    let mut group = c.benchmark_group("recognize");
    group.throughput(Throughput::Elements(frames));
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(60));
    group.bench_function("real_recording_dense_held_scenes_102500_frames", |b| {
        b.iter(|| recognize(&mut scene.clone(), &settings).expect("recognition succeeds"))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

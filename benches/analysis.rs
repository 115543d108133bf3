//! Per-frame analysis on the real recording (../shared/data/apo-viewer/): contacts within 3 mm,
//! pose correction, re-detection and DOF indices. `warm` cycles through all 41 scenes with the
//! per-relation index cache filled, as a long recording sees it; `cold` clears the cache for
//! every frame, so each one pays for its LPs; the two single scenes show the spread.

use std::hint::black_box;
use std::path::Path;

use apo::analysis::{Analyzer, Scene};
use apo::geom::Pose;
use criterion::{criterion_group, criterion_main, Criterion};

fn recording() -> (Analyzer, Vec<Pose>) {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/apo-viewer/peg_in_hole.pose.list"
    ));
    let scene = Scene::load(path, Some(3.0)).expect("the real recording loads");
    let poses = scene
        .demonstration
        .frames
        .iter()
        .map(|f| f.held_in_environment)
        .collect();
    (scene.analyzer, poses)
}

fn per_frame(c: &mut Criterion) {
    let (analyzer, poses) = recording();
    let mut group = c.benchmark_group("analysis per frame");

    let mut warm = analyzer.clone();
    for pose in &poses {
        warm.analyze(pose).expect("analysis");
    }
    let mut next = 0;
    group.bench_function("warm, cycling the 41 scenes", |b| {
        b.iter(|| {
            next = (next + 1) % poses.len();
            black_box(warm.analyze(&poses[next]).expect("analysis"))
        })
    });

    let mut next = 0;
    group.bench_function("cold, cycling the 41 scenes", |b| {
        b.iter(|| {
            next = (next + 1) % poses.len();
            let mut cold = analyzer.clone();
            black_box(cold.analyze(&poses[next]).expect("analysis"))
        })
    });

    for (scene, name) in [(5, "scene 5, free"), (40, "scene 40, seated, 20 contacts")] {
        let mut one = analyzer.clone();
        group.bench_function(format!("warm, {name}"), |b| {
            b.iter(|| black_box(one.analyze(&poses[scene - 1]).expect("analysis")))
        });
    }
    group.finish();
}

criterion_group!(benches, per_frame);
criterion_main!(benches);

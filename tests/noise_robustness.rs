//! The recognizer's target against tracking noise: on every shipped synthetic task the compiled
//! statement sequence is exactly the noise-free one for every seed up to 1 mm / 0.5°, at the
//! tolerance the task's scene declares and (not yet everywhere) at the one estimated from the
//! noisy recording.
//! (`cargo run --release --example noise_study` sweeps further; BENCHMARKS.md has the figures.)

use apo::recognize::{recognize, RecognizerSettings, Statement};
use apo::synth::{synthetic, Noise, EXAMPLES};

fn statements(name: &str, noise: Noise, seed: u64) -> Vec<Statement> {
    let demo = synthetic(name).expect("example");
    let mut scene = demo.scene(noise, seed).expect("scene");
    recognize(&mut scene, &RecognizerSettings::default())
        .expect("recognition")
        .statements()
}

#[test]
fn every_seed_is_right_up_to_one_millimetre_and_half_a_degree() {
    // Not the tight square peg: a 0.25 mm clearance cannot be told from contact through 1 mm
    // of noise (its own test is below; BENCHMARKS.md has its figures).
    for name in EXAMPLES
        .into_iter()
        .filter(|&name| name != "tight-square-peg")
    {
        let truth = statements(name, Noise::NONE, 0);
        assert!(truth.len() >= 3, "{name}: {truth:?}");
        for (mm, deg) in [(0.5, 0.25), (1.0, 0.5)] {
            for seed in 1..=10 {
                assert_eq!(
                    statements(name, Noise::new(mm, deg), seed),
                    truth,
                    "{name} at {mm} mm / {deg}°, seed {seed}"
                );
            }
        }
    }
}

#[test]
fn the_tight_square_peg_is_right_for_every_seed_at_its_trackers_noise() {
    // Its shipped recording's 0.03 mm / 0.03°, against a 0.1 mm tolerance and 0.25 mm of
    // clearance on each side.
    let truth = statements("tight-square-peg", Noise::NONE, 0);
    assert_eq!(truth.len(), 7, "{truth:?}");
    for seed in 1..=10 {
        assert_eq!(
            statements("tight-square-peg", Noise::new(0.03, 0.03), seed),
            truth,
            "seed {seed}"
        );
    }
}

/// The sequence with the tolerance estimated from the noisy recording itself (issue 13), and
/// the estimate.
fn statements_estimating(name: &str, noise: Noise, seed: u64) -> (Vec<Statement>, f64) {
    let demo = synthetic(name).expect("example");
    let (mut scene, choice) = demo.scene_estimating(noise, seed).expect("scene");
    let statements = recognize(&mut scene, &RecognizerSettings::default())
        .expect("recognition")
        .statements();
    (statements, choice.value)
}

#[test]
fn with_the_tolerance_estimated_from_the_recording_every_seed_is_right_up_to_one_millimetre() {
    // The square peg at 1 mm / 0.5° needs the jitter's bound: 1.5 × the deepest penetration
    // alone reached 4.4–4.8 mm for seeds 8 and 10, and its 5 mm walls came within it.
    let cases = [
        ("t-slot", [(0.5, 0.25), (1.0, 0.5)].as_slice()),
        ("box-corner", [(0.5, 0.25), (1.0, 0.5)].as_slice()),
        ("square-peg", [(0.5, 0.25), (1.0, 0.5)].as_slice()),
    ];
    for (name, levels) in cases {
        // The task's sequence: noise-free, at the tolerance its scene declares.
        let truth = statements(name, Noise::NONE, 0);
        for seed in 1..=10 {
            let mut tolerances = Vec::new();
            for &(mm, deg) in levels {
                let (got, tolerance) = statements_estimating(name, Noise::new(mm, deg), seed);
                assert_eq!(
                    got, truth,
                    "{name} at {mm} mm / {deg}°, seed {seed}, tolerance {tolerance}"
                );
                assert!(tolerance > mm, "{name} at {mm} mm: tolerance {tolerance}");
                tolerances.push(tolerance);
            }
            // The estimate grows with the noise.
            assert!(
                tolerances.windows(2).all(|w| w[1] > w[0]),
                "{name}, seed {seed}: {tolerances:?}"
            );
        }
    }
}

#[test]
fn a_dense_stream_is_right_from_one_to_three_millimetres_with_its_tolerance_estimated() {
    // At 360 Hz the deepest of thousands of noisy frames set the estimate past the square
    // peg's 5 mm clearance (0/20 at 1 mm); averaged over the frames within which the stream
    // shows noise rather than motion, it stays near its sparse value.
    for name in ["square-peg", "t-slot"] {
        let truth = statements(name, Noise::NONE, 0);
        let sparse = synthetic(name).expect("example");
        let duration = (sparse.truth.len() - 1) as f64 * sparse.period;
        let dense = sparse.resampled((duration * 360.0).round() as usize + 1);
        for (mm, deg) in [(1.0, 0.5), (3.0, 1.5)] {
            for seed in 1..=3 {
                let (mut scene, choice) = dense
                    .scene_estimating(Noise::new(mm, deg), seed)
                    .expect("scene");
                let got = recognize(&mut scene, &RecognizerSettings::default())
                    .expect("recognition")
                    .statements();
                assert_eq!(got, truth, "{name} at {mm} mm, seed {seed}: {choice:?}");
                assert!(choice.smoothing.window > 1, "{name} at {mm} mm: {choice:?}");
            }
        }
    }
}

#[test]
fn a_touch_the_motion_turns_back_from_is_a_state_however_brief() {
    // Without noise the estimate is its 0.1 mm floor, and the square peg's far bottom edge
    // meets the far wall in a single frame before the peg rises along it: shorter than the
    // persistence, but the motion turns back there, so it is the make_contact's target (it was
    // merged away as a pass-through, and the program lost its last four statements).
    let truth = statements("square-peg", Noise::NONE, 0);
    assert_eq!(truth.len(), 7, "{truth:?}");
    let (got, tolerance) = statements_estimating("square-peg", Noise::NONE, 0);
    // The floor, in the example's millimetres.
    let floor = apo::analysis::MINIMUM_TOLERANCE * 1e3;
    assert_eq!((got, tolerance), (truth.clone(), floor));
    for seed in 1..=5 {
        let (got, tolerance) = statements_estimating("square-peg", Noise::new(0.05, 0.025), seed);
        assert_eq!(got, truth, "seed {seed}, tolerance {tolerance}");
    }
    // The same motion as a 360 Hz stream: the touch lasts some ten frames of the persistence's 36.
    let demo = synthetic("square-peg").expect("example");
    let duration = (demo.truth.len() - 1) as f64 * demo.period;
    let dense = demo.resampled((duration * 360.0).round() as usize + 1);
    let (mut scene, _) = dense.scene_estimating(Noise::NONE, 0).expect("scene");
    let recognition = recognize(&mut scene, &RecognizerSettings::default()).expect("recognition");
    assert_eq!(recognition.statements(), truth);
}

#[test]
fn heavy_noise_does_break_recognition() {
    // The study's far end: at 3 mm / 1.5° (the size of the contact tolerance) most seeds fail,
    // so the test above is not passing for want of noise.
    let truth = statements("t-slot", Noise::NONE, 0);
    let wrong = (1..=10)
        .filter(|&seed| statements("t-slot", Noise::new(3.0, 1.5), seed) != truth)
        .count();
    assert!(wrong >= 5, "only {wrong} of 10 seeds went wrong");
}

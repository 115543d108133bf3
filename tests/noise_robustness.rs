//! The recognizer's target against tracking noise (issue 4): on every shipped synthetic task the
//! compiled statement sequence is exactly the noise-free one for every seed up to 1 mm / 0.5°.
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
    for name in EXAMPLES {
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
fn heavy_noise_does_break_recognition() {
    // The study's far end: at 3 mm / 1.5° (the size of the contact tolerance) most seeds fail,
    // so the test above is not passing for want of noise.
    let truth = statements("t-slot", Noise::NONE, 0);
    let wrong = (1..=10)
        .filter(|&seed| statements("t-slot", Noise::new(3.0, 1.5), seed) != truth)
        .count();
    assert!(wrong >= 5, "only {wrong} of 10 seeds went wrong");
}

//! The recognizer against tracking noise: for each shipped synthetic task and noise level, the
//! share of seeds whose compiled statement sequence is exactly the noise-free one, at the
//! scene's tolerance, then with the tolerance estimated from each recording, sparse as shipped
//! and as the same motion at 360 Hz. Prints markdown tables and writes
//! `docs/noise-robustness.svg` (the first table).
//!
//! `cargo run --release --example noise_study [SEEDS]` (default 20 seeds).

use apo::recognize::{recognize, RecognizerSettings, Statement};
use apo::synth::{synthetic, Noise, EXAMPLES};
use plotters::prelude::*;

const LEVELS: [(f64, f64); 10] = [
    (0.0, 0.0),
    // The tight square peg's range: its clearance is 0.25 mm, its tolerance 0.1 mm.
    (0.05, 0.025),
    (0.1, 0.05),
    (0.25, 0.125),
    (0.5, 0.25),
    (0.75, 0.375),
    (1.0, 0.5),
    (1.5, 0.75),
    (2.0, 1.0),
    (3.0, 1.5),
];

/// The sequence with the tolerance estimated from the noisy recording itself, and the estimate.
/// The same motion sampled at this rate (a tracker's dense stream), in Hz.
const DENSE_RATE: f64 = 360.0;

fn estimating(name: &str, noise: Noise, seed: u64, dense: bool) -> Option<(Vec<Statement>, f64)> {
    let mut demo = synthetic(name)?;
    if dense {
        let duration = (demo.truth.len() - 1) as f64 * demo.period;
        demo = demo.resampled((duration * DENSE_RATE).round() as usize + 1);
    }
    let (mut scene, choice) = demo.scene_estimating(noise, seed).ok()?;
    let recognition = recognize(&mut scene, &RecognizerSettings::default()).ok()?;
    Some((recognition.statements(), choice.value))
}

fn statements(name: &str, noise: Noise, seed: u64) -> Option<Vec<Statement>> {
    let demo = synthetic(name)?;
    let mut scene = demo.scene(noise, seed).ok()?;
    let recognition = recognize(&mut scene, &RecognizerSettings::default()).ok()?;
    Some(recognition.statements())
}

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let mut rows: Vec<(String, Vec<f64>)> = Vec::new();
    println!("| σ position / angle | {} |", EXAMPLES.join(" | "));
    println!("|---|{}", "---|".repeat(EXAMPLES.len()));
    let mut rates = vec![Vec::new(); EXAMPLES.len()];
    for (mm, deg) in LEVELS {
        let mut cells = Vec::new();
        for (e, name) in EXAMPLES.iter().enumerate() {
            let truth = statements(name, Noise::NONE, 0).expect("noise-free recognition");
            let right = (0..seeds)
                .filter(|&seed| {
                    statements(name, Noise::new(mm, deg), seed + 1).as_ref() == Some(&truth)
                })
                .count();
            let rate = right as f64 / seeds as f64;
            rates[e].push(rate);
            cells.push(format!("{right}/{seeds}"));
        }
        println!("| {mm} mm / {deg}° | {} |", cells.join(" | "));
        rows.push((format!("{mm}"), vec![]));
    }

    for dense in [false, true] {
        estimated_table(seeds, dense);
    }

    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/docs/noise-robustness.svg");
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 400)).into_drawing_area();
        root.fill(&WHITE).expect("fill");
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("Exactly right statement sequences ({seeds} seeds per point)"),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0f64..3.1f64, 0f64..1.05f64)
            .expect("chart");
        chart
            .configure_mesh()
            .x_desc("position noise σ (mm); angle σ = half of it in degrees")
            .y_desc("rate")
            .draw()
            .expect("mesh");
        for (e, name) in EXAMPLES.iter().enumerate() {
            let colour = Palette99::pick(e).to_rgba();
            let points: Vec<(f64, f64)> = LEVELS
                .iter()
                .zip(&rates[e])
                .map(|((mm, _), r)| (*mm, *r))
                .collect();
            chart
                .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))
                .expect("line")
                .label(*name)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 16, y)], colour.stroke_width(2))
                });
            chart
                .draw_series(points.iter().map(|p| Circle::new(*p, 4, colour.filled())))
                .expect("points");
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerLeft)
            .border_style(BLACK)
            .background_style(WHITE)
            .draw()
            .expect("legend");
        root.present().expect("present");
    }
    std::fs::write(path, svg).expect("write the plot");
    println!("\nplot: {path}");
}

/// The share of seeds right with the tolerance estimated from each noisy recording, sparse (as
/// shipped) or `dense` (the same motion at 360 Hz, fresh noise on every frame).
fn estimated_table(seeds: u64, dense: bool) {
    let kind = if dense {
        "the same motions as 360 Hz streams"
    } else {
        "the recordings as shipped"
    };
    println!(
        "\nWith the tolerance estimated from each noisy recording, {kind} (median estimate in mm):\n"
    );
    println!("| σ position / angle | {} |", EXAMPLES.join(" | "));
    println!("|---|{}", "---|".repeat(EXAMPLES.len()));
    for (mm, deg) in LEVELS {
        let mut cells = Vec::new();
        for name in EXAMPLES {
            let truth = statements(name, Noise::NONE, 0).expect("noise-free recognition");
            let runs: Vec<(bool, f64)> = (1..=seeds)
                .filter_map(|seed| estimating(name, Noise::new(mm, deg), seed, dense))
                .map(|(got, tolerance)| (got == truth, tolerance))
                .collect();
            let right = runs.iter().filter(|r| r.0).count();
            let mut tolerances: Vec<f64> = runs.iter().map(|r| r.1).collect();
            tolerances.sort_by(f64::total_cmp);
            let median = tolerances
                .get(tolerances.len() / 2)
                .copied()
                .unwrap_or(f64::NAN);
            cells.push(format!("{right}/{seeds} ({median:.2})"));
        }
        println!("| {mm} mm / {deg}° | {} |", cells.join(" | "));
    }
}

//! `apo compile` end to end on the real recording and every shipped example: golden programs
//! and reports, canonical form, a clean check, and nothing written on failure.

use std::path::{Path, PathBuf};

use clap::Parser;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("apo-compile-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Compiles `demo` into a scratch directory; returns the program text and the report.
fn compile(name: &str, demo: &Path, extra: &[&str]) -> (String, serde_json::Value) {
    let dir = scratch(name);
    let program = dir.join("program.skill");
    let report = dir.join("report.json");
    let mut args: Vec<String> = vec!["apo".into(), "compile".into(), demo.display().to_string()];
    args.extend(["-o".into(), program.display().to_string()]);
    args.extend(["--report".into(), report.display().to_string()]);
    args.extend(extra.iter().map(|s| s.to_string()));
    let cli = apo::cli::Cli::try_parse_from(args).expect("arguments");
    let output = apo::cli::run(cli).expect("compiles");
    assert_eq!(output.status, 0, "{}", output.stderr);
    let text = std::fs::read_to_string(&program).expect("program written");
    // The program is in canonical form and checks clean on the scene's geometry.
    let formatted = apo::lang::format_source("program", &text).expect("parses");
    assert_eq!(formatted, text, "canonical form");
    let tolerance: Option<f64> = extra
        .windows(2)
        .find(|w| w[0] == "--tolerance")
        .map(|w| w[1].parse().expect("number"));
    let checked =
        apo::check::check_program(&program, &mut apo::check::AnalysisGeometry { tolerance })
            .expect("program reads");
    assert!(checked.report.is_empty(), "{}", checked.render());
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).expect("report written"))
            .expect("JSON");
    // The scene reference depends on where the scratch directory is: keep it out of the golden.
    let stable = text
        .lines()
        .map(|l| {
            if l.starts_with("scene ") {
                "scene \"…\""
            } else {
                l
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    (stable, report)
}

/// The statements the paper assigns to the real recording, in order.
const PAPERS_SEVEN: [&str; 7] = [
    "make_contact",
    "slide",
    "move",
    "make_contact",
    "slide_rot",
    "move_precise",
    "make_contact",
];

fn statements(report: &serde_json::Value) -> Vec<String> {
    report["transitions"]
        .as_array()
        .expect("transitions")
        .iter()
        .map(|t| t["statement"].as_str().expect("statement").to_string())
        .collect()
}

#[test]
fn the_real_recording_compiles_to_the_papers_seven_statements() {
    let demo = root().join("../shared/data/apo-viewer/peg_in_hole.pose.list");
    let (program, report) = compile("real", &demo, &["--tolerance", "3"]);
    assert_eq!(statements(&report), PAPERS_SEVEN);
    insta::assert_snapshot!("real_recording_program", program);
    insta::assert_json_snapshot!("real_recording_report", report);
}

#[test]
fn the_real_recording_without_a_tolerance_estimates_one_and_compiles_to_the_seven_statements() {
    let demo = root().join("../shared/data/apo-viewer/peg_in_hole.pose.list");
    let (program, report) = compile("real-estimated", &demo, &[]);
    assert_eq!(statements(&report), PAPERS_SEVEN);
    // At the paper's scenes 13, 20, 20, 23, 33, 33, 38, within one.
    let frames: Vec<u64> = report["transitions"]
        .as_array()
        .expect("transitions")
        .iter()
        .map(|t| t["frame"].as_u64().expect("frame"))
        .collect();
    for (frame, scene) in frames.iter().zip([13, 20, 20, 23, 33, 33, 38]) {
        assert!(frame.abs_diff(scene) <= 1, "{frames:?}");
    }
    // The tolerance: 1.5 times the deepest penetration the raw poses show, recorded with why.
    let tolerance = &report["tolerance"];
    assert_eq!(tolerance["source"], "estimated");
    let depth = tolerance["deepest_penetration"]["depth"]
        .as_f64()
        .expect("depth");
    assert!((2.0..3.0).contains(&depth), "{tolerance}");
    assert!((tolerance["value"].as_f64().expect("value") - 1.5 * depth).abs() < 1e-9);
    insta::assert_snapshot!("real_recording_estimated_program", program);
}

#[test]
fn a_tolerance_smaller_than_the_recordings_penetrations_is_warned_about() {
    let dir = scratch("too-small");
    let demo = root().join("../shared/data/apo-viewer/peg_in_hole.pose.list");
    let program = dir.join("program.skill");
    let cli = apo::cli::Cli::try_parse_from([
        "apo".into(),
        "compile".into(),
        demo.display().to_string(),
        "-o".into(),
        program.display().to_string(),
        "--tolerance".into(),
        "1".into(),
    ])
    .expect("arguments");
    let output = apo::cli::run(cli).expect("runs");
    assert!(
        output.stderr.starts_with(
            "warning: the tolerance 1 mm is smaller than the deepest penetration the raw poses show (2.339 mm at frame 40)\n  help: parts cannot interpenetrate, so that depth is tracking error: a tolerance of 3.509 mm would fit"
        ),
        "{}",
        output.stderr
    );
}

#[test]
fn the_t_slot_example_compiles_to_land_slide_drop_and_seat() {
    let (program, report) = compile("t-slot", &root().join("examples/t-slot/scene.toml"), &[]);
    assert_eq!(
        statements(&report),
        ["make_contact", "slide", "move_precise", "make_contact"]
    );
    insta::assert_snapshot!("t_slot_program", program);
    insta::assert_json_snapshot!("t_slot_report", report);
}

#[test]
fn the_box_corner_example_compiles_to_three_make_contacts() {
    let (program, report) = compile(
        "box-corner",
        &root().join("examples/box-corner/scene.toml"),
        &[],
    );
    assert_eq!(
        statements(&report),
        ["make_contact", "make_contact", "make_contact"]
    );
    insta::assert_snapshot!("box_corner_program", program);
    insta::assert_json_snapshot!("box_corner_report", report);
}

#[test]
fn the_square_peg_example_compiles_to_land_slide_drop_turn_and_push_down() {
    let (program, report) = compile(
        "square-peg",
        &root().join("examples/square-peg/scene.toml"),
        &[],
    );
    // Land, slide to the rim, drop in (a tolerant `move` into the loose hole), meet the far
    // wall, leave the rim, turn the face onto the far wall, push down to the floor.
    assert_eq!(
        statements(&report).join(", "),
        "make_contact, slide, move, make_contact, depart, make_contact_rot, make_contact"
    );
    insta::assert_snapshot!("square_peg_program", program);
    insta::assert_json_snapshot!("square_peg_report", report);
}

#[test]
fn the_tight_square_peg_compiles_to_the_same_skills_through_a_quarter_millimetre_clearance() {
    let (program, report) = compile(
        "tight-square-peg",
        &root().join("examples/tight-square-peg/scene.toml"),
        &[],
    );
    // The wide hole's sequence: land, slide to the rim, drop in, meet the far wall, leave the
    // rim, turn the face onto the far wall, push down to the floor.
    assert_eq!(
        statements(&report).join(", "),
        "make_contact, slide, move, make_contact, depart, make_contact_rot, make_contact"
    );
    // The state at the rim is the singular one where the lowest edge's corners, 0.25 mm from
    // the rim's corners, lie on the rim edge.
    let rim = program
        .lines()
        .find(|l| l.starts_with("# inserted"))
        .expect("an inserted singular state");
    assert!(
        rim.contains("singular VertexEdge v4-e13") && rim.contains("singular VertexEdge v5-e13"),
        "{rim}"
    );
    insta::assert_snapshot!("tight_square_peg_program", program);
    insta::assert_json_snapshot!("tight_square_peg_report", report);
}

#[test]
fn nothing_is_written_when_compiling_fails() {
    let dir = scratch("failure");
    let program = dir.join("program.skill");
    let report = dir.join("report.json");
    let cli = apo::cli::Cli::try_parse_from([
        "apo",
        "compile",
        "no/such/scene.toml",
        "-o",
        program.to_str().expect("utf-8"),
        "--report",
        report.to_str().expect("utf-8"),
    ])
    .expect("arguments");
    assert!(apo::cli::run(cli).is_err());
    assert!(
        std::fs::read_dir(&dir).expect("dir").next().is_none(),
        "the directory stays empty"
    );
}

#[test]
fn the_timeline_plot_is_an_svg_with_every_state_and_statement() {
    let dir = scratch("plot");
    let svg = dir.join("timeline.svg");
    let demo = root().join("examples/t-slot/scene.toml");
    let cli = apo::cli::Cli::try_parse_from([
        "apo",
        "plot",
        demo.to_str().expect("utf-8"),
        "-o",
        svg.to_str().expect("utf-8"),
    ])
    .expect("arguments");
    apo::cli::run(cli).expect("plots");
    let text = std::fs::read_to_string(&svg).expect("written");
    assert!(text.starts_with("<svg"));
    for label in [
        "1–10",
        "29–30",
        "50–55",
        "make_contact",
        "slide",
        "move_precise",
        "maintaining",
        "constraining",
    ] {
        assert!(text.contains(label), "{label} missing");
    }
}

//! The interpreter on the simulated arm: shipped and test programs run to their outcome.

use std::path::{Path, PathBuf};

use apo::arm::sim::{SimArm, SimSettings};
use apo::arm::world::{World, WorldOptions};
use apo::arm::Arm;
use apo::exec::{self, replay, LoadedProgram, Outcome, Perturbation, RunOptions, RunReport};
use apo::geom::Vector;

fn program(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/exec_programs")
        .join(name)
}

/// The statements of the paper's peg-in-hole task (Fig. 19), as the interpreter names them.
const PAPERS_STATEMENTS: [&str; 7] = [
    "make_contact",
    "slide",
    "move",
    "make_contact",
    "slide_rot",
    "move_precise",
    "make_contact",
];

/// The kinds of the statements a run executed.
fn kinds(report: &RunReport) -> Vec<&str> {
    report
        .statements
        .iter()
        .map(|s| s.statement.as_str())
        .collect()
}

/// How each statement a run executed ended.
fn outcomes(report: &RunReport) -> Vec<Outcome> {
    report.statements.iter().map(|s| s.outcome).collect()
}

fn run(path: &Path, offset: Perturbation) -> (RunReport, SimArm) {
    let mut loaded = LoadedProgram::load(path, None).expect("the program loads and checks");
    let task = loaded.task(None).expect("a task").clone();
    let start = offset.apply(&loaded.start_pose(&task).expect("start"));
    let mut arm = SimArm::new(
        loaded.geometry.held.clone(),
        loaded.geometry.environment.clone(),
        start,
        SimSettings::default(),
    );
    let report = exec::run(&mut loaded, &mut arm, &RunOptions::default()).expect("runs");
    (report, arm)
}

#[test]
fn the_box_corner_program_reaches_the_corner() {
    let (report, arm) = run(&program("box_corner.skill"), Perturbation::NONE);
    assert!(report.success, "{:?}", report.failure);
    assert_eq!(report.final_state, "in_corner");
    assert_eq!(outcomes(&report), vec![Outcome::Reached; 3]);
    // The box sits in the corner: x = 40, y = 45, z = 0 (within the wall's compliance).
    let p = arm.object().translation.vector;
    assert!((p - Vector::new(40.0, 45.0, 0.0)).norm() < 0.1, "{p}");
    assert!(report.statements.iter().all(|s| s.max_force < 30.0));
    // The trace has one row per period, statement indices in order.
    assert_eq!(
        report.trace.len(),
        (report.duration / arm.period()).round() as usize
    );
    assert!(report
        .trace
        .windows(2)
        .all(|w| w[0].statement <= w[1].statement));
    let json = report.to_json();
    assert_eq!(json["success"], true);
    assert_eq!(json["statements"][2]["outcome"], "reached");
}

#[test]
fn an_unexpected_wall_contact_is_detected_and_recovered_from() {
    // The part is misplaced 3.7 mm towards the wall: the box lands 0.3 mm from it, within the
    // 0.5 mm contact tolerance of execution.
    let offset = Perturbation {
        translation: Vector::new(0.0, 3.7, 0.0),
        rotation: Vector::zeros(),
    };
    let (report, arm) = run(&program("box_recover.skill"), offset);
    assert!(report.success, "{:?}", report.failure);
    assert_eq!(report.statements[0].outcome, Outcome::Recovered);
    assert_eq!(
        report.statements[0].recovery.as_deref(),
        Some("contact recovery")
    );
    // It was slid off the wall (its face at y = 45) along the floor, by more than the tolerance.
    let p = arm.object().translation.vector;
    assert!(
        p.y < 45.0 - exec::ExecSettings::default().max_state_tolerance
            && p.y > 41.0
            && p.z.abs() < 0.1,
        "{p}"
    );
    // Without the misplacement there is nothing to recover from.
    let (clean, _) = run(&program("box_recover.skill"), Perturbation::NONE);
    assert_eq!(clean.statements[0].outcome, Outcome::Reached);
}

#[test]
fn a_missing_contact_cannot_be_recovered_and_the_arm_stops() {
    let (report, arm) = run(&program("box_unreachable.skill"), Perturbation::NONE);
    assert!(!report.success);
    assert!(report.stopped && arm.is_stopped());
    assert_eq!(report.statements[0].outcome, Outcome::Failed);
    assert_eq!(report.final_state, "free");
    let failure = report.failure.expect("a diagnostic");
    assert_eq!(failure.code, exec::codes::STATE);
    let rendered = apo::lang::Report {
        problems: vec![failure],
    }
    .render();
    // Help lines wrap: compare with the whitespace collapsed.
    let rendered = rendered.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        rendered.contains("did not reach `against_wall`"),
        "{rendered}"
    );
    assert!(
        rendered.contains("did not settle it onto `against_wall`")
            && rendered.contains("an intended contact is missing"),
        "{rendered}"
    );
    assert!(
        rendered.contains("box_unreachable.skill:11:3"),
        "{rendered}"
    );
}

/// How many of the seeds' 2 mm / 2° start offsets the program and the open-loop replay of the
/// demonstration each survive (same offsets for both).
fn program_against_replay(
    program: &Path,
    demonstration: &mut replay::Replay,
    seeds: impl Iterator<Item = u64>,
) -> (usize, usize) {
    let (mut program_successes, mut replay_successes) = (0, 0);
    for seed in seeds {
        let offset = Perturbation::random(2.0, 2f64.to_radians(), seed);
        let (report, _) = run(program, offset);
        program_successes += usize::from(report.success);
        let options = replay::ReplayOptions {
            offset,
            ..replay::ReplayOptions::default()
        };
        let world = World::new(&demonstration.geometry.parts, &WorldOptions::default())
            .expect("the demonstration's world");
        let mut arm =
            SimArm::in_world(&world, demonstration.start(&offset), SimSettings::default());
        let replayed = demonstration.run(&mut arm, &options).expect("replays");
        replay_successes += usize::from(replayed.success);
    }
    (program_successes, replay_successes)
}

#[test]
fn the_box_corner_program_survives_perturbations_and_replay_is_reported() {
    let demo = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/box-corner/scene.toml");
    let mut demonstration = replay::Replay::load(&demo, None).expect("the demonstration loads");
    let (program_successes, replay_successes) =
        program_against_replay(&program("box_corner.skill"), &mut demonstration, 0..20);
    println!("box-corner, 20 seeds at 2mm,2deg: program {program_successes}/20, open-loop replay {replay_successes}/20");
    assert!(program_successes >= 19, "program {program_successes}/20");
}

/// `apo compile`s a demonstration into a scratch directory `name`; returns the program's path.
fn compiled(name: &str, demo: &Path, extra: &[&str]) -> PathBuf {
    // Tests run in parallel and may compile the same demonstration: each call its own directory.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let dir = std::env::temp_dir().join(format!("apo-exec-{}-{name}-{call}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let program = dir.join("program.skill");
    let mut args = vec![
        "apo".to_string(),
        "compile".to_string(),
        demo.display().to_string(),
        "-o".to_string(),
        program.display().to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let cli = <apo::cli::Cli as clap::Parser>::try_parse_from(args).expect("arguments");
    let output = apo::cli::run(cli).expect("compiles");
    assert_eq!(output.status, 0, "{}", output.stderr);
    program
}

/// A shipped example, compiled.
fn compiled_example(name: &str) -> PathBuf {
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("examples/{name}/scene.toml"));
    compiled(name, &scene, &[])
}

/// The real recording, compiled at 3 mm.
fn compiled_real_recording() -> PathBuf {
    let demo = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/apo-viewer/peg_in_hole.pose.list"
    ));
    compiled("real", demo, &["--tolerance", "3"])
}

#[test]
fn the_real_recordings_compiled_program_runs_to_the_seated_state() {
    let (report, _) = run(&compiled_real_recording(), Perturbation::NONE);
    assert!(report.success, "{:?}", report.failure);
    assert_eq!(kinds(&report), PAPERS_STATEMENTS);
    assert_eq!(
        outcomes(&report),
        vec![Outcome::Reached; 7],
        "unperturbed, every statement reaches its state without a recovery"
    );
    assert_eq!(report.final_state, "s7");
}

#[test]
fn the_real_recording_compiled_with_its_estimated_tolerance_runs_to_the_seated_state() {
    let demo = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/apo-viewer/peg_in_hole.pose.list"
    ));
    // No tolerance given: the one the recording's penetrations give (3.509 mm).
    let (report, _) = run(&compiled("real-estimated", demo, &[]), Perturbation::NONE);
    assert!(report.success, "{:?}", report.failure);
    assert_eq!(kinds(&report), PAPERS_STATEMENTS);
    assert_eq!(outcomes(&report), vec![Outcome::Reached; 7]);
    assert_eq!(report.final_state, "s7");
}

#[test]
fn the_compiled_shipped_examples_run_to_success() {
    for name in apo::synth::EXAMPLES {
        let (report, _) = run(&compiled_example(name), Perturbation::NONE);
        assert!(report.success, "{name}: {:?}", report.failure);
        let expected = match name {
            "t-slot" => 4,
            "box-corner" => 3,
            "square-peg" | "tight-square-peg" => 7,
            other => panic!("a new shipped example `{other}`: say how many statements it runs"),
        };
        // Unperturbed, every statement reaches its state without a recovery.
        assert_eq!(
            outcomes(&report),
            vec![Outcome::Reached; expected],
            "{name}: {:?}",
            report.statements
        );
        assert!(
            report.statements.iter().all(|s| s.max_force < 30.0),
            "{name}: {:?}",
            report.statements
        );
    }
}

#[test]
fn the_papers_peg_in_hole_program_runs_to_the_seated_state_on_the_real_models() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/peg_in_hole.skill");
    let (report, arm) = run(&path, Perturbation::NONE);
    assert!(report.success, "{:?}", report.failure);
    assert_eq!(kinds(&report), PAPERS_STATEMENTS);
    assert_eq!(outcomes(&report), vec![Outcome::Reached; 7]);
    assert_eq!(report.final_state, "seated");
    // Seated on the slot's floor (y = 0 in the block's frame), upright.
    let pose = arm.object();
    assert!(pose.translation.vector.y.abs() < 0.1, "{pose}");
    assert!(pose.rotation.angle() < 0.01, "{pose}");
}

#[test]
fn the_real_recordings_program_survives_perturbations_and_replay_is_reported() {
    let program = compiled_real_recording();
    let demo = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/apo-viewer/peg_in_hole.pose.list"
    ));
    let mut demonstration = replay::Replay::load(demo, Some(3.0)).expect("the demonstration loads");
    let (program_successes, replay_successes) =
        program_against_replay(&program, &mut demonstration, 1..=20);
    println!("real recording, 20 seeds at 2mm,2deg: program {program_successes}/20, open-loop replay {replay_successes}/20");
    assert!(program_successes >= 19, "program {program_successes}/20");
}

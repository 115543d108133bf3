//! What the interpreter does when a statement does not simply succeed, on the simulated arm:
//! `=> recover` guards, `on error`, jams backed off and retried or diagnosed, a lost pressed
//! contact, and interrupts (guards, timeouts) that no recovery absorbs.

use std::path::{Path, PathBuf};

use apo::arm::sim::{SimArm, SimSettings};
use apo::arm::world::{World, WorldOptions};
use apo::arm::Arm;
use apo::exec::{self, codes, ExecSettings, LoadedProgram, Outcome, RunOptions, RunReport};
use apo::geom::Vector;

fn program(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/exec_programs")
        .join(name)
}

/// Runs `path`'s first task on a simulator of its scene as `world` changes it.
fn run_with(path: &Path, settings: ExecSettings, world: &WorldOptions) -> (RunReport, SimArm) {
    let mut loaded = LoadedProgram::load(path, None).expect("the program loads and checks");
    let task = loaded.task(None).expect("a task").clone();
    let start = loaded.start_pose(&task).expect("start");
    let world = World::new(&loaded.geometry.parts, world).expect("the world");
    let mut arm = SimArm::in_world(&world, start, SimSettings::default());
    let options = RunOptions {
        settings,
        ..RunOptions::default()
    };
    let report = exec::run(&mut loaded, &mut arm, &options).expect("runs");
    (report, arm)
}

fn run(path: &Path) -> (RunReport, SimArm) {
    run_with(path, ExecSettings::default(), &WorldOptions::default())
}

/// The failure's diagnostic, rendered, with whitespace collapsed (help lines wrap).
fn failure(report: &RunReport) -> (String, String) {
    let problem = report.failure.clone().expect("a diagnostic");
    let code = problem.code.to_string();
    let rendered = apo::lang::Report {
        problems: vec![problem],
    }
    .render();
    (
        code,
        rendered.split_whitespace().collect::<Vec<_>>().join(" "),
    )
}

#[test]
fn a_recover_guard_runs_its_block_and_the_statement_is_retried() {
    let (report, arm) = run(&program("box_guard_recover.skill"));
    assert!(report.success, "{:?}", report.failure);
    let statement = &report.statements[0];
    assert_eq!(statement.outcome, Outcome::Recovered);
    assert_eq!(statement.recovery.as_deref(), Some("guard recovery block"));
    assert!(arm.object().translation.vector.z.abs() < 0.1);
}

#[test]
fn a_recover_guard_firing_during_its_own_block_fails_the_task() {
    let (report, arm) = run(&program("box_guard_during_recovery.skill"));
    assert!(!report.success);
    assert!(report.stopped && arm.is_stopped());
    let (code, rendered) = failure(&report);
    assert_eq!(code, codes::GUARD);
    assert!(
        rendered.contains("a recovery guard fired again in a recovery block"),
        "{rendered}"
    );
    // The box was still on its way down: the block was cut short, not finished.
    assert!(arm.object().translation.vector.z > 1.0);
}

#[test]
fn an_on_error_block_recovers_a_statement_nothing_else_can() {
    let (report, arm) = run(&program("box_on_error.skill"));
    assert!(report.success, "{:?}", report.failure);
    assert_eq!(report.statements[0].outcome, Outcome::Recovered);
    assert_eq!(
        report.statements[0].recovery.as_deref(),
        Some("on error block")
    );
    let p = arm.object().translation.vector;
    assert!((p - Vector::new(40.0, 0.0, 0.0)).norm() < 0.5, "{p}");
}

/// Separation so slow that recovering from `box_recover.skill`'s unintended wall contact takes
/// minutes.
fn slow_separation() -> ExecSettings {
    ExecSettings {
        separation_speed: 0.01,
        motion_timeout: 10.0,
        ..ExecSettings::default()
    }
}

/// `box_recover.skill` (its start misplaced towards the wall, so that the set-down touches it),
/// with `guard` added to its task.
fn box_recover_with(guard: &str) -> PathBuf {
    let text = std::fs::read_to_string(program("box_recover.skill")).expect("reads");
    let text = text.replace(
        "  guard force > 30 N => abort \"excess force\"",
        &format!("  guard force > 30 N => abort \"excess force\"\n  {guard}"),
    );
    let path = program(&format!(
        "box_recover_{}.generated.skill",
        std::process::id() ^ guard.len() as u32
    ));
    std::fs::write(&path, text).expect("writes");
    path
}

fn misplaced(path: &Path, settings: ExecSettings) -> (RunReport, SimArm) {
    let mut loaded = LoadedProgram::load(path, None).expect("the program loads and checks");
    let task = loaded.task(None).expect("a task").clone();
    let offset = exec::Perturbation {
        translation: Vector::new(0.0, 3.7, 0.0),
        rotation: Vector::zeros(),
    };
    let start = offset.apply(&loaded.start_pose(&task).expect("start"));
    let mut arm = SimArm::new(
        loaded.geometry.held.clone(),
        loaded.geometry.environment.clone(),
        start,
        SimSettings::default(),
    );
    let options = RunOptions {
        settings,
        ..RunOptions::default()
    };
    let report = exec::run(&mut loaded, &mut arm, &options).expect("runs");
    (report, arm)
}

#[test]
fn a_timeout_while_separating_fails_the_statement() {
    let path = box_recover_with("guard force > 29 N => abort \"never\"");
    let (report, arm) = misplaced(&path, slow_separation());
    let _ = std::fs::remove_file(&path);
    assert!(!report.success && arm.is_stopped());
    let (code, rendered) = failure(&report);
    assert_eq!(code, codes::TIMEOUT);
    assert!(
        rendered.contains("did not end within 10 s while separating the unintended contacts"),
        "{rendered}"
    );
}

#[test]
fn an_abort_guard_firing_while_separating_is_not_absorbed_by_the_recovery() {
    // The set-down takes 2.6 s; the slow separation would take minutes.
    let path = box_recover_with("guard time > 5 s => abort \"too slow\"");
    let (report, _) = misplaced(&path, slow_separation());
    let _ = std::fs::remove_file(&path);
    assert!(!report.success);
    let (code, rendered) = failure(&report);
    assert_eq!(code, codes::GUARD);
    assert!(
        rendered.contains("the task aborted: too slow while separating the unintended contacts"),
        "{rendered}"
    );
}

#[test]
fn a_jam_that_backing_off_cannot_clear_is_diagnosed_where_and_at_what_force() {
    let (report, arm) = run(&program("box_into_wall.skill"));
    assert!(!report.success && arm.is_stopped());
    let (code, rendered) = failure(&report);
    assert_eq!(code, codes::JAM);
    assert!(rendered.contains("the motion jammed with 2"), "{rendered}");
    assert!(
        rendered.contains("stalled at [40.0") && rendered.contains("retrying 2 times"),
        "{rendered}"
    );
    // Stopped below the task's 30 N guard.
    assert!(report.statements[0].max_force < 30.0);
}

#[test]
fn a_jam_is_backed_off_and_the_retry_clears_it() {
    // Friction 1: the preloaded box sticks to the floor until its pull makes a jam.
    let world = WorldOptions {
        friction: Some(1.0),
        ..WorldOptions::default()
    };
    let (report, arm) = run_with(
        &program("box_preloaded_slide.skill"),
        ExecSettings::default(),
        &world,
    );
    assert!(report.success, "{:?}", report.failure);
    let statement = &report.statements[1];
    assert_eq!(statement.outcome, Outcome::Recovered, "{statement:?}");
    assert!(
        statement
            .recovery
            .as_deref()
            .is_some_and(|r| r.starts_with("backed off a jam at 2")),
        "{statement:?}"
    );
    let p = arm.object().translation.vector;
    assert!((p - Vector::new(10.0, 0.0, 0.0)).norm() < 0.5, "{p}");
    // Without friction nothing sticks, and nothing jams.
    let (clean, _) = run(&program("box_preloaded_slide.skill"));
    assert_eq!(clean.statements[1].outcome, Outcome::Reached);
}

/// The real recording's T-peg with its stem 5.5 mm narrower on the left than modelled, as a
/// scene of parts in `dir` (the block is the recording's own model): rocked upright on the
/// left tower's edge, its bottom face ends before the peg is upright.
fn narrow_stem_parts(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).expect("dir");
    let mut profile = apo::geom::shapes::T_PEG_PROFILE;
    for corner in &mut profile {
        if corner[0] == -17.5 {
            corner[0] = -12.0;
        }
    }
    let peg = apo::geom::shapes::extrude(&profile, -17.5, 17.5);
    std::fs::write(dir.join("peg.obj"), apo::synth::obj(&peg, "peg")).expect("write");
    let hole = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/apo-viewer/hole.step");
    let scene = dir.join("parts.toml");
    std::fs::write(
        &scene,
        format!(
            "units = \"mm\"\nheld = \"peg\"\nenvironment = \"hole\"\n\n\
             [objects.peg]\nmodel = \"peg.obj\"\npose = [0, 0, 0, 0, 0, 0, 1]\n\n\
             [objects.hole]\nmodel = {:?}\npose = [0, 0, 0, 0, 0, 0, 1]\n",
            hole.display().to_string()
        ),
    )
    .expect("write");
    scene
}

#[test]
fn a_lost_pressed_contact_ends_a_slide_rot_with_a_diagnostic_within_a_second() {
    let dir = std::env::temp_dir().join(format!("apo-narrow-{}", std::process::id()));
    let world = WorldOptions {
        parts: Some(narrow_stem_parts(&dir)),
        ..WorldOptions::default()
    };
    let path = program("rock_into_the_slot.skill");
    let (report, arm) = run_with(&path, ExecSettings::default(), &world);
    let _ = std::fs::remove_dir_all(&dir);
    assert!(!report.success && arm.is_stopped());
    let (code, rendered) = failure(&report);
    assert_eq!(code, codes::CONTACT_LOST, "{rendered}");
    assert!(
        rendered.contains("lost its pressed contact")
            && (rendered.contains("the force along the press stayed below")
                || rendered.contains("along the press: its support gave way")),
        "{rendered}"
    );
    // From the last period that still pressed (the slide_rot presses 2 N along -y; lost below
    // 0.6 N) to the end of the statement: under a second.
    let pressed = |row: &exec::TraceRow| row.wrench[1] >= 0.6;
    let last_pressing = report
        .trace
        .iter()
        .rev()
        .find(|row| pressed(row))
        .expect("it pressed at first");
    let end = report.trace.last().expect("a trace").time;
    assert!(
        end - last_pressing.time < 1.0,
        "{} s",
        end - last_pressing.time
    );
    // Unchanged parts: the same statement reaches the slot's mouth.
    let (clean, _) = run(&path);
    assert!(clean.success, "{:?}", clean.failure);
}

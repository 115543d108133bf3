//! The `apo` binary end to end: output on the shipped example, and exit status 1 with a
//! diagnostic (never a panic) on bad input; 2 on bad usage.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use clap::Parser;

fn apo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_apo"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("apo runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A fresh directory for one test's files.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("apo-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

const CUBE_OBJ: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

/// A scene of a held cube over a table cube, with the given held model text and trajectory.
fn write_scene(dir: &Path, held_model: &str, trajectory: &str) -> PathBuf {
    std::fs::write(dir.join("held.obj"), held_model).expect("write");
    std::fs::write(dir.join("table.obj"), CUBE_OBJ).expect("write");
    std::fs::write(dir.join("held.csv"), trajectory).expect("write");
    let scene = dir.join("scene.toml");
    std::fs::write(
        &scene,
        "units = \"mm\"\ntolerance = 0.1\nheld = \"held\"\nenvironment = \"table\"\n\n\
         [objects.held]\nmodel = \"held.obj\"\ntrajectory = \"held.csv\"\n\n\
         [objects.table]\nmodel = \"table.obj\"\npose = [0, 0, 0, 0, 0, 0, 1]\n",
    )
    .expect("write");
    scene
}

const ON_TOP: &str = "time,x,y,z,qx,qy,qz,qw\n0,0,0,1,0,0,0,1\n1,0,0,3,0,0,0,1\n";

fn assert_diagnosed(out: &Output, needles: &[&str]) {
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains("help"), "no help line in: {stderr}");
    for needle in needles {
        assert!(stderr.contains(needle), "{needle:?} not in: {stderr}");
    }
    assert!(out.stdout.is_empty(), "nothing is printed on failure");
}

#[test]
fn the_shipped_example_analyses_a_seated_peg() {
    let out = apo(&["analyze", "examples/t-slot/scene.toml", "--frame", "50"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(
        stdout.contains("indices: t(1,1,1) r(0,1,2) restricted(2,3)"),
        "{stdout}"
    );
    assert!(
        stdout.contains("frame 50 of 55: peg in block\n"),
        "{stdout}"
    );
    // The scene's tolerance, and what the recording shows beside it.
    assert!(
        stdout.contains(
            "tolerance 3 mm, the scene's (the deepest penetration of the raw poses: 0.265 mm at frame 52; 35 of 55 frames penetrate)"
        ),
        "{stdout}"
    );
}

#[test]
fn analyze_shows_the_singular_group_of_a_corner_on_the_tight_holes_saddle_corner() {
    // The tight square peg tilted 5° on the rim edge x = 10.25 and moved 0.25 mm in y, so that
    // its corner lies on the rim corner (10.25, 10.25, 0): a saddle vertex of the block.
    let dir = scratch("saddle");
    for model in ["peg.obj", "block.obj"] {
        std::fs::copy(
            Path::new("examples/tight-square-peg").join(model),
            dir.join(model),
        )
        .expect("copy the example's model");
    }
    let tilt = 5f64.to_radians();
    let scene = dir.join("scene.toml");
    std::fs::write(
        &scene,
        format!(
            "units = \"mm\"\ntolerance = 0.1\nheld = \"peg\"\nenvironment = \"block\"\n\n\
             [objects.peg]\nmodel = \"peg.obj\"\npose = [{:.9}, 0.25, {:.9}, 0, {:.12}, 0, {:.12}]\n\n\
             [objects.block]\nmodel = \"block.obj\"\npose = [0, 0, 0, 0, 0, 0, 1]\n",
            10.25 - 10.0 * tilt.cos(),
            10.0 * tilt.sin(),
            (tilt / 2.0).sin(),
            (tilt / 2.0).cos(),
        ),
    )
    .expect("write");
    let out = apo(&["analyze", scene.to_str().expect("path"), "--frame", "1"]);
    let stdout = text(&out.stdout);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let group = stdout
        .lines()
        .position(|l| l.contains("singular group") && l.contains("vertex-vertex"))
        .unwrap_or_else(|| panic!("no vertex-vertex group in:\n{stdout}"));
    let first_alternative = stdout.lines().nth(group + 1).expect("an alternative");
    assert!(
        first_alternative.contains("[  10.250,   10.250,    0.000]"),
        "{stdout}"
    );
    // The other end of the lowest edge is on the rim edge, 0.5 mm from the other corner.
    assert!(stdout.contains("vertex-edge"), "{stdout}");
    assert!(stdout.contains("singular(1,2)"), "{stdout}");
}

#[test]
fn json_output_has_the_documented_shape() {
    let out = apo(&[
        "analyze",
        "examples/t-slot/scene.toml",
        "--frame",
        "20",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    assert_eq!(report["frame"], 20);
    // Sliding along the tower top: face on face.
    assert_eq!(report["indices"]["t"], serde_json::json!([2, 1, 0]));
    assert_eq!(report["indices"]["r"], serde_json::json!([1, 2, 0]));
    assert_eq!(report["indices"]["restricted"], serde_json::json!([1, 2]));
    assert_eq!(report["indices"]["singular"], serde_json::json!([0, 0]));
    let contacts = report["contacts"].as_array().expect("contacts");
    assert!(!contacts.is_empty());
    for c in contacts {
        assert!(["VF", "FV", "EE"].contains(&c["kind"].as_str().expect("kind")));
        assert_eq!(c["point"].as_array().map(Vec::len), Some(3));
        assert_eq!(c["normal"].as_array().map(Vec::len), Some(3));
        assert!(c["gap"].as_f64().expect("gap").abs() < 1e-3);
        assert!(c["group"].is_null());
    }
}

#[test]
fn a_frame_out_of_range_is_diagnosed() {
    let out = apo(&["analyze", "examples/t-slot/scene.toml", "--frame", "99"]);
    assert_diagnosed(&out, &["frame 99", "frames 1 to 55"]);
    let out = apo(&["analyze", "examples/t-slot/scene.toml", "--frame", "0"]);
    assert_diagnosed(&out, &["frame 0"]);
}

#[test]
fn a_negative_tolerance_is_diagnosed() {
    let out = apo(&[
        "analyze",
        "examples/t-slot/scene.toml",
        "--frame",
        "1",
        "--tolerance",
        "-1",
    ]);
    assert_diagnosed(&out, &["tolerance"]);
}

#[test]
fn an_open_mesh_is_diagnosed_with_its_file_name() {
    let dir = scratch("open");
    // The cube without its top face.
    let open = CUBE_OBJ.replace("f 5 6 7 8\n", "");
    let scene = write_scene(&dir, &open, ON_TOP);
    let out = apo(&["analyze", scene.to_str().expect("utf-8"), "--frame", "1"]);
    assert_diagnosed(&out, &["held.obj", "not closed"]);
}

#[test]
fn an_inconsistently_oriented_mesh_is_diagnosed() {
    let dir = scratch("flipped");
    let flipped = CUBE_OBJ.replace("f 5 6 7 8\n", "f 8 7 6 5\n");
    let scene = write_scene(&dir, &flipped, ON_TOP);
    let out = apo(&["analyze", scene.to_str().expect("utf-8"), "--frame", "1"]);
    assert_diagnosed(&out, &["held.obj", "oriented"]);
}

#[test]
fn a_flat_mesh_is_diagnosed() {
    let dir = scratch("flat");
    let flat = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 2\n";
    let scene = write_scene(&dir, flat, ON_TOP);
    let out = apo(&["analyze", scene.to_str().expect("utf-8"), "--frame", "1"]);
    assert_diagnosed(&out, &["held.obj", "no volume"]);
}

#[test]
fn a_text_file_posing_as_a_model_is_diagnosed() {
    let dir = scratch("not-a-mesh");
    let scene = write_scene(&dir, CUBE_OBJ, ON_TOP);
    std::fs::write(dir.join("table.stl"), "this is not a mesh\n").expect("write");
    let text_scene = std::fs::read_to_string(&scene)
        .expect("read")
        .replace("table.obj", "table.stl");
    std::fs::write(&scene, text_scene).expect("write");
    let out = apo(&["analyze", scene.to_str().expect("utf-8"), "--frame", "1"]);
    assert_diagnosed(&out, &["table.stl"]);
}

#[test]
fn nan_and_zero_quaternions_in_a_trajectory_are_diagnosed() {
    let dir = scratch("nan");
    let scene = write_scene(
        &dir,
        CUBE_OBJ,
        "time,x,y,z,qx,qy,qz,qw\n0,NaN,0,1,0,0,0,1\n",
    );
    let out = apo(&["analyze", scene.to_str().expect("utf-8"), "--frame", "1"]);
    assert_diagnosed(&out, &["held.csv"]);
    let scene = write_scene(&dir, CUBE_OBJ, "time,x,y,z,qx,qy,qz,qw\n0,0,0,1,0,0,0,0\n");
    let out = apo(&["analyze", scene.to_str().expect("utf-8"), "--frame", "1"]);
    assert_diagnosed(&out, &["held.csv", "quaternion"]);
}

#[test]
fn an_empty_trajectory_and_unknown_units_are_diagnosed() {
    let dir = scratch("empty");
    let scene = write_scene(&dir, CUBE_OBJ, "time,x,y,z,qx,qy,qz,qw\n");
    let out = apo(&["analyze", scene.to_str().expect("utf-8"), "--frame", "1"]);
    assert_diagnosed(&out, &["held.csv"]);
    let scene = write_scene(&dir, CUBE_OBJ, ON_TOP);
    let inches = std::fs::read_to_string(&scene)
        .expect("read")
        .replace("units = \"mm\"", "units = \"inch\"");
    std::fs::write(&scene, inches).expect("write");
    let out = apo(&["analyze", scene.to_str().expect("utf-8"), "--frame", "1"]);
    assert_diagnosed(&out, &["inch"]);
}

#[test]
fn a_missing_demonstration_is_diagnosed() {
    let out = apo(&["analyze", "no/such/scene.toml", "--frame", "1"]);
    assert_diagnosed(&out, &["no/such/scene.toml"]);
}

#[test]
fn a_well_formed_scene_of_the_test_models_analyses() {
    let dir = scratch("ok");
    let scene = write_scene(&dir, CUBE_OBJ, ON_TOP);
    let out = apo(&["analyze", scene.to_str().expect("utf-8"), "--frame", "1"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(text(&out.stdout).contains("t(2,1,0) r(1,2,0)"));
}

#[test]
fn bad_usage_exits_with_2() {
    assert_eq!(apo(&["analyze"]).status.code(), Some(2));
    assert_eq!(apo(&["no-such-command"]).status.code(), Some(2));
}

#[test]
fn a_scene_missing_a_key_or_a_model_is_diagnosed() {
    let dir = scratch("missing");
    let scene = write_scene(&dir, CUBE_OBJ, ON_TOP);
    let original = std::fs::read_to_string(&scene).expect("read");
    std::fs::write(&scene, original.replace("held = \"held\"\n", "")).expect("write");
    let out = apo(&["analyze", scene.to_str().expect("utf-8"), "--frame", "1"]);
    assert_diagnosed(&out, &["held"]);
    std::fs::write(&scene, original.replace("table.obj", "gone.obj")).expect("write");
    let out = apo(&["analyze", scene.to_str().expect("utf-8"), "--frame", "1"]);
    assert_diagnosed(&out, &["gone.obj"]);
}

#[test]
fn the_readable_report_is_stable() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/t-slot/scene.toml");
    let cli = apo::cli::Cli::try_parse_from(["apo", "analyze", scene, "--frame", "20"])
        .expect("arguments parse");
    insta::assert_snapshot!(apo::cli::run(cli).expect("analysis succeeds").stdout);
}

#[test]
fn the_demo_compiles_checks_runs_and_plots_a_shipped_example() {
    let dir = std::env::temp_dir().join(format!("apo-demo-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_apo"))
        .args(["demo", "--out"])
        .arg(&dir)
        .output()
        .expect("apo runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(
        output.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for step in [
        "1. demonstration",
        "2. compile",
        "3. check",
        "4. run in the simulator",
        "success in",
    ] {
        assert!(stdout.contains(step), "{step}: {stdout}");
    }
    // The program is the compiled t-slot task, canonical and checked.
    let program = std::fs::read_to_string(dir.join("program.skill")).expect("program");
    assert!(
        program.contains("slide dir") && program.contains("precise"),
        "{program}"
    );
    // The force plot marks every statement of the run.
    let svg = std::fs::read_to_string(dir.join("force.svg")).expect("force plot");
    assert!(svg.starts_with("<svg"));
    for label in [
        "1 make_contact",
        "2 slide",
        "3 move_precise",
        "4 make_contact",
    ] {
        assert!(svg.contains(label), "{label}");
    }
    let trace = std::fs::read_to_string(dir.join("trace.csv")).expect("trace");
    assert!(trace.lines().count() > 1000);
    assert!(dir.join("timeline.svg").exists() && dir.join("report.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_reports_the_clearance_the_simulator_gave_a_zero_clearance_fit() {
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_apo"))
        .args(["run", "examples/peg_in_hole.skill"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("apo runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(0), "{stdout}{stderr}");
    assert!(stdout.contains("success"), "{stdout}");
    assert!(
        stderr.contains("let contacts rest up to 0.05 mm deep")
            && stderr.contains("zero-clearance fit"),
        "{stderr}"
    );
}

/// `apo world` of the t-slot test program into a scratch directory `name`, with `options`.
fn world_of_t_slot(name: &str, options: &[&str]) -> (Output, PathBuf) {
    let path = scratch(name).join("world.json");
    let mut args = vec![
        "world",
        "tests/exec_programs/t_slot.skill",
        "-o",
        path.to_str().unwrap(),
    ];
    args.extend(options);
    (apo(&args), path)
}

#[test]
fn the_world_of_a_program_is_written_as_convex_pieces() {
    let (out, path) = world_of_t_slot("world", &["--friction", "0.3", "--clearance", "0.2"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let world: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("written")).expect("JSON");
    assert_eq!(world["format"], "apo-world");
    assert_eq!(world["friction"], 0.3);
    // The T-peg is two boxes, the U-block three; the stem is 35 mm less the clearance.
    let held = world["held"]["pieces"].as_array().expect("pieces");
    assert_eq!(held.len(), 2);
    assert_eq!(world["environment"]["pieces"].as_array().unwrap().len(), 3);
    let widths: Vec<f64> = held
        .iter()
        .map(|piece| {
            let xs: Vec<f64> = piece["vertices"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v[0].as_f64().unwrap())
                .collect();
            xs.iter().cloned().fold(f64::MIN, f64::max)
                - xs.iter().cloned().fold(f64::MAX, f64::min)
        })
        .collect();
    assert!(widths.iter().any(|w| (w - 34.8).abs() < 1e-9), "{widths:?}");
    assert_eq!(world["start"].as_array().map(Vec::len), Some(7));
}

#[test]
fn bad_world_options_are_diagnosed_and_write_nothing() {
    let (out, path) = world_of_t_slot("bad-world", &["--friction", "-1"]);
    assert_diagnosed(
        &out,
        &["friction coefficient must be a non-negative number"],
    );
    // More clearance than the 35 mm stem has: the part would vanish.
    let out = apo(&[
        "run",
        "tests/exec_programs/t_slot.skill",
        "--clearance",
        "80",
    ]);
    assert_diagnosed(&out, &["cannot give", "changes the solid"]);
    assert!(!path.exists());
}

#[test]
fn a_run_with_friction_and_clearance_reports_its_statements() {
    let out = apo(&[
        "run",
        "tests/exec_programs/box_corner.skill",
        "--friction",
        "0.3",
        "--clearance",
        "0.2",
        "--json",
    ]);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(
        report["statements"].as_array().map(Vec::len),
        Some(3),
        "{report}"
    );
}

#[test]
fn a_dense_stream_compiles_to_states_that_check_at_the_poses_the_program_writes() {
    // The t-slot at 360 Hz with 0.05 mm / 0.025° of noise, its tolerance estimated (0.18 mm):
    // the slot state's indices, cached at the frame that first showed its relation and computed
    // at the unrounded pose, differed from `apo check`'s at the declared pose, and the repair
    // merged the state away (three statements instead of four): seed 1. In seed 4 the slot
    // state lost the hysteresis to flickers that had only lost some of its contacts.
    for seed in ["1", "4"] {
        dense_t_slot_compiles_without_a_repair(seed);
    }
}

fn dense_t_slot_compiles_without_a_repair(seed: &str) {
    let dir = scratch(&format!("dense-t-slot-{seed}"));
    let dir_text = dir.to_str().expect("utf-8 path");
    let out = apo(&[
        "example",
        "t-slot",
        dir_text,
        "--noise",
        "0.05,0.025",
        "--seed",
        seed,
        "--frames",
        "1945",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let scene = dir.join("scene.toml");
    let declared = std::fs::read_to_string(&scene).expect("scene");
    let estimated: String = declared
        .lines()
        .filter(|line| !line.starts_with("tolerance"))
        .map(|line| format!("{line}\n"))
        .collect();
    std::fs::write(&scene, estimated).expect("scene without a tolerance");
    let program = dir.join("t-slot.skill");
    let out = apo(&[
        "compile",
        scene.to_str().expect("utf-8"),
        "-o",
        program.to_str().expect("utf-8"),
    ]);
    let printed = text(&out.stdout) + &text(&out.stderr);
    assert!(out.status.success(), "seed {seed}: {printed}");
    assert!(printed.contains("estimated"), "seed {seed}: {printed}");
    assert!(!printed.contains("repair"), "seed {seed}: {printed}");
    let skills: Vec<&str> = ["make_contact", "slide", "move_precise", "make_contact"].to_vec();
    let found: Vec<&str> = printed
        .lines()
        .filter_map(|line| line.trim_start().strip_prefix("frame"))
        .filter_map(|rest| rest.split_whitespace().nth(1))
        .collect();
    assert_eq!(found, skills, "seed {seed}: {printed}");
}

/// `scene` compiled into `dir` (a scratch directory's name): the program's path.
fn compiled(scene: &Path, dir: &str) -> PathBuf {
    let program = scratch(dir).join("program.skill");
    let out = apo(&[
        "compile",
        scene.to_str().expect("utf-8"),
        "-o",
        program.to_str().expect("utf-8"),
    ]);
    assert!(out.status.success(), "{dir}: {}", text(&out.stderr));
    program
}

/// `apo run program args…`: whether it succeeded, its statements' outcomes and all it printed.
fn run_outcomes(program: &Path, args: &[&str]) -> (bool, Vec<String>, String) {
    let mut all = vec!["run", program.to_str().expect("utf-8")];
    all.extend_from_slice(args);
    let out = apo(&all);
    let printed = text(&out.stdout) + &text(&out.stderr);
    let outcomes = printed
        .lines()
        .filter_map(|line| line.split_whitespace().nth(2))
        .filter(|word| ["reached", "recovered", "failed"].contains(word))
        .map(str::to_string)
        .collect();
    (out.status.success(), outcomes, printed)
}

#[test]
fn the_tight_pegs_noisy_recordings_compile_to_programs_that_run_with_and_without_friction() {
    // Compiled from noisy recordings, the depart's direction is a few thousandths off the far
    // wall it keeps; taken as not tangent to it, the wall went unpressed, the peg sprang off it
    // as the wrist unloaded and stayed on the rim the depart was to leave (seeds 1, 4 and 6 of
    // BENCHMARKS.md's ten failed there). And pushed down the far wall force-free across it,
    // without friction the peg drifted into a side wall 0.25 mm away (seeds 1, 2, 4 and 9).
    for (seed, friction) in [("1", "0.3"), ("4", "0.3"), ("6", "0.3")]
        .into_iter()
        .chain(["1", "2", "4", "9"].map(|seed| (seed, "0")))
    {
        let name = format!("tight-peg-{seed}-{friction}");
        let dir = scratch(&name);
        let dir_text = dir.to_str().expect("utf-8 path");
        let out = apo(&["example", "tight-square-peg", dir_text, "--seed", seed]);
        assert!(out.status.success(), "{}", text(&out.stderr));
        let program = compiled(&dir.join("scene.toml"), &format!("{name}-program"));
        let (success, outcomes, printed) = run_outcomes(&program, &["--friction", friction]);
        assert!(success, "seed {seed}, μ {friction}: {printed}");
        assert_eq!(
            outcomes,
            vec!["reached"; 7],
            "seed {seed}, μ {friction}: {printed}"
        );
    }
}

#[test]
fn the_tight_peg_started_off_the_holes_line_is_steered_into_it_along_the_rim() {
    // Started 2 mm / 2° off, the peg slid along the rim 0.8 mm to the side of a hole only
    // 0.5 mm wider than it, held across its slide where it landed, and passed over the hole
    // (seeds 2, 3 and 5 at μ 0.3 failed so); steered across into the target's region, it
    // drops in.
    let scene = Path::new("examples/tight-square-peg/scene.toml");
    let program = compiled(scene, "tight-peg-perturbed");
    for (seed, printed) in succeeding_perturbed_runs(&program, &["--friction", "0.3"], &[2, 3, 5]) {
        assert!(
            printed.contains("final state `s7`"),
            "seed {seed}: {printed}"
        );
    }
}

/// `apo run program options… --perturb 2mm,2deg --seed N` for each of `seeds`, each asserted to
/// succeed: the seeds and what each printed.
fn succeeding_perturbed_runs(
    program: &Path,
    options: &[&str],
    seeds: &[u64],
) -> Vec<(u64, String)> {
    seeds
        .iter()
        .map(|&seed| {
            let seed_text = seed.to_string();
            let mut args = options.to_vec();
            args.extend(["--perturb", "2mm,2deg", "--seed", &seed_text]);
            let (success, _, printed) = run_outcomes(program, &args);
            assert!(success, "seed {seed}: {printed}");
            (seed, printed)
        })
        .collect()
}

#[test]
fn a_t_peg_that_settles_onto_the_tower_while_it_slides_has_not_reached_the_edge() {
    // At μ 0.6, started 2 mm / 2° off, the T-peg lands on one corner with the pressed corner
    // 0.5 mm above the tower top; turned back by the friction on the wrist as it slides, that
    // corner settles onto the top, which counted as sinking 0.5 mm (its support giving way)
    // while the stem was still over the tower (seeds 2, 4 and 10 failed so).
    let scene = Path::new("examples/t-slot/scene.toml");
    let program = compiled(scene, "t-slot-settling");
    let options = ["--friction", "0.6", "--clearance", "0.2"];
    succeeding_perturbed_runs(&program, &options, &[2, 4, 10]);
}

#[test]
fn a_depart_that_breaks_free_of_a_stick_is_verified_where_the_part_comes_to_rest() {
    // At μ 0.6 the tight peg sticks on its way up the far wall until the wrist pulls 5.7 N,
    // then springs 2.8 mm in 20 ms: its depart's distance was reached in flight, off the wall,
    // and the retry went another depart's length out of the hole.
    let scene = Path::new("examples/tight-square-peg/scene.toml");
    let program = compiled(scene, "tight-peg-sticking");
    let (success, outcomes, printed) = run_outcomes(&program, &["--friction", "0.6"]);
    assert!(success, "{printed}");
    assert_eq!(outcomes, vec!["reached"; 7], "{printed}");
}

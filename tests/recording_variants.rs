//! Variants of the real recording. Moved rigidly (both parts by one transform), it compiles to
//! the same program, which runs to the seated state. With 0.3 mm / 0.15° more noise on the peg it
//! compiles to the paper's seven statements.
//!
//! As a dense 360 Hz stream (each scene held for 300 frames with fresh
//! 0.05 mm / 0.03° tracking noise on both parts, as a demonstrator pausing in front of a tracker
//! records it), written as a scene TOML with one trajectory CSV per part and as an APO pose list
//! (no times). Both compile to the paper's seven statements at the sparse recording's scenes: the
//! scene after `apo compile` has repaired the two states `apo check` rejects (the peg at the
//! slot's mouth, held for 300 frames each) by merging them into their neighbour; the pose list
//! with no repair, since without times a snapshot held for many frames counts once.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use apo::geom::{na, Pose};
use apo::synth::Gaussian;
use clap::Parser;

const HOLD: usize = 300;

/// The sparse recording's program: each statement with the scene its target state starts in.
const PAPERS_SEVEN: [(&str, usize); 7] = [
    ("make_contact", 13),
    ("slide", 20),
    ("move", 20),
    ("make_contact", 23),
    ("slide_rot", 33),
    ("move_precise", 33),
    ("make_contact", 38),
];
const RATE: f64 = 360.0;

fn recording() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/apo-viewer/peg_in_hole.pose.list")
}

/// The noisy world poses of the peg and the hole, frame by frame.
fn dense_poses() -> Vec<(Pose, Pose)> {
    let demonstration = apo::observe::load(&recording()).expect("the real recording loads");
    let mut random = Gaussian::new(11);
    let mut poses = Vec::new();
    for scene in &demonstration.frames {
        for _ in 0..HOLD {
            let peg = random.pose(&scene.held_world, 0.05, 0.03);
            let hole = random.pose(&scene.environment_world, 0.05, 0.03);
            poses.push((peg, hole));
        }
    }
    poses
}

fn models() -> PathBuf {
    recording()
        .parent()
        .expect("folder")
        .canonicalize()
        .expect("models")
}

/// The same stream as an APO pose list.
fn write_dense_pose_list(dir: &Path) -> PathBuf {
    write_pose_list(&dir.join("dense.pose.list"), &dense_poses())
}

/// An APO pose list at `path`: models, then per scene the peg (flag 2) and the hole (flag 0) as
/// position and axis–angle.
fn write_pose_list(path: &Path, poses: &[(Pose, Pose)]) -> PathBuf {
    let models = models();
    let mut text = format!(
        "No of Models: 2\n{}\n{}\n\nNo of Scenes: {}\n",
        models.join("peg.step").display(),
        models.join("hole.step").display(),
        poses.len()
    );
    for (peg, hole) in poses {
        for (flag, pose) in [(2, peg), (0, hole)] {
            let t = pose.translation.vector;
            let (axis, angle) = pose
                .rotation
                .axis_angle()
                .unwrap_or((na::Vector3::x_axis(), 0.0));
            let _ = writeln!(
                text,
                "{flag} {:.6} {:.6} {:.6} {:.7} {:.7} {:.7} {angle:.7}",
                t.x, t.y, t.z, axis.x, axis.y, axis.z
            );
        }
        text.push('\n');
    }
    std::fs::write(path, text).expect("write");
    path.to_path_buf()
}

/// The sparse recording's world poses of the peg and the hole, scene by scene.
fn sparse_poses() -> Vec<(Pose, Pose)> {
    let demonstration = apo::observe::load(&recording()).expect("the real recording loads");
    demonstration
        .frames
        .iter()
        .map(|f| (f.held_world, f.environment_world))
        .collect()
}

fn write_dense_scene(dir: &Path) -> PathBuf {
    let header = "time,x,y,z,qx,qy,qz,qw\n";
    let (mut peg_csv, mut hole_csv) = (String::from(header), String::from(header));
    let row = |csv: &mut String, time: f64, pose: &Pose| {
        let (t, q) = (pose.translation.vector, pose.rotation.quaternion());
        let _ = writeln!(
            csv,
            "{time:.6},{:.5},{:.5},{:.5},{:.8},{:.8},{:.8},{:.8}",
            t.x, t.y, t.z, q.i, q.j, q.k, q.w
        );
    };
    for (frame, (peg, hole)) in dense_poses().iter().enumerate() {
        let time = frame as f64 / RATE;
        row(&mut peg_csv, time, peg);
        row(&mut hole_csv, time, hole);
    }
    std::fs::write(dir.join("peg.csv"), peg_csv).expect("write");
    std::fs::write(dir.join("hole.csv"), hole_csv).expect("write");
    let models = models();
    let scene = format!(
        "units = \"mm\"\nheld = \"peg\"\nenvironment = \"hole\"\n\n\
         [objects.peg]\nmodel = \"{peg}\"\ntrajectory = \"peg.csv\"\n\n\
         [objects.hole]\nmodel = \"{hole}\"\ntrajectory = \"hole.csv\"\n",
        peg = models.join("peg.step").display(),
        hole = models.join("hole.step").display(),
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, scene).expect("write");
    path
}

/// `apo compile` of `demo` in `dir`: its output and the report's statements with the scene
/// (of the sparse recording) each starts in; the program is checked clean.
fn compile(
    dir: &Path,
    demo: &Path,
    frames_per_scene: usize,
) -> (apo::cli::Output, serde_json::Value, Vec<(String, usize)>) {
    let program = dir.join("program.skill");
    let report = dir.join("report.json");
    let args = [
        "apo".to_string(),
        "compile".into(),
        demo.display().to_string(),
        "-o".into(),
        program.display().to_string(),
        "--report".into(),
        report.display().to_string(),
    ];
    let output =
        apo::cli::run(apo::cli::Cli::try_parse_from(args).expect("arguments")).expect("compiles");
    assert_eq!(output.status, 0, "{}", output.stderr);
    let checked = apo::check::check_program(
        &program,
        &mut apo::check::AnalysisGeometry { tolerance: None },
    )
    .expect("program reads");
    assert!(!checked.has_errors(), "{}", checked.render());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("JSON");
    let statements = json["transitions"]
        .as_array()
        .expect("transitions")
        .iter()
        .map(|t| {
            let frame = t["frame"].as_u64().expect("frame") as usize;
            (
                t["statement"].as_str().expect("name").to_string(),
                (frame - 1) / frames_per_scene + 1,
            )
        })
        .collect();
    (output, json, statements)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("apo-dense-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Statements and their scenes match, each scene within one of the expected.
fn assert_statements(statements: &[(String, usize)], expected: &[(&str, usize)]) {
    let names: Vec<&str> = statements.iter().map(|(s, _)| s.as_str()).collect();
    let wanted: Vec<&str> = expected.iter().map(|(s, _)| *s).collect();
    assert_eq!(names, wanted, "{statements:?}");
    for ((_, scene), (_, want)) in statements.iter().zip(expected) {
        assert!(scene.abs_diff(*want) <= 1, "{statements:?}");
    }
}

#[test]
fn a_dense_stream_of_the_real_recording_compiles_to_the_papers_seven_statements_and_runs() {
    let dir = scratch("scene");
    let scene = write_dense_scene(&dir);
    let (output, json, statements) = compile(&dir, &scene, HOLD);
    assert_statements(&statements, &PAPERS_SEVEN);

    // Averaged over its noise window, scene 31 (the peg at the slot's mouth, one side only) and
    // scene 32 are each a state of their own at 300 frames, and `apo check` rejects both: each
    // is merged into its neighbour, and said so.
    let repairs: Vec<&str> = output
        .stdout
        .lines()
        .filter(|l| l.trim_start().starts_with("repair: merged"))
        .collect();
    let scene_of = |first: usize| (first - 1) / HOLD + 1;
    let first_frame = |line: &str| -> usize {
        line.split("frames ")
            .nth(1)
            .and_then(|rest| rest.split('-').next())
            .and_then(|n| n.parse().ok())
            .expect("a frame range")
    };
    let repaired: Vec<usize> = repairs.iter().map(|r| scene_of(first_frame(r))).collect();
    assert_eq!(repaired, [31, 32], "{}", output.stdout);
    assert!(
        output
            .stdout
            .contains("the deepest penetration of the poses averaged over 64 frames"),
        "{}",
        output.stdout
    );
    let merges = json["merged"].as_array().expect("merges");
    let with = |text: &str| {
        merges
            .iter()
            .filter(|m| m["reason"].as_str().is_some_and(|r| r.contains(text)))
            .collect::<Vec<_>>()
    };
    assert_eq!(
        with("to repair the program").len(),
        2,
        "the report records the repairs"
    );
    // Scene 30 (the turning peg, a singular contact appearing in some of its frames) is
    // explained by the contacts of its neighbours, and the report says so.
    assert!(!with("analysed onto the contacts of a neighbouring state").is_empty());
    assert_runs_with_every_statement_reached(&dir.join("program.skill"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_same_dense_stream_as_a_pose_list_compiles_to_the_same_seven_statements_and_runs() {
    let dir = scratch("list");
    let list = write_dense_pose_list(&dir);
    let (output, _, statements) = compile(&dir, &list, HOLD);
    // Without times, a snapshot held for 300 frames counts once towards persistence.
    assert!(!output.stdout.contains("repair:"), "{}", output.stdout);
    assert_statements(&statements, &PAPERS_SEVEN);
    assert_runs_with_every_statement_reached(&dir.join("program.skill"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `program` runs on the simulator to its last state with no statement recovered.
fn assert_runs_with_every_statement_reached(program: &Path) {
    let (success, printed) = run(program);
    assert!(success, "{printed}");
    assert!(!printed.contains("recovered"), "{printed}");
}

/// Runs `program` on the simulator: whether it succeeded, and what it printed.
fn run(program: &Path) -> (bool, String) {
    let args = [
        "apo".to_string(),
        "run".into(),
        program.display().to_string(),
    ];
    let output =
        apo::cli::run(apo::cli::Cli::try_parse_from(args).expect("arguments")).expect("runs");
    (output.status == 0, output.stdout + &output.stderr)
}

#[test]
fn the_real_recording_moved_rigidly_compiles_to_the_same_program_and_runs() {
    let mut random = Gaussian::new(5);
    for k in 0..3 {
        let dir = scratch(&format!("rigid-{k}"));
        let axis = na::Unit::try_new(random.vector(1.0), 1e-12).unwrap_or(na::Vector3::z_axis());
        let moved = Pose::from_parts(
            na::Translation3::from(random.vector(500.0)),
            na::UnitQuaternion::from_axis_angle(&axis, random.next() * 2.0),
        );
        let poses: Vec<(Pose, Pose)> = sparse_poses()
            .iter()
            .map(|(peg, hole)| (moved * peg, moved * hole))
            .collect();
        let list = write_pose_list(&dir.join("moved.pose.list"), &poses);
        let (_, _, statements) = compile(&dir, &list, 1);
        assert_statements(&statements, &PAPERS_SEVEN);
        assert_runs_with_every_statement_reached(&dir.join("program.skill"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn the_real_recording_with_more_noise_compiles_to_the_papers_seven_statements() {
    for seed in 1..=5 {
        let dir = scratch(&format!("noisier-{seed}"));
        let mut random = Gaussian::new(100 + seed);
        let poses: Vec<(Pose, Pose)> = sparse_poses()
            .iter()
            .map(|(peg, hole)| (random.pose(peg, 0.3, 0.15), *hole))
            .collect();
        let list = write_pose_list(&dir.join("noisier.pose.list"), &poses);
        let (_, _, statements) = compile(&dir, &list, 1);
        assert_statements(&statements, &PAPERS_SEVEN);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn a_dense_stream_is_averaged_once_whichever_way_it_is_loaded() {
    // `apo check` and `apo run` load a scene without asking why its tolerance is what it is;
    // they must analyse the same averaged poses at the same tolerance as `apo compile` (the
    // plain load once averaged, then handed the stream to the estimating load to average).
    let dir = scratch("loaded-once");
    let scene = write_dense_scene(&dir);
    let (estimating, choice) =
        apo::analysis::Scene::load_estimating(&scene, None).expect("the stream loads");
    let plain = apo::analysis::Scene::load(&scene, None).expect("the stream loads");
    assert_eq!(choice.smoothing.window, 64);
    assert_eq!(plain.analyzer.settings().tolerance, choice.value);
    assert_eq!(plain.demonstration, estimating.demonstration);
    let _ = std::fs::remove_dir_all(&dir);
}

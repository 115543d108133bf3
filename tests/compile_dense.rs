//! The real recording as a dense 360 Hz stream (each scene held for 300 frames with fresh
//! 0.05 mm / 0.03° tracking noise on both parts, as a demonstrator pausing in front of a tracker
//! records it), written as a scene TOML with one trajectory CSV per part: `apo compile` repairs
//! the program that `apo check` rejects by merging the rejected states into their neighbours,
//! says so, and writes a program that checks.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use apo::geom::{na, Pose};
use apo::synth::Gaussian;
use clap::Parser;

const HOLD: usize = 300;
const RATE: f64 = 360.0;

fn recording() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/apo-viewer/peg_in_hole.pose.list")
}

/// `pose` with Gaussian noise: `millimetres` per axis, `degrees` about a random axis.
fn noisy(pose: &Pose, random: &mut Gaussian, millimetres: f64, degrees: f64) -> Pose {
    let axis = na::Unit::try_new(random.vector(1.0), 1e-12).unwrap_or(na::Vector3::x_axis());
    let turn = na::UnitQuaternion::from_axis_angle(&axis, random.next() * degrees.to_radians());
    Pose::from_parts(
        na::Translation3::from(pose.translation.vector + random.vector(millimetres)),
        turn * pose.rotation,
    )
}

fn write_dense_scene(dir: &Path) -> PathBuf {
    let demonstration = apo::observe::load(&recording()).expect("the real recording loads");
    let mut random = Gaussian::new(11);
    let header = "time,x,y,z,qx,qy,qz,qw\n";
    let (mut peg, mut hole) = (String::from(header), String::from(header));
    let row = |csv: &mut String, time: f64, pose: &Pose| {
        let (t, q) = (pose.translation.vector, pose.rotation.quaternion());
        let _ = writeln!(
            csv,
            "{time:.6},{:.5},{:.5},{:.5},{:.8},{:.8},{:.8},{:.8}",
            t.x, t.y, t.z, q.i, q.j, q.k, q.w
        );
    };
    let mut frame = 0;
    for scene in &demonstration.frames {
        for _ in 0..HOLD {
            let time = frame as f64 / RATE;
            row(
                &mut peg,
                time,
                &noisy(&scene.held_world, &mut random, 0.05, 0.03),
            );
            row(
                &mut hole,
                time,
                &noisy(&scene.environment_world, &mut random, 0.05, 0.03),
            );
            frame += 1;
        }
    }
    std::fs::write(dir.join("peg.csv"), peg).expect("write");
    std::fs::write(dir.join("hole.csv"), hole).expect("write");
    let models = recording()
        .parent()
        .expect("folder")
        .canonicalize()
        .expect("models");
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

#[test]
fn a_dense_stream_of_the_real_recording_compiles_after_repairs_and_checks() {
    let dir = std::env::temp_dir().join(format!("apo-dense-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    let scene = write_dense_scene(&dir);
    let program = dir.join("program.skill");
    let report = dir.join("report.json");
    let args = [
        "apo".to_string(),
        "compile".into(),
        scene.display().to_string(),
        "-o".into(),
        program.display().to_string(),
        "--report".into(),
        report.display().to_string(),
    ];
    let output =
        apo::cli::run(apo::cli::Cli::try_parse_from(args).expect("arguments")).expect("compiles");
    assert_eq!(output.status, 0, "{}", output.stderr);

    // Scenes 31 and 32 (the peg at the slot's mouth, one side only) are states of their own at
    // 300 frames each, and `apo check` rejects their indices: both are merged, and said so.
    let repairs: Vec<&str> = output
        .stdout
        .lines()
        .filter(|l| l.trim_start().starts_with("repair: merged"))
        .collect();
    assert_eq!(repairs.len(), 2, "{}", output.stdout);
    let scene_of = |line: &str| {
        let first: usize = line
            .split("frames ")
            .nth(1)
            .and_then(|rest| rest.split('-').next())
            .and_then(|n| n.parse().ok())
            .expect("a frame range");
        (first - 1) / HOLD + 1
    };
    assert_eq!(scene_of(repairs[0]), 31, "{repairs:?}");
    assert_eq!(scene_of(repairs[1]), 32, "{repairs:?}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("JSON");
    let repaired = json["merged"]
        .as_array()
        .expect("merges")
        .iter()
        .filter(|m| {
            m["reason"]
                .as_str()
                .is_some_and(|r| r.contains("to repair the program"))
        })
        .count();
    assert_eq!(repaired, 2, "the report records the repairs");

    // The written program checks clean on the scene's geometry.
    let checked = apo::check::check_program(
        &program,
        &mut apo::check::AnalysisGeometry { tolerance: None },
    )
    .expect("program reads");
    assert!(!checked.has_errors(), "{}", checked.render());

    // The approach, the slide along the tower, the move past its edge and the landing on the
    // slot's rim come at the scenes the sparse recording gives (13, 20, 20, 23 ± 1) ...
    let statements: Vec<(String, usize)> = json["transitions"]
        .as_array()
        .expect("transitions")
        .iter()
        .map(|t| {
            let frame = t["frame"].as_u64().expect("frame") as usize;
            (
                t["statement"].as_str().expect("name").to_string(),
                (frame - 1) / HOLD + 1,
            )
        })
        .collect();
    let names: Vec<&str> = statements.iter().map(|(s, _)| s.as_str()).collect();
    assert_eq!(
        &names[..4],
        ["make_contact", "slide", "move", "make_contact"]
    );
    for ((_, scene), expected) in statements.iter().zip([13, 20, 20, 23]) {
        assert!(scene.abs_diff(expected) <= 1, "{statements:?}");
    }
    // ... and it ends seated by a make_contact at scene 37 or 38. (The turn upright is not yet
    // the paper's slide_rot at scene 33: scene 30 reads as a singular state of its own.)
    assert_eq!(
        statements.last().map(|(s, _)| s.as_str()),
        Some("make_contact")
    );
    assert!(statements
        .last()
        .is_some_and(|(_, scene)| scene.abs_diff(38) <= 1));
    let _ = std::fs::remove_dir_all(&dir);
}

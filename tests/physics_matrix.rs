//! Programs on real physics: the real recording's compiled program and the paper's
//! `examples/peg_in_hole.skill`, unperturbed and from 20 start poses perturbed by up to 2 mm / 2°,
//! on apo's simulator with friction and a held part 0.2 mm smaller than its model, and on the
//! MuJoCo arm driver (`drivers/mujoco/`, rigid-body dynamics with Coulomb friction) over the
//! remote-arm protocol (with the compiled tight square peg beside them there). The open-loop
//! replay of the demonstration runs beside them. The shipped examples run unperturbed on both.
//!
//! The unperturbed runs are tests of `cargo test`; the 20-seed matrices take minutes and are
//! `#[ignore]`d: `cargo test --release --test physics_matrix -- --ignored` runs them. A MuJoCo
//! run takes about 14 s, so the 120 of its matrix take some fifteen minutes on two cores:
//! `APO_MUJOCO_SEEDS=N` runs seeds 1..=N instead of 20, with the thresholds in proportion
//! (rounded up), which is what `.ci/run` does. Every run is a process of the `apo` binary, as a
//! user would start it; two at a time.

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, OnceLock};

const APO: &str = env!("CARGO_BIN_EXE_apo");
const CLEARANCE: &str = "0.2";
const SEEDS: u64 = 20;

/// How many seeds the MuJoCo matrices run (`APO_MUJOCO_SEEDS`, default 20).
fn mujoco_seeds() -> u64 {
    std::env::var("APO_MUJOCO_SEEDS")
        .ok()
        .and_then(|n| n.parse().ok())
        .filter(|&n| (1..=SEEDS).contains(&n))
        .unwrap_or(SEEDS)
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn recording() -> PathBuf {
    root().join("../shared/data/apo-viewer/peg_in_hole.pose.list")
}

fn scratch() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("apo-physics-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch directory");
    dir
}

/// The real recording compiled at 3 mm (once per test process).
fn compiled_recording() -> &'static Path {
    static PROGRAM: OnceLock<PathBuf> = OnceLock::new();
    PROGRAM.get_or_init(|| compile(&recording(), &["--tolerance", "3"], "real"))
}

/// `source` compiled with `args` into the scratch directory's `name.skill`.
fn compile(source: &Path, args: &[&str], name: &str) -> PathBuf {
    let program = scratch().join(format!("{name}.skill"));
    let output = Command::new(APO)
        .arg("compile")
        .args(args)
        .arg("-o")
        .arg(&program)
        .arg(source)
        .output()
        .expect("apo compile starts");
    assert!(
        output.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    program
}

fn papers_program() -> PathBuf {
    root().join("examples/peg_in_hole.skill")
}

/// How a run starts: unperturbed, or from a seed's perturbation of 2 mm / 2°.
fn start_args(seed: Option<u64>) -> Vec<String> {
    seed.map_or_else(Vec::new, |seed| {
        vec![
            "--perturb".into(),
            "2mm,2deg".into(),
            "--seed".into(),
            seed.to_string(),
        ]
    })
}

/// `apo run` (or `apo replay` for a demonstration) with `args`; whether it succeeded, and its
/// output for the failure message.
fn apo(command: &str, source: &Path, args: &[String]) -> (bool, String) {
    let output = Command::new(APO)
        .arg(command)
        .arg(source)
        .args(args)
        .output()
        .expect("apo starts");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    (output.status.success(), text)
}

/// On apo's simulator at friction `mu` (a replay of the real recording at its 3 mm tolerance).
fn on_sim(command: &str, source: &Path, mu: f64, seed: Option<u64>) -> (bool, String) {
    let mut args: Vec<String> = if command == "replay" {
        vec!["--tolerance".into(), "3".into()]
    } else {
        Vec::new()
    };
    args.extend([
        "--friction".into(),
        mu.to_string(),
        "--clearance".into(),
        CLEARANCE.into(),
    ]);
    args.extend(start_args(seed));
    apo(command, source, &args)
}

/// The MuJoCo driver's virtual environment, set up once (quick when `.ci/run` has done it).
fn driver_python() -> &'static Path {
    static PYTHON: OnceLock<PathBuf> = OnceLock::new();
    PYTHON.get_or_init(|| {
        let driver = root().join("drivers/mujoco");
        let status = Command::new(driver.join("setup.sh"))
            .stdout(Stdio::null())
            .status()
            .expect("drivers/mujoco/setup.sh starts");
        assert!(status.success(), "drivers/mujoco/setup.sh failed");
        driver.join(".venv/bin/python")
    })
}

/// `program`'s world (its parts as convex pieces, 0.2 mm clearance) at friction `mu`, written
/// once per program and coefficient.
fn world(program: &Path, mu: f64) -> PathBuf {
    static WORLDS: Mutex<Vec<(PathBuf, String, PathBuf)>> = Mutex::new(Vec::new());
    let mut worlds = WORLDS.lock().unwrap_or_else(|e| e.into_inner());
    let key = (program.to_path_buf(), mu.to_string());
    if let Some((_, _, path)) = worlds.iter().find(|(p, m, _)| (p, m) == (&key.0, &key.1)) {
        return path.clone();
    }
    let name = program
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("world");
    let path = scratch().join(format!("{name}-{mu}.json"));
    let output = Command::new(APO)
        .arg("world")
        .arg(program)
        .args(["--friction", &key.1, "--clearance", CLEARANCE, "-o"])
        .arg(&path)
        .output()
        .expect("apo world starts");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    worlds.push((key.0, key.1, path.clone()));
    path
}

/// A MuJoCo driver serving one session on a free port.
struct Driver {
    child: Child,
    address: String,
}

impl Driver {
    fn start(world: &Path) -> Driver {
        let mut child = Command::new(driver_python())
            .args(["-m", "apo_mujoco", "--world"])
            .arg(world)
            .args([
                "--port",
                "0",
                "--once",
                "--period",
                "0.002",
                "--substeps",
                "8",
            ])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("the MuJoCo driver starts");
        let mut first = String::new();
        let stdout = child.stdout.take().expect("stdout");
        BufReader::new(stdout)
            .read_line(&mut first)
            .expect("reads the driver's first line");
        let Some(address) = first.trim().strip_prefix("listening on ") else {
            let _ = child.kill();
            let mut stderr = String::new();
            if let Some(mut pipe) = child.stderr.take() {
                let _ = pipe.read_to_string(&mut stderr);
            }
            panic!("the MuJoCo driver did not start: {first:?} {stderr}");
        };
        Driver {
            address: address.to_string(),
            child,
        }
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// On the MuJoCo driver at friction `mu`.
fn on_mujoco(program: &Path, mu: f64, seed: Option<u64>) -> (bool, String) {
    let driver = Driver::start(&world(program, mu));
    // A generous reply deadline: two drivers and two apo processes share two cores here, and
    // this test is about physics, not latency.
    let mut args = vec![
        "--arm".to_string(),
        format!("remote:{}", driver.address),
        "--arm-timeout".to_string(),
        "5000".to_string(),
    ];
    args.extend(start_args(seed));
    apo("run", program, &args)
}

/// Runs `run(seed)` for seeds 1..=seeds, two at a time; the successes, and the failures'
/// first lines.
fn over_seeds(seeds: u64, run: impl Fn(u64) -> (bool, String) + Sync) -> (usize, Vec<String>) {
    let next = AtomicUsize::new(1);
    let failures = Mutex::new(Vec::new());
    let successes = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..2 {
            scope.spawn(|| loop {
                let seed = next.fetch_add(1, Ordering::SeqCst) as u64;
                if seed > seeds {
                    break;
                }
                let (success, text) = run(seed);
                if success {
                    successes.fetch_add(1, Ordering::SeqCst);
                } else {
                    let first = text
                        .lines()
                        .find(|l| l.contains('×') || l.contains("failed"))
                        .unwrap_or("")
                        .trim()
                        .to_string();
                    failures
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .push(format!("seed {seed}: {first}"));
                }
            });
        }
    });
    (
        successes.into_inner(),
        failures.into_inner().unwrap_or_else(|e| e.into_inner()),
    )
}

/// Asserts that at least `needed` of 20 seeds succeed (of `seeds`, in proportion, rounded up),
/// printing the row of the table.
fn assert_seeds(label: &str, seeds: u64, needed: u64, run: impl Fn(u64) -> (bool, String) + Sync) {
    let needed = (needed * seeds).div_ceil(SEEDS) as usize;
    let (successes, failures) = over_seeds(seeds, run);
    println!("{label}: {successes}/{seeds}");
    for failure in &failures {
        println!("  {failure}");
    }
    assert!(
        successes >= needed,
        "{label}: {successes}/{seeds} (needs {needed}): {failures:#?}"
    );
}

// ── unperturbed, in `cargo test` ───────────────────────────────────────────────────────────────

#[test]
fn both_programs_run_unperturbed_on_the_simulator_with_friction_and_clearance() {
    for mu in [0.0, 0.3, 0.6] {
        for program in [compiled_recording().to_path_buf(), papers_program()] {
            let (success, text) = on_sim("run", &program, mu, None);
            assert!(success, "{} at μ {mu}: {text}", program.display());
        }
    }
}

/// The shipped example `name` compiled from its scene (no tolerance given).
fn compiled_example(name: &str) -> PathBuf {
    compile(
        &root().join(format!("examples/{name}/scene.toml")),
        &[],
        name,
    )
}

#[test]
fn the_compiled_shipped_examples_run_on_the_simulator_with_friction_and_clearance() {
    for name in apo::synth::EXAMPLES {
        let program = compiled_example(name);
        // The t-slot's slide along the tower top tilts on the wrist under friction while its
        // stem is half over the slot: the slide must not take that for the end of its support.
        for mu in [0.3, 0.6] {
            let (success, text) = on_sim("run", &program, mu, None);
            assert!(success, "{name} at μ {mu}: {text}");
        }
    }
}

#[test]
fn both_programs_run_unperturbed_on_the_mujoco_driver_at_friction_0_3_and_0_6() {
    let programs = [compiled_recording().to_path_buf(), papers_program()];
    std::thread::scope(|scope| {
        let runs: Vec<_> = programs
            .iter()
            .map(|program| {
                scope.spawn(move || {
                    for mu in [0.3, 0.6] {
                        let (success, text) = on_mujoco(program, mu, None);
                        assert!(success, "{} at μ {mu}: {text}", program.display());
                    }
                })
            })
            .collect();
        for run in runs {
            run.join().expect("the runs pass");
        }
    });
}

#[test]
fn the_compiled_shipped_examples_run_unperturbed_on_the_mujoco_driver_at_friction_0_3_and_0_6() {
    // The tight square peg's slide drops off the hole's rim with its wrist ahead by what
    // friction stored, onto the far rim: it passed its singular target where its support ended.
    let programs: Vec<(&str, PathBuf)> = apo::synth::EXAMPLES
        .iter()
        .map(|name| (*name, compiled_example(name)))
        .collect();
    let runs: Vec<(&str, &Path, f64)> = programs
        .iter()
        .flat_map(|(name, program)| [0.3, 0.6].map(|mu| (*name, program.as_path(), mu)))
        .collect();
    let (successes, failures) = over_seeds(runs.len() as u64, |run| {
        let (name, program, mu) = runs[run as usize - 1];
        let (success, text) = on_mujoco(program, mu, None);
        // The failure's first line names the run (`over_seeds` reports only that line).
        (success, format!("{name} at μ {mu} failed: {text}"))
    });
    assert_eq!(successes, runs.len(), "{failures:#?}");
}

// ── the matrices, in `.ci/run` ─────────────────────────────────────────────────────────────────

#[test]
#[ignore = "minutes: .ci/run runs it"]
fn on_the_simulator_both_programs_succeed_from_19_of_20_perturbed_starts_at_every_friction() {
    for mu in [0.0, 0.3, 0.6] {
        let real = compiled_recording();
        assert_seeds(&format!("sim μ {mu}: real recording"), SEEDS, 19, |seed| {
            on_sim("run", real, mu, Some(seed))
        });
        let papers = papers_program();
        assert_seeds(
            &format!("sim μ {mu}: peg_in_hole.skill"),
            SEEDS,
            19,
            |seed| on_sim("run", &papers, mu, Some(seed)),
        );
        // The baseline, reported beside them: the demonstration replayed open-loop.
        let (replayed, _) =
            over_seeds(SEEDS, |seed| on_sim("replay", &recording(), mu, Some(seed)));
        println!("sim μ {mu}: open-loop replay {replayed}/{SEEDS}");
    }
}

/// Both programs and the tight square peg on the MuJoCo driver at friction `mu`: at least
/// `needed` of 20 seeds each.
fn mujoco_matrix(mu: f64, needed: u64) {
    let real = compiled_recording();
    assert_seeds(
        &format!("MuJoCo μ {mu}: real recording"),
        mujoco_seeds(),
        needed,
        |seed| on_mujoco(real, mu, Some(seed)),
    );
    let papers = papers_program();
    assert_seeds(
        &format!("MuJoCo μ {mu}: peg_in_hole.skill"),
        mujoco_seeds(),
        needed,
        |seed| on_mujoco(&papers, mu, Some(seed)),
    );
    let tight = compiled_example("tight-square-peg");
    assert_seeds(
        &format!("MuJoCo μ {mu}: tight-square-peg"),
        mujoco_seeds(),
        needed,
        |seed| on_mujoco(&tight, mu, Some(seed)),
    );
}

#[test]
#[ignore = "minutes: .ci/run runs it"]
fn on_the_mujoco_driver_both_programs_and_the_tight_peg_succeed_from_19_of_20_perturbed_starts_at_friction_0_3(
) {
    mujoco_matrix(0.3, 19);
}

#[test]
#[ignore = "minutes: .ci/run runs it"]
fn on_the_mujoco_driver_both_programs_and_the_tight_peg_succeed_from_15_of_20_perturbed_starts_at_friction_0_6(
) {
    mujoco_matrix(0.6, 15);
}

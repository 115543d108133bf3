//! `apo run PROGRAM` and `apo replay DEMO`: execute on an arm (the simulator, or a remote arm
//! over the protocol of docs/protocol.md) and report.

use std::path::Path;
use std::time::Duration;

use super::Output;
use crate::arm::remote::{RemoteArm, RemoteSettings};
use crate::arm::sim::{SimArm, SimSettings};
use crate::arm::world::{Parts, World, WorldOptions};
use crate::arm::{Arm, ArmError};
use crate::exec::{self, replay, ExecError, LoadedProgram, Perturbation, RunOptions, RunReport};
use crate::geom::Pose;
use crate::lang::Report;

/// Which arm to run on.
#[derive(Debug, Clone, PartialEq)]
pub enum ArmChoice {
    /// The in-process simulator.
    Sim,
    /// A remote arm at `HOST:PORT`.
    Remote(String),
}

/// Parses `--arm`: `sim` or `remote:HOST:PORT`.
pub fn parse_arm(arm: &str) -> Result<ArmChoice, String> {
    if arm == "sim" {
        return Ok(ArmChoice::Sim);
    }
    let Some(address) = arm.strip_prefix("remote:") else {
        return Err(format!("unknown arm `{arm}`"));
    };
    match address.rsplit_once(':') {
        Some((host, port)) if !host.is_empty() && port.parse::<u16>().is_ok() => {
            Ok(ArmChoice::Remote(address.to_string()))
        }
        _ => Err(format!("`{address}` is not `HOST:PORT`")),
    }
}

pub(super) fn check_arm(arm: &str) -> Result<ArmChoice, Output> {
    parse_arm(arm).map_err(|reason| Output {
        stdout: String::new(),
        stderr: format!(
            "error: bad --arm: {reason}\n  help: the arms are `sim` and `remote:HOST:PORT` (e.g. `remote:127.0.0.1:7070`, served by `apo serve-sim`)\n"
        ),
        status: 2,
    })
}

/// Connects to the remote arm and starts it with the held object at `start`.
fn connect(address: &str, common: &Common, start: &Pose) -> Result<RemoteArm, ArmError> {
    let settings = RemoteSettings {
        timeout: common.arm_timeout.map(Duration::from_millis),
        ..RemoteSettings::default()
    };
    let mut arm = RemoteArm::connect(address, &settings)?;
    arm.start(Some(start))?;
    Ok(arm)
}

/// Runs `body` on `arm`; when it ends in an error (the arm's or another), the arm is still told
/// to stop, as far as it can be.
fn stopping_on_error<T>(
    arm: &mut dyn Arm,
    body: impl FnOnce(&mut dyn Arm) -> Result<T, ExecError>,
) -> Result<T, ExecError> {
    let result = body(&mut *arm);
    if result.is_err() {
        let _ = arm.stop();
    }
    result
}

/// The clearance the simulator gave a zero-clearance fit, as a line for the output (empty when
/// it needed none).
pub(super) fn clearance_note(arm: &SimArm) -> String {
    let settings = arm.settings();
    match arm.allowance_ticks() {
        0 => String::new(),
        ticks => format!(
            "note: the simulator let contacts rest up to {} mm deep in {ticks} of {} ticks (its clearance for a zero-clearance fit)\n",
            settings.penetration_allowance,
            (arm.time() / settings.period).round()
        ),
    }
}

/// Runs `body` on the chosen arm — a simulator of the scene's `parts` as `common`'s world options
/// change them, or the remote arm — holding the object at `start`. What comes back is `body`'s
/// result and a note for the output: the clearance the simulator gave a zero-clearance fit, if
/// it needed any.
fn on_arm<T>(
    choice: &ArmChoice,
    common: &Common,
    parts: &Parts,
    start: &Pose,
    body: impl FnOnce(&mut dyn Arm) -> Result<T, ExecError>,
) -> miette::Result<(T, String)> {
    Ok(match choice {
        ArmChoice::Sim => {
            let world = World::new(parts, &common.world)?;
            let mut arm = SimArm::in_world(&world, *start, SimSettings::default());
            let result = stopping_on_error(&mut arm, body)?;
            (result, clearance_note(&arm))
        }
        ArmChoice::Remote(address) => {
            let mut arm = connect(address, common, start)?;
            (stopping_on_error(&mut arm, body)?, String::new())
        }
    })
}

/// Parses `2mm,2deg` (also `2 mm, 2 deg`, `0.002m,0.03rad`) into (mm, rad).
pub fn parse_perturbation(text: &str) -> Result<(f64, f64), String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [position, angle] = parts.as_slice() else {
        return Err(format!("`{text}` is not `POSITION,ANGLE`, e.g. `2mm,2deg`"));
    };
    let split = |s: &str| {
        let end = s
            .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == '+' || c == 'e'))
            .unwrap_or(s.len());
        let (number, unit) = s.split_at(end);
        number
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite() && *x >= 0.0)
            .map(|x| (x, unit.trim().to_string()))
            .ok_or_else(|| format!("`{s}` is not a non-negative number with a unit"))
    };
    let (p, p_unit) = split(position)?;
    let (a, a_unit) = split(angle)?;
    let millimetres = match p_unit.as_str() {
        "mm" => p,
        "m" => p * 1e3,
        other => return Err(format!("`{other}` is not a length unit (mm or m)")),
    };
    let radians = match a_unit.as_str() {
        "deg" => a.to_radians(),
        "rad" => a,
        other => return Err(format!("`{other}` is not an angle unit (deg or rad)")),
    };
    Ok((millimetres, radians))
}

fn perturbation(perturb: Option<&str>, seed: u64) -> Result<Perturbation, Output> {
    match perturb {
        None => Ok(Perturbation::NONE),
        Some(text) => parse_perturbation(text)
            .map(|(mm, rad)| Perturbation::random(mm, rad, seed))
            .map_err(|reason| Output {
                stdout: String::new(),
                stderr: format!(
                    "error: bad --perturb: {reason}\n  help: write e.g. `--perturb 2mm,2deg`\n"
                ),
                status: 2,
            }),
    }
}

fn write_trace(path: Option<&Path>, rows: &[exec::TraceRow]) -> Result<(), Output> {
    let Some(path) = path else { return Ok(()) };
    std::fs::write(path, exec::trace_csv(rows)).map_err(|error| {
        Output::failure(format!(
            "error: cannot write the trace {}: {error}\n  help: check that the directory exists and is writable\n",
            path.display()
        ))
    })
}

pub(super) fn summary(report: &RunReport) -> String {
    let mut out = String::new();
    for (i, s) in report.statements.iter().enumerate() {
        out.push_str(&s.summary_line(&(i + 1).to_string()));
        out.push('\n');
    }
    out.push_str(&format!(
        "{} in {:.3} s, final state `{}`\n",
        if report.success { "success" } else { "FAILED" },
        report.duration,
        report.final_state
    ));
    out
}

/// Options shared by `run` and `replay`.
pub struct Common<'a> {
    /// How the simulated world differs from the scene.
    pub world: WorldOptions,
    pub arm: &'a str,
    pub trace: Option<&'a Path>,
    pub perturb: Option<&'a str>,
    pub seed: u64,
    pub json: bool,
    pub tolerance: Option<f64>,
    /// The remote arm's reply deadline (ms).
    pub arm_timeout: Option<u64>,
}

fn render_output(report: &RunReport, common: &Common, extra_stderr: String) -> Output {
    if let Err(output) = write_trace(common.trace, &report.trace) {
        return output;
    }
    let stdout = if common.json {
        format!("{}\n", report.to_json())
    } else {
        summary(report)
    };
    let mut stderr = extra_stderr;
    if let Some(problem) = &report.failure {
        stderr.push_str(&Report::from(problem.clone()).render());
    }
    Output {
        stdout,
        stderr,
        status: u8::from(!report.success),
    }
}

/// `apo run PROGRAM …`.
pub fn run(program: &Path, task: Option<&str>, common: &Common) -> miette::Result<Output> {
    let choice = match check_arm(common.arm) {
        Ok(choice) => choice,
        Err(output) => return Ok(output),
    };
    let offset = match perturbation(common.perturb, common.seed) {
        Ok(offset) => offset,
        Err(output) => return Ok(output),
    };
    let mut loaded = match LoadedProgram::load(program, common.tolerance) {
        Ok(loaded) => loaded,
        Err(exec::ExecError::Check { report, .. }) => return Ok(Output::failure(report.render())),
        Err(error) => return Err(error.into()),
    };
    let start = offset.apply(&loaded.start_pose(loaded.task(task)?)?);
    let options = RunOptions {
        task: task.map(str::to_string),
        trace: common.trace.is_some(),
        ..RunOptions::default()
    };
    let parts = loaded.geometry.parts.clone();
    let (report, note) = on_arm(&choice, common, &parts, &start, |arm| {
        exec::run(&mut loaded, arm, &options)
    })?;
    let mut stderr = note;
    if !loaded.warnings.is_empty() {
        stderr.push_str(&loaded.warnings.render());
    }
    Ok(render_output(&report, common, stderr))
}

/// `apo replay DEMO …`.
pub fn replay(demo: &Path, guard: f64, common: &Common) -> miette::Result<Output> {
    let choice = match check_arm(common.arm) {
        Ok(choice) => choice,
        Err(output) => return Ok(output),
    };
    let offset = match perturbation(common.perturb, common.seed) {
        Ok(offset) => offset,
        Err(output) => return Ok(output),
    };
    let mut demonstration = replay::Replay::load(demo, common.tolerance)?;
    let options = replay::ReplayOptions {
        guard,
        offset,
        trace: common.trace.is_some(),
        ..replay::ReplayOptions::default()
    };
    let start = demonstration.start(&offset);
    let parts = demonstration.geometry.parts.clone();
    let (report, note) = on_arm(&choice, common, &parts, &start, |arm| {
        demonstration.run(arm, &options)
    })?;
    Ok(render_output(&report, common, note))
}

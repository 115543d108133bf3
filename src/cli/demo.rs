//! `apo demo [--example NAME] [--out DIR]`: the whole pipeline on a shipped example — write
//! the demonstration, compile it into a checked program, run it in the simulator, and draw the
//! force against time with the statements marked.

use std::path::Path;

use miette::{IntoDiagnostic, WrapErr};

use super::{compile, example, run as run_command, Output};
use crate::arm::sim::{SimArm, SimSettings};
use crate::arm::world::{World, WorldOptions};
use crate::exec::{self, ExecError, LoadedProgram, RunOptions};
use crate::lang::Report;
use crate::plot::{self, StatementMark};

pub fn run(name: &str, out: &Path) -> miette::Result<Output> {
    std::fs::create_dir_all(out)
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot create the demo directory {}", out.display()))?;
    let demo_dir = out.join("demonstration");
    let mut stdout = String::new();
    stdout.push_str(&format!(
        "1. demonstration: {}",
        example::run(name, &demo_dir, None, 7, None)?
    ));

    let scene = demo_dir.join("scene.toml");
    let program = out.join("program.skill");
    let compiled = compile::compile(&scene, &program, Some(&out.join("report.json")), None)?;
    if compiled.status != 0 {
        return Ok(compiled);
    }
    stdout.push_str(&format!("2. compile: {}", compiled.stdout));
    let timeline = out.join("timeline.svg");
    compile::plot(&scene, &timeline, None)?;

    let mut loaded = match LoadedProgram::load(&program, None) {
        Ok(loaded) => loaded,
        Err(ExecError::Check { report, .. }) => return Ok(Output::failure(report.render())),
        Err(error) => return Err(error.into()),
    };
    stdout.push_str(&format!(
        "3. check: {} checks clean ({} warnings)\n",
        program.display(),
        loaded.warnings.problems.len()
    ));
    let task = loaded.task(None)?.clone();
    let start = loaded.start_pose(&task)?;
    let world = World::new(&loaded.geometry.parts, &WorldOptions::default())?;
    let mut arm = SimArm::in_world(&world, start, SimSettings::default());
    let options = RunOptions {
        trace: true,
        ..RunOptions::default()
    };
    let report = exec::run(&mut loaded, &mut arm, &options)?;
    stdout.push_str("4. run in the simulator:\n");
    for line in run_command::summary(&report).lines() {
        stdout.push_str(&format!("   {line}\n"));
    }
    for line in run_command::clearance_note(&arm).lines() {
        stdout.push_str(&format!("   {line}\n"));
    }

    let trace_path = out.join("trace.csv");
    std::fs::write(&trace_path, exec::trace_csv(&report.trace))
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot write {}", trace_path.display()))?;
    let mut marks: Vec<StatementMark> = Vec::new();
    for row in &report.trace {
        if marks.len() == row.statement {
            marks.push(StatementMark {
                start: row.time,
                label: report
                    .statements
                    .get(row.statement)
                    .map_or_else(String::new, |s| s.statement.clone()),
            });
        }
    }
    // At most about 4 000 points per curve: the SVG stays small, the trace keeps every period.
    let stride = (report.trace.len() / 4000).max(1);
    let plotted = report.trace.iter().step_by(stride);
    let times: Vec<f64> = plotted.clone().map(|r| r.time).collect();
    let forces: Vec<[f64; 3]> = plotted
        .map(|r| [r.wrench[0], r.wrench[1], r.wrench[2]])
        .collect();
    let force_path = out.join("force.svg");
    let svg = plot::force_timeline(
        &times,
        &forces,
        &marks,
        &format!("{name}: contact force during `apo run`"),
    )?;
    std::fs::write(&force_path, svg)
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot write {}", force_path.display()))?;
    stdout.push_str(&format!(
        "5. wrote {} (program), {} (recognition report), {} (DOF timeline), {} (force against time), {} (trace)\n",
        program.display(),
        out.join("report.json").display(),
        timeline.display(),
        force_path.display(),
        trace_path.display()
    ));
    let stderr = match &report.failure {
        Some(problem) => Report {
            problems: vec![problem.clone()],
        }
        .render(),
        None => String::new(),
    };
    Ok(Output {
        stdout,
        stderr,
        status: u8::from(!report.success),
    })
}

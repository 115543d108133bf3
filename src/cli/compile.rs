//! `apo compile DEMO -o PROGRAM --report REPORT.json [--tolerance T]` and
//! `apo plot DEMO -o TIMELINE.svg [--tolerance T]`.

use std::io::IsTerminal;
use std::path::{Component, Path, PathBuf};

use miette::{miette, IntoDiagnostic, WrapErr};

use super::Output;
use crate::analysis::{Scene, ToleranceChoice};
use crate::check::{check_program, AnalysisGeometry};
use crate::recognize::{
    program, recognize_with_progress, ProgramContext, Recognition, RecognizerSettings,
};

/// Streams at least this long get a progress bar (when stderr is a terminal).
const LONG_INPUT: usize = 5_000;

fn recognise(
    demo: &Path,
    tolerance: Option<f64>,
) -> miette::Result<(Scene, ToleranceChoice, Recognition)> {
    let (mut scene, choice) = Scene::load_estimating(demo, tolerance)?;
    let settings =
        RecognizerSettings::from_table(&scene.demonstration.compile, &scene.demonstration.source)?;
    let frames = scene.demonstration.frames.len();
    let bar = (frames >= LONG_INPUT && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(frames as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "analysing frames {bar:40} {pos}/{len} ({per_sec}, {eta} left)",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    let recognition = recognize_with_progress(&mut scene, &settings, &mut |done, _| {
        if let Some(bar) = &bar {
            bar.set_position(done as u64);
        }
    });
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    Ok((scene, choice, recognition?))
}

/// The warning (with its help line) for a given tolerance smaller than the recording's
/// penetrations, or nothing.
pub(super) fn tolerance_warning(choice: &ToleranceChoice, unit: &str) -> String {
    choice
        .too_small(unit)
        .map(|(warning, help)| format!("warning: {warning}\n  help: {help}\n"))
        .unwrap_or_default()
}

pub fn compile(
    demo: &Path,
    output: &Path,
    report: Option<&Path>,
    tolerance: Option<f64>,
) -> miette::Result<Output> {
    let (scene, choice, recognition) = recognise(demo, tolerance)?;
    let tolerance = choice.value;
    let warning = tolerance_warning(&choice, scene.demonstration.units.symbol());
    let units = scene.demonstration.units;
    let program_dir = output
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let scene_reference = relative_to(&scene.demonstration.source, program_dir);
    let context = ProgramContext {
        scene: &scene_reference,
        held: &scene.demonstration.held.name,
        environment: &scene.demonstration.environment.name,
        millimetres_per_unit: units.in_metres() * 1e3,
        tolerance,
        unit: units.symbol(),
    };
    let text = program(&recognition, &context).map_err(|report| {
        miette!(
            "the compiled program does not parse (a bug in apo):\n{}",
            report.render()
        )
    })?;

    // Written beside the target first and checked there, so that a failed check leaves nothing.
    let staged = staging_path(output);
    std::fs::write(&staged, &text)
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot write {}", output.display()))?;
    let checked = check_program(
        &staged,
        &mut AnalysisGeometry {
            tolerance: Some(tolerance),
        },
    );
    let failure = match checked {
        Ok(report) if !report.has_errors() => None,
        Ok(report) => Some(report.render()),
        Err(error) => Some(error.to_string()),
    };
    if let Some(diagnostics) = failure {
        let _ = std::fs::remove_file(&staged);
        return Ok(Output {
            stdout: String::new(),
            stderr: format!(
                "{warning}{diagnostics}error: the program compiled from {} does not pass `apo check`; nothing was written\n  help: `apo analyze` the frames around the failing statement, or adjust the [compile] settings\n",
                demo.display()
            ),
            status: 1,
        });
    }
    if let Some(report_path) = report {
        let mut json = recognition.report_json();
        if let Some(report) = json.as_object_mut() {
            report.insert("tolerance".into(), choice.json());
        }
        let json = format!("{json:#}\n");
        if let Err(error) = std::fs::write(report_path, json) {
            let _ = std::fs::remove_file(&staged);
            return Err(miette!("cannot write {}: {error}", report_path.display()));
        }
    }
    std::fs::rename(&staged, output)
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot write {}", output.display()))?;

    let mut summary = format!(
        "{}: {} frames, {} states, {} statements -> {}\n  {}\n",
        demo.display(),
        recognition.frames,
        recognition.states.len(),
        recognition.statements().len(),
        output.display(),
        choice.describe(scene.demonstration.units.symbol())
    );
    for t in &recognition.transitions {
        summary.push_str(&format!(
            "  frame {:>5}  {:<16} s{} -> s{}  (translation {}, rotation {})\n",
            t.frame,
            t.statement.as_str(),
            t.from,
            t.to,
            t.translation.as_str(),
            t.rotation.as_str()
        ));
    }
    Ok(Output {
        stdout: summary,
        stderr: warning,
        status: 0,
    })
}

pub fn plot(demo: &Path, output: &Path, tolerance: Option<f64>) -> miette::Result<Output> {
    let (scene, choice, recognition) = recognise(demo, tolerance)?;
    let unit = scene.demonstration.units.symbol();
    let title = format!(
        "DOF timeline of {} ({} in {})",
        demo.display(),
        scene.demonstration.held.name,
        scene.demonstration.environment.name
    );
    let svg = crate::plot::dof_timeline(&recognition, &title)?;
    std::fs::write(output, svg)
        .into_diagnostic()
        .wrap_err_with(|| format!("cannot write {}", output.display()))?;
    Ok(Output {
        stdout: format!(
            "{} states -> {}\n  {}\n",
            recognition.states.len(),
            output.display(),
            choice.describe(unit)
        ),
        stderr: tolerance_warning(&choice, unit),
        status: 0,
    })
}

pub(super) fn staging_path(output: &Path) -> PathBuf {
    let name = output
        .file_name()
        .map_or_else(|| "program".into(), |n| n.to_string_lossy().into_owned());
    output.with_file_name(format!(".{name}.apo-partial"))
}

/// `target` as a path relative to `base` (both taken from the current directory), falling back
/// to the absolute path when they share no prefix.
fn relative_to(target: &Path, base: &Path) -> String {
    let absolute = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let (target, base) = (normalise(&absolute(target)), normalise(&absolute(base)));
    let common = target
        .components()
        .zip(base.components())
        .take_while(|(a, b)| a == b)
        .count();
    if common == 0 {
        return target.display().to_string();
    }
    let mut relative = PathBuf::new();
    for _ in base.components().skip(common) {
        relative.push("..");
    }
    for part in target.components().skip(common) {
        relative.push(part);
    }
    relative.display().to_string()
}

/// Removes `.` and resolves `..` lexically.
fn normalise(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

//! `apo compile DEMO -o PROGRAM --report REPORT.json [--tolerance T]` and
//! `apo plot DEMO -o TIMELINE.svg [--tolerance T]`.

use std::io::IsTerminal;
use std::path::{Component, Path, PathBuf};

use miette::{miette, IntoDiagnostic, WrapErr};

use super::Output;
use crate::analysis::{Scene, ToleranceChoice};
use crate::check::{check_program, LoadedGeometry};
use crate::recognize::{
    analyse_frames, program, recognize_analysed, AnalysedFrames, ProgramContext, Recognition,
    RecognizerSettings,
};

/// Streams at least this long get a progress bar (when stderr is a terminal).
const LONG_INPUT: usize = 5_000;

/// How many states `apo compile` merges into a neighbour before it gives up on a program that
/// `apo check` rejects.
const REPAIRS: usize = 3;

fn recognise(
    demo: &Path,
    tolerance: Option<f64>,
) -> miette::Result<(
    Scene,
    RecognizerSettings,
    ToleranceChoice,
    AnalysedFrames,
    Recognition,
)> {
    let (mut scene, choice) = Scene::load_estimating(demo, tolerance)?;
    let settings =
        RecognizerSettings::from_table(&scene.demonstration.compile, &scene.demonstration.source)?;
    let analysed = analyse(&mut scene, &settings)?;
    let recognition = recognize_analysed(&mut scene, &analysed, &settings, &[])?;
    Ok((scene, settings, choice, analysed, recognition))
}

/// Every frame analysed, with a progress bar for long streams (when stderr is a terminal).
fn analyse(scene: &mut Scene, settings: &RecognizerSettings) -> miette::Result<AnalysedFrames> {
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
    let analysed = analyse_frames(scene, settings, &mut |done, _| {
        if let Some(bar) = &bar {
            bar.set_position(done as u64);
        }
    });
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    Ok(analysed?)
}

fn first_error(report: &crate::lang::Report) -> Option<&crate::lang::Problem> {
    report
        .problems
        .iter()
        .find(|p| p.severity == miette::Severity::Error)
}

/// The state (its number in the recognition) that the first error of `report` is about: the
/// state declared on the line of its primary label, or the target of the statement there.
fn rejected_state(text: &str, report: &crate::lang::Report) -> Option<usize> {
    let problem = first_error(report)?;
    let label = problem
        .labels
        .iter()
        .find(|l| l.primary)
        .or(problem.labels.first())?;
    let start = text[..label.span.start.min(text.len())]
        .rfind('\n')
        .map_or(0, |i| i + 1);
    let line = text[start..].lines().next()?.trim();
    let name = match line.strip_prefix("state ") {
        Some(rest) => rest.split_whitespace().next()?,
        None => line.rsplit("-> ").next()?.split_whitespace().next()?,
    };
    name.strip_prefix('s')?.parse().ok()
}

/// "look at s5, frames a-b: its contacts and indices; " for the state the first error is about.
fn look_at(state: Option<&crate::recognize::State>) -> String {
    state.map_or_else(String::new, |state| {
        format!("look at s{}, {}; ", state.id, state.describe())
    })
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
    let (mut scene, settings, choice, analysed, mut recognition) = recognise(demo, tolerance)?;
    let tolerance = choice.value;
    let warning = tolerance_warning(&choice, scene.demonstration.units.symbol());
    let units = scene.demonstration.units;
    let program_dir = output
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let scene_reference = relative_to(&scene.demonstration.source, program_dir);
    let held = scene.demonstration.held.name.clone();
    let environment = scene.demonstration.environment.name.clone();
    let staged = staging_path(output);
    let mut absorbed: Vec<usize> = Vec::new();
    let mut repairs = String::new();
    loop {
        let context = ProgramContext {
            scene: &scene_reference,
            held: &held,
            environment: &environment,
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
        // Written beside the target first and checked there, so that a failed check leaves
        // nothing.
        std::fs::write(&staged, &text)
            .into_diagnostic()
            .wrap_err_with(|| format!("cannot write {}", output.display()))?;
        let checked = check_program(
            &staged,
            &mut LoadedGeometry {
                path: &scene.demonstration.source,
                analyzer: &scene.analyzer,
                millimetres_per_unit: units.in_metres() * 1e3,
            },
        );
        let report = match checked {
            Ok(report) if !report.has_errors() => break,
            Ok(report) => report,
            Err(error) => {
                let _ = std::fs::remove_file(&staged);
                return Err(error.into());
            }
        };
        // Repair: merge the rejected state into its neighbour and recognise again.
        let state = rejected_state(&text, &report.report).and_then(|id| recognition.states.get(id));
        let mergeable = state
            .filter(|state| state.id > 0 && !state.inserted)
            .and_then(|state| state.frames.map(|frames| (state.id, frames)));
        match mergeable {
            Some((id, [first, last])) if absorbed.len() < REPAIRS && !absorbed.contains(&first) => {
                let reason = first_error(&report.report).map_or("", |p| p.message.as_str());
                repairs.push_str(&format!(
                    "repair: merged s{id} (frames {first}-{last}) into its neighbour: {reason}\n"
                ));
                absorbed.push(first);
                // The frames' analyses and their temporal choice stand; only the segmentation
                // changes.
                recognition = recognize_analysed(&mut scene, &analysed, &settings, &absorbed)?;
            }
            _ => {
                let _ = std::fs::remove_file(&staged);
                let look_at = look_at(state);
                return Ok(Output {
                    stdout: String::new(),
                    stderr: format!(
                        "{warning}{repairs}{}error: the program compiled from {} does not pass `apo check`; nothing was written\n  help: {look_at}`apo analyze` the frames around the failing statement, or adjust the [compile] settings\n",
                        report.render(),
                        demo.display()
                    ),
                    status: 1,
                });
            }
        }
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
    for repair in repairs.lines() {
        summary.push_str(&format!("  {repair}\n"));
    }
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
    let (scene, _, choice, _, recognition) = recognise(demo, tolerance)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::ast::Span;
    use crate::lang::diagnostic::Label;
    use crate::lang::{Problem, Report};

    fn report_at(start: usize) -> Report {
        let mut problem = Problem::error("apo::check::indices", "wrong indices");
        problem.labels.push(Label {
            span: Span {
                start,
                end: start + 1,
            },
            text: String::new(),
            primary: true,
        });
        problem.into()
    }

    #[test]
    fn the_rejected_state_is_the_one_declared_or_reached_on_the_errors_line() {
        let text = "state s3 = pose [0, 0, 0] mm expect t(3,0,0) r(3,0,0)\n\
                    task t from s3 {\n  make_contact dir [0, 0, -1] -> s4\n}\n";
        assert_eq!(rejected_state(text, &report_at(20)), Some(3));
        let statement = text.find("make_contact").expect("statement");
        assert_eq!(rejected_state(text, &report_at(statement + 3)), Some(4));
        assert_eq!(rejected_state(text, &Report { problems: vec![] }), None);
    }
}

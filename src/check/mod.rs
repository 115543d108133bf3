//! The static checker (docs/language.md, "The DOF replay"): names, types, units and arity of a parsed program, then the
//! DOF replay, each statement's contract checked on the indices of its source and target
//! states, as given by a [`StateGeometry`]. Every problem found is reported, not just the first.

pub mod contracts;
pub mod facts;
mod geometry;
mod names;
mod repeats;
mod replay;
pub mod scene;
mod skills;

pub mod types;

use std::path::{Path, PathBuf};

use crate::lang::ast::*;
use crate::lang::diagnostic::{codes, Problem, Report, SourceFile};
use crate::lang::parse;
use crate::lang::small_string::SmallString;

pub use facts::{
    ContactFact, ContactKind, DofIndices, FactTable, GeometryFailure, StateFacts, StateGeometry,
    Triple,
};
pub use geometry::{AnalysisGeometry, LoadedGeometry};
pub use replay::state_pose;
pub use scene::{read_scene_info, GeometrySource, NoGeometry, SceneFailure, SceneInfo};
pub use skills::{stdlib, SkillInfo, Stdlib, STDLIB_SOURCES};

use names::{NameMap, NameSet};
use repeats::{CleanCalls, CleanConditions, Repeats};
use replay::Replay;
use skills::{
    check_block, check_call, check_motion, check_recursion, check_skill_decl, unknown_state,
    Registry, StateNames, StatementContext,
};
use types::{check_condition, check_value, Scope, Sink, Type};

/// The outcome of checking a program: the tree (when it parses) and every problem found.
#[derive(Debug, Clone)]
pub struct CheckReport {
    pub program: Option<Program>,
    pub report: Report,
}

impl CheckReport {
    pub fn has_errors(&self) -> bool {
        self.report.has_errors()
    }
    pub fn render(&self) -> String {
        self.report.render()
    }
}

/// The program file could not be read at all.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("cannot read the program {}: {reason}", path.display())]
#[diagnostic(
    code(apo::check::io),
    help("check the path and the file's permissions; a program is UTF-8 text")
)]
pub struct ProgramFileError {
    pub path: PathBuf,
    pub reason: String,
}

/// Reads, parses and checks the program at `path`; its scene is resolved relative to the
/// program file and its geometry opened through `geometry`.
pub fn check_program(
    path: &Path,
    geometry: &mut dyn GeometrySource,
) -> Result<CheckReport, ProgramFileError> {
    let text = std::fs::read_to_string(path).map_err(|error| ProgramFileError {
        path: path.to_path_buf(),
        reason: error.to_string(),
    })?;
    Ok(check_text(path, text, geometry))
}

/// Parses and checks `text`, the program at `path` (which need not exist on disk: an editor's
/// unsaved buffer); its scene is resolved relative to `path` and its geometry opened through
/// `geometry`. What `apo check` and the language server both run.
pub fn check_text(path: &Path, text: String, geometry: &mut dyn GeometrySource) -> CheckReport {
    let file = SourceFile::new(path.display().to_string(), text);
    let program = match parse(&file) {
        Ok(program) => program,
        Err(problems) => {
            return CheckReport {
                program: None,
                report: Report { problems },
            }
        }
    };
    let mut problems = Vec::new();
    let mut scene = None;
    let mut opened: Option<Box<dyn StateGeometry>> = None;
    if let Some(decl) = scene_decl(&program) {
        match read_scene_info(&scene_path(path, decl)) {
            Ok(info) => {
                match geometry.open(&info) {
                    Ok(state_geometry) => opened = Some(state_geometry),
                    Err(failure) => problems.push(
                        Problem::warning(codes::REPLAY, "the DOF replay is skipped")
                            .at(decl.path.span, format!("no geometry for this scene: {failure}"))
                            .help("names, types and units are checked; contracts and `expect` need the scene's contact analysis")
                            .in_file(&file),
                    ),
                }
                scene = Some(info);
            }
            Err(failure) => problems.push(
                Problem::error(codes::SCENE, "the scene cannot be read")
                    .at(decl.path.span, failure.reason)
                    .help("the scene path is relative to the program file; it names a scene TOML or an APO pose.list")
                    .in_file(&file),
            ),
        }
    }
    problems.extend(check_parsed(
        &file,
        &program,
        scene.as_ref(),
        opened.as_mut().map(|g| g as &mut dyn StateGeometry),
    ));
    let mut report = Report { problems };
    report.sort();
    CheckReport {
        program: Some(program),
        report,
    }
}

/// The program's (first) `scene` declaration.
pub fn scene_decl(program: &Program) -> Option<&SceneDecl> {
    program.items().find_map(|item| match item {
        Item::Scene(scene) => Some(scene),
        _ => None,
    })
}

/// Where the scene a program at `program_path` declares is: relative to the program's folder.
pub fn scene_path(program_path: &Path, decl: &SceneDecl) -> PathBuf {
    program_path
        .parent()
        .unwrap_or(Path::new("."))
        .join(&decl.path.value)
}

/// Parses and checks a program text. `scene` (when known) checks the `hold` names;
/// `geometry` (when given) enables the DOF replay.
pub fn check_source(
    file: &SourceFile,
    scene: Option<&SceneInfo>,
    geometry: Option<&mut dyn StateGeometry>,
) -> CheckReport {
    match parse(file) {
        Ok(program) => {
            let mut report = Report {
                problems: check_parsed(file, &program, scene, geometry),
            };
            report.sort();
            CheckReport {
                program: Some(program),
                report,
            }
        }
        Err(problems) => CheckReport {
            program: None,
            report: Report { problems },
        },
    }
}

/// Every check on a parsed program; problems in program order.
pub fn check_parsed(
    file: &SourceFile,
    program: &Program,
    scene: Option<&SceneInfo>,
    geometry: Option<&mut dyn StateGeometry>,
) -> Vec<Problem> {
    let library = stdlib();
    let mut problems: Vec<Problem> = library.problems.clone();
    let mut sink = Sink {
        file,
        problems: &mut problems,
    };
    check_header(&mut sink, program, scene);

    // States.
    let mut states: NameMap<&str, &StateDecl> = NameMap::default();
    let mut state_order: Vec<&StateDecl> = Vec::new();
    for state in program.states() {
        if states.contains_key(state.name.text.as_str()) {
            sink.push(
                Problem::error(
                    codes::DUPLICATE,
                    format!("the state `{}` is declared twice", state.name.text),
                )
                .at(state.name.span, "declared again here")
                .help("give each state its own name"),
            );
            continue;
        }
        states.insert(&state.name.text, state);
        state_order.push(state);
        check_state(&mut sink, state);
    }
    let state_names = StateNames::new(states.keys().map(|name| name.to_string()).collect());

    // Skills: the stdlib's and the program's.
    let mut own: Vec<SkillInfo> = Vec::new();
    for decl in program.skills() {
        let clash_stdlib = library
            .skills
            .iter()
            .any(|skill| skill.name == decl.name.text);
        let clash_own = own.iter().any(|skill| skill.name == decl.name.text);
        if clash_stdlib || clash_own {
            sink.push(
                Problem::error(codes::DUPLICATE, format!("the skill `{}` is already defined", decl.name.text))
                    .at(decl.name.span, if clash_stdlib { "the stdlib defines this skill" } else { "defined again here" })
                    .help("give the skill its own name; the stdlib's skills are make_contact, make_contact_rot, slide, slide_rot, move and depart"),
            );
            continue;
        }
        own.push(SkillInfo::new(decl, file, false));
    }
    let registry = Registry::new(library.skills.iter().chain(own.iter()));
    for skill in &own {
        check_skill_decl(&mut sink, skill, &registry);
    }
    check_recursion(&mut sink, &own.iter().collect::<Vec<_>>());

    // Tasks.
    let context = StatementContext {
        registry: &registry,
        states: Some(&state_names),
    };
    let mut task_names = NameSet::default();
    let mut used: NameSet<&str> = NameSet::default();
    let repeats: Vec<Repeats> = program
        .tasks()
        .map(|task| Repeats::of_task(task, file.text()))
        .collect();
    for (task, repeats) in program.tasks().zip(&repeats) {
        if !task_names.insert(task.name.text.as_str()) {
            sink.push(
                Problem::error(
                    codes::DUPLICATE,
                    format!("the task `{}` is declared twice", task.name.text),
                )
                .at(task.name.span, "declared again here")
                .help("give each task its own name"),
            );
        }
        if state_names.contains(&task.from.text) {
            used.insert(&task.from.text);
        } else {
            sink.push(unknown_state(&task.from, &state_names));
        }
        check_task(&mut sink, &context, task, repeats, &mut used);
    }

    for state in &state_order {
        if !used.contains(state.name.text.as_str()) {
            sink.push(
                Problem::warning(
                    codes::UNUSED,
                    format!("the state `{}` is never used", state.name.text),
                )
                .at(state.name.span, "declared here")
                .help("remove it, or use it as a task's `from` or as a `-> state` expectation"),
            );
        }
    }

    let mut replay = Replay::new(sink, &registry, states, geometry);
    replay.check_expectations(&state_order);
    for (task, repeats) in program.tasks().zip(&repeats) {
        replay.task(task, repeats);
    }
    problems
}

/// Checks a task that is not part of `program` (the REPL wraps each typed statement in one,
/// starting at the current state) against `program`'s states and skills: names, types, units,
/// guard thresholds and the DOF replay from `task.from`, as `apo check` checks a task. A call
/// without `-> target` has its `requires` contracts checked on the source state. Problems point
/// into `file`, the task's text.
pub fn check_task_against(
    file: &SourceFile,
    task: &TaskDecl,
    program: &Program,
    program_file: &SourceFile,
    geometry: Option<&mut dyn StateGeometry>,
) -> Report {
    let library = stdlib();
    let mut problems = Vec::new();
    let mut sink = Sink {
        file,
        problems: &mut problems,
    };
    let states: NameMap<&str, &StateDecl> = program
        .states()
        .map(|state| (state.name.text.as_str(), state))
        .collect();
    let state_names = StateNames::new(states.keys().map(|name| name.to_string()).collect());
    let own: Vec<SkillInfo> = program
        .skills()
        .map(|decl| SkillInfo::new(decl, program_file, false))
        .collect();
    let registry = Registry::new(library.skills.iter().chain(own.iter()));
    let context = StatementContext {
        registry: &registry,
        states: Some(&state_names),
    };
    if !state_names.contains(&task.from.text) {
        sink.push(unknown_state(&task.from, &state_names));
    }
    let repeats = Repeats::of_task(task, file.text());
    check_task(&mut sink, &context, task, &repeats, &mut NameSet::default());
    let mut replay = Replay::new(sink, &registry, states, geometry);
    replay.requires_without_target = true;
    replay.task(task, &repeats);
    let mut report = Report { problems };
    report.sort();
    report
}

fn check_header(sink: &mut Sink, program: &Program, scene: Option<&SceneInfo>) {
    let scenes: Vec<&SceneDecl> = program
        .items()
        .filter_map(|item| match item {
            Item::Scene(scene) => Some(scene),
            _ => None,
        })
        .collect();
    let holds: Vec<&HoldDecl> = program
        .items()
        .filter_map(|item| match item {
            Item::Hold(hold) => Some(hold),
            _ => None,
        })
        .collect();
    let start = Span::new(0, 0);
    if scenes.is_empty() {
        sink.push(
            Problem::error(codes::PROGRAM, "the program names no scene")
                .at(start, "expected `scene \"…\"` at the top")
                .help("add `scene \"scene.toml\"` (a scene TOML or an APO pose.list, relative to the program)"),
        );
    }
    for extra in scenes.iter().skip(1) {
        sink.push(
            Problem::error(codes::DUPLICATE, "a program has one scene")
                .at(extra.span, "a second scene")
                .also(scenes[0].span, "the first")
                .help("remove one of the `scene` lines"),
        );
    }
    if holds.is_empty() {
        sink.push(
            Problem::error(
                codes::PROGRAM,
                "the program says nothing about the held object",
            )
            .at(
                scenes.first().map_or(start, |scene| scene.span),
                "expected `hold HELD in ENVIRONMENT`",
            )
            .help(match scene {
                Some(info) => format!("add `hold {} in {}`", info.held, info.environment),
                None => "add `hold HELD in ENVIRONMENT` after the scene".to_string(),
            }),
        );
    }
    for extra in holds.iter().skip(1) {
        sink.push(
            Problem::error(codes::DUPLICATE, "a program holds one object")
                .at(extra.span, "a second `hold`")
                .also(holds[0].span, "the first")
                .help("remove one of the `hold` lines"),
        );
    }
    let (Some(hold), Some(info)) = (holds.first(), scene) else {
        return;
    };
    for (name, expected, role) in [
        (&hold.held, &info.held, "held object"),
        (&hold.environment, &info.environment, "environment"),
    ] {
        if name.text == *expected {
            continue;
        }
        let known = info.objects.iter().any(|object| *object == name.text)
            || name.text == info.held
            || name.text == info.environment;
        let problem = if known {
            Problem::error(
                codes::SCENE,
                format!("the scene's {role} is `{expected}`, not `{}`", name.text),
            )
            .at(
                name.span,
                format!(
                    "the scene file makes this the {}",
                    if name.text == info.held {
                        "held object"
                    } else {
                        "environment"
                    }
                ),
            )
        } else {
            Problem::error(codes::NAME, format!("unknown object `{}`", name.text))
                .at(name.span, "not an object of the scene")
        };
        let mut objects = info.objects.clone();
        for object in [&info.held, &info.environment] {
            if !objects.contains(object) {
                objects.push(object.clone());
            }
        }
        objects.sort();
        sink.push(problem.help(format!(
            "write `hold {} in {}`; the scene's objects are {}",
            info.held,
            info.environment,
            objects.join(", ")
        )));
    }
}

fn check_state(sink: &mut Sink, state: &StateDecl) {
    let name = &state.name.text;
    check_value(
        sink,
        Scope::Task,
        &Expr::Vector(state.position.clone()),
        Type::Displacement,
        &format!("the position of `{name}`"),
    );
    if let Some(rotation) = &state.rotation {
        check_value(
            sink,
            Scope::Task,
            &Expr::Vector(rotation.clone()),
            Type::Rotation,
            &format!("the rotation of `{name}`"),
        );
    }
    let Some(expect) = &state.expect else { return };
    for (label, triple) in [("t", expect.translation), ("r", expect.rotation)] {
        let sum: usize = triple.iter().sum();
        if sum != 3 {
            sink.push(
                Problem::error(
                    codes::INDICES,
                    format!(
                        "`{label}({},{},{})` does not add up to 3",
                        triple[0], triple[1], triple[2]
                    ),
                )
                .at(expect.span, format!("these add up to {sum}"))
                .help(
                    "maintaining + detaching + constraining = 3 for translation and for rotation",
                ),
            );
        }
    }
    let over = |pair: Option<[usize; 2]>| pair.is_some_and(|[t, r]| t > 3 || r > 3);
    if over(expect.restricted) || over(expect.singular) {
        sink.push(
            Problem::error(codes::INDICES, "a restricted or singular count is above 3")
                .at(expect.span, "out of range")
                .help("restricted and singular DOF counts are between 0 and 3 per component"),
        );
    }
}

/// The latest two targets marked used: a task's cycle goes back and forth between a few
/// states, which are marked once, without a hash of their name per statement.
#[derive(Default)]
struct Marked<'p>([Option<&'p SmallString>; 2]);

impl<'p> Marked<'p> {
    /// Marks the target of `statement` used. Inline, the two names compared without an
    /// iterator: out of line (a closure of the task's loop), it was a call per statement.
    #[inline(always)]
    fn mark(&mut self, statement: &'p Statement, used: &mut NameSet<&'p str>) {
        let Some(target) = statement.target() else {
            return;
        };
        let text = Some(&target.text);
        if self.0[0] == text || self.0[1] == text {
            return;
        }
        used.insert(&target.text);
        self.0 = [Some(&target.text), self.0[0]];
    }
}

fn check_task<'p>(
    sink: &mut Sink,
    context: &StatementContext,
    task: &'p TaskDecl,
    repeats: &Repeats,
    used: &mut NameSet<&'p str>,
) {
    let mut handlers = Vec::new();
    // Per statement: whether its check found no problem.
    let mut clean: Vec<bool> = Vec::new();
    let mut clean_untils = CleanConditions::new(sink.file.text());
    let mut clean_calls = CleanCalls::new(sink.file.text());
    let mut marked = Marked::default();
    for item in task.body.items() {
        match item {
            // A call's check reads nothing but the call and the program's names: a repeat of
            // a clean call is clean, and its target is marked used already.
            TaskItem::Statement(_)
                if repeats
                    .earlier(clean.len())
                    .is_some_and(|earlier| clean[earlier]) =>
            {
                clean.push(true);
            }
            TaskItem::Guard(guard) => {
                check_condition(sink, Scope::Task, &guard.condition);
                if let GuardAction::Recover { body, .. } = &guard.action {
                    check_block(sink, Scope::Task, context, body);
                    body.items().for_each(|s| marked.mark(s, used));
                }
            }
            TaskItem::OnError(handler) => {
                handlers.push(handler.span);
                check_block(sink, Scope::Task, context, &handler.body);
                handler.body.items().for_each(|s| marked.mark(s, used));
            }
            TaskItem::Statement(statement) => {
                let before = sink.problems.len();
                match statement {
                    // A call alike to a clean one is clean (its target marked used already).
                    Statement::Call(call) if clean_calls.contains(call) => {}
                    Statement::Call(call) => {
                        check_call(sink, Scope::Task, context, call, Some(&mut clean_untils));
                        if sink.problems.len() == before {
                            clean_calls.insert(call);
                        }
                    }
                    Statement::Motion(motion) => check_motion(sink, Scope::Task, context, motion),
                    Statement::Abort(..) => {}
                }
                clean.push(sink.problems.len() == before);
                marked.mark(statement, used);
            }
        }
    }
    if handlers.len() > 1 {
        sink.push(
            Problem::error(codes::DUPLICATE, "a task has one `on error` block")
                .at(handlers[1], "a second handler")
                .also(handlers[0], "the first")
                .help("merge the two blocks into one"),
        );
    }
}

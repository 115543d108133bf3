//! The REPL (`apo repl`): a session that loads a program and steps through its first task on
//! the simulated arm, the way one steps on a teach pendant, while showing what the robot knows:
//! the contact state, the DOFs, the wrench. A statement typed at the prompt is checked from the
//! current state (the last `-> state` reached, or the task's start) and run at once.
//!
//! The session is independent of I/O: it is fed lines ([`Session::feed`]) and returns text
//! (diagnostics rendered without colour); `cli::repl` reads the terminal or standard input and
//! prints.

pub mod adhoc;
pub mod commands;
pub mod completion;
pub mod show;

use std::path::Path;

use crate::arm::sim::{SimArm, SimSettings};
use crate::arm::world::{World, WorldOptions};
use crate::arm::Arm;
use crate::check::{read_scene_info, AnalysisGeometry, GeometrySource, StateGeometry};
use crate::exec::{ExecError, Execution, LoadedProgram, RunOptions};
use crate::lang::diagnostic::render_diagnostic;
use crate::lang::suggest::did_you_mean;
use crate::lang::Report;

use commands::{BreakAction, Breakpoint, Command, Parsed, COMMANDS};
use completion::Vocabulary;
use show::Ran;

/// How the session loads programs.
#[derive(Debug, Clone, Copy, Default)]
pub struct SessionOptions {
    /// Overrides the scene's contact tolerance (scene units), as `apo run --tolerance` does.
    pub tolerance: Option<f64>,
}

/// What the session answers to a line.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Reply {
    /// The text to show (empty, or whole lines).
    pub text: String,
    /// The input is an unfinished statement: the next line continues it.
    pub more: bool,
    /// The user asked to leave.
    pub quit: bool,
}

impl Reply {
    fn text(text: impl Into<String>) -> Reply {
        Reply {
            text: text.into(),
            ..Reply::default()
        }
    }
}

/// A loaded program running on the simulator, and the checker's view of its scene.
struct Loaded {
    execution: Execution<LoadedProgram, SimArm>,
    /// The contact analysis the checker replays contracts on (`None` if the scene cannot be
    /// opened for it: typed statements are then checked without the DOF replay).
    checker: Option<Box<dyn StateGeometry>>,
}

/// One REPL session.
pub struct Session {
    options: SessionOptions,
    loaded: Option<Loaded>,
    /// The lines of an unfinished statement.
    pending: Vec<String>,
    breakpoints: Vec<Breakpoint>,
    ran: Vec<Ran>,
}

/// A task started at its `from` state on a fresh simulator.
fn start(program: LoadedProgram) -> Result<Execution<LoadedProgram, SimArm>, ExecError> {
    let task = program.task(None)?.clone();
    let pose = program.start_pose(&task)?;
    // The program's own parts, with the scene's friction.
    let world = World::new(&program.geometry.parts, &WorldOptions::default())
        .map_err(|e| ExecError::World(Box::new(e)))?;
    let arm = SimArm::in_world(&world, pose, SimSettings::default());
    Execution::new(program, arm, &RunOptions::default())
}

impl Session {
    pub fn new(options: SessionOptions) -> Session {
        Session {
            options,
            loaded: None,
            pending: Vec::new(),
            breakpoints: Vec::new(),
            ran: Vec::new(),
        }
    }

    /// Drops an unfinished statement.
    pub fn cancel(&mut self) {
        self.pending.clear();
    }

    /// Whether the last line left a statement unfinished.
    pub fn is_pending(&self) -> bool {
        !self.pending.is_empty()
    }

    /// Loads (and checks) a program and starts its first task; the text says what was loaded,
    /// or why it could not be (the previous program, if any, stays loaded then).
    pub fn load(&mut self, path: &Path) -> String {
        let program = match LoadedProgram::load(path, self.options.tolerance) {
            Ok(program) => program,
            Err(ExecError::Check { report, .. }) => return report.render(),
            Err(error) => return render_diagnostic(&error),
        };
        let warnings = if program.warnings.is_empty() {
            String::new()
        } else {
            program.warnings.render()
        };
        let checker = read_scene_info(&program.scene_path).ok().and_then(|info| {
            AnalysisGeometry {
                tolerance: self.options.tolerance,
            }
            .open(&info)
            .ok()
        });
        let execution = match start(program) {
            Ok(execution) => execution,
            Err(error) => return render_diagnostic(&error),
        };
        self.loaded = Some(Loaded { execution, checker });
        self.breakpoints.clear();
        self.ran.clear();
        self.pending.clear();
        let loaded = self.loaded.as_ref().map(|l| &l.execution);
        let Some(execution) = loaded else {
            return String::new();
        };
        let program = execution.program();
        let task = match program.task(None) {
            Ok(task) => format!("task `{}` from `{}`", task.name.text, task.from.text),
            Err(_) => "a task".to_string(),
        };
        format!(
            "{warnings}loaded {}: {task}, {} statement{}\n{}\n",
            program.path.display(),
            execution.statements().len(),
            if execution.statements().len() == 1 {
                ""
            } else {
                "s"
            },
            show::named_state(program, &execution.report().final_state)
        )
    }

    /// The names completion offers for the loaded program.
    pub fn vocabulary(&self) -> Vocabulary {
        let Some(loaded) = &self.loaded else {
            return Vocabulary::default();
        };
        let program = loaded.execution.program();
        let mut states: Vec<String> = program.states.keys().cloned().collect();
        states.sort();
        let skills = program.skills().iter().map(|s| s.name.clone()).collect();
        let mut parameters: Vec<String> = program
            .skills()
            .iter()
            .flat_map(|s| s.params.iter().map(|p| p.name.clone()))
            .collect();
        parameters.sort();
        parameters.dedup();
        Vocabulary {
            states,
            skills,
            parameters,
        }
    }

    /// Answers one line of input.
    pub fn feed(&mut self, line: &str) -> Reply {
        if !self.pending.is_empty() {
            // An empty line ends an unfinished statement as it is.
            if !line.trim().is_empty() {
                self.pending.push(line.to_string());
                if adhoc::is_unfinished(&self.pending.join(" ")) {
                    return Reply {
                        more: true,
                        ..Reply::default()
                    };
                }
            }
            let text = std::mem::take(&mut self.pending).join(" ");
            return Reply::text(self.statement(&text));
        }
        match commands::parse(line) {
            Parsed::Empty => Reply::default(),
            Parsed::Usage(message) => Reply::text(format!(
                "error: {message}\n  help: `help` lists the commands\n"
            )),
            Parsed::Command(Command::Quit) => Reply {
                quit: true,
                ..Reply::default()
            },
            Parsed::Command(command) => Reply::text(self.command(command)),
            Parsed::Statement if self.loaded.is_some() && adhoc::is_unfinished(line) => {
                self.pending.push(line.to_string());
                Reply {
                    more: true,
                    ..Reply::default()
                }
            }
            Parsed::Statement => Reply::text(self.statement(line)),
        }
    }

    fn command(&mut self, command: Command) -> String {
        match command {
            Command::Help => commands::help(),
            Command::Load(path) => self.load(Path::new(&path)),
            Command::Break(action) => self.set_break(action),
            Command::Step => self.step(),
            Command::Continue => self.run_on(),
            Command::Reset => self.reset(),
            Command::Trace => show::trace(&self.ran),
            Command::Quit => String::new(),
            Command::List | Command::State | Command::Contacts | Command::Dof | Command::Wrench => {
                self.inspect(command)
            }
        }
    }

    /// The commands that look at the program, the arm and the contacts without moving.
    fn inspect(&mut self, command: Command) -> String {
        let Some(loaded) = self.loaded.as_mut() else {
            return no_program();
        };
        let execution = &mut loaded.execution;
        let measurement = match execution.arm_mut().measure() {
            Ok(measurement) => measurement,
            Err(error) => return render_diagnostic(&error),
        };
        match command {
            Command::List => {
                let program = execution.program();
                let header = match program.task(None) {
                    Ok(task) => format!("task `{}` from `{}`", task.name.text, task.from.text),
                    Err(_) => "task".to_string(),
                };
                let next = (!execution.finished()).then(|| execution.next_index());
                show::listing(
                    program,
                    &header,
                    execution.statements(),
                    next,
                    &self.breakpoints,
                )
            }
            Command::State => {
                let name = execution.report().final_state.clone();
                let mut out = format!("{}\n", show::named_state(execution.program(), &name));
                match execution
                    .program_mut()
                    .geometry
                    .signature(&measurement.pose)
                {
                    Ok(signature) => {
                        out.push_str(&show::at_pose(&signature.indices, &signature.contacts));
                        out.push('\n');
                    }
                    Err(error) => out.push_str(&render_diagnostic(&error)),
                }
                out
            }
            Command::Contacts => show::contacts(execution.program(), &measurement),
            Command::Dof => match execution
                .program_mut()
                .geometry
                .signature(&measurement.pose)
            {
                Ok(signature) => show::dof(&signature.indices),
                Err(error) => render_diagnostic(&error),
            },
            Command::Wrench => show::wrench(&measurement),
            _ => String::new(),
        }
    }

    /// Runs the next statement of the task.
    fn step(&mut self) -> String {
        let Some(loaded) = self.loaded.as_mut() else {
            return no_program();
        };
        if loaded.execution.finished() {
            return ended(&loaded.execution);
        }
        let number = loaded.execution.next_index() + 1;
        match loaded.execution.step() {
            Ok(Some(report)) => {
                self.ran.push(Ran {
                    number: Some(number),
                    report,
                });
                let mut out = self.ran.last().map(Ran::line).unwrap_or_default();
                out.push_str(&self.after_statement());
                out
            }
            Ok(None) => ended(&loaded.execution),
            Err(error) => render_diagnostic(&error),
        }
    }

    /// What follows a statement of the task: its failure, or the state reached (and the end).
    fn after_statement(&self) -> String {
        let Some(loaded) = self.loaded.as_ref() else {
            return String::new();
        };
        let execution = &loaded.execution;
        let report = execution.report();
        if let Some(problem) = &report.failure {
            let mut out = Report::from(problem.clone()).render();
            out.push_str(&ended(execution));
            return out;
        }
        let mut out = format!(
            "{}\n",
            show::named_state(execution.program(), &report.final_state)
        );
        if execution.finished() {
            out.push_str(&ended(execution));
        }
        out
    }

    /// `continue`: statements until a breakpoint or the end.
    fn run_on(&mut self) -> String {
        let mut out = String::new();
        let mut first = true;
        loop {
            let Some(loaded) = self.loaded.as_ref() else {
                return no_program();
            };
            let execution = &loaded.execution;
            if execution.finished() {
                if first {
                    out.push_str(&ended(execution));
                }
                return out;
            }
            let number = execution.next_index() + 1;
            if !first && self.breakpoints.contains(&Breakpoint::Statement(number)) {
                out.push_str(&format!("breakpoint: before statement {number}\n"));
                return out;
            }
            first = false;
            out.push_str(&self.step());
            let Some(loaded) = self.loaded.as_ref() else {
                return out;
            };
            let execution = &loaded.execution;
            let target = execution
                .statements()
                .get(number - 1)
                .and_then(|s| s.target())
                .map(|t| t.text.to_string());
            if let Some(target) = target {
                let reached = execution.report().success;
                if reached
                    && !execution.finished()
                    && self
                        .breakpoints
                        .contains(&Breakpoint::State(target.clone()))
                {
                    out.push_str(&format!("breakpoint: reached `{target}`\n"));
                    return out;
                }
            }
        }
    }

    /// Puts the arm back at the start and starts the task again.
    fn reset(&mut self) -> String {
        let Some(loaded) = self.loaded.take() else {
            return no_program();
        };
        let (program, _) = loaded.execution.into_parts();
        match start(program) {
            Ok(execution) => {
                let text = format!(
                    "reset: {}\n",
                    show::named_state(execution.program(), &execution.report().final_state)
                );
                self.loaded = Some(Loaded {
                    execution,
                    checker: loaded.checker,
                });
                self.ran.clear();
                text
            }
            Err(error) => render_diagnostic(&error),
        }
    }

    fn set_break(&mut self, action: BreakAction) -> String {
        match action {
            BreakAction::List if self.breakpoints.is_empty() => "no breakpoint\n".to_string(),
            BreakAction::List => self
                .breakpoints
                .iter()
                .map(|b| match b {
                    Breakpoint::Statement(n) => format!("before statement {n}\n"),
                    Breakpoint::State(name) => format!("at state `{name}`\n"),
                })
                .collect(),
            BreakAction::Clear => {
                self.breakpoints.clear();
                "breakpoints cleared\n".to_string()
            }
            BreakAction::Set(breakpoint) => {
                let Some(loaded) = self.loaded.as_ref() else {
                    return no_program();
                };
                let execution = &loaded.execution;
                let text = match &breakpoint {
                    Breakpoint::Statement(n) if *n > execution.statements().len() => {
                        return format!(
                            "error: the task has {} statements\n  help: `list` shows them\n",
                            execution.statements().len()
                        )
                    }
                    Breakpoint::Statement(n) => format!("breakpoint before statement {n}\n"),
                    Breakpoint::State(name) if !execution.program().states.contains_key(name) => {
                        let vocabulary = self.vocabulary();
                        let suggestion =
                            did_you_mean(name, vocabulary.states.iter().map(String::as_str))
                                .map_or(String::new(), |s| format!("did you mean `{s}`? "));
                        return format!(
                            "error: unknown state `{name}`\n  help: {suggestion}the states are {}\n",
                            vocabulary.states.join(", ")
                        );
                    }
                    Breakpoint::State(name) => format!("breakpoint at state `{name}`\n"),
                };
                if !self.breakpoints.contains(&breakpoint) {
                    self.breakpoints.push(breakpoint);
                }
                text
            }
        }
    }

    /// A statement typed at the prompt: checked from the current state, then run.
    fn statement(&mut self, text: &str) -> String {
        let vocabulary = self.vocabulary();
        let Some(loaded) = self.loaded.as_mut() else {
            return no_program();
        };
        if let Some(message) = unknown_word(text, &vocabulary) {
            return message;
        }
        let current = loaded.execution.report().final_state.clone();
        let program = loaded.execution.program();
        let task = match program.task(None) {
            Ok(task) => task.clone(),
            Err(error) => return render_diagnostic(&error),
        };
        let checker = loaded
            .checker
            .as_mut()
            .map(|g| g.as_mut() as &mut dyn StateGeometry);
        let checked = match adhoc::check(text, &current, program, &task, checker) {
            Ok(checked) => checked,
            Err(report) => return report.render(),
        };
        let mut out = if checked.warnings.is_empty() {
            String::new()
        } else {
            checked.warnings.render()
        };
        let execution = &mut loaded.execution;
        match execution.run_statement(&checked.statement, &checked.file) {
            Ok((report, failure)) => {
                let ran = Ran {
                    number: None,
                    report,
                };
                out.push_str(&ran.line());
                self.ran.push(ran);
                let execution = &mut loaded.execution;
                if let Some(problem) = failure {
                    out.push_str(&Report::from(problem).render());
                }
                out.push_str(&format!(
                    "{}\n",
                    show::named_state(execution.program(), &execution.report().final_state)
                ));
            }
            Err(error) => out.push_str(&render_diagnostic(&error)),
        }
        out
    }
}

/// A single word that is neither a command nor a skill: most likely a mistyped command.
fn unknown_word(text: &str, vocabulary: &Vocabulary) -> Option<String> {
    let mut words = text.split_whitespace();
    let word = words.next()?;
    if words.next().is_some()
        || vocabulary.skills.iter().any(|s| s == word)
        || ["motion", "abort"].contains(&word)
    {
        return None;
    }
    let known: Vec<&str> = COMMANDS
        .iter()
        .map(|(name, _, _)| *name)
        .chain(vocabulary.skills.iter().map(String::as_str))
        .collect();
    let suggestion = did_you_mean(word, known.iter().copied())
        .map_or(String::new(), |s| format!("did you mean `{s}`? "));
    Some(format!(
        "error: unknown command or skill `{word}`\n  help: {suggestion}`help` lists the commands\n"
    ))
}

fn no_program() -> String {
    "error: no program is loaded\n  help: `load PROGRAM` loads one (a `.skill` file)\n".to_string()
}

/// The end of the task, success or failure.
fn ended(execution: &Execution<LoadedProgram, SimArm>) -> String {
    let report = execution.report();
    if report.success {
        format!(
            "the task is done: {} statement{} ran, final state `{}`; `reset` starts it again\n",
            report.statements.len(),
            if report.statements.len() == 1 {
                ""
            } else {
                "s"
            },
            report.final_state
        )
    } else {
        format!(
            "the task failed at statement {}; the arm is stopped at `{}`; `reset` starts it again\n",
            report.statements.len(),
            report.final_state
        )
    }
}

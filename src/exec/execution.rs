//! [`Execution`]: a task run one statement at a time (what [`super::run`] loops over and what the
//! REPL steps), the task's guards and `on error` block, and the [`Interpreter`] that runs one
//! statement on the arm.

use std::borrow::BorrowMut;
use std::collections::HashMap;

use super::bind::{self, Cond, Skills};
use super::load::{ExecError, LoadedProgram};
use super::report::{Outcome, RunOptions, RunReport, StatementReport, TraceRow};
use super::settings::ExecSettings;
use crate::arm::Arm;
use crate::check::SkillInfo;
use crate::lang::ast::{GuardAction, Span, Statement, TaskItem};
use crate::lang::{Problem, SourceFile};

#[derive(Debug, Clone)]
pub(super) enum GuardKind {
    Abort(String),
    Recover(Vec<Statement>),
}

#[derive(Debug, Clone)]
pub(super) struct BoundGuard {
    pub condition: Cond,
    pub kind: GuardKind,
    pub span: Span,
}

/// Whether guards with a recovery block may fire (not while one runs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Mode {
    Task,
    Recovering,
}

/// Runs a task of `program` on `arm` (which must already hold the object at the task's start).
pub fn run(
    program: &mut LoadedProgram,
    arm: &mut dyn Arm,
    options: &RunOptions,
) -> Result<RunReport, ExecError> {
    let mut execution = Execution::new(program, arm, options)?;
    while execution.step()?.is_some() {}
    execution.finish()
}

/// A task run one statement at a time (what [`run`] loops over, and what the REPL steps).
///
/// `P` is the program, owned or borrowed (`LoadedProgram` or `&mut LoadedProgram`), `A` the arm
/// (`SimArm`, or `&mut dyn Arm`).
pub struct Execution<P, A> {
    program: P,
    arm: A,
    options: RunOptions,
    /// The options' settings, resolved for the arm's accuracy.
    settings: ExecSettings,
    skills: Vec<SkillInfo>,
    guards: Vec<BoundGuard>,
    on_error: Option<Vec<Statement>>,
    statements: Vec<Statement>,
    /// The index of the next statement to run.
    next: usize,
    start_time: f64,
    trace: Vec<TraceRow>,
    report: RunReport,
    /// The last state reached (a precise motion starts from its declared pose).
    current: String,
}

impl<P: BorrowMut<LoadedProgram>, A: Arm> Execution<P, A> {
    /// Prepares the task `options.task` (default: the first) of `program`; `arm` must already
    /// hold the object at the task's start.
    pub fn new(mut program: P, mut arm: A, options: &RunOptions) -> Result<Self, ExecError> {
        let settings = options.settings.resolve(&arm.accuracy());
        let loaded = program.borrow_mut();
        loaded.compare_as(&settings)?;
        let task = loaded.task(options.task.as_deref())?.clone();
        let mut guards = Vec::new();
        let mut on_error = None;
        let mut statements = Vec::new();
        for item in task.body.items() {
            match item {
                TaskItem::Guard(guard) => guards.push(BoundGuard {
                    condition: bind::bind_condition(&guard.condition, &HashMap::new())?,
                    kind: match &guard.action {
                        GuardAction::Abort(text) => GuardKind::Abort(text.value.clone()),
                        GuardAction::Recover { body, .. } => {
                            GuardKind::Recover(body.items().cloned().collect())
                        }
                    },
                    span: guard.span,
                }),
                TaskItem::OnError(handler) => {
                    on_error = Some(handler.body.items().cloned().collect())
                }
                TaskItem::Statement(statement) => statements.push(statement.clone()),
            }
        }
        let skills = loaded.skills().to_vec();
        let start_time = arm.measure()?.time;
        Ok(Execution {
            program,
            arm,
            options: options.clone(),
            settings,
            skills,
            guards,
            on_error,
            statements,
            next: 0,
            start_time,
            trace: Vec::new(),
            current: task.from.text.to_string(),
            report: RunReport {
                success: true,
                final_state: task.from.text.to_string(),
                statements: Vec::new(),
                duration: 0.0,
                failure: None,
                stopped: false,
                trace: Vec::new(),
            },
        })
    }

    /// Runs the next statement; `None` when the task has ended (every statement ran, or one
    /// failed). A failure stops the arm and is kept in [`Execution::report`]; the last
    /// statement's success stops it too.
    pub fn step(&mut self) -> Result<Option<StatementReport>, ExecError> {
        if self.finished() {
            return Ok(None);
        }
        let index = self.next;
        let statement = self.statements[index].clone();
        let mut on_error = self.on_error.take();
        let (report, failure) = self.execute(&statement, index, &mut on_error, true)?;
        self.on_error = on_error;
        self.next += 1;
        self.report.statements.push(report.clone());
        if let Some(problem) = failure {
            self.arm.stop()?;
            self.report.success = false;
            self.report.failure = Some(problem.in_file(&self.program.borrow().file));
        } else {
            if let Some(target) = statement.target() {
                self.report.final_state = target.text.to_string();
            }
            if self.next == self.statements.len() {
                self.arm.stop()?;
            }
        }
        Ok(Some(report))
    }

    /// Runs a statement that is not part of the task (typed in the REPL, parsed from `file`)
    /// from where the arm is, under the task's guards and with its `on error` block (which stays
    /// available to the task). Returns its report and, when it failed, the diagnostic (the arm
    /// is then stopped). A reached `-> state` becomes the current state. Adds no trace rows.
    pub fn run_statement(
        &mut self,
        statement: &Statement,
        file: &SourceFile,
    ) -> Result<(StatementReport, Option<Problem>), ExecError> {
        let mut on_error = self.on_error.clone();
        let (report, failure) = self.execute(statement, self.next, &mut on_error, false)?;
        match failure {
            Some(problem) => {
                self.arm.stop()?;
                Ok((report, Some(problem.in_file(file))))
            }
            None => {
                if let Some(target) = statement.target() {
                    self.report.final_state = target.text.to_string();
                }
                Ok((report, None))
            }
        }
    }

    /// One statement with every recovery the task allows: its report and its failure, if any.
    fn execute(
        &mut self,
        statement: &Statement,
        index: usize,
        on_error: &mut Option<Vec<Statement>>,
        in_task: bool,
    ) -> Result<(StatementReport, Option<Problem>), ExecError> {
        let mut interpreter = Interpreter {
            program: self.program.borrow_mut(),
            arm: &mut self.arm,
            skills: Skills::new(self.skills.iter()),
            guards: std::mem::take(&mut self.guards),
            options: RunOptions {
                trace: self.options.trace && in_task,
                ..self.options.clone()
            },
            settings: self.settings,
            statement: index,
            max_force: 0.0,
            trace: std::mem::take(&mut self.trace),
            target: None,
            current: std::mem::take(&mut self.current),
            anchored: in_task,
        };
        let result = (|| {
            let began = interpreter.arm.measure()?.time;
            let result = interpreter.statement_with_recovery(statement, on_error)?;
            let ended = interpreter.arm.measure()?.time;
            Ok::<_, ExecError>((result, ended - began))
        })();
        let Interpreter {
            guards,
            trace: rows,
            max_force,
            current,
            ..
        } = interpreter;
        self.guards = guards;
        self.current = current;
        self.trace = rows;
        let (result, time) = result?;
        let (outcome, recovery, failure) = match result {
            Ok((outcome, recovery)) => (outcome, recovery, None),
            Err(problem) => (Outcome::Failed, None, Some(problem)),
        };
        let report = StatementReport {
            statement: statement_kind(statement),
            outcome,
            time,
            max_force,
            target: statement.target().map(|t| t.text.to_string()),
            recovery,
        };
        Ok((report, failure))
    }

    /// Whether the task has ended: every statement ran, or one failed.
    pub fn finished(&self) -> bool {
        !self.report.success || self.next >= self.statements.len()
    }

    /// The task's statements, in order.
    pub fn statements(&self) -> &[Statement] {
        &self.statements
    }

    /// The index of the next statement to run (the number of statements run so far).
    pub fn next_index(&self) -> usize {
        self.next
    }

    /// The run so far: the statements run, the current state (the last `-> state` reached, or
    /// the task's `from`), and the failure if there was one. `duration`, `stopped` and `trace`
    /// are filled in by [`Execution::finish`].
    pub fn report(&self) -> &RunReport {
        &self.report
    }

    pub fn program(&self) -> &LoadedProgram {
        self.program.borrow()
    }

    pub fn program_mut(&mut self) -> &mut LoadedProgram {
        self.program.borrow_mut()
    }

    pub fn arm(&self) -> &A {
        &self.arm
    }

    pub fn arm_mut(&mut self) -> &mut A {
        &mut self.arm
    }

    /// The program and the arm back.
    pub fn into_parts(self) -> (P, A) {
        (self.program, self.arm)
    }

    /// The report of the run (stopping the arm if the task had no statement to run).
    pub fn finish(mut self) -> Result<RunReport, ExecError> {
        if self.report.success && self.statements.is_empty() {
            self.arm.stop()?;
        }
        self.report.stopped = self.arm.is_stopped();
        self.report.duration = self.arm.measure()?.time - self.start_time;
        self.report.trace = std::mem::take(&mut self.trace);
        Ok(self.report)
    }
}

fn statement_kind(statement: &Statement) -> String {
    match statement {
        Statement::Call(call) => {
            let precise = call.flag.as_ref().is_some_and(|f| f.text == "precise");
            if call.name.text == "move" && precise {
                "move_precise".to_string()
            } else {
                call.name.text.to_string()
            }
        }
        Statement::Motion(_) => "motion".to_string(),
        Statement::Abort(..) => "abort".to_string(),
    }
}

/// One statement's run: the program, the arm, and what the statement's recovery needs.
pub(super) struct Interpreter<'a> {
    pub program: &'a mut LoadedProgram,
    pub arm: &'a mut dyn Arm,
    pub skills: Skills<'a>,
    pub guards: Vec<BoundGuard>,
    pub options: RunOptions,
    /// The settings resolved for the arm.
    pub settings: ExecSettings,
    pub statement: usize,
    pub max_force: f64,
    pub trace: Vec<TraceRow>,
    /// The state the running statement goes to.
    pub target: Option<String>,
    /// The last state reached (the task's `from` at first): a precise move starts from its pose.
    pub current: String,
    /// Position set-points start from the declared pose of `current` (a task's statements),
    /// rather than from where the arm is (a recovery block's, a statement typed in the REPL).
    pub anchored: bool,
}

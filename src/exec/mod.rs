//! The interpreter (DESIGN §7): runs a checked program's task through an [`Arm`], one hybrid
//! command per control period.
//!
//! - Each task statement is expanded into `motion` primitives ([`bind`]); a motion runs until
//!   its `until` holds or its position set-points are reached. Axes a motion does not name hold
//!   still (velocity 0): the wrist's compliance absorbs contact.
//! - Every period the task's guards are evaluated first, then the `until`; measures that count
//!   from the start (`distance`, `angle`, `time`) start at each motion. `distance` and `angle`
//!   are the path length and the accumulated turn of the held object's origin.
//! - A `-> state` is verified by analysing the reached pose and comparing the contact state with
//!   the expected one ([`verify`]). On a mismatch the recovery LP ([`recovery`]) looks for a
//!   twist that removes the unintended contacts and keeps the intended ones; when there is one,
//!   the arm runs it (until the unintended contacts are 1.5 tolerances apart) and the statement
//!   is retried once. If that does not reach the state either, the task's `on error` block (if
//!   any) runs and the statement is retried once more.
//! - `guard … => abort` ends the task; `guard … => recover {…}` runs its block and retries the
//!   interrupted statement once (a guard that fires during a recovery block aborts).
//! - A retried statement runs again from where recovery left the arm (a `move by` displaces by
//!   its full displacement again).
//! - A sliding motion (a velocity and a `press`) also ends where a new singular contact
//!   appears and the statement's target state is reached, and a free turn (`make_contact_rot`)
//!   where a new contact appears and the target is reached; a turning press complies across the
//!   press; a precise motion first aligns the object with its start state's declared pose; a
//!   part whose contacts all lie on the target's planes but lack one is seated by pressing
//!   harder; the contact tolerance of execution is at most [`EXECUTION_TOLERANCE`]
//!   (docs/language.md, "How `apo run` executes").
//! - Outcomes per statement: `reached` (first attempt), `recovered` (after a recovery),
//!   `failed`. On a failure the arm is stopped and the report carries a diagnostic labelled at
//!   the statement.

pub mod bind;
pub mod perturb;
pub mod recovery;
pub mod replay;
pub mod verify;

use std::borrow::BorrowMut;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::analysis::{Analyzer, Scene};
use crate::arm::{Arm, ArmError, HybridCommand, Measurement, Setpoint};
use crate::check::{check_program, state_pose, AnalysisGeometry, SkillInfo};
use crate::contact::{self, ContactSettings};
use crate::dof::DofError;
use crate::geom::{na, Point, Polyhedron, Pose, Vector};
use crate::lang::ast::{CompareOp, GuardAction, Program, Span, Statement, TaskDecl, TaskItem};
use crate::lang::{Problem, Report, SourceFile};

use bind::{Angular, BoundMotion, Cond, Linear, Primitive, Sample, Skills};
pub use perturb::Perturbation;
use verify::StateSignature;

/// Diagnostic codes of a run.
pub mod codes {
    pub const STATE: &str = "apo::run::state";
    pub const GUARD: &str = "apo::run::guard";
    pub const ABORT: &str = "apo::run::abort";
    pub const TIMEOUT: &str = "apo::run::timeout";
}

/// Why a program could not be run at all (as opposed to a run that fails).
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum ExecError {
    #[error("cannot read the program {}: {reason}", path.display())]
    #[diagnostic(
        code(apo::run::io),
        help("check the path and the file's permissions; a program is UTF-8 text")
    )]
    Read { path: PathBuf, reason: String },
    #[error("{} does not pass `apo check`", path.display())]
    #[diagnostic(
        code(apo::run::check),
        help("fix the errors `apo check` reports; only checked programs run")
    )]
    Check {
        path: PathBuf,
        #[related]
        report: Report,
    },
    #[error("the program {} names no scene", path.display())]
    #[diagnostic(
        code(apo::run::scene),
        help("add `scene \"scene.toml\"` (relative to the program)")
    )]
    NoScene { path: PathBuf },
    #[error(transparent)]
    #[diagnostic(transparent)]
    Scene(Box<crate::analysis::AnalysisError>),
    #[error("the program has no task `{name}`")]
    #[diagnostic(code(apo::run::task), help("the program's tasks are: {known}"))]
    NoTask { name: String, known: String },
    #[error("the state `{name}` has no usable pose")]
    #[diagnostic(
        code(apo::run::state_pose),
        help("give the state `pose [x, y, z] mm rot [rx, ry, rz] deg`")
    )]
    StatePose { name: String },
    #[error("cannot bind a statement: {message}")]
    #[diagnostic(
        code(apo::run::binding),
        help("this program passed the checker but cannot be expanded; please report it")
    )]
    Binding { message: String },
    #[error("the recovery LP failed: {status}")]
    #[diagnostic(
        code(apo::run::solver),
        help("the contact configuration is numerically degenerate")
    )]
    Solver { status: String },
    #[error(transparent)]
    #[diagnostic(transparent)]
    Arm(#[from] ArmError),
    #[error(transparent)]
    #[diagnostic(transparent)]
    Dof(#[from] DofError),
    #[error("the geometry cannot be converted to millimetres: {reason}")]
    #[diagnostic(
        code(apo::run::geometry),
        help("models must be closed, consistently oriented solids")
    )]
    Geometry { reason: String },
}

impl From<crate::analysis::AnalysisError> for ExecError {
    fn from(error: crate::analysis::AnalysisError) -> Self {
        ExecError::Scene(Box::new(error))
    }
}

/// A contact state of the program, analysed at its declared pose.
#[derive(Debug, Clone)]
pub struct ExpectedState {
    pub name: String,
    pub pose: Pose,
    pub signature: StateSignature,
}

/// How far back (mm) from its start state's declared pose a precise motion aligns the object.
const ALIGN_LIFT: f64 = 1.0;

/// N and s: how hard and how long a part that landed on a corner instead of an edge is pressed
/// to seat it (below the usual 30 N guard).
const SEAT_FORCE: f64 = 12.0;
const SEAT_TIME: f64 = 1.0;

/// How many closed-loop steps a precise alignment takes at most.
const ALIGN_STEPS: usize = 4;

/// The contact tolerance of execution (mm), at most: the scene's tolerance absorbs a tracker's
/// noise, but an arm's measured pose is exact to a fraction of a millimetre, and a tolerance of
/// millimetres would see a turning peg reach its singular state degrees early.
pub const EXECUTION_TOLERANCE: f64 = 0.5;

/// The scene's two solids in millimetres with the contact analysis on them.
#[derive(Debug, Clone)]
pub struct Geometry {
    pub held: Polyhedron,
    pub environment: Polyhedron,
    /// The contact tolerance of execution (mm): the scene's, at most [`EXECUTION_TOLERANCE`].
    pub tolerance: f64,
    pub analyzer: Analyzer,
}

impl Geometry {
    /// The solids of a loaded scene, rescaled to millimetres when the scene is in metres.
    pub fn of_scene(scene: &Scene) -> Result<Geometry, ExecError> {
        let scale = scene.demonstration.units.in_metres() * 1e3;
        let tolerance = (scene.analyzer.settings().tolerance * scale).min(EXECUTION_TOLERANCE);
        let (held, environment) = if scale == 1.0 {
            (
                scene.analyzer.held().clone(),
                scene.analyzer.environment().clone(),
            )
        } else {
            let rescale = |mesh: &crate::geom::TriangleMesh| {
                let mut mesh = mesh.clone();
                for v in &mut mesh.vertices {
                    v.coords *= scale;
                }
                Polyhedron::from_mesh(&mesh).map_err(|e| ExecError::Geometry {
                    reason: e.to_string(),
                })
            };
            (
                rescale(&scene.demonstration.held.mesh)?,
                rescale(&scene.demonstration.environment.mesh)?,
            )
        };
        let analyzer = Analyzer::new(
            held.clone(),
            environment.clone(),
            ContactSettings::new(tolerance),
        );
        Ok(Geometry {
            held,
            environment,
            tolerance,
            analyzer,
        })
    }

    /// The contact state at `pose` (corrected onto the contact surface first).
    pub fn signature(&mut self, pose: &Pose) -> Result<StateSignature, ExecError> {
        let analysis = self.analyzer.analyze(pose)?;
        Ok(StateSignature::new(
            analysis.contacts,
            analysis.indices,
            analysis.corrected,
            *pose,
            self.tolerance,
        ))
    }
}

/// A parsed, checked program with its scene, ready to run.
#[derive(Debug, Clone)]
pub struct LoadedProgram {
    pub path: PathBuf,
    pub file: SourceFile,
    pub program: Program,
    /// The scene file the program names (resolved against the program's directory).
    pub scene_path: PathBuf,
    /// The checker's warnings.
    pub warnings: Report,
    pub geometry: Geometry,
    pub states: HashMap<String, ExpectedState>,
    skills: Vec<SkillInfo>,
}

impl LoadedProgram {
    /// Reads, checks (refusing a program with errors) and prepares `path`; `tolerance` (scene
    /// units) overrides the scene's contact tolerance as in `apo check`.
    pub fn load(path: &Path, tolerance: Option<f64>) -> Result<LoadedProgram, ExecError> {
        let mut source = AnalysisGeometry { tolerance };
        let checked = check_program(path, &mut source).map_err(|e| ExecError::Read {
            path: path.to_path_buf(),
            reason: e.reason,
        })?;
        let program = match checked.program {
            Some(program) if !checked.report.has_errors() => program,
            _ => {
                return Err(ExecError::Check {
                    path: path.to_path_buf(),
                    report: checked.report,
                })
            }
        };
        let text = std::fs::read_to_string(path).map_err(|e| ExecError::Read {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let file = SourceFile::new(path.display().to_string(), text);
        let scene_decl = program
            .items()
            .find_map(|item| match item {
                crate::lang::ast::Item::Scene(scene) => Some(scene),
                _ => None,
            })
            .ok_or_else(|| ExecError::NoScene {
                path: path.to_path_buf(),
            })?;
        let base = path.parent().unwrap_or(Path::new("."));
        let scene_path = base.join(&scene_decl.path.value);
        let scene = Scene::load(&scene_path, tolerance)?;
        let mut geometry = Geometry::of_scene(&scene)?;
        let mut states = HashMap::new();
        for decl in program.states() {
            let pose = state_pose(decl).ok_or_else(|| ExecError::StatePose {
                name: decl.name.text.clone(),
            })?;
            let signature = geometry.signature(&pose)?;
            states.insert(
                decl.name.text.clone(),
                ExpectedState {
                    name: decl.name.text.clone(),
                    pose,
                    signature,
                },
            );
        }
        let mut skills: Vec<SkillInfo> = crate::check::stdlib().skills.clone();
        skills.extend(
            program
                .skills()
                .map(|decl| SkillInfo::new(decl, &file, false)),
        );
        Ok(LoadedProgram {
            path: path.to_path_buf(),
            file,
            program,
            scene_path,
            warnings: checked.report,
            geometry,
            states,
            skills,
        })
    }

    /// The task called `name`, or the first one.
    pub fn task(&self, name: Option<&str>) -> Result<&TaskDecl, ExecError> {
        let mut tasks = self.program.tasks();
        let found = match name {
            Some(name) => self.program.tasks().find(|t| t.name.text == name),
            None => tasks.next(),
        };
        found.ok_or_else(|| ExecError::NoTask {
            name: name.unwrap_or("(any)").to_string(),
            known: self
                .program
                .tasks()
                .map(|t| t.name.text.clone())
                .collect::<Vec<_>>()
                .join(", "),
        })
    }

    /// The skills the program can call: the stdlib's, then its own.
    pub fn skills(&self) -> &[SkillInfo] {
        &self.skills
    }

    /// The pose of the task's `from` state.
    pub fn start_pose(&self, task: &TaskDecl) -> Result<Pose, ExecError> {
        self.states
            .get(&task.from.text)
            .map(|s| s.pose)
            .ok_or_else(|| ExecError::StatePose {
                name: task.from.text.clone(),
            })
    }
}

/// How a statement ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    Reached,
    Recovered,
    Failed,
}

/// One statement of the run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StatementReport {
    /// The skill called (`motion`, `abort`).
    pub statement: String,
    pub outcome: Outcome,
    /// Seconds the statement took, recoveries included.
    pub time: f64,
    /// The largest contact force magnitude during it (N).
    pub max_force: f64,
    /// The expected state, if the statement has one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<String>,
    /// What recovered it, when it was recovered.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recovery: Option<String>,
}

impl StatementReport {
    /// One line of a run's summary: `label` (the statement's number), kind, outcome, time,
    /// largest force, target and recovery.
    pub fn summary_line(&self, label: &str) -> String {
        format!(
            "{label:>2} {:<16} {:<9} {:>7.3} s  max {:>6.2} N{}{}",
            self.statement,
            format!("{:?}", self.outcome).to_lowercase(),
            self.time,
            self.max_force,
            self.target
                .as_ref()
                .map_or(String::new(), |t| format!("  -> {t}")),
            self.recovery
                .as_ref()
                .map_or(String::new(), |r| format!("  ({r})")),
        )
    }
}

/// One control period of the trace.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TraceRow {
    pub time: f64,
    /// x, y, z (mm), qx, qy, qz, qw.
    pub pose: [f64; 7],
    /// fx, fy, fz (N), tx, ty, tz (N·m).
    pub wrench: [f64; 6],
    /// The task statement running (from 0).
    pub statement: usize,
    pub contacts: usize,
}

impl TraceRow {
    pub fn new(measurement: &Measurement, statement: usize, contacts: usize) -> TraceRow {
        let t = measurement.pose.translation.vector;
        let q = measurement.pose.rotation.quaternion();
        let (f, m) = (measurement.wrench.force, measurement.wrench.torque);
        TraceRow {
            time: measurement.time,
            pose: [t.x, t.y, t.z, q.i, q.j, q.k, q.w],
            wrench: [f.x, f.y, f.z, m.x, m.y, m.z],
            statement,
            contacts,
        }
    }
}

/// Writes a trace as CSV (DESIGN §8).
pub fn trace_csv(rows: &[TraceRow]) -> String {
    let mut out = String::from("time,x,y,z,qx,qy,qz,qw,fx,fy,fz,tx,ty,tz,statement,contacts\n");
    for r in rows {
        let mut cells: Vec<String> = vec![format!("{:.3}", r.time)];
        cells.extend(r.pose.iter().map(|x| format!("{x:.6}")));
        cells.extend(r.wrench.iter().map(|x| format!("{x:.6}")));
        cells.push(r.statement.to_string());
        cells.push(r.contacts.to_string());
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

/// The result of a run.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    pub success: bool,
    /// The last state reached (the task's `from` when none was).
    pub final_state: String,
    pub statements: Vec<StatementReport>,
    /// Seconds.
    pub duration: f64,
    /// Why the run failed (a diagnostic labelled at the statement).
    #[serde(skip)]
    pub failure: Option<Problem>,
    /// The arm was stopped at the end (always after a failure).
    pub stopped: bool,
    #[serde(skip)]
    pub trace: Vec<TraceRow>,
}

impl RunReport {
    /// The DESIGN §8 JSON object, plus `"failure"` (the diagnostic's message or null).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "success": self.success,
            "final_state": self.final_state,
            "statements": self.statements.iter().map(|s| serde_json::json!({
                "statement": s.statement,
                "outcome": s.outcome,
                "time": s.time,
                "max_force": s.max_force,
            })).collect::<Vec<_>>(),
            "duration": self.duration,
            "failure": self.failure.as_ref().map(|p| p.message.clone()),
        })
    }
}

/// Options of a run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The task to run (default: the first).
    pub task: Option<String>,
    /// A motion that has not ended after this many seconds fails the statement.
    pub motion_timeout: f64,
    /// Keep a per-period trace.
    pub trace: bool,
}

impl Default for RunOptions {
    fn default() -> RunOptions {
        RunOptions {
            task: None,
            motion_timeout: 120.0,
            trace: true,
        }
    }
}

#[derive(Debug, Clone)]
enum GuardKind {
    Abort(String),
    Recover(Vec<Statement>),
}

#[derive(Debug, Clone)]
struct BoundGuard {
    condition: Cond,
    kind: GuardKind,
    span: Span,
}

/// Why a primitive sequence stopped early.
#[derive(Debug, Clone)]
enum Interrupt {
    Guard(usize),
    Abort(String),
    Timeout(f64),
}

/// How one attempt at a statement ended.
#[derive(Debug, Clone)]
enum Attempt {
    Done,
    Mismatch(Box<StateSignature>),
    Interrupted(Interrupt),
}

/// Whether guards with a recovery block may fire (not while one runs).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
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
        let loaded = program.borrow_mut();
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
        let skills = loaded.skills.clone();
        let start_time = arm.measure()?.time;
        Ok(Execution {
            program,
            arm,
            options: options.clone(),
            skills,
            guards,
            on_error,
            statements,
            next: 0,
            start_time,
            trace: Vec::new(),
            current: task.from.text.clone(),
            report: RunReport {
                success: true,
                final_state: task.from.text.clone(),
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
                self.report.final_state = target.text.clone();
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
                    self.report.final_state = target.text.clone();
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
        trace: bool,
    ) -> Result<(StatementReport, Option<Problem>), ExecError> {
        let mut interpreter = Interpreter {
            program: self.program.borrow_mut(),
            arm: &mut self.arm,
            skills: Skills::new(self.skills.iter()),
            guards: std::mem::take(&mut self.guards),
            options: RunOptions {
                trace: self.options.trace && trace,
                ..self.options.clone()
            },
            statement: index,
            max_force: 0.0,
            trace: std::mem::take(&mut self.trace),
            target: None,
            current: std::mem::take(&mut self.current),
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
            target: statement.target().map(|t| t.text.clone()),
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
                call.name.text.clone()
            }
        }
        Statement::Motion(_) => "motion".to_string(),
        Statement::Abort(..) => "abort".to_string(),
    }
}

struct Interpreter<'a> {
    program: &'a mut LoadedProgram,
    arm: &'a mut dyn Arm,
    skills: Skills<'a>,
    guards: Vec<BoundGuard>,
    options: RunOptions,
    statement: usize,
    max_force: f64,
    trace: Vec<TraceRow>,
    /// The state the running statement goes to (a slide ends where it is reached).
    target: Option<String>,
    /// The last state reached (the task's `from` at first): a precise move starts from its pose.
    current: String,
}

type Handled = Result<(Outcome, Option<String>), Problem>;

impl Interpreter<'_> {
    /// Runs a statement with every recovery the task allows; `Err` is the failure diagnostic.
    fn statement_with_recovery(
        &mut self,
        statement: &Statement,
        on_error: &mut Option<Vec<Statement>>,
    ) -> Result<Handled, ExecError> {
        let span = statement.span();
        match self.attempt(statement, Mode::Task)? {
            Attempt::Done => Ok(Ok((Outcome::Reached, None))),
            Attempt::Interrupted(Interrupt::Guard(g)) => {
                let guard = self.guards[g].clone();
                match &guard.kind {
                    GuardKind::Abort(message) => Ok(Err(self.guard_problem(&guard, message, span))),
                    GuardKind::Recover(block) => {
                        let block = block.clone();
                        if let Some(problem) = self.run_block(&block)? {
                            return Ok(Err(problem));
                        }
                        match self.attempt(statement, Mode::Recovering)? {
                            Attempt::Done => Ok(Ok((
                                Outcome::Recovered,
                                Some("guard recovery block".into()),
                            ))),
                            other => Ok(Err(self.attempt_problem(
                                other,
                                statement,
                                "after the guard's recovery block and one retry",
                            ))),
                        }
                    }
                }
            }
            Attempt::Interrupted(interrupt) => Ok(Err(self.attempt_problem(
                Attempt::Interrupted(interrupt),
                statement,
                "",
            ))),
            Attempt::Mismatch(reached) => {
                let target = statement
                    .target()
                    .map(|t| t.text.clone())
                    .unwrap_or_default();
                let mut notes = Vec::new();
                match self.seat(statement, &reached, &target, Mode::Recovering)? {
                    Some(true) => {
                        return Ok(Ok((
                            Outcome::Recovered,
                            Some("seated by pressing harder".into()),
                        )))
                    }
                    Some(false) => {
                        notes.push(format!("pressing with {SEAT_FORCE} N did not seat it"))
                    }
                    None => {}
                }
                match self.separate(&reached, &target)? {
                    Some(Some(problem)) => return Ok(Err(problem)),
                    Some(None) => match self.attempt(statement, Mode::Recovering)? {
                        Attempt::Done => {
                            return Ok(Ok((Outcome::Recovered, Some("contact recovery".into()))))
                        }
                        Attempt::Mismatch(again) => {
                            notes.push(format!("the recovery twist removed the unintended contacts, but the retry reached {} again", again.describe()));
                        }
                        other => {
                            return Ok(Err(self.attempt_problem(
                                other,
                                statement,
                                "during the retry after contact recovery",
                            )))
                        }
                    },
                    None => {
                        let (_, unintended) = reached.split(
                            &self.program.states[&target].signature,
                            self.program.geometry.tolerance,
                        );
                        notes.push(if unintended.is_empty() {
                            "no unintended contact to remove: an intended contact is missing".to_string()
                        } else {
                            format!("no motion removes the {} unintended contact{} while keeping the intended ones (the recovery LP has τ* ≤ 0)", unintended.len(), if unintended.len() == 1 { "" } else { "s" })
                        });
                    }
                }
                if let Some(block) = on_error.take() {
                    if let Some(problem) = self.run_block(&block)? {
                        return Ok(Err(problem));
                    }
                    match self.attempt(statement, Mode::Recovering)? {
                        Attempt::Done => {
                            return Ok(Ok((Outcome::Recovered, Some("on error block".into()))))
                        }
                        Attempt::Mismatch(again) => notes.push(format!(
                            "after the `on error` block the retry reached {}",
                            again.describe()
                        )),
                        other => {
                            return Ok(Err(self.attempt_problem(
                                other,
                                statement,
                                "during the retry after the `on error` block",
                            )))
                        }
                    }
                }
                let expected = &self.program.states[&target].signature;
                Ok(Err(Problem::error(
                    codes::STATE,
                    format!("the statement did not reach `{target}`"),
                )
                .at(
                    span,
                    format!(
                        "reached {}; `{target}` is {}",
                        reached.describe(),
                        expected.describe()
                    ),
                )
                .help(format!("{}; the arm is stopped", notes.join("; ")))))
            }
        }
    }

    fn guard_problem(&self, guard: &BoundGuard, message: &str, span: Span) -> Problem {
        Problem::error(codes::GUARD, format!("the task aborted: {message}"))
            .at(span, "during this statement")
            .also(guard.span, "this guard fired")
            .help(format!(
                "the largest contact force was {:.1} N; the arm is stopped",
                self.max_force
            ))
    }

    fn attempt_problem(&self, attempt: Attempt, statement: &Statement, when: &str) -> Problem {
        let span = statement.span();
        let when = if when.is_empty() {
            String::new()
        } else {
            format!(" {when}")
        };
        match attempt {
            Attempt::Interrupted(Interrupt::Guard(g)) => {
                let guard = &self.guards[g];
                let message = match &guard.kind {
                    GuardKind::Abort(message) => message.clone(),
                    GuardKind::Recover(_) => "a recovery guard fired again".to_string(),
                };
                self.guard_problem(guard, &format!("{message}{when}"), span)
            }
            Attempt::Interrupted(Interrupt::Abort(message)) => {
                Problem::error(codes::ABORT, format!("the task aborted: {message}"))
                    .at(span, format!("aborted here{when}"))
                    .help("the program aborts on purpose here; the arm is stopped")
            }
            Attempt::Interrupted(Interrupt::Timeout(seconds)) => Problem::error(
                codes::TIMEOUT,
                format!("a motion did not end within {seconds} s{when}"),
            )
            .at(span, "this statement's motion never met its `until`")
            .help("check the `until` condition and the direction; the arm is stopped"),
            Attempt::Mismatch(reached) => Problem::error(
                codes::STATE,
                format!("the statement did not reach its state{when}"),
            )
            .at(span, format!("reached {}", reached.describe()))
            .help("the arm is stopped"),
            Attempt::Done => Problem::error(
                codes::STATE,
                "internal: a finished attempt reported as a failure",
            )
            .at(span, "here")
            .help("please report this"),
        }
    }

    /// Runs a recovery block; `Some` is the failure.
    fn run_block(&mut self, block: &[Statement]) -> Result<Option<Problem>, ExecError> {
        for statement in block {
            match self.attempt(statement, Mode::Recovering)? {
                Attempt::Done => {}
                other => {
                    return Ok(Some(self.attempt_problem(
                        other,
                        statement,
                        "in a recovery block",
                    )))
                }
            }
        }
        Ok(None)
    }

    /// When the reached contacts all lie on the target's planes but one is missing (a part that
    /// landed a degree off, on a corner instead of an edge), presses along the statement's last
    /// direction with [`SEAT_FORCE`] until the target is reached (at most [`SEAT_TIME`]), so
    /// that the wrist's compliance seats the part. `None`: not that case; else whether it worked.
    fn seat(
        &mut self,
        statement: &Statement,
        reached: &StateSignature,
        target: &str,
        mode: Mode,
    ) -> Result<Option<bool>, ExecError> {
        let Some(expected) = self.program.states.get(target).map(|s| s.signature.clone()) else {
            return Ok(None);
        };
        let (_, unintended) = reached.split(&expected, self.program.geometry.tolerance);
        if !unintended.is_empty() || reached.contacts.contacts.is_empty() {
            return Ok(None);
        }
        let direction = self
            .skills
            .expand(statement)?
            .iter()
            .rev()
            .find_map(|p| match p {
                Primitive::Motion(BoundMotion {
                    linear: Some(Linear::Velocity { dir, .. }),
                    ..
                }) => Some(*dir),
                _ => None,
            });
        let Some(direction) = direction else {
            return Ok(None);
        };
        let press = BoundMotion {
            linear: None,
            press: Some((direction, SEAT_FORCE)),
            angular: None,
            until: Some(Cond::Compare(
                bind::Measure::Time,
                CompareOp::Greater,
                SEAT_TIME,
            )),
            precise: false,
            comply_rotation: false,
        };
        if self.motion(&press, mode)?.is_some() {
            return Ok(Some(false));
        }
        let pose = self.arm.measure()?.pose;
        let seated = self.reached_target(&pose)?;
        if seated {
            self.current = target.to_string();
        }
        Ok(Some(seated))
    }

    /// The contact recovery of an execution error: `None` when the LP finds no twist,
    /// `Some(None)` when its motion ran, `Some(Some(problem))` when that motion failed.
    fn separate(
        &mut self,
        reached: &StateSignature,
        target: &str,
    ) -> Result<Option<Option<Problem>>, ExecError> {
        let Some(expected) = self.program.states.get(target) else {
            return Ok(None);
        };
        let tolerance = self.program.geometry.tolerance;
        let (intended, unintended) = reached.split(&expected.signature, tolerance);
        let keep: Vec<_> = intended.iter().map(|c| c.point_contact()).collect();
        let remove: Vec<_> = unintended.iter().map(|c| c.point_contact()).collect();
        let now = self.arm.measure()?;
        let origin = Point::from(now.pose.translation.vector);
        let Some(separation) = recovery::separating_twist(&keep, &remove, &origin, 50.0)? else {
            return Ok(None);
        };
        // Separate at 2 mm/s (at most 10 mm/s, 0.2 rad/s) until 1.5 tolerances (+ the sim's
        // allowance) apart.
        let mut k = 2.0 / separation.rate;
        let v = separation.velocity.norm();
        let w = separation.angular.norm();
        if v * k > 10.0 {
            k = 10.0 / v;
        }
        if w * k > 0.2 {
            k = 0.2 / w;
        }
        let duration = (1.5 * tolerance + 0.1) / (k * separation.rate);
        let motion = BoundMotion {
            linear: (v > 1e-9).then(|| Linear::Displace {
                by: separation.velocity * k * duration,
                speed: v * k,
            }),
            press: None,
            angular: (w > 1e-9).then(|| Angular::Turn {
                rotation: separation.angular * k * duration,
                centre: origin,
                speed: w * k,
            }),
            until: None,
            precise: false,
            comply_rotation: false,
        };
        match self.motion(&motion, Mode::Recovering)? {
            None => Ok(Some(None)),
            Some(interrupt) => Ok(Some(Some(
                Problem::error(codes::STATE, "the contact recovery motion was interrupted")
                    .at(
                        self.guards
                            .get(match interrupt {
                                Interrupt::Guard(g) => g,
                                _ => usize::MAX,
                            })
                            .map_or(Span::default(), |g| g.span),
                        "this guard fired",
                    )
                    .help("the arm is stopped"),
            ))),
        }
    }

    /// Runs a statement's primitives and verifies its `-> state`.
    fn attempt(&mut self, statement: &Statement, mode: Mode) -> Result<Attempt, ExecError> {
        let primitives = self.skills.expand(statement)?;
        self.target = statement.target().map(|t| t.text.clone());
        let precise = primitives.iter().find_map(|p| match p {
            Primitive::Motion(m) if m.precise => Some(match m.linear {
                Some(Linear::Displace { by, .. }) => by.try_normalize(1e-9),
                _ => None,
            }),
            _ => None,
        });
        if let Some(direction) = precise {
            if let Some(interrupt) = self.align_with_current_state(direction, mode)? {
                return Ok(Attempt::Interrupted(interrupt));
            }
        }
        for primitive in &primitives {
            match primitive {
                Primitive::Abort(message) => {
                    return Ok(Attempt::Interrupted(Interrupt::Abort(message.clone())))
                }
                Primitive::Motion(motion) => {
                    if let Some(interrupt) = self.motion(motion, mode)? {
                        return Ok(Attempt::Interrupted(interrupt));
                    }
                }
            }
        }
        let Some(target) = statement.target() else {
            return Ok(Attempt::Done);
        };
        let pose = self.arm.measure()?.pose;
        let reached = self.program.geometry.signature(&pose)?;
        let tolerance = self.program.geometry.tolerance;
        let expected = &self.program.states[&target.text].signature;
        Ok(if reached.matches(expected, tolerance) {
            self.current = target.text.clone();
            Attempt::Done
        } else {
            Attempt::Mismatch(Box::new(reached))
        })
    }

    /// The contacts at `pose` (contact detection only: no correction, no indices).
    fn detect_at(&self, pose: &Pose) -> contact::ContactSet {
        let geometry = &self.program.geometry;
        contact::detect(
            &geometry.held,
            &geometry.environment,
            pose,
            geometry.analyzer.settings(),
        )
    }

    /// Precise position control (`precise`): before a precise motion the held object is brought
    /// onto the declared pose of the state it starts from, so that the motion runs along the
    /// programmed path; compliance has left it a little off (a zero-clearance slot does not
    /// forgive a millimetre or a degree).
    fn align_with_current_state(
        &mut self,
        direction: Option<Vector>,
        mode: Mode,
    ) -> Result<Option<Interrupt>, ExecError> {
        let Some(declared) = self.program.states.get(&self.current).map(|s| s.pose) else {
            return Ok(None);
        };
        // Off the contacts first (until the wrist's spring is unloaded, so that the object is
        // where the hand is), then aligned `ALIGN_LIFT` back from the declared pose, then onto
        // it along the move: the object leaves its contacts instead of dragging them.
        let back = direction.map_or(Vector::zeros(), |d| -d * ALIGN_LIFT);
        if let Some(up) = direction.map(|d| -d) {
            let release = BoundMotion {
                linear: Some(Linear::Velocity {
                    dir: up,
                    speed: 2.0,
                }),
                press: None,
                angular: None,
                until: Some(Cond::Or(vec![
                    Cond::Compare(bind::Measure::Force(None), CompareOp::Less, 0.05),
                    Cond::Compare(
                        bind::Measure::Distance,
                        CompareOp::Greater,
                        2.0 * ALIGN_LIFT,
                    ),
                ])),
                precise: true,
                comply_rotation: false,
            };
            if let Some(interrupt) = self.motion(&release, mode)? {
                return Ok(Some(interrupt));
            }
        }
        let above = Pose::from_parts(
            na::Translation3::from(declared.translation.vector + back),
            declared.rotation,
        );
        // Closed loop on the measured object pose: a step that ends with the spring still
        // loaded leaves the object short of its goal, and the next step takes up the rest.
        for goal in std::iter::repeat_n(above, ALIGN_STEPS).chain([declared]) {
            let now = self.arm.measure()?.pose;
            let by = goal.translation.vector - now.translation.vector;
            let rotation = (goal.rotation * now.rotation.inverse()).scaled_axis();
            if by.norm() < 1e-4 && rotation.norm() < 1e-6 {
                continue;
            }
            let motion = BoundMotion {
                linear: Some(Linear::Displace { by, speed: 2.0 }),
                press: None,
                angular: Some(Angular::Turn {
                    rotation,
                    centre: Point::from(now.translation.vector),
                    speed: 2f64.to_radians(),
                }),
                until: None,
                precise: true,
                comply_rotation: false,
            };
            if let Some(interrupt) = self.motion(&motion, mode)? {
                return Ok(Some(interrupt));
            }
        }
        Ok(None)
    }

    /// Whether the contact state at `pose` is the running statement's target (true without one).
    fn reached_target(&mut self, pose: &Pose) -> Result<bool, ExecError> {
        let Some(target) = self.target.clone() else {
            return Ok(true);
        };
        let Some(expected) = self
            .program
            .states
            .get(&target)
            .map(|s| s.signature.clone())
        else {
            return Ok(true);
        };
        let reached = self.program.geometry.signature(pose)?;
        Ok(reached.matches(&expected, self.program.geometry.tolerance))
    }

    /// Runs one motion to its end; `Some` when a guard, or the timeout, interrupted it.
    fn motion(&mut self, motion: &BoundMotion, mode: Mode) -> Result<Option<Interrupt>, ExecError> {
        let start = self.arm.measure()?;
        let dt = self.arm.period();
        let plan = Plan::new(motion, &start.pose);
        // A slide (a velocity along or about an axis, a force against the contacts) also ends
        // where the contact it slides on reaches an edge, i.e. when a singular contact appears:
        // a quasi-static arm's pressing force need not drop when the support passes
        // continuously onto the next face.
        let slides = motion.press.is_some()
            && (matches!(motion.linear, Some(Linear::Velocity { .. }))
                || matches!(motion.angular, Some(Angular::Velocity { .. })));
        // A free turn (a `make_contact_rot`) also ends where it makes the target's contacts:
        // through the compliant wrist a face turned flat onto a wall raises the force only
        // slowly, and turning on would tip the part off the face it was to lay down.
        let turns = motion.press.is_none()
            && motion.linear.is_none()
            && matches!(motion.angular, Some(Angular::Velocity { .. }));
        let watch: Option<fn(&contact::ContactSet) -> Vec<ContactPair>> = if slides {
            Some(singular_pairs)
        } else if turns {
            Some(contact_pairs)
        } else {
            None
        };
        // The watched pairs so far: a new one ends the motion if the target is reached there.
        let mut watched = watch.map(|pairs| pairs(&self.detect_at(&start.pose)));
        let mut previous = start.pose;
        let mut distance = 0.0;
        let mut angle = 0.0;
        let mut travelled = 0.0;
        let mut turned = 0.0;
        let mut elapsed = 0.0;
        loop {
            if elapsed > self.options.motion_timeout {
                return Ok(Some(Interrupt::Timeout(self.options.motion_timeout)));
            }
            let linear_speed = plan.linear_total.map_or(plan.linear_speed, |total| {
                plan.linear_speed.min((total - travelled).max(0.0) / dt)
            });
            let angular_speed = plan.angular_total.map_or(plan.angular_speed, |total| {
                plan.angular_speed.min((total - turned).max(0.0) / dt)
            });
            travelled += linear_speed * dt;
            turned += angular_speed * dt;
            let mut command = plan.command;
            command.origin = plan.base + plan.linear_dir * (travelled - linear_speed * dt);
            if plan.has_linear {
                command.linear[0] = Setpoint::Velocity(linear_speed);
            }
            if plan.has_angular {
                command.angular[0] = Setpoint::Velocity(angular_speed);
            }
            let measurement = self.arm.command(&command)?;
            elapsed += dt;
            distance += (measurement.pose.translation.vector - previous.translation.vector).norm();
            angle += (measurement.pose.rotation * previous.rotation.inverse()).angle();
            previous = measurement.pose;
            // One detection per period at most: for the contact watch (slides, free turns), or
            // to count the contacts when the arm does not report them.
            let detected = (watched.is_some() || measurement.contacts.is_none())
                .then(|| self.detect_at(&measurement.pose));
            let contacts = measurement
                .contacts
                .or_else(|| detected.as_ref().map(|set| set.contacts.len()))
                .unwrap_or(0);
            self.max_force = self.max_force.max(measurement.wrench.force.norm());
            if self.options.trace {
                self.trace
                    .push(TraceRow::new(&measurement, self.statement, contacts));
            }
            let sample = Sample {
                force: measurement.wrench.force,
                torque: measurement.wrench.torque,
                contacts,
                distance,
                angle,
                time: elapsed,
            };
            for (g, guard) in self.guards.iter().enumerate() {
                let armed = mode == Mode::Task || matches!(guard.kind, GuardKind::Abort(_));
                if guard.condition.holds(&sample) {
                    if armed {
                        return Ok(Some(Interrupt::Guard(g)));
                    }
                    // A recovery guard firing while recovering ends the recovery as a failure.
                    return Ok(Some(Interrupt::Guard(g)));
                }
            }
            if motion.until.as_ref().is_some_and(|c| c.holds(&sample)) {
                return Ok(None);
            }
            if let (Some(before), Some(pairs), Some(detected)) = (&mut watched, watch, &detected) {
                let now = pairs(detected);
                if now.iter().any(|pair| !before.contains(pair)) {
                    if self.reached_target(&measurement.pose)? {
                        return Ok(None);
                    }
                    // Another new contact on the way (a corner passing an edge): go on.
                    for pair in now {
                        if !before.contains(&pair) {
                            before.push(pair);
                        }
                    }
                }
            }
            let linear_done = plan
                .linear_total
                .is_none_or(|total| travelled >= total - 1e-12);
            let angular_done = plan
                .angular_total
                .is_none_or(|total| turned >= total - 1e-12);
            let positional = plan.linear_total.is_some() || plan.angular_total.is_some();
            if positional && linear_done && angular_done {
                return Ok(None);
            }
        }
    }
}

/// A motion's task frame and set-points; position set-points as total travel.
struct Plan {
    command: HybridCommand,
    has_linear: bool,
    has_angular: bool,
    linear_speed: f64,
    angular_speed: f64,
    linear_total: Option<f64>,
    angular_total: Option<f64>,
    /// Where the task frame's origin starts; it moves with the translation.
    base: Point,
    linear_dir: Vector,
}

/// A contact's feature pair, which names it across poses.
type ContactPair = (contact::ContactKind, contact::Feature, contact::Feature);

/// The singular contacts of a contact set, by feature pair.
fn singular_pairs(set: &contact::ContactSet) -> Vec<ContactPair> {
    set.contacts
        .iter()
        .filter(|c| c.group.is_some())
        .map(|c| c.pair())
        .collect()
}

/// The feature pairs of every contact of `set`.
fn contact_pairs(set: &contact::ContactSet) -> Vec<ContactPair> {
    set.contacts.iter().map(|c| c.pair()).collect()
}

/// An orthonormal basis whose first column is `first` (and second `second`, made orthogonal).
fn basis(first: Vector, second: Option<Vector>) -> na::Matrix3<f64> {
    let x = first.normalize();
    let y = second
        .map(|s| s - x * x.dot(&s))
        .and_then(|s| s.try_normalize(1e-9))
        .unwrap_or_else(|| {
            let other = if x.x.abs() < 0.9 {
                Vector::x()
            } else {
                Vector::y()
            };
            x.cross(&other).normalize()
        });
    na::Matrix3::from_columns(&[x, y, x.cross(&y)])
}

impl Plan {
    fn new(motion: &BoundMotion, start: &Pose) -> Plan {
        let mut command = HybridCommand::hold();
        command.precise = motion.precise;
        let mut plan = Plan {
            command,
            has_linear: false,
            has_angular: false,
            linear_speed: 0.0,
            angular_speed: 0.0,
            linear_total: None,
            angular_total: None,
            base: Point::from(start.translation.vector),
            linear_dir: Vector::zeros(),
        };
        let linear_dir = match motion.linear {
            Some(Linear::Velocity { dir, speed }) => {
                plan.linear_speed = speed;
                Some(dir)
            }
            Some(Linear::Displace { by, speed }) if by.norm() > 1e-12 => {
                plan.linear_speed = speed;
                plan.linear_total = Some(by.norm());
                Some(by.normalize())
            }
            _ => None,
        };
        let press = motion.press;
        match (linear_dir, press) {
            (Some(dir), press) => {
                plan.has_linear = true;
                plan.linear_dir = dir;
                plan.command.linear_axes = basis(dir, press.map(|p| p.0));
                if let Some((_, force)) = press {
                    plan.command.linear[1] = Setpoint::Force(force);
                }
            }
            (None, Some((dir, force))) => {
                let turning = match motion.angular {
                    Some(Angular::Velocity { axis, .. }) => Some(axis),
                    Some(Angular::Turn { rotation, .. }) => rotation.try_normalize(1e-12),
                    None => None,
                };
                // Turning while pressing: the translation across the press, in the plane of the
                // turn, complies (0 N), so that the contacts, not the hand, decide where the
                // turning object goes; along the axis it holds still.
                let across = turning.map(|axis| axis.cross(&dir));
                plan.command.linear_axes = basis(dir, across);
                plan.command.linear[0] = Setpoint::Force(force);
                if across.is_some_and(|a| a.norm() > 1e-9) {
                    plan.command.linear[1] = Setpoint::Force(0.0);
                }
            }
            (None, None) => {}
        }
        let angular = match motion.angular {
            Some(Angular::Velocity {
                axis,
                centre,
                speed,
            }) => Some((axis, centre, speed, None)),
            Some(Angular::Turn {
                rotation,
                centre,
                speed,
            }) if rotation.norm() > 1e-12 => {
                Some((rotation.normalize(), centre, speed, Some(rotation.norm())))
            }
            _ => None,
        };
        if motion.comply_rotation {
            plan.command.angular = [Setpoint::Force(0.0); 3];
        }
        if let Some((axis, centre, speed, total)) = angular {
            plan.has_angular = true;
            // A displacement moves the held object's origin; otherwise rotations are about
            // the centre, which translates with the body.
            if plan.linear_total.is_none() || total.is_none() {
                plan.base = centre;
            }
            plan.command.angular_axes = basis(axis, None);
            plan.angular_speed = speed;
            plan.angular_total = total;
        }
        // Position set-points on both blocks finish together (a straight screw motion).
        if let (Some(d), Some(a)) = (plan.linear_total, plan.angular_total) {
            let duration = (d / plan.linear_speed).max(a / plan.angular_speed);
            plan.linear_speed = d / duration;
            plan.angular_speed = a / duration;
        }
        plan
    }
}

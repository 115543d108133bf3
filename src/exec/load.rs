//! Loading a program for execution: reading and checking it (only checked programs run), its
//! scene's solids in millimetres with the contact analysis on them, and every state analysed at
//! its declared pose.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::settings::ExecSettings;
use super::verify::{Comparison, StateSignature};
use crate::analysis::{Analyzer, Scene};
use crate::arm::world::Parts;
use crate::arm::ArmError;
use crate::check::{check_program, state_pose, AnalysisGeometry, SkillInfo};
use crate::dof::DofError;
use crate::geom::{Polyhedron, Pose};
use crate::lang::ast::{Program, TaskDecl};
use crate::lang::{Report, SourceFile};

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
    World(Box<crate::arm::world::WorldError>),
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

/// The scene's two solids in millimetres with the contact analysis on them.
#[derive(Debug, Clone)]
pub struct Geometry {
    pub held: Polyhedron,
    pub environment: Polyhedron,
    /// How states are compared in execution; its tolerance is the contact tolerance of the
    /// analysis ([`ExecSettings::comparison`]).
    pub comparison: Comparison,
    pub analyzer: Analyzer,
    /// The scene's parts as modelled (what a simulated world is built from).
    pub parts: Parts,
    /// The scene's own contact tolerance (mm).
    pub scene_tolerance: f64,
}

impl Geometry {
    /// The solids of a loaded scene, rescaled to millimetres when the scene is in metres,
    /// compared as `settings` say.
    pub fn of_scene(scene: &Scene, settings: &ExecSettings) -> Result<Geometry, ExecError> {
        let scale = scene.demonstration.units.in_metres() * 1e3;
        let scene_tolerance = scene.analyzer.settings().tolerance * scale;
        let comparison = settings.comparison(scene_tolerance);
        let parts = Parts::of_demonstration(&scene.demonstration);
        let (held, environment) = if scale == 1.0 {
            (
                scene.analyzer.held().clone(),
                scene.analyzer.environment().clone(),
            )
        } else {
            let solid = |part: &crate::arm::world::Part| {
                Polyhedron::from_mesh(&part.mesh).map_err(|e| ExecError::Geometry {
                    reason: e.to_string(),
                })
            };
            (solid(&parts.held)?, solid(&parts.environment)?)
        };
        let analyzer = Analyzer::new(
            held.clone(),
            environment.clone(),
            comparison.contact_settings(),
        );
        Ok(Geometry {
            held,
            environment,
            comparison,
            analyzer,
            parts,
            scene_tolerance,
        })
    }

    /// The contact tolerance of execution (mm).
    pub fn tolerance(&self) -> f64 {
        self.comparison.tolerance
    }

    /// The contact state at `pose` (corrected onto the contact surface first).
    pub fn signature(&mut self, pose: &Pose) -> Result<StateSignature, ExecError> {
        let analysis = self.analyzer.analyze(pose)?;
        Ok(StateSignature::new(
            analysis.contacts,
            analysis.indices,
            analysis.corrected,
            *pose,
            &self.comparison,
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
        let settings = ExecSettings::default();
        let mut geometry = Geometry::of_scene(&scene, &settings)?;
        let mut states = HashMap::new();
        for decl in program.states() {
            let pose = state_pose(decl).ok_or_else(|| ExecError::StatePose {
                name: decl.name.text.to_string(),
            })?;
            let signature = geometry.signature(&pose)?;
            states.insert(
                decl.name.text.to_string(),
                ExpectedState {
                    name: decl.name.text.to_string(),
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

    /// Compares states as `settings` say (an arm's accuracy widens the tolerance): the states
    /// are analysed again when the comparison changes.
    pub fn compare_as(&mut self, settings: &ExecSettings) -> Result<(), ExecError> {
        let comparison = settings.comparison(self.geometry.scene_tolerance);
        if comparison == self.geometry.comparison {
            return Ok(());
        }
        self.geometry.comparison = comparison;
        self.geometry.analyzer = Analyzer::new(
            self.geometry.held.clone(),
            self.geometry.environment.clone(),
            comparison.contact_settings(),
        );
        for state in self.states.values_mut() {
            state.signature = self.geometry.signature(&state.pose)?;
        }
        Ok(())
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
            .get(task.from.text.as_str())
            .map(|s| s.pose)
            .ok_or_else(|| ExecError::StatePose {
                name: task.from.text.to_string(),
            })
    }
}

//! The baseline: open-loop replay of a demonstration under position control. The hand follows
//! the demonstrated trajectory of the held object (each frame's pose corrected onto its contact
//! surface, interpolated at most 10 mm/s and 10 deg/s), moved as a whole with a perturbed
//! start; success is the demonstration's final contact state reached (the rule of [`super::verify`])
//! without the contact force exceeding the guard.

use std::path::{Path, PathBuf};

use super::{ExecError, Geometry, Outcome, Perturbation, RunReport, StatementReport, TraceRow};
use crate::analysis::Scene;
use crate::arm::{Arm, HybridCommand, Setpoint};
use crate::geom::{na, Point, Pose};
use crate::lang::Problem;

use super::verify::StateSignature;

/// Replay settings.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// N: the replay fails when the contact force exceeds this.
    pub guard: f64,
    pub offset: Perturbation,
    /// mm/s.
    pub speed: f64,
    /// rad/s.
    pub angular_speed: f64,
    pub trace: bool,
}

impl Default for ReplayOptions {
    fn default() -> ReplayOptions {
        ReplayOptions {
            guard: 30.0,
            offset: Perturbation::NONE,
            speed: 10.0,
            angular_speed: 10f64.to_radians(),
            trace: false,
        }
    }
}

/// A demonstration prepared for replay.
#[derive(Debug, Clone)]
pub struct Replay {
    pub source: PathBuf,
    pub geometry: Geometry,
    /// The corrected poses of the held object (mm), one per frame.
    pub poses: Vec<Pose>,
    /// The final frame's contact state.
    pub expected: StateSignature,
}

impl Replay {
    pub fn load(path: &Path, tolerance: Option<f64>) -> Result<Replay, ExecError> {
        let scene = Scene::load(path, tolerance)?;
        let mut geometry = Geometry::of_scene(&scene, &super::ExecSettings::default())?;
        let scale = scene.demonstration.units.in_metres() * 1e3;
        let mut poses = Vec::new();
        for frame in &scene.demonstration.frames {
            let observed = frame.held_in_environment;
            let in_mm = Pose::from_parts(
                na::Translation3::from(observed.translation.vector * scale),
                observed.rotation,
            );
            poses.push(geometry.analyzer.analyze(&in_mm)?.corrected);
        }
        let last = poses.last().copied().ok_or_else(|| ExecError::Binding {
            message: format!("{} has no frames", path.display()),
        })?;
        let expected = geometry.signature(&last)?;
        Ok(Replay {
            source: path.to_path_buf(),
            geometry,
            poses,
            expected,
        })
    }

    /// The perturbed start pose.
    pub fn start(&self, offset: &Perturbation) -> Pose {
        offset.apply(&self.poses[0])
    }

    /// Replays on `arm`, which holds the object at [`Replay::start`].
    pub fn run(
        &mut self,
        arm: &mut dyn Arm,
        options: &ReplayOptions,
    ) -> Result<RunReport, ExecError> {
        let dt = arm.period();
        let start_time = arm.measure()?.time;
        // The whole trajectory moved with the start: P_i' = P_0' P_0⁻¹ P_i.
        let shift = self.start(&options.offset) * self.poses[0].inverse();
        let path: Vec<Pose> = self.poses.iter().map(|p| shift * p).collect();
        let mut trace = Vec::new();
        let mut max_force: f64 = 0.0;
        let mut current = path[0];
        let mut failure = None;
        'segments: for next in path.iter().skip(1) {
            let distance = (next.translation.vector - current.translation.vector).norm();
            let angle = (next.rotation * current.rotation.inverse()).angle();
            let duration = (distance / options.speed)
                .max(angle / options.angular_speed)
                .max(dt);
            let ticks = (duration / dt).ceil() as usize;
            let from = current;
            for k in 1..=ticks {
                let target = from.lerp_slerp(next, k as f64 / ticks as f64);
                let v = (target.translation.vector - current.translation.vector) / dt;
                let w = (target.rotation * current.rotation.inverse()).scaled_axis() / dt;
                let command = HybridCommand {
                    origin: Point::from(current.translation.vector),
                    linear: [
                        Setpoint::Velocity(v.x),
                        Setpoint::Velocity(v.y),
                        Setpoint::Velocity(v.z),
                    ],
                    angular: [
                        Setpoint::Velocity(w.x),
                        Setpoint::Velocity(w.y),
                        Setpoint::Velocity(w.z),
                    ],
                    ..HybridCommand::hold()
                };
                current = target;
                let measurement = arm.command(&command)?;
                let force = measurement.wrench.force.norm();
                max_force = max_force.max(force);
                if options.trace {
                    trace.push(TraceRow::new(
                        &measurement,
                        0,
                        measurement.contacts.unwrap_or(0),
                    ));
                }
                if force > options.guard {
                    failure = Some(
                        Problem::error(
                            super::codes::GUARD,
                            format!(
                                "the replay exceeded the guard force: {force:.1} N > {} N",
                                options.guard
                            ),
                        )
                        .help("open-loop position replay cannot absorb the misplacement; the arm is stopped"),
                    );
                    break 'segments;
                }
            }
        }
        arm.stop()?;
        let end = arm.measure()?;
        if failure.is_none() {
            let reached = self.geometry.signature(&end.pose)?;
            if !reached.matches(&self.expected, &self.geometry.comparison) {
                failure = Some(
                    Problem::error(
                        super::codes::STATE,
                        "the replay did not reach the demonstration's final state",
                    )
                    .help(format!(
                        "reached {}; the final state is {}",
                        reached.describe(),
                        self.expected.describe()
                    )),
                );
            }
        }
        let success = failure.is_none();
        let duration = end.time - start_time;
        Ok(RunReport {
            success,
            final_state: if success {
                "final".into()
            } else {
                "unknown".into()
            },
            statements: vec![StatementReport {
                statement: "replay".into(),
                outcome: if success {
                    Outcome::Reached
                } else {
                    Outcome::Failed
                },
                time: duration,
                max_force,
                target: Some("final".into()),
                recovery: None,
            }],
            duration,
            failure,
            stopped: arm.is_stopped(),
            trace,
        })
    }
}

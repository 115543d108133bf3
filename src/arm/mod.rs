//! The backend an interpreter drives (DESIGN §7): one hybrid motion command per control period,
//! answered by one measurement. The trait is shaped as a request/reply per period so that a
//! remote arm (newline-delimited JSON over TCP) can implement it with one message each way.
//!
//! Conventions: the environment object's frame, millimetres, radians, seconds, newtons and
//! newton-metres. The measured wrench is the *contact* wrench on the held object (the sum of the
//! forces the environment exerts on it), the quantity the language's `force` and `torque`
//! measures are defined on; its torque is taken about the held object's frame origin.

pub mod sim;

use serde::{Deserialize, Serialize};

use crate::geom::{na, Point, Pose, Vector};

/// The set-point of one task-frame axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Setpoint {
    /// Velocity along (mm/s) or about (rad/s) the axis.
    Velocity(f64),
    /// The force (N) or torque (N·m) with which the held object pushes along/about the axis.
    Force(f64),
}

/// A hybrid motion for one control period. The translational axes are the columns of
/// `linear_axes`, the rotational ones those of `angular_axes` (both orthonormal, environment
/// frame); linear velocities are those of the held body's point at `origin`, rotations are about
/// axes through `origin`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HybridCommand {
    pub origin: Point,
    pub linear_axes: na::Matrix3<f64>,
    pub linear: [Setpoint; 3],
    pub angular_axes: na::Matrix3<f64>,
    pub angular: [Setpoint; 3],
    /// The program asks for precise position control (`precise`).
    pub precise: bool,
}

impl HybridCommand {
    /// Hold still: zero velocity on every axis.
    pub fn hold() -> HybridCommand {
        HybridCommand {
            origin: Point::origin(),
            linear_axes: na::Matrix3::identity(),
            linear: [Setpoint::Velocity(0.0); 3],
            angular_axes: na::Matrix3::identity(),
            angular: [Setpoint::Velocity(0.0); 3],
            precise: false,
        }
    }
}

/// A force and a torque.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Wrench {
    /// N.
    pub force: Vector,
    /// N·m, about the held object's frame origin.
    pub torque: Vector,
}

/// What the arm reports after a period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// Seconds since the arm started.
    pub time: f64,
    /// The held object's pose in the environment frame.
    pub pose: Pose,
    /// The contact wrench on the held object.
    pub wrench: Wrench,
    /// The number of point contacts, when the backend knows it (a simulator does; a real arm
    /// does not, and the interpreter then counts them from the pose).
    pub contacts: Option<usize>,
}

/// Why an arm could not execute a command.
#[derive(Debug, Clone, PartialEq, thiserror::Error, miette::Diagnostic)]
pub enum ArmError {
    #[error("the simulator's contact QP failed: {status}")]
    #[diagnostic(
        code(apo::arm::solver),
        help("the contact configuration is numerically degenerate; try a larger `penetration_allowance` or a slower motion")
    )]
    Solver { status: String },
    #[error("the arm reported an error: {message}")]
    #[diagnostic(
        code(apo::arm::backend),
        help("check the arm backend (its connection and its own log)")
    )]
    Backend { message: String },
}

/// A robot arm (or its simulation) holding the object.
pub trait Arm {
    /// The control period in seconds.
    fn period(&self) -> f64;
    /// The current measurement, without moving.
    fn measure(&mut self) -> Result<Measurement, ArmError>;
    /// Executes `command` for one period and reports the measurement at its end.
    fn command(&mut self, command: &HybridCommand) -> Result<Measurement, ArmError>;
    /// Stops all motion (the hand holds its pose).
    fn stop(&mut self) -> Result<(), ArmError>;
    /// Whether the arm has been stopped and not commanded since.
    fn is_stopped(&self) -> bool;
}

/// A borrowed arm is an arm (so that an [`crate::exec::Execution`] can own or borrow one).
impl<T: Arm + ?Sized> Arm for &mut T {
    fn period(&self) -> f64 {
        (**self).period()
    }
    fn measure(&mut self) -> Result<Measurement, ArmError> {
        (**self).measure()
    }
    fn command(&mut self, command: &HybridCommand) -> Result<Measurement, ArmError> {
        (**self).command(command)
    }
    fn stop(&mut self) -> Result<(), ArmError> {
        (**self).stop()
    }
    fn is_stopped(&self) -> bool {
        (**self).is_stopped()
    }
}

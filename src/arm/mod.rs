//! The backend an interpreter drives: one hybrid motion command per control period,
//! answered by one measurement. The trait is shaped as a request/reply per period so that a
//! remote arm (newline-delimited JSON over TCP, [`remote`], [`protocol`], docs/protocol.md)
//! implements it with one message each way.
//!
//! Conventions: the environment object's frame, millimetres, radians, seconds, newtons and
//! newton-metres. The measured wrench is the *contact* wrench on the held object (the sum of the
//! forces the environment exerts on it), the quantity the language's `force` and `torque`
//! measures are defined on; its torque is taken about the held object's frame origin.

pub mod protocol;
pub mod remote;
pub mod server;
pub mod sim;
pub mod world;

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

/// How far an arm's measurements may be off the truth: what its driver reports (docs/protocol.md,
/// `welcome`). The interpreter widens what depends on measurement by it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Accuracy {
    /// mm: the measured pose's position (a simulator's contact penetration, a real arm's
    /// calibration).
    pub position: f64,
    /// rad: the measured pose's orientation.
    pub angle: f64,
    /// N: the noise of the measured wrench's force.
    pub force: f64,
}

impl Accuracy {
    /// What the interpreter assumes of an arm that does not say.
    pub const UNREPORTED: Accuracy = Accuracy {
        position: 0.05,
        angle: 0.001,
        force: 0.2,
    };

    /// Whether every figure is finite and non-negative.
    pub fn is_valid(&self) -> bool {
        [self.position, self.angle, self.force]
            .iter()
            .all(|x| x.is_finite() && *x >= 0.0)
    }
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
    #[error("cannot connect to the arm at {address}: {reason}")]
    #[diagnostic(
        code(apo::arm::connect),
        help("start the arm's driver (for the simulator: `apo serve-sim PROGRAM --port PORT`) and check `--arm remote:HOST:PORT`")
    )]
    Connect { address: String, reason: String },
    #[error("the handshake with the arm at {address} failed: {reason}")]
    #[diagnostic(
        code(apo::arm::handshake),
        help("the driver must speak protocol {protocol} in mm, rad, s, N and Nm, in the environment frame (docs/protocol.md); {stop}", protocol = protocol::PROTOCOL)
    )]
    Handshake {
        address: String,
        reason: String,
        stop: String,
    },
    #[error("the arm at {address} closed the connection before answering {during}")]
    #[diagnostic(
        code(apo::arm::disconnected),
        help("the driver ended the session (see its log); no `stop` can be sent over a closed connection: a driver must stop the arm when its client goes away")
    )]
    Disconnected {
        address: String,
        during: String,
        reason: String,
    },
    #[error("the arm at {address} did not answer {during} within {timeout_ms} ms")]
    #[diagnostic(
        code(apo::arm::timeout),
        help("each reply is due within the deadline (`--arm-timeout MS`; by default 10 control periods, at least 100 ms); {stop}")
    )]
    Timeout {
        address: String,
        during: String,
        timeout_ms: u64,
        stop: String,
    },
    #[error("the arm at {address} sent a malformed reply to {during}: {reason}")]
    #[diagnostic(
        code(apo::arm::malformed),
        help("each reply is one JSON object on one line, as docs/protocol.md specifies; {stop}")
    )]
    Malformed {
        address: String,
        during: String,
        reason: String,
        stop: String,
    },
    #[error("the arm at {address} answered {during} with `seq` {got}, not {expected}")]
    #[diagnostic(
        code(apo::arm::sequence),
        help("each reply carries the `seq` of the request it answers, one reply per request, in order; {stop}")
    )]
    OutOfOrder {
        address: String,
        during: String,
        expected: u64,
        got: u64,
        stop: String,
    },
    #[error("the arm at {address} reported an error on {during}: {message}")]
    #[diagnostic(
        code(apo::arm::reported),
        help("the driver refused or failed the request (see its log); {stop}")
    )]
    Reported {
        address: String,
        during: String,
        message: String,
        stop: String,
    },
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
    /// How far its measurements may be off.
    fn accuracy(&self) -> Accuracy {
        Accuracy::UNREPORTED
    }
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
    fn accuracy(&self) -> Accuracy {
        (**self).accuracy()
    }
}

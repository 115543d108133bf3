//! The wire format of the remote arm (docs/protocol.md): newline-delimited JSON, one object per
//! line, each with a `"type"`. The client sends [`Request`]s, the arm answers each with one
//! [`Reply`] carrying the request's `seq`. Numbers are written as the shortest decimal that reads
//! back to the same `f64` (and read back exactly), so a remote run is bit-identical to an
//! in-process one. Receivers ignore fields they do not know.

use std::io::Read;
use std::net::TcpStream;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{HybridCommand, Measurement, Setpoint, Wrench};
use crate::geom::{na, Point, Pose, Vector};

/// The protocol version this build speaks.
pub const PROTOCOL: u32 = 1;

/// The longest line either side accepts (bytes, newline excluded).
pub const MAX_LINE: usize = 1 << 20;

/// The units every number is in; the arm states them in its welcome and the client checks them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Units {
    pub length: String,
    pub angle: String,
    pub time: String,
    pub force: String,
    pub torque: String,
}

impl Units {
    /// mm, rad, s, N, Nm.
    pub fn expected() -> Units {
        Units {
            length: "mm".into(),
            angle: "rad".into(),
            time: "s".into(),
            force: "N".into(),
            torque: "Nm".into(),
        }
    }
}

/// The frames poses, axes and wrenches are expressed in.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frames {
    /// Whose pose in which frame: the held object's frame in the environment object's frame.
    pub pose: String,
    /// The frame of command axes, origins and wrench components.
    pub axes: String,
    /// The point torques are taken about: the held object's frame origin.
    pub torque_origin: String,
}

impl Frames {
    /// `held_in_environment`, `environment`, `held`.
    pub fn expected() -> Frames {
        Frames {
            pose: "held_in_environment".into(),
            axes: "environment".into(),
            torque_origin: "held".into(),
        }
    }
}

/// A message from the client (the interpreter) to the arm.
// One message lives at a time, on the stack: boxing the command would allocate every period.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Request {
    /// Opens the session.
    Hello {
        seq: u64,
        protocol: u32,
        client: String,
    },
    /// Starts the task with the held object at `pose` (a simulator resets there; a real arm
    /// moves there or refuses), or wherever it is when `pose` is absent.
    Start {
        seq: u64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pose: Option<[f64; 7]>,
    },
    /// The current measurement, without moving.
    Measure { seq: u64 },
    /// One control period of a hybrid motion.
    Command {
        seq: u64,
        #[serde(flatten)]
        command: WireCommand,
    },
    /// Stop all motion; the hand holds its pose.
    Stop { seq: u64 },
}

impl Request {
    pub fn seq(&self) -> u64 {
        match self {
            Request::Hello { seq, .. }
            | Request::Start { seq, .. }
            | Request::Measure { seq }
            | Request::Command { seq, .. }
            | Request::Stop { seq } => *seq,
        }
    }

    /// The message's `type`.
    pub fn kind(&self) -> &'static str {
        match self {
            Request::Hello { .. } => "hello",
            Request::Start { .. } => "start",
            Request::Measure { .. } => "measure",
            Request::Command { .. } => "command",
            Request::Stop { .. } => "stop",
        }
    }
}

/// A message from the arm to the client.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Reply {
    /// Answers `hello`.
    Welcome {
        seq: u64,
        protocol: u32,
        /// A human-readable name of the arm (or simulator).
        arm: String,
        /// The control period, seconds.
        period: f64,
        units: Units,
        frames: Frames,
        /// How far its measurements may be off (optional; apo assumes
        /// [`super::Accuracy::UNREPORTED`] without it).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        accuracy: Option<super::Accuracy>,
    },
    /// Answers `start`, `measure` and `command`.
    Measurement {
        seq: u64,
        #[serde(flatten)]
        measurement: WireMeasurement,
    },
    /// Answers `stop`.
    Stopped { seq: u64 },
    /// The arm refused or failed the request `seq` (absent when the request was unreadable).
    Error {
        #[serde(default)]
        seq: Option<u64>,
        message: String,
    },
}

impl Reply {
    /// The message's `type`.
    pub fn kind(&self) -> &'static str {
        match self {
            Reply::Welcome { .. } => "welcome",
            Reply::Measurement { .. } => "measurement",
            Reply::Stopped { .. } => "stopped",
            Reply::Error { .. } => "error",
        }
    }
}

/// A [`HybridCommand`] on the wire: each axis triple is three unit vectors (the columns of the
/// task frame), environment frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WireCommand {
    /// mm.
    pub origin: [f64; 3],
    pub linear_axes: [[f64; 3]; 3],
    pub linear: [Setpoint; 3],
    pub angular_axes: [[f64; 3]; 3],
    pub angular: [Setpoint; 3],
    pub precise: bool,
}

fn columns(matrix: &na::Matrix3<f64>) -> [[f64; 3]; 3] {
    [0, 1, 2].map(|j| [matrix[(0, j)], matrix[(1, j)], matrix[(2, j)]])
}

fn from_columns(columns: &[[f64; 3]; 3]) -> na::Matrix3<f64> {
    na::Matrix3::from_columns(&columns.map(|c| Vector::new(c[0], c[1], c[2])))
}

impl From<&HybridCommand> for WireCommand {
    fn from(command: &HybridCommand) -> WireCommand {
        WireCommand {
            origin: [command.origin.x, command.origin.y, command.origin.z],
            linear_axes: columns(&command.linear_axes),
            linear: command.linear,
            angular_axes: columns(&command.angular_axes),
            angular: command.angular,
            precise: command.precise,
        }
    }
}

impl WireCommand {
    /// The command, or why it is unusable (a non-finite number, axes that are not orthonormal).
    pub fn to_command(&self) -> Result<HybridCommand, String> {
        let mut numbers = self
            .origin
            .iter()
            .chain(self.linear_axes.iter().flatten())
            .chain(self.angular_axes.iter().flatten())
            .copied()
            .chain(self.linear.iter().chain(&self.angular).map(|s| match s {
                Setpoint::Velocity(x) | Setpoint::Force(x) => *x,
            }));
        if numbers.any(|x| !x.is_finite()) {
            return Err("the command has a number that is not finite".into());
        }
        let linear_axes = from_columns(&self.linear_axes);
        let angular_axes = from_columns(&self.angular_axes);
        for (name, axes) in [
            ("linear_axes", &linear_axes),
            ("angular_axes", &angular_axes),
        ] {
            let error = (axes.transpose() * axes - na::Matrix3::identity())
                .abs()
                .max();
            if error > 1e-6 {
                return Err(format!("`{name}` are not orthonormal (error {error:.2e})"));
            }
        }
        Ok(HybridCommand {
            origin: Point::new(self.origin[0], self.origin[1], self.origin[2]),
            linear_axes,
            linear: self.linear,
            angular_axes,
            angular: self.angular,
            precise: self.precise,
        })
    }
}

/// A [`Measurement`] on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WireMeasurement {
    /// Seconds since the arm started.
    pub time: f64,
    /// x, y, z (mm), qx, qy, qz, qw.
    pub pose: [f64; 7],
    /// fx, fy, fz (N), tx, ty, tz (Nm).
    pub wrench: [f64; 6],
    /// The number of point contacts, when the arm knows it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contacts: Option<usize>,
}

impl From<&Measurement> for WireMeasurement {
    fn from(m: &Measurement) -> WireMeasurement {
        let (f, t) = (m.wrench.force, m.wrench.torque);
        WireMeasurement {
            time: m.time,
            pose: pose_to_wire(&m.pose),
            wrench: [f.x, f.y, f.z, t.x, t.y, t.z],
            contacts: m.contacts,
        }
    }
}

impl WireMeasurement {
    /// The measurement, or why it is unusable.
    pub fn to_measurement(&self) -> Result<Measurement, String> {
        if !self.time.is_finite() || self.wrench.iter().any(|x| !x.is_finite()) {
            return Err("the measurement has a number that is not finite".into());
        }
        let w = self.wrench;
        Ok(Measurement {
            time: self.time,
            pose: pose_from_wire(&self.pose)?,
            wrench: Wrench {
                force: Vector::new(w[0], w[1], w[2]),
                torque: Vector::new(w[3], w[4], w[5]),
            },
            contacts: self.contacts,
        })
    }
}

/// `[x, y, z, qx, qy, qz, qw]`.
pub fn pose_to_wire(pose: &Pose) -> [f64; 7] {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    [t.x, t.y, t.z, q.i, q.j, q.k, q.w]
}

/// The pose of `[x, y, z, qx, qy, qz, qw]`; a quaternion within 1e-12 of unit length is taken
/// as it is (so that poses cross the wire bit-exact), one within 1e-3 is normalised.
pub fn pose_from_wire(p: &[f64; 7]) -> Result<Pose, String> {
    if p.iter().any(|x| !x.is_finite()) {
        return Err("the pose has a number that is not finite".into());
    }
    let q = na::Quaternion::new(p[6], p[3], p[4], p[5]);
    let norm = q.norm();
    let rotation = if (norm - 1.0).abs() <= 1e-12 {
        na::UnitQuaternion::new_unchecked(q)
    } else if (norm - 1.0).abs() <= 1e-3 {
        na::UnitQuaternion::new_normalize(q)
    } else {
        return Err(format!(
            "the pose's quaternion has length {norm}, not 1 (order: qx, qy, qz, qw)"
        ));
    };
    Ok(Pose::from_parts(
        na::Translation3::new(p[0], p[1], p[2]),
        rotation,
    ))
}

/// One message as the line sent (newline included).
pub fn line<T: Serialize>(message: &T) -> String {
    // Serialising these plain structs cannot fail; a non-finite number becomes `null`, which
    // the receiver rejects as malformed.
    let mut text = serde_json::to_string(message).unwrap_or_else(|_| "{}".to_string());
    text.push('\n');
    text
}

/// Why a line could not be read.
#[derive(Debug, Clone, PartialEq)]
pub enum ReadFault {
    /// The deadline passed.
    Timeout,
    /// The peer closed the connection (or reset it).
    Closed(String),
    /// Not a line of text within [`MAX_LINE`].
    Unreadable(String),
}

/// Reads newline-terminated lines from a socket, keeping what follows a line for the next.
#[derive(Debug, Default)]
pub struct LineReader {
    buffer: Vec<u8>,
    /// How far `buffer` has been searched for a newline.
    searched: usize,
}

impl LineReader {
    pub fn new() -> LineReader {
        LineReader::default()
    }

    /// The next line (without its newline) before `deadline` (none: wait as long as it takes).
    pub fn read_line(
        &mut self,
        stream: &mut TcpStream,
        deadline: Option<Instant>,
    ) -> Result<String, ReadFault> {
        let mut chunk = [0u8; 4096];
        loop {
            if let Some(end) = self.buffer[self.searched..]
                .iter()
                .position(|&b| b == b'\n')
            {
                let end = self.searched + end;
                let rest = self.buffer.split_off(end + 1);
                let mut line = std::mem::replace(&mut self.buffer, rest);
                self.searched = 0;
                line.truncate(end);
                if line.last() == Some(&b'\r') {
                    line.pop();
                }
                return String::from_utf8(line)
                    .map_err(|_| ReadFault::Unreadable("the line is not UTF-8".into()));
            }
            self.searched = self.buffer.len();
            if self.buffer.len() > MAX_LINE {
                return Err(ReadFault::Unreadable(format!(
                    "a line longer than {MAX_LINE} bytes"
                )));
            }
            let wait = match deadline {
                Some(deadline) => {
                    let left = deadline.saturating_duration_since(Instant::now());
                    if left.is_zero() {
                        return Err(ReadFault::Timeout);
                    }
                    Some(left)
                }
                None => None,
            };
            stream
                .set_read_timeout(wait)
                .map_err(|e| ReadFault::Closed(e.to_string()))?;
            match stream.read(&mut chunk) {
                Ok(0) => {
                    return Err(ReadFault::Closed(if self.buffer.is_empty() {
                        "end of stream".into()
                    } else {
                        "end of stream inside a line".into()
                    }))
                }
                Ok(n) => self.buffer.extend_from_slice(&chunk[..n]),
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) =>
                {
                    return Err(ReadFault::Timeout)
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => return Err(ReadFault::Closed(e.to_string())),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn messages_have_the_documented_shape() {
        let hello = Request::Hello {
            seq: 0,
            protocol: 1,
            client: "apo 0.1.0".into(),
        };
        assert_eq!(
            line(&hello),
            "{\"type\":\"hello\",\"seq\":0,\"protocol\":1,\"client\":\"apo 0.1.0\"}\n"
        );
        let command = HybridCommand {
            linear: [
                Setpoint::Velocity(10.0),
                Setpoint::Force(-3.0),
                Setpoint::Velocity(0.0),
            ],
            ..HybridCommand::hold()
        };
        let sent = line(&Request::Command {
            seq: 7,
            command: WireCommand::from(&command),
        });
        assert_eq!(
            sent,
            "{\"type\":\"command\",\"seq\":7,\"origin\":[0.0,0.0,0.0],\
             \"linear_axes\":[[1.0,0.0,0.0],[0.0,1.0,0.0],[0.0,0.0,1.0]],\
             \"linear\":[{\"velocity\":10.0},{\"force\":-3.0},{\"velocity\":0.0}],\
             \"angular_axes\":[[1.0,0.0,0.0],[0.0,1.0,0.0],[0.0,0.0,1.0]],\
             \"angular\":[{\"velocity\":0.0},{\"velocity\":0.0},{\"velocity\":0.0}],\
             \"precise\":false}\n"
        );
        let Request::Command { command: read, .. } =
            serde_json::from_str::<Request>(sent.trim_end()).expect("parses")
        else {
            panic!("not a command");
        };
        assert_eq!(read.to_command(), Ok(command));
    }

    #[test]
    fn a_measurement_without_contacts_omits_them() {
        let m = WireMeasurement {
            time: 0.5,
            pose: [1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0],
            wrench: [0.0; 6],
            contacts: None,
        };
        let sent = line(&Reply::Measurement {
            seq: 3,
            measurement: m,
        });
        assert_eq!(sent, "{\"type\":\"measurement\",\"seq\":3,\"time\":0.5,\"pose\":[1.0,2.0,3.0,0.0,0.0,0.0,1.0],\"wrench\":[0.0,0.0,0.0,0.0,0.0,0.0]}\n");
    }

    #[test]
    fn bad_numbers_and_frames_are_refused() {
        assert!(pose_from_wire(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0]).is_err());
        assert!(pose_from_wire(&[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]).is_err());
        let mut command = WireCommand::from(&HybridCommand::hold());
        command.linear_axes[0] = [1.0, 1.0, 0.0];
        assert!(command.to_command().is_err());
        // A null (a non-finite number serialised) does not parse as a number.
        let text = line(&Request::Command {
            seq: 1,
            command: WireCommand {
                origin: [f64::INFINITY, 0.0, 0.0],
                ..WireCommand::from(&HybridCommand::hold())
            },
        });
        assert!(serde_json::from_str::<Request>(text.trim_end()).is_err());
    }

    proptest! {
        #[test]
        fn measurements_cross_the_wire_bit_exact(
            t in -1e6f64..1e6, x in -1e4f64..1e4, f in -1e3f64..1e3,
            rx in -3.0f64..3.0, ry in -3.0f64..3.0, rz in -3.0f64..3.0,
        ) {
            let measurement = Measurement {
                time: t,
                pose: Pose::from_parts(
                    na::Translation3::new(x, x / 3.0, -x * 7.1),
                    na::UnitQuaternion::from_scaled_axis(Vector::new(rx, ry, rz)),
                ),
                wrench: Wrench { force: Vector::new(f, f / 7.0, 1e-17 * f), torque: Vector::new(-f, 0.1, f * 1e9) },
                contacts: Some(3),
            };
            let sent = line(&Reply::Measurement { seq: 1, measurement: WireMeasurement::from(&measurement) });
            let Ok(Reply::Measurement { measurement: read, .. }) = serde_json::from_str::<Reply>(sent.trim_end()) else {
                panic!("not a measurement: {sent}");
            };
            prop_assert_eq!(read.to_measurement(), Ok(measurement));
        }
    }
}

//! The arm side of the remote protocol (docs/protocol.md): serves any [`Arm`] to one client per
//! session. `apo serve-sim` uses it for the simulator; it is also a reference for a driver.
//!
//! A session is `hello` → `welcome`, `start` → a measurement (the arm is created there, at the
//! requested pose), then `measure`, `command` and `stop` in any order, each answered at once.
//! A request that cannot be read or is out of place is answered with an `error` and ends the
//! session; an error of the arm itself is answered with an `error` and the session goes on (the
//! client decides). When the client goes away the arm is stopped.

use std::io::Write;
use std::net::TcpStream;

use super::protocol::WireMeasurement;
use super::protocol::{self, Frames, LineReader, ReadFault, Reply, Request, Units};
use super::Arm;
use crate::geom::Pose;

/// What the server tells the client about the arm, and how it makes one.
pub trait Station {
    /// The arm's name in the welcome.
    fn name(&self) -> String;
    /// The control period (s).
    fn period(&self) -> f64;
    /// How far the arm's measurements may be off, if the station says.
    fn accuracy(&self) -> Option<super::Accuracy> {
        None
    }
    /// An arm holding the object at `pose` (`None`: the station's default start), or why not.
    fn start(&mut self, pose: Option<Pose>) -> Result<Box<dyn Arm>, String>;
}

/// How a session ended.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionSummary {
    pub commands: u64,
    /// Why it ended, in words.
    pub ended: String,
}

/// Serves one session on `stream` until the client closes it or breaks the protocol.
pub fn serve_session(mut stream: TcpStream, station: &mut dyn Station) -> SessionSummary {
    let _ = stream.set_nodelay(true);
    let mut reader = LineReader::new();
    let mut arm: Option<Box<dyn Arm>> = None;
    let mut greeted = false;
    let mut commands = 0;
    let ended = loop {
        let text = match reader.read_line(&mut stream, None) {
            Ok(text) => text,
            Err(ReadFault::Closed(_)) => break "the client closed the connection".to_string(),
            Err(ReadFault::Timeout) => break "the read timed out".to_string(),
            Err(ReadFault::Unreadable(reason)) => {
                let _ = send(&mut stream, &error(None, &reason));
                break format!("an unreadable request: {reason}");
            }
        };
        let request: Request = match serde_json::from_str(&text) {
            Ok(request) => request,
            Err(e) => {
                let reason = format!("cannot read the request: {e}");
                let _ = send(&mut stream, &error(None, &reason));
                break reason;
            }
        };
        let seq = request.seq();
        let reply = match (&request, greeted, arm.as_mut()) {
            (Request::Hello { protocol, .. }, false, _) => {
                if *protocol == protocol::PROTOCOL {
                    greeted = true;
                    Ok(Reply::Welcome {
                        seq,
                        protocol: protocol::PROTOCOL,
                        arm: station.name(),
                        period: station.period(),
                        units: Units::expected(),
                        frames: Frames::expected(),
                        accuracy: station.accuracy(),
                    })
                } else {
                    Err(format!(
                        "protocol {protocol} is not supported; this server speaks {}",
                        protocol::PROTOCOL
                    ))
                }
            }
            (Request::Start { pose, .. }, true, None) => {
                let pose = pose.as_ref().map(protocol::pose_from_wire).transpose();
                match pose.and_then(|pose| station.start(pose)) {
                    Ok(mut started) => {
                        let measured = started.measure().map_err(|e| e.to_string());
                        arm = Some(started);
                        measured.map(|m| measurement(seq, &m))
                    }
                    Err(reason) => Err(reason),
                }
            }
            (Request::Measure { .. }, true, Some(arm)) => arm
                .measure()
                .map(|m| measurement(seq, &m))
                .map_err(|e| e.to_string()),
            (Request::Command { command, .. }, true, Some(arm)) => {
                commands += 1;
                command
                    .to_command()
                    .and_then(|c| arm.command(&c).map_err(|e| e.to_string()))
                    .map(|m| measurement(seq, &m))
            }
            (Request::Stop { .. }, true, Some(arm)) => arm
                .stop()
                .map(|()| Reply::Stopped { seq })
                .map_err(|e| e.to_string()),
            // Before `start` there is no motion to stop.
            (Request::Stop { .. }, true, None) => Ok(Reply::Stopped { seq }),
            (request, greeted, arm) => {
                let reason = match (greeted, arm.is_some()) {
                    (false, _) => format!("`{}` before `hello`", request.kind()),
                    (true, false) => format!("`{}` before `start`", request.kind()),
                    (true, true) => format!("`{}` after the session started", request.kind()),
                };
                let _ = send(&mut stream, &error(Some(seq), &reason));
                break reason;
            }
        };
        let reply = reply.unwrap_or_else(|message| error(Some(seq), &message));
        if let Err(e) = send(&mut stream, &reply) {
            break format!("cannot answer: {e}");
        }
    };
    if let Some(arm) = arm.as_mut() {
        let _ = arm.stop();
    }
    SessionSummary { commands, ended }
}

fn measurement(seq: u64, m: &super::Measurement) -> Reply {
    Reply::Measurement {
        seq,
        measurement: WireMeasurement::from(m),
    }
}

fn error(seq: Option<u64>, message: &str) -> Reply {
    Reply::Error {
        seq,
        message: message.to_string(),
    }
}

fn send(stream: &mut TcpStream, reply: &Reply) -> std::io::Result<()> {
    stream.write_all(protocol::line(reply).as_bytes())
}

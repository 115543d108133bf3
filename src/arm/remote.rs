//! The remote arm: the [`Arm`] trait over TCP, one request and one reply per call
//! ([`super::protocol`], docs/protocol.md), std::net and blocking I/O with a deadline per reply.
//!
//! Any fault — a refused connection, a closed connection, a late, malformed or out-of-order
//! reply, an error the arm reports — ends the session: the client sends `stop` where the
//! connection still allows it (not after the peer closed it), closes the connection, and every
//! later call returns the same error. Each fault is an [`ArmError`] naming the request it
//! happened on and saying whether `stop` was sent.

use std::io::Write;
use std::net::{Shutdown, SocketAddr, TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

use super::protocol::{self, Frames, LineReader, ReadFault, Reply, Request, Units, WireCommand};
use super::{Accuracy, Arm, ArmError, HybridCommand, Measurement};
use crate::geom::Pose;

/// How long the client waits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RemoteSettings {
    /// The deadline of each reply during the task; `None`: 10 control periods, at least 100 ms.
    pub timeout: Option<Duration>,
    /// The deadline of the TCP connection.
    pub connect_timeout: Duration,
    /// The deadline of the `welcome` and of the `start` reply (a real arm may first move to the
    /// start pose).
    pub setup_timeout: Duration,
}

impl Default for RemoteSettings {
    fn default() -> RemoteSettings {
        RemoteSettings {
            timeout: None,
            connect_timeout: Duration::from_secs(5),
            setup_timeout: Duration::from_secs(30),
        }
    }
}

impl RemoteSettings {
    /// The reply deadline for an arm with control period `period` (seconds).
    pub fn reply_timeout(&self, period: f64) -> Duration {
        self.timeout
            .unwrap_or_else(|| Duration::from_secs_f64((10.0 * period).max(0.1)))
    }
}

/// A session with an arm's driver (or `apo serve-sim`).
#[derive(Debug)]
pub struct RemoteArm {
    address: String,
    stream: TcpStream,
    reader: LineReader,
    /// The `seq` of the next request.
    seq: u64,
    period: f64,
    arm: String,
    accuracy: Accuracy,
    timeout: Duration,
    setup_timeout: Duration,
    stopped: bool,
    /// The fault that ended the session.
    fault: Option<ArmError>,
}

impl RemoteArm {
    /// Connects to `address` (`HOST:PORT`) and shakes hands: protocol version, control period,
    /// units and frames.
    pub fn connect(address: &str, settings: &RemoteSettings) -> Result<RemoteArm, ArmError> {
        let refused = |reason: String| ArmError::Connect {
            address: address.to_string(),
            reason,
        };
        let targets: Vec<SocketAddr> = address
            .to_socket_addrs()
            .map_err(|e| refused(e.to_string()))?
            .collect();
        let mut last = format!("`{address}` resolves to no address");
        let mut connected = None;
        for target in targets {
            match TcpStream::connect_timeout(&target, settings.connect_timeout) {
                Ok(stream) => {
                    connected = Some(stream);
                    break;
                }
                Err(e) => last = e.to_string(),
            }
        }
        let stream = connected.ok_or_else(|| refused(last))?;
        // One small message each way per period: never wait to coalesce them.
        stream
            .set_nodelay(true)
            .map_err(|e| refused(e.to_string()))?;
        let mut arm = RemoteArm {
            address: address.to_string(),
            stream,
            reader: LineReader::new(),
            seq: 0,
            period: 0.0,
            arm: String::new(),
            accuracy: Accuracy::UNREPORTED,
            timeout: settings.setup_timeout,
            setup_timeout: settings.setup_timeout,
            stopped: true,
            fault: None,
        };
        let hello = Request::Hello {
            seq: 0,
            protocol: protocol::PROTOCOL,
            client: format!("apo {}", env!("CARGO_PKG_VERSION")),
        };
        let welcome = arm.exchange(hello, "`hello`")?;
        let handshake = match welcome {
            Reply::Welcome {
                protocol,
                arm: name,
                period,
                units,
                frames,
                accuracy,
                ..
            } => arm
                .check_welcome(protocol, period, &units, &frames)
                .and_then(|()| match accuracy {
                    Some(accuracy) if !accuracy.is_valid() => Err(format!(
                        "its accuracy {} is not finite and non-negative",
                        serde_json::json!(accuracy)
                    )),
                    _ => Ok(()),
                })
                .map(|()| {
                    arm.period = period;
                    arm.arm = name;
                    arm.accuracy = accuracy.unwrap_or(Accuracy::UNREPORTED);
                }),
            other => Err(format!("expected `welcome`, got `{}`", other.kind())),
        };
        if let Err(reason) = handshake {
            return Err(arm.give_up(ArmError::Handshake {
                address: arm.address.clone(),
                reason,
                stop: String::new(),
            }));
        }
        arm.timeout = settings.reply_timeout(arm.period);
        Ok(arm)
    }

    fn check_welcome(
        &self,
        version: u32,
        period: f64,
        units: &Units,
        frames: &Frames,
    ) -> Result<(), String> {
        if version != protocol::PROTOCOL {
            return Err(format!(
                "it speaks protocol {version}, apo speaks {}",
                protocol::PROTOCOL
            ));
        }
        if !(period.is_finite() && period > 0.0) {
            return Err(format!("its control period {period} s is not positive"));
        }
        if *units != Units::expected() {
            return Err(format!(
                "its units are {}, not {}",
                serde_json::json!(units),
                serde_json::json!(Units::expected())
            ));
        }
        if *frames != Frames::expected() {
            return Err(format!(
                "its frames are {}, not {}",
                serde_json::json!(frames),
                serde_json::json!(Frames::expected())
            ));
        }
        Ok(())
    }

    /// Starts the task with the held object at `pose` (`None`: where it is); returns the first
    /// measurement. A real arm may refuse a pose it is not at.
    pub fn start(&mut self, pose: Option<&Pose>) -> Result<Measurement, ArmError> {
        let request = Request::Start {
            seq: self.seq,
            pose: pose.map(protocol::pose_to_wire),
        };
        let timeout = std::mem::replace(&mut self.timeout, self.setup_timeout);
        let result = self.measurement(request, "`start`".to_string());
        self.timeout = timeout;
        result
    }

    /// The address connected to.
    pub fn address(&self) -> &str {
        &self.address
    }

    /// The arm's name from its welcome.
    pub fn name(&self) -> &str {
        &self.arm
    }

    /// The reply deadline during the task.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    /// Sends `request` and reads its reply; any fault ends the session.
    fn exchange(&mut self, request: Request, during: &str) -> Result<Reply, ArmError> {
        if let Some(fault) = &self.fault {
            return Err(fault.clone());
        }
        let result = self.try_exchange(&request, during);
        result.map_err(|fault| self.give_up(fault))
    }

    /// The fault of one exchange, before `stop` is sent (`stop` is filled in by [`give_up`]).
    fn try_exchange(&mut self, request: &Request, during: &str) -> Result<Reply, ArmError> {
        let expected = request.seq();
        self.seq = expected + 1;
        let address = self.address.clone();
        let during = during.to_string();
        let closed = |reason: String| ArmError::Disconnected {
            address: address.clone(),
            during: during.clone(),
            reason,
        };
        self.stream
            .write_all(protocol::line(request).as_bytes())
            .map_err(|e| closed(e.to_string()))?;
        let deadline = Instant::now() + self.timeout;
        let text = match self.reader.read_line(&mut self.stream, Some(deadline)) {
            Ok(text) => text,
            Err(ReadFault::Timeout) => {
                return Err(ArmError::Timeout {
                    address,
                    during,
                    timeout_ms: self.timeout.as_millis() as u64,
                    stop: String::new(),
                })
            }
            Err(ReadFault::Closed(reason)) => return Err(closed(reason)),
            Err(ReadFault::Unreadable(reason)) => {
                return Err(ArmError::Malformed {
                    address,
                    during,
                    reason,
                    stop: String::new(),
                })
            }
        };
        let reply: Reply = serde_json::from_str(&text).map_err(|e| ArmError::Malformed {
            address: address.clone(),
            during: during.clone(),
            reason: format!("{e} in `{}`", excerpt(&text)),
            stop: String::new(),
        })?;
        let got = match &reply {
            Reply::Error { message, .. } => {
                return Err(ArmError::Reported {
                    address,
                    during,
                    message: message.clone(),
                    stop: String::new(),
                })
            }
            Reply::Welcome { seq, .. }
            | Reply::Measurement { seq, .. }
            | Reply::Stopped { seq } => *seq,
        };
        if got != expected {
            return Err(ArmError::OutOfOrder {
                address,
                during,
                expected,
                got,
                stop: String::new(),
            });
        }
        Ok(reply)
    }

    /// Ends the session after `fault`: sends `stop` where the connection allows, closes it, and
    /// returns (and keeps, for later calls) the fault saying what became of the `stop`.
    fn give_up(&mut self, mut fault: ArmError) -> ArmError {
        if !matches!(fault, ArmError::Disconnected { .. }) {
            let note = self.send_stop();
            if let ArmError::Handshake { stop, .. }
            | ArmError::Timeout { stop, .. }
            | ArmError::Malformed { stop, .. }
            | ArmError::OutOfOrder { stop, .. }
            | ArmError::Reported { stop, .. } = &mut fault
            {
                *stop = note;
            }
        }
        let _ = self.stream.shutdown(Shutdown::Both);
        self.fault = Some(fault.clone());
        fault
    }

    /// Sends `stop` without waiting for its reply (the session is over); says what happened.
    fn send_stop(&mut self) -> String {
        let stop = Request::Stop { seq: self.seq };
        self.seq += 1;
        let _ = self
            .stream
            .set_write_timeout(Some(Duration::from_millis(100)));
        match self.stream.write_all(protocol::line(&stop).as_bytes()) {
            Ok(()) => "apo sent `stop` and closed the connection".to_string(),
            Err(e) => format!(
                "apo could not send `stop` ({e}): a driver must stop the arm when its client goes away"
            ),
        }
    }

    /// Sends a request answered by a measurement.
    fn measurement(&mut self, request: Request, during: String) -> Result<Measurement, ArmError> {
        let reply = self.exchange(request, &during)?;
        let result = match reply {
            Reply::Measurement { measurement, .. } => measurement.to_measurement(),
            other => Err(format!("expected `measurement`, got `{}`", other.kind())),
        };
        result.map_err(|reason| self.malformed(during, reason))
    }

    /// A reply that parsed but cannot be used: ends the session like any other fault.
    fn malformed(&mut self, during: String, reason: String) -> ArmError {
        self.give_up(ArmError::Malformed {
            address: self.address.clone(),
            during,
            reason,
            stop: String::new(),
        })
    }
}

/// The start of a long line, for a diagnostic.
fn excerpt(text: &str) -> String {
    const LONGEST: usize = 80;
    match text.char_indices().nth(LONGEST) {
        Some((end, _)) => format!("{}…", &text[..end]),
        None => text.to_string(),
    }
}

impl Arm for RemoteArm {
    fn period(&self) -> f64 {
        self.period
    }

    fn measure(&mut self) -> Result<Measurement, ArmError> {
        let seq = self.seq;
        self.measurement(Request::Measure { seq }, format!("`measure` (seq {seq})"))
    }

    fn command(&mut self, command: &HybridCommand) -> Result<Measurement, ArmError> {
        let seq = self.seq;
        self.stopped = false;
        let request = Request::Command {
            seq,
            command: WireCommand::from(command),
        };
        self.measurement(request, format!("`command` (seq {seq})"))
    }

    fn stop(&mut self) -> Result<(), ArmError> {
        let seq = self.seq;
        let during = format!("`stop` (seq {seq})");
        match self.exchange(Request::Stop { seq }, &during)? {
            Reply::Stopped { .. } => {
                self.stopped = true;
                Ok(())
            }
            other => Err(self.malformed(
                during,
                format!("expected `stopped`, got `{}`", other.kind()),
            )),
        }
    }

    fn is_stopped(&self) -> bool {
        self.stopped
    }

    fn accuracy(&self) -> Accuracy {
        self.accuracy
    }
}

impl Drop for RemoteArm {
    fn drop(&mut self) {
        // Closing the connection ends the session; the driver stops the arm.
        let _ = self.stream.shutdown(Shutdown::Both);
    }
}

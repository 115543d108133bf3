//! `apo serve-sim SOURCE`: the simulator behind the remote-arm protocol (docs/protocol.md).
//!
//! A real arm's driver knows nothing of scenes (the hand simply holds the object), so neither
//! does the protocol: the server takes the scene from its command line — a program's scene, or
//! a demonstration's — and each session's `start` message says where the held object starts
//! (the client's, possibly perturbed, start pose). A `start` without a pose starts at the
//! program's task start state (or the demonstration's first pose). Sessions are served one at a
//! time, each on a fresh simulator.

use std::io::Write;
use std::net::TcpListener;
use std::path::Path;

use super::Output;
use crate::arm::server::{serve_session, Station};
use crate::arm::sim::{SimArm, SimSettings};
use crate::arm::world::{World, WorldOptions};
use crate::arm::Arm;
use crate::geom::Pose;

/// Why the server could not start.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum ServeError {
    #[error("cannot listen on {address}: {reason}")]
    #[diagnostic(
        code(apo::serve::bind),
        help("choose another `--port` (0 picks a free one) or `--host`")
    )]
    Bind { address: String, reason: String },
}

/// Where the server listens.
pub struct Listen<'a> {
    pub host: &'a str,
    /// 0: any free port.
    pub port: u16,
}

/// The simulator of one world.
struct SimStation {
    name: String,
    world: World,
    default_start: Pose,
    settings: SimSettings,
}

impl Station for SimStation {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn period(&self) -> f64 {
        self.settings.period
    }

    fn accuracy(&self) -> Option<crate::arm::Accuracy> {
        Some(self.settings.accuracy())
    }

    fn start(&mut self, pose: Option<Pose>) -> Result<Box<dyn Arm>, String> {
        Ok(Box::new(SimArm::in_world(
            &self.world,
            pose.unwrap_or(self.default_start),
            self.settings,
        )))
    }
}

/// Serves until killed; returns only when it cannot listen.
pub fn serve(
    source: &Path,
    task: Option<&str>,
    listen: &Listen,
    tolerance: Option<f64>,
    world: &WorldOptions,
    live: &mut dyn Write,
) -> miette::Result<Output> {
    let (parts, default_start) = match super::source::parts_and_start(source, task, tolerance)? {
        Ok(found) => found,
        Err(failed_check) => return Ok(failed_check),
    };
    let mut station = SimStation {
        name: format!("apo serve-sim {}", source.display()),
        world: World::new(&parts, world)?,
        default_start,
        settings: SimSettings::default(),
    };
    let (host, port) = (listen.host, listen.port);
    let address = format!("{host}:{port}");
    let bind_error = |reason: String| ServeError::Bind {
        address: address.clone(),
        reason,
    };
    let listener = TcpListener::bind(&address).map_err(|e| bind_error(e.to_string()))?;
    let bound = listener
        .local_addr()
        .map_err(|e| bind_error(e.to_string()))?;
    // A closed stdout does not stop the server.
    let _ = writeln!(live, "listening on {bound}");
    let _ = live.flush();
    let mut sessions = 0u64;
    for connection in listener.incoming() {
        let stream = match connection {
            Ok(stream) => stream,
            Err(error) => {
                let _ = writeln!(live, "cannot accept a connection: {error}");
                continue;
            }
        };
        sessions += 1;
        let peer = stream
            .peer_addr()
            .map_or_else(|_| "?".to_string(), |a| a.to_string());
        let summary = serve_session(stream, &mut station);
        let _ = writeln!(
            live,
            "session {sessions} ({peer}): {} commands; {}",
            summary.commands, summary.ended
        );
        let _ = live.flush();
    }
    Ok(Output::success(String::new()))
}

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
use crate::arm::Arm;
use crate::exec::{replay::Replay, LoadedProgram, Perturbation};
use crate::geom::{Polyhedron, Pose};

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

/// The simulator of one scene.
struct SimStation {
    name: String,
    held: Polyhedron,
    environment: Polyhedron,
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

    fn start(&mut self, pose: Option<Pose>) -> Result<Box<dyn Arm>, String> {
        Ok(Box::new(SimArm::new(
            self.held.clone(),
            self.environment.clone(),
            pose.unwrap_or(self.default_start),
            self.settings,
        )))
    }
}

/// The simulator of `source`; `Err` is a program that fails `apo check` (its rendered report).
fn station(
    source: &Path,
    task: Option<&str>,
    tolerance: Option<f64>,
) -> miette::Result<Result<SimStation, Output>> {
    let name = format!("apo serve-sim {}", source.display());
    let is_program = source.extension().is_some_and(|e| e == "skill");
    let (held, environment, default_start) = if is_program {
        let loaded = match LoadedProgram::load(source, tolerance) {
            Ok(loaded) => loaded,
            Err(crate::exec::ExecError::Check { report, .. }) => {
                return Ok(Err(Output::failure(report.render())))
            }
            Err(error) => return Err(error.into()),
        };
        let start = loaded.start_pose(loaded.task(task)?)?;
        (loaded.geometry.held, loaded.geometry.environment, start)
    } else {
        let demonstration = Replay::load(source, tolerance)?;
        let start = demonstration.start(&Perturbation::NONE);
        let geometry = demonstration.geometry;
        (geometry.held, geometry.environment, start)
    };
    Ok(Ok(SimStation {
        name,
        held,
        environment,
        default_start,
        settings: SimSettings::default(),
    }))
}

/// Serves until killed; returns only when it cannot listen.
pub fn serve(
    source: &Path,
    task: Option<&str>,
    host: &str,
    port: u16,
    tolerance: Option<f64>,
    live: &mut dyn Write,
) -> miette::Result<Output> {
    let mut station = match station(source, task, tolerance)? {
        Ok(station) => station,
        Err(failed_check) => return Ok(failed_check),
    };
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

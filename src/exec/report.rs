//! What a run reports: each statement's outcome, the per-period trace (and its CSV), the run's
//! JSON, the diagnostic codes of a failed run, and the options a run is given.

use serde::Serialize;

use super::settings::ExecSettings;
use crate::arm::Measurement;
use crate::lang::Problem;

/// Diagnostic codes of a run.
pub mod codes {
    pub const STATE: &str = "apo::run::state";
    pub const GUARD: &str = "apo::run::guard";
    pub const ABORT: &str = "apo::run::abort";
    pub const TIMEOUT: &str = "apo::run::timeout";
    pub const JAM: &str = "apo::run::jam";
    pub const CONTACT_LOST: &str = "apo::run::contact_lost";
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

/// Writes a trace as CSV (docs/language.md, "`apo run`").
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
    /// The run's JSON object (docs/language.md, "`apo run`"), with `"failure"` (the
    /// diagnostic's message or null).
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
    /// Keep a per-period trace.
    pub trace: bool,
    /// The interpreter's settings.
    pub settings: ExecSettings,
}

impl Default for RunOptions {
    /// The first task, traced, with the default settings.
    fn default() -> RunOptions {
        RunOptions {
            task: None,
            trace: true,
            settings: ExecSettings::default(),
        }
    }
}

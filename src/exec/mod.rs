//! The interpreter: runs a checked program's task through an [`Arm`], one hybrid command per
//! control period, assuming nothing of the arm beyond that trait (docs/language.md, "How
//! `apo run` executes").
//!
//! ```text
//! load ──▶ execution ──▶ (per statement) bind ─▶ align ─▶ motion ─▶ verify
//!  │         │                                     ▲          │
//!  │         └── report (outcomes, trace, JSON)    └─ policy ◀┘ (jam, mismatch, interrupt)
//!  └── settings (every tunable), replay (the open-loop baseline), perturb (start offsets)
//! ```
//!
//! - [`load`]: a program read, checked and prepared: its scene's solids and each state analysed
//!   at its declared pose.
//! - [`execution`]: a task run one statement at a time, under the task's guards.
//! - [`bind`]: statements expanded into `motion` primitives, values in base units.
//! - [`motion`]: one primitive run to its end — guards, `until`, position set-points, and the
//!   watches on what any arm measures (a pressed contact giving way or lost, a stall, an
//!   overshoot of the target's declared pose).
//! - [`align`]: precise position control's alignment onto the start state's declared pose.
//! - [`verify`]: the contact state reached against the expected one (a singular state may be
//!   passed through).
//! - [`policy`]: jams backed off and retried, mismatches settled, separated by the recovery LP
//!   ([`recovery`]) or handed to `on error`; interrupts are never absorbed.
//! - [`report`]: outcomes, traces and the run's JSON; [`settings`]: every tunable.

pub mod align;
pub mod bind;
pub mod execution;
pub mod load;
pub mod motion;
pub mod perturb;
pub mod policy;
pub mod recovery;
pub mod replay;
pub mod report;
pub mod settings;
pub mod verify;

pub use execution::{run, Execution};
pub use load::{ExecError, ExpectedState, Geometry, LoadedProgram};
pub use perturb::Perturbation;
pub use report::{codes, trace_csv, Outcome, RunOptions, RunReport, StatementReport, TraceRow};
pub use settings::ExecSettings;

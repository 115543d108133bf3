//! apo: robot assembly programming by demonstration.
//!
//! The pipeline, in the order data flows through it:
//!
//! ```text
//! observe ──▶ geom ──▶ contact ──▶ dof ──▶ analysis ──▶ recognize ──▶ program text
//! (scene,     (polyhedra) (VF/FV/EE,  (indices)  (one frame:    (states, transitions,
//!  poses)                 singular,              detect, correct, sub-skills, emit)
//!                         correction)            indices)
//!
//! program text ──▶ lang (parse, format) ──▶ check (names, units, DOF replay on analysis)
//! ```
//!
//! program ──▶ exec (interpreter, guards, recovery) ──▶ arm (the `Arm` trait; `arm::sim`;
//! `arm::remote` over TCP, served by `arm::server`)
//!
//! `synth` builds the shipped example tasks, `plot` draws figures, `json` holds the shared
//! output shapes, `cli` is the command line.
//!
//! Library code returns typed errors (all [`miette::Diagnostic`]s) and never prints;
//! only the `apo` binary renders them.

pub mod analysis;
pub mod arm;
pub mod check;
pub mod cli;
pub mod contact;
pub mod dof;
pub mod exec;
pub mod geom;
pub mod json;
pub mod lang;
pub mod lsp;
pub mod observe;
pub mod plot;
pub mod recognize;
pub mod repl;
pub mod solver;
pub mod synth;

//! apo: robot assembly programming by demonstration.
//!
//! The pipeline, in the order data flows through it:
//!
//! ```text
//! observe ──▶ geom ──▶ contact ──▶ dof
//! (scene,     (polyhedra,  (VF/FV/EE rows,     (maintaining / detaching /
//!  poses)      poses)       singular groups,    constraining indices)
//!                           pose correction)
//! ```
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
pub mod lang;
pub mod observe;
pub mod synth;

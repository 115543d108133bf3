//! The one place that runs clarabel and reads its status. DESIGN §1: `Solved`/`AlmostSolved`
//! are success, `PrimalInfeasible`/`AlmostPrimalInfeasible` infeasible, anything else an error.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// What a solve ended with.
#[derive(Debug, Clone, PartialEq)]
pub enum Solution {
    /// The primal solution `x`.
    Solved(Vec<f64>),
    Infeasible,
}

/// Minimises `½ xᵀPx + qᵀx` subject to `Ax + s = b`, `s ∈ cones`, quietly. The error is the
/// solver's own word for why it stopped (set-up failure, iteration limit, numerical trouble…).
pub fn solve(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
) -> Result<Solution, String> {
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(p, q, a, b, cones, settings)
        .map_err(|error| format!("setup failed: {error}"))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Ok(Solution::Solved(solver.solution.x.clone()))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            Ok(Solution::Infeasible)
        }
        other => Err(format!("{other:?}")),
    }
}

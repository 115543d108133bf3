//! The one place that runs clarabel and reads its status (docs/dof.md): `Solved`/`AlmostSolved`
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
    solve_with(p, q, a, b, cones, Accuracy::Analysis)
}

/// The feasibility and gap tolerance of a [`Accuracy::Control`] solve.
pub const CONTROL_TOLERANCE: f64 = 1e-7;

/// How exact a solve must be.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Accuracy {
    /// clarabel's defaults: DOF indices and recovery decisions rest on them.
    Analysis,
    /// A control tick's contact QP, solved every millisecond: gaps to 1e-7 mm are plenty, and
    /// without equilibration and iterative refinement a 6-variable QP solves in a fraction of
    /// the time.
    Control,
}

/// [`solve`] at the given accuracy.
pub fn solve_with(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
    accuracy: Accuracy,
) -> Result<Solution, String> {
    Ok(match solve_primal_dual(p, q, a, b, cones, accuracy)? {
        Some(PrimalDual { x, .. }) => Solution::Solved(x),
        None => Solution::Infeasible,
    })
}

/// A solution with its multipliers.
#[derive(Debug, Clone, PartialEq)]
pub struct PrimalDual {
    pub x: Vec<f64>,
    /// The multipliers of `Ax + s = b`: `Px + q + Aᵀz = 0`, `z` in the dual cones.
    pub z: Vec<f64>,
}

/// [`solve_with`] that also gives the multipliers; `None` when the problem is infeasible.
pub fn solve_primal_dual(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
    accuracy: Accuracy,
) -> Result<Option<PrimalDual>, String> {
    let settings = match accuracy {
        Accuracy::Analysis => DefaultSettings {
            verbose: false,
            ..DefaultSettings::default()
        },
        Accuracy::Control => DefaultSettings {
            verbose: false,
            tol_gap_abs: CONTROL_TOLERANCE,
            tol_gap_rel: CONTROL_TOLERANCE,
            tol_feas: CONTROL_TOLERANCE,
            equilibrate_enable: false,
            iterative_refinement_enable: false,
            presolve_enable: false,
            max_iter: 60,
            ..DefaultSettings::default()
        },
    };
    let mut solver = DefaultSolver::new(p, q, a, b, cones, settings)
        .map_err(|error| format!("setup failed: {error}"))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(Some(PrimalDual {
            x: std::mem::take(&mut solver.solution.x),
            z: std::mem::take(&mut solver.solution.z),
        })),
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => Ok(None),
        other => Err(format!("{other:?}")),
    }
}

/// Dense constraint rows `(a, b)` of `A x + s = b` as clarabel's column-compressed `A` and the
/// vector `b`.
pub fn constraint_matrix<const N: usize>(rows: &[([f64; N], f64)]) -> (CscMatrix<f64>, Vec<f64>) {
    let mut colptr = Vec::with_capacity(N + 1);
    let mut rowval = Vec::with_capacity(N * rows.len());
    let mut nzval = Vec::with_capacity(N * rows.len());
    colptr.push(0);
    for j in 0..N {
        for (i, (a, _)) in rows.iter().enumerate() {
            if a[j] != 0.0 {
                rowval.push(i);
                nzval.push(a[j]);
            }
        }
        colptr.push(rowval.len());
    }
    let b = rows.iter().map(|(_, b)| *b).collect();
    (CscMatrix::new(rows.len(), N, colptr, rowval, nzval), b)
}

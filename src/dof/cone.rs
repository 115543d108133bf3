//! The implicit equalities of a polyhedral cone `{x : M x ≥ 0}`, found with one linear program.
//!
//! Row `i` is an implicit equality when every `x` in the cone has `m_i · x = 0`. The LP of docs/dof.md:
//! maximise `Σ τ_i` subject to `M x ≥ τ`, `0 ≤ τ ≤ 1`, `x` free. The cone is closed under
//! addition and positive scaling, so one `x` makes every non-equality row positive at once and
//! the optimum has `τ_i ∈ {0, 1}`; an interior-point solver returns values within its tolerance of
//! those, and `τ_i < 1/2` marks an equality.
//!
//! Most contact sets never reach the LP: opposing rows, rows in their span and rows that one
//! twist clearly detaches settle it exactly (see `certain_equalities`).
//!
//! The twist variables are boxed, `|x_j| ≤ BOX`. This keeps the LP's optimal set bounded (the
//! interior-point method then converges cleanly) and gives the cone test the same tolerance as
//! the rank tests: a cone that is thinner than about `1 / BOX` relative to its rows — e.g. two
//! walls facing each other whose normals are opposite only up to a 1e-9 pose-noise tilt — counts
//! as flat, as the exact configuration it approximates is.

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT::NonnegativeConeT;

use crate::solver::Solution;

use crate::geom::na::SVector;

use super::linalg::{RowSpace, SpectrumOf};
use super::DofError;

/// Bound on each twist coordinate in the LP (rows are normalised to unit scale, see `rows`).
/// `1/BOX` is of the order of [`super::RANK_TOLERANCE`]: cones thinner than that count as flat.
const BOX: f64 = 1e6;

/// `τ_i` at or above this marks a row that some feasible twist strictly detaches.
const STRICT: f64 = 0.5;

/// Unit rows closer than this (max-norm) are the same constraint; closer than this to each
/// other's negation, an opposing pair. Above the ~1e-9 noise of rows from a corrected pose, and
/// well below the LP's `1/BOX`, under which it would call such a pair's thin cone flat too.
const SAME_DIRECTION: f64 = 1e-8;

/// The shortcut's test twist must give every remaining row at least this fraction of its length.
const CLEAR_MARGIN: f64 = 1e-3;

/// For each of `rows`, whether it is an implicit equality of the cone `{x : rows · x ≥ 0}`.
///
/// Only rows with `may_be_equality[i]` set can come out as equalities; the caller passes `false`
/// for rows already known to be strict (they still constrain the cone). Solves at most one LP,
/// and none when [`certain_equalities`] settles the question.
pub(crate) fn implicit_equalities<const K: usize>(
    rows: &[SVector<f64, K>],
    may_be_equality: &[bool],
    rank_threshold: f64,
) -> Result<Vec<bool>, DofError>
where
    RowSpace<K>: SpectrumOf<K>,
{
    let mut is_equality = vec![false; rows.len()];
    if !may_be_equality.iter().any(|&c| c) {
        return Ok(is_equality);
    }

    // Distinct constraint directions; a duplicate shares its representative's status.
    let mut distinct: Vec<(SVector<f64, K>, bool)> = Vec::with_capacity(rows.len());
    let mut representative = Vec::with_capacity(rows.len());
    for (row, &candidate) in rows.iter().zip(may_be_equality) {
        let unit = row / row.norm();
        match distinct
            .iter()
            .position(|(u, _)| (u - unit).amax() <= SAME_DIRECTION)
        {
            Some(j) => {
                // A row known strict makes its duplicates strict too.
                distinct[j].1 &= candidate;
                representative.push(j);
            }
            None => {
                representative.push(distinct.len());
                distinct.push((unit, candidate));
            }
        }
    }
    if !distinct.iter().any(|(_, candidate)| *candidate) {
        return Ok(is_equality);
    }

    let distinct_equality = match certain_equalities(&distinct, rank_threshold)? {
        Some(known) => known,
        None => solve_lp(&distinct)?,
    };
    for (flag, &j) in is_equality.iter_mut().zip(&representative) {
        *flag = distinct_equality[j];
    }
    Ok(is_equality)
}

/// The implicit equalities when they are certain without an LP, else `None`.
///
/// Rows with an opposing partner (`u` and `−u`) are equalities, and so is any row in their span
/// `S`. The cone then lies in `S⊥`; the other rows, projected onto `S⊥`, are all strict if one
/// twist in `S⊥` makes them all clearly positive (their normalised sum is tried) or if they are
/// linearly independent (then some twist makes them all 1). This settles walls facing walls,
/// floors, holes and the like — most real contact sets — and leaves the rest to the LP.
fn certain_equalities<const K: usize>(
    distinct: &[(SVector<f64, K>, bool)],
    rank_threshold: f64,
) -> Result<Option<Vec<bool>>, DofError>
where
    RowSpace<K>: SpectrumOf<K>,
{
    let mut known = vec![false; distinct.len()];
    for (i, (u, _)) in distinct.iter().enumerate() {
        if !known[i] {
            if let Some(j) = distinct
                .iter()
                .position(|(w, _)| (u + w).amax() <= SAME_DIRECTION)
            {
                known[i] = true;
                known[j] = true;
            }
        }
    }
    // An orthonormal basis of S.
    let mut span = RowSpace::<K>::new();
    for ((u, _), _) in distinct.iter().zip(&known).filter(|(_, &k)| k) {
        span.push(u);
    }
    let span_basis: Vec<SVector<f64, K>> = if span.rows() == 0 {
        Vec::new()
    } else {
        let spectrum = span.spectrum()?;
        spectrum.row_basis(rank_threshold)
    };
    let mut remaining: Vec<(usize, SVector<f64, K>)> = Vec::with_capacity(distinct.len());
    for (i, (u, _)) in distinct.iter().enumerate() {
        if known[i] {
            continue;
        }
        let projected = span_basis.iter().fold(*u, |p, q| p - q * q.dot(u));
        if projected.norm() <= rank_threshold {
            known[i] = true;
        } else {
            remaining.push((i, projected.normalize()));
        }
    }
    // Rows known strict by the caller that came out as equalities: leave it to the LP.
    if distinct
        .iter()
        .zip(&known)
        .any(|((_, candidate), &k)| k && !candidate)
    {
        return Ok(None);
    }
    let sum: SVector<f64, K> = remaining.iter().map(|(_, p)| p).sum();
    let clearly_positive = remaining
        .iter()
        .all(|(_, p)| p.dot(&sum) > CLEAR_MARGIN * sum.norm());
    if clearly_positive {
        return Ok(Some(known));
    }
    if remaining.len() <= K {
        let mut space = RowSpace::<K>::new();
        remaining.iter().for_each(|(_, p)| space.push(p));
        if space.spectrum()?.rank(rank_threshold) == remaining.len() {
            return Ok(Some(known));
        }
    }
    Ok(None)
}

/// Solves the cone LP over unit rows (flagged when they may be equalities); returns, per row,
/// whether it is an equality.
pub(super) fn solve_lp<const K: usize>(
    rows: &[(SVector<f64, K>, bool)],
) -> Result<Vec<bool>, DofError> {
    let n_rows = rows.len();
    // τ variables only for candidate rows; `tau_of[i]` is row i's τ column offset.
    let mut tau_of = vec![None; n_rows];
    let mut n_tau = 0;
    for (i, (_, candidate)) in rows.iter().enumerate() {
        if *candidate {
            tau_of[i] = Some(n_tau);
            n_tau += 1;
        }
    }
    let n_vars = K + n_tau;
    // Constraint rows (A z + s = b, s ≥ 0): [0, n_rows) τ_i − m_i·x ≤ 0; then −τ ≤ 0; then τ ≤ 1;
    // then x_j ≤ BOX and −x_j ≤ BOX.
    let lower = n_rows;
    let upper = n_rows + n_tau;
    let boxed = n_rows + 2 * n_tau;
    let n_constraints = boxed + 2 * K;

    let mut colptr = Vec::with_capacity(n_vars + 1);
    let mut rowval = Vec::with_capacity(K * (n_rows + 2) + 3 * n_tau);
    let mut nzval = Vec::with_capacity(rowval.capacity());
    colptr.push(0);
    for j in 0..K {
        for (i, (row, _)) in rows.iter().enumerate() {
            if row[j] != 0.0 {
                rowval.push(i);
                nzval.push(-row[j]);
            }
        }
        rowval.extend([boxed + 2 * j, boxed + 2 * j + 1]);
        nzval.extend([1.0, -1.0]);
        colptr.push(rowval.len());
    }
    for (i, tau) in tau_of.iter().enumerate() {
        if let Some(t) = *tau {
            rowval.extend([i, lower + t, upper + t]);
            nzval.extend([1.0, -1.0, 1.0]);
            colptr.push(rowval.len());
        }
    }
    let a = CscMatrix::new(n_constraints, n_vars, colptr, rowval, nzval);
    let p = CscMatrix::zeros((n_vars, n_vars));
    let mut q = vec![0.0; n_vars];
    q[K..].fill(-1.0);
    let mut b = vec![0.0; n_constraints];
    b[upper..boxed].fill(1.0);
    b[boxed..].fill(BOX);
    let cones = [NonnegativeConeT(n_constraints)];
    let z = match crate::solver::solve(&p, &q, &a, &b, &cones) {
        Ok(Solution::Solved(z)) => z,
        // x = 0, τ = 0 is always feasible: an infeasibility verdict is a numerical breakdown.
        Ok(Solution::Infeasible) => {
            return Err(DofError::Solver {
                status: "PrimalInfeasible (the cone LP is always feasible)".to_string(),
                rows: n_rows,
            })
        }
        Err(status) => {
            return Err(DofError::Solver {
                status,
                rows: n_rows,
            })
        }
    };
    Ok(tau_of
        .iter()
        .map(|tau| tau.is_some_and(|t| z[K + t] < STRICT))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dof::linalg::{threshold, RANK_TOLERANCE};
    use crate::geom::na::Vector3;

    fn equalities(rows: &[Vector3<f64>]) -> Vec<bool> {
        let mut space = RowSpace::<3>::new();
        rows.iter().for_each(|r| space.push(r));
        let thr = threshold(&space.spectrum().unwrap());
        implicit_equalities(rows, &vec![true; rows.len()], thr).unwrap()
    }

    #[test]
    fn opposite_walls_are_equalities_and_the_floor_is_not() {
        let rows = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(-1.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(0.0, 0.0, 1.0),
        ];
        assert_eq!(equalities(&rows), [true, true, false, false]);
    }

    #[test]
    fn three_rows_summing_to_zero_pin_a_plane() {
        let rows = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(-0.5, 0.75f64.sqrt(), 0.0),
            Vector3::new(-0.5, -(0.75f64.sqrt()), 0.0),
            Vector3::new(0.0, 0.6, 0.8),
        ];
        assert_eq!(equalities(&rows), [true, true, true, false]);
    }

    #[test]
    fn noisy_rows_that_need_the_lp() {
        // No opposing pair, so the shortcut cannot settle it; pose-sized noise on top.
        let noise = Vector3::new(3e-9, -2e-9, 1e-9);
        let rows = [
            Vector3::new(1.0, 0.0, 0.0) + noise,
            Vector3::new(-0.5, 0.75f64.sqrt(), 0.0) - noise,
            Vector3::new(-0.5, -(0.75f64.sqrt()), 0.0),
            Vector3::new(0.0, 0.6, 0.8),
        ];
        assert_eq!(equalities(&rows), [true, true, true, false]);
        let distinct: Vec<_> = rows.iter().map(|r| (r.normalize(), true)).collect();
        assert_eq!(solve_lp(&distinct).unwrap(), [true, true, true, false]);
    }

    #[test]
    fn a_pointed_but_full_cone_has_no_equality() {
        let rows = [
            Vector3::new(1.0, 0.0, 1.0).normalize(),
            Vector3::new(-1.0, 0.0, 1.0).normalize(),
            Vector3::new(0.0, 1.0, 1.0).normalize(),
            Vector3::new(0.0, -1.0, 1.0).normalize(),
        ];
        assert_eq!(equalities(&rows), [false; 4]);
    }

    #[test]
    fn walls_opposite_up_to_pose_noise_still_pin_the_gap() {
        let noise = 1e-9;
        let rows = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(-1.0, noise, 0.0).normalize(),
        ];
        assert_eq!(equalities(&rows), [true, true]);
        // A genuine tilt well above the tolerance opens the cone.
        let tilt = 1e3 * RANK_TOLERANCE;
        let rows = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(-1.0, tilt, 0.0).normalize(),
        ];
        assert_eq!(equalities(&rows), [false, false]);
    }

    #[test]
    fn rows_known_strict_stay_strict_but_still_constrain() {
        let rows = [
            Vector3::new(1.0, 0.0, 0.0),
            Vector3::new(-1.0, 0.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            Vector3::new(0.0, -1.0, 1.0).normalize(),
        ];
        let thr = RANK_TOLERANCE;
        // Row 2 known strict: no τ for it, yet its constraint still bounds row 3's twists.
        let got = implicit_equalities(&rows, &[true, true, false, true], thr).unwrap();
        assert_eq!(got, [true, true, false, false]);
    }
}

//! Pose correction: project a noisy pose onto the contact surface, so that the detected contacts
//! hold exactly (Gauss–Newton on the contact gaps, minimal-norm steps), dropping contacts that no
//! pose near the observed one can satisfy together with the others.

use super::detect::evaluate;
use super::{ContactKind, ContactSet, Feature};
use crate::geom::{na, Point, Polyhedron, Pose, Vector};

type Pair = (ContactKind, Feature, Feature);

/// The outcome of correcting one pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Correction {
    pub pose: Pose,
    /// Feature pairs that hold exactly at `pose`.
    pub kept: Vec<Pair>,
    /// Feature pairs that could not be satisfied with the rest, worst first.
    pub dropped: Vec<Pair>,
}

/// Limits of the correction, in scene units and radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CorrectionLimits {
    /// A contact holds when its gap is below this.
    pub residual: f64,
    /// Corrections that move the held frame's origin further than this are rejected.
    pub max_translation: f64,
    pub max_rotation: f64,
}

impl CorrectionLimits {
    /// Limits that suit a detection tolerance: exact to a thousandth of it, moving at most three
    /// tolerances and 10°.
    pub fn for_tolerance(tolerance: f64) -> CorrectionLimits {
        CorrectionLimits {
            residual: tolerance * 1e-3,
            max_translation: tolerance * 3.0,
            max_rotation: 10f64.to_radians(),
        }
    }
}

const ITERATIONS: usize = 60;
/// Levenberg–Marquardt damping, relative to the mean squared singular value of the contact rows.
const DAMPING: f64 = 2.5e-3;

/// Corrects `pose` so that every contact of `contacts` has zero gap, dropping the contacts that
/// cannot all hold at once (the one with the largest residual first).
pub fn correct(
    held: &Polyhedron,
    env: &Polyhedron,
    pose: &Pose,
    contacts: &ContactSet,
    limits: &CorrectionLimits,
) -> Correction {
    let mut pairs: Vec<Pair> = contacts.contacts.iter().map(|c| c.pair()).collect();
    pairs.sort_unstable();
    pairs.dedup();
    let mut dropped = Vec::new();
    let mut outcome = solve(held, env, pose, &pairs, limits);
    loop {
        let suspects = match outcome {
            Solve::Converged(corrected) => {
                return Correction {
                    pose: corrected,
                    kept: pairs,
                    dropped,
                }
            }
            Solve::Failed(suspects) => suspects,
        };
        // The trial that chose the drop already solved the rest.
        let (drop, rest) = choose_drop(held, env, pose, &pairs, &suspects, limits);
        dropped.push(pairs.remove(drop));
        outcome = rest;
    }
}

/// `pose` moved so that every pair of `pairs` holds exactly, within the limits; `None` when no
/// pose that near makes them hold together. The pairs need not be within the tolerance at `pose`:
/// this is how a frame is tried against the contact relation of its neighbours.
pub fn correct_onto(
    held: &Polyhedron,
    env: &Polyhedron,
    pose: &Pose,
    pairs: &[Pair],
    limits: &CorrectionLimits,
) -> Option<Pose> {
    match solve(held, env, pose, pairs, limits) {
        Solve::Converged(corrected) => Some(corrected),
        Solve::Failed(_) => None,
    }
}

/// How many of the worst contacts are tried out when a set cannot hold together.
const SUSPECTS: usize = 6;

/// The contact to give up: among the suspects, the one without which the rest hold with the
/// smallest correction; failing that, the one without which the rest come closest to holding.
/// With it, how the rest solved.
fn choose_drop(
    held: &Polyhedron,
    env: &Polyhedron,
    start: &Pose,
    pairs: &[Pair],
    suspects: &[usize],
    limits: &CorrectionLimits,
) -> (usize, Solve) {
    let without = |i: usize| -> Vec<Pair> {
        (0..pairs.len())
            .filter(|&j| j != i)
            .map(|j| pairs[j])
            .collect()
    };
    let mut best: Option<(bool, f64, usize, Solve)> = None;
    for &i in suspects.iter().take(SUSPECTS) {
        let outcome = solve(held, env, start, &without(i), limits);
        let (holds, score) = match &outcome {
            Solve::Converged(pose) => {
                let moved = pose * start.inverse();
                (
                    true,
                    moved.translation.vector.norm()
                        + moved.rotation.angle() * limits.max_translation,
                )
            }
            Solve::Failed(_) => (false, f64::INFINITY),
        };
        let better = match &best {
            None => true,
            Some((best_holds, best_score, _, _)) => {
                (holds && !best_holds) || (holds == *best_holds && score < *best_score)
            }
        };
        if better {
            best = Some((holds, score, i, outcome));
        }
    }
    match best {
        Some((_, _, i, outcome)) => (i, outcome),
        None => (
            suspects[0],
            solve(held, env, start, &without(suspects[0]), limits),
        ),
    }
}

enum Solve {
    Converged(Pose),
    /// Indices of the pairs, worst first, that most likely keep the set from holding.
    Failed(Vec<usize>),
}

fn solve(
    held: &Polyhedron,
    env: &Polyhedron,
    start: &Pose,
    pairs: &[Pair],
    limits: &CorrectionLimits,
) -> Solve {
    if pairs.is_empty() {
        return Solve::Converged(*start);
    }
    let mut pose = *start;
    let start_inverse = start.inverse();
    let mut gaps = vec![0.0; pairs.len()];
    // Whether `gaps` are those at `pose` (the loop stopped before moving it again).
    let mut gaps_at_pose = false;
    let mut first_gaps = Vec::new();
    let mut first_centre = Point::origin();
    let mut rows: Vec<(Point, na::Unit<Vector>)> = Vec::with_capacity(pairs.len());
    for iteration in 0..ITERATIONS {
        rows.clear();
        for (i, &pair) in pairs.iter().enumerate() {
            match evaluate(held, env, &pose, pair) {
                Some(c) => {
                    gaps[i] = c.gap;
                    rows.push((c.point, c.normal));
                }
                // The pair lost its geometry (edges turned parallel): it cannot be kept.
                None => return Solve::Failed(vec![i]),
            }
        }
        let centre = rows.iter().map(|(p, _)| p.coords).sum::<Vector>() / rows.len() as f64;
        if iteration == 0 {
            first_gaps = gaps.clone();
            first_centre = Point::from(centre);
        }
        if gaps.iter().all(|g| g.abs() <= limits.residual * 1e-7) {
            gaps_at_pose = true;
            break;
        }
        let scale = rows
            .iter()
            .map(|(p, _)| (p.coords - centre).norm())
            .fold(0.0, f64::max)
            .max(limits.residual);
        // Damped normal equations: directions that the contacts constrain only weakly (through
        // noise-tilted normals) would otherwise drift far; damping keeps them still.
        let mut normal_matrix = na::Matrix6::<f64>::zeros();
        let mut gradient = na::Vector6::<f64>::zeros();
        for ((p, n), gap) in rows.iter().zip(&gaps) {
            let moment = (p.coords - centre).cross(n) / scale;
            let row = na::Vector6::new(n.x, n.y, n.z, moment.x, moment.y, moment.z);
            // The lower triangle only: the factorisation reads no more.
            for i in 0..6 {
                for j in 0..=i {
                    normal_matrix[(i, j)] += row[i] * row[j];
                }
            }
            gradient -= row * *gap;
        }
        let damping = normal_matrix.trace() * DAMPING / 6.0;
        normal_matrix += na::Matrix6::identity() * damping.max(f64::MIN_POSITIVE);
        let Some(step) = cholesky_solve(normal_matrix, gradient) else {
            return Solve::Failed(worst_first(&gaps));
        };
        let v = Vector::new(step[0], step[1], step[2]);
        let w = Vector::new(step[3], step[4], step[5]) / scale;
        let about_centre = na::Translation3::from(centre + v)
            * na::UnitQuaternion::from_scaled_axis(w)
            * na::Translation3::from(-centre);
        pose = about_centre * pose;
        // The limits are a trust region: an iterate beyond them is no correction of this pose,
        // and the contact that was furthest from holding is the one to give up.
        if beyond_limits(&pose, &start_inverse, &first_centre, limits) {
            return Solve::Failed(worst_first(&first_gaps));
        }
        if v.norm() <= limits.residual * 1e-8 && w.norm() * scale <= limits.residual * 1e-8 {
            break;
        }
    }
    if !gaps_at_pose {
        for (i, &pair) in pairs.iter().enumerate() {
            gaps[i] = evaluate(held, env, &pose, pair).map_or(f64::INFINITY, |c| c.gap);
        }
    }
    if gaps.iter().any(|g| g.abs() > limits.residual) {
        Solve::Failed(worst_first(&gaps))
    } else {
        Solve::Converged(pose)
    }
}

/// Whether `pose` moved the contacts' centre `centre` (at the start, whose inverse is
/// `start_inverse`) further than the limits allow.
fn beyond_limits(
    pose: &Pose,
    start_inverse: &Pose,
    centre: &Point,
    limits: &CorrectionLimits,
) -> bool {
    let moved = pose * start_inverse;
    (moved * centre - centre).norm() > limits.max_translation
        || moved.rotation.angle() > limits.max_rotation
}

/// The solution of `matrix x = b` for a symmetric positive definite `matrix`, of which only
/// the lower triangle is read: `matrix.cholesky()?.solve(&b)` step for step, in the same
/// floating-point operations and order (the same bits), without the generic views that made
/// it a sixth of pose correction's time. `None` where that factorisation fails.
fn cholesky_solve(
    mut matrix: na::Matrix6<f64>,
    mut b: na::Vector6<f64>,
) -> Option<na::Vector6<f64>> {
    for j in 0..6 {
        for k in 0..j {
            let factor = -matrix[(j, k)];
            for i in j..6 {
                matrix[(i, j)] += factor * matrix[(i, k)];
            }
        }
        let diagonal = matrix[(j, j)];
        // Zero, negative or NaN: not positive definite.
        if diagonal <= 0.0 || diagonal.is_nan() {
            return None;
        }
        let root = diagonal.sqrt();
        matrix[(j, j)] = root;
        for i in j + 1..6 {
            matrix[(i, j)] /= root;
        }
    }
    // L y = b, then Lᵀ x = y.
    for i in 0..6 {
        let coefficient = b[i] / matrix[(i, i)];
        b[i] = coefficient;
        for k in i + 1..6 {
            b[k] += -coefficient * matrix[(k, i)];
        }
    }
    for i in (0..6).rev() {
        let mut dot = 0.0;
        for k in i + 1..6 {
            dot += matrix[(k, i)] * b[k];
        }
        b[i] = (b[i] - dot) / matrix[(i, i)];
    }
    Some(b)
}

fn worst_first(gaps: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..gaps.len()).collect();
    order.sort_by(|&a, &b| gaps[b].abs().total_cmp(&gaps[a].abs()));
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn the_written_out_cholesky_gives_nalgebras_bits(
            entries in prop::collection::vec(-10.0f64..10.0, 36),
            rhs in prop::collection::vec(-10.0f64..10.0, 6),
            shift in -1.0f64..1.0,
        ) {
            let m = na::Matrix6::from_row_slice(&entries);
            // Positive definite, or (with a negative shift) sometimes not.
            let matrix = m * m.transpose() + na::Matrix6::identity() * shift;
            let b = na::Vector6::from_row_slice(&rhs);
            let ours = cholesky_solve(matrix, b);
            let theirs = matrix.cholesky().map(|c| c.solve(&b));
            match (ours, theirs) {
                (Some(x), Some(y)) => prop_assert_eq!(
                    x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    y.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
                ),
                (None, None) => {}
                (x, y) => prop_assert!(false, "ours {:?}, nalgebra's {:?}", x, y),
            }
        }
    }
}

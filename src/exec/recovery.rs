//! Recovery from execution errors (paper §5.4; docs/dof.md, "The recovery LP"): a twist that
//! removes the unintended contacts while keeping the intended ones, from the LP
//!
//! ```text
//! max τ  s.t.  A_keep t = 0,  A_remove t ≥ τ,  |t_i| ≤ 1,  τ ≤ 1
//! ```
//!
//! over the twist `t = (v, L ω)` of the held object's origin (rotation scaled by a length `L` so
//! that both blocks are in millimetres). The removal is possible iff `τ* > 0`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT::{NonnegativeConeT, ZeroConeT};

use crate::solver::Solution;

use super::ExecError;
use crate::dof::PointContact;
use crate::geom::{Point, Vector};

/// `τ*` at or below this is no separation.
pub const STRICT: f64 = 1e-6;

/// A separating twist of the held object's origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Separation {
    /// mm per unit.
    pub velocity: Vector,
    /// rad per unit.
    pub angular: Vector,
    /// The slowest separation rate of an unintended contact (mm per unit).
    pub rate: f64,
}

/// Solves the LP; `Ok(None)` when no twist removes the unintended contacts (`τ* ≤ 0`, or the LP
/// infeasible).
pub fn separating_twist(
    keep: &[PointContact],
    remove: &[PointContact],
    origin: &Point,
    scale: f64,
) -> Result<Option<Separation>, ExecError> {
    if remove.is_empty() {
        return Ok(None);
    }
    let row = |c: &PointContact| {
        let n = c.normal.into_inner();
        let m = (c.point - origin).cross(&n) / scale;
        [n.x, n.y, n.z, m.x, m.y, m.z]
    };
    // Variables x = (t_0..t_5, τ); constraints A x + s = b with s in the cones.
    let mut rows: Vec<([f64; 7], f64)> = Vec::new();
    for c in keep {
        let a = row(c);
        rows.push(([a[0], a[1], a[2], a[3], a[4], a[5], 0.0], 0.0));
    }
    let zero = rows.len();
    for c in remove {
        let a = row(c);
        // a · t − τ ≥ 0  ⇔  −a · t + τ ≤ 0.
        rows.push(([-a[0], -a[1], -a[2], -a[3], -a[4], -a[5], 1.0], 0.0));
    }
    for i in 0..7 {
        let mut upper = [0.0; 7];
        upper[i] = 1.0;
        rows.push((upper, 1.0));
        if i < 6 {
            let mut lower = [0.0; 7];
            lower[i] = -1.0;
            rows.push((lower, 1.0));
        }
    }
    let m = rows.len();
    let (a, b) = crate::solver::constraint_matrix(&rows);
    let p = CscMatrix::zeros((7, 7));
    let q = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0];
    let mut cones = Vec::new();
    if zero > 0 {
        cones.push(ZeroConeT(zero));
    }
    cones.push(NonnegativeConeT(m - zero));
    match crate::solver::solve(&p, &q, &a, &b, &cones) {
        Ok(Solution::Solved(x)) => {
            let tau = x[6];
            if tau <= STRICT {
                return Ok(None);
            }
            Ok(Some(Separation {
                velocity: Vector::new(x[0], x[1], x[2]),
                angular: Vector::new(x[3], x[4], x[5]) / scale,
                rate: tau,
            }))
        }
        // t = 0, τ = 0 is always feasible; report a breakdown as no separation found.
        Ok(Solution::Infeasible) => Ok(None),
        Err(status) => Err(ExecError::Solver { status }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contact(p: [f64; 3], n: [f64; 3]) -> PointContact {
        PointContact::new(Point::from(p), Vector::from(n))
    }

    fn floor() -> Vec<PointContact> {
        [[-10.0, -10.0], [10.0, -10.0], [10.0, 10.0], [-10.0, 10.0]]
            .iter()
            .map(|&[x, y]| contact([x, y, 0.0], [0.0, 0.0, 1.0]))
            .collect()
    }

    #[test]
    fn a_wall_contact_is_removed_by_sliding_along_the_floor() {
        let wall = vec![
            contact([10.0, -10.0, 5.0], [-1.0, 0.0, 0.0]),
            contact([10.0, 10.0, 5.0], [-1.0, 0.0, 0.0]),
        ];
        let s = separating_twist(&floor(), &wall, &Point::origin(), 50.0)
            .expect("solves")
            .expect("separable");
        assert!(s.rate > 0.5);
        assert!(s.velocity.x < -0.5, "moves away from the wall: {:?}", s);
        assert!(s.velocity.z.abs() < 1e-6, "keeps the floor");
        assert!(s.angular.norm() < 1e-6);
    }

    #[test]
    fn opposite_walls_cannot_both_be_left() {
        let walls = vec![
            contact([10.0, 0.0, 5.0], [-1.0, 0.0, 0.0]),
            contact([-10.0, 0.0, 5.0], [1.0, 0.0, 0.0]),
        ];
        let s = separating_twist(&floor(), &walls, &Point::origin(), 50.0).expect("solves");
        assert_eq!(s, None);
    }
}

//! One tick's contact step: the held object's twist `u` (of its origin, rotation scaled by
//! [`ROTATION_SCALE`] so that both blocks are in millimetres) that minimises the wrist spring's
//! energy `½ (u − Δ)ᵀ K (u − Δ)` subject to the contact constraints, `Δ` being the twist that
//! would unload the spring.
//!
//! Without friction each contact candidate is one linear row, `gap + a · u ≥ −ε`: a QP. With a
//! Coulomb coefficient μ each candidate is a second-order cone on its point's displacement,
//! `gap + ε + a · u ≥ μ ‖T u‖` (`T` its two tangent rows), the quasi-static form of Anitescu's
//! convex relaxation: its multipliers are contact forces inside the friction cones, a contact
//! either sticks (its point does not move) or slips with the friction force opposing the slip at
//! its full μ times the normal force. (The relaxation lifts a slipping contact off by μ times its
//! slip per tick, a few thousandths of a millimetre at sliding speeds; the press puts it back.)
//!
//! clarabel solves the QP or SOCP; before it, two guesses, each accepted only if its twist
//! satisfies the optimality conditions. First the previous tick's contact modes (see the
//! `warm` module: most ticks keep them). Then a shortcut that guesses the binding contacts and
//! their mode afresh:
//! - frictionless: a few active-set steps from the rows the free twist violates;
//! - with friction, on those steps' binding rows: all of them sticking (the twist that keeps
//!   their points still; accepted if every contact force lies in its cone), or all of them
//!   slipping (the friction forces opposing the slip, the slip directions found by a fixed-point
//!   iteration; accepted once the directions agree to 1e-9 and every normal force pushes).
//!
//! The twist the shortcut accepts is then the problem's unique minimum, found without setting up
//! an interior-point solve; anything else (contacts of mixed modes, a zero-width fit) goes to
//! clarabel.

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT::{self, NonnegativeConeT, SecondOrderConeT};

use super::warm::Mode;
use crate::arm::ArmError;
use crate::geom::na;

/// Rotations enter the step as `L · ω` so that both blocks of the twist are in millimetres.
pub(super) const ROTATION_SCALE: f64 = 50.0;

/// mm: a tick moves the object at most this much further, per twist component, than the hand
/// pulls it. The contacts are linearised, so a large step the constraints alone would allow (a
/// peg squeezed out sideways between alternatives of singular contacts) is not physical.
pub(super) const STEP_MARGIN: f64 = 0.2;

/// mm: how far the shortcut's twist may miss a row (clarabel's control accuracy is 1e-7).
const ROW_SLACK: f64 = 1e-9;
/// N: a multiplier this far below zero pulls, and its row is released.
const MULTIPLIER_SLACK: f64 = 1e-9;
/// Singular values below this are zero in the active rows' pseudo-inverse.
const SINGULAR_VALUE_CUTOFF: f64 = 1e-9;
/// The convergence threshold of the rows' singular value decomposition.
const SVD_CONVERGENCE: f64 = 1e-13;
/// How many active-set steps the frictionless shortcut takes.
const ACTIVE_SET_STEPS: usize = 4;
/// How many fixed-point rounds the slipping shortcut takes to settle the slip directions.
const SLIP_ROUNDS: usize = 8;
/// Slip directions (unit vectors) that differ by less than this are the same.
const SLIP_DIRECTION_SLACK: f64 = 1e-9;
/// mm: a contact point that moves less than this in a tick does not slip.
const SLIP_MINIMUM: f64 = 1e-12;

/// One contact candidate: `a · u` is the rate at which its gap opens, `tangents[k] · u` its point's
/// displacement along two tangent directions (all with the rotation scaled).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Row {
    pub a: [f64; 6],
    pub tangents: [[f64; 6]; 2],
    pub gap: f64,
}

impl Row {
    /// The point's displacement along the two tangent directions under twist `u`.
    pub fn slip(&self, u: &[f64; 6]) -> [f64; 2] {
        [dot6(&self.tangents[0], u), dot6(&self.tangents[1], u)]
    }
}

/// One tick's problem.
pub(super) struct Step<'a> {
    pub rows: &'a [Row],
    /// The spring's stiffness per twist component (rotation scaled).
    pub stiffness: [f64; 6],
    /// The twist that unloads the spring.
    pub free: [f64; 6],
    /// The Coulomb coefficient.
    pub friction: f64,
}

/// The least-energy twist under equalities, their multipliers, and the pseudo-inverse of the
/// rows in the spring's metric (`B⁺`, 6 × rows) that gave them.
pub(super) struct LeastEnergy {
    pub twist: [f64; 6],
    pub multipliers: Vec<f64>,
    pub pseudo_inverse: na::DMatrix<f64>,
}

/// clarabel's twist and the multipliers of each row's cone.
pub(super) struct Optimum {
    pub twist: [f64; 6],
    pub multipliers: Vec<f64>,
}

/// A solved step.
pub(super) struct Solved {
    pub twist: [f64; 6],
    /// Each row's contact mode in it, the next tick's guess.
    pub modes: Vec<Mode>,
    pub by_clarabel: bool,
}

/// `r · u = rhs`, a row held with equality in a shortcut's guess.
type Equality = ([f64; 6], f64);

pub(super) fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Step<'_> {
    /// The step's twist with contacts allowed to rest `epsilon` deep, within the step bounds when
    /// `bounded`, tried first from the previous tick's contact modes `guess`; `None` when no
    /// twist satisfies the constraints.
    pub fn solve(
        &self,
        epsilon: f64,
        bounded: bool,
        guess: &[Mode],
    ) -> Result<Option<Solved>, ArmError> {
        if let Some((twist, modes)) = self.solve_from_modes(guess, epsilon, bounded) {
            return Ok(Some(Solved {
                twist,
                modes,
                by_clarabel: false,
            }));
        }
        if let Some(twist) = self.shortcut(epsilon, bounded) {
            let modes = self.modes_at(&twist, epsilon, None);
            return Ok(Some(Solved {
                twist,
                modes,
                by_clarabel: false,
            }));
        }
        Ok(self.clarabel(epsilon, bounded)?.map(|optimum| Solved {
            modes: self.modes_at(&optimum.twist, epsilon, Some(&optimum.multipliers)),
            twist: optimum.twist,
            by_clarabel: true,
        }))
    }

    /// The shortcut's twist, or `None` when clarabel must decide.
    pub fn shortcut(&self, epsilon: f64, bounded: bool) -> Option<[f64; 6]> {
        if self.friction == 0.0 {
            return self.active_set(epsilon, bounded).map(|(u, _)| u);
        }
        // The frictionless steps only guess the binding rows and the slip: friction may keep the
        // twist within step bounds the frictionless one would exceed.
        let (frictionless, mut active) = self.active_set(epsilon, false)?;
        if active.is_empty() {
            if self.feasible(&frictionless, epsilon, bounded) {
                return Some(frictionless);
            }
            // A contact the free twist grazes but slips along faster than its cone allows.
            active = (0..self.rows.len())
                .filter(|&i| self.slack(&self.rows[i], &frictionless, epsilon) < 0.0)
                .collect();
        }
        self.sticking(&active, epsilon, bounded)
            .or_else(|| self.slipping(&active, &frictionless, epsilon, bounded))
    }

    /// How many multipliers a row's cone has: its normal row, and with friction two tangent rows.
    pub(super) fn cone_width(&self) -> usize {
        if self.friction == 0.0 {
            1
        } else {
            3
        }
    }

    /// The step bound on twist component `j`.
    fn bound(&self, j: usize) -> f64 {
        self.free[j].abs() + STEP_MARGIN
    }

    pub(super) fn within_bounds(&self, u: &[f64; 6], bounded: bool) -> bool {
        u.iter().all(|x| x.is_finite()) && (!bounded || (0..6).all(|j| u[j].abs() <= self.bound(j)))
    }

    /// How far `u` opens row `r`'s gap beyond what its cone needs (negative: violated). A NaN
    /// (degenerate geometry) counts as violated.
    pub(super) fn slack(&self, r: &Row, u: &[f64; 6], epsilon: f64) -> f64 {
        let normal = r.gap + dot6(&r.a, u) + epsilon;
        let slip = if self.friction == 0.0 {
            0.0
        } else {
            let [s, t] = r.slip(u);
            self.friction * s.hypot(t)
        };
        let slack = normal - slip + ROW_SLACK;
        if slack.is_nan() {
            f64::NEG_INFINITY
        } else {
            slack
        }
    }

    fn feasible(&self, u: &[f64; 6], epsilon: f64, bounded: bool) -> bool {
        self.within_bounds(u, bounded) && self.rows.iter().all(|r| self.slack(r, u, epsilon) >= 0.0)
    }

    /// The frictionless optimum by a few active-set steps, starting from the rows the free twist
    /// violates: those bind while the hand presses into or slides along the same contacts (most
    /// ticks). Each step holds the active rows at `−ε` with least spring energy, then drops rows
    /// that pull (negative multiplier) or adds rows still violated. The twist is accepted, with
    /// its binding rows, only if it satisfies the optimality conditions (multipliers
    /// non-negative, every row and step bound held).
    pub fn active_set(&self, epsilon: f64, bounded: bool) -> Option<([f64; 6], Vec<usize>)> {
        let violated = |u: &[f64; 6]| {
            (0..self.rows.len())
                .filter(|&i| {
                    let r = &self.rows[i];
                    let slack = r.gap + dot6(&r.a, u) + epsilon + ROW_SLACK;
                    slack.is_nan() || slack < 0.0
                })
                .collect::<Vec<usize>>()
        };
        let mut active = violated(&self.free);
        for _ in 0..ACTIVE_SET_STEPS {
            // More binding rows than the twist has components, as in a fit. Where a fit has
            // zero width, clarabel finds no interior point and reports it infeasible, so that
            // the simulator gives its clearance; these steps would find the zero-width twist
            // exactly and wedge the part.
            if active.len() > 6 {
                return None;
            }
            let equalities: Vec<Equality> = active
                .iter()
                .map(|&i| (self.rows[i].a, -self.rows[i].gap - epsilon))
                .collect();
            let LeastEnergy {
                twist: u,
                multipliers,
                ..
            } = self.least_energy(&equalities, None, ROW_SLACK)?;
            let pulling = (0..active.len())
                .filter(|&i| multipliers[i] < -MULTIPLIER_SLACK)
                .min_by(|&i, &j| multipliers[i].total_cmp(&multipliers[j]));
            if let Some(worst) = pulling {
                // Release the row pulling hardest; the next step re-checks the rest.
                active.remove(worst);
                continue;
            }
            let still_violated = violated(&u);
            if still_violated.is_empty() {
                return self.within_bounds(&u, bounded).then_some((u, active));
            }
            for i in still_violated {
                if !active.contains(&i) {
                    active.push(i);
                }
            }
        }
        None
    }

    /// Every binding contact sticks: its point stays where the gap closes, `a · u = −gap − ε`,
    /// `T u = 0`. Optimal iff each contact's force (the multipliers of its three rows) lies in
    /// its friction cone and no other cone is violated.
    fn sticking(&self, active: &[usize], epsilon: f64, bounded: bool) -> Option<[f64; 6]> {
        let mut equalities: Vec<Equality> = Vec::with_capacity(3 * active.len());
        for &i in active {
            let r = &self.rows[i];
            equalities.push((r.a, -r.gap - epsilon));
            equalities.push((r.tangents[0], 0.0));
            equalities.push((r.tangents[1], 0.0));
        }
        let LeastEnergy {
            twist: u,
            multipliers: forces,
            ..
        } = self.least_energy(&equalities, None, ROW_SLACK)?;
        let in_cones = forces.chunks(3).all(|f| {
            f[0] >= -MULTIPLIER_SLACK && f[1].hypot(f[2]) <= self.friction * f[0] + MULTIPLIER_SLACK
        });
        (in_cones && self.feasible(&u, epsilon, bounded)).then_some(u)
    }

    /// Every binding contact slips, the friction force opposing its slip: with the slip
    /// directions `s` fixed each contact is one row `(a − μ sᵀT) · u = −gap − ε`; the directions
    /// are re-read from the resulting twist until they settle. Optimal iff they settle, every
    /// normal force pushes and no other cone is violated.
    fn slipping(
        &self,
        active: &[usize],
        start: &[f64; 6],
        epsilon: f64,
        bounded: bool,
    ) -> Option<[f64; 6]> {
        let slip = |i: usize, u: &[f64; 6]| {
            let r = &self.rows[i];
            let s = r.slip(u);
            let length = s[0].hypot(s[1]);
            (length > SLIP_MINIMUM).then(|| [s[0] / length, s[1] / length])
        };
        let mut directions: Vec<[f64; 2]> = active
            .iter()
            .map(|&i| slip(i, start))
            .collect::<Option<_>>()?;
        for _ in 0..SLIP_ROUNDS {
            let equalities: Vec<Equality> = active
                .iter()
                .zip(&directions)
                .map(|(&i, s)| {
                    let r = &self.rows[i];
                    let row: [f64; 6] = std::array::from_fn(|k| {
                        r.a[k] - self.friction * (s[0] * r.tangents[0][k] + s[1] * r.tangents[1][k])
                    });
                    (row, -r.gap - epsilon)
                })
                .collect();
            let LeastEnergy {
                twist: u,
                multipliers: normal_forces,
                ..
            } = self.least_energy(&equalities, None, ROW_SLACK)?;
            if normal_forces.iter().any(|&f| f < -MULTIPLIER_SLACK) {
                return None;
            }
            let next: Vec<[f64; 2]> = active.iter().map(|&i| slip(i, &u)).collect::<Option<_>>()?;
            let settled = next
                .iter()
                .zip(&directions)
                .all(|(a, b)| (a[0] - b[0]).hypot(a[1] - b[1]) <= SLIP_DIRECTION_SLACK);
            if settled {
                return self.feasible(&u, epsilon, bounded).then_some(u);
            }
            directions = next;
        }
        None
    }

    /// The least-energy twist holding every `r · u = rhs` to within `slack`, and the rows'
    /// multipliers; `None` if the rows contradict each other. In the spring's metric
    /// (u = free + K^-½ w, B = R K^-½) it is w = B⁺ h with h = rhs − R free, and λ = (B⁺)ᵀ B⁺ h;
    /// dependent rows (a face on a face) are why it is a pseudo-inverse. Their forces are then
    /// not unique: of all that balance the spring, λ is the one nearest `reference` (the least
    /// without one).
    pub(super) fn least_energy(
        &self,
        equalities: &[Equality],
        reference: Option<&[f64]>,
        slack: f64,
    ) -> Option<LeastEnergy> {
        let scale = self.stiffness.map(|k| k.sqrt().recip());
        let b = na::DMatrix::from_fn(equalities.len(), 6, |i, k| equalities[i].0[k] * scale[k]);
        let h = na::DVector::from_fn(equalities.len(), |i, _| {
            equalities[i].1 - dot6(&equalities[i].0, &self.free)
        });
        if equalities.is_empty() {
            return Some(LeastEnergy {
                twist: self.free,
                multipliers: Vec::new(),
                pseudo_inverse: na::DMatrix::zeros(6, 0),
            });
        }
        // (A convergence threshold of f64::EPSILON can stop nalgebra's iteration with the
        // singular vectors off by 1e-4; 1e-13 converges to working precision.)
        let svd = b.clone().try_svd(true, true, SVD_CONVERGENCE, 200)?;
        let pseudo_inverse = svd.pseudo_inverse(SINGULAR_VALUE_CUTOFF).ok()?;
        let w = &pseudo_inverse * &h;
        let mut multipliers = pseudo_inverse.transpose() * &w;
        if let Some(reference) = reference {
            // λ + (I − B B⁺) λ_ref: the reference's part that the spring does not see.
            let reference = na::DVector::from_column_slice(reference);
            multipliers += &reference - &b * (&pseudo_inverse * &reference);
        }
        let multipliers = multipliers.as_slice().to_vec();
        let mut u = self.free;
        for k in 0..6 {
            u[k] += scale[k] * w[k];
        }
        let consistent = equalities
            .iter()
            .all(|(row, rhs)| (dot6(row, &u) - rhs).abs() <= slack);
        consistent.then_some(LeastEnergy {
            twist: u,
            multipliers,
            pseudo_inverse,
        })
    }

    /// The step through clarabel (a QP without friction, an SOCP with it), and the multipliers
    /// of each row's cone (zero for rows too far away to bind).
    pub fn clarabel(&self, epsilon: f64, bounded: bool) -> Result<Option<Optimum>, ArmError> {
        let stiffness = self.stiffness;
        let p = CscMatrix::new(
            6,
            6,
            (0..=6).collect(),
            (0..6).collect(),
            stiffness.to_vec(),
        );
        let q: Vec<f64> = (0..6).map(|i| -stiffness[i] * self.free[i]).collect();
        let mu = self.friction;
        // Within the step bounds a row far enough away cannot bind: leave it out.
        let reach = |r: &Row| -> f64 {
            (0..6)
                .map(|j| {
                    let tangential = r.tangents[0][j].abs() + r.tangents[1][j].abs();
                    (r.a[j].abs() + mu * tangential) * self.bound(j)
                })
                .sum()
        };
        let kept: Vec<usize> = (0..self.rows.len())
            .filter(|&i| !bounded || self.rows[i].gap + epsilon < reach(&self.rows[i]))
            .collect();
        // Rows of `A u + s = b`, with their cones.
        let mut rows: Vec<Equality> = Vec::new();
        let mut cones: Vec<SupportedConeT<f64>> = Vec::new();
        for r in kept.iter().map(|&i| &self.rows[i]) {
            rows.push((r.a.map(|x| -x), r.gap + epsilon));
            if mu == 0.0 {
                cones.push(NonnegativeConeT(1));
            } else {
                rows.push((r.tangents[0].map(|x| -mu * x), 0.0));
                rows.push((r.tangents[1].map(|x| -mu * x), 0.0));
                cones.push(SecondOrderConeT(3));
            }
        }
        if bounded {
            for j in 0..6 {
                let mut up = [0.0; 6];
                up[j] = 1.0;
                rows.push((up, self.bound(j)));
                rows.push((up.map(|x| -x), self.bound(j)));
            }
            cones.push(NonnegativeConeT(12));
        }
        let (a, b) = crate::solver::constraint_matrix(&rows);
        let cones = merge_nonnegative(cones);
        let accuracy = crate::solver::Accuracy::Control;
        match crate::solver::solve_primal_dual(&p, &q, &a, &b, &cones, accuracy) {
            Ok(Some(crate::solver::PrimalDual { x, z })) => {
                let width = self.cone_width();
                let mut multipliers = vec![0.0; width * self.rows.len()];
                for (k, &i) in kept.iter().enumerate() {
                    multipliers[width * i..width * (i + 1)]
                        .copy_from_slice(&z[width * k..width * (k + 1)]);
                }
                Ok(Some(Optimum {
                    twist: [x[0], x[1], x[2], x[3], x[4], x[5]],
                    multipliers,
                }))
            }
            Ok(None) => Ok(None),
            Err(status) => Err(ArmError::Solver { status }),
        }
    }
}

/// Consecutive non-negative cones as one (clarabel is faster with fewer, larger cones).
fn merge_nonnegative(cones: Vec<SupportedConeT<f64>>) -> Vec<SupportedConeT<f64>> {
    let mut merged: Vec<SupportedConeT<f64>> = Vec::with_capacity(cones.len());
    for cone in cones {
        if let (Some(NonnegativeConeT(n)), NonnegativeConeT(m)) = (merged.last_mut(), &cone) {
            *n += m;
            continue;
        }
        merged.push(cone);
    }
    merged
}

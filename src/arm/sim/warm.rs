//! The contact step warm-started from the previous tick's contact modes.
//!
//! While a part slides, presses or rests, its contacts keep their modes from one tick to the
//! next: each is off, sticking, or slipping in a direction that turns slowly. Given the modes the
//! step is a system of equalities — a sticking contact's point stays put (three rows), a slipping
//! one stays on its cone's boundary with the friction force opposing the slip (one row whose
//! friction part depends on the slip angle) — solved by least spring energy, with Newton's
//! method on the slip angles. The result is accepted only if it satisfies the problem's
//! optimality conditions to clarabel's control tolerance: every sticking force inside its cone,
//! every slipping contact moving along its assumed direction with a pushing normal force, every
//! other contact's cone and the step bounds held. Since the problem is convex these conditions
//! make it the minimum. A violated condition changes one contact's mode (a sticking force
//! outside its cone slips against it, a pulling contact lets go, a contact violated starts
//! slipping) and the step tries again, a few times; what is still not optimal goes to the
//! guesses of [`Step::shortcut`] and to clarabel.

use super::step::{dot6, LeastEnergy, Step};
use crate::geom::na;
use crate::solver::CONTROL_TOLERANCE;

/// How many times a step may change one contact's mode before giving up.
const MODE_CHANGES: usize = 4;
/// Newton steps on the slip angles.
const NEWTON_STEPS: usize = 8;
/// mm: a slip this far across its angle is along it.
const SLIP_SETTLED: f64 = 1e-12;
/// mm: a contact point that moves less than this in a tick sticks.
const STICKING_MOTION: f64 = 1e-6;
/// mm: a contact whose cone holds with more room than this is off.
const OFF_GAP: f64 = 1e-6;

/// How one contact candidate takes part in the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Mode {
    /// Not binding.
    Off,
    /// Its point stays put; the force (normal, two tangential) it pushed with last.
    Stick([f64; 3]),
    /// Its point slips at this angle in its tangent plane.
    Slip(f64),
}

/// What one try with fixed modes found.
enum Attempt {
    /// The step's minimum, with the modes and forces it has.
    Optimal([f64; 6], Vec<Mode>),
    /// Not optimal: the modes to try next.
    Change(Vec<Mode>),
    Fail,
}

impl Step<'_> {
    /// The step from `guess` (one mode per row), changing modes where the optimality
    /// conditions say; `None` when that does not settle.
    pub fn solve_from_modes(
        &self,
        guess: &[Mode],
        epsilon: f64,
        bounded: bool,
    ) -> Option<([f64; 6], Vec<Mode>)> {
        if guess.len() != self.rows.len() {
            return None;
        }
        let mut modes = guess.to_vec();
        for _ in 0..=MODE_CHANGES {
            match self.attempt(&modes, epsilon, bounded) {
                Attempt::Optimal(u, modes) => return Some((u, modes)),
                Attempt::Change(next) => modes = next,
                Attempt::Fail => return None,
            }
        }
        None
    }

    /// The modes of the rows at twist `u`, with the forces of `multipliers` (clarabel's, one
    /// per row and cone component) for the sticking ones when given.
    pub fn modes_at(&self, u: &[f64; 6], epsilon: f64, multipliers: Option<&[f64]>) -> Vec<Mode> {
        let width = self.cone_width();
        let mu = self.friction;
        (0..self.rows.len())
            .map(|i| {
                let r = &self.rows[i];
                let slip = r.slip(u);
                let length = slip[0].hypot(slip[1]);
                if self.slack(r, u, epsilon) > OFF_GAP {
                    Mode::Off
                } else if mu > 0.0 && length > STICKING_MOTION {
                    Mode::Slip(slip[1].atan2(slip[0]))
                } else {
                    let z = multipliers.map_or([0.0; 3], |z| {
                        let z = &z[width * i..width * (i + 1)];
                        if width == 1 {
                            [z[0], 0.0, 0.0]
                        } else {
                            // The cone's rows are μ T: its multipliers are forces over μ.
                            [z[0], mu * z[1], mu * z[2]]
                        }
                    });
                    Mode::Stick(z)
                }
            })
            .collect()
    }

    /// The step's equalities for `modes` with the slip angles `angles` (one per slipping row,
    /// in row order), the contacts held at −ε.
    fn equalities(&self, modes: &[Mode], angles: &[f64], epsilon: f64) -> Vec<([f64; 6], f64)> {
        let mu = self.friction;
        let mut equalities = Vec::new();
        let mut angles = angles.iter();
        for (r, mode) in self.rows.iter().zip(modes) {
            let rhs = -r.gap - epsilon;
            match mode {
                Mode::Off => {}
                Mode::Stick(_) => {
                    equalities.push((r.a, rhs));
                    if mu > 0.0 {
                        equalities.push((r.tangents[0], 0.0));
                        equalities.push((r.tangents[1], 0.0));
                    }
                }
                Mode::Slip(_) => {
                    let (sin, cos) = angles.next().copied().unwrap_or_default().sin_cos();
                    let row = std::array::from_fn(|k| {
                        r.a[k] - mu * (cos * r.tangents[0][k] + sin * r.tangents[1][k])
                    });
                    equalities.push((row, rhs));
                }
            }
        }
        equalities
    }

    /// Each slipping row's slip at `u` across and along its assumed angle.
    fn slip_errors(&self, slipping: &[usize], angles: &[f64], u: &[f64; 6]) -> Vec<[f64; 2]> {
        slipping
            .iter()
            .zip(angles)
            .map(|(&i, angle)| {
                let r = &self.rows[i];
                let slip = r.slip(u);
                let (sin, cos) = angle.sin_cos();
                [cos * slip[1] - sin * slip[0], cos * slip[0] + sin * slip[1]]
            })
            .collect()
    }

    /// One solve with the modes fixed, then the optimality check. The slip angles start at
    /// those of `modes`; Newton's method moves them until each slipping contact slips along its
    /// angle (the twist's slip across it is zero), differentiating the least-energy solve with
    /// respect to the angles through the same factorisation.
    fn attempt(&self, modes: &[Mode], epsilon: f64, bounded: bool) -> Attempt {
        let width = self.cone_width();
        let reference: Vec<f64> = modes
            .iter()
            .flat_map(|mode| match mode {
                Mode::Off => &[][..],
                Mode::Stick(force) => &force[..width],
                Mode::Slip(_) => &[0.0][..],
            })
            .copied()
            .collect();
        let slipping: Vec<usize> = (0..modes.len())
            .filter(|&i| matches!(modes[i], Mode::Slip(_)))
            .collect();
        // Each slipping row's index among the equalities.
        let slip_equality: Vec<usize> = slipping
            .iter()
            .map(|&i| self.equality_index(modes, i))
            .collect();
        let mut angles: Vec<f64> = modes
            .iter()
            .filter_map(|mode| match mode {
                Mode::Slip(angle) => Some(*angle),
                _ => None,
            })
            .collect();
        let mut last_error = f64::INFINITY;
        for _ in 0..NEWTON_STEPS {
            let equalities = self.equalities(modes, &angles, epsilon);
            let Some(solution) =
                self.least_energy(&equalities, Some(&reference), CONTROL_TOLERANCE)
            else {
                return self.release_stuck(modes);
            };
            let u = solution.twist;
            let errors = self.slip_errors(&slipping, &angles, &u);
            let largest = errors.iter().fold(0.0, |m: f64, e| m.max(e[0].abs()));
            if largest <= SLIP_SETTLED {
                let multipliers = solution.multipliers;
                return self.check(modes, &angles, &errors, u, &multipliers, epsilon, bounded);
            }
            // A growing error: Newton's method is lost (nearly coincident contacts, a slip of
            // no length whose angle is anything), and clarabel does better.
            if largest > last_error {
                return Attempt::Fail;
            }
            last_error = largest;
            let jacobian = self.slip_jacobian(
                &slipping,
                &slip_equality,
                &angles,
                &errors,
                &equalities,
                &solution,
            );
            let Ok(inverse) = jacobian.pseudo_inverse(SLIP_SETTLED) else {
                return Attempt::Fail;
            };
            let step =
                inverse * na::DVector::from_iterator(errors.len(), errors.iter().map(|e| e[0]));
            for (angle, d) in angles.iter_mut().zip(step.iter()) {
                *angle -= d;
            }
        }
        Attempt::Fail
    }

    /// How the slips across the slipping rows' angles change with the angles. Turning row k's
    /// angle changes its row by `−μ q_k` (`q_k`: its point's displacement across the angle
    /// per unit twist); with the same pseudo-inverse, the twist then moves by
    /// `du = −μ λ_k K⁻¹ q_k + K^-½ w`, `w = B⁺ (μ (q_k · u) e_k − R du₀)`.
    fn slip_jacobian(
        &self,
        slipping: &[usize],
        slip_equality: &[usize],
        angles: &[f64],
        errors: &[[f64; 2]],
        equalities: &[([f64; 6], f64)],
        solution: &LeastEnergy,
    ) -> na::DMatrix<f64> {
        let mu = self.friction;
        let across: Vec<[f64; 6]> = slipping
            .iter()
            .zip(angles)
            .map(|(&i, angle)| {
                let r = &self.rows[i];
                let (sin, cos) = angle.sin_cos();
                std::array::from_fn(|j| cos * r.tangents[1][j] - sin * r.tangents[0][j])
            })
            .collect();
        let scale = self.stiffness.map(|k| k.sqrt().recip());
        let u = &solution.twist;
        let n = slipping.len();
        let mut jacobian = na::DMatrix::zeros(n, n);
        for k in 0..n {
            let force = solution.multipliers[slip_equality[k]];
            let q = &across[k];
            let start: [f64; 6] = std::array::from_fn(|j| -mu * force * q[j] / self.stiffness[j]);
            let h = na::DVector::from_fn(equalities.len(), |e, _| {
                let turned = if e == slip_equality[k] {
                    mu * dot6(q, u)
                } else {
                    0.0
                };
                turned - dot6(&equalities[e].0, &start)
            });
            let w = &solution.pseudo_inverse * h;
            let du: [f64; 6] = std::array::from_fn(|j| start[j] + scale[j] * w[j]);
            for i in 0..n {
                jacobian[(i, k)] = dot6(&across[i], &du);
            }
            // The angle also turns the direction the slip is measured across.
            jacobian[(k, k)] -= errors[k][1];
        }
        jacobian
    }

    /// The index of row `i`'s first equality among those of `modes`.
    fn equality_index(&self, modes: &[Mode], i: usize) -> usize {
        let width = self.cone_width();
        modes[..i]
            .iter()
            .map(|mode| match mode {
                Mode::Off => 0,
                Mode::Stick(_) => width,
                Mode::Slip(_) => 1,
            })
            .sum()
    }

    /// Equalities that contradict each other: too many contacts stick. The one nearest its
    /// cone's edge (its last force's friction over normal largest) slips against that force.
    fn release_stuck(&self, modes: &[Mode]) -> Attempt {
        let ratio = |force: &[f64; 3]| force[1].hypot(force[2]) / force[0].max(f64::MIN_POSITIVE);
        let stuck = (0..modes.len())
            .filter_map(|i| match &modes[i] {
                Mode::Stick(force) => Some((i, *force)),
                _ => None,
            })
            .max_by(|a, b| ratio(&a.1).total_cmp(&ratio(&b.1)));
        match stuck {
            Some((i, force)) if self.friction > 0.0 => {
                let mut next = modes.to_vec();
                next[i] = Mode::Slip((-force[2]).atan2(-force[1]));
                Attempt::Change(next)
            }
            _ => Attempt::Fail,
        }
    }

    /// The optimality conditions of the solve with `modes` at twist `u` (`errors`: each
    /// slipping row's slip across and along its angle): the twist and its modes when they hold,
    /// else the first mode to change.
    #[allow(clippy::too_many_arguments)]
    fn check(
        &self,
        modes: &[Mode],
        angles: &[f64],
        errors: &[[f64; 2]],
        u: [f64; 6],
        multipliers: &[f64],
        epsilon: f64,
        bounded: bool,
    ) -> Attempt {
        let mu = self.friction;
        let width = self.cone_width();
        let mut next = modes.to_vec();
        let mut forces = multipliers;
        let mut slips = errors.iter().zip(angles);
        for i in 0..modes.len() {
            match modes[i] {
                Mode::Off => {}
                Mode::Stick(_) => {
                    let (force, rest) = forces.split_at(width);
                    forces = rest;
                    let force = [
                        force[0],
                        force.get(1).copied().unwrap_or_default(),
                        force.get(2).copied().unwrap_or_default(),
                    ];
                    if force[0] < -CONTROL_TOLERANCE {
                        next[i] = Mode::Off;
                        return Attempt::Change(next);
                    }
                    if force[1].hypot(force[2]) > mu * force[0] + CONTROL_TOLERANCE {
                        next[i] = Mode::Slip((-force[2]).atan2(-force[1]));
                        return Attempt::Change(next);
                    }
                    next[i] = Mode::Stick(force);
                }
                Mode::Slip(_) => {
                    let (force, rest) = forces.split_at(1);
                    forces = rest;
                    let (error, angle) = slips.next().expect("one slip per slipping row");
                    if force[0] < -CONTROL_TOLERANCE {
                        next[i] = Mode::Off;
                        return Attempt::Change(next);
                    }
                    if error[1] < -CONTROL_TOLERANCE {
                        // It moves against its assumed slip: it sticks.
                        next[i] = Mode::Stick([force[0], 0.0, 0.0]);
                        return Attempt::Change(next);
                    }
                    next[i] = if error[1] > STICKING_MOTION {
                        Mode::Slip(*angle)
                    } else {
                        // A slip of no length at its cone's edge: its angle is the friction
                        // force's, which the next tick reads better from a sticking guess.
                        let (sin, cos) = angle.sin_cos();
                        Mode::Stick([force[0], -mu * force[0] * cos, -mu * force[0] * sin])
                    };
                }
            }
        }
        // The most violated contact that is off joins, slipping the way the twist moves it.
        let violated = (0..modes.len())
            .filter(|&i| modes[i] == Mode::Off)
            .map(|i| (i, self.slack(&self.rows[i], &u, epsilon)))
            .filter(|(_, room)| *room < -CONTROL_TOLERANCE)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((i, _)) = violated {
            let r = &self.rows[i];
            let slip = r.slip(&u);
            next[i] = if mu > 0.0 && slip[0].hypot(slip[1]) > STICKING_MOTION {
                Mode::Slip(slip[1].atan2(slip[0]))
            } else {
                Mode::Stick([0.0; 3])
            };
            return Attempt::Change(next);
        }
        if !self.within_bounds(&u, bounded) {
            return Attempt::Fail;
        }
        Attempt::Optimal(u, next)
    }
}

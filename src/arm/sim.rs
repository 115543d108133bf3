//! The simulated arm (DESIGN §7): quasi-static and deterministic.
//!
//! The hand holds the object through a 6-D spring (a compliant wrist) of stiffness
//! `K = diag(k_t, k_t, k_t, k_r, k_r, k_r)`, by default `k_t` = 2 N/mm and `k_r` = 2 N·m/rad,
//! acting between the hand frame and the held object's frame (the grasp is the object's origin).
//! Each tick (1 ms by default):
//! 1. the hand moves by the commanded twist: velocity axes integrate their set-point, force axes
//!    follow an admittance law `v = gain · (F − push)` (capped at `max_force_speed`), where
//!    `push` is the spring force along the axis, so that the spring force tracks the set-point;
//! 2. the object takes the twist `u` (of its origin) minimising the spring energy
//!    `½ (u − Δ)ᵀ K (u − Δ)` (`Δ` the hand's offset from the object) subject to linearised
//!    non-penetration `gap_i + a_i · u ≥ −ε` of every contact candidate within `contact_range`
//!    (rows `a = (n, (p − o) × n)`; for a singular group the alternative that would separate
//!    most); when the unconstrained `u = Δ` satisfies them the QP is skipped, otherwise a few
//!    active-set steps try the rows `u = Δ` violates, and clarabel solves the QP whenever those
//!    steps do not end at a twist that passes the optimality conditions;
//! 3. the measured wrench is the contact wrench on the object, `−K (hand − object)`: in
//!    quasi-static equilibrium the sum of the contact forces, minus the spring force.
//!
//! The QP is first solved with `ε = 0`; only when that is infeasible is it solved again with
//! `ε` = `penetration_allowance` (0.05 mm by default), the simulator's clearance: the slots of
//! the real recording and of the t-slot example have zero clearance, where exact linearised
//! contacts on both walls become infeasible at the first rounding error. (Letting every contact
//! rest ε deep instead makes a sliding corner catch on the edge of a face at the same height.)
//! Approach speeds are at most tens of mm/s, i.e. hundredths of a millimetre per tick against a
//! candidate range of millimetres, so a contact cannot be tunnelled through.

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT::NonnegativeConeT;

use crate::solver::Solution;

use super::{Arm, ArmError, HybridCommand, Measurement, Setpoint, Wrench};
use crate::contact::{self, ContactSettings};
use crate::geom::{na, Polyhedron, Pose, Vector};

/// mm: how far the active-set steps' twist may miss a row (clarabel's control accuracy is 1e-7).
const ROW_SLACK: f64 = 1e-9;
/// N: a multiplier this far below zero pulls, and its row is released.
const MULTIPLIER_SLACK: f64 = 1e-9;
/// Singular values below this are zero in the active rows' pseudo-inverse.
const SINGULAR_VALUE_CUTOFF: f64 = 1e-9;

/// Rotations enter the QP as `L · ω` so that both blocks of the twist are in millimetres.
const ROTATION_SCALE: f64 = 50.0;

/// mm: a tick moves the object at most this much further, per twist component, than the hand
/// pulls it. The contacts are linearised, so a large step the constraints alone would allow (a
/// peg squeezed out sideways between alternatives of singular contacts) is not physical.
const STEP_MARGIN: f64 = 0.2;

/// The simulator's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSettings {
    /// Seconds per tick.
    pub period: f64,
    /// N/mm.
    pub translational_stiffness: f64,
    /// N·m/rad.
    pub rotational_stiffness: f64,
    /// mm: feature pairs closer than this are contact candidates.
    pub contact_range: f64,
    /// mm: how far a contact may rest inside the surface (the simulator's clearance).
    pub penetration_allowance: f64,
    /// mm/(N·s) (and rad/(N·m·s) for torque axes): the admittance of force-controlled axes.
    pub force_gain: f64,
    /// mm/s: the fastest a force-controlled axis moves the hand.
    pub max_force_speed: f64,
    /// rad/s: the fastest a torque-controlled axis turns the hand.
    pub max_torque_speed: f64,
}

impl Default for SimSettings {
    fn default() -> SimSettings {
        SimSettings {
            period: 1e-3,
            translational_stiffness: 2.0,
            rotational_stiffness: 2.0,
            contact_range: 3.0,
            penetration_allowance: 0.05,
            force_gain: 50.0,
            max_force_speed: 20.0,
            max_torque_speed: 0.5,
        }
    }
}

/// One linearised non-penetration constraint `gap + a · u ≥ −ε` (u with rotation scaled).
#[derive(Debug, Clone, Copy)]
struct Row {
    a: [f64; 6],
    gap: f64,
}

/// The simulated arm holding the object against a fixed environment.
#[derive(Debug, Clone)]
pub struct SimArm {
    held: Polyhedron,
    environment: Polyhedron,
    settings: SimSettings,
    detection: ContactSettings,
    hand: Pose,
    object: Pose,
    time: f64,
    contacts: usize,
    stopped: bool,
    rows: Vec<Row>,
    /// Ticks whose contacts needed the penetration allowance (a zero-clearance fit).
    allowance_ticks: usize,
}

impl SimArm {
    /// An arm holding `held` (its frame at the grasp) at `start`, spring at rest.
    pub fn new(
        held: Polyhedron,
        environment: Polyhedron,
        start: Pose,
        settings: SimSettings,
    ) -> SimArm {
        let detection = ContactSettings {
            tolerance: settings.contact_range,
            boundary_tolerance: settings.penetration_allowance.max(1e-3),
            angle_tolerance: 3f64.to_radians(),
        };
        SimArm {
            held,
            environment,
            settings,
            detection,
            hand: start,
            object: start,
            time: 0.0,
            contacts: 0,
            stopped: false,
            rows: Vec::new(),
            allowance_ticks: 0,
        }
    }

    pub fn settings(&self) -> &SimSettings {
        &self.settings
    }

    /// How many ticks so far needed the penetration allowance: the clearance the simulator
    /// gave a zero-clearance fit (reported with a run's results).
    pub fn allowance_ticks(&self) -> usize {
        self.allowance_ticks
    }

    /// Seconds simulated so far.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The commanded hand pose.
    pub fn hand(&self) -> Pose {
        self.hand
    }

    /// The held object's pose.
    pub fn object(&self) -> Pose {
        self.object
    }

    /// The hand's offset from the object at the object's origin: (translation mm, rotation rad).
    fn deviation(&self) -> (Vector, Vector) {
        let translation = self.hand.translation.vector - self.object.translation.vector;
        let rotation = (self.hand.rotation * self.object.rotation.inverse()).scaled_axis();
        (translation, rotation)
    }

    fn wrench(&self) -> Wrench {
        let (translation, rotation) = self.deviation();
        Wrench {
            force: -translation * self.settings.translational_stiffness,
            torque: -rotation * self.settings.rotational_stiffness,
        }
    }

    fn measurement(&self) -> Measurement {
        Measurement {
            time: self.time,
            pose: self.object,
            wrench: self.wrench(),
            contacts: Some(self.contacts),
        }
    }

    /// Moves the hand by one period of `command`.
    fn move_hand(&mut self, command: &HybridCommand) {
        let dt = self.settings.period;
        let (translation, rotation) = self.deviation();
        // The spring force (torque) on the object: how hard it pushes along (about) an axis.
        let spring_force = translation * self.settings.translational_stiffness;
        let spring_torque = rotation * self.settings.rotational_stiffness;
        let gain = self.settings.force_gain;
        let mut v = Vector::zeros();
        let mut omega = Vector::zeros();
        // A velocity axis moves at its set-point; a force axis at the admittance law's speed.
        let rate = |setpoint: Setpoint, axis: &Vector, spring: &Vector, max: f64| match setpoint {
            Setpoint::Velocity(rate) => rate,
            Setpoint::Force(target) => (gain * (target - spring.dot(axis))).clamp(-max, max),
        };
        for i in 0..3 {
            let axis: Vector = command.linear_axes.column(i).into_owned();
            v += axis
                * rate(
                    command.linear[i],
                    &axis,
                    &spring_force,
                    self.settings.max_force_speed,
                );
            let axis: Vector = command.angular_axes.column(i).into_owned();
            omega += axis
                * rate(
                    command.angular[i],
                    &axis,
                    &spring_torque,
                    self.settings.max_torque_speed,
                );
        }
        let centre = command.origin.coords;
        let step = Pose::from_parts(
            na::Translation3::from(centre + v * dt),
            na::UnitQuaternion::from_scaled_axis(omega * dt),
        ) * Pose::translation(-centre.x, -centre.y, -centre.z);
        self.hand = step * self.hand;
    }

    /// The object's twist that would unload the spring: the hand's offset, rotation scaled.
    fn free_twist(&self) -> [f64; 6] {
        let (t, r) = self.deviation();
        let r = r * ROTATION_SCALE;
        [t.x, t.y, t.z, r.x, r.y, r.z]
    }

    /// The linearised contact constraints at the object's pose.
    fn constraints(&mut self) {
        self.rows.clear();
        let set = contact::detect(&self.held, &self.environment, &self.object, &self.detection);
        let origin = self.object.translation.vector;
        let row = |c: &contact::Contact| {
            let n = c.normal.into_inner();
            let moment = (c.point.coords - origin).cross(&n) / ROTATION_SCALE;
            Row {
                a: [n.x, n.y, n.z, moment.x, moment.y, moment.z],
                gap: c.gap,
            }
        };
        let free = self.free_twist();
        let predicted = |r: &Row| r.gap + dot6(&r.a, &free);
        self.rows.extend(set.regular().map(row));
        for g in 0..set.groups.len() {
            // A singular contact is a disjunction: it holds when any alternative does, so the
            // one that would separate most is the binding one.
            let best = set
                .alternatives(g)
                .map(row)
                .max_by(|a, b| predicted(a).total_cmp(&predicted(b)));
            self.rows.extend(best);
        }
    }

    /// The object's twist (origin velocity, scaled rotation) for this tick: contacts held at
    /// zero gap, or, when that is infeasible (a zero-clearance fit), within the allowance.
    fn solve(&mut self) -> Result<[f64; 6], ArmError> {
        let allowance = self.settings.penetration_allowance;
        let free = self.free_twist();
        // Bounded steps first; a contact that needs a larger push to resolve gets it unbounded.
        for (epsilon, bounded) in [(0.0, true), (allowance, true), (allowance, false)] {
            match self.solve_with(&free, epsilon, bounded) {
                Ok(Some(u)) => {
                    self.allowance_ticks += usize::from(epsilon > 0.0);
                    return Ok(u);
                }
                Ok(None) => {}
                // A bounded attempt that does not converge falls back to the unbounded QP.
                Err(_) if bounded => {}
                Err(error) => return Err(error),
            }
        }
        Err(ArmError::Solver {
            status: format!(
                "PrimalInfeasible: the {} contact constraints leave the object no pose (it is wedged deeper than the allowance)",
                self.rows.len()
            ),
        })
    }

    /// The QP's diagonal: the spring's stiffness per twist component (rotation scaled).
    fn stiffness(&self) -> [f64; 6] {
        let kt = self.settings.translational_stiffness;
        // N·m/rad → N·mm per (scaled) mm.
        let kr = self.settings.rotational_stiffness * 1e3 / (ROTATION_SCALE * ROTATION_SCALE);
        [kt, kt, kt, kr, kr, kr]
    }

    fn solve_with(
        &self,
        free: &[f64; 6],
        epsilon: f64,
        bounded: bool,
    ) -> Result<Option<[f64; 6]>, ArmError> {
        // Where the free twist violates no row, the active-set steps' first answer is it.
        match self.solve_active_set(free, epsilon, bounded) {
            Some(u) => Ok(Some(u)),
            None => self.solve_qp(free, epsilon, bounded),
        }
    }

    /// The tick's QP through clarabel.
    fn solve_qp(
        &self,
        free: &[f64; 6],
        epsilon: f64,
        bounded: bool,
    ) -> Result<Option<[f64; 6]>, ArmError> {
        let stiffness = self.stiffness();
        let p = CscMatrix::new(
            6,
            6,
            (0..=6).collect(),
            (0..6).collect(),
            stiffness.to_vec(),
        );
        let q: Vec<f64> = (0..6).map(|i| -stiffness[i] * free[i]).collect();
        // Within the step bounds a row far enough away cannot bind: leave it out.
        let reach = |r: &Row| -> f64 {
            (0..6)
                .map(|j| r.a[j].abs() * (free[j].abs() + STEP_MARGIN))
                .sum()
        };
        let contact_rows: Vec<&Row> = self
            .rows
            .iter()
            .filter(|r| !bounded || r.gap + epsilon < reach(r))
            .collect();
        let m = contact_rows.len();
        let mut colptr = Vec::with_capacity(7);
        let mut rowval = Vec::with_capacity(6 * m + 12);
        let mut nzval = Vec::with_capacity(6 * m + 12);
        colptr.push(0);
        for j in 0..6 {
            for (i, r) in contact_rows.iter().enumerate() {
                if r.a[j] != 0.0 {
                    rowval.push(i);
                    nzval.push(-r.a[j]);
                }
            }
            if bounded {
                // The step bounds ±u_j ≤ |free_j| + STEP_MARGIN.
                rowval.extend([m + 2 * j, m + 2 * j + 1]);
                nzval.extend([1.0, -1.0]);
            }
            colptr.push(rowval.len());
        }
        let rows = if bounded { m + 12 } else { m };
        let a = CscMatrix::new(rows, 6, colptr, rowval, nzval);
        let mut b: Vec<f64> = contact_rows.iter().map(|r| r.gap + epsilon).collect();
        if bounded {
            for x in free {
                let bound = x.abs() + STEP_MARGIN;
                b.extend([bound, bound]);
            }
        }
        let cones = [NonnegativeConeT(rows)];
        match crate::solver::solve_with(&p, &q, &a, &b, &cones, crate::solver::Accuracy::Control) {
            Ok(Solution::Solved(x)) => Ok(Some([x[0], x[1], x[2], x[3], x[4], x[5]])),
            Ok(Solution::Infeasible) => Ok(None),
            Err(status) => Err(ArmError::Solver { status }),
        }
    }

    /// The QP's optimum by a few steps of an active-set method, starting from the rows the free
    /// twist violates: those bind while the hand presses into or slides along the same contacts
    /// (most ticks). Each step holds the active rows at `−ε` with least spring energy, then
    /// drops rows that pull (negative multiplier) or adds rows still violated. A twist is
    /// accepted only if it satisfies the optimality conditions (multipliers non-negative, every
    /// row and step bound held): it is then the QP's unique minimum, found without setting up
    /// an interior-point solve. Otherwise (`None`) clarabel solves the QP.
    fn solve_active_set(&self, free: &[f64; 6], epsilon: f64, bounded: bool) -> Option<[f64; 6]> {
        const STEPS: usize = 4;
        let violated = |u: &[f64; 6]| {
            (0..self.rows.len())
                .filter(|&i| {
                    // A NaN (degenerate geometry) counts as violated: clarabel then reports it.
                    let slack = self.rows[i].gap + dot6(&self.rows[i].a, u) + epsilon + ROW_SLACK;
                    slack.is_nan() || slack < 0.0
                })
                .collect::<Vec<usize>>()
        };
        let mut active = violated(free);
        for _ in 0..STEPS {
            // More binding rows than the twist has components, as in a fit. Where a fit has
            // zero width, clarabel finds no interior point and reports it infeasible, so that
            // the simulator gives its clearance; these steps would find the zero-width twist
            // exactly and wedge the part.
            if active.len() > 6 {
                return None;
            }
            let (u, multipliers) = self.least_energy_on(&active, free, epsilon)?;
            let pulling: Vec<usize> = (0..active.len())
                .filter(|&i| multipliers[i] < -MULTIPLIER_SLACK)
                .collect();
            if !pulling.is_empty() {
                // Release the row pulling hardest; the next step re-checks the rest.
                let worst = pulling
                    .into_iter()
                    .min_by(|&i, &j| multipliers[i].total_cmp(&multipliers[j]))?;
                active.remove(worst);
                continue;
            }
            let still_violated = violated(&u);
            if still_violated.is_empty() {
                let finite = u.iter().all(|x| x.is_finite());
                let within_bounds = !bounded
                    || u.iter()
                        .zip(free)
                        .all(|(x, f)| x.abs() <= f.abs() + STEP_MARGIN);
                return (finite && within_bounds).then_some(u);
            }
            for i in still_violated {
                if !active.contains(&i) {
                    active.push(i);
                }
            }
        }
        None
    }

    /// The least-energy twist holding rows `active` at `−ε`, and their multipliers; `None` if
    /// the rows contradict each other. In the spring's metric (u = free + K^-½ w, B = A K^-½)
    /// it is w = B⁺ r with r = −gap − ε − A free, and λ = (B⁺)ᵀ B⁺ r; a face on a face gives
    /// dependent rows, hence the pseudo-inverse.
    fn least_energy_on(
        &self,
        active: &[usize],
        free: &[f64; 6],
        epsilon: f64,
    ) -> Option<([f64; 6], Vec<f64>)> {
        if active.is_empty() {
            return Some((*free, Vec::new()));
        }
        let rows: Vec<&Row> = active.iter().map(|&i| &self.rows[i]).collect();
        let scale = self.stiffness().map(|k| k.sqrt().recip());
        let b = na::DMatrix::from_fn(rows.len(), 6, |i, k| rows[i].a[k] * scale[k]);
        let r = na::DVector::from_fn(rows.len(), |i, _| {
            -rows[i].gap - epsilon - dot6(&rows[i].a, free)
        });
        let svd = b.try_svd(true, true, f64::EPSILON, 200)?;
        let pseudo_inverse = svd.pseudo_inverse(SINGULAR_VALUE_CUTOFF).ok()?;
        let w = &pseudo_inverse * &r;
        let multipliers = (pseudo_inverse.transpose() * &w).as_slice().to_vec();
        let mut u = *free;
        for k in 0..6 {
            u[k] += scale[k] * w[k];
        }
        let consistent = rows
            .iter()
            .all(|r| (r.gap + dot6(&r.a, &u) + epsilon).abs() <= ROW_SLACK);
        consistent.then_some((u, multipliers))
    }

    /// One tick: hand, then object, then the contact count.
    fn tick(&mut self, command: &HybridCommand) -> Result<(), ArmError> {
        self.move_hand(command);
        self.constraints();
        let u = self.solve()?;
        let translation = Vector::new(u[0], u[1], u[2]);
        let rotation = Vector::new(u[3], u[4], u[5]) / ROTATION_SCALE;
        self.object = Pose::from_parts(
            na::Translation3::from(self.object.translation.vector + translation),
            na::UnitQuaternion::from_scaled_axis(rotation) * self.object.rotation,
        );
        let touching = self.settings.penetration_allowance + 0.02;
        self.contacts = self
            .rows
            .iter()
            .filter(|r| r.gap + dot6(&r.a, &u) <= touching)
            .count();
        self.time += self.settings.period;
        Ok(())
    }
}

fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl Arm for SimArm {
    fn period(&self) -> f64 {
        self.settings.period
    }

    fn measure(&mut self) -> Result<Measurement, ArmError> {
        Ok(self.measurement())
    }

    fn command(&mut self, command: &HybridCommand) -> Result<Measurement, ArmError> {
        self.stopped = false;
        self.tick(command)?;
        Ok(self.measurement())
    }

    fn stop(&mut self) -> Result<(), ArmError> {
        self.stopped = true;
        Ok(())
    }

    fn is_stopped(&self) -> bool {
        self.stopped
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::shapes;

    fn box_over_floor(height: f64) -> SimArm {
        let held = Polyhedron::from_mesh(&shapes::cuboid([-10.0, -10.0, 0.0], [10.0, 10.0, 10.0]))
            .expect("box");
        let floor = Polyhedron::from_mesh(&shapes::cuboid(
            [-100.0, -100.0, -10.0],
            [100.0, 100.0, 0.0],
        ))
        .expect("floor");
        SimArm::new(
            held,
            floor,
            Pose::translation(0.0, 0.0, height),
            SimSettings::default(),
        )
    }

    fn along(axis: Vector, setpoint: Setpoint) -> HybridCommand {
        let x = na::Unit::new_normalize(axis);
        let other = if x.x.abs() < 0.9 {
            Vector::x()
        } else {
            Vector::y()
        };
        let y = x.cross(&other).normalize();
        let z = x.cross(&y);
        HybridCommand {
            linear_axes: na::Matrix3::from_columns(&[x.into_inner(), y, z]),
            linear: [setpoint, Setpoint::Velocity(0.0), Setpoint::Velocity(0.0)],
            ..HybridCommand::hold()
        }
    }

    /// The box resting tilted on the table, the hand displaced from it by `hand` (mm, rad).
    fn tilted_box_with_hand_offset(tilt: [f64; 2], hand: [f64; 6]) -> SimArm {
        let mut arm = box_over_floor(0.0);
        let rotation = na::UnitQuaternion::from_scaled_axis(Vector::new(tilt[0], tilt[1], 0.0));
        arm.object = Pose::from_parts(na::Translation3::new(0.0, 0.0, 0.2), rotation);
        arm.hand = Pose::from_parts(
            na::Translation3::new(hand[0], hand[1], 0.2 + hand[2]),
            na::UnitQuaternion::from_scaled_axis(Vector::new(hand[3], hand[4], hand[5])) * rotation,
        );
        arm.constraints();
        arm
    }

    #[test]
    fn pressing_down_takes_the_active_set_shortcut_to_clarabels_optimum() {
        let arm = tilted_box_with_hand_offset([0.0, 0.0], [0.5, -0.3, -2.0, 0.0, 0.0, 0.0]);
        let free = arm.free_twist();
        let shortcut = arm.solve_active_set(&free, 0.0, true).expect("shortcut");
        let qp = arm
            .solve_qp(&free, 0.0, true)
            .expect("solves")
            .expect("feasible");
        for k in 0..6 {
            assert!((shortcut[k] - qp[k]).abs() < 1e-5, "{shortcut:?} vs {qp:?}");
        }
        // The box comes down onto the table and slides with the hand.
        assert!((shortcut[2] + 0.2).abs() < 1e-9 && (shortcut[0] - 0.5).abs() < 1e-9);
    }

    proptest::proptest! {
        #[test]
        fn the_active_set_shortcut_answers_only_with_clarabels_optimum(
            tilt in proptest::array::uniform2(-0.1f64..0.1),
            shift in proptest::array::uniform3(-3.0f64..3.0),
            turn in proptest::array::uniform3(-0.1f64..0.1),
            epsilon in proptest::sample::select(vec![0.0, 0.05]),
            bounded: bool,
        ) {
            let hand = [shift[0], shift[1], shift[2], turn[0], turn[1], turn[2]];
            let arm = tilted_box_with_hand_offset(tilt, hand);
            let free = arm.free_twist();
            if let Some(shortcut) = arm.solve_active_set(&free, epsilon, bounded) {
                let qp = arm.solve_qp(&free, epsilon, bounded).expect("solves");
                let qp = qp.expect("the shortcut's twist is feasible, so is the QP");
                // Feasible, and no more spring energy than clarabel's answer (which is exact
                // to its control accuracy only): the minimum.
                let stiffness = arm.stiffness();
                let energy = |u: &[f64; 6]| -> f64 {
                    (0..6).map(|k| 0.5 * stiffness[k] * (u[k] - free[k]).powi(2)).sum()
                };
                for r in &arm.rows {
                    proptest::prop_assert!(r.gap + dot6(&r.a, &shortcut) >= -epsilon - 1e-9);
                }
                proptest::prop_assert!(
                    energy(&shortcut) <= energy(&qp) + 1e-6,
                    "{:?} vs {:?}", shortcut, qp
                );
                for k in 0..6 {
                    proptest::prop_assert!(
                        (shortcut[k] - qp[k]).abs() < 1e-3,
                        "{:?} vs {:?}", shortcut, qp
                    );
                }
            }
        }
    }

    #[test]
    fn free_motion_follows_the_hand() {
        let mut arm = box_over_floor(50.0);
        let command = along(Vector::new(1.0, 2.0, 0.0), Setpoint::Velocity(10.0));
        let mut last = arm.measure().expect("measure");
        for _ in 0..1000 {
            last = arm.command(&command).expect("tick");
        }
        let expected = Vector::new(1.0, 2.0, 0.0).normalize() * 10.0;
        let moved = last.pose.translation.vector - Vector::new(0.0, 0.0, 50.0);
        assert!((moved - expected).norm() < 1e-9, "moved {moved}");
        assert!(last.wrench.force.norm() < 1e-9);
        assert_eq!(last.contacts, Some(0));
        assert!((arm.hand().translation.vector - arm.object().translation.vector).norm() < 1e-12);
    }

    #[test]
    fn pushing_on_a_table_stops_at_the_table_with_the_push_as_force() {
        let mut arm = box_over_floor(2.0);
        let down = Vector::new(0.0, 0.0, -1.0);
        let command = along(down, Setpoint::Force(5.0));
        let mut last = arm.measure().expect("measure");
        for _ in 0..2000 {
            last = arm.command(&command).expect("tick");
        }
        let z = last.pose.translation.z;
        assert!(z.abs() <= 1e-6, "the box rests on the table: z = {z}");
        // The contact force on the box is the push, upwards.
        let force = last.wrench.force;
        assert!((force.z - 5.0).abs() < 1e-3, "force {force}");
        assert!(force.xy().norm() < 1e-6);
        assert!(last.wrench.torque.norm() < 1e-6);
        assert_eq!(last.contacts, Some(4));
        // The hand went on below the box to load the spring: 5 N / 2 N/mm = 2.5 mm.
        assert!((arm.hand().translation.z - (z - 2.5)).abs() < 1e-3);
    }

    #[test]
    fn a_velocity_push_into_the_table_loads_the_spring() {
        let mut arm = box_over_floor(1.0);
        let command = along(Vector::new(0.0, 0.0, -1.0), Setpoint::Velocity(10.0));
        let mut last = arm.measure().expect("measure");
        for _ in 0..300 {
            last = arm.command(&command).expect("tick");
        }
        // 3 mm of hand travel, 1 mm to the table: 2 mm of spring, 4 N.
        assert!(
            (last.wrench.force.z - 4.0).abs() < 0.15,
            "{}",
            last.wrench.force
        );
        assert!(last.pose.translation.z > -0.06);
    }
}

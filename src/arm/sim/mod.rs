//! The simulated arm: quasi-static and deterministic.
//!
//! The hand holds the object through a 6-D spring (a compliant wrist) of stiffness
//! `K = diag(k_t, k_t, k_t, k_r, k_r, k_r)`, by default `k_t` = 2 N/mm and `k_r` = 2 N·m/rad,
//! acting between the hand frame and the held object's frame (the grasp is the object's origin).
//! Each tick (1 ms by default):
//! 1. the hand moves by the commanded twist: velocity axes integrate their set-point, force axes
//!    follow an admittance law `v = gain · (F − push)` (capped at `max_force_speed`), where
//!    `push` is the spring force along the axis, so that the spring force tracks the set-point;
//! 2. the object takes the twist of least spring energy that its contacts allow ([`step`]):
//!    non-penetration of every contact candidate within `contact_range` (for a singular group
//!    the alternative that would separate most), and with a Coulomb coefficient its friction
//!    cones, so that contacts stick or slip as Coulomb's law has them;
//! 3. the measured wrench is the contact wrench on the object, `−K (hand − object)`: in
//!    quasi-static equilibrium the sum of the contact forces, friction included.
//!
//! The step is first solved with `ε = 0`; only when that is infeasible is it solved again with
//! `ε` = `penetration_allowance` (0.05 mm by default), the simulator's clearance: the slots of
//! the real recording and of the t-slot example have zero clearance, where exact linearised
//! contacts on both walls become infeasible at the first rounding error. (Letting every contact
//! rest ε deep instead makes a sliding corner catch on the edge of a face at the same height.)
//! Approach speeds are at most tens of mm/s, i.e. hundredths of a millimetre per tick against a
//! candidate range of millimetres, so a contact cannot be tunnelled through.
//!
//! The simulator's world (which parts, how far they are off their models, the friction) is
//! [`super::world::World`].

mod step;
mod warm;

use super::world::World;
use super::{Accuracy, Arm, ArmError, HybridCommand, Measurement, Setpoint, Wrench};
use crate::contact::{self, ContactSettings};
use crate::geom::{na, Polyhedron, Pose, Vector};
use step::{dot6, Row, Step, ROTATION_SCALE};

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
    /// The Coulomb coefficient between the held object and the environment.
    pub friction: f64,
}

impl SimSettings {
    /// How exactly the simulator measures: its contacts may rest up to the penetration
    /// allowance deep, and its pose and wrench are otherwise exact.
    pub fn accuracy(&self) -> Accuracy {
        Accuracy {
            position: self.penetration_allowance,
            angle: 0.0,
            force: 0.0,
        }
    }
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
            friction: 0.0,
        }
    }
}

/// The simulated arm holding the object against a fixed environment.
#[derive(Debug, Clone)]
pub struct SimArm {
    held: Polyhedron,
    environment: Polyhedron,
    settings: SimSettings,
    detection: ContactSettings,
    /// The environment's part of detection, worked out once: detection runs every tick.
    environment_geometry: contact::EnvironmentGeometry,
    hand: Pose,
    object: Pose,
    time: f64,
    contacts: usize,
    stopped: bool,
    rows: Vec<Row>,
    /// Ticks whose contacts needed the penetration allowance (a zero-clearance fit).
    allowance_ticks: usize,
    /// Ticks whose step clarabel solved (the shortcut did not answer).
    clarabel_ticks: usize,
    /// The contact modes of the last tick's step, the next one's first guess.
    modes: Vec<warm::Mode>,
    /// Ticks whose overlapping contacts were resolved without friction.
    frictionless_ticks: usize,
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
            penetration_tolerance: settings.contact_range,
            boundary_tolerance: settings.penetration_allowance.max(1e-3),
            angle_tolerance: 3f64.to_radians(),
        };
        SimArm {
            environment_geometry: contact::EnvironmentGeometry::new(&environment, &detection),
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
            clarabel_ticks: 0,
            modes: Vec::new(),
            frictionless_ticks: 0,
        }
    }

    /// An arm in `world` (its parts and friction, which override `settings.friction`) holding
    /// the held part at `start`, spring at rest.
    pub fn in_world(world: &World, start: Pose, settings: SimSettings) -> SimArm {
        SimArm::new(
            world.held.clone(),
            world.environment.clone(),
            start,
            SimSettings {
                friction: world.friction,
                ..settings
            },
        )
    }

    pub fn settings(&self) -> &SimSettings {
        &self.settings
    }

    /// How many ticks so far needed the penetration allowance: the clearance the simulator
    /// gave a zero-clearance fit (reported with a run's results).
    pub fn allowance_ticks(&self) -> usize {
        self.allowance_ticks
    }

    /// How many ticks so far resolved overlapping contacts without friction.
    pub fn frictionless_ticks(&self) -> usize {
        self.frictionless_ticks
    }

    /// How many ticks so far clarabel solved (the rest took the step's shortcut).
    pub fn clarabel_ticks(&self) -> usize {
        self.clarabel_ticks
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
        let set = contact::detect_prepared(
            &self.held,
            &self.environment,
            &self.environment_geometry,
            &self.object,
            &self.detection,
        );
        let origin = self.object.translation.vector;
        // The rate at which the contact point moves along `d` per unit twist (rotation scaled).
        let along = |point: &crate::geom::Point, d: &Vector| {
            let moment = (point.coords - origin).cross(d) / ROTATION_SCALE;
            [d.x, d.y, d.z, moment.x, moment.y, moment.z]
        };
        let row = |c: &contact::Contact| {
            let n = c.normal.into_inner();
            let t1 = crate::geom::any_perpendicular(&n);
            let t2 = n.cross(&t1);
            Row {
                a: along(&c.point, &n),
                tangents: [along(&c.point, &t1), along(&c.point, &t2)],
                gap: c.gap,
            }
        };
        let free = self.free_twist();
        let predicted = |r: &Row| r.gap + dot6(&r.a, &free);
        // A vertex inside a convex edge (a peg's corner down in a zero-clearance slot, within the
        // boundary tolerance of the tower top beside it) leaves the solid through its shallowest
        // face: a contact of a vertex that another of its contacts holds within the allowance,
        // and that is deeper than the allowance, is none.
        let allowance = self.settings.penetration_allowance;
        let vertex = |c: &contact::Contact| match (c.held_feature, c.env_feature) {
            (contact::Feature::Vertex(v), contact::Feature::Face(_)) => Some((true, v)),
            (contact::Feature::Face(_), contact::Feature::Vertex(v)) => Some((false, v)),
            _ => None,
        };
        let held_within: Vec<_> = set
            .regular()
            .filter(|c| c.gap >= -allowance)
            .filter_map(vertex)
            .collect();
        let real = |c: &&contact::Contact| {
            c.gap >= -allowance || vertex(c).is_none_or(|v| !held_within.contains(&v))
        };
        self.rows.extend(set.regular().filter(real).map(row));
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

    /// This tick's contact step.
    fn step(&self) -> Step<'_> {
        Step {
            rows: &self.rows,
            stiffness: self.stiffness(),
            free: self.free_twist(),
            friction: self.settings.friction,
        }
    }

    /// The object's twist (origin velocity, scaled rotation) for this tick: contacts held at
    /// zero gap, or, when that is infeasible (a zero-clearance fit), within the allowance. When
    /// even that is infeasible with friction (contacts that overlap beyond the allowance, as
    /// linearisation can leave them in a wedge), the tick resolves the overlap without friction:
    /// friction cannot hold a part inside another.
    fn solve(&mut self) -> Result<[f64; 6], ArmError> {
        let allowance = self.settings.penetration_allowance;
        let stages = [(0.0, true), (allowance, true), (allowance, false)];
        let frictions = [self.settings.friction, 0.0];
        let frictions = &frictions[..if self.settings.friction > 0.0 { 2 } else { 1 }];
        for &friction in frictions {
            // Bounded steps first; a contact that needs a larger push to resolve gets it
            // unbounded.
            for (epsilon, bounded) in stages {
                let step = Step {
                    friction,
                    ..self.step()
                };
                match step.solve(epsilon, bounded, &self.modes) {
                    Ok(Some(solved)) => {
                        let (u, by_clarabel) = (solved.twist, solved.by_clarabel);
                        self.modes = solved.modes;
                        self.allowance_ticks += usize::from(epsilon > 0.0);
                        self.clarabel_ticks += usize::from(by_clarabel);
                        self.frictionless_ticks += usize::from(friction != self.settings.friction);
                        return Ok(u);
                    }
                    Ok(None) => {}
                    // A bounded attempt that does not converge falls back to the unbounded one.
                    Err(_) if bounded => {}
                    Err(error) => return Err(error),
                }
            }
        }
        Err(ArmError::Solver {
            status: format!(
                "PrimalInfeasible: the {} contact constraints leave the object no pose (it is wedged deeper than the allowance)",
                self.rows.len()
            ),
        })
    }

    /// The step's diagonal: the spring's stiffness per twist component (rotation scaled).
    fn stiffness(&self) -> [f64; 6] {
        let kt = self.settings.translational_stiffness;
        // N·m/rad → N·mm per (scaled) mm.
        let kr = self.settings.rotational_stiffness * 1e3 / (ROTATION_SCALE * ROTATION_SCALE);
        [kt, kt, kt, kr, kr, kr]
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

    fn accuracy(&self) -> Accuracy {
        self.settings.accuracy()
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
        let step = arm.step();
        let (shortcut, _) = step.active_set(0.0, true).expect("shortcut");
        let qp = step
            .clarabel(0.0, true)
            .expect("solves")
            .expect("feasible")
            .twist;
        for k in 0..6 {
            assert!((shortcut[k] - qp[k]).abs() < 1e-5, "{shortcut:?} vs {qp:?}");
        }
        // The box comes down onto the table and slides with the hand.
        assert!((shortcut[2] + 0.2).abs() < 1e-9 && (shortcut[0] - 0.5).abs() < 1e-9);
    }

    proptest::proptest! {
        #[test]
        fn the_steps_guesses_answer_only_with_clarabels_optimum(
            tilt in proptest::array::uniform2(-0.1f64..0.1),
            shift in proptest::array::uniform3(-3.0f64..3.0),
            turn in proptest::array::uniform3(-0.1f64..0.1),
            nudge in proptest::array::uniform3(-0.05f64..0.05),
            epsilon in proptest::sample::select(vec![0.0, 0.05]),
            friction in proptest::sample::select(vec![0.0, 0.3, 0.6]),
            bounded: bool,
        ) {
            // Last tick: the shortcut, and clarabel's modes, at one hand offset; this tick: the
            // hand a little further, from those modes.
            let hand = [shift[0], shift[1], shift[2], turn[0], turn[1], turn[2]];
            let mut arm = tilted_box_with_hand_offset(tilt, hand);
            arm.settings.friction = friction;
            let step = arm.step();
            if let Some(shortcut) = step.shortcut(epsilon, bounded) {
                assert_clarabels_minimum(&arm, &shortcut, epsilon, bounded, 1e-9)?;
            }
            let Some(last) = step.clarabel(epsilon, bounded).expect("solves") else {
                return Ok(());
            };
            let guess = step.modes_at(&last.twist, epsilon, Some(&last.multipliers));
            let moved = std::array::from_fn(|k| hand[k] + if k < 3 { nudge[k] } else { 0.0 });
            let mut arm = tilted_box_with_hand_offset(tilt, moved);
            arm.settings.friction = friction;
            let step = arm.step();
            if let Some((warm, _)) = step.solve_from_modes(&guess, epsilon, bounded) {
                // Held to clarabel's own tolerance, not the shortcut's.
                assert_clarabels_minimum(&arm, &warm, epsilon, bounded, 1e-7)?;
            }
        }
    }

    /// `u` is feasible (every cone held to `slack`) and has no more spring energy than
    /// clarabel's answer (which is exact to its control accuracy only): the minimum.
    fn assert_clarabels_minimum(
        arm: &SimArm,
        u: &[f64; 6],
        epsilon: f64,
        bounded: bool,
        slack: f64,
    ) -> Result<(), proptest::test_runner::TestCaseError> {
        let qp = arm
            .step()
            .clarabel(epsilon, bounded)
            .expect("solves")
            .expect("the twist is feasible, so is the problem")
            .twist;
        let (free, stiffness, friction) =
            (arm.free_twist(), arm.stiffness(), arm.settings.friction);
        let energy = |u: &[f64; 6]| -> f64 {
            (0..6)
                .map(|k| 0.5 * stiffness[k] * (u[k] - free[k]).powi(2))
                .sum()
        };
        for r in &arm.rows {
            let [s, t] = r.slip(u);
            let slip = s.hypot(t);
            proptest::prop_assert!(r.gap + dot6(&r.a, u) + epsilon >= friction * slip - slack);
        }
        proptest::prop_assert!(energy(u) <= energy(&qp) + 1e-6, "{:?} vs {:?}", u, qp);
        for k in 0..6 {
            proptest::prop_assert!((u[k] - qp[k]).abs() < 1e-3, "{:?} vs {:?}", u, qp);
        }
        Ok(())
    }

    #[test]
    fn sliding_on_the_table_with_friction_takes_the_last_ticks_modes_not_clarabel() {
        let mut arm = box_over_floor(0.0);
        arm.settings.friction = 0.3;
        // Pressed down 5 N while the hand drags it along x at 10 mm/s: every contact slips.
        let command = HybridCommand {
            linear: [
                Setpoint::Velocity(10.0),
                Setpoint::Velocity(0.0),
                Setpoint::Force(5.0),
            ],
            linear_axes: na::Matrix3::from_columns(&[Vector::x(), Vector::y(), -Vector::z()]),
            ..HybridCommand::hold()
        };
        let start = arm.clarabel_ticks();
        let mut last = arm.measure().expect("measure");
        for _ in 0..2000 {
            last = arm.command(&command).expect("tick");
        }
        assert!(last.pose.translation.vector.x > 10.0, "{:?}", last.pose);
        // Sliding, friction is μ times the press (the spring lags the hand to pull it along).
        assert!(
            (last.wrench.force.z - 5.0).abs() < 0.05,
            "{:?}",
            last.wrench
        );
        assert!(
            (last.wrench.force.x + 1.5).abs() < 0.05,
            "{:?}",
            last.wrench
        );
        assert!(
            arm.clarabel_ticks() - start <= 5,
            "{} of 2000 ticks went to clarabel",
            arm.clarabel_ticks() - start
        );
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

#[cfg(test)]
mod friction_tests {
    use super::*;
    use crate::geom::shapes;

    /// Presses the held part at `start` straight down (−z) with `force` N for `seconds`,
    /// compliant across (like a weight, the push keeps its direction wherever the part goes) and
    /// holding its orientation; the last measurement.
    fn pressed_down(
        held: Polyhedron,
        environment: Polyhedron,
        start: Pose,
        friction: f64,
        force: f64,
        seconds: f64,
    ) -> Measurement {
        let settings = SimSettings {
            friction,
            ..SimSettings::default()
        };
        let mut arm = SimArm::new(held, environment, start, settings);
        let down = HybridCommand {
            linear: [
                Setpoint::Force(0.0),
                Setpoint::Force(0.0),
                Setpoint::Force(force),
            ],
            linear_axes: na::Matrix3::from_columns(&[Vector::x(), Vector::y(), -Vector::z()]),
            origin: crate::geom::Point::from(start.translation.vector),
            ..HybridCommand::hold()
        };
        let mut last = arm.measure().expect("measure");
        for _ in 0..(seconds / settings.period).round() as usize {
            last = arm.command(&down).expect("tick");
        }
        last
    }

    /// A 20 mm box resting on a plane tilted by `incline` (rad, about y), pressed straight down
    /// (as gravity would) with `force` N for `seconds`; returns how far it slid down the slope
    /// (mm) and the measured wrench at the end.
    fn block_on_incline(incline: f64, friction: f64, force: f64, seconds: f64) -> (f64, Wrench) {
        let tilt = na::UnitQuaternion::from_scaled_axis(Vector::new(0.0, incline, 0.0));
        let held = Polyhedron::from_mesh(&shapes::cuboid([-10.0, -10.0, 0.0], [10.0, 10.0, 20.0]))
            .expect("box");
        let mut plane = shapes::cuboid([-200.0, -200.0, -20.0], [200.0, 200.0, 0.0]);
        for v in &mut plane.vertices {
            *v = tilt * *v;
        }
        let plane = Polyhedron::from_mesh(&plane).expect("plane");
        let start = Pose::from_parts(na::Translation3::identity(), tilt);
        let last = pressed_down(held, plane, start, friction, force, seconds);
        let downhill = tilt * Vector::x();
        (last.pose.translation.vector.dot(&downhill), last.wrench)
    }

    #[test]
    fn a_block_on_an_incline_sticks_below_the_friction_angle_and_slides_above() {
        for friction in [0.3f64, 0.6] {
            let angle = friction.atan();
            // Pressed down by 5 N, at 0.8 and 1.2 times the friction angle. (The plane is tilted
            // about y so that its downhill direction is +x turned by the incline.)
            let (stuck, wrench) = block_on_incline(-0.8 * angle, friction, 5.0, 2.0);
            assert!(
                stuck.abs() < 1e-6,
                "μ {friction}: slid {stuck} mm below the angle"
            );
            // The contact force balances the push: 5 N up, nothing more.
            assert!((wrench.force.z - 5.0).abs() < 0.05, "{:?}", wrench.force);
            let (slid, wrench) = block_on_incline(-1.2 * angle, friction, 5.0, 2.0);
            assert!(
                slid.abs() > 5.0,
                "μ {friction}: slid only {slid} mm above the angle"
            );
            // Sliding, the tangential force is μ times the normal one.
            let normal = na::UnitQuaternion::from_scaled_axis(Vector::new(0.0, -1.2 * angle, 0.0))
                * Vector::z();
            let f_n = wrench.force.dot(&normal);
            let f_t = (wrench.force - normal * f_n).norm();
            assert!(
                (f_t / f_n - friction).abs() < 0.01 * friction,
                "μ {friction}: tangential/normal = {}",
                f_t / f_n
            );
        }
    }

    /// A 20 mm square peg tilted by `tilt` (rad) in a 20.2 mm slot: its bottom corner on one wall,
    /// its side on the other wall's rim (the classic two-point contact). Pressed down with 10 N
    /// at its top, the wrist holding its orientation, for a second: how far it went in (mm) and
    /// the contact force.
    fn tilted_peg_pressed_into_a_slot(tilt: f64, friction: f64) -> (f64, f64) {
        // Held at its top, as a gripper holds a peg.
        let held = Polyhedron::from_mesh(&shapes::cuboid([-10.0, -10.0, -60.0], [10.0, 10.0, 0.0]))
            .expect("peg");
        let slot = Polyhedron::from_mesh(&shapes::rectilinear(
            &[-40.0, -10.1, 10.1, 40.0],
            &[-20.0, 20.0],
            &[-60.0, -50.0, 0.0],
            |i, _, k| !(i == 1 && k == 1),
        ))
        .expect("slot");
        // The peg leans towards +x: its bottom corner at x = -10 swings onto the left wall, and
        // its right face, 20 mm from that corner, rests on the right rim: that fixes the depth.
        let depth = (20.2 * tilt.cos() - 20.0) / tilt.sin();
        let rotation = na::UnitQuaternion::from_scaled_axis(Vector::new(0.0, tilt, 0.0));
        let corner = rotation * Vector::new(-10.0, 0.0, -60.0);
        let origin = Vector::new(-10.1, 0.0, -depth) - corner;
        let start = Pose::from_parts(na::Translation3::from(origin), rotation);
        let last = pressed_down(held, slot, start, friction, 10.0, 1.0);
        (origin.z - last.pose.translation.z, last.wrench.force.norm())
    }

    #[test]
    fn a_peg_tilted_in_a_tight_slot_wedges_with_enough_friction() {
        // 3° of tilt, 3.3 mm deep: the short contact length of a wedge.
        let tilt = 3f64.to_radians();
        let (went_in, force) = tilted_peg_pressed_into_a_slot(tilt, 0.6);
        assert!(went_in.abs() < 0.05, "wedged, yet it went {went_in} mm in");
        assert!(force > 9.9, "the wedge holds the full push: {force} N");
        let (went_in, _) = tilted_peg_pressed_into_a_slot(tilt, 0.0);
        assert!(
            went_in > 10.0,
            "without friction it turns upright and goes in: {went_in} mm"
        );
    }

    #[test]
    fn a_peg_in_a_zero_clearance_slot_is_not_held_up_by_the_rim_its_corners_are_beside() {
        // The t-slot example's T-peg, its stem's corners 0.07 mm down in the block's slot and
        // within the boundary tolerance of the towers' tops beside it: they touch the slot's
        // walls, not the tops, and a screw motion along the slot takes it in. (This start alone
        // goes in without the deep-vertex rule too; the jam that rule removed needed the t-slot
        // demo's whole history, which `tests/cli.rs`'s demo test runs.)
        let model = |name: &str| {
            let path = format!("{}/examples/t-slot/{name}.obj", env!("CARGO_MANIFEST_DIR"));
            let mesh = crate::geom::import::load_mesh(std::path::Path::new(&path)).expect(name);
            Polyhedron::from_mesh(&mesh).expect(name)
        };
        let rotation = na::UnitQuaternion::from_scaled_axis(Vector::new(-0.004, 0.0, 0.0));
        let start = Pose::from_parts(na::Translation3::new(0.0, 69.93, -0.28), rotation);
        let mut arm = SimArm::new(model("peg"), model("block"), start, SimSettings::default());
        let along = Vector::new(0.0, -1.0, 0.0162).normalize();
        let mut command = HybridCommand {
            linear_axes: na::Matrix3::from_columns(&[
                along,
                Vector::x(),
                along.cross(&Vector::x()),
            ]),
            linear: [
                Setpoint::Velocity(10.0),
                Setpoint::Velocity(0.0),
                Setpoint::Velocity(0.0),
            ],
            angular: [
                Setpoint::Velocity(-2e-4),
                Setpoint::Velocity(0.0),
                Setpoint::Velocity(0.0),
            ],
            ..HybridCommand::hold()
        };
        let mut last = arm.measure().expect("measure");
        for tick in 0..1000 {
            command.origin =
                crate::geom::Point::from(start.translation.vector + along * 0.01 * tick as f64);
            last = arm.command(&command).expect("tick");
        }
        let went_in = start.translation.y - last.pose.translation.y;
        assert!(went_in > 9.0, "it went only {went_in} mm in");
    }

    #[test]
    fn without_friction_a_block_slides_down_any_incline() {
        let (slid, _) = block_on_incline(-0.05, 0.0, 5.0, 1.0);
        assert!(slid.abs() > 5.0, "slid {slid}");
    }
}

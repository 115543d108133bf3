//! Running one `motion` primitive: its task frame and set-points ([`Plan`]), one hybrid command
//! per control period, and everything that ends it — the task's guards, its `until`, its
//! position set-points, the timeout, and the watches on what any arm measures ([`Watch`]):
//!
//! - a slide's contact *gives way* (a point it pressed on moves into the press): it has reached
//!   the end of its support;
//! - a turning press's contact is *lost* (the force along the press stays below its `release`
//!   for a while);
//! - a motion *stalls* (the object no longer follows the command): a turn that makes contact
//!   has made it; anything else with a high force is jammed;
//! - a motion towards a target state *overshoots* it (passes its declared pose by a margin).
//!
//! A motion that moves along the contacts of the state it starts from without pressing into
//! them (a `make_contact` along a surface) keeps them with a light force instead of holding
//! still across them, so that friction along the motion stays small.

use std::collections::VecDeque;

use super::bind::{Angular, BoundMotion, Cond, Linear, Sample};
use super::execution::Interpreter;
use super::load::ExecError;
use super::report::TraceRow;
use super::settings::ExecSettings;
use crate::arm::{HybridCommand, Measurement, Setpoint};
use crate::contact;
use crate::geom::{na, Point, Pose, Vector};

/// Seconds: a part steered across its motion closes its distance to the goal at this rate (the
/// error over this time, at most the motion's speed).
const STEER_TIME: f64 = 0.1;

/// A part moving faster than this many times its motion's speed is springing towards the hand.
const SPRINGING_FACTOR: f64 = 2.0;

/// Why a primitive sequence stopped early: a guard, an `abort`, or the timeout. An interrupt is
/// never absorbed by recovery: it fails the statement.
#[derive(Debug, Clone)]
pub(super) enum Interrupt {
    Guard(usize),
    Abort(String),
    Timeout(f64),
}

/// A motion that stalled with a high contact force.
#[derive(Debug, Clone, Copy)]
pub(super) struct Jam {
    /// N: the contact force when it stalled.
    pub force: f64,
    /// Where the object stalled.
    pub pose: Pose,
    /// mm the hand had travelled when it stalled.
    pub travelled: f64,
    /// rad the hand had turned when it stalled.
    pub turned: f64,
    /// The direction the motion was going (a unit vector; zero for a pure turn).
    pub direction: Vector,
}

/// How a motion ended.
#[derive(Debug, Clone)]
pub(super) enum MotionEnd {
    /// Its `until` held, its position set-points were reached, or a turn stalled against the
    /// contact it was to make.
    Done,
    /// A slide's pressed contact gave way: it reached the end of its support, at `supported`
    /// (the last pose whose pressed points had not sunk), and has dropped off it since.
    GaveWay {
        supported: Pose,
    },
    /// A turning press lost its contact (why, in words).
    Lost(String),
    /// It passed its target's declared pose (by how much, in words).
    Overshot(String),
    Jammed(Jam),
    Interrupted(Interrupt),
}

/// What a motion knows of its statement.
#[derive(Debug, Clone, Default)]
pub(super) struct Context {
    /// The target state: its name, its declared pose, and whether it is singular (a
    /// configuration a turn ends at, rather than a region it turns within).
    pub target: Option<Target>,
    /// The start state's contacts at its declared pose (environment frame), and that pose.
    pub source: Option<(Vec<contact::Contact>, Pose)>,
}

/// A statement's target state, as its motions see it.
#[derive(Debug, Clone)]
pub(super) struct Target {
    pub name: String,
    pub pose: Pose,
    pub singular: bool,
    /// Whether it has contacts: a free target's declared position says nothing about where a
    /// motion should end.
    pub touching: bool,
}

/// A motion's task frame and set-points; position set-points as total travel.
pub(super) struct Plan {
    command: HybridCommand,
    has_linear: bool,
    has_angular: bool,
    linear_speed: f64,
    angular_speed: f64,
    linear_total: Option<f64>,
    angular_total: Option<f64>,
    /// Where the task frame's origin starts; it moves with the translation.
    base: Point,
    linear_dir: Vector,
    /// The unit axis of the rotation, if any.
    angular_axis: Vector,
}

/// An orthonormal basis whose first column is `first` (and second `second`, made orthogonal).
fn basis(first: Vector, second: Option<Vector>) -> na::Matrix3<f64> {
    let x = first.normalize();
    let y = second
        .map(|s| s - x * x.dot(&s))
        .and_then(|s| s.try_normalize(1e-9))
        .unwrap_or_else(|| crate::geom::any_perpendicular(&x));
    na::Matrix3::from_columns(&[x, y, x.cross(&y)])
}

impl Plan {
    pub fn new(motion: &BoundMotion, start: &Pose) -> Plan {
        let mut command = HybridCommand::hold();
        command.precise = motion.precise;
        let mut plan = Plan {
            command,
            has_linear: false,
            has_angular: false,
            linear_speed: 0.0,
            angular_speed: 0.0,
            linear_total: None,
            angular_total: None,
            base: Point::from(start.translation.vector),
            linear_dir: Vector::zeros(),
            angular_axis: Vector::zeros(),
        };
        let linear_dir = match motion.linear {
            Some(Linear::Velocity { dir, speed }) => {
                plan.linear_speed = speed;
                Some(dir)
            }
            Some(Linear::Displace { by, speed }) if by.norm() > 1e-12 => {
                plan.linear_speed = speed;
                plan.linear_total = Some(by.norm());
                Some(by.normalize())
            }
            _ => None,
        };
        match (linear_dir, motion.press) {
            (Some(dir), press) => {
                plan.has_linear = true;
                plan.linear_dir = dir;
                plan.command.linear_axes = basis(dir, press.map(|p| p.0));
                if let Some((_, force)) = press {
                    plan.command.linear[1] = Setpoint::Force(force);
                }
            }
            (None, Some((dir, force))) => {
                let turning = match motion.angular {
                    Some(Angular::Velocity { axis, .. }) => Some(axis),
                    Some(Angular::Turn { rotation, .. }) => rotation.try_normalize(1e-12),
                    None => None,
                };
                // Turning while pressing: the translation across the press, in the plane of the
                // turn, complies (0 N), so that the contacts, not the hand, decide where the
                // turning object goes; along the axis it holds still.
                let across = turning.map(|axis| axis.cross(&dir));
                plan.command.linear_axes = basis(dir, across);
                plan.command.linear[0] = Setpoint::Force(force);
                if across.is_some_and(|a| a.norm() > 1e-9) {
                    plan.command.linear[1] = Setpoint::Force(0.0);
                }
            }
            (None, None) => {}
        }
        let angular = match motion.angular {
            Some(Angular::Velocity {
                axis,
                centre,
                speed,
            }) => Some((axis, centre, speed, None)),
            Some(Angular::Turn {
                rotation,
                centre,
                speed,
            }) if rotation.norm() > 1e-12 => {
                Some((rotation.normalize(), centre, speed, Some(rotation.norm())))
            }
            _ => None,
        };
        if motion.compliance.rotation {
            plan.command.angular = [Setpoint::Force(0.0); 3];
        }
        if motion.compliance.across && plan.has_linear && motion.press.is_some() {
            plan.command.linear[2] = Setpoint::Force(0.0);
        }
        if let Some((axis, centre, speed, total)) = angular {
            plan.has_angular = true;
            plan.angular_axis = axis;
            // A displacement moves the held object's origin; otherwise rotations are about
            // the centre, which translates with the body.
            if plan.linear_total.is_none() || total.is_none() {
                plan.base = centre;
            }
            plan.command.angular_axes = basis(axis, None);
            plan.angular_speed = speed;
            plan.angular_total = total;
        }
        // Position set-points on both blocks finish together (a straight screw motion).
        if let (Some(d), Some(a)) = (plan.linear_total, plan.angular_total) {
            let duration = (d / plan.linear_speed).max(a / plan.angular_speed);
            plan.linear_speed = d / duration;
            plan.angular_speed = a / duration;
        }
        plan
    }
}

/// One period's progress of the object against the command, for the stall watch.
#[derive(Debug, Clone, Copy)]
struct Progress {
    time: f64,
    pose: Pose,
    /// Commanded travel so far (mm) and turn (rad).
    travelled: f64,
    turned: f64,
}

/// A point of the held part that a slide presses onto its support, and that support's plane
/// (environment frame). It has sunk when it is deeper below the plane than it started: a
/// vertex that started lifted off the support (the part tilted on the wrist) and settles onto
/// it has not, and one a part smaller than its model starts below has not either.
#[derive(Debug, Clone, Copy)]
struct PressedPoint {
    /// In the held frame.
    held: Point,
    support: Point,
    /// Out of the support, against the press.
    normal: Vector,
    /// How deep below the plane it starts (at least 0).
    start_depth: f64,
}

impl PressedPoint {
    fn new(held: Point, support: Point, normal: Vector, start: &Pose) -> PressedPoint {
        let mut point = PressedPoint {
            held,
            support,
            normal,
            start_depth: 0.0,
        };
        point.start_depth = point.depth(start).max(0.0);
        point
    }

    /// How far below its support plane it is with the part at `pose`.
    fn depth(&self, pose: &Pose) -> f64 {
        (self.support - pose * self.held).dot(&self.normal)
    }

    fn sunk(&self, pose: &Pose) -> f64 {
        self.depth(pose) - self.start_depth
    }
}

/// The watches of one motion on what the arm measures.
struct Watch {
    settings: ExecSettings,
    /// The press direction (into the contacts) and the points pressed on.
    press: Option<(Vector, Vec<PressedPoint>)>,
    /// The press is a turning one (its contact must not be lost), not a slide's.
    turning_press: bool,
    /// The force along the press below which the contact counts as lost.
    release: f64,
    /// Since when the force along the press has been below `release`.
    below_since: Option<f64>,
    /// How far a turning press's part has risen against the press (held for
    /// `lost_contact_time`), at most, and its recent rises.
    highest: f64,
    rises: VecDeque<(f64, f64)>,
    start: Pose,
    /// The last pose at which a slide's pressed points had sunk less than a fifth of the
    /// give-way distance (at least the arm's position error): where its support ended.
    supported: Pose,
    /// The last `stall_window` of progress.
    window: VecDeque<Progress>,
    /// A turn ends when it stalls against the contact it makes.
    turn_makes_contact: bool,
    /// A translation along the start state's contacts that awaits a contact force (a
    /// `make_contact`'s from a touching state).
    translation_makes_contact: bool,
    /// How far past its target's declared position such a translation is next asked whether it
    /// is in the target state (a contact analysis, once per state tolerance of travel, not
    /// every control period).
    next_past_check: f64,
    target: Option<Target>,
}

impl Watch {
    fn new(
        motion: &BoundMotion,
        start: &Pose,
        context: &Context,
        settings: &ExecSettings,
    ) -> Watch {
        let velocity = matches!(motion.linear, Some(Linear::Velocity { .. }));
        let rotating = matches!(motion.angular, Some(Angular::Velocity { .. }));
        let awaited = motion
            .until
            .as_ref()
            .map_or(Vec::new(), Cond::rising_force_thresholds);
        let press = motion.press.map(|(dir, _)| {
            // The points pressed on: the start state's contacts that the press pushes into, with
            // their support planes; of those, the held part's vertices when there are any (an
            // edge's or a face's contact point slides over the part, and a part that tilts on
            // the support dips where that point was carried); else the turn's centre or the
            // origin, on a plane across the press through where it starts.
            let pushed: Vec<(PressedPoint, bool)> = context
                .source
                .iter()
                .flat_map(|(contacts, pose)| {
                    contacts
                        .iter()
                        .filter(|c| c.normal.dot(&dir) < -1e-6)
                        .map(|c| {
                            let vertex = matches!(c.held_feature, contact::Feature::Vertex(_));
                            let held = pose.inverse_transform_point(&c.point);
                            (PressedPoint::new(held, c.point, *c.normal, start), vertex)
                        })
                        .collect::<Vec<_>>()
                })
                .collect();
            let any_vertex = pushed.iter().any(|(_, vertex)| *vertex);
            let mut points: Vec<PressedPoint> = pushed
                .into_iter()
                .filter(|(_, vertex)| *vertex || !any_vertex)
                .map(|(p, _)| p)
                .collect();
            if points.is_empty() {
                let centre = match motion.angular {
                    Some(Angular::Velocity { centre, .. } | Angular::Turn { centre, .. }) => centre,
                    None => Point::from(start.translation.vector),
                };
                let held = start.inverse_transform_point(&centre);
                points.push(PressedPoint::new(held, centre, -dir, start));
            }
            (dir, points)
        });
        let release = motion
            .until
            .as_ref()
            .and_then(|c| c.falling_force_thresholds().into_iter().reduce(f64::max))
            .unwrap_or_else(|| {
                motion
                    .press
                    .map_or(0.0, |(_, force)| force * settings.lost_contact_fraction)
            });
        Watch {
            settings: *settings,
            press,
            turning_press: motion.press.is_some() && !velocity,
            release,
            below_since: None,
            highest: 0.0,
            rises: VecDeque::new(),
            start: *start,
            supported: *start,
            window: VecDeque::new(),
            turn_makes_contact: rotating && motion.linear.is_none() && !awaited.is_empty(),
            // Only along contacts: a part that slides on past a new contact slides on the old.
            translation_makes_contact: velocity
                && motion.angular.is_none()
                && !awaited.is_empty()
                && context.source.as_ref().is_some_and(|(c, _)| !c.is_empty()),
            next_past_check: 0.0,
            target: context.target.clone(),
        }
    }

    /// The watches' verdict after `measurement`, `elapsed` into the motion.
    fn update(
        &mut self,
        plan: &Plan,
        measurement: &Measurement,
        progress: Progress,
    ) -> Option<MotionEnd> {
        let pose = &measurement.pose;
        if let Some((dir, points)) = &self.press {
            if self.turning_press {
                // A part rolling over an edge rises against the press until it stands on it; it
                // sinks along the press when its support gives way (it drops into the slot it
                // was turned upright over). Both over `lost_contact_time`, so that a tick's
                // jitter neither raises nor sinks it.
                let rise = -(pose.translation.vector - self.start.translation.vector).dot(dir);
                self.rises.push_back((progress.time, rise));
                while self
                    .rises
                    .front()
                    .is_some_and(|(t, _)| progress.time - t > self.settings.lost_contact_time)
                {
                    self.rises.pop_front();
                }
                let (low, high) = self
                    .rises
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), (_, r)| {
                        (l.min(*r), h.max(*r))
                    });
                self.highest = self.highest.max(low);
                if self.highest - high > self.settings.give_way_distance {
                    return Some(MotionEnd::Lost(format!(
                        "it sank {:.1} mm along the press: its support gave way",
                        self.highest - high
                    )));
                }
                // Its points pressed on move with the turn: only the force tells that the
                // contact is gone.
                let pushing = -measurement.wrench.force.dot(dir);
                if pushing < self.release {
                    let since = *self.below_since.get_or_insert(progress.time);
                    if progress.time - since >= self.settings.lost_contact_time {
                        return Some(MotionEnd::Lost(format!(
                            "the force along the press stayed below {:.1} N for {:.1} s (it fell to {pushing:.2} N)",
                            self.release, self.settings.lost_contact_time
                        )));
                    }
                } else {
                    self.below_since = None;
                }
            } else {
                let sunk = Watch::sunk(points, pose);
                if sunk > self.settings.give_way_distance {
                    return Some(MotionEnd::GaveWay {
                        supported: self.supported,
                    });
                }
                if sunk <= self.settings.give_way_distance / 5.0 {
                    self.supported = *pose;
                }
            }
        }
        if let Some(end) = self.overshoot(plan, pose) {
            return Some(end);
        }
        self.stall(plan, measurement, progress)
    }

    /// How far the slide's pressed points have sunk below their supports at `pose` (the deepest).
    fn sunk(points: &[PressedPoint], pose: &Pose) -> f64 {
        points
            .iter()
            .map(|p| p.sunk(pose))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// Where a slide's support ended, if at `pose` its pressed points have sunk past it (its
    /// `until`, the force along the press falling, holds as the part drops off an edge).
    fn dropped_off(&self, pose: &Pose) -> Option<Pose> {
        let (_, points) = self.press.as_ref().filter(|_| !self.turning_press)?;
        (Watch::sunk(points, pose) > self.settings.give_way_distance / 5.0)
            .then_some(self.supported)
    }

    /// Whether a velocity motion has passed its target's declared pose by the margin. A turn
    /// towards a singular target, or one that makes contact, ends where it reaches the
    /// target's orientation: the singular state is a configuration, passed through there, and
    /// a face turned onto a wall is flat on it there (through a compliant wrist the force
    /// rises only slowly).
    fn overshoot(&self, plan: &Plan, pose: &Pose) -> Option<MotionEnd> {
        let target = self.target.as_ref().filter(|t| t.touching)?;
        let name = &target.name;
        if plan.has_linear && plan.linear_total.is_none() {
            let past =
                (pose.translation.vector - target.pose.translation.vector).dot(&plan.linear_dir);
            if past > self.settings.overshoot_distance {
                return Some(MotionEnd::Overshot(format!(
                    "it went {past:.1} mm past `{name}`'s declared position"
                )));
            }
        }
        if plan.has_angular && plan.angular_total.is_none() {
            let remaining = (target.pose.rotation * pose.rotation.inverse())
                .scaled_axis()
                .dot(&plan.angular_axis);
            if (target.singular || self.turn_makes_contact) && !plan.has_linear && remaining <= 0.0
            {
                return Some(MotionEnd::Done);
            }
            if remaining < -self.settings.overshoot_angle {
                return Some(MotionEnd::Overshot(format!(
                    "it turned {:.1}° past `{name}`'s declared orientation",
                    -remaining.to_degrees()
                )));
            }
        }
        None
    }

    /// Whether a translation that makes contact is `margin` past its target's declared
    /// position (and another `margin` past where this last said so) and still moving at least
    /// half its commanded speed: nothing has stopped it, so that if the target state is made
    /// there it will not push back with the threshold force (a peg in a tight hole, pressed
    /// onto the far wall, rights itself and slides on down).
    fn sliding_on_past_target(
        &mut self,
        plan: &Plan,
        margin: f64,
        [before, now]: [&Pose; 2],
        dt: f64,
    ) -> bool {
        let Some(target) = self.target.as_ref().filter(|t| t.touching && !t.singular) else {
            return false;
        };
        if !self.translation_makes_contact || !plan.has_linear || plan.linear_total.is_some() {
            return false;
        }
        let past = (now.translation.vector - target.pose.translation.vector).dot(&plan.linear_dir);
        let moved = (now.translation.vector - before.translation.vector).dot(&plan.linear_dir);
        if past < margin.max(self.next_past_check) || moved < 0.5 * plan.linear_speed * dt {
            return false;
        }
        self.next_past_check = past + margin;
        true
    }

    /// Whether the object stopped following the command over the last window.
    fn stall(
        &mut self,
        plan: &Plan,
        measurement: &Measurement,
        progress: Progress,
    ) -> Option<MotionEnd> {
        self.window.push_back(progress);
        let then = *self.window.front()?;
        if progress.time - then.time < self.settings.stall_window {
            return None;
        }
        self.window.pop_front();
        let settings = &self.settings;
        // A component is held back when it followed little of what was asked over the window
        // and has fallen behind the command by the lag; the motion stalls when one is.
        let mut held_back = false;
        if plan.has_linear {
            let asked = progress.travelled - then.travelled;
            let along = |pose: &Pose| pose.translation.vector.dot(&plan.linear_dir);
            let moved = along(&progress.pose) - along(&then.pose);
            let lag = progress.travelled - (along(&progress.pose) - along(&self.start));
            held_back |=
                asked > 1e-9 && moved < settings.stall_fraction * asked && lag > settings.stall_lag;
        }
        if plan.has_angular {
            let asked = progress.turned - then.turned;
            let about = |from: &Pose, to: &Pose| {
                (to.rotation * from.rotation.inverse())
                    .scaled_axis()
                    .dot(&plan.angular_axis)
            };
            let turned = about(&then.pose, &progress.pose);
            let lag = progress.turned - about(&self.start, &progress.pose);
            held_back |= asked > 1e-12
                && turned < settings.stall_fraction * asked
                && lag > settings.stall_lag_angle;
        }
        if !held_back {
            return None;
        }
        if self.turn_makes_contact {
            return Some(MotionEnd::Done);
        }
        let force = measurement.wrench.force.norm();
        (force > self.settings.jam_force).then_some({
            MotionEnd::Jammed(Jam {
                force,
                pose: measurement.pose,
                travelled: progress.travelled,
                turned: progress.turned,
                direction: plan.linear_dir,
            })
        })
    }
}

/// Bisection steps of [`Interpreter::across_goal`]'s search for the edge of a target's region.
const ACROSS_SEARCH_STEPS: usize = 8;

/// The target a translation that presses (a slide, or a motion keeping its contacts) is steered
/// towards across both its direction and its press: a declared target with contacts, where
/// that axis is not left force-free.
fn steer_target<'a>(motion: &BoundMotion, context: &'a Context) -> Option<&'a Target> {
    let sliding = matches!(motion.linear, Some(Linear::Velocity { .. }))
        && motion.press.is_some()
        && motion.angular.is_none();
    if !sliding || motion.compliance.across {
        return None;
    }
    context.target.as_ref().filter(|target| target.touching)
}

impl Interpreter<'_> {
    /// Runs one motion to its end.
    pub(super) fn motion(
        &mut self,
        motion: &BoundMotion,
        context: &Context,
    ) -> Result<MotionEnd, ExecError> {
        let start = self.arm.measure()?;
        let dt = self.arm.period();
        let motion = self.keeping_contacts(motion, context);
        let plan = Plan::new(&motion, &start.pose);
        // Across a press that no kept contact pushes along, the part is steered into the
        // target's region there (the axis the plan's basis puts third).
        let steer = steer_target(&motion, context).map(|target| {
            let axis = plan.command.linear_axes.column(2).into_owned();
            (axis, self.across_goal(&axis, &start.pose, target))
        });
        // A motion with nothing to do (a zero turn) is done at once.
        if !plan.has_linear && !plan.has_angular && motion.press.is_none() && motion.until.is_none()
        {
            return Ok(MotionEnd::Done);
        }
        let mut watch = Watch::new(&motion, &start.pose, context, &self.settings);
        let needs_contacts = motion.until.as_ref().is_some_and(Cond::needs_contacts)
            || self.guards.iter().any(|g| g.condition.needs_contacts());
        let mut previous = start.pose;
        let mut distance = 0.0;
        let mut angle = 0.0;
        let mut travelled = 0.0;
        let mut turned = 0.0;
        let mut elapsed = 0.0;
        loop {
            if elapsed > self.settings.motion_timeout {
                return Ok(MotionEnd::Interrupted(Interrupt::Timeout(
                    self.settings.motion_timeout,
                )));
            }
            let linear_speed = plan.linear_total.map_or(plan.linear_speed, |total| {
                plan.linear_speed.min((total - travelled).max(0.0) / dt)
            });
            let angular_speed = plan.angular_total.map_or(plan.angular_speed, |total| {
                plan.angular_speed.min((total - turned).max(0.0) / dt)
            });
            travelled += linear_speed * dt;
            turned += angular_speed * dt;
            let mut command = plan.command;
            command.origin = plan.base + plan.linear_dir * (travelled - linear_speed * dt);
            if plan.has_linear {
                command.linear[0] = Setpoint::Velocity(linear_speed);
            }
            if plan.has_angular {
                command.angular[0] = Setpoint::Velocity(angular_speed);
            }
            if let Some((axis, goal)) = steer {
                let error = goal - axis.dot(&previous.translation.vector);
                let speed = (error / STEER_TIME).clamp(-plan.linear_speed, plan.linear_speed);
                command.linear[2] = Setpoint::Velocity(speed);
            }
            let measurement = self.arm.command(&command)?;
            elapsed += dt;
            let before = previous;
            distance += (measurement.pose.translation.vector - previous.translation.vector).norm();
            angle += (measurement.pose.rotation * previous.rotation.inverse()).angle();
            previous = measurement.pose;
            // Contacts are counted from the pose only when a condition or the trace needs them
            // and the arm does not report them.
            let counted =
                if measurement.contacts.is_none() && (needs_contacts || self.options.trace) {
                    Some(self.detect_at(&measurement.pose).contacts.len())
                } else {
                    None
                };
            let contacts = measurement.contacts.or(counted).unwrap_or(0);
            self.max_force = self.max_force.max(measurement.wrench.force.norm());
            if self.options.trace {
                self.trace
                    .push(TraceRow::new(&measurement, self.statement, contacts));
            }
            let sample = Sample {
                force: measurement.wrench.force,
                torque: measurement.wrench.torque,
                contacts,
                distance,
                angle,
                time: elapsed,
            };
            // Every guard that holds interrupts; whether its recovery block may run is the
            // policy's decision (not while a recovery runs).
            if let Some(g) = self.guards.iter().position(|g| g.condition.holds(&sample)) {
                return Ok(MotionEnd::Interrupted(Interrupt::Guard(g)));
            }
            if motion.until.as_ref().is_some_and(|c| c.holds(&sample)) {
                // A part that broke free of a stick springs towards the hand, faster than the
                // motion: its state is where it comes to rest, not where it flies past.
                let step = (measurement.pose.translation.vector - before.translation.vector).norm();
                let dropped_off = watch.dropped_off(&measurement.pose);
                if plan.has_linear && step > SPRINGING_FACTOR * plan.linear_speed * dt {
                    let rest = self.come_to_rest()?;
                    return Ok(match (rest, dropped_off) {
                        (MotionEnd::Done, Some(supported)) => MotionEnd::GaveWay { supported },
                        (rest, _) => rest,
                    });
                }
                return Ok(
                    dropped_off.map_or(MotionEnd::Done, |supported| MotionEnd::GaveWay {
                        supported,
                    }),
                );
            }
            let progress = Progress {
                time: elapsed,
                pose: measurement.pose,
                travelled,
                turned,
            };
            if let Some(end) = watch.update(&plan, &measurement, progress) {
                return Ok(end);
            }
            // Past the declared position by the state tolerance: the contact is made, not just
            // within tolerance.
            let margin = self.program.geometry.comparison.tolerance;
            if watch.sliding_on_past_target(&plan, margin, [&before, &measurement.pose], dt)
                && self.at_target(&measurement.pose)?
            {
                return Ok(MotionEnd::Done);
            }
            let linear_done = plan
                .linear_total
                .is_none_or(|total| travelled >= total - 1e-12);
            let angular_done = plan
                .angular_total
                .is_none_or(|total| turned >= total - 1e-12);
            let positional = plan.linear_total.is_some() || plan.angular_total.is_some();
            if positional && linear_done && angular_done {
                return Ok(MotionEnd::Done);
            }
        }
    }

    /// `motion`, with a light press into the start state's contacts when it translates along
    /// them without pressing or turning (a `make_contact` along a surface).
    fn keeping_contacts(&self, motion: &BoundMotion, context: &Context) -> BoundMotion {
        let mut kept = motion.clone();
        let Some(Linear::Velocity { dir, .. }) = motion.linear else {
            return kept;
        };
        if self.settings.keep_force <= 0.0 || motion.press.is_some() || motion.angular.is_some() {
            return kept;
        }
        let Some((contacts, _)) = &context.source else {
            return kept;
        };
        // Only contacts the motion keeps (tangent to it within the angle that makes two
        // contact planes one: a compiled direction measured on noisy poses is a few
        // thousandths off the wall it slides along), pressed into along their normals.
        let tangent = self.settings.plane_angle.sin();
        let tangent_contacts = || {
            contacts
                .iter()
                .filter(move |c| c.normal.dot(&dir).abs() < tangent)
        };
        let into: Vector = tangent_contacts().map(|c| -c.normal.into_inner()).sum();
        let across = into - dir * dir.dot(&into);
        let Some(press) = across.try_normalize(1e-6) else {
            return kept;
        };
        kept.press = Some((press, self.settings.keep_force));
        // Where a kept contact pushes across the press too, only the press holds the part there:
        // the preloads earlier statements left on it are let go.
        let third = dir.cross(&press);
        kept.compliance.across = tangent_contacts().any(|c| c.normal.dot(&third).abs() > tangent);
        kept
    }

    /// Where along `axis` (a unit vector across a sliding motion) to steer the part's origin
    /// from `start`: where it is, if the target's declared pose moved there by twice its offset
    /// is still in the target state; else halfway from the declared position to the edge of
    /// the target's region on the part's side. The declared position across a slide is only as
    /// good as the demonstration's tracking (3 mm off in the real recording); only where the
    /// target's contacts need it (a hole 0.5 mm wider than its peg) does it matter.
    fn across_goal(&self, axis: &Vector, start: &Pose, target: &Target) -> f64 {
        let declared = axis.dot(&target.pose.translation.vector);
        let offset = axis.dot(&start.translation.vector) - declared;
        // The target's contact relation at its declared pose moved by `shift`: it stays while
        // each contact point stays on its features.
        let relation = |shift: f64| {
            let mut pose = target.pose;
            pose.translation.vector += axis * shift;
            self.detect_at(&pose).relation()
        };
        let declared_relation = relation(0.0);
        let holds = |shift: f64| relation(shift) == declared_relation;
        if holds(2.0 * offset) {
            return declared + offset;
        }
        let (mut inside, mut outside) = (0.0, 2.0 * offset);
        for _ in 0..ACROSS_SEARCH_STEPS {
            let middle = 0.5 * (inside + outside);
            if holds(middle) {
                inside = middle;
            } else {
                outside = middle;
            }
        }
        declared + 0.5 * inside
    }

    /// The contacts at `pose` (contact detection only: no correction, no indices).
    pub(super) fn detect_at(&self, pose: &Pose) -> contact::ContactSet {
        self.program.geometry.analyzer.detect_within_tolerance(pose)
    }
}

//! What the interpreter does when a statement does not simply succeed (docs/language.md, "How
//! `apo run` executes"):
//!
//! - an *interrupt* — an `abort` guard, an `abort` statement, the timeout — fails the statement,
//!   whatever recovery is under way; a `=> recover` guard runs its block once and the statement
//!   is retried (the same guard firing again, or during any recovery, fails it);
//! - a *jam* (a motion stalled with a high force) is backed off — the part lifted out of every
//!   contact, or drawn back along its motion — and the statement retried, a bounded number of
//!   times, else it fails saying where and at what force;
//! - a *mismatch* (the `-> state` not reached) is recovered in turn by settling (a part short of
//!   one of its target's contacts pressed, compliant in rotation, onto it), by the recovery LP
//!   (a twist that removes the unintended contacts and keeps the intended ones, then a retry),
//!   and by the task's `on error` block (then a retry); else it fails with what was reached.
//!
//! A retried statement starts from where recovery left the arm; its position set-points are
//! measured from the declared pose of the state it starts from, so it goes where the first try
//! was to go.

use super::bind::{Angular, BoundMotion, Compliance, Cond, Linear, Primitive};
use super::execution::{BoundGuard, GuardKind, Interpreter, Mode};
use super::load::ExecError;
use super::motion::{Context, Interrupt, Jam, MotionEnd, Target};
use super::recovery;
use super::report::{codes, Outcome};
use super::verify::StateSignature;
use crate::geom::{na, Point, Pose};
use crate::lang::ast::{CompareOp, Span, Statement};
use crate::lang::Problem;

/// A statement's outcome and what recovered it, or the diagnostic of its failure.
pub(super) type Handled = Result<(Outcome, Option<String>), Problem>;

/// How one attempt at a statement ended.
#[derive(Debug, Clone)]
pub(super) enum Attempt {
    Done,
    /// The `-> state` was not reached; what was, and why the motion ended early if it did.
    Mismatch {
        reached: Box<StateSignature>,
        note: Option<Note>,
    },
    Jammed(Jam),
    Interrupted(Interrupt),
}

/// Why a statement's motions ended before their `until` (a lost contact, an overshoot).
#[derive(Debug, Clone)]
pub(super) struct Note {
    pub code: &'static str,
    pub text: String,
}

/// How a recovery step went.
enum Step {
    /// It did not apply, or found nothing to do (why, for the diagnostic).
    Skipped(Option<String>),
    /// It ran; the statement may be retried.
    Ran,
    /// It reached the target itself.
    Reached,
    Interrupted(Interrupt),
    Jammed(Jam),
}

impl Interpreter<'_> {
    /// Runs a statement with every recovery the task allows; `Err` is the failure diagnostic.
    pub(super) fn statement_with_recovery(
        &mut self,
        statement: &Statement,
        on_error: &mut Option<Vec<Statement>>,
    ) -> Result<Handled, ExecError> {
        let mut mode = Mode::Task;
        let mut recovered: Option<String> = None;
        let mut jams = 0;
        let mut attempt = self.attempt(statement)?;
        loop {
            let outcome = |recovered: &Option<String>| {
                if recovered.is_some() {
                    Outcome::Recovered
                } else {
                    Outcome::Reached
                }
            };
            match attempt {
                Attempt::Done => return Ok(Ok((outcome(&recovered), recovered))),
                Attempt::Interrupted(Interrupt::Guard(g))
                    if mode == Mode::Task
                        && matches!(self.guards[g].kind, GuardKind::Recover(_)) =>
                {
                    let GuardKind::Recover(block) = self.guards[g].kind.clone() else {
                        unreachable!("matched above")
                    };
                    mode = Mode::Recovering;
                    if let Some(problem) = self.run_block(&block)? {
                        return Ok(Err(problem));
                    }
                    recovered = Some("guard recovery block".into());
                    attempt = self.attempt(statement)?;
                }
                Attempt::Interrupted(interrupt) => {
                    let when = if mode == Mode::Recovering {
                        "during the retry"
                    } else {
                        ""
                    };
                    return Ok(Err(self.interrupt_problem(&interrupt, statement, when)));
                }
                Attempt::Jammed(jam) if jams < self.settings.jam_retries => {
                    jams += 1;
                    mode = Mode::Recovering;
                    match self.back_off(&jam)? {
                        Step::Interrupted(interrupt) => {
                            return Ok(Err(self.interrupt_problem(
                                &interrupt,
                                statement,
                                "while backing off a jam",
                            )))
                        }
                        Step::Skipped(_) | Step::Jammed(_) => {
                            return Ok(Err(self.jam_problem(&jam, statement, jams - 1)))
                        }
                        Step::Ran | Step::Reached => {}
                    }
                    recovered = Some(format!(
                        "backed off a jam at {:.1} N{}",
                        jam.force,
                        if jams > 1 {
                            format!(" ({jams} times)")
                        } else {
                            String::new()
                        }
                    ));
                    attempt = self.attempt(statement)?;
                }
                Attempt::Jammed(jam) => return Ok(Err(self.jam_problem(&jam, statement, jams))),
                Attempt::Mismatch { reached, note } => {
                    return self.mismatch(statement, *reached, note, on_error);
                }
            }
        }
    }

    /// The recoveries of a statement that did not reach its state, in turn.
    fn mismatch(
        &mut self,
        statement: &Statement,
        reached: StateSignature,
        note: Option<Note>,
        on_error: &mut Option<Vec<Statement>>,
    ) -> Result<Handled, ExecError> {
        let target = statement
            .target()
            .map(|t| t.text.to_string())
            .unwrap_or_default();
        let mut notes: Vec<String> = note.iter().map(|n| n.text.clone()).collect();
        let code = note.as_ref().map_or(codes::STATE, |n| n.code);
        let when = |step: &str| format!("while {step}");
        match self.settle(statement, &reached, &target)? {
            Step::Reached => return Ok(Ok((Outcome::Recovered, Some("settled".into())))),
            Step::Interrupted(i) => {
                return Ok(Err(self.interrupt_problem(
                    &i,
                    statement,
                    &when("settling"),
                )))
            }
            Step::Jammed(jam) => return Ok(Err(self.jam_problem(&jam, statement, 0))),
            Step::Skipped(why) => notes.extend(why),
            Step::Ran => {}
        }
        let mut reached = reached;
        match self.separate(&reached, &target)? {
            Step::Interrupted(i) => {
                return Ok(Err(self.interrupt_problem(
                    &i,
                    statement,
                    &when("separating the unintended contacts"),
                )))
            }
            Step::Jammed(jam) => return Ok(Err(self.jam_problem(&jam, statement, 0))),
            Step::Skipped(why) => notes.extend(why),
            Step::Ran | Step::Reached => match self.attempt(statement)? {
                Attempt::Done => {
                    return Ok(Ok((Outcome::Recovered, Some("contact recovery".into()))))
                }
                Attempt::Mismatch { reached: again, .. } => {
                    notes.push(format!("the recovery twist removed the unintended contacts, but the retry reached {} again", again.describe()));
                    reached = *again;
                }
                other => {
                    return Ok(Err(self.attempt_problem(
                        other,
                        statement,
                        "during the retry after contact recovery",
                    )))
                }
            },
        }
        if let Some(block) = on_error.take() {
            if let Some(problem) = self.run_block(&block)? {
                return Ok(Err(problem));
            }
            match self.attempt(statement)? {
                Attempt::Done => {
                    return Ok(Ok((Outcome::Recovered, Some("on error block".into()))))
                }
                Attempt::Mismatch { reached: again, .. } => {
                    notes.push(format!(
                        "after the `on error` block the retry reached {}",
                        again.describe()
                    ));
                    reached = *again;
                }
                other => {
                    return Ok(Err(self.attempt_problem(
                        other,
                        statement,
                        "during the retry after the `on error` block",
                    )))
                }
            }
        }
        let expected = &self.program.states[&target].signature;
        let message = if code == codes::CONTACT_LOST {
            format!("the statement lost its pressed contact and did not reach `{target}`")
        } else {
            format!("the statement did not reach `{target}`")
        };
        Ok(Err(Problem::error(code, message)
            .at(
                statement.span(),
                format!(
                    "reached {}; `{target}` is {}",
                    reached.describe(),
                    expected.describe()
                ),
            )
            .help(format!("{}; the arm is stopped", notes.join("; ")))))
    }

    /// Runs a statement's primitives and verifies its `-> state`.
    pub(super) fn attempt(&mut self, statement: &Statement) -> Result<Attempt, ExecError> {
        let primitives = self.skills.expand(statement)?;
        self.target = statement.target().map(|t| t.text.to_string());
        let context = self.context();
        let precise = primitives.iter().find_map(|p| match p {
            Primitive::Motion(m) if m.precise => Some(match m.linear {
                Some(Linear::Displace { by, .. }) => by.try_normalize(1e-9),
                _ => None,
            }),
            _ => None,
        });
        if let Some(direction) = precise {
            match self.align_with_current_state(direction)? {
                MotionEnd::Interrupted(i) => return Ok(Attempt::Interrupted(i)),
                MotionEnd::Jammed(jam) => return Ok(Attempt::Jammed(jam)),
                _ => {}
            }
        }
        let mut note = None;
        // Where the last motion's support ended, if it gave way.
        let mut support_end = None;
        for primitive in &primitives {
            match primitive {
                Primitive::Abort(message) => {
                    return Ok(Attempt::Interrupted(Interrupt::Abort(message.clone())))
                }
                Primitive::Motion(motion) => {
                    if motion.is_positional() {
                        match self.come_to_rest()? {
                            MotionEnd::Interrupted(i) => return Ok(Attempt::Interrupted(i)),
                            MotionEnd::Jammed(jam) => return Ok(Attempt::Jammed(jam)),
                            _ => {}
                        }
                    }
                    let motion = self.with_goals(motion)?;
                    support_end = None;
                    match self.motion(&motion, &context)? {
                        MotionEnd::Done => {}
                        MotionEnd::GaveWay { supported } => support_end = Some(supported),
                        MotionEnd::Lost(text) => {
                            note = Some(Note {
                                code: codes::CONTACT_LOST,
                                text,
                            });
                            break;
                        }
                        MotionEnd::Overshot(text) => {
                            note = Some(Note {
                                code: codes::STATE,
                                text,
                            });
                            break;
                        }
                        MotionEnd::Jammed(jam) => return Ok(Attempt::Jammed(jam)),
                        MotionEnd::Interrupted(i) => return Ok(Attempt::Interrupted(i)),
                    }
                }
            }
        }
        let Some(target) = statement.target() else {
            return Ok(Attempt::Done);
        };
        let pose = self.arm.measure()?.pose;
        let reached = self.program.geometry.signature(&pose)?;
        // A slide that gave way passed its target where its support ended; what the part
        // touches as it drops off the edge (towards the hand, ahead by what friction stored
        // in the wrist) is the next statement's start, not this one's end.
        let expected = self.program.states.get(target.text.as_str());
        let arrived = self.reached(&reached, &target.text)
            || match (support_end, expected) {
                (Some(supported), Some(expected)) => {
                    let there = self.program.geometry.signature(&supported)?;
                    there.beside_singular(&expected.signature, &self.program.geometry.comparison)
                }
                _ => false,
            };
        Ok(if arrived {
            self.current = target.text.to_string();
            Attempt::Done
        } else {
            Attempt::Mismatch {
                reached: Box::new(reached),
                note,
            }
        })
    }

    /// Whether the part at `pose` is in the running statement's target state.
    pub(super) fn at_target(&mut self, pose: &Pose) -> Result<bool, ExecError> {
        let Some(target) = &self.target else {
            return Ok(false);
        };
        let reached = self.program.geometry.signature(pose)?;
        Ok(self.reached(&reached, target))
    }

    /// Whether `reached` is the state `target`, or passes through it (a singular target, left
    /// behind towards the next state).
    fn reached(&self, reached: &StateSignature, target: &str) -> bool {
        let comparison = &self.program.geometry.comparison;
        let Some(expected) = self.program.states.get(target) else {
            return true;
        };
        if reached.matches(&expected.signature, comparison) {
            return true;
        }
        let source = self.program.states.get(&self.current);
        source.is_some_and(|source| {
            reached.passed_through(&expected.signature, &source.signature, comparison)
        })
    }

    /// What the statement's motions know: its target's declared pose and its start state's
    /// contacts.
    fn context(&self) -> Context {
        let states = &self.program.states;
        Context {
            target: self
                .target
                .as_ref()
                .and_then(|t| states.get(t))
                .map(|s| Target {
                    name: s.name.clone(),
                    pose: s.pose,
                    singular: s.signature.is_singular(),
                    touching: !s.signature.contacts.contacts.is_empty(),
                }),
            source: states
                .get(&self.current)
                .map(|s| (s.signature.contacts.contacts.clone(), s.signature.pose)),
        }
    }

    /// `motion` with its position set-points turned into the displacement and turn of the held
    /// object's origin that reach their goal. A displacement `by` with a turn `R` about `c` takes
    /// a pose `x` to `c + R (x − c) + by` (a turn about `c`, then the displacement), and the goal
    /// is measured from the declared pose of the state the statement starts from (in a task; in
    /// a recovery block from where the arm is): a `move` ends where the program puts it,
    /// whatever compliance, friction or a misplaced start did on the way, and a retried one goes
    /// to the same place.
    fn with_goals(&mut self, motion: &BoundMotion) -> Result<BoundMotion, ExecError> {
        let displace = match motion.linear {
            Some(Linear::Displace { by, speed }) => Some((by, speed)),
            _ => None,
        };
        let turn = match motion.angular {
            Some(Angular::Turn {
                rotation,
                centre,
                speed,
            }) => Some((rotation, centre, speed)),
            _ => None,
        };
        if displace.is_none() && turn.is_none() {
            return Ok(motion.clone());
        }
        let now = self.arm.measure()?.pose;
        let declared = self.program.states.get(&self.current).map(|s| s.pose);
        let anchor = declared.filter(|_| self.anchored).unwrap_or(now);
        let rotation = turn.map_or(na::UnitQuaternion::identity(), |(r, _, _)| {
            na::UnitQuaternion::from_scaled_axis(r)
        });
        let goal_rotation = rotation * anchor.rotation;
        let mut moved = motion.clone();
        match (displace, turn) {
            (Some((by, speed)), turn) => {
                let origin = anchor.translation.vector;
                let turned = turn.map_or(origin, |(_, centre, _)| {
                    centre.coords + rotation * (origin - centre.coords)
                });
                moved.linear = Some(Linear::Displace {
                    by: turned + by - now.translation.vector,
                    speed,
                });
                // With a displacement the origin carries the turn.
                if let Some((_, _, angular_speed)) = turn {
                    moved.angular = Some(Angular::Turn {
                        rotation: (goal_rotation * now.rotation.inverse()).scaled_axis(),
                        centre: Point::from(now.translation.vector),
                        speed: angular_speed,
                    });
                }
            }
            (None, Some((_, centre, speed))) => {
                moved.angular = Some(Angular::Turn {
                    rotation: (goal_rotation * now.rotation.inverse()).scaled_axis(),
                    // The body point that is at the centre when the part is at the anchor.
                    centre: now * anchor.inverse_transform_point(&centre),
                    speed,
                });
            }
            (None, None) => {}
        }
        Ok(moved)
    }

    /// Holds still until the part does (its pose changes by less than the rest distance over the
    /// rest window, at most the rest limit): a position set-point starts from rest, since a
    /// part still springing back towards the hand (after it lost a contact) would carry that
    /// lag into the displacement.
    pub(super) fn come_to_rest(&mut self) -> Result<MotionEnd, ExecError> {
        let settings = self.settings;
        let hold = BoundMotion {
            linear: None,
            press: None,
            angular: None,
            until: Some(Cond::Compare(
                super::bind::Measure::Time,
                CompareOp::GreaterEqual,
                settings.rest_window,
            )),
            precise: false,
            compliance: Compliance::default(),
        };
        let mut waited = 0.0;
        while waited < settings.rest_limit {
            let before = self.arm.measure()?.pose;
            match self.motion(&hold, &Context::default())? {
                MotionEnd::Done => {}
                other => return Ok(other),
            }
            waited += settings.rest_window;
            let after = self.arm.measure()?.pose;
            let moved = (after.translation.vector - before.translation.vector).norm();
            let turned = (after.rotation * before.rotation.inverse()).angle();
            if moved <= settings.rest_distance && turned <= settings.rest_distance / 50.0 {
                break;
            }
        }
        Ok(MotionEnd::Done)
    }

    /// Runs a recovery block (from wherever the arm is: its position set-points are relative);
    /// `Some` is the failure.
    fn run_block(&mut self, block: &[Statement]) -> Result<Option<Problem>, ExecError> {
        let anchored = std::mem::replace(&mut self.anchored, false);
        let mut failure = None;
        for statement in block {
            match self.attempt(statement)? {
                Attempt::Done => {}
                other => {
                    failure = Some(self.attempt_problem(other, statement, "in a recovery block"));
                    break;
                }
            }
        }
        self.anchored = anchored;
        Ok(failure)
    }

    /// When the reached contacts all lie on the target's planes but one is missing (a part that
    /// landed a degree off, on a corner instead of an edge), presses along the statement's
    /// last direction with its own contact threshold and turns the part onto the target's
    /// declared orientation about the contacts it rests on.
    fn settle(
        &mut self,
        statement: &Statement,
        reached: &StateSignature,
        target: &str,
    ) -> Result<Step, ExecError> {
        let Some(expected) = self.program.states.get(target).map(|s| s.signature.clone()) else {
            return Ok(Step::Skipped(None));
        };
        let comparison = self.program.geometry.comparison;
        let (_, unintended) = reached.split(&expected, &comparison);
        if !unintended.is_empty() || reached.contacts.contacts.is_empty() {
            return Ok(Step::Skipped(None));
        }
        // The statement's last approach: its direction and its contact threshold.
        let approach = self
            .skills
            .expand(statement)?
            .iter()
            .rev()
            .find_map(|p| match p {
                Primitive::Motion(BoundMotion {
                    linear: Some(Linear::Velocity { dir, .. }),
                    until,
                    ..
                }) => Some((
                    *dir,
                    until
                        .as_ref()
                        .and_then(|c| c.rising_force_thresholds().into_iter().reduce(f64::min)),
                )),
                _ => None,
            });
        let Some((direction, Some(force))) = approach else {
            return Ok(Step::Skipped(Some(
                "an intended contact is missing, and the statement has no contact force to settle it with".into(),
            )));
        };
        // Turned onto the target's declared orientation about the contacts it rests on (it
        // pivots there, without sliding), while pressed; without a turn to make, the press
        // alone, compliant in rotation, lets the wrist seat it.
        let now = self.arm.measure()?.pose;
        let declared = self.program.states[target].pose;
        let turn = (declared.rotation * now.rotation.inverse()).scaled_axis();
        let pivot = Point::from(
            reached
                .contacts
                .contacts
                .iter()
                .map(|c| c.point.coords)
                .sum::<crate::geom::Vector>()
                / reached.contacts.contacts.len() as f64,
        );
        let turning = turn.norm() > self.settings.settle_turn;
        let press = BoundMotion {
            linear: None,
            press: Some((direction, force)),
            angular: turning.then_some(Angular::Turn {
                rotation: turn,
                centre: pivot,
                speed: self.settings.align_rate,
            }),
            until: (!turning).then_some(Cond::Compare(
                super::bind::Measure::Time,
                CompareOp::Greater,
                self.settings.settle_time,
            )),
            precise: false,
            compliance: Compliance {
                rotation: !turning,
                across: false,
            },
        };
        match self.motion(&press, &Context::default())? {
            MotionEnd::Interrupted(i) => return Ok(Step::Interrupted(i)),
            MotionEnd::Jammed(jam) => return Ok(Step::Jammed(jam)),
            _ => {}
        }
        let pose = self.arm.measure()?.pose;
        let settled = self.program.geometry.signature(&pose)?;
        Ok(if self.reached(&settled, target) {
            self.current = target.to_string();
            Step::Reached
        } else {
            Step::Skipped(Some(format!(
                "pressing with {force:.1} N{} did not settle it onto `{target}`",
                if turning {
                    format!(
                        " while turning it {:.1}° onto `{target}`'s orientation",
                        turn.norm().to_degrees()
                    )
                } else {
                    ", compliant in rotation,".to_string()
                }
            )))
        })
    }

    /// The contact recovery of an execution error: a twist from the recovery LP that removes
    /// the unintended contacts and keeps the intended ones, run until they are apart.
    fn separate(&mut self, reached: &StateSignature, target: &str) -> Result<Step, ExecError> {
        let Some(expected) = self.program.states.get(target) else {
            return Ok(Step::Skipped(None));
        };
        let comparison = self.program.geometry.comparison;
        let (intended, unintended) = reached.split(&expected.signature, &comparison);
        if unintended.is_empty() {
            return Ok(Step::Skipped(Some(
                "no unintended contact to remove: an intended contact is missing".into(),
            )));
        }
        let keep: Vec<_> = intended.iter().map(|c| c.point_contact()).collect();
        let remove: Vec<_> = unintended.iter().map(|c| c.point_contact()).collect();
        let count = remove.len();
        let apart = comparison.tolerance + self.settings.separation_margin;
        match self.twist_away(&keep, &remove, apart)? {
            None => Ok(Step::Skipped(Some(format!(
                "no motion removes the {count} unintended contact{} while keeping the intended ones (the recovery LP has τ* ≤ 0)",
                if count == 1 { "" } else { "s" }
            )))),
            Some(step) => Ok(step),
        }
    }

    /// Backs a jammed part off: out of every contact (the recovery LP with nothing kept), or
    /// else back along its motion, by the back-off distance.
    fn back_off(&mut self, jam: &Jam) -> Result<Step, ExecError> {
        let pose = self.arm.measure()?.pose;
        let contacts: Vec<_> = self
            .detect_at(&pose)
            .contacts
            .iter()
            .map(|c| c.point_contact())
            .collect();
        let distance = self.settings.back_off_distance;
        if let Some(step) = self.twist_away(&[], &contacts, distance)? {
            return Ok(step);
        }
        if jam.direction.norm() < 1e-9 {
            return Ok(Step::Skipped(None));
        }
        let back = BoundMotion {
            linear: Some(Linear::Displace {
                by: -jam.direction * distance,
                speed: self.settings.separation_speed,
            }),
            press: None,
            angular: None,
            until: None,
            precise: false,
            compliance: Compliance::default(),
        };
        self.run_recovery_motion(&back)
    }

    /// Runs the recovery LP's twist that removes `remove` and keeps `keep` until the removed
    /// contacts are `apart` mm apart; `None` when the LP finds none.
    fn twist_away(
        &mut self,
        keep: &[crate::dof::PointContact],
        remove: &[crate::dof::PointContact],
        apart: f64,
    ) -> Result<Option<Step>, ExecError> {
        let now = self.arm.measure()?;
        let origin = Point::from(now.pose.translation.vector);
        let Some(separation) = recovery::separating_twist(keep, remove, &origin, 50.0)? else {
            return Ok(None);
        };
        let settings = &self.settings;
        // At the separation speed, at most the fastest allowed, until `apart`.
        let mut k = settings.separation_speed / separation.rate;
        let v = separation.velocity.norm();
        let w = separation.angular.norm();
        if v * k > settings.separation_max_speed {
            k = settings.separation_max_speed / v;
        }
        if w * k > settings.separation_max_rate {
            k = settings.separation_max_rate / w;
        }
        let duration = apart / (k * separation.rate);
        let motion = BoundMotion {
            linear: (v > 1e-9).then(|| Linear::Displace {
                by: separation.velocity * k * duration,
                speed: v * k,
            }),
            press: None,
            angular: (w > 1e-9).then(|| super::bind::Angular::Turn {
                rotation: separation.angular * k * duration,
                centre: origin,
                speed: w * k,
            }),
            until: None,
            precise: false,
            compliance: Compliance::default(),
        };
        Ok(Some(self.run_recovery_motion(&motion)?))
    }

    fn run_recovery_motion(&mut self, motion: &BoundMotion) -> Result<Step, ExecError> {
        Ok(match self.motion(motion, &Context::default())? {
            MotionEnd::Interrupted(i) => Step::Interrupted(i),
            MotionEnd::Jammed(jam) => Step::Jammed(jam),
            _ => Step::Ran,
        })
    }

    fn guard_problem(&self, guard: &BoundGuard, message: &str, span: Span) -> Problem {
        Problem::error(codes::GUARD, format!("the task aborted: {message}"))
            .at(span, "during this statement")
            .also(guard.span, "this guard fired")
            .help(format!(
                "the largest contact force was {:.1} N; the arm is stopped",
                self.max_force
            ))
    }

    /// The diagnostic of an interrupt during `statement` (`when`: during which recovery).
    fn interrupt_problem(
        &self,
        interrupt: &Interrupt,
        statement: &Statement,
        when: &str,
    ) -> Problem {
        let span = statement.span();
        let when = if when.is_empty() {
            String::new()
        } else {
            format!(" {when}")
        };
        match interrupt {
            Interrupt::Guard(g) => {
                let guard = &self.guards[*g];
                let message = match &guard.kind {
                    GuardKind::Abort(message) => message.clone(),
                    GuardKind::Recover(_) => "a recovery guard fired again".to_string(),
                };
                self.guard_problem(guard, &format!("{message}{when}"), span)
            }
            Interrupt::Abort(message) => {
                Problem::error(codes::ABORT, format!("the task aborted: {message}"))
                    .at(span, format!("aborted here{when}"))
                    .help("the program aborts on purpose here; the arm is stopped")
            }
            Interrupt::Timeout(seconds) => Problem::error(
                codes::TIMEOUT,
                format!("a motion did not end within {seconds} s{when}"),
            )
            .at(span, "this statement's motion never met its `until`")
            .help("check the `until` condition and the direction; the arm is stopped"),
        }
    }

    fn attempt_problem(&self, attempt: Attempt, statement: &Statement, when: &str) -> Problem {
        match attempt {
            Attempt::Interrupted(interrupt) => self.interrupt_problem(&interrupt, statement, when),
            Attempt::Jammed(jam) => self.jam_problem(&jam, statement, 0),
            Attempt::Mismatch { reached, .. } => Problem::error(
                codes::STATE,
                format!("the statement did not reach its state {when}"),
            )
            .at(statement.span(), format!("reached {}", reached.describe()))
            .help("the arm is stopped"),
            Attempt::Done => Problem::error(
                codes::STATE,
                "internal: a finished attempt reported as a failure",
            )
            .at(statement.span(), "here")
            .help("please report this"),
        }
    }

    /// The diagnostic of a jam that backing off (`retries` times) did not clear.
    fn jam_problem(&self, jam: &Jam, statement: &Statement, retries: usize) -> Problem {
        let at = jam.pose.translation.vector;
        let done = match (jam.travelled > 0.0, jam.turned > 0.0) {
            (_, false) => format!("{:.1} mm", jam.travelled),
            (false, true) => format!("{:.1}°", jam.turned.to_degrees()),
            (true, true) => format!(
                "{:.1} mm and {:.1}°",
                jam.travelled,
                jam.turned.to_degrees()
            ),
        };
        Problem::error(
            codes::JAM,
            format!("the motion jammed with {:.1} N", jam.force),
        )
        .at(
            statement.span(),
            format!(
                "stalled at [{:.2}, {:.2}, {:.2}] mm, {done} into its motion",
                at.x, at.y, at.z
            ),
        )
        .help(format!(
            "{}; a part wedged or stuck by friction: check the alignment before this statement, or approach more slowly; the arm is stopped",
            match retries {
                0 => "it was not backed off".to_string(),
                1 => "backing off and retrying once did not clear it".to_string(),
                n => format!("backing off and retrying {n} times did not clear it"),
            }
        ))
    }
}

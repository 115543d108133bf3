//! Precise position control (`precise`): before a precise motion the held object is brought onto
//! the declared pose of the state it starts from, so that the motion runs along the programmed
//! path. Compliance has left it a little off, and a tight fit forgives neither a tenth of a
//! millimetre nor a degree.
//!
//! First off the contacts (back along the motion until the wrist's spring is unloaded, so that
//! the object is where the hand is), then `align_lift` back from the declared pose in closed loop
//! on the measured pose (a step that ends with the spring still loaded leaves the object short
//! of its goal, and the next step takes up the rest), then onto the pose along the motion: the
//! object leaves its contacts instead of dragging them.

use super::bind::{Angular, BoundMotion, Compliance, Cond, Linear, Measure};
use super::execution::Interpreter;
use super::load::ExecError;
use super::motion::{Context, MotionEnd};
use crate::geom::{na, Point, Pose, Vector};
use crate::lang::ast::CompareOp;

impl Interpreter<'_> {
    /// Aligns the object onto the current state's declared pose before a precise motion along
    /// `direction` (`None`: a precise turn, aligned in place). Ends `Done` unless a motion was
    /// interrupted or jammed.
    pub(super) fn align_with_current_state(
        &mut self,
        direction: Option<Vector>,
    ) -> Result<MotionEnd, ExecError> {
        let Some(declared) = self.program.states.get(&self.current).map(|s| s.pose) else {
            return Ok(MotionEnd::Done);
        };
        let settings = self.settings;
        let back = direction.map_or(Vector::zeros(), |d| -d * settings.align_lift);
        if let Some(up) = direction.map(|d| -d) {
            let release = BoundMotion {
                linear: Some(Linear::Velocity {
                    dir: up,
                    speed: settings.align_speed,
                }),
                press: None,
                angular: None,
                until: Some(Cond::Or(vec![
                    Cond::Compare(Measure::Force(None), CompareOp::Less, settings.unload_force),
                    Cond::Compare(
                        Measure::Distance,
                        CompareOp::Greater,
                        2.0 * settings.align_lift,
                    ),
                ])),
                precise: true,
                compliance: Compliance::default(),
            };
            match self.motion(&release, &Context::default())? {
                MotionEnd::Done => {}
                other => return Ok(other),
            }
        }
        let above = Pose::from_parts(
            na::Translation3::from(declared.translation.vector + back),
            declared.rotation,
        );
        for goal in std::iter::repeat_n(above, settings.align_steps).chain([declared]) {
            let now = self.arm.measure()?.pose;
            let by = goal.translation.vector - now.translation.vector;
            let rotation = (goal.rotation * now.rotation.inverse()).scaled_axis();
            if by.norm() < 1e-4 && rotation.norm() < 1e-6 {
                continue;
            }
            let motion = BoundMotion {
                linear: Some(Linear::Displace {
                    by,
                    speed: settings.align_speed,
                }),
                press: None,
                angular: Some(Angular::Turn {
                    rotation,
                    centre: Point::from(now.translation.vector),
                    speed: settings.align_rate,
                }),
                until: None,
                precise: true,
                compliance: Compliance::default(),
            };
            match self.motion(&motion, &Context::default())? {
                MotionEnd::Done => {}
                other => return Ok(other),
            }
        }
        Ok(MotionEnd::Done)
    }
}

//! Every tunable of the interpreter, in one place (docs/language.md, "How `apo run` executes").
//!
//! Nothing here describes a particular arm: the defaults are what a compliant arm with a wrist
//! force sensor and a pose accurate to a few hundredths of a millimetre needs, on parts a few
//! tenths of a millimetre off their models. What an arm reports of its own accuracy
//! ([`crate::arm::Accuracy`]) widens the tolerances that depend on measurement
//! ([`ExecSettings::resolve`]).

use super::verify::Comparison;
use crate::arm::Accuracy;

/// The interpreter's settings. Lengths in mm, angles in rad, forces in N, times in s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExecSettings {
    /// A motion that has not ended after this long fails its statement (`apo::run::timeout`).
    pub motion_timeout: f64,

    /// How far the real parts may be smaller than their models (a clearance, a machining
    /// tolerance): a contact this deep into the model is still the model's contact.
    pub part_tolerance: f64,
    /// The contact tolerance of state verification is the scene's, but at most this: the
    /// scene's tolerance absorbs a tracker's noise, an arm measures its pose far better.
    pub max_state_tolerance: f64,
    /// Contact normals closer than this are the same contact plane.
    pub plane_angle: f64,
    /// A singular state (a configuration, not a region) is reached, or passed through, within
    /// this turn of its declared orientation (and passed through within `singular_distance` of
    /// its declared position).
    pub singular_angle: f64,
    pub singular_distance: f64,

    /// The force with which a motion along the contacts of its start state keeps them (0: it
    /// holds still across them instead), so that friction along the motion stays small.
    pub keep_force: f64,
    /// A pressing motion's contact *gives way* when the object moves this far into the press
    /// (a slide reaching the end of its support).
    pub give_way_distance: f64,
    /// A pressed contact is *lost* when the force along the press stays below the statement's
    /// `release` (or this fraction of the press, without one) for `lost_contact_time`.
    pub lost_contact_fraction: f64,
    pub lost_contact_time: f64,

    /// A motion is *stalled* when over the last `stall_window` the object followed less than
    /// `stall_fraction` of the commanded motion, and it lags the command by more than
    /// `stall_lag` mm (or `stall_lag_angle` rad for a turn): held back, not merely starting.
    pub stall_window: f64,
    pub stall_fraction: f64,
    pub stall_lag: f64,
    pub stall_lag_angle: f64,
    /// A stalled motion whose contact force exceeds this is *jammed*: it is backed off and
    /// retried, at most `jam_retries` times.
    pub jam_force: f64,
    pub jam_retries: usize,
    /// How far a jammed motion backs off before it is retried.
    pub back_off_distance: f64,

    /// A motion towards a target state ends when it has passed the target's declared pose by
    /// this much (translation along the motion, rotation about its axis).
    pub overshoot_distance: f64,
    pub overshoot_angle: f64,

    /// A position set-point starts from rest: the arm holds still, `rest_window` at a time and at
    /// most `rest_limit`, until the part moves less than `rest_distance` in a window.
    pub rest_window: f64,
    pub rest_limit: f64,
    pub rest_distance: f64,

    /// Settling a part that landed short of its target (a corner where the target has an
    /// edge): pressed along the statement's direction with the statement's own threshold and
    /// turned onto the target's declared orientation about its contacts; when it is within
    /// `settle_turn` of it, pressed compliant in rotation for `settle_time` instead.
    pub settle_time: f64,
    pub settle_turn: f64,

    /// Contact recovery separates the unintended contacts at this speed (at most
    /// `separation_max_speed` and `separation_max_rate` rad/s) until they are
    /// `separation_margin` beyond the state tolerance apart.
    pub separation_speed: f64,
    pub separation_max_speed: f64,
    pub separation_max_rate: f64,
    pub separation_margin: f64,

    /// Precise alignment: the wrist counts as unloaded below this force; the object is brought
    /// `align_lift` back from the declared pose, in at most `align_steps` closed-loop steps, at
    /// `align_speed` mm/s and `align_rate` rad/s.
    pub unload_force: f64,
    pub align_lift: f64,
    pub align_steps: usize,
    pub align_speed: f64,
    pub align_rate: f64,
}

impl Default for ExecSettings {
    fn default() -> ExecSettings {
        ExecSettings {
            motion_timeout: 120.0,
            part_tolerance: 0.3,
            max_state_tolerance: crate::contact::STATE_TOLERANCE_MM,
            plane_angle: 0.05,
            singular_angle: 10f64.to_radians(),
            singular_distance: 10.0,
            keep_force: 1.0,
            give_way_distance: 0.5,
            lost_contact_fraction: 0.3,
            lost_contact_time: 0.1,
            stall_window: 0.2,
            stall_fraction: 0.2,
            stall_lag: 2.0,
            stall_lag_angle: 3f64.to_radians(),
            jam_force: 20.0,
            jam_retries: 2,
            back_off_distance: 2.0,
            overshoot_distance: 10.0,
            overshoot_angle: 5f64.to_radians(),
            rest_window: 0.01,
            rest_limit: 0.3,
            rest_distance: 0.005,
            settle_time: 1.0,
            settle_turn: 0.1f64.to_radians(),
            separation_speed: 2.0,
            separation_max_speed: 10.0,
            separation_max_rate: 0.2,
            separation_margin: 0.3,
            unload_force: 0.1,
            align_lift: 1.0,
            align_steps: 4,
            align_speed: 5.0,
            align_rate: 5f64.to_radians(),
        }
    }
}

impl ExecSettings {
    /// The settings for an arm of `accuracy`: what depends on measurement is widened so that the
    /// arm's own error cannot trip it (a tolerance of three errors, a force threshold of four
    /// noise levels).
    pub fn resolve(&self, accuracy: &Accuracy) -> ExecSettings {
        ExecSettings {
            part_tolerance: self.part_tolerance + 3.0 * accuracy.position,
            give_way_distance: self.give_way_distance.max(5.0 * accuracy.position),
            unload_force: self.unload_force.max(4.0 * accuracy.force),
            singular_angle: self.singular_angle.max(5.0 * accuracy.angle),
            ..*self
        }
    }

    /// How states are verified in a scene of contact tolerance `scene_tolerance` (mm): open
    /// contacts at the scene's tolerance, at most `max_state_tolerance` (never wider than the
    /// scene's: a scene with a tight tolerance has a tight fit, a 0.25 mm clearance whose walls
    /// a wider one would count as touched); closed ones at least `part_tolerance` deep, as real
    /// parts smaller than their models put the models into each other.
    pub fn comparison(&self, scene_tolerance: f64) -> Comparison {
        let tolerance = scene_tolerance.min(self.max_state_tolerance);
        Comparison {
            tolerance,
            penetration: tolerance.max(self.part_tolerance),
            plane_angle: self.plane_angle,
            singular_angle: self.singular_angle,
            singular_distance: self.singular_distance,
        }
    }
}

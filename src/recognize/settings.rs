//! The recognizer's tunable constants, their defaults and how a scene's `[compile]` table sets
//! them.

use std::path::Path;

use super::RecognizeError;

/// Settings of segmentation, classification and statement parameters. Lengths are in scene
/// units unless the name says otherwise; forces in newtons, speeds in scene units per second.
#[derive(Debug, Clone, PartialEq)]
pub struct RecognizerSettings {
    /// Runs shorter than this many frames are flickers and are merged into a neighbour. `None`:
    /// derived from the frame rate, `ceil(min_state_duration × rate)`, at least 2; without frame
    /// times (e.g. an APO pose list of sparse snapshots) 2, so that a single-scene flicker merges
    /// and a two-scene state survives.
    pub min_state_frames: Option<usize>,
    /// The shortest genuine contact state, in seconds (used with frame times). 0.1 s: a human
    /// demonstrator does not hold a contact state for less; at 360 Hz this is 36 frames.
    pub min_state_duration: f64,
    /// Relative residual up to which a constraint row counts as lying in another state's cone
    /// (rows scaled to unit normals and moments over the contacts' spread). Rows of the same
    /// principal contact clipped differently by a few mm stay well below it; a reversed
    /// constraint is at about 1.
    pub cone_tolerance: f64,
    /// The length that turns a rotation angle into a displacement when the demonstrated motion
    /// decides between a translational and a rotational statement; `None`: half the diagonal of
    /// the held object's bounding box (the largest displacement a rotation causes on it).
    pub rotation_length: Option<f64>,
    /// Approach and slide speed, in mm/s (converted to scene units in the parameters).
    pub speed_mm_per_s: f64,
    /// Rotation speed for rotational statements, in deg/s.
    pub rotation_speed_deg_per_s: f64,
    /// A make-contact ends when the force along its direction exceeds this (N).
    pub contact_force: f64,
    /// A slide ends when the pressing force falls below this (contact lost, N).
    pub release_force: f64,
    /// The force a slide presses onto the contacts it keeps (N).
    pub press_force: f64,
    /// Supervision: a task aborts above this force (N).
    pub guard_force: f64,
    /// How far (mm) before its first contact a program that starts in free space begins: the
    /// start state is the first contact state's pose moved back along the make-contact direction,
    /// because a make-contact translates and cannot repeat the demonstrator's free turns.
    pub approach_mm: f64,
}

impl Default for RecognizerSettings {
    fn default() -> Self {
        RecognizerSettings {
            min_state_frames: None,
            min_state_duration: 0.1,
            cone_tolerance: 0.25,
            rotation_length: None,
            speed_mm_per_s: 10.0,
            rotation_speed_deg_per_s: 5.0,
            contact_force: 5.0,
            release_force: 1.0,
            press_force: 3.0,
            guard_force: 30.0,
            approach_mm: 20.0,
        }
    }
}

/// The `[compile]` keys, for the help line of an unknown one.
const KEYS: &[&str] = &[
    "min_state_frames",
    "min_state_duration",
    "cone_tolerance",
    "rotation_length",
    "speed",
    "rotation_speed",
    "contact_force",
    "release_force",
    "press_force",
    "guard_force",
    "approach",
];

impl RecognizerSettings {
    /// The defaults overridden by a scene's `[compile]` table (`source` names the scene file in
    /// errors). Keys: `min_state_frames` (integer ≥ 1), `min_state_duration` (s),
    /// `cone_tolerance`, `rotation_length` (scene units), `speed` (mm/s), `rotation_speed`
    /// (deg/s), `contact_force`, `release_force`, `press_force`, `guard_force` (N), `approach` (mm); numbers must
    /// be positive and finite.
    pub fn from_table(table: &toml::Table, source: &Path) -> Result<Self, RecognizeError> {
        let mut settings = RecognizerSettings::default();
        for (key, value) in table {
            let bad = |expected: &str| RecognizeError::BadSetting {
                key: key.clone(),
                value: value.to_string(),
                expected: expected.to_string(),
                source_file: source.to_path_buf(),
            };
            if key == "min_state_frames" {
                let frames = value
                    .as_integer()
                    .filter(|&n| n >= 1)
                    .ok_or_else(|| bad("a whole number of frames, at least 1"))?;
                settings.min_state_frames = Some(frames as usize);
                continue;
            }
            let slot: &mut f64 = match key.as_str() {
                "min_state_duration" => &mut settings.min_state_duration,
                "cone_tolerance" => &mut settings.cone_tolerance,
                "speed" => &mut settings.speed_mm_per_s,
                "rotation_speed" => &mut settings.rotation_speed_deg_per_s,
                "contact_force" => &mut settings.contact_force,
                "release_force" => &mut settings.release_force,
                "press_force" => &mut settings.press_force,
                "guard_force" => &mut settings.guard_force,
                "approach" => &mut settings.approach_mm,
                "rotation_length" => {
                    let length = positive(value).ok_or_else(|| bad("a positive number"))?;
                    settings.rotation_length = Some(length);
                    continue;
                }
                _ => {
                    return Err(RecognizeError::UnknownSetting {
                        key: key.clone(),
                        known: KEYS.join(", "),
                        source_file: source.to_path_buf(),
                    })
                }
            };
            *slot = positive(value).ok_or_else(|| bad("a positive number"))?;
        }
        Ok(settings)
    }

    /// The persistence in frames for a recording of `frames` frames over `duration` seconds
    /// (`None` when the frames carry no times).
    pub fn persistence(&self, frames: usize, duration: Option<f64>) -> usize {
        if let Some(n) = self.min_state_frames {
            return n.max(1);
        }
        match duration {
            Some(d) if d > 0.0 && frames > 1 => {
                let rate = (frames - 1) as f64 / d;
                ((self.min_state_duration * rate).ceil() as usize).max(2)
            }
            _ => 2,
        }
    }
}

fn positive(value: &toml::Value) -> Option<f64> {
    let x = value
        .as_float()
        .or_else(|| value.as_integer().map(|i| i as f64))?;
    (x.is_finite() && x > 0.0).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        text.parse().expect("valid toml")
    }

    #[test]
    fn compile_table_overrides_defaults() {
        let s = RecognizerSettings::from_table(
            &table("speed = 20\nmin_state_frames = 5\ncontact_force = 2.5"),
            Path::new("scene.toml"),
        )
        .expect("valid settings");
        assert_eq!(s.speed_mm_per_s, 20.0);
        assert_eq!(s.min_state_frames, Some(5));
        assert_eq!(s.contact_force, 2.5);
        assert_eq!(s.press_force, RecognizerSettings::default().press_force);
    }

    #[test]
    fn unknown_and_bad_keys_are_errors() {
        let unknown = RecognizerSettings::from_table(&table("sped = 20"), Path::new("scene.toml"));
        assert!(
            matches!(unknown, Err(RecognizeError::UnknownSetting { ref key, .. }) if key == "sped")
        );
        let negative =
            RecognizerSettings::from_table(&table("speed = -1"), Path::new("scene.toml"));
        assert!(matches!(negative, Err(RecognizeError::BadSetting { .. })));
        let text =
            RecognizerSettings::from_table(&table("min_state_frames = \"x\""), Path::new("s"));
        assert!(matches!(text, Err(RecognizeError::BadSetting { .. })));
    }

    #[test]
    fn persistence_scales_with_the_frame_rate() {
        let s = RecognizerSettings::default();
        assert_eq!(s.persistence(41, None), 2);
        // 360 Hz for 10 s: 0.1 s is 36 frames.
        assert_eq!(s.persistence(3601, Some(10.0)), 36);
        // A slow stream still needs two frames.
        assert_eq!(s.persistence(11, Some(10.0)), 2);
        let fixed = RecognizerSettings {
            min_state_frames: Some(7),
            ..s
        };
        assert_eq!(fixed.persistence(3601, Some(10.0)), 7);
    }
}

//! Demonstrations: scene files, trajectories and pose lists, read into per-frame relative poses.
//!
//! [`load`] reads either
//! - a scene file (`.toml`, docs/formats.md): units, tolerance, the held and the environment object, each
//!   with a model (STEP, OBJ or STL, see [`crate::geom::import`]) and either a trajectory file or a
//!   fixed `pose = [x, y, z, qx, qy, qz, qw]`; paths are relative to the scene file. A trajectory is
//!   a CSV file with the header `time,x,y,z,qx,qy,qz,qw`, or an OptiTrack Motive CSV export (see
//!   below);
//! - an APO pose list (`.list`, `../shared/data/apo-viewer/README.md`): two STEP models, the first
//!   held, the second the environment, and one pose per model and scene, in millimetres.
//!
//! Frames are numbered from 1 in file order: frame `n` is the `n`-th data row of the trajectory
//! (or the `n`-th scene of a pose list). When both objects have fixed poses the demonstration has a
//! single frame without a time. When both have trajectories they must have the same number of
//! rows; the frame time is the held object's (the environment's when only it moves).
//!
//! Quaternions are `x, y, z, w`; one whose norm is within 1% of 1 is normalised, any other is an
//! error. Model coordinates, positions and the tolerance are in the scene's units; models are not
//! rescaled.
//!
//! ## OptiTrack Motive CSV exports
//! A trajectory whose first cell is `Format Version` is read as a Motive export: a metadata row
//! (`Format Version,1.23,...,Rotation Type,Quaternion,Length Units,Meters,...`), then the rows
//! `,Type,...`, `,Name,...`, optionally `,ID,...` and `,Parent,...`, a component row
//! (`Rotation`/`Position`), the axis row `Frame,Time (Seconds),X,Y,Z,W,X,Y,Z,...` and one row per
//! captured frame. A scene object takes the columns of the rigid body named by its `body` key (by
//! default the object's name): the quaternion `X,Y,Z,W` and the position `X,Y,Z`. Positions are
//! converted from the stated `Length Units` (metres, centimetres or millimetres) to the scene's
//! units; without that entry they are taken to be in scene units. The rotation type must be a
//! quaternion. A row with blank cells for a body means the body was occluded: that frame is
//! skipped, and the other frames keep their numbers, so frame `n` is still the `n`-th data row of
//! the export (Motive's own `Frame` column counts from 0 and is not used). Both objects may come
//! from the same export.

// Diagnostics carry their file's text (`NamedSource<String>`) for labels: large, but only ever
// built on the error path.
#![allow(clippy::result_large_err)]

mod error;
mod motive;
pub mod noise;
mod pose_list;
mod scene;
pub mod smoothing;
mod text;
mod trajectory;

use std::path::{Path, PathBuf};

pub use error::ObserveError;

use crate::geom::{na, Pose, TriangleMesh};

/// Length unit of a scene: model coordinates, poses and the tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Units {
    Millimetres,
    Metres,
}

impl Units {
    /// The scene-file spelling: `"mm"` or `"m"`.
    pub fn symbol(self) -> &'static str {
        match self {
            Units::Millimetres => "mm",
            Units::Metres => "m",
        }
    }

    /// How many metres one unit is.
    pub fn in_metres(self) -> f64 {
        match self {
            Units::Millimetres => 1e-3,
            Units::Metres => 1.0,
        }
    }
}

/// One object of a demonstration: its name in the scene, its model file and the model's mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneObject {
    pub name: String,
    pub model: PathBuf,
    pub mesh: TriangleMesh,
}

/// One observed frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// From 1: the row (or scene) of the source file, so that a report can be traced back.
    pub number: usize,
    /// Seconds, where the source records time.
    pub time: Option<f64>,
    pub held_world: Pose,
    pub environment_world: Pose,
    /// The held object's pose in the environment's frame: `environment_world⁻¹ · held_world`.
    pub held_in_environment: Pose,
}

/// A loaded demonstration: the two objects and the frames in which both were observed.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// The scene file or pose list it was read from.
    pub source: PathBuf,
    pub units: Units,
    /// Contact distance tolerance in scene units, where the scene sets one.
    pub tolerance: Option<f64>,
    /// The Coulomb friction coefficient between the two objects, where the scene sets one.
    pub friction: Option<f64>,
    pub held: SceneObject,
    pub environment: SceneObject,
    pub frames: Vec<Frame>,
    /// The scene's `[compile]` table as written (empty when absent).
    pub compile: toml::Table,
}

/// Loads a demonstration: a scene file (`.toml`) or an APO pose list (`.list`).
pub fn load(path: &Path) -> Result<Demonstration, ObserveError> {
    let extension = path
        .extension()
        .and_then(|extension| extension.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    match extension.as_str() {
        "toml" => scene::load(path),
        "list" => pose_list::load(path),
        _ => Err(ObserveError::UnknownKind {
            path: path.to_path_buf(),
        }),
    }
}

/// `relative` (as written in a demonstration file) resolved against `directory`, without `.` parts.
fn relative_to(directory: &Path, relative: impl AsRef<Path>) -> PathBuf {
    let relative = relative.as_ref();
    let cleaned: PathBuf = relative
        .components()
        .filter(|component| !matches!(component, std::path::Component::CurDir))
        .collect();
    directory.join(cleaned)
}

fn read_text(path: &Path) -> Result<String, std::io::Error> {
    let mut text = std::fs::read_to_string(path)?;
    if text.starts_with('\u{feff}') {
        text.drain(..'\u{feff}'.len_utf8());
    }
    Ok(text)
}

/// A rotation from quaternion components `x, y, z, w`, normalised when its norm is within 1% of 1;
/// otherwise the norm, for the error.
fn unit_quaternion(x: f64, y: f64, z: f64, w: f64) -> Result<na::UnitQuaternion<f64>, f64> {
    let quaternion = na::Quaternion::new(w, x, y, z);
    let norm = quaternion.norm();
    if (norm - 1.0).abs() <= 0.01 {
        Ok(na::UnitQuaternion::new_unchecked(quaternion / norm))
    } else {
        Err(norm)
    }
}

fn pose(translation: [f64; 3], rotation: na::UnitQuaternion<f64>) -> Pose {
    Pose::from_parts(
        na::Translation3::new(translation[0], translation[1], translation[2]),
        rotation,
    )
}

fn frame(number: usize, time: Option<f64>, held_world: Pose, environment_world: Pose) -> Frame {
    Frame {
        number,
        time,
        held_world,
        environment_world,
        held_in_environment: environment_world.inverse() * held_world,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quaternions_near_unit_are_normalised_others_rejected() {
        let q = unit_quaternion(0.0, 0.0, 0.0, 1.009).expect("within 1%");
        assert!((q.quaternion().norm() - 1.0).abs() < 1e-15);
        assert_eq!(unit_quaternion(0.0, 0.0, 0.0, 1.02), Err(1.02));
        assert_eq!(unit_quaternion(0.0, 0.0, 0.0, 0.0), Err(0.0));
    }

    #[test]
    fn relative_pose_is_environment_inverse_times_held() {
        let environment = pose(
            [10.0, 0.0, 0.0],
            na::UnitQuaternion::from_axis_angle(
                &na::Vector3::z_axis(),
                std::f64::consts::FRAC_PI_2,
            ),
        );
        let held = pose([10.0, 5.0, 0.0], na::UnitQuaternion::identity());
        let relative = frame(1, None, held, environment).held_in_environment;
        // 5 along world y is 5 along the environment's x (its x axis points along world y).
        assert!((relative.translation.vector - na::Vector3::new(5.0, 0.0, 0.0)).norm() < 1e-12);
        assert!((relative.rotation.angle() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }
}

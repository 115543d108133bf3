//! Scene files (TOML, docs/formats.md): the two objects, their models and where their poses come from.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use miette::SourceSpan;
use serde::Deserialize;
use toml::Spanned;

use super::text::named;
use super::trajectory::{read_plain, Sample, Track};
use super::{
    frame, motive, pose, read_text, relative_to, unit_quaternion, Demonstration, ObserveError,
};
use super::{SceneObject, Units};
use crate::geom::import::load_mesh;
use crate::geom::Pose;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    units: Spanned<String>,
    tolerance: Option<Spanned<f64>>,
    friction: Option<Spanned<f64>>,
    held: Spanned<String>,
    environment: Spanned<String>,
    objects: BTreeMap<String, Spanned<ObjectEntry>>,
    compile: Option<toml::Table>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectEntry {
    model: Spanned<String>,
    trajectory: Option<Spanned<String>>,
    pose: Option<Spanned<Vec<f64>>>,
    body: Option<Spanned<String>>,
}

fn span<T>(spanned: &Spanned<T>) -> SourceSpan {
    let range = spanned.span();
    (range.start, range.end - range.start).into()
}

/// Where an object's world pose comes from.
enum Placement {
    Fixed(Pose),
    Trajectory { file: PathBuf, body: String },
}

/// What the scene says about one of its two objects, checked but not loaded.
struct Role<'a> {
    name: &'a str,
    entry: &'a Spanned<ObjectEntry>,
    placement: Placement,
}

pub(super) fn load(path: &Path) -> Result<Demonstration, ObserveError> {
    let text = read_text(path).map_err(|error| ObserveError::Read {
        path: path.to_path_buf(),
        error,
    })?;
    let source = || named(path, &text);
    let scene: SceneFile = toml::from_str(&text).map_err(|error| ObserveError::Scene {
        path: path.to_path_buf(),
        message: error.message().trim().to_string(),
        help: help_for(error.message()),
        label: if error.message().contains("missing field") {
            "in this table"
        } else {
            "here"
        },
        source_code: source(),
        span: error
            .span()
            .map(|range| (range.start, range.end - range.start).into()),
    })?;

    let units = match scene.units.get_ref().as_str() {
        "mm" => Units::Millimetres,
        "m" => Units::Metres,
        other => {
            return Err(ObserveError::UnknownUnits {
                path: path.to_path_buf(),
                units: other.to_string(),
                source_code: source(),
                span: span(&scene.units),
            })
        }
    };
    let tolerance = match &scene.tolerance {
        Some(tolerance) if !(tolerance.get_ref().is_finite() && *tolerance.get_ref() > 0.0) => {
            return Err(ObserveError::BadTolerance {
                path: path.to_path_buf(),
                value: *tolerance.get_ref(),
                source_code: source(),
                span: span(tolerance),
            })
        }
        tolerance => tolerance.as_ref().map(|tolerance| *tolerance.get_ref()),
    };
    let friction = match &scene.friction {
        Some(friction) if !(friction.get_ref().is_finite() && *friction.get_ref() >= 0.0) => {
            return Err(ObserveError::BadFriction {
                path: path.to_path_buf(),
                value: *friction.get_ref(),
                source_code: source(),
                span: span(friction),
            })
        }
        friction => friction.as_ref().map(|friction| *friction.get_ref()),
    };

    let defined = || {
        scene
            .objects
            .keys()
            .map(|name| format!("{name:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let find = |role: &'static str, name: &Spanned<String>| {
        scene
            .objects
            .get_key_value(name.get_ref())
            .ok_or_else(|| ObserveError::UnknownObject {
                path: path.to_path_buf(),
                role,
                name: name.get_ref().clone(),
                defined: defined(),
                source_code: source(),
                span: span(name),
            })
    };
    let (held_name, held_entry) = find("held", &scene.held)?;
    let (environment_name, environment_entry) = find("environment", &scene.environment)?;
    if held_name == environment_name {
        return Err(ObserveError::HeldIsEnvironment {
            path: path.to_path_buf(),
            name: held_name.clone(),
            source_code: source(),
            held: span(&scene.held),
            environment: span(&scene.environment),
        });
    }
    if let Some((name, entry)) = scene
        .objects
        .iter()
        .find(|(name, _)| *name != held_name && *name != environment_name)
    {
        return Err(ObserveError::ExtraObject {
            path: path.to_path_buf(),
            name: name.clone(),
            source_code: source(),
            span: span(entry),
        });
    }

    let directory = path.parent().unwrap_or(Path::new(""));
    let held = role(path, &text, directory, held_name, held_entry)?;
    let environment = role(path, &text, directory, environment_name, environment_entry)?;
    let held_object = scene_object(path, &text, directory, &held)?;
    let environment_object = scene_object(path, &text, directory, &environment)?;
    let [held_track, environment_track] = tracks(path, &text, units, [&held, &environment])?;
    let frames = combine(
        path,
        &text,
        [&held, &environment],
        held_track,
        environment_track,
    )?;

    Ok(Demonstration {
        source: path.to_path_buf(),
        units,
        tolerance,
        friction,
        held: held_object,
        environment: environment_object,
        frames,
        compile: scene.compile.unwrap_or_default(),
    })
}

/// A help line for a TOML or schema error, from the message serde and toml produce.
fn help_for(message: &str) -> String {
    if message.contains("unknown field") {
        "check the spelling: a scene has `units`, `tolerance`, `friction`, `held`, `environment`, `[objects.NAME]` tables with `model`, `trajectory` or `pose`, and `body`, and an optional `[compile]` table".to_string()
    } else if message.contains("missing field") {
        "a scene needs `units`, `held`, `environment` and an `[objects.NAME]` table with a `model` for each of the two objects".to_string()
    } else if message.contains("invalid type") {
        "`units`, `held`, `environment`, `model`, `trajectory` and `body` are strings, `tolerance` and `friction` numbers and `pose` an array of seven numbers".to_string()
    } else {
        "a scene file is TOML: `key = value` lines, strings in double quotes, one `[objects.NAME]` table per object".to_string()
    }
}

fn role<'a>(
    path: &Path,
    text: &str,
    directory: &Path,
    name: &'a str,
    entry: &'a Spanned<ObjectEntry>,
) -> Result<Role<'a>, ObserveError> {
    let source = || named(path, text);
    let object = entry.get_ref();
    let pose_source_error = |problem| ObserveError::PoseSource {
        path: path.to_path_buf(),
        name: name.to_string(),
        problem,
        source_code: source(),
        span: span(entry),
    };
    let placement = match (&object.trajectory, &object.pose) {
        (Some(_), Some(_)) => return Err(pose_source_error("both a trajectory and a fixed pose")),
        (None, None) => return Err(pose_source_error("neither a trajectory nor a fixed pose")),
        (Some(trajectory), None) => Placement::Trajectory {
            file: relative_to(directory, trajectory.get_ref()),
            body: object
                .body
                .as_ref()
                .map_or_else(|| name.to_string(), |body| body.get_ref().clone()),
        },
        (None, Some(values)) => {
            if let Some(body) = &object.body {
                return Err(body_without_motive(path, text, name, body));
            }
            Placement::Fixed(fixed_pose(path, text, name, values)?)
        }
    };
    Ok(Role {
        name,
        entry,
        placement,
    })
}

fn body_without_motive(
    path: &Path,
    text: &str,
    name: &str,
    body: &Spanned<String>,
) -> ObserveError {
    ObserveError::BodyWithoutMotive {
        path: path.to_path_buf(),
        name: name.to_string(),
        body: body.get_ref().clone(),
        source_code: named(path, text),
        span: span(body),
    }
}

fn fixed_pose(
    path: &Path,
    text: &str,
    name: &str,
    values: &Spanned<Vec<f64>>,
) -> Result<Pose, ObserveError> {
    let error = |problem: String| ObserveError::FixedPose {
        path: path.to_path_buf(),
        name: name.to_string(),
        problem,
        source_code: named(path, text),
        span: span(values),
    };
    let &[x, y, z, qx, qy, qz, qw] = values.get_ref().as_slice() else {
        return Err(error(format!(
            "it has {} numbers, not 7",
            values.get_ref().len()
        )));
    };
    if let Some(value) = values.get_ref().iter().find(|value| !value.is_finite()) {
        return Err(error(format!("{value} is not a finite number")));
    }
    let rotation = unit_quaternion(qx, qy, qz, qw)
        .map_err(|norm| error(format!("the quaternion has norm {norm}, not 1")))?;
    Ok(pose([x, y, z], rotation))
}

fn scene_object(
    path: &Path,
    text: &str,
    directory: &Path,
    role: &Role<'_>,
) -> Result<SceneObject, ObserveError> {
    let model = relative_to(directory, role.entry.get_ref().model.get_ref());
    let mesh = load_mesh(&model).map_err(|source| ObserveError::Model {
        path: path.to_path_buf(),
        name: role.name.to_string(),
        model: model.clone(),
        source,
        source_code: named(path, text),
        span: span(&role.entry.get_ref().model),
    })?;
    Ok(SceneObject {
        name: role.name.to_string(),
        model,
        mesh,
    })
}

/// The tracks of the two objects (`None` for a fixed pose); a file both objects use is read once.
fn tracks(
    path: &Path,
    text: &str,
    units: Units,
    roles: [&Role<'_>; 2],
) -> Result<[Option<Track>; 2], ObserveError> {
    let mut result: [Option<Track>; 2] = [None, None];
    for index in 0..2 {
        let Placement::Trajectory { file, body } = &roles[index].placement else {
            continue;
        };
        if result[index].is_some() {
            continue;
        }
        let entry = roles[index].entry.get_ref();
        let trajectory_span = entry
            .trajectory
            .as_ref()
            .map_or(span(roles[index].entry), span);
        let content = read_text(file).map_err(|error| ObserveError::MissingFile {
            path: path.to_path_buf(),
            name: roles[index].name.to_string(),
            what: "trajectory",
            file: file.clone(),
            error,
            source_code: named(path, text),
            span: trajectory_span,
        })?;
        // The other object may read its body from the same export.
        let shared = (index == 0)
            .then(|| match &roles[1].placement {
                Placement::Trajectory { file: other, body } if other == file => Some(body.clone()),
                _ => None,
            })
            .flatten();
        if motive::is_motive(&content) {
            let mut bodies = vec![body.as_str()];
            bodies.extend(shared.as_deref());
            let mut read = motive::read(file, &content, &bodies, units)?.into_iter();
            result[index] = read.next();
            if shared.is_some() {
                result[1] = read.next();
            }
        } else {
            let users: &[usize] = if shared.is_some() { &[0, 1] } else { &[index] };
            for &user in users {
                if let Some(body) = &roles[user].entry.get_ref().body {
                    return Err(body_without_motive(path, text, roles[user].name, body));
                }
            }
            let track = read_plain(file, &content)?;
            if shared.is_some() {
                result[1] = Some(track.clone());
            }
            result[index] = Some(track);
        }
    }
    Ok(result)
}

/// Frames from the two objects' poses: row by row, skipping rows where either was not observed.
fn combine(
    path: &Path,
    text: &str,
    roles: [&Role<'_>; 2],
    held: Option<Track>,
    environment: Option<Track>,
) -> Result<Vec<super::Frame>, ObserveError> {
    let fixed = |role: &Role<'_>| match role.placement {
        Placement::Fixed(pose) => Some(Sample { time: None, pose }),
        Placement::Trajectory { .. } => None,
    };
    let rows = match (&held, &environment) {
        (Some(held), Some(environment)) if held.rows.len() != environment.rows.len() => {
            let trajectory_span = |role: &Role<'_>| {
                role.entry
                    .get_ref()
                    .trajectory
                    .as_ref()
                    .map_or(span(role.entry), span)
            };
            return Err(ObserveError::FrameCountMismatch {
                path: path.to_path_buf(),
                held_frames: held.rows.len(),
                environment_frames: environment.rows.len(),
                source_code: named(path, text),
                held: trajectory_span(roles[0]),
                environment: trajectory_span(roles[1]),
            });
        }
        (Some(track), _) | (None, Some(track)) => track.rows.len(),
        (None, None) => 1,
    };
    for (role, track) in roles.iter().zip([&held, &environment]) {
        if let (Some(track), Placement::Trajectory { file, body }) = (track, &role.placement) {
            if track.rows.iter().all(Option::is_none) {
                return Err(ObserveError::AllOccluded {
                    path: file.clone(),
                    body: body.clone(),
                });
            }
        }
    }
    let sample = |track: &Option<Track>, role: &Role<'_>, row: usize| match track {
        Some(track) => track.rows[row],
        None => fixed(role),
    };
    let frames: Vec<_> = (0..rows)
        .filter_map(|row| {
            let held_sample = sample(&held, roles[0], row)?;
            let environment_sample = sample(&environment, roles[1], row)?;
            Some(frame(
                row + 1,
                held_sample.time.or(environment_sample.time),
                held_sample.pose,
                environment_sample.pose,
            ))
        })
        .collect();
    if frames.is_empty() {
        return Err(ObserveError::NeverTogether {
            path: path.to_path_buf(),
        });
    }
    Ok(frames)
}

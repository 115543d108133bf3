//! APO pose lists (`*.pose.list`, see `../shared/data/apo-viewer/README.md`): two STEP models (the
//! first held, the second the environment) and, per scene, one line per model with a role flag
//! (2 on the moved model, 0 on the fixed one), the position in millimetres and an axis-angle
//! rotation.
//!
//! The demonstration is in millimetres, without a tolerance; the objects are named after their
//! model files' stems. Model paths are relative to the list file and may use `\` separators.

use std::path::{Path, PathBuf};

use miette::SourceSpan;

use super::text::{last_line_span, line_span, named, subslice_span};
use super::{frame, pose, read_text, relative_to, Demonstration, ObserveError, SceneObject, Units};
use crate::geom::import::load_mesh;
use crate::geom::{na, Pose};

/// A line with content: where it starts and its trimmed text (a sub-slice of the file's text).
#[derive(Clone, Copy)]
struct Line<'a> {
    start: usize,
    content: &'a str,
}

struct Parser<'a> {
    path: &'a Path,
    text: &'a str,
    lines: std::vec::IntoIter<Line<'a>>,
}

impl<'a> Parser<'a> {
    fn error(&self, problem: String, help: &str, span: SourceSpan) -> ObserveError {
        ObserveError::PoseList {
            path: self.path.to_path_buf(),
            problem,
            help: help.to_string(),
            source_code: named(self.path, self.text),
            span,
        }
    }

    /// The next line with content, or an error saying what was expected there.
    fn next(&mut self, expected: &str, help: &str) -> Result<Line<'a>, ObserveError> {
        self.lines.next().ok_or_else(|| {
            self.error(
                format!("the file ends where {expected} was expected"),
                help,
                last_line_span(self.text),
            )
        })
    }

    /// A `LABEL: N` count line.
    fn count(&mut self, label: &str) -> Result<(usize, SourceSpan), ObserveError> {
        let help = format!("the line reads `{label}: N`");
        let line = self.next(&format!("`{label}: N`"), &help)?;
        let span = line_span(self.text, line.start);
        let (found, value) = line.content.split_once(':').unwrap_or((line.content, ""));
        let found = found.split_whitespace().collect::<Vec<_>>().join(" ");
        if !found.eq_ignore_ascii_case(label) {
            return Err(self.error(format!("expected `{label}: N`"), &help, span));
        }
        let value = value.trim();
        let count = value.parse().map_err(|_| {
            self.error(
                format!("{value:?} is not a count"),
                &help,
                if value.is_empty() {
                    span
                } else {
                    subslice_span(self.text, value)
                },
            )
        })?;
        Ok((count, span))
    }

    /// One model's line of a scene: `FLAG x y z ax ay az angle`.
    fn pose_line(
        &mut self,
        scene: usize,
        scenes: usize,
        model: usize,
    ) -> Result<Pose, ObserveError> {
        let help = "each scene has one line per model: the role flag (2 for the held model, 0 for the environment), the position x y z in mm, then the rotation axis ax ay az and the angle in radians";
        let line = self.next(
            &format!(
                "the line of model {} in scene {scene} (of {scenes} announced)",
                model + 1
            ),
            help,
        )?;
        let tokens: Vec<&str> = line.content.split_whitespace().collect();
        if tokens.len() != 8 {
            return Err(self.error(
                format!(
                    "scene {scene}, model {}: expected 8 values (flag x y z ax ay az angle), found {}",
                    model + 1,
                    tokens.len()
                ),
                help,
                line_span(self.text, line.start),
            ));
        }
        let expected_flag = if model == 0 { "2" } else { "0" };
        if tokens[0] != expected_flag {
            return Err(self.error(
                format!(
                    "scene {scene}, model {}: role flag {:?}, expected {expected_flag}",
                    model + 1,
                    tokens[0]
                ),
                "model 1 is the held object (flag 2, moved), model 2 the environment (flag 0, fixed)",
                subslice_span(self.text, tokens[0]),
            ));
        }
        let mut values = [0.0; 7];
        for (value, token) in values.iter_mut().zip(&tokens[1..]) {
            *value = token
                .parse::<f64>()
                .ok()
                .filter(|value| value.is_finite())
                .ok_or_else(|| {
                    self.error(
                        format!(
                            "scene {scene}, model {}: {token:?} is not a finite number",
                            model + 1
                        ),
                        help,
                        subslice_span(self.text, token),
                    )
                })?;
        }
        let [x, y, z, ax, ay, az, angle] = values;
        let axis = na::Vector3::new(ax, ay, az);
        let rotation = match na::Unit::try_new(axis, 1e-12) {
            Some(axis) => na::UnitQuaternion::from_axis_angle(&axis, angle),
            None if angle == 0.0 => na::UnitQuaternion::identity(),
            None => {
                let first = subslice_span(self.text, tokens[4]);
                let last = subslice_span(self.text, tokens[7]);
                return Err(self.error(
                    format!(
                        "scene {scene}, model {}: rotation by {angle} rad about a zero axis",
                        model + 1
                    ),
                    "the rotation axis must be non-zero (it is normalised); write angle 0 for no rotation",
                    (first.offset(), last.offset() + last.len() - first.offset()).into(),
                ));
            }
        };
        Ok(pose([x, y, z], rotation))
    }
}

pub(super) fn load(path: &Path) -> Result<Demonstration, ObserveError> {
    let text = read_text(path).map_err(|error| ObserveError::Read {
        path: path.to_path_buf(),
        error,
    })?;
    let mut lines = Vec::new();
    let mut offset = 0;
    for raw in text.split_inclusive('\n') {
        let content = raw.trim();
        if !content.is_empty() {
            let start = offset + (raw.len() - raw.trim_start().len());
            lines.push(Line { start, content });
        }
        offset += raw.len();
    }
    let mut parser = Parser {
        path,
        text: &text,
        lines: lines.into_iter(),
    };

    let (models, models_span) = parser.count("No of Models")?;
    if models != 2 {
        return Err(parser.error(
            format!("the list has {models} models; apo reads two"),
            "a pose list for apo names the held model first and the environment model second",
            models_span,
        ));
    }
    let directory = path.parent().unwrap_or(Path::new(""));
    let held = model(&mut parser, directory, 0)?;
    let environment = model(&mut parser, directory, 1)?;
    let (scenes, scenes_span) = parser.count("No of Scenes")?;
    if scenes == 0 {
        return Err(parser.error(
            "the list announces no scenes".to_string(),
            "a demonstration needs at least one scene",
            scenes_span,
        ));
    }
    let mut frames = Vec::with_capacity(scenes);
    for scene in 1..=scenes {
        let held = parser.pose_line(scene, scenes, 0)?;
        let environment = parser.pose_line(scene, scenes, 1)?;
        frames.push(frame(scene, None, held, environment));
    }
    if let Some(extra) = parser.lines.next() {
        return Err(parser.error(
            format!("more lines than the {scenes} scenes announced"),
            "correct the `No of Scenes` count or remove the extra lines",
            line_span(&text, extra.start),
        ));
    }
    Ok(Demonstration {
        source: path.to_path_buf(),
        units: Units::Millimetres,
        tolerance: None,
        friction: None,
        held,
        environment,
        frames,
        compile: toml::Table::new(),
    })
}

/// The path line of model `index` (0-based), and the model it names.
fn model(
    parser: &mut Parser<'_>,
    directory: &Path,
    index: usize,
) -> Result<SceneObject, ObserveError> {
    let help =
        "after `No of Models: 2` come the two model paths, one a line, relative to the list file";
    let line = parser.next(&format!("the path of model {}", index + 1), help)?;
    let span = line_span(parser.text, line.start);
    if line.content.to_ascii_lowercase().starts_with("no of") {
        return Err(parser.error(
            format!("expected the path of model {}", index + 1),
            help,
            span,
        ));
    }
    let relative = PathBuf::from(line.content.replace('\\', "/"));
    let model_path = relative_to(directory, &relative);
    let name = relative.file_stem().map_or_else(
        || line.content.to_string(),
        |stem| stem.to_string_lossy().into_owned(),
    );
    let mesh = load_mesh(&model_path).map_err(|source| ObserveError::Model {
        path: parser.path.to_path_buf(),
        name: name.clone(),
        model: model_path.clone(),
        source,
        source_code: named(parser.path, parser.text),
        span,
    })?;
    Ok(SceneObject {
        name,
        model: model_path,
        mesh,
    })
}

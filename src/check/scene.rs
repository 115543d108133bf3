//! The scene a program names: its object names (for `hold`), read from the scene TOML of
//! docs/formats.md or from an APO `pose.list`, and the source of its contact geometry.

use std::path::{Path, PathBuf};

use super::facts::{GeometryFailure, StateGeometry};

/// The objects of a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneInfo {
    pub path: PathBuf,
    pub held: String,
    pub environment: String,
    pub objects: Vec<String>,
}

/// Why a scene file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{reason}")]
pub struct SceneFailure {
    pub reason: String,
}

fn failure(reason: impl Into<String>) -> SceneFailure {
    SceneFailure {
        reason: reason.into(),
    }
}

/// Reads the object names of a scene TOML (`held`, `environment`, `[objects.*]`) or of an APO
/// `pose.list` (model 1 held, model 2 environment, named by their file stems).
pub fn read_scene_info(path: &Path) -> Result<SceneInfo, SceneFailure> {
    let text = std::fs::read_to_string(path)
        .map_err(|error| failure(format!("cannot read {}: {error}", path.display())))?;
    let is_pose_list = path
        .file_name()
        .and_then(|name| name.to_str())
        .is_some_and(|name| name.ends_with("pose.list") || name.ends_with(".list"));
    if is_pose_list {
        pose_list_info(path, &text)
    } else {
        toml_info(path, &text)
    }
}

fn toml_info(path: &Path, text: &str) -> Result<SceneInfo, SceneFailure> {
    let table: toml::Table = text
        .parse()
        .map_err(|error| failure(format!("{} is not valid TOML: {error}", path.display())))?;
    let field = |key: &str| -> Result<String, SceneFailure> {
        table
            .get(key)
            .and_then(|value| value.as_str())
            .map(str::to_string)
            .ok_or_else(|| failure(format!("{} has no `{key} = \"…\"`", path.display())))
    };
    let held = field("held")?;
    let environment = field("environment")?;
    let mut objects: Vec<String> = table
        .get("objects")
        .and_then(|value| value.as_table())
        .map(|objects| objects.keys().cloned().collect())
        .unwrap_or_default();
    objects.sort();
    Ok(SceneInfo {
        path: path.to_path_buf(),
        held,
        environment,
        objects,
    })
}

fn pose_list_info(path: &Path, text: &str) -> Result<SceneInfo, SceneFailure> {
    let mut lines = text.lines().map(str::trim).filter(|line| !line.is_empty());
    let count: usize = lines
        .next()
        .and_then(|line| line.strip_prefix("No of Models:"))
        .and_then(|count| count.trim().parse().ok())
        .ok_or_else(|| {
            failure(format!(
                "{} does not start with `No of Models: N`",
                path.display()
            ))
        })?;
    let objects: Vec<String> = lines
        .take(count)
        .map(|model| {
            let file = model.rsplit(['\\', '/']).next().unwrap_or(model);
            file.rsplit_once('.')
                .map(|(stem, _)| stem)
                .unwrap_or(file)
                .to_string()
        })
        .collect();
    if objects.len() < 2 || objects.len() != count {
        return Err(failure(format!(
            "{} lists {} model(s); a demonstration needs the held model and the environment",
            path.display(),
            objects.len()
        )));
    }
    Ok(SceneInfo {
        path: path.to_path_buf(),
        held: objects[0].clone(),
        environment: objects[1].clone(),
        objects,
    })
}

/// Opens the contact geometry of a scene for the DOF replay.
pub trait GeometrySource {
    fn open(&mut self, scene: &SceneInfo) -> Result<Box<dyn StateGeometry>, GeometryFailure>;
}

/// No geometry: the checker skips the DOF replay and says so in a warning.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoGeometry;

impl GeometrySource for NoGeometry {
    fn open(&mut self, _scene: &SceneInfo) -> Result<Box<dyn StateGeometry>, GeometryFailure> {
        Err(GeometryFailure::new(
            "no contact analysis is connected to the checker",
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_real_pose_list() {
        let path = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../shared/data/apo-viewer/peg_in_hole.pose.list"
        ));
        let info = read_scene_info(path).unwrap();
        assert_eq!(info.held, "peg");
        assert_eq!(info.environment, "hole");
    }

    #[test]
    fn reads_a_scene_toml() {
        let info = toml_info(
            Path::new("scene.toml"),
            "units = \"mm\"\nheld = \"peg\"\nenvironment = \"hole\"\n\
             [objects.peg]\nmodel = \"peg.obj\"\n[objects.hole]\nmodel = \"hole.obj\"\n",
        )
        .unwrap();
        assert_eq!(info.objects, ["hole", "peg"]);
        assert!(toml_info(Path::new("bad.toml"), "held = 3").is_err());
    }
}

//! The checker's view of the real contact analysis: a [`GeometrySource`] that loads the
//! program's scene with [`crate::analysis::Scene`] (or takes the polyhedra of one already
//! loaded) and answers [`StateGeometry`] queries with the analyzer (contacts, pose correction,
//! indices).

use std::path::Path;

use super::facts::{ContactFact, GeometryFailure, StateFacts, StateGeometry};
use super::scene::{GeometrySource, SceneInfo};
use crate::analysis::{Analyzer, Scene};
use crate::geom::{na, Pose};

/// Opens scenes with the contact analysis; `tolerance` overrides the scene's (scene units).
#[derive(Debug, Clone, Copy, Default)]
pub struct AnalysisGeometry {
    pub tolerance: Option<f64>,
}

impl GeometrySource for AnalysisGeometry {
    fn open(&mut self, scene: &SceneInfo) -> Result<Box<dyn StateGeometry>, GeometryFailure> {
        let loaded = Scene::load(&scene.path, self.tolerance)
            .map_err(|error| GeometryFailure::new(error.to_string()))?;
        let millimetres_per_unit = loaded.demonstration.units.in_metres() * 1e3;
        Ok(Box::new(AnalyzedStates {
            analyzer: loaded.analyzer,
            millimetres_per_unit,
        }))
    }
}

/// The scene at `path`, already loaded with `analyzer` (scene units of `millimetres_per_unit`
/// mm), opened without reading its demonstration again: a fresh analyzer on the same polyhedra
/// and settings, as loading it would give. Any other scene is loaded as [`AnalysisGeometry`]
/// loads it, at the analyzer's tolerance. What `apo compile` checks each program it emits with
/// (a dense stream's trajectories take longer to read than the program to check).
pub struct LoadedGeometry<'a> {
    pub path: &'a Path,
    pub analyzer: &'a Analyzer,
    pub millimetres_per_unit: f64,
}

impl GeometrySource for LoadedGeometry<'_> {
    fn open(&mut self, scene: &SceneInfo) -> Result<Box<dyn StateGeometry>, GeometryFailure> {
        let canonical = |path: &Path| path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        if canonical(&scene.path) != canonical(self.path) {
            let tolerance = Some(self.analyzer.settings().tolerance);
            return AnalysisGeometry { tolerance }.open(scene);
        }
        let analyzer = Analyzer::new(
            self.analyzer.held().clone(),
            self.analyzer.environment().clone(),
            *self.analyzer.settings(),
        );
        Ok(Box::new(AnalyzedStates {
            analyzer,
            millimetres_per_unit: self.millimetres_per_unit,
        }))
    }
}

/// States analysed by the contact analysis; the checker speaks millimetres, the scene its units.
struct AnalyzedStates {
    analyzer: Analyzer,
    millimetres_per_unit: f64,
}

impl StateGeometry for AnalyzedStates {
    fn analyze(&mut self, pose: &Pose) -> Result<StateFacts, GeometryFailure> {
        let scale = self.millimetres_per_unit;
        let in_scene_units = Pose::from_parts(
            na::Translation3::from(pose.translation.vector / scale),
            pose.rotation,
        );
        let analysis = self
            .analyzer
            .analyze(&in_scene_units)
            .map_err(|error| GeometryFailure::new(error.to_string()))?;
        let contacts = analysis
            .contacts
            .contacts
            .iter()
            .map(|c| ContactFact {
                point: na::Point3::from(c.point.coords * scale),
                normal: c.normal,
                group: c.group,
                features: (c.held_feature.to_string(), c.env_feature.to_string()),
                kind: c.kind,
                gap: c.gap * scale,
            })
            .collect();
        Ok(StateFacts {
            indices: analysis.indices,
            contacts,
        })
    }
}

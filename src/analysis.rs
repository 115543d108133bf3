//! Per-frame analysis: contacts within the tolerance, pose correction onto the contact surface,
//! re-detection at the corrected pose, and the DOF indices of the resulting contact relation
//! (cached per relation, so that repeated states cost nothing).

use std::collections::{HashMap, HashSet};

use crate::contact::{
    self, ContactKind, ContactRelation, ContactSet, ContactSettings, CorrectionLimits, Feature,
};
use crate::dof::{self, DofError, DofIndices, PointContact, SingularGroup};
use crate::geom::{Polyhedron, Pose};

/// How many detect–correct rounds a frame may take before its contacts are taken as they are.
const ROUNDS: usize = 4;

/// Everything apo knows about one configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameAnalysis {
    /// The held object's pose in the environment frame, as observed.
    pub observed: Pose,
    /// The observed pose projected onto the contact surface.
    pub corrected: Pose,
    /// The contacts that hold exactly at `corrected`.
    pub contacts: ContactSet,
    /// Feature pairs within the tolerance that no pose near the observed one could satisfy.
    pub dropped: Vec<(ContactKind, Feature, Feature)>,
    pub indices: DofIndices,
}

/// Analyses configurations of one held object against one environment.
#[derive(Debug, Clone)]
pub struct Analyzer {
    held: Polyhedron,
    environment: Polyhedron,
    settings: ContactSettings,
    limits: CorrectionLimits,
    cache: HashMap<ContactRelation, DofIndices>,
}

impl Analyzer {
    pub fn new(held: Polyhedron, environment: Polyhedron, settings: ContactSettings) -> Analyzer {
        Analyzer {
            held,
            environment,
            limits: CorrectionLimits::for_tolerance(settings.tolerance),
            settings,
            cache: HashMap::new(),
        }
    }

    pub fn held(&self) -> &Polyhedron {
        &self.held
    }

    pub fn environment(&self) -> &Polyhedron {
        &self.environment
    }

    pub fn settings(&self) -> &ContactSettings {
        &self.settings
    }

    /// The limits of pose correction (derived from the tolerance).
    pub fn limits(&self) -> &CorrectionLimits {
        &self.limits
    }

    /// Detects the contacts at `observed`, corrects the pose so that they hold exactly (dropping
    /// those that cannot), detects again until no new contact appears, and computes the indices.
    pub fn analyze(&mut self, observed: &Pose) -> Result<FrameAnalysis, DofError> {
        let mut excluded: HashSet<(ContactKind, Feature, Feature)> = HashSet::new();
        let mut dropped = Vec::new();
        let mut corrected = *observed;
        let mut candidates = self.detect(observed, &excluded);
        for _ in 0..ROUNDS {
            let correction = contact::correct(
                &self.held,
                &self.environment,
                observed,
                &candidates,
                &self.limits,
            );
            for pair in correction.dropped {
                if excluded.insert(pair) {
                    dropped.push(pair);
                }
            }
            corrected = correction.pose;
            let again = self.detect(&corrected, &excluded);
            let settled = again
                .contacts
                .iter()
                .all(|c| c.gap.abs() <= self.limits.residual);
            candidates = again;
            if settled {
                break;
            }
        }
        // Only what holds exactly at the corrected pose is a contact. The last detection ran at
        // that pose; the gap tolerance only admits candidates, so filtering by gap is the same
        // as detecting again with the residual as tolerance.
        let mut contacts = candidates;
        let residual = self.limits.residual;
        contacts.retain(|c| c.gap.abs() <= residual);
        let indices = self.indices(&contacts)?;
        Ok(FrameAnalysis {
            observed: *observed,
            corrected,
            contacts,
            dropped,
            indices,
        })
    }

    /// The DOF indices of a contact set, from the cache when its relation was seen before.
    pub fn indices(&mut self, contacts: &ContactSet) -> Result<DofIndices, DofError> {
        let relation = contacts.relation();
        if let Some(indices) = self.cache.get(&relation) {
            return Ok(*indices);
        }
        let indices = indices_of(contacts)?;
        self.cache.insert(relation, indices);
        Ok(indices)
    }

    fn detect(
        &self,
        pose: &Pose,
        excluded: &HashSet<(ContactKind, Feature, Feature)>,
    ) -> ContactSet {
        let mut set = contact::detect(&self.held, &self.environment, pose, &self.settings);
        set.retain(|c| !excluded.contains(&c.pair()));
        set
    }
}

/// The DOF indices of a contact set, computed afresh.
pub fn indices_of(contacts: &ContactSet) -> Result<DofIndices, DofError> {
    let regular: Vec<PointContact> = contacts.regular().map(|c| c.point_contact()).collect();
    let groups: Vec<SingularGroup> = (0..contacts.groups.len())
        .map(|g| SingularGroup {
            alternatives: contacts
                .alternatives(g)
                .map(|c| c.point_contact())
                .collect(),
        })
        .collect();
    dof::analyze(&regular, &groups)
}

/// Why a demonstration cannot be analysed.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum AnalysisError {
    #[error(transparent)]
    #[diagnostic(transparent)]
    Observe(Box<crate::observe::ObserveError>),
    #[error("{}: not a usable solid", model.display())]
    #[diagnostic(
        code(apo::geometry),
        help("models must be closed, consistently oriented triangle meshes of a solid; check the export settings of the CAD tool")
    )]
    Geometry {
        model: std::path::PathBuf,
        source: crate::geom::GeometryError,
    },
    #[error("the contact tolerance must be a positive number, got {0}")]
    #[diagnostic(
        code(apo::tolerance),
        help("give it in scene units, e.g. `--tolerance 3` for 3 mm in a millimetre scene")
    )]
    BadTolerance(f64),
    #[error("frame {frame} is not in {}: it has frames {first} to {last}", demonstration.display())]
    #[diagnostic(
        code(apo::frame),
        help("frames are numbered from 1, as in the trajectory file")
    )]
    FrameOutOfRange {
        frame: usize,
        first: usize,
        last: usize,
        demonstration: std::path::PathBuf,
    },
    #[error(transparent)]
    #[diagnostic(transparent)]
    Dof(#[from] DofError),
}

impl From<crate::observe::ObserveError> for AnalysisError {
    fn from(error: crate::observe::ObserveError) -> Self {
        AnalysisError::Observe(Box::new(error))
    }
}

/// A loaded demonstration with its polyhedra, ready to analyse frame by frame.
#[derive(Debug, Clone)]
pub struct Scene {
    pub demonstration: crate::observe::Demonstration,
    pub analyzer: Analyzer,
}

impl Scene {
    /// Loads a demonstration and builds its polyhedra. The tolerance is `tolerance` if given,
    /// else the scene's, else 1 mm.
    pub fn load(path: &std::path::Path, tolerance: Option<f64>) -> Result<Scene, AnalysisError> {
        let demonstration = crate::observe::load(path)?;
        let default = 1e-3 / demonstration.units.in_metres();
        let tolerance = tolerance.or(demonstration.tolerance).unwrap_or(default);
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(AnalysisError::BadTolerance(tolerance));
        }
        let polyhedron = |object: &crate::observe::SceneObject| {
            Polyhedron::from_mesh(&object.mesh).map_err(|source| AnalysisError::Geometry {
                model: object.model.clone(),
                source,
            })
        };
        let held = polyhedron(&demonstration.held)?;
        let environment = polyhedron(&demonstration.environment)?;
        let analyzer = Analyzer::new(held, environment, ContactSettings::new(tolerance));
        Ok(Scene {
            demonstration,
            analyzer,
        })
    }

    /// The frame numbered `number`.
    pub fn frame(&self, number: usize) -> Result<&crate::observe::Frame, AnalysisError> {
        let frames = &self.demonstration.frames;
        frames
            .iter()
            .find(|f| f.number == number)
            .ok_or_else(|| AnalysisError::FrameOutOfRange {
                frame: number,
                first: frames.first().map_or(0, |f| f.number),
                last: frames.last().map_or(0, |f| f.number),
                demonstration: self.demonstration.source.clone(),
            })
    }
}

//! Per-frame analysis: contacts within the tolerance, pose correction onto the contact surface,
//! re-detection at the corrected pose, and the DOF indices of the resulting contact relation
//! (cached per relation, so that repeated states cost nothing).

use std::collections::{HashMap, HashSet};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::contact::{
    self, ContactKind, ContactRelation, ContactSet, ContactSettings, CorrectionLimits, Feature,
};
use crate::dof::{self, DofError, DofIndices, PointContact, SingularGroup};
use crate::geom::{Polyhedron, Pose};

/// How many detect–correct rounds a frame may take before its contacts are taken as they are.
const ROUNDS: usize = 4;

/// [`Analyzer::analyze_all`] takes no more cores than there are runs of this many poses.
const MINIMUM_RUN: usize = 2048;

/// How many poses a thread of [`Analyzer::analyze_all`] takes at a time: few enough that the
/// threads finish together (along a recording, the frames' cost varies fifteen- to thirtyfold).
const CHUNK: usize = 1024;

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
    /// The environment's part of detection, the same for every frame.
    environment_geometry: contact::EnvironmentGeometry,
    limits: CorrectionLimits,
    cache: HashMap<ContactRelation, DofIndices>,
}

impl Analyzer {
    pub fn new(held: Polyhedron, environment: Polyhedron, settings: ContactSettings) -> Analyzer {
        Analyzer {
            environment_geometry: contact::EnvironmentGeometry::new(&environment, &settings),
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
        self.analyze_from(observed, observed)
    }

    /// The frame's analysis when it is explained by the contact relation `pairs` (a neighbouring
    /// frame's): the observed pose moved so that those pairs hold exactly, with every contact
    /// that holds there; a feature pair that would penetrate there is held too (the solids
    /// stop at it). `None` when no pose within the correction limits makes them hold.
    /// `dropped` lists every pair within the tolerance at the observed pose that the explanation
    /// does not keep.
    pub fn analyze_onto(
        &mut self,
        observed: &Pose,
        pairs: &[(ContactKind, Feature, Feature)],
    ) -> Result<Option<FrameAnalysis>, DofError> {
        // A pair that penetrates at the explaining pose is one more contact: solids stop there.
        let mut pairs = pairs.to_vec();
        let residual = self.limits.residual;
        let mut rounds = 0;
        let (corrected, mut contacts) = loop {
            let Some(corrected) = contact::correct_onto(
                &self.held,
                &self.environment,
                observed,
                &pairs,
                &self.limits,
            ) else {
                return Ok(None);
            };
            let contacts = self.detect(&corrected, &HashSet::new());
            let penetrating: Vec<_> = contacts
                .contacts
                .iter()
                .filter(|c| c.gap < -residual)
                .map(|c| c.pair())
                .collect();
            if penetrating.is_empty() {
                break (corrected, contacts);
            }
            rounds += 1;
            if rounds == ROUNDS {
                return Ok(None);
            }
            pairs.extend(penetrating);
        };
        contacts.retain(|c| c.gap.abs() <= residual);
        let kept: HashSet<_> = contacts.contacts.iter().map(|c| c.pair()).collect();
        let evidence = self.detect(observed, &HashSet::new());
        let mut dropped: Vec<_> = evidence
            .contacts
            .iter()
            .map(|c| c.pair())
            .filter(|pair| !kept.contains(pair))
            .collect();
        dropped.sort_unstable();
        dropped.dedup();
        let indices = self.indices(&contacts)?;
        Ok(Some(FrameAnalysis {
            observed: *observed,
            corrected,
            contacts,
            dropped,
            indices,
        }))
    }

    /// [`Self::analyze`] with the detection and correction starting at `start` (the observed pose
    /// or one moved onto a neighbour's contacts); `observed` is what the result records.
    fn analyze_from(&mut self, observed: &Pose, start: &Pose) -> Result<FrameAnalysis, DofError> {
        let mut excluded: HashSet<(ContactKind, Feature, Feature)> = HashSet::new();
        let mut dropped = Vec::new();
        let mut corrected = *start;
        let mut candidates = self.detect(start, &excluded);
        for _ in 0..ROUNDS {
            let correction = contact::correct(
                &self.held,
                &self.environment,
                start,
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

    /// Every pose's analysis, in order, as [`Analyzer::analyze`] one after another would give
    /// it: the poses are analysed in chunks on one thread per core, each thread with a copy of
    /// `self`, and a relation's indices are then made those of its first frame in the whole
    /// sequence (a copy saw it first among its own chunks). `progress(done)` is called from this
    /// thread now and then. `Err` is the first failing pose's index and its error.
    pub fn analyze_all(
        &mut self,
        poses: &[Pose],
        progress: &mut dyn FnMut(usize),
    ) -> Result<Vec<FrameAnalysis>, (usize, DofError)> {
        let cores = std::thread::available_parallelism().map_or(1, usize::from);
        self.analyze_on_threads(poses, cores.min(poses.len() / MINIMUM_RUN), progress)
    }

    /// [`Analyzer::analyze_all`] on `threads` threads (this one among them); with fewer than
    /// two, in order on `self`. The threads take chunks of [`CHUNK`] poses in turn, so that
    /// they finish together however the frames' cost varies along the recording.
    pub fn analyze_on_threads(
        &mut self,
        poses: &[Pose],
        threads: usize,
        progress: &mut dyn FnMut(usize),
    ) -> Result<Vec<FrameAnalysis>, (usize, DofError)> {
        if threads < 2 {
            let mut analyses = Vec::with_capacity(poses.len());
            for (index, pose) in poses.iter().enumerate() {
                analyses.push(self.analyze(pose).map_err(|e| (index, e))?);
                if index % CHUNK == CHUNK - 1 {
                    progress(index + 1);
                }
            }
            return Ok(analyses);
        }
        let chunks: Vec<&[Pose]> = poses.chunks(CHUNK).collect();
        // Chunks are handed out in order, so each copy meets a relation first at its first
        // frame among the chunks it took (what the in-order pass below relies on).
        let next = AtomicUsize::new(0);
        let done = AtomicUsize::new(0);
        let work = |copy: &mut Analyzer, report: &mut dyn FnMut(usize)| {
            let mut taken = Vec::new();
            loop {
                let chunk = next.fetch_add(1, Ordering::Relaxed);
                let Some(run) = chunks.get(chunk) else {
                    return taken;
                };
                let analyses: Result<Vec<FrameAnalysis>, DofError> =
                    run.iter().map(|pose| copy.analyze(pose)).collect();
                taken.push((chunk, analyses.ok()));
                report(run.len() + done.fetch_add(run.len(), Ordering::Relaxed));
            }
        };
        let mut results: Vec<Option<Vec<FrameAnalysis>>> = vec![None; chunks.len()];
        std::thread::scope(|scope| {
            let others: Vec<_> = (1..threads)
                .map(|_| {
                    let mut copy = self.clone();
                    let work = &work;
                    scope.spawn(move || work(&mut copy, &mut |_| {}))
                })
                .collect();
            // A copy here too: `self`'s cache is filled by the in-order pass alone.
            let mut taken = work(&mut self.clone(), progress);
            for other in others {
                taken.extend(
                    other
                        .join()
                        .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
                );
            }
            for (chunk, analyses) in taken {
                results[chunk] = analyses;
            }
        });
        let mut analyses = Vec::with_capacity(poses.len());
        for (chunk, result) in results.into_iter().enumerate() {
            let start = chunk * CHUNK;
            // A copy may fail on a relation an earlier chunk had already cached: that chunk is
            // analysed again after the earlier ones, as in order.
            let chunk_analyses = match result {
                Some(chunk_analyses) => chunk_analyses,
                None => {
                    let mut again = Vec::with_capacity(chunks[chunk].len());
                    for (offset, pose) in chunks[chunk].iter().enumerate() {
                        again.push(self.analyze(pose).map_err(|e| (start + offset, e))?);
                    }
                    again
                }
            };
            for mut analysis in chunk_analyses {
                let relation = analysis.contacts.relation();
                match self.cache.get(&relation) {
                    Some(indices) => analysis.indices = *indices,
                    None => {
                        self.cache.insert(relation, analysis.indices);
                    }
                }
                analyses.push(analysis);
            }
        }
        progress(analyses.len());
        Ok(analyses)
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

    /// The contacts within the tolerance at `pose`, before any correction: a frame's evidence.
    pub fn detect_within_tolerance(&self, pose: &Pose) -> ContactSet {
        self.detect(pose, &HashSet::new())
    }

    fn detect(
        &self,
        pose: &Pose,
        excluded: &HashSet<(ContactKind, Feature, Feature)>,
    ) -> ContactSet {
        let mut set = contact::detect_prepared(
            &self.held,
            &self.environment,
            &self.environment_geometry,
            pose,
            &self.settings,
        );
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
    #[error(transparent)]
    #[diagnostic(
        code(apo::geometry),
        help("models must be closed, consistently oriented triangle meshes of a solid; check the export settings of the CAD tool")
    )]
    OpenMesh(Box<crate::observe::noise::OpenMesh>),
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

/// An estimated tolerance is this many times the deepest penetration of the raw poses:
/// penetration sees the noise only where it pushes a part in (as often it pulls one out), and
/// only as far as the frames happen to reach.
pub const PENETRATION_MARGIN: f64 = 1.5;
/// Metres: the least estimated tolerance (a recording with no penetration at all is exact to
/// its rounding, not to zero).
pub const MINIMUM_TOLERANCE: f64 = 1e-4;

/// Where a recognition's contact tolerance came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ToleranceSource {
    /// `--tolerance`.
    Given,
    /// The scene file's `tolerance`.
    Scene,
    /// [`PENETRATION_MARGIN`] times the recording's deepest penetration, or times the deepest
    /// the frames' jitter predicts when that is less (see [`JitterBound`]).
    Estimated,
}

/// A recognition's contact tolerance, where it came from, and what the recording shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToleranceChoice {
    /// Scene units.
    pub value: f64,
    pub source: ToleranceSource,
    pub penetration: crate::observe::noise::Penetration,
    /// How the poses were averaged before the penetration was measured and the frames analysed.
    pub smoothing: crate::observe::smoothing::Smoothing,
    /// The noise the recorded frames' jitter shows, when the poses are as recorded (averaged
    /// poses are no longer independent from frame to frame).
    pub jitter: Option<JitterBound>,
}

/// What the frames' jitter predicts for the deepest penetration. The deepest of a few dozen
/// frames is erratic; the jitter, read from every frame, is not. An estimate is never above
/// [`PENETRATION_MARGIN`] times the predicted depth, nor below the deepest penetration seen
/// (parts cannot interpenetrate, so that much is tracking error for certain).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JitterBound {
    /// Scene units: the tracking noise's standard deviation ([`crate::observe::noise::jitter`]).
    pub sigma: f64,
    /// Scene units: the median deepest penetration such noise gives over the penetrating
    /// frames ([`crate::observe::noise::expected_deepest`]).
    pub deepest: f64,
}

impl ToleranceChoice {
    /// The estimate for a recording with `penetration` and `jitter`, in scene units.
    fn estimate(
        penetration: &crate::observe::noise::Penetration,
        jitter: Option<JitterBound>,
        least: f64,
    ) -> f64 {
        let seen = PENETRATION_MARGIN * penetration.depth;
        let predicted = jitter.map_or(seen, |bound| PENETRATION_MARGIN * bound.deepest);
        seen.min(predicted).max(penetration.depth).max(least)
    }

    /// The jitter's bound, when it (not 1.5 × the deepest frame) set the estimate.
    fn set_by_jitter(&self) -> Option<JitterBound> {
        self.jitter.filter(|_| {
            self.source == ToleranceSource::Estimated
                && self.penetration.penetrating > 0
                && self.value < PENETRATION_MARGIN * self.penetration.depth
        })
    }
}

impl ToleranceChoice {
    /// One line: the tolerance and why, e.g. "tolerance 3.509 mm, estimated: 1.5 × the deepest
    /// penetration of the raw poses (2.339 mm at frame 40; 13 of 41 frames penetrate)".
    pub fn describe(&self, unit: &str) -> String {
        let p = &self.penetration;
        let shown = if p.penetrating == 0 {
            format!("no frame of {} penetrates", p.frames)
        } else {
            format!(
                "{} {unit} at frame {}; {} of {} frames penetrate",
                round(p.depth),
                p.frame,
                p.penetrating,
                p.frames
            )
        };
        let value = round(self.value);
        let poses = self.smoothing.poses();
        let line = match self.source {
            ToleranceSource::Given => format!(
                "tolerance {value} {unit}, as given (the deepest penetration of the {poses}: {shown})"
            ),
            ToleranceSource::Scene => format!(
                "tolerance {value} {unit}, the scene's (the deepest penetration of the {poses}: {shown})"
            ),
            ToleranceSource::Estimated if p.penetrating == 0 => {
                format!("tolerance {value} {unit}, estimated: the least apo takes, as {shown}")
            }
            ToleranceSource::Estimated if let Some(bound) = self.set_by_jitter() => {
                let predicted = format!(
                    "{} {unit} for noise of σ {} {unit} over {} penetrating frames",
                    round(bound.deepest),
                    round(bound.sigma),
                    p.penetrating
                );
                if self.value > p.depth {
                    format!(
                        "tolerance {value} {unit}, estimated: {PENETRATION_MARGIN} × the deepest penetration the frames' jitter predicts ({predicted}), as the deepest of the {poses} ({shown}) is beyond it"
                    )
                } else {
                    format!(
                        "tolerance {value} {unit}, estimated: the deepest penetration of the {poses} ({shown}), as the frames' jitter predicts less ({predicted})"
                    )
                }
            }
            ToleranceSource::Estimated => format!(
                "tolerance {value} {unit}, estimated: {PENETRATION_MARGIN} × the deepest penetration of the {poses} ({shown})"
            ),
        };
        match self.smoothing.describe() {
            Some(smoothing) => format!("{line}; {smoothing}"),
            None => line,
        }
    }

    /// The warning for a given or scene tolerance smaller than the penetrations the data show:
    /// contacts that deep are missed. `None` when it fits.
    pub fn too_small(&self, unit: &str) -> Option<(String, String)> {
        let p = &self.penetration;
        (self.source != ToleranceSource::Estimated && self.value < p.depth).then(|| {
            (
                format!(
                    "the tolerance {} {unit} is smaller than the deepest penetration the {} show ({} {unit} at frame {})",
                    round(self.value),
                    self.smoothing.poses(),
                    round(p.depth),
                    p.frame
                ),
                format!(
                    "parts cannot interpenetrate, so that depth is tracking error: a tolerance of {} {unit} would fit (leave it out to have it estimated)",
                    round(PENETRATION_MARGIN * p.depth)
                ),
            )
        })
    }

    /// The choice as JSON, for reports.
    pub fn json(&self) -> serde_json::Value {
        let p = &self.penetration;
        serde_json::json!({
            "value": self.value,
            "source": match self.source {
                ToleranceSource::Given => "given",
                ToleranceSource::Scene => "scene",
                ToleranceSource::Estimated => "estimated",
            },
            "deepest_penetration": {
                "depth": p.depth,
                "frame": p.frame,
                "penetrating_frames": p.penetrating,
                "frames": p.frames,
            },
            "smoothing_window": self.smoothing.window,
            "jitter": self.jitter.map(|j| serde_json::json!({
                "sigma": j.sigma,
                "predicted_deepest_penetration": j.deepest,
            })),
        })
    }
}

/// The held and the environment model as polyhedra.
fn polyhedra(
    demonstration: &crate::observe::Demonstration,
) -> Result<(Polyhedron, Polyhedron), AnalysisError> {
    let polyhedron = |object: &crate::observe::SceneObject| {
        Polyhedron::from_mesh(&object.mesh).map_err(|source| AnalysisError::Geometry {
            model: object.model.clone(),
            source,
        })
    };
    Ok((
        polyhedron(&demonstration.held)?,
        polyhedron(&demonstration.environment)?,
    ))
}

/// Three decimals, no trailing zeros.
fn round(x: f64) -> String {
    let text = format!("{x:.3}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A loaded demonstration with its polyhedra, ready to analyse frame by frame.
#[derive(Debug, Clone)]
pub struct Scene {
    pub demonstration: crate::observe::Demonstration,
    pub analyzer: Analyzer,
}

impl Scene {
    /// Loads a demonstration and builds its polyhedra, with the tolerance of
    /// [`Scene::load_estimating`] (the recording's penetration measured only when it sets it).
    pub fn load(path: &std::path::Path, tolerance: Option<f64>) -> Result<Scene, AnalysisError> {
        let mut demonstration = crate::observe::load(path)?;
        match tolerance.or(demonstration.tolerance) {
            Some(tolerance) => {
                crate::observe::smoothing::smooth(&mut demonstration);
                let (held, environment) = polyhedra(&demonstration)?;
                Scene::assemble(demonstration, held, environment, tolerance)
            }
            None => Scene::from_demonstration(demonstration, None).map(|(scene, _)| scene),
        }
    }

    /// Loads a demonstration and builds its polyhedra: the tolerance is `tolerance` if given,
    /// else the scene's, else estimated from the recording's own penetrations (so that a
    /// program is checked and run at the tolerance it was compiled with); the choice says which
    /// and why.
    pub fn load_estimating(
        path: &std::path::Path,
        tolerance: Option<f64>,
    ) -> Result<(Scene, ToleranceChoice), AnalysisError> {
        Scene::from_demonstration(crate::observe::load(path)?, tolerance)
    }

    /// [`Scene::load_estimating`] for a demonstration already in memory.
    pub fn from_demonstration(
        mut demonstration: crate::observe::Demonstration,
        tolerance: Option<f64>,
    ) -> Result<(Scene, ToleranceChoice), AnalysisError> {
        let sigma = crate::observe::noise::jitter(&demonstration);
        let smoothing = crate::observe::smoothing::smooth(&mut demonstration);
        // The models as polyhedra first: a model that is no solid is reported as such.
        let (held, environment) = polyhedra(&demonstration)?;
        let penetration = crate::observe::noise::penetration(&demonstration)
            .map_err(|error| AnalysisError::OpenMesh(Box::new(error)))?;
        let metre = 1.0 / demonstration.units.in_metres();
        let jitter = sigma
            .filter(|_| smoothing.window == 1)
            .map(|sigma| JitterBound {
                sigma,
                deepest: crate::observe::noise::expected_deepest(sigma, penetration.penetrating),
            });
        let (value, source) = match (tolerance, demonstration.tolerance) {
            (Some(value), _) => (value, ToleranceSource::Given),
            (None, Some(value)) => (value, ToleranceSource::Scene),
            (None, None) => (
                ToleranceChoice::estimate(&penetration, jitter, MINIMUM_TOLERANCE * metre),
                ToleranceSource::Estimated,
            ),
        };
        let choice = ToleranceChoice {
            value,
            source,
            penetration,
            smoothing,
            jitter,
        };
        let scene = Scene::assemble(demonstration, held, environment, value)?;
        Ok((scene, choice))
    }

    fn assemble(
        demonstration: crate::observe::Demonstration,
        held: Polyhedron,
        environment: Polyhedron,
        tolerance: f64,
    ) -> Result<Scene, AnalysisError> {
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(AnalysisError::BadTolerance(tolerance));
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::observe::noise::Penetration;
    use crate::observe::smoothing::Smoothing;

    fn penetration(depth: f64) -> Penetration {
        Penetration {
            depth,
            frame: 15,
            penetrating: 28,
            frames: 65,
        }
    }

    fn bound(deepest: f64) -> Option<JitterBound> {
        Some(JitterBound {
            sigma: 1.0,
            deepest,
        })
    }

    #[test]
    fn the_jitter_caps_an_erratic_deepest_frame_but_never_below_it() {
        let estimate = |depth, jitter| ToleranceChoice::estimate(&penetration(depth), jitter, 0.1);
        // A frame deeper than the noise predicts: 1.5 × the prediction.
        assert!((estimate(3.148, bound(2.242)) - 1.5 * 2.242).abs() < 1e-12);
        // A prediction deeper than the deepest frame changes nothing.
        assert!((estimate(1.875, bound(2.3)) - 1.5 * 1.875).abs() < 1e-12);
        // Nor is the estimate ever below what the parts did penetrate.
        assert!((estimate(3.0, bound(1.0)) - 3.0).abs() < 1e-12);
        // Averaged poses have no bound; a recording without penetration gets the least.
        assert!((estimate(3.148, None) - 1.5 * 3.148).abs() < 1e-12);
        assert!((estimate(0.0, bound(0.0)) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn the_tolerance_line_says_when_the_jitter_set_it() {
        let choice = |value| ToleranceChoice {
            value,
            source: ToleranceSource::Estimated,
            penetration: penetration(3.148),
            smoothing: Smoothing::NONE,
            jitter: bound(2.242),
        };
        let line = choice(3.363).describe("mm");
        assert!(
            line.contains("the deepest penetration the frames' jitter predicts (2.242 mm for noise of σ 1 mm over 28 penetrating frames)")
                && line.contains("(3.148 mm at frame 15; 28 of 65 frames penetrate) is beyond it"),
            "{line}"
        );
        // Where even the deepest frame is beyond 1.5 × the prediction, it is the tolerance.
        let line = choice(3.148).describe("mm");
        assert!(
            line.starts_with("tolerance 3.148 mm, estimated: the deepest penetration of the raw poses (3.148 mm at frame 15")
                && line.ends_with("as the frames' jitter predicts less (2.242 mm for noise of σ 1 mm over 28 penetrating frames)"),
            "{line}"
        );
        let line = choice(1.5 * 3.148).describe("mm");
        assert!(
            line.contains("1.5 × the deepest penetration of the raw poses (3.148 mm at frame 15"),
            "{line}"
        );
    }
}

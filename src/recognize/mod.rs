//! Recognition (docs/recognition.md): from an analysed demonstration to contact states, the DOF
//! transitions between them and the sub-skill statement of each transition, with its parameters.
//!
//! - `segment`: frames → runs of one contact relation → states (cone equivalence, persistence,
//!   merges);
//! - `cone`: equal cones and cone faces of two configurations, compared at one pose;
//! - `singular`: the singular state between two states that are not graph neighbours;
//! - `classify`: DOF transitions per component and the statement table;
//! - `parameters`: directions, axes, centres and force/speed defaults;
//! - `settings`: [`RecognizerSettings`] and the scene's `[compile]` table.
//!
//! [`recognize`] analyses every frame once (the analyzer caches indices per relation); cone
//! comparisons run only where the relation changes (cached per relation pair), singular-state
//! searches only where two states are not neighbours.

mod classify;
mod cone;
mod emit;
mod explain;
mod parameters;
mod segment;
mod settings;
mod singular;

use std::collections::HashMap;
use std::path::PathBuf;

use serde_json::{json, Value};

use crate::analysis::{FrameAnalysis, Scene};
use crate::contact::{ContactKind, ContactSet, Feature};
use crate::dof::{DofError, DofIndices};
use crate::geom::Pose;

pub use classify::{dof_transitions, statement, DofTransition, Evidence, Statement};
pub use emit::{program, ProgramContext};
pub use parameters::StatementParameters;
pub use settings::RecognizerSettings;

use cone::{Configuration, Geometry};
use parameters::End;
use segment::{Equivalence, RunBuilder};

/// A contact state: observed over a range of frames, or inserted (a singular state no frame
/// shows).
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    pub id: usize,
    /// First and last frame number; `None` for an inserted state.
    pub frames: Option<[usize; 2]>,
    pub inserted: bool,
    /// The contacts at `pose`.
    pub contacts: ContactSet,
    pub indices: DofIndices,
    /// The representative pose: the corrected pose of the state's own frame nearest the middle
    /// of its frame range (merged flicker frames excluded); for an inserted state, the singular
    /// configuration found from the geometry; for a free start before a make-contact, the
    /// approach pose (`RecognizerSettings::approach_mm`).
    pub pose: Pose,
}

/// A transition between consecutive states and the statement that programs it.
#[derive(Debug, Clone, PartialEq)]
pub struct Transition {
    pub from: usize,
    pub to: usize,
    /// The first frame of the target state; for an inserted target, of the next observed state.
    pub frame: usize,
    pub translation: DofTransition,
    pub rotation: DofTransition,
    pub statement: Statement,
    pub parameters: StatementParameters,
}

/// Frames merged into a neighbouring state, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Merge {
    pub frames: [usize; 2],
    pub reason: String,
}

/// Contacts within the tolerance that the analyses of consecutive frames did not keep: no
/// pose near the observed one satisfies them with the rest (or with the neighbours' contacts the
/// frames were explained by).
#[derive(Debug, Clone, PartialEq)]
pub struct DroppedContacts {
    pub frames: [usize; 2],
    pub pairs: Vec<(ContactKind, Feature, Feature)>,
}

/// The recognised structure of a demonstration.
#[derive(Debug, Clone, PartialEq)]
pub struct Recognition {
    pub frames: usize,
    pub states: Vec<State>,
    pub transitions: Vec<Transition>,
    pub merged: Vec<Merge>,
    /// Every frame's dropped contacts, consecutive frames with the same ones together.
    pub dropped: Vec<DroppedContacts>,
    /// The first state's pose is the approach pose before the first make-contact (not a frame's).
    pub starts_at_approach: bool,
}

/// Why a demonstration cannot be recognised.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum RecognizeError {
    #[error("{} has no frames to recognise", source_file.display())]
    #[diagnostic(
        code(apo::recognize::no_frames),
        help("a demonstration needs at least one frame in which both objects were observed")
    )]
    NoFrames { source_file: PathBuf },

    #[error("frame {frame} of {}: {source}", source_file.display())]
    #[diagnostic(
        code(apo::recognize::dof),
        help("the contact set of this frame could not be analysed; `apo analyze DEMO --frame N` shows it")
    )]
    Dof {
        frame: usize,
        source_file: PathBuf,
        source: DofError,
    },

    #[error("{}: unknown [compile] setting `{key}`", source_file.display())]
    #[diagnostic(
        code(apo::recognize::unknown_setting),
        help("the [compile] table takes: {known}")
    )]
    UnknownSetting {
        key: String,
        known: String,
        source_file: PathBuf,
    },

    #[error("{}: [compile] setting `{key}` = {value} is not {expected}", source_file.display())]
    #[diagnostic(
        code(apo::recognize::bad_setting),
        help("write e.g. `{key} = 5` in the scene's [compile] table")
    )]
    BadSetting {
        key: String,
        value: String,
        expected: String,
        source_file: PathBuf,
    },
}

fn configuration(analysis: &FrameAnalysis) -> Configuration<'_> {
    Configuration {
        pose: &analysis.corrected,
        contacts: &analysis.contacts,
        indices: &analysis.indices,
    }
}

/// One step between consecutive states, before classification.
struct Step {
    from: usize,
    to: usize,
    frame: usize,
    arrival_pose: Pose,
    arrival_contacts: ContactSet,
    adds_contacts: bool,
    removes_contacts: bool,
}

/// Recognises the contact states, transitions and statements of a scene's demonstration.
pub fn recognize(
    scene: &mut Scene,
    settings: &RecognizerSettings,
) -> Result<Recognition, RecognizeError> {
    recognize_with_progress(scene, settings, &mut |_, _| {})
}

/// [`recognize`], calling `progress(done, total)` as frames are analysed (for a progress bar).
pub fn recognize_with_progress(
    scene: &mut Scene,
    settings: &RecognizerSettings,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Recognition, RecognizeError> {
    let analysed = analyse_frames(scene, settings, progress)?;
    recognize_analysed(scene, &analysed, settings, &[])
}

/// The error of a frame whose contact set could not be analysed.
fn dof_error(
    source_file: &std::path::Path,
    frame: usize,
) -> impl FnOnce(DofError) -> RecognizeError {
    let source_file = source_file.to_path_buf();
    move |source| RecognizeError::Dof {
        frame,
        source_file,
        source,
    }
}

/// Every frame of a demonstration analysed, grouped into runs of one relation, with contacts
/// chosen with their neighbours in time (`explain`): the expensive part of recognition, and
/// the same whatever a repair later merges, so kept for the repairs to segment again.
pub struct AnalysedFrames {
    /// How the frames are segmented, worked out once for the first segmentation and the repairs.
    rules: SegmentationRules,
    runs: Vec<segment::Run>,
    /// The segments of the first segmentation that took a neighbour's explanation.
    explained: Vec<Merge>,
    /// Each relation's feature pairs (to analyse a representative frame onto them again).
    relation_pairs: HashMap<usize, Vec<(ContactKind, Feature, Feature)>>,
}

/// How frames are segmented: the length a rotation counts with, the persistence rule and the
/// geometry cones are compared on.
struct SegmentationRules {
    rotation_length: f64,
    persistence: segment::Persistence,
    held: crate::geom::Polyhedron,
    environment: crate::geom::Polyhedron,
    tolerance: f64,
    cone_tolerance: f64,
}

impl SegmentationRules {
    fn new(scene: &Scene, settings: &RecognizerSettings) -> SegmentationRules {
        let (frames, analyzer) = (&scene.demonstration.frames, &scene.analyzer);
        let held = analyzer.held().clone();
        let rotation_length = settings
            .rotation_length
            .unwrap_or_else(|| half_diagonal(&held));
        let duration = match (
            frames.first().and_then(|f| f.time),
            frames.last().and_then(|f| f.time),
        ) {
            (Some(a), Some(b)) => Some(b - a),
            _ => None,
        };
        let persistence = segment::Persistence {
            threshold: settings.persistence(frames.len(), duration),
            hysteresis: true,
            counted: (duration.is_none() && settings.min_state_frames.is_none())
                .then(|| {
                    distinct_poses(
                        frames,
                        analyzer.settings().tolerance * DISTINCT_POSE,
                        rotation_length,
                    )
                })
                .flatten(),
        };
        SegmentationRules {
            rotation_length,
            persistence,
            held,
            environment: analyzer.environment().clone(),
            tolerance: analyzer.settings().tolerance,
            cone_tolerance: settings.cone_tolerance,
        }
    }

    fn motion<'f>(&self, frames: &'f [crate::observe::Frame]) -> segment::Motion<'f> {
        segment::Motion {
            frames,
            rotation_length: self.rotation_length,
            reach: TURNING_REACH * self.tolerance,
        }
    }

    fn geometry(&self) -> Geometry<'_> {
        Geometry {
            held: &self.held,
            environment: &self.environment,
            tolerance: self.tolerance,
            cone_tolerance: self.cone_tolerance,
        }
    }
}

/// Analyses every frame of `scene`, calling `progress(done, total)` as it goes, and chooses
/// contacts with their neighbours in time over a first segmentation.
pub fn analyse_frames(
    scene: &mut Scene,
    settings: &RecognizerSettings,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<AnalysedFrames, RecognizeError> {
    let rules = SegmentationRules::new(scene, settings);
    let Scene {
        demonstration,
        analyzer,
    } = scene;
    let frames = &demonstration.frames;
    if frames.is_empty() {
        return Err(RecognizeError::NoFrames {
            source_file: demonstration.source.clone(),
        });
    }
    let poses: Vec<Pose> = frames.iter().map(|f| f.held_in_environment).collect();
    let analyses = analyzer
        .analyze_all(&poses, &mut |done| progress(done, frames.len()))
        .map_err(|(index, error)| dof_error(&demonstration.source, frames[index].number)(error))?;
    let mut builder = RunBuilder::default();
    for (index, analysis) in analyses.into_iter().enumerate() {
        builder.push(index, analysis);
    }
    progress(frames.len(), frames.len());
    let (runs, builder) = builder.split();
    let mut equivalence = Equivalence::new(rules.geometry());
    let number = |index: usize| frames[index].number;
    let first = segment::Persistence {
        hysteresis: false,
        ..rules.persistence.clone()
    };
    let motion = rules.motion(frames);
    let (segments, _) = segment::segment(&runs, &mut equivalence, &first, &motion, &[], number);
    let recording = explain::Recording {
        frames,
        rotation_length: rules.rotation_length,
    };
    let (runs, explained, relation_pairs) = explain::explain(
        runs, &segments, builder, analyzer, &recording,
    )
    .map_err(|(index, error)| dof_error(&demonstration.source, frames[index].number)(error))?;
    Ok(AnalysedFrames {
        rules,
        runs,
        explained,
        relation_pairs,
    })
}

/// Recognition from frames already analysed (by [`analyse_frames`] on the same scene with the
/// same settings), with the states that hold the frames numbered in `absorbed` merged into their
/// preceding state (the following one for the first): how `apo compile` repairs a program that
/// `apo check` rejects for one of its states.
pub fn recognize_analysed(
    scene: &mut Scene,
    analysed: &AnalysedFrames,
    settings: &RecognizerSettings,
    absorbed: &[usize],
) -> Result<Recognition, RecognizeError> {
    let Scene {
        demonstration,
        analyzer,
    } = scene;
    let frames = &demonstration.frames;
    let dof_error = |frame: usize| dof_error(&demonstration.source, frame);
    let AnalysedFrames {
        rules,
        runs,
        explained,
        relation_pairs,
    } = analysed;
    let rotation_length = rules.rotation_length;
    let geometry = rules.geometry();
    let mut equivalence = Equivalence::new(geometry);
    let number = |index: usize| frames[index].number;
    let absorbed: Vec<usize> = absorbed
        .iter()
        .filter_map(|&n| frames.iter().position(|f| f.number == n))
        .collect();
    let (segments, mut merged) = segment::segment(
        runs,
        &mut equivalence,
        &rules.persistence,
        &rules.motion(frames),
        &absorbed,
        number,
    );
    merged.extend(explained.iter().cloned());
    merged.sort_by_key(|m| m.frames);
    let dropped = dropped_contacts(runs, number);

    // Each state is the pose the program writes, analysed as `apo check` will analyse it: by a
    // fresh analyzer, state by state (its per-relation cache filling as the checker's does). A
    // relation's ranks can differ between poses a few thousandths of a degree apart, so neither
    // the representative frame's exact pose nor the indices cached at the frame that showed the
    // relation first will do (the 360 Hz t-slot's slot state was rejected and repaired away).
    let millimetres_per_unit = demonstration.units.in_metres() * 1e3;
    let mut as_checked = crate::analysis::Analyzer::new(
        analyzer.held().clone(),
        analyzer.environment().clone(),
        *analyzer.settings(),
    );
    let mut states: Vec<State> = Vec::new();
    let mut steps: Vec<Step> = Vec::new();
    for (k, seg) in segments.iter().enumerate() {
        let (run, middle) = segment::representative(runs, seg);
        let frame = &frames[middle];
        let onto = run
            .and_then(|r| runs[r].explained_by)
            .and_then(|relation| relation_pairs.get(&relation));
        let explained = match onto {
            Some(pairs) => analyzer
                .analyze_onto(&frame.held_in_environment, pairs)
                .map_err(dof_error(frame.number))?,
            None => None,
        };
        let analysis = match explained {
            Some(analysis) => analysis,
            None => analyzer
                .analyze(&frame.held_in_environment)
                .map_err(dof_error(frame.number))?,
        };
        let pose = emit::as_written(&analysis.corrected, millimetres_per_unit);
        let checked = as_checked.analyze(&pose).map_err(dof_error(frame.number))?;
        states.push(State {
            id: states.len(),
            frames: Some([number(seg.first), number(seg.last)]),
            inserted: false,
            contacts: checked.contacts,
            indices: checked.indices,
            pose,
        });
        let Some(next) = segments.get(k + 1) else {
            break;
        };
        let (Some(&a), Some(&b)) = (seg.members.last(), next.members.first()) else {
            continue;
        };
        let (last, first) = (&runs[a].last_analysis, &runs[b].first_analysis);
        let adds_contacts = geometry.contained(configuration(first), configuration(last));
        let removes_contacts = geometry.contained(configuration(last), configuration(first));
        let from = states.len() - 1;
        let target_frame = number(next.first);
        // An observed singular state is itself the step between its neighbours.
        let singular_end = !last.contacts.groups.is_empty() || !first.contacts.groups.is_empty();
        if !adds_contacts && !removes_contacts && !singular_end {
            let found = singular::find(analyzer, configuration(last), configuration(first))
                .map_err(dof_error(target_frame))?;
            if let Some(found) = found {
                let id = states.len();
                steps.push(Step {
                    from,
                    to: id,
                    frame: target_frame,
                    arrival_pose: found.pose,
                    arrival_contacts: found.contacts.clone(),
                    adds_contacts: false,
                    removes_contacts: false,
                });
                states.push(State {
                    id,
                    frames: None,
                    inserted: true,
                    contacts: found.contacts,
                    indices: found.indices,
                    pose: found.pose,
                });
                steps.push(Step {
                    from: id,
                    to: id + 1,
                    frame: target_frame,
                    arrival_pose: first.corrected,
                    arrival_contacts: first.contacts.clone(),
                    adds_contacts: false,
                    removes_contacts: false,
                });
                continue;
            }
        }
        steps.push(Step {
            from,
            to: from + 1,
            frame: target_frame,
            arrival_pose: first.corrected,
            arrival_contacts: first.contacts.clone(),
            adds_contacts,
            removes_contacts,
        });
    }

    let metres_per_unit = demonstration.units.in_metres();
    let first_arrival = steps.first().map(|step| step.arrival_pose);
    // A run verifies states at the scene's tolerance, at most the interpreter's (an arm
    // measures its pose better than a tracker): a depart opens its contacts by more than that.
    let verified = crate::contact::STATE_TOLERANCE_MM * 1e-3 / metres_per_unit;
    let depart_clearance = DEPART_CLEARANCE * analyzer.settings().tolerance.min(verified);
    let mut transitions = Vec::with_capacity(steps.len());
    for step in steps {
        let (source, target) = (&states[step.from], &states[step.to]);
        let [translation, rotation] = dof_transitions(&source.indices, &target.indices);
        let measured = parameters::measure(
            End {
                pose: &source.pose,
                contacts: &source.contacts,
            },
            End {
                pose: &step.arrival_pose,
                contacts: &step.arrival_contacts,
            },
            &target.contacts,
            depart_clearance,
        )
        .map_err(dof_error(step.frame))?;
        let evidence = Evidence {
            translation: measured.restricted_translation,
            rotation: measured.restricted_rotation * rotation_length,
            adds_contacts: step.adds_contacts,
            removes_contacts: step.removes_contacts,
        };
        let statement = statement(
            &source.indices,
            &target.indices,
            [translation, rotation],
            &evidence,
        );
        transitions.push(Transition {
            from: step.from,
            to: step.to,
            frame: step.frame,
            translation,
            rotation,
            statement,
            parameters: parameters::parameters(statement, &measured, settings, metres_per_unit),
        });
    }

    let approach = settings.approach_mm * 1e-3 / metres_per_unit;
    let mut starts_at_approach = false;
    if let (Some(first), Some(arrival)) = (segments.first(), first_arrival) {
        let poses: Vec<&Pose> = (first.first..=first.last)
            .map(|i| &frames[i].held_in_environment)
            .collect();
        starts_at_approach =
            start_at_approach(&mut states, &mut transitions, &poses, &arrival, approach);
    }
    Ok(Recognition {
        frames: frames.len(),
        states,
        transitions,
        merged,
        dropped,
        starts_at_approach,
    })
}

/// A short segment's incoming and outgoing motion are measured this many tolerances from its
/// ends: well beyond the noise the tolerance allows for, so that noise cannot fake a turn.
const TURNING_REACH: f64 = 2.0;

/// A `depart` goes far enough that the contacts it breaks open by this many of the tolerances
/// a run verifies states at.
const DEPART_CLEARANCE: f64 = 2.0;

/// Without frame times, in a stream whose typical step is below this many tolerances (a dense
/// stream, not a list of snapshots), a frame counts towards a state's persistence only when its
/// pose moved by more than that from the last counted frame: a snapshot held in front of the
/// tracker for many frames, which differ by fresh noise only, counts once.
const DISTINCT_POSE: f64 = 0.5;

/// Prefix sums of the frames that count (see [`DISTINCT_POSE`]), or `None` when the frames are
/// sparse snapshots (their median step is above `threshold`) and every frame counts. A step is
/// the translation plus the displacement the rotation causes at `rotation_length`.
fn distinct_poses(
    frames: &[crate::observe::Frame],
    threshold: f64,
    rotation_length: f64,
) -> Option<Vec<usize>> {
    let step = |a: &Pose, b: &Pose| displacement(a, b, rotation_length);
    let mut steps: Vec<f64> = frames
        .windows(2)
        .map(|w| step(&w[0].held_in_environment, &w[1].held_in_environment))
        .collect();
    if steps.is_empty() {
        return None;
    }
    let middle = steps.len() / 2;
    let (_, median, _) = steps.select_nth_unstable_by(middle, f64::total_cmp);
    if *median > threshold {
        return None;
    }
    let mut prefix = Vec::with_capacity(frames.len() + 1);
    prefix.push(0);
    let mut last: Option<&Pose> = None;
    for frame in frames {
        let pose = &frame.held_in_environment;
        let moved = last.is_none_or(|last| step(pose, last) > threshold);
        if moved {
            last = Some(pose);
        }
        prefix.push(prefix[prefix.len() - 1] + usize::from(moved));
    }
    Some(prefix)
}

/// A feature pair as programs and reports write it: `VF v7-f7`.
fn pair_name((kind, held, environment): &(ContactKind, Feature, Feature)) -> String {
    format!("{kind:?} {held}-{environment}")
}

/// How far apart two poses are: the translation plus the displacement the rotation between them
/// causes at `rotation_length`.
fn displacement(a: &Pose, b: &Pose, rotation_length: f64) -> f64 {
    (a.translation.vector - b.translation.vector).norm()
        + a.rotation.angle_to(&b.rotation) * rotation_length
}

/// The dropped-contact records of all runs, with frame numbers.
fn dropped_contacts(
    runs: &[segment::Run],
    number: impl Fn(usize) -> usize,
) -> Vec<DroppedContacts> {
    runs.iter()
        .flat_map(|run| &run.dropped)
        .map(|d| DroppedContacts {
            frames: [number(d.first), number(d.last)],
            pairs: d.pairs.clone(),
        })
        .collect()
}

/// A program that starts in free space with a make-contact starts `approach` (scene units) back
/// from the first contact state's pose, in that state's orientation: the demonstrator's free
/// motion also turns the part, which a translating make-contact does not. The direction is the
/// demonstrated final approach: the chord from the last free frame (of `free_poses`, observed)
/// at least `approach` from the `arrival` pose to it — the average over the whole free motion
/// would come in from wherever the demonstration began. Whether the start was moved.
fn start_at_approach(
    states: &mut [State],
    transitions: &mut [Transition],
    free_poses: &[&Pose],
    arrival: &Pose,
    approach: f64,
) -> bool {
    let Some(first) = transitions.first_mut() else {
        return false;
    };
    if first.statement != Statement::MakeContact || !states[first.from].contacts.contacts.is_empty()
    {
        return false;
    }
    let chord = |pose: &&Pose| arrival.translation.vector - pose.translation.vector;
    let direction = free_poses
        .iter()
        .rev()
        .map(chord)
        .find(|d| d.norm() >= approach)
        .or_else(|| free_poses.first().map(chord))
        .and_then(|d| d.try_normalize(1e-9))
        .or(first.parameters.direction);
    let Some(direction) = direction else {
        return false;
    };
    first.parameters.direction = Some(direction);
    let target = states[first.to].pose;
    states[first.from].pose = Pose::from_parts(
        crate::geom::na::Translation3::from(target.translation.vector - direction * approach),
        target.rotation,
    );
    true
}

/// Half the diagonal of a polyhedron's bounding box.
fn half_diagonal(shape: &crate::geom::Polyhedron) -> f64 {
    let mut low = crate::geom::Vector::repeat(f64::INFINITY);
    let mut high = crate::geom::Vector::repeat(f64::NEG_INFINITY);
    for v in &shape.vertices {
        low = low.inf(&v.coords);
        high = high.sup(&v.coords);
    }
    let diagonal = (high - low).norm();
    if diagonal.is_finite() && diagonal > 0.0 {
        diagonal / 2.0
    } else {
        1.0
    }
}

impl Recognition {
    /// The statements in order.
    pub fn statements(&self) -> Vec<Statement> {
        self.transitions.iter().map(|t| t.statement).collect()
    }

    /// The report (docs/formats.md): frames, states, transitions and merges.
    pub fn report_json(&self) -> Value {
        let states: Vec<Value> = self
            .states
            .iter()
            .map(|s| {
                json!({
                    "id": s.id,
                    "frames": s.frames,
                    "inserted": s.inserted,
                    "contacts": crate::json::contacts(&s.contacts, Some(6)),
                    "indices": crate::json::indices(&s.indices),
                })
            })
            .collect();
        let transitions: Vec<Value> = self
            .transitions
            .iter()
            .map(|t| {
                json!({
                    "from": t.from,
                    "to": t.to,
                    "frame": t.frame,
                    "translation": t.translation.as_str(),
                    "rotation": t.rotation.as_str(),
                    "statement": t.statement.as_str(),
                })
            })
            .collect();
        let merged: Vec<Value> = self
            .merged
            .iter()
            .map(|m| json!({"frames": m.frames, "reason": m.reason}))
            .collect();
        let dropped: Vec<Value> = self
            .dropped
            .iter()
            .map(|d| {
                let pairs: Vec<String> = d.pairs.iter().map(pair_name).collect();
                json!({"frames": d.frames, "contacts": pairs})
            })
            .collect();
        json!({
            "frames": self.frames,
            "states": states,
            "transitions": transitions,
            "merged": merged,
            "dropped": dropped,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::na;
    use crate::observe::Frame;

    fn frames(poses: &[Pose]) -> Vec<Frame> {
        poses
            .iter()
            .enumerate()
            .map(|(i, pose)| Frame {
                number: i + 1,
                time: None,
                held_world: *pose,
                environment_world: Pose::identity(),
                held_in_environment: *pose,
            })
            .collect()
    }

    #[test]
    fn a_snapshot_held_for_many_noisy_frames_counts_once_in_a_dense_stream() {
        // Two snapshots 10 mm apart, each held for 50 frames with 0.05 mm of jitter.
        let poses: Vec<Pose> = (0..100)
            .map(|i| {
                let jitter = 0.05 * ((i * 7919 % 13) as f64 / 13.0 - 0.5);
                let x = if i < 50 { 0.0 } else { 10.0 };
                Pose::translation(x + jitter, jitter, 0.0)
            })
            .collect();
        let counted = distinct_poses(&frames(&poses), 0.5, 50.0).expect("a dense stream");
        assert_eq!(counted.len(), 101);
        assert_eq!(counted[50], 1, "the first snapshot counts once");
        assert_eq!(counted[100], 2, "the second once more");
    }

    #[test]
    fn sparse_snapshots_all_count() {
        let poses: Vec<Pose> = (0..6)
            .map(|i| {
                Pose::from_parts(
                    na::Translation3::new(3.0 * i as f64, 0.0, 0.0),
                    na::UnitQuaternion::identity(),
                )
            })
            .collect();
        assert_eq!(distinct_poses(&frames(&poses), 0.5, 50.0), None);
    }
}

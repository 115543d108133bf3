//! Segmentation: frames → runs of one contact relation → states.
//!
//! 1. Consecutive frames with the same [`ContactRelation`] form a *run* (the relation is interned,
//!    so a frame costs one hash lookup after its analysis).
//! 2. Adjacent runs whose relations are the same contact state — equal cones, compared at one
//!    pose (see `cone`) — are joined into one *segment*. The comparison runs only where the
//!    relation changes and is cached per pair of relations.
//! 3. Persistence: a segment is a state only if some stretch of its member runs holds more of
//!    its own frames (those of its member runs, not flickers merged into it) than of other
//!    relations' by the persistence (a flicker that only lost some of the state's contacts
//!    counts neither way). That is hysteresis: a relation that only alternates with
//!    its neighbour's, as a pose dwelling at a boundary does under noise, does not become a
//!    state however long it dwells, and a new state must win the persistence's worth of frames
//!    over the old. Without frame times only frames that moved from the last counted one are
//!    counted ([`Persistence`]), so that a snapshot held for many frames counts once. The
//!    segment that is not a state with the fewest own frames is merged first (ties: the
//!    earliest): into both neighbours when they are the same state (a flicker inside a run),
//!    else into the preceding segment (the following one for the first), so that the next
//!    state starts at its first persistent frame. Every merge is recorded with its frames and
//!    the reason.
//!
//! 4. Turning back: a segment too short to persist is a state all the same when the motion
//!    turns back in it (the demonstrator touched and left: a goal reached, not a configuration
//!    passed through) — the motion into it and out of it, each measured over a reach of a few
//!    tolerances, point apart by more than a right angle; it has contacts that the frames at
//!    either end of the reach lack; and that whole neighbourhood lasts less than the persistence
//!    (a pose dwelling at a boundary, whose flickers may also look so, stays there longer).
//!
//! A segment keeps the runs that are its own (*members*), not the flickers merged into it: its
//! boundary configurations (first and last member frame) and its representative frame (the
//! member frame nearest the middle of its frame range) come from members only.

use std::collections::HashMap;

use crate::analysis::FrameAnalysis;
use crate::contact::{ContactKind, ContactRelation, Feature};
use crate::geom::na;
use crate::observe::Frame;

use super::cone::{Configuration, Geometry};
use super::Merge;

type Pair = (ContactKind, Feature, Feature);

/// Consecutive frames (by index into the demonstration's frames) with one relation.
#[derive(Debug, Clone)]
pub(crate) struct Run {
    pub relation: usize,
    pub first: usize,
    pub last: usize,
    pub first_analysis: FrameAnalysis,
    pub last_analysis: FrameAnalysis,
    /// The neighbouring relation whose contacts explain the run's frames (`explain`), when its
    /// frames were analysed onto it rather than on their own.
    pub explained_by: Option<usize>,
    /// The contacts within the tolerance that the frames' analyses did not keep.
    pub dropped: Vec<Dropped>,
}

/// Consecutive frames (indices) whose analyses dropped the same pairs.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Dropped {
    pub first: usize,
    pub last: usize,
    pub pairs: Vec<Pair>,
}

/// Builds runs from analysed frames streamed in order.
#[derive(Default, Clone)]
pub(crate) struct RunBuilder {
    relations: HashMap<ContactRelation, usize>,
    runs: Vec<Run>,
    previous: Option<(usize, FrameAnalysis)>,
}

impl RunBuilder {
    /// The number of a relation, the same for the same relation throughout.
    pub(crate) fn intern(&mut self, relation: ContactRelation) -> usize {
        let next_id = self.relations.len();
        *self.relations.entry(relation).or_insert(next_id)
    }

    pub(crate) fn push(&mut self, index: usize, analysis: FrameAnalysis) {
        self.push_explained(index, analysis, None);
    }

    /// [`Self::push`] of a frame analysed onto the relation `explained_by`.
    pub(crate) fn push_explained(
        &mut self,
        index: usize,
        analysis: FrameAnalysis,
        explained_by: Option<usize>,
    ) {
        let id = self.intern(analysis.contacts.relation());
        let dropped = (!analysis.dropped.is_empty()).then(|| Dropped {
            first: index,
            last: index,
            pairs: analysis.dropped.clone(),
        });
        match self.runs.last_mut() {
            Some(run) if run.relation == id => {
                run.last = index;
                run.explained_by = run.explained_by.or(explained_by);
                self.previous = Some((index, analysis));
            }
            _ => {
                self.close();
                self.runs.push(Run {
                    relation: id,
                    first: index,
                    last: index,
                    first_analysis: analysis.clone(),
                    last_analysis: analysis.clone(),
                    explained_by,
                    dropped: Vec::new(),
                });
                self.previous = Some((index, analysis));
            }
        }
        if let (Some(run), Some(dropped)) = (self.runs.last_mut(), dropped) {
            push_dropped(&mut run.dropped, dropped);
        }
    }

    /// A run kept whole, joined to the last one when they share a relation.
    pub(crate) fn push_run(&mut self, run: Run) {
        self.close();
        match self.runs.last_mut() {
            Some(last) if last.relation == run.relation => {
                last.last = run.last;
                last.last_analysis = run.last_analysis;
                last.explained_by = last.explained_by.or(run.explained_by);
                for dropped in run.dropped {
                    push_dropped(&mut last.dropped, dropped);
                }
            }
            _ => self.runs.push(run),
        }
    }

    /// Stores the last frame's analysis in the run it ended.
    fn close(&mut self) {
        if let (Some(run), Some((index, analysis))) = (self.runs.last_mut(), self.previous.take()) {
            if run.last == index {
                run.last_analysis = analysis;
            }
        }
    }

    pub(crate) fn finish(mut self) -> Vec<Run> {
        self.close();
        self.runs
    }

    /// The runs so far and a builder that keeps numbering relations as this one did.
    pub(crate) fn split(mut self) -> (Vec<Run>, RunBuilder) {
        self.close();
        let runs = std::mem::take(&mut self.runs);
        (runs, self)
    }
}

/// Consecutive frames that dropped the same pairs make one record.
fn push_dropped(records: &mut Vec<Dropped>, dropped: Dropped) {
    match records.last_mut() {
        Some(last) if last.last + 1 == dropped.first && last.pairs == dropped.pairs => {
            last.last = dropped.last;
        }
        _ => records.push(dropped),
    }
}

/// How long a segment must last to be a state of its own.
#[derive(Debug, Clone)]
pub(crate) struct Persistence {
    /// The shortest state, in counted frames.
    pub threshold: usize,
    /// Whether a state must also win the persistence over the relations it alternates with
    /// (the final segmentation); without, its own frames alone count (the first segmentation,
    /// whose short segments `explain` re-examines).
    pub hysteresis: bool,
    /// Without frame times: how many of the frames before each index are counted (a prefix
    /// sum; a frame is counted when it moved from the last counted one). `None`: every frame.
    pub counted: Option<Vec<usize>>,
}

impl Persistence {
    /// How many frames of `first..=last` count.
    fn length(&self, first: usize, last: usize) -> usize {
        match &self.counted {
            Some(prefix) => prefix[last + 1] - prefix[first],
            None => last - first + 1,
        }
    }

    fn unit(&self) -> &'static str {
        if self.counted.is_some() {
            "distinct poses"
        } else {
            "frames"
        }
    }
}

/// The demonstrated motion, to tell a short segment the motion turns back in (module docs, 4).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Motion<'f> {
    pub frames: &'f [Frame],
    /// Scene units per radian: how far a rotation moves the held part.
    pub rotation_length: f64,
    /// Scene units: how far from a segment's ends its incoming and outgoing motion is measured.
    pub reach: f64,
}

impl Motion<'_> {
    /// The held part's motion from frame `from` to frame `to` (indices): the translation and the
    /// rotation vector at the rotation length.
    fn between(&self, from: usize, to: usize) -> na::Vector6<f64> {
        let (a, b) = (
            &self.frames[from].held_in_environment,
            &self.frames[to].held_in_environment,
        );
        let turn = (b.rotation * a.rotation.inverse()).scaled_axis() * self.rotation_length;
        let shift = b.translation.vector - a.translation.vector;
        na::Vector6::new(shift.x, shift.y, shift.z, turn.x, turn.y, turn.z)
    }

    /// Whether the motion turns back in `segment` (module docs, 4).
    fn turns_back_in(&self, runs: &[Run], segment: &Segment, persistence: &Persistence) -> bool {
        let (first, last) = (segment.first, segment.last);
        let far = |from: usize, i: usize| self.between(from, i).norm() >= self.reach;
        // The neighbourhood's frames, counted raw: a dwell is long however little it moves. So
        // the reach's ends are looked for only within the persistence (a 360 Hz dwell spent
        // most of recognition looking further).
        let window = persistence.threshold;
        let earliest = (last + 1).saturating_sub(window);
        let Some(before) = (earliest..first).rev().find(|&i| far(first, i)) else {
            return false;
        };
        let latest = (before + window).min(self.frames.len().saturating_sub(1));
        let Some(after) = (last + 1..=latest).find(|&i| far(last, i)) else {
            return false;
        };
        if self.between(before, first).dot(&self.between(last, after)) >= 0.0 {
            return false;
        }
        let run_at = |i: usize| &runs[runs.partition_point(|run| run.last < i)];
        let own = &runs[segment.members[0]].first_analysis.contacts;
        let lacks = |i: usize| {
            let there = &run_at(i).first_analysis.contacts;
            own.contacts
                .iter()
                .any(|c| !there.contacts.iter().any(|t| t.pair() == c.pair()))
        };
        lacks(before) && lacks(after)
    }
}

/// Frames `first..=last` (indices) with the runs that are the state's own.
#[derive(Debug, Clone)]
pub(crate) struct Segment {
    pub first: usize,
    pub last: usize,
    pub members: Vec<usize>,
    /// How many frames the member runs hold: what persistence is judged on, so that flickers
    /// merged into a short segment do not make it persistent.
    own: usize,
    /// Whether some stretch of member runs holds the persistence in own frames more than in
    /// frames of other relations.
    persistent: bool,
}

impl Segment {
    fn new(runs: &[Run], members: Vec<usize>, persistence: &Persistence) -> Segment {
        let length = |m: usize| persistence.length(runs[m].first, runs[m].last);
        let mut segment = Segment {
            first: runs[members[0]].first,
            last: runs[members[members.len() - 1]].last,
            own: members.iter().map(|&m| length(m)).sum(),
            members,
            persistent: false,
        };
        segment.persistent = segment.has_persistent_stretch(runs, persistence);
        segment
    }

    fn len(&self) -> usize {
        self.last - self.first + 1
    }

    /// Whether some stretch of member runs holds more own frames than frames of other
    /// relations by the persistence (the best stretch by Kadane's maximum-sum scan: own frames
    /// count for it, the flickers between them against it).
    fn has_persistent_stretch(&self, runs: &[Run], persistence: &Persistence) -> bool {
        let threshold = persistence.threshold;
        if self.own < threshold || !persistence.hysteresis {
            return self.own >= threshold;
        }
        let (mut best, mut here) = (0usize, 0usize);
        let mut previous: Option<usize> = None;
        for &m in &self.members {
            let run = &runs[m];
            // A flicker that only lost some of the state's contacts (noise lifting one past
            // the tolerance) is no evidence against it.
            let gap: usize = previous
                .map_or(0..0, |p| p + 1..m)
                .filter(|&r| !lost_contacts_only(&runs[r], run))
                .map(|r| persistence.length(runs[r].first, runs[r].last))
                .sum();
            here = here.saturating_sub(gap) + persistence.length(run.first, run.last);
            best = best.max(here);
            previous = Some(m);
        }
        best >= threshold
    }
}

/// Whether `flicker`'s contacts are some of `state`'s (by feature pair).
fn lost_contacts_only(flicker: &Run, state: &Run) -> bool {
    let own = &state.first_analysis.contacts.contacts;
    flicker
        .first_analysis
        .contacts
        .contacts
        .iter()
        .all(|c| own.iter().any(|o| o.pair() == c.pair()))
}

fn configuration(analysis: &FrameAnalysis) -> Configuration<'_> {
    Configuration {
        pose: &analysis.corrected,
        contacts: &analysis.contacts,
        indices: &analysis.indices,
    }
}

/// Equivalence of run relations across a boundary, cached per (earlier, later) relation pair.
pub(crate) struct Equivalence<'g> {
    geometry: Geometry<'g>,
    cache: HashMap<(usize, usize), bool>,
}

impl<'g> Equivalence<'g> {
    pub(crate) fn new(geometry: Geometry<'g>) -> Self {
        Equivalence {
            geometry,
            cache: HashMap::new(),
        }
    }

    /// Whether the state ending with run `a` continues in run `b`.
    fn runs(&mut self, a: &Run, b: &Run) -> bool {
        if a.relation == b.relation {
            return true;
        }
        let key = (a.relation.min(b.relation), a.relation.max(b.relation));
        if let Some(&known) = self.cache.get(&key) {
            return known;
        }
        let same = self.geometry.equivalent(
            configuration(&a.last_analysis),
            configuration(&b.first_analysis),
        );
        self.cache.insert(key, same);
        same
    }

    fn segments(&mut self, runs: &[Run], a: &Segment, b: &Segment) -> bool {
        match (a.members.last(), b.members.first()) {
            (Some(&x), Some(&y)) => self.runs(&runs[x], &runs[y]),
            _ => false,
        }
    }
}

/// Segments of `runs` (see the module docs), with the merges made; then the segment holding each
/// frame of `absorbed` (indices) is merged into its neighbour as a repair. `number` maps a frame
/// index to its frame number for the merge records.
pub(crate) fn segment(
    runs: &[Run],
    equivalence: &mut Equivalence,
    persistence: &Persistence,
    motion: &Motion,
    absorbed: &[usize],
    number: impl Fn(usize) -> usize,
) -> (Vec<Segment>, Vec<Merge>) {
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, run) in runs.iter().enumerate() {
        match groups.last_mut() {
            Some(members) if equivalence.runs(&runs[members[members.len() - 1]], run) => {
                members.push(i);
            }
            _ => groups.push(vec![i]),
        }
    }
    let mut segments: Vec<Segment> = groups
        .into_iter()
        .map(|members| Segment::new(runs, members, persistence))
        .collect();

    let mut merged = Vec::new();
    // Whether the motion turns back in a segment, by its frames (merges change them).
    let mut turning: HashMap<(usize, usize), bool> = HashMap::new();
    while segments.len() > 1 {
        let Some(i) = (0..segments.len())
            .filter(|&i| {
                let s = &segments[i];
                !s.persistent
                    && !*turning
                        .entry((s.first, s.last))
                        .or_insert_with(|| motion.turns_back_in(runs, s, persistence))
            })
            .min_by_key(|&i| (segments[i].own, i))
        else {
            break;
        };
        let flicker = segments[i].clone();
        let (threshold, unit) = (persistence.threshold, persistence.unit());
        let frames = [number(flicker.first), number(flicker.last)];
        let count = flicker.len();
        let plural = if count == 1 { "" } else { "s" };
        let why = if flicker.own < threshold {
            format!("shorter than the persistence of {threshold} {unit}")
        } else {
            format!(
                "alternating with other relations: no stretch of it holds {threshold} {unit} \
                 more of its own than of theirs"
            )
        };
        let last = segments.len() - 1;
        let reason = if i > 0
            && i < last
            && equivalence.segments(runs, &segments[i - 1], &segments[i + 1])
        {
            let next = segments.remove(i + 1);
            segments.remove(i);
            let before = &mut segments[i - 1];
            let mut members = std::mem::take(&mut before.members);
            members.extend(next.members);
            // Its frames may reach past its members, over flickers merged into it.
            *before = Segment {
                first: before.first,
                last: next.last,
                ..Segment::new(runs, members, persistence)
            };
            format!(
                "{count} frame{plural} of another contact relation inside one contact state \
                 ({why}): a flicker"
            )
        } else if i > 0 {
            segments.remove(i);
            segments[i - 1].last = flicker.last;
            format!(
                "{count} frame{plural} of another contact relation, {why}: merged into the \
                 preceding state"
            )
        } else {
            segments.remove(0);
            segments[0].first = flicker.first;
            format!(
                "{count} frame{plural} of another contact relation, {why}: merged into the \
                 following state"
            )
        };
        merged.push(Merge { frames, reason });
    }
    for &frame in absorbed {
        let Some(i) = segments
            .iter()
            .position(|s| s.first <= frame && frame <= s.last)
            .filter(|_| segments.len() > 1)
        else {
            continue;
        };
        let state = segments.remove(i);
        let frames = [number(state.first), number(state.last)];
        let into = if i > 0 {
            segments[i - 1].last = state.last;
            "preceding"
        } else {
            segments[0].first = state.first;
            "following"
        };
        merged.push(Merge {
            frames,
            reason: format!(
                "merged into the {into} state to repair the program: `apo check` rejected the \
                 state of these frames"
            ),
        });
    }
    merged.sort_by_key(|m| m.frames);
    (segments, merged)
}

/// The member frame (index) nearest the middle of a segment's frame range, with its run.
pub(crate) fn representative(runs: &[Run], segment: &Segment) -> (Option<usize>, usize) {
    let middle = (segment.first + segment.last) / 2;
    segment
        .members
        .iter()
        .map(|&m| (Some(m), middle.clamp(runs[m].first, runs[m].last)))
        .min_by_key(|&(_, f)| f.abs_diff(middle))
        .unwrap_or((None, segment.first))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{Contact, ContactSet};
    use crate::dof::{DofIndices, Triple};
    use crate::geom::{na, Point, Pose, Vector};

    /// A frame whose contacts are held vertices `vertices` on environment face 0.
    fn analysis(vertices: &[usize]) -> FrameAnalysis {
        let contacts = vertices
            .iter()
            .map(|&v| Contact {
                kind: ContactKind::VF,
                held_feature: Feature::Vertex(v),
                env_feature: Feature::Face(0),
                point: Point::new(v as f64, 0.0, 0.0),
                normal: na::Unit::new_normalize(Vector::z()),
                gap: 0.0,
                group: None,
            })
            .collect();
        let free = Triple {
            maintaining: 3,
            detaching: 0,
            constraining: 0,
        };
        FrameAnalysis {
            observed: Pose::identity(),
            corrected: Pose::identity(),
            contacts: ContactSet {
                contacts,
                groups: Vec::new(),
            },
            dropped: Vec::new(),
            indices: DofIndices {
                translation: free,
                rotation: free,
                restricted: [0, 0],
                singular: [0, 0],
            },
        }
    }

    /// Ten-frame runs: the state's relation (vertices 0, 1, 2) alternating with `flicker`.
    fn alternating(flicker: &[usize]) -> Vec<Run> {
        (0..5)
            .map(|k| {
                let vertices: &[usize] = if k % 2 == 0 { &[0, 1, 2] } else { flicker };
                Run {
                    relation: k % 2,
                    first: 10 * k,
                    last: 10 * k + 9,
                    first_analysis: analysis(vertices),
                    last_analysis: analysis(vertices),
                    explained_by: None,
                    dropped: Vec::new(),
                }
            })
            .collect()
    }

    fn persistence(threshold: usize) -> Persistence {
        Persistence {
            threshold,
            hysteresis: true,
            counted: None,
        }
    }

    #[test]
    fn flickers_of_other_contacts_count_against_a_state_but_its_own_lost_contacts_do_not() {
        // 30 own frames in three runs of 10, against a persistence of 25: flickers touching
        // another vertex leave no stretch that wins by 25; flickers that only lost vertex 2
        // are no evidence against the state, and its 30 frames win.
        let members = vec![0, 2, 4];
        let other = alternating(&[0, 1, 3]);
        assert!(!Segment::new(&other, members.clone(), &persistence(25)).persistent);
        let lost = alternating(&[0, 1]);
        assert!(Segment::new(&lost, members.clone(), &persistence(25)).persistent);
        // Without hysteresis only the own frames count, whatever the flickers.
        let plain = Persistence {
            hysteresis: false,
            ..persistence(25)
        };
        assert!(Segment::new(&other, members.clone(), &plain).persistent);
        // And a persistence longer than the own frames is never won.
        assert!(!Segment::new(&lost, members, &persistence(31)).persistent);
    }
}

//! Segmentation: frames → runs of one contact relation → states.
//!
//! 1. Consecutive frames with the same [`ContactRelation`] form a *run* (the relation is interned,
//!    so a frame costs one hash lookup after its analysis).
//! 2. Adjacent runs whose relations are the same contact state — equal cones, compared at one
//!    pose (see `cone`) — are joined into one *segment*. The comparison runs only where the
//!    relation changes and is cached per pair of relations.
//! 3. Persistence: a segment whose own frames (those of its member runs, not flickers merged into
//!    it) are fewer than the persistence is a flicker; without frame times only frames that moved
//!    from the last counted one are counted ([`Persistence`]), so that a snapshot held for many
//!    frames counts once. The shortest one is merged first (ties: the earliest): into both neighbours when they are the same
//!    state (a flicker inside a run), else into the preceding segment (the following one for the
//!    first), so that the next state starts at its first persistent frame. Every merge is
//!    recorded with its frames and the reason.
//!
//! A segment keeps the runs that are its own (*members*), not the flickers merged into it: its
//! boundary configurations (first and last member frame) and its representative frame (the
//! member frame nearest the middle of its frame range) come from members only.

use std::collections::HashMap;

use crate::analysis::FrameAnalysis;
use crate::contact::{ContactKind, ContactRelation, Feature};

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
pub(crate) struct Persistence {
    /// The shortest state, in counted frames.
    pub threshold: usize,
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

/// Frames `first..=last` (indices) with the runs that are the state's own.
#[derive(Debug, Clone)]
pub(crate) struct Segment {
    pub first: usize,
    pub last: usize,
    pub members: Vec<usize>,
    /// How many frames the member runs hold: what persistence is judged on, so that flickers
    /// merged into a short segment do not make it persistent.
    own: usize,
}

impl Segment {
    fn len(&self) -> usize {
        self.last - self.first + 1
    }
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
    absorbed: &[usize],
    number: impl Fn(usize) -> usize,
) -> (Vec<Segment>, Vec<Merge>) {
    let mut segments: Vec<Segment> = Vec::new();
    for (i, run) in runs.iter().enumerate() {
        let joins = segments
            .last()
            .and_then(|s| s.members.last())
            .is_some_and(|&m| equivalence.runs(&runs[m], run));
        match segments.last_mut() {
            Some(s) if joins => {
                s.last = run.last;
                s.members.push(i);
                s.own += persistence.length(run.first, run.last);
            }
            _ => segments.push(Segment {
                first: run.first,
                last: run.last,
                members: vec![i],
                own: persistence.length(run.first, run.last),
            }),
        }
    }

    let mut merged = Vec::new();
    while segments.len() > 1 {
        let Some(i) = (0..segments.len())
            .filter(|&i| segments[i].own < persistence.threshold)
            .min_by_key(|&i| (segments[i].own, i))
        else {
            break;
        };
        let flicker = segments[i].clone();
        let (threshold, unit) = (persistence.threshold, persistence.unit());
        let frames = [number(flicker.first), number(flicker.last)];
        let count = flicker.len();
        let plural = if count == 1 { "" } else { "s" };
        let last = segments.len() - 1;
        let reason = if i > 0
            && i < last
            && equivalence.segments(runs, &segments[i - 1], &segments[i + 1])
        {
            let next = segments.remove(i + 1);
            segments.remove(i);
            let before = &mut segments[i - 1];
            before.last = next.last;
            before.members.extend(next.members);
            before.own += next.own;
            format!(
                "{count} frame{plural} of another contact relation inside one contact state \
                 (shorter than the persistence of {threshold} {unit}): a flicker"
            )
        } else if i > 0 {
            segments.remove(i);
            segments[i - 1].last = flicker.last;
            format!(
                "{count} frame{plural} of another contact relation, shorter than the persistence \
                 of {threshold} {unit}: merged into the preceding state"
            )
        } else {
            segments.remove(0);
            segments[0].first = flicker.first;
            format!(
                "{count} frame{plural} of another contact relation, shorter than the persistence \
                 of {threshold} {unit}: merged into the following state"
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

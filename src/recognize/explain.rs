//! Contacts chosen with their neighbours in time (docs/recognition.md).
//!
//! A frame whose contacts within the tolerance cannot all hold at once is corrected onto the
//! subset that suits it alone; noise can make that subset differ from its neighbours' although a
//! pose near it satisfies theirs. Here each segment of a first segmentation whose frames dropped
//! contacts is re-examined against the relations of the segments around it: its frames (a sample
//! of its own) are analysed onto each candidate relation ([`Analyzer::analyze_onto`]) and scored
//! by how badly the result explains them ([`badness`]: the correction, plus the nearby contacts
//! it leaves apart, in tolerances). A dynamic-programming pass over the segments then picks, for
//! each, the explanation that minimises the sum of those scores plus a cost for every change of
//! relation: a change must be paid for by explaining the frames better by at least one
//! tolerance, about as much as the noise lets one tell explanations apart.
//!
//! A segment's score is the *mean* over its frames, not the sum: a state held for 300 frames of
//! one pose is the same evidence as one snapshot of it, so a dense stream and a sparse pose list
//! of the same motion choose alike. Segments whose frames kept every contact are left as they
//! are: their evidence is not in question.

use std::collections::HashMap;

use crate::analysis::{Analyzer, FrameAnalysis};
use crate::contact::{ContactKind, Feature};
use crate::dof::DofError;
use crate::geom::Pose;
use crate::observe::Frame;

use super::segment::{Run, RunBuilder, Segment};
use super::Merge;

type Pair = (ContactKind, Feature, Feature);

/// The runs after the temporal choice, the records of the segments explained by a neighbour,
/// and each relation's feature pairs (to analyse a representative frame onto them again).
pub(crate) type Explained = (Vec<Run>, Vec<Merge>, HashMap<usize, Vec<Pair>>);

/// How many segments on either side lend their relations as candidates.
const WINDOW: usize = 2;
/// How many frames of a segment are scored (evenly spread, first and last included).
const SAMPLES: usize = 5;
/// The cost of a change of relation, in tolerances of correction.
const SWITCH: f64 = 1.0;

/// How badly an analysis explains its frame, in tolerances: how far it moved the observed pose
/// (a rotation counted by the displacement it causes at `rotation_length`), plus every contact
/// within the tolerance at the observed pose that it does not hold, weighted by how close it was
/// (1 at zero gap, 0 at the tolerance): parts that close were touching unless the contacts
/// cannot hold together, so an explanation that leaves them apart leaves evidence unexplained.
fn badness(
    analysis: &FrameAnalysis,
    evidence: &[(Pair, f64)],
    rotation_length: f64,
    tolerance: f64,
) -> f64 {
    let held: Vec<Pair> = analysis
        .contacts
        .contacts
        .iter()
        .map(|c| c.pair())
        .collect();
    let unexplained: f64 = evidence
        .iter()
        .filter(|(pair, _)| !held.contains(pair))
        .map(|(_, gap)| (1.0 - gap.abs() / tolerance).max(0.0))
        .sum();
    let moved = super::displacement(&analysis.corrected, &analysis.observed, rotation_length);
    moved / tolerance + unexplained
}

/// What the pass needs of the recording and its analysis.
pub(crate) struct Recording<'a> {
    pub frames: &'a [Frame],
    pub rotation_length: f64,
}

/// The runs after the temporal choice over the segments of a first segmentation, and a record
/// of every segment explained by a neighbour's relation. Errors carry the frame index whose
/// analysis failed.
pub(crate) fn explain(
    runs: Vec<Run>,
    segments: &[Segment],
    mut builder: RunBuilder,
    analyzer: &mut Analyzer,
    recording: &Recording,
) -> Result<Explained, (usize, DofError)> {
    let tolerance = analyzer.settings().tolerance;
    let mut pairs: HashMap<usize, Vec<Pair>> = HashMap::new();
    for run in &runs {
        pairs.entry(run.relation).or_insert_with(|| {
            let mut list: Vec<Pair> = run
                .first_analysis
                .contacts
                .contacts
                .iter()
                .map(|c| c.pair())
                .collect();
            list.sort_unstable();
            list.dedup();
            list
        });
    }
    if segments.len() < 2 {
        return Ok((runs, Vec::new(), pairs));
    }
    let pose = |index: usize| -> &Pose { &recording.frames[index].held_in_environment };
    let observed_contacts = |analyzer: &Analyzer, index: usize| -> Vec<(Pair, f64)> {
        analyzer
            .detect_within_tolerance(pose(index))
            .contacts
            .iter()
            .map(|c| (c.pair(), c.gap))
            .collect()
    };
    // A segment's relation: its longest own run's.
    let relation = |segment: &Segment| {
        segment
            .members
            .iter()
            .max_by_key(|&&m| (runs[m].last - runs[m].first, std::cmp::Reverse(m)))
            .map_or(usize::MAX, |&m| runs[m].relation)
    };

    // Candidates segment by segment: the relation the frames end in (what a change is counted
    // on), the neighbouring relation they were analysed onto (`None`: on their own), the mean
    // score over a sample of the segment's own frames.
    let mut candidates: Vec<Vec<Candidate>> = Vec::with_capacity(segments.len());
    for (k, segment) in segments.iter().enumerate() {
        let own_relation = relation(segment);
        let samples = sample(&runs, segment);
        let observed: Vec<Vec<(Pair, f64)>> = samples
            .iter()
            .map(|&index| observed_contacts(analyzer, index))
            .collect();
        let score = |a: &FrameAnalysis, k: usize| {
            badness(a, &observed[k], recording.rotation_length, tolerance)
        };
        let mut own = 0.0;
        let mut ambiguous = false;
        for (k, &index) in samples.iter().enumerate() {
            let analysis = analyzer.analyze(pose(index)).map_err(|e| (index, e))?;
            ambiguous |= !analysis.dropped.is_empty();
            own += score(&analysis, k);
        }
        let mut options = vec![Candidate {
            relation: own_relation,
            onto: None,
            score: own / samples.len() as f64,
        }];
        // Only a segment whose frames could not keep all their contacts is open to question.
        let hypotheses: Vec<usize> = if ambiguous {
            segments[k.saturating_sub(WINDOW)..(k + WINDOW + 1).min(segments.len())]
                .iter()
                .map(relation)
                .collect()
        } else {
            Vec::new()
        };
        for hypothesis in hypotheses {
            if hypothesis == own_relation || options.iter().any(|c| c.onto == Some(hypothesis)) {
                continue;
            }
            let mut total = 0.0;
            let mut ends_in = None;
            for (k, &index) in samples.iter().enumerate() {
                let analysis = analyzer
                    .analyze_onto(pose(index), &pairs[&hypothesis])
                    .map_err(|e| (index, e))?;
                match analysis {
                    Some(analysis) => {
                        total += score(&analysis, k);
                        ends_in.get_or_insert_with(|| builder.intern(analysis.contacts.relation()));
                    }
                    None => total = f64::INFINITY,
                }
            }
            let Some(relation) = ends_in.filter(|&id| id != own_relation && total.is_finite())
            else {
                continue;
            };
            options.push(Candidate {
                relation,
                onto: Some(hypothesis),
                score: total / samples.len() as f64,
            });
        }
        candidates.push(options);
    }

    let chosen = cheapest_path(&candidates);
    let explained: Vec<Option<usize>> = (0..segments.len())
        .map(|k| candidates[k][chosen[k]].onto)
        .collect();
    let mut records = Vec::new();
    let mut runs = runs.into_iter().enumerate().peekable();
    for (k, segment) in segments.iter().enumerate() {
        let member_runs = std::iter::from_fn(|| runs.next_if(|(_, run)| run.first <= segment.last));
        let Some(hypothesis) = explained[k] else {
            for (_, run) in member_runs {
                builder.push_run(run);
            }
            continue;
        };
        member_runs.for_each(drop);
        for index in segment.first..=segment.last {
            match analyzer
                .analyze_onto(pose(index), &pairs[&hypothesis])
                .map_err(|e| (index, e))?
            {
                Some(analysis) => builder.push_explained(index, analysis, Some(hypothesis)),
                None => builder.push(
                    index,
                    analyzer.analyze(pose(index)).map_err(|e| (index, e))?,
                ),
            }
        }
        let count = segment.last - segment.first + 1;
        let plural = if count == 1 { "" } else { "s" };
        let choice = &candidates[k][chosen[k]];
        records.push(Merge {
            frames: [
                recording.frames[segment.first].number,
                recording.frames[segment.last].number,
            ],
            reason: format!(
                "{count} frame{plural} analysed onto the contacts of a neighbouring state: they \
                 explain them with a mean correction of {:.2} tolerances against {:.2} on their \
                 own, and a change of contact state costs {SWITCH}",
                choice.score, candidates[k][0].score
            ),
        });
    }
    Ok((builder.finish(), records, pairs))
}

/// One way to explain a run's frames.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Candidate {
    relation: usize,
    onto: Option<usize>,
    score: f64,
}

/// Up to [`SAMPLES`] frame indices spread evenly over a segment's own frames (those of its member
/// runs, not the flickers merged into it), its first and last own frames included.
fn sample(runs: &[Run], segment: &Segment) -> Vec<usize> {
    let own: Vec<usize> = segment
        .members
        .iter()
        .flat_map(|&m| runs[m].first..=runs[m].last)
        .collect();
    if own.len() <= SAMPLES {
        return own;
    }
    let mut indices: Vec<usize> = (0..SAMPLES)
        .map(|k| own[k * (own.len() - 1) / (SAMPLES - 1)])
        .collect();
    indices.dedup();
    indices
}

/// For each segment, the index of its candidate on the cheapest path (scores plus [`SWITCH`] per
/// change of relation; among equal costs the earlier candidate, a run's own coming first).
fn cheapest_path(candidates: &[Vec<Candidate>]) -> Vec<usize> {
    let cheaper = |a: (f64, usize), b: (f64, usize)| if b.0 < a.0 { b } else { a };
    let mut costs: Vec<Vec<(f64, usize)>> = Vec::with_capacity(candidates.len());
    for (r, options) in candidates.iter().enumerate() {
        let row = options
            .iter()
            .map(|option| {
                let Some(previous) = r.checked_sub(1) else {
                    return (option.score, 0);
                };
                let (best, from) = candidates[previous]
                    .iter()
                    .zip(&costs[previous])
                    .enumerate()
                    .map(|(k, (before, &(cost, _)))| {
                        let switch = if before.relation == option.relation {
                            0.0
                        } else {
                            SWITCH
                        };
                        (cost + switch, k)
                    })
                    .fold((f64::INFINITY, 0), cheaper);
                (best + option.score, from)
            })
            .collect();
        costs.push(row);
    }
    let mut chosen = vec![0; candidates.len()];
    let Some(last) = costs.last() else {
        return chosen;
    };
    let mut k = last
        .iter()
        .enumerate()
        .map(|(k, &(cost, _))| (cost, k))
        .fold((f64::INFINITY, 0), cheaper)
        .1;
    for r in (0..candidates.len()).rev() {
        chosen[r] = k;
        k = costs[r][k].1;
    }
    chosen
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options(list: &[(usize, f64)]) -> Vec<Candidate> {
        list.iter()
            .enumerate()
            .map(|(k, &(relation, score))| Candidate {
                relation,
                onto: (k > 0).then_some(relation),
                score,
            })
            .collect()
    }

    #[test]
    fn a_short_run_that_its_neighbours_explain_nearly_as_well_takes_their_relation() {
        // Relation 0, then a run of relation 1 that relation 0 explains 0.4 worse, then 0 again.
        let candidates = vec![
            options(&[(0, 0.1)]),
            options(&[(1, 0.2), (0, 0.6)]),
            options(&[(0, 0.1)]),
        ];
        assert_eq!(cheapest_path(&candidates), vec![0, 1, 0]);
    }

    #[test]
    fn a_run_that_its_neighbours_explain_only_much_worse_keeps_its_relation() {
        let candidates = vec![
            options(&[(0, 0.1)]),
            options(&[(1, 0.2), (0, 3.0)]),
            options(&[(0, 0.1)]),
        ];
        assert_eq!(cheapest_path(&candidates), vec![0, 0, 0]);
    }

    #[test]
    fn a_change_that_happens_anyway_is_not_paid_twice() {
        // From 0 to 2 the relation changes anyway: taking a neighbour's relation saves one
        // change, not two, so the middle run keeps its own at 1.1 worse.
        let candidates = vec![
            options(&[(0, 0.1)]),
            options(&[(1, 0.2), (0, 1.3), (2, 1.3)]),
            options(&[(2, 0.1)]),
        ];
        assert_eq!(cheapest_path(&candidates), vec![0, 0, 0]);
    }
}

//! DOF transitions per component (the paper's §4, Fig. 7) and the statement a transition gets
//! (§5, §6; the table in docs/recognition.md).
//!
//! A component (translation or rotation) of a state has counts `m, d, c` (regular rows only),
//! the singular count `s ≤ m` (maintaining only because singular alternatives were ignored: the
//! paper's *singular maintaining* DOFs) and the restricted count `R`. Between two states:
//! - entering a singular state (`s` grows): if `R` grows, a maintaining DOF became singular. It
//!   is *singular maintaining* when the source already restricted this component (`R > 0`: the
//!   motion slid along a contact into the singular one, Fig. 10/11) and *singular detaching* when
//!   it did not (the singular contact was made from free motion, Fig. 13). If `R` does not grow
//!   the same directions stay restricted: unchanged.
//! - leaving a singular state (`s` shrinks): if `c` grows the singular DOFs became constraining
//!   (*singular maintaining → constraining* when there were at least as many singular DOFs as
//!   new constraining ones, else *singular detaching → constraining*); else if `d` grows,
//!   *singular maintaining → detaching*; else unchanged.
//! - otherwise: `m` shrinks → *maintaining → detaching* (or *→ constraining* when only `c`
//!   grows); `m` grows → *detaching → maintaining* or *constraining → maintaining* (contacts
//!   removed); `m` equal and `c` moving from or to `d`: *constraining → detaching* or *detaching
//!   → constraining*; else unchanged.

use serde::Serialize;

use crate::dof::{DofIndices, Triple};

/// The change of one component's DOFs across a transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum DofTransition {
    Unchanged,
    MaintainingToDetaching,
    MaintainingToSingularMaintaining,
    MaintainingToSingularDetaching,
    SingularMaintainingToDetaching,
    SingularMaintainingToConstraining,
    SingularDetachingToConstraining,
    DetachingToMaintaining,
    ConstrainingToMaintaining,
    /// Not one of the paper's named steps (it passes through a singular state); kept honest.
    MaintainingToConstraining,
    DetachingToConstraining,
    ConstrainingToDetaching,
}

impl DofTransition {
    /// The report spelling, e.g. `maintaining->detaching`.
    pub fn as_str(self) -> &'static str {
        match self {
            DofTransition::Unchanged => "unchanged",
            DofTransition::MaintainingToDetaching => "maintaining->detaching",
            DofTransition::MaintainingToSingularMaintaining => "maintaining->singular_maintaining",
            DofTransition::MaintainingToSingularDetaching => "maintaining->singular_detaching",
            DofTransition::SingularMaintainingToDetaching => "singular_maintaining->detaching",
            DofTransition::SingularMaintainingToConstraining => {
                "singular_maintaining->constraining"
            }
            DofTransition::SingularDetachingToConstraining => "singular_detaching->constraining",
            DofTransition::DetachingToMaintaining => "detaching->maintaining",
            DofTransition::ConstrainingToMaintaining => "constraining->maintaining",
            DofTransition::MaintainingToConstraining => "maintaining->constraining",
            DofTransition::DetachingToConstraining => "detaching->constraining",
            DofTransition::ConstrainingToDetaching => "constraining->detaching",
        }
    }
}

/// The sub-skill a transition is programmed with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum Statement {
    MakeContact,
    MakeContactRot,
    Slide,
    SlideRot,
    Move,
    MovePrecise,
    Depart,
    /// Singular detaching → constraining (or no DOF change at all): no statement of its own; the
    /// program folds it into the next statement.
    PassThrough,
}

impl Statement {
    pub fn as_str(self) -> &'static str {
        match self {
            Statement::MakeContact => "make_contact",
            Statement::MakeContactRot => "make_contact_rot",
            Statement::Slide => "slide",
            Statement::SlideRot => "slide_rot",
            Statement::Move => "move",
            Statement::MovePrecise => "move_precise",
            Statement::Depart => "depart",
            Statement::PassThrough => "pass_through",
        }
    }
}

/// One component of a state's indices: `(m, d, c)`, singular and restricted counts.
#[derive(Debug, Clone, Copy)]
struct Component {
    counts: Triple,
    singular: usize,
    restricted: usize,
}

fn components(indices: &DofIndices) -> [Component; 2] {
    [
        Component {
            counts: indices.translation,
            singular: indices.singular[0],
            restricted: indices.restricted[0],
        },
        Component {
            counts: indices.rotation,
            singular: indices.singular[1],
            restricted: indices.restricted[1],
        },
    ]
}

fn component_transition(from: Component, to: Component) -> DofTransition {
    use DofTransition::*;
    let (a, b) = (from.counts, to.counts);
    if to.singular > from.singular {
        if to.restricted > from.restricted {
            if from.restricted > 0 {
                MaintainingToSingularMaintaining
            } else {
                MaintainingToSingularDetaching
            }
        } else {
            Unchanged
        }
    } else if from.singular > to.singular {
        if b.constraining > a.constraining {
            if from.singular >= b.constraining - a.constraining {
                SingularMaintainingToConstraining
            } else {
                SingularDetachingToConstraining
            }
        } else if b.detaching > a.detaching {
            SingularMaintainingToDetaching
        } else {
            Unchanged
        }
    } else if b.maintaining < a.maintaining {
        if b.detaching <= a.detaching && b.constraining > a.constraining {
            MaintainingToConstraining
        } else {
            MaintainingToDetaching
        }
    } else if b.maintaining > a.maintaining {
        if b.constraining < a.constraining {
            ConstrainingToMaintaining
        } else {
            DetachingToMaintaining
        }
    } else if b.constraining > a.constraining {
        DetachingToConstraining
    } else if b.constraining < a.constraining {
        ConstrainingToDetaching
    } else {
        Unchanged
    }
}

/// The translation and rotation transitions from one state's indices to the next's.
pub fn dof_transitions(from: &DofIndices, to: &DofIndices) -> [DofTransition; 2] {
    let (f, t) = (components(from), components(to));
    [
        component_transition(f[0], t[0]),
        component_transition(f[1], t[1]),
    ]
}

/// What decides a transition whose DOF changes alone do not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evidence {
    /// The demonstrated motion in the source state, along what the target newly restricts:
    /// translation (scene units) and rotation (rad) times the rotation length.
    pub translation: f64,
    pub rotation: f64,
    /// The target's cone is a face of the source's (contacts only added) …
    pub adds_contacts: bool,
    /// … or the reverse (contacts only removed).
    pub removes_contacts: bool,
}

/// The statement for a transition (docs/recognition.md's table; the order below settles transitions whose
/// components call for different statements: singular-leaving ones first, then slides, then
/// make-contacts, translation before rotation, then departs).
pub fn statement(
    from: &DofIndices,
    to: &DofIndices,
    [translation, rotation]: [DofTransition; 2],
    evidence: &Evidence,
) -> Statement {
    use DofTransition::*;
    let either = |t: DofTransition| translation == t || rotation == t;
    let makes_contact = |t: DofTransition| {
        matches!(
            t,
            MaintainingToDetaching | MaintainingToSingularDetaching | MaintainingToConstraining
        )
    };
    if either(SingularMaintainingToConstraining) {
        Statement::MovePrecise
    } else if either(SingularMaintainingToDetaching) {
        Statement::Move
    } else if either(MaintainingToSingularMaintaining) {
        let translation_grows = to.restricted[0] > from.restricted[0];
        let rotation_grows = to.restricted[1] > from.restricted[1];
        match (translation_grows, rotation_grows) {
            (true, false) => Statement::Slide,
            (false, true) => Statement::SlideRot,
            _ if evidence.rotation > evidence.translation => Statement::SlideRot,
            _ => Statement::Slide,
        }
    } else if makes_contact(translation) {
        Statement::MakeContact
    } else if makes_contact(rotation) {
        Statement::MakeContactRot
    } else if [
        DetachingToMaintaining,
        ConstrainingToMaintaining,
        ConstrainingToDetaching,
    ]
    .iter()
    .any(|&t| either(t))
    {
        Statement::Depart
    } else if either(SingularDetachingToConstraining) || either(DetachingToConstraining) {
        Statement::PassThrough
    } else if evidence.adds_contacts && !evidence.removes_contacts {
        Statement::MakeContact
    } else if evidence.removes_contacts && !evidence.adds_contacts {
        Statement::Depart
    } else {
        Statement::PassThrough
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NO_EVIDENCE: Evidence = Evidence {
        translation: 0.0,
        rotation: 0.0,
        adds_contacts: false,
        removes_contacts: false,
    };

    #[test]
    fn the_papers_peg_in_hole_transitions() {
        use DofTransition::*;
        let free = DofIndices::new([3, 0, 0], [3, 0, 0], [0, 0], [0, 0]);
        let corner_on_top = DofIndices::new([2, 1, 0], [2, 1, 0], [1, 1], [0, 0]);
        let corner_on_edge = DofIndices::new([3, 0, 0], [3, 0, 0], [2, 2], [2, 2]);
        let edge_on_side = DofIndices::new([2, 1, 0], [2, 1, 0], [1, 1], [0, 0]);
        let two_edges = DofIndices::new([1, 2, 0], [1, 2, 0], [2, 2], [0, 0]);
        let at_the_mouth = DofIndices::new([3, 0, 0], [3, 0, 0], [2, 3], [2, 3]);
        let upright = DofIndices::new([2, 0, 1], [1, 0, 2], [1, 2], [0, 0]);
        let seated = DofIndices::new([1, 1, 1], [0, 1, 2], [2, 3], [0, 0]);
        let slid = Evidence {
            translation: 20.0,
            rotation: 1.0,
            ..NO_EVIDENCE
        };
        let cases = [
            (
                free,
                corner_on_top,
                [MaintainingToDetaching; 2],
                Statement::MakeContact,
            ),
            (
                corner_on_top,
                corner_on_edge,
                [MaintainingToSingularMaintaining; 2],
                Statement::Slide,
            ),
            (
                corner_on_edge,
                edge_on_side,
                [SingularMaintainingToDetaching; 2],
                Statement::Move,
            ),
            (
                edge_on_side,
                two_edges,
                [MaintainingToDetaching; 2],
                Statement::MakeContact,
            ),
            (
                two_edges,
                at_the_mouth,
                [Unchanged, MaintainingToSingularMaintaining],
                Statement::SlideRot,
            ),
            (
                at_the_mouth,
                upright,
                [SingularMaintainingToConstraining; 2],
                Statement::MovePrecise,
            ),
            (
                upright,
                seated,
                [MaintainingToDetaching; 2],
                Statement::MakeContact,
            ),
        ];
        for (from, to, transitions, expected) in cases {
            let got = dof_transitions(&from, &to);
            assert_eq!(got, transitions, "{from} -> {to}");
            assert_eq!(
                statement(&from, &to, got, &slid),
                expected,
                "{from} -> {to}"
            );
        }
        // The same corner-on-edge slide with a demonstrated rotation that dominates.
        let rotated = Evidence {
            translation: 1.0,
            rotation: 20.0,
            ..NO_EVIDENCE
        };
        let got = dof_transitions(&corner_on_top, &corner_on_edge);
        assert_eq!(
            statement(&corner_on_top, &corner_on_edge, got, &rotated),
            Statement::SlideRot
        );
    }

    #[test]
    fn departing_and_rotational_contacts() {
        use DofTransition::*;
        let free = DofIndices::new([3, 0, 0], [3, 0, 0], [0, 0], [0, 0]);
        let on_floor = DofIndices::new([2, 1, 0], [1, 2, 0], [1, 2], [0, 0]);
        let edge_on_floor = DofIndices::new([2, 1, 0], [2, 1, 0], [1, 1], [0, 0]);
        assert_eq!(
            dof_transitions(&on_floor, &free),
            [DetachingToMaintaining; 2]
        );
        assert_eq!(
            statement(
                &on_floor,
                &free,
                dof_transitions(&on_floor, &free),
                &NO_EVIDENCE
            ),
            Statement::Depart
        );
        // Tipping an edge contact down onto the face: only rotation loses a maintaining DOF.
        let got = dof_transitions(&edge_on_floor, &on_floor);
        assert_eq!(got, [Unchanged, MaintainingToDetaching]);
        assert_eq!(
            statement(&edge_on_floor, &on_floor, got, &NO_EVIDENCE),
            Statement::MakeContactRot
        );
        // A vertex hitting an edge from free space: singular detaching, a make-contact.
        let vertex_on_edge = DofIndices::new([3, 0, 0], [3, 0, 0], [2, 0], [2, 0]);
        let got = dof_transitions(&free, &vertex_on_edge);
        assert_eq!(got, [MaintainingToSingularDetaching, Unchanged]);
        assert_eq!(
            statement(&free, &vertex_on_edge, got, &NO_EVIDENCE),
            Statement::MakeContact
        );
    }
}

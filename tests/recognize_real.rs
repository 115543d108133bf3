//! Acceptance on the real recorded peg-in-hole demonstration (../shared/data/apo-viewer/): the
//! seven statements of the paper's Fig. 19 with their frames, the two inserted singular states,
//! and the report (golden).

use std::path::PathBuf;

use apo::analysis::Scene;
use apo::recognize::{recognize, Recognition, RecognizerSettings, Statement};

fn recording() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/apo-viewer/peg_in_hole.pose.list"
    ))
}

fn recognised() -> Recognition {
    let mut scene = Scene::load(&recording(), Some(3.0)).expect("recording loads");
    recognize(&mut scene, &RecognizerSettings::default()).expect("recognition succeeds")
}

const EXPECTED: [(Statement, usize); 7] = [
    (Statement::MakeContact, 13),
    (Statement::Slide, 20),
    (Statement::Move, 20),
    (Statement::MakeContact, 23),
    (Statement::SlideRot, 33),
    (Statement::MovePrecise, 33),
    (Statement::MakeContact, 38),
];

#[test]
fn seven_statements_in_order_at_their_frames() {
    let r = recognised();
    assert_eq!(
        r.statements(),
        EXPECTED.map(|(s, _)| s).to_vec(),
        "{:#}",
        r.report_json()
    );
    for (transition, (_, frame)) in r.transitions.iter().zip(EXPECTED) {
        assert!(
            transition.frame.abs_diff(frame) <= 1,
            "{:?} at frame {}, expected {frame} ± 1",
            transition.statement,
            transition.frame
        );
    }
}

#[test]
fn two_singular_states_are_inserted_between_19_20_and_32_33() {
    let r = recognised();
    let inserted: Vec<usize> = r
        .states
        .iter()
        .filter(|s| s.inserted)
        .map(|s| s.id)
        .collect();
    assert_eq!(inserted.len(), 2);
    for id in inserted {
        let state = &r.states[id];
        assert!(state.frames.is_none());
        assert!(
            !state.contacts.groups.is_empty(),
            "an inserted state is singular"
        );
        assert!(state.indices.singular != [0, 0]);
        // Its neighbours are observed states that end and start around the singular instant.
        let before = r.states[id - 1].frames.expect("observed before");
        let after = r.states[id + 1].frames.expect("observed after");
        assert_eq!(before[1] + 1, after[0]);
        assert!(
            [(19, 20), (32, 33)].contains(&(before[1], after[0])),
            "{before:?} {after:?}"
        );
    }
    // The observed states are the design's, to a scene.
    let observed: Vec<[usize; 2]> = r.states.iter().filter_map(|s| s.frames).collect();
    assert_eq!(observed.len(), 6);
    let design = [[1, 12], [13, 19], [20, 22], [23, 32], [33, 37], [38, 41]];
    for (got, want) in observed.iter().zip(design) {
        assert!(
            got[0].abs_diff(want[0]) <= 1 && got[1].abs_diff(want[1]) <= 1,
            "{got:?} vs {want:?}"
        );
    }
}

#[test]
fn statement_parameters_follow_the_demonstration() {
    let r = recognised();
    let direction = |i: usize| r.transitions[i].parameters.direction.expect("a direction");
    // The slide runs along the tower top towards the slot (−x), the precise move and the last
    // make-contact go down the slot (−y).
    assert!(direction(1).x < -0.99, "{:?}", direction(1));
    assert!(direction(5).y < -0.99, "{:?}", direction(5));
    assert!(direction(6).y < -0.99, "{:?}", direction(6));
    // The rotational slide turns the peg upright about +z, about the point where the normals of
    // the two line contacts meet (above the slot's mouth).
    let slide_rot = &r.transitions[4].parameters;
    let axis = slide_rot.rotation_axis.expect("an axis");
    assert!(axis.z > 0.99, "{axis:?}");
    let centre = slide_rot.rotation_centre.expect("a centre");
    assert!(centre.x.abs() < 17.5 && centre.y > 35.0, "{centre:?}");
    assert!(slide_rot.press_force.is_some());
}

#[test]
fn report_json() {
    insta::assert_json_snapshot!(recognised().report_json());
}

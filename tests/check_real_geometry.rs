//! The checker's DOF replay against the real recording's geometry: the paper's peg-in-hole
//! program (examples/peg_in_hole.skill) checks clean, and each mistake a user can make in it is
//! rejected with the contract that it breaks and a help line.

use std::path::PathBuf;

use apo::check::{check_program, AnalysisGeometry};

fn example() -> String {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/peg_in_hole.skill"
    ))
    .expect("example program");
    // The program names its scene relative to examples/; make it absolute for a temp copy.
    let scene = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/apo-viewer/peg_in_hole.pose.list"
    );
    text.replace(
        "\"../../shared/data/apo-viewer/peg_in_hole.pose.list\"",
        &format!("{scene:?}"),
    )
}

/// Checks `program` (after replacing `from` by `to`) and returns the rendered report and the
/// codes and messages of its errors.
fn check_edited(name: &str, from: &str, to: &str) -> (String, Vec<(String, String, String)>) {
    let text = example();
    assert!(text.contains(from), "the example has {from:?}");
    let dir = std::env::temp_dir().join(format!("apo-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path: PathBuf = dir.join(format!("{name}.skill"));
    std::fs::write(&path, text.replacen(from, to, 1)).expect("write");
    let report = check_program(&path, &mut AnalysisGeometry::default()).expect("program reads");
    let errors = report
        .report
        .problems
        .iter()
        .map(|p| (p.code.to_string(), p.message.clone(), p.help.clone()))
        .collect();
    (report.render(), errors)
}

fn assert_rejected(name: &str, from: &str, to: &str, message: &str) {
    let (rendered, errors) = check_edited(name, from, to);
    assert!(
        errors
            .iter()
            .any(|(code, text, help)| code == "apo::check::contract"
                && text.contains(message)
                && !help.is_empty()),
        "{name}: expected a contract error containing {message:?}, got:\n{rendered}"
    );
}

#[test]
fn the_unedited_program_checks_clean() {
    let (rendered, errors) = check_edited("unedited", "scene", "scene");
    assert!(errors.is_empty(), "{rendered}");
}

#[test]
fn a_make_contact_pointing_away_from_its_contact_is_rejected() {
    assert_rejected(
        "away",
        "make_contact dir [-0.3, -0.954, 0]",
        "make_contact dir [-0.3, 0.954, 0]",
        "blocked(dir)",
    );
}

#[test]
fn a_slide_that_leaves_its_contact_is_rejected() {
    assert_rejected(
        "slide-leaves",
        "slide dir [-1, 0, 0]",
        "slide dir [-0.8, 0.6, 0]",
        "maintaining(dir)",
    );
}

#[test]
fn a_make_contact_pushing_into_an_existing_contact_is_rejected() {
    assert_rejected(
        "pushes",
        "make_contact dir [-0.707, -0.707, 0]",
        "make_contact dir [0, -1, 0]",
        "maintaining(dir)",
    );
}

#[test]
fn a_missing_precise_where_a_singular_dof_becomes_constraining_is_rejected() {
    assert_rejected("imprecise", " precise -> upright", " -> upright", "precise");
}

#[test]
fn a_slide_rot_about_the_wrong_centre_is_rejected() {
    assert_rejected(
        "wrong-centre",
        "about [0, 52.5, 0] mm",
        "about [40, 0, 0] mm",
        "rotation_maintaining",
    );
}

#[test]
fn a_wrong_expected_index_is_rejected() {
    let (rendered, errors) = check_edited(
        "wrong-expect",
        "expect t(1,1,1) r(0,1,2)",
        "expect t(2,1,0) r(0,1,2)",
    );
    assert!(
        errors
            .iter()
            .any(|(code, text, _)| code == "apo::check::indices"
                && text.contains("t(1,1,1) r(0,1,2)")),
        "{rendered}"
    );
}

//! Programs that must check clean, with the hand-written contact world of tests/common.

mod common;

use std::path::Path;

use apo::check::{check_program, stdlib};

#[test]
fn the_stdlib_checks_clean() {
    let library = stdlib();
    assert!(library.problems.is_empty(), "{:#?}", library.problems);
    let names: Vec<&str> = library
        .skills
        .iter()
        .map(|skill| skill.name.as_str())
        .collect();
    assert_eq!(
        names,
        [
            "make_contact",
            "make_contact_rot",
            "slide",
            "slide_rot",
            "move",
            "depart"
        ]
    );
}

#[test]
fn ok_programs_check_clean() {
    let dir = Path::new("tests/programs/ok");
    let mut checked = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("skill") {
            continue;
        }
        if path.file_name().and_then(|n| n.to_str()) == Some("robustness_seed.skill") {
            continue;
        }
        let report = check_program(&path, &mut common::WorldSource).unwrap();
        assert!(
            report.report.is_empty(),
            "{}:\n{}",
            path.display(),
            report.render()
        );
        checked += 1;
    }
    assert!(checked >= 1);
}

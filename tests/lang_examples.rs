//! The shipped programs: examples/*.skill check without errors and, like the stdlib, are in
//! canonical form.

use std::path::Path;

use apo::check::{check_program, AnalysisGeometry, NoGeometry, STDLIB_SOURCES};
use apo::lang::format_source;

fn skill_files(dir: &str) -> Vec<std::path::PathBuf> {
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().and_then(|e| e.to_str()) == Some("skill"))
        .collect();
    paths.sort();
    paths
}

#[test]
fn examples_check_clean_against_the_real_geometry() {
    // The full DOF replay: every state's indices and every statement's contract, on the
    // scene's polyhedra (the real recording's STEP models).
    for path in &skill_files("examples") {
        let report = check_program(path, &mut AnalysisGeometry::default()).unwrap();
        assert!(report.report.is_empty(), "{}", report.render());
    }
}

#[test]
fn examples_check_without_errors_when_no_geometry_is_connected() {
    let paths = skill_files("examples");
    assert!(paths.len() >= 2);
    for path in &paths {
        let report = check_program(path, &mut NoGeometry).unwrap();
        assert!(!report.has_errors(), "{}", report.render());
        // Without a contact analysis the only warning is that the replay was skipped.
        for problem in &report.report.problems {
            assert_eq!(problem.code, "apo::check::replay", "{}", report.render());
        }
    }
}

#[test]
fn examples_and_stdlib_are_in_canonical_form() {
    for path in skill_files("examples") {
        let text = std::fs::read_to_string(&path).unwrap();
        let formatted = format_source(&path.display().to_string(), &text).unwrap();
        assert_eq!(formatted, text, "{} is not canonical", path.display());
    }
    for (name, text) in STDLIB_SOURCES {
        let formatted = format_source(name, text).unwrap();
        assert_eq!(&formatted, text, "{name} is not canonical");
        assert!(
            Path::new(name).exists(),
            "{name} is embedded but not in the repository"
        );
    }
}

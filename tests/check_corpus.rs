//! The corpus of broken programs: each file under tests/programs/broken/ starts with
//! `# expect: CODE — what is wrong`; the checker must report CODE (an error, or a warning for
//! the warning codes), and the rendered report is kept as an insta snapshot.

mod common;

use std::path::Path;

use apo::check::check_program;

const WARNING_CODES: &[&str] = &["apo::check::unused", "apo::check::unreachable"];

fn expected_code(text: &str) -> Option<&str> {
    let first = text.lines().next()?;
    let rest = first.strip_prefix("# expect:")?.trim();
    rest.split_whitespace().next()
}

#[test]
fn every_broken_program_reports_its_diagnostic() {
    let dir = Path::new("tests/programs/broken");
    let mut paths: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().and_then(|e| e.to_str()) == Some("skill"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 30, "only {} broken programs", paths.len());
    for path in &paths {
        let text = std::fs::read_to_string(path).unwrap();
        let code = expected_code(&text)
            .unwrap_or_else(|| panic!("{} has no `# expect: CODE` line", path.display()));
        let report = check_program(path, &mut common::WorldSource).unwrap();
        let rendered = report.render();
        let wants_warning = WARNING_CODES.contains(&code);
        let found = report
            .report
            .problems
            .iter()
            .any(|problem| problem.code == code && problem.is_error() != wants_warning);
        assert!(
            found,
            "{}: expected {code}, got:\n{rendered}",
            path.display()
        );
        // Every problem has a help line saying what would fix it.
        for problem in &report.report.problems {
            assert!(
                !problem.help.is_empty(),
                "{}: no help for {:?}",
                path.display(),
                problem.message
            );
        }
        let stem = path.file_stem().unwrap().to_str().unwrap().to_string();
        insta::assert_snapshot!(stem, rendered);
    }
}

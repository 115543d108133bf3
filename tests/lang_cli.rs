//! `apo fmt` and `apo check` as a user runs them: output streams and exit status.

use std::process::Command;

fn apo(args: &[&str]) -> (i32, String, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_apo"))
        .args(args)
        .output()
        .unwrap();
    (
        output.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&output.stdout).into_owned(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn fmt_prints_the_canonical_form_and_check_mode_verifies_it() {
    let dir = std::env::temp_dir().join(format!("apo-lang-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let messy = dir.join("messy.skill");
    std::fs::write(&messy, "scene   \"x.toml\"\nhold a in   b\n").unwrap();
    let messy = messy.to_str().unwrap();
    let (status, out, _) = apo(&["fmt", messy]);
    assert_eq!(status, 0);
    assert_eq!(out, "scene \"x.toml\"\nhold a in b\n");
    let (status, _, err) = apo(&["fmt", "--check", messy]);
    assert_eq!(status, 1);
    assert!(err.contains("not in canonical form"), "{err}");
    let (status, _, _) = apo(&["fmt", "--check", "examples/peg_in_hole.skill"]);
    assert_eq!(status, 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn fmt_reports_a_syntax_error() {
    let (status, out, err) = apo(&["fmt", "tests/programs/broken/syntax_error_state.skill"]);
    assert_eq!(status, 1);
    assert!(out.is_empty());
    assert!(err.contains("apo::parse::syntax"), "{err}");
}

#[test]
fn check_exits_one_on_errors_and_zero_on_warnings_only() {
    let (status, _, err) = apo(&["check", "tests/programs/broken/unknown_skill.skill"]);
    assert_eq!(status, 1);
    assert!(err.contains("did you mean `make_contact`?"), "{err}");
    let (status, _, err) = apo(&["check", "examples/peg_in_hole.skill"]);
    assert_eq!(status, 0, "{err}");
    let (status, _, err) = apo(&["check", "no/such/program.skill"]);
    assert_eq!(status, 1);
    assert!(err.contains("cannot read"), "{err}");
}

#[test]
fn bad_usage_exits_two() {
    let (status, _, _) = apo(&["check"]);
    assert_eq!(status, 2);
}

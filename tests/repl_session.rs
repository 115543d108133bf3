//! REPL sessions driven as a library: lines in, text out (the CLI only does the I/O).

use std::path::{Path, PathBuf};

use apo::repl::{Session, SessionOptions};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Feeds `lines` one by one; returns each reply's text.
fn feed(session: &mut Session, lines: &[&str]) -> Vec<String> {
    lines.iter().map(|line| session.feed(line).text).collect()
}

fn session(program: &Path) -> Session {
    let mut session = Session::new(SessionOptions::default());
    let loaded = session.load(program);
    assert!(loaded.starts_with("loaded "), "{loaded}");
    session
}

fn box_corner() -> PathBuf {
    root().join("tests/exec_programs/box_corner.skill")
}

#[test]
fn scratch() {
    let mut s = session(&root().join("examples/peg_in_hole.skill"));
    for line in [
        "list", "state", "step", "state", "contacts", "dof", "wrench", "trace", "list", "continue",
        "state", "contacts",
    ] {
        println!(">>> {line}\n{}", s.feed(line).text);
    }
}

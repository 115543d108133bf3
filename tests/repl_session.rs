//! REPL sessions driven as a library: lines in, text out (the CLI only does the I/O).

use std::path::{Path, PathBuf};

use apo::repl::{Session, SessionOptions};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn session(program: &Path) -> Session {
    let mut session = Session::new(SessionOptions::default());
    let loaded = session.load(program);
    assert!(loaded.starts_with("loaded "), "{loaded}");
    session
}

/// The reply to one line, which must not leave the statement unfinished.
fn say(session: &mut Session, line: &str) -> String {
    let reply = session.feed(line);
    assert!(!reply.more && !reply.quit, "{line}: {reply:?}");
    reply.text
}

fn box_corner() -> PathBuf {
    root().join("tests/exec_programs/box_corner.skill")
}

/// The contact lines of `contacts`: (kind, held feature, env feature).
fn contact_kinds(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|line| line.split_whitespace().next())
        .filter(|word| ["VF", "FV", "EE"].contains(word))
        .map(str::to_string)
        .collect()
}

#[test]
fn peg_in_hole_steps_to_the_first_contact_and_shows_what_the_robot_knows() {
    let mut s = session(&root().join("examples/peg_in_hole.skill"));
    let state = say(&mut s, "state");
    assert!(
        state.starts_with("state `above_tower` t(3,0,0) r(3,0,0)"),
        "{state}"
    );
    let list = say(&mut s, "list");
    assert!(
        list.contains(">   1  make_contact dir [-0.3, -0.954, 0]"),
        "{list}"
    );

    let step = say(&mut s, "step");
    assert!(step.starts_with(" 1 make_contact     reached"), "{step}");
    assert!(step.contains("-> corner_on_tower"), "{step}");
    let state = say(&mut s, "state");
    assert!(
        state.starts_with("state `corner_on_tower` t(2,1,0) r(2,1,0)"),
        "{state}"
    );
    assert!(
        state.contains("at the arm's pose: t(2,1,0) r(2,1,0)"),
        "{state}"
    );
    // The corner on the tower's top: a vertex on its face, an edge across its edge.
    let contacts = say(&mut s, "contacts");
    let kinds = contact_kinds(&contacts);
    assert!(!kinds.is_empty(), "{contacts}");
    assert!(kinds.iter().any(|k| k == "VF"), "{contacts}");
    assert!(contacts.contains("gap"), "{contacts}");
    let wrench = say(&mut s, "wrench");
    assert!(wrench.starts_with("force  ["), "{wrench}");
    assert!(
        wrench.contains(" N ") && wrench.contains(" N·m"),
        "{wrench}"
    );
    // It stopped on the `until force > 5 N`.
    let magnitude: f64 = wrench
        .split("|force| ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .expect("a force magnitude");
    assert!(magnitude > 4.0 && magnitude < 30.0, "{wrench}");
    let dof = say(&mut s, "dof");
    assert!(
        dof.contains("translation  maintaining 2  detaching 1  constraining 0"),
        "{dof}"
    );
    let list = say(&mut s, "list");
    assert!(list.contains(">   2  slide"), "{list}");
}

#[test]
fn peg_in_hole_continues_to_the_seated_state() {
    let mut s = session(&root().join("examples/peg_in_hole.skill"));
    let step = say(&mut s, "step");
    assert!(step.contains("-> corner_on_tower"), "{step}");
    let ran = say(&mut s, "continue");
    assert!(ran.contains("the task is done: 7 statements ran"), "{ran}");
    let state = say(&mut s, "state");
    assert!(state.starts_with("state `seated` t(1,1,1)"), "{state}");
    assert!(state.contains("at the arm's pose: t(1,1,1)"), "{state}");
    // Seated: the peg's faces on the hole's, vertices of each on the other, crossing edges.
    let contacts = contact_kinds(&say(&mut s, "contacts"));
    for kind in ["VF", "FV", "EE"] {
        assert!(contacts.iter().any(|k| k == kind), "{kind}: {contacts:?}");
    }
}

#[test]
fn the_box_corner_task_continues_to_the_end_and_breakpoints_stop_it() {
    let mut s = session(&box_corner());
    assert_eq!(say(&mut s, "break 2"), "breakpoint before statement 2\n");
    assert_eq!(
        say(&mut s, "break in_corner"),
        "breakpoint at state `in_corner`\n"
    );
    assert!(say(&mut s, "break nowhere").starts_with("error: unknown state `nowhere`"));
    assert!(say(&mut s, "break 9").starts_with("error: the task has 3 statements"));
    assert_eq!(
        say(&mut s, "break"),
        "before statement 2\nat state `in_corner`\n"
    );
    let list = say(&mut s, "list");
    assert!(
        list.contains(">   1  make_contact dir [0, 0, -1]"),
        "{list}"
    );
    assert!(list.contains(" *  2  make_contact dir [1, 0, 0]"), "{list}");
    // `continue` stops before statement 2, then runs to the end (in_corner is the last state).
    let first = say(&mut s, "continue");
    assert!(first.contains(" 1 make_contact     reached"), "{first}");
    assert!(
        first.ends_with("breakpoint: before statement 2\n"),
        "{first}"
    );
    let rest = say(&mut s, "continue");
    assert!(rest.contains(" 2 make_contact     reached"), "{rest}");
    assert!(rest.contains(" 3 make_contact     reached"), "{rest}");
    assert!(
        rest.contains("the task is done: 3 statements ran, final state `in_corner`"),
        "{rest}"
    );
    let state = say(&mut s, "state");
    // Pressed into the corner: every translation and rotation is blocked.
    assert!(
        state.starts_with("state `in_corner` t(0,3,0) r(0,3,0)"),
        "{state}"
    );
    assert!(
        state.contains("at the arm's pose: t(0,3,0) r(0,3,0)"),
        "{state}"
    );
    assert!(say(&mut s, "step").starts_with("the task is done"));
    let trace = say(&mut s, "trace");
    assert_eq!(trace.lines().count(), 3, "{trace}");
    // Reset puts the box back in the air.
    assert!(say(&mut s, "reset").starts_with("reset: state `free` t(3,0,0) r(3,0,0)"));
    assert!(say(&mut s, "state").contains("at the arm's pose: t(3,0,0) r(3,0,0)"));
    assert_eq!(say(&mut s, "trace"), "no statement has run yet\n");
    assert!(say(&mut s, "list").contains(">   1  make_contact"));
}

#[test]
fn a_typed_statement_that_breaks_its_contract_is_rejected_and_the_session_goes_on() {
    let mut s = session(&box_corner());
    // From `free` (no contact) a slide has nothing to press against.
    let rejected = say(
        &mut s,
        "slide dir [1, 0, 0] against [0, 0, -1] press 3 N -> on_floor",
    );
    insta::assert_snapshot!(rejected);
    // Nothing moved and the next command works.
    let state = say(&mut s, "state");
    assert!(
        state.starts_with("state `free` t(3,0,0) r(3,0,0)"),
        "{state}"
    );
    assert!(say(&mut s, "trace").starts_with("no statement has run yet"));
    assert!(say(&mut s, "step").contains(" 1 make_contact     reached"));
    // A typed statement that fails when it runs shows the interpreter's diagnostic; the task
    // is not ended by it.
    let failed = say(&mut s, "abort \"stop here\"");
    assert!(failed.starts_with(" * abort            failed"), "{failed}");
    assert!(failed.contains("the task aborted: stop here"), "{failed}");
    assert!(failed.contains("<repl>:3:3"), "{failed}");
    assert!(say(&mut s, "step").contains(" 2 make_contact     reached"));
}

#[test]
fn a_typed_statement_runs_from_the_current_state_over_several_lines() {
    let mut s = session(&box_corner());
    // An open bracket continues on the next line.
    let reply = s.feed("make_contact dir [0, 0,");
    assert!(reply.more && reply.text.is_empty(), "{reply:?}");
    assert!(s.is_pending());
    let reply = s.feed("-1] speed 10 mm/s ->");
    assert!(reply.more, "{reply:?}");
    let ran = say(&mut s, "on_floor");
    assert!(ran.starts_with(" * make_contact     reached"), "{ran}");
    assert!(ran.contains("state `on_floor` t(2,1,0) r(1,2,0)"), "{ran}");
    // The state reached is the current state: the next typed statement is checked from it.
    let state = say(&mut s, "state");
    assert!(state.starts_with("state `on_floor`"), "{state}");
    let ran = say(&mut s, "make_contact dir [1, 0, 0] -> against_wall");
    assert!(ran.contains("reached"), "{ran}");
    assert!(say(&mut s, "trace").lines().all(|l| l.starts_with(" *")));
    // Without a target only `requires` is checked, on the current state: `depart` must lift
    // off a contact, and [0, 0, -1] pushes into the floor.
    let rejected = say(&mut s, "depart dir [0, 0, -1] by 5 mm");
    assert!(
        rejected.contains("`depart` from `against_wall` breaks `requires detaching(dir)`"),
        "{rejected}"
    );
    let ran = say(&mut s, "depart dir [0, 0, 1] by 5 mm");
    assert!(ran.starts_with(" * depart           reached"), "{ran}");
    // A targetless statement leaves the current state as it was.
    assert!(ran.contains("state `against_wall`"), "{ran}");
    // An empty line ends an unfinished statement: its syntax error is shown.
    assert!(s.feed("make_contact dir [0, 0, -1] ->").more);
    let error = say(&mut s, "");
    assert!(error.contains("apo::parse::syntax"), "{error}");
    assert!(!s.is_pending());
}

#[test]
fn mistakes_are_diagnosed_and_the_session_goes_on() {
    let mut s = Session::new(SessionOptions::default());
    assert!(say(&mut s, "step").starts_with("error: no program is loaded"));
    let missing = say(&mut s, "load /nonexistent/program.skill");
    assert!(missing.contains("cannot read the program"), "{missing}");
    let broken = root().join("tests/programs/broken");
    let first_broken = std::fs::read_dir(&broken)
        .expect("the broken corpus")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "skill"))
        .min()
        .expect("a broken program");
    let rejected = say(&mut s, &format!("load {}", first_broken.display()));
    assert!(rejected.contains("error"), "{rejected}");
    let loaded = say(&mut s, &format!("load {}", box_corner().display()));
    assert!(loaded.starts_with("loaded "), "{loaded}");
    assert!(say(&mut s, "contnue").contains("did you mean `continue`?"));
    assert!(say(&mut s, "step now").starts_with("error: `step` takes no argument"));
    let unknown = say(&mut s, "make_contact dir [0, 0, -1] -> on_flor");
    assert!(unknown.contains("unknown state `on_flor`"), "{unknown}");
    assert!(say(&mut s, "help").contains("continue"));
    assert!(s.feed("quit").quit);
}

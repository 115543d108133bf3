//! The DOF replay with hand-written facts: rotation contracts, `expect`, and the checks that
//! need no geometry, through `check_source`.

mod common;

use apo::check::{check_source, FactTable, SceneInfo, StateFacts};
use apo::lang::SourceFile;
use common::{contact, indices, pose};

fn scene() -> SceneInfo {
    SceneInfo {
        path: "scene.toml".into(),
        held: "peg".into(),
        environment: "block".into(),
        objects: vec!["block".into(), "peg".into()],
    }
}

const HEADER: &str = "scene \"scene.toml\"\nhold peg in block\n\
    state free = pose [0, 0, 50] mm\n\
    state tilted = pose [30, 0, 2] mm rot [0, 20, 0] deg\n\
    state on_top = pose [30, 0, 0] mm\n";

fn check(body: &str, world: &mut FactTable) -> (Vec<String>, String) {
    let text = format!("{HEADER}{body}");
    let report = check_source(
        &SourceFile::new("replay.skill", text),
        Some(&scene()),
        Some(world),
    );
    // Errors only, each as "code message help".
    let codes = report
        .report
        .errors()
        .map(|problem| format!("{} {} {}", problem.code, problem.message, problem.help))
        .collect();
    (codes, report.render())
}

#[test]
fn make_contact_rot_about_the_resting_edge_checks_clean() {
    let (codes, rendered) = check(
        "task t from tilted {\n  make_contact_rot axis [0, 1, 0] about [25, 0, 0] mm -> on_top\n  depart dir [0, 0, 1] by 60 mm -> free\n}\n",
        &mut common::world(),
    );
    assert!(codes.is_empty(), "{rendered}");
}

#[test]
fn make_contact_rot_the_wrong_way_is_rejected() {
    let (codes, rendered) = check(
        "task t from tilted {\n  make_contact_rot axis [0, -1, 0] about [25, 0, 0] mm -> on_top\n  depart dir [0, 0, 1] by 60 mm -> free\n}\n",
        &mut common::world(),
    );
    assert_eq!(codes.len(), 1, "{rendered}");
    assert!(
        codes[0].contains("rotation_blocked(axis, about)"),
        "{rendered}"
    );
    assert!(codes[0].contains("reverse the axis"), "{rendered}");
}

#[test]
fn make_contact_rot_about_a_centre_off_the_edge_breaks_its_contacts() {
    let (codes, rendered) = check(
        "task t from tilted {\n  make_contact_rot axis [0, 1, 0] about [30, 0, 10] mm -> on_top\n  depart dir [0, 0, 1] by 60 mm -> free\n}\n",
        &mut common::world(),
    );
    assert!(
        codes
            .iter()
            .any(|c| c.contains("requires rotation_maintaining(axis, about)")),
        "{rendered}"
    );
}

#[test]
fn slide_rot_needs_a_growing_rotational_restriction() {
    // Tilted on an edge → pivoted onto a corner of a step: r restricted grows, singular.
    let mut world = common::world().with(
        pose(30.0, 0.0, 2.0, 0.0, 10.0, 0.0),
        StateFacts {
            indices: indices([2, 1, 0], [2, 1, 0], [1, 2], [0, 1]),
            contacts: vec![
                contact("v1", "top", [25.0, -5.0, 0.0], [0.0, 0.0, 1.0], None),
                contact("v2", "top", [25.0, 5.0, 0.0], [0.0, 0.0, 1.0], None),
                contact("v3", "step", [35.0, 0.0, 1.0], [0.0, 0.0, 1.0], Some(0)),
                contact(
                    "v3",
                    "step-side",
                    [35.0, 0.0, 1.0],
                    [1.0, 0.0, 0.0],
                    Some(0),
                ),
            ],
        },
    );
    let body = "state pivoted = pose [30, 0, 2] mm rot [0, 10, 0] deg\n\
        task t from tilted {\n  slide_rot axis [0, 1, 0] about [25, 0, 0] mm against [0, 0, -1] -> pivoted\n  depart dir [0, 0, 1] by 60 mm -> free\n}\n\
        task u from tilted {\n  slide_rot axis [0, 1, 0] about [25, 0, 0] mm against [0, 0, -1] -> on_top\n}\n";
    let (codes, rendered) = check(body, &mut world);
    // Task t is fine; task u goes to a state without singular rotation.
    assert_eq!(codes.len(), 1, "{rendered}");
    assert!(
        codes[0].contains("transition(rotation: maintaining -> singular)"),
        "{rendered}"
    );
    assert!(codes[0].contains("`tilted` to `on_top`"), "{rendered}");
}

#[test]
fn without_geometry_only_the_language_is_checked() {
    let text = format!(
        "{HEADER}task t from free {{\n  make_contact dir [0, 0, 1] -> on_top\n  depart dir [0, 0, 1] -> tilted\n}}\n"
    );
    let report = check_source(&SourceFile::new("plain.skill", text), Some(&scene()), None);
    assert!(report.report.is_empty(), "{}", report.render());
}

#[test]
fn a_pose_the_geometry_cannot_analyse_is_reported_once() {
    let text = "scene \"scene.toml\"\nhold peg in block\nstate odd = pose [1, 2, 3] mm\n\
        task t from odd {\n  make_contact dir [0, 0, -1] -> odd\n  depart dir [0, 0, 1] -> odd\n}\n";
    let mut world = common::world();
    let report = check_source(
        &SourceFile::new("odd.skill", text),
        Some(&scene()),
        Some(&mut world),
    );
    let geometry: Vec<_> = report
        .report
        .problems
        .iter()
        .filter(|p| p.code == "apo::check::geometry")
        .collect();
    assert_eq!(geometry.len(), 1, "{}", report.render());
}

#[test]
fn user_skills_are_checked_by_their_own_contracts() {
    let body = "skill touch_down(speed: velocity = 5 mm/s)\n  ensures blocked([0, 0, -1]) help \"the peg must land\"\n{\n  make_contact dir [0, 0, -1] speed speed\n}\n\
        task t from free {\n  touch_down -> on_top\n  depart dir [0, 0, 1] by 50 mm -> free\n  touch_down speed 2 mm/s -> free\n}\n";
    let (codes, rendered) = check(body, &mut common::world());
    assert_eq!(codes.len(), 1, "{rendered}");
    assert!(
        codes[0].contains("`touch_down` from `free` to `free`"),
        "{rendered}"
    );
    assert!(codes[0].contains("the peg must land"), "{rendered}");
}

#[test]
fn thresholds_in_other_units_compare_exactly_with_the_guard() {
    // 0.03 kN is not a unit; 30000 mN neither: forces are in N. Torques in N*m and Nm agree.
    let body = "task t from free {\n  guard torque > 2 Nm => abort \"twist\"\n  make_contact dir [0, 0, -1] until torque > 2 N*m -> on_top\n}\n";
    let (codes, rendered) = check(body, &mut common::world());
    assert!(
        codes.iter().any(|c| c.starts_with("apo::check::threshold")),
        "{rendered}"
    );
}

#[test]
fn a_repeated_call_is_reported_again_where_it_breaks_again() {
    // The same call twice: each copy's problems are its own.
    let (codes, rendered) = check(
        "task t from free {\n  depart dir [0, 0, 1] by 10 mm spead 5 mm/s -> free\n  depart dir [0, 0, 1] by 10 mm spead 5 mm/s -> free\n}\n",
        &mut common::world(),
    );
    let unknown = codes
        .iter()
        .filter(|code| code.contains("has no parameter `spead`"))
        .count();
    assert_eq!(unknown, 2, "{rendered}");
}

#[test]
fn a_call_that_held_from_one_state_is_checked_again_from_another() {
    let clean = "  make_contact_rot axis [0, 1, 0] about [25, 0, 0] mm -> on_top\n";
    let (once, rendered) = check(
        &format!("task t from tilted {{\n{clean}}}\n"),
        &mut common::world(),
    );
    assert!(once.is_empty(), "{rendered}");
    // The repeat starts where the first one ended, on top, and breaks a contract there.
    let (twice, rendered) = check(
        &format!("task t from tilted {{\n{clean}{clean}}}\n"),
        &mut common::world(),
    );
    assert!(!twice.is_empty(), "{rendered}");
    assert!(rendered.contains("from `on_top` to `on_top`"), "{rendered}");
}

#[test]
fn a_call_whose_contracts_held_is_checked_again_with_another_direction() {
    // Calls of the same skill between the same states, written differently: the speeds and
    // distances are not read by the contracts, the last call's direction is.
    let (codes, rendered) = check(
        "task t from free {\n  make_contact dir [0, 0, -1] speed 5 mm/s -> on_top\n  depart dir [0, 0, 1] by 10 mm -> free\n  make_contact dir [0, 0, -1] speed 6 mm/s -> on_top\n  depart dir [0, 0, 1] by 11 mm -> free\n  make_contact dir [1, 0, 0] speed 7 mm/s -> on_top\n}\n",
        &mut common::world(),
    );
    assert_eq!(codes.len(), 1, "{rendered}");
    assert!(
        codes[0].contains("breaks `ensures blocked(dir)`"),
        "{rendered}"
    );
    assert!(rendered.contains("[1, 0, 0] speed 7 mm/s"), "{rendered}");
}

#[test]
fn an_until_written_as_a_clean_one_is_checked_against_each_tasks_guards() {
    let call = "  make_contact dir [0, 0, -1] until force > 5 N and time < 10 s -> on_top\n  depart dir [0, 0, 1] by 10 mm -> free\n";
    let (codes, rendered) = check(
        &format!("task low from free {{\n  guard force > 30 N => abort \"f\"\n{call}{call}  make_contact dir [0, 0, -1] until force > 40 N -> on_top\n}}\ntask high from free {{\n  guard force > 4 N => abort \"f\"\n{call}}}\n"),
        &mut common::world(),
    );
    let thresholds: Vec<&String> = codes
        .iter()
        .filter(|c| c.starts_with("apo::check::threshold"))
        .collect();
    assert_eq!(thresholds.len(), 2, "{rendered}");
    assert!(
        thresholds.iter().any(|c| c.contains("threshold 40 N")),
        "{rendered}"
    );
    assert!(
        thresholds.iter().any(|c| c.contains("threshold 5 N")),
        "{rendered}"
    );
}

#[test]
fn a_call_alike_to_a_clean_one_but_for_a_number_is_checked_for_that_number() {
    // Each broken call differs from a clean one before it only in a number: its sign, zero or
    // wholeness is what breaks it, and each is reported at its own line.
    let (codes, rendered) = check(
        "task t from free {\n  depart dir [0, 0, 1] by 10 mm speed 20 mm/s -> free\n  depart dir [0, 0, 1] by 10 mm speed 0 mm/s -> free\n  depart dir [0, 0, 1] by 11 mm speed 21 mm/s -> free\n  depart dir [0, 0, 1] by 12 mm speed -3 mm/s -> free\n  depart dir [0, 0, 0] by 10 mm speed 20 mm/s -> free\n  make_contact dir [0, 0, -1] until force > 5 N or contacts >= 2 -> on_top\n  depart dir [0, 0, 1] by 10 mm -> free\n  make_contact dir [0, 0, -1] until force > 0 N or contacts >= 3 -> on_top\n  depart dir [0, 0, 1] by 10 mm -> free\n  make_contact dir [0, 0, -1] until force > 6 N or contacts >= 2.5 -> on_top\n  depart dir [0, 0, 1] by 10 mm -> free\n  make_contact dir [0, 0, -1] until force along [0, 0, 1] > 5 N -> on_top\n  depart dir [0, 0, 1] by 10 mm -> free\n  make_contact dir [0, 0, -1] until force along [0, 0, 0] > 5 N -> on_top\n}\n",
        &mut common::world(),
    );
    let count = |text: &str| codes.iter().filter(|code| code.contains(text)).count();
    assert_eq!(
        count("the argument `speed` of `depart` must be positive"),
        2,
        "{rendered}"
    );
    assert_eq!(
        count("the argument `dir` of `depart` is a zero direction"),
        1,
        "{rendered}"
    );
    assert_eq!(
        count("the threshold of `force` must be positive"),
        1,
        "{rendered}"
    );
    assert_eq!(count("a contact count is a whole number"), 1, "{rendered}");
    assert_eq!(
        count("the direction of `force along` is a zero direction"),
        1,
        "{rendered}"
    );
    for written in [
        "speed 0 mm/s",
        "speed -3 mm/s",
        "dir [0, 0, 0] by",
        "> 0 N",
        ">= 2.5",
        "along [0, 0, 0]",
    ] {
        assert!(rendered.contains(written), "{written}: {rendered}");
    }
}

//! What the REPL shows of the robot's knowledge: states with their DOF indices, the contacts at
//! the arm's pose, the DOF components, the wrench, the task's listing and the statements run.

use crate::arm::Measurement;
use crate::contact::ContactSet;
use crate::dof::DofIndices;
use crate::exec::{LoadedProgram, StatementReport};
use crate::lang::ast::Statement;

use super::commands::Breakpoint;

/// `state `NAME` t(…) r(…) …` for a state of the program.
pub fn named_state(program: &LoadedProgram, name: &str) -> String {
    match program.states.get(name) {
        Some(state) => format!("state `{name}` {}", state.signature.indices),
        None => format!("state `{name}`"),
    }
}

/// The indices at the arm's pose, with the number of contacts there.
pub fn at_pose(indices: &DofIndices, contacts: &ContactSet) -> String {
    let n = contacts.contacts.len();
    format!(
        "at the arm's pose: {indices}, {n} contact{}",
        if n == 1 { "" } else { "s" }
    )
}

/// The contacts within the tolerance at `measurement`'s pose, as detected (with their gaps).
pub fn contacts(program: &LoadedProgram, measurement: &Measurement) -> String {
    let geometry = &program.geometry;
    let found = geometry.analyzer.detect_within_tolerance(&measurement.pose);
    if found.contacts.is_empty() {
        return format!(
            "no contact within the {} mm tolerance at the arm's pose\n",
            geometry.tolerance()
        );
    }
    let n = found.contacts.len();
    let mut out = format!(
        "{n} contact{} within the {} mm tolerance at the arm's pose:\n",
        if n == 1 { "" } else { "s" },
        geometry.tolerance()
    );
    for c in &found.contacts {
        let group = c
            .group
            .map_or(String::new(), |g| format!("  (singular group {g})"));
        out.push_str(&format!(
            "  {:?}  held {:<5} env {:<5} gap {:>7.3} mm{group}\n",
            c.kind,
            c.held_feature.to_string(),
            c.env_feature.to_string(),
            c.gap
        ));
    }
    out
}

/// The indices component by component.
pub fn dof(indices: &DofIndices) -> String {
    let (t, r) = (indices.translation, indices.rotation);
    format!(
        "DOF at the arm's pose: {indices}\n  \
         translation  maintaining {}  detaching {}  constraining {}\n  \
         rotation     maintaining {}  detaching {}  constraining {}\n  \
         restricted   translation {}  rotation {}\n  \
         singular     translation {}  rotation {}\n",
        t.maintaining,
        t.detaching,
        t.constraining,
        r.maintaining,
        r.detaching,
        r.constraining,
        indices.restricted[0],
        indices.restricted[1],
        indices.singular[0],
        indices.singular[1],
    )
}

/// The measured contact wrench, with units.
pub fn wrench(measurement: &Measurement) -> String {
    let (f, m) = (measurement.wrench.force, measurement.wrench.torque);
    format!(
        "force  [{:>8.3}, {:>8.3}, {:>8.3}] N    |force| {:.3} N\n\
         torque [{:>8.3}, {:>8.3}, {:>8.3}] N·m  |torque| {:.3} N·m\n\
         at t = {:.3} s\n",
        f.x,
        f.y,
        f.z,
        f.norm(),
        m.x,
        m.y,
        m.z,
        m.norm(),
        measurement.time
    )
}

/// The task's statements as written; `>` marks the next one, `*` one with a breakpoint.
pub fn listing(
    program: &LoadedProgram,
    header: &str,
    statements: &[Statement],
    next: Option<usize>,
    breakpoints: &[Breakpoint],
) -> String {
    let text = program.file.text();
    let mut out = format!("{header}\n");
    for (index, statement) in statements.iter().enumerate() {
        let span = statement.span();
        let source = text.get(span.start..span.end).unwrap_or("?");
        let marked = breakpoints.iter().any(|b| match b {
            Breakpoint::Statement(n) => *n == index + 1,
            Breakpoint::State(name) => statement.target().is_some_and(|t| t.text == *name),
        });
        out.push_str(&format!(
            "{}{}{:>3}  {source}\n",
            if next == Some(index) { '>' } else { ' ' },
            if marked { '*' } else { ' ' },
            index + 1
        ));
    }
    if next.is_none() {
        out.push_str("  (the task has ended; `reset` starts it again)\n");
    }
    out
}

/// One statement run: its number in the task, or `*` when it was typed at the prompt.
#[derive(Debug, Clone)]
pub struct Ran {
    pub number: Option<usize>,
    pub report: StatementReport,
}

impl Ran {
    pub fn line(&self) -> String {
        let label = self.number.map_or("*".to_string(), |n| n.to_string());
        format!("{}\n", self.report.summary_line(&label))
    }
}

/// The statements run so far.
pub fn trace(ran: &[Ran]) -> String {
    if ran.is_empty() {
        return "no statement has run yet\n".to_string();
    }
    ran.iter().map(Ran::line).collect()
}

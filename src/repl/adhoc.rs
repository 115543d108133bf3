//! Statements typed at the prompt: each is wrapped in a one-statement task that starts at the
//! current state and carries the program's guards, so that the parser and the checker see it
//! exactly as a statement of a task (`check::check_task_against`); and the test for input that
//! is not finished yet (it continues on the next line).

use crate::check::{check_task_against, StateGeometry};
use crate::exec::LoadedProgram;
use crate::lang::ast::{Item, Statement, TaskDecl, TaskItem};
use crate::lang::{parse, Problem, Report, SourceFile};

/// The name of the wrapping task and of the file its diagnostics show.
pub const FILE_NAME: &str = "<repl>";

/// A typed statement in its wrapping task.
pub struct Wrapped {
    pub file: SourceFile,
    /// Where the typed text starts and ends in the file.
    pub start: usize,
    pub end: usize,
}

/// Wraps `text` (one statement; newlines become spaces, as a statement is one line) in
/// `task repl from CURRENT { GUARDS… STATEMENT }`.
pub fn wrap(text: &str, current: &str, guards: &[&str]) -> Wrapped {
    let line = text.split_whitespace().collect::<Vec<_>>().join(" ");
    let mut source = format!("task repl from {current} {{\n");
    for guard in guards {
        source.push_str("  ");
        source.push_str(guard);
        source.push('\n');
    }
    source.push_str("  ");
    let start = source.len();
    source.push_str(&line);
    let end = source.len();
    source.push_str("\n}\n");
    Wrapped {
        file: SourceFile::new(FILE_NAME, source),
        start,
        end,
    }
}

/// Whether `text` is an unfinished statement: an open `[` or `(`, or a syntax error at its
/// very end (the parser ran out of input, e.g. after `->` or `until force >`).
pub fn is_unfinished(text: &str) -> bool {
    let mut depth: i64 = 0;
    let mut in_string = false;
    for c in text.chars() {
        match c {
            '"' => in_string = !in_string,
            '#' if !in_string => break,
            '[' | '(' if !in_string => depth += 1,
            ']' | ')' if !in_string => depth -= 1,
            _ => {}
        }
    }
    if depth > 0 {
        return true;
    }
    if text.trim().is_empty() {
        return false;
    }
    let wrapped = wrap(text, "start", &[]);
    match parse(&wrapped.file) {
        Ok(_) => false,
        Err(problems) => problems.iter().all(|p| p.offset() >= wrapped.end),
    }
}

/// The source text of the guards of the task the program runs.
pub fn guard_texts<'p>(program: &'p LoadedProgram, task: &TaskDecl) -> Vec<&'p str> {
    let text = program.file.text();
    task.body
        .items()
        .filter_map(|item| match item {
            TaskItem::Guard(guard) => text.get(guard.span.start..guard.span.end),
            _ => None,
        })
        .collect()
}

/// A typed statement, parsed and checked: the statement, its file, and the checker's warnings.
pub struct Checked {
    pub statement: Statement,
    pub file: SourceFile,
    pub warnings: Report,
}

/// Parses and checks the typed statement from the state `current`; `Err` is the report of its
/// errors (and warnings), which point into the wrapping task.
pub fn check(
    text: &str,
    current: &str,
    program: &LoadedProgram,
    task: &TaskDecl,
    geometry: Option<&mut dyn StateGeometry>,
) -> Result<Checked, Report> {
    let wrapped = wrap(text, current, &guard_texts(program, task));
    let parsed = parse(&wrapped.file).map_err(|problems| Report { problems })?;
    let Some(Item::Task(wrapper)) = parsed.items().next() else {
        return Err(not_a_statement(&wrapped));
    };
    let Some(statement) = wrapper.body.items().find_map(|item| match item {
        TaskItem::Statement(statement) => Some(statement.clone()),
        _ => None,
    }) else {
        return Err(not_a_statement(&wrapped));
    };
    let report = check_task_against(
        &wrapped.file,
        wrapper,
        &program.program,
        &program.file,
        geometry,
    );
    // Only what concerns the typed statement: the guards passed with the program.
    let problems: Vec<Problem> = report
        .problems
        .into_iter()
        .filter(|p| p.offset() >= wrapped.start)
        .collect();
    let report = Report { problems };
    if report.has_errors() {
        return Err(report);
    }
    Ok(Checked {
        statement,
        file: wrapped.file,
        warnings: report,
    })
}

fn not_a_statement(wrapped: &Wrapped) -> Report {
    Report {
        problems: vec![Problem::error(
            crate::lang::diagnostic::codes::SYNTAX,
            "only a statement runs at the prompt",
        )
        .at(
            crate::lang::ast::Span::new(wrapped.start, wrapped.end),
            "not a statement",
        )
        .help("type a skill call, a `motion` or an `abort`; guards and `on error` belong in a task")
        .in_file(&wrapped.file)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_puts_the_statement_on_its_own_line() {
        let wrapped = wrap(
            "make_contact dir [0, 0,\n -1]",
            "free",
            &["guard force > 30 N => abort \"excess force\""],
        );
        let text = wrapped.file.text();
        assert_eq!(
            &text[wrapped.start..wrapped.end],
            "make_contact dir [0, 0, -1]"
        );
        assert!(text.starts_with("task repl from free {\n  guard force > 30 N"));
        assert!(parse(&wrapped.file).is_ok());
    }

    #[test]
    fn unfinished_input() {
        assert!(is_unfinished("make_contact dir [0, 0,"));
        assert!(is_unfinished("make_contact dir [0, 0, -1] ->"));
        assert!(is_unfinished("make_contact dir [0, 0, -1] until force >"));
        assert!(!is_unfinished("make_contact dir [0, 0, -1] -> s1"));
        assert!(!is_unfinished("make_contact dir [0, 0, -1]]"));
        assert!(!is_unfinished(""));
        // A syntax error before the end is an error, not unfinished input.
        assert!(!is_unfinished("make_contact -> -> s1"));
        // A bracket inside a string or a comment does not count.
        assert!(!is_unfinished("abort \"[\""));
        assert!(!is_unfinished("abort \"x\" # ["));
    }
}

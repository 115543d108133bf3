//! What the tests expect of the server's diagnostics: `apo check`'s problems on the same text,
//! as (code, range, message, related ranges), with positions computed here independently of
//! the server (lines and UTF-16 columns).
// Each test file uses part of this module.
#![allow(dead_code)]

use std::path::Path;

use apo::check::{check_text, AnalysisGeometry};
use apo::lang::Problem;
use serde_json::{json, Value};

/// A diagnostic as the tests compare it.
#[derive(Debug, Clone, PartialEq)]
pub struct Seen {
    pub code: String,
    pub range: Value,
    /// The problem's message (the server adds the label and help after it).
    pub message: String,
    pub related: Vec<Value>,
}

pub fn position(text: &str, offset: usize) -> Value {
    let before = &text[..offset];
    let line = before.matches('\n').count();
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let character: usize = before[line_start..].chars().map(char::len_utf16).sum();
    json!({"line": line, "character": character})
}

pub fn range(text: &str, start: usize, end: usize) -> Value {
    json!({"start": position(text, start), "end": position(text, end)})
}

fn seen_of_problem(text: &str, problem: &Problem) -> Seen {
    let primary = problem
        .labels
        .iter()
        .position(|label| label.primary)
        .or((!problem.labels.is_empty()).then_some(0));
    let span = primary.map(|i| problem.labels[i].span).unwrap_or_default();
    Seen {
        code: problem.code.to_string(),
        range: range(text, span.start, span.end),
        message: problem.message.clone(),
        related: problem
            .labels
            .iter()
            .enumerate()
            .filter(|(i, _)| Some(*i) != primary)
            .map(|(_, label)| range(text, label.span.start, label.span.end))
            .collect(),
    }
}

/// `apo check`'s problems on `text` checked as the program at `path`.
pub fn check(path: &Path, text: &str) -> Vec<Seen> {
    let report = check_text(path, text.to_string(), &mut AnalysisGeometry::default());
    report
        .report
        .problems
        .iter()
        .map(|problem| seen_of_problem(text, problem))
        .collect()
}

/// The server's diagnostics, in the same terms.
pub fn seen(diagnostics: &[Value]) -> Vec<Seen> {
    diagnostics
        .iter()
        .map(|diagnostic| Seen {
            code: diagnostic["code"].as_str().unwrap_or("").to_string(),
            range: diagnostic["range"].clone(),
            message: diagnostic["message"].as_str().unwrap_or("").to_string(),
            related: diagnostic["relatedInformation"]
                .as_array()
                .map(|related| {
                    related
                        .iter()
                        .map(|info| info["location"]["range"].clone())
                        .collect()
                })
                .unwrap_or_default(),
        })
        .collect()
}

/// Asserts that the server's diagnostics are `apo check`'s: the same codes, ranges and
/// related ranges in the same order, each message starting with the problem's.
pub fn assert_same(server: &[Value], path: &Path, text: &str) {
    let expected = check(path, text);
    let got = seen(server);
    assert_eq!(
        got.len(),
        expected.len(),
        "server: {got:#?}\napo check: {expected:#?}"
    );
    for (got, expected) in got.iter().zip(&expected) {
        assert_eq!(got.code, expected.code);
        assert_eq!(got.range, expected.range, "{}", expected.message);
        assert_eq!(got.related, expected.related, "{}", expected.message);
        assert!(
            got.message.starts_with(&expected.message),
            "{:?} does not start with {:?}",
            got.message,
            expected.message
        );
    }
}

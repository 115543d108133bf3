//! Completion at the REPL's prompt: command names, the language's keywords, skill and
//! parameter names, and state names, chosen by where the cursor is.

use super::commands::COMMANDS;
use crate::lang::keywords::{self, Place};

/// The language's keywords that can appear in a statement typed at the prompt.
fn statement_keywords() -> impl Iterator<Item = &'static str> {
    keywords::words_in(&[
        Place::Statement,
        Place::StatementPart,
        Place::Measure,
        Place::Operator,
    ])
    .filter(|word| !matches!(*word, "guard" | "on" | "error" | "recover"))
}

/// The names the loaded program offers.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Vocabulary {
    pub states: Vec<String>,
    pub skills: Vec<String>,
    /// The skills' parameter names (`dir`, `speed`, …).
    pub parameters: Vec<String>,
}

fn is_word(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The start of the word before `pos` in `line` and the candidates that complete it, sorted.
pub fn complete(line: &str, pos: usize, vocabulary: &Vocabulary) -> (usize, Vec<String>) {
    let pos = pos.min(line.len());
    let Some(before_cursor) = line.get(..pos) else {
        return (pos, Vec::new());
    };
    let start = before_cursor
        .char_indices()
        .rev()
        .find(|(_, c)| !is_word(*c))
        .map_or(0, |(i, c)| i + c.len_utf8());
    let word = &before_cursor[start..];
    let before = before_cursor[..start].trim_end();
    let first = before.split_whitespace().next();
    let states = vocabulary.states.iter().map(String::as_str);
    let candidates: Vec<&str> = if before.is_empty() {
        COMMANDS
            .iter()
            .map(|(name, _, _)| *name)
            .chain(vocabulary.skills.iter().map(String::as_str))
            .chain(["motion", "abort"])
            .collect()
    } else if first == Some("break") || before.ends_with("->") {
        states.collect()
    } else if first == Some("load") {
        Vec::new()
    } else {
        let mut candidates: Vec<&str> = statement_keywords().collect();
        candidates.extend(vocabulary.parameters.iter().map(String::as_str));
        candidates.extend(states);
        candidates
    };
    let mut matching: Vec<String> = candidates
        .into_iter()
        .filter(|c| c.starts_with(word))
        .map(str::to_string)
        .collect();
    matching.sort();
    matching.dedup();
    (start, matching)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vocabulary() -> Vocabulary {
        Vocabulary {
            states: vec!["on_floor".into(), "in_corner".into(), "free".into()],
            skills: vec!["make_contact".into(), "move".into()],
            parameters: vec!["dir".into(), "speed".into()],
        }
    }

    #[test]
    fn commands_at_the_start() {
        let (start, found) = complete("con", 3, &vocabulary());
        assert_eq!(start, 0);
        assert_eq!(found, ["contacts", "continue"]);
        let (_, found) = complete("m", 1, &vocabulary());
        assert_eq!(found, ["make_contact", "motion", "move"]);
    }

    #[test]
    fn states_after_an_arrow_and_break() {
        let line = "make_contact dir [0, 0, -1] -> on";
        let (start, found) = complete(line, line.len(), &vocabulary());
        assert_eq!(&line[start..], "on");
        assert_eq!(found, ["on_floor"]);
        let (start, found) = complete("break ", 6, &vocabulary());
        assert_eq!(start, 6);
        assert_eq!(found, ["free", "in_corner", "on_floor"]);
    }

    #[test]
    fn keywords_and_parameters_inside_a_statement() {
        let (_, found) = complete("make_contact sp", 15, &vocabulary());
        assert_eq!(found, ["speed"]);
        let (_, found) = complete("make_contact dir [0, 0, -1] un", 30, &vocabulary());
        assert_eq!(found, ["until"]);
        assert!(complete("load ex", 7, &vocabulary()).1.is_empty());
    }
}

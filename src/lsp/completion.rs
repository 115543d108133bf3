//! Completion, chosen by what stands before the cursor on its line: declarations at the start
//! of a top-level line, skills (with their parameters) and statement keywords at the start of
//! a line in a block, state names after `->` and `from`, units after a number, a call's
//! parameters inside it, and keywords and state names elsewhere.

use lsp_types::{CompletionItem, CompletionItemKind, Documentation, InsertTextFormat};

use crate::lang::format_signature;
use crate::lang::keywords::{self, Place};
use crate::lang::units::Unit;

use super::library::{skill, skills, SkillEntry};
use super::workspace::Document;

fn item(label: &str, kind: CompletionItemKind, detail: impl Into<String>) -> CompletionItem {
    CompletionItem {
        label: label.to_string(),
        kind: Some(kind),
        detail: Some(detail.into()),
        ..CompletionItem::default()
    }
}

fn keyword_items(places: &'static [Place]) -> impl Iterator<Item = CompletionItem> {
    keywords::words_in(places).map(|word| item(word, CompletionItemKind::KEYWORD, "keyword"))
}

fn state_items(document: &Document) -> impl Iterator<Item = CompletionItem> + '_ {
    document
        .last_program
        .iter()
        .flat_map(|program| program.states())
        .map(|state| item(&state.name.text, CompletionItemKind::VARIABLE, "state"))
}

/// A skill with a snippet of its required parameters.
fn skill_item(entry: &SkillEntry) -> CompletionItem {
    let name = &entry.decl.name.text;
    let mut snippet = name.to_string();
    let required = entry
        .decl
        .params
        .iter()
        .filter(|param| param.default.is_none() && param.ty.text != "flag");
    for (stop, param) in (1..).zip(required) {
        snippet.push_str(&format!(
            " {} ${{{stop}:{}}}",
            param.name.text, param.ty.text
        ));
    }
    CompletionItem {
        label: name.to_string(),
        kind: Some(CompletionItemKind::FUNCTION),
        detail: Some(format_signature(entry.decl)),
        documentation: entry.doc.clone().map(Documentation::String),
        insert_text: Some(snippet),
        insert_text_format: Some(InsertTextFormat::SNIPPET),
        ..CompletionItem::default()
    }
}

/// The candidates at byte `offset` of the document.
pub fn complete(document: &Document, offset: usize) -> Vec<CompletionItem> {
    let text = &document.text;
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let before_cursor = &text[line_start..offset];
    let word_start = before_cursor
        .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '/' || c == '*'))
        .map_or(0, |i| i + 1);
    let before = before_cursor[..word_start].trim_end();
    let indented = before_cursor.starts_with([' ', '\t']);
    let program = document.last_program.as_ref();
    let mut items: Vec<CompletionItem> = if before.ends_with("->") || before.ends_with(" from") {
        state_items(document).collect()
    } else if before.ends_with(|c: char| c.is_ascii_digit()) || before.ends_with(']') {
        Unit::ALL
            .iter()
            .map(|unit| {
                item(
                    unit.symbol(),
                    CompletionItemKind::UNIT,
                    unit.dimension().noun(),
                )
            })
            .collect()
    } else if before.is_empty() && !indented {
        keyword_items(&[Place::Declaration]).collect()
    } else if before.is_empty() {
        let mut items: Vec<CompletionItem> = skills(program).iter().map(skill_item).collect();
        items.extend(keyword_items(&[Place::Statement, Place::Contract]));
        items
    } else {
        let first = before.split_whitespace().next().unwrap_or("");
        let mut items: Vec<CompletionItem> = match skill(program, first) {
            // Inside a call: the parameters it does not give yet, `until` and `->`.
            Some(entry) => entry
                .decl
                .params
                .iter()
                .filter(|param| {
                    param.name.text != "until"
                        && !before
                            .split_whitespace()
                            .skip(1)
                            .any(|word| word == param.name.text)
                })
                .map(|param| {
                    item(
                        &param.name.text,
                        CompletionItemKind::PROPERTY,
                        format!("{}: {}", param.name.text, param.ty.text),
                    )
                })
                .collect(),
            None => Vec::new(),
        };
        items.extend(keyword_items(&[
            Place::StatementPart,
            Place::Measure,
            Place::Operator,
            Place::DeclarationPart,
        ]));
        items.extend(state_items(document));
        items
    };
    let word = &before_cursor[word_start..];
    items.retain(|candidate| candidate.label.starts_with(word));
    items.sort_by(|a, b| a.label.cmp(&b.label));
    items.dedup_by(|a, b| a.label == b.label);
    items
}

//! Where things are: the definition of a state, skill (the document's or the stdlib's file) or
//! task; its references; the document's symbols; and the inlay hints that show each
//! statement's target indices.

use lsp_types::{
    DocumentSymbol, InlayHint, InlayHintKind, InlayHintLabel, Location, SymbolKind, Uri,
};

use crate::lang::ast::{Item, Span};

use super::library::skill;
use super::lookup::{all_statements, item_span, references, symbol_at, NameKind};
use super::text::{path_to_uri, LineIndex};
use super::workspace::{Document, SceneCache};

fn location(document: &Document, span: Span) -> Location {
    Location::new(
        document.uri.clone(),
        document.lines.range(&document.text, span),
    )
}

/// Where the name at `offset` is declared.
pub fn definition(document: &Document, offset: usize) -> Option<Location> {
    let program = document.program()?;
    let (kind, name) = symbol_at(program, offset)?.name()?;
    if kind == NameKind::Skill {
        let entry = skill(Some(program), &name.text)?;
        let Some(file) = entry.stdlib_file else {
            return Some(location(document, entry.decl.name.span));
        };
        let uri: Uri = path_to_uri(file.path.as_ref()?)?;
        let lines = LineIndex::new(file.text);
        return Some(Location::new(
            uri,
            lines.range(file.text, entry.decl.name.span),
        ));
    }
    references(program, kind, &name.text)
        .into_iter()
        .find(|used| {
            program.items().any(|item| match item {
                Item::State(state) => std::ptr::eq(&state.name, *used),
                Item::Task(task) => std::ptr::eq(&task.name, *used),
                _ => false,
            })
        })
        .map(|declared| location(document, declared.span))
}

/// Every use of the name at `offset` in the document (with its declaration when asked).
pub fn find_references(
    document: &Document,
    offset: usize,
    include_declaration: bool,
) -> Option<Vec<Location>> {
    let program = document.program()?;
    let (kind, name) = symbol_at(program, offset)?.name()?;
    let declared: Vec<Span> = program
        .items()
        .filter_map(|item| match item {
            Item::State(state) => Some(state.name.span),
            Item::Skill(skill) => Some(skill.name.span),
            Item::Task(task) => Some(task.name.span),
            _ => None,
        })
        .collect();
    Some(
        references(program, kind, &name.text)
            .into_iter()
            .filter(|used| include_declaration || !declared.contains(&used.span))
            .map(|used| location(document, used.span))
            .collect(),
    )
}

/// The document's states, skills and tasks.
pub fn symbols(document: &Document) -> Vec<DocumentSymbol> {
    let Some(program) = document.program() else {
        return Vec::new();
    };
    program
        .items()
        .filter_map(|item| {
            let (name, kind, detail) = match item {
                Item::State(state) => (&state.name, SymbolKind::CONSTANT, "state"),
                Item::Skill(skill) => (&skill.name, SymbolKind::FUNCTION, "skill"),
                Item::Task(task) => (&task.name, SymbolKind::EVENT, "task"),
                _ => return None,
            };
            #[allow(deprecated)] // `deprecated` is a required field of the protocol's type.
            Some(DocumentSymbol {
                name: name.text.to_string(),
                detail: Some(detail.to_string()),
                kind,
                tags: None,
                deprecated: None,
                range: document.lines.range(&document.text, item_span(item)),
                selection_range: document.lines.range(&document.text, name.span),
                children: None,
            })
        })
        .collect()
}

/// After each statement's `-> state`, that state's indices `t(…) r(…)`.
pub fn inlay_hints(document: &Document, scenes: &SceneCache) -> Vec<InlayHint> {
    let (Some(program), Some(scene)) = (document.program(), document.scene.as_ref()) else {
        return Vec::new();
    };
    all_statements(program)
        .into_iter()
        .filter_map(|(statement, _)| {
            let target = statement.target()?;
            let state = document.state(&target.text)?;
            let facts = scenes.state_facts(scene, state)?.ok()?;
            Some(InlayHint {
                position: document.lines.position(&document.text, target.span.end),
                label: InlayHintLabel::String(format!(
                    "t{} r{}",
                    facts.indices.translation, facts.indices.rotation
                )),
                kind: Some(InlayHintKind::TYPE),
                text_edits: None,
                tooltip: None,
                padding_left: Some(true),
                padding_right: None,
                data: None,
            })
        })
        .collect()
}

//! Hover texts (Markdown): a state's pose, DOF indices and contacts; a call's skill signature,
//! contracts and DOF transition from its source to its target state; a skill's documentation;
//! a quantity's unit and dimension.

use std::fmt::Write as _;

use crate::check::contracts::{num, vec3};
use crate::check::{ContactKind, StateFacts};
use crate::lang::ast::{Call, Name, Quantity, Span, StateDecl, VectorLit};
use crate::lang::units::Unit;
use crate::lang::{format_contract, format_signature};

use super::library::{skill, SkillEntry};
use super::lookup::{symbol_at, Symbol};
use super::workspace::{Document, SceneCache};

/// The hover text at `offset` and the span it is about.
pub fn hover(document: &Document, scenes: &SceneCache, offset: usize) -> Option<(String, Span)> {
    let program = document.program()?;
    let symbol = symbol_at(program, offset)?;
    Some(match symbol {
        Symbol::State(name) => (state_text(document, scenes, name), name.span),
        Symbol::Skill(name) => {
            let entry = skill(Some(program), &name.text)?;
            (skill_text(&entry), name.span)
        }
        Symbol::Task(name) => (
            format!(
                "**task `{}`**: `apo run PROGRAM --task {}`",
                name.text, name.text
            ),
            name.span,
        ),
        Symbol::Call { call, source, .. } => (call_text(document, scenes, call, source), call.span),
        Symbol::Quantity(quantity) => (quantity_text(quantity), quantity.span),
        Symbol::Vector(vector) => (vector_text(vector), vector.span),
    })
}

/// The facts of the state named `name` in the document's scene, or why there are none.
fn facts_of(document: &Document, scenes: &SceneCache, name: &str) -> Result<StateFacts, String> {
    let state = document
        .state(name)
        .ok_or_else(|| format!("`{name}` is not a state of this program"))?;
    let scene = document
        .scene
        .as_ref()
        .ok_or("the program names no scene, so no state is analysed")?;
    match scenes.state_facts(scene, state) {
        Some(Ok(facts)) => Ok(facts),
        Some(Err(failure)) => Err(format!("cannot be analysed: {failure}")),
        None => Err("no contact analysis (see the diagnostics)".to_string()),
    }
}

fn pose_text(state: &StateDecl) -> String {
    let mut text = format!("pose {}", literal(&state.position));
    if let Some(rotation) = &state.rotation {
        let _ = write!(text, " rot {}", literal(rotation));
    }
    text
}

fn literal(vector: &VectorLit) -> String {
    let [x, y, z] = vector.components;
    match vector.unit {
        Some(unit) => format!("[{x}, {y}, {z}] {unit}"),
        None => format!("[{x}, {y}, {z}]"),
    }
}

fn kind_name(kind: ContactKind) -> &'static str {
    match kind {
        ContactKind::VF => "VF (held vertex on a face)",
        ContactKind::FV => "FV (vertex on a held face)",
        ContactKind::EE => "EE (edge on edge)",
    }
}

/// `t(m,d,c) r(m,d,c)`, restricted and singular counts and the contacts of a state.
fn facts_text(facts: &StateFacts) -> String {
    let indices = &facts.indices;
    let mut text = format!(
        "`t{} r{}` · restricted ({}, {}) · singular ({}, {})\n",
        indices.translation,
        indices.rotation,
        indices.restricted[0],
        indices.restricted[1],
        indices.singular[0],
        indices.singular[1],
    );
    if facts.contacts.is_empty() {
        text.push_str("\nno contacts (free)\n");
        return text;
    }
    let _ = writeln!(
        text,
        "\n{} contact{}:\n\n| kind | held | environment | gap | point | normal |\n|---|---|---|---|---|---|",
        facts.contacts.len(),
        if facts.contacts.len() == 1 { "" } else { "s" }
    );
    for contact in &facts.contacts {
        let group = contact
            .group
            .map_or(String::new(), |group| format!(", singular group {group}"));
        let _ = writeln!(
            text,
            "| {}{group} | {} | {} | {} mm | {} | {} |",
            kind_name(contact.kind),
            contact.features.0,
            contact.features.1,
            num(contact.gap),
            vec3(&contact.point.coords),
            vec3(&contact.normal),
        );
    }
    text
}

fn state_text(document: &Document, scenes: &SceneCache, name: &Name) -> String {
    let Some(state) = document.state(&name.text) else {
        return format!("`{}`: not a state of this program", name.text);
    };
    let mut text = format!("**state `{}`**\n\n{}\n\n", name.text, pose_text(state));
    match facts_of(document, scenes, &name.text) {
        Ok(facts) => text.push_str(&facts_text(&facts)),
        Err(why) => {
            let _ = writeln!(text, "DOF indices unknown: {why}");
        }
    }
    text
}

fn skill_text(entry: &SkillEntry) -> String {
    let mut text = format!("```\n{}\n```\n", format_signature(entry.decl));
    if let Some(doc) = &entry.doc {
        let _ = write!(text, "\n{doc}\n");
    }
    text
}

fn call_text(
    document: &Document,
    scenes: &SceneCache,
    call: &Call,
    source: Option<&Name>,
) -> String {
    let program = document.program();
    let Some(entry) = skill(program, &call.name.text) else {
        return format!("`{}`: no such skill", call.name.text);
    };
    let mut text = String::from("```\n");
    text.push_str(&format_signature(entry.decl));
    for contract in entry.decl.contracts.items() {
        let _ = write!(text, "\n  {}", format_contract(contract));
    }
    text.push_str("\n```\n");
    let side = |name: &Name| match facts_of(document, scenes, &name.text) {
        Ok(facts) => format!(
            "`{}` `t{} r{}`",
            name.text, facts.indices.translation, facts.indices.rotation
        ),
        Err(_) => format!("`{}` (indices unknown)", name.text),
    };
    match (source, call.target.as_ref()) {
        (Some(source), Some(target)) => {
            let _ = writeln!(
                text,
                "\nDOF transition: {} → {}",
                side(source),
                side(target)
            );
        }
        (None, Some(target)) => {
            let _ = writeln!(
                text,
                "\nends in {} (its start is not known here)",
                side(target)
            );
        }
        (Some(source), None) => {
            let _ = writeln!(
                text,
                "\nstarts in {} (no `-> state`: contracts are not replayed)",
                side(source)
            );
        }
        (None, None) => {}
    }
    if let Some(doc) = &entry.doc {
        let _ = write!(text, "\n---\n{doc}\n");
    }
    text
}

fn unit_text(unit: Option<Unit>, value: impl Fn(Unit) -> String) -> String {
    match unit {
        Some(unit) => {
            let dimension = unit.dimension();
            let noun = dimension.noun();
            let mut text = format!("{noun} in {unit}");
            if unit.symbol() != dimension.base_symbol() {
                let _ = write!(text, " = {} {}", value(unit), dimension.base_symbol());
            }
            text
        }
        None => "no unit".to_string(),
    }
}

fn quantity_text(quantity: &Quantity) -> String {
    let body = match quantity.unit {
        Some(_) => unit_text(quantity.unit, |unit| num(unit.to_base(quantity.value))),
        None => "a plain number (a count)".to_string(),
    };
    format!(
        "`{} {}`: {body}",
        quantity.value,
        quantity.unit.map_or("", Unit::symbol)
    )
}

fn vector_text(vector: &VectorLit) -> String {
    let body = match vector.unit {
        Some(_) => unit_text(vector.unit, |unit| {
            let [x, y, z] = vector.components.map(|c| num(unit.to_base(c)));
            format!("[{x}, {y}, {z}]")
        }),
        None => "a direction (unitless; normalised before use)".to_string(),
    };
    format!("`{}`: vector, {body}", literal(vector))
}

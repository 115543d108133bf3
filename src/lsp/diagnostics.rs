//! miette diagnostics as the protocol's: a report's related problems become one LSP diagnostic
//! each, at its primary label, with its code, its help line and its other labels as related
//! information.

use lsp_types::{
    Diagnostic, DiagnosticRelatedInformation, DiagnosticSeverity, Location, NumberOrString, Uri,
};

use crate::lang::ast::Span;

use super::text::LineIndex;

/// The text a diagnostic points into, and where it lives.
pub struct Target<'a> {
    pub uri: &'a Uri,
    /// The file name the diagnostics use for this text (the program's path).
    pub name: &'a str,
    pub text: &'a str,
    pub lines: &'a LineIndex,
}

/// One LSP diagnostic per related diagnostic of `report` (or `report` itself when it has none).
pub fn convert(report: &dyn miette::Diagnostic, target: &Target) -> Vec<Diagnostic> {
    match report.related() {
        Some(related) => related.map(|one| convert_one(one, target)).collect(),
        None => vec![convert_one(report, target)],
    }
}

fn severity(diagnostic: &dyn miette::Diagnostic) -> DiagnosticSeverity {
    match diagnostic.severity().unwrap_or(miette::Severity::Error) {
        miette::Severity::Error => DiagnosticSeverity::ERROR,
        miette::Severity::Warning => DiagnosticSeverity::WARNING,
        miette::Severity::Advice => DiagnosticSeverity::HINT,
    }
}

/// The name of the file a diagnostic's labels point into, if it has one.
fn file_name(diagnostic: &dyn miette::Diagnostic) -> Option<String> {
    let source = diagnostic.source_code()?;
    let contents = source.read_span(&(0, 0).into(), 0, 0).ok()?;
    contents.name().map(str::to_string)
}

fn convert_one(diagnostic: &dyn miette::Diagnostic, target: &Target) -> Diagnostic {
    let mut message = diagnostic.to_string();
    // A problem in another file (a stdlib skill) is shown at the top, naming its file.
    let elsewhere = file_name(diagnostic).filter(|name| name != target.name);
    let labels: Vec<miette::LabeledSpan> = if elsewhere.is_some() {
        Vec::new()
    } else {
        diagnostic.labels().into_iter().flatten().collect()
    };
    if let Some(name) = &elsewhere {
        message = format!("{name}: {message}");
    }
    let span_of =
        |label: &miette::LabeledSpan| Span::new(label.offset(), label.offset() + label.len());
    let primary = labels
        .iter()
        .position(|label| label.primary())
        .or((!labels.is_empty()).then_some(0));
    let range = target.lines.range(
        target.text,
        primary.map(|i| span_of(&labels[i])).unwrap_or_default(),
    );
    if let Some(text) = primary.and_then(|i| labels[i].label()) {
        message.push_str(&format!(": {text}"));
    }
    if let Some(help) = diagnostic.help() {
        message.push_str(&format!("\nhelp: {help}"));
    }
    let related: Vec<DiagnosticRelatedInformation> = labels
        .iter()
        .enumerate()
        .filter(|(i, _)| Some(*i) != primary)
        .map(|(_, label)| DiagnosticRelatedInformation {
            location: Location::new(
                target.uri.clone(),
                target.lines.range(target.text, span_of(label)),
            ),
            message: label.label().unwrap_or("here").to_string(),
        })
        .collect();
    Diagnostic {
        range,
        severity: Some(severity(diagnostic)),
        code: diagnostic
            .code()
            .map(|code| NumberOrString::String(code.to_string())),
        source: Some("apo".to_string()),
        message,
        related_information: (!related.is_empty()).then_some(related),
        ..Diagnostic::default()
    }
}

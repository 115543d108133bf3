//! Diagnostics of the parser and the checker: one [`Problem`] per error or warning, collected
//! in a [`Report`] that renders deterministically (no colour) for tests and files.

use std::fmt;
use std::sync::Arc;

use miette::{
    Diagnostic, GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource, Severity,
    SourceCode,
};

use super::ast::Span;

/// A source text with its file name, shared by the problems that point into it.
#[derive(Debug, Clone)]
pub struct SourceFile {
    inner: Arc<NamedSource<Arc<str>>>,
}

impl SourceFile {
    /// The text is kept once, shared by every problem that points into it.
    pub fn new(name: impl AsRef<str>, text: impl Into<Arc<str>>) -> SourceFile {
        SourceFile {
            inner: Arc::new(NamedSource::new(name.as_ref(), text.into())),
        }
    }
    pub fn name(&self) -> &str {
        self.inner.name()
    }
    pub fn text(&self) -> &str {
        self.inner.inner()
    }
}

/// Diagnostic codes, one per kind of problem.
pub mod codes {
    pub const SYNTAX: &str = "apo::parse::syntax";
    pub const NESTING: &str = "apo::parse::nesting";
    pub const LITERAL: &str = "apo::parse::literal";
    pub const NAME: &str = "apo::check::name";
    pub const DUPLICATE: &str = "apo::check::duplicate";
    pub const TYPE: &str = "apo::check::type";
    pub const UNIT: &str = "apo::check::unit";
    pub const ARITY: &str = "apo::check::arity";
    pub const DIRECTION: &str = "apo::check::direction";
    pub const THRESHOLD: &str = "apo::check::threshold";
    pub const MOTION: &str = "apo::check::motion";
    pub const PROGRAM: &str = "apo::check::program";
    pub const SCENE: &str = "apo::check::scene";
    pub const GEOMETRY: &str = "apo::check::geometry";
    pub const INDICES: &str = "apo::check::indices";
    pub const CONTRACT: &str = "apo::check::contract";
    pub const UNUSED: &str = "apo::check::unused";
    pub const UNREACHABLE: &str = "apo::check::unreachable";
    pub const REPLAY: &str = "apo::check::replay";
}

/// One labelled span of a problem.
#[derive(Debug, Clone)]
pub struct Label {
    pub span: Span,
    pub text: String,
    pub primary: bool,
}

/// One error or warning, with its location and a help line saying what would fix it.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{message}")]
pub struct Problem {
    pub code: &'static str,
    pub severity: Severity,
    pub message: String,
    pub labels: Vec<Label>,
    pub help: String,
    pub file: Option<SourceFile>,
}

impl Problem {
    pub fn error(code: &'static str, message: impl Into<String>) -> Problem {
        Problem {
            code,
            severity: Severity::Error,
            message: message.into(),
            labels: Vec::new(),
            help: String::new(),
            file: None,
        }
    }
    pub fn warning(code: &'static str, message: impl Into<String>) -> Problem {
        Problem {
            severity: Severity::Warning,
            ..Problem::error(code, message)
        }
    }
    /// The main location.
    pub fn at(mut self, span: Span, text: impl Into<String>) -> Problem {
        self.labels.push(Label {
            span,
            text: text.into(),
            primary: true,
        });
        self
    }
    /// A further location.
    pub fn also(mut self, span: Span, text: impl Into<String>) -> Problem {
        self.labels.push(Label {
            span,
            text: text.into(),
            primary: false,
        });
        self
    }
    pub fn help(mut self, help: impl Into<String>) -> Problem {
        self.help = help.into();
        self
    }
    pub fn in_file(mut self, source: &SourceFile) -> Problem {
        self.file = Some(source.clone());
        self
    }
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }
    /// Where the problem is (the first primary label), for sorting.
    pub fn offset(&self) -> usize {
        self.labels
            .iter()
            .find(|label| label.primary)
            .or(self.labels.first())
            .map(|label| label.span.start)
            .unwrap_or(0)
    }
    pub fn file_name(&self) -> Option<&str> {
        self.file.as_ref().map(SourceFile::name)
    }
}

impl Diagnostic for Problem {
    fn code<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        Some(Box::new(self.code))
    }
    fn severity(&self) -> Option<Severity> {
        Some(self.severity)
    }
    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        if self.help.is_empty() {
            None
        } else {
            Some(Box::new(&self.help))
        }
    }
    fn source_code(&self) -> Option<&dyn SourceCode> {
        self.file
            .as_ref()
            .map(|source| source.inner.as_ref() as &dyn SourceCode)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        if self.file.is_none() || self.labels.is_empty() {
            return None;
        }
        Some(Box::new(self.labels.iter().map(|label| {
            let text = (!label.text.is_empty()).then(|| label.text.clone());
            if label.primary {
                LabeledSpan::new_primary_with_span(text, label.span)
            } else {
                LabeledSpan::new_with_span(text, label.span)
            }
        })))
    }
}

/// All problems of one run, in source order.
///
/// A report is a diagnostic itself: its message counts the errors and warnings, its
/// [`Diagnostic::related`] are the problems, so that anything that renders or converts miette
/// diagnostics (the CLI, the REPL, the language server) takes a report as it is.
#[derive(Debug, Clone, Default)]
pub struct Report {
    pub problems: Vec<Problem>,
}

impl From<Problem> for Report {
    fn from(problem: Problem) -> Report {
        Report {
            problems: vec![problem],
        }
    }
}

impl From<Vec<Problem>> for Report {
    fn from(problems: Vec<Problem>) -> Report {
        Report { problems }
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let errors = self.errors().count();
        let warnings = self.warnings().count();
        write!(
            f,
            "{errors} error{}, {warnings} warning{}",
            if errors == 1 { "" } else { "s" },
            if warnings == 1 { "" } else { "s" }
        )
    }
}

impl std::error::Error for Report {}

impl Diagnostic for Report {
    fn severity(&self) -> Option<Severity> {
        Some(if self.has_errors() {
            Severity::Error
        } else {
            Severity::Warning
        })
    }
    fn related<'a>(&'a self) -> Option<Box<dyn Iterator<Item = &'a dyn Diagnostic> + 'a>> {
        Some(Box::new(
            self.problems
                .iter()
                .map(|problem| problem as &dyn Diagnostic),
        ))
    }
}

impl Report {
    pub fn new() -> Report {
        Report::default()
    }
    /// The problems, in order (also what [`Diagnostic::related`] yields).
    pub fn iter(&self) -> std::slice::Iter<'_, Problem> {
        self.problems.iter()
    }
    pub fn push(&mut self, problem: Problem) {
        self.problems.push(problem);
    }
    pub fn extend(&mut self, problems: impl IntoIterator<Item = Problem>) {
        self.problems.extend(problems);
    }
    pub fn has_errors(&self) -> bool {
        self.problems.iter().any(Problem::is_error)
    }
    pub fn errors(&self) -> impl Iterator<Item = &Problem> {
        self.problems.iter().filter(|problem| problem.is_error())
    }
    pub fn warnings(&self) -> impl Iterator<Item = &Problem> {
        self.problems.iter().filter(|problem| !problem.is_error())
    }
    pub fn is_empty(&self) -> bool {
        self.problems.is_empty()
    }
    /// Orders problems by file and position (stable, so equal positions keep their order).
    pub fn sort(&mut self) {
        self.problems.sort_by(|a, b| {
            (a.file_name().unwrap_or(""), a.offset())
                .cmp(&(b.file_name().unwrap_or(""), b.offset()))
        });
    }
    /// Renders every problem without colour, 100 columns wide, followed by the summary line
    /// (the report's own message).
    pub fn render(&self) -> String {
        let mut out = String::new();
        for problem in self.related().into_iter().flatten() {
            out.push_str(&render_diagnostic(problem));
        }
        out.push_str(&format!("{self}\n"));
        out
    }
}

/// Renders one diagnostic as [`Report::render`] does (no colour, 100 columns wide).
pub fn render_diagnostic(diagnostic: &dyn Diagnostic) -> String {
    let handler = GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .with_width(100)
        .with_links(false);
    let mut out = String::new();
    // Rendering into a String cannot fail except on a formatter error, which a String never
    // raises; fall back to the plain message if it ever does.
    if handler.render_report(&mut out, diagnostic).is_err() {
        out.push_str(&diagnostic.to_string());
        out.push('\n');
    }
    out
}

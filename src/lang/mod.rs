//! The skill language's syntax: the typed AST with spans, the parser (pest grammar in
//! `grammar/skill.pest`), the canonical formatter, units and the diagnostics every later stage
//! reports with.

pub mod ast;
mod descent;
pub mod diagnostic;
pub mod format;
pub mod keywords;
mod parser;
pub mod small_string;
pub mod spans;
pub mod suggest;
pub mod units;

pub use diagnostic::{Problem, Report, SourceFile};
pub use format::{
    format_condition, format_contract, format_predicate, format_program, format_signature,
};
pub use parser::{parse, MAX_NESTING};

/// Parses `text` (named `name` in diagnostics) and prints it in canonical form.
pub fn format_source(name: &str, text: &str) -> Result<String, Report> {
    let source = SourceFile::new(name, text);
    match parse(&source) {
        Ok(program) => Ok(format_program(&program)),
        Err(problems) => Err(Report { problems }),
    }
}

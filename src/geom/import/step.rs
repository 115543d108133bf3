//! STEP (ISO 10303-21) B-rep models, read with truck-stepio and tessellated with truck-meshalgo.
//!
//! Every shell in the file is tessellated and all go into one mesh. truck panics on some malformed
//! input; the whole read runs under `catch_unwind` so that a panic becomes an [`ImportError`]
//! (the panic hook still prints its one line to stderr: replacing the process-wide hook from a
//! library is not safe while other threads run).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

use miette::{NamedSource, SourceSpan};
use truck_meshalgo::prelude::*;
use truck_stepio::r#in::{ruststep, Table};

use super::ImportError;
use crate::geom::{Point, TriangleMesh};

pub(super) fn read(path: &Path, text: String) -> Result<TriangleMesh, ImportError> {
    match catch_unwind(AssertUnwindSafe(|| read_unguarded(path, &text))) {
        Ok(result) => result,
        Err(payload) => {
            let message = payload
                .downcast_ref::<&str>()
                .map(|message| message.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "internal error".to_string());
            Err(ImportError::StepPanic {
                path: path.to_path_buf(),
                message,
            })
        }
    }
}

fn read_unguarded(path: &Path, text: &str) -> Result<TriangleMesh, ImportError> {
    let source = || NamedSource::new(path.display().to_string(), text.to_string());
    let exchange = ruststep::parser::parse(text).map_err(|error| {
        // nom reports where the failing section starts; a bad entity inside DATA is more useful.
        let start = text.len() - text.trim_start().len();
        let (span, detail) = match bad_entity_offset(text) {
            _ if !text[start..].starts_with("ISO-10303-21") => (
                Some(rest_of_line(text, start)),
                "a STEP file starts with `ISO-10303-21;`".to_string(),
            ),
            Some(offset) => (
                Some(rest_of_line(text, offset)),
                "expected an entity instance `#N = NAME(...);` or ENDSEC".to_string(),
            ),
            None => {
                let detail = error.to_string();
                (
                    error_line(&detail).and_then(|line| line_span(text, line)),
                    "the section starting on this line is malformed".to_string(),
                )
            }
        };
        ImportError::StepSyntax {
            path: path.to_path_buf(),
            span,
            detail,
            source_code: source(),
        }
    })?;
    check_references(path, text, &exchange)?;
    let mut table = Table::default();
    for data in &exchange.data {
        for instance in &data.entities {
            table.push_instance(instance).map_err(|error| {
                let entity = entity_id(instance);
                ImportError::StepEntity {
                    path: path.to_path_buf(),
                    entity,
                    message: error.to_string(),
                    span: entity_span(text, entity),
                    source_code: source(),
                }
            })?;
        }
    }
    // Shell ids in file order, so that the mesh does not depend on hash-map order.
    let mut shells: Vec<_> = table.shell.iter().collect();
    shells.sort_by_key(|(id, _)| **id);
    if shells.is_empty() {
        return Err(ImportError::StepNoSolid {
            path: path.to_path_buf(),
        });
    }
    let mut mesh = TriangleMesh::default();
    for (&shell_id, shell) in shells {
        let shell_error = |message: String| ImportError::StepShell {
            path: path.to_path_buf(),
            shell: shell_id,
            message,
            span: entity_span(text, shell_id),
            source_code: source(),
        };
        let compressed = table
            .to_compressed_shell(shell)
            .map_err(|error| shell_error(error.to_string()))?;
        if compressed.faces.is_empty() {
            return Err(shell_error("the shell has no faces".to_string()));
        }
        let diameter = bounding_diameter(&compressed.vertices);
        if !diameter.is_finite() {
            return Err(shell_error(
                "a vertex has a non-finite coordinate".to_string(),
            ));
        }
        // Planar faces are exact at any tolerance; it only matters for curved edges.
        let tolerance = if diameter > 0.0 {
            diameter * 1e-3
        } else {
            1e-3
        };
        let meshed = compressed.robust_triangulation(tolerance);
        for (face_index, face) in meshed.faces.iter().enumerate() {
            let Some(surface) = &face.surface else {
                return Err(ImportError::StepTessellation {
                    path: path.to_path_buf(),
                    shell: shell_id,
                    face: face_index,
                });
            };
            let surface = if face.orientation {
                surface.clone()
            } else {
                surface.inverse()
            };
            let base = mesh.vertices.len();
            mesh.vertices.extend(
                surface
                    .positions()
                    .iter()
                    .map(|position| Point::new(position.x, position.y, position.z)),
            );
            mesh.triangles.extend(
                surface
                    .faces()
                    .triangle_iter()
                    .map(|[a, b, c]| [base + a.pos, base + b.pos, base + c.pos]),
            );
        }
    }
    Ok(mesh)
}

/// truck indexes referenced entities without checking that they exist (and panics); check first.
fn check_references(
    path: &Path,
    text: &str,
    exchange: &ruststep::ast::Exchange,
) -> Result<(), ImportError> {
    use ruststep::ast::{EntityInstance, Name, Parameter};
    fn references(parameter: &Parameter, found: &mut Vec<u64>) {
        match parameter {
            Parameter::Ref(Name::Entity(id)) => found.push(*id),
            Parameter::Typed { parameter, .. } => references(parameter, found),
            Parameter::List(items) => items.iter().for_each(|item| references(item, found)),
            _ => {}
        }
    }
    let defined: std::collections::HashSet<u64> = exchange
        .data
        .iter()
        .flat_map(|data| data.entities.iter().map(entity_id))
        .collect();
    let mut found = Vec::new();
    for instance in exchange.data.iter().flat_map(|data| &data.entities) {
        found.clear();
        match instance {
            EntityInstance::Simple { record, .. } => references(&record.parameter, &mut found),
            EntityInstance::Complex { subsuper, .. } => subsuper
                .0
                .iter()
                .for_each(|record| references(&record.parameter, &mut found)),
        }
        if let Some(&missing) = found.iter().find(|id| !defined.contains(id)) {
            let entity = entity_id(instance);
            return Err(ImportError::StepReference {
                path: path.to_path_buf(),
                entity,
                missing,
                span: entity_span(text, entity),
                source_code: NamedSource::new(path.display().to_string(), text.to_string()),
            });
        }
    }
    Ok(())
}

/// Where the DATA section's entity list stops parsing, when it stops before `ENDSEC`.
fn bad_entity_offset(text: &str) -> Option<usize> {
    fn skip_separators(mut rest: &str) -> &str {
        while let Ok((after, ())) = ruststep::parser::combinator::separator(rest) {
            rest = after;
        }
        rest
    }
    let data = text.find("DATA;")? + "DATA;".len();
    let entities = skip_separators(&text[data..]);
    let (residual, _) = ruststep::parser::exchange::entity_instance_list(entities).ok()?;
    let residual = skip_separators(residual);
    (!residual.starts_with("ENDSEC")).then(|| text.len() - residual.len())
}

fn rest_of_line(text: &str, offset: usize) -> SourceSpan {
    let line = &text[offset..];
    let end = line.find('\n').unwrap_or(line.len());
    (offset, line[..end].trim_end().len()).into()
}

fn bounding_diameter(points: &[truck_meshalgo::prelude::Point3]) -> f64 {
    let mut low = [f64::INFINITY; 3];
    let mut high = [f64::NEG_INFINITY; 3];
    for point in points {
        for axis in 0..3 {
            low[axis] = low[axis].min(point[axis]);
            high[axis] = high[axis].max(point[axis]);
        }
    }
    if points.is_empty() {
        return 0.0;
    }
    (0..3)
        .map(|axis| (high[axis] - low[axis]).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn entity_id(instance: &ruststep::ast::EntityInstance) -> u64 {
    match instance {
        ruststep::ast::EntityInstance::Simple { id, .. }
        | ruststep::ast::EntityInstance::Complex { id, .. } => *id,
    }
}

/// The line `#id = ...` of an entity instance, for a label.
fn entity_span(text: &str, id: u64) -> Option<SourceSpan> {
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let trimmed = line.trim_start();
        if let Some(rest) = trimmed.strip_prefix('#') {
            let digits = rest.len() - rest.trim_start_matches(|c: char| c.is_ascii_digit()).len();
            let after = rest[digits..].trim_start();
            if digits > 0 && after.starts_with('=') && rest[..digits].parse() == Ok(id) {
                let start = offset + (line.len() - trimmed.len());
                return Some((start, line.trim_end().len() - (start - offset)).into());
            }
        }
        offset += line.len();
    }
    None
}

/// nom renders its error as "0: at line N, in ...:" lines; the first is the innermost position.
fn error_line(detail: &str) -> Option<usize> {
    let rest = &detail[detail.find("at line ")? + "at line ".len()..];
    let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
    digits.parse().ok()
}

/// The span of 1-based line `line` (without its line break).
fn line_span(text: &str, line: usize) -> Option<SourceSpan> {
    let mut offset = 0;
    for (number, content) in text.split_inclusive('\n').enumerate() {
        if number + 1 == line {
            return Some((offset, content.trim_end().len()).into());
        }
        offset += content.len();
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entity_span_finds_the_instance_line() {
        let text = "DATA;\n#12 = LINE('',#3,#4);\n  #7=PLANE('',#1);\nENDSEC;\n";
        let span = entity_span(text, 7).expect("entity 7 is in the text");
        assert_eq!(
            &text[span.offset()..span.offset() + span.len()],
            "#7=PLANE('',#1);"
        );
        assert!(entity_span(text, 1).is_none());
    }

    #[test]
    fn error_line_reads_nom_position() {
        assert_eq!(error_line("0: at line 5, in Tag:\nfoo\n^\n"), Some(5));
        assert_eq!(error_line("no position"), None);
    }
}

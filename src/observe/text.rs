//! Locating lines and comma-separated cells in a file's text, for diagnostic labels. Used only on
//! the error path, so the readers themselves never track positions beyond what csv gives them.

use miette::{NamedSource, SourceSpan};
use std::path::Path;

pub(super) fn named(path: &Path, text: &str) -> NamedSource<String> {
    NamedSource::new(path.display().to_string(), text.to_string())
}

/// From `start` (a line's first byte) to the end of that line, without the line break.
pub(super) fn line_span(text: &str, start: usize) -> SourceSpan {
    let start = start.min(text.len());
    let rest = &text[start..];
    let end = rest.find('\n').unwrap_or(rest.len());
    let line = rest[..end].trim_end_matches('\r');
    (start, line.len()).into()
}

/// The (whitespace-trimmed) cell `column` of the CSV line starting at `start`; the whole line
/// when the line has fewer cells. Quoting is not interpreted: trajectory files have none.
pub(super) fn cell_span(text: &str, start: usize, column: usize) -> SourceSpan {
    let line = line_span(text, start);
    let content = &text[line.offset()..line.offset() + line.len()];
    let mut offset = 0;
    for (index, cell) in content.split(',').enumerate() {
        if index == column {
            let leading = cell.len() - cell.trim_start().len();
            let trimmed = cell.trim();
            // An empty cell gets a one-character label on its comma (or line end) position.
            return (line.offset() + offset + leading, trimmed.len()).into();
        }
        offset += cell.len() + 1;
    }
    line
}

/// The last line with content, for "the file ends here" labels.
pub(super) fn last_line_span(text: &str) -> SourceSpan {
    let trimmed = text.trim_end();
    let start = trimmed.rfind('\n').map_or(0, |newline| newline + 1);
    line_span(text, start)
}

/// The span of `needle` inside `text`, where it is a sub-slice of it.
pub(super) fn subslice_span(text: &str, needle: &str) -> SourceSpan {
    let start = needle.as_ptr() as usize - text.as_ptr() as usize;
    (start, needle.len()).into()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_and_lines() {
        let text = "a,b\r\n1, 22 ,3\n";
        let line = line_span(text, 5);
        assert_eq!((line.offset(), line.len()), (5, 8));
        let cell = cell_span(text, 5, 1);
        assert_eq!(&text[cell.offset()..cell.offset() + cell.len()], "22");
        let missing = cell_span(text, 5, 7);
        assert_eq!((missing.offset(), missing.len()), (5, 8));
        let last = last_line_span(text);
        assert_eq!(&text[last.offset()..last.offset() + last.len()], "1, 22 ,3");
    }
}

//! Plain trajectory CSV files (`time,x,y,z,qx,qy,qz,qw`, one row per frame), and the per-row pose
//! track that every trajectory source produces.

use std::path::Path;

use super::text::{cell_span, last_line_span, line_span, named};
use super::{pose, unit_quaternion, ObserveError};
use crate::geom::Pose;

/// One observed world pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Sample {
    pub time: Option<f64>,
    pub pose: Pose,
}

/// A world pose per data row of a trajectory file; `None` where the object was not observed.
#[derive(Debug, Clone, PartialEq, Default)]
pub(super) struct Track {
    pub rows: Vec<Option<Sample>>,
}

pub(super) const HEADER: [&str; 8] = ["time", "x", "y", "z", "qx", "qy", "qz", "qw"];

pub(super) fn csv_reader(text: &str) -> csv::Reader<&[u8]> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes())
}

/// Where a record starts: (1-based line, byte offset).
pub(super) fn record_start(record: &csv::ByteRecord) -> (u64, usize) {
    record.position().map_or((0, 0), |position| {
        (position.line(), position.byte() as usize)
    })
}

pub(super) fn csv_error(path: &Path, text: &str, error: csv::Error) -> ObserveError {
    let start = error
        .position()
        .map_or(0, |position| position.byte() as usize);
    let line = error.position().map_or(0, |position| position.line());
    ObserveError::TrajectoryCell {
        path: path.to_path_buf(),
        line,
        problem: format!("cannot read the CSV: {error}"),
        help: "the file must be comma-separated UTF-8 text".to_string(),
        source_code: named(path, text),
        span: line_span(text, start),
    }
}

/// Parses one numeric cell, naming its column in the error.
pub(super) fn number(
    path: &Path,
    text: &str,
    record: &csv::ByteRecord,
    column: usize,
    name: &str,
) -> Result<f64, ObserveError> {
    let (line, start) = record_start(record);
    let cell_error = |problem: String, help: &str, span| ObserveError::TrajectoryCell {
        path: path.to_path_buf(),
        line,
        problem,
        help: help.to_string(),
        source_code: named(path, text),
        span,
    };
    let Some(cell) = record.get(column) else {
        return Err(cell_error(
            format!("the row has {} cells; `{name}` is missing", record.len()),
            "every row needs all its cells; a row cannot be shorter than the header",
            line_span(text, start),
        ));
    };
    let span = || cell_span(text, start, column);
    if cell.is_empty() {
        return Err(cell_error(
            format!("`{name}` is empty"),
            "every cell of a row must hold a number",
            span(),
        ));
    }
    let value: f64 = std::str::from_utf8(cell)
        .ok()
        .and_then(|cell| cell.parse().ok())
        .ok_or_else(|| {
            cell_error(
                format!("`{name}` is not a number"),
                "cells hold decimal numbers such as 12.5 or -3e-2",
                span(),
            )
        })?;
    if !value.is_finite() {
        return Err(cell_error(
            format!("`{name}` is {value}"),
            "every value must be finite; mark lost frames by leaving the row out instead",
            span(),
        ));
    }
    Ok(value)
}

/// The pose in cells `x, y, z` at `position` and `qx, qy, qz, qw` at `rotation`, positions scaled.
#[allow(clippy::too_many_arguments)]
pub(super) fn pose_cells(
    path: &Path,
    text: &str,
    record: &csv::ByteRecord,
    position: [usize; 3],
    rotation: [usize; 4],
    names: [&str; 7],
    scale: f64,
) -> Result<Pose, ObserveError> {
    let mut xyz = [0.0; 3];
    for axis in 0..3 {
        xyz[axis] = number(path, text, record, position[axis], names[axis])? * scale;
    }
    let mut q = [0.0; 4];
    for axis in 0..4 {
        q[axis] = number(path, text, record, rotation[axis], names[3 + axis])?;
    }
    let rotation_quaternion = unit_quaternion(q[0], q[1], q[2], q[3]).map_err(|norm| {
        let (line, start) = record_start(record);
        let first = cell_span(text, start, rotation[0]);
        let last = cell_span(text, start, rotation[3]);
        let span = if last.offset() >= first.offset() {
            (first.offset(), last.offset() + last.len() - first.offset()).into()
        } else {
            line_span(text, start)
        };
        ObserveError::Quaternion {
            path: path.to_path_buf(),
            line,
            norm,
            source_code: named(path, text),
            span,
        }
    })?;
    Ok(pose(xyz, rotation_quaternion))
}

/// Checks that `time` comes after `previous`.
pub(super) fn increasing(
    path: &Path,
    text: &str,
    record: &csv::ByteRecord,
    column: usize,
    previous: Option<f64>,
    time: f64,
) -> Result<(), ObserveError> {
    match previous {
        Some(previous) if time <= previous => {
            let (line, start) = record_start(record);
            Err(ObserveError::TimeNotIncreasing {
                path: path.to_path_buf(),
                line,
                time,
                previous,
                source_code: named(path, text),
                span: cell_span(text, start, column),
            })
        }
        _ => Ok(()),
    }
}

/// Reads a plain trajectory file (already known not to be a Motive export).
pub(super) fn read_plain(path: &Path, text: &str) -> Result<Track, ObserveError> {
    let mut reader = csv_reader(text);
    let mut record = csv::ByteRecord::new();
    let empty = || ObserveError::EmptyTrajectory {
        path: path.to_path_buf(),
        source_code: named(path, text),
        span: (!text.trim().is_empty()).then(|| last_line_span(text)),
    };
    if !reader
        .read_byte_record(&mut record)
        .map_err(|error| csv_error(path, text, error))?
    {
        return Err(empty());
    }
    let header_matches = record.len() == HEADER.len()
        && record
            .iter()
            .zip(HEADER)
            .all(|(cell, name)| cell.eq_ignore_ascii_case(name.as_bytes()));
    if !header_matches {
        return Err(ObserveError::TrajectoryHeader {
            path: path.to_path_buf(),
            source_code: named(path, text),
            span: line_span(text, record_start(&record).1),
        });
    }
    let mut track = Track::default();
    let mut previous = None;
    while reader
        .read_byte_record(&mut record)
        .map_err(|error| csv_error(path, text, error))?
    {
        if record.len() > HEADER.len() {
            let (line, start) = record_start(&record);
            return Err(ObserveError::TrajectoryCell {
                path: path.to_path_buf(),
                line,
                problem: format!(
                    "the row has {} cells, the header {}",
                    record.len(),
                    HEADER.len()
                ),
                help: "each row is time,x,y,z,qx,qy,qz,qw; remove the extra cells".to_string(),
                source_code: named(path, text),
                span: cell_span(text, start, HEADER.len()),
            });
        }
        let time = number(path, text, &record, 0, HEADER[0])?;
        increasing(path, text, &record, 0, previous, time)?;
        previous = Some(time);
        let world = pose_cells(
            path,
            text,
            &record,
            [1, 2, 3],
            [4, 5, 6, 7],
            ["x", "y", "z", "qx", "qy", "qz", "qw"],
            1.0,
        )?;
        track.rows.push(Some(Sample {
            time: Some(time),
            pose: world,
        }));
    }
    if track.rows.is_empty() {
        return Err(empty());
    }
    Ok(track)
}

//! OptiTrack Motive CSV exports: the rigid-body columns (quaternion then position) of named
//! bodies, one track row per captured frame, `None` where the body was occluded (blank cells).
//! The layout is described in the module docs of [`crate::observe`].

use std::path::Path;

use miette::SourceSpan;

use super::text::{cell_span, line_span, named};
use super::trajectory::{
    csv_error, csv_reader, increasing, number, pose_cells, record_start, Sample, Track,
};
use super::{ObserveError, Units};

/// A Motive export starts with the metadata cell `Format Version`.
pub(super) fn is_motive(text: &str) -> bool {
    let first = text.split([',', '\n']).next().unwrap_or("");
    first.trim().trim_matches('"') == "Format Version"
}

/// One header row, kept as text (there are only a handful).
struct HeaderRow {
    cells: Vec<String>,
    start: usize,
}

impl HeaderRow {
    fn cell(&self, column: usize) -> &str {
        self.cells.get(column).map_or("", String::as_str)
    }
}

/// Columns of one rigid body: quaternion `X, Y, Z, W` and position `X, Y, Z`.
struct BodyColumns {
    rotation: [usize; 4],
    position: [usize; 3],
}

pub(super) fn read(
    path: &Path,
    text: &str,
    bodies: &[&str],
    scene_units: Units,
) -> Result<Vec<Track>, ObserveError> {
    let motive_error =
        |problem: String, help: &str, span: Option<SourceSpan>| ObserveError::Motive {
            path: path.to_path_buf(),
            problem,
            help: help.to_string(),
            source_code: named(path, text),
            span,
            label: "here",
        };
    let mut reader = csv_reader(text);
    let mut record = csv::ByteRecord::new();
    let mut header = Vec::new();
    loop {
        if !reader
            .read_byte_record(&mut record)
            .map_err(|error| csv_error(path, text, error))?
        {
            return Err(motive_error(
                "the Motive header ends without the `Frame,Time (Seconds),...` row".to_string(),
                "export again from Motive with the header enabled; the file looks truncated",
                None,
            ));
        }
        let row = HeaderRow {
            cells: record
                .iter()
                .map(|cell| String::from_utf8_lossy(cell).into_owned())
                .collect(),
            start: record_start(&record).1,
        };
        let is_axis_row = row.cell(0) == "Frame";
        header.push(row);
        if is_axis_row {
            break;
        }
    }
    let metadata = &header[0];
    let axes = &header[header.len() - 1];

    let mut scale = 1.0;
    // Keys and values alternate, but a key may lack its value: look at every cell.
    for pair in 0..metadata.cells.len() {
        let value = metadata.cell(pair + 1);
        match metadata.cell(pair) {
            "Length Units" => {
                let metres = match value.to_ascii_lowercase().as_str() {
                    "meters" | "metres" | "meter" | "metre" => 1.0,
                    "centimeters" | "centimetres" | "centimeter" | "centimetre" => 1e-2,
                    "millimeters" | "millimetres" | "millimeter" | "millimetre" => 1e-3,
                    _ => {
                        return Err(motive_error(
                            format!("unknown length unit {value:?}"),
                            "Motive exports state Meters, Centimeters or Millimeters",
                            Some(cell_span(text, metadata.start, pair + 1)),
                        ))
                    }
                };
                scale = metres / scene_units.in_metres();
            }
            "Rotation Type" if !value.eq_ignore_ascii_case("Quaternion") => {
                return Err(motive_error(
                    format!("rotations are exported as {value:?}, not as quaternions"),
                    "export again from Motive with Rotation Type set to Quaternion",
                    Some(cell_span(text, metadata.start, pair + 1)),
                ));
            }
            _ => {}
        }
    }

    let labelled = |label: &str| header.iter().find(|row| row.cell(1) == label);
    let missing_row = |label: &str| {
        motive_error(
            format!("the Motive header has no `{label}` row"),
            "the header rows are `,Type,...`, `,Name,...`, `,ID,...`, a Rotation/Position row and `Frame,Time (Seconds),...`",
            Some(line_span(text, axes.start)),
        )
    };
    let types = labelled("Type").ok_or_else(|| missing_row("Type"))?;
    let names = labelled("Name").ok_or_else(|| missing_row("Name"))?;
    let components = header
        .iter()
        .rev()
        .find(|row| {
            row.cell(0).is_empty()
                && row.cell(1).is_empty()
                && row.cells.iter().any(|c| c == "Rotation" || c == "Position")
        })
        .ok_or_else(|| missing_row("Rotation/Position"))?;
    if !axes.cell(1).starts_with("Time") {
        return Err(motive_error(
            format!("the second column is {:?}, not the time", axes.cell(1)),
            "the axis row starts `Frame,Time (Seconds),...`",
            Some(cell_span(text, axes.start, 1)),
        ));
    }

    let columns = bodies
        .iter()
        .map(|body| {
            let find = |component: &str, axis: &str| {
                (0..axes.cells.len()).find(|&column| {
                    types.cell(column) == "Rigid Body"
                        && names.cell(column) == *body
                        && components.cell(column) == component
                        && axes.cell(column) == axis
                })
            };
            let rotation = ["X", "Y", "Z", "W"].map(|axis| find("Rotation", axis));
            let position = ["X", "Y", "Z"].map(|axis| find("Position", axis));
            match (rotation, position) {
                ([Some(x), Some(y), Some(z), Some(w)], [Some(px), Some(py), Some(pz)]) => {
                    Ok(BodyColumns {
                        rotation: [x, y, z, w],
                        position: [px, py, pz],
                    })
                }
                _ if (0..names.cells.len()).any(|column| {
                    types.cell(column) == "Rigid Body" && names.cell(column) == *body
                }) =>
                {
                    Err(motive_error(
                        format!("rigid body {body:?} lacks a quaternion (X,Y,Z,W) or a position (X,Y,Z) column"),
                        "export again from Motive with Rotation Type set to Quaternion and rigid bodies enabled",
                        Some(cell_span(text, names.start, 1)),
                    ))
                }
                _ => {
                    let mut defined: Vec<&str> = (0..names.cells.len())
                        .filter(|&column| types.cell(column) == "Rigid Body")
                        .map(|column| names.cell(column))
                        .collect();
                    defined.dedup();
                    let defined = if defined.is_empty() {
                        "the export has no rigid bodies".to_string()
                    } else {
                        format!("the export has: {}", defined.join(", "))
                    };
                    Err(ObserveError::Motive {
                        path: path.to_path_buf(),
                        problem: format!("no rigid body named {body:?}"),
                        help: format!(
                            "set `body = \"NAME\"` on the scene object to the rigid body's Motive name; {defined}"
                        ),
                        source_code: named(path, text),
                        span: Some(cell_span(text, names.start, 1)),
                        label: "the rigid bodies' names",
                    })
                }
            }
        })
        .collect::<Result<Vec<_>, _>>()?;

    let mut tracks: Vec<Track> = bodies.iter().map(|_| Track::default()).collect();
    let mut previous = None;
    let cell_names = [
        "position X",
        "position Y",
        "position Z",
        "rotation X",
        "rotation Y",
        "rotation Z",
        "rotation W",
    ];
    while reader
        .read_byte_record(&mut record)
        .map_err(|error| csv_error(path, text, error))?
    {
        let time = number(path, text, &record, 1, "Time (Seconds)")?;
        increasing(path, text, &record, 1, previous, time)?;
        previous = Some(time);
        for (body, track) in columns.iter().zip(&mut tracks) {
            let observed = body
                .rotation
                .iter()
                .chain(&body.position)
                .all(|&column| record.get(column).is_some_and(|cell| !cell.is_empty()));
            let sample = if observed {
                let pose = pose_cells(
                    path,
                    text,
                    &record,
                    body.position,
                    body.rotation,
                    cell_names,
                    scale,
                )?;
                Some(Sample {
                    time: Some(time),
                    pose,
                })
            } else {
                None
            };
            track.rows.push(sample);
        }
    }
    if tracks.first().is_some_and(|track| track.rows.is_empty()) {
        return Err(ObserveError::EmptyTrajectory {
            path: path.to_path_buf(),
            source_code: named(path, text),
            span: Some(line_span(text, axes.start)),
        });
    }
    Ok(tracks)
}

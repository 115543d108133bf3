//! Model import: STEP, OBJ and STL files to triangle meshes in the object's own frame.
//!
//! [`load_mesh`] picks the reader by the file's extension (case-insensitive): `.step`/`.stp`
//! (B-rep solids, tessellated), `.obj` (every model in the file, polygons triangulated) and `.stl`
//! (ASCII or binary). The mesh is returned as the file describes it: vertices are neither welded
//! nor cleaned here ([`crate::geom::Polyhedron::from_mesh`] does that), but a file is rejected when
//! it cannot be read, does not parse as its format, has a non-finite coordinate, a triangle index
//! out of range, or no triangles at all.

// Diagnostics carry their file's text (`NamedSource<String>`) for labels: large, but only ever
// built on the error path.
#![allow(clippy::result_large_err)]

mod obj;
mod step;
mod stl;

use std::path::{Path, PathBuf};

use miette::{NamedSource, SourceSpan};

use super::{Point, TriangleMesh};

/// Why a model file could not be turned into a triangle mesh. Every variant names the file.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum ImportError {
    #[error("{}: unknown model format {extension:?}", path.display())]
    #[diagnostic(
        code(apo::import::unknown_format),
        help("models must be STEP (.step, .stp), OBJ (.obj) or STL (.stl) files")
    )]
    UnknownFormat { path: PathBuf, extension: String },

    #[error("cannot read {}: {error}", path.display())]
    #[diagnostic(
        code(apo::import::read),
        help("check that the file exists, is a file and is readable")
    )]
    Read {
        path: PathBuf,
        /// Part of the message, not a separate cause, so that reports do not repeat it.
        error: std::io::Error,
    },

    #[error("{}: not valid STEP (ISO 10303-21) text", path.display())]
    #[diagnostic(
        code(apo::import::step_syntax),
        help("the STEP reader stopped here: {detail}")
    )]
    StepSyntax {
        path: PathBuf,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("cannot parse from here")]
        span: Option<SourceSpan>,
        detail: String,
    },

    #[error("{}: STEP entity #{entity} is malformed: {message}", path.display())]
    #[diagnostic(
        code(apo::import::step_entity),
        help("re-export the model from its CAD program; the entity's parameters do not match its type")
    )]
    StepEntity {
        path: PathBuf,
        entity: u64,
        message: String,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("this entity")]
        span: Option<SourceSpan>,
    },

    #[error("{}: STEP entity #{entity} refers to #{missing}, which is not defined", path.display())]
    #[diagnostic(
        code(apo::import::step_reference),
        help("the file is incomplete or corrupted; re-export the model")
    )]
    StepReference {
        path: PathBuf,
        entity: u64,
        missing: u64,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("refers to #{missing}")]
        span: Option<SourceSpan>,
    },

    #[error("{}: the STEP file contains no solid (no CLOSED_SHELL or OPEN_SHELL)", path.display())]
    #[diagnostic(
        code(apo::import::step_no_solid),
        help("export the part as a B-rep solid (e.g. AP203/AP214 MANIFOLD_SOLID_BREP)")
    )]
    StepNoSolid { path: PathBuf },

    #[error("{}: STEP shell #{shell} cannot be converted: {message}", path.display())]
    #[diagnostic(
        code(apo::import::step_shell),
        help("the shell refers to geometry the reader does not support or that is inconsistent; re-export the part with planar faces")
    )]
    StepShell {
        path: PathBuf,
        shell: u64,
        message: String,
        #[source_code]
        source_code: NamedSource<String>,
        #[label("this shell")]
        span: Option<SourceSpan>,
    },

    #[error("{}: face {face} of STEP shell #{shell} could not be tessellated", path.display())]
    #[diagnostic(
        code(apo::import::step_tessellation),
        help("the face's boundary is probably not closed or not on its surface; repair or re-export the model")
    )]
    StepTessellation {
        path: PathBuf,
        shell: u64,
        face: usize,
    },

    #[error("{}: the STEP reader failed on this file: {message}", path.display())]
    #[diagnostic(
        code(apo::import::step_failed),
        help("the file is probably malformed in a way the STEP reader does not diagnose; try re-exporting it, or convert it to OBJ or STL")
    )]
    StepPanic { path: PathBuf, message: String },

    #[error("{}: not a valid OBJ file: {message}", path.display())]
    #[diagnostic(
        code(apo::import::obj),
        help("OBJ files are text with `v x y z` vertex lines and `f i j k ...` face lines (1-based indices)")
    )]
    Obj { path: PathBuf, message: String },

    #[error("{}: not a valid STL file: {message}", path.display())]
    #[diagnostic(
        code(apo::import::stl),
        help("an ASCII STL starts with `solid`; a binary STL has an 80-byte header, a triangle count and 50 bytes per triangle")
    )]
    Stl { path: PathBuf, message: String },

    #[error("{}: vertex {vertex} has a non-finite coordinate ({x}, {y}, {z})", path.display())]
    #[diagnostic(
        code(apo::import::non_finite),
        help("every coordinate must be a finite number; the exporter wrote NaN or infinity")
    )]
    NonFinite {
        path: PathBuf,
        vertex: usize,
        x: f64,
        y: f64,
        z: f64,
    },

    #[error("{}: triangle {triangle} refers to vertex {vertex}, but there are only {vertices} vertices", path.display())]
    #[diagnostic(
        code(apo::import::bad_index),
        help("the file's face indices are out of range; re-export the model")
    )]
    BadIndex {
        path: PathBuf,
        triangle: usize,
        vertex: usize,
        vertices: usize,
    },

    #[error("{}: the model has no triangles", path.display())]
    #[diagnostic(
        code(apo::import::empty),
        help("the file parsed but describes no surface; check that it is the right file and that it contains faces")
    )]
    NoTriangles { path: PathBuf },
}

/// Reads a model file into a triangle mesh in the object's frame (the file's own units).
pub fn load_mesh(path: &Path) -> Result<TriangleMesh, ImportError> {
    let extension = path
        .extension()
        .and_then(|extension| extension.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let read = |path: &Path| {
        std::fs::read(path).map_err(|error| ImportError::Read {
            path: path.to_path_buf(),
            error,
        })
    };
    let mesh = match extension.as_str() {
        "step" | "stp" => {
            let bytes = read(path)?;
            let text = String::from_utf8(bytes).map_err(|error| ImportError::StepSyntax {
                path: path.to_path_buf(),
                detail: format!("the file is not UTF-8 text ({error})"),
                span: None,
                source_code: NamedSource::new(path.display().to_string(), String::new()),
            })?;
            step::read(path, text)?
        }
        "obj" => obj::read(path, &read(path)?)?,
        "stl" => stl::read(path, &read(path)?)?,
        _ => {
            return Err(ImportError::UnknownFormat {
                path: path.to_path_buf(),
                extension: path
                    .extension()
                    .map(|extension| format!(".{}", extension.to_string_lossy()))
                    .unwrap_or_default(),
            })
        }
    };
    validate(path, &mesh)?;
    Ok(mesh)
}

/// The checks every format shares: finite coordinates, indices in range, at least one triangle.
fn validate(path: &Path, mesh: &TriangleMesh) -> Result<(), ImportError> {
    if let Some((vertex, point)) = mesh
        .vertices
        .iter()
        .enumerate()
        .find(|(_, point)| !point.coords.iter().all(|c| c.is_finite()))
    {
        return Err(non_finite(path, vertex, point));
    }
    let vertices = mesh.vertices.len();
    for (triangle, corners) in mesh.triangles.iter().enumerate() {
        if let Some(&vertex) = corners.iter().find(|&&vertex| vertex >= vertices) {
            return Err(ImportError::BadIndex {
                path: path.to_path_buf(),
                triangle,
                vertex,
                vertices,
            });
        }
    }
    if mesh.triangles.is_empty() {
        return Err(ImportError::NoTriangles {
            path: path.to_path_buf(),
        });
    }
    Ok(())
}

fn non_finite(path: &Path, vertex: usize, point: &Point) -> ImportError {
    ImportError::NonFinite {
        path: path.to_path_buf(),
        vertex,
        x: point.x,
        y: point.y,
        z: point.z,
    }
}

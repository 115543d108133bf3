//! Wavefront OBJ models, read with tobj: every model in the file, polygons triangulated.

use std::path::Path;

use super::ImportError;
use crate::geom::{Point, TriangleMesh};

pub(super) fn read(path: &Path, bytes: &[u8]) -> Result<TriangleMesh, ImportError> {
    let options = tobj::LoadOptions {
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    // Materials do not matter for geometry: never open the `mtllib` files.
    let (models, _materials) = tobj::load_obj_buf(&mut &bytes[..], &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|error| ImportError::Obj {
        path: path.to_path_buf(),
        message: error.to_string(),
    })?;
    let mut mesh = TriangleMesh::default();
    for model in &models {
        let base = mesh.vertices.len();
        mesh.vertices.extend(
            model
                .mesh
                .positions
                .chunks_exact(3)
                .map(|xyz| Point::new(f64::from(xyz[0]), f64::from(xyz[1]), f64::from(xyz[2]))),
        );
        mesh.triangles
            .extend(model.mesh.indices.chunks_exact(3).map(|corners| {
                [
                    base + corners[0] as usize,
                    base + corners[1] as usize,
                    base + corners[2] as usize,
                ]
            }));
    }
    Ok(mesh)
}

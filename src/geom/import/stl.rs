//! STL models, ASCII or binary, read with stl_io as a triangle soup (three vertices per triangle).

use std::borrow::Cow;
use std::io::Cursor;
use std::path::Path;

use super::ImportError;
use crate::geom::{Point, TriangleMesh};

const BINARY_HEADER: usize = 84;
const BINARY_TRIANGLE: usize = 50;

pub(super) fn read(path: &Path, bytes: &[u8]) -> Result<TriangleMesh, ImportError> {
    let error = |message: String| ImportError::Stl {
        path: path.to_path_buf(),
        message,
    };
    let ascii = bytes.starts_with(b"solid") && !binary_size_matches(bytes);
    let mesh = if ascii {
        // stl_io wants "solid " with a space; a bare "solid" line is valid STL too.
        let bytes: Cow<[u8]> = match bytes.get(5) {
            Some(b'\n' | b'\r') => {
                let mut patched = b"solid ".to_vec();
                patched.extend_from_slice(&bytes[5..]);
                Cow::Owned(patched)
            }
            _ => Cow::Borrowed(bytes),
        };
        read_triangles(&bytes).map_err(|e| error(format!("ASCII STL: {e}")))?
    } else {
        if bytes.len() < BINARY_HEADER {
            return Err(error(format!(
                "the file has {} bytes, fewer than the 84-byte header of a binary STL, and does not start with `solid`",
                bytes.len()
            )));
        }
        if !binary_size_matches(bytes) {
            return Err(error(format!(
                "the binary header announces {} triangles ({} bytes), but the file has {} bytes",
                binary_count(bytes),
                BINARY_HEADER as u64 + BINARY_TRIANGLE as u64 * binary_count(bytes),
                bytes.len()
            )));
        }
        read_triangles(bytes).map_err(|e| error(format!("binary STL: {e}")))?
    };
    Ok(mesh)
}

/// Some exporters start binary files with "solid" too: the size decides.
fn binary_size_matches(bytes: &[u8]) -> bool {
    bytes.len() >= BINARY_HEADER
        && bytes.len() as u64 == BINARY_HEADER as u64 + BINARY_TRIANGLE as u64 * binary_count(bytes)
}

fn binary_count(bytes: &[u8]) -> u64 {
    let mut count = [0u8; 4];
    count.copy_from_slice(&bytes[80..84]);
    u64::from(u32::from_le_bytes(count))
}

fn read_triangles(bytes: &[u8]) -> std::io::Result<TriangleMesh> {
    let mut cursor = Cursor::new(bytes);
    let reader = stl_io::create_stl_reader(&mut cursor)?;
    let mut mesh = TriangleMesh::default();
    for triangle in reader {
        let triangle = triangle?;
        let base = mesh.vertices.len();
        mesh.vertices.extend(triangle.vertices.iter().map(|vertex| {
            Point::new(
                f64::from(vertex[0]),
                f64::from(vertex[1]),
                f64::from(vertex[2]),
            )
        }));
        mesh.triangles.push([base, base + 1, base + 2]);
    }
    Ok(mesh)
}

//! STL (ASCII and binary) via stl_io, with identical corner positions welded into shared
//! vertices.
//!
//! STL stores every triangle's three corner positions separately; without welding there is no
//! connectivity at all. Corners are welded when their f32 coordinates are bit-identical (with
//! −0 taken as +0), nothing looser: a tolerance would merge distinct vertices of fine meshes.

use super::LoadedMesh;
use crate::error::{Error, Location, Result};
use glam::DVec3;
use std::collections::HashMap;
use std::io::Cursor;
use std::path::Path;

/// Read an STL file, ASCII or binary.
///
/// A file is binary when its size is exactly `84 + 50 n` for the triangle count `n` in its
/// header, or when it does not start with `solid`; many binary files start with `solid` too,
/// which is why the size is checked first.
///
/// # Errors
/// [`Error::Io`] if the file cannot be read; [`Error::Parse`] for a truncated binary file
/// (naming the byte where it ends and the triangle it ends in) or bad ASCII (naming the facet);
/// [`Error::InvalidMesh`] naming the facet for a non-finite coordinate, and for no facets.
pub fn read_stl(path: &Path) -> Result<LoadedMesh> {
    let data = super::read_file(path)?;
    parse_stl(path, data)
}

/// Parse STL data held in memory (`path` names it in errors).
///
/// # Errors
/// As [`read_stl`].
pub fn parse_stl(path: &Path, mut data: Vec<u8>) -> Result<LoadedMesh> {
    let name = path.display().to_string();
    if data.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(super::no_faces(&name, super::EMPTY_FILE));
    }
    let declared = (data.len() >= 84)
        .then(|| u32::from_le_bytes([data[80], data[81], data[82], data[83]]) as u64);
    let size_matches = declared.is_some_and(|n| data.len() as u64 == 84 + 50 * n);
    let ascii = data.starts_with(b"solid") && !size_matches;
    if ascii {
        super::check_utf8(path, &data)?;
        // stl_io wants `solid ` with a space; a bare `solid` line is valid ASCII STL too.
        if data.len() > 5 && matches!(data[5], b'\n' | b'\r') {
            data.insert(5, b' ');
        }
    } else {
        if data.len() < 84 {
            return Err(Error::parse(
                path,
                Location::Byte(data.len() as u64),
                format!(
                    "truncated binary STL: {} bytes, shorter than the 84-byte header",
                    data.len()
                ),
            ));
        }
        let n = declared.unwrap_or(0);
        let need = 84 + 50 * n;
        if (data.len() as u64) < need {
            let whole = (data.len() as u64 - 84) / 50;
            return Err(Error::parse(
                path,
                Location::Byte(data.len() as u64),
                format!(
                    "truncated binary STL: the header declares {n} triangles ({need} bytes) \
                     but the file ends after {} bytes, inside triangle {whole}",
                    data.len()
                ),
            ));
        }
        if data.starts_with(b"solid") {
            // Binary despite the `solid` prefix (the size says so): stop stl_io's ASCII probe.
            data[0] = b'#';
        }
    }
    let mut cursor = Cursor::new(data);
    let reader = stl_io::create_stl_reader(&mut cursor)
        .map_err(|e| Error::parse(path, Location::Line(1), format!("STL: {e}")))?;
    let mut index: HashMap<[u32; 3], u32> = HashMap::new();
    let mut positions: Vec<DVec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    for (f, t) in reader.enumerate() {
        let t =
            t.map_err(|e| Error::parse(path, Location::Face(f), format!("STL: facet {f}: {e}")))?;
        let mut tri = [0u32; 3];
        for (k, v) in t.vertices.iter().enumerate() {
            let c = [v[0], v[1], v[2]];
            if c.iter().any(|x| !x.is_finite()) {
                return Err(Error::InvalidMesh {
                    source_name: Some(name.clone()),
                    location: Location::Face(f),
                    message: format!("corner {k} has a non-finite coordinate {c:?}"),
                });
            }
            let key = c.map(|x| (x + 0.0).to_bits());
            let next = positions.len() as u32;
            let id = *index.entry(key).or_insert(next);
            if id == next {
                positions.push(DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64));
            }
            tri[k] = id;
        }
        triangles.push(tri);
    }
    super::file_mesh(name, positions, triangles, 0, "the file has no facets")
}

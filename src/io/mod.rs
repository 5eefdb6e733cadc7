//! Reading and writing meshes: one file per format, chosen by extension.
//!
//! [`load`] is the entry point used by the CLI: it accepts a built-in surface specification
//! (see [`crate::mesh::builtin`]) or a path to an `.obj`, `.off`, `.ply` or `.stl` file.
//! [`read_mesh`] reads a file ([`obj`], [`off`], [`ply`], [`stl`]); polygons are split by
//! [`polygon::triangulate_polygon`] and counted in [`LoadedMesh::polygons_split`].
//! [`write_mesh`] writes `.obj`, `.off` or `.ply` (binary little-endian; [`ply::write_ply`]
//! adds per-vertex scalar properties), always atomically ([`atomic::write_atomic`]).
//!
//! Bad input is an error naming the file and the line (text), byte (binary), face or vertex:
//! [`Error::Io`] (missing, unreadable, a directory), [`Error::UnknownFormat`], [`Error::Parse`]
//! (syntax, numbers, non-UTF-8 text, truncation, headers whose counts disagree with the data)
//! and [`Error::InvalidMesh`] (non-finite coordinates, indices out of range, faces with fewer
//! than three corners, no faces).

pub mod atomic;
pub mod obj;
pub mod off;
pub mod ply;
pub mod polygon;
pub mod stl;
mod write;

pub use write::{writable_format, write_mesh, write_obj, write_off};

use crate::error::{Error, Location, Result};
use crate::mesh::TriMesh;
use crate::mesh::builtin::Builtin;
use std::path::Path;

/// A mesh as read, with what reading it involved.
#[derive(Debug, Clone)]
pub struct LoadedMesh {
    /// The triangle mesh.
    pub mesh: TriMesh,
    /// Polygons with more than three corners that were split into triangles.
    pub polygons_split: usize,
    /// Where it came from: the path as given, or the canonical built-in specification.
    pub source: String,
    /// The built-in surface, when it is one (it carries the analytic curvature).
    pub builtin: Option<Builtin>,
}

/// Mesh file formats hodge reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Wavefront OBJ.
    Obj,
    /// Object File Format (ASCII).
    Off,
    /// Stanford PLY (ASCII or binary).
    Ply,
    /// STL (ASCII or binary).
    Stl,
}

impl Format {
    /// The format named by `path`'s extension (case-insensitive).
    ///
    /// # Errors
    /// [`Error::UnknownFormat`] for any other extension.
    pub fn from_path(path: &Path) -> Result<Format> {
        let ext = extension_lowercase(path);
        match ext.as_str() {
            "obj" => Ok(Format::Obj),
            "off" => Ok(Format::Off),
            "ply" => Ok(Format::Ply),
            "stl" => Ok(Format::Stl),
            _ => Err(Error::UnknownFormat {
                path: path.to_path_buf(),
                extension: ext,
            }),
        }
    }
}

/// `path`'s extension in lower case, empty when it has none (or it is not UTF-8): what
/// hodge's commands choose a file format by.
pub fn extension_lowercase(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// Load a built-in surface (`torus`, `icosphere:4`, ...) or a mesh file.
///
/// A string that parses as a built-in specification is one (write `./torus` for a file named
/// `torus`). The mesh is validated ([`TriMesh::validate`]).
///
/// # Errors
/// [`Error::BadBuiltin`] for a built-in name with bad parameters; otherwise as [`read_mesh`].
pub fn load(spec: &str) -> Result<LoadedMesh> {
    if let Some(b) = Builtin::parse(spec)? {
        return Ok(LoadedMesh {
            mesh: b.mesh(),
            polygons_split: 0,
            source: b.spec(),
            builtin: Some(b),
        });
    }
    read_mesh(Path::new(spec))
}

/// Read a mesh file, the format chosen by its extension.
///
/// # Errors
/// [`Error::UnknownFormat`], [`Error::Io`] (missing, unreadable, a directory),
/// [`Error::Parse`] (naming the line or byte) and [`Error::InvalidMesh`] (naming the face or
/// vertex, e.g. an index out of range or a non-finite coordinate; or no faces at all).
pub fn read_mesh(path: &Path) -> Result<LoadedMesh> {
    match Format::from_path(path)? {
        Format::Obj => obj::read_obj(path),
        Format::Off => off::read_off(path),
        Format::Ply => ply::read_ply(path),
        Format::Stl => stl::read_stl(path),
    }
}

/// The bytes of a file: memory-mapped, or owned when mapping is not possible (empty files).
pub(crate) enum FileBytes {
    Map(memmap2::Mmap),
    Owned(Vec<u8>),
}

impl std::ops::Deref for FileBytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            FileBytes::Map(m) => m,
            FileBytes::Owned(v) => v,
        }
    }
}

/// Open `path` for reading, refusing directories with a clear error.
fn open_file(path: &Path) -> Result<std::fs::File> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.is_dir() {
        return Err(Error::io(
            path,
            std::io::Error::new(
                std::io::ErrorKind::IsADirectory,
                "is a directory, not a mesh file",
            ),
        ));
    }
    std::fs::File::open(path).map_err(|e| Error::io(path, e))
}

/// Map `path` into memory (read-only).
pub(crate) fn map_file(path: &Path) -> Result<FileBytes> {
    let file = open_file(path)?;
    let len = file.metadata().map_err(|e| Error::io(path, e))?.len();
    if len == 0 {
        return Ok(FileBytes::Owned(Vec::new()));
    }
    // SAFETY: the map is read-only and private to this call; hodge does not modify its input
    // files. Another process truncating the file while it is read is outside our control
    // (as with any memory-mapped reader); the parse only reads through bounds-checked slices.
    match unsafe { memmap2::Mmap::map(&file) } {
        Ok(m) => Ok(FileBytes::Map(m)),
        // Some files (pipes, special files) cannot be mapped: read them instead.
        Err(_) => {
            let mut v = Vec::new();
            std::io::Read::read_to_end(&mut &file, &mut v).map_err(|e| Error::io(path, e))?;
            Ok(FileBytes::Owned(v))
        }
    }
}

/// Read all of `path` into memory.
pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>> {
    let mut file = open_file(path)?;
    let mut v = Vec::new();
    std::io::Read::read_to_end(&mut file, &mut v).map_err(|e| Error::io(path, e))?;
    Ok(v)
}

/// Error for a text file that is not UTF-8, naming the line.
pub(crate) fn check_utf8(path: &Path, data: &[u8]) -> Result<()> {
    if let Err(e) = std::str::from_utf8(data) {
        let at = e.valid_up_to();
        let line = line_of(data, at);
        return Err(Error::parse(
            path,
            Location::Line(line),
            format!("not UTF-8 text (byte 0x{:02x} at offset {at})", data[at]),
        ));
    }
    Ok(())
}

/// 1-based line number of byte offset `at` in `data` (the line after the last one for an offset
/// past the end).
pub(crate) fn line_of(data: &[u8], at: usize) -> usize {
    1 + data[..at.min(data.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

/// The message for a file with nothing in it but white space.
pub(crate) const EMPTY_FILE: &str = "the file is empty (no faces)";

/// The message for a file with content but no face.
pub(crate) const NO_FACES: &str = "the file has no faces";

/// [`Error::InvalidMesh`] for a file `name` without faces, `message` saying how.
pub(crate) fn no_faces(name: &str, message: &str) -> Error {
    Error::invalid(Location::None, message).with_source(name)
}

/// The end of every file reader: refuse a file without faces (with `none`, e.g. [`NO_FACES`]),
/// validate the mesh ([`TriMesh::new`]) and name `name` as its source.
pub(crate) fn file_mesh(
    name: String,
    positions: Vec<glam::DVec3>,
    triangles: Vec<[u32; 3]>,
    polygons_split: usize,
    none: &str,
) -> Result<LoadedMesh> {
    if triangles.is_empty() {
        return Err(no_faces(&name, none));
    }
    let mesh = TriMesh::new(positions, triangles).map_err(|e| e.with_source(&name))?;
    Ok(LoadedMesh {
        mesh,
        polygons_split,
        source: name,
        builtin: None,
    })
}

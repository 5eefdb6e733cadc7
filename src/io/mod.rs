//! Reading and writing meshes: one file per format, chosen by extension.
//!
//! [`load`] is the entry point used by the CLI: it accepts a built-in surface specification
//! (see [`crate::mesh::builtin`]) or a path to an `.obj`, `.off`, `.ply` or `.stl` file.

pub mod atomic;
pub mod obj;

use crate::error::{Error, Result};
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
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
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
        Format::Obj => obj::read_obj_tobj(path),
        _ => Err(Error::io(
            path,
            std::io::Error::other("reader not implemented yet"),
        )),
    }
}

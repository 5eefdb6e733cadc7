//! Mesh writers for OBJ and OFF (text) and the dispatch by extension. PLY is in [`super::ply`].
//!
//! Coordinates are written with Rust's shortest round-trip formatting, so reading a written
//! file gives back bit-identical positions.

use super::Format;
use super::atomic::{io_err, write_atomic};
use crate::error::{Error, Result};
use crate::mesh::TriMesh;
use std::io::Write;
use std::path::Path;

/// Write `mesh` to `path` in the format named by its extension (`.obj`, `.off`, `.ply`),
/// atomically. PLY is binary little-endian without extra properties.
///
/// # Errors
/// [`Error::UnknownFormat`] for any other extension (STL is read, not written);
/// [`Error::Io`] if the file cannot be written.
pub fn write_mesh(path: &Path, mesh: &TriMesh) -> Result<()> {
    match writable_format(path)? {
        Format::Obj => write_obj(path, mesh),
        Format::Off => write_off(path, mesh),
        Format::Ply => super::ply::write_ply(path, mesh, &[]),
        Format::Stl => unreachable!("writable_format refuses STL"),
    }
}

/// The format [`write_mesh`] would write `path` in, so that a command can refuse a bad output
/// name before doing its work.
///
/// # Errors
/// [`Error::UnknownFormat`] for an extension other than `.obj`, `.off` and `.ply`.
pub fn writable_format(path: &Path) -> Result<Format> {
    match Format::from_path(path)? {
        Format::Stl => Err(Error::UnknownFormat {
            path: path.to_path_buf(),
            extension: "stl (hodge reads STL but writes only .obj, .off and .ply)".into(),
        }),
        f => Ok(f),
    }
}

/// Write `mesh` as Wavefront OBJ (`v x y z` lines, then `f a b c` with 1-based indices),
/// atomically.
///
/// # Errors
/// [`Error::Io`] if the file cannot be written.
pub fn write_obj(path: &Path, mesh: &TriMesh) -> Result<()> {
    let io = io_err(path);
    write_atomic(path, |w| {
        writeln!(
            w,
            "# written by hodge {}: {} vertices, {} triangles",
            env!("CARGO_PKG_VERSION"),
            mesh.n_vertices(),
            mesh.n_faces()
        )
        .map_err(&io)?;
        for p in &mesh.positions {
            writeln!(w, "v {:?} {:?} {:?}", p.x, p.y, p.z).map_err(&io)?;
        }
        for t in &mesh.triangles {
            writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).map_err(&io)?;
        }
        Ok(())
    })
}

/// Write `mesh` as ASCII OFF (`OFF`, counts, vertices, then `3 a b c` with 0-based indices),
/// atomically.
///
/// # Errors
/// [`Error::Io`] if the file cannot be written.
pub fn write_off(path: &Path, mesh: &TriMesh) -> Result<()> {
    let io = io_err(path);
    write_atomic(path, |w| {
        writeln!(w, "OFF").map_err(&io)?;
        writeln!(w, "{} {} 0", mesh.n_vertices(), mesh.n_faces()).map_err(&io)?;
        for p in &mesh.positions {
            writeln!(w, "{:?} {:?} {:?}", p.x, p.y, p.z).map_err(&io)?;
        }
        for t in &mesh.triangles {
            writeln!(w, "3 {} {} {}", t[0], t[1], t[2]).map_err(&io)?;
        }
        Ok(())
    })
}

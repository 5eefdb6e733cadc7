//! `manifest.json`: the index of an export folder, one entry per file with the facts its binary
//! formats cannot carry.

use super::ExportFormat;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One file in a [`Manifest`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestEntry {
    /// File name inside the output folder.
    pub file: String,
    /// The quantity's name (`L`, `d0`, `V`, ...).
    pub operator: String,
    /// `mtx`, `npz` or `petsc`.
    pub format: ExportFormat,
    /// How it is stored: `sparse csc`, `coordinate symmetric (lower triangle)`, `PETSc Mat (AIJ)`, ...
    pub storage: String,
    /// Rows and columns.
    pub shape: [usize; 2],
    /// Stored entries of the matrix (both triangles counted; for a dense array rows × cols).
    pub nnz: usize,
    /// Element type: `float64` or `int64` (PETSc files hold float64 only).
    pub dtype: String,
    /// What it is.
    pub description: String,
    /// What the rows index.
    pub rows: String,
    /// What the columns index.
    pub columns: String,
    /// Its own sign convention or normalisation.
    pub convention: String,
    /// Weak (integrated), pointwise or topological.
    pub integration: String,
    /// The mass kind, when the quantity depends on it.
    pub mass_kind: Option<String>,
    /// The source mesh with its counts.
    pub mesh: String,
    /// hodge's version that wrote it.
    pub hodge_version: String,
}

/// A quantity that `all` asked for but that is not defined on the mesh, so no file was written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkippedEntry {
    /// The file name it would have had.
    pub file: String,
    /// The quantity's name (`star1_inv`, ...).
    pub operator: String,
    /// `mtx`, `npz` or `petsc`.
    pub format: ExportFormat,
    /// Why: the first diagonal entry with no inverse (`edge 12 has diagonal entry 0, ...`).
    pub reason: String,
    /// The source mesh with its counts.
    pub mesh: String,
    /// hodge's version that skipped it.
    pub hodge_version: String,
}

/// `manifest.json`: every file hodge has written into the folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// hodge's version that last wrote the manifest.
    pub hodge_version: String,
    /// The global conventions ([`CONVENTION`](super::CONVENTION)).
    pub convention: String,
    /// One entry per file.
    pub files: Vec<ManifestEntry>,
    /// Quantities requested through `all` that are not defined on the mesh and were not
    /// written (absent in manifests of older hodge versions).
    #[serde(default)]
    pub skipped: Vec<SkippedEntry>,
}

/// The manifest's file name.
pub const MANIFEST: &str = "manifest.json";

impl Manifest {
    /// Write it as pretty-printed JSON with a final newline (errors name `path`).
    pub(crate) fn write(&self, w: &mut impl std::io::Write, path: &Path) -> Result<()> {
        serde_json::to_writer_pretty(&mut *w, self)
            .map_err(|e| Error::io(path, std::io::Error::other(e)))?;
        writeln!(w).map_err(|e| Error::io(path, e))
    }
}

/// The files and skips listed by an existing manifest at `path` (none when there is none).
///
/// # Errors
/// [`Error::Io`] when it cannot be read; [`Error::InvalidArgument`] when it is not a hodge
/// manifest, unless `force` (then it is replaced and lists nothing).
pub(crate) fn read_existing(
    path: &Path,
    force: bool,
) -> Result<(Vec<ManifestEntry>, Vec<SkippedEntry>)> {
    if !path.exists() {
        return Ok(Default::default());
    }
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    match serde_json::from_str::<Manifest>(&text) {
        Ok(m) => Ok((m.files, m.skipped)),
        Err(e) if !force => Err(Error::arg(
            "output",
            format!(
                "{} exists but is not a hodge manifest ({e}); pass --force to replace it",
                path.display()
            ),
        )),
        Err(_) => Ok(Default::default()),
    }
}

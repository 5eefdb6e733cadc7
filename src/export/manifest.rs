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
    /// The shape as NumPy reads it: `[n]` for a per-element vector (`(n,)`), `[rows, cols]`
    /// otherwise.
    pub shape: Vec<usize>,
    /// Stored entries of a sparse matrix (both triangles counted); absent for dense arrays.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nnz: Option<usize>,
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
    /// Which Laplacian (`cotan`, `intrinsic-delaunay`, `robust`) L, M and ⋆0 were taken from
    /// ([`crate::intrinsic::LaplacianKind`]); absent for the quantities that do not depend on
    /// the choice and in manifests of older hodge versions.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub laplacian: Option<String>,
    /// The degenerate-face policy of the measures (`error`, `drop`, `clamp(1e5)`; absent in
    /// manifests of older hodge versions).
    #[serde(default)]
    pub degenerate_policy: Option<String>,
    /// For `star1_inv`: the cotan weights that are not zero but tiny, whose inverses are huge
    /// (absent when there are none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub near_zero_weights: Option<NearZeroWeights>,
    /// The source mesh with its counts.
    pub mesh: String,
    /// hodge's version that wrote it.
    pub hodge_version: String,
}

/// Near-zero diagonal entries of an inverted star: $0 < |w_e| <$ `relative_threshold` ·
/// $\max_e |w_e|$.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NearZeroWeights {
    /// How many entries are below the threshold.
    pub count: usize,
    /// The threshold relative to the largest $|w_e|$ ([`NEAR_ZERO_RELATIVE`]).
    pub relative_threshold: f64,
    /// The first such edge.
    pub first_edge: usize,
    /// The largest inverse written, $\max 1/|w_e|$ over them.
    pub largest_inverse: f64,
}

/// The relative threshold of [`NearZeroWeights`]: $10^{-12}$.
pub const NEAR_ZERO_RELATIVE: f64 = 1e-12;

/// The near-zero entries of `weights` (none: `None`); exact zeros are not counted (they have
/// no inverse at all).
pub fn near_zero_weights(weights: &[f64]) -> Option<NearZeroWeights> {
    let max = weights.iter().fold(0.0f64, |m, w| m.max(w.abs()));
    let limit = NEAR_ZERO_RELATIVE * max;
    let mut found: Option<NearZeroWeights> = None;
    for (e, w) in weights.iter().enumerate() {
        if *w != 0.0 && w.abs() < limit {
            let n = found.get_or_insert(NearZeroWeights {
                count: 0,
                relative_threshold: NEAR_ZERO_RELATIVE,
                first_edge: e,
                largest_inverse: 0.0,
            });
            n.count += 1;
            n.largest_inverse = n.largest_inverse.max(1.0 / w.abs());
        }
    }
    found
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

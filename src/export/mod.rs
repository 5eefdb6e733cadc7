//! Exporting operators and fields for other tools: Matrix Market, SciPy `.npz`/`.npy`, PETSc
//! binary, with a `manifest.json`; reading hodge's own files back; conversions to and from
//! nalgebra-sparse and sprs.
//!
//! Every file records what it holds. Matrix Market files carry `%` comment lines (operator,
//! what rows and columns index, the sign convention, weak or pointwise, the mass kind, the
//! source mesh, hodge's version); the binary formats cannot, so `manifest.json` lists every
//! file with the same facts.
//!
//! | format | sparse operators | dense arrays |
//! |---|---|---|
//! | [`ExportFormat::Mtx`] | `coordinate real symmetric` (lower triangle) or `general`, 1-based | `array real` / `array integer`, column-major |
//! | [`ExportFormat::Npz`] | `.npz` as `scipy.sparse.save_npz` writes a CSC matrix | `.npy` (float64, or int64 for F and E) |
//! | [`ExportFormat::Petsc`] | PETSc binary `Mat` (AIJ, big-endian) | a `Vec` for one column, else a `Mat` with every entry stored |
//!
//! Conventions (the same in every file): L is positive semidefinite, $L = d_0^\top\star_1 d_0$,
//! $L_{ij} = -\tfrac12(\cot\alpha+\cot\beta)$; libigl's `cotmatrix` is $-L$. L and the mass
//! matrices are weak (integrated); $M^{-1}L$ is pointwise. Edges run from the lower to the
//! higher vertex index. F and E hold 0-based vertex indices in every format.
//!
//! An export replaces its folder whole: the new export (the files written now and those of
//! earlier exports that it keeps) is staged in a hidden sibling folder and swapped in only once
//! every file is complete and synced, so an error, a signal or a `kill -9` at any moment leaves
//! the old export or the new one, each with a manifest that matches its files. See
//! [`export_requests`].
//!
//! `--ops all` means every quantity defined on the mesh: an inverse star whose diagonal has a
//! zero entry (⋆1⁻¹ where a cotan weight is exactly 0, as on `torus`) is skipped and listed in
//! the manifest's `skipped`; asked for by name it is an error naming the element. See
//! [`export_requests`].

mod array;
mod bytes;
pub mod interop;
mod manifest;
pub mod mtx;
pub mod npy;
pub mod petsc;
mod quantity;
mod replace;
pub use replace::{check_replaceable, replace_folder};
mod source;

pub(crate) use array::CscParts;
pub use array::{DenseArray, DenseData};
#[cfg(feature = "nalgebra")]
pub use interop::{from_nalgebra_csc, to_nalgebra_csc};
#[cfg(feature = "sprs")]
pub use interop::{from_sprs, to_sprs};
pub use manifest::{
    MANIFEST, Manifest, ManifestEntry, NEAR_ZERO_RELATIVE, NearZeroWeights, SkippedEntry,
    near_zero_weights,
};
#[cfg(feature = "sprs")]
pub use mtx::read_mtx;
pub use mtx::{read_mtx_array, write_mtx_array, write_mtx_sparse};
pub use npy::{
    read_npy, read_npy_real, read_npz, save_npy, save_npz, write_npy, write_npz, write_npz_arrays,
};
pub use petsc::{
    PetscObject, read_petsc, write_petsc_array, write_petsc_mat, write_petsc_mat_symmetric,
    write_petsc_vec,
};
pub use quantity::{Quantity, QuantityInfo, Request};
pub use source::{Payload, Source};

use crate::error::{Error, Result};
use crate::intrinsic::LaplacianKind;
use crate::operators::MassKind;
use crate::surface::Surface;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;
use std::str::FromStr;

/// hodge's version, recorded in every exported file.
pub const HODGE_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The sign convention, as recorded in every file and in the manifest.
pub const CONVENTION: &str = "L = d0^T *1 d0 is positive semidefinite: L_ij = -(cot a + cot b)/2, \
L_ii = sum_j w_ij (one cotangent on a boundary edge); libigl's cotmatrix = -L. L and the mass \
matrices are weak (integrated); M^-1 L is pointwise. Edges are oriented from the lower to the \
higher vertex index; d0 has -1 at the tail and +1 at the head; d1 follows each face's \
orientation. Indices in F and E are 0-based.";

/// The output formats of [`export`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExportFormat {
    /// Matrix Market text (`.mtx`).
    Mtx,
    /// SciPy `.npz` for sparse operators, NumPy `.npy` for dense arrays.
    Npz,
    /// PETSc binary (`.petsc`).
    Petsc,
}

impl ExportFormat {
    /// The names [`FromStr`] takes (besides the alias `npy` for npz).
    pub const NAMES: &'static [&'static str] = &["mtx", "npz", "petsc"];

    /// The name used on the command line and in the manifest.
    pub fn name(&self) -> &'static str {
        match self {
            ExportFormat::Mtx => "mtx",
            ExportFormat::Npz => "npz",
            ExportFormat::Petsc => "petsc",
        }
    }

    /// The file extension for a sparse operator (`sparse`) or a dense array.
    pub fn extension(&self, sparse: bool) -> &'static str {
        match (self, sparse) {
            (ExportFormat::Mtx, _) => "mtx",
            (ExportFormat::Npz, true) => "npz",
            (ExportFormat::Npz, false) => "npy",
            (ExportFormat::Petsc, _) => "petsc",
        }
    }
}

impl std::fmt::Display for ExportFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ExportFormat {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "mtx" => Ok(ExportFormat::Mtx),
            "npz" | "npy" => Ok(ExportFormat::Npz),
            "petsc" => Ok(ExportFormat::Petsc),
            _ => Err(Error::arg(
                "format",
                format!("unknown export format {s:?} (expected mtx, npz or petsc)"),
            )),
        }
    }
}

/// Options of [`export`].
#[derive(Debug, Clone, Copy)]
pub struct ExportOptions {
    /// The file format.
    pub format: ExportFormat,
    /// The diagonal mass kind for M, ⋆0, ⋆0⁻¹, area and the pointwise curvatures.
    pub mass: MassKind,
    /// Replace existing files.
    pub force: bool,
    /// Deflate `.npz` members (npz only).
    pub compress: bool,
    /// The Laplacian that L, M and ⋆0 are taken from (see [`Quantity::under`]); with an
    /// intrinsic one, M and ⋆0 are its mass of kind `mass` on the intrinsic triangles
    /// ([`MassKind::Barycentric`] is robust-laplacian's M).
    pub laplacian: LaplacianKind,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions {
            format: ExportFormat::Npz,
            mass: MassKind::default(),
            force: false,
            compress: false,
            laplacian: LaplacianKind::Cotan,
        }
    }
}

/// Write one payload in `format` to `w`, with `comments` in the Matrix Market header.
fn write_payload(
    w: &mut std::io::BufWriter<&mut std::fs::File>,
    payload: &Payload,
    info: &QuantityInfo,
    opts: &ExportOptions,
    comments: &[String],
    path: &Path,
) -> Result<String> {
    Ok(match (opts.format, payload) {
        (ExportFormat::Mtx, Payload::Sparse(m)) => {
            write_mtx_sparse(w, m, info.symmetric, comments, path)?;
            if info.symmetric {
                "Matrix Market coordinate real symmetric (lower triangle, 1-based)".into()
            } else {
                "Matrix Market coordinate real general (1-based)".into()
            }
        }
        (ExportFormat::Mtx, Payload::Dense(a)) => {
            write_mtx_array(w, a, comments, path)?;
            "Matrix Market array (column-major)".into()
        }
        (ExportFormat::Npz, Payload::Sparse(m)) => {
            write_npz(&mut *w, m, opts.compress, path)?;
            format!(
                "scipy.sparse CSC .npz ({})",
                if opts.compress { "deflated" } else { "stored" }
            )
        }
        (ExportFormat::Npz, Payload::Dense(a)) => {
            write_npy(w, a, path)?;
            "NumPy .npy (C order)".into()
        }
        (ExportFormat::Petsc, Payload::Sparse(m)) => {
            if info.symmetric {
                // Symmetric by construction (checked exactly in the tests and by the
                // conformance run): skip the check, which costs as much as the write.
                petsc::write_petsc_mat_symmetric(w, m, path)?;
            } else {
                write_petsc_mat(w, m, path)?;
            }
            "PETSc binary Mat (AIJ, big-endian, 32-bit indices)".into()
        }
        (ExportFormat::Petsc, Payload::Dense(a)) => {
            write_petsc_array(w, a, path)?;
            if a.cols == 1 {
                "PETSc binary Vec (big-endian)".into()
            } else {
                "PETSc binary Mat (AIJ, every entry stored, big-endian)".into()
            }
        }
    })
}

/// Export `quantities` of `surface` into the folder `dir` (created if absent), plus or
/// updating `manifest.json`; every quantity is required ([`export_requests`] with
/// [`Request::required`] set).
///
/// # Errors
/// As [`export_requests`].
pub fn export(
    surface: &Surface,
    quantities: &[Quantity],
    dir: &Path,
    opts: &ExportOptions,
) -> Result<Manifest> {
    let requests: Vec<Request> = quantities
        .iter()
        .map(|&quantity| Request {
            quantity,
            required: true,
        })
        .collect();
    export_requests(surface, &requests, dir, opts)
}

/// Whether `name` is a temporary file that an export by an earlier hodge version left when it
/// was killed: `.FILE.XXXXXX.tmp` for a file name an export writes.
fn is_stale_temporary(name: &str) -> bool {
    let Some(inner) = name.strip_prefix('.').and_then(|n| n.strip_suffix(".tmp")) else {
        return false;
    };
    let Some((file, random)) = inner.rsplit_once('.') else {
        return false;
    };
    let ours = file == MANIFEST
        || Quantity::ALL.iter().any(|q| {
            [ExportFormat::Mtx, ExportFormat::Npz, ExportFormat::Petsc]
                .iter()
                .flat_map(|f| [f.extension(true), f.extension(false)])
                .any(|ext| file == format!("{}.{ext}", q.name()))
        });
    ours && random.len() == 6 && random.bytes().all(|b| b.is_ascii_alphanumeric())
}

/// Write the file `name` of the staged export: created new in the staging folder, filled
/// through a buffered writer, and handed to `staging` to be synced before the commit
/// ([`replace::Staging::sync_later`]); a failed sync names `shown`, the file as the user will
/// see it.
fn write_file<F>(staging: &mut replace::Staging, name: &str, shown: &Path, write: F) -> Result<()>
where
    F: FnOnce(&mut std::io::BufWriter<&mut std::fs::File>) -> Result<()>,
{
    let path = &staging.path().join(name);
    // Created under the lock of the temporary paths, so that no file appears in a staging
    // folder that an interruption is removing.
    let mut f = crate::io::atomic::while_listed_paths_hold(|| std::fs::File::create_new(path))
        .map_err(|e| Error::io(path, e))?;
    {
        let mut w = std::io::BufWriter::with_capacity(1 << 20, &mut f);
        write(&mut w)?;
        w.flush().map_err(|e| Error::io(path, e))?;
    }
    staging.sync_later(f, shown)
}

/// Check an export before anything is computed: `compress` only with npz, `dir` usable, and
/// (without `opts.force`) none of the files it would write already there. Removes what killed
/// exports left beside `dir`. Returns the folder and each request with its file name.
fn plan(
    requests: &[Request],
    dir: &Path,
    opts: &ExportOptions,
) -> Result<(replace::Target, Vec<(Request, String)>)> {
    if opts.compress && opts.format != ExportFormat::Npz {
        return Err(Error::arg(
            "compress",
            format!(
                "compression applies to npz only, not {}",
                opts.format.name()
            ),
        ));
    }
    if opts.laplacian.is_intrinsic() {
        for r in requests.iter().filter(|r| r.required) {
            r.quantity.under(opts.laplacian)?;
        }
    }
    let target = replace::Target::new(dir)?;
    target.clean_stale(&is_stale_temporary);
    let targets: Vec<(Request, String)> = requests
        .iter()
        .map(|&r| {
            let info = r.quantity.info();
            (
                r,
                format!("{}.{}", info.name, opts.format.extension(info.sparse)),
            )
        })
        .collect();
    if !opts.force {
        let existing: Vec<String> = targets
            .iter()
            .map(|t| dir.join(&t.1))
            .filter(|p| p.exists())
            .map(|p| p.display().to_string())
            .collect();
        if let Some(first) = existing.first() {
            return Err(Error::io(
                first,
                std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    format!(
                        "{}{}",
                        crate::io::atomic::EXISTS,
                        if existing.len() > 1 {
                            format!(" (and {})", existing[1..].join(", "))
                        } else {
                            String::new()
                        }
                    ),
                ),
            ));
        }
    }
    Ok((target, targets))
}

/// The checks [`export_requests`] makes before it computes anything (see there), on their
/// own: a caller that must build the [`Surface`] first (reading and measuring a large mesh)
/// calls this before, so that an export that would be refused fails at once.
///
/// # Errors
/// As [`export_requests`]' refusals: an existing file without `force`, a `dir` that cannot
/// hold an export, `compress` with a format other than npz.
pub fn check_outputs(requests: &[Request], dir: &Path, opts: &ExportOptions) -> Result<()> {
    plan(requests, dir, opts).map(|_| ())
}

/// Export the requested quantities of `surface` into the folder `dir` (created if absent), plus
/// or updating `manifest.json`.
///
/// Files are named `<name>.<ext>` (`L.npz`, `V.npy`, `d0.mtx`, `M.petsc`). Before anything is
/// computed, existing files of those names are an error unless `opts.force`. The folder is
/// replaced whole: the new export is written into a hidden staging folder beside `dir`
/// (`.hodge-export.NAME.*`), with the files of the old export that are not replaced
/// (hard-linked) and the manifest, all synced, and then swapped in for `dir` in one rename
/// (see the module `replace`); so at every moment, `kill -9` included, `dir` holds the old
/// export or the new one, whole. An existing hodge manifest keeps its entries for other files
/// that still exist (so that exports in several formats into one folder are all listed).
/// Staging folders and hidden temporary files that killed exports left are removed first.
///
/// A request that is not [`Request::required`] (from `all`) and not defined on this mesh (an
/// inverse star with a zero diagonal entry, see [`Source::try_compute`]) writes no file and is
/// listed in [`Manifest::skipped`] with the first such entry; a required one is an error.
/// Skips recorded by earlier exports stay listed unless this export asks for that file again
/// or the file now exists.
///
/// # Errors
/// [`Error::Io`] naming an existing file (without `force`), a `dir` that is a file, holds a
/// sub-folder or is (or contains) the current folder, or a file that cannot be written;
/// [`Error::InvalidArgument`] for `compress` with a format other than npz, or an unreadable
/// existing manifest (without `force`); and the errors of [`Source::compute`] (for a required
/// quantity) or [`Source::try_compute`]. On any error `dir` is as it was (a `dir` that did
/// not exist is not created).
pub fn export_requests(
    surface: &Surface,
    requests: &[Request],
    dir: &Path,
    opts: &ExportOptions,
) -> Result<Manifest> {
    let (target, targets) = plan(requests, dir, opts)?;
    // Read an existing manifest and list the old files before writing anything, so that a bad
    // manifest or a sub-folder stops the export.
    let (mut kept, mut kept_skipped) = manifest::read_existing(&dir.join(MANIFEST), opts.force)?;
    let carried = target.kept_entries(
        &|name| targets.iter().any(|t| t.1 == name),
        &is_stale_temporary,
    )?;
    let source = Source::new(surface, opts.mass);
    // On first use, after the first quantity: its E may then come from L (no topology).
    let mesh_line_cell = std::cell::OnceCell::new();
    let mesh_line = || mesh_line_cell.get_or_init(|| source.mesh_line()).clone();
    let mut staging = target.stage()?;
    let mut entries = Vec::new();
    let mut skipped = Vec::new();
    for (request, file) in &targets {
        let info = match request.quantity.info_under(opts.laplacian, opts.mass) {
            Ok(info) => info,
            Err(_) => {
                // Only quantities from `all` get here (plan refused the named ones).
                skipped.push(SkippedEntry {
                    file: file.clone(),
                    operator: request.quantity.name().into(),
                    format: opts.format,
                    reason: format!(
                        "built on the mesh's cotan weights or mass, not on the {} Laplacian",
                        opts.laplacian
                    ),
                    mesh: mesh_line(),
                    hodge_version: HODGE_VERSION.into(),
                });
                continue;
            }
        };
        // The file keeps the asked name (L), the facts are those of what was computed
        // (L_robust's description, the mass kind's for M).
        let computed = request.quantity.under(opts.laplacian)?;
        let laplacian = request
            .quantity
            .follows_laplacian()
            .then(|| opts.laplacian.name().to_string());
        let payload = match source.try_compute_under(request.quantity, opts.laplacian)? {
            Ok(p) => p,
            Err(undefined) if !request.required => {
                skipped.push(SkippedEntry {
                    file: file.clone(),
                    operator: info.name.into(),
                    format: opts.format,
                    reason: undefined.to_string(),
                    mesh: mesh_line(),
                    hodge_version: HODGE_VERSION.into(),
                });
                continue;
            }
            Err(undefined) => return Err(undefined.into()),
        };
        let [r, c] = payload.shape();
        let mass_kind = match request.quantity.fixed_mass() {
            Some(kind) => Some(kind.name().to_string()),
            None => (info.uses_mass || computed != request.quantity && laplacian.is_some())
                .then(|| opts.mass.name().to_string()),
        };
        let comments = vec![
            format!("hodge {HODGE_VERSION} export: {}", info.name),
            format!("operator: {}", info.description),
            format!("shape: {r} x {c} (rows = {}, columns = {})", info.rows, info.columns),
            format!("convention: {}", info.convention),
            format!("integration: {}", info.integration),
            format!("mass kind: {}", mass_kind.as_deref().unwrap_or("not used")),
            format!("laplacian: {}", laplacian.as_deref().unwrap_or("not used")),
            format!("mesh: {}", mesh_line()),
            "global conventions: L positive semidefinite; libigl's cotmatrix = -L; F and E indices are 0-based".into(),
        ];
        // Errors name the file as the user will see it.
        let shown = dir.join(file);
        let mut storage = String::new();
        write_file(&mut staging, file, &shown, |w| {
            storage = write_payload(w, &payload, &info, opts, &comments, &shown)?;
            Ok(())
        })
        .map_err(|e| match e {
            Error::Io { source, .. } => Error::io(&shown, source),
            e => e,
        })?;
        let dtype = match (&payload, opts.format) {
            (
                Payload::Dense(DenseArray {
                    data: DenseData::Index(_),
                    ..
                }),
                f,
            ) if f != ExportFormat::Petsc => "int64",
            _ => "float64",
        };
        let (shape, nnz) = match &payload {
            Payload::Dense(a) if a.vector => (vec![r], None),
            Payload::Dense(_) => (vec![r, c], None),
            Payload::Sparse(_) => (vec![r, c], Some(payload.nnz())),
        };
        let near_zero_weights = (request.quantity == Quantity::Star1Inv)
            .then(|| near_zero_weights(surface.cotan_weights()))
            .flatten();
        entries.push(ManifestEntry {
            file: file.clone(),
            operator: info.name.into(),
            format: opts.format,
            storage,
            shape,
            nnz,
            degenerate_policy: Some(surface.policy().describe()),
            near_zero_weights,
            dtype: dtype.into(),
            description: info.description.into(),
            rows: info.rows.into(),
            columns: info.columns.into(),
            convention: info.convention.into(),
            integration: info.integration.into(),
            mass_kind,
            laplacian,
            mesh: mesh_line(),
            hodge_version: HODGE_VERSION.into(),
        });
    }
    for name in &carried {
        crate::io::atomic::while_listed_paths_hold(|| staging.keep(&target.existing(name), name))?;
    }
    let on_disk = |f: &str| carried.iter().any(|c| c.as_os_str() == f);
    kept.retain(|e| !entries.iter().any(|n| n.file == e.file) && on_disk(&e.file));
    kept.extend(entries);
    kept_skipped.retain(|s| !targets.iter().any(|t| t.1 == s.file) && !on_disk(&s.file));
    kept_skipped.extend(skipped);
    let manifest = Manifest {
        hodge_version: HODGE_VERSION.into(),
        convention: CONVENTION.into(),
        files: kept,
        skipped: kept_skipped,
    };
    let manifest_path = dir.join(MANIFEST);
    write_file(&mut staging, MANIFEST, &manifest_path, |w| {
        manifest.write(w, &manifest_path)
    })?;
    staging.commit(&target)?;
    Ok(manifest)
}

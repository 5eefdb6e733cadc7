//! `hodge export MESH --ops LIST --format mtx|npz|petsc -o DIR [--mass KIND] [--force] [--compress]`.

use hodge::Surface;
use hodge::export::{ExportFormat, ExportOptions, Quantity};
use hodge::geometry::DegeneratePolicy;
use hodge::operators::MassKind;
use std::path::PathBuf;

/// Arguments of `hodge export`.
#[derive(clap::Args)]
#[command(after_help = "\
OPS (comma-separated, or `all` for every one defined on the mesh):
  L, M, M_galerkin, d0, d1, star0, star1, star2, star0_inv, star1_inv, star2_inv  (sparse)
  V, F, E, H, K, HN, normals, area, angle_defect                                 (dense)
  Delta1, Delta2 (Hodge Laplacians on 1- and 2-forms, weak)                      (sparse)
Files are DIR/<op>.mtx, .npz (sparse) / .npy (dense), or .petsc, and DIR/manifest.json lists
them with their shape, sign convention, mass kind, mesh and hodge version. L is positive
semidefinite (libigl's cotmatrix = -L); F and E hold 0-based indices in every format.
With `all`, an inverse star with a zero diagonal entry (star1_inv where a cotan weight is 0,
and Delta2, which needs it) is skipped with a note on stderr and listed under \"skipped\" in manifest.json; named
explicitly it is an error.")]
pub struct Args {
    /// Mesh file or built-in surface (see `hodge --help`).
    pub mesh: String,
    /// Operators and fields to write, comma-separated, or `all` (every one defined on the mesh).
    #[arg(long, default_value = "L,M")]
    pub ops: String,
    /// File format: mtx (Matrix Market), npz (SciPy/NumPy) or petsc (PETSc binary).
    #[arg(long, default_value = "npz")]
    pub format: String,
    /// Output folder (created if absent).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Diagonal mass kind: mixed (libigl's VORONOI), barycentric or circumcentric.
    #[arg(long, default_value = "mixed")]
    pub mass: String,
    /// Replace existing files.
    #[arg(long)]
    pub force: bool,
    /// Deflate the members of .npz files (as save_npz(compressed=True)).
    #[arg(long)]
    pub compress: bool,
    /// Degenerate (zero-area) faces: error, drop, or clamp (cotangents to ±1e5).
    #[arg(long, default_value = "error")]
    pub degenerate: String,
}

pub fn run(args: Args) -> hodge::Result<()> {
    let requests = Quantity::parse_requests(&args.ops)?;
    let format: ExportFormat = args.format.parse()?;
    let mass: MassKind = args.mass.parse()?;
    let degenerate = match args.degenerate.as_str() {
        "error" => DegeneratePolicy::Error,
        "drop" => DegeneratePolicy::Drop,
        "clamp" => DegeneratePolicy::Clamp(DegeneratePolicy::DEFAULT_CLAMP),
        d => {
            return Err(hodge::Error::arg(
                "degenerate",
                format!("unknown policy {d:?} (expected error, drop or clamp)"),
            ));
        }
    };
    let opts = ExportOptions {
        format,
        mass,
        force: args.force,
        compress: args.compress,
    };
    // Refuse an export that would be refused before reading and measuring the mesh.
    hodge::export::check_outputs(&requests, &args.output, &opts)?;
    let surface = Surface::load(&args.mesh, degenerate)?;
    let manifest = hodge::export::export_requests(&surface, &requests, &args.output, &opts)?;
    let asked = |operator: &str, f: ExportFormat| {
        f == format && requests.iter().any(|r| r.quantity.name() == operator)
    };
    for s in manifest
        .skipped
        .iter()
        .filter(|s| asked(&s.operator, s.format))
    {
        eprintln!(
            "hodge: note: skipped {} (not defined on this mesh): {}",
            s.operator, s.reason
        );
    }
    for e in manifest
        .files
        .iter()
        .filter(|e| asked(&e.operator, e.format))
    {
        println!(
            "{:<40} {:>8} x {:<8} nnz {:<10} {}",
            args.output.join(&e.file).display(),
            e.shape[0],
            e.shape[1],
            e.nnz,
            e.storage
        );
    }
    println!("{}", args.output.join(hodge::export::MANIFEST).display());
    Ok(())
}

//! `hodge export MESH --ops LIST --format mtx|npz|petsc -o DIR [--mass KIND]
//! [--laplacian KIND] [--degenerate POLICY] [--force] [--compress] [--json]`.

use crate::report::{DegenerateArg, JsonArg, Summary, envelope, human_bytes, print_stdout, values};
use hodge::Surface;
use hodge::export::{ExportFormat, ExportOptions, NEAR_ZERO_RELATIVE, Quantity};
use hodge::operators::MassKind;
use std::path::PathBuf;

/// Arguments of `hodge export`.
#[derive(clap::Args)]
#[command(after_help = "\
OPS (comma-separated, or `all` for every one defined on the mesh):
  L, M, M_galerkin, d0, d1, star0, star1, star2, star0_inv, star1_inv, star2_inv, G, D  (sparse)
  Delta1, Delta2 (Hodge Laplacians on 1- and 2-forms, weak)                         (sparse)
  V, F, E, H, K, HN, normals, area, angle_defect, face_area, face_normal  (dense)
Files are DIR/<op>.mtx, .npz (sparse) / .npy (dense), or .petsc, and DIR/manifest.json lists
them with their shape, sign convention, mass kind, mesh and hodge version. L is positive
semidefinite (libigl's cotmatrix = -L); F and E hold 0-based indices in every format.
With `all`, an inverse star with a zero diagonal entry (star1_inv where a cotan weight is 0,
and Delta2, which needs it) is skipped with a note on stderr and listed under \"skipped\" in
manifest.json; named explicitly it is an error. star1_inv with cotan weights
0 < |w| < 1e-12·max|w| (inverses above 1e12 times the smallest) is written with a warning on
stderr, and the count is recorded under \"near_zero_weights\" in its manifest entry. The
manifest's \"shape\" is [n] for a vector, [rows, cols] otherwise; \"nnz\" is given for sparse
files only.")]
pub struct Args {
    /// Mesh file or built-in surface (see `hodge --help`).
    pub mesh: String,
    /// Operators and fields to write, comma-separated, or `all` (every one defined on the mesh).
    #[arg(long, default_value = "L,M")]
    pub ops: String,
    /// File format: mtx (Matrix Market), npz (SciPy/NumPy) or petsc (PETSc binary).
    #[arg(long, default_value = "npz", value_parser = values::<ExportFormat>(ExportFormat::NAMES))]
    pub format: ExportFormat,
    /// Output folder (created if absent).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Diagonal mass kind: mixed (libigl's VORONOI; the default with the cotan Laplacian),
    /// barycentric (the default with an intrinsic --laplacian, robust-laplacian's M) or
    /// circumcentric; with an intrinsic --laplacian, M and star0 are that kind on its intrinsic
    /// triangles (M_idt and M_robust named are always barycentric).
    #[arg(long, value_parser = values::<MassKind>(MassKind::NAMES))]
    pub mass: Option<MassKind>,
    /// Which Laplacian L, M and star0 are: with intrinsic-delaunay or robust, L.npz and M.npz
    /// hold that Laplacian (as L_idt or L_robust) and its mass of the --mass kind; operators
    /// built on the mesh's cotan weights are refused (skipped by `all`).
    #[command(flatten)]
    pub laplacian: crate::constraints::LaplacianArg,
    /// Replace existing files.
    #[arg(long)]
    pub force: bool,
    /// Deflate the members of .npz files (as save_npz(compressed=True)).
    #[arg(long)]
    pub compress: bool,
    #[command(flatten)]
    pub degenerate: DegenerateArg,
    #[command(flatten)]
    pub json: JsonArg,
}

pub fn run(args: Args) -> hodge::Result<()> {
    let requests = Quantity::parse_requests(&args.ops)?;
    let format = args.format;
    let opts = ExportOptions {
        format,
        mass: args.laplacian.mass(args.mass),
        force: args.force,
        compress: args.compress,
        laplacian: args.laplacian.laplacian,
    };
    // Refuse an export that would be refused before reading and measuring the mesh.
    hodge::export::check_outputs(&requests, &args.output, &opts)?;
    let mut summary = Summary::start("export");
    let surface = Surface::load(&args.mesh, args.degenerate.degenerate)?;
    let bar = crate::report::Bar::new(0, "");
    bar.bar()
        .set_message(format!("writing {} to {}", args.ops, args.output.display()));
    let manifest = hodge::export::export_requests(&surface, &requests, &args.output, &opts)?;
    drop(bar);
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
    let written: Vec<_> = manifest
        .files
        .iter()
        .filter(|e| asked(&e.operator, e.format))
        .collect();
    let mut text = String::new();
    for e in &written {
        if let Some(n) = &e.near_zero_weights {
            eprintln!(
                "hodge: warning: {}: {} cotan weights are near zero (0 < |w| < {:e}·max|w|, first at edge {}); their inverses reach {:.3e}",
                args.output.join(&e.file).display(),
                n.count,
                NEAR_ZERO_RELATIVE,
                n.first_edge,
                n.largest_inverse
            );
        }
        let shape: Vec<String> = e.shape.iter().map(|d| d.to_string()).collect();
        let size = match e.nnz {
            Some(nnz) => format!("nnz {nnz}"),
            None => "dense".to_string(),
        };
        let path = args.output.join(&e.file);
        let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        text.push_str(&format!(
            "{:<40} ({:<16}) {:<16} {:>10}  {}\n",
            path.display(),
            shape.join(", "),
            size,
            human_bytes(bytes),
            e.storage
        ));
    }
    let manifest_path = args.output.join(hodge::export::MANIFEST);
    summary.wrote(&args.output);
    summary.note(format!(
        "{} file(s) and {}",
        written.len(),
        manifest_path.display()
    ));
    if args.json.json {
        #[derive(serde::Serialize)]
        struct Report<'a> {
            output: String,
            manifest: String,
            degenerate: String,
            laplacian: &'a str,
            mass: &'a str,
            files: Vec<&'a hodge::export::ManifestEntry>,
            skipped: Vec<&'a hodge::export::SkippedEntry>,
        }
        let r = Report {
            output: args.output.display().to_string(),
            manifest: manifest_path.display().to_string(),
            degenerate: surface.policy().describe(),
            laplacian: opts.laplacian.name(),
            mass: opts.mass.name(),
            files: written,
            skipped: manifest
                .skipped
                .iter()
                .filter(|s| asked(&s.operator, s.format))
                .collect(),
        };
        print_stdout(&(envelope(&surface.loaded().source, &r) + "\n"))?;
    } else {
        text.push_str(&format!("{}\n", manifest_path.display()));
        print_stdout(&text)?;
    }
    summary.finish();
    Ok(())
}

//! `hodge spectrum MESH -k K [--mass KIND] [--json] [-o eig.npz]`.

use hodge::Surface;
use hodge::export::{DenseArray, save_npz};
use hodge::geometry::DegeneratePolicy;
use hodge::operators::MassKind;
use hodge::spectrum::SpectrumOptions;
use std::path::{Path, PathBuf};

/// Arguments of `hodge spectrum`.
#[derive(clap::Args)]
pub struct Args {
    /// Mesh file or built-in surface (see `hodge --help`).
    pub mesh: String,
    /// Number of eigenpairs (the smallest eigenvalues of L φ = λ M φ).
    #[arg(short = 'k', default_value_t = 10)]
    pub k: usize,
    /// Diagonal mass: mixed (default), barycentric or circumcentric.
    #[arg(long, default_value = "mixed")]
    pub mass: MassKind,
    /// Print one JSON object: mesh, mass, shift, eigenvalues, residuals.
    #[arg(long)]
    pub json: bool,
    /// Write eigenvalues (k,) and M-orthonormal eigenvectors (V, k) to an .npz.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Replace an existing output file (never the input mesh).
    #[arg(long)]
    pub force: bool,
}

#[derive(serde::Serialize)]
struct Report<'a> {
    mesh: &'a str,
    mass: &'a str,
    shift: f64,
    eigenvalues: &'a [f64],
    /// ‖Lφ − λMφ‖₂ with Mφ-normalised φ.
    residuals: &'a [f64],
}

pub fn run(args: Args) -> hodge::Result<()> {
    if let Some(out) = &args.output {
        hodge::io::atomic::check_output(out, args.force, &[Path::new(&args.mesh)])?;
    }
    let surface = Surface::load(&args.mesh, DegeneratePolicy::Error)?;
    let s = surface.spectrum(args.k, args.mass, SpectrumOptions::default())?;
    let source = &surface.loaded().source;
    if let Some(path) = &args.output {
        let vals = DenseArray::vector(s.eigenvalues.clone());
        let vecs = DenseArray::from_mat(s.eigenvectors.as_ref(), false);
        save_npz(path, &[("eigenvalues", &vals), ("eigenvectors", &vecs)])?;
    }
    if args.json {
        let r = Report {
            mesh: source,
            mass: args.mass.name(),
            shift: s.shift,
            eigenvalues: &s.eigenvalues,
            residuals: &s.residuals,
        };
        println!("{}", serde_json::to_string(&r).expect("report serialises"));
    } else {
        println!(
            "# L φ = λ M φ on {} ({} mass), shift σ = {:e}",
            source, args.mass, s.shift
        );
        println!("{:>5}  {:>22}  {:>10}", "j", "eigenvalue", "residual");
        for (j, (l, r)) in s.eigenvalues.iter().zip(&s.residuals).enumerate() {
            println!("{j:>5}  {l:>22.15e}  {r:>10.2e}");
        }
    }
    Ok(())
}

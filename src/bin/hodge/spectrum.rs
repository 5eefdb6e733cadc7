//! `hodge spectrum MESH -k K [--mass KIND] [--laplacian KIND] [--laplacian-file L.npz|.mtx]
//! [--mass-file M.npz|.npy] [--degenerate POLICY] [--json] [-o eig.npz]`.

use crate::report::{Bar, DegenerateArg, JsonArg, Summary, envelope, print_stdout, values};
use hodge::Surface;
use hodge::export::{DenseArray, save_npz};
use hodge::operators::MassKind;
use hodge::spectrum::SpectrumOptions;
use std::path::{Path, PathBuf};

/// What the residual column is, for `--help` and the table.
const RESIDUAL_NOTE: &str = "residual ρ_j = ‖(L − σM)⁻¹(Lφ_j − λ_j Mφ_j)‖_M with φ_j M-normalised \
(= ‖Tψ − θψ‖/θ of the shift-inverted operator T, θ = 1/(λ_j − σ)): relative to each pair's own \
eigenvalue, dimensionless. Every pair is iterated until the Lanczos estimate of ρ_j is ≤ 1e-12; \
the column is ρ_j recomputed from the returned pair, at the same rounding level (it may exceed \
1e-12 by a small factor).";

/// Arguments of `hodge spectrum`.
#[derive(clap::Args)]
#[command(after_help = RESIDUAL_NOTE)]
pub struct Args {
    /// Mesh file or built-in surface (see `hodge --help`).
    pub mesh: String,
    /// Number of eigenpairs (the smallest eigenvalues of L φ = λ M φ).
    #[arg(short = 'k', default_value_t = 10)]
    pub k: usize,
    /// Diagonal mass: mixed (the default with the cotan Laplacian), barycentric (the default with
    /// an intrinsic --laplacian, robust-laplacian's M) or circumcentric; with an intrinsic
    /// --laplacian, of that kind on its intrinsic triangles.
    #[arg(long, value_parser = values::<MassKind>(MassKind::NAMES))]
    pub mass: Option<MassKind>,
    #[command(flatten)]
    pub laplacian: crate::constraints::LaplacianArg,
    #[command(flatten)]
    pub operator: crate::constraints::OperatorFiles,
    #[command(flatten)]
    pub degenerate: DegenerateArg,
    #[command(flatten)]
    pub json: JsonArg,
    /// Write eigenvalues (k,) and M-orthonormal eigenvectors (V, k) to an .npz.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Replace an existing output file (never the input mesh).
    #[arg(long)]
    pub force: bool,
}

#[derive(serde::Serialize)]
struct Report<'a> {
    mass: &'a str,
    laplacian: &'a str,
    laplacian_file: Option<String>,
    mass_file: Option<String>,
    degenerate: String,
    shift: f64,
    eigenvalues: &'a [f64],
    /// ρ_j (see RESIDUAL_NOTE).
    residuals: &'a [f64],
    /// ‖Lφ − λMφ‖₂ with M-normalised φ.
    weak_residuals: &'a [f64],
    tolerance: f64,
}

pub fn run(args: Args) -> hodge::Result<()> {
    if let Some(out) = &args.output {
        let mut inputs = vec![Path::new(&args.mesh)];
        inputs.extend(args.operator.inputs());
        hodge::io::atomic::check_output(out, args.force, &inputs)?;
    }
    let kind = args.laplacian.laplacian;
    args.operator.check_laplacian(kind)?;
    let mass_kind = args.laplacian.mass(args.mass);
    let mut summary = Summary::start("spectrum");
    let policy = args.degenerate.degenerate;
    let surface = Surface::load(&args.mesh, policy)?;
    let opts = SpectrumOptions::default();
    let bar = Bar::new(0, "restarts");
    bar.bar().set_message("analysing");
    let s = if kind.is_intrinsic() || args.operator.laplacian_file.is_some() {
        // Any L other than the mesh's cotan L: the matrix path, checked (files named).
        let user = args.operator.laplacian(&surface)?;
        let (l, own_mass) = match &user {
            Some(l) => (l, None),
            None => {
                let (l, m) = surface.laplacian_of(kind, mass_kind)?;
                (l, Some(m))
            }
        };
        let mass = match (&args.operator.mass_file, own_mass) {
            (None, Some(m)) => m.to_vec(),
            _ => args.operator.mass(&surface, mass_kind)?,
        };
        hodge::spectrum::eigenpairs_matrix(l, &mass, args.k, opts, &bar)
            .map_err(|e| args.operator.name_errors(e))?
    } else {
        let own;
        let mass = match &args.operator.mass_file {
            Some(_) => {
                own = args.operator.mass(&surface, mass_kind)?;
                &own[..]
            }
            None => surface.mass_diagonal(mass_kind),
        };
        hodge::spectrum::eigenpairs_with(
            surface.topology(),
            surface.cotan_weights(),
            mass,
            args.k,
            opts,
            Some(surface.symbolic()?.clone()),
            &bar,
        )
        .map_err(|e| args.operator.name_errors(e))?
    };
    drop(bar);
    let source = &surface.loaded().source;
    if let Some(path) = &args.output {
        let vals = DenseArray::vector(s.eigenvalues.clone());
        let vecs = DenseArray::from_mat(s.eigenvectors.as_ref(), false);
        save_npz(path, &[("eigenvalues", &vals), ("eigenvectors", &vecs)])?;
        summary.wrote(path);
    }
    if args.json.json {
        let (mass, laplacian) = args.operator.labels(mass_kind.name(), kind.name());
        let r = Report {
            mass,
            laplacian,
            laplacian_file: args
                .operator
                .laplacian_file
                .as_ref()
                .map(|p| p.display().to_string()),
            mass_file: args
                .operator
                .mass_file
                .as_ref()
                .map(|p| p.display().to_string()),
            degenerate: policy.describe(),
            shift: s.shift,
            eigenvalues: &s.eigenvalues,
            residuals: &s.residuals,
            weak_residuals: &s.weak_residuals,
            tolerance: opts.tolerance,
        };
        print_stdout(&(envelope(source, &r) + "\n"))?;
    } else {
        use std::fmt::Write as _;
        let mut t = String::new();
        let _ = writeln!(
            t,
            "# L φ = λ M φ on {} ({} L, {} mass), shift σ = {:e}",
            source,
            match &args.operator.laplacian_file {
                Some(p) => p.display().to_string(),
                None => kind.name().to_string(),
            },
            match &args.operator.mass_file {
                Some(p) => p.display().to_string(),
                None => mass_kind.name().to_string(),
            },
            s.shift
        );
        let _ = writeln!(t, "# {RESIDUAL_NOTE}");
        let _ = writeln!(t, "{:>5}  {:>22}  {:>10}", "j", "eigenvalue", "residual");
        for (j, (l, r)) in s.eigenvalues.iter().zip(&s.residuals).enumerate() {
            let _ = writeln!(t, "{j:>5}  {l:>22.15e}  {r:>10.2e}");
        }
        print_stdout(&t)?;
    }
    summary.note(format!("{} eigenpairs", s.eigenvalues.len()));
    summary.finish();
    Ok(())
}

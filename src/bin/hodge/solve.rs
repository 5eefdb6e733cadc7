//! `hodge solve MESH (--t T | --poisson | --laplace) (--rhs FILE.npy | --rhs-fn x|y|z)
//! [--mass KIND] [--laplacian KIND] [--degenerate POLICY] [--json] -o u.npy`, with fixed values and users'
//! operators from [`crate::constraints`].

use crate::report::{DegenerateArg, JsonArg, Summary, envelope, print_stdout, values};
use hodge::Surface;
use hodge::export::{DenseArray, read_npy_real, save_npy};
use hodge::operators::MassKind;
use std::path::{Path, PathBuf};

/// Arguments of `hodge solve`.
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["rhs", "rhs_fn", "laplace"])))]
pub struct Args {
    /// Mesh file or built-in surface (see `hodge --help`).
    pub mesh: String,
    /// Screening t > 0: solve the screened Poisson system (M + tL) u = M f.
    #[arg(
        long = "t",
        required_unless_present_any = ["poisson", "laplace"],
        allow_negative_numbers = true
    )]
    pub t: Option<f64>,
    /// Solve the Poisson problem L u = M (f − f̄) with u of zero mean per component; f̄ and the
    /// mean of u are area-weighted (f̄ = Σ A_i f_i / Σ A_i with the chosen mass, per connected
    /// component).
    #[arg(long, conflicts_with = "t")]
    pub poisson: bool,
    /// Right-hand side f (pointwise values): .npy of float64 or float32, shape (V,) or (V, k),
    /// C or Fortran order.
    #[arg(long)]
    pub rhs: Option<PathBuf>,
    /// Right-hand side from the vertex coordinates: x, y, z, or a comma list such as x,y,z.
    #[arg(long = "rhs-fn")]
    pub rhs_fn: Option<String>,
    /// Diagonal mass: mixed (the default with the cotan Laplacian), barycentric (the default with
    /// an intrinsic --laplacian, robust-laplacian's M) or circumcentric; with an intrinsic
    /// --laplacian, of that kind on its intrinsic triangles.
    #[arg(long, value_parser = values::<MassKind>(MassKind::NAMES))]
    pub mass: Option<MassKind>,
    #[command(flatten)]
    pub laplacian: crate::constraints::LaplacianArg,
    #[command(flatten)]
    pub degenerate: DegenerateArg,
    #[command(flatten)]
    pub json: JsonArg,
    /// Output .npy (float64): shape (V,) for one right-hand side given as (V,) or by one
    /// coordinate, (V, k) otherwise.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Replace an existing output file (never the input mesh).
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub fixed: crate::constraints::Fixed,
    #[command(flatten)]
    pub operator: crate::constraints::OperatorFiles,
}

pub fn run(args: Args) -> hodge::Result<()> {
    let mut inputs = vec![Path::new(&args.mesh)];
    inputs.extend(args.rhs.as_deref());
    inputs.extend(args.fixed.inputs());
    inputs.extend(args.operator.inputs());
    hodge::io::atomic::check_output(&args.output, args.force, &inputs)?;
    let mut summary = Summary::start("solve");
    let surface = Surface::load(&args.mesh, args.degenerate.degenerate)?;
    let mesh = surface.mesh();
    let n = mesh.n_vertices();
    let fixed = args.fixed.load(&surface)?;
    let (f, one_d) = match (&args.rhs, &args.rhs_fn) {
        (Some(path), _) => {
            let a = read_npy_real(path)?;
            if a.rows != n {
                return Err(hodge::Error::arg(
                    "rhs",
                    format!(
                        "{} has {} rows, the mesh {} has {n} vertices",
                        path.display(),
                        a.rows,
                        surface.loaded().source
                    ),
                ));
            }
            let f = a.to_mat().expect("read_npy_real gives real data");
            (f, a.vector)
        }
        (None, Some(spec)) => {
            let axes: Vec<usize> = spec
                .split(',')
                .map(|s| match s.trim() {
                    "x" => Ok(0),
                    "y" => Ok(1),
                    "z" => Ok(2),
                    o => Err(hodge::Error::arg(
                        "rhs-fn",
                        format!("unknown function {o:?} (expected x, y or z)"),
                    )),
                })
                .collect::<hodge::Result<_>>()?;
            let m = faer::Mat::from_fn(n, axes.len(), |i, j| mesh.positions[i][axes[j]]);
            (m, axes.len() == 1)
        }
        (None, None) => crate::constraints::laplace_rhs(n, fixed.as_ref()),
    };
    let t = if args.poisson || args.fixed.laplace {
        None
    } else {
        Some(args.t.expect("clap requires --t without --poisson"))
    };
    let mass_kind = args.laplacian.mass(args.mass);
    let u = crate::constraints::solve(
        &surface,
        t,
        args.laplacian.laplacian,
        mass_kind,
        f.as_ref(),
        fixed.as_ref(),
        &args.operator,
    )?;
    save_npy(&args.output, &DenseArray::from_mat(u.as_ref(), one_d))?;
    summary.wrote(&args.output);
    let (problem, name) = match (t, fixed.is_some()) {
        (Some(t), false) => (format!("(M + {t}·L) u = M f"), "screened"),
        (Some(t), true) => (format!("(M + {t}·L) u = M f, fixed values"), "screened"),
        (None, false) => ("L u = M (f − f̄)".to_string(), "poisson"),
        (None, true) if args.fixed.laplace => ("L u = 0, fixed values".to_string(), "laplace"),
        (None, true) => ("L u = M f, fixed values".to_string(), "poisson"),
    };
    summary.note(format!(
        "{problem}, {} right-hand side(s), {} vertices",
        u.ncols(),
        n
    ));
    if args.json.json {
        #[derive(serde::Serialize)]
        struct Report<'a> {
            problem: &'a str,
            t: Option<f64>,
            mass: &'a str,
            laplacian: &'a str,
            degenerate: String,
            fixed_vertices: usize,
            vertices: usize,
            right_hand_sides: usize,
            output: String,
            shape: Vec<usize>,
        }
        let shape = if one_d { vec![n] } else { vec![n, u.ncols()] };
        let (mass, laplacian) = args
            .operator
            .labels(mass_kind.name(), args.laplacian.laplacian.name());
        let r = Report {
            problem: name,
            t,
            mass,
            laplacian,
            degenerate: args.degenerate.degenerate.describe(),
            fixed_vertices: fixed.as_ref().map_or(0, |f| f.vertices.len()),
            vertices: n,
            right_hand_sides: u.ncols(),
            output: args.output.display().to_string(),
            shape,
        };
        print_stdout(&(envelope(&surface.loaded().source, &r) + "\n"))?;
    }
    summary.finish();
    Ok(())
}

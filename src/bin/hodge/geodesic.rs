//! `hodge geodesic MESH --source 0,17 [--t-factor T] [--boundary neumann|averaged]
//! [-o dist.npy|.csv|.ply] [--json]
//! [--degenerate POLICY] [--force]`: heat-method geodesic distance (`hodge::geodesic`).

use crate::report::{DegenerateArg, JsonArg, Summary, envelope, print_stdout, values};
use hodge::Surface;
use hodge::export::{DenseArray, save_npy};
use hodge::geodesic::{HeatBoundary, HeatGeodesic, check_sources_on};
use hodge::io::atomic::{check_output, io_err, write_atomic};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `hodge geodesic`.
#[derive(clap::Args)]
pub struct Args {
    /// Mesh file or built-in surface (see `hodge --help`).
    pub mesh: String,
    /// Source vertices (0-based), a comma list such as 0,17: the distance is to the nearest.
    #[arg(long, required = true, value_name = "IDX,...")]
    pub source: String,
    /// Heat time t = T·h², h the mean edge length (potpourri3d's t_coef).
    #[arg(
        long = "t-factor",
        default_value_t = 1.0,
        allow_negative_numbers = true
    )]
    pub t_factor: f64,
    /// The heat step's boundary condition on a surface with boundary: `neumann` (natural, as
    /// potpourri3d) or `averaged` (the mean of the Neumann and Dirichlet heat, Crane et al.
    /// §3.2: straighter level sets near the boundary at larger --t-factor; one more
    /// factorisation).
    #[arg(long, default_value = "neumann", value_parser = values::<HeatBoundary>(HeatBoundary::NAMES))]
    pub boundary: HeatBoundary,
    /// Write the distance per vertex: `.npy` (float64, shape (V,)), `.csv` (x,y,z,distance) or
    /// `.ply` (the mesh with a `distance` vertex property). Unreachable vertices get inf.
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub json: JsonArg,
    #[command(flatten)]
    pub degenerate: DegenerateArg,
    /// Replace an existing output file (never the input mesh).
    #[arg(long)]
    pub force: bool,
}

#[derive(Clone, Copy)]
enum OutputFormat {
    Npy,
    Csv,
    Ply,
}

fn output_format(path: &Path) -> hodge::Result<OutputFormat> {
    let ext = hodge::io::extension_lowercase(path);
    match ext.as_str() {
        "npy" => Ok(OutputFormat::Npy),
        "csv" => Ok(OutputFormat::Csv),
        "ply" => Ok(OutputFormat::Ply),
        _ => Err(hodge::Error::arg(
            "output",
            format!(
                "{}: unknown output format {ext:?} (expected .npy, .csv or .ply)",
                path.display()
            ),
        )),
    }
}

/// `0,17` → `[0, 17]`; an entry that is not a vertex index is named.
fn parse_sources(spec: &str) -> hodge::Result<Vec<usize>> {
    if spec.trim().is_empty() {
        return Err(hodge::Error::arg("source", "no source vertex given"));
    }
    spec.split(',')
        .enumerate()
        .map(|(k, s)| {
            s.trim().parse::<usize>().map_err(|_| {
                hodge::Error::arg(
                    "source",
                    format!("entry {k} ({:?}) is not a vertex index", s.trim()),
                )
            })
        })
        .collect()
}

/// The report printed by `--json` (with `input` and `hodge_version` from the envelope).
#[derive(serde::Serialize)]
struct Report<'a> {
    vertices: usize,
    faces: usize,
    sources: &'a [usize],
    t_factor: f64,
    t: f64,
    boundary: &'static str,
    mean_edge_length: f64,
    max_distance: f64,
    unreachable_vertices: usize,
    degenerate_policy: String,
    output: Option<String>,
}

pub fn run(args: Args) -> hodge::Result<()> {
    let format = args.output.as_deref().map(output_format).transpose()?;
    if let Some(out) = &args.output {
        check_output(out, args.force, &[Path::new(&args.mesh)])?;
    }
    let sources = parse_sources(&args.source)?;
    let policy = args.degenerate.degenerate;
    let mut log = Summary::start("geodesic");
    let surface = Surface::load(&args.mesh, policy)?;
    let name = surface.loaded().source.clone();
    // Before the factorisations, with the mesh named.
    check_sources_on(surface.topology(), &sources).map_err(|e| match e {
        hodge::Error::InvalidArgument { message, .. } => {
            hodge::Error::arg("source", format!("{name}: {message}"))
        }
        e => e,
    })?;
    let solver = HeatGeodesic::with_boundary(&surface, args.t_factor, args.boundary)?;
    let d = solver.distance(&sources)?;
    let mesh = surface.mesh();
    if let (Some(path), Some(format)) = (&args.output, format) {
        match format {
            OutputFormat::Npy => save_npy(path, &DenseArray::vector(d.clone()))?,
            OutputFormat::Ply => hodge::io::ply::write_ply(path, mesh, &[("distance", &d)])?,
            OutputFormat::Csv => write_atomic(path, |w| {
                let e = io_err(path);
                writeln!(w, "x,y,z,distance").map_err(&e)?;
                for (p, x) in mesh.positions.iter().zip(&d) {
                    writeln!(w, "{},{},{},{x}", p.x, p.y, p.z).map_err(&e)?;
                }
                Ok(())
            })?,
        }
    }
    let finite = d.iter().filter(|x| x.is_finite());
    if let Some(p) = &args.output {
        log.wrote(p);
    }
    let summary = Report {
        vertices: mesh.n_vertices(),
        faces: mesh.n_faces(),
        sources: &sources,
        t_factor: args.t_factor,
        t: solver.t(),
        boundary: args.boundary.name(),
        mean_edge_length: solver.mean_edge_length(),
        max_distance: finite.clone().fold(0.0, |m: f64, x| m.max(*x)),
        unreachable_vertices: d.len() - finite.count(),
        degenerate_policy: policy.describe(),
        output: args.output.as_ref().map(|p| p.display().to_string()),
    };
    log.note(format!(
        "{} source(s), {} vertices",
        summary.sources.len(),
        summary.vertices
    ));
    if args.json.json {
        print_stdout(&(envelope(&name, &summary) + "\n"))?;
    } else {
        println!("mesh        {name}");
        println!(
            "            {} vertices, {} triangles",
            summary.vertices, summary.faces
        );
        println!("sources     {:?}", summary.sources);
        println!(
            "heat time   t = {} · h² = {:.6e} (mean edge length h = {:.6e})",
            summary.t_factor, summary.t, summary.mean_edge_length
        );
        println!("distance    max {:.6e}", summary.max_distance);
        if summary.unreachable_vertices > 0 {
            println!(
                "            {} vertices unreachable (no source on their component; inf)",
                summary.unreachable_vertices
            );
        }
        if let Some(p) = &summary.output {
            println!("wrote the distance per vertex to {p}");
        }
    }
    log.finish();
    Ok(())
}

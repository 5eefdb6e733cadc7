//! `hodge curvature MESH [--mass KIND] [--degenerate POLICY] [-o FILE.csv|.ply] [--json] [--flips]`.

use crate::report::{DegenerateArg, JsonArg, Summary, envelope, print_stdout, values};
use hodge::Surface;
use hodge::curvature::{Curvature, CurvatureSummary, Stats};
use hodge::io::atomic::{check_output, io_err, write_atomic};
use hodge::mesh::TriMesh;
use hodge::operators::MassKind;
use hodge::topology::Topology;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `hodge curvature`.
#[derive(clap::Args)]
pub struct Args {
    /// Mesh file or built-in surface (see `hodge --help`).
    pub mesh: String,
    /// Vertex areas (mass matrix) for the pointwise curvatures.
    #[arg(long, default_value = "mixed", value_parser = values::<MassKind>(MassKind::NAMES))]
    pub mass: MassKind,
    #[command(flatten)]
    pub degenerate: DegenerateArg,
    /// Write per-vertex fields to FILE: `.csv` (columns x,y,z,area,H,K,k1,k2,nx,ny,nz,boundary)
    /// or `.ply` (the mesh with these fields as vertex properties).
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub json: JsonArg,
    /// Also count the edge flips the intrinsic Delaunay triangulation needs
    /// (`intrinsic_delaunay_flips` in --json, a line in the text): the flips themselves are
    /// run, about a third of the whole command's time, so only when asked (`hodge info` always
    /// reports them).
    #[arg(long)]
    pub flips: bool,
    /// Replace an existing output file (never the input mesh).
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: Args) -> hodge::Result<()> {
    // Check the output format before the work, so a typo fails fast.
    let format = args.output.as_deref().map(OutputFormat::of).transpose()?;
    if let Some(out) = &args.output {
        check_output(out, args.force, &[Path::new(&args.mesh)])?;
    }
    let mut report = Summary::start("curvature");
    // A spinner on a terminal (hidden when piped) while the mesh is read and measured.
    let bar = crate::report::Bar::new(0, "");
    bar.bar().set_message(format!("reading {}", args.mesh));
    let surface = Surface::load(&args.mesh, args.degenerate.degenerate)?;
    let mesh = surface.mesh();
    bar.bar().set_message("curvature");
    let curv = surface.curvature(args.mass)?;
    let summary = surface.curvature_summary(args.mass)?;
    drop(bar);
    if let (Some(path), Some(format)) = (&args.output, format) {
        match format {
            OutputFormat::Csv => write_csv(path, mesh, curv)?,
            OutputFormat::Ply => write_ply_fields(path, mesh, curv)?,
        }
        report.wrote(path);
    }
    if args.json.json {
        let source = summary.source.clone();
        let r = hodge::report::CurvatureReport::with_summary(summary, &surface, args.flips);
        print_stdout(&(envelope(&source, &r) + "\n"))?;
    } else {
        print_human(
            &summary,
            surface.topology(),
            surface.builtin().is_some(),
            args.output.as_deref(),
        );
        if args.flips {
            // Not defined with zero-area faces (as in `hodge info`).
            match hodge::intrinsic::intrinsic_delaunay_flips(mesh, surface.topology()) {
                Ok(n) => println!("intrinsic Delaunay  {n} edge flips"),
                Err(_) => {
                    println!("intrinsic Delaunay  - (not defined: the mesh has zero-area faces)")
                }
            }
        }
    }
    report.finish();
    Ok(())
}

#[derive(Clone, Copy)]
enum OutputFormat {
    Csv,
    Ply,
}

impl OutputFormat {
    fn of(path: &Path) -> hodge::Result<OutputFormat> {
        let ext = hodge::io::extension_lowercase(path);
        match ext.as_str() {
            "csv" => Ok(OutputFormat::Csv),
            "ply" => Ok(OutputFormat::Ply),
            _ => Err(hodge::Error::arg(
                "output",
                format!(
                    "{}: unknown output format {ext:?} (expected .csv or .ply)",
                    path.display()
                ),
            )),
        }
    }
}

/// The per-vertex columns written by `-o`, in header order after x, y, z.
fn fields(curv: &Curvature) -> Vec<(&'static str, Vec<f64>)> {
    let (k1, k2) = curv
        .principal_curvatures()
        .into_iter()
        .map(|k| (k[0], k[1]))
        .unzip();
    let n = |c: usize| curv.normals.iter().map(|n| n[c]).collect();
    vec![
        ("area", curv.mass.clone()),
        ("H", curv.mean_curvature.clone()),
        ("K", curv.gaussian_curvature.clone()),
        ("k1", k1),
        ("k2", k2),
        ("nx", n(0)),
        ("ny", n(1)),
        ("nz", n(2)),
        (
            "boundary",
            curv.boundary.iter().map(|&b| b as u8 as f64).collect(),
        ),
    ]
}

fn write_csv(path: &Path, mesh: &TriMesh, curv: &Curvature) -> hodge::Result<()> {
    let cols = fields(curv);
    write_atomic(path, |w| {
        let e = io_err(path);
        writeln!(w, "x,y,z,area,H,K,k1,k2,nx,ny,nz,boundary").map_err(&e)?;
        for (i, p) in mesh.positions.iter().enumerate() {
            // `{}` prints the shortest representation that reads back to the same f64.
            write!(w, "{},{},{}", p.x, p.y, p.z).map_err(&e)?;
            for (name, c) in &cols {
                if *name == "boundary" {
                    write!(w, ",{}", c[i] as u8).map_err(&e)?;
                } else {
                    write!(w, ",{}", c[i]).map_err(&e)?;
                }
            }
            writeln!(w).map_err(&e)?;
        }
        Ok(())
    })
}

fn write_ply_fields(path: &Path, mesh: &TriMesh, curv: &Curvature) -> hodge::Result<()> {
    let cols = fields(curv);
    let props: Vec<(&str, &[f64])> = cols.iter().map(|(n, v)| (*n, v.as_slice())).collect();
    hodge::io::ply::write_ply(path, mesh, &props)
}

fn fmt_stats(s: &Option<Stats>) -> String {
    match s {
        Some(s) => format!(
            "{:>13.6e} {:>13.6e} {:>13.6e} {:>13.6e}",
            s.min, s.median, s.max, s.mean
        ),
        None => "(no interior vertices)".into(),
    }
}

fn print_human(s: &CurvatureSummary, topo: &Topology, builtin: bool, output: Option<&Path>) {
    let yn = |b: bool, y: &'static str, n: &'static str| if b { y } else { n };
    println!("mesh        {}", s.source);
    println!(
        "            {} vertices, {} triangles, {} edges; χ = {}{}",
        s.vertices,
        s.faces,
        s.edges,
        s.euler_characteristic,
        match topo.genus() {
            Some(g) => format!(" (genus {g})"),
            None => String::new(),
        }
    );
    println!(
        "            {}, {}, {}; area {:.6e}",
        yn(topo.is_closed(), "closed", "with boundary"),
        yn(topo.is_manifold(), "manifold", "non-manifold"),
        yn(topo.is_oriented(), "oriented", "not consistently oriented"),
        s.area
    );
    let mass_note = match s.mass.as_str() {
        "mixed" => "Meyer et al. mixed Voronoi areas",
        "circumcentric" => "signed circumcentric (DEC) dual areas",
        _ => "a third of each face's area per corner",
    };
    println!("mass        {} ({mass_note})", s.mass);
    println!();
    println!(
        "pointwise curvature over {} interior vertices (H > 0 where convex; boundary vertices excluded)",
        s.interior_vertices
    );
    println!(
        "            {:>13} {:>13} {:>13} {:>13}",
        "min", "median", "max", "mean"
    );
    println!("  H         {}", fmt_stats(&s.mean_curvature));
    println!("  K         {}", fmt_stats(&s.gaussian_curvature));
    println!();
    let two_pi_chi = 2.0 * std::f64::consts::PI * s.euler_characteristic as f64;
    println!("integrated");
    println!(
        "  total angle defect Σ D          {:.12}   (2πχ = {:.12})",
        s.total_angle_defect, two_pi_chi
    );
    if s.diagnostics.boundary_vertices > 0 {
        println!(
            "  boundary geodesic curvature     {:.12}   over {} boundary vertices",
            s.total_geodesic_curvature, s.diagnostics.boundary_vertices
        );
    }
    println!(
        "  Gauss–Bonnet residual           {:.3e}   (should be at rounding level)",
        s.gauss_bonnet_residual
    );
    println!(
        "  total mean curvature Σ ψ|e|/2   {:.12}",
        s.total_mean_curvature
    );
    if let Some(e) = &s.analytic_error {
        println!();
        println!(
            "error against the analytic curvature of the built-in surface ({} vertices)",
            e.vertices
        );
        println!("  H         max {:.3e}   rms {:.3e}", e.h_max, e.h_rms);
        println!("  K         max {:.3e}   rms {:.3e}", e.k_max, e.k_rms);
    } else if builtin {
        println!();
        println!("analytic error: this built-in polyhedron has no smooth analytic curvature");
    }
    println!();
    println!("diagnostics");
    let interior_edges =
        topo.n_edges() - topo.boundary_edges().len() - topo.non_manifold_edges().len();
    let rows: [(String, String); 9] = [
        (
            "negative cotan weights".into(),
            format!(
                "{} of {} edges",
                s.diagnostics.negative_cotan_weights, s.edges
            ),
        ),
        (
            "non-Delaunay edges (α+β > π)".into(),
            format!(
                "{} of {} interior edges",
                s.diagnostics.non_delaunay_edges, interior_edges
            ),
        ),
        (
            "obtuse triangles".into(),
            format!("{} of {}", s.diagnostics.obtuse_triangles, s.faces),
        ),
        (
            "negative circumcentric areas".into(),
            format!("{} vertices", s.diagnostics.negative_circumcentric_areas),
        ),
        (
            "vertices with H² < K".into(),
            format!(
                "{} (principal curvatures set to H there)",
                s.diagnostics.vertices_h2_below_k
            ),
        ),
        (
            "unreferenced vertices".into(),
            format!("{} (excluded)", s.diagnostics.unreferenced_vertices),
        ),
        (
            "zero-mass vertices".into(),
            format!("{} (excluded)", s.diagnostics.zero_mass_vertices),
        ),
        (
            "degenerate faces".into(),
            format!(
                "{} (policy: {})",
                s.diagnostics.degenerate_faces, s.diagnostics.degenerate_policy
            ),
        ),
        (
            "inward components flipped".into(),
            format!("{}", s.diagnostics.inward_components_flipped),
        ),
    ];
    for (name, value) in rows {
        println!("  {name:<32}{value}");
    }
    if let Some(p) = output {
        println!();
        println!("wrote per-vertex fields to {}", p.display());
    }
}

//! `hodge steiner MESH [--eps E1,E2,...] [--samples N] [--seed S] [--json] [-o FILE.csv]`.

use crate::report::{Bar, JsonArg, Summary, envelope, print_stdout};
use hodge::steiner::{DEFAULT_SAMPLES, SteinerReport};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `hodge steiner`.
#[derive(clap::Args)]
pub struct Args {
    /// Closed, oriented, manifold mesh file or built-in surface (see `hodge --help`).
    pub mesh: String,
    /// Inflation radii, comma separated (default: 7 values from 1e-3 to 1 times the bounding-box
    /// diagonal, geometrically spaced).
    #[arg(long, value_delimiter = ',', value_name = "E1,E2,...")]
    pub eps: Option<Vec<f64>>,
    /// Sample budget of the volume measurement (more: smaller error bars, slower).
    #[arg(long, default_value_t = DEFAULT_SAMPLES)]
    pub samples: u64,
    /// Seed of the sampler (same seed, same result).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    #[command(flatten)]
    pub json: JsonArg,
    /// Write the per-ε table as CSV to this file.
    #[arg(short = 'o', long = "output", value_name = "FILE.csv")]
    pub output: Option<PathBuf>,
    /// Replace an existing output file (never the input mesh).
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: Args) -> hodge::Result<()> {
    if let Some(out) = &args.output {
        hodge::io::atomic::check_output(out, args.force, &[Path::new(&args.mesh)])?;
    }
    let mut summary = Summary::start("steiner");
    let loaded = hodge::io::load(&args.mesh)?;
    let opts = hodge::steiner::SteinerOptions {
        eps: args.eps.clone(),
        samples: args.samples,
        seed: args.seed,
    };
    let bar = Bar::new(0, "cells");
    let start = std::time::Instant::now();
    let r = hodge::steiner::steiner(&loaded.mesh, &opts, &bar)?;
    let seconds = start.elapsed().as_secs_f64();
    drop(bar);
    if let Some(path) = &args.output {
        hodge::io::atomic::write_atomic(path, |w| {
            write_csv(w, &r).map_err(|e| hodge::Error::io(path, e))
        })?;
        summary.wrote(path);
    }
    let text = if args.json.json {
        envelope(&loaded.source, &r) + "\n"
    } else {
        human(&loaded.source, loaded.mesh.n_faces(), &r, seconds)
    };
    print_stdout(&text)?;
    summary.note(format!("{} samples", r.samples));
    summary.finish();
    Ok(())
}

fn write_csv(w: &mut impl Write, r: &SteinerReport) -> std::io::Result<()> {
    writeln!(
        w,
        "eps,predicted,predicted_reflex_corrected,measured,measured_error,relative_difference,agree"
    )?;
    for i in 0..r.eps.len() {
        writeln!(
            w,
            "{:e},{:e},{:e},{:e},{:e},{:e},{}",
            r.eps[i],
            r.predicted[i],
            r.predicted_reflex_corrected[i],
            r.measured[i],
            r.measured_error[i],
            r.relative_difference[i],
            r.agree[i]
        )?;
    }
    Ok(())
}

fn pm(value: Option<f64>, err: Option<f64>) -> String {
    match (value, err) {
        (Some(v), Some(e)) => format!("{v:>14.6e} ± {e:.2e}"),
        _ => format!("{:>14}", "- (need ≥ 3 radii)"),
    }
}

fn human(source: &str, faces: usize, r: &SteinerReport, seconds: f64) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    macro_rules! out {
        ($($t:tt)*) => { writeln!(out, $($t)*).expect("writing to a String") };
    }
    let c = &r.coefficients;
    out!("mesh          {source} ({faces} triangles)");
    if r.orientation_flipped {
        out!(
            "note          the mesh is inward oriented (negative volume); its faces were reversed"
        );
    }
    out!();
    out!(
        "{:<26} {:>15}   {:>25}",
        "coefficient",
        "predicted",
        "measured ± std. error"
    );
    let rows = [
        ("V          (ε⁰)", &c.volume, 1.0),
        ("A          (ε¹)", &c.area, 1.0),
        ("Σψ|e|/2    (ε²)", &c.total_mean_curvature, 1.0),
        ("ΣD/3       (ε³)", &c.total_angle_defect, 1.0 / 3.0),
    ];
    for (name, v, f) in rows {
        out!(
            "{name:<26} {:>15.6e}   {}",
            f * v.predicted,
            pm(v.measured.map(|m| f * m), v.measured_error.map(|e| f * e))
        );
    }
    let gb = &r.gauss_bonnet;
    out!(
        "Gauss–Bonnet  ΣK_iA_i = {:.12}   2πχ = {:.12}   residual {:.1e}",
        gb.sum_ka,
        gb.two_pi_chi,
        gb.residual
    );
    if let (Some(fv), Some(fs)) = (&r.fit_volume, &r.fit_shell) {
        out!(
            "fit           cubic in ε over ε ≤ {:.4e} (largest standardised residual {:.2}; V(ε) fit: V = {:.6e} ± {:.1e})",
            r.fit_max_eps.unwrap_or(f64::NAN),
            fs.max_abs_z,
            fv.coefficients[0],
            fv.errors[0]
        );
    }
    out!();
    if r.convex {
        out!("convexity     convex: no reflex edge, the formula is exact at every ε");
    } else {
        out!(
            "convexity     NOT convex: {} reflex edges ({:.1}%), {} saddle/mixed + {} concave vertices ({:.1}%)",
            r.reflex_edges,
            100.0 * r.nonconvex_edges,
            r.saddle_vertices,
            r.concave_vertices,
            100.0 * r.nonconvex_vertices
        );
        out!(
            "              reflex-edge correction: V(ε) ≈ Steiner − {:.4e}·ε² while the offsets stay local",
            r.reflex_correction
        );
    }
    out!();
    out!(
        "{:>11} {:>15} {:>27} {:>11} {:>6}",
        "ε",
        "predicted",
        "measured ± std. error",
        "rel. diff",
        "agree"
    );
    for i in 0..r.eps.len() {
        out!(
            "{:>11.4e} {:>15.8e} {:>15.8e} ± {:.1e} {:>+11.2e} {:>6}",
            r.eps[i],
            r.predicted[i],
            r.measured[i],
            r.measured_error[i],
            r.relative_difference[i],
            if r.agree[i] { "yes" } else { "no" }
        );
    }
    match r.agree_up_to {
        Some(e) => out!("agree (within {}σ) up to ε = {e:.4e}", r.agreement_sigmas),
        None => out!(
            "no agreement within {}σ even at the smallest ε",
            r.agreement_sigmas
        ),
    }
    out!(
        "measurement   {} samples, {} distance queries, seed {}, {:.2} s",
        r.samples,
        r.distance_queries,
        r.seed,
        seconds
    );
    out
}

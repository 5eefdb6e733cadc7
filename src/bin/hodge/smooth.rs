//! `hodge smooth MESH --flow mcf|cmcf|laplacian|taubin --dt T --steps N [--every K]
//! -o OUT.obj|.off|.ply [--log log.csv]`.

use hodge::flow::{Boundary, DegenerateMode, Flow, FlowKind, FlowOptions, StepReport, Weights};
use hodge::io::atomic::{io_err, write_atomic};
use hodge::io::write_mesh;
use hodge::operators::MassKind;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FlowArg {
    /// Implicit mean curvature flow (L and M from the current positions).
    Mcf,
    /// Conformalized mean curvature flow (L from the initial mesh; re-scaled to the initial area).
    Cmcf,
    /// Laplacian smoothing (implicit unless --explicit).
    Laplacian,
    /// Taubin λ/μ smoothing (explicit).
    Taubin,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum WeightsArg {
    Cotan,
    Uniform,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BoundaryArg {
    Fixed,
    Free,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DegenerateArg {
    /// Stop at the first step that produces a degenerate triangle, keeping the last good mesh.
    Stop,
    /// Clamp cotangents of degenerate triangles and go on.
    Clamp,
}

/// Arguments of `hodge smooth`.
#[derive(clap::Args)]
pub struct Args {
    /// Mesh file or built-in surface (see `hodge --help`).
    pub mesh: String,
    /// The flow.
    #[arg(long, value_enum)]
    pub flow: FlowArg,
    /// Time step τ (mcf, cmcf, laplacian).
    #[arg(long, default_value_t = 1e-3)]
    pub dt: f64,
    /// Number of steps.
    #[arg(long, default_value_t = 10)]
    pub steps: usize,
    /// Diagonal mass: mixed (default), barycentric or circumcentric.
    #[arg(long, default_value = "mixed")]
    pub mass: MassKind,
    /// Laplacian smoothing: explicit (forward Euler) instead of implicit.
    #[arg(long)]
    pub explicit: bool,
    /// Laplacian weights for laplacian and taubin (default: cotan for laplacian, uniform for
    /// taubin).
    #[arg(long, value_enum)]
    pub weights: Option<WeightsArg>,
    /// Taubin's λ (> 0).
    #[arg(long, default_value_t = 0.33)]
    pub lambda: f64,
    /// Taubin's μ (< −λ).
    #[arg(long, default_value_t = -0.34, allow_negative_numbers = true)]
    pub mu: f64,
    /// Boundary vertices: fixed (default) or free.
    #[arg(long, value_enum, default_value = "fixed")]
    pub boundary: BoundaryArg,
    /// Degenerate triangles during the flow: stop (default) or clamp.
    #[arg(long, value_enum, default_value = "stop")]
    pub degenerate: DegenerateArg,
    /// Write a frame every K steps: OUT_00010.obj, ... (0: no frames).
    #[arg(long, default_value_t = 0)]
    pub every: usize,
    /// Output mesh (.obj, .off or .ply; PLY is binary): the last completed step.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// CSV log, one row per step: step,time,area,volume,max_displacement,solve_ms.
    #[arg(long)]
    pub log: Option<PathBuf>,
}

pub fn run(args: Args) -> hodge::Result<()> {
    // Refuse an output name hodge cannot write before running the flow.
    hodge::io::writable_format(&args.output)?;
    let loaded = hodge::io::load(&args.mesh)?;
    let kind = match args.flow {
        FlowArg::Mcf => FlowKind::Mcf,
        FlowArg::Cmcf => FlowKind::Cmcf,
        FlowArg::Laplacian => {
            let w = weights(args.weights.unwrap_or(WeightsArg::Cotan));
            if args.explicit {
                FlowKind::LaplacianExplicit(w)
            } else {
                FlowKind::LaplacianImplicit(w)
            }
        }
        FlowArg::Taubin => FlowKind::Taubin {
            lambda: args.lambda,
            mu: args.mu,
            weights: weights(args.weights.unwrap_or(WeightsArg::Uniform)),
        },
    };
    let mut opts = FlowOptions::new(kind);
    opts.dt = args.dt;
    opts.mass = args.mass;
    opts.boundary = match args.boundary {
        BoundaryArg::Fixed => Boundary::Fixed,
        BoundaryArg::Free => Boundary::Free,
    };
    opts.degenerate = match args.degenerate {
        DegenerateArg::Stop => DegenerateMode::Stop,
        DegenerateArg::Clamp => DegenerateMode::Clamp,
    };
    let mut flow = Flow::new(loaded.mesh, opts)?;

    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupted.clone();
        // Best effort: a handler may already be installed (e.g. in tests); then Ctrl-C kills.
        let _ = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst));
    }
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(args.steps as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} steps {elapsed} {msg}")
            .expect("template"),
    );

    let mut rows: Vec<StepReport> = Vec::with_capacity(args.steps);
    let mut failure: Option<hodge::Error> = None;
    for _ in 0..args.steps {
        if interrupted.load(Ordering::SeqCst) {
            break;
        }
        match flow.step() {
            Ok(r) => {
                rows.push(r);
                bar.inc(1);
                bar.set_message(format!("area {:.4e}", r.area));
                if args.every > 0 && r.step % args.every == 0 {
                    let frame = frame_path(&args.output, r.step);
                    if let Err(e) = write_mesh(&frame, flow.mesh()) {
                        failure = Some(e);
                        break;
                    }
                }
            }
            Err(e) => {
                failure = Some(e);
                break;
            }
        }
    }
    bar.finish_and_clear();
    // Whatever happened, the last completed step is a whole mesh: write it and the log.
    write_mesh(&args.output, flow.mesh())?;
    if let Some(log) = &args.log {
        write_log(log, &rows)?;
    }
    let done = flow.steps_done();
    if let Some(e) = failure {
        eprintln!(
            "hodge: step {} failed; {} holds step {done}{}",
            done + 1,
            args.output.display(),
            if matches!(e, hodge::Error::DegenerateFaces { .. }) {
                " (pass --degenerate clamp to continue through degenerate triangles)"
            } else {
                ""
            }
        );
        return Err(e);
    }
    if interrupted.load(Ordering::SeqCst) {
        eprintln!(
            "hodge: interrupted; {} holds step {done} of {}",
            args.output.display(),
            args.steps
        );
        std::process::exit(130);
    }
    Ok(())
}

fn weights(w: WeightsArg) -> Weights {
    match w {
        WeightsArg::Cotan => Weights::Cotan,
        WeightsArg::Uniform => Weights::Uniform,
    }
}

/// OUT.obj → OUT_00010.obj for step 10.
fn frame_path(out: &Path, step: usize) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy())
        .unwrap_or_default();
    let ext = out
        .extension()
        .map(|s| s.to_string_lossy())
        .unwrap_or_default();
    out.with_file_name(format!("{stem}_{step:05}.{ext}"))
}

fn write_log(path: &Path, rows: &[StepReport]) -> hodge::Result<()> {
    write_atomic(path, |w| {
        let e = io_err(path);
        writeln!(w, "step,time,area,volume,max_displacement,solve_ms").map_err(&e)?;
        for r in rows {
            writeln!(
                w,
                "{},{},{},{},{},{:.3}",
                r.step, r.time, r.area, r.volume, r.max_displacement, r.solve_ms
            )
            .map_err(&e)?;
        }
        Ok(())
    })
}

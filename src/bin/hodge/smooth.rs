//! `hodge smooth MESH --flow mcf|cmcf|laplacian|taubin --dt T --steps N [--every K]
//! -o OUT.obj|.off|.ply [--log log.csv]`.

use crate::interrupt;
use hodge::flow::{Boundary, DegenerateMode, Flow, FlowKind, FlowOptions, StepReport, Weights};
use hodge::io::atomic::check_outputs;
use hodge::io::write_mesh;
use hodge::operators::MassKind;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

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
    /// CSV log, one row per step, written as the flow goes:
    /// step,time,area,volume,max_displacement,solve_ms.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Replace existing output, frame and log files (never the input mesh).
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub pins: crate::constraints::Pins,
}

pub fn run(args: Args) -> hodge::Result<()> {
    // Refuse an output name hodge cannot write, or an output that exists (without --force) or
    // is the input, before running the flow.
    hodge::io::writable_format(&args.output)?;
    let input = Path::new(&args.mesh);
    let mut outputs: Vec<&Path> = vec![&args.output];
    if let Some(log) = &args.log {
        outputs.push(log);
    }
    let mut inputs = vec![input];
    inputs.extend(args.pins.pin.as_deref());
    check_outputs(&outputs, args.force, &inputs)?;
    if args.every > 0 {
        check_frames(&args.output, args.every, args.steps, args.force, input)?;
    }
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
    let pins = args.pins.load(loaded.mesh.n_vertices())?;
    let mut flow =
        Flow::with_pins(loaded.mesh, opts, &pins).map_err(|e| args.pins.name_errors(e))?;
    let mut log = args
        .log
        .as_deref()
        .map(|p| Log::create(p, args.force))
        .transpose()?;

    // On SIGINT or SIGTERM the loop stops after the current step and the last one is written
    // (frames and log lines already are); a step or write that takes longer is cut short.
    interrupt::set_grace(std::time::Duration::from_millis(800));
    let bar = if std::io::stderr().is_terminal() {
        indicatif::ProgressBar::new(args.steps as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} steps {elapsed} {msg}")
            .expect("template"),
    );

    let mut failure: Option<hodge::Error> = None;
    for _ in 0..args.steps {
        if interrupt::requested() {
            break;
        }
        match flow.step() {
            Ok(r) => {
                bar.inc(1);
                bar.set_message(format!("area {:.4e}", r.area));
                if args.every > 0 && r.step % args.every == 0 {
                    let frame = frame_path(&args.output, r.step);
                    if let Err(e) = write_mesh(&frame, flow.mesh()) {
                        failure = Some(e);
                        break;
                    }
                }
                // After the frame: a step in the log has its frame on disk.
                if let Some(Err(e)) = log.as_mut().map(|l| l.row(&r)) {
                    failure = Some(e);
                    break;
                }
            }
            Err(e) => {
                failure = Some(e);
                break;
            }
        }
    }
    bar.finish_and_clear();
    // Whatever happened, the last completed step is a whole mesh: write it.
    write_mesh(&args.output, flow.mesh())?;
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
    if interrupt::requested() {
        eprintln!(
            "hodge: {} holds step {done} of {}",
            args.output.display(),
            args.steps
        );
        interrupt::exit();
    }
    Ok(())
}

/// Refuse existing frames `OUT_NNNNN.ext` that this run would write (without `force`; the
/// input mesh always), found by listing the output's folder rather than by trying every step.
fn check_frames(
    out: &Path,
    every: usize,
    steps: usize,
    force: bool,
    input: &Path,
) -> hodge::Result<()> {
    let dir = match out.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let (stem, ext) = stem_ext(out);
    let (prefix, suffix) = (format!("{stem}_"), format!(".{ext}"));
    let entries = std::fs::read_dir(dir).map_err(|e| hodge::Error::io(dir, e))?;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let step = name
            .strip_prefix(&prefix)
            .and_then(|r| r.strip_suffix(&suffix))
            .filter(|d| d.len() >= 5 && d.bytes().all(|b| b.is_ascii_digit()))
            .and_then(|d| d.parse::<usize>().ok());
        let ours = step.is_some_and(|step| {
            step > 0
                && step <= steps
                && step % every == 0
                && frame_path(out, step).file_name() == Some(entry.file_name().as_os_str())
        });
        if ours {
            hodge::io::atomic::check_output(&entry.path(), force, &[input])?;
        }
    }
    Ok(())
}

/// The CSV log, written as the flow goes: one line per step, flushed at once, so that the
/// steps done are in it whatever stops the process.
struct Log<'a> {
    path: &'a Path,
    file: std::fs::File,
}

impl<'a> Log<'a> {
    fn create(path: &'a Path, force: bool) -> hodge::Result<Log<'a>> {
        let mut o = std::fs::OpenOptions::new();
        o.write(true);
        if force {
            o.create(true).truncate(true);
        } else {
            // Refuses a log that appeared since the check.
            o.create_new(true);
        }
        let mut log = Log {
            path,
            file: o.open(path).map_err(|e| hodge::Error::io(path, e))?,
        };
        log.line("step,time,area,volume,max_displacement,solve_ms")?;
        Ok(log)
    }

    fn line(&mut self, line: &str) -> hodge::Result<()> {
        // One write per line, straight to the file: nothing is held back in a buffer.
        self.file
            .write_all(format!("{line}\n").as_bytes())
            .map_err(|e| hodge::Error::io(self.path, e))
    }

    fn row(&mut self, r: &StepReport) -> hodge::Result<()> {
        self.line(&format!(
            "{},{},{},{},{},{:.3}",
            r.step, r.time, r.area, r.volume, r.max_displacement, r.solve_ms
        ))
    }
}

fn weights(w: WeightsArg) -> Weights {
    match w {
        WeightsArg::Cotan => Weights::Cotan,
        WeightsArg::Uniform => Weights::Uniform,
    }
}

fn stem_ext(out: &Path) -> (String, String) {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = out
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    (stem, ext)
}

/// OUT.obj → OUT_00010.obj for step 10.
fn frame_path(out: &Path, step: usize) -> PathBuf {
    let (stem, ext) = stem_ext(out);
    out.with_file_name(format!("{stem}_{step:05}.{ext}"))
}

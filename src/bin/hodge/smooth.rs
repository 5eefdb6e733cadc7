//! `hodge smooth MESH --flow mcf|cmcf|laplacian|taubin --dt T --steps N [--every K]
//! -o OUT.obj|.off|.ply [--log log.csv]`.

use crate::interrupt;
use crate::report::{
    Bar, DegenerateArg, Failure, JsonArg, Summary, envelope, print_stdout, values,
};
use hodge::flow::{Boundary, DegenerateMode, Flow, FlowKind, FlowOptions, StepReport, Weights};
use hodge::geometry::DegeneratePolicy;
use hodge::io::atomic::check_outputs;
use hodge::io::write_mesh;
use hodge::operators::MassKind;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `hodge smooth`.
#[derive(clap::Args)]
pub struct Args {
    /// Mesh file or built-in surface (see `hodge --help`).
    pub mesh: String,
    /// The flow: mcf (implicit mean curvature flow, L and M from the current positions), cmcf
    /// (conformalized MCF: L from the initial mesh, re-scaled to the initial area), laplacian
    /// (implicit unless --explicit), laplacian-explicit, taubin (λ/μ, explicit).
    #[arg(long, value_parser = values::<FlowKind>(FlowKind::NAMES))]
    pub flow: FlowKind,
    /// Time step τ (mcf, cmcf, laplacian).
    #[arg(long, default_value_t = 1e-3)]
    pub dt: f64,
    /// Number of steps.
    #[arg(long, default_value_t = 10)]
    pub steps: usize,
    /// Diagonal mass: mixed (the default with the cotan Laplacian), barycentric (the default with
    /// an intrinsic --laplacian, robust-laplacian's M) or circumcentric; with an intrinsic
    /// --laplacian, of that kind on its intrinsic triangles.
    #[arg(long, value_parser = values::<MassKind>(MassKind::NAMES))]
    pub mass: Option<MassKind>,
    /// The Laplacian of the cotan-weighted flows (mcf, cmcf, laplacian, taubin --weights
    /// cotan), rebuilt from the positions at each step (cmcf: once); uniform weights refuse an
    /// intrinsic one.
    #[command(flatten)]
    pub laplacian: crate::constraints::LaplacianArg,
    /// Laplacian smoothing: explicit (forward Euler) instead of implicit.
    #[arg(long)]
    pub explicit: bool,
    /// Laplacian weights for laplacian and taubin (default: cotan for laplacian, uniform for
    /// taubin).
    #[arg(long, value_parser = values::<Weights>(Weights::NAMES))]
    pub weights: Option<Weights>,
    /// Taubin's λ (> 0).
    #[arg(long, default_value_t = 0.33)]
    pub lambda: f64,
    /// Taubin's μ (< −λ).
    #[arg(long, default_value_t = -0.34, allow_negative_numbers = true)]
    pub mu: f64,
    /// Boundary vertices: fixed (default) or free.
    #[arg(long, default_value = "fixed", value_parser = values::<Boundary>(Boundary::NAMES))]
    pub boundary: Boundary,
    /// Degenerate triangles during the flow: error stops at the first step that makes one (the
    /// output keeps the last good step), clamp clamps their cotangents and goes on.
    #[command(flatten)]
    pub degenerate: DegenerateArg,
    /// Write a frame every K steps: OUT_00010.obj, ... (0: no frames).
    #[arg(long, default_value_t = 0)]
    pub every: usize,
    /// Output mesh (.obj, .off or .ply; PLY is binary): the last completed step.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// CSV log, one row per step, written as the flow goes:
    /// step,time,area,volume,max_displacement,solve_ms. time is step·dt rounded to 12
    /// significant digits (0.009, not 0.009000000000000001); the other columns are exact f64.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Replace existing output, frame and log files (never the input mesh).
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub json: JsonArg,
    #[command(flatten)]
    pub pins: crate::constraints::Pins,
}

/// The flow's handling of degenerate triangles for the common `--degenerate` values: error →
/// stop, clamp → clamp, drop → drop.
fn flow_mode(policy: DegeneratePolicy) -> hodge::Result<DegenerateMode> {
    Ok(match policy {
        DegeneratePolicy::Error => DegenerateMode::Stop,
        DegeneratePolicy::Clamp(_) => DegenerateMode::Clamp,
        DegeneratePolicy::Drop => DegenerateMode::Drop,
    })
}

/// The flow `--flow` names with `--explicit`, `--weights`, `--lambda` and `--mu` applied.
fn flow_kind(args: &Args) -> FlowKind {
    match args.flow {
        FlowKind::LaplacianImplicit(w) | FlowKind::LaplacianExplicit(w) => {
            let w = args.weights.unwrap_or(w);
            if args.explicit || matches!(args.flow, FlowKind::LaplacianExplicit(_)) {
                FlowKind::LaplacianExplicit(w)
            } else {
                FlowKind::LaplacianImplicit(w)
            }
        }
        FlowKind::Taubin { weights, .. } => FlowKind::Taubin {
            lambda: args.lambda,
            mu: args.mu,
            weights: args.weights.unwrap_or(weights),
        },
        k => k,
    }
}

pub fn run(args: Args) -> Result<(), Failure> {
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
    let mode = flow_mode(args.degenerate.degenerate)?;
    let mut summary = Summary::start("smooth");
    let loaded = hodge::io::load(&args.mesh)?;
    let source = loaded.source.clone();
    let mut opts = FlowOptions::new(flow_kind(&args));
    opts.dt = args.dt;
    opts.mass = args.laplacian.mass(args.mass);
    opts.laplacian = args.laplacian.laplacian;
    opts.boundary = args.boundary;
    opts.degenerate = mode;
    let pins = args.pins.load(loaded.mesh.n_vertices())?;
    let mut flow = Flow::with_pins(loaded.mesh, opts, &pins).map_err(|e| {
        let e = args.pins.name_errors(e);
        Failure::Line(crate::report::error_line(&e, &args.mesh))
    })?;
    let mut log = args
        .log
        .as_deref()
        .map(|p| Log::create(p, args.force))
        .transpose()?;

    // On SIGINT or SIGTERM the loop stops after the current step and the last one is written
    // (frames and log lines already are); a step or write that takes longer is cut short.
    interrupt::set_grace(std::time::Duration::from_millis(800));
    let bar = Bar::new(args.steps as u64, "steps");
    let mut frames = 0usize;
    let mut last: Option<StepReport> = None;
    let mut failure: Option<hodge::Error> = None;
    for _ in 0..args.steps {
        if interrupt::requested() {
            break;
        }
        match flow.step() {
            Ok(r) => {
                bar.bar().inc(1);
                bar.bar().set_message(format!("area {:.4e}", r.area));
                if args.every > 0 && r.step % args.every == 0 {
                    let frame = frame_path(&args.output, r.step);
                    if let Err(e) = write_mesh(&frame, flow.mesh()) {
                        failure = Some(named(e, &frame));
                        break;
                    }
                    frames += 1;
                }
                // After the frame: a step in the log has its frame on disk.
                if let Some(Err(e)) = log.as_mut().map(|l| l.row(&r)) {
                    failure = Some(e);
                    break;
                }
                last = Some(r);
            }
            Err(e) => {
                failure = Some(e);
                break;
            }
        }
    }
    drop(bar);
    let done = flow.steps_done();
    // Whatever happened, the last completed step is a whole mesh: write it.
    let written = write_mesh(&args.output, flow.mesh());
    if let Some(e) = failure {
        let hint = match &e {
            hodge::Error::DegenerateFaces { .. } => {
                "; pass --degenerate clamp to continue through degenerate triangles"
            }
            hodge::Error::NotPositiveDefinite { .. } | hodge::Error::Numerical { .. } => {
                "; try a smaller --dt, or --degenerate clamp"
            }
            _ => "",
        };
        let kept = match &written {
            Ok(()) => format!("{} holds step {done}", args.output.display()),
            Err(w) => format!("writing {} failed too: {w}", args.output.display()),
        };
        let reason = crate::report::cli_words(&e.to_string());
        return Err(Failure::Line(format!(
            "{source}: step {} failed: {reason}{hint}; {kept}",
            done + 1
        )));
    }
    written?;
    summary.wrote(&args.output);
    if let Some(l) = &args.log {
        summary.wrote(l);
    }
    if interrupt::requested() {
        eprintln!(
            "hodge: {} holds step {done} of {}",
            args.output.display(),
            args.steps
        );
        interrupt::exit();
    }
    summary.note(format!(
        "{done} steps of {}{}",
        opts.kind.name(),
        if frames > 0 {
            format!(", {frames} frames")
        } else {
            String::new()
        }
    ));
    if args.json.json {
        #[derive(serde::Serialize)]
        struct Report<'a> {
            flow: &'a str,
            laplacian: &'a str,
            mass: &'a str,
            dt: f64,
            steps: usize,
            frames: usize,
            output: String,
            log: Option<String>,
            time: Option<f64>,
            area: Option<f64>,
            volume: Option<f64>,
        }
        let r = Report {
            flow: opts.kind.name(),
            laplacian: opts.laplacian.name(),
            mass: opts.mass.name(),
            dt: args.dt,
            steps: done,
            frames,
            output: args.output.display().to_string(),
            log: args.log.as_ref().map(|l| l.display().to_string()),
            time: last.as_ref().map(|r| r.time),
            area: last.as_ref().map(|r| r.area),
            volume: last.as_ref().map(|r| r.volume),
        };
        print_stdout(&(envelope(&source, &r) + "\n"))?;
    }
    summary.finish();
    Ok(())
}

/// An error of writing `path` names it (a full disk names the frame, not the output).
fn named(e: hodge::Error, path: &Path) -> hodge::Error {
    match e {
        hodge::Error::Io { source, .. } => hodge::Error::io(path, source),
        e => e,
    }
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
            r.step,
            time_column(r.time),
            r.area,
            r.volume,
            r.max_displacement,
            r.solve_ms
        ))
    }
}

/// The log's time: rounded to 12 significant digits, then printed in the shortest form that
/// reads back to that value (`0.009`, not `0.009000000000000001` from summing 0.001 nine
/// times).
fn time_column(t: f64) -> String {
    let rounded: f64 = format!("{t:.11e}").parse().unwrap_or(t);
    format!("{rounded}")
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

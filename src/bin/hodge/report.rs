//! What every command shares: the `--degenerate` and `--json` arguments, library enums as clap
//! values, the progress bar, the closing summary, the JSON envelope and the error line.

use hodge::geometry::DegeneratePolicy;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Instant;

/// A clap value parser for a library enum: the values `--help` lists are `names`, each parsed
/// by the enum's own `FromStr` (the library holds the names, once).
pub fn values<T>(names: &'static [&'static str]) -> impl clap::builder::TypedValueParser<Value = T>
where
    T: FromStr + Clone + Send + Sync + 'static,
    T::Err: std::fmt::Display,
{
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(names).try_map(|s: String| {
        s.parse::<T>()
            .map_err(|e| format!("{e}").into_boxed_str().to_string())
    })
}

/// `--degenerate error|drop|clamp`, shared by every command that builds operators.
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct DegenerateArg {
    /// Degenerate (zero-area) triangles: error (stop, naming them), drop (leave them out of
    /// every quantity) or clamp (keep them, cotangents clamped to ±1e5).
    #[arg(
        long = "degenerate",
        default_value = "error",
        value_name = "POLICY",
        value_parser = values::<DegeneratePolicy>(DegeneratePolicy::NAMES)
    )]
    pub degenerate: DegeneratePolicy,
}

/// `--json`, shared by every command.
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct JsonArg {
    /// Print one JSON object on stdout instead of text (keys `input` and `hodge_version` in
    /// every command's object); the summary still goes to stderr.
    #[arg(long)]
    pub json: bool,
}

/// The JSON object a command prints: `value`'s fields with `"input"` (the mesh as given) and
/// `"hodge_version"`. A `"source"` field of a library report is replaced by `"input"`.
pub fn envelope(input: &str, value: &impl serde::Serialize) -> String {
    hodge::report::json_envelope(input, value)
        .expect("reports serialise")
        .to_string()
}

/// Print `text` on stdout; a closed pipe (`| head`) is not an error.
pub fn print_stdout(text: &str) -> hodge::Result<()> {
    use std::io::Write;
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(hodge::Error::io("<stdout>", e))
        }
        _ => Ok(()),
    }
}

/// A progress bar on stderr when it is a terminal, hidden otherwise. It also serves as the
/// library's [`hodge::steiner::measure::Progress`] (stages with a length; 0: a spinner).
pub struct Bar(ProgressBar, &'static str);

impl Bar {
    /// A bar of `len` units (0: a spinner until the first stage sets a length).
    pub fn new(len: u64, unit: &'static str) -> Bar {
        let b = if std::io::stderr().is_terminal() {
            ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr())
        } else {
            ProgressBar::hidden()
        };
        b.set_style(style(len, unit));
        b.enable_steady_tick(std::time::Duration::from_millis(200));
        Bar(b, unit)
    }

    /// The indicatif bar.
    pub fn bar(&self) -> &ProgressBar {
        &self.0
    }
}

fn style(len: u64, unit: &str) -> ProgressStyle {
    let t = if len > 0 {
        format!("{{msg:>16}} [{{bar:40}}] {{pos}}/{{len}} {unit} ({{elapsed}})")
    } else {
        format!("{{spinner}} {{msg}} {{pos}} {unit} ({{elapsed}})")
    };
    ProgressStyle::with_template(&t)
        .expect("valid template")
        .progress_chars("=> ")
}

impl hodge::steiner::measure::Progress for Bar {
    fn stage(&self, name: &str, total: u64) {
        self.0.set_style(style(total, self.1));
        self.0.set_message(name.to_string());
        self.0.set_length(total);
        self.0.set_position(0);
    }
    fn advance(&self, n: u64) {
        self.0.inc(n);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.0.finish_and_clear();
    }
}

/// The closing summary every command prints on stderr (terminal or not): the files written
/// with their sizes, and the time taken.
pub struct Summary {
    command: &'static str,
    start: Instant,
    written: Vec<PathBuf>,
    notes: Vec<String>,
}

impl Summary {
    /// Start the clock.
    pub fn start(command: &'static str) -> Summary {
        Summary {
            command,
            start: Instant::now(),
            written: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// A file written.
    pub fn wrote(&mut self, path: impl Into<PathBuf>) {
        self.written.push(path.into());
    }

    /// A note for the summary line (`"20 eigenpairs"`).
    pub fn note(&mut self, note: impl Into<String>) {
        self.notes.push(note.into());
    }

    /// Print the summary: `hodge solve: wrote u.npy (16.5 kB); 0.12 s`.
    pub fn finish(self) {
        let mut parts: Vec<String> = self.notes;
        if !self.written.is_empty() {
            let files: Vec<String> = self
                .written
                .iter()
                .map(|p| format!("{} ({})", p.display(), size(p)))
                .collect();
            parts.push(format!("wrote {}", files.join(", ")));
        }
        parts.push(format!("{:.2} s", self.start.elapsed().as_secs_f64()));
        eprintln!("hodge {}: {}", self.command, parts.join("; "));
    }
}

/// A file's size in bytes, kB, MB or GB (decimal), `?` if it cannot be read.
fn size(p: &Path) -> String {
    let Ok(m) = std::fs::metadata(p) else {
        return "?".into();
    };
    let n = if m.is_dir() {
        std::fs::read_dir(p)
            .map(|d| {
                d.flatten()
                    .filter_map(|e| e.metadata().ok())
                    .map(|m| m.len())
                    .sum()
            })
            .unwrap_or(0)
    } else {
        m.len()
    };
    human_bytes(n)
}

/// `532 B`, `16.5 kB`, `2.31 MB`, `1.07 GB`.
pub fn human_bytes(n: u64) -> String {
    let f = n as f64;
    if n < 1000 {
        format!("{n} B")
    } else if f < 1e6 {
        format!("{:.1} kB", f / 1e3)
    } else if f < 1e9 {
        format!("{:.2} MB", f / 1e6)
    } else {
        format!("{:.2} GB", f / 1e9)
    }
}

/// A failed command: a library error (shown by [`error_line`]) or a line of its own.
pub enum Failure {
    /// A library error.
    Lib(hodge::Error),
    /// A whole line, already naming what it is about.
    Line(String),
}

impl From<hodge::Error> for Failure {
    fn from(e: hodge::Error) -> Failure {
        Failure::Lib(e)
    }
}

impl Failure {
    /// The text after `hodge: error: `.
    pub fn line(&self, input: &str) -> String {
        match self {
            Failure::Lib(e) => error_line(e, input),
            Failure::Line(l) => l.clone(),
        }
    }
}

/// The one line `hodge: error: …` shows for a failed command on `input` (the mesh as given):
/// errors about the mesh that do not name it get it in front, and library names are replaced
/// by the flags a user types.
pub fn error_line(e: &hodge::Error, input: &str) -> String {
    use hodge::Error as E;
    let text = cli_words(&e.to_string());
    match e {
        E::DegenerateFaces { .. }
        | E::NotPositiveDefinite { .. }
        | E::Numerical { .. }
        | E::Unsupported { .. }
        | E::InvalidMesh {
            source_name: None, ..
        } => format!("{input}: {text}"),
        _ => text,
    }
}

/// Library wording → the command line's.
pub fn cli_words(text: &str) -> String {
    text.replace(
        "pass a degenerate-face policy (drop or clamp)",
        "pass --degenerate drop or --degenerate clamp",
    )
    .replace(
        "the pure Poisson problem is `Poisson`",
        "for L u = M f use --poisson",
    )
    .replace("? see CholeskyOptions::singular_tolerance)", "?)")
    .replace("\n", " ")
}

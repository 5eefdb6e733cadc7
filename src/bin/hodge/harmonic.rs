//! `hodge harmonic MESH -o DIR [--force] [--json] [--degenerate POLICY]`: a basis of the
//! harmonic 1-forms (E×2g) of a closed orientable mesh.

use crate::decompose::{Output, check_folder, signs_json, warn, write_folder};
use crate::report::{DegenerateArg, JsonArg, Summary, envelope, print_stdout};
use hodge::Surface;
use hodge::export::DenseArray;
use hodge::solve::CholeskyOptions;
use std::path::{Path, PathBuf};

/// Arguments of `hodge harmonic`.
#[derive(clap::Args)]
#[command(after_help = "\
DIR receives harmonic_basis.npy (E, 2g): column j is the harmonic part of the tree-cotree
cocycle of generator edge j (closed, co-closed, period 1 on its own generator loop and 0 on
the others), and manifest.json with the genus of each component and the generator edges.
The mesh must be closed, manifold and consistently oriented.")]
pub struct Args {
    /// Mesh file or built-in surface (see `hodge --help`).
    pub mesh: String,
    /// Output folder (created if absent).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Replace existing output files (never the input mesh).
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub json: JsonArg,
    #[command(flatten)]
    pub degenerate: DegenerateArg,
}

pub fn run(args: Args) -> hodge::Result<()> {
    let mut summary = Summary::start("harmonic");
    check_folder(
        &args.output,
        &["harmonic_basis"],
        args.force,
        &[Path::new(&args.mesh)],
    )?;
    let surface = Surface::load(&args.mesh, args.degenerate.degenerate)?;
    let basis = surface.harmonic_basis(CholeskyOptions::default())?;
    let signs = basis.weight_signs;
    warn(&signs);
    let genus: i64 = basis.genus.iter().sum();
    let outputs = [Output {
        name: "harmonic_basis",
        data: DenseArray::from_mat(basis.forms.as_ref(), false),
        description: format!(
            "basis of the harmonic 1-forms: 2g = {} columns, the harmonic parts of the tree-cotree cocycles",
            basis.forms.ncols()
        ),
        rows: "edges",
        columns: "basis forms (one per generator edge)",
        convention: "1-form: integral along each edge, tail -> head; closed and co-closed",
        integration: "integrated along edges",
    }];
    let extra = serde_json::json!({
        "genus": genus,
        "component_genus": basis.genus,
        "generators": basis.generators,
        "star1_weight_signs": signs_json(&signs),
    });
    let manifest = write_folder(&args.output, &surface, &outputs, extra)?;
    if args.json.json {
        print_stdout(&(envelope(&surface.loaded().source, &manifest) + "\n"))?;
    } else {
        println!(
            "# harmonic 1-forms of {}: genus {genus}, {} basis forms",
            surface.loaded().source,
            basis.forms.ncols()
        );
        println!("{}", args.output.join("harmonic_basis.npy").display());
        println!("{}", args.output.join(hodge::export::MANIFEST).display());
    }
    summary.wrote(&args.output);
    summary.finish();
    Ok(())
}

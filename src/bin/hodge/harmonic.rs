//! `hodge harmonic MESH -o DIR [--force] [--inner-product PRODUCT] [--json] [--degenerate
//! POLICY]`: a basis of the
//! harmonic 1-forms (E×2g) of a closed orientable mesh.

use crate::decompose::{FolderArgs, Output, check_folder, signs_json, warn, write_folder};
use crate::report::{Summary, envelope, print_stdout};
use hodge::Surface;
use hodge::export::DenseArray;
use hodge::solve::CholeskyOptions;
use std::path::Path;

/// Arguments of `hodge harmonic`.
#[derive(clap::Args)]
#[command(after_help = "\
DIR receives harmonic_basis.npy (E, 2g): column j is the harmonic part of the tree-cotree
cocycle of generator edge j (closed, co-closed, period 1 on its own generator loop and 0 on
the others), and manifest.json with the genus of each component and the generator edges.
The mesh must be closed, manifold and consistently oriented. Co-closed in the inner product
PRODUCT: whitney (default, the Whitney mass matrix: every mesh) or diagonal (the DEC *1, with a
warning where some cotan weight is not positive). DIR is replaced whole in one step (its other
files are kept): existing output files need --force.")]
pub struct Args {
    /// Mesh file or built-in surface (see `hodge --help`).
    pub mesh: String,
    #[command(flatten)]
    pub folder: FolderArgs,
}

pub fn run(args: Args) -> hodge::Result<()> {
    let mut summary = Summary::start("harmonic");
    let f = &args.folder;
    check_folder(
        &f.output,
        &["harmonic_basis"],
        f.force,
        &[Path::new(&args.mesh)],
    )?;
    let surface = Surface::load(&args.mesh, f.degenerate.degenerate)?;
    let basis = surface.harmonic_basis_with(f.inner_product, CholeskyOptions::default())?;
    let signs = basis.weight_signs;
    warn(basis.product, &signs);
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
        "inner_product": basis.product.name(),
        "star1_weight_signs": signs_json(&signs),
    });
    let manifest = write_folder(&f.output, &surface, &outputs, extra)?;
    if f.json.json {
        print_stdout(&(envelope(&surface.loaded().source, &manifest) + "\n"))?;
    } else {
        println!(
            "# harmonic 1-forms of {}: genus {genus}, {} basis forms",
            surface.loaded().source,
            basis.forms.ncols()
        );
        println!("{}", f.output.join("harmonic_basis.npy").display());
        println!("{}", f.output.join(hodge::export::MANIFEST).display());
    }
    summary.wrote(&f.output);
    summary.finish();
    Ok(())
}

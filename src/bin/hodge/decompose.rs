//! `hodge decompose MESH --field FIELD.npy -o DIR [--force] [--inner-product PRODUCT] [--json]
//! [--degenerate POLICY]`:
//! the Hodge decomposition of a 1-form (or a per-face vector field) into exact, coexact and
//! harmonic parts. Also the folder output shared with `hodge harmonic`.

use crate::report::{DegenerateArg, JsonArg, Summary, envelope, print_stdout, values};
use hodge::Surface;
use hodge::export::{DenseArray, ExportFormat, Manifest, ManifestEntry, read_npy_real, save_npy};
use hodge::forms::{OneFormProduct, WeightSigns};
use hodge::solve::CholeskyOptions;
use std::path::{Path, PathBuf};

/// Arguments of `hodge decompose`.
#[derive(clap::Args)]
#[command(after_help = "\
FIELD is a .npy of float64 or float32: shape (E,) for a 1-form (the integral along each edge,
tail -> head, edges in the order of `hodge export --ops E`) or (F, 3) for a per-face vector
field, turned into a 1-form by integrating along each edge the mean of its faces' vectors.
omega = d0 alpha + M^-1 d1^T beta + gamma: exact, coexact, harmonic, orthogonal in the inner
product M: whitney (default: the Whitney mass matrix M1, positive definite on every mesh) or
diagonal (the DEC *1 = cotan weights: needs every weight non-zero; negative weights, from
obtuse triangles, make it indefinite, with a warning on stderr: use a Delaunay mesh). DIR
receives exact.npy, coexact.npy, harmonic.npy (E,), alpha.npy (V,), beta.npy (F,) and
manifest.json, which also holds the norms. DIR is replaced whole in one step (its other files
are kept): existing output files need --force.")]
pub struct Args {
    /// Mesh file or built-in surface (see `hodge --help`).
    pub mesh: String,
    /// The 1-form (E,) or per-face vector field (F, 3), as .npy.
    #[arg(long)]
    pub field: PathBuf,
    #[command(flatten)]
    pub folder: FolderArgs,
}

/// The options `hodge decompose` and `hodge harmonic` share.
#[derive(clap::Args)]
pub(crate) struct FolderArgs {
    /// Output folder (created if absent; replaced whole, in one step).
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Replace existing output files (never the inputs).
    #[arg(long)]
    pub force: bool,
    /// Inner product on 1-forms: whitney (the Whitney mass matrix, valid on every mesh) or
    /// diagonal (the DEC *1, the cotan weights: an inner product only on Delaunay meshes).
    #[arg(
        long = "inner-product",
        default_value = "whitney",
        value_name = "PRODUCT",
        value_parser = values::<OneFormProduct>(OneFormProduct::NAMES)
    )]
    pub inner_product: OneFormProduct,
    #[command(flatten)]
    pub json: JsonArg,
    #[command(flatten)]
    pub degenerate: DegenerateArg,
}

/// One array of a forms folder: file stem, data and what it is.
pub(crate) struct Output {
    pub name: &'static str,
    pub data: DenseArray,
    pub description: String,
    pub rows: &'static str,
    pub columns: &'static str,
    pub convention: &'static str,
    pub integration: &'static str,
}

/// Check, before any work, that the folder can be replaced and that none of the files it
/// will hold (the arrays' and the manifest) exists unless `force`, nor is an input.
pub(crate) fn check_folder(
    dir: &Path,
    names: &[&str],
    force: bool,
    inputs: &[&Path],
) -> hodge::Result<()> {
    hodge::export::check_replaceable(dir)?;
    if dir.is_dir() {
        for n in names
            .iter()
            .map(|n| file_of(n))
            .chain([hodge::export::MANIFEST.to_string()])
        {
            hodge::io::atomic::check_output(&dir.join(n), force, inputs)?;
        }
    }
    Ok(())
}

/// The file name of an array.
pub(crate) fn file_of(name: &str) -> String {
    format!("{name}.npy")
}

/// Write the arrays and the manifest (with `extra` fields beside the export manifest's) into
/// `dir`, replacing the folder whole ([`hodge::export::replace_folder`]: at every moment, kill
/// -9 included, `dir` holds the old folder or the new one). Returns the manifest's value.
pub(crate) fn write_folder(
    dir: &Path,
    surface: &Surface,
    outputs: &[Output],
    extra: serde_json::Value,
) -> hodge::Result<serde_json::Value> {
    let topo = surface.topology();
    let mesh = format!(
        "{} ({} vertices, {} edges, {} faces)",
        surface.loaded().source,
        topo.n_vertices(),
        topo.n_edges(),
        topo.n_faces()
    );
    let version = env!("CARGO_PKG_VERSION").to_string();
    let files: Vec<ManifestEntry> = outputs
        .iter()
        .map(|o| ManifestEntry {
            file: file_of(o.name),
            operator: o.name.into(),
            format: ExportFormat::Npz,
            storage: "dense".into(),
            shape: if o.data.vector {
                vec![o.data.rows]
            } else {
                vec![o.data.rows, o.data.cols]
            },
            nnz: None,
            dtype: "float64".into(),
            description: o.description.clone(),
            rows: o.rows.into(),
            columns: o.columns.into(),
            convention: o.convention.into(),
            integration: o.integration.into(),
            mass_kind: None,
            laplacian: None,
            degenerate_policy: Some(surface.policy().describe()),
            near_zero_weights: None,
            mesh: mesh.clone(),
            hodge_version: version.clone(),
        })
        .collect();
    let manifest = Manifest {
        hodge_version: version,
        convention: "1-forms: one value per edge, the integral tail -> head (tail < head, the row order of d0); M = the inner product (Whitney M1 or *1 = cotan weights); L = d0^T M d0 positive semidefinite".into(),
        files,
        skipped: Vec::new(),
    };
    let mut value = serde_json::to_value(&manifest).expect("manifest serialises");
    if let (Some(m), serde_json::Value::Object(x)) = (value.as_object_mut(), extra) {
        m.extend(x);
    }
    let text = serde_json::to_string_pretty(&value).expect("manifest serialises");
    let ours: Vec<String> = outputs.iter().map(|o| file_of(o.name)).collect();
    // Errors name the files as the user will see them, not the staging folder.
    let shown = |e: hodge::Error, file: &str| match e {
        hodge::Error::Io { source, .. } => hodge::Error::io(dir.join(file), source),
        e => e,
    };
    hodge::export::replace_folder(
        dir,
        &|name| ours.iter().any(|f| f == name),
        &mut |staging| {
            for (o, file) in outputs.iter().zip(&ours) {
                save_npy(&staging.join(file), &o.data).map_err(|e| shown(e, file))?;
            }
            let path = staging.join(hodge::export::MANIFEST);
            hodge::io::atomic::write_atomic(&path, |w| {
                use std::io::Write as _;
                writeln!(w, "{text}").map_err(|e| hodge::Error::io(&path, e))
            })
            .map_err(|e| shown(e, hodge::export::MANIFEST))
        },
    )?;
    Ok(value)
}

/// The ⋆1 sign count as JSON.
pub(crate) fn signs_json(s: &WeightSigns) -> serde_json::Value {
    serde_json::json!({"negative": s.negative, "zero": s.zero, "positive": s.positive})
}

/// Warn on stderr when the inner product is the diagonal ⋆1 and some weight is not positive.
pub(crate) fn warn(product: OneFormProduct, s: &WeightSigns) {
    if product != OneFormProduct::Diagonal {
        return;
    }
    if let Some(w) = s.warning() {
        eprintln!("hodge: warning: {w}");
    }
}

const NAMES: [&str; 5] = ["exact", "coexact", "harmonic", "alpha", "beta"];

pub fn run(args: Args) -> hodge::Result<()> {
    let mut summary = Summary::start("decompose");
    let f = &args.folder;
    let inputs = [Path::new(&args.mesh), args.field.as_path()];
    check_folder(&f.output, &NAMES, f.force, &inputs)?;
    let field = read_npy_real(&args.field)?;
    let surface = Surface::load(&args.mesh, f.degenerate.degenerate)?;
    let topo = surface.topology();
    let (ne, nf) = (topo.n_edges(), topo.n_faces());
    let values = field.to_mat().expect("read_npy_real gives real data");
    let (omega, input) = if field.cols == 1 && field.rows == ne {
        (
            (0..ne).map(|e| values[(e, 0)]).collect::<Vec<f64>>(),
            "1-form",
        )
    } else if field.cols == 3 && field.rows == nf && !field.vector {
        let v: Vec<glam::DVec3> = (0..nf)
            .map(|f| glam::DVec3::new(values[(f, 0)], values[(f, 1)], values[(f, 2)]))
            .collect();
        (
            surface
                .integrate_face_field(&v)
                .map_err(|e| with_file(e, &args.field))?,
            "per-face vector field",
        )
    } else {
        return Err(hodge::Error::arg(
            "field",
            format!(
                "{} has shape ({}, {}); the mesh {} needs ({ne},) for a 1-form or ({nf}, 3) for a per-face field",
                args.field.display(),
                field.rows,
                field.cols,
                surface.loaded().source
            ),
        ));
    };
    let r = surface
        .hodge_decomposer_with(f.inner_product, CholeskyOptions::default())?
        .decompose(&omega)
        .map_err(|e| with_file(e, &args.field))?;
    let signs = r.weight_signs;
    warn(r.product, &signs);
    let part = |name: &'static str, data: &[f64], description: &str| Output {
        name,
        data: DenseArray::vector(data.to_vec()),
        description: description.into(),
        rows: "edges",
        columns: "value",
        convention: "1-form: integral along each edge, tail -> head",
        integration: "integrated along edges",
    };
    let outputs = [
        part("exact", &r.exact, "exact part d0 alpha"),
        part("coexact", &r.coexact, "coexact part M^-1 d1^T beta"),
        part(
            "harmonic",
            &r.harmonic,
            "harmonic part gamma = omega - exact - coexact (closed and co-closed)",
        ),
        Output {
            name: "alpha",
            data: DenseArray::vector(r.alpha.clone()),
            description: "vertex potential: L alpha = d0^T M omega, zero mean per component".into(),
            rows: "vertices",
            columns: "value",
            convention: "0-form (pointwise values)",
            integration: "pointwise",
        },
        Output {
            name: "beta",
            data: DenseArray::vector(r.beta.clone()),
            description:
                "face potential: M coexact = d1^T beta, 0 at one pinned face per closed component"
                    .into(),
            rows: "faces",
            columns: "value",
            convention: "pointwise value per face of the 2-form (integrated: A_f beta_f)",
            integration: "pointwise",
        },
    ];
    let [total, exact, coexact, harmonic] = r.norms;
    let extra = serde_json::json!({
        "field_kind": input,
        "inner_product": r.product.name(),
        "norms": {"omega": total, "exact": exact, "coexact": coexact, "harmonic": harmonic},
        "star1_weight_signs": signs_json(&signs),
    });
    let manifest = write_folder(&f.output, &surface, &outputs, extra)?;
    if f.json.json {
        print_stdout(&(envelope(&surface.loaded().source, &manifest) + "\n"))?;
    } else {
        println!(
            "# Hodge decomposition of the {input} {} on {}",
            args.field.display(),
            surface.loaded().source
        );
        println!(
            "{} norm  omega {total:.6e}  exact {exact:.6e}  coexact {coexact:.6e}  harmonic {harmonic:.6e}",
            r.product.name()
        );
        for n in NAMES.iter().copied().chain(["manifest"]) {
            let file = if n == "manifest" {
                hodge::export::MANIFEST.to_string()
            } else {
                file_of(n)
            };
            println!("{}", f.output.join(file).display());
        }
    }
    summary.wrote(&f.output);
    summary.finish();
    Ok(())
}

/// Name the field file in an argument error about its values.
fn with_file(e: hodge::Error, path: &Path) -> hodge::Error {
    match e {
        hodge::Error::InvalidArgument { message, .. } => {
            hodge::Error::arg("field", format!("{}: {message}", path.display()))
        }
        e => e,
    }
}

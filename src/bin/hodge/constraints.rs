//! Fixed values, pinned vertices and users' own operators on the command line: the flags
//! (`--fix`, `--values`, `--values-fn`, `--pin`, `--laplacian-file`, `--mass-file`) and the
//! loading of their files. Every error names the file (and the entry).

use crate::report::values;
use hodge::Surface;
use hodge::export::{DenseData, read_mtx_array, read_npy, read_npy_real, read_npz};
use hodge::intrinsic::LaplacianKind;
use hodge::operators::{MassKind, SparseMatrix};
use std::path::{Path, PathBuf};

/// Fixed values (Dirichlet conditions) for `hodge solve`.
#[derive(clap::Args, Debug, Default)]
pub struct Fixed {
    /// Vertices whose values are fixed: an .npy of integer indices (shape (B,)), or `boundary`.
    #[arg(long)]
    pub fix: Option<String>,
    /// The fixed values: .npy of float64/float32, shape (B,) or (B, k), row r for the r-th
    /// fixed vertex (k must match the right-hand side's columns).
    #[arg(long, requires = "fix", conflicts_with = "values_fn")]
    pub values: Option<PathBuf>,
    /// The fixed values from the vertex coordinates: x, y, z, or a comma list such as x,y.
    #[arg(long = "values-fn", requires = "fix")]
    pub values_fn: Option<String>,
    /// Harmonic interpolation of the fixed values: L_II u_I = −L_IB u_B (Poisson with f = 0).
    #[arg(long, requires = "fix", conflicts_with_all = ["t", "poisson"])]
    pub laplace: bool,
}

/// A user's Laplacian and mass instead of the mesh's cotan L and diagonal mass.
#[derive(clap::Args, Debug, Default)]
pub struct OperatorFiles {
    /// A symmetric sparse L (V×V) to use instead of the cotan Laplacian: SciPy .npz or Matrix
    /// Market .mtx (as `hodge export` writes L).
    #[arg(long = "laplacian-file")]
    pub laplacian_file: Option<PathBuf>,
    /// The diagonal mass to use instead of the mesh's: .npy vector (V,), or a diagonal
    /// sparse .npz / .mtx (as `hodge export` writes M).
    #[arg(long = "mass-file")]
    pub mass_file: Option<PathBuf>,
}

impl OperatorFiles {
    /// Refuse `--laplacian-file` beside an intrinsic `--laplacian`: both replace the mesh's L.
    pub fn check_laplacian(&self, laplacian: LaplacianKind) -> hodge::Result<()> {
        if laplacian.is_intrinsic() && self.laplacian_file.is_some() {
            return Err(hodge::Error::arg(
                "laplacian-file",
                format!(
                    "replaces the mesh's Laplacian; it cannot be combined with --laplacian {laplacian}"
                ),
            ));
        }
        Ok(())
    }

    /// What `--json` calls the mass and the Laplacian: `"file"` for one read from a file, else
    /// the given names.
    pub fn labels(
        &self,
        mass: &'static str,
        laplacian: &'static str,
    ) -> (&'static str, &'static str) {
        (
            if self.mass_file.is_some() {
                "file"
            } else {
                mass
            },
            if self.laplacian_file.is_some() {
                "file"
            } else {
                laplacian
            },
        )
    }
}

/// `--laplacian cotan|intrinsic-delaunay|robust`: which Laplacian a command uses.
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct LaplacianArg {
    /// The Laplacian: cotan (the mesh's), intrinsic-delaunay (the intrinsic Delaunay
    /// triangulation's, nonnegative weights) or robust (Sharp and Crane's tufted, mollified
    /// Laplacian, defined on every mesh). The intrinsic ones take any --mass on their intrinsic
    /// triangles, barycentric by default.
    #[arg(
        long = "laplacian",
        default_value = "cotan",
        value_name = "KIND",
        value_parser = values::<LaplacianKind>(LaplacianKind::NAMES)
    )]
    pub laplacian: LaplacianKind,
}

impl LaplacianArg {
    /// The mass kind: `--mass` if given (with an intrinsic Laplacian, that kind on its intrinsic
    /// triangles), else mixed for cotan and barycentric (robust-laplacian's M) for the
    /// intrinsic ones.
    pub fn mass(&self, given: Option<MassKind>) -> MassKind {
        given.unwrap_or_else(|| self.laplacian.default_mass())
    }
}

/// Pinned vertices for `hodge smooth`.
#[derive(clap::Args, Debug, Default)]
pub struct Pins {
    /// Vertices that do not move: an .npy of integer indices (shape (B,)).
    #[arg(long)]
    pub pin: Option<PathBuf>,
}

impl Pins {
    /// The pinned vertices (empty without `--pin`), checked against `n` vertices.
    pub fn load(&self, n: usize) -> hodge::Result<Vec<usize>> {
        let Some(path) = &self.pin else {
            return Ok(Vec::new());
        };
        let v = read_indices(path, "--pin")?;
        hodge::solve::check_fixed(n, &v).map_err(|e| in_file(e, "--pin", path))?;
        Ok(v)
    }

    /// Name the `--pin` file in the library's errors about the pinned set.
    pub fn name_errors(&self, e: hodge::Error) -> hodge::Error {
        match (&e, &self.pin) {
            (hodge::Error::InvalidArgument { name, .. }, Some(p)) if name == "fixed" => {
                in_file(e, "--pin", p)
            }
            _ => e,
        }
    }
}

/// Rewrite an `InvalidArgument` of the library about `what` as one naming the file.
fn in_file(e: hodge::Error, flag: &str, path: &Path) -> hodge::Error {
    match e {
        hodge::Error::InvalidArgument { message, .. } => {
            hodge::Error::arg(format!("{flag} {}", path.display()), message)
        }
        other => other,
    }
}

/// Vertex indices from an integer .npy (rank 1, or (B, 1)); the range and repeats are checked
/// by the library (and its errors named with the file by [`FixedValues::name_errors`]).
pub fn read_indices(path: &Path, flag: &str) -> hodge::Result<Vec<usize>> {
    let a = read_npy(path)?;
    let name = || format!("{flag} {}", path.display());
    let DenseData::Index(ix) = &a.data else {
        return Err(hodge::Error::arg(
            name(),
            "holds floating-point values; vertex indices must be an integer array (int32 or int64)",
        ));
    };
    if a.cols != 1 {
        return Err(hodge::Error::arg(
            name(),
            format!(
                "has shape ({}, {}); expected a vector of vertex indices",
                a.rows, a.cols
            ),
        ));
    }
    ix.iter()
        .enumerate()
        .map(|(k, &v)| {
            usize::try_from(v).map_err(|_| {
                hodge::Error::arg(name(), format!("index {k} is {v}, a negative vertex index"))
            })
        })
        .collect()
}

/// Coordinate axes from a spec such as `x` or `x,y,z`.
pub fn axes(flag: &str, spec: &str) -> hodge::Result<Vec<usize>> {
    spec.split(',')
        .map(|s| match s.trim() {
            "x" => Ok(0),
            "y" => Ok(1),
            "z" => Ok(2),
            o => Err(hodge::Error::arg(
                flag,
                format!("unknown function {o:?} (expected x, y or z)"),
            )),
        })
        .collect()
}

/// The fixed vertices and their values (B×k), or `None` without `--fix`.
pub struct FixedValues {
    /// The fixed vertices.
    pub vertices: Vec<usize>,
    /// Their values, one row per vertex.
    pub values: faer::Mat<f64>,
    /// Whether the values were one column given as a vector (or one coordinate).
    pub one_d: bool,
    /// The `--fix` argument (a file or `boundary`).
    fix: String,
    /// The `--values` file.
    values_file: Option<PathBuf>,
}

impl Fixed {
    /// The input files named (to refuse them as outputs).
    pub fn inputs(&self) -> Vec<&Path> {
        let mut v: Vec<&Path> = self.values.iter().map(|p| p.as_path()).collect();
        if let Some(f) = self.fix.as_deref().filter(|f| *f != "boundary") {
            v.push(Path::new(f));
        }
        v
    }

    /// Load the fixed set and its values for `surface`.
    pub fn load(&self, surface: &Surface) -> hodge::Result<Option<FixedValues>> {
        let Some(spec) = &self.fix else {
            return Ok(None);
        };
        let mesh = surface.mesh();
        let n = mesh.n_vertices();
        let vertices = if spec == "boundary" {
            let b = surface.topology().boundary_vertices();
            let v: Vec<usize> = (0..n).filter(|&i| b[i]).collect();
            if v.is_empty() {
                return Err(hodge::Error::arg(
                    "fix",
                    format!(
                        "`boundary`: the mesh {} has no boundary",
                        surface.loaded().source
                    ),
                ));
            }
            v
        } else {
            let v = read_indices(Path::new(spec), "--fix")?;
            hodge::solve::check_fixed(n, &v).map_err(|e| in_file(e, "--fix", Path::new(spec)))?;
            v
        };
        let (values, one_d) = match (&self.values, &self.values_fn) {
            (Some(path), _) => {
                let a = read_npy_real(path)?;
                if a.rows != vertices.len() {
                    return Err(hodge::Error::arg(
                        format!("--values {}", path.display()),
                        format!(
                            "has {} rows, --fix {spec} names {} vertices",
                            a.rows,
                            vertices.len()
                        ),
                    ));
                }
                let m = a.to_mat().expect("read_npy_real gives real data");
                (m, a.vector)
            }
            (None, Some(spec)) => {
                let ax = axes("values-fn", spec)?;
                let m = faer::Mat::from_fn(vertices.len(), ax.len(), |r, j| {
                    mesh.positions[vertices[r]][ax[j]]
                });
                (m, ax.len() == 1)
            }
            (None, None) => {
                return Err(hodge::Error::arg(
                    "fix",
                    "needs the values: --values FILE.npy or --values-fn x|y|z",
                ));
            }
        };
        Ok(Some(FixedValues {
            vertices,
            values,
            one_d,
            fix: spec.clone(),
            values_file: self.values.clone(),
        }))
    }
}

impl FixedValues {
    /// Name the files in the library's errors about the fixed set and the values.
    pub fn name_errors(&self, e: hodge::Error) -> hodge::Error {
        match &e {
            hodge::Error::InvalidArgument { name, .. } if name == "fixed" => {
                in_file(e, "--fix", Path::new(&self.fix))
            }
            hodge::Error::InvalidArgument { name, .. } if name == "values" => {
                match &self.values_file {
                    Some(p) => in_file(e, "--values", p),
                    None => e,
                }
            }
            _ => e,
        }
    }
}

impl OperatorFiles {
    /// The input files named.
    pub fn inputs(&self) -> Vec<&Path> {
        self.laplacian_file
            .iter()
            .chain(&self.mass_file)
            .map(|p| p.as_path())
            .collect()
    }

    /// The user's L, if given: V×V for the mesh of `surface`.
    pub fn laplacian(&self, surface: &Surface) -> hodge::Result<Option<SparseMatrix>> {
        let Some(path) = &self.laplacian_file else {
            return Ok(None);
        };
        let l = read_sparse(path, "--laplacian-file")?;
        let n = surface.mesh().n_vertices();
        if l.nrows() != n || l.ncols() != n {
            return Err(hodge::Error::arg(
                format!("--laplacian-file {}", path.display()),
                format!(
                    "is {}×{}, the mesh {} has {n} vertices",
                    l.nrows(),
                    l.ncols(),
                    surface.loaded().source
                ),
            ));
        }
        Ok(Some(l))
    }

    /// The mass vector: the file's, or the surface's of `kind`.
    pub fn mass(&self, surface: &Surface, kind: MassKind) -> hodge::Result<Vec<f64>> {
        let Some(path) = &self.mass_file else {
            return Ok(surface.mass_diagonal(kind).to_vec());
        };
        let n = surface.mesh().n_vertices();
        let flag = "--mass-file";
        let name = || format!("{flag} {}", path.display());
        let m = if has_ext(path, "npy") {
            let a = read_npy_real(path)?;
            if a.cols != 1 {
                return Err(hodge::Error::arg(
                    name(),
                    format!("has shape ({}, {}); expected a vector (V,)", a.rows, a.cols),
                ));
            }
            match a.data {
                DenseData::Real(v) => v,
                DenseData::Index(_) => unreachable!("read_npy_real gives real data"),
            }
        } else if has_ext(path, "mtx") && is_mtx_array(path) {
            let a = read_mtx_array(path)?;
            match a.data {
                DenseData::Real(v) if a.cols == 1 => v,
                _ => {
                    return Err(hodge::Error::arg(name(), "expected a real vector (V×1)"));
                }
            }
        } else {
            let s = read_sparse(path, flag)?;
            if s.nrows() != s.ncols() {
                return Err(hodge::Error::arg(
                    name(),
                    format!(
                        "is {}×{}, expected a square diagonal matrix",
                        s.nrows(),
                        s.ncols()
                    ),
                ));
            }
            let mut d = vec![0.0; s.ncols()];
            let (cp, ri, v) = (s.symbolic().col_ptr(), s.symbolic().row_idx(), s.val());
            for j in 0..s.ncols() {
                for p in cp[j]..cp[j + 1] {
                    if ri[p] == j {
                        d[j] += v[p];
                    } else if v[p] != 0.0 {
                        return Err(hodge::Error::arg(
                            name(),
                            format!(
                                "has the off-diagonal entry ({}, {j}) = {:e}; the solvers take a diagonal (lumped) mass",
                                ri[p], v[p]
                            ),
                        ));
                    }
                }
            }
            d
        };
        if m.len() != n {
            return Err(hodge::Error::arg(
                name(),
                format!(
                    "has {} entries, the mesh {} has {n} vertices",
                    m.len(),
                    surface.loaded().source
                ),
            ));
        }
        Ok(m)
    }

    /// Name the files in a library error about the operator (`laplacian` or `mass`
    /// arguments, as [`hodge::solve::check_operator`] and the spectrum give them).
    pub fn name_errors(&self, e: hodge::Error) -> hodge::Error {
        match (&e, &self.laplacian_file, &self.mass_file) {
            (hodge::Error::InvalidArgument { name, .. }, _, Some(m)) if name == "mass" => {
                in_file(e, "--mass-file", m)
            }
            (hodge::Error::InvalidArgument { name, .. }, Some(l), _) if name == "laplacian" => {
                in_file(e, "--laplacian-file", l)
            }
            _ => e,
        }
    }

    /// Check a user's (L, mass), naming the files in the error.
    pub fn check(&self, l: &SparseMatrix, mass: &[f64]) -> hodge::Result<()> {
        hodge::solve::check_operator(l, mass)
            .map(|_| ())
            .map_err(|e| {
                let lf = self.laplacian_file.as_deref().unwrap_or(Path::new("?"));
                match &e {
                    hodge::Error::InvalidArgument { name, .. } if name == "mass" => {
                        match &self.mass_file {
                            Some(m) => in_file(e, "--mass-file", m),
                            None => e,
                        }
                    }
                    _ => in_file(e, "--laplacian-file", lf),
                }
            })
    }
}

fn has_ext(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// Whether a Matrix Market file is in array (dense) format, from its banner.
fn is_mtx_array(path: &Path) -> bool {
    use std::io::BufRead;
    let Ok(f) = std::fs::File::open(path) else {
        return false;
    };
    let mut line = String::new();
    let _ = std::io::BufReader::new(f).read_line(&mut line);
    line.to_ascii_lowercase().contains(" array")
}

/// A sparse matrix from a SciPy .npz or a Matrix Market .mtx.
fn read_sparse(path: &Path, flag: &str) -> hodge::Result<SparseMatrix> {
    if has_ext(path, "npz") {
        read_npz(path)
    } else if has_ext(path, "mtx") {
        #[cfg(feature = "sprs")]
        {
            hodge::export::read_mtx(path)
        }
        #[cfg(not(feature = "sprs"))]
        {
            Err(hodge::Error::arg(
                format!("{flag} {}", path.display()),
                "reading .mtx needs hodge built with the `sprs` feature",
            ))
        }
    } else {
        Err(hodge::Error::arg(
            format!("{flag} {}", path.display()),
            "expected a .npz (SciPy sparse) or .mtx (Matrix Market) file",
        ))
    }
}

/// The right-hand side of `--laplace`: zero, one column per column of the fixed values.
pub fn laplace_rhs(n: usize, fixed: Option<&FixedValues>) -> (faer::Mat<f64>, bool) {
    let fv = fixed.expect("clap requires --fix with --laplace");
    (faer::Mat::zeros(n, fv.values.ncols()), fv.one_d)
}

/// Solve `hodge solve`'s system: Poisson (`t` = None) or screened Poisson, with or without
/// fixed values, on the surface's cotan L and mass `kind`, an intrinsic Laplacian
/// (`laplacian`) with its mass, or the user's files.
#[allow(clippy::too_many_arguments)]
pub fn solve(
    surface: &Surface,
    t: Option<f64>,
    laplacian: LaplacianKind,
    kind: MassKind,
    f: faer::MatRef<'_, f64>,
    fixed: Option<&FixedValues>,
    op: &OperatorFiles,
) -> hodge::Result<faer::Mat<f64>> {
    use hodge::solve::{CholeskyOptions, Poisson, ScreenedPoisson};
    let idx: &[usize] = fixed.map_or(&[], |fv| &fv.vertices);
    let named = |e: hodge::Error| match fixed {
        Some(fv) => fv.name_errors(e),
        None => e,
    };
    let opts = CholeskyOptions::default();
    op.check_laplacian(laplacian)?;
    // An intrinsic Laplacian goes the way of a user's L (its pattern is not the mesh's).
    let (user_l, intrinsic_mass) = if laplacian.is_intrinsic() {
        let (l, m) = surface.laplacian_of(laplacian, kind)?;
        (Some(l.clone()), Some(m))
    } else {
        (op.laplacian(surface)?, None)
    };
    let solver = match (user_l, op.mass_file.is_some()) {
        (None, false) => match t {
            None => Ready::poisson(surface.poisson_fixed(kind, idx).map_err(named)?),
            Some(t) => Ready::screened(
                surface
                    .screened_poisson_fixed(t, kind, idx)
                    .map_err(named)?,
            ),
        },
        (None, true) => {
            // The mesh's L with the user's mass.
            let mass = op.mass(surface, kind)?;
            let (topo, w) = (surface.topology(), surface.cotan_weights());
            match t {
                None => {
                    Ready::poisson(Poisson::with_fixed(topo, w, &mass, idx, opts).map_err(named)?)
                }
                Some(t) => Ready::screened(
                    ScreenedPoisson::with_fixed(topo, w, &mass, t, idx, opts).map_err(named)?,
                ),
            }
        }
        (Some(l), _) => {
            let mass = match (intrinsic_mass, &op.mass_file) {
                (Some(m), None) => m.to_vec(),
                _ => op.mass(surface, kind)?,
            };
            op.check(&l, &mass)?;
            match t {
                None => Ready::poisson(Poisson::from_matrix(&l, &mass, idx, opts).map_err(named)?),
                Some(t) => Ready::screened(
                    ScreenedPoisson::from_matrix(&l, &mass, t, idx, opts).map_err(named)?,
                ),
            }
        }
    };
    let u = match (&solver, fixed) {
        (Ready::Poisson(p), None) => p.solve(f),
        (Ready::Screened(s), None) => s.solve(f),
        (Ready::Poisson(p), Some(fv)) => p.solve_fixed(f, fv.values.as_ref()),
        (Ready::Screened(s), Some(fv)) => s.solve_fixed(f, fv.values.as_ref()),
    };
    u.map_err(named)
}

/// A built solver.
enum Ready {
    Poisson(Box<hodge::solve::Poisson>),
    Screened(Box<hodge::solve::ScreenedPoisson>),
}

impl Ready {
    fn poisson(p: hodge::solve::Poisson) -> Ready {
        Ready::Poisson(Box::new(p))
    }

    fn screened(s: hodge::solve::ScreenedPoisson) -> Ready {
        Ready::Screened(Box::new(s))
    }
}

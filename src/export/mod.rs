//! Exporting operators and fields for other tools: Matrix Market, SciPy `.npz`/`.npy`, PETSc
//! binary, with a `manifest.json`; reading hodge's own files back; conversions to and from
//! nalgebra-sparse and sprs.
//!
//! Every file records what it holds. Matrix Market files carry `%` comment lines (operator,
//! what rows and columns index, the sign convention, weak or pointwise, the mass kind, the
//! source mesh, hodge's version); the binary formats cannot, so `manifest.json` lists every
//! file with the same facts.
//!
//! | format | sparse operators | dense arrays |
//! |---|---|---|
//! | [`ExportFormat::Mtx`] | `coordinate real symmetric` (lower triangle) or `general`, 1-based | `array real` / `array integer`, column-major |
//! | [`ExportFormat::Npz`] | `.npz` as `scipy.sparse.save_npz` writes a CSC matrix | `.npy` (float64, or int64 for F and E) |
//! | [`ExportFormat::Petsc`] | PETSc binary `Mat` (AIJ, big-endian) | a `Vec` for one column, else a `Mat` with every entry stored |
//!
//! Conventions (the same in every file): L is positive semidefinite, $L = d_0^\top\star_1 d_0$,
//! $L_{ij} = -\tfrac12(\cot\alpha+\cot\beta)$; libigl's `cotmatrix` is $-L$. L and the mass
//! matrices are weak (integrated); $M^{-1}L$ is pointwise. Edges run from the lower to the
//! higher vertex index. F and E hold 0-based vertex indices in every format.
//!
//! Writing is atomic for the whole set: each file goes to a temporary name in the output
//! folder and all are renamed only once every one is complete, so an error part-way leaves no
//! half-written file and destroys no old one. See [`export`].
//!
//! `--ops all` means every quantity defined on the mesh: an inverse star whose diagonal has a
//! zero entry (⋆1⁻¹ where a cotan weight is exactly 0, as on `torus`) is skipped and listed in
//! the manifest's `skipped`; asked for by name it is an error naming the element. See
//! [`export_requests`].

pub mod interop;
pub mod mtx;
pub mod npy;
pub mod petsc;

#[cfg(feature = "nalgebra")]
pub use interop::{from_nalgebra_csc, to_nalgebra_csc};
#[cfg(feature = "sprs")]
pub use interop::{from_sprs, to_sprs};
#[cfg(feature = "sprs")]
pub use mtx::read_mtx;
pub use mtx::{read_mtx_array, write_mtx_array, write_mtx_sparse};
pub use npy::{
    read_npy, read_npy_real, read_npz, save_npy, save_npz, write_npy, write_npz, write_npz_arrays,
};
pub use petsc::{
    PetscObject, read_petsc, write_petsc_array, write_petsc_mat, write_petsc_mat_symmetric,
    write_petsc_vec,
};

use crate::curvature::{self, Curvature};
use crate::error::{Error, Result};
use crate::geometry::{DegeneratePolicy, Measures};
use crate::io::LoadedMesh;
use crate::operators::{self, LaplacianPattern, MassKind, SparseMatrix};
use crate::topology::Topology;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// hodge's version, recorded in every exported file.
pub const HODGE_VERSION: &str = env!("CARGO_PKG_VERSION");

/// The sign convention, as recorded in every file and in the manifest.
pub const CONVENTION: &str = "L = d0^T *1 d0 is positive semidefinite: L_ij = -(cot a + cot b)/2, \
L_ii = sum_j w_ij (one cotangent on a boundary edge); libigl's cotmatrix = -L. L and the mass \
matrices are weak (integrated); M^-1 L is pointwise. Edges are oriented from the lower to the \
higher vertex index; d0 has -1 at the tail and +1 at the head; d1 follows each face's \
orientation. Indices in F and E are 0-based.";

/// The compact column-compressed arrays of a matrix, rows sorted within each column: borrowed
/// when the faer matrix already is so (hodge's always are), copied otherwise.
pub(crate) struct CscParts<'a> {
    pub nrows: usize,
    pub ncols: usize,
    pub col_ptr: Cow<'a, [usize]>,
    pub row_idx: Cow<'a, [usize]>,
    pub values: Cow<'a, [f64]>,
}

impl<'a> CscParts<'a> {
    pub fn of(m: &'a SparseMatrix) -> CscParts<'a> {
        let (sym, vals) = m.parts();
        let (nrows, ncols) = (m.nrows(), m.ncols());
        let ptr = sym.col_ptr();
        let rows = sym.row_idx();
        let sorted = (0..ncols).all(|j| {
            let r = sym.col_range(j);
            rows[r].windows(2).all(|w| w[0] < w[1])
        });
        if sym.col_nnz().is_none() && ptr[0] == 0 && sorted {
            let end = ptr[ncols];
            return CscParts {
                nrows,
                ncols,
                col_ptr: Cow::Borrowed(ptr),
                row_idx: Cow::Borrowed(&rows[..end]),
                values: Cow::Borrowed(&vals[..end]),
            };
        }
        let mut col_ptr = Vec::with_capacity(ncols + 1);
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        col_ptr.push(0);
        for j in 0..ncols {
            let r = sym.col_range(j);
            let mut col: Vec<(usize, f64)> = rows[r.clone()]
                .iter()
                .copied()
                .zip(vals[r].iter().copied())
                .collect();
            col.sort_by_key(|e| e.0);
            for (i, v) in col {
                row_idx.push(i);
                values.push(v);
            }
            col_ptr.push(row_idx.len());
        }
        CscParts {
            nrows,
            ncols,
            col_ptr: Cow::Owned(col_ptr),
            row_idx: Cow::Owned(row_idx),
            values: Cow::Owned(values),
        }
    }
}

/// The values of a dense array: real, or 0-based indices.
#[derive(Debug, Clone, PartialEq)]
pub enum DenseData {
    /// float64 values.
    Real(Vec<f64>),
    /// Integer values (vertex indices of F and E).
    Index(Vec<i64>),
}

/// A dense array, row-major: `rows × cols`, entry `(i, j)` at `i * cols + j`.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseArray {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Written to `.npy` with shape `(rows,)` rather than `(rows, 1)` (requires `cols == 1`).
    pub vector: bool,
    /// The values.
    pub data: DenseData,
}

impl DenseArray {
    /// A per-element vector (npy shape `(n,)`).
    pub fn vector(v: Vec<f64>) -> DenseArray {
        DenseArray {
            rows: v.len(),
            cols: 1,
            vector: true,
            data: DenseData::Real(v),
        }
    }

    /// A real `n × k` array from rows.
    pub fn from_rows<const K: usize>(rows: &[[f64; K]]) -> DenseArray {
        DenseArray {
            rows: rows.len(),
            cols: K,
            vector: false,
            data: DenseData::Real(rows.iter().flatten().copied().collect()),
        }
    }

    /// An integer `n × k` array from rows.
    pub fn index_rows<const K: usize>(rows: &[[u32; K]]) -> DenseArray {
        DenseArray {
            rows: rows.len(),
            cols: K,
            vector: false,
            data: DenseData::Index(rows.iter().flatten().map(|&x| x as i64).collect()),
        }
    }

    /// A real `n × k` array from a matrix; with `vector` and `k = 1` it is written with npy
    /// shape `(n,)`.
    pub fn from_mat(m: faer::MatRef<'_, f64>, vector: bool) -> DenseArray {
        let (rows, cols) = (m.nrows(), m.ncols());
        let mut data = Vec::with_capacity(rows * cols);
        for i in 0..rows {
            data.extend((0..cols).map(|j| m[(i, j)]));
        }
        DenseArray {
            rows,
            cols,
            vector: vector && cols == 1,
            data: DenseData::Real(data),
        }
    }

    /// The array as a `rows × cols` matrix; `None` for integer data.
    pub fn to_mat(&self) -> Option<faer::Mat<f64>> {
        match &self.data {
            DenseData::Real(v) => Some(faer::Mat::from_fn(self.rows, self.cols, |i, j| {
                v[i * self.cols + j]
            })),
            DenseData::Index(_) => None,
        }
    }

    /// The shape as `.npy` records it: `[rows]` for a vector, else `[rows, cols]`.
    pub fn npy_shape(&self) -> Vec<usize> {
        if self.vector && self.cols == 1 {
            vec![self.rows]
        } else {
            vec![self.rows, self.cols]
        }
    }
}

/// The output formats of [`export`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExportFormat {
    /// Matrix Market text (`.mtx`).
    Mtx,
    /// SciPy `.npz` for sparse operators, NumPy `.npy` for dense arrays.
    Npz,
    /// PETSc binary (`.petsc`).
    Petsc,
}

impl ExportFormat {
    /// The name used on the command line and in the manifest.
    pub fn name(&self) -> &'static str {
        match self {
            ExportFormat::Mtx => "mtx",
            ExportFormat::Npz => "npz",
            ExportFormat::Petsc => "petsc",
        }
    }

    /// The file extension for a sparse operator (`sparse`) or a dense array.
    pub fn extension(&self, sparse: bool) -> &'static str {
        match (self, sparse) {
            (ExportFormat::Mtx, _) => "mtx",
            (ExportFormat::Npz, true) => "npz",
            (ExportFormat::Npz, false) => "npy",
            (ExportFormat::Petsc, _) => "petsc",
        }
    }
}

impl FromStr for ExportFormat {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "mtx" => Ok(ExportFormat::Mtx),
            "npz" | "npy" => Ok(ExportFormat::Npz),
            "petsc" => Ok(ExportFormat::Petsc),
            _ => Err(Error::arg(
                "format",
                format!("unknown export format {s:?} (expected mtx, npz or petsc)"),
            )),
        }
    }
}

/// Everything [`export`] can write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// The cotan Laplacian L (V×V, symmetric positive semidefinite, weak).
    L,
    /// The diagonal mass matrix of the chosen [`MassKind`] (V×V).
    M,
    /// The linear-FEM (Galerkin) mass matrix (V×V).
    MGalerkin,
    /// d0 (E×V).
    D0,
    /// d1 (F×E).
    D1,
    /// ⋆0 (V×V diagonal, the chosen mass kind; equal to M).
    Star0,
    /// ⋆1 (E×E diagonal, cotan weights).
    Star1,
    /// ⋆2 (F×F diagonal, 1/A_f).
    Star2,
    /// ⋆0⁻¹ (0 at unreferenced vertices; not defined if a referenced vertex has zero mass).
    Star0Inv,
    /// ⋆1⁻¹ (not defined if a cotan weight is zero: an error when asked for by name, skipped
    /// by `all`).
    Star1Inv,
    /// ⋆2⁻¹ (diagonal A_f).
    Star2Inv,
    /// Vertex positions (V×3).
    V,
    /// Triangles (F×3, 0-based vertex indices).
    F,
    /// Edges (E×2, 0-based, tail < head; the row order of d0).
    E,
    /// Pointwise signed mean curvature (V).
    H,
    /// Pointwise Gaussian curvature (V).
    K,
    /// Pointwise mean-curvature normal (V×3).
    HN,
    /// Unit vertex normals (V×3).
    Normals,
    /// Vertex dual areas, the mass diagonal (V).
    Area,
    /// Integrated angle defects (V).
    AngleDefect,
}

/// What a [`Quantity`] is, as recorded in the files and the manifest.
#[derive(Debug, Clone, Copy)]
pub struct QuantityInfo {
    /// Name on the command line and the file stem.
    pub name: &'static str,
    /// What it is, with its formula (ASCII, so that every Matrix Market reader accepts it).
    pub description: &'static str,
    /// What the rows index.
    pub rows: &'static str,
    /// What the columns index.
    pub columns: &'static str,
    /// Sign convention or normalisation.
    pub convention: &'static str,
    /// `weak (integrated)`, `pointwise` or `topological`.
    pub integration: &'static str,
    /// Whether it depends on the chosen mass kind.
    pub uses_mass: bool,
    /// Whether it is a sparse operator (else a dense array).
    pub sparse: bool,
    /// Whether a sparse operator is symmetric (written as Matrix Market `symmetric`).
    pub symmetric: bool,
}

impl Quantity {
    /// Every quantity, in the order `--ops all` writes them (those defined on the mesh; see
    /// [`Request`]).
    pub const ALL: [Quantity; 20] = [
        Quantity::L,
        Quantity::M,
        Quantity::MGalerkin,
        Quantity::D0,
        Quantity::D1,
        Quantity::Star0,
        Quantity::Star1,
        Quantity::Star2,
        Quantity::Star0Inv,
        Quantity::Star1Inv,
        Quantity::Star2Inv,
        Quantity::V,
        Quantity::F,
        Quantity::E,
        Quantity::H,
        Quantity::K,
        Quantity::HN,
        Quantity::Normals,
        Quantity::Area,
        Quantity::AngleDefect,
    ];

    /// The facts recorded with it.
    pub fn info(&self) -> QuantityInfo {
        let sp =
            |name, description, rows, columns, convention, integration, uses_mass, symmetric| {
                QuantityInfo {
                    name,
                    description,
                    rows,
                    columns,
                    convention,
                    integration,
                    uses_mass,
                    sparse: true,
                    symmetric,
                }
            };
        let de = |name, description, columns, convention, integration, uses_mass| QuantityInfo {
            name,
            description,
            rows: "vertices",
            columns,
            convention,
            integration,
            uses_mass,
            sparse: false,
            symmetric: false,
        };
        const PSD: &str = "positive semidefinite; L_ij = -(cot a + cot b)/2 off the diagonal, L_ii = sum_j w_ij, L 1 = 0; libigl's cotmatrix = -L";
        match self {
            Quantity::L => sp(
                "L",
                "cotan Laplacian L = d0^T *1 d0",
                "vertices",
                "vertices",
                PSD,
                "weak (integrated); the pointwise Laplace-Beltrami operator is M^-1 L",
                false,
                true,
            ),
            Quantity::M => sp(
                "M",
                "diagonal (lumped) mass matrix: vertex dual areas A_i",
                "vertices",
                "vertices",
                "positive diagonal (circumcentric may be negative); u^T M v integrates u v",
                "weak (integrated)",
                true,
                true,
            ),
            Quantity::MGalerkin => sp(
                "M_galerkin",
                "linear-FEM (Galerkin) mass matrix: M_ij = sum A_f/12 over faces with edge ij, M_ii = sum A_f/6",
                "vertices",
                "vertices",
                "symmetric positive definite on referenced vertices; row sums are the barycentric areas",
                "weak (integrated)",
                false,
                true,
            ),
            Quantity::D0 => sp(
                "d0",
                "exterior derivative on 0-forms",
                "edges (oriented lower -> higher vertex index)",
                "vertices",
                "-1 at the edge's tail (lower index), +1 at its head",
                "topological (metric-free)",
                false,
                false,
            ),
            Quantity::D1 => sp(
                "d1",
                "exterior derivative on 1-forms",
                "faces",
                "edges (oriented lower -> higher vertex index)",
                "+1 where the face traverses the edge tail -> head, -1 otherwise; d1 d0 = 0",
                "topological (metric-free)",
                false,
                false,
            ),
            Quantity::Star0 => sp(
                "star0",
                "Hodge star on 0-forms: vertex dual areas A_i (the chosen mass kind; equals M)",
                "vertices",
                "vertices",
                "diagonal",
                "maps pointwise 0-form values to integrated dual 2-forms",
                true,
                true,
            ),
            Quantity::Star1 => sp(
                "star1",
                "Hodge star on 1-forms: cotan weights w_e = (cot a + cot b)/2 (one cotangent on a boundary edge)",
                "edges",
                "edges",
                "diagonal; may be zero or negative on meshes with obtuse angles",
                "dual/primal length ratio",
                false,
                true,
            ),
            Quantity::Star2 => sp(
                "star2",
                "Hodge star on 2-forms: 1/A_f",
                "faces",
                "faces",
                "diagonal, positive",
                "maps integrated 2-forms to pointwise values",
                false,
                true,
            ),
            Quantity::Star0Inv => sp(
                "star0_inv",
                "inverse Hodge star on 0-forms: 1/A_i",
                "vertices",
                "vertices",
                "diagonal; 0 at unreferenced vertices (pseudo-inverse)",
                "maps integrated dual 2-forms to pointwise values",
                true,
                true,
            ),
            Quantity::Star1Inv => sp(
                "star1_inv",
                "inverse Hodge star on 1-forms: 1/w_e",
                "edges",
                "edges",
                "diagonal",
                "primal/dual length ratio",
                false,
                true,
            ),
            Quantity::Star2Inv => sp(
                "star2_inv",
                "inverse Hodge star on 2-forms: A_f",
                "faces",
                "faces",
                "diagonal, positive",
                "maps pointwise values to integrated 2-forms",
                false,
                true,
            ),
            Quantity::V => de(
                "V",
                "vertex positions",
                "x, y, z",
                "as read from the mesh",
                "pointwise",
                false,
            ),
            Quantity::F => QuantityInfo {
                rows: "faces",
                ..de(
                    "F",
                    "triangles (polygons fan-split from their first corner)",
                    "corners 0, 1, 2 (0-based vertex indices)",
                    "0-based; the orientation of each face as given",
                    "topological",
                    false,
                )
            },
            Quantity::E => QuantityInfo {
                rows: "edges",
                ..de(
                    "E",
                    "edges, the row order of d0 and the column order of d1",
                    "tail, head (0-based vertex indices)",
                    "tail < head",
                    "topological",
                    false,
                )
            },
            Quantity::H => de(
                "H",
                "signed mean curvature H_i = +-|H_i N_i|, the sign of H_i N_i . n_i",
                "value",
                "H > 0 on a sphere with outward normals",
                "pointwise",
                true,
            ),
            Quantity::K => de(
                "K",
                "Gaussian curvature K_i = D_i / A_i (angle defect over dual area); boundary vertices as documented by hodge::curvature::Curvature",
                "value",
                "K > 0 on a sphere",
                "pointwise",
                true,
            ),
            Quantity::HN => de(
                "HN",
                "mean-curvature normal H_i N_i = (M^-1 L x)_i / 2",
                "x, y, z",
                "H N with N the outward normal: points outward on a sphere (2HN = M^-1 L x)",
                "pointwise",
                true,
            ),
            Quantity::Normals => de(
                "normals",
                "unit vertex normals (area weighted)",
                "x, y, z",
                "outward for a consistently oriented closed mesh",
                "pointwise",
                false,
            ),
            Quantity::Area => de(
                "area",
                "vertex dual areas A_i (the mass diagonal)",
                "value",
                "0 at unreferenced vertices",
                "weak (integrated): the area of the dual cell",
                true,
            ),
            Quantity::AngleDefect => de(
                "angle_defect",
                "angle defect D_i = 2 pi - sum of corner angles (interior), pi - sum (boundary: integrated geodesic curvature)",
                "value",
                "sum_i D_i = 2 pi chi; equals igl.gaussian_curvature at interior vertices",
                "weak (integrated)",
                false,
            ),
        }
    }

    /// The name on the command line (`L`, `M_galerkin`, `star1_inv`, `angle_defect`, ...).
    pub fn name(&self) -> &'static str {
        self.info().name
    }

    /// Parse a comma-separated list of names, or `all`. Repeats are written once.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming an unknown operator and listing the known ones.
    pub fn parse_list(list: &str) -> Result<Vec<Quantity>> {
        Ok(Quantity::parse_requests(list)?
            .into_iter()
            .map(|r| r.quantity)
            .collect())
    }

    /// Parse a comma-separated list of names, or `all`, recording which quantities were named
    /// (required) and which come only from `all` (written when defined on the mesh, skipped
    /// otherwise; see [`export_requests`]). Repeats are written once; a name given both ways
    /// is required.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming an unknown operator and listing the known ones.
    pub fn parse_requests(list: &str) -> Result<Vec<Request>> {
        let mut out: Vec<Request> = Vec::new();
        for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (found, required): (Vec<Quantity>, bool) = if name == "all" {
                (Quantity::ALL.to_vec(), false)
            } else {
                (vec![name.parse()?], true)
            };
            for q in found {
                match out.iter_mut().find(|r| r.quantity == q) {
                    Some(r) => r.required |= required,
                    None => out.push(Request {
                        quantity: q,
                        required,
                    }),
                }
            }
        }
        if out.is_empty() {
            return Err(Error::arg("ops", "no operator named"));
        }
        Ok(out)
    }
}

/// One quantity asked of [`export_requests`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Request {
    /// What to write.
    pub quantity: Quantity,
    /// Named explicitly: a quantity not defined on the mesh (an inverse star with a zero
    /// diagonal entry) is an error. Otherwise (from `all`) it is skipped and listed in
    /// [`Manifest::skipped`].
    pub required: bool,
}

impl FromStr for Quantity {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Quantity::ALL
            .into_iter()
            .find(|q| q.name() == s)
            .ok_or_else(|| {
                let known: Vec<&str> = Quantity::ALL.iter().map(|q| q.name()).collect();
                Error::arg(
                    "ops",
                    format!("unknown operator {s:?} (known: {}, all)", known.join(", ")),
                )
            })
    }
}

/// A computed quantity, ready to write.
#[derive(Debug, Clone)]
pub enum Payload {
    /// A sparse operator.
    Sparse(SparseMatrix),
    /// A dense array.
    Dense(DenseArray),
}

impl Payload {
    fn shape(&self) -> [usize; 2] {
        match self {
            Payload::Sparse(m) => [m.nrows(), m.ncols()],
            Payload::Dense(a) => [a.rows, a.cols],
        }
    }
    fn nnz(&self) -> usize {
        match self {
            Payload::Sparse(m) => CscParts::of(m).row_idx.len(),
            Payload::Dense(a) => a.rows * a.cols,
        }
    }
}

/// The mesh and everything derived from it that the quantities need, built once per export.
pub struct Source<'a> {
    loaded: &'a LoadedMesh,
    topo: Topology,
    measures: Measures,
    mass: MassKind,
    pattern: std::cell::OnceCell<LaplacianPattern>,
    curvature: std::cell::OnceCell<Curvature>,
}

impl<'a> Source<'a> {
    /// Build topology and per-face measures of `loaded` with the given degenerate-face policy.
    ///
    /// # Errors
    /// [`Error::DegenerateFaces`] under [`DegeneratePolicy::Error`] when a face has zero area.
    pub fn new(loaded: &'a LoadedMesh, mass: MassKind, policy: DegeneratePolicy) -> Result<Self> {
        Ok(Source {
            loaded,
            topo: Topology::new(&loaded.mesh),
            measures: Measures::new(&loaded.mesh, policy)?,
            mass,
            pattern: Default::default(),
            curvature: Default::default(),
        })
    }

    fn pattern(&self) -> &LaplacianPattern {
        self.pattern
            .get_or_init(|| LaplacianPattern::new(&self.topo))
    }

    fn curvature(&self) -> Result<&Curvature> {
        if let Some(c) = self.curvature.get() {
            return Ok(c);
        }
        let c = Curvature::compute(&self.loaded.mesh, &self.topo, &self.measures, self.mass)?;
        Ok(self.curvature.get_or_init(|| c))
    }

    /// Compute one quantity.
    ///
    /// # Errors
    /// [`Error::Numerical`] for an inverse star with a zero diagonal entry (naming the element);
    /// [`Error::InvalidMesh`] for ⋆2 on a face of zero area; the curvature's errors for the
    /// curvature fields.
    pub fn compute(&self, q: Quantity) -> Result<Payload> {
        Ok(self.try_compute(q)??)
    }

    /// Compute one quantity, or say why it is not defined on this mesh: `Ok(Err(_))` for an
    /// inverse star with no inverse, naming its first zero (or non-finite) diagonal entry.
    ///
    /// # Errors
    /// As [`Source::compute`], except for the inverse stars' missing inverse.
    pub fn try_compute(
        &self,
        q: Quantity,
    ) -> Result<std::result::Result<Payload, operators::NonInvertible>> {
        let mesh = &self.loaded.mesh;
        let (topo, me) = (&self.topo, &self.measures);
        let dense = Payload::Dense;
        let sparse = Payload::Sparse;
        Ok(Ok(match q {
            Quantity::L => sparse(self.pattern().assemble(&operators::cotan_weights(topo, me))),
            Quantity::M | Quantity::Star0 => sparse(operators::star0(mesh, me, self.mass)),
            Quantity::MGalerkin => sparse(operators::galerkin_mass(topo, me, self.pattern())),
            Quantity::D0 => sparse(operators::d0(topo)),
            Quantity::D1 => sparse(operators::d1(topo)),
            Quantity::Star1 => sparse(operators::star1(topo, me)),
            Quantity::Star2 => sparse(operators::star2(me)?),
            Quantity::Star0Inv | Quantity::Star1Inv | Quantity::Star2Inv => {
                // The diagonal to invert, its element kind, and the elements whose entry is
                // the pseudo-inverse's 0 (unreferenced vertices).
                let (d, what, free): (Vec<f64>, &str, &dyn Fn(usize) -> bool) = match q {
                    Quantity::Star0Inv => (
                        operators::mass_diagonal(mesh, me, self.mass),
                        "vertex",
                        &|i| !topo.is_referenced(i),
                    ),
                    Quantity::Star1Inv => (operators::cotan_weights(topo, me), "edge", &|_| false),
                    _ => (operators::star2_diagonal(me)?, "face", &|f| {
                        me.is_degenerate(f)
                    }),
                };
                match operators::try_invert_diagonal(&d, what, free) {
                    Ok(inv) => sparse(operators::diagonal(&inv)),
                    Err(e) => return Ok(Err(e)),
                }
            }
            Quantity::V => dense(DenseArray::from_rows(
                &mesh
                    .positions
                    .iter()
                    .map(|p| p.to_array())
                    .collect::<Vec<_>>(),
            )),
            Quantity::F => dense(DenseArray::index_rows(&mesh.triangles)),
            Quantity::E => dense(DenseArray::index_rows(&topo.edges)),
            Quantity::Area => dense(DenseArray::vector(operators::mass_diagonal(
                mesh, me, self.mass,
            ))),
            Quantity::AngleDefect => {
                dense(DenseArray::vector(curvature::angle_defects(mesh, topo, me)))
            }
            Quantity::H => dense(DenseArray::vector(self.curvature()?.mean_curvature.clone())),
            Quantity::K => dense(DenseArray::vector(
                self.curvature()?.gaussian_curvature.clone(),
            )),
            Quantity::HN => dense(DenseArray::from_rows(
                &self
                    .curvature()?
                    .mean_curvature_normal()
                    .iter()
                    .map(|p| p.to_array())
                    .collect::<Vec<_>>(),
            )),
            Quantity::Normals => dense(DenseArray::from_rows(
                &self
                    .curvature()?
                    .normals
                    .iter()
                    .map(|p| p.to_array())
                    .collect::<Vec<_>>(),
            )),
        }))
    }

    /// A one-line description of the mesh for file headers: source and counts.
    pub fn mesh_line(&self) -> String {
        format!(
            "{} ({} vertices, {} edges, {} faces)",
            self.loaded.source,
            self.topo.n_vertices(),
            self.topo.n_edges(),
            self.topo.n_faces()
        )
    }
}

/// Options of [`export`].
#[derive(Debug, Clone, Copy)]
pub struct ExportOptions {
    /// The file format.
    pub format: ExportFormat,
    /// The diagonal mass kind for M, ⋆0, ⋆0⁻¹, area and the pointwise curvatures.
    pub mass: MassKind,
    /// Replace existing files.
    pub force: bool,
    /// Deflate `.npz` members (npz only).
    pub compress: bool,
    /// What to do with zero-area faces.
    pub degenerate: DegeneratePolicy,
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions {
            format: ExportFormat::Npz,
            mass: MassKind::default(),
            force: false,
            compress: false,
            degenerate: DegeneratePolicy::Error,
        }
    }
}

/// One file in a [`Manifest`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestEntry {
    /// File name inside the output folder.
    pub file: String,
    /// The quantity's name (`L`, `d0`, `V`, ...).
    pub operator: String,
    /// `mtx`, `npz` or `petsc`.
    pub format: ExportFormat,
    /// How it is stored: `sparse csc`, `coordinate symmetric (lower triangle)`, `PETSc Mat (AIJ)`, ...
    pub storage: String,
    /// Rows and columns.
    pub shape: [usize; 2],
    /// Stored entries of the matrix (both triangles counted; for a dense array rows × cols).
    pub nnz: usize,
    /// Element type: `float64` or `int64` (PETSc files hold float64 only).
    pub dtype: String,
    /// What it is.
    pub description: String,
    /// What the rows index.
    pub rows: String,
    /// What the columns index.
    pub columns: String,
    /// Its own sign convention or normalisation.
    pub convention: String,
    /// Weak (integrated), pointwise or topological.
    pub integration: String,
    /// The mass kind, when the quantity depends on it.
    pub mass_kind: Option<String>,
    /// The source mesh with its counts.
    pub mesh: String,
    /// hodge's version that wrote it.
    pub hodge_version: String,
}

/// A quantity that `all` asked for but that is not defined on the mesh, so no file was written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkippedEntry {
    /// The file name it would have had.
    pub file: String,
    /// The quantity's name (`star1_inv`, ...).
    pub operator: String,
    /// `mtx`, `npz` or `petsc`.
    pub format: ExportFormat,
    /// Why: the first diagonal entry with no inverse (`edge 12 has diagonal entry 0, ...`).
    pub reason: String,
    /// The source mesh with its counts.
    pub mesh: String,
    /// hodge's version that skipped it.
    pub hodge_version: String,
}

/// `manifest.json`: every file hodge has written into the folder.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// hodge's version that last wrote the manifest.
    pub hodge_version: String,
    /// The global conventions ([`CONVENTION`]).
    pub convention: String,
    /// One entry per file.
    pub files: Vec<ManifestEntry>,
    /// Quantities requested through `all` that are not defined on the mesh and were not
    /// written (absent in manifests of older hodge versions).
    #[serde(default)]
    pub skipped: Vec<SkippedEntry>,
}

/// The manifest's file name.
pub const MANIFEST: &str = "manifest.json";

/// Write one payload in `format` to `w`, with `comments` in the Matrix Market header.
fn write_payload(
    w: &mut std::io::BufWriter<&mut std::fs::File>,
    payload: &Payload,
    info: &QuantityInfo,
    opts: &ExportOptions,
    comments: &[String],
    path: &Path,
) -> Result<String> {
    Ok(match (opts.format, payload) {
        (ExportFormat::Mtx, Payload::Sparse(m)) => {
            write_mtx_sparse(w, m, info.symmetric, comments, path)?;
            if info.symmetric {
                "Matrix Market coordinate real symmetric (lower triangle, 1-based)".into()
            } else {
                "Matrix Market coordinate real general (1-based)".into()
            }
        }
        (ExportFormat::Mtx, Payload::Dense(a)) => {
            write_mtx_array(w, a, comments, path)?;
            "Matrix Market array (column-major)".into()
        }
        (ExportFormat::Npz, Payload::Sparse(m)) => {
            write_npz(&mut *w, m, opts.compress, path)?;
            format!(
                "scipy.sparse CSC .npz ({})",
                if opts.compress { "deflated" } else { "stored" }
            )
        }
        (ExportFormat::Npz, Payload::Dense(a)) => {
            write_npy(w, a, path)?;
            "NumPy .npy (C order)".into()
        }
        (ExportFormat::Petsc, Payload::Sparse(m)) => {
            if info.symmetric {
                // Symmetric by construction (checked exactly in the tests and by the
                // conformance run): skip the check, which costs as much as the write.
                petsc::write_petsc_mat_symmetric(w, m, path)?;
            } else {
                write_petsc_mat(w, m, path)?;
            }
            "PETSc binary Mat (AIJ, big-endian, 32-bit indices)".into()
        }
        (ExportFormat::Petsc, Payload::Dense(a)) => {
            write_petsc_array(w, a, path)?;
            if a.cols == 1 {
                "PETSc binary Vec (big-endian)".into()
            } else {
                "PETSc binary Mat (AIJ, every entry stored, big-endian)".into()
            }
        }
    })
}

/// Files written to temporary names in one folder, renamed into place together by
/// [`Staged::commit`]; dropping it unrenamed deletes the temporary files.
struct Staged {
    files: Vec<(tempfile::NamedTempFile, PathBuf)>,
}

impl Staged {
    fn stage<F>(&mut self, path: &Path, write: F) -> Result<()>
    where
        F: FnOnce(&mut std::io::BufWriter<&mut std::fs::File>) -> Result<()>,
    {
        let tmp = crate::io::atomic::write_temporary(path, write)?;
        self.files.push((tmp, path.to_path_buf()));
        Ok(())
    }

    /// Rename every file into place. Without `force` a file that appeared meanwhile is not
    /// replaced (the rename refuses, and the error names it).
    fn commit(self, force: bool) -> Result<()> {
        for (tmp, path) in self.files {
            let r = if force {
                tmp.persist(&path).map(|_| ())
            } else {
                tmp.persist_noclobber(&path).map(|_| ())
            };
            r.map_err(|e| Error::io(&path, e.error))?;
        }
        Ok(())
    }
}

/// Export `quantities` of `loaded` into the folder `dir` (created if absent), plus or updating
/// `manifest.json`; every quantity is required ([`export_requests`] with
/// [`Request::required`] set).
///
/// # Errors
/// As [`export_requests`].
pub fn export(
    loaded: &LoadedMesh,
    quantities: &[Quantity],
    dir: &Path,
    opts: &ExportOptions,
) -> Result<Manifest> {
    let requests: Vec<Request> = quantities
        .iter()
        .map(|&quantity| Request {
            quantity,
            required: true,
        })
        .collect();
    export_requests(loaded, &requests, dir, opts)
}

/// Export the requested quantities of `loaded` into the folder `dir` (created if absent), plus
/// or updating `manifest.json`.
///
/// Files are named `<name>.<ext>` (`L.npz`, `V.npy`, `d0.mtx`, `M.petsc`). Before anything is
/// computed, existing files of those names are an error unless `opts.force`. Every file is
/// written to a temporary name and synced; only when all are complete are they renamed into
/// place, and then the manifest is written atomically. An existing hodge manifest keeps its
/// entries for other files that still exist (so that exports in several formats into one
/// folder are all listed).
///
/// A request that is not [`Request::required`] (from `all`) and not defined on this mesh (an
/// inverse star with a zero diagonal entry, see [`Source::try_compute`]) writes no file and is
/// listed in [`Manifest::skipped`] with the first such entry; a required one is an error.
/// Skips recorded by earlier exports stay listed unless this export asks for that file again
/// or the file now exists.
///
/// # Errors
/// [`Error::Io`] naming an existing file (without `force`) or a file that cannot be written;
/// [`Error::InvalidArgument`] for `compress` with a format other than npz, or an unreadable
/// existing manifest (without `force`); and the errors of [`Source::compute`] (for a required
/// quantity) or [`Source::try_compute`]. On any error no file of the set has been created or
/// changed.
pub fn export_requests(
    loaded: &LoadedMesh,
    requests: &[Request],
    dir: &Path,
    opts: &ExportOptions,
) -> Result<Manifest> {
    if opts.compress && opts.format != ExportFormat::Npz {
        return Err(Error::arg(
            "compress",
            format!(
                "compression applies to npz only, not {}",
                opts.format.name()
            ),
        ));
    }
    let targets: Vec<(Request, String)> = requests
        .iter()
        .map(|&r| {
            let info = r.quantity.info();
            (
                r,
                format!("{}.{}", info.name, opts.format.extension(info.sparse)),
            )
        })
        .collect();
    if !opts.force {
        let existing: Vec<String> = targets
            .iter()
            .map(|t| dir.join(&t.1))
            .filter(|p| p.exists())
            .map(|p| p.display().to_string())
            .collect();
        if let Some(first) = existing.first() {
            return Err(Error::io(
                first,
                std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    format!(
                        "already exists{}; pass --force to replace",
                        if existing.len() > 1 {
                            format!(" (and {})", existing[1..].join(", "))
                        } else {
                            String::new()
                        }
                    ),
                ),
            ));
        }
    }
    // Read an existing manifest before writing anything, so that a bad one stops the export.
    let manifest_path = dir.join(MANIFEST);
    let mut kept: Vec<ManifestEntry> = Vec::new();
    let mut kept_skipped: Vec<SkippedEntry> = Vec::new();
    if manifest_path.exists() {
        let text =
            std::fs::read_to_string(&manifest_path).map_err(|e| Error::io(&manifest_path, e))?;
        match serde_json::from_str::<Manifest>(&text) {
            Ok(m) => {
                kept = m.files;
                kept_skipped = m.skipped;
            }
            Err(e) if !opts.force => {
                return Err(Error::arg(
                    "output",
                    format!(
                        "{} exists but is not a hodge manifest ({e}); pass --force to replace it",
                        manifest_path.display()
                    ),
                ));
            }
            Err(_) => {}
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let source = Source::new(loaded, opts.mass, opts.degenerate)?;
    let mesh_line = source.mesh_line();
    let mut staged = Staged { files: Vec::new() };
    let mut entries = Vec::new();
    let mut skipped = Vec::new();
    for (request, file) in &targets {
        let info = request.quantity.info();
        let payload = match source.try_compute(request.quantity)? {
            Ok(p) => p,
            Err(undefined) if !request.required => {
                skipped.push(SkippedEntry {
                    file: file.clone(),
                    operator: info.name.into(),
                    format: opts.format,
                    reason: undefined.to_string(),
                    mesh: mesh_line.clone(),
                    hodge_version: HODGE_VERSION.into(),
                });
                continue;
            }
            Err(undefined) => return Err(undefined.into()),
        };
        let [r, c] = payload.shape();
        let mass_kind = info.uses_mass.then(|| opts.mass.name().to_string());
        let comments = vec![
            format!("hodge {HODGE_VERSION} export: {}", info.name),
            format!("operator: {}", info.description),
            format!("shape: {r} x {c} (rows = {}, columns = {})", info.rows, info.columns),
            format!("convention: {}", info.convention),
            format!("integration: {}", info.integration),
            format!("mass kind: {}", mass_kind.as_deref().unwrap_or("not used")),
            format!("mesh: {mesh_line}"),
            "global conventions: L positive semidefinite; libigl's cotmatrix = -L; F and E indices are 0-based".into(),
        ];
        let path = dir.join(file);
        let mut storage = String::new();
        staged.stage(&path, |w| {
            storage = write_payload(w, &payload, &info, opts, &comments, &path)?;
            Ok(())
        })?;
        let dtype = match (&payload, opts.format) {
            (
                Payload::Dense(DenseArray {
                    data: DenseData::Index(_),
                    ..
                }),
                f,
            ) if f != ExportFormat::Petsc => "int64",
            _ => "float64",
        };
        entries.push(ManifestEntry {
            file: file.clone(),
            operator: info.name.into(),
            format: opts.format,
            storage,
            shape: [r, c],
            nnz: payload.nnz(),
            dtype: dtype.into(),
            description: info.description.into(),
            rows: info.rows.into(),
            columns: info.columns.into(),
            convention: info.convention.into(),
            integration: info.integration.into(),
            mass_kind,
            mesh: mesh_line.clone(),
            hodge_version: HODGE_VERSION.into(),
        });
    }
    kept.retain(|e| !entries.iter().any(|n| n.file == e.file) && dir.join(&e.file).exists());
    kept.extend(entries);
    kept_skipped.retain(|s| !targets.iter().any(|t| t.1 == s.file) && !dir.join(&s.file).exists());
    kept_skipped.extend(skipped);
    let manifest = Manifest {
        hodge_version: HODGE_VERSION.into(),
        convention: CONVENTION.into(),
        files: kept,
        skipped: kept_skipped,
    };
    let mut manifest_staged = Staged { files: Vec::new() };
    manifest_staged.stage(&manifest_path, |w| {
        serde_json::to_writer_pretty(&mut *w, &manifest)
            .map_err(|e| Error::io(&manifest_path, std::io::Error::other(e)))?;
        use std::io::Write;
        writeln!(w).map_err(|e| Error::io(&manifest_path, e))
    })?;
    staged.commit(opts.force)?;
    // The manifest is an index of the folder: it is always updated.
    manifest_staged.commit(true)?;
    Ok(manifest)
}

//! DEC operators as sparse matrices (faer [`SparseColMat`], column-compressed, `usize` indices).
//!
//! | operator | shape | entries |
//! |---|---|---|
//! | [`d0`] | E×V | −1 at the edge's tail (lower index), +1 at its head |
//! | [`d1`] | F×E | ±1: +1 where the face traverses the edge tail→head |
//! | [`star0`] | V×V diagonal | vertex dual areas (the chosen [`MassKind`]) |
//! | [`star1`] | E×E diagonal | cotan weights $w_e = \tfrac12\sum \cot$ of the angles opposite `e` |
//! | [`star2`] | F×F diagonal | $1/A_f$ (0 on a dropped or clamped degenerate face: the pseudo-inverse) |
//! | [`laplacian`] | V×V | $L = d_0^\top \star_1 d_0$: $L_{ij} = -w_{ij}$, $L_{ii} = \sum_j w_{ij}$ |
//! | [`cotan_laplacian`] | V×V | the same L, bit for bit, straight from positions (one-off assembly) |
//! | [`gradient()`] | 3F×V | per-face gradient, rows `3f..3f+2` the x, y, z of face `f`; $G^\top AG = L$ |
//! | [`divergence`] | V×3F | weak divergence $-G^\top A$ ($DG = -L$) |
//! | [`curl`] | V×3F | weak curl $G^\top AJ$ of a face vector field ($CG = 0$ at interior vertices) |
//!
//! L is positive semidefinite and *weak* (integrated): $(Lu)_i \approx -A_i\,\Delta u(v_i)$. The
//! pointwise Laplace–Beltrami operator is $M^{-1}L$. libigl's `cotmatrix` returns $-L$.

pub(crate) mod assemble;
pub mod gradient;
mod laplacian;
mod mass;

pub use gradient::{
    curl, divergence, face_areas, face_gradient, face_normals, gradient, hat_gradients,
    transpose_mul,
};

pub(crate) use laplacian::cotan_laplacian_of_areas;
pub(crate) use laplacian::laplacian_mul_points;
pub use laplacian::{LaplacianPattern, cotan_laplacian, cotan_laplacian_of, laplacian};
pub use mass::{MassKind, galerkin_mass, mass_diagonal};
pub(crate) use mass::{mass_diagonal_of_positions, mass_shares_with};

use crate::error::{Error, Location, Result};
use crate::geometry::{FaceAreas, Measures};
use crate::topology::Topology;
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use rayon::prelude::*;

/// The sparse matrix type of hodge: faer's column-compressed matrix with `usize` indices.
pub type SparseMatrix = SparseColMat<usize, f64>;

/// Build a CSC matrix from per-column sorted `(row, value)` lists given as flat arrays (rows
/// sorted and unique in each column). Panics otherwise: callers build or validate them first.
pub(crate) fn csc_from_parts(
    nrows: usize,
    ncols: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
) -> SparseMatrix {
    let sym = SymbolicSparseColMat::new_checked(nrows, ncols, col_ptr, None, row_idx);
    SparseColMat::new(sym, values)
}

/// As [`csc_from_parts`] without faer's O(nnz) validation, for [`LaplacianPattern`] whose
/// structure is valid by construction (column pointers non-decreasing, rows strictly increasing
/// and in range in each column). Checked in debug builds.
pub(crate) fn csc_from_valid_pattern<I: faer::Index>(
    n: usize,
    col_ptr: Vec<I>,
    row_idx: Vec<I>,
    values: Vec<f64>,
) -> SparseColMat<I, f64> {
    debug_assert!(col_ptr.len() == n + 1 && col_ptr[n].zx() == row_idx.len());
    debug_assert!((0..n).all(|j| {
        let r = &row_idx[col_ptr[j].zx()..col_ptr[j + 1].zx()];
        r.windows(2).all(|w| w[0] < w[1]) && r.last().is_none_or(|&i| i.zx() < n)
    }));
    assert_eq!(values.len(), row_idx.len());
    // SAFETY: the pattern builder writes, for every column, its rows in strictly increasing
    // order, all below n, with col_ptr a prefix sum ending at row_idx.len() (see
    // LaplacianPattern::new); the debug assertions above check exactly this.
    let sym = unsafe { SymbolicSparseColMat::new_unchecked(n, n, col_ptr, None, row_idx) };
    SparseColMat::new(sym, values)
}

/// $y = A\,x$ for a **symmetric** sparse matrix `a` (n×n) applied to n points at once (the three
/// coordinate columns of `x`), e.g. $Lx$ for the positions $x$.
///
/// Because `a` is symmetric, row `i` is stored as column `i`, so every output is a gather over one
/// column: the outputs are computed in parallel, with no write conflicts and in a fixed order
/// (the result does not depend on the number of threads).
///
/// # Panics
/// If `a` is not square of size `x.len()`. Symmetry is the caller's promise and is not checked;
/// for a non-symmetric matrix the result is $A^\top x$.
pub fn symmetric_mul_points(a: &SparseMatrix, x: &[glam::DVec3]) -> Vec<glam::DVec3> {
    assert_eq!(a.nrows(), x.len(), "matrix size");
    assert_eq!(a.ncols(), x.len(), "matrix size");
    let (sym, val) = a.parts();
    let col_ptr = sym.col_ptr();
    let row_idx = sym.row_idx();
    (0..x.len())
        .into_par_iter()
        .with_min_len(4096)
        .map(|j| {
            let mut acc = glam::DVec3::ZERO;
            for p in col_ptr[j]..col_ptr[j + 1] {
                acc += val[p] * x[row_idx[p]];
            }
            acc
        })
        .collect()
}

/// A diagonal matrix with the given diagonal.
pub fn diagonal(values: &[f64]) -> SparseMatrix {
    let n = values.len();
    csc_from_parts(n, n, (0..=n).collect(), (0..n).collect(), values.to_vec())
}

/// The exterior derivative on 0-forms, d0 (E×V): row `e` has −1 at `edges[e][0]` (tail, the
/// lower index) and +1 at `edges[e][1]` (head). An edge with equal ends (from a face with a
/// repeated index) gives an empty row.
pub fn d0(topo: &Topology) -> SparseMatrix {
    let (nv, ne) = (topo.n_vertices(), topo.n_edges());
    // Column-compressed d0ᵀ (V×E) is d0 row-compressed: column e holds tail, head.
    let mut col_ptr = Vec::with_capacity(ne + 1);
    let mut rows = Vec::with_capacity(2 * ne);
    let mut vals = Vec::with_capacity(2 * ne);
    col_ptr.push(0);
    for &[a, b] in &topo.edges {
        if a != b {
            rows.extend([a as usize, b as usize]);
            vals.extend([-1.0, 1.0]);
        }
        col_ptr.push(rows.len());
    }
    let t = csc_from_parts(nv, ne, col_ptr, rows, vals);
    t.into_transpose().to_col_major().expect("allocation")
}

/// The exterior derivative on 1-forms, d1 (F×E): row `f` has `face_edge_signs[f][k]` at
/// `face_edges()[f][k]`. Satisfies $d_1 d_0 = 0$ exactly.
pub fn d1(topo: &Topology) -> SparseMatrix {
    let (ne, nf) = (topo.n_edges(), topo.n_faces());
    let mut col_ptr = Vec::with_capacity(nf + 1);
    let mut rows = Vec::with_capacity(3 * nf);
    let mut vals = Vec::with_capacity(3 * nf);
    col_ptr.push(0);
    for f in 0..nf {
        let mut ent: [(usize, f64); 3] = [0, 1, 2].map(|k| {
            (
                topo.face_edges()[f][k] as usize,
                topo.face_edge_signs[f][k] as f64,
            )
        });
        ent.sort_unstable_by_key(|e| e.0);
        // A face with a repeated vertex index can use one edge twice: merge.
        let start = rows.len();
        for (r, v) in ent {
            if rows.len() > start && *rows.last().unwrap() == r {
                *vals.last_mut().unwrap() += v;
            } else {
                rows.push(r);
                vals.push(v);
            }
        }
        col_ptr.push(rows.len());
    }
    let t = csc_from_parts(ne, nf, col_ptr, rows, vals);
    t.into_transpose().to_col_major().expect("allocation")
}

/// Cotan weights, the diagonal of ⋆1 (length E):
/// $w_e = \tfrac12(\cot\alpha_e + \cot\beta_e)$, one cotangent on a boundary edge, the sum over
/// all faces on a non-manifold edge.
///
/// The cotangents are `measures`' own (which may be intrinsic); [`crate::Surface::cotan_weights`]
/// recomputes them from the mesh instead (the same bits for [`Measures::new`]'s).
pub fn cotan_weights(topo: &Topology, measures: &Measures) -> Vec<f64> {
    cotan_weights_of_table(topo, &measures.cotangents)
}

/// [`cotan_weights`] from a table of the faces' cotangents (F rows).
pub(crate) fn cotan_weights_of_table(topo: &Topology, cot: &[[f64; 3]]) -> Vec<f64> {
    // How many edges ahead the faces' rows are fetched: they miss the cache on large meshes,
    // the edges (sorted by vertex) reaching faces all over the table.
    const AHEAD: usize = 16;
    let ne = topo.n_edges();
    (0..ne)
        .into_par_iter()
        .with_min_len(4096)
        .map(|e| {
            if e + AHEAD < ne {
                for &h in topo.edge_half_edges(e + AHEAD) {
                    crate::memory::prefetch(&cot[(h / 3) as usize..]);
                }
            }
            cotan_weight(topo, e, |f| cot[f])
        })
        .collect()
}

/// [`cotan_weights`] with the faces' cotangents recomputed from `mesh`
/// ([`FaceAreas::cotangent_table`], held while the weights are made): the same bits as
/// [`cotan_weights`] of [`Measures::new`]`(mesh, areas.policy)`.
pub(crate) fn cotan_weights_of_positions(
    mesh: &crate::mesh::TriMesh,
    topo: &Topology,
    areas: &FaceAreas,
) -> Vec<f64> {
    cotan_weights_of_table(topo, &areas.cotangent_table(mesh))
}

/// The cotan weight of edge `e` from its faces' cotangents (`cot(f)`, the three of face `f`):
/// half the sum over its half-edges, in their order (the one kernel of [`cotan_weights`]).
#[inline(always)]
pub(crate) fn cotan_weight(topo: &Topology, e: usize, cot: impl Fn(usize) -> [f64; 3]) -> f64 {
    0.5 * topo
        .edge_half_edges(e)
        .iter()
        .map(|&h| cot((h / 3) as usize)[(h % 3) as usize])
        .sum::<f64>()
}

/// ⋆0 (V×V diagonal): the vertex dual areas of the chosen [`MassKind`].
pub fn star0(mesh: &crate::mesh::TriMesh, measures: &Measures, kind: MassKind) -> SparseMatrix {
    diagonal(&mass_diagonal(mesh, measures, kind))
}

/// ⋆1 (E×E diagonal): the cotan weights of [`cotan_weights`].
pub fn star1(topo: &Topology, measures: &Measures) -> SparseMatrix {
    diagonal(&cotan_weights(topo, measures))
}

/// The diagonal of ⋆2 (length F): $1/A_f$ on every face that is not degenerate.
///
/// On a degenerate face that the policy kept going ([`DegeneratePolicy::Drop`]: a dropped face,
/// absent from every quantity; [`DegeneratePolicy::Clamp`]: its area is zero or at rounding
/// level) the entry is **0**: ⋆2 is then the pseudo-inverse of the diagonal of face areas, as
/// ⋆0⁻¹ is 0 at an unreferenced vertex, and the inverse ⋆2⁻¹ is 0 there as well (the
/// pseudo-inverse again; invert with `skip` = [`FaceAreas::is_degenerate`] in
/// [`try_invert_diagonal`]). A dropped face thus contributes nothing through ⋆2, and no entry
/// is ever infinite. Every other entry is finite: [`Measures::new`] refuses areas outside f64's
/// normal range.
///
/// # Errors
/// [`Error::InvalidMesh`] naming the first non-degenerate face of zero (or non-finite) area,
/// which only `measures` not made by [`Measures::new`] can hold.
///
/// [`DegeneratePolicy::Drop`]: crate::geometry::DegeneratePolicy::Drop
/// [`DegeneratePolicy::Clamp`]: crate::geometry::DegeneratePolicy::Clamp
pub fn star2_diagonal(measures: &FaceAreas) -> Result<Vec<f64>> {
    let mut degenerate = measures.degenerate_faces.iter().peekable();
    measures
        .double_areas
        .iter()
        .enumerate()
        .map(|(f, &a2)| {
            if degenerate.next_if(|&&d| d as usize == f).is_some() {
                Ok(0.0)
            } else if a2 > 0.0 && (2.0 / a2).is_finite() {
                Ok(2.0 / a2)
            } else {
                Err(Error::invalid(
                    Location::Face(f),
                    format!("⋆2 needs a face of non-zero area (2A = {a2:e}, not degenerate)"),
                ))
            }
        })
        .collect()
}

/// ⋆2 (F×F diagonal): $1/A_f$, 0 on degenerate faces (see [`star2_diagonal`]).
///
/// # Errors
/// As [`star2_diagonal`].
pub fn star2(measures: &FaceAreas) -> Result<SparseMatrix> {
    Ok(diagonal(&star2_diagonal(measures)?))
}

/// An entry of a diagonal that has no inverse (zero or non-finite), found by
/// [`try_invert_diagonal`].
#[derive(Debug, Clone, PartialEq)]
pub struct NonInvertible {
    /// The element kind the diagonal is indexed by (`"vertex"`, `"edge"`, `"face"`).
    pub what: String,
    /// The first such entry.
    pub index: usize,
    /// Its value.
    pub value: f64,
}

impl std::fmt::Display for NonInvertible {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {} has diagonal entry {}, which has no inverse",
            self.what, self.index, self.value
        )
    }
}

impl From<NonInvertible> for Error {
    fn from(e: NonInvertible) -> Error {
        Error::Numerical {
            operation: "inverse Hodge star".into(),
            message: e.to_string(),
        }
    }
}

/// Elementwise inverse of a diagonal, or the first entry that has none. `what` names the
/// element kind (`"vertex"`, `"edge"`, `"face"`); entries listed in `skip` (e.g. unreferenced
/// vertices) map to 0, the pseudo-inverse.
///
/// # Errors
/// [`NonInvertible`] naming the first zero (or non-finite) entry not in `skip`.
pub fn try_invert_diagonal(
    d: &[f64],
    what: &str,
    skip: impl Fn(usize) -> bool,
) -> std::result::Result<Vec<f64>, NonInvertible> {
    d.iter()
        .enumerate()
        .map(|(i, &x)| {
            if skip(i) {
                Ok(0.0)
            } else if x != 0.0 && x.is_finite() {
                Ok(1.0 / x)
            } else {
                Err(NonInvertible {
                    what: what.into(),
                    index: i,
                    value: x,
                })
            }
        })
        .collect()
}

/// Elementwise inverse of a diagonal, refusing zeros: [`try_invert_diagonal`] with hodge's
/// error.
///
/// # Errors
/// [`Error::Numerical`] naming the first zero (or non-finite) entry not in `skip`.
pub fn invert_diagonal(d: &[f64], what: &str, skip: impl Fn(usize) -> bool) -> Result<Vec<f64>> {
    Ok(try_invert_diagonal(d, what, skip)?)
}

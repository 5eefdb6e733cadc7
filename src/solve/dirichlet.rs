//! Fixed values (Dirichlet conditions) by elimination, and the checks of a user's own
//! Laplacian.
//!
//! For a symmetric matrix $A$ (V×V: $M + tL$, or $L$) and a set $B$ of fixed vertices with
//! values $u_B$, the free unknowns $I$ solve
//! $$A_{II}\,u_I = b_I - A_{IB}\,u_B ,$$
//! where $b$ is the (weak) right-hand side. [`Elimination`] holds the pattern of $A_{II}$ (made
//! once per fixed set, so that its symbolic analysis is made once and reused when the values
//! of $A$ or $u_B$ change), the map from its entries to $A$'s stored entries and the coupling
//! entries $A_{IB}$.

use crate::error::{Error, Result};
use crate::operators::SparseMatrix;
use faer::sparse::SymbolicSparseColMatRef;
use faer::{Mat, MatRef};

/// The relative tolerance of the symmetry check of a user's Laplacian:
/// $|L_{ij} - L_{ji}| \le 10^{-10}\max_{kl}|L_{kl}|$ for every stored entry (a matrix written by
/// `hodge export` and read back is symmetric exactly).
pub const SYMMETRY_TOLERANCE: f64 = 1e-10;

const NONE: usize = usize::MAX;

/// Check a user's Laplacian `l` (V×V, both triangles stored) and diagonal mass (length V):
/// square, sizes agree, every stored value finite, symmetric to [`SYMMETRY_TOLERANCE`] relative
/// to the largest entry, mass finite and positive, except at *inactive* vertices (mass 0 and
/// an all-zero row in L, such as an unreferenced vertex of a mesh), which the solvers hold at
/// $u = 0$. Returns whether each vertex is inactive.
///
/// # Errors
/// [`Error::InvalidArgument`] naming the failing entry (row and column) or vertex.
pub fn check_operator(l: &SparseMatrix, mass: &[f64]) -> Result<Vec<bool>> {
    let n = l.nrows();
    if l.ncols() != n {
        return Err(Error::arg(
            "laplacian",
            format!("must be square, got {}×{}", n, l.ncols()),
        ));
    }
    if mass.len() != n {
        return Err(Error::arg(
            "mass",
            format!("has length {}, the Laplacian is {n}×{n}", mass.len()),
        ));
    }
    let (cp, ri, v) = (l.symbolic().col_ptr(), l.symbolic().row_idx(), l.val());
    let mut scale = 0.0f64;
    let mut empty_row = vec![true; n];
    for j in 0..n {
        for p in cp[j]..cp[j + 1] {
            let x = v[p];
            if !x.is_finite() {
                return Err(Error::arg(
                    "laplacian",
                    format!("entry ({}, {j}) is {x}", ri[p]),
                ));
            }
            scale = scale.max(x.abs());
            if x != 0.0 {
                empty_row[ri[p]] = false;
            }
        }
    }
    // Lᵀ in compressed columns: column j of it holds row j of L.
    let lt = l
        .as_ref()
        .transpose()
        .to_col_major()
        .map_err(|e| Error::Numerical {
            operation: "symmetry check".into(),
            message: format!("{e:?}"),
        })?;
    let (tp, ti, tv) = (lt.symbolic().col_ptr(), lt.symbolic().row_idx(), lt.val());
    let tol = SYMMETRY_TOLERANCE * scale;
    let mut a: Vec<(usize, f64)> = Vec::new();
    let mut b: Vec<(usize, f64)> = Vec::new();
    for j in 0..n {
        a.clear();
        b.clear();
        a.extend((cp[j]..cp[j + 1]).map(|p| (ri[p], v[p])));
        b.extend((tp[j]..tp[j + 1]).map(|p| (ti[p], tv[p])));
        a.sort_unstable_by_key(|e| e.0);
        b.sort_unstable_by_key(|e| e.0);
        // Merge: entry (i, j) of L against entry (j, i) (0 where not stored).
        let (mut x, mut y) = (0, 0);
        while x < a.len() || y < b.len() {
            let ia = a.get(x).map_or(NONE, |e| e.0);
            let ib = b.get(y).map_or(NONE, |e| e.0);
            let i = ia.min(ib);
            let lij = if ia == i { a[x].1 } else { 0.0 };
            let lji = if ib == i { b[y].1 } else { 0.0 };
            if (lij - lji).abs() > tol {
                return Err(Error::arg(
                    "laplacian",
                    format!(
                        "is not symmetric: entry ({i}, {j}) is {lij:e} but ({j}, {i}) is {lji:e} (tolerance {SYMMETRY_TOLERANCE:e} × max |L| = {tol:e})"
                    ),
                ));
            }
            x += usize::from(ia == i);
            y += usize::from(ib == i);
        }
    }
    let mut inactive = vec![false; n];
    for (i, &m) in mass.iter().enumerate() {
        if m == 0.0 && empty_row[i] {
            inactive[i] = true;
        } else if !(m > 0.0 && m.is_finite()) {
            return Err(Error::arg(
                "mass",
                format!(
                    "vertex {i} has mass {m}; the solvers need a positive finite mass (0 only at a vertex whose row of L is zero)"
                ),
            ));
        }
    }
    Ok(inactive)
}

/// Check a set of fixed vertices among `n`: in range, no repeats, at least one vertex left
/// free. Returns the position of each vertex in `fixed` (`usize::MAX` for a free vertex).
///
/// # Errors
/// [`Error::InvalidArgument`] (argument `fixed`) naming the position and the index.
pub fn check_fixed(n: usize, fixed: &[usize]) -> Result<Vec<usize>> {
    let mut at = vec![NONE; n];
    for (k, &v) in fixed.iter().enumerate() {
        if v >= n {
            return Err(Error::arg(
                "fixed",
                format!("index {k} is vertex {v}, out of range (there are {n} vertices)"),
            ));
        }
        if at[v] != NONE {
            return Err(Error::arg(
                "fixed",
                format!("vertex {v} is repeated (at positions {} and {k})", at[v]),
            ));
        }
        at[v] = k;
    }
    if fixed.len() == n {
        return Err(Error::arg(
            "fixed",
            format!("all {n} vertices are fixed: nothing is left to solve for"),
        ));
    }
    Ok(at)
}

/// Check fixed values: one row per fixed vertex, `k` columns, finite.
///
/// # Errors
/// [`Error::InvalidArgument`] naming the entry and its vertex.
pub(crate) fn check_values(fixed: &[usize], values: MatRef<'_, f64>, k: usize) -> Result<()> {
    if values.nrows() != fixed.len() || values.ncols() != k {
        return Err(Error::arg(
            "values",
            format!(
                "is {}×{}, expected {}×{k} (one row per fixed vertex, one column per right-hand side)",
                values.nrows(),
                values.ncols(),
                fixed.len()
            ),
        ));
    }
    for j in 0..k {
        for (r, &v) in fixed.iter().enumerate() {
            let x = values[(r, j)];
            if !x.is_finite() {
                return Err(Error::arg(
                    "values",
                    format!("entry ({r}, {j}) (vertex {v}) is {x}"),
                ));
            }
        }
    }
    Ok(())
}

/// The elimination of a fixed vertex set from a symmetric matrix $A$ with sorted rows and every
/// diagonal entry stored (see the module documentation).
#[derive(Debug, Clone)]
pub(crate) struct Elimination {
    /// The fixed vertices, in the caller's order (the rows of the values).
    fixed: Vec<usize>,
    /// The free vertices, increasing; reduced index `r` is vertex `free[r]`.
    free: Vec<usize>,
    /// $A_{II}$ with values as last gathered.
    reduced: SparseMatrix,
    /// For each stored entry of `reduced`, the stored entry of $A$ it comes from.
    src: Vec<usize>,
    /// $A_{IB}$: (reduced row, position in `fixed`, stored entry of $A$).
    coupling: Vec<(usize, usize, usize)>,
}

impl Elimination {
    /// The elimination of `fixed` (checked by [`check_fixed`]) from the pattern `a`.
    pub(crate) fn new(
        a: SymbolicSparseColMatRef<'_, usize>,
        fixed: &[usize],
        at: &[usize],
    ) -> Elimination {
        let n = a.ncols();
        let mut slot = vec![NONE; n];
        let mut free = Vec::with_capacity(n - fixed.len());
        for v in 0..n {
            if at[v] == NONE {
                slot[v] = free.len();
                free.push(v);
            }
        }
        let (cp, ri) = (a.col_ptr(), a.row_idx());
        let mut col_ptr = Vec::with_capacity(free.len() + 1);
        let mut row_idx = Vec::new();
        let mut src = Vec::new();
        let mut coupling = Vec::new();
        col_ptr.push(0);
        for &j in &free {
            for (p, &i) in (cp[j]..cp[j + 1]).zip(&ri[cp[j]..cp[j + 1]]) {
                if slot[i] != NONE {
                    row_idx.push(slot[i]);
                    src.push(p);
                }
            }
            col_ptr.push(row_idx.len());
        }
        // A_IB from the columns of the fixed vertices (A is symmetric).
        for (k, &j) in fixed.iter().enumerate() {
            for (p, &i) in (cp[j]..cp[j + 1]).zip(&ri[cp[j]..cp[j + 1]]) {
                if slot[i] != NONE {
                    coupling.push((slot[i], k, p));
                }
            }
        }
        let values = vec![0.0; row_idx.len()];
        let reduced =
            crate::operators::csc_from_valid_pattern(free.len(), col_ptr, row_idx, values);
        Elimination {
            fixed: fixed.to_vec(),
            free,
            reduced,
            src,
            coupling,
        }
    }

    /// The fixed vertices, in the caller's order.
    pub(crate) fn fixed(&self) -> &[usize] {
        &self.fixed
    }

    /// The vertex of reduced index `r`.
    pub(crate) fn vertex(&self, r: usize) -> usize {
        self.free[r]
    }

    /// Gather $A_{II}$ from $A$'s stored values.
    pub(crate) fn gather(&mut self, a_values: &[f64]) -> &SparseMatrix {
        for (v, &p) in self.reduced.val_mut().iter_mut().zip(&self.src) {
            *v = a_values[p];
        }
        &self.reduced
    }

    /// $b_I - A_{IB} u_B$ for every column of the full right-hand side `b` (V×k) and the fixed
    /// values `values` (|B|×k, checked).
    pub(crate) fn reduced_rhs(
        &self,
        b: MatRef<'_, f64>,
        a_values: &[f64],
        values: MatRef<'_, f64>,
    ) -> Mat<f64> {
        let mut r = Mat::from_fn(self.free.len(), b.ncols(), |i, j| b[(self.free[i], j)]);
        for j in 0..b.ncols() {
            for &(i, k, p) in &self.coupling {
                r[(i, j)] -= a_values[p] * values[(k, j)];
            }
        }
        r
    }

    /// The full solution (V×k) from the free part and the fixed values.
    pub(crate) fn scatter(
        &self,
        n: usize,
        x: MatRef<'_, f64>,
        values: MatRef<'_, f64>,
    ) -> Mat<f64> {
        let mut u = Mat::zeros(n, x.ncols());
        for j in 0..x.ncols() {
            for (r, &v) in self.free.iter().enumerate() {
                u[(v, j)] = x[(r, j)];
            }
            for (k, &v) in self.fixed.iter().enumerate() {
                u[(v, j)] = values[(k, j)];
            }
        }
        u
    }
}

/// A user's Laplacian on its own pattern plus every diagonal entry, rows sorted: the pattern
/// of $D + tL$, with the source of each entry.
#[derive(Debug, Clone)]
pub(crate) struct MatrixPattern {
    /// L as given (checked).
    pub(crate) l: SparseMatrix,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Stored entry of `l` for each entry of the pattern (`usize::MAX` for an added diagonal).
    l_src: Vec<usize>,
    /// The diagonal entry of each column.
    diag_pos: Vec<usize>,
}

impl MatrixPattern {
    pub(crate) fn new(l: &SparseMatrix) -> MatrixPattern {
        let n = l.ncols();
        let (cp, ri) = (l.symbolic().col_ptr(), l.symbolic().row_idx());
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::with_capacity(ri.len() + n);
        let mut l_src = Vec::with_capacity(ri.len() + n);
        let mut diag_pos = Vec::with_capacity(n);
        col_ptr.push(0);
        let mut col: Vec<(usize, usize)> = Vec::new();
        for j in 0..n {
            col.clear();
            col.extend((cp[j]..cp[j + 1]).map(|p| (ri[p], p)));
            if !col.iter().any(|e| e.0 == j) {
                col.push((j, NONE));
            }
            col.sort_unstable_by_key(|e| e.0);
            for &(i, p) in &col {
                if i == j {
                    diag_pos.push(row_idx.len());
                }
                row_idx.push(i);
                l_src.push(p);
            }
            col_ptr.push(row_idx.len());
        }
        MatrixPattern {
            l: l.clone(),
            col_ptr,
            row_idx,
            l_src,
            diag_pos,
        }
    }

    /// $\operatorname{diag}(d) + tL$ on this pattern.
    pub(crate) fn assemble(&self, diag: &[f64], t: f64) -> SparseMatrix {
        let mut m = crate::operators::csc_from_valid_pattern(
            self.diag_pos.len(),
            self.col_ptr.clone(),
            self.row_idx.clone(),
            vec![0.0; self.row_idx.len()],
        );
        self.refill(diag, t, &mut m);
        m
    }

    /// Refill a matrix from [`MatrixPattern::assemble`].
    pub(crate) fn refill(&self, diag: &[f64], t: f64, m: &mut SparseMatrix) {
        let lv = self.l.val();
        let vals = m.val_mut();
        for (v, &p) in vals.iter_mut().zip(&self.l_src) {
            *v = if p == NONE { 0.0 } else { t * lv[p] };
        }
        for (j, &q) in self.diag_pos.iter().enumerate() {
            vals[q] += diag[j];
        }
    }

    /// The connected components of L's graph (stored non-zero off-diagonal entries), one label
    /// per vertex, and their number.
    pub(crate) fn components(&self) -> (Vec<usize>, usize) {
        let n = self.diag_pos.len();
        let lv = self.l.val();
        let mut label = vec![NONE; n];
        let mut count = 0;
        let mut stack = Vec::new();
        for s in 0..n {
            if label[s] != NONE {
                continue;
            }
            label[s] = count;
            stack.push(s);
            while let Some(j) = stack.pop() {
                for q in self.col_ptr[j]..self.col_ptr[j + 1] {
                    let (i, p) = (self.row_idx[q], self.l_src[q]);
                    if p != NONE && lv[p] != 0.0 && label[i] == NONE {
                        label[i] = count;
                        stack.push(i);
                    }
                }
            }
            count += 1;
        }
        (label, count)
    }
}

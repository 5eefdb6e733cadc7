//! A sparse Cholesky factorisation $PAP^\top = LL^\top$ on faer's
//! `sparse::linalg::cholesky`, split into a symbolic analysis (ordering, elimination tree,
//! supernodes: once per sparsity pattern) and a numeric factorisation (once per set of values,
//! refilled in place, no reallocation).

use crate::error::{Error, Result};
use crate::operators::SparseMatrix;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::linalg::solvers::LltError;
use faer::perm::PermRef;
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::{Conj, MatMut, Par, Side};
use std::sync::Arc;

/// The fill-reducing ordering of the symbolic analysis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Ordering {
    /// Nested dissection by breadth-first level structures, computed by hodge from the pattern
    /// alone ([`super::nested_dissection`]): recursive bisection by a level of a search from a
    /// pseudo-peripheral vertex, separators last, leaves of at most 64 vertices by exact minimum
    /// degree; $O(|E| \log n)$, deterministic. The default: on the MCF matrix $M + \tau L$
    /// of spot subdivided, one thread, it beats [`Ordering::Amd`] on every phase (on-CPU ms,
    /// `examples/order_phases.rs`):
    ///
    /// | mesh | ordering | symbolic | numeric | solve (3 rhs) | factor values |
    /// |---|---|---|---|---|---|
    /// | 375k triangles | AMD | 160 | 248 | 52 | 14.9M |
    /// | | ND | 100 (ordering 52) | 184 | 44 | 13.1M |
    /// | 1.5M triangles | AMD | 756 | 1388 | 224 | 72.0M |
    /// | | ND | 480 (ordering 268) | 976 | 192 | 59.4M |
    ///
    /// The factorisation flops drop by 38% and 42%. At 94k triangles (47k vertices) ND still
    /// wins (symbolic 24 vs 36 ms, numeric 32 vs 44 ms) with 5% more factor values but 4% fewer
    /// flops; below that the two are within a few milliseconds. Timings taken on a shared
    /// 2-core machine, minimum of 3 runs (the 1.5M ordering varies 236–268 ms between runs).
    #[default]
    NestedDissection,
    /// faer's approximate minimum degree (AMD).
    Amd,
    /// The vertex order as given (for comparison; much more fill on most meshes).
    Identity,
}

/// Simplicial (column by column) or supernodal (dense blocks) numeric factorisation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FactorKind {
    /// Let faer decide from the flop count per factor entry (its default heuristic: supernodal
    /// when flops / nnz(L) exceeds 40). For cotan Laplacians of meshes above a few thousand
    /// vertices faer picks supernodal.
    #[default]
    Auto,
    /// Always simplicial.
    Simplicial,
    /// Always supernodal.
    Supernodal,
}

/// Parameters of [`SpdCholesky`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CholeskyOptions {
    /// Fill-reducing ordering.
    pub ordering: Ordering,
    /// Simplicial or supernodal.
    pub kind: FactorKind,
    /// Threads for the numeric factorisation and the solves: `1` is sequential, `0` uses
    /// rayon's global pool.
    pub threads: usize,
    /// A pivot $\ell_{jj}^2$ smaller than `singular_tolerance` times the (permuted) diagonal
    /// entry $a_{jj}$ is treated as zero: the matrix is refused as numerically singular.
    /// Every pivot of an SPD matrix satisfies $\ell_{jj}^2 / a_{jj} \ge
    /// \lambda_{\min}/\lambda_{\max} = 1/\kappa$, while a singular positive semidefinite matrix
    /// (such as L) leaves a rounding-level pivot, measured at $10^{-14}$ to $10^{-13}$ for the
    /// cotan L of meshes from 600 to 190k vertices (growing with the size, and sometimes
    /// negative, which faer reports as a non-positive pivot). The default `1e-11` leaves a margin
    /// above that and refuses SPD matrices only when a pivot shows a condition number above
    /// about $10^{11}$ (e.g. $M + tL$ with $t$ over $10^{5}$ on a million-vertex mesh of unit
    /// size); lower it for such systems.
    pub singular_tolerance: f64,
}

impl Default for CholeskyOptions {
    fn default() -> Self {
        CholeskyOptions {
            ordering: Ordering::NestedDissection,
            kind: FactorKind::Auto,
            threads: 0,
            singular_tolerance: 1e-11,
        }
    }
}

impl CholeskyOptions {
    fn par(&self) -> Par {
        match self.threads {
            1 => Par::Seq,
            0 => Par::rayon(0),
            n => Par::rayon(n),
        }
    }
}

/// The symbolic analysis of a symmetric sparsity pattern: the fill-reducing permutation and
/// the structure of the factor. Cheap to clone (shared); reuse it for every matrix with the
/// same pattern (e.g. every step of a flow).
#[derive(Debug, Clone)]
pub struct SymbolicAnalysis {
    inner: Arc<SymbolicCholesky<usize>>,
    col_ptr: Arc<Vec<usize>>,
    row_idx: Arc<Vec<usize>>,
    options: CholeskyOptions,
}

impl SymbolicAnalysis {
    /// Analyse the pattern of `matrix` (square; both triangles stored, only the lower one is
    /// read).
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] if the matrix is not square; [`Error::Numerical`] if faer runs
    /// out of memory or index range.
    pub fn new(matrix: &SparseMatrix, options: CholeskyOptions) -> Result<SymbolicAnalysis> {
        if matrix.nrows() != matrix.ncols() {
            return Err(Error::arg(
                "matrix",
                format!(
                    "a Cholesky factorisation needs a square matrix, got {}×{}",
                    matrix.nrows(),
                    matrix.ncols()
                ),
            ));
        }
        let threshold = match options.kind {
            FactorKind::Auto => SupernodalThreshold::AUTO,
            FactorKind::Simplicial => SupernodalThreshold::FORCE_SIMPLICIAL,
            FactorKind::Supernodal => SupernodalThreshold::FORCE_SUPERNODAL,
        };
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: threshold,
            ..Default::default()
        };
        let nd = match options.ordering {
            Ordering::NestedDissection => {
                let fwd = super::ordering::nested_dissection(matrix.symbolic());
                let mut inv = vec![0usize; fwd.len()];
                for (k, &i) in fwd.iter().enumerate() {
                    inv[i] = k;
                }
                Some((fwd, inv))
            }
            _ => None,
        };
        let ord = match (options.ordering, &nd) {
            (Ordering::Amd, _) => SymmetricOrdering::Amd,
            (Ordering::Identity, _) => SymmetricOrdering::Identity,
            (Ordering::NestedDissection, Some((fwd, inv))) => {
                SymmetricOrdering::Custom(PermRef::new_checked(fwd, inv, fwd.len()))
            }
            (Ordering::NestedDissection, None) => unreachable!(),
        };
        let inner = factorize_symbolic_cholesky(matrix.symbolic(), Side::Lower, ord, params)
            .map_err(|e| Error::Numerical {
                operation: "symbolic Cholesky analysis".into(),
                message: format!("{e:?}"),
            })?;
        Ok(SymbolicAnalysis {
            inner: Arc::new(inner),
            col_ptr: Arc::new(matrix.symbolic().col_ptr().to_vec()),
            row_idx: Arc::new(matrix.symbolic().row_idx().to_vec()),
            options,
        })
    }

    /// Matrix dimension.
    pub fn dim(&self) -> usize {
        self.inner.nrows()
    }

    /// Whether faer chose (or was told to use) the supernodal factorisation.
    pub fn is_supernodal(&self) -> bool {
        matches!(self.inner.raw(), SymbolicCholeskyRaw::Supernodal(_))
    }

    /// Number of stored values of the factor (entries of L, or of its supernodal blocks).
    pub fn factor_len(&self) -> usize {
        self.inner.len_val()
    }

    /// The options the analysis was made with.
    pub fn options(&self) -> CholeskyOptions {
        self.options
    }

    fn same_pattern(&self, m: &SparseMatrix) -> bool {
        m.nrows() == self.dim()
            && m.ncols() == self.dim()
            && m.symbolic().col_ptr() == self.col_ptr.as_slice()
            && m.symbolic().row_idx() == self.row_idx.as_slice()
    }

    /// The fill-reducing permutation: position `i` of the factor is original index `fwd[i]`.
    fn forward(&self, i: usize) -> usize {
        match self.inner.perm() {
            Some(p) => p.arrays().0[i],
            None => i,
        }
    }
}

/// A numeric sparse Cholesky factorisation $PAP^\top = LL^\top$ of a symmetric positive
/// definite matrix $A$, on a [`SymbolicAnalysis`]. [`SpdCholesky::refactor`] replaces the
/// values (same pattern) in place.
///
/// This is the general tool; for the matrices of this crate prefer the typed systems
/// [`super::ScreenedPoisson`] and [`super::Poisson`], which cannot be handed the singular L.
pub struct SpdCholesky {
    symbolic: SymbolicAnalysis,
    values: Vec<f64>,
    factor_stack: MemBuffer,
}

impl std::fmt::Debug for SpdCholesky {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpdCholesky")
            .field("symbolic", &self.symbolic)
            .field("factor_len", &self.values.len())
            .finish_non_exhaustive()
    }
}

impl SpdCholesky {
    /// Analyse and factor `matrix` (symmetric positive definite, both triangles stored).
    ///
    /// # Errors
    /// As [`SymbolicAnalysis::new`] and [`SpdCholesky::with_symbolic`].
    pub fn new(matrix: &SparseMatrix, options: CholeskyOptions) -> Result<SpdCholesky> {
        SpdCholesky::with_symbolic(SymbolicAnalysis::new(matrix, options)?, matrix)
    }

    /// Factor `matrix`, which must have the pattern `symbolic` was made from.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for another pattern; [`Error::NotPositiveDefinite`] naming the
    /// column (original index) whose pivot is not positive, or numerically zero (see
    /// [`CholeskyOptions::singular_tolerance`]); [`Error::Numerical`] on a non-finite entry.
    pub fn with_symbolic(symbolic: SymbolicAnalysis, matrix: &SparseMatrix) -> Result<SpdCholesky> {
        let par = symbolic.options.par();
        let req = symbolic
            .inner
            .factorize_numeric_llt_scratch::<f64>(par, Default::default());
        let factor_stack = MemBuffer::try_new(req).map_err(|_| Error::Numerical {
            operation: "Cholesky factorisation".into(),
            message: "out of memory for the workspace".into(),
        })?;
        let mut c = SpdCholesky {
            values: vec![0.0; symbolic.factor_len()],
            symbolic,
            factor_stack,
        };
        c.refactor(matrix)?;
        Ok(c)
    }

    /// Refactor with new values on the same pattern, reusing the symbolic analysis, the factor
    /// storage and the workspace.
    ///
    /// # Errors
    /// As [`SpdCholesky::with_symbolic`]. After an error the factorisation is unusable until a
    /// successful `refactor`.
    pub fn refactor(&mut self, matrix: &SparseMatrix) -> Result<()> {
        if !self.symbolic.same_pattern(matrix) {
            return Err(Error::arg(
                "matrix",
                "its sparsity pattern differs from the one the symbolic analysis was made for",
            ));
        }
        if let Some(p) = matrix.val().iter().position(|v| !v.is_finite()) {
            return Err(Error::Numerical {
                operation: "Cholesky factorisation".into(),
                message: format!(
                    "non-finite matrix entry {} (stored entry {p})",
                    matrix.val()[p]
                ),
            });
        }
        let par = self.symbolic.options.par();
        let sym = &self.symbolic.inner;
        let res = sym.factorize_numeric_llt::<f64>(
            &mut self.values,
            matrix.as_ref(),
            Side::Lower,
            LltRegularization::default(),
            par,
            MemStack::new(&mut self.factor_stack),
            Default::default(),
        );
        match res {
            Ok(_) => {}
            Err(LltError::NonPositivePivot { index }) => {
                // faer 0.24 reports the simplicial failure 1-based (k + 1) and the supernodal
                // one 0-based (supernode start + dense index).
                let index = if self.symbolic.is_supernodal() {
                    index
                } else {
                    index.saturating_sub(1)
                }
                .min(self.symbolic.dim() - 1);
                let col = self.symbolic.forward(index);
                return Err(Error::NotPositiveDefinite {
                    details: format!(
                        "faer reports a non-positive pivot at elimination step {index} (column/vertex {col} of the matrix, diagonal entry {:e})",
                        diag_entry(matrix, col)
                    ),
                });
            }
        }
        let (ratio, at) = self.min_pivot_ratio(matrix);
        if ratio < self.symbolic.options.singular_tolerance {
            let col = self.symbolic.forward(at);
            return Err(Error::NotPositiveDefinite {
                details: format!(
                    "numerically singular: pivot at elimination step {at} (column/vertex {col}) is {ratio:.3e} times its diagonal entry, below the tolerance {:e} (a singular matrix such as the Laplacian L itself? see CholeskyOptions::singular_tolerance)",
                    self.symbolic.options.singular_tolerance
                ),
            });
        }
        Ok(())
    }

    /// The smallest ratio $\ell_{jj}^2 / (PAP^\top)_{jj}$ over the pivots, and its elimination
    /// step.
    fn min_pivot_ratio(&self, matrix: &SparseMatrix) -> (f64, usize) {
        let mut best = (f64::INFINITY, 0);
        let mut visit = |j: usize, l: f64| {
            let a = diag_entry(matrix, self.symbolic.forward(j));
            let r = l * l / a;
            if r < best.0 {
                best = (r, j);
            }
        };
        match self.symbolic.inner.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                let cp = s.col_ptr();
                let ri = s.row_idx();
                for j in 0..s.nrows() {
                    if let Some(p) = (cp[j]..cp[j + 1]).find(|&p| ri[p] == j) {
                        visit(j, self.values[p]);
                    }
                }
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                let f = faer::sparse::linalg::cholesky::supernodal::SupernodalLltRef::new(
                    s,
                    &self.values,
                );
                for k in 0..s.n_supernodes() {
                    let node = f.supernode(k);
                    let start = node.start();
                    let v = node.val();
                    for i in 0..v.ncols() {
                        visit(start + i, v[(i, i)]);
                    }
                }
            }
        }
        best
    }

    /// The symbolic analysis (shareable with another factorisation of the same pattern).
    pub fn symbolic(&self) -> &SymbolicAnalysis {
        &self.symbolic
    }

    /// Solve $AX = B$ in place for all columns of `rhs` (n×k) at once.
    ///
    /// # Panics
    /// If `rhs` does not have [`SymbolicAnalysis::dim`] rows.
    pub fn solve_in_place(&self, rhs: MatMut<'_, f64>) {
        assert_eq!(
            rhs.nrows(),
            self.symbolic.dim(),
            "right-hand side has wrong length"
        );
        let par = self.symbolic.options.par();
        let req = self
            .symbolic
            .inner
            .solve_in_place_scratch::<f64>(rhs.ncols(), par);
        let mut buf = MemBuffer::new(req);
        LltRef::<usize, f64>::new(&self.symbolic.inner, &self.values).solve_in_place_with_conj(
            Conj::No,
            rhs,
            par,
            MemStack::new(&mut buf),
        );
    }
}

/// The diagonal entry $a_{jj}$ of a CSC matrix (0 if not stored).
fn diag_entry(m: &SparseMatrix, j: usize) -> f64 {
    let cp = m.symbolic().col_ptr();
    let ri = m.symbolic().row_idx();
    (cp[j]..cp[j + 1])
        .find(|&p| ri[p] == j)
        .map_or(0.0, |p| m.val()[p])
}

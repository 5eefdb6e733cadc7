//! A sparse Cholesky factorisation $PAP^\top = LL^\top$ on faer's
//! `sparse::linalg::cholesky`, split into a symbolic analysis (ordering, elimination tree,
//! supernodes: once per sparsity pattern) and a numeric factorisation (once per set of values,
//! refilled in place, no reallocation).

use super::symbolic::{self, NONE};
use crate::error::{Error, Result};
use crate::operators::SparseMatrix;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::linalg::solvers::LltError;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky, simplicial, supernodal,
};
use faer::sparse::linalg::{SupernodalThreshold, amd};
use faer::sparse::{FaerError, SparseColMatRef, SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::{Conj, Index, Mat, MatMut, Par, Side};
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
    /// | 375k triangles | AMD | 172 | 245 | 52 | 14.9M |
    /// | | ND | 92 (ordering 52) | 176 | 44 | 13.1M |
    /// | 1.5M triangles | AMD | 676 | 1372 | 220 | 72.0M |
    /// | | ND | 412 (ordering 248) | 944 | 196 | 59.4M |
    ///
    /// The factorisation flops drop by 38% and 42%. At 94k triangles (47k vertices) ND still
    /// wins (symbolic 20 vs 32 ms, numeric 32 vs 40 ms) with 5% more factor values but 4% fewer
    /// flops; below that the two are within a few milliseconds. Timings taken on a shared
    /// 2-core machine, minimum of 3–5 runs (the 1.5M ordering varies 236–268 ms between runs),
    /// with the 32-bit analysis of [`SymbolicAnalysis`] after the ordering.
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
///
/// After the ordering, the permuted triangle, the elimination tree and the column counts are
/// hodge's, with 32-bit indices (`solve::symbolic`: the column counts in
/// $O(\operatorname{nnz}(A)\,\alpha(n))$ instead of faer's $O(\operatorname{nnz}(L))$), and the
/// supernodal or simplicial structure is faer's, built from them. Matrices or factors too
/// large for 32-bit offsets (over $2^{31}$ entries) go through faer's own analysis with 64-bit
/// indices instead; both give the same factor.
#[derive(Debug, Clone)]
pub struct SymbolicAnalysis {
    inner: Arc<Analysis>,
    /// The analysed pattern, to refuse a matrix with another one.
    pattern: Arc<PatternCopy>,
    options: CholeskyOptions,
}

/// A copy of a compressed-column pattern, in 32 bits when its offsets fit (half the memory
/// of the 64-bit copy: 24 instead of 48 MB for the MCF matrix of a 750k-vertex mesh).
#[derive(Debug)]
enum PatternCopy {
    Narrow {
        col_ptr: Vec<u32>,
        row_idx: Vec<u32>,
    },
    Wide {
        col_ptr: Vec<usize>,
        row_idx: Vec<usize>,
    },
}

impl PatternCopy {
    fn new(a: SymbolicSparseColMatRef<'_, usize>) -> PatternCopy {
        let (cp, ri) = (a.col_ptr(), a.row_idx());
        // The same test as the choice of the 32-bit analysis (row_idx holds at least cp[n]).
        if symbolic::fits(a.ncols(), ri.len()) {
            PatternCopy::Narrow {
                col_ptr: cp.iter().map(|&x| x as u32).collect(),
                row_idx: ri.iter().map(|&x| x as u32).collect(),
            }
        } else {
            PatternCopy::Wide {
                col_ptr: cp.to_vec(),
                row_idx: ri.to_vec(),
            }
        }
    }

    fn dim(&self) -> usize {
        match self {
            PatternCopy::Narrow { col_ptr, .. } => col_ptr.len() - 1,
            PatternCopy::Wide { col_ptr, .. } => col_ptr.len() - 1,
        }
    }

    /// Whether `a` has exactly this pattern (same offsets, same rows in the same order).
    fn matches(&self, a: SymbolicSparseColMatRef<'_, usize>) -> bool {
        fn same<T: Copy + Into<u64>>(x: &[usize], y: &[T]) -> bool {
            x.len() == y.len() && x.iter().zip(y).all(|(&u, &v)| u as u64 == v.into())
        }
        match self {
            PatternCopy::Narrow { col_ptr, row_idx } => {
                same(a.col_ptr(), col_ptr) && same(a.row_idx(), row_idx)
            }
            PatternCopy::Wide { col_ptr, row_idx } => {
                a.col_ptr() == col_ptr.as_slice() && a.row_idx() == row_idx.as_slice()
            }
        }
    }
}

/// faer's symbolic factor of one kind or the other, with 32-bit indices.
#[derive(Debug)]
enum Factor32 {
    Simplicial(simplicial::SymbolicSimplicialCholesky<u32>),
    Supernodal(supernodal::SymbolicSupernodalCholesky<u32>),
}

#[derive(Debug)]
enum Analysis {
    /// 32-bit: the numeric factorisation gathers $PAP^\top$'s values into `pattern` (the
    /// triangle faer's factorisation reads: lower for supernodal, upper for simplicial) from
    /// the stored entries `src` of $A$.
    Narrow {
        factor: Factor32,
        /// Position `k` of the factor is original index `fwd[k]`; `inv` is the inverse.
        fwd: Vec<usize>,
        inv: Vec<usize>,
        pattern: SymbolicSparseColMat<u32>,
        src: Vec<u32>,
    },
    /// faer's own analysis (it permutes $A$ at every numeric factorisation).
    Wide(SymbolicCholesky<usize>),
}

/// The error of a failed symbolic step in faer.
fn faer_error(e: FaerError) -> Error {
    Error::Numerical {
        operation: "symbolic Cholesky analysis".into(),
        message: format!("{e:?}"),
    }
}

/// A workspace of `req`, or an out-of-memory error for `operation`.
fn workspace(req: StackReq, operation: &str) -> Result<MemBuffer> {
    MemBuffer::try_new(req).map_err(|_| Error::Numerical {
        operation: operation.into(),
        message: "out of memory for the workspace".into(),
    })
}

/// The fill-reducing permutation `(fwd, inv)` of the symmetric pattern `a`.
fn order(
    a: SymbolicSparseColMatRef<'_, usize>,
    ordering: Ordering,
) -> Result<(Vec<usize>, Vec<usize>)> {
    let n = a.nrows();
    let inverse = |fwd: &[usize]| {
        let mut inv = vec![0usize; n];
        for (k, &i) in fwd.iter().enumerate() {
            inv[i] = k;
        }
        inv
    };
    Ok(match ordering {
        Ordering::NestedDissection => {
            let fwd = super::ordering::nested_dissection(a);
            let inv = inverse(&fwd);
            (fwd, inv)
        }
        Ordering::Amd => {
            let (mut fwd, mut inv) = (vec![0usize; n], vec![0usize; n]);
            let mut buf = workspace(
                amd::order_maybe_unsorted_scratch::<usize>(n, a.compute_nnz()),
                "AMD ordering",
            )?;
            amd::order_maybe_unsorted(
                &mut fwd,
                &mut inv,
                a,
                amd::Control::default(),
                MemStack::new(&mut buf),
            )
            .map_err(faer_error)?;
            (fwd, inv)
        }
        Ordering::Identity => ((0..n).collect(), (0..n).collect()),
    })
}

/// The permutation `(fwd, inv)`.
type Permutation = (Vec<usize>, Vec<usize>);

/// The 32-bit analysis after the ordering, or the permutation back if the factor needs 64-bit
/// offsets.
fn analyse_narrow(
    a: SymbolicSparseColMatRef<'_, usize>,
    (fwd, inv): Permutation,
    threshold: SupernodalThreshold,
) -> Result<std::result::Result<Analysis, Permutation>> {
    let n = a.nrows();
    let inv32: Vec<u32> = inv.iter().map(|&i| i as u32).collect();
    let lower = symbolic::permuted_lower(a, &inv32);
    drop(inv32);
    let upper = symbolic::transpose(&lower, false);
    let parent = symbolic::elimination_tree(&upper.col_ptr, &upper.row_idx);
    let post = symbolic::postorder(&parent);
    let counts = symbolic::column_counts(&lower.col_ptr, &lower.row_idx, &parent, &post);
    drop(post);

    // faer's rule in `factorize_symbolic_cholesky` after a given permutation: supernodal when
    // the flops per factor entry exceed 40 × the threshold.
    let (l_nnz, flops) = counts.iter().fold((0.0f64, 0.0f64), |(l, f), &c| {
        let c = f64::from(c);
        (l + c, f + c + c * (c + 1.0) / 2.0)
    });
    let use_supernodal = flops / l_nnz > threshold.0 * 40.0;

    debug_assert!(
        parent
            .iter()
            .enumerate()
            .all(|(j, &p)| p == NONE || (j < p as usize && (p as usize) < n))
    );
    let etree: Vec<i32> = parent
        .iter()
        .map(|&p| if p == NONE { -1 } else { p as i32 })
        .collect();
    drop(parent);
    // SAFETY: `elimination_tree` only sets parent[i] = k for some i < k < n and leaves roots
    // at NONE (-1 here), the invariant faer's symbolic routines rely on.
    let etree = unsafe { simplicial::EliminationTreeRef::<u32>::from_inner(&etree) };
    let upper_ref =
        SymbolicSparseColMatRef::new_unsorted_checked(n, n, &upper.col_ptr, None, &upper.row_idx);
    let built = if use_supernodal {
        let mut buf = workspace(
            supernodal::factorize_supernodal_symbolic_cholesky_scratch::<u32>(n),
            "symbolic Cholesky analysis",
        )?;
        supernodal::factorize_supernodal_symbolic_cholesky(
            upper_ref,
            etree,
            &counts,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .map(Factor32::Supernodal)
    } else {
        let mut buf = workspace(
            simplicial::factorize_simplicial_symbolic_cholesky_scratch::<u32>(n),
            "symbolic Cholesky analysis",
        )?;
        simplicial::factorize_simplicial_symbolic_cholesky(
            upper_ref,
            etree,
            &counts,
            MemStack::new(&mut buf),
        )
        .map(Factor32::Simplicial)
    };
    let factor = match built {
        Ok(f) => f,
        Err(FaerError::IndexOverflow) => return Ok(Err((fwd, inv))),
        Err(e) => return Err(faer_error(e)),
    };
    let triangle = match factor {
        Factor32::Supernodal(_) => lower,
        // The simplicial factorisation reads the upper triangle, with the value map: a second
        // transpose, so that the first (for the tree) skips the map the supernodal path drops;
        // simplicial is chosen for small matrices, where the extra pass is cheap.
        Factor32::Simplicial(_) => symbolic::transpose(&lower, true),
    };
    let pattern =
        SymbolicSparseColMat::new_unsorted_checked(n, n, triangle.col_ptr, None, triangle.row_idx);
    Ok(Ok(Analysis::Narrow {
        factor,
        fwd,
        inv,
        pattern,
        src: triangle.src,
    }))
}

/// faer's analysis with 64-bit indices after the ordering.
fn analyse_wide(
    a: SymbolicSparseColMatRef<'_, usize>,
    fwd: &[usize],
    inv: &[usize],
    threshold: SupernodalThreshold,
) -> Result<Analysis> {
    let params = CholeskySymbolicParams {
        supernodal_flop_ratio_threshold: threshold,
        ..Default::default()
    };
    let perm = PermRef::new_checked(fwd, inv, fwd.len());
    factorize_symbolic_cholesky(a, Side::Lower, SymmetricOrdering::Custom(perm), params)
        .map(Analysis::Wide)
        .map_err(faer_error)
}

impl SymbolicAnalysis {
    /// Analyse the pattern of `matrix` (square; both triangles stored, only the lower one is
    /// read).
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] if the matrix is not square; [`Error::Numerical`] if faer runs
    /// out of memory or index range.
    pub fn new(matrix: &SparseMatrix, options: CholeskyOptions) -> Result<SymbolicAnalysis> {
        SymbolicAnalysis::analyse(matrix, options, false)
    }

    /// [`SymbolicAnalysis::new`], through faer's 64-bit analysis if `wide` (for tests).
    fn analyse(
        matrix: &SparseMatrix,
        options: CholeskyOptions,
        wide: bool,
    ) -> Result<SymbolicAnalysis> {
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
        let a = matrix.symbolic();
        let threshold = match options.kind {
            FactorKind::Auto => SupernodalThreshold::AUTO,
            FactorKind::Simplicial => SupernodalThreshold::FORCE_SIMPLICIAL,
            FactorKind::Supernodal => SupernodalThreshold::FORCE_SUPERNODAL,
        };
        let mut perm = order(a, options.ordering)?;
        let narrow = !wide && symbolic::fits(a.nrows(), a.row_idx().len());
        if narrow {
            match analyse_narrow(a, perm, threshold)? {
                Ok(an) => return Ok(SymbolicAnalysis::from_parts(a, an, options)),
                // The factor needs 64-bit offsets.
                Err(back) => perm = back,
            }
        }
        let inner = analyse_wide(a, &perm.0, &perm.1, threshold)?;
        Ok(SymbolicAnalysis::from_parts(a, inner, options))
    }

    fn from_parts(
        a: SymbolicSparseColMatRef<'_, usize>,
        inner: Analysis,
        options: CholeskyOptions,
    ) -> SymbolicAnalysis {
        SymbolicAnalysis {
            inner: Arc::new(inner),
            pattern: Arc::new(PatternCopy::new(a)),
            options,
        }
    }

    /// Matrix dimension.
    pub fn dim(&self) -> usize {
        self.pattern.dim()
    }

    /// Whether faer chose (or was told to use) the supernodal factorisation.
    pub fn is_supernodal(&self) -> bool {
        match &*self.inner {
            Analysis::Narrow { factor, .. } => matches!(factor, Factor32::Supernodal(_)),
            Analysis::Wide(s) => matches!(s.raw(), SymbolicCholeskyRaw::Supernodal(_)),
        }
    }

    /// Number of stored values of the factor (entries of L, or of its supernodal blocks).
    pub fn factor_len(&self) -> usize {
        match &*self.inner {
            Analysis::Narrow {
                factor: Factor32::Simplicial(s),
                ..
            } => s.len_val(),
            Analysis::Narrow {
                factor: Factor32::Supernodal(s),
                ..
            } => s.len_val(),
            Analysis::Wide(s) => s.len_val(),
        }
    }

    /// Whether `other` is this very analysis (a clone of it, sharing its storage), not merely
    /// an equal one.
    pub fn shares_analysis_with(&self, other: &SymbolicAnalysis) -> bool {
        Arc::ptr_eq(&self.inner, &other.inner)
    }

    /// The options the analysis was made with.
    pub fn options(&self) -> CholeskyOptions {
        self.options
    }

    fn same_pattern(&self, m: &SparseMatrix) -> bool {
        m.nrows() == self.dim() && m.ncols() == self.dim() && self.pattern.matches(m.symbolic())
    }

    /// The fill-reducing permutation: position `i` of the factor is original index `fwd[i]`.
    fn forward(&self, i: usize) -> usize {
        match &*self.inner {
            Analysis::Narrow { fwd, .. } => fwd[i],
            Analysis::Wide(s) => s.perm().map_or(i, |p| p.arrays().0[i]),
        }
    }
}

/// A failed factorisation, with the column (original index: for a vertex–vertex matrix, the
/// vertex) whose pivot was non-positive or numerically zero when that is known, so that a
/// caller that knows the mesh can say which elements caused it.
#[derive(Debug)]
pub(crate) struct Failure {
    /// The column of the failed pivot.
    pub(crate) column: Option<usize>,
    /// The error, as the public functions return it.
    pub(crate) error: Error,
}

impl From<Error> for Failure {
    fn from(error: Error) -> Failure {
        Failure {
            column: None,
            error,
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
    /// The values of $PAP^\top$ on the 32-bit analysis' triangle, gathered per factorisation
    /// (empty for the 64-bit one).
    permuted: Vec<f64>,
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

/// Calls `visit(step, l_jj)` for every pivot of a simplicial factor.
fn simplicial_pivots<I: Index>(
    s: &simplicial::SymbolicSimplicialCholesky<I>,
    values: &[f64],
    visit: &mut impl FnMut(usize, f64),
) {
    let cp = s.col_ptr();
    let ri = s.row_idx();
    for j in 0..s.nrows() {
        if let Some(p) = (cp[j].zx()..cp[j + 1].zx()).find(|&p| ri[p].zx() == j) {
            visit(j, values[p]);
        }
    }
}

/// Calls `visit(step, l_jj)` for every pivot of a supernodal factor.
fn supernodal_pivots<I: Index>(
    s: &supernodal::SymbolicSupernodalCholesky<I>,
    values: &[f64],
    visit: &mut impl FnMut(usize, f64),
) {
    let f = supernodal::SupernodalLltRef::new(s, values);
    for k in 0..s.n_supernodes() {
        let node = f.supernode(k);
        let start = node.start();
        let v = node.val();
        for i in 0..v.ncols() {
            visit(start + i, v[(i, i)]);
        }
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

    /// As [`SpdCholesky::new`], with the column of a failed pivot (see [`Failure`]).
    pub(crate) fn new_at(
        matrix: &SparseMatrix,
        options: CholeskyOptions,
    ) -> std::result::Result<SpdCholesky, Failure> {
        SpdCholesky::with_symbolic_at(SymbolicAnalysis::new(matrix, options)?, matrix)
    }

    /// Factor `matrix`, which must have the pattern `symbolic` was made from.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for another pattern; [`Error::NotPositiveDefinite`] naming the
    /// column (original index) whose pivot is not positive, or numerically zero (see
    /// [`CholeskyOptions::singular_tolerance`]); [`Error::Numerical`] on a non-finite entry.
    pub fn with_symbolic(symbolic: SymbolicAnalysis, matrix: &SparseMatrix) -> Result<SpdCholesky> {
        SpdCholesky::with_symbolic_at(symbolic, matrix).map_err(|f| f.error)
    }

    /// As [`SpdCholesky::with_symbolic`], with the column of a failed pivot (see [`Failure`]).
    pub(crate) fn with_symbolic_at(
        symbolic: SymbolicAnalysis,
        matrix: &SparseMatrix,
    ) -> std::result::Result<SpdCholesky, Failure> {
        let par = symbolic.options.par();
        let (req, permuted) = match &*symbolic.inner {
            Analysis::Narrow { factor, src, .. } => (
                match factor {
                    Factor32::Simplicial(_) => {
                        simplicial::factorize_simplicial_numeric_llt_scratch::<u32, f64>(
                            symbolic.dim(),
                        )
                    }
                    Factor32::Supernodal(s) => {
                        supernodal::factorize_supernodal_numeric_llt_scratch::<u32, f64>(
                            s,
                            par,
                            Default::default(),
                        )
                    }
                },
                src.len(),
            ),
            Analysis::Wide(s) => (
                s.factorize_numeric_llt_scratch::<f64>(par, Default::default()),
                0,
            ),
        };
        let factor_stack = workspace(req, "Cholesky factorisation")?;
        let mut c = SpdCholesky {
            // Zeroed in parallel here, so that its pages are first written by every thread
            // rather than one page per fault in faer's own zeroing.
            values: crate::slices::filled(symbolic.factor_len(), 0.0),
            permuted: vec![0.0; permuted],
            symbolic,
            factor_stack,
        };
        c.refactor_at(matrix)?;
        Ok(c)
    }

    /// Refactor with new values on the same pattern, reusing the symbolic analysis, the factor
    /// storage and the workspace.
    ///
    /// # Errors
    /// As [`SpdCholesky::with_symbolic`]. After an error the factorisation is unusable until a
    /// successful `refactor`.
    pub fn refactor(&mut self, matrix: &SparseMatrix) -> Result<()> {
        self.refactor_at(matrix).map_err(|f| f.error)
    }

    /// As [`SpdCholesky::refactor`], with the column of a failed pivot (see [`Failure`]).
    pub(crate) fn refactor_at(
        &mut self,
        matrix: &SparseMatrix,
    ) -> std::result::Result<(), Failure> {
        if !self.symbolic.same_pattern(matrix) {
            return Err(Error::arg(
                "matrix",
                "its sparsity pattern differs from the one the symbolic analysis was made for",
            )
            .into());
        }
        if let Some(p) = matrix.val().iter().position(|v| !v.is_finite()) {
            return Err(Error::Numerical {
                operation: "Cholesky factorisation".into(),
                message: format!(
                    "non-finite matrix entry {} (stored entry {p})",
                    matrix.val()[p]
                ),
            }
            .into());
        }
        let par = self.symbolic.options.par();
        let stack = MemStack::new(&mut self.factor_stack);
        let res = match &*self.symbolic.inner {
            Analysis::Narrow {
                factor,
                pattern,
                src,
                ..
            } => {
                let val = matrix.val();
                for (v, &q) in self.permuted.iter_mut().zip(src) {
                    *v = val[q as usize];
                }
                let a = SparseColMatRef::new(pattern.as_ref(), &self.permuted);
                match factor {
                    Factor32::Simplicial(s) => simplicial::factorize_simplicial_numeric_llt(
                        &mut self.values,
                        a,
                        LltRegularization::default(),
                        s,
                        stack,
                    ),
                    Factor32::Supernodal(s) => supernodal::factorize_supernodal_numeric_llt(
                        &mut self.values,
                        a,
                        LltRegularization::default(),
                        s,
                        par,
                        stack,
                        Default::default(),
                    ),
                }
                .map(|_| ())
            }
            Analysis::Wide(s) => s
                .factorize_numeric_llt::<f64>(
                    &mut self.values,
                    matrix.as_ref(),
                    Side::Lower,
                    LltRegularization::default(),
                    par,
                    stack,
                    Default::default(),
                )
                .map(|_| ()),
        };
        match res {
            Ok(()) => {}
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
                return Err(Failure {
                    column: Some(col),
                    error: Error::NotPositiveDefinite {
                        details: format!(
                            "faer reports a non-positive pivot at elimination step {index} (column/vertex {col} of the matrix, diagonal entry {:e})",
                            diag_entry(matrix, col)
                        ),
                    },
                });
            }
        }
        let (ratio, at) = self.min_pivot_ratio(matrix);
        if ratio < self.symbolic.options.singular_tolerance {
            let col = self.symbolic.forward(at);
            return Err(Failure {
                column: Some(col),
                error: Error::NotPositiveDefinite {
                    details: format!(
                        "numerically singular: pivot at elimination step {at} (column/vertex {col}) is {ratio:.3e} times its diagonal entry, below the tolerance {:e} (a singular matrix such as the Laplacian L itself? see CholeskyOptions::singular_tolerance)",
                        self.symbolic.options.singular_tolerance
                    ),
                },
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
        let values = &self.values;
        match &*self.symbolic.inner {
            Analysis::Narrow {
                factor: Factor32::Simplicial(s),
                ..
            } => simplicial_pivots(s, values, &mut visit),
            Analysis::Narrow {
                factor: Factor32::Supernodal(s),
                ..
            } => supernodal_pivots(s, values, &mut visit),
            Analysis::Wide(s) => match s.raw() {
                SymbolicCholeskyRaw::Simplicial(s) => simplicial_pivots(s, values, &mut visit),
                SymbolicCholeskyRaw::Supernodal(s) => supernodal_pivots(s, values, &mut visit),
            },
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
        self.solve_in_place_by(rhs, false);
    }

    /// The solution of $AX = B$, by hodge's supernodal triangular solves or (`faer`) by
    /// faer's, to compare them.
    #[cfg(test)]
    pub(crate) fn solve_with(&self, b: faer::MatRef<'_, f64>, faer: bool) -> Mat<f64> {
        let mut x = b.to_owned();
        self.solve_in_place_by(x.as_mut(), faer);
        x
    }

    /// [`SpdCholesky::solve_in_place`]; one right-hand side on the 32-bit supernodal factor is
    /// solved by `trisolve` (written out; faster than faer's per-supernode calls there) unless
    /// `faer` is set. Several right-hand sides go to faer, whose blocked calls are faster for
    /// them: at 375k triangles, one thread, quiet, 20 solves each, `trisolve` took 36–62 ms
    /// against faer's 48–69 ms for one right-hand side (faster in every pair) and 107–132 ms
    /// against 66–108 ms for three.
    fn solve_in_place_by(&self, rhs: MatMut<'_, f64>, faer: bool) {
        assert_eq!(
            rhs.nrows(),
            self.symbolic.dim(),
            "right-hand side has wrong length"
        );
        let par = self.symbolic.options.par();
        let (n, k) = (rhs.nrows(), rhs.ncols());
        let mut rhs = rhs;
        match &*self.symbolic.inner {
            Analysis::Narrow {
                factor: Factor32::Supernodal(s),
                fwd,
                inv,
                ..
            } if !faer && k == 1 => {
                // Solve (P A Pᵀ)(P x) = P b on a permuted copy.
                let mut x = vec![0.0; n * k];
                for j in 0..k {
                    for (i, &f) in fwd.iter().enumerate() {
                        x[j * n + i] = rhs[(f, j)];
                    }
                }
                super::trisolve::solve_llt_in_place(s, &self.values, &mut x, n);
                for j in 0..k {
                    for (i, &v) in inv.iter().enumerate() {
                        rhs[(i, j)] = x[j * n + v];
                    }
                }
            }
            Analysis::Narrow {
                factor, fwd, inv, ..
            } => {
                // Solve (P A Pᵀ)(P x) = P b on a permuted copy.
                let mut x = Mat::from_fn(n, k, |i, j| rhs[(fwd[i], j)]);
                match factor {
                    Factor32::Simplicial(s) => {
                        let mut buf = MemBuffer::new(s.solve_in_place_scratch::<f64>(k));
                        simplicial::SimplicialLltRef::<u32, f64>::new(s, &self.values)
                            .solve_in_place_with_conj(
                                Conj::No,
                                x.as_mut(),
                                par,
                                MemStack::new(&mut buf),
                            );
                    }
                    Factor32::Supernodal(s) => {
                        let mut buf = MemBuffer::new(s.solve_in_place_scratch::<f64>(k, par));
                        supernodal::SupernodalLltRef::<u32, f64>::new(s, &self.values)
                            .solve_in_place_with_conj(
                                Conj::No,
                                x.as_mut(),
                                par,
                                MemStack::new(&mut buf),
                            );
                    }
                }
                for j in 0..k {
                    for i in 0..n {
                        rhs[(i, j)] = x[(inv[i], j)];
                    }
                }
            }
            Analysis::Wide(s) => {
                let mut buf = MemBuffer::new(s.solve_in_place_scratch::<f64>(k, par));
                LltRef::<usize, f64>::new(s, &self.values).solve_in_place_with_conj(
                    Conj::No,
                    rhs,
                    par,
                    MemStack::new(&mut buf),
                );
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{DegeneratePolicy, Measures};
    use crate::mesh::builtin::Builtin;
    use crate::operators::{LaplacianPattern, MassKind, cotan_weights, mass_diagonal};
    use crate::topology::Topology;

    /// The 32-bit analysis (hodge's tree and counts) and faer's 64-bit one give the same factor
    /// and the same solutions, for every ordering and both kinds of factorisation.
    #[test]
    fn narrow_and_wide_analyses_agree() {
        for mesh in [
            Builtin::Icosphere { level: 3 }.mesh(),
            Builtin::Torus { n: 40, m: 20 }.mesh(),
        ] {
            let topo = Topology::new(&mesh);
            let meas = Measures::new(&mesh, DegeneratePolicy::Error).unwrap();
            let w = cotan_weights(&topo, &meas);
            let m = mass_diagonal(&mesh, &meas, MassKind::Mixed);
            let a = LaplacianPattern::new(&topo).assemble_shifted(&m, 0.05, &w);
            let n = a.nrows();
            let rhs = Mat::from_fn(n, 3, |i, j| {
                mesh.positions[i][j] + 0.1 * i as f64 / n as f64
            });
            for ordering in [
                Ordering::NestedDissection,
                Ordering::Amd,
                Ordering::Identity,
            ] {
                for kind in [
                    FactorKind::Simplicial,
                    FactorKind::Supernodal,
                    FactorKind::Auto,
                ] {
                    let options = CholeskyOptions {
                        ordering,
                        kind,
                        threads: 1,
                        ..Default::default()
                    };
                    let mut x = Vec::new();
                    for wide in [false, true] {
                        let sym = SymbolicAnalysis::analyse(&a, options, wide).unwrap();
                        assert_eq!(matches!(*sym.inner, Analysis::Wide(_)), wide);
                        let chol = SpdCholesky::with_symbolic(sym.clone(), &a).unwrap();
                        let mut b = rhs.clone();
                        chol.solve_in_place(b.as_mut());
                        x.push((sym.factor_len(), sym.is_supernodal(), b));
                    }
                    assert_eq!(x[0].0, x[1].0, "{ordering:?} {kind:?}: factor size");
                    assert_eq!(x[0].1, x[1].1, "{ordering:?} {kind:?}: kind");
                    let rel = (&x[0].2 - &x[1].2).norm_l2() / x[1].2.norm_l2();
                    assert!(rel < 1e-12, "{ordering:?} {kind:?}: {rel:e}");
                    // And the solution solves the system.
                    let r = &a * &x[0].2 - &rhs;
                    assert!(r.norm_l2() < 1e-10 * rhs.norm_l2(), "{ordering:?} {kind:?}");
                }
            }
        }
    }

    /// The smallest systems: 0×0 and 1×1, and a diagonal matrix (an elimination forest of
    /// isolated roots), on the 32-bit path.
    #[test]
    fn tiny_and_diagonal_systems() {
        use faer::sparse::{SparseColMat, Triplet};
        for n in [0usize, 1, 5] {
            let t: Vec<_> = (0..n).map(|i| Triplet::new(i, i, 2.0 + i as f64)).collect();
            let a: SparseMatrix = SparseColMat::try_new_from_triplets(n, n, &t).unwrap();
            let sym = SymbolicAnalysis::new(&a, CholeskyOptions::default()).unwrap();
            assert!(matches!(*sym.inner, Analysis::Narrow { .. }));
            let chol = SpdCholesky::with_symbolic(sym, &a).unwrap();
            let mut x = Mat::from_fn(n, 2, |i, j| (i + j) as f64);
            chol.solve_in_place(x.as_mut());
            for i in 0..n {
                for j in 0..2 {
                    assert!((x[(i, j)] - (i + j) as f64 / (2.0 + i as f64)).abs() < 1e-15);
                }
            }
        }
    }

    /// A matrix with another pattern, even of the same size and number of entries, is refused
    /// (the factorisation gathers values by position, so it must not take it).
    #[test]
    fn another_pattern_is_refused() {
        use faer::sparse::{SparseColMat, Triplet};
        // A graph Laplacian plus 4 on the diagonal.
        let graph = |n: usize, edges: &[(usize, usize)]| -> SparseMatrix {
            let mut t: Vec<_> = (0..n).map(|i| Triplet::new(i, i, 4.0)).collect();
            for &(i, j) in edges {
                t.push(Triplet::new(i, j, -1.0));
                t.push(Triplet::new(j, i, -1.0));
            }
            SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
        };
        let path: Vec<_> = (1..20).map(|i| (i - 1, i)).collect();
        let a = graph(20, &path);
        let mut chol = SpdCholesky::new(&a, CholeskyOptions::default()).unwrap();
        // Same size, same number of entries, one edge moved.
        let mut moved = path.clone();
        moved[18] = (0, 19);
        let b = graph(20, &moved);
        assert_eq!(b.val().len(), a.val().len());
        for other in [b, graph(21, &path)] {
            match chol.refactor(&other) {
                Err(Error::InvalidArgument { .. }) => {}
                r => panic!("accepted another pattern: {r:?}"),
            }
        }
        chol.refactor(&a).unwrap();
    }
}

//! The smallest eigenpairs of the generalized problem $L\varphi = \lambda M\varphi$ (L the cotan
//! Laplacian, M a positive diagonal mass) by shift-invert Lanczos.
//!
//! With $\psi = M^{1/2}\varphi$ the problem is the standard symmetric one
//! $M^{-1/2}LM^{-1/2}\psi = \lambda\psi$. For a shift $\sigma < 0$, $L - \sigma M$ is symmetric
//! positive definite; it is factored once by sparse Cholesky and the operator
//! $$T = M^{1/2}(L - \sigma M)^{-1}M^{1/2}, \qquad T\psi = \theta\psi,\quad \theta = \frac{1}{\lambda - \sigma}$$
//! is applied by one multi-right-hand-side solve per block. A thick-restart **block** Lanczos
//! with full reorthogonalisation (written here) finds its largest $\theta$, i.e. the smallest
//! $\lambda$. Orthonormal $\psi$ give M-orthonormal $\varphi = M^{-1/2}\psi$:
//! $\Phi^\top M\Phi = I$.
//!
//! Why not faer's `matrix_free::eigen::partial_self_adjoint_eigen` (restarted single-vector
//! Lanczos behind a `LinOp`): it was tried first. A single start vector spans one direction of
//! each eigenspace; the sphere's exactly repeated eigenvalues ($2l+1$ copies) then appear only
//! through rounding, and on icosphere:5 with k = 20 it did not converge in minutes (with
//! k = 25 it returned eigenvalues with members of the clusters missing). A block of b vectors
//! (b = clamp(k/2, 4, 12)) resolves multiplicities up to b at once.
//!
//! The shift is $\sigma = -10^{-2}\cdot 4\pi/A$ (A the total area): −0.01 on the unit sphere,
//! well below $\lambda_0 = 0$ and small against $\lambda_1$ ($\approx 8\pi/A$ for a round
//! sphere), so the wanted eigenvalues are well separated after inversion while
//! $L - \sigma M$ stays well conditioned (condition number about $10^3 V$). It scales with the
//! mesh so that the result does not depend on the units.
//!
//! Small problems (at most max(64, 3k + 48) referenced vertices) are solved densely.
//! Unreferenced vertices (zero mass) are excluded: their eigenvector entries are 0.
//!
//! # Convergence and the residual
//! Each pair is tested on its own, relative to its own eigenvalue of the operator the Lanczos
//! iteration sees (the criterion of ARPACK and of SLEPc's default `EPS_CONV_REL`):
//! $$\rho_j = \frac{\lVert T\psi_j - \theta_j\psi_j\rVert_2}{\theta_j}
//!   = \bigl\lVert (L - \sigma M)^{-1}(L\varphi_j - \lambda_j M\varphi_j)\bigr\rVert_M
//!   \le \text{tolerance}$$
//! ($\varphi_j$ M-normalised, $\lVert x\rVert_M^2 = x^\top M x$). $\rho_j$ is dimensionless and
//! does not depend on the units of the mesh. The iteration goes on until every requested pair
//! meets it (an earlier version compared every pair with the largest $\theta$, so the last
//! pairs, whose $\theta$ is up to $10^3$ times smaller, were left $10^3$ times less converged).
//! [`Spectrum::residuals`] holds $\rho_j$ recomputed from the returned pairs (one extra solve),
//! [`Spectrum::weak_residuals`] the plain $\lVert L\varphi_j - \lambda_j M\varphi_j\rVert_2$.

use crate::error::{Error, Result};
use crate::geometry::Measures;
use crate::mesh::TriMesh;
use crate::operators::{LaplacianPattern, MassKind, cotan_weights, mass_diagonal};
use crate::solve::{CholeskyOptions, SpdCholesky, SymbolicAnalysis};
pub use crate::steiner::measure::Progress;
use crate::topology::Topology;
use faer::{Mat, MatMut, MatRef, Side};

/// Parameters of [`eigenpairs`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectrumOptions {
    /// The shift $\sigma < 0$; `None` for the default $-10^{-2}\cdot 4\pi/A$.
    pub shift: Option<f64>,
    /// Convergence tolerance on each pair's relative residual
    /// $\rho_j = \lVert T\psi_j - \theta_j\psi_j\rVert / \theta_j$ (see the module
    /// documentation, *Convergence and the residual*). Default 1e-12.
    pub tolerance: f64,
    /// Maximum Lanczos restarts.
    pub max_restarts: usize,
    /// Krylov subspace dimension before a restart (0: the default, about max(2k + b, k + 4b)
    /// with the block size b = clamp(k/2, 4, 12)).
    pub subspace: usize,
    /// Lanczos block size (0: the default). Eigenvalues of multiplicity up to the block size
    /// are resolved at once; larger multiplicities only through rounding, slowly.
    pub block: usize,
    /// Cholesky parameters for $L - \sigma M$.
    pub cholesky: CholeskyOptions,
}

impl Default for SpectrumOptions {
    fn default() -> Self {
        SpectrumOptions {
            shift: None,
            tolerance: 1e-12,
            max_restarts: 1000,
            subspace: 0,
            block: 0,
            cholesky: CholeskyOptions::default(),
        }
    }
}

/// Eigenpairs of $L\varphi = \lambda M\varphi$, eigenvalues ascending.
#[derive(Debug, Clone)]
pub struct Spectrum {
    /// $\lambda_0 \le \lambda_1 \le \dots$ (length k). Units 1/length².
    pub eigenvalues: Vec<f64>,
    /// $\varphi_j$ as columns (V×k), M-orthonormal: $\Phi^\top M \Phi = I$.
    pub eigenvectors: Mat<f64>,
    /// The relative residual of each pair,
    /// $\rho_j = \lVert (L - \sigma M)^{-1}(L\varphi_j - \lambda_j M\varphi_j)\rVert_M$
    /// with M-normalised $\varphi_j$: the Lanczos residual $\lVert T\psi_j -
    /// \theta_j\psi_j\rVert/\theta_j$, recomputed from the returned pair. Dimensionless. The
    /// iteration stops when the Lanczos estimate of every $\rho_j$ is at most
    /// [`SpectrumOptions::tolerance`]; recomputed, it is at the same rounding level but may exceed
    /// it by a small factor (≤ 1e-12 on the torus and icosphere:5 with k = 20, up to 2.8e-12 on
    /// the 43k-vertex armadillo).
    pub residuals: Vec<f64>,
    /// $\lVert L\varphi_j - \lambda_j M\varphi_j\rVert_2$ (Euclidean norm of the weak
    /// residual, with M-normalised $\varphi_j$); it scales with the units of the mesh.
    pub weak_residuals: Vec<f64>,
    /// The shift used.
    pub shift: f64,
}

/// The shift-invert operator $M^{1/2}(L - \sigma M)^{-1}M^{1/2}$.
struct ShiftInvert<'a> {
    chol: &'a SpdCholesky,
    sqrt_m: &'a [f64],
}

impl std::fmt::Debug for ShiftInvert<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ShiftInvert").finish_non_exhaustive()
    }
}

impl ShiftInvert<'_> {
    fn dim(&self) -> usize {
        self.sqrt_m.len()
    }

    /// `out = T rhs` for all columns at once (one multi-right-hand-side solve).
    fn apply(&self, out: MatMut<'_, f64>, rhs: MatRef<'_, f64>) {
        let mut out = out;
        for j in 0..rhs.ncols() {
            for i in 0..rhs.nrows() {
                out[(i, j)] = self.sqrt_m[i] * rhs[(i, j)];
            }
        }
        self.chol.solve_in_place(out.as_mut());
        for j in 0..rhs.ncols() {
            for i in 0..rhs.nrows() {
                out[(i, j)] *= self.sqrt_m[i];
            }
        }
    }
}

/// A deterministic generator of start vectors (xorshift64), uniform in [−½, ½).
struct Xorshift(u64);

impl Xorshift {
    fn next(&mut self) -> f64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        ((x >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    }
}

/// Orthonormalise the columns of `w` against `basis` (twice, classical Gram–Schmidt in blocks)
/// and among themselves (modified Gram–Schmidt, twice). Returns the projection coefficients
/// $h = B^\top W$ (before orthogonalisation) and the triangular factor R of the remainder.
/// A column that vanishes (rank deficiency) is replaced by a fresh random direction in the
/// support of `mask`, with a zero column in R.
fn orthonormalise(
    basis: MatRef<'_, f64>,
    local_start: usize,
    w: &mut Mat<f64>,
    mask: &[f64],
    rng: &mut Xorshift,
) -> (Mat<f64>, Mat<f64>) {
    let b = w.ncols();
    let cur = basis.ncols();
    let mut h = Mat::<f64>::zeros(cur, b);
    if cur > 0 {
        // In exact arithmetic T·Q_j only has components along the blocks from `local_start` on
        // (the last two blocks; after a restart, also the kept Ritz vectors): remove those
        // first, cheaply. Then one classical Gram–Schmidt pass against the whole basis removes
        // what rounding left; it is repeated only if it removed much (the DGKS criterion,
        // ‖after‖ < ‖before‖/√2).
        if local_start > 0 {
            let local = basis.get(.., local_start..);
            let c = local.transpose() * w.as_ref();
            *w -= local * &c;
            h.get_mut(local_start.., ..).copy_from(&c);
        }
        for pass in 0..2 {
            let before = w.norm_l2();
            let c = basis.transpose() * w.as_ref();
            *w -= basis * &c;
            h += &c;
            if pass == 0 && w.norm_l2() >= std::f64::consts::FRAC_1_SQRT_2 * before {
                break;
            }
        }
    }
    let mut r = Mat::<f64>::zeros(b, b);
    for j in 0..b {
        let before = w.col(j).norm_l2();
        for _ in 0..2 {
            for i in 0..j {
                let d = w.col(i).transpose() * w.col(j);
                r[(i, j)] += d;
                let (ci, mut cj) = w.as_mut().two_cols_mut(i, j);
                cj -= d * ci;
            }
        }
        let mut norm = w.col(j).norm_l2();
        if norm <= 1e-10 * before.max(f64::MIN_POSITIVE) {
            // Deflate: a new random direction, orthogonal to everything so far.
            for i in 0..w.nrows() {
                w[(i, j)] = rng.next() * mask[i];
            }
            for _ in 0..2 {
                if basis.ncols() > 0 {
                    let c = basis.transpose() * w.col(j);
                    let upd = basis * &c;
                    let mut cj = w.col_mut(j);
                    cj -= &upd;
                }
                for i in 0..j {
                    let d = w.col(i).transpose() * w.col(j);
                    let (ci, mut cj) = w.as_mut().two_cols_mut(i, j);
                    cj -= d * ci;
                }
            }
            norm = w.col(j).norm_l2();
            r[(j, j)] = 0.0;
        } else {
            r[(j, j)] = norm;
        }
        let inv = 1.0 / norm;
        let mut cj = w.col_mut(j);
        cj *= inv;
    }
    (h, r)
}

/// Thick-restart block Lanczos for the `k` largest eigenvalues of the symmetric positive
/// operator `op`, with full reorthogonalisation.
///
/// A block of `b` vectors finds eigenvalues of multiplicity up to `b` directly (single-vector
/// Lanczos, as in faer's `partial_self_adjoint_eigen`, finds one vector per exactly repeated
/// eigenvalue and waits for rounding to reveal the others, which on the sphere's $2l+1$-fold
/// eigenvalues takes forever). The basis grows to `max_dim` vectors; then the `k + b` best Ritz
/// vectors are kept with the last block (a Krylov–Schur style restart) and it grows again.
/// Converged when every wanted Ritz pair has $\lVert T\psi - \theta\psi\rVert \le$
/// `tolerance` × its own $\theta$.
/// One block step of the recurrence on the basis `q` (its last `b` columns the current block):
/// T applied to the last block, orthonormalised against the basis (locally against the last
/// two blocks, or everything from the kept Ritz vectors on when the last block is the first
/// after a restart at `restart_at`). The coefficients $Q^\top T Q_{last}$ fill H's last block
/// column and row (symmetric). Returns the new block and its R factor.
fn block_step(
    op: &ShiftInvert<'_>,
    q: MatRef<'_, f64>,
    b: usize,
    restart_at: usize,
    h: &mut Mat<f64>,
    mask: &[f64],
    rng: &mut Xorshift,
) -> (Mat<f64>, Mat<f64>) {
    let cur = q.ncols();
    let mut tw = Mat::<f64>::zeros(q.nrows(), b);
    op.apply(tw.as_mut(), q.get(.., cur - b..cur));
    let local = if cur - b == restart_at {
        0
    } else {
        cur - 2 * b
    };
    let (hc, r) = orthonormalise(q, local, &mut tw, mask, rng);
    for j in 0..b {
        for i in 0..cur {
            h[(i, cur - b + j)] = hc[(i, j)];
            h[(cur - b + j, i)] = hc[(i, j)];
        }
    }
    (tw, r)
}

fn block_lanczos(
    op: &ShiftInvert<'_>,
    k: usize,
    options: SpectrumOptions,
    progress: &dyn Progress,
) -> Result<(Vec<f64>, Mat<f64>)> {
    let n = op.dim();
    let b = if options.block > 0 {
        options.block
    } else {
        (k / 2).clamp(4, 12)
    };
    let want = options.subspace.max(2 * k + b).max(k + 4 * b);
    let max_dim = (want.div_ceil(b) * b).min(n / b * b);
    let keep_max = (k + b).min(max_dim - 2 * b);
    let mask: Vec<f64> = op
        .sqrt_m
        .iter()
        .map(|&s| if s > 0.0 { 1.0 } else { 0.0 })
        .collect();
    let mut rng = Xorshift(0x9E37_79B9_7F4A_7C15);
    let mut q = Mat::<f64>::zeros(n, max_dim);
    let mut h = Mat::<f64>::zeros(max_dim, max_dim);
    // Start block.
    let mut w = Mat::from_fn(n, b, |i, _| rng.next() * mask[i]);
    let _ = orthonormalise(q.get(.., ..0), 0, &mut w, &mask, &mut rng);
    q.get_mut(.., 0..b).copy_from(&w);
    let mut cur = b; // columns of q in use; the last block is q[:, cur-b..cur]
    let mut restarts = 0;
    // Columns before `restart_at` are kept Ritz vectors (0 before the first restart).
    let mut restart_at = 0;
    loop {
        // Expand until the basis is full.
        while cur < max_dim {
            let (tw, r) = block_step(op, q.get(.., ..cur), b, restart_at, &mut h, &mask, &mut rng);
            if cur + b > max_dim {
                break;
            }
            q.get_mut(.., cur..cur + b).copy_from(&tw);
            for j in 0..b {
                for i in 0..b {
                    h[(cur + i, cur - b + j)] = r[(i, j)];
                    h[(cur - b + j, cur + i)] = r[(i, j)];
                }
            }
            cur += b;
        }
        // The last block's T-image: residual block F = T Q_last − Q H[:, last] (its norm gives
        // the Ritz residuals).
        let (tw, r) = block_step(op, q.get(.., ..cur), b, restart_at, &mut h, &mask, &mut rng);
        let hm = h.get(..cur, ..cur).to_owned();
        let evd = hm
            .self_adjoint_eigen(Side::Lower)
            .map_err(|e| Error::Numerical {
                operation: "block Lanczos Rayleigh–Ritz".into(),
                message: format!("{e:?}"),
            })?;
        let (s, y) = (evd.S(), evd.U());
        // Largest first.
        let order: Vec<usize> = (0..cur).rev().collect();
        let residual = |c: usize| -> f64 {
            // ‖R · Y[last block, c]‖.
            let mut acc = 0.0;
            for i in 0..b {
                let mut v = 0.0;
                for j in 0..b {
                    v += r[(i, j)] * y[(cur - b + j, c)];
                }
                acc += v * v;
            }
            acc.sqrt()
        };
        // Each pair against its own θ (not the largest one).
        let relative = |c: usize| residual(c) / s[c].abs();
        let unconverged: Vec<usize> = (0..k)
            // NaN counts as not converged.
            .filter(|&j| relative(order[j]).is_nan() || relative(order[j]) > options.tolerance)
            .collect();
        progress.advance(1);
        if unconverged.is_empty() || restarts >= options.max_restarts {
            if !unconverged.is_empty() {
                let worst = unconverged
                    .iter()
                    .map(|&j| relative(order[j]))
                    .fold(0.0, f64::max);
                return Err(Error::Numerical {
                    operation: "shift-invert block Lanczos".into(),
                    message: format!(
                        "{} of {k} pairs not converged after {restarts} restarts (pairs {}, counted from the smallest eigenvalue; worst relative residual {worst:.2e}, tolerance {:e}); raise the subspace or the restarts",
                        unconverged.len(),
                        list_indices(&unconverged),
                        options.tolerance
                    ),
                });
            }
            let theta: Vec<f64> = order[..k].iter().map(|&c| s[c]).collect();
            let yk = Mat::from_fn(cur, k, |i, j| y[(i, order[j])]);
            let psi = q.get(.., ..cur) * &yk;
            return Ok((theta, psi));
        }
        // Thick restart: keep the best Ritz vectors and the next block.
        restarts += 1;
        let keep = keep_max;
        let yk = Mat::from_fn(cur, keep, |i, j| y[(i, order[j])]);
        let kept = q.get(.., ..cur) * &yk;
        q.get_mut(.., ..keep).copy_from(&kept);
        q.get_mut(.., keep..keep + b).copy_from(&tw);
        h.fill(0.0);
        for j in 0..keep {
            h[(j, j)] = s[order[j]];
        }
        // Coupling of the next block to the kept vectors: R · Y[last block, kept].
        for c in 0..keep {
            for i in 0..b {
                let mut v = 0.0;
                for j in 0..b {
                    v += r[(i, j)] * y[(cur - b + j, order[c])];
                }
                h[(keep + i, c)] = v;
                h[(c, keep + i)] = v;
            }
        }
        cur = keep + b;
        restart_at = keep;
    }
}

/// The `k` smallest eigenpairs of the cotan Laplacian of `mesh` with the diagonal mass `mass`.
///
/// # Errors
/// As [`eigenpairs`], and [`Error::DegenerateFaces`] for degenerate triangles.
pub fn laplacian_spectrum(
    mesh: &TriMesh,
    k: usize,
    mass: MassKind,
    options: SpectrumOptions,
) -> Result<Spectrum> {
    let topo = Topology::new(mesh);
    let meas = Measures::new(mesh, Default::default())?;
    let w = cotan_weights(&topo, &meas);
    let m = mass_diagonal(mesh, &meas, mass);
    eigenpairs(&topo, &w, &m, k, options)
}

/// The `k` smallest eigenpairs of $L\varphi = \lambda M\varphi$, $L = d_0^\top\operatorname{diag}(w)d_0$
/// (V×V), M = diag(`mass`), by shift-invert Lanczos (see the module documentation).
///
/// # Errors
/// [`Error::InvalidArgument`] for `k` = 0 or more than the referenced vertices, a
/// non-negative shift, a mass that is not positive on a referenced vertex, or lengths that do
/// not match; [`Error::NotPositiveDefinite`] if $L - \sigma M$ cannot be factored (weights
/// that make L indefinite); [`Error::Numerical`] if some of the `k` pairs do not converge (the
/// message names them).
pub fn eigenpairs(
    topo: &Topology,
    edge_weights: &[f64],
    mass: &[f64],
    k: usize,
    options: SpectrumOptions,
) -> Result<Spectrum> {
    eigenpairs_with(topo, edge_weights, mass, k, options, None, &())
}

/// As [`eigenpairs`], factoring $L - \sigma M$ with `symbolic` when given (a
/// [`SymbolicAnalysis`] of L's pattern, as [`crate::Surface::symbolic`] keeps: the shifted
/// matrix has the same pattern, so no new ordering or analysis is made), and reporting
/// `progress`: a stage `"factorising"`, then a stage `"Lanczos"` (of no known length, total 0)
/// advanced once per restart.
///
/// # Errors
/// Those of [`eigenpairs`], and [`Error::InvalidArgument`] if `symbolic` was made from
/// another pattern.
pub fn eigenpairs_with(
    topo: &Topology,
    edge_weights: &[f64],
    mass: &[f64],
    k: usize,
    options: SpectrumOptions,
    symbolic: Option<SymbolicAnalysis>,
    progress: &dyn Progress,
) -> Result<Spectrum> {
    let n = topo.n_vertices();
    if mass.len() != n || edge_weights.len() != topo.n_edges() {
        return Err(Error::arg(
            "mass/edge_weights",
            "lengths do not match the mesh",
        ));
    }
    let mut active = Vec::with_capacity(n);
    for (i, &m) in mass.iter().enumerate() {
        if topo.is_referenced(i) {
            if !(m > 0.0 && m.is_finite()) {
                return Err(Error::arg(
                    "mass",
                    format!(
                        "vertex {i} has mass {m}; the eigenproblem needs a positive diagonal mass (use mixed or barycentric)"
                    ),
                ));
            }
            active.push(i);
        }
    }
    let referenced: Vec<bool> = (0..n).map(|i| topo.is_referenced(i)).collect();
    let pattern = LaplacianPattern::new(topo);
    let l = pattern.assemble(edge_weights);
    let assemble = |diag: &[f64]| pattern.assemble_shifted(diag, 1.0, edge_weights);
    pencil(
        &l,
        &assemble,
        mass,
        &referenced,
        &active,
        k,
        options,
        symbolic,
        progress,
    )
}

/// The `k` smallest eigenpairs of $L\varphi = \lambda M\varphi$ for any symmetric sparse `l`
/// (V×V, both triangles stored: an intrinsic Laplacian, [`crate::intrinsic`], or a user's
/// file) and diagonal `mass` (length V), by the same shift-invert Lanczos as [`eigenpairs`]. A
/// vertex with zero mass and an all-zero row of L (an unreferenced vertex) is left out, as
/// [`eigenpairs`] leaves out unreferenced vertices; its entries in the eigenvectors are 0.
///
/// # Errors
/// Those of [`crate::solve::check_operator`] (size, finiteness, symmetry, mass, naming the
/// entry or vertex), and those of [`eigenpairs`] (`k`, the shift, a matrix $L - \sigma M$ that
/// cannot be factored because `l` is indefinite, pairs that do not converge).
pub fn eigenpairs_matrix(
    l: &crate::operators::SparseMatrix,
    mass: &[f64],
    k: usize,
    options: SpectrumOptions,
    progress: &dyn Progress,
) -> Result<Spectrum> {
    let inactive = crate::solve::check_operator(l, mass)?;
    let referenced: Vec<bool> = inactive.iter().map(|&i| !i).collect();
    let active: Vec<usize> = (0..mass.len()).filter(|&i| referenced[i]).collect();
    let pattern = crate::solve::MatrixPattern::new(l);
    let assemble = |diag: &[f64]| pattern.assemble(diag, 1.0);
    pencil(
        l,
        &assemble,
        mass,
        &referenced,
        &active,
        k,
        options,
        None,
        progress,
    )
}

/// The eigenpairs of the pencil (L, M) on the `active` (referenced) vertices: `assemble`
/// builds $\operatorname{diag}(d) + L$ (d = −σM on the referenced vertices, 1 elsewhere).
#[allow(clippy::too_many_arguments)]
fn pencil(
    l: &crate::operators::SparseMatrix,
    assemble: &dyn Fn(&[f64]) -> crate::operators::SparseMatrix,
    mass: &[f64],
    referenced: &[bool],
    active: &[usize],
    k: usize,
    options: SpectrumOptions,
    symbolic: Option<SymbolicAnalysis>,
    progress: &dyn Progress,
) -> Result<Spectrum> {
    let n = mass.len();
    let nact = active.len();
    if k == 0 || k > nact {
        return Err(Error::arg(
            "k",
            format!("must be between 1 and the number of referenced vertices ({nact}), got {k}"),
        ));
    }
    let area: f64 = mass.iter().filter(|m| m.is_finite()).sum();
    let shift = options
        .shift
        .unwrap_or(-1e-2 * 4.0 * std::f64::consts::PI / area);
    if !(shift < 0.0 && shift.is_finite()) {
        return Err(Error::arg(
            "shift",
            format!("must be negative (L − σM is then positive definite), got {shift}"),
        ));
    }
    let sqrt_m: Vec<f64> = (0..n)
        .map(|i| if referenced[i] { mass[i].sqrt() } else { 0.0 })
        .collect();

    let diag: Vec<f64> = (0..n)
        .map(|i| if referenced[i] { -shift * mass[i] } else { 1.0 })
        .collect();
    let a = assemble(&diag);
    progress.stage("factorising", 0);
    // Factored on both paths: the residuals ρ_j need (L − σM)⁻¹.
    let chol = match symbolic {
        Some(sym) => SpdCholesky::with_symbolic(sym, &a)?,
        None => SpdCholesky::new(&a, options.cholesky)?,
    };
    let krylov = options.subspace.max(64).max(3 * k + 48);
    let (mut values, vectors) = if nact <= krylov {
        dense_eigenpairs(&a, &sqrt_m, active, k, shift)?
    } else {
        let op = ShiftInvert {
            chol: &chol,
            sqrt_m: &sqrt_m,
        };
        progress.stage("Lanczos", 0);
        let (theta, mut vecs) = block_lanczos(&op, k, options, progress)?;
        let lambda: Vec<f64> = theta.iter().map(|t| shift + 1.0 / t).collect();
        // ψ → φ = M^{-1/2} ψ.
        for j in 0..k {
            for i in 0..n {
                vecs[(i, j)] = if sqrt_m[i] > 0.0 {
                    vecs[(i, j)] / sqrt_m[i]
                } else {
                    0.0
                };
            }
        }
        (lambda, vecs)
    };
    progress.finish();
    // Ascending order (faer returns decreasing |θ|, i.e. ascending λ, but make it certain).
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let eigenvectors = Mat::from_fn(n, k, |i, j| vectors[(i, order[j])]);
    values = order.iter().map(|&j| values[j]).collect();
    // The weak residuals r_j = Lφ_j − λ_j Mφ_j (on the referenced vertices) ...
    let (cp, ri, v) = (l.symbolic().col_ptr(), l.symbolic().row_idx(), l.val());
    let mut r = Mat::from_fn(n, k, |c, j| {
        if !referenced[c] {
            return 0.0;
        }
        let phi = eigenvectors.col(j);
        let lphi: f64 = (cp[c]..cp[c + 1]).map(|p| v[p] * phi[ri[p]]).sum();
        lphi - values[j] * mass[c] * phi[c]
    });
    let weak_residuals = (0..k).map(|j| r.col(j).norm_l2()).collect();
    // ... and ρ_j = ‖(L − σM)⁻¹ r_j‖_M.
    chol.solve_in_place(r.as_mut());
    let residuals = (0..k)
        .map(|j| {
            (0..n)
                .filter(|&i| referenced[i])
                .map(|i| mass[i] * r[(i, j)] * r[(i, j)])
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    Ok(Spectrum {
        eigenvalues: values,
        eigenvectors,
        residuals,
        weak_residuals,
        shift,
    })
}

/// `0, 3, 4` for short lists, the first ten and a count for long ones.
fn list_indices(v: &[usize]) -> String {
    let shown: Vec<String> = v.iter().take(10).map(|j| j.to_string()).collect();
    if v.len() > 10 {
        format!("{} and {} more", shown.join(", "), v.len() - 10)
    } else {
        shown.join(", ")
    }
}

/// Dense fallback: eigen-decompose $M^{-1/2}(L - \sigma M)M^{-1/2} + \sigma I$ restricted to
/// the referenced vertices.
fn dense_eigenpairs(
    a: &crate::operators::SparseMatrix,
    sqrt_m: &[f64],
    active: &[usize],
    k: usize,
    shift: f64,
) -> Result<(Vec<f64>, Mat<f64>)> {
    let n = sqrt_m.len();
    let na = active.len();
    let mut pos = vec![usize::MAX; n];
    for (r, &i) in active.iter().enumerate() {
        pos[i] = r;
    }
    // B = M^{-1/2} (L − σM) M^{-1/2} on the referenced vertices: eigenvalues λ − σ.
    let mut b = Mat::<f64>::zeros(na, na);
    let (cp, ri, v) = (a.symbolic().col_ptr(), a.symbolic().row_idx(), a.val());
    for j in 0..n {
        if pos[j] == usize::MAX {
            continue;
        }
        for p in cp[j]..cp[j + 1] {
            let i = ri[p];
            if pos[i] != usize::MAX {
                b[(pos[i], pos[j])] = v[p] / (sqrt_m[i] * sqrt_m[j]);
            }
        }
    }
    let evd = b
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| Error::Numerical {
            operation: "dense symmetric eigendecomposition".into(),
            message: format!("{e:?}"),
        })?;
    let s = evd.S();
    let u = evd.U();
    // Eigenvalues of B are λ − σ, ascending.
    let lambda: Vec<f64> = (0..k).map(|j| s[j] + shift).collect();
    let vecs = Mat::from_fn(n, k, |i, j| {
        if pos[i] == usize::MAX {
            0.0
        } else {
            u[(pos[i], j)] / sqrt_m[i]
        }
    });
    Ok((lambda, vecs))
}

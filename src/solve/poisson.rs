//! The two typed systems built on the Laplacian: screened Poisson $(M + tL)u = Mf$ and the pure
//! Poisson problem $Lu = M(f - \bar f)$ with $u$ of zero mean.

use super::cholesky::{CholeskyOptions, SpdCholesky, SymbolicAnalysis};
use crate::error::{Error, Result};
use crate::operators::{LaplacianPattern, SparseMatrix};
use crate::topology::Topology;
use faer::{Mat, MatRef};

/// Check a diagonal mass: positive and finite on referenced vertices. Returns the vertices to
/// pin (unreferenced ones, which have no row in L and zero mass).
fn check_mass(topo: &Topology, mass: &[f64]) -> Result<Vec<usize>> {
    if mass.len() != topo.n_vertices() {
        return Err(Error::arg(
            "mass",
            format!(
                "has length {}, the mesh has {} vertices",
                mass.len(),
                topo.n_vertices()
            ),
        ));
    }
    let mut pinned = Vec::new();
    for (i, &m) in mass.iter().enumerate() {
        if !topo.is_referenced(i) {
            pinned.push(i);
        } else if !(m > 0.0 && m.is_finite()) {
            return Err(Error::arg(
                "mass",
                format!(
                    "vertex {i} has mass {m}; the solvers need a positive diagonal mass on every referenced vertex (the circumcentric mass can be negative: use mixed or barycentric)"
                ),
            ));
        }
    }
    Ok(pinned)
}

/// Check edge weights: one per edge (`n_edges`), finite.
fn check_weights(n_edges: usize, w: &[f64]) -> Result<()> {
    if w.len() != n_edges {
        return Err(Error::arg(
            "edge_weights",
            format!("has length {}, the mesh has {n_edges} edges", w.len()),
        ));
    }
    if let Some(e) = w.iter().position(|x| !x.is_finite()) {
        return Err(Error::Numerical {
            operation: "Laplacian assembly".into(),
            message: format!("edge {e} has a non-finite weight {}", w[e]),
        });
    }
    Ok(())
}

fn check_rhs(n: usize, f: MatRef<'_, f64>) -> Result<()> {
    if f.nrows() != n {
        return Err(Error::arg(
            "rhs",
            format!("has {} rows, the mesh has {n} vertices", f.nrows()),
        ));
    }
    for j in 0..f.ncols() {
        for i in 0..n {
            if !f[(i, j)].is_finite() {
                return Err(Error::arg(
                    "rhs",
                    format!("entry ({i}, {j}) is {}", f[(i, j)]),
                ));
            }
        }
    }
    Ok(())
}

/// The screened Poisson system $(M + tL)\,u = M f$, $t > 0$, for a positive diagonal mass $M$
/// (V×V) and the Laplacian $L = d_0^\top \operatorname{diag}(w)\, d_0$ of the given edge weights
/// (the cotan weights for the cotan Laplacian; any weights that make $L$ positive
/// semidefinite).
///
/// $M + tL$ is symmetric positive definite, so it is factored by sparse Cholesky once; the
/// factorisation is reused for every right-hand side and [`ScreenedPoisson::update`] refills
/// values on the same pattern, reusing the symbolic analysis.
///
/// Pointwise, $u - t\Delta u = f$: one backward-Euler step of the heat equation of length $t$.
/// On the unit sphere a spherical harmonic of degree $l$ ($-\Delta Y_l = l(l+1)Y_l$) gives
/// $u = f / (1 + t\,l(l+1))$.
///
/// Unreferenced vertices (zero mass, no edge) get the equation $u_i = 0$.
#[derive(Debug)]
pub struct ScreenedPoisson {
    pattern: LaplacianPattern,
    matrix: SparseMatrix,
    chol: SpdCholesky,
    mass: Vec<f64>,
    diag: Vec<f64>,
    pinned: Vec<usize>,
    t: f64,
}

fn check_t(t: f64) -> Result<()> {
    if t > 0.0 && t.is_finite() {
        Ok(())
    } else {
        Err(Error::arg(
            "t",
            format!(
                "must be positive and finite, got {t} (t = 0 leaves M alone; the pure Poisson problem is `Poisson`; t < 0 makes M + tL indefinite)"
            ),
        ))
    }
}

impl ScreenedPoisson {
    /// Assemble and factor $M + tL$.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] when `t` is not positive and finite, when `mass` is not positive
    /// on a referenced vertex (naming it), or on a length mismatch; [`Error::NotPositiveDefinite`]
    /// from the factorisation (e.g. weights that make L indefinite, such as clamped cotangents of
    /// degenerate faces).
    pub fn new(
        topo: &Topology,
        edge_weights: &[f64],
        mass: &[f64],
        t: f64,
        options: CholeskyOptions,
    ) -> Result<ScreenedPoisson> {
        Self::build(topo, edge_weights, mass, t, |m| {
            SpdCholesky::new(m, options)
        })
    }

    /// Like [`ScreenedPoisson::new`] but reusing a symbolic analysis made for this topology's
    /// pattern (e.g. from another `ScreenedPoisson` on the same mesh).
    ///
    /// # Errors
    /// As [`ScreenedPoisson::new`]; [`Error::InvalidArgument`] if `symbolic` is for another
    /// pattern.
    pub fn with_symbolic(
        topo: &Topology,
        symbolic: SymbolicAnalysis,
        edge_weights: &[f64],
        mass: &[f64],
        t: f64,
    ) -> Result<ScreenedPoisson> {
        Self::build(topo, edge_weights, mass, t, |m| {
            SpdCholesky::with_symbolic(symbolic, m)
        })
    }

    /// Check the inputs, assemble $M + tL$ and factor it with `factor`.
    fn build(
        topo: &Topology,
        edge_weights: &[f64],
        mass: &[f64],
        t: f64,
        factor: impl FnOnce(&SparseMatrix) -> Result<SpdCholesky>,
    ) -> Result<ScreenedPoisson> {
        check_t(t)?;
        check_weights(topo.n_edges(), edge_weights)?;
        let pinned = check_mass(topo, mass)?;
        let pattern = LaplacianPattern::new(topo);
        let diag = pinned_diag(mass, &pinned);
        let matrix = pattern.assemble_shifted(&diag, t, edge_weights);
        let chol = factor(&matrix)?;
        Ok(ScreenedPoisson {
            pattern,
            matrix,
            chol,
            mass: mass.to_vec(),
            diag,
            pinned,
            t,
        })
    }

    /// New weights, mass and `t` on the same mesh: refill the matrix in place and refactor,
    /// reusing the symbolic analysis (no reallocation).
    ///
    /// # Errors
    /// As [`ScreenedPoisson::new`]. The set of unreferenced vertices must stay the same.
    pub fn update(&mut self, edge_weights: &[f64], mass: &[f64], t: f64) -> Result<()> {
        check_t(t)?;
        check_weights(self.pattern_edges(), edge_weights)?;
        if mass.len() != self.mass.len() {
            return Err(Error::arg("mass", "length changed"));
        }
        for (i, &m) in mass.iter().enumerate() {
            let pinned = self.pinned.binary_search(&i).is_ok();
            if !(pinned || (m > 0.0 && m.is_finite())) {
                return Err(Error::arg(
                    "mass",
                    format!("vertex {i} has mass {m}; a positive mass is needed"),
                ));
            }
        }
        self.mass.copy_from_slice(mass);
        self.diag = pinned_diag(mass, &self.pinned);
        self.t = t;
        self.pattern
            .refill_shifted(&self.diag, t, edge_weights, &mut self.matrix);
        self.chol.refactor(&self.matrix)
    }

    fn pattern_edges(&self) -> usize {
        // Each edge stores two off-diagonal entries.
        (self.pattern.nnz() - self.pattern.dim()) / 2
    }

    /// Solve $(M + tL)u = Mf$ for every column of `f` (V×k, pointwise values) at once.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a wrong number of rows or a non-finite entry.
    pub fn solve(&self, f: MatRef<'_, f64>) -> Result<Mat<f64>> {
        check_rhs(self.mass.len(), f)?;
        let mut b = Mat::from_fn(f.nrows(), f.ncols(), |i, j| self.mass[i] * f[(i, j)]);
        for &p in &self.pinned {
            for j in 0..b.ncols() {
                b[(p, j)] = 0.0;
            }
        }
        self.chol.solve_in_place(b.as_mut());
        Ok(b)
    }

    /// Heat diffusion by `steps` implicit (backward Euler) steps of length $t$:
    /// $u_{k+1} = (M + tL)^{-1}Mu_k$, $u_0 = f$ (V×k, pointwise), approximating
    /// $\exp(-T M^{-1}L) f$ at $T = $ `steps`·t to first order in $t$, reusing the
    /// factorisation for every step and every column. Unconditionally stable.
    ///
    /// # Errors
    /// As [`ScreenedPoisson::solve`].
    pub fn heat_diffusion(&self, f: MatRef<'_, f64>, steps: usize) -> Result<Mat<f64>> {
        check_rhs(self.mass.len(), f)?;
        let mut u = f.to_owned();
        for _ in 0..steps {
            u = self.solve(u.as_ref())?;
        }
        Ok(u)
    }

    /// Solve $(M + tL)u = b$ for a weak (already integrated) right-hand side `b` (V×k).
    /// Unreferenced vertices get $u_i = b_i$.
    ///
    /// # Errors
    /// As [`ScreenedPoisson::solve`].
    pub fn solve_weak(&self, b: MatRef<'_, f64>) -> Result<Mat<f64>> {
        check_rhs(self.mass.len(), b)?;
        let mut x = b.to_owned();
        self.chol.solve_in_place(x.as_mut());
        Ok(x)
    }

    /// The assembled matrix $M + tL$ (with unit diagonal at unreferenced vertices).
    pub fn matrix(&self) -> &SparseMatrix {
        &self.matrix
    }

    /// The factorisation.
    pub fn cholesky(&self) -> &SpdCholesky {
        &self.chol
    }

    /// The diagonal mass in use.
    pub fn mass(&self) -> &[f64] {
        &self.mass
    }

    /// The screening parameter $t$.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Unreferenced vertices, pinned to $u = 0$.
    pub fn pinned(&self) -> &[usize] {
        &self.pinned
    }
}

fn pinned_diag(mass: &[f64], pinned: &[usize]) -> Vec<f64> {
    let mut d = mass.to_vec();
    for &p in pinned {
        d[p] = 1.0;
    }
    d
}

/// The Poisson problem $L u = M(f - \bar f)$ with $\int u = \mathbf 1^\top M u = 0$ on every
/// connected component, for a positive diagonal mass $M$ and $L = d_0^\top\operatorname{diag}(w)d_0$.
///
/// L is singular (constants on each component are its null space), so this type never
/// factors it: one vertex per component is pinned (its row and column replaced by the
/// identity, on the same pattern), which leaves a symmetric positive definite matrix for a
/// connected component with positive weights; the right-hand side is made compatible by removing
/// the mass-weighted mean $\bar f = \sum_i M_i f_i / \sum_i M_i$ per component, and the solution
/// is shifted to zero mass-weighted mean. Pointwise this is $-\Delta u = f - \bar f$ (Neumann
/// conditions on a boundary).
///
/// Unreferenced vertices get $u_i = 0$.
#[derive(Debug)]
pub struct Poisson {
    chol: SpdCholesky,
    mass: Vec<f64>,
    /// Component of each vertex (`usize::MAX` for unreferenced).
    component: Vec<usize>,
    pins: Vec<usize>,
    n_components: usize,
}

impl Poisson {
    /// Assemble L with one pinned vertex per component and factor it.
    ///
    /// # Errors
    /// As [`ScreenedPoisson::new`] (minus `t`).
    pub fn new(
        topo: &Topology,
        edge_weights: &[f64],
        mass: &[f64],
        options: CholeskyOptions,
    ) -> Result<Poisson> {
        check_weights(topo.n_edges(), edge_weights)?;
        let unreferenced = check_mass(topo, mass)?;
        let n = topo.n_vertices();
        let nc = topo.n_components();
        let mut component = vec![usize::MAX; n];
        let mut pins = vec![usize::MAX; nc];
        for (v, c) in component.iter_mut().enumerate() {
            if let Some(k) = topo.vertex_component(v) {
                *c = k;
                if pins[k] == usize::MAX {
                    pins[k] = v;
                }
            }
        }
        let pattern = LaplacianPattern::new(topo);
        let mut matrix = pattern.assemble(edge_weights);
        let mut identity_rows: Vec<usize> =
            pins.iter().copied().filter(|&p| p != usize::MAX).collect();
        identity_rows.extend(unreferenced);
        identity_rows.sort_unstable();
        let is_pinned = {
            let mut b = vec![false; n];
            for &p in &identity_rows {
                b[p] = true;
            }
            b
        };
        // Replace pinned rows and columns by the identity, keeping the pattern (zeros stay
        // stored): column j's entries in pinned rows, and every entry of a pinned column.
        let col_ptr = matrix.symbolic().col_ptr().to_vec();
        let row_idx = matrix.symbolic().row_idx().to_vec();
        let vals = matrix.val_mut();
        for j in 0..n {
            for p in col_ptr[j]..col_ptr[j + 1] {
                let i = row_idx[p];
                if is_pinned[j] || is_pinned[i] {
                    vals[p] = if i == j { 1.0 } else { 0.0 };
                }
            }
        }
        let chol = SpdCholesky::new(&matrix, options)?;
        Ok(Poisson {
            chol,
            mass: mass.to_vec(),
            component,
            pins: identity_rows,
            n_components: nc,
        })
    }

    /// Per-component mass-weighted means of column `j` of `x`.
    fn means(&self, x: MatRef<'_, f64>, j: usize) -> Vec<f64> {
        let mut s = vec![0.0; self.n_components];
        let mut w = vec![0.0; self.n_components];
        for i in 0..x.nrows() {
            let c = self.component[i];
            if c != usize::MAX {
                s[c] += self.mass[i] * x[(i, j)];
                w[c] += self.mass[i];
            }
        }
        s.iter().zip(&w).map(|(s, w)| s / w).collect()
    }

    /// Solve for every column of `f` (V×k, pointwise values) at once: the $u$ with
    /// $Lu = M(f - \bar f)$ and zero mass-weighted mean per component.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a wrong number of rows or a non-finite entry.
    pub fn solve(&self, f: MatRef<'_, f64>) -> Result<Mat<f64>> {
        check_rhs(self.mass.len(), f)?;
        let n = f.nrows();
        let mut b = Mat::<f64>::zeros(n, f.ncols());
        for j in 0..f.ncols() {
            let mean = self.means(f, j);
            for i in 0..n {
                let c = self.component[i];
                if c != usize::MAX {
                    b[(i, j)] = self.mass[i] * (f[(i, j)] - mean[c]);
                }
            }
            for &p in &self.pins {
                b[(p, j)] = 0.0;
            }
        }
        self.chol.solve_in_place(b.as_mut());
        for j in 0..b.ncols() {
            let mean = self.means(b.as_ref(), j);
            for i in 0..n {
                let c = self.component[i];
                if c != usize::MAX {
                    b[(i, j)] -= mean[c];
                }
            }
        }
        Ok(b)
    }

    /// The pinned vertices (one per component, and the unreferenced ones).
    pub fn pinned(&self) -> &[usize] {
        &self.pins
    }
}

//! The Hodge decomposition of a 1-form, $\omega = d_0\alpha + \star_1^{-1}d_1^\top\tilde\beta +
//! \gamma$: exact, coexact and harmonic parts from two sparse Cholesky solves.

use super::hodge_laplacian::{WeightSigns, product, transpose};
use crate::error::{Error, Result};
use crate::operators::SparseMatrix;
use crate::solve::{CholeskyOptions, Poisson, SpdCholesky};
use crate::topology::Topology;
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::{Accum, Mat, MatRef, Par};

/// Add `context` (the ⋆1 sign count and the remedy) to a solver error caused by weights that
/// are not positive.
fn with_weights(e: Error, signs: WeightSigns, what: &str) -> Error {
    match (e, signs.warning()) {
        (Error::NotPositiveDefinite { details }, Some(w)) => Error::Numerical {
            operation: what.into(),
            message: format!("the system is not positive definite ({details}): {w}"),
        },
        (e, _) => e,
    }
}

/// The exact-part solver: $L\alpha = d_0^\top\star_1\omega$ on the crate's [`Poisson`] problem
/// (one vertex pinned per component) with a unit mass, so that $\alpha$ has zero (plain) mean
/// on every component. Shared by [`HodgeDecomposer`] and the harmonic basis.
#[derive(Debug)]
pub struct ExactSolver {
    poisson: Poisson,
    d0: SparseMatrix,
    weights: Vec<f64>,
    signs: WeightSigns,
}

impl ExactSolver {
    /// Factor L (with the cotan `weights`, the diagonal of ⋆1) for the exact part.
    ///
    /// # Errors
    /// Those of [`Poisson::new`]; a factorisation that fails where some weight is not
    /// positive is reported as [`Error::Numerical`] with the ⋆1 sign count.
    pub fn new(
        topo: &Topology,
        d0: &SparseMatrix,
        weights: &[f64],
        options: CholeskyOptions,
    ) -> Result<ExactSolver> {
        let signs = WeightSigns::of(weights);
        let unit = vec![1.0; topo.n_vertices()];
        let poisson = Poisson::new(topo, weights, &unit, options)
            .map_err(|e| with_weights(e, signs, "exact part (L alpha = d0^T *1 omega)"))?;
        Ok(ExactSolver {
            poisson,
            d0: d0.clone(),
            weights: weights.to_vec(),
            signs,
        })
    }

    /// The ⋆1 sign count of the weights.
    pub fn weight_signs(&self) -> WeightSigns {
        self.signs
    }

    /// The potentials α (V×k) of the exact parts of the columns of `omega` (E×k): $L\alpha =
    /// d_0^\top\star_1\omega$, zero mean per component. The exact part is $d_0\alpha$.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a wrong number of rows or a non-finite entry.
    pub fn potential(&self, omega: MatRef<'_, f64>) -> Result<Mat<f64>> {
        let ne = self.weights.len();
        if omega.nrows() != ne {
            return Err(Error::arg(
                "omega",
                format!("has {} rows, the mesh has {ne} edges", omega.nrows()),
            ));
        }
        let weighted = Mat::from_fn(ne, omega.ncols(), |e, j| self.weights[e] * omega[(e, j)]);
        let mut b = Mat::zeros(self.d0.ncols(), omega.ncols());
        sparse_dense_matmul(
            b.as_mut(),
            Accum::Replace,
            self.d0.as_ref().transpose(),
            weighted.as_ref(),
            1.0,
            Par::Seq,
        );
        self.poisson.solve(b.as_ref())
    }

    /// $d_0\alpha$ (E×k).
    pub fn exact(&self, alpha: MatRef<'_, f64>) -> Mat<f64> {
        let mut out = Mat::zeros(self.d0.nrows(), alpha.ncols());
        sparse_dense_matmul(
            out.as_mut(),
            Accum::Replace,
            self.d0.as_ref(),
            alpha,
            1.0,
            Par::Seq,
        );
        out
    }
}

/// The parts of one 1-form, from [`HodgeDecomposer::decompose`].
#[derive(Debug, Clone)]
pub struct HodgeDecomposition {
    /// $d_0\alpha$ (length E).
    pub exact: Vec<f64>,
    /// $\star_1^{-1}d_1^\top\tilde\beta$ (length E).
    pub coexact: Vec<f64>,
    /// $\gamma = \omega - d_0\alpha - \star_1^{-1}d_1^\top\tilde\beta$ (length E).
    pub harmonic: Vec<f64>,
    /// The vertex potential α (length V, zero mean on each component).
    pub alpha: Vec<f64>,
    /// The face potential $\tilde\beta$ (length F; 0 at the pinned face of each closed
    /// component). It is the pointwise value per face of the 2-form $\beta = \star_2^{-1}
    /// \tilde\beta$ (integrated: $A_f\tilde\beta_f$), so that the coexact part is $\delta\beta
    /// = \star_1^{-1}d_1^\top\star_2\beta$.
    pub beta: Vec<f64>,
    /// The signed ⋆1 norms $\operatorname{sign}(q)\sqrt{|q|}$, $q = x^\top\star_1 x$, of ω,
    /// the exact, coexact and harmonic parts (in that order). Where every cotan weight is
    /// positive these are norms and the last three squared add up to the first; otherwise q
    /// can be negative (see [`WeightSigns`]).
    pub norms: [f64; 4],
    /// The ⋆1 sign count of the mesh.
    pub weight_signs: WeightSigns,
}

/// The signed ⋆1 norm of `x` (see [`HodgeDecomposition::norms`]).
pub fn star1_norm(weights: &[f64], x: &[f64]) -> f64 {
    let q: f64 = weights.iter().zip(x).map(|(w, v)| w * v * v).sum();
    q.signum() * q.abs().sqrt()
}

/// The ⋆1 inner product $x^\top\star_1 y$ (an inner product only where every weight is
/// positive).
pub fn star1_dot(weights: &[f64], x: &[f64], y: &[f64]) -> f64 {
    weights
        .iter()
        .zip(x)
        .zip(y)
        .map(|((w, a), b)| w * a * b)
        .sum()
}

/// The two factorisations of the Hodge decomposition of 1-forms, made once for a mesh and
/// reused for every 1-form.
///
/// For a 1-form ω (one value per edge, the integral along the edge tail → head):
/// - **exact**: $d_0\alpha$ with $L\alpha = d_0^\top\star_1\omega$ (the crate's [`Poisson`]
///   on L, one vertex pinned per component, α of zero mean per component);
/// - **coexact**: $\star_1^{-1}d_1^\top\tilde\beta$ with $d_1\star_1^{-1}d_1^\top\tilde\beta
///   = d_1\omega$, an F×F system on the dual graph (edge weights $1/w_e$). On a closed
///   orientable component, $d_1^\top\mathbf 1 = 0$ (each edge appears in its two faces with
///   opposite signs), so the constants are its null space and $\mathbf 1^\top d_1\omega = 0$
///   makes the right-hand side compatible: one face per such component is pinned
///   ($\tilde\beta = 0$ there), which leaves a positive definite system (for positive
///   weights) without changing $\star_1^{-1}d_1^\top\tilde\beta$. A component with boundary
///   (or not orientable) has no such null space and nothing is pinned;
/// - **harmonic**: $\gamma = \omega - d_0\alpha - \star_1^{-1}d_1^\top\tilde\beta$.
///
/// Then, exactly up to the solves' rounding, $d_0^\top\star_1\gamma = 0$ (co-closed) and
/// $d_1\gamma = 0$ (closed), and the three parts are pairwise ⋆1-orthogonal:
/// $\langle d_0\alpha, \star_1^{-1}d_1^\top\tilde\beta\rangle_{\star_1} = \alpha^\top(d_1d_0)^\top
/// \tilde\beta = 0$, $\langle d_0\alpha,\gamma\rangle = \alpha^\top d_0^\top\star_1\gamma = 0$,
/// $\langle\star_1^{-1}d_1^\top\tilde\beta,\gamma\rangle = \tilde\beta^\top d_1\gamma = 0$. On a
/// surface with boundary α has Neumann conditions and the harmonic part lies in the
/// $(2g + b - 1)$-dimensional space of closed and co-closed forms.
///
/// The coexact solve needs ⋆1⁻¹ (every cotan weight non-zero) and both factorisations need
/// positive definite systems: where weights are negative (obtuse triangles) the ⋆1 "inner
/// product" is indefinite, the orthogonality above is that of an indefinite form, and a
/// factorisation may fail (reported with the sign count; use a Delaunay mesh).
#[derive(Debug)]
pub struct HodgeDecomposer {
    exact: ExactSolver,
    d1: SparseMatrix,
    inv_weights: Vec<f64>,
    faces: SpdCholesky,
    pinned_faces: Vec<usize>,
}

impl HodgeDecomposer {
    /// Factor both systems. `d0`, `d1` are the crate's operators of `topo`, `weights` the
    /// cotan weights (⋆1's diagonal).
    ///
    /// # Errors
    /// [`Error::Numerical`] naming the first edge of zero cotan weight (⋆1⁻¹ does not exist);
    /// the errors of [`ExactSolver::new`] and [`SpdCholesky::new`] (a system that is not
    /// positive definite, reported with the ⋆1 sign count).
    pub fn new(
        topo: &Topology,
        d0: &SparseMatrix,
        d1: &SparseMatrix,
        weights: &[f64],
        options: CholeskyOptions,
    ) -> Result<HodgeDecomposer> {
        let inv_weights = crate::operators::invert_diagonal(weights, "edge", |_| false)
            .map_err(|e| match e {
                Error::Numerical { message, .. } => Error::Numerical {
                    operation: "coexact part (needs the inverse of *1)".into(),
                    message: format!(
                        "{message}; a zero cotan weight (two right angles) has no inverse: use a mesh without right triangles on both sides of an edge"
                    ),
                },
                e => e,
            })?;
        let exact = ExactSolver::new(topo, d0, weights, options)?;
        let signs = exact.weight_signs();
        // d1 ⋆1⁻¹ d1ᵀ on the dual graph.
        let mut scaled = d1.clone();
        {
            let ncols = scaled.ncols();
            let col_ptr = scaled.symbolic().col_ptr().to_vec();
            let vals = scaled.val_mut();
            for e in 0..ncols {
                for v in &mut vals[col_ptr[e]..col_ptr[e + 1]] {
                    *v *= inv_weights[e];
                }
            }
        }
        let mut matrix = product(&scaled, &transpose(d1));
        let pinned_faces = pinned_faces(topo);
        let nf = topo.n_faces();
        let mut is_pinned = vec![false; nf];
        for &f in &pinned_faces {
            is_pinned[f] = true;
        }
        let col_ptr = matrix.symbolic().col_ptr().to_vec();
        let row_idx = matrix.symbolic().row_idx().to_vec();
        let vals = matrix.val_mut();
        for j in 0..nf {
            for p in col_ptr[j]..col_ptr[j + 1] {
                let i = row_idx[p];
                if is_pinned[i] || is_pinned[j] {
                    vals[p] = if i == j { 1.0 } else { 0.0 };
                }
            }
        }
        let faces = SpdCholesky::new(&matrix, options)
            .map_err(|e| with_weights(e, signs, "coexact part (d1 *1^-1 d1^T beta = d1 omega)"))?;
        Ok(HodgeDecomposer {
            exact,
            d1: d1.clone(),
            inv_weights,
            faces,
            pinned_faces,
        })
    }

    /// The exact-part solver (shared with the harmonic basis).
    pub fn exact_solver(&self) -> &ExactSolver {
        &self.exact
    }

    /// The faces pinned to $\tilde\beta = 0$, one per closed orientable component.
    pub fn pinned_faces(&self) -> &[usize] {
        &self.pinned_faces
    }

    /// Decompose the 1-form `omega` (length E).
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a length other than E or a non-finite entry (naming the
    /// edge).
    pub fn decompose(&self, omega: &[f64]) -> Result<HodgeDecomposition> {
        let ne = self.inv_weights.len();
        super::check_one_form(omega, ne)?;
        let om = MatRef::from_column_major_slice(omega, ne, 1);
        let alpha = self.exact.potential(om)?;
        let exact = self.exact.exact(alpha.as_ref());
        // d1 ω, pinned rows zero, then β̃.
        let nf = self.d1.nrows();
        let mut beta = Mat::zeros(nf, 1);
        sparse_dense_matmul(
            beta.as_mut(),
            Accum::Replace,
            self.d1.as_ref(),
            om,
            1.0,
            Par::Seq,
        );
        for &f in &self.pinned_faces {
            beta[(f, 0)] = 0.0;
        }
        self.faces.solve_in_place(beta.as_mut());
        let mut coexact = Mat::zeros(ne, 1);
        sparse_dense_matmul(
            coexact.as_mut(),
            Accum::Replace,
            self.d1.as_ref().transpose(),
            beta.as_ref(),
            1.0,
            Par::Seq,
        );
        let coexact: Vec<f64> = (0..ne)
            .map(|e| coexact[(e, 0)] * self.inv_weights[e])
            .collect();
        let exact: Vec<f64> = (0..ne).map(|e| exact[(e, 0)]).collect();
        let harmonic: Vec<f64> = (0..ne).map(|e| omega[e] - exact[e] - coexact[e]).collect();
        let w = &self.exact.weights;
        let norms = [
            star1_norm(w, omega),
            star1_norm(w, &exact),
            star1_norm(w, &coexact),
            star1_norm(w, &harmonic),
        ];
        Ok(HodgeDecomposition {
            alpha: (0..alpha.nrows()).map(|i| alpha[(i, 0)]).collect(),
            beta: (0..nf).map(|f| beta[(f, 0)]).collect(),
            exact,
            coexact,
            harmonic,
            norms,
            weight_signs: self.exact.signs,
        })
    }
}

/// The first face of every closed, manifold, consistently oriented component.
fn pinned_faces(topo: &Topology) -> Vec<usize> {
    let comps = topo.components();
    let mut done: Vec<bool> = comps
        .iter()
        .map(|c| !(c.boundary_edges == 0 && c.manifold && c.oriented))
        .collect();
    let mut out = Vec::new();
    for (f, fe) in topo.face_edges.iter().enumerate() {
        let c = topo
            .vertex_component(topo.edges[fe[0] as usize][0] as usize)
            .expect("a face's vertices are referenced");
        if !done[c] {
            done[c] = true;
            out.push(f);
        }
    }
    out
}

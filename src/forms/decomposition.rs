//! The Hodge decomposition of a 1-form, $\omega = d_0\alpha + \delta\beta + \gamma$: exact,
//! coexact and harmonic parts, orthogonal in the Whitney inner product (the default, valid on
//! every mesh) or in the diagonal ⋆1 (where every cotan weight is positive).

use super::cotree::TreeCotree;
use super::hodge_laplacian::{WeightSigns, product, transpose};
use crate::error::{Error, Result};
use crate::operators::SparseMatrix;
use crate::solve::{CholeskyOptions, Poisson, SpdCholesky};
use crate::topology::Topology;
use faer::linalg::solvers::Solve as _;
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::{Accum, Mat, MatRef, Par, Side};

/// Which inner product on 1-forms the decomposition and the harmonic forms are orthogonal in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OneFormProduct {
    /// The Whitney (Galerkin) mass matrix $M_1$ ([`super::whitney_mass1`]): positive definite
    /// on every mesh, obtuse triangles included; $d_0^\top M_1 d_0 = L$. The default.
    #[default]
    Whitney,
    /// The diagonal DEC ⋆1 (the cotan weights): an inner product only where every weight is
    /// positive (a Delaunay mesh); indefinite where some is negative, and the coexact solve
    /// needs ⋆1⁻¹ (no zero weight). See [`WeightSigns`].
    Diagonal,
}

impl OneFormProduct {
    /// The names [`std::str::FromStr`] takes.
    pub const NAMES: &'static [&'static str] = &["whitney", "diagonal"];

    /// `"whitney"` or `"diagonal"`.
    pub fn name(&self) -> &'static str {
        match self {
            OneFormProduct::Whitney => "whitney",
            OneFormProduct::Diagonal => "diagonal",
        }
    }
}

impl std::str::FromStr for OneFormProduct {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "whitney" => Ok(OneFormProduct::Whitney),
            "diagonal" => Ok(OneFormProduct::Diagonal),
            _ => Err(Error::arg(
                "inner product",
                format!("'{s}' is not one of whitney, diagonal"),
            )),
        }
    }
}

/// An inner product on 1-forms: the Whitney mass matrix or the diagonal ⋆1.
#[derive(Debug, Clone)]
pub enum OneFormMetric {
    /// $M_1$ (E×E, symmetric positive definite): [`super::whitney_mass1`].
    Whitney(SparseMatrix),
    /// ⋆1 = diag(cotan weights) (length E).
    Diagonal(Vec<f64>),
}

impl OneFormMetric {
    /// Which one.
    pub fn kind(&self) -> OneFormProduct {
        match self {
            OneFormMetric::Whitney(_) => OneFormProduct::Whitney,
            OneFormMetric::Diagonal(_) => OneFormProduct::Diagonal,
        }
    }

    /// The number of edges.
    pub fn n_edges(&self) -> usize {
        match self {
            OneFormMetric::Whitney(m) => m.nrows(),
            OneFormMetric::Diagonal(w) => w.len(),
        }
    }

    /// $Mx$ for every column of `x` (E×k).
    pub fn apply(&self, x: MatRef<'_, f64>) -> Mat<f64> {
        match self {
            OneFormMetric::Whitney(m) => {
                let mut out = Mat::zeros(m.nrows(), x.ncols());
                sparse_dense_matmul(out.as_mut(), Accum::Replace, m.as_ref(), x, 1.0, Par::Seq);
                out
            }
            OneFormMetric::Diagonal(w) => Mat::from_fn(w.len(), x.ncols(), |e, j| w[e] * x[(e, j)]),
        }
    }

    /// $x^\top M y$.
    pub fn dot(&self, x: &[f64], y: &[f64]) -> f64 {
        match self {
            OneFormMetric::Whitney(_) => {
                let my = self.apply(MatRef::from_column_major_slice(y, y.len(), 1));
                x.iter().enumerate().map(|(e, a)| a * my[(e, 0)]).sum()
            }
            OneFormMetric::Diagonal(w) => star1_dot(w, x, y),
        }
    }

    /// The signed norm $\operatorname{sign}(q)\sqrt{|q|}$, $q = x^\top M x$ (a norm for the
    /// Whitney metric; q can be negative for ⋆1 with negative weights).
    pub fn norm(&self, x: &[f64]) -> f64 {
        let q = self.dot(x, x);
        q.signum() * q.abs().sqrt()
    }
}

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

/// The exact-part solver: $L\alpha = d_0^\top M\omega$ on the crate's [`Poisson`] problem (one
/// vertex pinned per component) with a unit mass, so that $\alpha$ has zero (plain) mean on
/// every component; M is the inner product (for both choices $d_0^\top M d_0 = L$, the cotan
/// Laplacian). Shared by [`HodgeDecomposer`] and the harmonic basis.
#[derive(Debug)]
pub struct ExactSolver {
    poisson: Poisson,
    d0: SparseMatrix,
    metric: OneFormMetric,
    signs: WeightSigns,
}

impl ExactSolver {
    /// Factor L (with the cotan `weights`) for the exact part in the inner product `metric`.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] when `metric` is not E×E; those of [`Poisson::new`] (L is
    /// positive semidefinite on every mesh, so this fails only on degenerate input); a
    /// factorisation failure is reported as [`Error::Numerical`] with the ⋆1 sign count.
    pub fn new(
        topo: &Topology,
        d0: &SparseMatrix,
        weights: &[f64],
        metric: OneFormMetric,
        options: CholeskyOptions,
    ) -> Result<ExactSolver> {
        if metric.n_edges() != topo.n_edges() || weights.len() != topo.n_edges() {
            return Err(Error::arg(
                "metric",
                format!(
                    "is for {} edges, the mesh has {}",
                    metric.n_edges(),
                    topo.n_edges()
                ),
            ));
        }
        let signs = WeightSigns::of(weights);
        let unit = vec![1.0; topo.n_vertices()];
        let poisson = Poisson::new(topo, weights, &unit, options)
            .map_err(|e| with_weights(e, signs, "exact part (L alpha = d0^T M omega)"))?;
        Ok(ExactSolver {
            poisson,
            d0: d0.clone(),
            metric,
            signs,
        })
    }

    /// The ⋆1 sign count of the weights.
    pub fn weight_signs(&self) -> WeightSigns {
        self.signs
    }

    /// The inner product.
    pub fn metric(&self) -> &OneFormMetric {
        &self.metric
    }

    /// The potentials α (V×k) of the exact parts of the columns of `omega` (E×k): $L\alpha =
    /// d_0^\top M\omega$, zero mean per component. The exact part is $d_0\alpha$.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a wrong number of rows or a non-finite entry.
    pub fn potential(&self, omega: MatRef<'_, f64>) -> Result<Mat<f64>> {
        let ne = self.metric.n_edges();
        if omega.nrows() != ne {
            return Err(Error::arg(
                "omega",
                format!("has {} rows, the mesh has {ne} edges", omega.nrows()),
            ));
        }
        let weighted = self.metric.apply(omega);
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

    /// The co-closed representatives $\eta - d_0\alpha$ of the closed forms `eta` (E×k):
    /// M-orthogonal to every exact form.
    ///
    /// # Errors
    /// As [`ExactSolver::potential`].
    pub fn co_closed(&self, eta: &Mat<f64>) -> Result<Mat<f64>> {
        let mut out = eta.clone();
        if eta.ncols() > 0 {
            let alpha = self.potential(eta.as_ref())?;
            out -= self.exact(alpha.as_ref());
        }
        Ok(out)
    }
}

/// The parts of one 1-form, from [`HodgeDecomposer::decompose`].
#[derive(Debug, Clone)]
pub struct HodgeDecomposition {
    /// $d_0\alpha$ (length E).
    pub exact: Vec<f64>,
    /// $\delta\beta = M^{-1}d_1^\top\tilde\beta$ (length E), M the inner product ($M_1$ or ⋆1).
    pub coexact: Vec<f64>,
    /// $\gamma = \omega - d_0\alpha - \delta\beta$ (length E), closed and co-closed.
    pub harmonic: Vec<f64>,
    /// The vertex potential α (length V, zero mean on each component).
    pub alpha: Vec<f64>,
    /// The face potential $\tilde\beta$ (length F; 0 at the pinned face of each closed
    /// component), with $M\,\delta\beta = d_1^\top\tilde\beta$. It is the pointwise value per
    /// face of the 2-form $\beta = \star_2^{-1}\tilde\beta$ (integrated: $A_f\tilde\beta_f$), so
    /// that the coexact part is $\delta\beta = M^{-1}d_1^\top\star_2\beta$.
    pub beta: Vec<f64>,
    /// The norms in the inner product of ω, the exact, coexact and harmonic parts (in that
    /// order); the last three squared add up to the first. For the diagonal ⋆1 with some
    /// weight not positive these are signed, $\operatorname{sign}(q)\sqrt{|q|}$, $q =
    /// x^\top\star_1 x$, and q can be negative (see [`WeightSigns`]).
    pub norms: [f64; 4],
    /// The inner product used.
    pub product: OneFormProduct,
    /// The ⋆1 sign count of the mesh (what the diagonal inner product would be).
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

/// The coexact and harmonic machinery of each inner product.
#[derive(Debug)]
enum Parts {
    /// ⋆1: $d_1\star_1^{-1}d_1^\top\tilde\beta = d_1\omega$.
    Diagonal {
        inv_weights: Vec<f64>,
        faces: SpdCholesky,
    },
    /// $M_1$: γ is the $M_1$-orthogonal projection onto the co-closed representatives
    /// `harmonic` (E×k) of the tree–cotree cocycles; $\tilde\beta$ from $d_1^\top\tilde\beta
    /// = M_1\delta\beta$ by a sweep down the cotree.
    Whitney {
        trees: TreeCotree,
        harmonic: Mat<f64>,
        /// $M_1 H$ (E×k).
        mass_harmonic: Mat<f64>,
        /// Cholesky factor of the Gram matrix $H^\top M_1 H$ (k×k).
        gram: Option<faer::linalg::solvers::Llt<f64>>,
    },
}

/// The factorisations of the Hodge decomposition of 1-forms, made once for a mesh and reused
/// for every 1-form.
///
/// For a 1-form ω (one value per edge, the integral along the edge tail → head) and the inner
/// product M ([`OneFormMetric`]):
/// - **exact**: $d_0\alpha$ with $L\alpha = d_0^\top M\omega$ (the crate's [`Poisson`] on the
///   cotan L, one vertex pinned per component, α of zero mean per component; $d_0^\top M d_0
///   = L$ for both inner products);
/// - **harmonic** γ: closed ($d_1\gamma = 0$) and co-closed ($d_0^\top M\gamma = 0$);
/// - **coexact**: $\delta\beta = M^{-1}d_1^\top\tilde\beta$, M-orthogonal to every closed form.
///
/// **Whitney** ($M = M_1$, the default; every mesh without non-manifold edges or inconsistent
/// orientation): the harmonic space is spanned by the tree–cotree cocycles $\eta_i$
/// ([`TreeCotree`], closed, $2g + b - 1$ per component with b boundary loops) made co-closed,
/// $h_i = \eta_i - d_0a_i$ with $La_i = d_0^\top M_1\eta_i$ (still closed: $d_1d_0 = 0$);
/// γ is the $M_1$-orthogonal projection of $\omega - d_0\alpha$ onto their span (a k×k Gram
/// solve), and $\delta\beta = \omega - d_0\alpha - \gamma$, which is $M_1$-orthogonal to the
/// exact forms and to the $h_i$, hence to every closed form, so that $M_1\delta\beta$ lies in
/// the image of $d_1^\top$: $\tilde\beta$ solves $d_1^\top\tilde\beta = M_1\delta\beta$,
/// found by one sweep down the cotree ([`TreeCotree::integrate_dual`], 0 at one face per
/// closed component). No $M_1^{-1}$ and no ⋆1⁻¹ is needed, and only L is factored (positive
/// semidefinite on every mesh, obtuse or not).
///
/// **Diagonal** ($M = \star_1$): $\tilde\beta$ solves $d_1\star_1^{-1}d_1^\top\tilde\beta =
/// d_1\omega$, an F×F system on the dual graph with edge weights $1/w_e$ (one face pinned per
/// closed orientable component: $d_1^\top\mathbf 1 = 0$ there, and $\mathbf 1^\top d_1\omega =
/// 0$ makes it compatible), and $\gamma = \omega - d_0\alpha - \star_1^{-1}d_1^\top\tilde\beta$.
/// It needs ⋆1⁻¹ (no zero cotan weight) and a positive definite face system: where weights
/// are negative (obtuse triangles) the ⋆1 "inner product" is indefinite, the orthogonality is
/// that of an indefinite form, and a factorisation may fail (reported with the sign count:
/// use a Delaunay mesh). A non-orientable or non-manifold mesh is accepted here.
///
/// In both, up to the solves' rounding, the three parts are pairwise M-orthogonal:
/// $\langle d_0\alpha,\delta\beta\rangle = \alpha^\top(d_1d_0)^\top\tilde\beta = 0$,
/// $\langle d_0\alpha,\gamma\rangle = \alpha^\top d_0^\top M\gamma = 0$,
/// $\langle\delta\beta,\gamma\rangle = \tilde\beta^\top d_1\gamma = 0$. On a surface with
/// boundary α has Neumann conditions and the harmonic part lies in the $(2g + b - 1)$-
/// dimensional space of closed and co-closed forms.
#[derive(Debug)]
pub struct HodgeDecomposer {
    exact: ExactSolver,
    d1: SparseMatrix,
    parts: Parts,
    pinned_faces: Vec<usize>,
}

/// `matrix` with the rows and columns of `pinned` replaced by the identity's
/// ([`crate::solve::pin_identity`]).
fn pin(mut matrix: SparseMatrix, pinned: &[usize]) -> SparseMatrix {
    crate::solve::pin_identity(&mut matrix, pinned);
    matrix
}

impl HodgeDecomposer {
    /// Factor the systems. `d0`, `d1` are the crate's operators of `topo`, `weights` the cotan
    /// weights (⋆1's diagonal, those of L), `metric` the inner product.
    ///
    /// # Errors
    /// Whitney: [`Error::Unsupported`] for a non-manifold edge or an inconsistently oriented
    /// one (named; the diagonal inner product takes such meshes), [`Error::Numerical`] for a
    /// Gram matrix of the harmonic forms that is not positive definite (faces of zero area).
    /// Diagonal: [`Error::Numerical`] naming the first edge of zero cotan weight (⋆1⁻¹ does
    /// not exist), or a face-side system that is not positive definite (reported with the ⋆1
    /// sign count; [`SpdCholesky::new`]). Both: the errors of [`ExactSolver::new`].
    pub fn new(
        topo: &Topology,
        d0: &SparseMatrix,
        d1: &SparseMatrix,
        weights: &[f64],
        metric: OneFormMetric,
        options: CholeskyOptions,
    ) -> Result<HodgeDecomposer> {
        match metric {
            OneFormMetric::Diagonal(w) => Self::diagonal(topo, d0, d1, weights, w, options),
            OneFormMetric::Whitney(m) => Self::whitney(topo, d0, d1, weights, m, options),
        }
    }

    fn whitney(
        topo: &Topology,
        d0: &SparseMatrix,
        d1: &SparseMatrix,
        weights: &[f64],
        mass1: SparseMatrix,
        options: CholeskyOptions,
    ) -> Result<HodgeDecomposer> {
        let trees = TreeCotree::new(topo, d0).map_err(|e| match e {
            Error::Unsupported {
                operation,
                requirement,
                details,
            } => Error::Unsupported {
                operation: format!("{operation}, for the Whitney inner product"),
                requirement,
                details: format!("{details}; the diagonal inner product (*1) takes such meshes"),
            },
            e => e,
        })?;
        let exact = ExactSolver::new(topo, d0, weights, OneFormMetric::Whitney(mass1), options)?;
        let harmonic = exact.co_closed(&trees.cocycles(topo))?;
        let mass_harmonic = exact.metric.apply(harmonic.as_ref());
        let k = harmonic.ncols();
        let gram = if k > 0 {
            let g = harmonic.transpose() * &mass_harmonic;
            let g = Mat::from_fn(k, k, |i, j| 0.5 * (g[(i, j)] + g[(j, i)]));
            Some(
                g.llt(Side::Lower).map_err(|_| Error::Numerical {
                    operation: "harmonic part (Gram matrix of the harmonic basis)".into(),
                    message:
                        "the Gram matrix H^T M1 H is not positive definite (faces of zero area?)"
                            .into(),
                })?,
            )
        } else {
            None
        };
        let pinned_faces = trees.closed_roots();
        Ok(HodgeDecomposer {
            exact,
            d1: d1.clone(),
            parts: Parts::Whitney {
                trees,
                harmonic,
                mass_harmonic,
                gram,
            },
            pinned_faces,
        })
    }

    fn diagonal(
        topo: &Topology,
        d0: &SparseMatrix,
        d1: &SparseMatrix,
        weights: &[f64],
        star1: Vec<f64>,
        options: CholeskyOptions,
    ) -> Result<HodgeDecomposer> {
        let inv_weights = crate::operators::invert_diagonal(&star1, "edge", |_| false)
            .map_err(|e| match e {
                Error::Numerical { message, .. } => Error::Numerical {
                    operation: "coexact part (needs the inverse of *1)".into(),
                    message: format!(
                        "{message}; a zero cotan weight (two right angles) has no inverse: use the Whitney inner product, or a mesh without right triangles on both sides of an edge"
                    ),
                },
                e => e,
            })?;
        let exact = ExactSolver::new(topo, d0, weights, OneFormMetric::Diagonal(star1), options)?;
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
        let pinned_faces = pinned_faces(topo);
        let matrix = pin(product(&scaled, &transpose(d1)), &pinned_faces);
        let faces = SpdCholesky::new(&matrix, options)
            .map_err(|e| with_weights(e, signs, "coexact part (d1 *1^-1 d1^T beta = d1 omega)"))?;
        Ok(HodgeDecomposer {
            exact,
            d1: d1.clone(),
            parts: Parts::Diagonal { inv_weights, faces },
            pinned_faces,
        })
    }

    /// The exact-part solver (shared with the harmonic basis).
    pub fn exact_solver(&self) -> &ExactSolver {
        &self.exact
    }

    /// The inner product.
    pub fn product(&self) -> OneFormProduct {
        self.exact.metric.kind()
    }

    /// The faces pinned to $\tilde\beta = 0$, one per closed orientable component.
    pub fn pinned_faces(&self) -> &[usize] {
        &self.pinned_faces
    }

    /// The dimension of the harmonic space (`None` for the diagonal inner product, which does
    /// not build it): $2g + b - 1$ per component, 2g on a closed one.
    pub fn harmonic_dimension(&self) -> Option<usize> {
        match &self.parts {
            Parts::Whitney { harmonic, .. } => Some(harmonic.ncols()),
            Parts::Diagonal { .. } => None,
        }
    }

    /// `d1 x` (F×1), zero at the pinned faces, then solved by `faces`.
    fn face_potential(&self, faces: &SpdCholesky, x: MatRef<'_, f64>) -> Mat<f64> {
        let mut beta = Mat::zeros(self.d1.nrows(), 1);
        sparse_dense_matmul(
            beta.as_mut(),
            Accum::Replace,
            self.d1.as_ref(),
            x,
            1.0,
            Par::Seq,
        );
        for &f in &self.pinned_faces {
            beta[(f, 0)] = 0.0;
        }
        faces.solve_in_place(beta.as_mut());
        beta
    }

    /// Decompose the 1-form `omega` (length E).
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a length other than E or a non-finite entry (naming the
    /// edge).
    pub fn decompose(&self, omega: &[f64]) -> Result<HodgeDecomposition> {
        let ne = self.exact.metric.n_edges();
        super::check_one_form(omega, ne)?;
        let om = MatRef::from_column_major_slice(omega, ne, 1);
        let alpha = self.exact.potential(om)?;
        let exact_m = self.exact.exact(alpha.as_ref());
        let exact: Vec<f64> = (0..ne).map(|e| exact_m[(e, 0)]).collect();
        let (coexact, harmonic, beta) = match &self.parts {
            Parts::Diagonal { inv_weights, faces } => {
                let beta = self.face_potential(faces, om);
                let mut d1tb = Mat::zeros(ne, 1);
                sparse_dense_matmul(
                    d1tb.as_mut(),
                    Accum::Replace,
                    self.d1.as_ref().transpose(),
                    beta.as_ref(),
                    1.0,
                    Par::Seq,
                );
                let coexact: Vec<f64> = (0..ne).map(|e| d1tb[(e, 0)] * inv_weights[e]).collect();
                let harmonic: Vec<f64> =
                    (0..ne).map(|e| omega[e] - exact[e] - coexact[e]).collect();
                (coexact, harmonic, beta)
            }
            Parts::Whitney {
                trees,
                harmonic: h,
                mass_harmonic,
                gram,
            } => {
                let rest: Vec<f64> = (0..ne).map(|e| omega[e] - exact[e]).collect();
                let mut harmonic = vec![0.0; ne];
                if let Some(gram) = gram {
                    let r = MatRef::from_column_major_slice(&rest, ne, 1);
                    let c = gram.solve(mass_harmonic.transpose() * r);
                    let g = h * &c;
                    for (e, x) in harmonic.iter_mut().enumerate() {
                        *x = g[(e, 0)];
                    }
                }
                let coexact: Vec<f64> = (0..ne).map(|e| rest[e] - harmonic[e]).collect();
                let mc = self
                    .exact
                    .metric
                    .apply(MatRef::from_column_major_slice(&coexact, ne, 1));
                let x: Vec<f64> = (0..ne).map(|e| mc[(e, 0)]).collect();
                let b = trees.integrate_dual(&x);
                let beta = Mat::from_fn(b.len(), 1, |f, _| b[f]);
                (coexact, harmonic, beta)
            }
        };
        let m = &self.exact.metric;
        let norms = [
            m.norm(omega),
            m.norm(&exact),
            m.norm(&coexact),
            m.norm(&harmonic),
        ];
        Ok(HodgeDecomposition {
            alpha: (0..alpha.nrows()).map(|i| alpha[(i, 0)]).collect(),
            beta: (0..beta.nrows()).map(|f| beta[(f, 0)]).collect(),
            exact,
            coexact,
            harmonic,
            norms,
            product: m.kind(),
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
    for (f, fe) in topo.face_edges().iter().enumerate() {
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

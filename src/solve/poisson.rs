//! The two typed systems built on the Laplacian: screened Poisson $(M + tL)u = Mf$ and the pure
//! Poisson problem $Lu = M(f - \bar f)$ with $u$ of zero mean, each with or without fixed
//! values, on cotan edge weights or a user's matrix L.

use super::cholesky::{CholeskyOptions, Failure, SpdCholesky, SymbolicAnalysis};
use super::dirichlet::{Elimination, MatrixPattern, check_fixed, check_operator, check_values};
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

/// How the matrix $D + tL$ is assembled: from edge weights on the mesh's Laplacian pattern, or
/// from a user's matrix L.
#[derive(Debug)]
enum Assembly {
    Cotan(LaplacianPattern),
    Matrix(MatrixPattern),
}

impl Assembly {
    fn assemble(&self, diag: &[f64], t: f64, edge_weights: &[f64]) -> SparseMatrix {
        match self {
            Assembly::Cotan(p) => p.assemble_shifted(diag, t, edge_weights),
            Assembly::Matrix(p) => p.assemble(diag, t),
        }
    }

    fn refill(&self, diag: &[f64], t: f64, edge_weights: &[f64], m: &mut SparseMatrix) {
        match self {
            Assembly::Cotan(p) => p.refill_shifted(diag, t, edge_weights, m),
            Assembly::Matrix(p) => p.refill(diag, t, m),
        }
    }
}

/// The inactive vertices of a user's operator (zero mass, zero row), checked.
fn matrix_pins(l: &SparseMatrix, mass: &[f64]) -> Result<Vec<usize>> {
    let inactive = check_operator(l, mass)?;
    Ok((0..inactive.len()).filter(|&i| inactive[i]).collect())
}

/// The screened Poisson system $(M + tL)\,u = M f$, $t > 0$, for a positive diagonal mass $M$
/// (V×V) and either the Laplacian $L = d_0^\top \operatorname{diag}(w)\, d_0$ of the given edge
/// weights (the cotan weights for the cotan Laplacian; any weights that make $L$ positive
/// semidefinite) or any symmetric sparse matrix $L$ ([`ScreenedPoisson::from_matrix`]).
///
/// $M + tL$ is symmetric positive definite, so it is factored by sparse Cholesky once; the
/// factorisation is reused for every right-hand side and [`ScreenedPoisson::update`] refills
/// values on the same pattern, reusing the symbolic analysis.
///
/// Pointwise, $u - t\Delta u = f$: one backward-Euler step of the heat equation of length $t$.
/// On the unit sphere a spherical harmonic of degree $l$ ($-\Delta Y_l = l(l+1)Y_l$) gives
/// $u = f / (1 + t\,l(l+1))$.
///
/// **Fixed values** ([`ScreenedPoisson::with_fixed`], or `fixed` of
/// [`ScreenedPoisson::from_matrix`]): the unknowns of a vertex set $B$ are given; the others
/// solve $(M + tL)_{II}u_I = (Mf)_I - tL_{IB}u_B$ ([`ScreenedPoisson::solve_fixed`]). The
/// reduced pattern is analysed once; new values cost one solve, a new $t$ or new weights one
/// numeric refactorisation. As $t \to 0$ the free values tend to $f_I$, and the problem to the
/// interpolation of the data.
///
/// Unreferenced vertices (zero mass, no edge; for a matrix, zero mass and a zero row) get the
/// equation $u_i = 0$ unless they are fixed.
#[derive(Debug)]
pub struct ScreenedPoisson {
    assembly: Assembly,
    matrix: SparseMatrix,
    elim: Option<Elimination>,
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

/// How to factor: with new options, or on a given symbolic analysis.
enum Factor {
    Options(CholeskyOptions),
    Symbolic(SymbolicAnalysis),
}

impl Factor {
    fn run(self, m: &SparseMatrix) -> Result<SpdCholesky> {
        self.run_at(m).map_err(|f| f.error)
    }

    fn run_at(self, m: &SparseMatrix) -> std::result::Result<SpdCholesky, Failure> {
        match self {
            Factor::Options(o) => SpdCholesky::new_at(m, o),
            Factor::Symbolic(s) => SpdCholesky::with_symbolic_at(s, m),
        }
    }
}

/// A failure on the reduced system, its column mapped back to the vertex.
fn on_vertex(elim: Option<&Elimination>, mut f: Failure) -> Failure {
    if let (Some(e), Some(c)) = (elim, f.column) {
        f.column = Some(e.vertex(c));
    }
    f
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
        Self::cotan(topo, edge_weights, mass, t, &[], Factor::Options(options)).map_err(|f| f.error)
    }

    /// Like [`ScreenedPoisson::new`] but reusing a symbolic analysis made for this topology's
    /// pattern (e.g. [`crate::Surface::symbolic`], or from another `ScreenedPoisson` on the
    /// same mesh).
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
        Self::cotan(topo, edge_weights, mass, t, &[], Factor::Symbolic(symbolic))
            .map_err(|f| f.error)
    }

    /// As [`ScreenedPoisson::with_symbolic`], with the vertex of a failed pivot.
    pub(crate) fn with_symbolic_at(
        topo: &Topology,
        symbolic: SymbolicAnalysis,
        edge_weights: &[f64],
        mass: &[f64],
        t: f64,
    ) -> std::result::Result<ScreenedPoisson, Failure> {
        Self::cotan(topo, edge_weights, mass, t, &[], Factor::Symbolic(symbolic))
    }

    /// Like [`ScreenedPoisson::new`] with the vertices `fixed` given values at each solve
    /// ([`ScreenedPoisson::solve_fixed`]): the reduced system $(M + tL)_{II}$ of the free
    /// vertices is analysed and factored. An empty `fixed` is [`ScreenedPoisson::new`].
    ///
    /// # Errors
    /// As [`ScreenedPoisson::new`]; [`Error::InvalidArgument`] for a fixed index out of range,
    /// repeated, or when every vertex is fixed.
    pub fn with_fixed(
        topo: &Topology,
        edge_weights: &[f64],
        mass: &[f64],
        t: f64,
        fixed: &[usize],
        options: CholeskyOptions,
    ) -> Result<ScreenedPoisson> {
        Self::with_fixed_at(topo, edge_weights, mass, t, fixed, options).map_err(|f| f.error)
    }

    /// As [`ScreenedPoisson::with_fixed`], with the vertex of a failed pivot.
    pub(crate) fn with_fixed_at(
        topo: &Topology,
        edge_weights: &[f64],
        mass: &[f64],
        t: f64,
        fixed: &[usize],
        options: CholeskyOptions,
    ) -> std::result::Result<ScreenedPoisson, Failure> {
        Self::cotan(topo, edge_weights, mass, t, fixed, Factor::Options(options))
    }

    /// $(M + tL)u = Mf$ for a user's symmetric sparse `l` (V×V, both triangles stored, e.g. read
    /// from an `.npz` or `.mtx`) and diagonal `mass` (length V), with the vertices `fixed`
    /// (may be empty) given values at each solve. The checks are [`check_operator`]'s.
    ///
    /// # Errors
    /// As [`check_operator`] (size, finiteness, symmetry, mass, naming the entry) and
    /// [`ScreenedPoisson::with_fixed`]; [`Error::NotPositiveDefinite`] when $M + tL$ is not
    /// positive definite (e.g. an indefinite `l`).
    pub fn from_matrix(
        l: &SparseMatrix,
        mass: &[f64],
        t: f64,
        fixed: &[usize],
        options: CholeskyOptions,
    ) -> Result<ScreenedPoisson> {
        check_t(t)?;
        let pinned = matrix_pins(l, mass)?;
        let assembly = Assembly::Matrix(MatrixPattern::new(l));
        Self::build(
            assembly,
            &[],
            mass,
            pinned,
            t,
            fixed,
            Factor::Options(options),
        )
        .map_err(|f| f.error)
    }

    fn cotan(
        topo: &Topology,
        edge_weights: &[f64],
        mass: &[f64],
        t: f64,
        fixed: &[usize],
        factor: Factor,
    ) -> std::result::Result<ScreenedPoisson, Failure> {
        check_t(t)?;
        check_weights(topo.n_edges(), edge_weights)?;
        let pinned = check_mass(topo, mass)?;
        let assembly = Assembly::Cotan(LaplacianPattern::new(topo));
        Self::build(assembly, edge_weights, mass, pinned, t, fixed, factor)
    }

    /// Assemble $M + tL$, eliminate `fixed` and factor.
    fn build(
        assembly: Assembly,
        edge_weights: &[f64],
        mass: &[f64],
        pinned: Vec<usize>,
        t: f64,
        fixed: &[usize],
        factor: Factor,
    ) -> std::result::Result<ScreenedPoisson, Failure> {
        let diag = pinned_diag(mass, &pinned);
        let matrix = assembly.assemble(&diag, t, edge_weights);
        let (elim, chol) = if fixed.is_empty() {
            (None, factor.run_at(&matrix)?)
        } else {
            let at = check_fixed(matrix.nrows(), fixed)?;
            let mut e = Elimination::new(matrix.symbolic(), fixed, &at);
            let chol = factor
                .run_at(e.gather(matrix.val()))
                .map_err(|f| on_vertex(Some(&e), f))?;
            (Some(e), chol)
        };
        Ok(ScreenedPoisson {
            assembly,
            matrix,
            elim,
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
    /// [`Error::InvalidArgument`] for a system built from a matrix
    /// ([`ScreenedPoisson::from_matrix`]: use [`ScreenedPoisson::set_t`]).
    pub fn update(&mut self, edge_weights: &[f64], mass: &[f64], t: f64) -> Result<()> {
        self.update_at(edge_weights, mass, t).map_err(|f| f.error)
    }

    /// As [`ScreenedPoisson::update`], with the vertex of a failed pivot.
    pub(crate) fn update_at(
        &mut self,
        edge_weights: &[f64],
        mass: &[f64],
        t: f64,
    ) -> std::result::Result<(), Failure> {
        check_t(t)?;
        if matches!(self.assembly, Assembly::Matrix(_)) {
            return Err(Error::arg(
                "edge_weights",
                "this system was built from a matrix L, not from edge weights",
            )
            .into());
        }
        check_weights(self.pattern_edges(), edge_weights)?;
        if mass.len() != self.mass.len() {
            return Err(Error::arg("mass", "length changed").into());
        }
        for (i, &m) in mass.iter().enumerate() {
            let pinned = self.pinned.binary_search(&i).is_ok();
            if !(pinned || (m > 0.0 && m.is_finite())) {
                return Err(Error::arg(
                    "mass",
                    format!("vertex {i} has mass {m}; a positive mass is needed"),
                )
                .into());
            }
        }
        self.mass.copy_from_slice(mass);
        self.diag = pinned_diag(mass, &self.pinned);
        self.t = t;
        self.refactor(edge_weights)
    }

    /// A new screening `t` with the same L and mass: refill and refactor, reusing the symbolic
    /// analysis (of the reduced system, with fixed values).
    ///
    /// # Errors
    /// As [`ScreenedPoisson::new`] for `t` and the factorisation; [`Error::InvalidArgument`] for
    /// a system built from edge weights (use [`ScreenedPoisson::update`], which needs them).
    pub fn set_t(&mut self, t: f64) -> Result<()> {
        check_t(t)?;
        if matches!(self.assembly, Assembly::Cotan(_)) {
            return Err(Error::arg(
                "t",
                "this system was built from edge weights: use update(weights, mass, t)",
            ));
        }
        self.t = t;
        self.refactor(&[]).map_err(|f| f.error)
    }

    fn refactor(&mut self, edge_weights: &[f64]) -> std::result::Result<(), Failure> {
        self.assembly
            .refill(&self.diag, self.t, edge_weights, &mut self.matrix);
        match &mut self.elim {
            None => self.chol.refactor_at(&self.matrix),
            Some(e) => {
                let r = self.chol.refactor_at(e.gather(self.matrix.val()));
                r.map_err(|f| on_vertex(Some(e), f))
            }
        }
    }

    fn pattern_edges(&self) -> usize {
        // Each edge stores two off-diagonal entries.
        (self.matrix.val().len() - self.matrix.nrows()) / 2
    }

    fn no_fixed(&self) -> Result<()> {
        match &self.elim {
            None => Ok(()),
            Some(e) => Err(Error::arg(
                "values",
                format!(
                    "this system has {} fixed vertices: give their values to solve_fixed",
                    e.fixed().len()
                ),
            )),
        }
    }

    /// Solve $(M + tL)u = Mf$ for every column of `f` (V×k, pointwise values) at once.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a wrong number of rows or a non-finite entry, or when the
    /// system has fixed vertices (use [`ScreenedPoisson::solve_fixed`]).
    pub fn solve(&self, f: MatRef<'_, f64>) -> Result<Mat<f64>> {
        self.no_fixed()?;
        check_rhs(self.mass.len(), f)?;
        let mut b = self.weak_rhs(f);
        self.chol.solve_in_place(b.as_mut());
        Ok(b)
    }

    /// $Mf$, zero at unreferenced vertices.
    fn weak_rhs(&self, f: MatRef<'_, f64>) -> Mat<f64> {
        let mut b = Mat::from_fn(f.nrows(), f.ncols(), |i, j| self.mass[i] * f[(i, j)]);
        for &p in &self.pinned {
            for j in 0..b.ncols() {
                b[(p, j)] = 0.0;
            }
        }
        b
    }

    /// Solve with fixed values: $u_B$ = `values` (|B|×k, row r for the r-th vertex of
    /// [`ScreenedPoisson::fixed`]) and $(M + tL)_{II}u_I = (Mf)_I - tL_{IB}u_B$ for every
    /// column of `f` (V×k, pointwise). Returns u (V×k). Without fixed vertices `values` is
    /// 0×k and this is [`ScreenedPoisson::solve`].
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a wrong shape or a non-finite entry of `f` or `values`
    /// (naming the entry and its vertex).
    pub fn solve_fixed(&self, f: MatRef<'_, f64>, values: MatRef<'_, f64>) -> Result<Mat<f64>> {
        check_rhs(self.mass.len(), f)?;
        let Some(e) = &self.elim else {
            check_values(&[], values, f.ncols())?;
            return self.solve(f);
        };
        check_values(e.fixed(), values, f.ncols())?;
        let b = self.weak_rhs(f);
        let mut r = e.reduced_rhs(b.as_ref(), self.matrix.val(), values);
        self.chol.solve_in_place(r.as_mut());
        Ok(e.scatter(self.mass.len(), r.as_ref(), values))
    }

    /// Heat diffusion by `steps` implicit (backward Euler) steps of length $t$:
    /// $u_{k+1} = (M + tL)^{-1}Mu_k$, $u_0 = f$ (V×k, pointwise), approximating
    /// $\exp(-T M^{-1}L) f$ at $T = $ `steps`·t to first order in $t$, reusing the
    /// factorisation for every step and every column. Unconditionally stable.
    ///
    /// # Errors
    /// As [`ScreenedPoisson::solve`].
    pub fn heat_diffusion(&self, f: MatRef<'_, f64>, steps: usize) -> Result<Mat<f64>> {
        self.no_fixed()?;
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
        self.no_fixed()?;
        check_rhs(self.mass.len(), b)?;
        let mut x = b.to_owned();
        self.chol.solve_in_place(x.as_mut());
        Ok(x)
    }

    /// The assembled matrix $M + tL$ (with unit diagonal at unreferenced vertices), V×V, before
    /// any elimination.
    pub fn matrix(&self) -> &SparseMatrix {
        &self.matrix
    }

    /// The factorisation (of the reduced system when vertices are fixed).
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

    /// The fixed vertices, in the order of the rows of the values (empty without).
    pub fn fixed(&self) -> &[usize] {
        self.elim.as_ref().map_or(&[], |e| e.fixed())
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
/// connected component, for a positive diagonal mass $M$ and $L = d_0^\top\operatorname{diag}(w)d_0$
/// (or any symmetric sparse L: [`Poisson::from_matrix`]); or, with fixed values, the Dirichlet
/// problem $L_{II}u_I = (Mf)_I - L_{IB}u_B$.
///
/// L is singular (constants on each component are its null space), so this type never
/// factors it: one vertex per component is pinned (its row and column replaced by the
/// identity, on the same pattern), which leaves a symmetric positive definite matrix for a
/// connected component with positive weights; the right-hand side is made compatible by removing
/// the mass-weighted mean $\bar f = \sum_i M_i f_i / \sum_i M_i$ per component, and the solution
/// is shifted to zero mass-weighted mean. Pointwise this is $-\Delta u = f - \bar f$ (Neumann
/// conditions on a boundary).
///
/// **Fixed values** ([`Poisson::with_fixed`]): the fixed vertices $B$ set the constant, so
/// there is no mean condition and $f$ is used as given: $L_{II}u_I = (Mf)_I - L_{IB}u_B$
/// ([`Poisson::solve_fixed`]); with $f = 0$ this is harmonic interpolation of the values
/// ([`Poisson::harmonic`]). Every connected component needs a fixed vertex. On a flat mesh with
/// the boundary fixed to a linear function, $u$ is that function to rounding (the cotan
/// Laplacian is exact on linear functions).
///
/// Unreferenced vertices get $u_i = 0$ unless fixed.
#[derive(Debug)]
pub struct Poisson {
    chol: SpdCholesky,
    mass: Vec<f64>,
    /// Component of each vertex (`usize::MAX` for unreferenced).
    component: Vec<usize>,
    pins: Vec<usize>,
    n_components: usize,
    /// With fixed values: the elimination and the matrix L it reads (unit diagonal at
    /// unreferenced vertices).
    fixed: Option<(Elimination, SparseMatrix)>,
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
        Self::cotan(topo, edge_weights, mass, &[], Factor::Options(options))
    }

    /// Like [`Poisson::new`] but reusing a symbolic analysis made for this topology's pattern
    /// (e.g. [`crate::Surface::symbolic`]): the pinned rows keep the pattern.
    ///
    /// # Errors
    /// As [`Poisson::new`]; [`Error::InvalidArgument`] if `symbolic` is for another pattern.
    pub fn with_symbolic(
        topo: &Topology,
        symbolic: SymbolicAnalysis,
        edge_weights: &[f64],
        mass: &[f64],
    ) -> Result<Poisson> {
        Self::cotan(topo, edge_weights, mass, &[], Factor::Symbolic(symbolic))
    }

    /// The Dirichlet problem with the vertices `fixed` given values at each solve
    /// ([`Poisson::solve_fixed`], [`Poisson::harmonic`]). An empty `fixed` is [`Poisson::new`].
    ///
    /// # Errors
    /// As [`Poisson::new`]; [`Error::InvalidArgument`] for a fixed index out of range or
    /// repeated, when every vertex is fixed, or when a connected component has no fixed vertex
    /// (naming a vertex of it).
    pub fn with_fixed(
        topo: &Topology,
        edge_weights: &[f64],
        mass: &[f64],
        fixed: &[usize],
        options: CholeskyOptions,
    ) -> Result<Poisson> {
        Self::cotan(topo, edge_weights, mass, fixed, Factor::Options(options))
    }

    /// [`Poisson::with_fixed`] (or, with an empty `fixed`, [`Poisson::new`]) for a user's
    /// symmetric sparse `l` (V×V, both triangles stored) and diagonal `mass`; the components
    /// are those of the graph of L's non-zero off-diagonal entries.
    ///
    /// # Errors
    /// As [`check_operator`] and [`Poisson::with_fixed`]; [`Error::NotPositiveDefinite`] when
    /// the pinned or reduced L is not positive definite.
    pub fn from_matrix(
        l: &SparseMatrix,
        mass: &[f64],
        fixed: &[usize],
        options: CholeskyOptions,
    ) -> Result<Poisson> {
        let pinned = matrix_pins(l, mass)?;
        let pattern = MatrixPattern::new(l);
        let (label, nc) = pattern.components();
        // Inactive vertices are their own (isolated) components: drop those labels.
        let mut renumber = vec![usize::MAX; nc];
        let mut n_components = 0;
        let component = (0..label.len())
            .map(|v| {
                if pinned.binary_search(&v).is_ok() {
                    return usize::MAX;
                }
                let c = &mut renumber[label[v]];
                if *c == usize::MAX {
                    *c = n_components;
                    n_components += 1;
                }
                *c
            })
            .collect();
        let diag = pinned_diag(&vec![0.0; mass.len()], &pinned);
        let matrix = pattern.assemble(&diag, 1.0);
        Self::build(
            matrix,
            mass,
            pinned,
            component,
            n_components,
            fixed,
            Factor::Options(options),
        )
    }

    fn cotan(
        topo: &Topology,
        edge_weights: &[f64],
        mass: &[f64],
        fixed: &[usize],
        factor: Factor,
    ) -> Result<Poisson> {
        check_weights(topo.n_edges(), edge_weights)?;
        let unreferenced = check_mass(topo, mass)?;
        let component = (0..topo.n_vertices())
            .map(|v| topo.vertex_component(v).unwrap_or(usize::MAX))
            .collect();
        let pattern = LaplacianPattern::new(topo);
        let matrix = if fixed.is_empty() {
            pattern.assemble(edge_weights)
        } else {
            let diag = pinned_diag(&vec![0.0; mass.len()], &unreferenced);
            pattern.assemble_shifted(&diag, 1.0, edge_weights)
        };
        Self::build(
            matrix,
            mass,
            unreferenced,
            component,
            topo.n_components(),
            fixed,
            factor,
        )
    }

    /// Factor L with pins (no `fixed`) or eliminate `fixed` from it. `matrix` is L (with unit
    /// diagonal at unreferenced vertices when `fixed` is not empty).
    fn build(
        mut matrix: SparseMatrix,
        mass: &[f64],
        unreferenced: Vec<usize>,
        component: Vec<usize>,
        nc: usize,
        fixed: &[usize],
        factor: Factor,
    ) -> Result<Poisson> {
        let n = matrix.nrows();
        if !fixed.is_empty() {
            let at = check_fixed(n, fixed)?;
            let mut held = vec![false; nc];
            for &v in fixed {
                if component[v] != usize::MAX {
                    held[component[v]] = true;
                }
            }
            if let Some(c) = held.iter().position(|&h| !h) {
                let v = component.iter().position(|&k| k == c).expect("non-empty");
                return Err(Error::arg(
                    "fixed",
                    format!(
                        "the connected component of vertex {v} has no fixed vertex, so L is singular there (fix at least one vertex of every component)"
                    ),
                ));
            }
            let mut e = Elimination::new(matrix.symbolic(), fixed, &at);
            let chol = factor.run(e.gather(matrix.val()))?;
            return Ok(Poisson {
                chol,
                mass: mass.to_vec(),
                component,
                pins: unreferenced,
                n_components: nc,
                fixed: Some((e, matrix)),
            });
        }
        let mut pins = vec![usize::MAX; nc];
        for (v, &c) in component.iter().enumerate() {
            if c != usize::MAX && pins[c] == usize::MAX {
                pins[c] = v;
            }
        }
        let mut identity_rows: Vec<usize> =
            pins.iter().copied().filter(|&p| p != usize::MAX).collect();
        identity_rows.extend(unreferenced);
        identity_rows.sort_unstable();
        pin_identity(&mut matrix, &identity_rows);
        let chol = factor.run(&matrix)?;
        Ok(Poisson {
            chol,
            mass: mass.to_vec(),
            component,
            pins: identity_rows,
            n_components: nc,
            fixed: None,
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
    /// [`Error::InvalidArgument`] for a wrong number of rows or a non-finite entry, or when the
    /// problem has fixed vertices (use [`Poisson::solve_fixed`]).
    pub fn solve(&self, f: MatRef<'_, f64>) -> Result<Mat<f64>> {
        if let Some((e, _)) = &self.fixed {
            return Err(Error::arg(
                "values",
                format!(
                    "this problem has {} fixed vertices: give their values to solve_fixed",
                    e.fixed().len()
                ),
            ));
        }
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

    /// Solve with fixed values: $u_B$ = `values` (|B|×k, row r for the r-th vertex of
    /// [`Poisson::fixed`]) and $L_{II}u_I = (Mf)_I - L_{IB}u_B$ for every column of `f` (V×k,
    /// pointwise; no mean is removed). Returns u (V×k). Without fixed vertices `values` is 0×k
    /// and this is [`Poisson::solve`].
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a wrong shape or a non-finite entry of `f` or `values`
    /// (naming the entry and its vertex).
    pub fn solve_fixed(&self, f: MatRef<'_, f64>, values: MatRef<'_, f64>) -> Result<Mat<f64>> {
        check_rhs(self.mass.len(), f)?;
        let Some((e, l)) = &self.fixed else {
            check_values(&[], values, f.ncols())?;
            return self.solve(f);
        };
        check_values(e.fixed(), values, f.ncols())?;
        let mut b = Mat::from_fn(f.nrows(), f.ncols(), |i, j| {
            if self.component[i] == usize::MAX {
                0.0
            } else {
                self.mass[i] * f[(i, j)]
            }
        });
        let mut r = e.reduced_rhs(b.as_ref(), l.val(), values);
        self.chol.solve_in_place(r.as_mut());
        b = e.scatter(self.mass.len(), r.as_ref(), values);
        Ok(b)
    }

    /// Harmonic interpolation of the fixed values: $L_{II}u_I = -L_{IB}u_B$ (the discrete
    /// Laplace equation, $f = 0$), for every column of `values` (|B|×k). Returns u (V×k).
    ///
    /// # Errors
    /// As [`Poisson::solve_fixed`]; [`Error::InvalidArgument`] without fixed vertices.
    pub fn harmonic(&self, values: MatRef<'_, f64>) -> Result<Mat<f64>> {
        if self.fixed.is_none() {
            return Err(Error::arg(
                "fixed",
                "harmonic interpolation needs fixed vertices (Poisson::with_fixed)",
            ));
        }
        let f = Mat::zeros(self.mass.len(), values.ncols());
        self.solve_fixed(f.as_ref(), values)
    }

    /// The pinned vertices (one per component and the unreferenced ones; with fixed values,
    /// the unreferenced ones only).
    pub fn pinned(&self) -> &[usize] {
        &self.pins
    }

    /// The fixed vertices, in the order of the rows of the values (empty without).
    pub fn fixed(&self) -> &[usize] {
        self.fixed.as_ref().map_or(&[], |(e, _)| e.fixed())
    }
}

/// Replace the rows and columns of `pinned` in the square `matrix` by the identity's, keeping
/// the pattern (zeros stay stored, so a symbolic analysis of the pattern still applies):
/// column j's entries in pinned rows, and every entry of a pinned column. Used to pin one
/// unknown per component of a singular Laplacian (here) and one face per component of the
/// face-side system of the Hodge decomposition ([`crate::forms`]).
pub(crate) fn pin_identity(matrix: &mut SparseMatrix, pinned: &[usize]) {
    let n = matrix.ncols();
    let mut is_pinned = vec![false; n];
    for &p in pinned {
        is_pinned[p] = true;
    }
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
}

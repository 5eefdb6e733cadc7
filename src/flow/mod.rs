//! Curvature flows and smoothing: implicit mean curvature flow, conformalized mean curvature
//! flow, explicit/implicit Laplacian smoothing and Taubin λ/μ smoothing.
//!
//! All flows move the vertex positions $X$ (V×3) in time steps of length $\tau$ (`dt`):
//!
//! | flow | one step |
//! |---|---|
//! | [`FlowKind::Mcf`] | $(M_k + \tau L_k)\,X_{k+1} = M_k X_k$, L and M rebuilt from $X_k$ (backward Euler for $\partial_t x = -M^{-1}Lx = -2HN$) |
//! | [`FlowKind::Cmcf`] | $(M_k + \tau L_0)\,X_{k+1} = M_k X_k$ with $L_0$ from the initial mesh, then re-centred and re-scaled to the initial area |
//! | [`FlowKind::LaplacianExplicit`] | $X_{k+1} = X_k - \tau M^{-1}LX_k$ |
//! | [`FlowKind::LaplacianImplicit`] | $(M + \tau L)X_{k+1} = MX_k$ |
//! | [`FlowKind::Taubin`] | $X' = X - \lambda M^{-1}LX$, then $X_{k+1} = X' - \mu M^{-1}LX'$ with $\mu < -\lambda < 0$ |
//!
//! With [`Weights::Cotan`], L is the cotan Laplacian and M the diagonal mass of the chosen
//! [`MassKind`]; with [`Weights::Uniform`], every edge has weight 1 and M is the vertex degree,
//! so $M^{-1}L = I - D^{-1}A$ is the "umbrella" operator (dimensionless: a stable explicit step
//! needs $\tau < 1$, while the cotan operator has units of 1/length², so explicit cotan
//! smoothing needs $\tau$ below about the smallest squared edge length).
//!
//! Every implicit step is a [`ScreenedPoisson`] solve with fixed values,
//! $(D + \tau L)_{II}X_I = (DX)_I - \tau L_{IB}X_B$: the flow keeps one `ScreenedPoisson`
//! for the whole run and [`ScreenedPoisson::update`]s it (refill in place, numeric
//! refactorisation on the one symbolic analysis of the reduced pattern); uniform implicit
//! smoothing factors once.
//!
//! Boundary vertices are fixed by default ([`Boundary::Fixed`]); vertices given to
//! [`Flow::with_pins`] (`hodge smooth --pin`) are fixed too; unreferenced vertices never move.
//! Fixed vertices are eliminated from the system (Dirichlet conditions), in the explicit flows
//! they are held. cMCF re-centres on the area-weighted centroid ([`surface_centroid`]) and
//! re-scales to the initial area after **every** step, and only when no vertex is held fixed
//! (re-centring and re-scaling would move them).
//!
//! [`StepReport::max_displacement`] is the largest distance a vertex moved in the step; for
//! cMCF it is measured about the area centroids of the meshes before and after the step
//! ($\max_i |(x_i' - c') - (x_i - c)|$), so the translation of the re-centring is not counted
//! (the re-scaling, a real change of the shape's size relative to the flow's, is).
//!
//! Degenerate triangles appear in MCF (thin parts pinch) and late in cMCF. Each step computes
//! the measures of its result: with [`DegenerateMode::Stop`] a step that produces a degenerate
//! triangle returns [`Error::DegenerateFaces`] and the flow keeps the state of the last good
//! step; with [`DegenerateMode::Drop`] degenerate triangles count as absent (zero area and
//! cotangents, [`DegeneratePolicy::Drop`]) and with [`DegenerateMode::Clamp`] the cotangents
//! are clamped to [`DegeneratePolicy::DEFAULT_CLAMP`]; both go on (counting them in
//! [`StepReport::degenerate_faces`]). A vertex all of whose triangles are dropped has no mass,
//! and the next implicit step refuses it.
//!
//! cMCF rounds a genus-0 mesh toward a sphere. Measured on spot (τ = 1, mixed mass,
//! `tests/flow.rs`): the standard deviation of the vertex distances to the *vertex average*
//! over their mean is 1.56% after 30 steps, 0.83% after 60, then drifts up again (1.04% at 80,
//! 1.65% at 100, 3.5% at 150) because the conformal flow crowds vertices into the regions that
//! were thin parts (ears, horns, legs), which pulls the vertex average; about the area-weighted
//! centroid the same shapes are round to 0.20% from step 40 on and keep improving slowly
//! (0.196% at 150). No triangle became degenerate in 150 steps. Thin parts are shrunk to tiny,
//! crowded regions rather than rounded out at this resolution: a quantity sampled per vertex
//! there (texture coordinates, a conformal map) loses resolution.

pub(crate) mod names;

use crate::error::{Error, Result};
use crate::geometry::{DegeneratePolicy, Measures, enclosed_volume};
use crate::intrinsic::LaplacianKind;
use crate::mesh::TriMesh;
use crate::operators::SparseMatrix;
use crate::operators::{LaplacianPattern, MassKind, cotan_weights, mass_diagonal};
use crate::solve::{CholeskyOptions, ScreenedPoisson, SymbolicAnalysis};
use crate::topology::Topology;
use faer::Mat;
use glam::DVec3;
use rayon::prelude::*;
use std::time::Instant;

/// Edge weights of the Laplacian used by the smoothing flows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Weights {
    /// Cotan weights with the chosen diagonal mass.
    #[default]
    Cotan,
    /// Unit weights with the vertex degree as mass (the umbrella operator).
    Uniform,
}

/// The flow to run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FlowKind {
    /// Implicit mean curvature flow, L and M from the current positions.
    Mcf,
    /// Conformalized mean curvature flow (Kazhdan, Solomon & Ben-Chen 2012).
    Cmcf,
    /// Explicit (forward Euler) Laplacian smoothing.
    LaplacianExplicit(Weights),
    /// Implicit (backward Euler) Laplacian smoothing.
    LaplacianImplicit(Weights),
    /// Taubin λ/μ smoothing: `lambda > 0`, `mu < -lambda`. One step applies both passes.
    Taubin {
        /// The shrinking factor λ (Taubin's 0.33 with uniform weights; the CLI default).
        lambda: f64,
        /// The inflating factor μ (Taubin's −0.34). The pass band is $k_{pb} = 1/\lambda +
        /// 1/\mu$; frequencies below it grow by about $1 - (\lambda+\mu)k$ per step, so a μ much
        /// below −λ slowly inflates (λ = 0.5, μ = −0.53 grew a noisy icosphere:3 by 1.8% in
        /// volume in 20 steps; 0.33/−0.34 by 0.6%).
        mu: f64,
        /// The Laplacian's weights (uniform is Taubin's original).
        weights: Weights,
    },
}

impl FlowKind {
    /// A short name: `mcf`, `cmcf`, `laplacian-explicit`, `laplacian-implicit`, `taubin`.
    pub fn name(&self) -> &'static str {
        match self {
            FlowKind::Mcf => "mcf",
            FlowKind::Cmcf => "cmcf",
            FlowKind::LaplacianExplicit(_) => "laplacian-explicit",
            FlowKind::LaplacianImplicit(_) => "laplacian-implicit",
            FlowKind::Taubin { .. } => "taubin",
        }
    }

    /// The Laplacian weights the flow uses (cotan for MCF and cMCF).
    pub fn weights(&self) -> Weights {
        match *self {
            FlowKind::Mcf | FlowKind::Cmcf => Weights::Cotan,
            FlowKind::LaplacianExplicit(w) | FlowKind::LaplacianImplicit(w) => w,
            FlowKind::Taubin { weights, .. } => weights,
        }
    }
}

/// What happens to boundary vertices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Boundary {
    /// Boundary vertices do not move (the default).
    #[default]
    Fixed,
    /// Boundary vertices move like the others (natural boundary condition).
    Free,
}

/// What to do when a step produces degenerate triangles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DegenerateMode {
    /// Refuse the step: [`Flow::step`] returns [`Error::DegenerateFaces`], the flow keeps its
    /// last good state.
    #[default]
    Stop,
    /// Clamp cotangents (to ±[`DegeneratePolicy::DEFAULT_CLAMP`]) and go on.
    Clamp,
    /// Treat degenerate triangles as absent ([`DegeneratePolicy::Drop`]) and go on.
    Drop,
}

/// Options of a [`Flow`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowOptions {
    /// The flow.
    pub kind: FlowKind,
    /// Time step $\tau$ (ignored by Taubin, whose steps are λ and μ).
    pub dt: f64,
    /// The diagonal mass: the mesh's, or with an intrinsic [`FlowOptions::laplacian`] the mass
    /// of that kind on its intrinsic triangles.
    pub mass: MassKind,
    /// Boundary condition.
    pub boundary: Boundary,
    /// Degenerate triangles.
    pub degenerate: DegenerateMode,
    /// Reuse the symbolic Cholesky analysis across steps (the default; `false` re-analyses at
    /// every step, for comparison).
    pub reuse_symbolic: bool,
    /// Cholesky parameters.
    pub cholesky: CholeskyOptions,
    /// The Laplacian of the cotan-weighted flows (MCF, cMCF, Laplacian and Taubin smoothing
    /// with [`Weights::Cotan`]): the mesh's cotan L, or an intrinsic one
    /// ([`crate::intrinsic`]) rebuilt from the current positions at every step (for cMCF once,
    /// from the initial mesh), with the mass `mass` of its intrinsic triangles (rebuilt at every
    /// step; [`MassKind::Barycentric`] is robust-laplacian's M). Its pattern changes with the
    /// flips, so every implicit step
    /// is analysed and factored anew. Uniform weights have no choice.
    pub laplacian: LaplacianKind,
}

impl FlowOptions {
    /// Defaults for `kind`: `dt` 1e-3 (cMCF: 1e-3 as well; its natural scale is the mesh area),
    /// mixed mass, fixed boundary, stop at degenerate triangles.
    pub fn new(kind: FlowKind) -> FlowOptions {
        FlowOptions {
            kind,
            dt: 1e-3,
            mass: MassKind::Mixed,
            boundary: Boundary::Fixed,
            degenerate: DegenerateMode::Stop,
            reuse_symbolic: true,
            cholesky: CholeskyOptions::default(),
            laplacian: LaplacianKind::Cotan,
        }
    }
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// Steps done so far (1 after the first step).
    pub step: usize,
    /// Flow time after the step ($k\tau$; Taubin counts steps).
    pub time: f64,
    /// Surface area after the step.
    pub area: f64,
    /// Signed enclosed volume after the step (meaningful on closed meshes).
    pub volume: f64,
    /// Largest distance a vertex moved in the step (for cMCF about the area centroids, so
    /// without the translation of the re-centring: see the module documentation).
    pub max_displacement: f64,
    /// Milliseconds in the linear algebra of the step: assembly, numeric factorisation and
    /// solve (implicit flows), or the operator products (explicit flows).
    pub solve_ms: f64,
    /// Degenerate triangles after the step (non-zero only with [`DegenerateMode::Clamp`]).
    pub degenerate_faces: usize,
}

/// A running flow: the current mesh and the state reused between steps.
#[derive(Debug)]
pub struct Flow {
    options: FlowOptions,
    mesh: TriMesh,
    topo: Topology,
    pattern: LaplacianPattern,
    measures: Measures,
    fixed: Vec<bool>,
    /// The fixed vertices (boundary, pins, unreferenced), increasing.
    fixed_list: Vec<usize>,
    /// Whether a boundary or pinned vertex is held (cMCF then neither re-centres nor re-scales).
    any_fixed_boundary: bool,
    initial_weights: Option<Vec<f64>>,
    /// cMCF's initial intrinsic L (with an intrinsic [`FlowOptions::laplacian`]).
    initial_matrix: Option<SparseMatrix>,
    initial_area: f64,
    solver: Option<ScreenedPoisson>,
    /// A symbolic analysis of L's pattern to factor the first implicit step on (a
    /// [`crate::Surface`]'s, see [`Flow::from_surface`]).
    seed: Option<SymbolicAnalysis>,
    step: usize,
    time: f64,
}

impl Flow {
    /// Start a flow on `mesh`.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a non-positive or non-finite `dt` or bad Taubin factors;
    /// [`Error::DegenerateFaces`] if the initial mesh has degenerate triangles and the mode is
    /// [`DegenerateMode::Stop`].
    pub fn new(mesh: TriMesh, options: FlowOptions) -> Result<Flow> {
        Flow::with_pins(mesh, options, &[])
    }

    /// Start a flow on `mesh` with the vertices `pins` held where they are (as fixed boundary
    /// vertices are).
    ///
    /// # Errors
    /// As [`Flow::new`]; [`Error::InvalidArgument`] (argument `fixed`) for a pin out of range,
    /// repeated, or when every vertex would be pinned.
    pub fn with_pins(mesh: TriMesh, options: FlowOptions, pins: &[usize]) -> Result<Flow> {
        crate::solve::check_fixed(mesh.n_vertices(), pins)?;
        if options.laplacian.is_intrinsic() && options.kind.weights() != Weights::Cotan {
            return Err(Error::arg(
                "laplacian",
                format!(
                    "the {} Laplacian replaces the cotan weights; {} with uniform weights has no Laplacian to choose (use cotan weights)",
                    options.laplacian,
                    options.kind.name()
                ),
            ));
        }
        if let FlowKind::Taubin { lambda, mu, .. } = options.kind {
            if !(lambda > 0.0 && mu < -lambda && mu.is_finite() && lambda.is_finite()) {
                return Err(Error::arg(
                    "lambda/mu",
                    format!("Taubin smoothing needs λ > 0 and μ < −λ, got λ = {lambda}, μ = {mu}"),
                ));
            }
        } else if !(options.dt > 0.0 && options.dt.is_finite()) {
            return Err(Error::arg(
                "dt",
                format!("must be positive and finite, got {}", options.dt),
            ));
        }
        let topo = Topology::new(&mesh);
        let pattern = LaplacianPattern::new(&topo);
        let measures = Measures::new(&mesh, policy(options.degenerate))?;
        let boundary = topo.boundary_vertices();
        let mut any_fixed_boundary = !pins.is_empty();
        let mut fixed: Vec<bool> = (0..mesh.n_vertices())
            .map(|v| {
                let b = options.boundary == Boundary::Fixed && boundary[v];
                any_fixed_boundary |= b;
                b || !topo.is_referenced(v)
            })
            .collect();
        for &p in pins {
            fixed[p] = true;
        }
        let fixed_list = (0..fixed.len()).filter(|&v| fixed[v]).collect();
        let initial_weights = match options.kind {
            FlowKind::Cmcf if !options.laplacian.is_intrinsic() => {
                Some(cotan_weights(&topo, &measures))
            }
            _ => None,
        };
        let initial_matrix = match options.kind {
            FlowKind::Cmcf if options.laplacian.is_intrinsic() => {
                Some(intrinsic_operator(&mesh, &topo, options.laplacian, options.mass)?.0)
            }
            _ => None,
        };
        let initial_area = measures.total_area();
        Ok(Flow {
            options,
            mesh,
            topo,
            pattern,
            measures,
            fixed,
            fixed_list,
            any_fixed_boundary,
            initial_weights,
            initial_matrix,
            initial_area,
            solver: None,
            seed: None,
            step: 0,
            time: 0.0,
        })
    }

    /// [`Flow::new`] on `surface`'s mesh, reusing the surface's symbolic analysis
    /// ([`crate::Surface::symbolic`]) when the flow's system has its pattern: an implicit flow
    /// with no vertex fixed (a closed mesh, or [`Boundary::Free`], no unreferenced vertex),
    /// the analysis reused across steps and the same Cholesky options. Otherwise the flow
    /// analyses its own (reduced) pattern at its first implicit step. The steps are the same
    /// to the bit either way: the analysis is of the same pattern with the same ordering.
    ///
    /// # Errors
    /// As [`Flow::new`]; those of [`crate::Surface::symbolic`].
    pub(crate) fn from_surface(surface: &crate::Surface, options: FlowOptions) -> Result<Flow> {
        let mut flow = Flow::new(surface.mesh().clone(), options)?;
        let implicit = matches!(
            options.kind,
            FlowKind::Mcf | FlowKind::Cmcf | FlowKind::LaplacianImplicit(_)
        );
        if implicit
            && options.reuse_symbolic
            && flow.fixed_list.is_empty()
            && options.cholesky == CholeskyOptions::default()
        {
            let s = surface.symbolic()?;
            if s.options() == options.cholesky {
                flow.seed = Some(s.clone());
            }
        }
        Ok(flow)
    }

    /// The current mesh.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// The mesh's topology.
    pub fn topology(&self) -> &Topology {
        &self.topo
    }

    /// Steps done.
    pub fn steps_done(&self) -> usize {
        self.step
    }

    /// Flow time so far.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The options.
    pub fn options(&self) -> &FlowOptions {
        &self.options
    }

    /// The symbolic analysis in use (after the first implicit step).
    pub fn symbolic(&self) -> Option<&SymbolicAnalysis> {
        self.solver.as_ref().map(|s| s.cholesky().symbolic())
    }

    /// The vertices held fixed (boundary under [`Boundary::Fixed`], pins, unreferenced
    /// vertices), increasing.
    pub fn fixed_vertices(&self) -> &[usize] {
        &self.fixed_list
    }

    /// Edge weights and diagonal of the current Laplacian: cotan weights and the mass, or unit
    /// weights and the degree.
    fn operator(&self, weights: Weights) -> (Vec<f64>, Vec<f64>) {
        match weights {
            Weights::Cotan => (
                cotan_weights(&self.topo, &self.measures),
                mass_diagonal(&self.mesh, &self.measures, self.options.mass),
            ),
            Weights::Uniform => {
                let w: Vec<f64> = self
                    .topo
                    .edges
                    .iter()
                    .map(|&[a, b]| if a == b { 0.0 } else { 1.0 })
                    .collect();
                let mut d = vec![0.0; self.mesh.n_vertices()];
                for (&[a, b], &we) in self.topo.edges.iter().zip(&w) {
                    d[a as usize] += we;
                    d[b as usize] += we;
                }
                (w, d)
            }
        }
    }

    /// Do one step.
    ///
    /// # Errors
    /// [`Error::DegenerateFaces`] when the step's result has degenerate triangles (mode
    /// [`DegenerateMode::Stop`]); [`Error::NotPositiveDefinite`] if the system cannot be
    /// factored (e.g. a zero mass at a vertex whose triangles all collapsed); [`Error::Numerical`]
    /// for non-finite positions. After an error the flow is unchanged (the last good state).
    pub fn step(&mut self) -> Result<StepReport> {
        let t0 = Instant::now();
        let x = positions_mat(&self.mesh.positions);
        let new_x = if self.options.laplacian.is_intrinsic() {
            self.intrinsic_step(&x)?
        } else {
            self.cotan_step(&x)?
        };
        self.finish_step(t0, new_x)
    }

    /// One step of a cotan-weighted flow on the intrinsic Laplacian of the current positions
    /// (cMCF: of the initial mesh).
    fn intrinsic_step(&mut self, x: &Mat<f64>) -> Result<Mat<f64>> {
        let kind = self.options.laplacian;
        let (l, m) = intrinsic_operator(&self.mesh, &self.topo, kind, self.options.mass)?;
        Ok(match self.options.kind {
            FlowKind::Mcf | FlowKind::LaplacianImplicit(_) => {
                self.implicit_matrix(&l, &m, self.options.dt, x)?
            }
            FlowKind::Cmcf => {
                let l0 = self.initial_matrix.take().expect("cmcf keeps L0");
                let r = self.implicit_matrix(&l0, &m, self.options.dt, x);
                self.initial_matrix = Some(l0);
                r?
            }
            FlowKind::LaplacianExplicit(_) => {
                explicit_with(&self.fixed, &l, &m, self.options.dt, x)
            }
            FlowKind::Taubin { lambda, mu, .. } => {
                let half = explicit_with(&self.fixed, &l, &m, lambda, x);
                let mid = TriMesh {
                    positions: mat_positions(&half),
                    triangles: self.mesh.triangles.clone(),
                };
                let (l2, m2) = intrinsic_operator(&mid, &self.topo, kind, self.options.mass)?;
                explicit_with(&self.fixed, &l2, &m2, mu, &half)
            }
        })
    }

    /// $(M + \tau L)X' = MX$ for an intrinsic L (its own pattern: analysed at every step).
    fn implicit_matrix(
        &mut self,
        l: &SparseMatrix,
        m: &[f64],
        tau: f64,
        x: &Mat<f64>,
    ) -> Result<Mat<f64>> {
        let fixed = &self.fixed_list;
        if fixed.len() == x.nrows() {
            return Ok(x.clone());
        }
        let values = Mat::from_fn(fixed.len(), 3, |r, c| x[(fixed[r], c)]);
        let s = ScreenedPoisson::from_matrix(l, m, tau, fixed, self.options.cholesky)?;
        s.solve_fixed(x.as_ref(), values.as_ref())
    }

    /// One step of the flow on the mesh's own weights.
    fn cotan_step(&mut self, x: &Mat<f64>) -> Result<Mat<f64>> {
        let new_x = match self.options.kind {
            FlowKind::Mcf => {
                let (w, m) = self.operator(Weights::Cotan);
                self.implicit(&w, &m, self.options.dt, x, false)?
            }
            FlowKind::Cmcf => {
                let (_, m) = self.operator(Weights::Cotan);
                let w0 = self.initial_weights.take().expect("cmcf keeps L0");
                let r = self.implicit(&w0, &m, self.options.dt, x, false);
                self.initial_weights = Some(w0);
                r?
            }
            FlowKind::LaplacianImplicit(weights) => {
                let (w, m) = self.operator(weights);
                // Uniform weights do not depend on the positions: factor once.
                let constant = weights == Weights::Uniform;
                self.implicit(&w, &m, self.options.dt, x, constant)?
            }
            FlowKind::LaplacianExplicit(weights) => {
                let (w, m) = self.operator(weights);
                self.explicit(&w, &m, self.options.dt, x)
            }
            FlowKind::Taubin {
                lambda,
                mu,
                weights,
            } => {
                let (w, m) = self.operator(weights);
                let half = self.explicit(&w, &m, lambda, x);
                // The second pass uses the operator at the intermediate positions when it depends
                // on them (cotan), as Taubin's two-pass filter on the current geometry.
                let (w2, m2) = if weights == Weights::Cotan {
                    let mid = TriMesh {
                        positions: mat_positions(&half),
                        triangles: self.mesh.triangles.clone(),
                    };
                    let meas = Measures::new(&mid, policy(self.options.degenerate))?;
                    (
                        cotan_weights(&self.topo, &meas),
                        mass_diagonal(&mid, &meas, self.options.mass),
                    )
                } else {
                    (w, m)
                };
                self.explicit(&w2, &m2, mu, &half)
            }
        };
        Ok(new_x)
    }

    /// Check and take the positions of a step.
    fn finish_step(&mut self, t0: Instant, new_x: Mat<f64>) -> Result<StepReport> {
        let solve_ms = t0.elapsed().as_secs_f64() * 1e3;
        let mut positions = mat_positions(&new_x);
        if let Some(v) = positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::Numerical {
                operation: format!("{} step {}", self.options.kind.name(), self.step + 1),
                message: format!("vertex {v} got a non-finite position"),
            });
        }
        let pol = policy(self.options.degenerate);
        let mut mesh = TriMesh {
            positions: positions.clone(),
            triangles: self.mesh.triangles.clone(),
        };
        let mut measures = Measures::new(&mesh, pol)?;
        // The translation not counted in the displacement (cMCF's re-centring).
        let (mut c_old, mut c_new) = (DVec3::ZERO, DVec3::ZERO);
        if self.options.kind == FlowKind::Cmcf && !self.any_fixed_boundary {
            let area = measures.total_area();
            let c = surface_centroid(&mesh, &measures);
            let s = (self.initial_area / area).sqrt();
            for p in &mut positions {
                *p = (*p - c) * s;
            }
            mesh.positions = positions;
            measures = Measures::new(&mesh, pol)?;
            c_old = surface_centroid(&self.mesh, &self.measures);
            c_new = surface_centroid(&mesh, &measures);
        }
        let max_displacement = mesh
            .positions
            .iter()
            .zip(&self.mesh.positions)
            .map(|(a, b)| (*a - c_new).distance(*b - c_old))
            .fold(0.0, f64::max);
        self.mesh = mesh;
        self.measures = measures;
        self.step += 1;
        self.time = match self.options.kind {
            FlowKind::Taubin { .. } => self.step as f64,
            _ => self.step as f64 * self.options.dt,
        };
        Ok(StepReport {
            step: self.step,
            time: self.time,
            area: self.measures.total_area(),
            volume: enclosed_volume(&self.mesh),
            max_displacement,
            solve_ms,
            degenerate_faces: self.measures.degenerate_faces.len(),
        })
    }

    /// Solve $(D + \tau L_w)X' = DX$ with the fixed vertices held: a [`ScreenedPoisson`] with
    /// fixed values, updated in place from step to step (`constant`: factored once).
    fn implicit(
        &mut self,
        w: &[f64],
        diag: &[f64],
        tau: f64,
        x: &Mat<f64>,
        constant: bool,
    ) -> Result<Mat<f64>> {
        let fixed = &self.fixed_list;
        if fixed.len() == x.nrows() {
            return Ok(x.clone());
        }
        let values = Mat::from_fn(fixed.len(), 3, |r, c| x[(fixed[r], c)]);
        let factored = match (&mut self.solver, self.options.reuse_symbolic) {
            (Some(_), _) if constant => Ok(()),
            (Some(s), true) => s.update_at(w, diag, tau),
            _ => match &self.seed {
                // L's pattern: the seed's analysis (the surface's) instead of a new one.
                Some(symbolic) if fixed.is_empty() => {
                    ScreenedPoisson::with_symbolic_at(&self.topo, symbolic.clone(), w, diag, tau)
                }
                _ => ScreenedPoisson::with_fixed_at(
                    &self.topo,
                    w,
                    diag,
                    tau,
                    fixed,
                    self.options.cholesky,
                ),
            }
            .map(|s| self.solver = Some(s)),
        };
        if let Err(failure) = factored {
            // A later step must not reuse a failed factorisation.
            self.solver = None;
            return Err(self.explain_failure(failure));
        }
        let solver = self.solver.as_ref().expect("factored");
        solver.solve_fixed(x.as_ref(), values.as_ref())
    }

    /// The error of a failed factorisation of $M + \tau L$ at this step, saying which faces
    /// caused it when clamped degenerate faces lie at or around the failed pivot's vertex: their
    /// clamped cotangents (a collinear cap has cot π clamped to −max) give L negative weights
    /// that make it, and $M + \tau L$, indefinite.
    fn explain_failure(&self, failure: crate::solve::Failure) -> Error {
        let (v, details) = match (failure.column, &failure.error) {
            (Some(v), Error::NotPositiveDefinite { details }) => (v, details.clone()),
            _ => return failure.error,
        };
        let m = &self.measures;
        let DegeneratePolicy::Clamp(max) = m.policy else {
            return failure.error;
        };
        if m.degenerate_faces.is_empty() {
            return failure.error;
        }
        let near = degenerate_faces_near(&self.mesh, m, v);
        let (which, faces) = if near.is_empty() {
            ("the mesh has", &m.degenerate_faces)
        } else {
            ("next to it are", &near)
        };
        let shown: Vec<String> = faces.iter().take(8).map(|f| f.to_string()).collect();
        let more = if faces.len() > 8 { ", ..." } else { "" };
        Error::NotPositiveDefinite {
            details: format!(
                "{} step {}: M + τL cannot be factored at vertex {v}: {which} {} degenerate (zero-area) face(s) {}{more}, whose cotangents were clamped to ±{max:e} (a collinear face has cot π = −∞), which makes L indefinite; remove these faces from the mesh (clamping cannot smooth through them: `--degenerate stop` refuses them up front) [{details}]",
                self.options.kind.name(),
                self.step + 1,
                faces.len(),
                shown.join(", "),
            ),
        }
    }

    /// $X - \tau D^{-1} L_w X$, fixed vertices held.
    fn explicit(&self, w: &[f64], diag: &[f64], tau: f64, x: &Mat<f64>) -> Mat<f64> {
        explicit_with(&self.fixed, &self.pattern.assemble(w), diag, tau, x)
    }
}

/// L and the mass of kind `mass` of an intrinsic Laplacian of `mesh`.
fn intrinsic_operator(
    mesh: &TriMesh,
    topo: &Topology,
    kind: LaplacianKind,
    mass: MassKind,
) -> Result<(SparseMatrix, Vec<f64>)> {
    let r = match kind {
        LaplacianKind::Robust => crate::intrinsic::robust_laplacian(
            mesh,
            topo,
            crate::intrinsic::DEFAULT_MOLLIFY_FACTOR,
        )?,
        _ => crate::intrinsic::intrinsic_delaunay(mesh, topo)?,
    };
    let m = match mass {
        MassKind::Barycentric => r.mass,
        _ => r.mass_of(mass).to_vec(),
    };
    Ok((r.laplacian, m))
}

/// $X - \tau D^{-1} L X$ for a symmetric L, the `fixed` vertices (and those with $D = 0$) held.
fn explicit_with(
    fixed: &[bool],
    l: &SparseMatrix,
    diag: &[f64],
    tau: f64,
    x: &Mat<f64>,
) -> Mat<f64> {
    let (cp, ri, v) = (l.symbolic().col_ptr(), l.symbolic().row_idx(), l.val());
    let n = x.nrows();
    let rows: Vec<[f64; 3]> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut out = [x[(i, 0)], x[(i, 1)], x[(i, 2)]];
            if fixed[i] || diag[i] == 0.0 {
                return out;
            }
            // L is symmetric: column i is row i.
            let mut lx = [0.0; 3];
            for p in cp[i]..cp[i + 1] {
                for (c, acc) in lx.iter_mut().enumerate() {
                    *acc += v[p] * x[(ri[p], c)];
                }
            }
            for c in 0..3 {
                out[c] -= tau * lx[c] / diag[i];
            }
            out
        })
        .collect();
    Mat::from_fn(n, 3, |i, j| rows[i][j])
}

/// The degenerate faces of `measures` that have vertex `v` as a corner, or failing that a
/// neighbour of `v` (a corner of a face at `v`), in increasing order.
fn degenerate_faces_near(mesh: &TriMesh, measures: &Measures, v: usize) -> Vec<u32> {
    let v = v as u32;
    let at = |f: u32, set: &dyn Fn(u32) -> bool| mesh.triangles[f as usize].iter().any(|&c| set(c));
    let direct: Vec<u32> = measures
        .degenerate_faces
        .iter()
        .copied()
        .filter(|&f| at(f, &|c| c == v))
        .collect();
    if !direct.is_empty() {
        return direct;
    }
    let mut ring: Vec<u32> = mesh
        .triangles
        .iter()
        .filter(|t| t.contains(&v))
        .flatten()
        .copied()
        .collect();
    ring.sort_unstable();
    ring.dedup();
    measures
        .degenerate_faces
        .iter()
        .copied()
        .filter(|&f| at(f, &|c| ring.binary_search(&c).is_ok()))
        .collect()
}

fn policy(mode: DegenerateMode) -> DegeneratePolicy {
    match mode {
        DegenerateMode::Stop => DegeneratePolicy::Error,
        DegenerateMode::Clamp => DegeneratePolicy::Clamp(DegeneratePolicy::DEFAULT_CLAMP),
        DegenerateMode::Drop => DegeneratePolicy::Drop,
    }
}

/// The area-weighted centroid of the surface, $\sum_f A_f c_f / \sum_f A_f$ ($c_f$ the face
/// centroid).
pub fn surface_centroid(mesh: &TriMesh, measures: &Measures) -> DVec3 {
    let (s, a) = (0..mesh.n_faces())
        .map(|f| {
            let [p, q, r] = mesh.corners(f);
            let a = 0.5 * measures.double_areas[f];
            ((p + q + r) * (a / 3.0), a)
        })
        .fold((DVec3::ZERO, 0.0), |(s, t), (x, a)| (s + x, t + a));
    s / a
}

/// Positions as a V×3 matrix.
pub fn positions_mat(p: &[DVec3]) -> Mat<f64> {
    Mat::from_fn(p.len(), 3, |i, j| p[i][j])
}

/// A V×3 matrix as positions.
pub fn mat_positions(x: &Mat<f64>) -> Vec<DVec3> {
    (0..x.nrows())
        .map(|i| DVec3::new(x[(i, 0)], x[(i, 1)], x[(i, 2)]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Surface;
    use crate::mesh::builtin::Builtin;

    fn same_bits(a: &Flow, b: &Flow) -> bool {
        a.mesh()
            .positions
            .iter()
            .zip(&b.mesh().positions)
            .all(|(p, q)| {
                p.to_array()
                    .iter()
                    .zip(q.to_array())
                    .all(|(x, y)| x.to_bits() == y.to_bits())
            })
    }

    /// [`Surface::flow`] factors on the surface's symbolic analysis when nothing is fixed, and
    /// its steps equal those of a [`Flow::new`] that analyses the pattern itself, to the bit;
    /// with the boundary fixed (a reduced pattern) it analyses its own, with the same result.
    #[test]
    fn surface_flow_reuses_the_surface_analysis_with_the_same_result() {
        let closed = Builtin::Icosphere { level: 3 }.mesh();
        let open = Builtin::Grid { n: 12 }.mesh();
        let cases = [
            (closed.clone(), FlowKind::Mcf, Boundary::Fixed, true),
            (closed.clone(), FlowKind::Cmcf, Boundary::Fixed, true),
            (
                closed,
                FlowKind::LaplacianImplicit(Weights::Uniform),
                Boundary::Fixed,
                true,
            ),
            (
                open.clone(),
                FlowKind::LaplacianImplicit(Weights::Cotan),
                Boundary::Free,
                true,
            ),
            (open, FlowKind::Mcf, Boundary::Fixed, false),
        ];
        for (mesh, kind, boundary, shared) in cases {
            let s = Surface::new(mesh, DegeneratePolicy::Error).unwrap();
            let mut options = FlowOptions::new(kind);
            options.dt = 1e-3;
            options.boundary = boundary;
            let mut a = s.flow(options).unwrap();
            let mut b = Flow::new(s.mesh().clone(), options).unwrap();
            for _ in 0..3 {
                a.step().unwrap();
                b.step().unwrap();
            }
            let surface_analysis = s.symbolic().unwrap();
            assert_eq!(
                a.symbolic().unwrap().shares_analysis_with(surface_analysis),
                shared,
                "{kind:?} {boundary:?}"
            );
            assert!(!b.symbolic().unwrap().shares_analysis_with(surface_analysis));
            assert!(same_bits(&a, &b), "{kind:?} {boundary:?}: the steps differ");
            // And the flow moved the mesh (the comparison is not of two unmoved copies).
            assert!(
                a.mesh()
                    .positions
                    .iter()
                    .zip(&s.mesh().positions)
                    .any(|(p, q)| p != q)
            );
        }
    }
}

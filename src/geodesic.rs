//! Geodesic distance by the heat method (Crane, Weischedel and Wardetzky 2013, "Geodesics in
//! heat").
//!
//! [`HeatGeodesic`] factors two matrices once; [`HeatGeodesic::distance`] then costs two
//! solves and two sparse products per set of sources:
//!
//! 1. **Heat**: $(M + tL)\,u = \delta_S$, with $M$ the lumped barycentric mass (a third of each
//!    face's area per corner), L the cotan Laplacian (positive semidefinite, weak) and
//!    $\delta_S$ **weak**: a unit of heat at each source vertex (1 in the source's entry, no
//!    mass factor). $t = $ `t_factor`$\cdot h^2$ with $h$ the mean edge length. Solved by
//!    [`Surface::screened_poisson`] ([`ScreenedPoisson::solve_weak`]), factored on the
//!    [`Surface`]'s symbolic analysis of L's pattern ([`Surface::symbolic`]): no new ordering.
//! 2. **Direction**: $X = -\nabla u/|\nabla u|$ per face ([`Surface::gradient`]), 0 where
//!    $\nabla u$ is 0 (heat that underflowed far from the sources) or on a degenerate face.
//! 3. **Poisson**: $L\varphi = G^\top A X = -DX$, i.e. $\Delta\varphi = \nabla\!\cdot X$ weakly
//!    ($D$ the weak divergence, $\Delta \approx -M^{-1}L$), solved by [`crate::solve::Poisson`]
//!    (one vertex pinned per component; the right-hand side sums to zero on each component,
//!    as every face's contribution does).
//! 4. **Shift**: on each connected component, $\varphi$ minus its minimum over the sources in
//!    that component, so the nearest source is at 0 and every distance is measured from it.
//!
//! **Boundary**: natural (Neumann) conditions for both solves by default
//! ([`HeatBoundary::Neumann`]). [`HeatBoundary::Averaged`] is the paper's §3.2 choice for
//! surfaces with boundary: the heat $u$ is the average $\tfrac12(u_N + u_D)$ of the Neumann
//! solution and the Dirichlet one ($u_D = 0$ on the boundary, a third factorisation, of the
//! reduced matrix of the interior vertices), which undoes the bending of the level sets that
//! the Neumann condition makes meet the boundary at right angles. The Poisson step keeps its
//! natural condition. Measured on the flat square against the Euclidean distance
//! (`tests/geodesic.rs`): at t = h² the boundary hardly matters and the average is no better;
//! at t = 10h² its mean error near the boundary is 4–10× smaller than Neumann's (and smaller
//! than either at t = h²). The default is what
//! potpourri3d's
//! `MeshHeatMethodDistanceSolver(V, F, t_coef, use_robust=False)` (1.4.0) does too, with the
//! same lumped mass, the same $t = $ `t_coef`$\cdot h^2$ and the same weak $\delta_S$. Two
//! differences: its Poisson matrix is $L + 10^{-6}I$ (regularised) where hodge pins one vertex
//! (exact), which moves its distance by about $10^{-4}$ relative on icosphere:4
//! (`tests/conformance/geodesic.py` reproduces potpourri3d to rounding with that shift); and it
//! shifts by the *mean* over the sources rather than the minimum (the same for one source).
//!
//! Vertices with no path to a source (another component, an unreferenced vertex) get
//! $+\infty$.
//!
//! Accuracy: on the unit icosphere the error against the great-circle distance falls about
//! linearly with h (`tests/geodesic.rs` records the figures).

use crate::error::{Error, Location, Result};
use crate::geometry::scatter;
use crate::operators::{self, MassKind};
use crate::solve::{Poisson, ScreenedPoisson};
use crate::surface::Surface;
use crate::topology::Topology;
use faer::Mat;

/// The boundary condition of the heat step of [`HeatGeodesic`] (see the
/// [module documentation](self)); without boundary both are the same.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum HeatBoundary {
    /// Natural (Neumann) conditions, as potpourri3d (the default).
    #[default]
    Neumann,
    /// The average of the Neumann and the Dirichlet ($u = 0$ on the boundary) heat solutions
    /// (Crane et al. 2013, §3.2).
    Averaged,
}

crate::flow::names::named!(HeatBoundary, "boundary", Neumann => "neumann", Averaged => "averaged");

/// The heat-method geodesic distance solver of one mesh (see the [module documentation](self)):
/// $M + tL$ and the pinned L factored once, each [`HeatGeodesic::distance`] two solves.
#[derive(Debug)]
pub struct HeatGeodesic {
    heat: ScreenedPoisson,
    /// With [`HeatBoundary::Averaged`] on a surface with boundary: $M + tL$ with the boundary
    /// vertices fixed (to 0).
    dirichlet: Option<ScreenedPoisson>,
    poisson: Poisson,
    /// The hat-function gradients of every face ([`operators::hat_gradients`], G's entries).
    hats: Vec<[glam::DVec3; 3]>,
    triangles: Vec<[u32; 3]>,
    face_areas: Vec<f64>,
    mass: Vec<f64>,
    component: Vec<Option<usize>>,
    n_components: usize,
    t: f64,
    mean_edge_length: f64,
}

/// The mean edge length $h$ of a surface (over its edges, each counted once), summed in a
/// fixed order: the same bits on any number of threads and in every run (rayon's `sum` would
/// round differently from run to run, and t = T·h² with it).
pub fn mean_edge_length(surface: &Surface) -> f64 {
    let p = &surface.mesh().positions;
    let edges = &surface.topology().edges;
    let sum = crate::geometry::scatter::sum_blocked(edges.len(), |e| {
        let [a, b] = edges[e];
        (p[b as usize] - p[a as usize]).length()
    });
    sum / edges.len() as f64
}

/// Check a set of source vertices for [`HeatGeodesic::distance`] on `topology`: non-empty, in
/// range, referenced by a face, none repeated.
///
/// # Errors
/// [`Error::InvalidArgument`] naming the first offending source (its position in `sources`
/// and its vertex index).
pub fn check_sources_on(topology: &Topology, sources: &[usize]) -> Result<()> {
    let component: Vec<Option<usize>> = (0..topology.n_vertices())
        .map(|v| topology.vertex_component(v))
        .collect();
    check_sources(&component, sources)
}

fn check_sources(component: &[Option<usize>], sources: &[usize]) -> Result<()> {
    let n = component.len();
    if sources.is_empty() {
        return Err(Error::arg("sources", "no source vertex given"));
    }
    let mut seen = vec![false; n];
    for (k, &s) in sources.iter().enumerate() {
        if s >= n {
            return Err(Error::arg(
                "sources",
                format!("source {k} is vertex {s}, out of range (the mesh has {n} vertices)"),
            ));
        }
        if component[s].is_none() {
            return Err(Error::arg(
                "sources",
                format!("source {k} is vertex {s}, which no face references"),
            ));
        }
        if seen[s] {
            return Err(Error::arg(
                "sources",
                format!("vertex {s} is repeated (source {k})"),
            ));
        }
        seen[s] = true;
    }
    Ok(())
}

impl HeatGeodesic {
    /// Build the solver: $t = $ `t_factor`$\cdot h^2$, factor $M + tL$ (lumped barycentric M, on
    /// the surface's symbolic analysis) and the pinned Poisson matrix.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] when `t_factor` is not positive and finite or $t$ is not
    /// (a mesh whose edges all have length 0); the factorisation errors of
    /// [`Surface::screened_poisson`] and [`Poisson::new`]; [`Error::InvalidMesh`] naming a
    /// vertex whose faces were all dropped as degenerate.
    pub fn new(surface: &Surface, t_factor: f64) -> Result<HeatGeodesic> {
        HeatGeodesic::with_boundary(surface, t_factor, HeatBoundary::Neumann)
    }

    /// As [`HeatGeodesic::new`] with the heat step's boundary condition `boundary`:
    /// [`HeatBoundary::Averaged`] on a surface with boundary also factors $M + tL$ with the
    /// boundary vertices fixed.
    ///
    /// # Errors
    /// As [`HeatGeodesic::new`]; those of [`Surface::screened_poisson_fixed`].
    pub fn with_boundary(
        surface: &Surface,
        t_factor: f64,
        boundary: HeatBoundary,
    ) -> Result<HeatGeodesic> {
        if !(t_factor > 0.0 && t_factor.is_finite()) {
            return Err(Error::arg(
                "t_factor",
                format!("must be positive and finite, got {t_factor}"),
            ));
        }
        let h = mean_edge_length(surface);
        let t = t_factor * h * h;
        if !(t > 0.0 && t.is_finite()) {
            return Err(Error::arg(
                "t_factor",
                format!(
                    "t = t_factor·h² = {t} with mean edge length h = {h}: not positive and finite"
                ),
            ));
        }
        let topo = surface.topology();
        let mass = surface.mass_diagonal(MassKind::Barycentric);
        if let Some(v) = (0..topo.n_vertices()).find(|&v| topo.is_referenced(v) && mass[v] <= 0.0) {
            return Err(Error::invalid(
                Location::Vertex(v),
                "every face at this vertex is degenerate (dropped): no heat can reach it",
            ));
        }
        let heat = surface.screened_poisson(t, MassKind::Barycentric)?;
        let on_boundary = topo.boundary_vertices();
        let fixed: Vec<usize> = (0..on_boundary.len()).filter(|&v| on_boundary[v]).collect();
        let dirichlet = match boundary {
            HeatBoundary::Averaged if !fixed.is_empty() => {
                Some(surface.screened_poisson_fixed(t, MassKind::Barycentric, &fixed)?)
            }
            _ => None,
        };
        let poisson = surface.poisson(MassKind::Barycentric)?;
        Ok(HeatGeodesic {
            heat,
            dirichlet,
            poisson,
            hats: operators::hat_gradients(surface.mesh(), surface.areas()),
            triangles: surface.mesh().triangles.clone(),
            face_areas: surface.face_areas().to_vec(),
            mass: surface.mass_diagonal(MassKind::Barycentric).to_vec(),
            component: (0..topo.n_vertices())
                .map(|v| topo.vertex_component(v))
                .collect(),
            n_components: topo.n_components(),
            t,
            mean_edge_length: h,
        })
    }

    /// The heat time $t = $ `t_factor`$\cdot h^2$.
    pub fn t(&self) -> f64 {
        self.t
    }

    /// The mean edge length $h$.
    pub fn mean_edge_length(&self) -> f64 {
        self.mean_edge_length
    }

    /// The geodesic distance (length V) from the nearest of `sources` (vertex indices): 0 at
    /// the nearest source of each component, $+\infty$ on components with no source and at
    /// unreferenced vertices. Two solves and two sparse products.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] when `sources` is empty, holds an index out of range, an
    /// unreferenced vertex or a repeated vertex (each naming it).
    pub fn distance(&self, sources: &[usize]) -> Result<Vec<f64>> {
        check_sources(&self.component, sources)?;
        let n = self.mass.len();
        // 1. Heat: (M + tL) u = δ_S (weak unit heat).
        let mut delta = Mat::<f64>::zeros(n, 1);
        for &s in sources {
            delta[(s, 0)] = 1.0;
        }
        let mut u = self.heat.solve_weak(delta.as_ref())?;
        if let Some(d) = &self.dirichlet {
            // u = (u_N + u_D)/2, u_D = 0 on the boundary: solve_fixed takes pointwise values
            // (it multiplies by M), so δ/M gives the weak δ.
            let f = Mat::from_fn(n, 1, |i, _| {
                if self.mass[i] > 0.0 {
                    delta[(i, 0)] / self.mass[i]
                } else {
                    0.0
                }
            });
            let ud = d.solve_fixed(f.as_ref(), Mat::<f64>::zeros(d.fixed().len(), 1).as_ref())?;
            for i in 0..n {
                u[(i, 0)] = 0.5 * (u[(i, 0)] + ud[(i, 0)]);
            }
        }
        let u = u.col(0).try_as_col_major().expect("a column").as_slice();
        // 2. X = −∇u/|∇u| per face, and its weak divergence's negative Gᵀ A X: per face, the
        // corners' A ∇φ_k · X, summed per vertex in face order (any thread count).
        let (hats, tris, areas) = (&self.hats, &self.triangles, &self.face_areas);
        let b = scatter::scatter_corners(n, tris, |f| {
            let g = operators::face_gradient(hats, tris, u, f);
            let norm = g.length();
            if !(norm > 0.0 && norm.is_finite()) {
                return [0.0; 3];
            }
            let ax = g * (-areas[f] / norm);
            let h = &hats[f];
            [h[0].dot(ax), h[1].dot(ax), h[2].dot(ax)]
        });
        // 3. L φ = Gᵀ A X, through Poisson's pointwise interface: f = b / M, so M f = b.
        let f = Mat::from_fn(n, 1, |i, _| {
            if self.component[i].is_some() {
                b[i] / self.mass[i]
            } else {
                0.0
            }
        });
        let phi = self.poisson.solve(f.as_ref())?;
        // 4. Shift each component so that its nearest source is at 0.
        let mut shift = vec![f64::INFINITY; self.n_components];
        for &s in sources {
            let c = self.component[s].expect("checked");
            shift[c] = shift[c].min(phi[(s, 0)]);
        }
        Ok((0..n)
            .map(|i| match self.component[i] {
                Some(c) if shift[c].is_finite() => phi[(i, 0)] - shift[c],
                _ => f64::INFINITY,
            })
            .collect())
    }
}

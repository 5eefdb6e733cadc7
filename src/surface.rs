//! [`Surface`]: one mesh with its topology and measures, and every operator, mass, curvature
//! and symbolic factorisation built from them, each computed on first use, once.
//!
//! Every other entry point of the crate takes `(mesh, topo, measures, kind)` apart; a
//! `Surface` owns them together so that a caller asking for L, then M, then the curvature,
//! then a screened Poisson solve builds the topology, the measures, the cotan weights, the
//! pattern of L and its symbolic Cholesky analysis once. It is what Python's `hodge.Mesh`
//! wraps.
//!
//! The caches are [`std::sync::OnceLock`]s, so a `Surface` is `Send + Sync`: several threads
//! may share one (`&Surface`) and ask for different quantities at once. Each cached value is
//! exactly what the crate's free function returns (bit for bit; `tests/surface.rs` checks it).
//!
//! [`Surface::set_positions`] moves the vertices (same connectivity): the measures and every
//! cached geometric quantity are rebuilt on demand, while the topology, d0, d1, the pattern of
//! L and its symbolic analysis are kept.
//!
//! Conventions are the crate's (see the [crate] documentation): L is positive semidefinite
//! (libigl's `cotmatrix` is −L) and weak (integrated), as are the masses and angle defects;
//! M⁻¹L and the curvatures H, K are pointwise.

use crate::curvature::{Curvature, CurvatureSummary};
use crate::error::{Error, Location, Result};
use crate::flow::{Flow, FlowOptions};
use crate::forms::{
    self, HarmonicBasis, HodgeDecomposer, OneFormMetric, OneFormProduct, WeightSigns,
};
use crate::geodesic::HeatGeodesic;
use crate::geometry::{DegeneratePolicy, FaceAreas, Measures};
use crate::intrinsic::IntrinsicLaplacian;
use crate::io::LoadedMesh;
use crate::mesh::TriMesh;
use crate::mesh::builtin::Builtin;
use crate::operators::{self, LaplacianPattern, MassKind, NonInvertible, SparseMatrix};
use crate::report::MeshReport;
use crate::solve::{CholeskyOptions, Poisson, ScreenedPoisson, SymbolicAnalysis};
use crate::spectrum::{Spectrum, SpectrumOptions};
use crate::topology::Topology;
use glam::DVec3;
use std::sync::{Arc, OnceLock};

/// The quantities that depend on the positions: dropped by [`Surface::set_positions`].
#[derive(Debug, Default)]
struct Geometry {
    measures: OnceLock<Measures>,
    weights: OnceLock<Vec<f64>>,
    laplacian: OnceLock<SparseMatrix>,
    mass: [OnceLock<Vec<f64>>; 3],
    star0: [OnceLock<SparseMatrix>; 3],
    star0_inv: [OnceLock<std::result::Result<SparseMatrix, NonInvertible>>; 3],
    star1: OnceLock<SparseMatrix>,
    star1_inv: OnceLock<std::result::Result<SparseMatrix, NonInvertible>>,
    star2: OnceLock<SparseMatrix>,
    star2_inv: OnceLock<SparseMatrix>,
    galerkin: OnceLock<SparseMatrix>,
    angle_defects: OnceLock<Vec<f64>>,
    curvature: [OnceLock<Arc<Curvature>>; 3],
    intrinsic: [OnceLock<IntrinsicLaplacian>; 2],
    delta1: [OnceLock<SparseMatrix>; 3],
    delta2: OnceLock<SparseMatrix>,
    gradient: GradientOps,
}

/// The gradient, divergence and curl with their per-face data (see [`operators::gradient`]).
#[derive(Debug, Default)]
struct GradientOps {
    gradient: OnceLock<SparseMatrix>,
    divergence: OnceLock<SparseMatrix>,
    curl: OnceLock<SparseMatrix>,
    face_areas: OnceLock<Vec<f64>>,
    face_normals: OnceLock<Vec<DVec3>>,
}

/// A triangle mesh with its topology, measures and lazily computed operators (see the
/// [module documentation](self)).
///
/// Every accessor returning `&T` computes the value the first time it is asked for and returns
/// the same stored value afterwards. Two threads asking for the same value at once wait for one
/// computation, except for the fallible ones (⋆2, the curvature, the symbolic analysis), where
/// a race may compute twice and keep one (both results are equal).
#[derive(Debug)]
pub struct Surface {
    loaded: LoadedMesh,
    named: bool,
    topo: OnceLock<Topology>,
    policy: DegeneratePolicy,
    /// The faces' areas, built with the surface (where degenerate faces are refused or kept).
    /// The cotangents are recomputed from the positions where L, the masses, the cotan weights
    /// and the curvature use them; the table of [`Measures`] is built only when asked for.
    areas: FaceAreas,
    pattern: OnceLock<LaplacianPattern>,
    symbolic: OnceLock<SymbolicAnalysis>,
    d0: OnceLock<SparseMatrix>,
    d1: OnceLock<SparseMatrix>,
    geom: Geometry,
}

/// The index of a mass kind in the per-kind caches.
fn slot(kind: MassKind) -> usize {
    match kind {
        MassKind::Barycentric => 0,
        MassKind::Circumcentric => 1,
        MassKind::Mixed => 2,
    }
}

/// `cell`'s value, computing it with `f` if it has none; an error is returned and not stored.
fn try_once<T>(cell: &OnceLock<T>, f: impl FnOnce() -> Result<T>) -> Result<&T> {
    if let Some(v) = cell.get() {
        return Ok(v);
    }
    let v = f()?;
    Ok(cell.get_or_init(|| v))
}

impl Surface {
    /// A surface from a validated mesh (see [`TriMesh::new`]), with no source name.
    ///
    /// Builds the faces' areas now, which is where degenerate faces are refused or kept; the
    /// topology and everything else on first use.
    ///
    /// # Errors
    /// [`Error::DegenerateFaces`] naming the zero-area faces under [`DegeneratePolicy::Error`].
    pub fn new(mesh: TriMesh, policy: DegeneratePolicy) -> Result<Surface> {
        Surface::build(
            LoadedMesh {
                mesh,
                polygons_split: 0,
                source: "<arrays>".into(),
                builtin: None,
            },
            false,
            policy,
        )
    }

    /// A surface from a mesh as read ([`crate::io::load`]): it keeps the source name (for
    /// reports and export headers) and the built-in surface, if any (for the analytic errors
    /// of [`Surface::curvature_summary`]).
    ///
    /// # Errors
    /// As [`Surface::new`].
    pub fn from_loaded(loaded: LoadedMesh, policy: DegeneratePolicy) -> Result<Surface> {
        Surface::build(loaded, true, policy)
    }

    /// Read a mesh file or build a built-in surface (`torus:64x32`) and make a surface of it.
    ///
    /// # Errors
    /// Those of [`crate::io::load`] (naming the file and element) and of [`Surface::new`].
    pub fn load(spec: &str, policy: DegeneratePolicy) -> Result<Surface> {
        Surface::from_loaded(crate::io::load(spec)?, policy)
    }

    fn build(loaded: LoadedMesh, named: bool, policy: DegeneratePolicy) -> Result<Surface> {
        let areas = FaceAreas::new(&loaded.mesh, policy)?;
        Ok(Surface {
            loaded,
            named,
            topo: OnceLock::new(),
            policy,
            areas,
            pattern: OnceLock::new(),
            symbolic: OnceLock::new(),
            d0: OnceLock::new(),
            d1: OnceLock::new(),
            geom: Geometry::default(),
        })
    }

    /// Move the vertices: `positions` (length V, finite) replace the current ones, the
    /// connectivity stays. The faces' areas are rebuilt now and every geometric quantity on its
    /// next use; the topology, d0, d1, the pattern of L and its symbolic analysis are kept.
    /// The mesh is no longer a built-in surface (no analytic errors); its source name stays.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a length other than V; [`Error::InvalidMesh`] naming the
    /// first non-finite position; [`Error::DegenerateFaces`] under [`DegeneratePolicy::Error`].
    /// On error the surface is unchanged.
    pub fn set_positions(&mut self, positions: Vec<DVec3>) -> Result<()> {
        let n = self.loaded.mesh.n_vertices();
        if positions.len() != n {
            return Err(Error::arg(
                "positions",
                format!("{} positions for a mesh of {n} vertices", positions.len()),
            ));
        }
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(Error::invalid(
                Location::Vertex(i),
                format!("non-finite coordinate {:?}", positions[i].to_array()),
            ));
        }
        let old = std::mem::replace(&mut self.loaded.mesh.positions, positions);
        match FaceAreas::new(&self.loaded.mesh, self.policy) {
            Ok(a) => {
                self.areas = a;
                self.geom = Geometry::default();
                self.loaded.builtin = None;
                Ok(())
            }
            Err(e) => {
                self.loaded.mesh.positions = old;
                Err(e)
            }
        }
    }

    /// The mesh (V positions, F triangles).
    pub fn mesh(&self) -> &TriMesh {
        &self.loaded.mesh
    }

    /// The mesh with its source name and built-in surface, as [`crate::export::export`] and
    /// [`MeshReport::new`] take it (source `<arrays>` when the surface was made from a
    /// [`TriMesh`]).
    pub fn loaded(&self) -> &LoadedMesh {
        &self.loaded
    }

    /// Where the mesh came from (a path or a built-in specification), `None` when it was made
    /// from a [`TriMesh`].
    pub fn source(&self) -> Option<&str> {
        self.named.then_some(self.loaded.source.as_str())
    }

    /// The built-in surface the mesh is (until [`Surface::set_positions`]).
    pub fn builtin(&self) -> Option<&Builtin> {
        self.loaded.builtin.as_ref()
    }

    /// The topology (edges low → high vertex index, faces' edges and signs, boundary, ...),
    /// built on first use: L, the masses and the measures do not need it (an export of L and M
    /// never builds it), d0, d1, the curvature, the report and the solvers do.
    pub fn topology(&self) -> &Topology {
        self.topo.get_or_init(|| Topology::new(&self.loaded.mesh))
    }

    /// The degenerate-face policy the measures were built with.
    pub fn policy(&self) -> DegeneratePolicy {
        self.policy
    }

    /// The per-face areas and cotangents of the current positions, [`Measures::new`] bit for
    /// bit: the surface's [`FaceAreas`] with their [`FaceAreas::cotangent_table`], built on
    /// first use (L, the masses, the cotan weights and the curvature do not need the table).
    pub fn measures(&self) -> &Measures {
        self.geom.measures.get_or_init(|| Measures {
            areas: self.areas.clone(),
            cotangents: self.areas.cotangent_table(&self.loaded.mesh),
        })
    }

    /// The per-face areas, degenerate faces and policy of the current positions
    /// ([`FaceAreas::new`]): [`Surface::measures`] without the cotangents.
    pub fn areas(&self) -> &FaceAreas {
        &self.areas
    }

    /// The report of `hodge info` ([`MeshReport::new`]).
    ///
    /// # Errors
    /// As [`MeshReport::new`] (a total area that overflows f64).
    pub fn report(&self) -> Result<MeshReport> {
        MeshReport::new(&self.loaded, self.topology())
    }

    /// The sparsity pattern of L (V×V: the diagonal and one entry per edge each side), shared
    /// by L, the Galerkin mass and M + tL; kept by [`Surface::set_positions`].
    pub fn pattern(&self) -> &LaplacianPattern {
        self.pattern
            .get_or_init(|| LaplacianPattern::new(self.topology()))
    }

    /// The symbolic Cholesky analysis (fill-reducing ordering and factor structure) of L's
    /// pattern with the default [`CholeskyOptions`]; reused by [`Surface::screened_poisson`]
    /// and kept by [`Surface::set_positions`].
    ///
    /// # Errors
    /// Those of [`SymbolicAnalysis::new`] (faer out of memory or index range).
    pub fn symbolic(&self) -> Result<&SymbolicAnalysis> {
        try_once(&self.symbolic, || {
            SymbolicAnalysis::new(self.laplacian(), CholeskyOptions::default())
        })
    }

    /// Cotan weights $w_e = \tfrac12(\cot\alpha_e+\cot\beta_e)$ (length E, one cotangent on a
    /// boundary edge), the diagonal of ⋆1: [`operators::cotan_weights`]. May be zero or
    /// negative.
    pub fn cotan_weights(&self) -> &[f64] {
        self.geom.weights.get_or_init(|| {
            operators::cotan_weights_of_positions(&self.loaded.mesh, self.topology(), &self.areas)
        })
    }

    /// The cotan Laplacian L (V×V, symmetric positive semidefinite, **weak**): $L_{ij} = -w_{ij}$,
    /// $L_{ii} = \sum_j w_{ij}$, $L\mathbf 1 = 0$; libigl's `cotmatrix` is −L. Assembled by
    /// [`LaplacianPattern::assemble`] on [`Surface::pattern`] from [`Surface::cotan_weights`]
    /// when the pattern is built, else from the faces' areas and positions (no topology needed):
    /// bit for bit the same matrix, [`operators::laplacian`] and [`operators::cotan_laplacian`].
    pub fn laplacian(&self) -> &SparseMatrix {
        self.geom
            .laplacian
            .get_or_init(|| match self.pattern.get() {
                // A solve or a flow built the pattern: fill it.
                Some(pattern) => pattern.assemble(self.cotan_weights()),
                // Else the one-off assembly from the positions, which needs no topology: the
                // same matrix, bit for bit.
                None => operators::cotan_laplacian_of_areas(&self.loaded.mesh, &self.areas),
            })
    }

    /// The number of edges E: the topology's, or, while the topology is not built, from L's
    /// pattern, which costs less than the topology where L is wanted anyway (an export of L
    /// and M). L has one entry per edge on each side and one per vertex, and no entry for an
    /// edge whose two ends are one vertex (a side of a face with a repeated index), which the
    /// topology keeps, once per such vertex: E = (nnz(L) − V)/2 + that number of vertices.
    pub fn n_edges(&self) -> usize {
        if let Some(t) = self.topo.get() {
            return t.n_edges();
        }
        let l = self.laplacian();
        let mesh = &self.loaded.mesh;
        let mut looped = vec![false; mesh.n_vertices()];
        for t in &mesh.triangles {
            for k in 0..3 {
                if t[k] == t[(k + 1) % 3] {
                    looped[t[k] as usize] = true;
                }
            }
        }
        (l.compute_nnz() - l.nrows()) / 2 + looped.iter().filter(|&&x| x).count()
    }

    /// The diagonal of the mass of `kind` (length V, **weak**: vertex dual areas, 0 at
    /// unreferenced vertices; circumcentric may be negative): [`operators::mass_diagonal`].
    pub fn mass_diagonal(&self, kind: MassKind) -> &[f64] {
        self.geom.mass[slot(kind)].get_or_init(|| {
            operators::mass_diagonal_of_positions(&self.loaded.mesh, &self.areas, kind)
        })
    }

    /// ⋆0 = M (V×V diagonal) of `kind`: [`operators::star0`]. Maps pointwise 0-forms to
    /// integrated dual 2-forms.
    pub fn star0(&self, kind: MassKind) -> &SparseMatrix {
        self.geom.star0[slot(kind)].get_or_init(|| operators::diagonal(self.mass_diagonal(kind)))
    }

    /// ⋆0⁻¹ (V×V diagonal, 1/A_i; 0 at unreferenced vertices, the pseudo-inverse).
    ///
    /// # Errors
    /// [`NonInvertible`] naming the first referenced vertex of zero (or non-finite) mass: the
    /// quantity is not defined on this mesh (the export skips it under `all`); `?` turns it
    /// into [`Error::Numerical`].
    pub fn star0_inv(&self, kind: MassKind) -> std::result::Result<&SparseMatrix, NonInvertible> {
        let r = self.geom.star0_inv[slot(kind)].get_or_init(|| {
            operators::try_invert_diagonal(self.mass_diagonal(kind), "vertex", |i| {
                !self.topology().is_referenced(i)
            })
            .map(|d| operators::diagonal(&d))
        });
        r.as_ref().map_err(Clone::clone)
    }

    /// ⋆1 (E×E diagonal, the cotan weights): [`operators::star1`].
    pub fn star1(&self) -> &SparseMatrix {
        self.geom
            .star1
            .get_or_init(|| operators::diagonal(self.cotan_weights()))
    }

    /// ⋆1⁻¹ (E×E diagonal, 1/w_e).
    ///
    /// # Errors
    /// [`NonInvertible`] naming the first edge whose cotan weight is zero (as on `torus`,
    /// whose quads split into right triangles); `?` turns it into [`Error::Numerical`].
    pub fn star1_inv(&self) -> std::result::Result<&SparseMatrix, NonInvertible> {
        let r = self.geom.star1_inv.get_or_init(|| {
            operators::try_invert_diagonal(self.cotan_weights(), "edge", |_| false)
                .map(|d| operators::diagonal(&d))
        });
        r.as_ref().map_err(Clone::clone)
    }

    /// ⋆2 (F×F diagonal, 1/A_f; maps integrated 2-forms to pointwise values):
    /// [`operators::star2`].
    ///
    /// # Errors
    /// [`Error::InvalidMesh`] naming the first face of zero area (a dropped degenerate face).
    pub fn star2(&self) -> Result<&SparseMatrix> {
        try_once(&self.geom.star2, || operators::star2(&self.areas))
    }

    /// ⋆2⁻¹ (F×F diagonal, A_f): the inverse of [`Surface::star2`]'s diagonal, as the export
    /// writes it; 0 on degenerate faces (the pseudo-inverse, as ⋆2 is 0 there).
    ///
    /// # Errors
    /// As [`Surface::star2`].
    pub fn star2_inv(&self) -> Result<&SparseMatrix> {
        try_once(&self.geom.star2_inv, || {
            let d = operators::star2_diagonal(&self.areas)?;
            Ok(operators::diagonal(&operators::invert_diagonal(
                &d,
                "face",
                |f| self.areas.is_degenerate(f),
            )?))
        })
    }

    /// d0 (E×V): −1 at each edge's tail (lower index), +1 at its head: [`operators::d0`].
    /// Topological; kept by [`Surface::set_positions`].
    pub fn d0(&self) -> &SparseMatrix {
        self.d0.get_or_init(|| operators::d0(self.topology()))
    }

    /// d1 (F×E): ±1 following each face's orientation, $d_1 d_0 = 0$: [`operators::d1`].
    /// Topological; kept by [`Surface::set_positions`].
    pub fn d1(&self) -> &SparseMatrix {
        self.d1.get_or_init(|| operators::d1(self.topology()))
    }

    /// The linear-FEM (Galerkin) mass (V×V, **weak**, symmetric positive definite on referenced
    /// vertices; row sums are the barycentric areas): [`operators::galerkin_mass`] on L's
    /// pattern.
    pub fn galerkin_mass(&self) -> &SparseMatrix {
        self.geom
            .galerkin
            .get_or_init(|| operators::galerkin_mass(self.topology(), &self.areas, self.pattern()))
    }

    /// Integrated angle defects (length V): $2\pi - \sum\theta$ at interior vertices, $\pi -
    /// \sum\theta$ at boundary ones: [`crate::curvature::angle_defects`]. Weak (integrated);
    /// equal to libigl's `gaussian_curvature` at interior vertices.
    pub fn angle_defects(&self) -> &[f64] {
        self.geom.angle_defects.get_or_init(|| {
            crate::curvature::angle_defects(&self.loaded.mesh, self.topology(), &self.areas)
        })
    }

    /// The curvature with the diagonal mass `kind` ([`Curvature::compute`]): pointwise H
    /// (> 0 on a sphere with outward normals), K, κ₁ ≥ κ₂ and the integrated angle defects,
    /// normals, Gauss–Bonnet and diagnostics.
    ///
    /// # Errors
    /// Those of [`Curvature::compute`] (none for a surface's own mesh, topology and measures).
    pub fn curvature(&self, kind: MassKind) -> Result<&Curvature> {
        self.curvature_cell(kind).map(|c| &**c)
    }

    /// The same curvature as [`Surface::curvature`], shared: the `Arc` keeps it alive past
    /// [`Surface::set_positions`] or the surface itself, so that a caller may hand out views
    /// of its arrays (the Python package's `Mesh.curvature` does, without copying them).
    ///
    /// # Errors
    /// As [`Surface::curvature`].
    pub fn curvature_shared(&self, kind: MassKind) -> Result<Arc<Curvature>> {
        self.curvature_cell(kind).cloned()
    }

    fn curvature_cell(&self, kind: MassKind) -> Result<&Arc<Curvature>> {
        try_once(&self.geom.curvature[slot(kind)], || {
            Curvature::compute(&self.loaded.mesh, self.topology(), &self.areas, kind).map(Arc::new)
        })
    }

    /// The summary of `hodge curvature --json` for the mass `kind` ([`CurvatureSummary::new`],
    /// with the analytic errors when the surface is a built-in one).
    ///
    /// # Errors
    /// As [`Surface::curvature`].
    pub fn curvature_summary(&self, kind: MassKind) -> Result<CurvatureSummary> {
        let c = self.curvature(kind)?;
        Ok(CurvatureSummary::new(
            &self.loaded.mesh,
            self.topology().n_edges(),
            c,
            &self.loaded.source,
            self.loaded.builtin.as_ref(),
        ))
    }

    /// The screened Poisson problem $(M + tL)u = Mf$ (pointwise $u - t\Delta u = f$) with the
    /// diagonal mass `kind`, factored with [`Surface::symbolic`] (no new ordering or
    /// analysis): [`ScreenedPoisson::with_symbolic`].
    ///
    /// # Errors
    /// Those of [`ScreenedPoisson::with_symbolic`]: `t` not positive and finite, a mass that
    /// is not positive on a referenced vertex (naming it), a matrix that cannot be factored.
    pub fn screened_poisson(&self, t: f64, kind: MassKind) -> Result<ScreenedPoisson> {
        ScreenedPoisson::with_symbolic(
            self.topology(),
            self.symbolic()?.clone(),
            self.cotan_weights(),
            self.mass_diagonal(kind),
            t,
        )
    }

    /// The Poisson problem $Lu = M(f - \bar f)$ with zero mean per component (pointwise
    /// $-\Delta u = f - \bar f$) on the cotan weights and the mass `kind`, factored with
    /// [`Surface::symbolic`] (it pins one vertex per component on L's pattern):
    /// [`Poisson::with_symbolic`].
    ///
    /// # Errors
    /// Those of [`Poisson::with_symbolic`].
    pub fn poisson(&self, kind: MassKind) -> Result<Poisson> {
        Poisson::with_symbolic(
            self.topology(),
            self.symbolic()?.clone(),
            self.cotan_weights(),
            self.mass_diagonal(kind),
        )
    }

    /// The Poisson problem with the vertices `fixed` given values at each solve
    /// ([`Poisson::solve_fixed`]; [`Poisson::harmonic`] for harmonic interpolation), on the
    /// cotan weights and the mass `kind`: [`Poisson::with_fixed`]. The reduced pattern gets its
    /// own analysis (made once per `Poisson`). An empty `fixed` is [`Surface::poisson`].
    ///
    /// # Errors
    /// Those of [`Poisson::with_fixed`].
    pub fn poisson_fixed(&self, kind: MassKind, fixed: &[usize]) -> Result<Poisson> {
        if fixed.is_empty() {
            return self.poisson(kind);
        }
        Poisson::with_fixed(
            self.topology(),
            self.cotan_weights(),
            self.mass_diagonal(kind),
            fixed,
            CholeskyOptions::default(),
        )
    }

    /// The screened Poisson problem with the vertices `fixed` given values at each solve
    /// ([`ScreenedPoisson::solve_fixed`]): [`ScreenedPoisson::with_fixed`]. An empty `fixed`
    /// is [`Surface::screened_poisson`].
    ///
    /// # Errors
    /// Those of [`ScreenedPoisson::with_fixed`].
    pub fn screened_poisson_fixed(
        &self,
        t: f64,
        kind: MassKind,
        fixed: &[usize],
    ) -> Result<ScreenedPoisson> {
        if fixed.is_empty() {
            return self.screened_poisson(t, kind);
        }
        ScreenedPoisson::with_fixed(
            self.topology(),
            self.cotan_weights(),
            self.mass_diagonal(kind),
            t,
            fixed,
            CholeskyOptions::default(),
        )
    }

    /// The `k` smallest eigenpairs of $L\varphi = \lambda M\varphi$ with the mass `kind`
    /// ([`crate::spectrum::eigenpairs`]): eigenvalues ascending (1/length², λ₀ ≈ 0),
    /// eigenvectors V×k, M-orthonormal. $L - \sigma M$ is factored with [`Surface::symbolic`]
    /// (no new ordering) when `options.cholesky` is the default.
    ///
    /// # Errors
    /// Those of [`crate::spectrum::eigenpairs`] (`k` = 0 or above the referenced vertices, a
    /// mass not positive on a referenced vertex, no convergence).
    pub fn spectrum(&self, k: usize, kind: MassKind, options: SpectrumOptions) -> Result<Spectrum> {
        // L − σM has L's pattern: the kept analysis serves when the options are the default.
        let symbolic = if options.cholesky == CholeskyOptions::default() {
            Some(self.symbolic()?.clone())
        } else {
            None
        };
        crate::spectrum::eigenpairs_with(
            self.topology(),
            self.cotan_weights(),
            self.mass_diagonal(kind),
            k,
            options,
            symbolic,
            &(),
        )
    }

    /// The gradient G (3F×V, pointwise; rows `3f..3f+2` are the x, y, z of face `f`):
    /// [`operators::gradient()`]. $G^\top AG = L$ with A the [`Surface::face_areas`].
    pub fn gradient(&self) -> &SparseMatrix {
        self.geom
            .gradient
            .gradient
            .get_or_init(|| operators::gradient(&self.loaded.mesh, &self.areas))
    }

    /// The weak divergence $D = -G^\top A$ (V×3F; $DG = -L$): [`operators::divergence`].
    pub fn divergence(&self) -> &SparseMatrix {
        self.geom
            .gradient
            .divergence
            .get_or_init(|| operators::divergence(&self.loaded.mesh, &self.areas))
    }

    /// The weak curl $C = G^\top AJ$ of a per-face vector field (V×3F; $CG = 0$ at interior
    /// vertices): [`operators::curl`].
    pub fn curl(&self) -> &SparseMatrix {
        self.geom
            .gradient
            .curl
            .get_or_init(|| operators::curl(&self.loaded.mesh, &self.areas))
    }

    /// Per-face areas (length F, weak; 0 on degenerate faces): [`operators::face_areas`].
    pub fn face_areas(&self) -> &[f64] {
        self.geom
            .gradient
            .face_areas
            .get_or_init(|| operators::face_areas(&self.areas))
    }

    /// Per-face unit normals (length F; zero on degenerate faces): [`operators::face_normals`].
    pub fn face_normals(&self) -> &[DVec3] {
        self.geom
            .gradient
            .face_normals
            .get_or_init(|| operators::face_normals(&self.loaded.mesh, &self.areas))
    }

    /// A heat-method geodesic distance solver with $t$ = `t_factor`·h² ([`HeatGeodesic::new`]):
    /// both factorisations are made now, each [`HeatGeodesic::distance`] costs two solves.
    ///
    /// # Errors
    /// Those of [`HeatGeodesic::new`].
    pub fn heat_geodesic(&self, t_factor: f64) -> Result<HeatGeodesic> {
        HeatGeodesic::new(self, t_factor)
    }

    /// How many cotan weights (⋆1 entries) are negative, zero and positive: where some is not
    /// positive the ⋆1 inner product on 1-forms is indefinite or degenerate (see
    /// [`WeightSigns`]).
    pub fn weight_signs(&self) -> WeightSigns {
        WeightSigns::of(self.cotan_weights())
    }

    /// The weak Hodge Laplacian on 1-forms $\Delta_1 = \star_1 d_0\star_0^{-1}d_0^\top\star_1 +
    /// d_1^\top\star_2 d_1$ (E×E, symmetric; positive semidefinite where ⋆0 and ⋆1 are
    /// positive, see [`Surface::weight_signs`]) with ⋆0 the mass `kind`:
    /// [`forms::hodge_laplacian1`]. Weak (integrated); pointwise is
    /// [`Surface::hodge_laplacian1_pointwise`].
    ///
    /// # Errors
    /// [`Error::Numerical`] when ⋆0⁻¹ does not exist (a referenced vertex of zero mass).
    pub fn hodge_laplacian1(&self, kind: MassKind) -> Result<&SparseMatrix> {
        try_once(&self.geom.delta1[slot(kind)], || {
            Ok(forms::hodge_laplacian1(
                self.d0(),
                self.d1(),
                self.star0_inv(kind)?,
                self.star1(),
                self.star2()?,
            ))
        })
    }

    /// The weak Hodge Laplacian on 1-forms with the Whitney mass in place of ⋆1,
    /// $M_1 d_0\star_0^{-1}d_0^\top M_1 + d_1^\top\star_2 d_1$ (E×E, symmetric, positive
    /// semidefinite on every mesh, with null space the $M_1$-harmonic forms: 2g on a closed
    /// surface); its eigenproblem is generalised with $M_1$: $\Delta_1 x = \lambda M_1 x$.
    /// [`forms::hodge_laplacian1`] with `star1` = [`Surface::whitney_mass1`], assembled at each
    /// call.
    ///
    /// # Errors
    /// As [`Surface::hodge_laplacian1`].
    pub fn hodge_laplacian1_whitney(&self, kind: MassKind) -> Result<SparseMatrix> {
        Ok(forms::hodge_laplacian1(
            self.d0(),
            self.d1(),
            self.star0_inv(kind)?,
            &self.whitney_mass1(),
            self.star2()?,
        ))
    }

    /// The pointwise Hodge Laplacian on 1-forms $\star_1^{-1}\Delta_1$ (E×E):
    /// [`forms::hodge_laplacian1_pointwise`].
    ///
    /// # Errors
    /// As [`Surface::hodge_laplacian1`], and [`Error::Numerical`] naming the first edge of
    /// zero cotan weight (⋆1⁻¹ does not exist).
    pub fn hodge_laplacian1_pointwise(&self, kind: MassKind) -> Result<SparseMatrix> {
        let weak = self.hodge_laplacian1(kind)?;
        Ok(forms::hodge_laplacian1_pointwise(self.star1_inv()?, weak))
    }

    /// The weak Hodge Laplacian on 2-forms $\Delta_2 = \star_2 d_1\star_1^{-1}d_1^\top\star_2$
    /// (F×F, symmetric): [`forms::hodge_laplacian2`]. Weak; pointwise is
    /// [`Surface::hodge_laplacian2_pointwise`].
    ///
    /// # Errors
    /// [`Error::Numerical`] naming the first edge of zero cotan weight (⋆1⁻¹ does not exist).
    pub fn hodge_laplacian2(&self) -> Result<&SparseMatrix> {
        try_once(&self.geom.delta2, || {
            Ok(forms::hodge_laplacian2(
                self.d1(),
                self.star1_inv()?,
                self.star2()?,
            ))
        })
    }

    /// The pointwise Hodge Laplacian on 2-forms $\star_2^{-1}\Delta_2$ (F×F):
    /// [`forms::hodge_laplacian2_pointwise`].
    ///
    /// # Errors
    /// As [`Surface::hodge_laplacian2`].
    pub fn hodge_laplacian2_pointwise(&self) -> Result<SparseMatrix> {
        let weak = self.hodge_laplacian2()?;
        Ok(forms::hodge_laplacian2_pointwise(self.star2_inv()?, weak))
    }

    /// The Whitney mass matrix of 1-forms $M_1$ (E×E, symmetric positive definite):
    /// [`forms::whitney_mass1`], assembled at each call.
    pub fn whitney_mass1(&self) -> SparseMatrix {
        forms::whitney_mass1(self.topology(), self.measures())
    }

    /// The inner product on 1-forms of `product`: $M_1$ or ⋆1's diagonal.
    pub fn one_form_metric(&self, product: OneFormProduct) -> OneFormMetric {
        match product {
            OneFormProduct::Whitney => OneFormMetric::Whitney(self.whitney_mass1()),
            OneFormProduct::Diagonal => OneFormMetric::Diagonal(self.cotan_weights().to_vec()),
        }
    }

    /// The factorisations of the Hodge decomposition of 1-forms ([`HodgeDecomposer`]) in the
    /// Whitney inner product (valid on every mesh), made now; call
    /// [`HodgeDecomposer::decompose`] for each 1-form.
    ///
    /// # Errors
    /// Those of [`HodgeDecomposer::new`] (a non-manifold or inconsistently oriented edge).
    pub fn hodge_decomposer(&self, options: CholeskyOptions) -> Result<HodgeDecomposer> {
        self.hodge_decomposer_with(OneFormProduct::Whitney, options)
    }

    /// As [`Surface::hodge_decomposer`] in the inner product `product`.
    ///
    /// # Errors
    /// Those of [`HodgeDecomposer::new`] (for the diagonal ⋆1: a zero cotan weight, a system
    /// that is not positive definite).
    pub fn hodge_decomposer_with(
        &self,
        product: OneFormProduct,
        options: CholeskyOptions,
    ) -> Result<HodgeDecomposer> {
        HodgeDecomposer::new(
            self.topology(),
            self.d0(),
            self.d1(),
            self.cotan_weights(),
            self.one_form_metric(product),
            options,
        )
    }

    /// A basis of the harmonic 1-forms (E×2g, tree–cotree cocycles projected to their harmonic
    /// parts) in the Whitney inner product: [`forms::harmonic_basis`].
    ///
    /// # Errors
    /// Those of [`forms::harmonic_basis`] (a mesh with boundary or not a closed orientable
    /// manifold, naming the first offending element).
    pub fn harmonic_basis(&self, options: CholeskyOptions) -> Result<HarmonicBasis> {
        self.harmonic_basis_with(OneFormProduct::Whitney, options)
    }

    /// As [`Surface::harmonic_basis`] in the inner product `product`.
    ///
    /// # Errors
    /// As [`Surface::harmonic_basis`].
    pub fn harmonic_basis_with(
        &self,
        product: OneFormProduct,
        options: CholeskyOptions,
    ) -> Result<HarmonicBasis> {
        forms::harmonic_basis(
            self.topology(),
            self.d0(),
            self.cotan_weights(),
            self.one_form_metric(product),
            options,
        )
    }

    /// The Whitney interpolation of the 1-form `omega` (length E) at each face's barycentre
    /// (length F): [`forms::whitney_field`].
    ///
    /// # Errors
    /// As [`forms::whitney_field`].
    pub fn whitney_field(&self, omega: &[f64]) -> Result<Vec<DVec3>> {
        forms::whitney_field(&self.loaded.mesh, self.topology(), omega)
    }

    /// A per-face vector field (length F) as a 1-form (length E), by integration along the
    /// edges: [`forms::integrate_face_field`].
    ///
    /// # Errors
    /// As [`forms::integrate_face_field`].
    pub fn integrate_face_field(&self, field: &[DVec3]) -> Result<Vec<f64>> {
        forms::integrate_face_field(&self.loaded.mesh, self.topology(), field)
    }

    /// The Laplacian of the intrinsic Delaunay triangulation with its masses
    /// ([`crate::intrinsic::intrinsic_delaunay`], [`IntrinsicLaplacian::mass_of`]), computed
    /// once.
    ///
    /// # Errors
    /// Those of [`crate::intrinsic::intrinsic_delaunay`] (a zero-area face).
    pub fn intrinsic_delaunay(&self) -> Result<&IntrinsicLaplacian> {
        try_once(&self.geom.intrinsic[0], || {
            crate::intrinsic::intrinsic_delaunay(self.mesh(), self.topology())
        })
    }

    /// The robust (tufted, mollified) Laplacian of Sharp and Crane 2020 with its mass, at
    /// robust-laplacian's default mollification
    /// ([`crate::intrinsic::robust_laplacian`] with [`crate::intrinsic::DEFAULT_MOLLIFY_FACTOR`]),
    /// computed once. For another factor call [`crate::intrinsic::robust_laplacian`].
    ///
    /// # Errors
    /// Those of [`crate::intrinsic::robust_laplacian`].
    pub fn robust_laplacian(&self) -> Result<&IntrinsicLaplacian> {
        try_once(&self.geom.intrinsic[1], || {
            crate::intrinsic::robust_laplacian(
                self.mesh(),
                self.topology(),
                crate::intrinsic::DEFAULT_MOLLIFY_FACTOR,
            )
        })
    }

    /// L and the diagonal mass of the Laplacian `kind`: the cotan L with the mass `mass` of the
    /// mesh, or an intrinsic one ([`Surface::intrinsic_delaunay`], [`Surface::robust_laplacian`])
    /// with the mass `mass` of its intrinsic triangles
    /// ([`IntrinsicLaplacian::mass_of`]). Both cached.
    ///
    /// # Errors
    /// Those of the intrinsic Laplacians.
    pub fn laplacian_of(
        &self,
        kind: crate::intrinsic::LaplacianKind,
        mass: MassKind,
    ) -> Result<(&SparseMatrix, &[f64])> {
        Ok(match self.intrinsic(kind)? {
            None => (self.laplacian(), self.mass_diagonal(mass)),
            Some(i) => (&i.laplacian, i.mass_of(mass)),
        })
    }

    /// The intrinsic Laplacian `kind` ([`Surface::intrinsic_delaunay`],
    /// [`Surface::robust_laplacian`]), cached; `None` for the cotan L.
    ///
    /// # Errors
    /// Those of the intrinsic Laplacians.
    pub fn intrinsic(
        &self,
        kind: crate::intrinsic::LaplacianKind,
    ) -> Result<Option<&IntrinsicLaplacian>> {
        use crate::intrinsic::LaplacianKind as K;
        Ok(match kind {
            K::Cotan => None,
            K::IntrinsicDelaunay => Some(self.intrinsic_delaunay()?),
            K::Robust => Some(self.robust_laplacian()?),
        })
    }

    /// A smoothing flow starting from the current positions ([`Flow::new`]; the flow owns a
    /// copy of the mesh and moves it step by step). An implicit flow with no fixed vertex
    /// factors on [`Surface::symbolic`] (made now if not yet) instead of analysing the same
    /// pattern again; its steps are the same to the bit.
    ///
    /// # Errors
    /// Those of [`Flow::new`] and [`Surface::symbolic`].
    pub fn flow(&self, options: FlowOptions) -> Result<Flow> {
        Flow::from_surface(self, options)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slots_are_distinct() {
        let mut s: Vec<usize> = MassKind::ALL.iter().map(|&k| slot(k)).collect();
        s.sort_unstable();
        assert_eq!(s, vec![0, 1, 2]);
    }
}

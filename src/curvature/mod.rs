//! Curvature from the operators: mean-curvature normal, signed mean curvature, angle defects,
//! Gaussian and principal curvatures, geodesic curvature on the boundary, Gauss–Bonnet.
//!
//! Names say what a function returns: *integrated* quantities (angle defects, $Lx$, the hinge
//! mean curvature $\psi_e\lvert e\rvert/2$) are sums over a dual cell or an edge; *pointwise* ones
//! ($K$, $H$, $HN$, $\kappa_{1,2}$) are integrated ones divided by the cell's area $A_i$.
//!
//! | quantity | formula | kind |
//! |---|---|---|
//! | area gradient | $(Lx)_i = \nabla_{x_i}\text{Area}$ | integrated |
//! | mean-curvature normal | $H_iN_i = \tfrac12 (M^{-1}Lx)_i$ | pointwise |
//! | mean curvature | $H_i = \pm\lvert H_iN_i\rvert$, sign of $H_iN_i\cdot n_i$ ($n$ outward) | pointwise |
//! | hinge mean curvature | $\psi_e\lvert e\rvert/2$, $\psi_e$ the turning angle | integrated, per edge |
//! | angle defect | $D_i = 2\pi - \sum\theta$ (interior) | integrated |
//! | geodesic curvature | $\pi - \sum\theta$ (boundary) | integrated |
//! | Gaussian curvature | $K_i = D_i/A_i$ (interior) | pointwise |
//! | principal curvatures | $\kappa_{1,2} = H \pm \sqrt{\max(H^2-K, 0)}$ | pointwise |
//!
//! **Mass matrix and convergence.** The pointwise values depend on the vertex areas $A_i$. With
//! mixed (or, on acute meshes, circumcentric) areas they converge to the smooth curvature at second
//! order on regular meshes (the torus and icosphere tests check it). Barycentric areas do *not*
//! converge pointwise in general: on the icosphere the errors of H and K stay near 0.146 at every
//! level, because the barycentric cell of a vertex is not its Voronoi cell on that mesh.
//!
//! **Boundary vertices.** There $M^{-1}Lx$ contains the curvature of the boundary curve, and the
//! angle sum measures how the boundary turns (its geodesic curvature), not the surface's
//! curvature. hodge therefore sets the pointwise surface curvatures $H$, $K$, $\kappa_{1,2}$ to
//! **0 at boundary vertices** (and flags them in [`Curvature::boundary`]), keeps the raw
//! $\tfrac12M^{-1}Lx$ in [`Curvature::mean_curvature_normal`], and reports $\pi - \sum\theta$ in
//! [`Curvature::integrated_geodesic_curvature`]. Summary statistics and analytic errors use
//! interior vertices only.

mod summary;

pub use summary::{AnalyticError, CurvatureSummary, Stats, analytic_error};

use crate::error::Result;
use crate::geometry::scatter::{Accumulators, scatter_corners, scatter_corners_into};
use crate::geometry::{FaceAreas, triangle};
use crate::mesh::TriMesh;
use crate::operators::{self, MassKind};
use crate::slices::filled;
use crate::topology::Topology;
use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

/// Sum of the corner angles at each vertex, $\sum_{f\ni i}\theta_i^f$ (radians; zero at an
/// unreferenced vertex; dropped degenerate faces contribute nothing).
///
/// Computed in parallel, each vertex summing its faces in face order (thread-count independent).
pub fn angle_sums(mesh: &TriMesh, measures: &FaceAreas) -> Vec<f64> {
    scatter_corners(mesh.n_vertices(), &mesh.triangles, |f| {
        if measures.is_active(f) {
            triangle::corner_angles(&mesh.corners(f))
        } else {
            [0.0; 3]
        }
    })
}

/// Integrated angle defects $D_i = \Theta_i - \sum\theta$ (radians), with $\Theta_i$ the flat
/// angle sum of [`Topology::flat_angle_sums`]: $2\pi - \sum\theta$ at an interior vertex, and the
/// integrated geodesic curvature $\pi - \sum\theta$ at a boundary vertex.
///
/// $\sum_i D_i = 2\pi\chi$ holds exactly (to rounding) on every mesh, closed or not. With faces
/// dropped ([`DegeneratePolicy::Drop`](crate::geometry::DegeneratePolicy::Drop)) the dropped
/// faces are absent here as everywhere: $\Theta_i$ and χ are those of the faces that remain
/// ([`Topology::flat_angle_sums_of_faces`]), so a vertex that only dropped faces use has
/// $D_i = 0$ and the sum is $2\pi\chi$ of the remaining faces, the χ that
/// [`Curvature::compute`] reports.
pub fn angle_defects(mesh: &TriMesh, topo: &Topology, measures: &FaceAreas) -> Vec<f64> {
    let theta = flat_angle_sums(topo, measures).0;
    angle_sums(mesh, measures)
        .into_iter()
        .zip(theta)
        .map(|(s, t)| t - s)
        .collect()
}

/// The flat angle sums Θ and the Euler characteristic χ of the faces that take part: those of
/// [`Topology`], or with dropped faces those of the faces that remain.
fn flat_angle_sums(topo: &Topology, measures: &FaceAreas) -> (Vec<f64>, i64) {
    if measures.any_dropped() {
        topo.flat_angle_sums_of_faces(|f| measures.is_active(f))
    } else {
        (topo.flat_angle_sums(), topo.euler_characteristic())
    }
}

/// The principal curvatures $[H + r, H - r]$, $r = \sqrt{\max(H^2-K, 0)}$, and the discriminant
/// $H^2 - K$ (negative where they are clamped to H): the one formula of
/// [`Curvature::principal_curvatures`] and of the check in [`Curvature::compute`].
#[inline]
fn principal(h: f64, k: f64) -> ([f64; 2], f64) {
    let disc = h * h - k;
    let r = disc.max(0.0).sqrt();
    ([h + r, h - r], disc)
}

/// Hinge (edge) mean curvature $\psi_e\lvert e\rvert/2$ per edge (length E), **integrated**: it
/// sums to the total mean curvature $\int H\,dA$ of the Steiner formula. $\psi_e$ is the turning
/// angle of [`crate::geometry::turning_angles`] (positive on convex edges, zero on boundary and non-manifold edges).
///
/// Meaningful as a total, not locally (see the lecture notes: it is linear in ψ and assumes one
/// principal direction along the edge).
///
/// The signs follow the faces' orientation as given, on all faces: reversing a component's
/// faces negates its values. [`Curvature::total_mean_curvature`] is the sum for outward
/// orientation instead (components found inward are counted reversed) and without dropped
/// faces.
pub fn hinge_mean_curvature(mesh: &TriMesh, topo: &Topology) -> Vec<f64> {
    crate::geometry::per_edge_turning(mesh, topo, hinge_kernel)
}

/// $\psi_e\lvert e\rvert/2$ from the turning angle and the edge's length ([`triangle::norm`]).
#[inline]
fn hinge_kernel(psi: f64, length: f64) -> f64 {
    0.5 * psi * length
}

/// Unit area-gradient vertex normals: $\pm (Lx)_i/\lVert (Lx)_i\rVert$, the direction of the
/// gradient of total area (the mean-curvature normal direction), with the sign chosen so that it
/// agrees with `reference` (an outward normal, e.g. area weighted).
///
/// Falls back to `reference[i]` where the area gradient says nothing about the surface normal:
/// at boundary vertices (where $Lx$ has an in-surface component from the boundary curve) and at
/// nearly flat vertices, $\lVert (Lx)_i\rVert \le 10^{-9}\sqrt{A_i}$ (that is, mean curvature times
/// the local length scale below about $10^{-9}$), with $A_i$ = `mass[i]`.
pub fn area_gradient_normals(
    area_gradient: &[DVec3],
    reference: &[DVec3],
    boundary: &[bool],
    mass: &[f64],
) -> Vec<DVec3> {
    (0..area_gradient.len())
        .into_par_iter()
        .with_min_len(4096)
        .map(|i| {
            let g = area_gradient[i];
            let len = g.length();
            if boundary[i] || len.is_nan() || len <= 1e-9 * mass[i].abs().sqrt() {
                return reference[i];
            }
            let n = g / len;
            if n.dot(reference[i]) < 0.0 { -n } else { n }
        })
        .collect()
}

/// The Gauss–Bonnet balance of a mesh (angles in radians).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GaussBonnet {
    /// $\sum_{\text{interior } i} D_i$, the total (integrated) Gaussian curvature (summed with
    /// compensation, and with the 2π of each vertex taken as the true π rather than fl(π)).
    pub total_angle_defect: f64,
    /// $\sum_{\text{boundary } i} (\pi - \sum\theta)$, the total geodesic curvature of the
    /// boundary (0 on a closed mesh). At a non-manifold vertex the flat angle sum of
    /// [`Topology::flat_angle_sums`] replaces 2π or π.
    pub total_geodesic_curvature: f64,
    /// Euler characteristic χ of the faces taking part (all faces unless some were dropped).
    pub euler_characteristic: i64,
    /// total_angle_defect + total_geodesic_curvature − 2πχ: zero up to rounding on every mesh.
    pub residual: f64,
}

/// Counts that tell whether to trust the numbers (all counts of elements, 0-based data elsewhere).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnostics {
    /// The degenerate-face policy applied: `error`, `drop` or `clamp(1e5)`.
    pub degenerate_policy: String,
    /// Faces found degenerate (zero area); dropped or clamped according to the policy.
    pub degenerate_faces: usize,
    /// Edges with a negative cotan weight $w_e < 0$ (L then is not an M-matrix).
    pub negative_cotan_weights: usize,
    /// Triangles with an obtuse angle (a negative cotangent).
    pub obtuse_triangles: usize,
    /// Referenced vertices whose circumcentric dual area is negative (whatever mass was chosen).
    pub negative_circumcentric_areas: usize,
    /// Interior (two-face) edges that are not locally Delaunay, $\alpha+\beta>\pi$. Computed as
    /// $\cot\alpha+\cot\beta<0$, which is the same condition for angles in $(0,\pi)$; so this is
    /// `negative_cotan_weights` without the boundary and non-manifold edges.
    pub non_delaunay_edges: usize,
    /// Vertices no (remaining) face uses: excluded (zero mass, every value 0).
    pub unreferenced_vertices: usize,
    /// Referenced vertices whose mass is exactly zero (e.g. only clamped zero-area faces):
    /// excluded like unreferenced ones, never divided by.
    pub zero_mass_vertices: usize,
    /// Referenced vertices on the boundary (H, K, κ set to 0 there).
    pub boundary_vertices: usize,
    /// Interior vertices with $H^2 < K$, where the principal curvatures are clamped to $\kappa_1 =
    /// \kappa_2 = H$.
    pub vertices_h2_below_k: usize,
    /// Closed, consistently oriented components whose faces were oriented inward (negative
    /// enclosed volume): their normals were flipped so that `normals` point outward, and their
    /// turning angles with them (in `total_mean_curvature`).
    pub inward_components_flipped: usize,
}

/// Per-vertex curvature of a mesh for one choice of mass matrix.
///
/// Pointwise fields are per unit area; integrated ones are sums over a vertex's dual cell (or an
/// edge). Vertices that no face uses, and referenced vertices of zero mass, are excluded: their
/// fields are zero and `referenced[i]` is false (resp. `mass[i] == 0`). At boundary vertices the
/// pointwise curvatures are 0 (see the module documentation). No field holds an inf or NaN.
#[derive(Debug, Clone)]
pub struct Curvature {
    /// The mass matrix kind used for the pointwise values.
    pub mass_kind: MassKind,
    /// Vertex dual areas $A_i$ (the mass diagonal).
    pub mass: Vec<f64>,
    /// Integrated area gradient $(Lx)_i = \nabla_{x_i}\mathrm{Area}$ (points outward on a sphere).
    pub area_gradient: Vec<DVec3>,
    /// Signed pointwise mean curvature $H_i = \pm\lvert H_iN_i\rvert$, the sign of $H_iN_i\cdot n_i$
    /// (positive on a sphere); 0 at boundary vertices.
    pub mean_curvature: Vec<f64>,
    /// Integrated angle defect $D_i = \Theta_i - \sum\theta$ ([`angle_defects`]); at boundary
    /// vertices this is the integrated geodesic curvature $\pi - \sum\theta$.
    pub angle_defect: Vec<f64>,
    /// Pointwise Gaussian curvature $K_i = D_i/A_i$ at interior vertices; 0 at boundary vertices
    /// (see `integrated_geodesic_curvature`).
    pub gaussian_curvature: Vec<f64>,
    /// Outward unit vertex normals, area weighted (the reference for the sign of H).
    pub normals: Vec<DVec3>,
    /// Total mean curvature $\sum_e \psi_e\lvert e\rvert/2 \approx \int H\,dA$ of the outward
    /// orientation: the turning angles of the components counted in
    /// [`Diagnostics::inward_components_flipped`] are reversed with their normals
    /// ([`triangle::reversed_turning_angle`]), and with dropped faces ψ_e is taken over the faces
    /// that remain. (The per-edge values as the faces are given are [`hinge_mean_curvature`].)
    pub total_mean_curvature: f64,
    /// Total area $\sum_f A_f$ of the faces taking part.
    pub total_area: f64,
    /// Whether each vertex lies on the boundary (an edge with one face taking part).
    pub boundary: Vec<bool>,
    /// Whether each vertex is used by a face taking part.
    pub referenced: Vec<bool>,
    /// The Gauss–Bonnet balance.
    pub gauss_bonnet: GaussBonnet,
    /// Trust diagnostics.
    pub diagnostics: Diagnostics,
}

impl Curvature {
    /// Whether vertex `i` has pointwise surface curvatures: referenced, non-zero mass, interior.
    #[inline]
    pub fn is_interior(&self, i: usize) -> bool {
        self.referenced[i] && self.mass[i] != 0.0 && !self.boundary[i]
    }

    /// Whether vertex `i` has a mass to divide by: referenced, non-zero and finite mass.
    #[inline]
    fn is_valid(&self, i: usize) -> bool {
        self.referenced[i] && self.mass[i] != 0.0 && self.mass[i].is_finite()
    }

    /// Pointwise mean-curvature normal $H_iN_i = \tfrac12 (M^{-1}Lx)_i$ (at boundary vertices the
    /// raw value, which includes the boundary curve's curvature); zero at excluded vertices.
    /// Computed on demand from `area_gradient` and `mass` (not stored: it is one division).
    pub fn mean_curvature_normal(&self) -> Vec<DVec3> {
        (0..self.mass.len())
            .into_par_iter()
            .with_min_len(4096)
            .map(|i| {
                if self.is_valid(i) {
                    0.5 * self.area_gradient[i] / self.mass[i]
                } else {
                    DVec3::ZERO
                }
            })
            .collect()
    }

    /// Pointwise principal curvatures $\kappa_{1,2} = H \pm \sqrt{\max(H^2-K, 0)}$ (κ₁ ≥ κ₂) at
    /// each vertex (length V); `[0, 0]` at boundary and excluded vertices, and $\kappa_1 =
    /// \kappa_2 = H$ where $H^2 < K$ ([`Diagnostics::vertices_h2_below_k`]). Computed on demand
    /// from `mean_curvature` and `gaussian_curvature` (not stored: two values per vertex, one
    /// square root away); [`Curvature::compute`] has checked that every one is finite.
    pub fn principal_curvatures(&self) -> Vec<[f64; 2]> {
        (0..self.mass.len())
            .into_par_iter()
            .with_min_len(4096)
            .map(|i| {
                if self.is_interior(i) {
                    principal(self.mean_curvature[i], self.gaussian_curvature[i]).0
                } else {
                    [0.0; 2]
                }
            })
            .collect()
    }

    /// Integrated geodesic curvature $\pi - \sum\theta$ at (referenced) boundary vertices, 0
    /// elsewhere: `angle_defect` restricted to the boundary, computed on demand.
    pub fn integrated_geodesic_curvature(&self) -> Vec<f64> {
        (0..self.mass.len())
            .map(|i| {
                if self.referenced[i] && self.boundary[i] {
                    self.angle_defect[i]
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// Unit area-gradient vertex normals ([`area_gradient_normals`] of `area_gradient`, with
    /// `normals` as the reference), computed on demand.
    pub fn area_gradient_normals(&self) -> Vec<DVec3> {
        area_gradient_normals(
            &self.area_gradient,
            &self.normals,
            &self.boundary,
            &self.mass,
        )
    }

    /// Compute every field for `mesh` with the given mass kind.
    ///
    /// `topo` must be the topology of `mesh` and `measures` its measures (they carry the
    /// degenerate-face policy: with `Drop`, the dropped faces are absent from every quantity,
    /// including χ and the boundary; with `Clamp`, they stay, with clamped cotangents in L and
    /// a third of their (tiny) area per corner in every mass). A clamped face with collinear
    /// distinct corners keeps exact angles (0, 0, π); one with two coincident corners has no
    /// defined angles, its atan2 values do not sum to π and the Gauss–Bonnet residual is off by
    /// a multiple of π, which flags it: drop such faces instead.
    ///
    /// Runs in parallel on the current rayon pool; every sum is taken in a fixed order, so the
    /// result does not depend on the number of threads.
    ///
    /// # Errors
    /// [`crate::Error::InvalidArgument`] when `topo` or `measures` do not match `mesh` in size;
    /// [`crate::Error::InvalidMesh`] naming the first vertex whose mass, area gradient or
    /// pointwise curvature is not representable in f64 (an overflow at an extreme scale of the
    /// coordinates, e.g. $K = D/A$ with $A$ near $10^{-308}$), or the mesh when the total area
    /// or total mean curvature overflows: no field is ever infinite or NaN.
    pub fn compute(
        mesh: &TriMesh,
        topo: &Topology,
        measures: &FaceAreas,
        kind: MassKind,
    ) -> Result<Curvature> {
        let (nv, nf) = (mesh.n_vertices(), mesh.n_faces());
        if topo.n_vertices() != nv || topo.n_faces() != nf {
            return Err(crate::Error::arg(
                "topo",
                "the topology was built from another mesh",
            ));
        }
        if measures.double_areas.len() != nf {
            return Err(crate::Error::arg(
                "measures",
                "the measures were computed on another mesh",
            ));
        }
        // Combinatorics of the faces taking part.
        let (theta, chi) = flat_angle_sums(topo, measures);
        let (boundary, referenced) = if measures.any_dropped() {
            active_boundary_and_use(topo, &|f: usize| measures.is_active(f))
        } else {
            let referenced = (0..nv)
                .into_par_iter()
                .with_min_len(4096)
                .map(|v| topo.is_referenced(v))
                .collect();
            (topo.boundary_vertices(), referenced)
        };

        // Components oriented inward: their normals, and the signs of their turning angles, are
        // reversed below, so that every reported quantity is that of the outward orientation.
        let orientation = Orientation::new(mesh, topo);
        // The table of the faces' cotangents that the cotan weights below are made from, in one
        // pass over the faces with the count of obtuse faces and, on one closed oriented
        // component, the sign of its volume (the pass reads each face's corners once for all).
        let one = orientation.one_volume();
        let (cot, volume, obtuse_triangles) = measures.cotangent_table_with(mesh, |f, p, cot| {
            let obtuse = measures.is_active(f) && cot.iter().any(|&c| c < 0.0);
            (if one { orientation.cone(p) } else { 0.0 }, obtuse as usize)
        });
        let one_volume = one.then_some(volume);
        let flips = orientation.inward(mesh, topo, one_volume);
        let inward_components_flipped = flips.iter().filter(|&&f| f).count();
        let flipped = |v: u32| {
            inward_components_flipped > 0
                && topo.vertex_component(v as usize).is_some_and(|c| flips[c])
        };

        // The cotan weights from the table of the faces' cotangents built above: a Surface keeps
        // no table (three per face). Once the weights and the obtuse faces are counted, the
        // table's memory holds the turning angles' per-face normals, so that the job's largest
        // transient buffer is written for the first time once, not twice.
        let weights = operators::cotan_weights_of_table(topo, &cot);
        // Negative weights, and those of them on two-face edges (not locally Delaunay).
        let (negative_cotan_weights, non_delaunay_edges) = weights
            .par_iter()
            .enumerate()
            .with_min_len(4096)
            .filter(|&(_, &w)| w < 0.0)
            .map(|(e, _)| (1, (topo.edge_face_count(e) == 2) as usize))
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));

        // The total mean curvature, summed over the edges without storing the per-edge values
        // (the same bits as summing hinge_mean_curvature when no component is flipped and no
        // face dropped).
        let total_mean_curvature =
            crate::geometry::sum_edge_turning(mesh, topo, Some(measures), cot, |e, psi, length| {
                let psi = if flipped(topo.edges[e][0]) {
                    triangle::reversed_turning_angle(psi)
                } else {
                    psi
                };
                hinge_kernel(psi, length)
            });

        // L applied from its edge weights in one pass over the edges, without storing the
        // matrix or an incidence: bit-identical to `symmetric_mul_points(&laplacian(..), x)`
        // (same products, same order). After the normals are gone: Lx and the weights are
        // held together.
        let area_gradient = operators::laplacian_mul_points(&topo.edges, &weights, &mesh.positions);
        drop(weights);

        // One pass over the faces for the chosen mass, the circumcentric areas (diagnostics),
        // the angle sums and the area-weighted normals: the kernels of mass_diagonal,
        // angle_sums and vertex_normals, in one scatter (same sums, same order). The sums go
        // straight into the outputs' memory: the area vectors into `normals` (normalised there
        // below), the mass, circumcentric area and angle sum into `sums`, whose memory becomes
        // `mass`; the angle defects are written over Θ. (A per-vertex struct of all four,
        // copied out field by field, made this the job's peak.)
        let mut normals: Vec<DVec3> = filled(nv, DVec3::ZERO);
        let mut sums: Vec<[f64; 3]> = filled(nv, [0.0; 3]);
        let mut outputs = CornerOutputs {
            area_vector: &mut normals,
            sums: &mut sums,
        };
        scatter_corners_into(&mut outputs, &mesh.triangles, |f| {
            // The corners, edge vectors and lengths once, for all the kernels below.
            let e = triangle::edge_vectors(&mesh.corners(f));
            let l2 = e.map(|v| v.length_squared());
            let dots = triangle::corner_dots_from_edges(&e);
            let cot = measures.cotangents_from(mesh, f, &l2, dots);
            let m = operators::mass_shares_with(measures, kind, f, || l2, || cot);
            let c = if kind == MassKind::Circumcentric {
                m
            } else {
                operators::mass_shares_with(measures, MassKind::Circumcentric, f, || l2, || cot)
            };
            let av = triangle::area_vector_from_edges(&e, &l2);
            let a = if measures.is_active(f) {
                let a2 = triangle::norm(av);
                triangle::corner_angles_from(a2, dots)
            } else {
                [0.0; 3]
            };
            [0, 1, 2].map(|k| CornerSums {
                mass: m[k],
                circumcentric: c[k],
                angle: a[k],
                area_vector: av,
            })
        });

        // Normals, oriented outward on closed oriented components.
        normals
            .par_iter_mut()
            .enumerate()
            .with_min_len(4096)
            .for_each(|(v, n)| {
                let u = triangle::normalize_or_zero(*n);
                *n = if inward_components_flipped > 0 && flipped(v as u32) {
                    -u
                } else {
                    u
                };
            });

        let negative_circumcentric_areas = (0..nv)
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&i| referenced[i] && sums[i][1] < 0.0)
            .count();

        // The flat angle sums Θ are exact multiples of fl(π)/2, but the true angles of a face
        // sum to π, not fl(π): summed over F faces that is a bias of F·(π − fl(π)) ≈ F·1.2e-16,
        // far above rounding on large meshes. Compensate with π = fl(π) + PI_LO and sum
        // with Neumaier's algorithm, so the residual measures only rounding. (Summed here,
        // while Θ is at hand, before the angle defects are written over it.)
        let (mut interior_sum, mut boundary_sum) = (Neumaier::default(), Neumaier::default());
        for i in 0..nv {
            if !referenced[i] {
                continue;
            }
            let half_turns = theta[i] / std::f64::consts::PI; // an exact small multiple of 1/2
            let acc = if boundary[i] {
                &mut boundary_sum
            } else {
                &mut interior_sum
            };
            acc.add(theta[i] - sums[i][2]);
            acc.add(half_turns * PI_LO);
        }
        let total_angle_defect = interior_sum.value();
        let total_geodesic_curvature = boundary_sum.value();
        let mut res = Neumaier::default();
        res.add(total_angle_defect);
        res.add(total_geodesic_curvature);
        res.add(-2.0 * std::f64::consts::PI * chi as f64);
        res.add(-2.0 * PI_LO * chi as f64);
        let residual = res.value();

        // D = Θ − Σθ, in Θ's memory.
        let mut angle_defect = theta;
        angle_defect
            .par_iter_mut()
            .zip(&sums)
            .with_min_len(4096)
            .for_each(|(t, s)| *t -= s[2]);
        // The mass, moved to the front of `sums` (each value moves down, never over one still
        // to be read), the rest of the block given back.
        let mut mass = sums.into_flattened();
        for i in 0..nv {
            mass[i] = mass[3 * i];
        }
        mass.truncate(nv);
        mass.shrink_to_fit();

        let valid = |i: usize| referenced[i] && mass[i] != 0.0 && mass[i].is_finite();
        let interior = |i: usize| valid(i) && !boundary[i];

        // Pointwise values, one parallel pass over the vertices, written in place. (HN itself is
        // computed here but not stored: Curvature::mean_curvature_normal recomputes it.)
        let mut mean_curvature = filled(nv, 0.0);
        let mut gaussian_curvature = filled(nv, 0.0);
        // Each vertex also says whether one of its values is not representable (an overflow at
        // an extreme scale of the coordinates): the first such vertex stops the computation.
        let (vertices_h2_below_k, first_unrepresentable) = mean_curvature
            .par_iter_mut()
            .zip(gaussian_curvature.par_iter_mut())
            .enumerate()
            .with_min_len(4096)
            .map(|(i, (h, k))| {
                let ok = |finite: bool| if finite { usize::MAX } else { i };
                if !referenced[i] {
                    return (0, usize::MAX);
                }
                if !mass[i].is_finite() || !area_gradient[i].is_finite() {
                    return (0, i);
                }
                if mass[i] == 0.0 || boundary[i] {
                    return (0, usize::MAX);
                }
                let hn = 0.5 * area_gradient[i] / mass[i];
                let len = triangle::norm(hn);
                *h = if hn.dot(normals[i]) < 0.0 { -len } else { len };
                *k = angle_defect[i] / mass[i];
                let (kk, disc) = principal(*h, *k);
                (
                    (disc < 0.0) as usize,
                    ok(hn.is_finite()
                        && disc.is_finite()
                        && kk[0].is_finite()
                        && kk[1].is_finite()),
                )
            })
            .reduce(|| (0, usize::MAX), |a, b| (a.0 + b.0, a.1.min(b.1)));
        if first_unrepresentable != usize::MAX {
            let i = first_unrepresentable;
            return Err(crate::Error::invalid(
                crate::error::Location::Vertex(i),
                format!(
                    "its curvature is not representable in f64 (mass A = {:e}, |Lx| = {:e}, angle defect D = {:e}): the coordinates' scale is beyond f64's range for K = D/A; rescale the mesh",
                    mass[i],
                    triangle::norm(area_gradient[i]),
                    angle_defect[i]
                ),
            ));
        }
        let total_area = measures.total_area();
        if !total_area.is_finite() || !total_mean_curvature.is_finite() {
            return Err(crate::Error::invalid(
                crate::error::Location::None,
                format!(
                    "the total area ({total_area:e}) or total mean curvature ({total_mean_curvature:e}) overflows f64; rescale the mesh"
                ),
            ));
        }

        // Diagnostics.
        let diagnostics = Diagnostics {
            degenerate_policy: measures.policy.describe(),
            degenerate_faces: measures.degenerate_faces.len(),
            negative_cotan_weights,
            obtuse_triangles,
            negative_circumcentric_areas,
            non_delaunay_edges,
            unreferenced_vertices: referenced.par_iter().filter(|&&r| !r).count(),
            zero_mass_vertices: (0..nv)
                .into_par_iter()
                .filter(|&i| referenced[i] && !valid(i))
                .count(),
            boundary_vertices: (0..nv)
                .into_par_iter()
                .filter(|&i| referenced[i] && boundary[i])
                .count(),
            vertices_h2_below_k,
            inward_components_flipped,
        };
        debug_assert!((0..nv).all(|i| !interior(i) || mean_curvature[i].is_finite()));

        Ok(Curvature {
            mass_kind: kind,
            total_area,
            mass,
            area_gradient,
            mean_curvature,
            angle_defect,
            gaussian_curvature,
            normals,
            total_mean_curvature,
            boundary,
            referenced,
            gauss_bonnet: GaussBonnet {
                total_angle_defect,
                total_geodesic_curvature,
                euler_characteristic: chi,
                residual,
            },
            diagnostics,
        })
    }
}

/// What one face contributes to each of its corners in [`Curvature::compute`]'s single scatter.
#[derive(Clone, Copy)]
struct CornerSums {
    mass: f64,
    circumcentric: f64,
    angle: f64,
    area_vector: DVec3,
}

/// Where [`Curvature::compute`]'s scatter adds each [`CornerSums`]: the area vector into one
/// per-vertex array, the mass, circumcentric area and angle into another (each field summed as
/// a per-vertex struct's field would be: the same additions in the same order).
struct CornerOutputs<'a> {
    area_vector: &'a mut [DVec3],
    sums: &'a mut [[f64; 3]],
}

impl Accumulators<CornerSums> for CornerOutputs<'_> {
    #[inline]
    fn len(&self) -> usize {
        self.sums.len()
    }
    #[inline(always)]
    fn prefetch(&self, v: usize) {
        crate::memory::prefetch(&self.area_vector[v..]);
        crate::memory::prefetch(&self.sums[v..]);
    }
    #[inline(always)]
    fn add(&mut self, v: usize, x: CornerSums) {
        self.area_vector[v] += x.area_vector;
        let s = &mut self.sums[v];
        s[0] += x.mass;
        s[1] += x.circumcentric;
        s[2] += x.angle;
    }
}

/// π − fl(π): the part of π that `std::f64::consts::PI` cannot hold.
const PI_LO: f64 = 1.224_646_799_147_353_2e-16;

/// Neumaier's compensated summation (Kahan–Babuška): the error does not grow with the count.
#[derive(Default)]
struct Neumaier {
    sum: f64,
    carry: f64,
}

impl Neumaier {
    #[inline]
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        self.carry += if self.sum.abs() >= x.abs() {
            (self.sum - t) + x
        } else {
            (x - t) + self.sum
        };
        self.sum = t;
    }

    fn value(&self) -> f64 {
        self.sum + self.carry
    }
}

/// Boundary flags (an edge with exactly one active face) and use flags (some active face) per
/// vertex, for the faces with `active(f)`.
fn active_boundary_and_use(
    topo: &Topology,
    active: &dyn Fn(usize) -> bool,
) -> (Vec<bool>, Vec<bool>) {
    let nv = topo.n_vertices();
    let mut boundary = vec![false; nv];
    let mut used = vec![false; nv];
    for (e, &[a, b]) in topo.edges.iter().enumerate() {
        let n = topo
            .edge_half_edges(e)
            .iter()
            .filter(|&&h| active((h / 3) as usize))
            .count();
        if n > 0 {
            used[a as usize] = true;
            used[b as usize] = true;
        }
        if n == 1 {
            boundary[a as usize] = true;
            boundary[b as usize] = true;
        }
    }
    (boundary, used)
}

/// How [`Curvature::compute`] finds the components whose faces point inward: those closed and
/// consistently oriented with a negative enclosed volume.
struct Orientation {
    /// Per component, whether it is closed and consistently oriented (so has a volume).
    eligible: Vec<bool>,
    /// The bounding box's centre and the inverse of an exact power of two near its extent.
    centre: DVec3,
    inv: f64,
}

impl Orientation {
    fn new(mesh: &TriMesh, topo: &Topology) -> Orientation {
        let nc = topo.n_components();
        let eligible: Vec<bool> = if nc == 1 {
            vec![topo.is_closed() && topo.is_oriented()]
        } else {
            topo.components()
                .iter()
                .map(|c| c.boundary_edges == 0 && c.oriented)
                .collect()
        };
        // Only the signs matter: taken about the bounding-box centre (the volume of a closed
        // component does not depend on the origin, its rounding does) and at unit scale (an
        // exact power of two), so that s³ neither overflows at coordinates of 1e150 nor
        // underflows at 1e-120.
        let (centre, inv) = if eligible.iter().any(|&e| e) {
            let (lo, hi) = mesh.bounding_box();
            let extent = (hi - lo).abs().max_element();
            let inv = if extent > 0.0 && extent.is_finite() {
                1.0 / triangle::power_of_two_scale(extent).1
            } else {
                1.0
            };
            (0.5 * lo + 0.5 * hi, inv)
        } else {
            (DVec3::ZERO, 1.0)
        };
        Orientation {
            eligible,
            centre,
            inv,
        }
    }

    /// Whether the mesh is one component that has a volume: then its sign is the sum of
    /// [`Orientation::cone`] over all faces, which the caller may take in its own face pass
    /// (summed as [`sum_blocked`](crate::geometry::scatter::sum_blocked) sums).
    fn one_volume(&self) -> bool {
        self.eligible == [true]
    }

    /// Six times the signed volume of the tetrahedron of a face's corners `p` and the centre,
    /// at unit scale.
    #[inline(always)]
    fn cone(&self, p: &[DVec3; 3]) -> f64 {
        let [a, b, c] = p.map(|p| (p - self.centre) * self.inv);
        a.dot(b.cross(c))
    }

    /// Per component, whether its faces point inward. `one_volume` is the caller's sum of the
    /// cones when [`Orientation::one_volume`] (the common case: one sum in a fixed order, no
    /// component looked up); without it the volumes are summed here per component.
    fn inward(&self, mesh: &TriMesh, topo: &Topology, one_volume: Option<f64>) -> Vec<bool> {
        let nc = self.eligible.len();
        if !self.eligible.iter().any(|&e| e) {
            return vec![false; nc];
        }
        if let Some(v) = one_volume.filter(|_| self.one_volume()) {
            return vec![v < 0.0];
        }
        let cone = |f: usize| self.cone(&mesh.corners(f));
        let component_of = |f: usize| topo.vertex_component(mesh.triangles[f][0] as usize);
        let volume = (0..mesh.n_faces())
            .into_par_iter()
            .with_min_len(1 << 14)
            .fold(
                || vec![0.0; nc],
                |mut acc, f| {
                    if let Some(c) = component_of(f) {
                        acc[c] += cone(f);
                    }
                    acc
                },
            )
            .reduce(
                || vec![0.0; nc],
                |mut a, b| {
                    a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
                    a
                },
            );
        self.eligible
            .iter()
            .zip(volume)
            .map(|(&e, v)| e && v < 0.0)
            .collect()
    }
}

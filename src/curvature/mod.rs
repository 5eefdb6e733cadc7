//! Curvature from the operators: mean-curvature normal, signed mean curvature, angle defects,
//! Gaussian and principal curvatures, geodesic curvature on the boundary, Gauss–Bonnet.
//!
//! Names say what a function returns: *integrated* quantities (angle defects, L x) are sums over
//! a dual cell; *pointwise* ones (K, H, HN) are those divided by the cell's area.

use crate::geometry::{Measures, triangle};
use crate::mesh::TriMesh;
use crate::topology::Topology;

/// Sum of the corner angles at each vertex, $\sum_{f\ni i}\theta_i^f$ (radians; zero at an
/// unreferenced vertex; dropped degenerate faces contribute nothing).
pub fn angle_sums(mesh: &TriMesh, measures: &Measures) -> Vec<f64> {
    let mut s = vec![0.0; mesh.n_vertices()];
    for (f, t) in mesh.triangles.iter().enumerate() {
        if !measures.is_active(f) {
            continue;
        }
        let th = triangle::corner_angles(&mesh.corners(f));
        for k in 0..3 {
            s[t[k] as usize] += th[k];
        }
    }
    s
}

/// Integrated angle defects $D_i = \Theta_i - \sum\theta$ (radians), with $\Theta_i$ the flat
/// angle sum of [`Topology::flat_angle_sums`]: $2\pi - \sum\theta$ at an interior vertex, and the
/// integrated geodesic curvature $\pi - \sum\theta$ at a boundary vertex.
///
/// $\sum_i D_i = 2\pi\chi$ holds exactly (to rounding) on every mesh, closed or not.
pub fn angle_defects(mesh: &TriMesh, topo: &Topology, measures: &Measures) -> Vec<f64> {
    let theta = topo.flat_angle_sums();
    angle_sums(mesh, measures)
        .into_iter()
        .zip(theta)
        .map(|(s, t)| t - s)
        .collect()
}

use crate::error::Result;
use crate::operators::MassKind;
use glam::DVec3;

/// Per-vertex curvature of a mesh for one choice of mass matrix.
///
/// Pointwise fields are per unit area; integrated ones are sums over a vertex's dual cell.
/// Vertices that no face uses have zero mass and are excluded (their fields are zero and
/// `referenced[i]` is false).
#[derive(Debug, Clone)]
pub struct Curvature {
    /// The mass matrix kind used for the pointwise values.
    pub mass_kind: MassKind,
    /// Vertex dual areas $A_i$ (the mass diagonal).
    pub mass: Vec<f64>,
    /// Pointwise mean-curvature normal $H_iN_i = \tfrac12 (M^{-1}Lx)_i$.
    pub mean_curvature_normal: Vec<DVec3>,
    /// Signed pointwise mean curvature $H_i = \pm\lvert H_iN_i\rvert$, the sign of $H_iN_i\cdot n_i$.
    pub mean_curvature: Vec<f64>,
    /// Integrated angle defect $D_i$ ([`angle_defects`]); at boundary vertices this is the
    /// integrated geodesic curvature $\pi - \sum\theta$.
    pub angle_defect: Vec<f64>,
    /// Pointwise Gaussian curvature $K_i = D_i/A_i$ at interior vertices (boundary: see
    /// `geodesic_curvature`).
    pub gaussian_curvature: Vec<f64>,
    /// Principal curvatures $\kappa_{1,2} = H \pm \sqrt{\max(H^2-K, 0)}$.
    pub principal_curvatures: Vec<[f64; 2]>,
    /// Outward unit vertex normals (area weighted).
    pub normals: Vec<DVec3>,
    /// Whether each vertex lies on the boundary.
    pub boundary: Vec<bool>,
    /// Whether each vertex is used by a face.
    pub referenced: Vec<bool>,
}

impl Curvature {
    /// Compute every field for `mesh` with the given mass kind.
    ///
    /// # Errors
    /// See the implementation (in progress).
    pub fn compute(
        _mesh: &TriMesh,
        _topo: &Topology,
        _measures: &Measures,
        _kind: MassKind,
    ) -> Result<Curvature> {
        todo!("curvature helper")
    }
}

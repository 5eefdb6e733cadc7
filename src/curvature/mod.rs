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

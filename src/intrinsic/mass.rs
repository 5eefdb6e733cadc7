//! The diagonal mass of an intrinsic triangulation, of every [`MassKind`], from its edge
//! lengths alone.
//!
//! | kind | share of face $f$ to its corner $k$ | on an intrinsic Delaunay triangulation |
//! |---|---|---|
//! | [`MassKind::Barycentric`] | $A_f/3$ ([`barycentric_mass`]; robust-laplacian's M) | positive |
//! | [`MassKind::Mixed`] | Meyer et al.'s mixed Voronoi share ([`triangle::mixed_shares`]) | positive |
//! | [`MassKind::Circumcentric`] | the signed circumcentric share ([`triangle::circumcentric_shares`]) | the Voronoi cell's area: $\tfrac14\sum_j w_{ij}\ell_{ij}^2$, $\ge 0$ away from unflippable edges |
//!
//! The cotangents, squared lengths and area of each intrinsic face come from its three lengths
//! ([`cotangents_from_lengths`], [`double_area_from_lengths`]) and go into the same per-triangle
//! kernels as the mesh's own masses ([`crate::operators::mass_diagonal`]), so on a mesh that no
//! edge flip changes the intrinsic masses are the extrinsic ones up to rounding. Every kind sums
//! to the intrinsic area (the shares of one triangle sum to its area).
//!
//! The circumcentric share to corner $k$ is $\tfrac18(\ell_{k+1}^2\cot\theta_{k+1} +
//! \ell_{k+2}^2\cot\theta_{k+2})$, so a vertex's circumcentric mass is
//! $\sum_{\text{sides } s \ni i} \tfrac18 \ell_s^2\cot\theta_s = \tfrac14\sum_j w_{ij}\ell_{ij}^2$
//! over its intrinsic edges: nonnegative where every weight is (up to
//! [`super::DELAUNAY_TOLERANCE`] times $\ell^2$), which intrinsic Delaunay makes true at every
//! vertex whose edges can all flip (not on a boundary or kept non-manifold edge, whose one
//! cotangent may be negative).

use super::triangulation::{
    IntrinsicTriangulation, cotangents_from_lengths, double_area_from_lengths,
};
use crate::geometry::scatter::scatter_corners;
use crate::geometry::triangle;
use crate::operators::MassKind;

/// The diagonal mass of `kind` on the faces of `tri`, times `scale` (length V, weak; zero at a
/// vertex in no face). Each vertex sums its faces' shares in face order, so the result does
/// not depend on the number of threads.
pub fn mass(tri: &IntrinsicTriangulation, kind: MassKind, scale: f64) -> Vec<f64> {
    match kind {
        MassKind::Barycentric => barycentric_mass(tri, scale),
        MassKind::Mixed | MassKind::Circumcentric => {
            let mut m = scatter_corners(tri.n_vertices(), tri.faces(), |f| {
                let l = tri.face_lengths(f);
                let a2 = double_area_from_lengths(l);
                let cot = cotangents_from_lengths(l, a2);
                let l2 = l.map(|x| x * x);
                if kind == MassKind::Mixed {
                    triangle::mixed_shares(cot, l2, 0.5 * a2)
                } else {
                    triangle::circumcentric_shares(cot, l2)
                }
            });
            for x in &mut m {
                *x *= scale;
            }
            m
        }
    }
}

/// The barycentric (lumped) mass times `scale`: every face gives a third of its area to each
/// of its corners (twice to a vertex at two corners), summed in face order.
pub fn barycentric_mass(tri: &IntrinsicTriangulation, scale: f64) -> Vec<f64> {
    let mut m = vec![0.0; tri.n_vertices()];
    for (f, c) in tri.faces().iter().enumerate() {
        let third = tri.double_area(f) / 6.0;
        for &v in c {
            m[v as usize] += third;
        }
    }
    for x in &mut m {
        *x *= scale;
    }
    m
}

/// Whether each vertex of `tri` is a corner of some face.
pub(crate) fn in_a_face(tri: &IntrinsicTriangulation) -> Vec<bool> {
    let mut seen = vec![false; tri.n_vertices()];
    for c in tri.faces() {
        for &v in c {
            seen[v as usize] = true;
        }
    }
    seen
}

/// robust-laplacian's mass at the vertices `isolated` (in no face): `factor` × the smallest
/// positive entry of `m` (`m` is left as it is when no entry is positive).
pub(crate) fn fill_isolated(m: &mut [f64], isolated: &[usize], factor: f64) {
    let min = m
        .iter()
        .cloned()
        .filter(|&x| x > 0.0)
        .fold(f64::INFINITY, f64::min);
    if min.is_finite() {
        for &i in isolated {
            m[i] = factor * min;
        }
    }
}

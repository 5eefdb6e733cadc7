//! Between 1-forms and per-face vector fields: Whitney interpolation (1-form → field) and edge
//! integration (field → 1-form).

use crate::error::{Error, Location, Result};
use crate::mesh::TriMesh;
use crate::topology::Topology;
use glam::DVec3;

/// The gradients of the three barycentric coordinates of face `f` ($\nabla\varphi_k$ for its
/// corners in order), `None` for a face of zero area.
fn barycentric_gradients(mesh: &TriMesh, f: usize) -> Option<[DVec3; 3]> {
    let [a, b, c] = mesh.corners(f);
    let n = (b - a).cross(c - a);
    let n2 = n.length_squared();
    if n2 == 0.0 || !n2.is_finite() {
        return None;
    }
    // ∇φ_k = N × (edge opposite k, in face order) / 2A = n × e_k / |n|².
    Some([
        n.cross(c - b) / n2,
        n.cross(a - c) / n2,
        n.cross(b - a) / n2,
    ])
}

/// The Whitney interpolation of the 1-form `omega` (length E, the integral along each edge
/// tail → head) evaluated at each face's barycentre (length F, vectors in the face's plane).
///
/// The Whitney 1-form of the edge from corner p to corner q is $W_{pq} =
/// \varphi_p\nabla\varphi_q - \varphi_q\nabla\varphi_p$ (barycentric coordinates $\varphi$);
/// the field is $\sum\omega_{pq}W_{pq}$ over the face's three edges, with $\omega_{pq} =
/// \pm\omega_e$ by the edge's orientation. At the barycentre ($\varphi = 1/3$) this is
/// $\tfrac13\sum\omega_{pq}(\nabla\varphi_q - \nabla\varphi_p)$. Whitney forms commute with
/// d, so the field of $d_0u$ is the gradient of the linear interpolant of u (constant on the
/// face).
///
/// A face of zero area (kept by a degenerate-face policy) gets the zero vector.
///
/// # Errors
/// [`Error::InvalidArgument`] for a length other than E or a non-finite value (naming the
/// edge).
pub fn whitney_field(mesh: &TriMesh, topo: &Topology, omega: &[f64]) -> Result<Vec<DVec3>> {
    let ne = topo.n_edges();
    super::check_one_form(omega, ne)?;
    Ok((0..topo.n_faces())
        .map(|f| {
            let Some(g) = barycentric_gradients(mesh, f) else {
                return DVec3::ZERO;
            };
            let mut x = DVec3::ZERO;
            for k in 0..3 {
                // The edge opposite corner k runs from corner k+1 to corner k+2.
                let (p, q) = ((k + 1) % 3, (k + 2) % 3);
                let w = topo.face_edge_signs[f][k] as f64 * omega[topo.face_edges[f][k] as usize];
                x += w * (g[q] - g[p]);
            }
            x / 3.0
        })
        .collect())
}

/// A per-face vector field (length F) turned into a 1-form (length E) by integrating along
/// each edge: $\omega_e = \bar X_e\cdot(x_{head} - x_{tail})$, with $\bar X_e$ the mean of the
/// vectors of the faces on edge e (its one face on a boundary edge). Exact for a constant
/// field; for a field tangent to the faces, [`whitney_field`] of the result is close to it.
///
/// # Errors
/// [`Error::InvalidArgument`] for a length other than F or a non-finite vector (naming the
/// first such face).
pub fn integrate_face_field(mesh: &TriMesh, topo: &Topology, field: &[DVec3]) -> Result<Vec<f64>> {
    let nf = topo.n_faces();
    if field.len() != nf {
        return Err(Error::arg(
            "field",
            format!("has {} vectors, the mesh has {nf} faces", field.len()),
        ));
    }
    if let Some(f) = field.iter().position(|x| !x.is_finite()) {
        return Err(Error::arg(
            "field",
            format!(
                "{} has the non-finite vector {:?}",
                Location::Face(f),
                field[f].to_array()
            ),
        ));
    }
    Ok((0..topo.n_edges())
        .map(|e| {
            let hs = topo.edge_half_edges(e);
            if hs.is_empty() {
                return 0.0;
            }
            let mean = hs.iter().map(|&h| field[(h / 3) as usize]).sum::<DVec3>() / hs.len() as f64;
            let [a, b] = topo.edges[e];
            mean.dot(mesh.positions[b as usize] - mesh.positions[a as usize])
        })
        .collect())
}

//! Between 1-forms and per-face vector fields: Whitney interpolation (1-form → field) and edge
//! integration (field → 1-form); the Whitney mass matrix of 1-forms.

use crate::error::{Error, Location, Result};
use crate::geometry::Measures;
use crate::mesh::TriMesh;
use crate::operators::SparseMatrix;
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
                let w = topo.face_edge_signs[f][k] as f64 * omega[topo.face_edges()[f][k] as usize];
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

/// The local Whitney mass matrix of one face: entry (k, l) is $\int_f W_k\cdot W_l$ for the
/// Whitney forms of the edges opposite corners k and l, each oriented along the face (corner
/// k+1 → k+2). From the face's twice-area `a2` and corner cotangents `cot` alone (intrinsic).
fn local_whitney_mass(a2: f64, cot: [f64; 3]) -> [[f64; 3]; 3] {
    let area = 0.5 * a2;
    // ∇φ_a·∇φ_b: −cot θ_c/2A off the diagonal (c the third corner), (cot θ_b + cot θ_c)/2A on it.
    let g = |a: usize, b: usize| {
        if a == b {
            (cot[(a + 1) % 3] + cot[(a + 2) % 3]) / a2
        } else {
            -cot[3 - a - b] / a2
        }
    };
    // ∫φ_a φ_b = A(1 + δ_ab)/12.
    let i = |a: usize, b: usize| area * if a == b { 2.0 } else { 1.0 } / 12.0;
    let mut m = [[0.0; 3]; 3];
    for (k, row) in m.iter_mut().enumerate() {
        let (p, q) = ((k + 1) % 3, (k + 2) % 3);
        for (l, x) in row.iter_mut().enumerate() {
            let (r, s) = ((l + 1) % 3, (l + 2) % 3);
            // ∫(φ_p∇φ_q − φ_q∇φ_p)·(φ_r∇φ_s − φ_s∇φ_r).
            *x = g(q, s) * i(p, r) - g(q, r) * i(p, s) - g(p, s) * i(q, r) + g(p, r) * i(q, s);
        }
    }
    m
}

/// The Whitney (Galerkin) mass matrix of 1-forms, $(M_1)_{ee'} = \int_S W_e\cdot W_{e'}$ (E×E,
/// symmetric, five entries per column on a closed manifold), with $W_e$ the Whitney 1-form of
/// edge e oriented tail → head (the [`whitney_field`] interpolation).
///
/// It is the inner product $\langle\omega,\eta\rangle = \int\omega^\sharp\cdot\eta^\sharp$ of the
/// interpolated fields, so it is **positive definite on every mesh** whose faces have positive
/// area (the Whitney forms are independent), obtuse or not, unlike the diagonal ⋆1 (the cotan
/// weights). As Whitney forms commute with d ($W(d_0u) = \nabla u$ for the linear interpolant
/// u), $d_0^\top M_1 d_0$ is the cotan Laplacian L exactly. Faces of zero area (kept by a
/// degenerate-face policy, zero cotangents) contribute nothing. Computed from the measures
/// alone (areas and corner cotangents), so it is intrinsic.
pub fn whitney_mass1(topo: &Topology, measures: &Measures) -> SparseMatrix {
    let nf = topo.n_faces();
    let local: Vec<[[f64; 3]; 3]> = (0..nf)
        .map(|f| {
            let a2 = measures.double_areas[f];
            if a2 > 0.0 && a2.is_finite() {
                local_whitney_mass(a2, measures.cotangents[f])
            } else {
                [[0.0; 3]; 3]
            }
        })
        .collect();
    let ne = topo.n_edges();
    let mut col_ptr = Vec::with_capacity(ne + 1);
    let mut row_idx = Vec::with_capacity(5 * ne);
    let mut values = Vec::with_capacity(5 * ne);
    col_ptr.push(0);
    let mut col: Vec<(usize, f64)> = Vec::with_capacity(16);
    for e in 0..ne {
        col.clear();
        for &h in topo.edge_half_edges(e) {
            let (f, k) = ((h / 3) as usize, (h % 3) as usize);
            let sk = topo.face_edge_signs[f][k] as f64;
            for (l, &m) in local[f][k].iter().enumerate() {
                let sl = topo.face_edge_signs[f][l] as f64;
                col.push((topo.face_edges()[f][l] as usize, sk * sl * m));
            }
        }
        col.sort_unstable_by_key(|x| x.0);
        let mut last = usize::MAX;
        for &(r, v) in &col {
            if r == last {
                *values.last_mut().expect("an entry before") += v;
            } else {
                row_idx.push(r);
                values.push(v);
                last = r;
            }
        }
        col_ptr.push(row_idx.len());
    }
    crate::operators::csc_from_parts(ne, ne, col_ptr, row_idx, values)
}

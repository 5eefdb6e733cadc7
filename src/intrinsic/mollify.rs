//! Intrinsic mollification (Sharp and Crane 2020, §4.5): add one constant to every edge length
//! so that every triangle inequality holds with a margin.

/// The default relative mollification factor of robust-laplacian's `mesh_laplacian` (1e-5).
pub const DEFAULT_MOLLIFY_FACTOR: f64 = 1e-5;

/// The constant $\varepsilon = \max\bigl(0, \max_{f,k}(\ell_k - \ell_{k+1} - \ell_{k+2} + \delta)\bigr)$,
/// $\delta = $ `factor` × the mean edge length, to add to every edge length (`edge_lengths`, E)
/// so that $\ell_{k+1} + \ell_{k+2} \ge \ell_k + \delta$ on every face (`face_edges`, the edge of
/// each face opposite corner `k`). As geometry-central's `mollifyIntrinsic`.
pub fn mollify_epsilon(edge_lengths: &[f64], face_edges: &[[u32; 3]], factor: f64) -> f64 {
    if edge_lengths.is_empty() || factor <= 0.0 {
        return 0.0;
    }
    let mean = edge_lengths.iter().sum::<f64>() / edge_lengths.len() as f64;
    let delta = mean * factor;
    let mut eps = 0.0f64;
    for fe in face_edges {
        let l = fe.map(|e| edge_lengths[e as usize]);
        for k in 0..3 {
            eps = eps.max(l[k] - l[(k + 1) % 3] - l[(k + 2) % 3] + delta);
        }
    }
    eps
}

//! Gradient, divergence and curl between vertex functions and per-face vector fields.
//!
//! A function $u$ on the vertices is piecewise linear, $u = \sum_i u_i\varphi_i$ with the hat
//! functions $\varphi_i$; its gradient is constant on each face:
//! $\nabla\varphi_k = \hat n_f\times e_k / 2A_f$, where $e_k$ is the edge opposite corner $k$
//! (from corner $k+1$ to corner $k+2$) and $\hat n_f$ the unit normal of the face's corner
//! order. A per-face vector field is a vector of length 3F: **entries `3f`, `3f+1`, `3f+2` are
//! the x, y, z components on face `f`** (the row layout of [`gradient`], the column layout of
//! [`divergence`] and [`curl`]).
//!
//! | operator | shape | meaning |
//! |---|---|---|
//! | [`gradient`] G | 3F×V | pointwise: $(Gu)_{3f+c} = (\nabla u)_c$ on face $f$ |
//! | [`divergence`] D | V×3F | **weak** (integrated against $\varphi_i$): $D = -G^\top A$, so $(DX)_i = -\sum_f A_f\,\nabla\varphi_i\cdot X_f \approx \int\varphi_i\,\nabla\!\cdot X$ |
//! | [`curl`] C | V×3F | **weak**: $C = G^\top A J$ with $JX_f = \hat n_f\times X_f$, $(CX)_i = \tfrac12\sum_f e_i\cdot X_f \approx \int\varphi_i\,(\nabla\times X)\cdot\hat n$ |
//!
//! Here A is the 3F×3F diagonal of the face areas, each repeated three times ([`face_areas`]).
//! The identities, exact up to rounding: $G^\top A G = L$ (the cotan Laplacian, positive
//! semidefinite), so $DG = -L$ (the divergence of a gradient is the weak Laplacian,
//! $\Delta\approx -M^{-1}L$); $G\mathbf 1 = 0$; $G$ is exact on linear functions of a plane;
//! and $CG = 0$ on the rows of interior vertices (the rows of boundary vertices hold the
//! boundary term of the weak form). On a plane with normal $+z$ the curl is
//! $\partial_x X_y - \partial_y X_x$; the weak operators need no boundary term: on a linear
//! field they are exact at interior vertices against the barycentric areas
//! ($(DX)_i = A_i^{\text{bary}}\,\nabla\!\cdot X$).
//!
//! Degenerate faces ([`FaceAreas::is_degenerate`]) have no gradient: under
//! [`DegeneratePolicy::Drop`] and [`DegeneratePolicy::Clamp`] their three rows of G, their
//! columns of D and C and their area in [`face_areas`] are 0 (as ⋆2 is 0 there). So
//! $G^\top AG = L$ holds under `Drop` (a dropped face is absent from L too) and under `Clamp`
//! except for the clamped faces' own cotangents, which L keeps and G cannot.
//!
//! [`DegeneratePolicy::Drop`]: crate::geometry::DegeneratePolicy::Drop
//! [`DegeneratePolicy::Clamp`]: crate::geometry::DegeneratePolicy::Clamp

use super::{SparseMatrix, csc_from_parts};
use crate::geometry::{FaceAreas, triangle};
use crate::mesh::TriMesh;
use glam::DVec3;
use rayon::prelude::*;

/// Per-face unit normals (length F, the right-hand rule on each face's corner order,
/// [`triangle::unit_normal`]); zero on degenerate faces.
pub fn face_normals(mesh: &TriMesh, measures: &FaceAreas) -> Vec<DVec3> {
    (0..mesh.n_faces())
        .into_par_iter()
        .map(|f| {
            if measures.is_degenerate(f) {
                DVec3::ZERO
            } else {
                triangle::unit_normal(&mesh.corners(f))
            }
        })
        .collect()
}

/// Per-face areas $A_f$ (length F, weak: the integral of 1 over the face), the weights of the
/// 3F×3F diagonal A of the module's identities (each repeated three times); 0 on degenerate
/// faces.
pub fn face_areas(measures: &FaceAreas) -> Vec<f64> {
    (0..measures.double_areas.len())
        .map(|f| {
            if measures.is_degenerate(f) {
                0.0
            } else {
                0.5 * measures.double_areas[f]
            }
        })
        .collect()
}

/// The V×3F matrix whose column `3f+c` holds, at the row of each corner `k` of face `f`,
/// component `c` of `entry(k, p, n̂, 2A)`; degenerate faces give empty columns.
fn per_corner_vxf(
    mesh: &TriMesh,
    measures: &FaceAreas,
    entry: impl Fn(usize, &[DVec3; 3], DVec3, f64) -> DVec3 + Sync,
) -> SparseMatrix {
    let (nv, nf) = (mesh.n_vertices(), mesh.n_faces());
    // Per face: the corners sorted by vertex index and their three vectors (empty if degenerate).
    let faces: Vec<Option<[(usize, DVec3); 3]>> = (0..nf)
        .into_par_iter()
        .map(|f| {
            if measures.is_degenerate(f) {
                return None;
            }
            let p = mesh.corners(f);
            let n = triangle::unit_normal(&p);
            let a2 = measures.double_areas[f];
            let t = mesh.triangles[f];
            let mut c = [0, 1, 2].map(|k| (t[k] as usize, entry(k, &p, n, a2)));
            c.sort_unstable_by_key(|x| x.0);
            Some(c)
        })
        .collect();
    let mut col_ptr = Vec::with_capacity(3 * nf + 1);
    let mut rows = Vec::with_capacity(9 * nf);
    let mut vals = Vec::with_capacity(9 * nf);
    col_ptr.push(0);
    for face in &faces {
        for c in 0..3 {
            if let Some(corners) = face {
                for &(v, g) in corners {
                    rows.push(v);
                    vals.push(g[c]);
                }
            }
            col_ptr.push(rows.len());
        }
    }
    csc_from_parts(nv, 3 * nf, col_ptr, rows, vals)
}

/// The gradient of the hat function of corner `k`: $\hat n\times e_k / 2A$.
#[inline]
fn hat_gradient(k: usize, p: &[DVec3; 3], n: DVec3, a2: f64) -> DVec3 {
    n.cross(triangle::edge_vectors(p)[k]) / a2
}

/// The gradients of the three hat functions of every face (length F): entry `f` holds
/// $\nabla\varphi_k = \hat n_f\times e_k / 2A_f$ for the corners `k` = 0, 1, 2 of face `f` in
/// its own order, zero on degenerate faces. These are exactly the entries of [`gradient`] G
/// (row `3f+c`, column `t_f[k]` holds component `c` of entry `f`'s `k`; the same function
/// computes both), kept per face: applying G or $G^\top$ from them reads 72 bytes per face
/// and needs no sparse matrix, so a caller that only applies G (the heat-method geodesic) does
/// not assemble and transpose one.
pub fn hat_gradients(mesh: &TriMesh, measures: &FaceAreas) -> Vec<[DVec3; 3]> {
    (0..mesh.n_faces())
        .into_par_iter()
        .map(|f| {
            if measures.is_degenerate(f) {
                return [DVec3::ZERO; 3];
            }
            let p = mesh.corners(f);
            let n = triangle::unit_normal(&p);
            let a2 = measures.double_areas[f];
            [0, 1, 2].map(|k| hat_gradient(k, &p, n, a2))
        })
        .collect()
}

/// $(Gu)_f = \sum_k u_{t_f(k)}\,\nabla\varphi_k$, the gradient on face `f` of the
/// piecewise-linear function `u`, from [`hat_gradients`] `hats` (G's row triple `3f..3f+2`).
#[inline]
pub fn face_gradient(hats: &[[DVec3; 3]], triangles: &[[u32; 3]], u: &[f64], f: usize) -> DVec3 {
    let t = triangles[f];
    let h = &hats[f];
    h[0] * u[t[0] as usize] + h[1] * u[t[1] as usize] + h[2] * u[t[2] as usize]
}

/// The gradient G (3F×V, pointwise): row `3f+c` is component `c` (x, y, z) of the gradient on
/// face `f` of the piecewise-linear function with the given vertex values,
/// $\sum_k u_{v_k}\,\hat n_f\times e_k/2A_f$. Three entries per row (the face's corners), zero
/// rows on degenerate faces; $G\mathbf 1 = 0$ and $G^\top AG = L$ (see the
/// [module documentation](mod@crate::operators::gradient)).
pub fn gradient(mesh: &TriMesh, measures: &FaceAreas) -> SparseMatrix {
    per_corner_vxf(mesh, measures, hat_gradient)
        .into_transpose()
        .to_col_major()
        .expect("allocation")
}

/// The weak divergence D = $-G^\top A$ (V×3F): $(DX)_i = -\sum_f A_f\nabla\varphi_i\cdot X_f$,
/// the integral of $\varphi_i\,\nabla\!\cdot X$ (no boundary term). $DG = -L$: the divergence
/// of a gradient is the weak Laplacian, with L positive semidefinite. Zero columns on
/// degenerate faces.
pub fn divergence(mesh: &TriMesh, measures: &FaceAreas) -> SparseMatrix {
    per_corner_vxf(mesh, measures, |k, p, n, a2| {
        -0.5 * a2 * hat_gradient(k, p, n, a2)
    })
}

/// The weak curl C = $G^\top A J$ (V×3F), $J X_f = \hat n_f\times X_f$ (the rotation by a
/// quarter turn in each face): $(CX)_i = \sum_f A_f\nabla\varphi_i\cdot(\hat n_f\times X_f)
/// = \tfrac12\sum_f e_i\cdot X_f$ with $e_i$ the edge of $f$ opposite $v_i$ in the face's
/// order: the integral of $\varphi_i\,(\nabla\times X)\cdot\hat n$ (no boundary term). The
/// curl of a gradient vanishes at interior vertices ($CG = 0$ on their rows). Zero columns on
/// degenerate faces.
pub fn curl(mesh: &TriMesh, measures: &FaceAreas) -> SparseMatrix {
    per_corner_vxf(mesh, measures, |k, p, _, _| {
        0.5 * triangle::edge_vectors(p)[k]
    })
}

/// $y = A^\top x$ for a column-compressed `a` (n×m) and `x` of length n: one gather per
/// column, in parallel and in a fixed order (the result does not depend on the thread count).
/// With `a` = G (column-compressed) this applies $G^\top$; with `a` = D it applies $D^\top$.
///
/// # Panics
/// If `x.len()` is not `a.nrows()`.
pub fn transpose_mul(a: &SparseMatrix, x: &[f64]) -> Vec<f64> {
    assert_eq!(a.nrows(), x.len(), "vector length");
    let (sym, val) = a.parts();
    let col_ptr = sym.col_ptr();
    let row_idx = sym.row_idx();
    (0..a.ncols())
        .into_par_iter()
        .with_min_len(4096)
        .map(|j| {
            (col_ptr[j]..col_ptr[j + 1])
                .map(|p| val[p] * x[row_idx[p]])
                .sum()
        })
        .collect()
}

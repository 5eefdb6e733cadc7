//! L and the barycentric mass of an intrinsic triangulation.

use super::triangulation::{
    IntrinsicTriangulation, cotangents_from_lengths, double_area_from_lengths,
};
use crate::operators::SparseMatrix;
use faer::sparse::{SparseColMat, SymbolicSparseColMat};

/// The cotan Laplacian of `tri` times `scale` (V×V, weak, positive semidefinite): every side
/// adds $\tfrac12\cot$ of its opposite corner to the weight of its vertex pair, so
/// $L_{ij} = -\text{scale}\sum w$ over the intrinsic edges between $i$ and $j$ and
/// $L_{ii} = -\sum_{j\ne i} L_{ij}$ (edges from a vertex to itself cancel). Entries are summed
/// in face order, so the result does not depend on threads; symmetric bit for bit.
pub fn laplacian(tri: &IntrinsicTriangulation, scale: f64) -> SparseMatrix {
    let n = tri.n_vertices();
    // (low, high, weight) per side between distinct vertices.
    let mut pairs: Vec<(u32, u32, f64)> = Vec::with_capacity(3 * tri.n_faces());
    for (f, c) in tri.faces().iter().enumerate() {
        let l = tri.face_lengths(f);
        let cot = cotangents_from_lengths(l, double_area_from_lengths(l));
        for k in 0..3 {
            let (a, b) = (c[(k + 1) % 3], c[(k + 2) % 3]);
            if a != b {
                pairs.push((a.min(b), a.max(b), 0.5 * cot[k]));
            }
        }
    }
    // Sorted by (low, high) keeping face order among equal pairs (so that the sums below run
    // in face order): a counting sort by the low vertex, then a stable sort of each bucket by
    // the high one; the same order as a stable sort by (low, high), in linear time for the
    // bulk (the buckets hold a vertex's few sides).
    let pairs = {
        let mut start = vec![0usize; n + 1];
        for &(a, _, _) in &pairs {
            start[a as usize + 1] += 1;
        }
        for v in 0..n {
            start[v + 1] += start[v];
        }
        let mut cursor = start.clone();
        let mut sorted = vec![(0u32, 0u32, 0.0f64); pairs.len()];
        for &p in &pairs {
            let c = &mut cursor[p.0 as usize];
            sorted[*c] = p;
            *c += 1;
        }
        for v in 0..n {
            sorted[start[v]..start[v + 1]].sort_by_key(|p| p.1);
        }
        sorted
    };
    let mut merged: Vec<(u32, u32, f64)> = Vec::with_capacity(pairs.len());
    for (a, b, w) in pairs {
        match merged.last_mut() {
            Some(last) if last.0 == a && last.1 == b => last.2 += w,
            _ => merged.push((a, b, w)),
        }
    }
    for m in &mut merged {
        m.2 *= scale;
    }
    // Column j: rows a < j from pairs (a, j), then j, then rows b > j from pairs (j, b).
    let mut count = vec![1usize; n];
    for &(a, b, _) in &merged {
        count[a as usize] += 1;
        count[b as usize] += 1;
    }
    let mut col_ptr = vec![0usize; n + 1];
    for j in 0..n {
        col_ptr[j + 1] = col_ptr[j] + count[j];
    }
    let nnz = col_ptr[n];
    let mut row_idx = vec![0usize; nnz];
    let mut values = vec![0.0; nnz];
    let mut cursor: Vec<usize> = col_ptr[..n].to_vec();
    // Pairs sorted by (a, b): visiting them in order puts every column's lower rows (a < j) in
    // increasing a.
    for &(a, b, w) in &merged {
        let c = &mut cursor[b as usize];
        row_idx[*c] = a as usize;
        values[*c] = -w;
        *c += 1;
    }
    for j in 0..n {
        row_idx[cursor[j]] = j;
        cursor[j] += 1;
    }
    for &(a, b, w) in &merged {
        let c = &mut cursor[a as usize];
        row_idx[*c] = b as usize;
        values[*c] = -w;
        *c += 1;
    }
    for j in 0..n {
        let range = col_ptr[j]..col_ptr[j + 1];
        let mut d = 0.0;
        let mut diag = 0;
        for p in range {
            if row_idx[p] == j {
                diag = p;
            } else {
                d -= values[p];
            }
        }
        values[diag] = d;
    }
    let sym = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
    SparseColMat::new(sym, values)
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

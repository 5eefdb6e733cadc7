//! L of an intrinsic triangulation (its masses are in [`super::mass`]).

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
    // (low, high, weight) per side between distinct vertices, ordered by (low, high) and, among
    // equal pairs, by face (so that the sums below run in face order): the sides are placed
    // straight into buckets by their low vertex (counted first), in face order, and each
    // bucket (a vertex's few sides) is sorted stably by the high vertex: the order of a stable
    // sort by (low, high), in linear time and with no second copy of the sides.
    let side_pair = |c: &[u32; 3], k: usize| {
        let (a, b) = (c[(k + 1) % 3], c[(k + 2) % 3]);
        (a != b).then(|| (a.min(b), a.max(b)))
    };
    let mut start = vec![0usize; n + 1];
    for c in tri.faces() {
        for k in 0..3 {
            if let Some((a, _)) = side_pair(c, k) {
                start[a as usize + 1] += 1;
            }
        }
    }
    for v in 0..n {
        start[v + 1] += start[v];
    }
    let mut cursor = start[..n].to_vec();
    let mut pairs = vec![(0u32, 0u32, 0.0f64); start[n]];
    for (f, c) in tri.faces().iter().enumerate() {
        let l = tri.face_lengths(f);
        let cot = cotangents_from_lengths(l, double_area_from_lengths(l));
        for (k, &ck) in cot.iter().enumerate() {
            if let Some((a, b)) = side_pair(c, k) {
                let at = &mut cursor[a as usize];
                pairs[*at] = (a, b, 0.5 * ck);
                *at += 1;
            }
        }
    }
    drop(cursor);
    for v in 0..n {
        pairs[start[v]..start[v + 1]].sort_by_key(|p| p.1);
    }
    drop(start);
    // Merge equal pairs in place, summing in order.
    let mut len = 0;
    for r in 0..pairs.len() {
        let p = pairs[r];
        if len > 0 && pairs[len - 1].0 == p.0 && pairs[len - 1].1 == p.1 {
            pairs[len - 1].2 += p.2;
        } else {
            pairs[len] = p;
            len += 1;
        }
    }
    pairs.truncate(len);
    let mut merged = pairs;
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

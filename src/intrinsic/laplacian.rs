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
    // Every side between distinct vertices a, b puts its half cotangent into column a at row b
    // and into column b at row a. Columns are filled in face order, each to an upper bound of
    // its length (two entries per side at the vertex), then each column is sorted stably by
    // row, equal rows are summed in that (face) order, the diagonal is inserted, and the
    // column is moved down to its final place: one scatter and one pass over the columns.
    // Both (a, b) and (b, a) sum the same halves in the same order: symmetric bit for bit.
    let side_ends = |c: &[u32; 3], k: usize| (c[(k + 1) % 3], c[(k + 2) % 3]);
    let mut bound = vec![0usize; n + 1];
    for c in tri.faces() {
        for k in 0..3 {
            let (a, b) = side_ends(c, k);
            if a != b {
                bound[a as usize + 1] += 1;
                bound[b as usize + 1] += 1;
            }
        }
    }
    for v in 0..n {
        // One more slot per column, at its start, for the diagonal: the compacted output
        // (which inserts the diagonal) then never overtakes the entries still to be read.
        bound[v + 1] += bound[v] + 1;
    }
    let cap = bound[n];
    let mut row_idx = vec![0usize; cap];
    let mut values = vec![0.0f64; cap];
    let mut fill: Vec<usize> = bound[..n].iter().map(|&b| b + 1).collect();
    for (f, c) in tri.faces().iter().enumerate() {
        let l = tri.face_lengths(f);
        let cot = cotangents_from_lengths(l, double_area_from_lengths(l));
        for (k, &ck) in cot.iter().enumerate() {
            let (a, b) = side_ends(c, k);
            if a != b {
                let h = 0.5 * ck;
                let p = fill[a as usize];
                row_idx[p] = b as usize;
                values[p] = h;
                fill[a as usize] = p + 1;
                let p = fill[b as usize];
                row_idx[p] = a as usize;
                values[p] = h;
                fill[b as usize] = p + 1;
            }
        }
    }
    let mut col_ptr = vec![0usize; n + 1];
    let mut out = 0usize;
    for j in 0..n {
        let (lo, hi) = (bound[j] + 1, fill[j]);
        // Stable insertion sort by row (a column has a handful of entries).
        for p in lo + 1..hi {
            let (r, v) = (row_idx[p], values[p]);
            let mut q = p;
            while q > lo && row_idx[q - 1] > r {
                row_idx[q] = row_idx[q - 1];
                values[q] = values[q - 1];
                q -= 1;
            }
            row_idx[q] = r;
            values[q] = v;
        }
        // Merge equal rows (summing in face order), scale, negate, and insert the diagonal
        // (minus the sum of the column's off-diagonal entries, in row order) in row order.
        let mut diag = 0.0;
        let mut diag_at = usize::MAX;
        let mut p = lo;
        while p < hi {
            let r = row_idx[p];
            let mut w = values[p];
            p += 1;
            while p < hi && row_idx[p] == r {
                w += values[p];
                p += 1;
            }
            if diag_at == usize::MAX && r > j {
                diag_at = out;
                out += 1;
            }
            let x = -(w * scale);
            diag -= x;
            row_idx[out] = r;
            values[out] = x;
            out += 1;
        }
        if diag_at == usize::MAX {
            diag_at = out;
            out += 1;
        }
        row_idx[diag_at] = j;
        values[diag_at] = diag;
        col_ptr[j + 1] = out;
    }
    drop((bound, fill));
    row_idx.truncate(out);
    values.truncate(out);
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

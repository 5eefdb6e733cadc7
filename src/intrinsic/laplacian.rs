//! L and the barycentric mass of an intrinsic triangulation.

use super::triangulation::{
    IntrinsicTriangulation, cotangents_from_lengths, double_area_from_lengths,
};
use crate::operators::SparseMatrix;
use faer::sparse::{SparseColMat, SymbolicSparseColMat};

/// The cotan Laplacian of `tri` times `scale` (V×V, weak, positive semidefinite): every edge
/// (two glued sides, or one unglued side) between vertices $i \ne j$ has the weight
/// $w = \tfrac12(\cot\alpha + \cot\beta)$ (one cotangent unglued), and
/// $L_{ij} = -\text{scale}\sum w$ over the intrinsic edges between $i$ and $j$ (more than one
/// after some flips), $L_{ii} = -\sum_{j\ne i} L_{ij}$; edges from a vertex to itself cancel.
/// Edges are taken in the order of their first side (face order) and summed in that order, so
/// the result does not depend on threads; symmetric bit for bit.
pub fn laplacian(tri: &IntrinsicTriangulation, scale: f64) -> SparseMatrix {
    let n = tri.n_vertices();
    let n_sides = 3 * tri.n_faces();
    // The half cotangent of every side, one cotangent computation per face.
    let mut half = vec![0.0f64; n_sides];
    for (f, h) in half.chunks_exact_mut(3).enumerate() {
        let l = tri.face_lengths(f);
        let cot = cotangents_from_lengths(l, double_area_from_lengths(l));
        for k in 0..3 {
            h[k] = 0.5 * cot[k];
        }
    }
    // An edge is met at its first side: an unglued side, or the lower of two glued ones.
    let edge_at = |s: usize| -> Option<(u32, u32, f64)> {
        let (a, b) = (tri.tail(s), tri.head(s));
        if a == b {
            return None;
        }
        match tri.twin(s) {
            None => Some((a, b, half[s])),
            Some(t) if t > s => Some((a, b, half[s] + half[t])),
            Some(_) => None,
        }
    };
    // Every edge a–b puts its weight into column a at row b and into column b at row a.
    // Columns are filled in edge order, each to an upper bound of its length, then each column
    // is sorted stably by row, equal rows (edges between the same two vertices) are summed in
    // that order, the diagonal is inserted, and the column is moved down to its final place.
    let mut bound = vec![0usize; n + 1];
    for s in 0..n_sides {
        if let Some((a, b, _)) = edge_at(s) {
            bound[a as usize + 1] += 1;
            bound[b as usize + 1] += 1;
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
    for s in 0..n_sides {
        if let Some((a, b, w)) = edge_at(s) {
            let p = fill[a as usize];
            row_idx[p] = b as usize;
            values[p] = w;
            fill[a as usize] = p + 1;
            let p = fill[b as usize];
            row_idx[p] = a as usize;
            values[p] = w;
            fill[b as usize] = p + 1;
        }
    }
    drop(half);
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

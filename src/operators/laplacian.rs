//! The cotan Laplacian, assembled directly into compressed columns on a pattern built once from
//! the topology (no triplet sort, no sparse matrix product).

use super::{SparseMatrix, cotan_weights, csc_from_parts};
use crate::geometry::Measures;
use crate::topology::Topology;
use rayon::prelude::*;

const DIAG: u32 = u32::MAX;

/// The sparsity pattern of the vertex–vertex operators (L, the Galerkin mass, M + tL): the
/// diagonal plus one entry per edge in each of its two columns, rows sorted in every column.
///
/// Built once per topology; [`LaplacianPattern::assemble`] and [`LaplacianPattern::refill`] then
/// fill values in one parallel pass over the columns, so a flow that moves the vertices reuses
/// the pattern (and the symbolic Cholesky built on it).
#[derive(Debug, Clone)]
pub struct LaplacianPattern {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// For each stored entry, the edge it belongs to, or `DIAG` for the diagonal.
    entry_edge: Vec<u32>,
}

impl LaplacianPattern {
    /// Build the pattern from the edges of `topo` (edges with equal ends are skipped: their d0
    /// row is zero).
    pub fn new(topo: &Topology) -> LaplacianPattern {
        let n = topo.n_vertices();
        let edges = &topo.edges;
        // Column j holds: edges (a, j) with a < j (grouped by head), then j, then edges (j, b).
        let mut below = vec![0usize; n + 1]; // count of edges whose head is j
        let mut above = vec![0usize; n + 1]; // count of edges whose tail is j
        for &[a, b] in edges {
            if a != b {
                below[b as usize] += 1;
                above[a as usize] += 1;
            }
        }
        let mut col_ptr = vec![0usize; n + 1];
        for j in 0..n {
            col_ptr[j + 1] = col_ptr[j] + below[j] + 1 + above[j];
        }
        let nnz = col_ptr[n];
        let mut row_idx = vec![0usize; nnz];
        let mut entry_edge = vec![DIAG; nnz];
        // Fill cursors: the lower part starts at col_ptr[j]; the diagonal and upper part follow.
        let mut lower_fill: Vec<usize> = col_ptr[..n].to_vec();
        let mut upper_fill: Vec<usize> = (0..n).map(|j| col_ptr[j] + below[j] + 1).collect();
        for j in 0..n {
            let d = col_ptr[j] + below[j];
            row_idx[d] = j;
        }
        // Edges are sorted by (tail, head): visiting them in order writes each column's lower
        // part in increasing tail order and its upper part in increasing head order.
        for (e, &[a, b]) in edges.iter().enumerate() {
            if a == b {
                continue;
            }
            let (a, b) = (a as usize, b as usize);
            let p = lower_fill[b];
            row_idx[p] = a;
            entry_edge[p] = e as u32;
            lower_fill[b] += 1;
            let q = upper_fill[a];
            row_idx[q] = b;
            entry_edge[q] = e as u32;
            upper_fill[a] += 1;
        }
        LaplacianPattern {
            n,
            col_ptr,
            row_idx,
            entry_edge,
        }
    }

    /// Matrix dimension (the number of vertices).
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Column pointers of the pattern.
    pub fn col_ptr(&self) -> &[usize] {
        &self.col_ptr
    }

    /// Row indices of the pattern.
    pub fn row_idx(&self) -> &[usize] {
        &self.row_idx
    }

    /// Fill `values` (length [`nnz`](Self::nnz)) with $-a\,w_e$ off the diagonal and
    /// $d_j + a\sum_{e\ni j} w_e$ on it: with `a = 1` and `d = 0` this is $L$.
    fn fill(&self, off: &[f64], scale: f64, diag_extra: Option<&[f64]>, values: &mut [f64]) {
        assert_eq!(values.len(), self.nnz());
        let col_ptr = &self.col_ptr;
        // Split values into blocks of whole columns so blocks fill in parallel without overlap
        // (a few hundred slices rather than one per column).
        const BLOCK: usize = 2048;
        let mut blocks: Vec<(usize, &mut [f64])> = Vec::with_capacity(self.n / BLOCK + 1);
        let mut rest = values;
        for j0 in (0..self.n).step_by(BLOCK) {
            let j1 = (j0 + BLOCK).min(self.n);
            let (c, r) = rest.split_at_mut(col_ptr[j1] - col_ptr[j0]);
            blocks.push((j0, c));
            rest = r;
        }
        blocks.into_par_iter().for_each(|(j0, vals)| {
            let j1 = (j0 + BLOCK).min(self.n);
            let offset = col_ptr[j0];
            for j in j0..j1 {
                let (start, end) = (col_ptr[j] - offset, col_ptr[j + 1] - offset);
                let col = &mut vals[start..end];
                let edges = &self.entry_edge[col_ptr[j]..col_ptr[j + 1]];
                let mut diag_sum = 0.0;
                let mut diag_at = 0;
                for (i, (v, &e)) in col.iter_mut().zip(edges).enumerate() {
                    if e == DIAG {
                        diag_at = i;
                    } else {
                        let w = off[e as usize];
                        *v = -scale * w;
                        diag_sum += w;
                    }
                }
                col[diag_at] = scale * diag_sum + diag_extra.map_or(0.0, |d| d[j]);
            }
        });
    }

    /// The matrix with off-diagonal entries $-w_e$ and diagonal $\sum_{e \ni j} w_e$, i.e.
    /// $d_0^\top \operatorname{diag}(w)\, d_0$, for any per-edge weights `w` (length E).
    pub fn assemble(&self, edge_weights: &[f64]) -> SparseMatrix {
        let mut values = vec![0.0; self.nnz()];
        self.fill(edge_weights, 1.0, None, &mut values);
        csc_from_parts(
            self.n,
            self.n,
            self.col_ptr.clone(),
            self.row_idx.clone(),
            values,
        )
    }

    /// As [`assemble`](Self::assemble), consuming the pattern: its index arrays move into the
    /// matrix instead of being copied (for one-off assembly, e.g. [`laplacian`]).
    pub fn into_matrix(self, edge_weights: &[f64]) -> SparseMatrix {
        let mut values = vec![0.0; self.nnz()];
        self.fill(edge_weights, 1.0, None, &mut values);
        let LaplacianPattern {
            n,
            col_ptr,
            row_idx,
            ..
        } = self;
        csc_from_parts(n, n, col_ptr, row_idx, values)
    }

    /// Refill the values of a matrix previously returned by [`assemble`](Self::assemble) (same
    /// pattern) with new edge weights, without reallocating.
    ///
    /// # Panics
    /// If `matrix` does not have this pattern's number of entries.
    pub fn refill(&self, edge_weights: &[f64], matrix: &mut SparseMatrix) {
        assert_eq!(matrix.val().len(), self.nnz(), "matrix has another pattern");
        self.fill(edge_weights, 1.0, None, matrix.val_mut());
    }

    /// $D + tL$ on this pattern: off-diagonal $-t\,w_e$, diagonal $d_j + t\sum_{e\ni j} w_e$,
    /// where `diag` is a diagonal matrix (a mass) given as a vector. With `t > 0` and a positive
    /// `diag` this is the symmetric positive definite matrix of a backward-Euler step or a
    /// screened Poisson problem.
    pub fn assemble_shifted(&self, diag: &[f64], t: f64, edge_weights: &[f64]) -> SparseMatrix {
        let mut values = vec![0.0; self.nnz()];
        self.fill(edge_weights, t, Some(diag), &mut values);
        csc_from_parts(
            self.n,
            self.n,
            self.col_ptr.clone(),
            self.row_idx.clone(),
            values,
        )
    }

    /// Refill a matrix returned by [`assemble_shifted`](Self::assemble_shifted) with new values.
    ///
    /// # Panics
    /// If `matrix` does not have this pattern's number of entries.
    pub fn refill_shifted(
        &self,
        diag: &[f64],
        t: f64,
        edge_weights: &[f64],
        matrix: &mut SparseMatrix,
    ) {
        assert_eq!(matrix.val().len(), self.nnz(), "matrix has another pattern");
        self.fill(edge_weights, t, Some(diag), matrix.val_mut());
    }
}

/// The cotan Laplacian $L = d_0^\top \star_1 d_0$ (V×V, symmetric positive semidefinite, weak):
/// $L_{ij} = -\tfrac12(\cot\alpha_{ij} + \cot\beta_{ij})$ for each edge, $L_{ii} = -\sum_{j\ne i} L_{ij}$.
///
/// $L\mathbf 1 = 0$. libigl's `cotmatrix` is $-L$. For repeated assembly on moving positions keep
/// a [`LaplacianPattern`] and call [`LaplacianPattern::refill`].
pub fn laplacian(topo: &Topology, measures: &Measures) -> SparseMatrix {
    LaplacianPattern::new(topo).into_matrix(&cotan_weights(topo, measures))
}

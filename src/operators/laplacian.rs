//! The cotan Laplacian, assembled directly into compressed columns on a pattern built once from
//! the topology (no triplet sort, no sparse matrix product).

use super::{SparseMatrix, cotan_weights, csc_from_valid_pattern};
use crate::geometry::Measures;
use crate::topology::Topology;
use rayon::prelude::*;

/// The sparsity pattern of the vertex–vertex operators (L, the Galerkin mass, M + tL): the
/// diagonal plus one entry per edge in each of its two columns, rows sorted in every column.
///
/// Built once per topology; [`LaplacianPattern::assemble`] and [`LaplacianPattern::refill`] then
/// fill values in one parallel pass over the columns, so a flow that moves the vertices reuses
/// the pattern (and the symbolic Cholesky built on it).
///
/// Column `j` holds the edges `(a, j)` with `a < j` (increasing `a`), the diagonal, then the
/// edges `(j, b)` (increasing `b`). Because edges are sorted by (tail, head), the upper part is
/// a contiguous range of edge ids, so only the lower part's edge ids are stored.
#[derive(Debug, Clone)]
pub struct LaplacianPattern {
    n: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// CSR offsets of each column's lower part in `lower_edge` (length n + 1).
    lower_ptr: Vec<u32>,
    /// Edge ids of the lower parts, column by column, in row order.
    lower_edge: Vec<u32>,
    /// First edge id of each column's upper part (its length follows from `col_ptr`).
    upper_start: Vec<u32>,
}

/// Columns per parallel block of the pattern build and the fill.
const BLOCK: usize = 2048;

/// Split `data` into consecutive mutable pieces of the given lengths.
fn split_lengths<'a, T>(
    mut data: &'a mut [T],
    lens: impl Iterator<Item = usize>,
) -> Vec<&'a mut [T]> {
    let mut out = Vec::new();
    for n in lens {
        let (a, b) = data.split_at_mut(n);
        out.push(a);
        data = b;
    }
    out
}

impl LaplacianPattern {
    /// Build the pattern from the edges of `topo` (edges with equal ends are skipped: their d0
    /// row is zero).
    pub fn new(topo: &Topology) -> LaplacianPattern {
        let n = topo.n_vertices();
        let edges = &topo.edges;
        // Per column: edges whose head is j (lower part) and whose tail is j (upper part).
        let mut below = vec![0u32; n + 1];
        let mut upper_start = vec![0u32; n];
        let mut above = vec![0u32; n];
        for (e, &[a, b]) in edges.iter().enumerate() {
            if a != b {
                below[b as usize] += 1;
                if above[a as usize] == 0 {
                    upper_start[a as usize] = e as u32;
                }
                above[a as usize] += 1;
            }
        }
        let mut col_ptr = vec![0usize; n + 1];
        let mut lower_ptr = vec![0u32; n + 1];
        for j in 0..n {
            col_ptr[j + 1] = col_ptr[j] + (below[j] + 1 + above[j]) as usize;
            lower_ptr[j + 1] = lower_ptr[j] + below[j];
        }
        drop(below);
        drop(above);
        let mut row_idx = vec![0usize; col_ptr[n]];
        let mut lower_edge = vec![0u32; lower_ptr[n] as usize];
        // Parallel over one block of columns per thread. Each block writes its diagonal and
        // upper parts from its contiguous edge ranges, and its lower parts by one scan of the
        // edges in order (keeping those whose head falls in the block), so rows stay sorted.
        let block = n.div_ceil(rayon::current_num_threads().max(1)).max(1);
        let starts: Vec<usize> = (0..n).step_by(block).collect();
        let rows = split_lengths(
            &mut row_idx,
            starts
                .iter()
                .map(|&j0| col_ptr[(j0 + block).min(n)] - col_ptr[j0]),
        );
        let lows = split_lengths(
            &mut lower_edge,
            starts
                .iter()
                .map(|&j0| (lower_ptr[(j0 + block).min(n)] - lower_ptr[j0]) as usize),
        );
        let (col_ptr_r, lower_ptr_r, upper_start_r) = (&col_ptr, &lower_ptr, &upper_start);
        starts
            .into_par_iter()
            .zip(rows)
            .zip(lows)
            .for_each(|((j0, rows), lows)| {
                let j1 = (j0 + block).min(n);
                let (c0, l0) = (col_ptr_r[j0], lower_ptr_r[j0]);
                let mut cursor: Vec<u32> = (j0..j1).map(|j| lower_ptr_r[j] - l0).collect();
                for j in j0..j1 {
                    let nl = (lower_ptr_r[j + 1] - lower_ptr_r[j]) as usize;
                    let col = &mut rows[col_ptr_r[j] - c0..col_ptr_r[j + 1] - c0];
                    col[nl] = j;
                    let us = upper_start_r[j] as usize;
                    for (i, r) in col[nl + 1..].iter_mut().enumerate() {
                        *r = edges[us + i][1] as usize;
                    }
                }
                if lows.is_empty() {
                    return;
                }
                // Edges with head in [j0, j1) have tail < j1.
                let end = edges.partition_point(|&[a, _]| (a as usize) < j1);
                for (e, &[a, b]) in edges[..end].iter().enumerate() {
                    let bj = b as usize;
                    if a == b || bj < j0 || bj >= j1 {
                        continue;
                    }
                    let c = &mut cursor[bj - j0];
                    lows[*c as usize] = e as u32;
                    let pos = col_ptr_r[bj] - c0 + (*c - (lower_ptr_r[bj] - l0)) as usize;
                    rows[pos] = a as usize;
                    *c += 1;
                }
            });
        LaplacianPattern {
            n,
            col_ptr,
            row_idx,
            lower_ptr,
            lower_edge,
            upper_start,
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
        let starts: Vec<usize> = (0..self.n).step_by(BLOCK).collect();
        let blocks = split_lengths(
            values,
            starts
                .iter()
                .map(|&j0| col_ptr[(j0 + BLOCK).min(self.n)] - col_ptr[j0]),
        );
        starts.into_par_iter().zip(blocks).for_each(|(j0, vals)| {
            let j1 = (j0 + BLOCK).min(self.n);
            let offset = col_ptr[j0];
            for j in j0..j1 {
                let col = &mut vals[col_ptr[j] - offset..col_ptr[j + 1] - offset];
                let lower =
                    &self.lower_edge[self.lower_ptr[j] as usize..self.lower_ptr[j + 1] as usize];
                let nl = lower.len();
                // Summed in row order (lower part, then upper part), as stored.
                let mut diag_sum = 0.0;
                for (v, &e) in col[..nl].iter_mut().zip(lower) {
                    let w = off[e as usize];
                    *v = -scale * w;
                    diag_sum += w;
                }
                let us = self.upper_start[j] as usize;
                let nu = col.len() - nl - 1;
                for (v, &w) in col[nl + 1..].iter_mut().zip(&off[us..us + nu]) {
                    *v = -scale * w;
                    diag_sum += w;
                }
                col[nl] = scale * diag_sum + diag_extra.map_or(0.0, |d| d[j]);
            }
        });
    }

    /// The matrix with off-diagonal entries $-w_e$ and diagonal $\sum_{e \ni j} w_e$, i.e.
    /// $d_0^\top \operatorname{diag}(w)\, d_0$, for any per-edge weights `w` (length E).
    pub fn assemble(&self, edge_weights: &[f64]) -> SparseMatrix {
        let mut values = vec![0.0; self.nnz()];
        self.fill(edge_weights, 1.0, None, &mut values);
        csc_from_valid_pattern(self.n, self.col_ptr.clone(), self.row_idx.clone(), values)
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
        csc_from_valid_pattern(n, col_ptr, row_idx, values)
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
        csc_from_valid_pattern(self.n, self.col_ptr.clone(), self.row_idx.clone(), values)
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

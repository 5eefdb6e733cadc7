//! One assembly of a weighted graph Laplacian straight into compressed columns, from weighted
//! vertex pairs given in a fixed order: the kernel of the intrinsic Laplacians
//! ([`crate::intrinsic::laplacian`]) and of the one-off cotan L from positions
//! ([`super::cotan_laplacian`]), which need no [`crate::topology::Topology`] for it.
//!
//! Two passes over the pairs: [`PairCounter::count`] bounds each column's length, then
//! [`Columns::push`] puts each pair's weight into both its columns, in the order given. Each
//! column is then sorted stably by row, equal rows are summed in the order given (so the result
//! depends on that order only, not on threads; symmetric bit for bit), scaled and negated, the
//! diagonal (minus the sum of the column's off-diagonal entries, in row order, from +0) is
//! inserted, and the column moves down to its final place: no triplet sort, no copy.

use super::{SparseMatrix, csc_from_valid_pattern};
use crate::slices::prefaulted_filled;

/// The first pass: how many pairs each vertex is in (an upper bound of its column's length).
#[derive(Debug)]
pub(crate) struct PairCounter {
    /// `bound[v + 1]` counts the pairs at `v`.
    bound: Vec<usize>,
}

impl PairCounter {
    /// A counter for `n` vertices.
    pub(crate) fn new(n: usize) -> PairCounter {
        PairCounter {
            bound: vec![0; n + 1],
        }
    }

    /// Count the pair `a`–`b` (`a != b`).
    #[inline(always)]
    pub(crate) fn count(&mut self, a: u32, b: u32) {
        self.bound[a as usize + 1] += 1;
        self.bound[b as usize + 1] += 1;
    }

    /// The columns, sized for the pairs counted.
    pub(crate) fn columns(self) -> Columns {
        let mut bound = self.bound;
        let n = bound.len() - 1;
        for v in 0..n {
            // One slot more per column, at its start, for the diagonal: the compacted output
            // (which inserts the diagonal) then never overtakes the entries still to be read.
            bound[v + 1] += bound[v] + 1;
        }
        let cap = bound[n];
        let fill = bound[..n].iter().map(|&b| b + 1).collect();
        Columns {
            bound,
            fill,
            row_idx: prefaulted_filled(cap, 0),
            values: prefaulted_filled(cap, 0.0),
        }
    }
}

/// The second pass: the pairs' weights in their columns, then the matrix.
#[derive(Debug)]
pub(crate) struct Columns {
    bound: Vec<usize>,
    fill: Vec<usize>,
    row_idx: Vec<usize>,
    values: Vec<f64>,
}

impl Columns {
    /// Add `w` to the pair `a`–`b` (`a != b`, counted in the first pass).
    ///
    /// # Panics
    /// If more pairs at `a` or `b` are pushed than were counted.
    #[inline(always)]
    pub(crate) fn push(&mut self, a: u32, b: u32, w: f64) {
        for (col, row) in [(a as usize, b), (b as usize, a)] {
            let p = self.fill[col];
            assert!(p < self.bound[col + 1], "more pairs than counted");
            self.row_idx[p] = row as usize;
            self.values[p] = w;
            self.fill[col] = p + 1;
        }
    }

    /// The n×n matrix with $L_{ab} = -\text{scale}\sum w$ over the pairs `a`–`b` pushed (summed
    /// in push order) and $L_{aa} = -\sum_{b \ne a} L_{ab}$; an entry for every pair pushed,
    /// a diagonal entry in every column, rows increasing.
    pub(crate) fn finish(self, scale: f64) -> SparseMatrix {
        let Columns {
            bound,
            fill,
            mut row_idx,
            mut values,
        } = self;
        let n = fill.len();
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
        csc_from_valid_pattern(n, col_ptr, row_idx, values)
    }
}

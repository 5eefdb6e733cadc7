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

use super::csc_from_valid_pattern;
use crate::error::{Error, Result};
use faer::Index;
use faer::sparse::SparseColMat;
use std::mem::MaybeUninit;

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

    /// The columns, sized for the pairs counted, with row indices of type `I`.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] when the entries (one per pair side, plus a diagonal per
    /// column) may not fit `I`.
    pub(crate) fn columns<I: Index>(self) -> Result<Columns<I>> {
        let mut bound = self.bound;
        let n = bound.len() - 1;
        for v in 0..n {
            // One slot more per column, at its start, for the diagonal: the compacted output
            // (which inserts the diagonal) then never overtakes the entries still to be read.
            bound[v + 1] += bound[v] + 1;
        }
        let cap = bound[n];
        if cap > I::MAX.zx() {
            return Err(Error::arg(
                "index type",
                format!(
                    "L may have {cap} entries, more than {}-bit indices hold",
                    I::BITS
                ),
            ));
        }
        let fill = bound[..n].iter().map(|&b| b + 1).collect();
        Ok(Columns {
            bound,
            fill,
            row_idx: uninit(cap),
            values: uninit(cap),
        })
    }
}

/// `cap` slots of memory, not written: every slot is written (by
/// [`Columns::push`] or [`Columns::finish`]'s compaction) before it is read, so the zero fill
/// of the 16 bytes × (6F + V) slots (about 15 ms at 1.5M triangles) is not paid.
fn uninit<T>(cap: usize) -> Vec<MaybeUninit<T>> {
    let mut v = Vec::with_capacity(cap);
    // SAFETY: MaybeUninit needs no initialisation, and the capacity is at least `cap`.
    unsafe { v.set_len(cap) };
    v
}

/// `v`'s first `n` slots as a vector of values.
///
/// # Safety
/// Each of them must have been written.
unsafe fn assume_init<T>(mut v: Vec<MaybeUninit<T>>, n: usize) -> Vec<T> {
    v.truncate(n);
    v.shrink_to_fit();
    let mut v = std::mem::ManuallyDrop::new(v);
    // SAFETY: MaybeUninit<T> has T's layout, and the caller promises the `n` values written.
    unsafe { Vec::from_raw_parts(v.as_mut_ptr().cast::<T>(), v.len(), v.capacity()) }
}

/// The second pass: the pairs' weights in their columns, then the matrix. Column `j` holds
/// its pairs in slots `bound[j] + 1 .. fill[j]`, the only ones written before [`Columns::finish`].
#[derive(Debug)]
pub(crate) struct Columns<I> {
    bound: Vec<usize>,
    fill: Vec<usize>,
    row_idx: Vec<MaybeUninit<I>>,
    values: Vec<MaybeUninit<f64>>,
}

impl<I: Index> Columns<I> {
    /// Add `w` to the pair `a`–`b` (`a != b`, counted in the first pass).
    ///
    /// # Panics
    /// If more pairs at `a` or `b` are pushed than were counted.
    #[inline(always)]
    pub(crate) fn push(&mut self, a: u32, b: u32, w: f64) {
        for (col, row) in [(a as usize, b), (b as usize, a)] {
            let p = self.fill[col];
            assert!(p < self.bound[col + 1], "more pairs than counted");
            self.row_idx[p].write(I::truncate(row as usize));
            self.values[p].write(w);
            self.fill[col] = p + 1;
        }
    }

    /// The n×n matrix with $L_{ab} = -\text{scale}\sum w$ over the pairs `a`–`b` pushed (summed
    /// in push order) and $L_{aa} = -\sum_{b \ne a} L_{ab}$; an entry for every pair pushed,
    /// a diagonal entry in every column, rows increasing.
    pub(crate) fn finish(self, scale: f64) -> SparseColMat<I, f64> {
        let Columns {
            bound,
            fill,
            mut row_idx,
            mut values,
        } = self;
        let n = fill.len();
        let mut col_ptr = vec![I::truncate(0); n + 1];
        // Slot p of column j, in bound[j] + 1 .. fill[j], was written by `push` (and the sort
        // below only moves values within that range).
        // SAFETY (of each read below): p lies in such a range.
        let get = |x: &[MaybeUninit<I>], y: &[MaybeUninit<f64>], p: usize| unsafe {
            (x[p].assume_init(), y[p].assume_init())
        };
        let mut out = 0usize;
        for j in 0..n {
            let (lo, hi) = (bound[j] + 1, fill[j]);
            // Stable insertion sort by row (a column has a handful of entries).
            for p in lo + 1..hi {
                let (r, v) = get(&row_idx, &values, p);
                let mut q = p;
                while q > lo && get(&row_idx, &values, q - 1).0 > r {
                    row_idx[q] = row_idx[q - 1];
                    values[q] = values[q - 1];
                    q -= 1;
                }
                row_idx[q].write(r);
                values[q].write(v);
            }
            // The merged column moves down to `out` ≤ its reading position: every slot of
            // 0..out is written once the column is done.
            let mut diag = 0.0;
            let mut diag_at = usize::MAX;
            let mut p = lo;
            while p < hi {
                let (r, mut w) = get(&row_idx, &values, p);
                p += 1;
                while p < hi && get(&row_idx, &values, p).0 == r {
                    w += get(&row_idx, &values, p).1;
                    p += 1;
                }
                if diag_at == usize::MAX && r.zx() > j {
                    diag_at = out;
                    out += 1;
                }
                let x = -(w * scale);
                diag -= x;
                row_idx[out].write(r);
                values[out].write(x);
                out += 1;
            }
            if diag_at == usize::MAX {
                diag_at = out;
                out += 1;
            }
            row_idx[diag_at].write(I::truncate(j));
            values[diag_at].write(diag);
            col_ptr[j + 1] = I::truncate(out);
        }
        drop((bound, fill));
        // Give back the room of the merged pairs (an interior edge was counted from both its
        // faces): about 45 % of both arrays on a closed surface.
        // SAFETY: the loop above wrote every slot of 0..out.
        let (row_idx, values) = unsafe { (assume_init(row_idx, out), assume_init(values, out)) };
        csc_from_valid_pattern(n, col_ptr, row_idx, values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Entries that 32-bit indices cannot hold are refused before anything is allocated;
    /// the same counts fit usize.
    #[test]
    fn columns_refuse_an_index_type_too_narrow() {
        let counter = || PairCounter {
            bound: vec![0, u32::MAX as usize - 1, 0],
        };
        // u32::MAX − 1 sides at vertex 0, plus one diagonal slot per column: u32::MAX + 1.
        match counter().columns::<u32>() {
            Err(Error::InvalidArgument { message, .. }) => {
                assert!(message.contains("32-bit"), "{message}")
            }
            other => panic!("expected InvalidArgument, got {other:?}"),
        }
        let fits = PairCounter {
            bound: vec![0, 3, 1],
        };
        let c = fits.columns::<u32>().unwrap();
        assert_eq!(c.row_idx.len(), 6);
    }
}

//! One assembly of a weighted graph Laplacian straight into compressed columns, from weighted
//! vertex pairs given in a fixed order: the kernel of the intrinsic Laplacians
//! ([`crate::intrinsic::laplacian`]) and of the one-off cotan L from positions
//! ([`super::cotan_laplacian`]), which need no [`crate::topology::Topology`] for it.
//!
//! Two passes over the pairs: [`PairCounter::count`] counts the pairs at each vertex, which
//! sizes its column ([`Room`]), then [`Columns::push`] puts each pair's weight into both its
//! columns, in the order given: with [`Room::OneFan`] added to the entry of that row if the
//! column has one already, else into a slot of its own. Each column is then sorted stably by
//! row, equal rows are summed in the order given (so either way the result depends on that
//! order only, not on threads; symmetric bit for bit), scaled and negated, the diagonal (minus
//! the sum of the column's off-diagonal entries, in row order, from +0) is inserted, and the
//! column moves down to its final place: no triplet sort, no copy.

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

    /// The columns, sized for the pairs counted as `room` says, with row indices of type `I`.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] when the entries (the room of every column, plus a diagonal
    /// per column) may not fit `I`.
    pub(crate) fn columns<I: Index>(self, room: Room) -> Result<Columns<I>> {
        let mut bound = self.bound;
        let n = bound.len() - 1;
        for v in 0..n {
            let pairs = match room {
                Room::EveryPair => bound[v + 1],
                Room::OneFan => bound[v + 1].div_ceil(2) + 1,
            };
            // One slot more per column, at its start, for the diagonal: the compacted output
            // (which inserts the diagonal) then never overtakes the entries still to be read.
            bound[v + 1] = bound[v] + pairs + 1;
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
            merge_on_push: room == Room::OneFan,
            overflowed: false,
        })
    }
}

/// The room of a vertex's column for the pairs counted at it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Room {
    /// One entry per pair counted: room for any input.
    EveryPair,
    /// Half the pairs counted, plus one: where the pairs are the sides of triangles (two at
    /// each corner), the distinct neighbours of a vertex whose faces form one fan, closed or
    /// open; an interior edge is counted from both its faces but is one entry. About half the
    /// memory of [`Room::EveryPair`]. A column that needs more (a vertex where fans meet)
    /// makes [`Columns::push`] drop the pair and [`Columns::overflowed`] say so: assemble again
    /// with [`Room::EveryPair`].
    OneFan,
}

/// `cap` slots of memory, not written: every slot is written (by
/// [`Columns::push`] or [`Columns::finish`]'s compaction) before it is read, so the zero fill
/// of the 16 bytes a slot (3F + 2V slots for the cotan L with [`Room::OneFan`]) is not paid.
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
/// its distinct rows in slots `bound[j] + 1 .. fill[j]`, the only ones written before
/// [`Columns::finish`].
#[derive(Debug)]
pub(crate) struct Columns<I> {
    bound: Vec<usize>,
    fill: Vec<usize>,
    row_idx: Vec<MaybeUninit<I>>,
    values: Vec<MaybeUninit<f64>>,
    /// Whether [`Columns::push`] adds a pair to its row's entry (needed for [`Room::OneFan`],
    /// whose columns have no room for a row twice); otherwise every pair gets a slot and
    /// [`Columns::finish`] sums equal rows. The same sums either way (in push order).
    merge_on_push: bool,
    /// A pair found its column full ([`Room::OneFan`]).
    overflowed: bool,
}

impl<I: Index> Columns<I> {
    /// Add `w` to the pair `a`–`b` (`a != b`, counted in the first pass): with
    /// [`Room::OneFan`] to the entry of row `b` in column `a` (and of `a` in `b`) if there is
    /// one, else (and with [`Room::EveryPair`] always) to a new one. Where a column has no room
    /// left, the pair is dropped and [`Columns::overflowed`] becomes true (with
    /// [`Room::EveryPair`], only if more pairs are pushed at a vertex than were counted).
    #[inline(always)]
    pub(crate) fn push(&mut self, a: u32, b: u32, w: f64) {
        for (col, row) in [(a as usize, b), (b as usize, a)] {
            let p = self.fill[col];
            let row = I::truncate(row as usize);
            let at = if self.merge_on_push {
                // SAFETY: the column's slots before `p` were written by earlier pushes.
                (self.bound[col] + 1..p).find(|&q| unsafe { self.row_idx[q].assume_init() } == row)
            } else {
                None
            };
            if let Some(q) = at {
                // SAFETY: as above.
                let sum = unsafe { self.values[q].assume_init() } + w;
                self.values[q].write(sum);
            } else if p < self.bound[col + 1] {
                self.row_idx[p].write(row);
                self.values[p].write(w);
                self.fill[col] = p + 1;
            } else {
                self.overflowed = true;
            }
        }
    }

    /// Whether a pair was dropped for want of room ([`Room::OneFan`]): the columns are then
    /// incomplete, and the assembly must run again with [`Room::EveryPair`].
    pub(crate) fn overflowed(&self) -> bool {
        self.overflowed
    }

    /// The n×n matrix (of columns that did not overflow) with
    /// $L_{ab} = -\text{scale}\sum w$ over the pairs `a`–`b` pushed (summed in push order) and
    /// $L_{aa} = -\sum_{b \ne a} L_{ab}$; an entry for every pair pushed, a diagonal entry in
    /// every column, rows increasing.
    ///
    /// # Panics
    /// If a pair was dropped ([`Columns::overflowed`]): the caller assembles again with
    /// [`Room::EveryPair`] instead; with it, only more pairs pushed than counted drop one.
    pub(crate) fn finish(self, scale: f64) -> SparseColMat<I, f64> {
        let Columns {
            bound,
            fill,
            mut row_idx,
            mut values,
            overflowed,
            ..
        } = self;
        assert!(!overflowed, "finish of columns that dropped a pair");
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
            // Equal rows (pairs pushed more than once without `merge_on_push`) are summed in
            // push order, and the merged column moves down to `out` ≤ its reading position:
            // every slot of 0..out is written once the column is done.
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
        // Give back the room left unused (a slot per column on a closed surface with
        // Room::OneFan; about half of both arrays with Room::EveryPair).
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
        match counter().columns::<u32>(Room::EveryPair) {
            Err(Error::InvalidArgument { message, .. }) => {
                assert!(message.contains("32-bit"), "{message}")
            }
            other => panic!("expected InvalidArgument, got {other:?}"),
        }
        let fits = PairCounter {
            bound: vec![0, 3, 1],
        };
        let c = fits.columns::<u32>(Room::EveryPair).unwrap();
        assert_eq!(c.row_idx.len(), 6);
    }

    /// More pairs pushed than counted is a caller's bug: with `Room::EveryPair` too, the
    /// columns say so and `finish` refuses them rather than return a matrix missing a pair.
    #[test]
    #[should_panic(expected = "dropped a pair")]
    fn finish_refuses_columns_that_dropped_a_pair() {
        let mut counter = PairCounter::new(3);
        counter.count(0, 1);
        let mut columns = counter.columns::<usize>(Room::EveryPair).unwrap();
        columns.push(0, 1, 1.0);
        columns.push(0, 2, 1.0);
        assert!(columns.overflowed());
        columns.finish(1.0);
    }

    /// The triangles' sides as pairs, into columns with `room`: the matrix, or `None` when a
    /// column overflowed.
    fn assemble(n: usize, tris: &[[u32; 3]], room: Room) -> Option<SparseColMat<usize, f64>> {
        let sides = |t: &[u32; 3]| [0, 1, 2].map(|k| (t[(k + 1) % 3], t[(k + 2) % 3]));
        let mut counter = PairCounter::new(n);
        for (a, b) in tris.iter().flat_map(sides) {
            counter.count(a, b);
        }
        let mut columns = counter.columns::<usize>(room).unwrap();
        for (i, (a, b)) in tris.iter().flat_map(sides).enumerate() {
            // Weights whose sums show the order: 2^-i.
            columns.push(a, b, 0.5f64.powi(i as i32));
        }
        (!columns.overflowed()).then(|| columns.finish(1.0))
    }

    /// One fan per vertex (a closed octahedron, an open fan) fits `Room::OneFan` in half the
    /// room, with the same matrix as `Room::EveryPair`; two fans meeting at a vertex (two
    /// triangles sharing only vertex 0) overflow it, and fit `Room::EveryPair`.
    #[test]
    fn one_fan_room_holds_a_fan_and_reports_fans_meeting() {
        let octahedron = [
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        let open_fan = [[0, 1, 2], [0, 2, 3], [0, 3, 4]];
        for (n, tris) in [(6, &octahedron[..]), (5, &open_fan[..])] {
            let every = assemble(n, tris, Room::EveryPair).unwrap();
            let fan = assemble(n, tris, Room::OneFan).unwrap();
            assert_eq!(every.col_ptr(), fan.col_ptr());
            assert_eq!(every.row_idx(), fan.row_idx());
            let bits = |m: &SparseColMat<usize, f64>| {
                m.val().iter().map(|v| v.to_bits()).collect::<Vec<_>>()
            };
            assert_eq!(bits(&every), bits(&fan));
        }
        // Each octahedron vertex: 4 faces, 8 sides counted, 4 neighbours; the edge 0-2 sums
        // the weights of its two sides (2^-2, side 2 of face 0; 2^-14, side 2 of face 4).
        let l = assemble(6, &octahedron, Room::OneFan).unwrap();
        assert_eq!(l.col_ptr()[1], 5);
        let at = |i: usize, j: usize| {
            let (r, v) = (l.row_idx_of_col(j), l.val_of_col(j));
            r.zip(v).find(|&(r, _)| r == i).map(|(_, v)| *v)
        };
        assert_eq!(at(2, 0), Some(-(0.5f64.powi(2) + 0.5f64.powi(14))));
        let bowtie = [[0, 1, 2], [0, 3, 4]];
        assert!(assemble(5, &bowtie, Room::OneFan).is_none());
        let l = assemble(5, &bowtie, Room::EveryPair).unwrap();
        assert_eq!(l.col_ptr()[1], 5);
    }
}

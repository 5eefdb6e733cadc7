//! Deterministic parallel scatter of per-corner values into per-vertex sums.
//!
//! A plain `out[t[k]] += value` loop over faces is sequential; the usual parallel versions
//! (atomics, per-thread accumulators) change the summation order with the number of threads,
//! so results would differ in the last bits between machines. Here faces are processed in
//! blocks, pipelined: the pool computes the per-corner values of one block in parallel while
//! one thread adds the previous block's values, in face order. Every vertex therefore sums its
//! corners in face order, exactly as the sequential loop does, for any number of threads, and
//! the extra memory is two blocks of values. (The values are the costly part, a few atan2 and
//! divisions per face; the adds are about an eighth of the work at 1.5M triangles.)

use rayon::prelude::*;
use std::ops::AddAssign;

/// Faces per block: large enough to amortise a parallel step, small enough that the block's
/// values stay in cache. Two blocks of values are held at once (1.2 MB for the curvature job's
/// 144 bytes a face; at 2¹⁵ faces they were 9.4 MB, the two-thread job's peak).
const BLOCK: usize = 1 << 13;

/// How many faces ahead the sequential scatter prefetches its accumulators.
const AHEAD: usize = 16;

/// $out_v = \sum_{(f,k):\,t_f[k] = v} \mathrm{value}(f)[k]$, summed in face order.
///
/// `value(f)` returns the three corner values of face `f`; it is called once per face.
pub(crate) fn scatter_corners<T, F>(n_vertices: usize, triangles: &[[u32; 3]], value: F) -> Vec<T>
where
    T: Copy + Default + AddAssign + Send + Sync,
    F: Fn(usize) -> [T; 3] + Sync,
{
    let mut out = crate::slices::filled(n_vertices, T::default());
    scatter_corners_into(&mut out[..], triangles, value);
    out
}

/// Per-vertex accumulators that [`scatter_corners_into`] adds corner values into: one slice
/// (`[T]`, what [`scatter_corners`] returns), or several slices each taking a part of the
/// value, so that a caller's outputs are summed in place without a per-vertex struct to copy
/// them out of.
pub(crate) trait Accumulators<T>: Send {
    /// The number of vertices.
    fn len(&self) -> usize;
    /// Hint that vertex `v`'s accumulators are about to be added to.
    fn prefetch(&self, v: usize);
    /// Add `x` to vertex `v`'s accumulators.
    fn add(&mut self, v: usize, x: T);
}

impl<T: Copy + AddAssign + Send> Accumulators<T> for [T] {
    #[inline]
    fn len(&self) -> usize {
        <[T]>::len(self)
    }
    #[inline(always)]
    fn prefetch(&self, v: usize) {
        crate::memory::prefetch(&self[v..]);
    }
    #[inline(always)]
    fn add(&mut self, v: usize, x: T) {
        self[v] += x;
    }
}

/// As [`scatter_corners`], adding into `out` (which holds the starting values, usually zero):
/// every vertex sums its corners in face order, for any number of threads.
pub(crate) fn scatter_corners_into<T, F, A>(out: &mut A, triangles: &[[u32; 3]], value: F)
where
    T: Copy + Send + Sync,
    F: Fn(usize) -> [T; 3] + Sync,
    A: Accumulators<T> + ?Sized,
{
    let threads = rayon::current_num_threads().max(1);
    if threads == 1 || out.len() < 4096 {
        for (f, t) in triangles.iter().enumerate() {
            let v = value(f);
            add_corners(out, triangles, f, t, v);
        }
        return;
    }
    // Blocks of faces, pipelined: while the pool computes the values of block b, one thread
    // adds those of block b − 1 into `out` in face order, as the loop above does. (Splitting
    // the adds between threads by vertex range made every thread read every corner of the
    // block, and the adds took as long on two threads as on one.)
    let blocks: Vec<&[[u32; 3]]> = triangles.chunks(BLOCK).collect();
    let room = BLOCK.min(triangles.len());
    let (mut next, mut done): (Vec<[T; 3]>, Vec<[T; 3]>) =
        (Vec::with_capacity(room), Vec::with_capacity(room));
    for b in 0..=blocks.len() {
        rayon::join(
            || {
                if let Some(b) = b.checked_sub(1) {
                    for (i, (t, &v)) in blocks[b].iter().zip(&done).enumerate() {
                        add_corners(out, triangles, b * BLOCK + i, t, v);
                    }
                }
            },
            || {
                if let Some(tris) = blocks.get(b) {
                    tris.par_iter()
                        .enumerate()
                        .map(|(i, _)| value(b * BLOCK + i))
                        .collect_into_vec(&mut next);
                }
            },
        );
        std::mem::swap(&mut next, &mut done);
    }
}

/// `out[t[k]] += v[k]` for the corners of face `f` (= `t`), prefetching the accumulators of
/// the face AHEAD places on: they miss the cache on large meshes.
#[inline(always)]
fn add_corners<T: Copy, A: Accumulators<T> + ?Sized>(
    out: &mut A,
    triangles: &[[u32; 3]],
    f: usize,
    t: &[u32; 3],
    v: [T; 3],
) {
    if let Some(u) = triangles.get(f + AHEAD) {
        for &i in u {
            out.prefetch(i as usize);
        }
    }
    for k in 0..3 {
        out.add(t[k] as usize, v[k]);
    }
}

/// Faces (or other elements) per block of [`sum_blocked`].
pub(crate) const SUM_BLOCK: usize = 1 << 12;

/// $\sum_{i<n} \mathrm{value}(i)$ in parallel with a fixed summation order: blocks of a fixed
/// size are summed left to right, then the block sums left to right. Rayon's `sum` splits where
/// work stealing happens to split, so its rounding changes from run to run and with the number
/// of threads; this does not.
pub(crate) fn sum_blocked(n: usize, value: impl Fn(usize) -> f64 + Sync) -> f64 {
    // A slice of `()` holds no memory.
    sum_blocked_into(&mut vec![(); n], |i, _| value(i))
}

/// As [`sum_blocked`] (the same order, the same bits), with the values made `N` at a time:
/// `value(i, m)` returns those of `i..i + m`, `m` ≤ `N` (fewer only at the end), in its first
/// `m` lanes; the others are not read. For kernels that compute several values in vector lanes.
pub(crate) fn sum_blocked_lanes<const N: usize>(
    n: usize,
    value: impl Fn(usize, usize) -> [f64; N] + Sync,
) -> f64 {
    const { assert!(N > 0 && SUM_BLOCK % N == 0) };
    let blocks: Vec<f64> = (0..n.div_ceil(SUM_BLOCK))
        .into_par_iter()
        .map(|b| {
            let (start, end) = (b * SUM_BLOCK, ((b + 1) * SUM_BLOCK).min(n));
            (start..end)
                .step_by(N)
                .flat_map(|i| {
                    let m = N.min(end - i);
                    let v = value(i, m);
                    (0..m).map(move |k| v[k])
                })
                .sum()
        })
        .collect();
    blocks.iter().sum()
}

/// As [`sum_blocked`] over `i < out.len()` (the same order, the same bits), where
/// `value(i, &mut out[i])` may also write a per-element result: a pass that produces a vector
/// and a sum together.
pub(crate) fn sum_blocked_into<T: Send>(
    out: &mut [T],
    value: impl Fn(usize, &mut T) -> f64 + Sync,
) -> f64 {
    let blocks: Vec<f64> = out
        .par_chunks_mut(SUM_BLOCK)
        .enumerate()
        .map(|(b, chunk)| {
            chunk
                .iter_mut()
                .enumerate()
                .map(|(i, o)| value(b * SUM_BLOCK + i, o))
                .sum()
        })
        .collect();
    blocks.iter().sum()
}

//! Deterministic parallel scatter of per-corner values into per-vertex sums.
//!
//! A plain `out[t[k]] += value` loop over faces is sequential; the usual parallel versions
//! (atomics, per-thread accumulators) change the summation order with the number of threads,
//! so results would differ in the last bits between machines. Here faces are processed in
//! blocks: the block's per-corner values are computed in parallel, then each thread owns a
//! contiguous range of vertices and adds, in face order, the corners that land in its range.
//! Every vertex therefore sums its corners in face order, exactly as the sequential loop does,
//! for any number of threads, and the extra memory is one block of values.

use rayon::prelude::*;
use std::ops::AddAssign;

/// Faces per block: large enough to amortise the two parallel phases, small enough that the
/// block's values stay in cache.
const BLOCK: usize = 1 << 15;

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
    let mut out = crate::slices::prefaulted_filled(n_vertices, T::default());
    let threads = rayon::current_num_threads().max(1);
    if threads == 1 || n_vertices < 4096 {
        for (f, t) in triangles.iter().enumerate() {
            // The accumulators of a face AHEAD places on: they miss the cache on large meshes.
            if let Some(u) = triangles.get(f + AHEAD) {
                for &i in u {
                    crate::slices::prefetch(&out[i as usize..]);
                }
            }
            let v = value(f);
            for k in 0..3 {
                out[t[k] as usize] += v[k];
            }
        }
        return out;
    }
    let range = n_vertices.div_ceil(threads);
    let mut buf: Vec<[T; 3]> = Vec::with_capacity(BLOCK.min(triangles.len()));
    for (b, tris) in triangles.chunks(BLOCK).enumerate() {
        let base = b * BLOCK;
        buf.clear();
        tris.par_iter()
            .enumerate()
            .map(|(i, _)| value(base + i))
            .collect_into_vec(&mut buf);
        out.par_chunks_mut(range).enumerate().for_each(|(c, part)| {
            let lo = (c * range) as u32;
            let n = part.len() as u32;
            for (t, v) in tris.iter().zip(&buf) {
                for k in 0..3 {
                    // Wrapping subtraction: one comparison tests lo <= t[k] < lo + n.
                    let i = t[k].wrapping_sub(lo);
                    if i < n {
                        part[i as usize] += v[k];
                    }
                }
            }
        });
    }
    out
}

/// Faces (or other elements) per block of [`sum_blocked`].
const SUM_BLOCK: usize = 1 << 12;

/// $\sum_{i<n} \mathrm{value}(i)$ in parallel with a fixed summation order: blocks of a fixed
/// size are summed left to right, then the block sums left to right. Rayon's `sum` splits where
/// work stealing happens to split, so its rounding changes from run to run and with the number
/// of threads; this does not.
pub(crate) fn sum_blocked(n: usize, value: impl Fn(usize) -> f64 + Sync) -> f64 {
    let blocks: Vec<f64> = (0..n.div_ceil(SUM_BLOCK))
        .into_par_iter()
        .map(|b| {
            (b * SUM_BLOCK..((b + 1) * SUM_BLOCK).min(n))
                .map(&value)
                .sum()
        })
        .collect();
    blocks.iter().sum()
}

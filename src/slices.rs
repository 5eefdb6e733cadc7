//! Small slice helpers shared by the parallel passes (crate-private).

use rayon::prelude::*;

/// Split `data` into consecutive mutable pieces of the given lengths (which must not sum to
/// more than `data.len()`), so that parallel workers can each own one piece.
pub(crate) fn split_lengths<T>(
    mut data: &mut [T],
    lens: impl Iterator<Item = usize>,
) -> Vec<&mut [T]> {
    let mut out = Vec::new();
    for n in lens {
        let (a, b) = data.split_at_mut(n);
        out.push(a);
        data = b;
    }
    out
}

/// The concatenation of `parts`, copied in parallel straight into the result (each element
/// written once, no zero fill), in order.
pub(crate) fn concat_parallel<T: Copy + Send + Sync>(parts: &[&[T]]) -> Vec<T> {
    let mut starts = Vec::with_capacity(parts.len() + 1);
    let mut n = 0usize;
    for p in parts {
        starts.push(n);
        n += p.len();
    }
    starts.push(n);
    let mut out = Vec::with_capacity(n);
    // Each rayon job keeps the part it is in, so the binary search runs once per job and part.
    (0..n)
        .into_par_iter()
        .with_min_len(1 << 14)
        .map_init(
            || 0usize,
            |k, i| {
                if !(starts[*k] <= i && i < starts[*k + 1]) {
                    *k = starts.partition_point(|&s| s <= i) - 1;
                }
                parts[*k][i - starts[*k]]
            },
        )
        .collect_into_vec(&mut out);
    out
}

/// A hint to fetch the cache line of `x[0]` into every cache level (no effect on other targets
/// or for an empty slice).
#[inline(always)]
pub(crate) fn prefetch<T>(x: &[T]) {
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
    #[cfg(target_arch = "x86_64")]
    if let Some(r) = x.first() {
        // SAFETY: a prefetch has no architectural effect, and SSE is part of x86_64.
        #[allow(unused_unsafe)]
        unsafe {
            std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(
                (r as *const T).cast(),
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn concat_parallel_is_concat() {
        let a: Vec<u32> = (0..50_000).collect();
        let b: Vec<u32> = vec![];
        let c: Vec<u32> = (7..40_007).collect();
        let d: Vec<u32> = vec![3];
        let parts = [&a[..], &b[..], &c[..], &d[..], &b[..]];
        assert_eq!(concat_parallel(&parts), parts.concat());
        assert!(concat_parallel::<u32>(&[]).is_empty());
    }
}

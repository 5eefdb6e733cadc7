//! Slice helpers of the parallel passes, and the crate's one memory policy: large buffers are
//! mapped ahead of their first write. [`prefaulted_collect`] is public for callers that fill
//! large buffers for the crate (the Python package's input conversion); the rest is
//! crate-private.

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
    match try_concat_parallel(parts) {
        Ok(v) => v,
        Err(_) => {
            let n: usize = parts.iter().map(|p| p.len()).sum();
            match std::alloc::Layout::array::<T>(n) {
                Ok(layout) => std::alloc::handle_alloc_error(layout),
                Err(_) => panic!("capacity overflow"),
            }
        }
    }
}

/// [`concat_parallel`], or the error of reserving the result's memory (for sizes that come
/// from an input file).
pub(crate) fn try_concat_parallel<T: Copy + Send + Sync>(
    parts: &[&[T]],
) -> Result<Vec<T>, std::collections::TryReserveError> {
    /// Elements per copied piece: parts are cut into pieces so that one large part does not
    /// hold up the others' threads.
    const PIECE: usize = 1 << 16;
    let n = parts.iter().map(|p| p.len()).sum();
    let mut out = Vec::new();
    out.try_reserve_exact(n)?;
    prefault(&mut out.spare_capacity_mut()[..n]);
    let pieces = || parts.iter().flat_map(|p| p.chunks(PIECE));
    let dst = split_lengths(&mut out.spare_capacity_mut()[..n], pieces().map(<[T]>::len));
    let src: Vec<&[T]> = pieces().collect();
    dst.into_par_iter().zip(src).for_each(|(d, s)| {
        for (d, &x) in d.iter_mut().zip(s) {
            d.write(x);
        }
    });
    // SAFETY: the pieces tile the first n slots, and each was written just above.
    unsafe { out.set_len(n) };
    Ok(out)
}

/// A hint to fetch the cache line of `x[0]` into all cache levels (no effect on other
/// targets, or when `x` is empty). For loops bound by the latency of gathers whose
/// addresses are known a few iterations ahead.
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

/// Prefaulting pays from this many bytes on.
const PREFAULT_FROM: usize = 4 << 20;

/// Map the pages of `x` for writing now, a run of pages per system call, in parallel (Linux
/// `madvise(MADV_POPULATE_WRITE)`, 5.14 and later). A hint: no effect elsewhere, on older
/// kernels, or below 4 MiB, and pages already mapped (as in a block the allocator hands out
/// again) are left alone. The contents are not changed.
///
/// Why: fresh memory is otherwise mapped one 4 KiB page per fault as it is first written. At
/// 1.5M triangles those faults were a quarter of L's assembly and a sixth of the curvature job
/// on this machine, and populating the same pages took about a quarter less time, in a
/// repeated loop and in a cold single run alike. (Huge pages were faster in a loop but up to
/// twice as slow in a cold run here, so they are not asked for.)
pub(crate) fn prefault<T>(x: &mut [T]) {
    let bytes = std::mem::size_of_val(x);
    if bytes < PREFAULT_FROM {
        return;
    }
    #[cfg(target_os = "linux")]
    {
        // Whole pages only: the advice rounds its start down, which could reach memory that
        // is not `x`'s (harmless for this advice, but not ours to touch).
        const PAGE: usize = 4096;
        let start = (x.as_mut_ptr() as usize).next_multiple_of(PAGE);
        let end = (x.as_mut_ptr() as usize + bytes) / PAGE * PAGE;
        if end <= start {
            return;
        }
        // Memory the allocator hands out again is mapped already, often only in part, and
        // populating mapped pages costs about a fifth of faulting them in (230 ns against
        // 1.05 µs per page here), while asking which pages are mapped costs 4 ns a page: so
        // populate only the runs of pages not yet mapped.
        let pages = (end - start) / PAGE;
        let mut mapped = vec![0u8; pages];
        // SAFETY: [start, end) lies inside `x`, and `mapped` has one byte per page of it.
        if unsafe { libc::mincore(start as *mut libc::c_void, end - start, mapped.as_mut_ptr()) }
            != 0
        {
            return;
        }
        // Runs of unmapped pages, cut into pieces of at most PIECE pages.
        const PIECE: usize = 1024;
        let mut pieces = Vec::new();
        let mut p = 0;
        while p < pages {
            if mapped[p] & 1 == 1 {
                p += 1;
                continue;
            }
            let run = p;
            while p < pages && mapped[p] & 1 == 0 && p - run < PIECE {
                p += 1;
            }
            pieces.push((run, p));
        }
        // In parallel: the threads map their pieces' pages at the same time.
        pieces.into_par_iter().for_each(|(a, b)| {
            // SAFETY: pages a..b of [start, end) lie inside `x`, memory this process owns and
            // may write; populating them maps them and leaves every byte as it was.
            unsafe {
                libc::madvise(
                    (start + a * PAGE) as *mut libc::c_void,
                    (b - a) * PAGE,
                    libc::MADV_POPULATE_WRITE,
                );
            }
        });
    }
}

/// `Vec::with_capacity(n)`, its room already mapped ([`prefault`]).
pub(crate) fn prefaulted_with_capacity<T>(n: usize) -> Vec<T> {
    let mut v = Vec::with_capacity(n);
    prefault(&mut v.spare_capacity_mut()[..n]);
    v
}

/// `vec![x; n]` on prefaulted memory.
pub(crate) fn prefaulted_filled<T: Copy + Send + Sync>(n: usize, x: T) -> Vec<T> {
    let mut v = prefaulted_with_capacity(n);
    v.spare_capacity_mut()[..n]
        .par_chunks_mut(1 << 16)
        .for_each(|c| c.fill(std::mem::MaybeUninit::new(x)));
    // SAFETY: the first n slots were written just above.
    unsafe { v.set_len(n) };
    v
}

/// `it.collect()` into memory mapped ahead: from 4 MiB on, on Linux 5.14 and later, the
/// pages are populated for writing (`madvise(MADV_POPULATE_WRITE)`, a run of pages per call, in
/// parallel), which costs about a fifth of faulting them in one by one on first write;
/// elsewhere it is a plain `collect`.
pub fn prefaulted_collect<T: Send>(it: impl IndexedParallelIterator<Item = T>) -> Vec<T> {
    let mut v = prefaulted_with_capacity(it.len());
    it.collect_into_vec(&mut v);
    v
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

    #[test]
    fn prefaulted_vectors_are_the_plain_ones() {
        // Below and above the size from which memory is prefaulted.
        for n in [0, 10, PREFAULT_FROM / 8 + 12_345] {
            assert_eq!(prefaulted_filled(n, 2.5f64), vec![2.5; n]);
            let v = prefaulted_with_capacity::<u64>(n);
            assert!(v.is_empty() && v.capacity() >= n);
            let c = prefaulted_collect((0..n).into_par_iter().map(|i| i as u64 * 3));
            assert_eq!(c, (0..n as u64).map(|i| i * 3).collect::<Vec<_>>());
            // Prefaulting leaves the contents alone.
            let mut w: Vec<u64> = (0..n as u64).collect();
            prefault(&mut w);
            assert!(w.iter().enumerate().all(|(i, &x)| x == i as u64));
        }
    }
}

//! The crate's one memory policy: large allocations on transparent huge pages, and the cache
//! hint (`prefetch`, crate-private) of the loops that gather at random.
//!
//! [`HugePageAlloc`] is the system allocator with one hint added: every allocation of at
//! least [`HUGE_PAGES_FROM`] bytes is advised for transparent huge pages (Linux
//! `madvise(MADV_HUGEPAGE)`), so that the kernel maps it 2 MiB at a time instead of one 4 KiB
//! page per first write. The `hodge` binary and the Python extension install it as their
//! global allocator; a program using the crate may do the same:
//!
//! ```
//! #[global_allocator]
//! static ALLOC: hodge::memory::HugePageAlloc = hodge::memory::HugePageAlloc;
//! ```
//!
//! Nothing else changes: the memory, its alignment and its contents are the system
//! allocator's, and the advice is dropped silently where it does not apply (other systems,
//! kernels without transparent huge pages, `enabled` set to `never`). Memory the system
//! allocator hands out again keeps the pages it has.
//!
//! Why: a job's large buffers are mostly fresh from the kernel, and mapping them one 4 KiB
//! page per fault was a large part of a whole process; the measurements, and the alternatives
//! tried (populating ahead, mimalloc, keeping glibc's heap), are in BENCHMARKS.md's
//! whole-process section.

use std::alloc::{GlobalAlloc, Layout, System};

/// Allocations from this many bytes on are advised for huge pages (two huge pages: a
/// smaller block could not hold an aligned one whole wherever it starts).
pub const HUGE_PAGES_FROM: usize = 4 << 20;

/// The system allocator, with large allocations advised for transparent huge pages (see the
/// [module documentation](self)).
#[derive(Debug, Clone, Copy, Default)]
pub struct HugePageAlloc;

/// Advise the pages of `[p, p + size)` for huge pages, if the block is large enough.
#[inline]
fn advise(p: *mut u8, size: usize) {
    if p.is_null() || size < HUGE_PAGES_FROM {
        return;
    }
    #[cfg(target_os = "linux")]
    {
        // The advice takes whole pages: from the page holding the block's start to the end
        // of the page holding its last byte. Pages the block shares with its neighbours (the
        // allocator's own header) get the same advice, which changes no byte of them.
        const PAGE: usize = 4096;
        let start = p as usize & !(PAGE - 1);
        let end = (p as usize + size).next_multiple_of(PAGE);
        // SAFETY: the range covers mapped memory of this process (the block just allocated,
        // and the rest of its first and last pages); MADV_HUGEPAGE changes how the kernel backs
        // it, never its contents. A failure (no THP support) leaves everything as it was.
        unsafe {
            libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
        }
    }
}

// SAFETY: every method forwards to `System` with the caller's layout and returns its pointer
// unchanged; `advise` only changes how the kernel backs the pages.
unsafe impl GlobalAlloc for HugePageAlloc {
    #[inline]
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `alloc` is `System.alloc`'s.
        let p = unsafe { System.alloc(layout) };
        advise(p, layout.size());
        p
    }

    #[inline]
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as `alloc`.
        let p = unsafe { System.alloc_zeroed(layout) };
        advise(p, layout.size());
        p
    }

    #[inline]
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        // SAFETY: `p` came from `System` with this layout (every method here returns System's).
        unsafe { System.dealloc(p, layout) }
    }

    #[inline]
    unsafe fn realloc(&self, p: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: as `dealloc`; the caller's contract for `realloc` is `System.realloc`'s.
        let q = unsafe { System.realloc(p, layout, new_size) };
        advise(q, new_size);
        q
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_keep_their_contents() {
        let a = HugePageAlloc;
        for size in [
            8,
            4096,
            HUGE_PAGES_FROM - 1,
            HUGE_PAGES_FROM,
            3 * HUGE_PAGES_FROM + 5,
        ] {
            for align in [8, 64, 4096] {
                let layout = Layout::from_size_align(size, align).unwrap();
                // SAFETY: a non-zero size; every block is freed with the layout it was made with.
                unsafe {
                    let z = a.alloc_zeroed(layout);
                    assert!(!z.is_null() && z as usize % align == 0);
                    assert!(std::slice::from_raw_parts(z, size).iter().all(|&b| b == 0));
                    a.dealloc(z, layout);

                    let p = a.alloc(layout);
                    assert!(!p.is_null() && p as usize % align == 0);
                    for i in (0..size).step_by(997) {
                        *p.add(i) = (i % 251) as u8;
                    }
                    // Grow across the threshold and shrink back: the contents move with it.
                    let big = a.realloc(p, layout, size + HUGE_PAGES_FROM);
                    assert!(!big.is_null());
                    for i in (0..size).step_by(997) {
                        assert_eq!(*big.add(i), (i % 251) as u8);
                    }
                    let grown = Layout::from_size_align(size + HUGE_PAGES_FROM, align).unwrap();
                    let small = a.realloc(big, grown, size);
                    for i in (0..size).step_by(997) {
                        assert_eq!(*small.add(i), (i % 251) as u8);
                    }
                    a.dealloc(small, layout);
                }
            }
        }
    }

    /// Where the kernel offers transparent huge pages on request, a large block's mapping
    /// carries the advice (`hg` in its `VmFlags`).
    #[cfg(target_os = "linux")]
    #[test]
    fn large_blocks_are_advised_for_huge_pages() {
        let thp = std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled");
        if !thp.is_ok_and(|s| s.contains("[always]") || s.contains("[madvise]")) {
            return; // No huge pages to ask for on this kernel.
        }
        let a = HugePageAlloc;
        let layout = Layout::from_size_align(16 << 20, 8).unwrap();
        // SAFETY: freed below with the same layout.
        let p = unsafe { a.alloc(layout) };
        assert!(!p.is_null());
        let at = p as usize + (8 << 20);
        let smaps = std::fs::read_to_string("/proc/self/smaps").unwrap();
        // The VmFlags line of the mapping whose address range holds the block's middle.
        let mut inside = false;
        let mut flags = None;
        for line in smaps.lines() {
            if let Some((range, _)) = line.split_once(' ')
                && let Some((lo, hi)) = range.split_once('-')
                && let (Ok(lo), Ok(hi)) =
                    (usize::from_str_radix(lo, 16), usize::from_str_radix(hi, 16))
            {
                inside = lo <= at && at < hi;
            } else if inside && line.starts_with("VmFlags:") {
                flags = Some(line.to_string());
            }
        }
        // SAFETY: allocated above with this layout.
        unsafe { a.dealloc(p, layout) };
        let flags = flags.expect("the block's mapping is in /proc/self/smaps");
        assert!(
            flags.split_whitespace().any(|f| f == "hg"),
            "no huge-page advice on the block's mapping: {flags}"
        );
    }
}

//! Slice helpers of the parallel passes. How large buffers are backed, and the cache hints of
//! the gathering loops, are [`crate::memory`]'s (the crate's one memory policy).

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

/// `vec![x; n]`, filled in parallel.
pub(crate) fn filled<T: Copy + Send + Sync>(n: usize, x: T) -> Vec<T> {
    let mut v = Vec::with_capacity(n);
    v.spare_capacity_mut()[..n]
        .par_chunks_mut(1 << 16)
        .for_each(|c| c.fill(std::mem::MaybeUninit::new(x)));
    // SAFETY: the first n slots were written just above.
    unsafe { v.set_len(n) };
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
    fn filled_is_vec_repeat() {
        for n in [0, 10, 1 << 16, 3 * (1 << 16) + 12_345] {
            assert_eq!(filled(n, 2.5f64), vec![2.5; n]);
            assert_eq!(filled(n, [1u32, 7]), vec![[1u32, 7]; n]);
        }
    }
}

//! Small slice helpers shared by the parallel passes (crate-private).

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

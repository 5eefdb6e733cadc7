//! The chunked byte writer of the binary formats (NPY little-endian, PETSc big-endian).

use std::io::Write;

/// Elements converted per chunk: 128 Ki elements (1 MiB of float64), so that each chunk is at
/// least as large as the writer's buffer and goes straight through it.
const CHUNK: usize = 1 << 17;

/// Stream `values`, each encoded as `N` bytes by `encode` (`f64::to_le_bytes`,
/// `i32::to_be_bytes`, ...), a chunk at a time through one reused buffer.
pub(crate) fn write_chunked<W: Write, T, const N: usize>(
    w: &mut W,
    values: impl IntoIterator<Item = T>,
    encode: impl Fn(T) -> [u8; N],
) -> std::io::Result<()> {
    let mut buf = vec![0u8; CHUNK * N];
    let mut values = values.into_iter();
    loop {
        let mut n = 0;
        for (o, v) in buf.chunks_exact_mut(N).zip(&mut values) {
            o.copy_from_slice(&encode(v));
            n += 1;
        }
        if n > 0 {
            w.write_all(&buf[..n * N])?;
        }
        if n < CHUNK {
            return Ok(());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_once_in_order_across_chunks() {
        for n in [0, 1, CHUNK - 1, CHUNK, CHUNK + 1, 2 * CHUNK + 5] {
            let mut out = Vec::new();
            write_chunked(&mut out, 0..n as u32, u32::to_be_bytes).unwrap();
            assert_eq!(out.len(), 4 * n);
            let back: Vec<u32> = out
                .chunks_exact(4)
                .map(|b| u32::from_be_bytes(b.try_into().unwrap()))
                .collect();
            assert!(back.iter().copied().eq(0..n as u32));
        }
    }
}

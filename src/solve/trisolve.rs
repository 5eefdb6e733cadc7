//! The two triangular solves $LL^\top x = b$ of a supernodal Cholesky factor, written out for
//! one right-hand side (the heat method's per-source solves). With several right-hand sides
//! (a flow's three coordinates) faer's blocked calls are faster, and
//! [`SpdCholesky::solve_in_place`](super::SpdCholesky::solve_in_place) uses those.
//!
//! faer's `SupernodalLltRef::solve_in_place_with_conj` calls its general dense triangular
//! solve and matrix product once per supernode; a factor of a mesh Laplacian has many small
//! supernodes, so with one right-hand side the
//! dispatch of those calls weighs as much as the arithmetic: at 375k triangles (13M factor
//! values, one thread, perf samples on a loaded 2-core machine) one solve took about 48 ms
//! with faer's and about 24 ms with this one. Here each
//! supernode is one pass over its columns: forward, an `axpy` of every column into the
//! supernode's own rows and into a dense buffer of its off-diagonal rows, scattered once at the
//! end; backward, the off-diagonal rows gathered once and a dot product per column. The result
//! equals faer's to rounding (`tests` below: three meshes, one and three right-hand sides);
//! the summation order is fixed, so it does not depend on the thread count.

use faer::sparse::linalg::cholesky::supernodal::SymbolicSupernodalCholesky;

/// $\sum_i a_i b_i$ with four partial sums (so that it vectorises), in a fixed order.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    debug_assert_eq!(a.len(), b.len());
    let (a4, ar) = a.split_at(a.len() / 4 * 4);
    let (b4, br) = b.split_at(a4.len());
    let mut s = [0.0f64; 4];
    for (x, y) in a4.chunks_exact(4).zip(b4.chunks_exact(4)) {
        for k in 0..4 {
            s[k] += x[k] * y[k];
        }
    }
    let mut t = (s[0] + s[2]) + (s[1] + s[3]);
    for (x, y) in ar.iter().zip(br) {
        t += x * y;
    }
    t
}

/// $y \mathrel{-}= a\,x$ elementwise.
#[inline(always)]
fn axpy_sub(y: &mut [f64], a: &[f64], x: f64) {
    for (y, a) in y.iter_mut().zip(a) {
        *y -= a * x;
    }
}

/// Solve $LL^\top x = b$ in place for each column of `x` (column-major, `n` rows per column,
/// already in the factor's permuted order), with $L$ the supernodal factor `values` of
/// `symbolic` (faer's layout: supernode `s` is a column-major block of `w + p` rows and `w`
/// columns, its diagonal block on top, then the `p` rows of its pattern).
pub(crate) fn solve_llt_in_place(
    symbolic: &SymbolicSupernodalCholesky<u32>,
    values: &[f64],
    x: &mut [f64],
    n: usize,
) {
    assert_eq!(values.len(), symbolic.len_val(), "factor length");
    assert_eq!(symbolic.nrows(), n, "factor dimension");
    assert_eq!(x.len() % n.max(1), 0, "right-hand side length");
    let ns = symbolic.n_supernodes();
    let begin = symbolic.supernode_begin();
    let end = symbolic.supernode_end();
    let rp = symbolic.col_ptr_for_row_idx();
    let vp = symbolic.col_ptr_for_val();
    let rows = symbolic.row_idx();
    let max_p = (0..ns)
        .map(|s| (rp[s + 1] - rp[s]) as usize)
        .max()
        .unwrap_or(0);
    let mut tmp = vec![0.0f64; max_p];
    let block = |s: usize| {
        let (st, w) = (begin[s] as usize, (end[s] - begin[s]) as usize);
        let pattern = &rows[rp[s] as usize..rp[s + 1] as usize];
        let val = &values[vp[s] as usize..vp[s + 1] as usize];
        (st, w, pattern, val)
    };
    for xs in x.chunks_exact_mut(n.max(1)) {
        // Forward: L y = b.
        for s in 0..ns {
            let (st, w, pattern, val) = block(s);
            let p = pattern.len();
            let nr = w + p;
            let tmp = &mut tmp[..p];
            tmp.fill(0.0);
            let xt = &mut xs[st..st + w];
            for j in 0..w {
                let col = &val[j * nr..(j + 1) * nr];
                let xj = xt[j] / col[j];
                xt[j] = xj;
                axpy_sub(&mut xt[j + 1..], &col[j + 1..w], xj);
                axpy_sub(tmp, &col[w..], xj);
            }
            for (&i, &t) in pattern.iter().zip(tmp.iter()) {
                xs[i as usize] += t;
            }
        }
        // Backward: Lᵀ x = y.
        for s in (0..ns).rev() {
            let (st, w, pattern, val) = block(s);
            let p = pattern.len();
            let nr = w + p;
            let tmp = &mut tmp[..p];
            for (t, &i) in tmp.iter_mut().zip(pattern) {
                *t = xs[i as usize];
            }
            let xt = &mut xs[st..st + w];
            for j in (0..w).rev() {
                let col = &val[j * nr..(j + 1) * nr];
                let sum = dot(&col[j + 1..w], &xt[j + 1..]) + dot(&col[w..], tmp);
                xt[j] = (xt[j] - sum) / col[j];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::mesh::builtin::Builtin;
    use crate::solve::{CholeskyOptions, FactorKind, SpdCholesky};
    use crate::surface::Surface;
    use faer::Mat;

    /// On the screened Laplacians of several meshes (supernodal forced), the written-out solve
    /// equals faer's to rounding and solves the system; with three right-hand sides both
    /// calls take faer's path, and the result still solves the system.
    #[test]
    fn equals_faers_supernodal_solve() {
        for mesh in [
            Builtin::Icosphere { level: 4 }.mesh(),
            Builtin::Torus { n: 40, m: 20 }.mesh(),
            Builtin::Grid { n: 30 }.mesh(),
        ] {
            let s = Surface::new(mesh, crate::geometry::DegeneratePolicy::Error).unwrap();
            let sp = s
                .screened_poisson(1e-3, crate::operators::MassKind::Barycentric)
                .unwrap();
            let a = sp.matrix();
            let opts = CholeskyOptions {
                kind: FactorKind::Supernodal,
                threads: 1,
                ..Default::default()
            };
            let c = SpdCholesky::new(a, opts).unwrap();
            let n = a.nrows();
            for k in [1usize, 3] {
                let b = Mat::from_fn(n, k, |i, j| ((i * 7 + j * 13) % 17) as f64 - 8.0);
                let mine = c.solve_with(b.as_ref(), false);
                let faers = c.solve_with(b.as_ref(), true);
                let scale = faers.norm_max();
                assert!(scale > 0.0);
                let diff = (&mine - &faers).norm_max();
                assert!(
                    diff <= 1e-12 * scale,
                    "differs from faer's by {diff:e} of {scale:e}"
                );
                // And it solves A x = b.
                let r = a * &mine - &b;
                assert!(
                    r.norm_max() <= 1e-10 * b.norm_max(),
                    "residual {:e}",
                    r.norm_max()
                );
            }
        }
    }
}

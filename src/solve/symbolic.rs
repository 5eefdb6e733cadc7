//! The symbolic steps of a sparse Cholesky factorisation after the ordering: the permuted
//! triangles of $PAP^\top$, the elimination tree and the column counts of the factor.
//!
//! faer's `factorize_symbolic_cholesky` computes the column counts by walking, for every row
//! $k$, the row subtree of $L$ up the elimination tree, which costs $O(\operatorname{nnz}(L))$
//! (44M steps for the MCF matrix of a 750k-vertex mesh: 88 ms on one thread, against 248 ms
//! for the whole nested-dissection ordering). The column counts here come from the skeleton
//! of the row subtrees (Gilbert, Ng & Peyton, "An efficient algorithm to compute row and
//! column counts for sparse Cholesky factorization", SIAM J. Matrix Anal. Appl. 15, 1994;
//! the formulation of Davis, *Direct Methods for Sparse Linear Systems*, SIAM 2006, §4.5), in
//! $O(\operatorname{nnz}(A)\,\alpha(n))$; the elimination tree is Liu's algorithm with path
//! compression. faer's supernodal and simplicial symbolic routines then take the tree and the
//! counts; the tests below check both against faer's own computation, and
//! `cholesky::tests` the whole 32-bit analysis against faer's 64-bit one.
//!
//! The permutation also records, for each entry of the permuted triangle the numeric
//! factorisation reads, which stored entry of $A$ it comes from, so that each numeric
//! factorisation gathers values instead of permuting the matrix again.
//!
//! Everything here is 32-bit (as is the faer analysis built on it), which halves the memory
//! traffic of these memory-bound passes: faer's own analysis after the same ordering took 190
//! instead of 235 ms with `u32` indices at 750k vertices. The caller checks that the
//! dimension and the number of stored entries fit ([`fits`]).

use faer::sparse::SymbolicSparseColMatRef;

/// No parent (a root of the elimination tree), no entry.
pub(crate) const NONE: u32 = u32::MAX;

/// Whether a matrix of dimension `n` with `nnz` stored entries can be analysed with the 32-bit
/// indices of this module (faer's `u32` index type needs its signed counterpart to hold every
/// offset, and [`NONE`] must stay free).
pub(crate) fn fits(n: usize, nnz: usize) -> bool {
    n.max(nnz) <= i32::MAX as usize
}

/// One triangle of $PAP^\top$ in compressed columns (rows unsorted within a column, unless
/// made by [`transpose`]), with the index into $A$'s stored values of every entry.
#[derive(Debug, Clone)]
pub(crate) struct Triangle {
    /// Column offsets (length n + 1).
    pub col_ptr: Vec<u32>,
    /// Row of each entry.
    pub row_idx: Vec<u32>,
    /// Position in $A$'s value array of each entry (empty when not asked for).
    pub src: Vec<u32>,
}

/// The lower triangle (diagonal included) of $B = PAP^\top$ for the permutation with inverse
/// `inv` (`inv[i]` is the new index of original index `i`), read from the lower triangle of
/// `a` only (entries $a_{ij}$, $i \ge j$), as faer's symmetric routines read it. `a` must
/// [`fits`].
pub(crate) fn permuted_lower(a: SymbolicSparseColMatRef<'_, usize>, inv: &[u32]) -> Triangle {
    let n = a.ncols();
    debug_assert_eq!(inv.len(), n);
    debug_assert!(fits(n, a.row_idx().len()));
    // Entry a_ij (i ≥ j) becomes b_rc with r = inv[i], c = inv[j], stored in column min(r, c).
    let mut col_ptr = vec![0u32; n + 1];
    for j in 0..n {
        let c = inv[j];
        for &i in a.row_idx_of_col_raw(j) {
            if i >= j {
                col_ptr[inv[i].min(c) as usize + 1] += 1;
            }
        }
    }
    for k in 0..n {
        col_ptr[k + 1] += col_ptr[k];
    }
    let nnz = col_ptr[n] as usize;
    let mut row = vec![0u32; nnz];
    let mut src = vec![0u32; nnz];
    let mut next = col_ptr[..n].to_vec();
    let row_idx = a.row_idx();
    for j in 0..n {
        let c = inv[j];
        let range = a.col_range(j);
        for (q, &i) in range.clone().zip(&row_idx[range]) {
            if i >= j {
                let r = inv[i];
                let (lo, hi) = if r < c { (r, c) } else { (c, r) };
                let p = next[lo as usize];
                next[lo as usize] = p + 1;
                row[p as usize] = hi;
                src[p as usize] = q as u32;
            }
        }
    }
    Triangle {
        col_ptr,
        row_idx: row,
        src,
    }
}

/// The transpose of a triangle (the upper triangle of $B$ from its lower one, or back), rows
/// sorted in every column; `src` follows its entries when `with_src`, else it is left empty.
pub(crate) fn transpose(t: &Triangle, with_src: bool) -> Triangle {
    let n = t.col_ptr.len() - 1;
    let nnz = t.row_idx.len();
    let mut col_ptr = vec![0u32; n + 1];
    for &r in &t.row_idx {
        col_ptr[r as usize + 1] += 1;
    }
    for k in 0..n {
        col_ptr[k + 1] += col_ptr[k];
    }
    let mut next = col_ptr[..n].to_vec();
    let mut row = vec![0u32; nnz];
    let mut src = if with_src {
        vec![0u32; nnz]
    } else {
        Vec::new()
    };
    for c in 0..n {
        for p in t.col_ptr[c] as usize..t.col_ptr[c + 1] as usize {
            let r = t.row_idx[p] as usize;
            let d = next[r] as usize;
            next[r] += 1;
            row[d] = c as u32;
            if with_src {
                src[d] = t.src[p];
            }
        }
    }
    Triangle {
        col_ptr,
        row_idx: row,
        src,
    }
}

/// The elimination tree of $B$ from its upper triangle (`col_ptr`, `row_idx`: column $k$ holds
/// the rows $i \le k$ of its entries): `parent[j]` is the smallest $k > j$ with $\ell_{kj} \ne
/// 0$, or [`NONE`] at a root. Liu's algorithm: for each entry $b_{ik}$, $i < k$, climb from $i$
/// to the root of its current subtree, compressing the path to $k$.
pub(crate) fn elimination_tree(col_ptr: &[u32], row_idx: &[u32]) -> Vec<u32> {
    let n = col_ptr.len() - 1;
    let mut parent = vec![NONE; n];
    let mut ancestor = vec![NONE; n];
    for k in 0..n {
        let k32 = k as u32;
        for &i0 in &row_idx[col_ptr[k] as usize..col_ptr[k + 1] as usize] {
            let mut i = i0;
            // NONE is larger than every k, so it also ends the climb.
            while i < k32 {
                let next = ancestor[i as usize];
                ancestor[i as usize] = k32;
                if next == NONE {
                    parent[i as usize] = k32;
                }
                i = next;
            }
        }
    }
    parent
}

/// A postorder of the forest `parent` (every node after its descendants, each subtree
/// contiguous): children visited in increasing order, roots in increasing order.
pub(crate) fn postorder(parent: &[u32]) -> Vec<u32> {
    let n = parent.len();
    // Children lists, threaded so that each list runs in increasing order.
    let mut head = vec![NONE; n];
    let mut next = vec![NONE; n];
    for j in (0..n).rev() {
        let p = parent[j];
        if p != NONE {
            next[j] = head[p as usize];
            head[p as usize] = j as u32;
        }
    }
    let mut post = Vec::with_capacity(n);
    let mut stack = Vec::new();
    for root in (0..n).filter(|&j| parent[j] == NONE) {
        stack.push(root as u32);
        while let Some(&j) = stack.last() {
            let child = head[j as usize];
            if child == NONE {
                stack.pop();
                post.push(j);
            } else {
                head[j as usize] = next[child as usize];
                stack.push(child);
            }
        }
    }
    post
}

/// The number of entries of each column of the Cholesky factor $L$ of $B$ (diagonal included),
/// from $B$'s lower triangle (column $j$ holds the rows $i \ge j$), its elimination tree and a
/// postorder of that tree.
///
/// Column $j$ of $L$ has an entry in every row $i$ whose row subtree $T_i$ (the subtree of the
/// elimination tree spanned by $i$ and the $k < i$ with $b_{ik} \ne 0$) contains $j$. Every
/// node gets $\delta_j$: +1 for each row subtree of which it is a leaf (an etree leaf counts for
/// its own $T_j$), −1 for each row subtree in which it is the least common ancestor of two
/// consecutive leaves, and −1 for each child (whose row subtree ends there); the count of $j$ is
/// the sum of $\delta$ over $j$'s subtree (Gilbert–Ng–Peyton). The leaves of $T_i$ are the $j$
/// with $b_{ij} \ne 0$ none of whose descendants came earlier in postorder; the least common
/// ancestors come from a disjoint-set forest with path compression.
pub(crate) fn column_counts(
    col_ptr: &[u32],
    row_idx: &[u32],
    parent: &[u32],
    post: &[u32],
) -> Vec<u32> {
    let n = parent.len();
    // first[j]: the postorder number of j's first descendant; delta starts at 1 on leaves.
    let mut first = vec![NONE; n];
    let mut delta = vec![0i64; n];
    for (k, &leaf) in post.iter().enumerate() {
        let mut j = leaf;
        delta[j as usize] = i64::from(first[j as usize] == NONE);
        while j != NONE && first[j as usize] == NONE {
            first[j as usize] = k as u32;
            j = parent[j as usize];
        }
    }
    let mut ancestor: Vec<u32> = (0..n as u32).collect();
    // Per row i: the largest `first` among its leaves so far, and its previous leaf (one
    // cache line for both).
    let mut leaf_state = vec![[NONE, NONE]; n];
    for &j in post {
        let ju = j as usize;
        if parent[ju] != NONE {
            delta[parent[ju] as usize] -= 1;
        }
        let first_j = first[ju];
        for &i in &row_idx[col_ptr[ju] as usize..col_ptr[ju + 1] as usize] {
            // j is a leaf of row subtree i only if i > j and no descendant of j has been seen
            // in that subtree yet.
            let state = &mut leaf_state[i as usize];
            if i <= j || (state[0] != NONE && first_j <= state[0]) {
                continue;
            }
            state[0] = first_j;
            let prev = state[1];
            state[1] = j;
            delta[ju] += 1;
            if prev != NONE {
                // The least common ancestor of the previous leaf and j: the root of prev's
                // set, then compress the path to it.
                let mut q = prev;
                while q != ancestor[q as usize] {
                    q = ancestor[q as usize];
                }
                let mut s = prev;
                while s != q {
                    let up = ancestor[s as usize];
                    ancestor[s as usize] = q;
                    s = up;
                }
                delta[q as usize] -= 1;
            }
        }
        if parent[ju] != NONE {
            ancestor[ju] = parent[ju];
        }
    }
    // Children have smaller indices than their parents: one increasing sweep sums subtrees.
    for j in 0..n {
        if parent[j] != NONE {
            delta[parent[j] as usize] += delta[j];
        }
    }
    delta.into_iter().map(|d| d as u32).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::builtin::Builtin;
    use crate::operators::{LaplacianPattern, SparseMatrix};
    use crate::topology::Topology;
    use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
    use faer::sparse::linalg::cholesky::simplicial;
    use faer::sparse::{SparseColMat, Triplet};
    use rand::seq::SliceRandom;
    use rand::{RngExt, SeedableRng};

    /// Symmetric matrices with both triangles stored: mesh Laplacian patterns, random graphs
    /// (several components, isolated vertices), a path, a star, a diagonal, sizes 0 and 1.
    fn matrices() -> Vec<SparseMatrix> {
        let mut out = Vec::new();
        for mesh in [
            Builtin::Icosphere { level: 3 }.mesh(),
            Builtin::Torus { n: 24, m: 12 }.mesh(),
        ] {
            let topo = Topology::new(&mesh);
            let p = LaplacianPattern::new(&topo);
            let w: Vec<f64> = (0..topo.n_edges()).map(|e| 1.0 + e as f64 * 1e-3).collect();
            out.push(p.assemble(&w));
        }
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(11);
        let graph = |n: usize, edges: &[(usize, usize)]| {
            let mut t: Vec<_> = (0..n).map(|i| Triplet::new(i, i, 4.0)).collect();
            for &(i, j) in edges {
                t.push(Triplet::new(i, j, -1.0));
                t.push(Triplet::new(j, i, -1.0));
            }
            SparseColMat::try_new_from_triplets(n, n, &t).unwrap()
        };
        for &(n, m) in &[(60usize, 90usize), (300, 700), (500, 400), (40, 600)] {
            let e: Vec<_> = (0..m)
                .map(|_| (rng.random_range(0..n), rng.random_range(0..n)))
                .filter(|(a, b)| a != b)
                .collect();
            out.push(graph(n, &e));
        }
        out.push(graph(50, &(1..50).map(|i| (i - 1, i)).collect::<Vec<_>>()));
        out.push(graph(50, &(1..50).map(|i| (0, i)).collect::<Vec<_>>()));
        out.push(graph(30, &[]));
        out.push(graph(1, &[]));
        out.push(graph(0, &[]));
        out
    }

    /// faer's elimination tree and column counts (its O(nnz(L)) walk) of the upper triangle.
    fn faer_prefactor(t: &Triangle, n: usize) -> (Vec<u32>, Vec<u32>) {
        let up = SymbolicSparseColMatRef::new_unsorted_checked(n, n, &t.col_ptr, None, &t.row_idx);
        let mut etree = vec![0i32; n];
        let mut counts = vec![0u32; n];
        let mut buf = MemBuffer::new(StackReq::new::<u32>(n));
        simplicial::prefactorize_symbolic_cholesky(
            &mut etree,
            &mut counts,
            up,
            MemStack::new(&mut buf),
        );
        let parent = etree
            .iter()
            .map(|&p| if p < 0 { NONE } else { p as u32 })
            .collect();
        (parent, counts)
    }

    #[test]
    fn tree_and_counts_equal_faers_under_any_permutation() {
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(5);
        for (m, a) in matrices().iter().enumerate() {
            let n = a.nrows();
            let mut perms: Vec<Vec<usize>> = vec![(0..n).collect(), (0..n).rev().collect()];
            let mut shuffled: Vec<usize> = (0..n).collect();
            shuffled.shuffle(&mut rng);
            perms.push(shuffled);
            perms.push(crate::solve::nested_dissection(a.symbolic()));
            for fwd in perms {
                let mut inv = vec![0u32; n];
                for (k, &i) in fwd.iter().enumerate() {
                    inv[i] = k as u32;
                }
                let lower = permuted_lower(a.symbolic(), &inv);
                let upper = transpose(&lower, true);
                let parent = elimination_tree(&upper.col_ptr, &upper.row_idx);
                let post = postorder(&parent);
                let counts = column_counts(&lower.col_ptr, &lower.row_idx, &parent, &post);
                let (faer_parent, faer_counts) = faer_prefactor(&upper, n);
                assert_eq!(parent, faer_parent, "matrix {m}: elimination tree");
                assert_eq!(counts, faer_counts, "matrix {m}: column counts");
            }
        }
    }

    #[test]
    fn permuted_triangles_hold_the_entries_of_p_a_pt() {
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(9);
        for a in matrices() {
            let n = a.nrows();
            let mut fwd: Vec<usize> = (0..n).collect();
            fwd.shuffle(&mut rng);
            let mut inv = vec![0u32; n];
            for (k, &i) in fwd.iter().enumerate() {
                inv[i] = k as u32;
            }
            let lower = permuted_lower(a.symbolic(), &inv);
            let upper = transpose(&lower, true);
            let dense = a.to_dense();
            for (t, is_lower) in [(&lower, true), (&upper, false)] {
                let mut seen = 0;
                for c in 0..n {
                    let range = t.col_ptr[c] as usize..t.col_ptr[c + 1] as usize;
                    for (&r, &q) in t.row_idx[range.clone()].iter().zip(&t.src[range]) {
                        let r = r as usize;
                        assert!(if is_lower { r >= c } else { r <= c });
                        // b_rc = a_{fwd[r], fwd[c]}, and src points at that stored value.
                        assert_eq!(a.val()[q as usize], dense[(fwd[r], fwd[c])]);
                        seen += 1;
                    }
                }
                let stored_lower = (0..n)
                    .map(|j| {
                        a.symbolic()
                            .row_idx_of_col_raw(j)
                            .iter()
                            .filter(|&&i| i >= j)
                            .count()
                    })
                    .sum::<usize>();
                assert_eq!(seen, stored_lower);
            }
        }
    }

    #[test]
    fn postorder_puts_every_node_after_its_descendants() {
        for a in matrices() {
            let n = a.nrows();
            let id: Vec<u32> = (0..n as u32).collect();
            let upper = transpose(&permuted_lower(a.symbolic(), &id), false);
            let parent = elimination_tree(&upper.col_ptr, &upper.row_idx);
            let post = postorder(&parent);
            let mut at = vec![usize::MAX; n];
            for (k, &j) in post.iter().enumerate() {
                assert_eq!(at[j as usize], usize::MAX, "{j} twice");
                at[j as usize] = k;
            }
            for j in 0..n {
                if parent[j] != NONE {
                    assert!(at[j] < at[parent[j] as usize]);
                }
            }
        }
    }
}

//! A nested-dissection fill-reducing ordering computed from a symmetric sparsity pattern
//! (George–Liu automatic nested dissection by breadth-first level structures).
//! Measured against faer's AMD in [`super::Ordering::NestedDissection`].
//!
//! The graph $G$ has an edge $\{i, j\}$ for every stored entry of the strict lower triangle
//! (the part the Cholesky factorisation reads). Each connected subgraph larger than a leaf is
//! split by a breadth-first level structure rooted at a pseudo-peripheral vertex (found by
//! repeated breadth-first search from a vertex of minimum degree in the last level): the level
//! $L_k$ minimising $|L_k| / (|A|\,|B|)$ (A the levels before, B after, each at least a tenth of
//! the subgraph) is the separator, thinned to the vertices that have a neighbour in the next
//! level (the others move to A, which they alone touch). A child's first search starts next to
//! its parent's separator, which is already near the child's rim, with one restart only above
//! [`RESTART_MIN`] vertices. The two halves are ordered recursively and the separator after them. A disconnected
//! subgraph is split into its components first; a subgraph whose level structure is too shallow
//! or too unbalanced to split (e.g. a near-clique or a star) is handed to faer's AMD, and leaves
//! of at most [`LEAF`] vertices are ordered by exact minimum degree on 64-bit adjacency masks.
//!
//! Every level of the recursion touches each remaining vertex and edge a bounded number of
//! times (two or three breadth-first searches, the thinning and the copy), so the cost is
//! $O(|E| \log n)$ on graphs that split evenly, such as the vertex graphs of surface meshes.
//! The working memory is a fixed set of arrays of length $n$ and $|E|$, allocated once.
//!
//! The searches are bound by memory latency (loading the offsets and adjacency list of each
//! dequeued vertex, then the labels of its neighbours): [`Dissection::bfs`] prefetches the
//! adjacency list of the vertex [`AHEAD`] places on in the queue (and its offsets twice as
//! far), which made the ordering 15–20% cheaper at 750k vertices (one thread, on-CPU time:
//! 284 → 236–244 ms in alternating runs) with the same permutation. Measured and not kept
//! (750k vertices, the ordering then 284–328 ms): prefetching the neighbours' labels too
//! (332 ms, the extra pass over the list costs more); copying every part into its own compact
//! 32-bit adjacency before recursing (searches about 40% cheaper, but the copy, one more pass
//! over the edges per level, cost more: 464 ms; 472 ms without restarts, which also raised
//! the flops by 13%; 348 ms when the copy is fused with the child's first search); and
//! renumbering the whole graph once in breadth-first order (same permutation, 346–352 ms:
//! the mesh numbering is already local).

use crate::memory::prefetch;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::SymbolicSparseColMatRef;
use faer::sparse::linalg::amd;

/// Subgraphs of at most this many vertices are leaves (ordered by minimum degree on bit masks).
const LEAF: usize = 64;

/// No suggested root for a subgraph's first search.
const NO_HINT: u32 = u32::MAX;

/// Subgraphs with a suggested root (a vertex next to the parent's separator, already near
/// the rim) above this size get one George–Liu restart; smaller ones none.
const RESTART_MIN: usize = 1000;

/// How many queue places ahead of the search the adjacency lists are prefetched (their
/// offsets twice as far).
const AHEAD: usize = 8;

/// A vertex already placed in the ordering (in a separator or a leaf).
const DONE: u32 = u32::MAX;

/// The nested-dissection permutation of the symmetric pattern `pattern` (square; only the
/// strict lower triangle is read, so a pattern with both triangles stored gives the same
/// graph). Entry `k` of the result is the original index eliminated `k`-th (faer's forward
/// permutation). Deterministic: the same pattern always gives the same permutation.
///
/// Recursive bisection by breadth-first level structures from pseudo-peripheral vertices
/// (separators ordered after the two halves), components split first, leaves of at most 64
/// vertices by exact minimum degree, and faer's AMD for subgraphs without a usable level
/// structure (near-cliques, stars). $O(|E| \log n)$ time on evenly splitting graphs such as
/// mesh vertex graphs, a few arrays of length $n$ and $|E|$: 52 ms for 187k vertices, 236–268
/// ms for 750k (one thread, on-CPU), about half of faer's AMD.
///
/// # Panics
/// If `pattern` is not square or has $2^{32} - 1$ rows or more.
pub fn nested_dissection(pattern: SymbolicSparseColMatRef<'_, usize>) -> Vec<usize> {
    let n = pattern.nrows();
    assert_eq!(
        n,
        pattern.ncols(),
        "nested dissection needs a square pattern"
    );
    assert!(
        n < (u32::MAX / 4) as usize,
        "nested dissection supports fewer than 2^30 vertices"
    );
    let graph = Graph::from_lower(pattern);
    let mut nd = Dissection::new(&graph);
    nd.run();
    nd.verts.into_iter().map(|v| v as usize).collect()
}

/// Compressed adjacency lists of the undirected graph of a symmetric pattern.
struct Graph {
    xadj: Vec<usize>,
    adj: Vec<u32>,
}

impl Graph {
    fn from_lower(p: SymbolicSparseColMatRef<'_, usize>) -> Graph {
        let n = p.nrows();
        let mut xadj = vec![0usize; n + 1];
        for j in 0..n {
            for i in p.row_idx_of_col(j) {
                if i > j {
                    xadj[i + 1] += 1;
                    xadj[j + 1] += 1;
                }
            }
        }
        for v in 0..n {
            xadj[v + 1] += xadj[v];
        }
        let mut fill = xadj[..n].to_vec();
        let mut adj = vec![0u32; xadj[n]];
        for j in 0..n {
            for i in p.row_idx_of_col(j) {
                if i > j {
                    adj[fill[j]] = i as u32;
                    fill[j] += 1;
                    adj[fill[i]] = j as u32;
                    fill[i] += 1;
                }
            }
        }
        Graph { xadj, adj }
    }

    #[inline]
    fn neighbours(&self, v: u32) -> &[u32] {
        let v = v as usize;
        &self.adj[self.xadj[v]..self.xadj[v + 1]]
    }

    #[inline]
    fn degree(&self, v: u32) -> usize {
        let v = v as usize;
        self.xadj[v + 1] - self.xadj[v]
    }
}

/// The state of the dissection. A subgraph is a range `lo..hi` of `verts` whose vertices all
/// carry the same label (a fresh label for every subgraph and every search, [`DONE`] once
/// placed); on return `verts` is the ordering.
struct Dissection<'g> {
    g: &'g Graph,
    label: Vec<u32>,
    verts: Vec<u32>,
    queue: Vec<u32>,
    level_start: Vec<usize>,
    next_label: u32,
    stack: Vec<(usize, usize, u32, u32)>,
    /// Position of a vertex within its leaf (valid only while the leaf is ordered).
    local: Vec<u32>,
}

impl<'g> Dissection<'g> {
    fn new(g: &'g Graph) -> Dissection<'g> {
        let n = g.xadj.len() - 1;
        Dissection {
            g,
            label: vec![0; n],
            verts: (0..n as u32).collect(),
            queue: vec![0; n + 1],
            level_start: Vec::new(),
            next_label: 1,
            stack: Vec::new(),
            local: vec![0; n],
        }
    }

    fn fresh(&mut self) -> u32 {
        let l = self.next_label;
        // At most a few labels per subgraph and fewer than 2n subgraphs: far below DONE.
        self.next_label += 1;
        l
    }

    fn run(&mut self) {
        let n = self.verts.len();
        if n > 0 {
            self.stack.push((0, n, 0, NO_HINT));
        }
        while let Some((lo, hi, lab, hint)) = self.stack.pop() {
            if hi - lo <= LEAF {
                self.order_leaf(lo, hi, lab);
            } else {
                self.dissect(lo, hi, lab, hint);
            }
        }
    }

    /// Breadth-first search from `root` over the vertices labelled `from`, relabelling them
    /// `to` and writing them to `queue[start..]` level by level; `level_start` gets the
    /// boundaries (one more entry than levels). Returns the number of vertices reached.
    fn bfs(&mut self, root: u32, from: u32, to: u32, start: usize) -> usize {
        let (xadj, adj) = (self.g.xadj.as_slice(), self.g.adj.as_slice());
        let label = self.label.as_mut_slice();
        let queue = self.queue.as_mut_slice();
        let level_start = &mut self.level_start;
        level_start.clear();
        level_start.push(start);
        queue[start] = root;
        label[root as usize] = to;
        let mut head = start;
        let mut tail = start + 1;
        loop {
            let end = tail;
            level_start.push(end);
            while head < end {
                // Look ahead in the queue: the adjacency list of a vertex a few places on (its
                // offsets were fetched earlier still) is requested before it is needed.
                if head + 2 * AHEAD < tail {
                    prefetch(&xadj[queue[head + 2 * AHEAD] as usize..]);
                }
                if head + AHEAD < tail {
                    prefetch(&adj[xadj[queue[head + AHEAD] as usize]..]);
                }
                let v = queue[head] as usize;
                head += 1;
                for &u in &adj[xadj[v]..xadj[v + 1]] {
                    // Branch-free: about one neighbour in six is new, unpredictably. `queue`
                    // has one slot of slack for the write past the last vertex.
                    let l = label[u as usize];
                    let new = l == from;
                    label[u as usize] = if new { to } else { l };
                    queue[tail] = u;
                    tail += usize::from(new);
                }
            }
            if tail == end {
                break;
            }
        }
        tail - start
    }

    fn dissect(&mut self, lo: usize, hi: usize, lab: u32, hint: u32) {
        let size = hi - lo;
        let mut cur = self.fresh();
        let root = if hint == NO_HINT {
            self.verts[lo]
        } else {
            hint
        };
        let reached = self.bfs(root, lab, cur, lo);
        if reached < size {
            self.split_components(lo, hi, lab, cur, reached);
            return;
        }
        // Pseudo-peripheral root: restart from a minimum-degree vertex of the last level while
        // the eccentricity grows (at most two restarts; the last structure is kept).
        let mut depth = self.level_start.len() - 1;
        let restarts = match hint {
            NO_HINT => 2,
            _ if size > RESTART_MIN => 1,
            _ => 0,
        };
        for _ in 0..restarts {
            let last = self.level_start[depth - 1]..self.level_start[depth];
            let x = self.queue[last]
                .iter()
                .copied()
                .min_by_key(|&v| self.g.degree(v))
                .expect("levels are non-empty");
            let next = self.fresh();
            self.bfs(x, cur, next, lo);
            cur = next;
            let d = self.level_start.len() - 1;
            let grew = d > depth;
            depth = d;
            if !grew {
                break;
            }
        }
        if depth < 3 {
            self.fallback_amd(lo, hi, cur);
            return;
        }
        // Separator level k: the level L_k minimising |L_k| / (|A| |B|) (A the levels before,
        // B those after) among those leaving at least a tenth of the subgraph on either side;
        // failing that, where the cumulative count passes half. Kept off the two ends.
        let ls = &self.level_start;
        let ratio = |k: usize| {
            let a = (ls[k] - lo) as f64;
            let b = (hi - ls[k + 1]) as f64;
            (ls[k + 1] - ls[k]) as f64 / (a * b)
        };
        let k = (1..depth - 1)
            .filter(|&k| (ls[k] - lo).min(hi - ls[k + 1]) >= size / 10)
            .min_by(|&k1, &k2| ratio(k1).total_cmp(&ratio(k2)))
            .unwrap_or_else(|| {
                (1..depth - 1)
                    .find(|&k| ls[k + 1] - lo > size / 2)
                    .unwrap_or(depth - 2)
            });
        let (sep_lo, sep_hi) = (ls[k], ls[k + 1]);
        let (id_a, id_b) = (self.fresh(), self.fresh());
        for &v in &self.queue[sep_hi..hi] {
            self.label[v as usize] = id_b;
        }
        let mut n_sep = 0;
        for h in sep_lo..sep_hi {
            let v = self.queue[h];
            let touches_b = self
                .g
                .neighbours(v)
                .iter()
                .any(|&u| self.label[u as usize] == id_b);
            self.label[v as usize] = if touches_b {
                n_sep += 1;
                DONE
            } else {
                id_a
            };
        }
        for &v in &self.queue[lo..sep_lo] {
            self.label[v as usize] = id_a;
        }
        let n_b = hi - sep_hi;
        let n_a = size - n_b - n_sep;
        if n_sep > size / 2 || n_a.max(n_b) > size - size / 20 {
            let l = self.fresh();
            for &v in &self.queue[lo..hi] {
                self.label[v as usize] = l;
            }
            self.fallback_amd(lo, hi, l);
            return;
        }
        // verts[lo..hi] = A, B, separator.
        let mut p = lo;
        self.verts[p..p + (sep_lo - lo)].copy_from_slice(&self.queue[lo..sep_lo]);
        p += sep_lo - lo;
        for h in sep_lo..sep_hi {
            let v = self.queue[h];
            if self.label[v as usize] == id_a {
                self.verts[p] = v;
                p += 1;
            }
        }
        self.verts[p..p + n_b].copy_from_slice(&self.queue[sep_hi..hi]);
        p += n_b;
        for h in sep_lo..sep_hi {
            let v = self.queue[h];
            if self.label[v as usize] == DONE {
                self.verts[p] = v;
                p += 1;
            }
        }
        debug_assert_eq!(p, hi);
        let (hint_a, hint_b) = (self.queue[sep_lo - 1], self.queue[sep_hi]);
        self.stack.push((lo + n_a, lo + n_a + n_b, id_b, hint_b));
        self.stack.push((lo, lo + n_a, id_a, hint_a));
    }

    /// `verts[lo..hi]` (label `lab`) is disconnected; the first `reached` vertices of `queue`
    /// from `lo` are one component, relabelled `first`. Finds the others and pushes each.
    fn split_components(&mut self, lo: usize, hi: usize, lab: u32, first: u32, reached: usize) {
        let mut comps = vec![(lo, lo + reached, first, NO_HINT)];
        let mut p = lo + reached;
        for i in lo..hi {
            let v = self.verts[i];
            if self.label[v as usize] == lab {
                let l = self.fresh();
                let r = self.bfs(v, lab, l, p);
                comps.push((p, p + r, l, NO_HINT));
                p += r;
            }
        }
        debug_assert_eq!(p, hi);
        self.verts[lo..hi].copy_from_slice(&self.queue[lo..hi]);
        self.stack.extend(comps);
    }

    /// Exact minimum degree (ties to the earliest vertex) on the leaf `verts[lo..hi]`, with
    /// the adjacency within the leaf as bit masks, then postordered by the leaf's elimination
    /// forest so that each subtree is contiguous (as AMD's output is): faer's supernodes are
    /// runs of consecutive columns, and an interleaved order breaks them up.
    fn order_leaf(&mut self, lo: usize, hi: usize, lab: u32) {
        let size = hi - lo;
        debug_assert!(size <= 64);
        let mut orig = [0u32; 64];
        orig[..size].copy_from_slice(&self.verts[lo..hi]);
        for (i, &v) in orig[..size].iter().enumerate() {
            self.local[v as usize] = i as u32;
        }
        let mut adj = [0u64; 64];
        let mut deg = [0u32; 64];
        for (i, &v) in orig[..size].iter().enumerate() {
            let mut m = 0u64;
            for &u in self.g.neighbours(v) {
                if self.label[u as usize] == lab {
                    m |= 1 << self.local[u as usize];
                }
            }
            adj[i] = m & !(1 << i);
            deg[i] = adj[i].count_ones();
        }
        let mut remaining = if size == 64 {
            u64::MAX
        } else {
            (1u64 << size) - 1
        };
        // elim[step] = local vertex, step_of[local] = step, nbs[step] = its neighbours then.
        let mut elim = [0u8; 64];
        let mut step_of = [0u8; 64];
        let mut nbs = [0u64; 64];
        for step in 0..size {
            let mut best = 0;
            let mut best_deg = u32::MAX;
            let mut r = remaining;
            while r != 0 {
                let i = r.trailing_zeros() as usize;
                r &= r - 1;
                if deg[i] < best_deg {
                    best_deg = deg[i];
                    best = i;
                }
            }
            let nb = adj[best];
            remaining &= !(1 << best);
            let mut r = nb;
            while r != 0 {
                let u = r.trailing_zeros() as usize;
                r &= r - 1;
                adj[u] = (adj[u] | nb) & !(1 << u) & !(1 << best);
                deg[u] = adj[u].count_ones();
            }
            elim[step] = best as u8;
            step_of[best] = step as u8;
            nbs[step] = nb;
        }
        // Elimination forest over steps: the parent of a step is the first later step among
        // its neighbours. Children lists built backwards come out in increasing order.
        const NONE: u8 = u8::MAX;
        let mut first_child = [NONE; 64];
        let mut next_sibling = [NONE; 64];
        let mut roots = NONE;
        for step in (0..size).rev() {
            let mut parent = NONE;
            let mut r = nbs[step];
            while r != 0 {
                let u = r.trailing_zeros() as usize;
                r &= r - 1;
                parent = parent.min(step_of[u]);
            }
            let head = if parent == NONE {
                &mut roots
            } else {
                &mut first_child[parent as usize]
            };
            next_sibling[step] = *head;
            *head = step as u8;
        }
        // Iterative postorder: descend to first children, emit, go to the sibling or parent.
        let mut stack = [0u8; 64];
        let mut depth = 0;
        let mut out = lo;
        let mut node = roots;
        while node != NONE || depth > 0 {
            if node != NONE {
                stack[depth] = node;
                depth += 1;
                node = first_child[node as usize];
            } else {
                depth -= 1;
                let done = stack[depth];
                let v = orig[elim[done as usize] as usize];
                self.verts[out] = v;
                self.label[v as usize] = DONE;
                out += 1;
                node = next_sibling[done as usize];
            }
        }
        debug_assert_eq!(out, hi);
    }

    /// faer's AMD on the subgraph `verts[lo..hi]` (label `lab`), for subgraphs that level
    /// structures do not split well.
    fn fallback_amd(&mut self, lo: usize, hi: usize, lab: u32) {
        let size = hi - lo;
        for (i, &v) in self.verts[lo..hi].iter().enumerate() {
            self.local[v as usize] = i as u32;
        }
        // Column i lists the in-subgraph neighbours j of vertex i, pushed in increasing j, so
        // each column comes out sorted; repeated entries are dropped.
        let mut col_ptr = vec![0usize; size + 1];
        for &v in &self.verts[lo..hi] {
            for &u in self.g.neighbours(v) {
                if self.label[u as usize] == lab && u != v {
                    col_ptr[self.local[u as usize] as usize + 1] += 1;
                }
            }
        }
        for i in 0..size {
            col_ptr[i + 1] += col_ptr[i];
        }
        let mut fill = col_ptr[..size].to_vec();
        let mut col_len = vec![0usize; size];
        let mut row_idx = vec![0usize; col_ptr[size]];
        for (j, &v) in self.verts[lo..hi].iter().enumerate() {
            for &u in self.g.neighbours(v) {
                if self.label[u as usize] == lab && u != v {
                    let i = self.local[u as usize] as usize;
                    if fill[i] == col_ptr[i] || row_idx[fill[i] - 1] != j {
                        row_idx[fill[i]] = j;
                        fill[i] += 1;
                        col_len[i] += 1;
                    }
                }
            }
        }
        let mut w = 0;
        for i in 0..size {
            let s = col_ptr[i];
            row_idx.copy_within(s..s + col_len[i], w);
            col_ptr[i] = w;
            w += col_len[i];
        }
        col_ptr[size] = w;
        row_idx.truncate(w);
        let pattern = SymbolicSparseColMatRef::new_checked(size, size, &col_ptr, None, &row_idx);
        let mut perm = vec![0usize; size];
        let mut perm_inv = vec![0usize; size];
        let mut buf = MemBuffer::new(amd::order_scratch::<usize>(size, row_idx.len()));
        let res = amd::order(
            &mut perm,
            &mut perm_inv,
            pattern,
            amd::Control::default(),
            MemStack::new(&mut buf),
        );
        if res.is_err() {
            // Index overflow cannot happen below 2^30 vertices; keep the order as given.
            for (i, p) in perm.iter_mut().enumerate() {
                *p = i;
            }
        }
        let orig = self.verts[lo..hi].to_vec();
        for (k, &p) in perm.iter().enumerate() {
            self.verts[lo + k] = orig[p];
            self.label[orig[p] as usize] = DONE;
        }
    }
}

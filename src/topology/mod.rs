//! Combinatorial structure of a triangle mesh, computed once and reused by everything after it.
//!
//! Conventions (fixed across hodge):
//! - edges are stored once, sorted lexicographically, each oriented from the lower to the higher
//!   vertex index: `edges[e] = [tail, head]` with `tail < head` (`tail == head` only on a face
//!   with a repeated vertex index);
//! - edge `k` of a face is the one *opposite* corner `k`: it joins corners `k+1` and `k+2`
//!   (mod 3), so the cotangent of the angle at corner `k` weights `face_edges()[f][k]`;
//! - `face_edge_signs[f][k]` is +1 when the face traverses its edge `k` (from corner `k+1` to
//!   corner `k+2`) from tail to head, −1 otherwise. These are the entries of d1.
//!
//! Construction is a counting sort of the 3F corners by their vertex followed by tiny
//! per-vertex sorts of the half-edges to higher vertices, O(F) with no per-edge allocation,
//! in parallel blocks of vertices with a result that does not depend on the thread count.

mod union_find;

use crate::mesh::TriMesh;
use crate::slices::{concat_parallel, filled, split_lengths};
use rayon::prelude::*;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};
use union_find::{ConcurrentUnionFind, UnionFind};

/// The combinatorics of a [`TriMesh`]: edges, incidences, boundary, components and problems.
#[derive(Debug, Clone)]
pub struct Topology {
    n_vertices: usize,
    /// Unique undirected edges, `[tail, head]` with `tail < head`, sorted lexicographically.
    pub edges: Vec<[u32; 2]>,
    /// For each face, its edge opposite corner `k`: built on first use ([`Topology::face_edges`]).
    face_edges: OnceLock<Vec<[u32; 3]>>,
    /// For each face, +1/−1: whether it traverses edge `k` from tail to head.
    pub face_edge_signs: Vec<[i8; 3]>,
    /// CSR offsets into `edge_corners` (length E + 1).
    edge_offsets: Vec<u32>,
    /// Half-edges `3f + k` (face `f`, opposite corner `k`) grouped by edge.
    edge_corners: Vec<u32>,
    /// Number of fans (edge-connected groups of incident faces) at each vertex.
    vertex_fans: Vec<u32>,
    /// Component id of each vertex (`u32::MAX` for unreferenced vertices, so also whether a
    /// face uses the vertex).
    vertex_component: Vec<u32>,
    n_components: usize,
    /// Boundary loops as ordered vertex cycles.
    boundary_loops: Vec<Vec<u32>>,
    /// The problems found by [`Topology::new`] (all but the duplicate faces).
    problems: Problems,
    /// All the problems, duplicate faces included, once [`Topology::problems`] is asked for.
    all_problems: OnceLock<Problems>,
}

/// Combinatorial problems, each as the list of offending elements (0-based indices).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Problems {
    /// Edges with three or more incident faces.
    pub non_manifold_edges: Vec<u32>,
    /// Vertices whose incident faces form more than one fan.
    pub non_manifold_vertices: Vec<u32>,
    /// Edges with two faces that traverse them in the same direction.
    pub inconsistent_edges: Vec<u32>,
    /// Vertices that no face uses.
    pub unreferenced_vertices: Vec<u32>,
    /// Faces that use a vertex index twice.
    pub repeated_index_faces: Vec<u32>,
    /// Faces with the same vertex set as an earlier face (either orientation).
    pub duplicate_faces: Vec<u32>,
}

/// Summary of one connected component (vertices connected through faces).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Component {
    /// Referenced vertices in the component.
    pub vertices: usize,
    /// Edges in the component.
    pub edges: usize,
    /// Faces in the component.
    pub faces: usize,
    /// Boundary edges in the component.
    pub boundary_edges: usize,
    /// Whether every edge has exactly two faces and every vertex one fan.
    pub manifold: bool,
    /// Whether every interior edge is traversed in opposite directions by its two faces.
    pub oriented: bool,
}

impl Component {
    /// Euler characteristic V − E + F of the component.
    pub fn euler_characteristic(&self) -> i64 {
        self.vertices as i64 - self.edges as i64 + self.faces as i64
    }

    /// Genus `(2 − χ)/2` of a closed orientable manifold component, else `None`.
    pub fn genus(&self) -> Option<i64> {
        let chi = self.euler_characteristic();
        (self.boundary_edges == 0 && self.manifold && self.oriented && chi % 2 == 0)
            .then(|| (2 - chi) / 2)
    }
}

#[inline]
fn half_edge_ends(t: &[u32; 3], k: usize) -> (u32, u32) {
    (t[(k + 1) % 3], t[(k + 2) % 3])
}

/// Join closed walks that share a vertex into one closed walk (splicing at the shared vertex),
/// so that there is one walk per connected component of the boundary graph.
fn splice_touching_cycles(cycles: Vec<Vec<u32>>, nv: usize) -> Vec<Vec<u32>> {
    if cycles.len() < 2 {
        return cycles;
    }
    let mut owner = vec![u32::MAX; nv];
    let mut uf = UnionFind::new(cycles.len());
    for (c, cyc) in cycles.iter().enumerate() {
        for &v in cyc {
            let o = owner[v as usize];
            if o == u32::MAX {
                owner[v as usize] = c as u32;
            } else {
                uf.union(o as usize, c);
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = vec![Vec::new(); cycles.len()];
    for c in 0..cycles.len() {
        groups[uf.find(c)].push(c);
    }
    let mut out = Vec::new();
    for g in groups.into_iter().filter(|g| !g.is_empty()) {
        let mut merged = cycles[g[0]].clone();
        let mut pending: Vec<usize> = g[1..].to_vec();
        while !pending.is_empty() {
            let before = pending.len();
            pending.retain(|&c| {
                let cyc = &cycles[c];
                // Find a vertex of `cyc` already on the merged walk and splice there.
                let hit = cyc
                    .iter()
                    .enumerate()
                    .find_map(|(i, v)| merged.iter().position(|m| m == v).map(|j| (i, j)));
                match hit {
                    Some((i, j)) => {
                        let mut ins: Vec<u32> = cyc[i..].iter().chain(&cyc[..i]).copied().collect();
                        ins.push(cyc[i]);
                        // merged[j] == cyc[i]: replace it by the whole detour cyc[i] .. cyc[i].
                        merged.splice(j..=j, ins);
                        false
                    }
                    None => true,
                }
            });
            if pending.len() == before {
                break; // cannot happen: the group is connected through shared vertices
            }
        }
        out.push(merged);
    }
    out
}

/// Number of fans at a vertex from its corners `[a, b, _]` (the two other vertices of each
/// face at the vertex): the connected components of its corners, two corners being joined when
/// they share a neighbour (that is, an edge at the vertex). Exactly the fans
/// [`Topology::fans_by_union_find`] counts, for faces without a repeated index.
fn link_components(cs: &[[u32; 3]], scratch: &mut Vec<(u32, u32)>, uf: &mut UnionFind) -> u32 {
    let n = cs.len();
    if n <= 1 {
        return n as u32;
    }
    if n <= 32 {
        // A handful of corners (the usual case). First walk around the vertex from corner 0,
        // each step to a corner not yet seen whose previous vertex is the current corner's next
        // one (so the two share an edge at the vertex): on an oriented closed fan this visits
        // every corner, and then there is one fan.
        let all = u32::MAX >> (32 - n);
        let (mut seen, mut next) = (1u32, cs[0][0]);
        for _ in 1..n {
            let mut hits = 0u32;
            for (j, c) in cs.iter().enumerate() {
                hits |= ((c[1] == next) as u32) << j;
            }
            hits &= !seen;
            if hits == 0 {
                break;
            }
            let j = hits.trailing_zeros() as usize;
            seen |= 1 << j;
            next = cs[j][0];
        }
        if seen == all {
            return 1;
        }
        // Otherwise compare every pair into adjacency bit masks, then count the components by
        // flooding them, no sort and no union-find.
        let mut adj = [0u32; 32];
        for i in 0..n {
            let [ai, bi, _] = cs[i];
            for (j, &[aj, bj, _]) in cs.iter().enumerate().skip(i + 1) {
                if (ai == aj) | (ai == bj) | (bi == aj) | (bi == bj) {
                    adj[i] |= 1 << j;
                    adj[j] |= 1 << i;
                }
            }
        }
        let mut left = all;
        let mut fans = 0;
        while left != 0 {
            fans += 1;
            let mut front = left & left.wrapping_neg();
            let mut seen = front;
            while front != 0 {
                let i = front.trailing_zeros() as usize;
                front &= front - 1;
                let new = adj[i] & !seen;
                seen |= new;
                front |= new;
            }
            left &= !seen;
        }
        return fans;
    }
    uf.reset(n);
    let mut unions = 0;
    scratch.clear();
    for (i, &[a, b, _]) in cs.iter().enumerate() {
        scratch.push((a, i as u32));
        scratch.push((b, i as u32));
    }
    scratch.sort_unstable();
    for w in scratch.windows(2) {
        if w[0].0 == w[1].0 {
            unions += uf.union(w[0].1 as usize, w[1].1 as usize) as u32;
        }
    }
    n as u32 - unions
}

/// What one read of the faces in face order gives besides the corners grouped by vertex.
struct Corners {
    /// Offsets (length V + 1): the corners of vertex `v` are `bucket[start[v]..start[v + 1]]`.
    start: Vec<u32>,
    /// `[t[k+1], t[k+2], 3f + k]` for every corner `k` of face `f`, grouped by `t[k]`, each
    /// vertex's corners in face order.
    bucket: Vec<[u32; 3]>,
    /// The faces with a repeated vertex index, in order.
    repeated_index_faces: Vec<u32>,
    /// The vertices no face uses, in order.
    unreferenced_vertices: Vec<u32>,
    /// [`Topology::face_edge_signs`].
    face_edge_signs: Vec<[i8; 3]>,
}

/// The corners of all faces grouped by vertex (a stable counting sort), with the faces' edge
/// signs, the faces with a repeated index and the unreferenced vertices found on the way.
///
/// Parallel without changing the result: each thread takes a contiguous range of faces, counts
/// its corners per vertex, and places them after those of the earlier ranges (so every vertex
/// still lists its corners in face order). The slots are disjoint, so the scattered relaxed
/// atomic stores never collide.
fn corners_by_vertex(nv: usize, tris: &[[u32; 3]]) -> Corners {
    let parts = rayon::current_num_threads().max(1);
    let per = tris.len().div_ceil(parts).max(1);
    let mut face_edge_signs = filled(tris.len(), [0i8; 3]);
    // Per range: its corners per vertex and its faces with a repeated index.
    let counted: Vec<(Vec<u32>, Vec<u32>)> = tris
        .par_chunks(per)
        .zip(face_edge_signs.par_chunks_mut(per))
        .enumerate()
        .map(|(p, (r, signs))| {
            let mut c = vec![0u32; nv];
            let mut repeated = Vec::new();
            for (i, (t, s)) in r.iter().zip(signs).enumerate() {
                for &v in t {
                    c[v as usize] += 1;
                }
                *s = [0, 1, 2].map(|k| {
                    let (a, b) = half_edge_ends(t, k);
                    if a <= b { 1 } else { -1 }
                });
                if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                    repeated.push((p * per + i) as u32);
                }
            }
            (c, repeated)
        })
        .collect();
    let (counts, repeated): (Vec<Vec<u32>>, Vec<Vec<u32>>) = counted.into_iter().unzip();
    // start[v] = corners of all vertices before v; each range's first slot at v follows the
    // earlier ranges' corners at v.
    let mut start = Vec::with_capacity(nv + 1);
    let mut fills: Vec<Vec<u32>> = vec![Vec::with_capacity(nv); counts.len()];
    let mut unreferenced_vertices = Vec::new();
    let mut acc = 0u32;
    for v in 0..nv {
        start.push(acc);
        let before = acc;
        for (fill, c) in fills.iter_mut().zip(&counts) {
            fill.push(acc);
            acc += c[v];
        }
        if acc == before {
            unreferenced_vertices.push(v as u32);
        }
    }
    start.push(acc);
    drop(counts);
    let repeated_index_faces = repeated.concat();
    let n = 3 * tris.len();
    let bucket = if fills.len() <= 1 {
        // One range: plain stores, straight into the bucket's room.
        let mut bucket = Vec::with_capacity(n);
        if let Some(fill) = fills.first_mut() {
            let slots = &mut bucket.spare_capacity_mut()[..n];
            for (f, t) in tris.iter().enumerate() {
                for k in 0..3 {
                    let slot = &mut fill[t[k] as usize];
                    slots[*slot as usize].write([
                        t[(k + 1) % 3],
                        t[(k + 2) % 3],
                        (3 * f + k) as u32,
                    ]);
                    *slot += 1;
                }
            }
        }
        // SAFETY: the fill pointers start at the prefix sums of the corner counts, so the 3F
        // corners went to 3F distinct slots of 0..3F: every slot was written just above.
        unsafe { bucket.set_len(n) };
        bucket
    } else {
        let bucket: Vec<[AtomicU32; 3]> =
            (0..n).into_par_iter().map(|_| Default::default()).collect();
        tris.par_chunks(per)
            .zip(fills)
            .enumerate()
            .for_each(|(p, (r, mut fill))| {
                for (i, t) in r.iter().enumerate() {
                    let f = p * per + i;
                    for k in 0..3 {
                        let slot = &mut fill[t[k] as usize];
                        let b = &bucket[*slot as usize];
                        b[0].store(t[(k + 1) % 3], Relaxed);
                        b[1].store(t[(k + 2) % 3], Relaxed);
                        b[2].store((3 * f + k) as u32, Relaxed);
                        *slot += 1;
                    }
                }
            });
        into_plain(bucket)
    };
    Corners {
        start,
        bucket,
        repeated_index_faces,
        unreferenced_vertices,
        face_edge_signs,
    }
}

/// The blocks' edges, edge offsets and half-edges joined in block order (copied in parallel; a
/// single block is moved), their problems appended to `problems` with global ids.
fn concatenate(
    blocks: Vec<VertexBlock>,
    problems: &mut Problems,
) -> (Vec<[u32; 2]>, Vec<u32>, Vec<u32>) {
    let mut base = Vec::with_capacity(blocks.len());
    let (mut ne, mut nc) = (0usize, 0usize);
    for b in &blocks {
        base.push((ne, nc));
        ne += b.edges.len();
        nc += b.corners.len();
    }
    for (b, &(e0, _)) in blocks.iter().zip(&base) {
        let shift = |l: &[u32]| l.iter().map(move |&e| e + e0 as u32).collect::<Vec<_>>();
        problems
            .inconsistent_edges
            .extend(shift(&b.inconsistent_edges));
        problems
            .non_manifold_edges
            .extend(shift(&b.non_manifold_edges));
    }
    if blocks.len() == 1 {
        let b = blocks.into_iter().next().expect("one block");
        let mut offsets = b.offsets;
        offsets.push(nc as u32);
        return (b.edges, offsets, b.corners);
    }
    let edges = concat_parallel(&blocks.iter().map(|b| &b.edges[..]).collect::<Vec<_>>());
    let corners = concat_parallel(&blocks.iter().map(|b| &b.corners[..]).collect::<Vec<_>>());
    // The offsets also shift by the corners of the earlier blocks.
    let mut offsets = filled(ne + 1, 0u32);
    offsets[ne] = nc as u32;
    let pieces = split_lengths(&mut offsets, blocks.iter().map(|b| b.edges.len()));
    blocks
        .par_iter()
        .zip(base.par_iter())
        .zip(pieces)
        .for_each(|((b, &(_, k0)), o)| {
            for (o, &x) in o.iter_mut().zip(&b.offsets) {
                *o = x + k0 as u32;
            }
        });
    (edges, offsets, corners)
}

/// The atomics' values as plain integers, without a copy.
fn into_plain(v: Vec<[AtomicU32; 3]>) -> Vec<[u32; 3]> {
    let mut v = std::mem::ManuallyDrop::new(v);
    let (ptr, len, cap) = (v.as_mut_ptr(), v.len(), v.capacity());
    // SAFETY: `AtomicU32` has the same size, alignment and bit validity as `u32` (documented
    // guarantee), so `[AtomicU32; 3]` and `[u32; 3]` have the same layout; the allocation is
    // handed over whole (same pointer, length and capacity) and the original is not dropped.
    unsafe { Vec::from_raw_parts(ptr.cast::<[u32; 3]>(), len, cap) }
}

/// The edges of one block of vertices, with ids local to the block.
struct VertexBlock {
    edges: Vec<[u32; 2]>,
    /// Start of each edge's half-edges in `corners`.
    offsets: Vec<u32>,
    corners: Vec<u32>,
    inconsistent_edges: Vec<u32>,
    non_manifold_edges: Vec<u32>,
    /// Whether some edge of the block has one face.
    has_boundary: bool,
}

impl VertexBlock {
    fn with_capacity(edges: usize, corners: usize) -> VertexBlock {
        VertexBlock {
            edges: Vec::with_capacity(edges),
            offsets: Vec::with_capacity(edges),
            corners: Vec::with_capacity(corners),
            inconsistent_edges: Vec::new(),
            non_manifold_edges: Vec::new(),
            has_boundary: false,
        }
    }

    /// Add the edges from `v` to higher vertices, read off the corners `cs` of `v`.
    fn push_vertex(&mut self, v: u32, cs: &[[u32; 3]], local: &mut Vec<(u64, bool)>) {
        // At corner k (vertex v) the half-edge opposite k+2 runs v → a = t[k+1], the one
        // opposite k+1 runs b = t[k+2] → v. Keep those whose other end is higher; a half-edge
        // with equal ends (a repeated index) once, from the corner at its tail.
        local.clear();
        for &[a, b, c] in cs {
            let (f, k) = (c / 3, c % 3);
            if a >= v {
                local.push(((a as u64) << 32 | (3 * f + (k + 2) % 3) as u64, true));
            }
            if b > v {
                local.push(((b as u64) << 32 | (3 * f + (k + 1) % 3) as u64, false));
            }
        }
        if local.len() > 1 {
            local.sort_unstable_by_key(|&(key, _)| key);
        }
        let mut i = 0;
        while i < local.len() {
            let hi = (local[i].0 >> 32) as u32;
            let e = self.edges.len() as u32;
            self.edges.push([v, hi]);
            self.offsets.push(self.corners.len() as u32);
            let first = i;
            while i < local.len() && (local[i].0 >> 32) as u32 == hi {
                let h = local[i].0 as u32;
                self.corners.push(h);
                i += 1;
            }
            // The flag is whether the face runs the edge tail → head: two faces that agree
            // traverse it the same way.
            match i - first {
                1 => self.has_boundary = true,
                2 if local[first].1 == local[first + 1].1 => self.inconsistent_edges.push(e),
                2 => {}
                _ => self.non_manifold_edges.push(e),
            }
        }
    }
}

impl Topology {
    /// Build the topology of `mesh` (indices must be in range, as [`TriMesh::new`] checks).
    ///
    /// One counting sort of the 3F corners by their vertex; then, vertex by vertex (in
    /// parallel blocks), the half-edges whose lower end is the vertex (read off its corners)
    /// are sorted (a handful) and grouped into edges, and the vertex's fans are counted from
    /// the same corners, so that each vertex's data is touched while it is in cache. The
    /// result does not depend on the number of threads.
    pub fn new(mesh: &TriMesh) -> Topology {
        let nv = mesh.n_vertices();
        let nf = mesh.n_faces();
        let tris = &mesh.triangles;
        let Corners {
            start,
            bucket,
            repeated_index_faces,
            unreferenced_vertices,
            face_edge_signs,
        } = corners_by_vertex(nv, tris);
        let mut problems = Problems {
            repeated_index_faces,
            unreferenced_vertices,
            ..Default::default()
        };
        let local_fans = problems.repeated_index_faces.is_empty();

        // Vertex by vertex, in blocks of vertices (several per thread, for balance: the number
        // of edges to higher vertices is uneven along the vertex order): the vertex's edges to
        // higher vertices (ids local to the block), their half-edges and problems, and its fans.
        // (The faces' edge ids are not stored here: `face_edges` builds them on first use. The
        // curvature job does not need them, and the stores, at random across all the faces,
        // were a large part of this pass.)
        let threads = rayon::current_num_threads().max(1);
        let parts = if threads == 1 { 1 } else { 8 * threads };
        let range = nv.div_ceil(parts).max(1);
        let mut vertex_fans = vec![0u32; nv];
        let blocks: Vec<VertexBlock> = vertex_fans
            .par_chunks_mut(range)
            .enumerate()
            .map(|(bi, fans)| {
                let v0 = bi * range;
                let c0 = start[v0] as usize;
                let c1 = start[v0 + fans.len()] as usize;
                // A single block's vectors become the result: room for everything.
                let (ce, cc) = if range >= nv {
                    (3 * nf / 2 + 16, 3 * nf)
                } else {
                    ((c1 - c0) / 2 + 16, c1 - c0)
                };
                let mut out = VertexBlock::with_capacity(ce, cc);
                let mut local: Vec<(u64, bool)> = Vec::with_capacity(64);
                let (mut scratch, mut link_uf) = (Vec::new(), UnionFind::new(0));
                for (i, fan) in fans.iter_mut().enumerate() {
                    let v = v0 + i;
                    let cs = &bucket[start[v] as usize..start[v + 1] as usize];
                    if local_fans {
                        *fan = link_components(cs, &mut scratch, &mut link_uf);
                    }
                    out.push_vertex(v as u32, cs, &mut local);
                }
                out
            })
            .collect();
        drop(bucket);
        drop(start);
        let has_boundary = blocks.iter().any(|b| b.has_boundary);

        // Concatenate the blocks (in parallel, each into its own piece of the result): global
        // edge ids are block offsets plus local ids.
        let (edges, edge_offsets, edge_corners) = concatenate(blocks, &mut problems);

        // Components: join the two ends of every edge (in parallel on a pool of several
        // threads); each root is then its component's smallest vertex.
        let mut components = ConcurrentUnionFind::new(nv);
        if threads == 1 {
            for &[a, b] in &edges {
                components.union_mut(a, b);
            }
        } else {
            edges.par_iter().with_min_len(4096).for_each(|&[a, b]| {
                if a != b {
                    components.union(a, b);
                }
            });
        }

        let mut topo = Topology {
            n_vertices: nv,
            edges,
            face_edges: OnceLock::new(),
            face_edge_signs,
            edge_offsets,
            edge_corners,
            vertex_fans,
            vertex_component: Vec::new(),
            n_components: 0,
            boundary_loops: Vec::new(),
            problems,
            all_problems: OnceLock::new(),
        };
        if !local_fans {
            topo.vertex_fans = topo.fans_by_union_find(tris);
        }
        topo.problems.non_manifold_vertices = (0..nv as u32)
            .filter(|&v| topo.vertex_fans[v as usize] > 1)
            .collect();
        topo.analyse(tris, components, has_boundary);
        topo
    }

    /// The structures that follow from the edges: components (from the union-find over edges,
    /// numbered in the order of their smallest vertex) and boundary loops (only looked for when
    /// some edge has one face).
    fn analyse(&mut self, tris: &[[u32; 3]], mut uf: ConcurrentUnionFind, has_boundary: bool) {
        let nv = self.n_vertices;
        // Components over vertices, numbered in order of their first (= smallest) vertex, which
        // is the root: in increasing vertex order, a root opens a new component, and every
        // other vertex's root (smaller than it) already has its id.
        let mut vertex_component = vec![u32::MAX; nv];
        let mut unreferenced = self.problems.unreferenced_vertices.iter().peekable();
        let mut n_components = 0u32;
        for v in 0..nv as u32 {
            if unreferenced.next_if_eq(&&v).is_some() {
                continue;
            }
            let r = uf.find_mut(v);
            vertex_component[v as usize] = if r == v {
                n_components += 1;
                n_components - 1
            } else {
                vertex_component[r as usize]
            };
        }
        self.vertex_component = vertex_component;
        self.n_components = n_components as usize;
        if has_boundary {
            self.boundary_loops = self.trace_boundary_loops(tris);
        }
    }

    /// Fans per vertex on any soup: union-find over the 3F corners, joining the corners of one
    /// vertex across every shared edge.
    fn fans_by_union_find(&self, tris: &[[u32; 3]]) -> Vec<u32> {
        let mut corners = UnionFind::new(3 * tris.len());
        let corner_of = |h: u32, v: u32| -> usize {
            let f = (h / 3) as usize;
            let t = &tris[f];
            let k = t.iter().position(|&x| x == v).unwrap_or(0);
            3 * f + k
        };
        for e in 0..self.edges.len() {
            let hs = self.edge_half_edges(e);
            let [a, b] = self.edges[e];
            for &h in &hs[1..] {
                corners.union(corner_of(hs[0], a), corner_of(h, a));
                corners.union(corner_of(hs[0], b), corner_of(h, b));
            }
        }
        let mut vertex_fans = vec![0u32; self.n_vertices];
        for (f, t) in tris.iter().enumerate() {
            for (k, &v) in t.iter().enumerate() {
                let c = 3 * f + k;
                // A face with a repeated index has two corners at one vertex; count the first.
                if corners.find(c) == c && t.iter().position(|&x| x == v) == Some(k) {
                    vertex_fans[v as usize] += 1;
                }
            }
        }
        vertex_fans
    }

    /// Walk boundary half-edges (in their face's direction where possible) into vertex cycles.
    fn trace_boundary_loops(&self, tris: &[[u32; 3]]) -> Vec<Vec<u32>> {
        let nv = self.n_vertices;
        // Directed boundary half-edges (from, to, edge).
        let bd: Vec<(u32, u32, u32)> = self
            .boundary_edges()
            .into_iter()
            .map(|e| {
                let e = e as usize;
                let h = self.edge_half_edges(e)[0];
                let (a, b) = half_edge_ends(&tris[(h / 3) as usize], (h % 3) as usize);
                (a, b, e as u32)
            })
            .collect();
        if bd.is_empty() {
            return Vec::new();
        }
        // Incidence lists of boundary edges per vertex (both ends).
        let mut off = vec![0u32; nv + 1];
        for &(a, b, _) in &bd {
            off[a as usize + 1] += 1;
            off[b as usize + 1] += 1;
        }
        for v in 0..nv {
            off[v + 1] += off[v];
        }
        let mut fill = off.clone();
        let mut inc = vec![0u32; 2 * bd.len()];
        for (i, &(a, b, _)) in bd.iter().enumerate() {
            inc[fill[a as usize] as usize] = i as u32;
            fill[a as usize] += 1;
            inc[fill[b as usize] as usize] = i as u32;
            fill[b as usize] += 1;
        }
        let mut used = vec![false; bd.len()];
        let mut loops = Vec::new();
        for s in 0..bd.len() {
            if used[s] {
                continue;
            }
            used[s] = true;
            let (start, mut cur, _) = bd[s];
            let mut cycle = vec![start];
            while cur != start {
                cycle.push(cur);
                let cand = &inc[off[cur as usize] as usize..off[cur as usize + 1] as usize];
                // Prefer an edge leaving `cur` in its face's direction; else any unused one.
                let next = cand
                    .iter()
                    .copied()
                    .find(|&i| !used[i as usize] && bd[i as usize].0 == cur)
                    .or_else(|| cand.iter().copied().find(|&i| !used[i as usize]));
                match next {
                    Some(i) => {
                        used[i as usize] = true;
                        let (a, b, _) = bd[i as usize];
                        cur = if a == cur { b } else { a };
                    }
                    None => break, // an open chain (cannot happen on a consistent soup)
                }
            }
            loops.push(cycle);
        }
        splice_touching_cycles(loops, nv)
    }

    /// Number of vertices (including unreferenced ones).
    pub fn n_vertices(&self) -> usize {
        self.n_vertices
    }

    /// Number of unique edges.
    pub fn n_edges(&self) -> usize {
        self.edges.len()
    }

    /// Number of faces.
    pub fn n_faces(&self) -> usize {
        self.face_edge_signs.len()
    }

    /// For each face (length F), its edge opposite corner `k`: `face_edges()[f][k]` is the edge
    /// joining corners `k + 1` and `k + 2`, which face `f` runs tail → head when
    /// `face_edge_signs[f][k]` is +1. Built on first use from the edges' half-edges (one
    /// pass), then kept.
    pub fn face_edges(&self) -> &[[u32; 3]] {
        self.face_edges.get_or_init(|| {
            // Every half-edge 3f + k belongs to exactly one edge, so each slot is stored once.
            let fe: Vec<[AtomicU32; 3]> = (0..self.n_faces())
                .into_par_iter()
                .map(|_| Default::default())
                .collect();
            (0..self.n_edges())
                .into_par_iter()
                .with_min_len(4096)
                .for_each(|e| {
                    for &h in self.edge_half_edges(e) {
                        fe[(h / 3) as usize][(h % 3) as usize].store(e as u32, Relaxed);
                    }
                });
            into_plain(fe)
        })
    }

    /// Half-edges `3f + k` of edge `e`: face `f` has `e` opposite its corner `k`.
    #[inline]
    pub fn edge_half_edges(&self, e: usize) -> &[u32] {
        &self.edge_corners[self.edge_offsets[e] as usize..self.edge_offsets[e + 1] as usize]
    }

    /// Number of faces incident to edge `e`.
    #[inline]
    pub fn edge_face_count(&self, e: usize) -> usize {
        (self.edge_offsets[e + 1] - self.edge_offsets[e]) as usize
    }

    /// Whether edge `e` has exactly one face.
    #[inline]
    pub fn is_boundary_edge(&self, e: usize) -> bool {
        self.edge_face_count(e) == 1
    }

    /// Indices of the boundary edges (one incident face).
    pub fn boundary_edges(&self) -> Vec<u32> {
        self.edges_where(|e| self.is_boundary_edge(e))
    }

    /// The edges `e` with `keep(e)`, in increasing order: each block of edges filtered in a
    /// plain loop, the blocks in parallel, their lists joined in order. (Rayon's
    /// `filter().collect()` over the edge range took 12.8 ms at 2.25M edges on one thread,
    /// this 1.7 ms.)
    fn edges_where(&self, keep: impl Fn(usize) -> bool + Sync) -> Vec<u32> {
        const BLOCK: usize = 1 << 16;
        let n = self.n_edges();
        let parts: Vec<Vec<u32>> = (0..n.div_ceil(BLOCK))
            .into_par_iter()
            .map(|b| {
                (b * BLOCK..((b + 1) * BLOCK).min(n))
                    .filter(|&e| keep(e))
                    .map(|e| e as u32)
                    .collect()
            })
            .collect();
        parts.concat()
    }

    /// Per vertex: whether it lies on a boundary edge.
    pub fn boundary_vertices(&self) -> Vec<bool> {
        let mut b = vec![false; self.n_vertices];
        for e in self.boundary_edges() {
            let [u, v] = self.edges[e as usize];
            b[u as usize] = true;
            b[v as usize] = true;
        }
        b
    }

    /// Boundary loops: the connected components of the boundary-edge graph, each as one closed
    /// walk through all its edges (an ordered vertex cycle; the first vertex is not repeated at
    /// the end). Where two boundary fans touch at a non-manifold vertex, the walk passes that
    /// vertex more than once.
    ///
    /// On a manifold mesh every boundary vertex has two boundary edges, and each loop uses each
    /// of its edges exactly once. Next to a non-manifold edge a vertex can have an odd number of
    /// boundary edges (each end of an edge shared by three triangles has three), and then no
    /// closed walk uses every edge once: the walk still visits every edge of its component, but
    /// may pass some twice, and a step of it may join two vertices that share no boundary edge.
    /// Count loops there; do not integrate along them.
    pub fn boundary_loops(&self) -> &[Vec<u32>] {
        &self.boundary_loops
    }

    /// Per vertex: whether some face uses it.
    pub fn is_referenced(&self, v: usize) -> bool {
        self.vertex_component[v] != u32::MAX
    }

    /// Number of referenced vertices.
    pub fn n_referenced_vertices(&self) -> usize {
        self.n_vertices - self.problems.unreferenced_vertices.len()
    }

    /// Number of fans (edge-connected groups of faces) around each vertex; 1 on a manifold vertex.
    pub fn vertex_fans(&self) -> &[u32] {
        &self.vertex_fans
    }

    /// Euler characteristic χ = V − E + F over referenced vertices.
    pub fn euler_characteristic(&self) -> i64 {
        self.n_referenced_vertices() as i64 - self.n_edges() as i64 + self.n_faces() as i64
    }

    /// Number of connected components (vertices joined by faces).
    pub fn n_components(&self) -> usize {
        self.n_components
    }

    /// Component id of each vertex, `None` for an unreferenced vertex.
    pub fn vertex_component(&self, v: usize) -> Option<usize> {
        let c = self.vertex_component[v];
        (c != u32::MAX).then_some(c as usize)
    }

    /// Counts, manifoldness and orientation of each component.
    pub fn components(&self) -> Vec<Component> {
        let mut comps = vec![
            Component {
                vertices: 0,
                edges: 0,
                faces: 0,
                boundary_edges: 0,
                manifold: true,
                oriented: true,
            };
            self.n_components
        ];
        for v in 0..self.n_vertices {
            if let Some(c) = self.vertex_component(v) {
                comps[c].vertices += 1;
                if self.vertex_fans[v] > 1 {
                    comps[c].manifold = false;
                }
            }
        }
        for (e, &[a, _]) in self.edges.iter().enumerate() {
            let c = self.vertex_component[a as usize] as usize;
            comps[c].edges += 1;
            match self.edge_face_count(e) {
                1 => comps[c].boundary_edges += 1,
                2 => {}
                _ => comps[c].manifold = false,
            }
        }
        for &e in &self.problems.inconsistent_edges {
            let c = self.vertex_component[self.edges[e as usize][0] as usize] as usize;
            comps[c].oriented = false;
        }
        // Each face once, by its half-edge opposite corner 0.
        for (e, &[a, _]) in self.edges.iter().enumerate() {
            let c = self.vertex_component[a as usize] as usize;
            comps[c].faces += self
                .edge_half_edges(e)
                .iter()
                .filter(|&&h| h % 3 == 0)
                .count();
        }
        comps
    }

    /// Whether no edge is a boundary edge.
    pub fn is_closed(&self) -> bool {
        (0..self.n_edges())
            .into_par_iter()
            .with_min_len(4096)
            .all(|e| !self.is_boundary_edge(e))
    }

    /// The edges with three or more faces ([`Problems::non_manifold_edges`], without the
    /// duplicate-face search that [`Topology::problems`] makes the first time).
    pub fn non_manifold_edges(&self) -> &[u32] {
        &self.problems.non_manifold_edges
    }

    /// Whether there are no non-manifold edges or vertices.
    pub fn is_manifold(&self) -> bool {
        self.problems.non_manifold_edges.is_empty()
            && self.problems.non_manifold_vertices.is_empty()
    }

    /// Whether every two-face edge is traversed in opposite directions by its faces.
    pub fn is_oriented(&self) -> bool {
        self.problems.inconsistent_edges.is_empty()
    }

    /// Genus of the mesh when it is a single closed orientable manifold component, else `None`.
    pub fn genus(&self) -> Option<i64> {
        match self.components().as_slice() {
            [c] => c.genus(),
            _ => None,
        }
    }

    /// The combinatorial problems found (the duplicate faces are looked for on the first call:
    /// the jobs that never ask do not pay for them).
    pub fn problems(&self) -> &Problems {
        self.all_problems.get_or_init(|| Problems {
            duplicate_faces: self.duplicate_faces(),
            ..self.problems.clone()
        })
    }

    /// Faces with the vertex set of an earlier face (either orientation), looked for among the
    /// faces of their edge 0.
    ///
    /// Two faces have the same vertex multiset exactly when they have the same edge multiset
    /// (each vertex of a face lies on two of its three edges, a repeated one counted twice), so
    /// the faces' sorted edge ids are compared: no vertex indices needed.
    fn duplicate_faces(&self) -> Vec<u32> {
        let face_edges = self.face_edges();
        let key = |f: usize| {
            let mut k = face_edges[f];
            k.sort_unstable();
            k
        };
        (0..self.n_faces() as u32)
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&f| {
                let f = f as usize;
                let kf = key(f);
                self.edge_half_edges(kf[0] as usize).iter().any(|&h| {
                    let g = (h / 3) as usize;
                    g < f && key(g) == kf
                })
            })
            .collect()
    }

    /// For each vertex, the angle sum at which it is flat, Θ_v (radians):
    /// $\Theta_v = 2\pi - \tfrac{\pi}{2}\sum_{e \ni v} (2 - n_e)$ with `n_e` the number of faces of
    /// edge `e`.
    ///
    /// This is 2π at an interior vertex and π on a manifold boundary, and it extends to
    /// non-manifold vertices and edges so that $\sum_v (\Theta_v - \sum\theta) = 2\pi\chi$ holds
    /// exactly on every triangle soup (because $2E - 3F = \sum_e (2 - n_e)$). It is 0 at an
    /// unreferenced vertex.
    pub fn flat_angle_sums(&self) -> Vec<f64> {
        use std::f64::consts::PI;
        // 2π wherever every edge has two faces; the few other edges are then applied in edge
        // order, exactly as flat_angle_sums_of_faces does (subtracting zero changes nothing).
        let mut theta: Vec<f64> = (0..self.n_vertices)
            .into_par_iter()
            .with_min_len(4096)
            .map(|v| if self.is_referenced(v) { 0.0 } else { f64::NAN })
            .collect();
        let odd = self.edges_where(|e| self.edge_face_count(e) != 2);
        for e in odd {
            let [a, b] = self.edges[e as usize];
            let d = 0.5 * PI * (2.0 - self.edge_face_count(e as usize) as f64);
            theta[a as usize] -= d;
            theta[b as usize] -= d;
        }
        theta
            .par_iter_mut()
            .with_min_len(4096)
            .for_each(|t| *t = if t.is_nan() { 0.0 } else { *t + 2.0 * PI });
        theta
    }

    /// [`flat_angle_sums`](Self::flat_angle_sums) and the Euler characteristic of the sub-soup
    /// made of the faces `f` with `active(f)` (for example without dropped degenerate faces):
    /// edges and vertices count only through active faces, so that
    /// $\sum_v (\Theta_v - \sum\theta) = 2\pi\chi$ holds exactly for the faces that remain.
    ///
    /// Returns `(theta, chi)`; `theta` is 0 at a vertex no active face uses.
    pub fn flat_angle_sums_of_faces(&self, active: impl Fn(usize) -> bool) -> (Vec<f64>, i64) {
        use std::f64::consts::PI;
        let mut theta = vec![0.0; self.n_vertices];
        let mut used = vec![false; self.n_vertices];
        let (mut n_edges, mut n_faces) = (0i64, 0i64);
        for (e, &[a, b]) in self.edges.iter().enumerate() {
            let n = self
                .edge_half_edges(e)
                .iter()
                .filter(|&&h| active((h / 3) as usize))
                .count();
            if n == 0 {
                continue;
            }
            n_edges += 1;
            used[a as usize] = true;
            used[b as usize] = true;
            let d = 0.5 * PI * (2.0 - n as f64);
            theta[a as usize] -= d;
            theta[b as usize] -= d;
        }
        let mut n_vertices = 0i64;
        for (t, u) in theta.iter_mut().zip(&used) {
            if *u {
                *t += 2.0 * PI;
                n_vertices += 1;
            }
        }
        for f in 0..self.n_faces() {
            n_faces += active(f) as i64;
        }
        (theta, n_vertices - n_edges + n_faces)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::builtin::Builtin;
    use glam::DVec3;

    /// Around vertex 0, closed cones of the given face counts (each a fan of its own): the
    /// fans counted by bit masks (up to 32 corners) and by sorting (more) against the
    /// union-find over all corners, at the border between the two.
    #[test]
    fn fans_at_the_border_of_the_bit_mask_count() {
        for sizes in [
            &[16, 16][..],
            &[16, 17],
            &[3, 29],
            &[32],
            &[33],
            &[3, 3, 3, 3, 3, 3, 3, 4],
        ] {
            let mut pos = vec![DVec3::ZERO];
            let mut tris = Vec::new();
            for (c, &m) in sizes.iter().enumerate() {
                let first = pos.len() as u32;
                for i in 0..m {
                    let a = 2.0 * std::f64::consts::PI * i as f64 / m as f64;
                    pos.push(DVec3::new(a.cos(), a.sin(), 1.0 + c as f64));
                    tris.push([0, first + i, first + (i + 1) % m]);
                }
            }
            let mesh = TriMesh::new(pos, tris).unwrap();
            let t = Topology::new(&mesh);
            assert_eq!(t.vertex_fans()[0] as usize, sizes.len(), "{sizes:?}");
            assert_eq!(
                t.vertex_fans(),
                t.fans_by_union_find(&mesh.triangles),
                "{sizes:?}"
            );
        }
    }

    /// The per-vertex count (fast path) and the union-find count the same fans wherever the
    /// fast path applies (no repeated index), non-manifold edges included.
    #[test]
    fn local_fans_match_union_find() {
        let mut meshes: Vec<TriMesh> = [
            "icosphere:2",
            "torus:12x7",
            "cylinder:9x4",
            "grid:5",
            "cube",
            "tetrahedron",
        ]
        .iter()
        .map(|s| Builtin::parse(s).unwrap().unwrap().mesh())
        .collect();
        // Two tetrahedra sharing vertex 0 (two closed fans there), and two triangles touching
        // at one vertex (two open fans), with an unreferenced vertex.
        let tet = Builtin::parse("tetrahedron").unwrap().unwrap().mesh();
        let mut pos = tet.positions.clone();
        pos.extend(tet.positions[1..].iter().map(|p| *p + DVec3::X * 5.0));
        let mut tris = tet.triangles.clone();
        tris.extend(
            tet.triangles
                .iter()
                .map(|t| t.map(|v| if v == 0 { 0 } else { v + 3 })),
        );
        meshes.push(TriMesh::new(pos, tris).unwrap());
        let pos = (0..6)
            .map(|i| DVec3::new(i as f64, (i * i) as f64, 0.0))
            .collect();
        meshes.push(TriMesh::new(pos, vec![[0, 1, 2], [0, 3, 4]]).unwrap());
        // Three faces on edge (0, 1) (non-manifold edge) and a free-standing face.
        let pos = (0..8)
            .map(|i| DVec3::new(i as f64, (i % 3) as f64, (i * i % 5) as f64))
            .collect();
        let tris = vec![[0, 1, 2], [1, 0, 3], [0, 1, 4], [5, 6, 7]];
        meshes.push(TriMesh::new(pos, tris).unwrap());
        // Two closed fans of 30 faces each around vertex 0 (more corners than the pairwise
        // path handles: the sorted path), one open fan of 3 faces around vertex 61.
        let mut pos = vec![DVec3::ZERO];
        let mut tris = Vec::new();
        for ring in 0..2u32 {
            for i in 0..30u32 {
                let a = 2.0 * std::f64::consts::PI * i as f64 / 30.0;
                let z = if ring == 0 { 1.0 } else { -1.0 };
                pos.push(DVec3::new(a.cos(), a.sin(), z));
                tris.push([0, 1 + 30 * ring + i, 1 + 30 * ring + (i + 1) % 30]);
            }
        }
        pos.extend((0..5).map(|i| DVec3::new(3.0 + i as f64, (i * i) as f64, 1.0)));
        tris.extend([[61, 62, 63], [61, 63, 64], [61, 64, 65]]);
        meshes.push(TriMesh::new(pos, tris).unwrap());
        for (i, m) in meshes.iter().enumerate() {
            let t = Topology::new(m);
            assert!(t.problems.repeated_index_faces.is_empty());
            assert_eq!(
                t.vertex_fans(),
                t.fans_by_union_find(&m.triangles),
                "mesh {i}"
            );
        }
        let bowtie = Topology::new(&meshes[6]);
        assert_eq!(bowtie.vertex_fans()[0], 2);
        assert_eq!(bowtie.problems().non_manifold_vertices, vec![0]);
        let touching = Topology::new(&meshes[7]);
        assert_eq!(touching.vertex_fans()[0], 2);
        assert_eq!(touching.problems().unreferenced_vertices, vec![5]);
        let fin = Topology::new(&meshes[8]);
        assert_eq!(fin.problems().non_manifold_edges.len(), 1);
        assert_eq!(fin.vertex_fans()[..5], [1, 1, 1, 1, 1]);
        assert_eq!(fin.n_components(), 2);
        let cones = Topology::new(&meshes[9]);
        assert_eq!(cones.vertex_fans()[0], 2);
        assert_eq!(cones.vertex_fans()[61], 1);
        assert_eq!(cones.problems().non_manifold_vertices, vec![0]);
        assert_eq!(cones.n_components(), 2);
    }
}

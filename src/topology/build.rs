//! Building a [`Topology`]: the 3F corners grouped by vertex (a counting sort, with the faces'
//! edge signs, repeated indices and unreferenced vertices found on the way), then each vertex's
//! edges to higher vertices read off its corners, in parallel blocks of vertices joined in
//! order, and the components and boundary loops that follow.

use super::fans::link_components;
use super::union_find::{ConcurrentUnionFind, UnionFind};
use super::{Problems, Topology, half_edge_ends};
use crate::mesh::TriMesh;
use crate::slices::{concat_parallel, filled, split_lengths};
use rayon::prelude::*;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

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
/// single block is moved), their problems appended to `problems` with global ids. The offsets
/// are empty where every edge has two half-edges ([`Topology::edge_half_edges`] implies them).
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
    // Where every edge has two half-edges, no block stored offsets, and none are made.
    let implied = blocks.iter().all(|b| b.offsets.is_empty());
    if blocks.len() == 1 {
        let b = blocks.into_iter().next().expect("one block");
        let mut offsets = b.offsets;
        if !implied {
            offsets.push(nc as u32);
        }
        return (b.edges, offsets, b.corners);
    }
    let edges = concat_parallel(&blocks.iter().map(|b| &b.edges[..]).collect::<Vec<_>>());
    let corners = concat_parallel(&blocks.iter().map(|b| &b.corners[..]).collect::<Vec<_>>());
    if implied {
        return (edges, Vec::new(), corners);
    }
    // The offsets also shift by the corners of the earlier blocks; a block that stored none
    // has two half-edges at every edge.
    let mut offsets = filled(ne + 1, 0u32);
    offsets[ne] = nc as u32;
    let pieces = split_lengths(&mut offsets, blocks.iter().map(|b| b.edges.len()));
    blocks
        .par_iter()
        .zip(base.par_iter())
        .zip(pieces)
        .for_each(|((b, &(_, k0)), o)| {
            if b.offsets.is_empty() {
                for (i, o) in o.iter_mut().enumerate() {
                    *o = (2 * i + k0) as u32;
                }
            } else {
                for (o, &x) in o.iter_mut().zip(&b.offsets) {
                    *o = x + k0 as u32;
                }
            }
        });
    (edges, offsets, corners)
}

/// The atomics' values as plain integers, without a copy.
pub(super) fn into_plain(v: Vec<[AtomicU32; 3]>) -> Vec<[u32; 3]> {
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
    /// Start of each edge's half-edges in `corners`; empty while every edge of the block has
    /// two (edge `i`'s start at `2i`), as on a closed manifold surface.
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
            offsets: Vec::new(),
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
            let start = self.corners.len() as u32;
            let first = i;
            while i < local.len() && (local[i].0 >> 32) as u32 == hi {
                let h = local[i].0 as u32;
                self.corners.push(h);
                i += 1;
            }
            if !self.offsets.is_empty() {
                self.offsets.push(start);
            } else if i - first != 2 {
                // The block's first edge without two half-edges: the offsets so far were
                // implied (2 per edge), now they are stored.
                self.offsets.reserve(self.edges.capacity());
                self.offsets.extend((0..e).map(|j| 2 * j));
                self.offsets.push(start);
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::builtin::Builtin;

    /// A closed manifold surface stores no edge offsets (each edge's two half-edges are at
    /// `2e`), on one thread and on several (every block implied); with one face removed they
    /// are stored, the blocks that had two half-edges everywhere filled in. tests/topology.rs
    /// checks every edge's half-edges against their definition in both cases.
    #[test]
    fn edge_offsets_are_implied_on_closed_surfaces_only() {
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut m = Builtin::parse("torus:40x30").unwrap().unwrap().mesh();
            let closed = pool.install(|| Topology::new(&m));
            assert!(closed.edge_offsets.is_empty(), "{threads} threads");
            assert_eq!(closed.edge_half_edges(7).len(), 2);
            assert_eq!(closed.edge_face_count(closed.edges.len() - 1), 2);
            m.triangles.pop();
            let open = pool.install(|| Topology::new(&m));
            assert_eq!(open.edge_offsets.len(), open.edges.len() + 1);
            assert_eq!(open.boundary_edges().len(), 3);
            let ones = (0..open.edges.len())
                .filter(|&e| open.edge_face_count(e) == 1)
                .count();
            assert_eq!(ones, 3, "{threads} threads");
        }
    }
}

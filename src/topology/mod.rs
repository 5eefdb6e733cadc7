//! Combinatorial structure of a triangle mesh, computed once and reused by everything after it.
//!
//! Conventions (fixed across hodge):
//! - edges are stored once, sorted lexicographically, each oriented from the lower to the higher
//!   vertex index: `edges[e] = [tail, head]` with `tail < head` (`tail == head` only on a face
//!   with a repeated vertex index);
//! - edge `k` of a face is the one *opposite* corner `k`: it joins corners `k+1` and `k+2`
//!   (mod 3), so the cotangent of the angle at corner `k` weights `face_edges[f][k]`;
//! - `face_edge_signs[f][k]` is +1 when the face traverses its edge `k` (from corner `k+1` to
//!   corner `k+2`) from tail to head, −1 otherwise. These are the entries of d1.
//!
//! Construction is a counting sort of the 3F half-edges by their lower vertex followed by tiny
//! per-vertex sorts, O(F) with no per-edge allocation.

mod union_find;

use crate::mesh::TriMesh;
use rayon::prelude::*;
use union_find::UnionFind;

/// The combinatorics of a [`TriMesh`]: edges, incidences, boundary, components and problems.
#[derive(Debug, Clone)]
pub struct Topology {
    n_vertices: usize,
    /// Unique undirected edges, `[tail, head]` with `tail < head`, sorted lexicographically.
    pub edges: Vec<[u32; 2]>,
    /// For each face, its edge opposite corner `k`.
    pub face_edges: Vec<[u32; 3]>,
    /// For each face, +1/−1: whether it traverses edge `k` from tail to head.
    pub face_edge_signs: Vec<[i8; 3]>,
    /// CSR offsets into `edge_corners` (length E + 1).
    edge_offsets: Vec<u32>,
    /// Half-edges `3f + k` (face `f`, opposite corner `k`) grouped by edge.
    edge_corners: Vec<u32>,
    /// Number of faces each vertex belongs to (0 for an unreferenced vertex).
    vertex_face_count: Vec<u32>,
    /// Number of fans (edge-connected groups of incident faces) at each vertex.
    vertex_fans: Vec<u32>,
    /// Component id of each vertex (`u32::MAX` for unreferenced vertices).
    vertex_component: Vec<u32>,
    n_components: usize,
    /// Boundary loops as ordered vertex cycles.
    boundary_loops: Vec<Vec<u32>>,
    problems: Problems,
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

impl Topology {
    /// Build the topology of `mesh` (indices must be in range, as [`TriMesh::new`] checks).
    pub fn new(mesh: &TriMesh) -> Topology {
        let nv = mesh.n_vertices();
        let nf = mesh.n_faces();
        let tris = &mesh.triangles;

        // Counting sort of half-edges by their lower vertex.
        let mut start = vec![0u32; nv + 1];
        for t in tris {
            for k in 0..3 {
                let (a, b) = half_edge_ends(t, k);
                start[a.min(b) as usize + 1] += 1;
            }
        }
        for v in 0..nv {
            start[v + 1] += start[v];
        }
        let mut fill = start.clone();
        let mut bucket: Vec<(u32, u32)> = vec![(0, 0); 3 * nf]; // (higher vertex, half-edge)
        for (f, t) in tris.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = half_edge_ends(t, k);
                let slot = &mut fill[a.min(b) as usize];
                bucket[*slot as usize] = (a.max(b), (3 * f + k) as u32);
                *slot += 1;
            }
        }
        drop(fill);

        // Sort each (small) bucket by (higher vertex, half-edge), then group into edges.
        let mut edges: Vec<[u32; 2]> = Vec::with_capacity(3 * nf / 2 + 16);
        let mut edge_offsets: Vec<u32> = Vec::with_capacity(3 * nf / 2 + 17);
        let mut edge_corners: Vec<u32> = Vec::with_capacity(3 * nf);
        let mut face_edges = vec![[0u32; 3]; nf];
        for v in 0..nv {
            let b = &mut bucket[start[v] as usize..start[v + 1] as usize];
            if b.len() > 1 {
                b.sort_unstable();
            }
            let mut i = 0;
            while i < b.len() {
                let hi = b[i].0;
                let e = edges.len() as u32;
                edges.push([v as u32, hi]);
                edge_offsets.push(edge_corners.len() as u32);
                while i < b.len() && b[i].0 == hi {
                    let h = b[i].1;
                    edge_corners.push(h);
                    face_edges[(h / 3) as usize][(h % 3) as usize] = e;
                    i += 1;
                }
            }
        }
        edge_offsets.push(edge_corners.len() as u32);
        drop(bucket);
        drop(start);

        let face_edge_signs: Vec<[i8; 3]> = tris
            .par_iter()
            .map(|t| {
                [0, 1, 2].map(|k| {
                    let (a, b) = half_edge_ends(t, k);
                    if a <= b { 1 } else { -1 }
                })
            })
            .collect();

        let mut topo = Topology {
            n_vertices: nv,
            edges,
            face_edges,
            face_edge_signs,
            edge_offsets,
            edge_corners,
            vertex_face_count: Vec::new(),
            vertex_fans: Vec::new(),
            vertex_component: Vec::new(),
            n_components: 0,
            boundary_loops: Vec::new(),
            problems: Problems::default(),
        };
        topo.analyse(mesh);
        topo
    }

    fn analyse(&mut self, mesh: &TriMesh) {
        let nv = self.n_vertices;
        let tris = &mesh.triangles;
        let mut problems = Problems::default();

        // Vertex use, repeated indices.
        let mut vertex_face_count = vec![0u32; nv];
        for (f, t) in tris.iter().enumerate() {
            for &v in t {
                vertex_face_count[v as usize] += 1;
            }
            if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                problems.repeated_index_faces.push(f as u32);
            }
        }
        problems.unreferenced_vertices = (0..nv as u32)
            .filter(|&v| vertex_face_count[v as usize] == 0)
            .collect();

        // Edge problems, and fans: corners of one vertex joined across each shared edge.
        for e in 0..self.edges.len() {
            let hs = self.edge_half_edges(e);
            if hs.len() >= 3 {
                problems.non_manifold_edges.push(e as u32);
            } else if hs.len() == 2 && self.half_edge_sign(hs[0]) == self.half_edge_sign(hs[1]) {
                problems.inconsistent_edges.push(e as u32);
            }
        }
        let vertex_fans =
            if problems.non_manifold_edges.is_empty() && problems.repeated_index_faces.is_empty() {
                self.fans_by_walking(tris)
            } else {
                self.fans_by_union_find(tris)
            };
        problems.non_manifold_vertices = (0..nv as u32)
            .filter(|&v| vertex_fans[v as usize] > 1)
            .collect();

        // Duplicate faces share all three edges; look among the faces of edge 0.
        problems.duplicate_faces = (0..tris.len() as u32)
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&f| {
                let f = f as usize;
                let mut key = tris[f];
                key.sort_unstable();
                let e = self.face_edges[f][0] as usize;
                self.edge_half_edges(e).iter().any(|&h| {
                    let g = (h / 3) as usize;
                    if g >= f {
                        return false;
                    }
                    let mut kg = tris[g];
                    kg.sort_unstable();
                    kg == key
                })
            })
            .collect();

        // Components over vertices.
        let mut uf = UnionFind::new(nv);
        for t in tris {
            uf.union(t[0] as usize, t[1] as usize);
            uf.union(t[0] as usize, t[2] as usize);
        }
        let mut vertex_component = vec![u32::MAX; nv];
        let mut root_id = vec![u32::MAX; nv];
        let mut n_components = 0usize;
        for v in 0..nv {
            if vertex_face_count[v] == 0 {
                continue;
            }
            let r = uf.find(v);
            if root_id[r] == u32::MAX {
                root_id[r] = n_components as u32;
                n_components += 1;
            }
            vertex_component[v] = root_id[r];
        }

        self.vertex_face_count = vertex_face_count;
        self.vertex_fans = vertex_fans;
        self.vertex_component = vertex_component;
        self.n_components = n_components;
        self.problems = problems;
        self.boundary_loops = self.trace_boundary_loops(tris);
    }

    #[inline]
    fn half_edge_sign(&self, h: u32) -> i8 {
        self.face_edge_signs[(h / 3) as usize][(h % 3) as usize]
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

    /// Fans per vertex when every edge has at most two faces and no face repeats an index (the
    /// common case): each corner's fan is then a path or a cycle of corners, walked in both
    /// directions across the edges at the vertex. Same result as
    /// [`fans_by_union_find`](Self::fans_by_union_find), with one flag per corner instead of
    /// the union-find's two words per corner and its scattered finds.
    fn fans_by_walking(&self, tris: &[[u32; 3]]) -> Vec<u32> {
        let mut vertex_fans = vec![0u32; self.n_vertices];
        let mut seen = vec![false; 3 * tris.len()];
        for f in 0..tris.len() {
            for k in 0..3 {
                if seen[3 * f + k] {
                    continue;
                }
                seen[3 * f + k] = true;
                let v = tris[f][k];
                vertex_fans[v as usize] += 1;
                // The two edges at corner k are those opposite corners k+1 and k+2.
                for side in [1, 2] {
                    let (mut g, mut c) = (f, (k + side) % 3); // cross the edge opposite c of g
                    loop {
                        let e = self.face_edges[g][c] as usize;
                        let hs = self.edge_half_edges(e);
                        if hs.len() != 2 {
                            break;
                        }
                        let me = (3 * g + c) as u32;
                        let h = if hs[0] == me { hs[1] } else { hs[0] };
                        let (g2, c2) = ((h / 3) as usize, (h % 3) as usize);
                        let t = &tris[g2];
                        let kv = if t[0] == v {
                            0
                        } else if t[1] == v {
                            1
                        } else {
                            2
                        };
                        if seen[3 * g2 + kv] {
                            break; // the fan closed into a cycle
                        }
                        seen[3 * g2 + kv] = true;
                        // Leave g2 through its other edge at v: opposite neither kv nor c2.
                        g = g2;
                        c = 3 - kv - c2;
                    }
                }
            }
        }
        vertex_fans
    }

    /// Walk boundary half-edges (in their face's direction where possible) into vertex cycles.
    fn trace_boundary_loops(&self, tris: &[[u32; 3]]) -> Vec<Vec<u32>> {
        let nv = self.n_vertices;
        // Directed boundary half-edges (from, to, edge).
        let bd: Vec<(u32, u32, u32)> = (0..self.edges.len())
            .filter(|&e| self.edge_half_edges(e).len() == 1)
            .map(|e| {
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
        self.face_edges.len()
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
        (0..self.n_edges() as u32)
            .filter(|&e| self.is_boundary_edge(e as usize))
            .collect()
    }

    /// Per vertex: whether it lies on a boundary edge.
    pub fn boundary_vertices(&self) -> Vec<bool> {
        let mut b = vec![false; self.n_vertices];
        for (e, &[u, v]) in self.edges.iter().enumerate() {
            if self.is_boundary_edge(e) {
                b[u as usize] = true;
                b[v as usize] = true;
            }
        }
        b
    }

    /// Boundary loops: the connected components of the boundary-edge graph, each as one closed
    /// walk through all its edges (an ordered vertex cycle; the first vertex is not repeated at
    /// the end). Where two boundary fans touch at a non-manifold vertex, the walk passes that
    /// vertex more than once.
    pub fn boundary_loops(&self) -> &[Vec<u32>] {
        &self.boundary_loops
    }

    /// Per vertex: whether some face uses it.
    pub fn is_referenced(&self, v: usize) -> bool {
        self.vertex_face_count[v] > 0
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
        for fe in &self.face_edges {
            let c = self.vertex_component[self.edges[fe[0] as usize][0] as usize] as usize;
            comps[c].faces += 1;
        }
        comps
    }

    /// Whether no edge is a boundary edge.
    pub fn is_closed(&self) -> bool {
        (0..self.n_edges()).all(|e| !self.is_boundary_edge(e))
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

    /// The combinatorial problems found.
    pub fn problems(&self) -> &Problems {
        &self.problems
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
        self.flat_angle_sums_of_faces(|_| true).0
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

    /// The walk (fast path) and the union-find count the same fans wherever the walk applies.
    #[test]
    fn fan_walk_matches_union_find() {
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
        for (i, m) in meshes.iter().enumerate() {
            let t = Topology::new(m);
            assert!(t.problems.non_manifold_edges.is_empty());
            assert_eq!(
                t.fans_by_walking(&m.triangles),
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
    }
}

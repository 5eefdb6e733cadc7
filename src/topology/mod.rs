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
//! in parallel blocks of vertices with a result that does not depend on the thread count
//! (`build.rs`); the fans around each vertex are counted on the way (`fans.rs`), and the
//! boundary loops traced after (`boundary.rs`). This file holds the type and its queries.

mod boundary;
mod build;
mod fans;
mod union_find;

use rayon::prelude::*;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU32, Ordering::Relaxed};

/// The combinatorics of a [`TriMesh`](crate::mesh::TriMesh): edges, incidences, boundary,
/// components and problems.
#[derive(Debug, Clone)]
pub struct Topology {
    n_vertices: usize,
    /// Unique undirected edges, `[tail, head]` with `tail < head`, sorted lexicographically.
    pub edges: Vec<[u32; 2]>,
    /// For each face, its edge opposite corner `k`: built on first use ([`Topology::face_edges`]).
    face_edges: OnceLock<Vec<[u32; 3]>>,
    /// For each face, +1/−1: whether it traverses edge `k` from tail to head.
    pub face_edge_signs: Vec<[i8; 3]>,
    /// CSR offsets into `edge_corners` (length E + 1), or empty where every edge has two
    /// half-edges (edge `e`'s at `2e..2e + 2`: a closed manifold surface, 9 MB fewer at 1.5M
    /// triangles).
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

impl Topology {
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
            build::into_plain(fe)
        })
    }

    /// Half-edges `3f + k` of edge `e`: face `f` has `e` opposite its corner `k`.
    #[inline]
    pub fn edge_half_edges(&self, e: usize) -> &[u32] {
        if self.edge_offsets.is_empty() {
            &self.edge_corners[2 * e..2 * e + 2]
        } else {
            &self.edge_corners[self.edge_offsets[e] as usize..self.edge_offsets[e + 1] as usize]
        }
    }

    /// Number of faces incident to edge `e`.
    #[inline]
    pub fn edge_face_count(&self, e: usize) -> usize {
        self.edge_half_edges(e).len()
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

//! Fans: the connected pieces of the faces around a vertex (one on a manifold vertex, closed
//! or open), counted from each vertex's corners while the topology is built, or by a
//! union-find over all corners where a face repeats an index.

use super::Topology;
use super::union_find::UnionFind;

/// Number of fans at a vertex from its corners `[a, b, _]` (the two other vertices of each
/// face at the vertex): the connected components of its corners, two corners being joined when
/// they share a neighbour (that is, an edge at the vertex). Exactly the fans
/// [`Topology::fans_by_union_find`] counts, for faces without a repeated index.
pub(super) fn link_components(
    cs: &[[u32; 3]],
    scratch: &mut Vec<(u32, u32)>,
    uf: &mut UnionFind,
) -> u32 {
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

impl Topology {
    /// Fans per vertex on any soup: union-find over the 3F corners, joining the corners of one
    /// vertex across every shared edge.
    pub(super) fn fans_by_union_find(&self, tris: &[[u32; 3]]) -> Vec<u32> {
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::TriMesh;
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

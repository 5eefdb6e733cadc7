//! The input's own gluing and the intrinsic tufted cover of Sharp and Crane 2020 (§4.3).

use super::triangulation::{IntrinsicTriangulation, UNGLUED};
use crate::geometry::triangle::norm;
use crate::mesh::TriMesh;
use crate::topology::Topology;
use glam::DVec3;

/// The length of every edge of `topo`, $\lVert p_{\text{head}} - p_{\text{tail}}\rVert$.
pub fn edge_lengths(mesh: &TriMesh, topo: &Topology) -> Vec<f64> {
    topo.edges
        .iter()
        .map(|&[a, b]| norm(mesh.positions[b as usize] - mesh.positions[a as usize]))
        .collect()
}

/// The mesh as an intrinsic triangulation with its own gluing: the two sides of an edge with
/// exactly two faces that traverse it in opposite directions are glued; every other edge
/// (boundary, non-manifold, or between inconsistently oriented faces) is left unglued, so it
/// never flips. `lengths` has one entry per edge of `topo`.
pub fn mesh_triangulation(
    mesh: &TriMesh,
    topo: &Topology,
    lengths: &[f64],
) -> IntrinsicTriangulation {
    let nf = mesh.n_faces();
    let mut side_lengths = vec![0.0; 3 * nf];
    for (f, fe) in topo.face_edges().iter().enumerate() {
        for k in 0..3 {
            side_lengths[3 * f + k] = lengths[fe[k] as usize];
        }
    }
    let mut twins = vec![UNGLUED; 3 * nf];
    for e in 0..topo.n_edges() {
        if let Some([h1, h2]) = glued_sides(topo, e) {
            twins[h1 as usize] = h2;
            twins[h2 as usize] = h1;
        }
    }
    IntrinsicTriangulation::from_parts(
        mesh.n_vertices(),
        mesh.triangles.clone(),
        side_lengths,
        twins,
    )
}

/// Whether [`mesh_triangulation`] glues every edge: each edge has exactly two faces, in
/// different faces' sides, traversing it in opposite directions (a closed, consistently oriented
/// surface whose edges are all manifold; vertices may still be non-manifold). Then the
/// [`tufted_cover`] is the mesh and its mirror image with no edge between them.
pub fn glued_everywhere(topo: &Topology) -> bool {
    (0..topo.n_edges()).all(|e| glued_sides(topo, e).is_some())
}

/// The two half-edges of edge `e` when [`mesh_triangulation`] glues them: exactly two, in
/// different faces, traversing the edge in opposite directions.
fn glued_sides(topo: &Topology, e: usize) -> Option<[u32; 2]> {
    match *topo.edge_half_edges(e) {
        [h1, h2] => {
            let (f1, k1) = (h1 as usize / 3, h1 as usize % 3);
            let (f2, k2) = (h2 as usize / 3, h2 as usize % 3);
            (f1 != f2 && topo.face_edge_signs[f1][k1] != topo.face_edge_signs[f2][k2])
                .then_some([h1, h2])
        }
        _ => None,
    }
}

/// The corner of the back copy that holds front corner `k` (the back face is `[c0, c2, c1]`).
const BACK_CORNER: [usize; 3] = [0, 2, 1];

/// The intrinsic tufted cover: every face `f` twice, the front `f` as given and the back
/// `F + f` with reversed orientation, glued around every edge in the order in which its faces
/// lie around it in space, so the cover is a closed oriented surface on the same vertices.
///
/// Around an edge (tail → head), the faces are sorted by the angle of their opposite corners in
/// a tangent basis $(x, y)$ of the edge direction $n$ with $x \times y = n$, decreasing, and the
/// copy of face $s_i$ that runs head → tail is glued to the copy of face $s_{i+1}$ (cyclically)
/// that runs tail → head: the construction of geometry-central's `buildIntrinsicTuftedCover`
/// (which picks the basis the same way). A boundary edge glues a face's front to its back; an
/// interior manifold edge of an oriented mesh glues fronts to fronts and backs to backs (the
/// cover is then two copies of the mesh). `lengths` has one entry per edge of `topo`.
pub fn tufted_cover(mesh: &TriMesh, topo: &Topology, lengths: &[f64]) -> IntrinsicTriangulation {
    let nf = mesh.n_faces();
    let mut faces = Vec::with_capacity(2 * nf);
    faces.extend_from_slice(&mesh.triangles);
    faces.extend(mesh.triangles.iter().map(|&[a, b, c]| [a, c, b]));
    let mut side_lengths = vec![0.0; 6 * nf];
    for (f, fe) in topo.face_edges().iter().enumerate() {
        for k in 0..3 {
            let l = lengths[fe[k] as usize];
            side_lengths[3 * f + k] = l;
            side_lengths[3 * (nf + f) + BACK_CORNER[k]] = l;
        }
    }
    let mut twins = vec![UNGLUED; 6 * nf];
    let mut around: Vec<(f64, u32)> = Vec::new();
    for e in 0..topo.n_edges() {
        let [ta, tb] = topo.edges[e];
        let hs = topo.edge_half_edges(e);
        if hs.is_empty() {
            continue;
        }
        around.clear();
        if hs.len() <= 2 {
            // One or two faces: every cyclic order is the same gluing (no angles needed).
            around.extend(hs.iter().map(|&h| (0.0, h)));
        } else {
            sort_around(mesh, [ta, tb], hs, &mut around);
        }
        // The copies of front side h: the front runs tail → head when its sign is +1.
        let copy = |h: u32, tail_to_head: bool| -> u32 {
            let (f, k) = (h as usize / 3, h as usize % 3);
            let forward = topo.face_edge_signs[f][k] > 0;
            if forward == tail_to_head {
                h
            } else {
                (3 * (nf + f) + BACK_CORNER[k]) as u32
            }
        };
        let m = around.len();
        for i in 0..m {
            let a = copy(around[i].1, false);
            let b = copy(around[(i + 1) % m].1, true);
            twins[a as usize] = b;
            twins[b as usize] = a;
        }
    }
    IntrinsicTriangulation::from_parts(mesh.n_vertices(), faces, side_lengths, twins)
}

/// The half-edges `hs` of the edge `[ta, tb]` with their faces' angles around it, sorted by
/// the angle of their opposite corners in the tangent basis of the edge, decreasing (ties by
/// half-edge).
fn sort_around(mesh: &TriMesh, [ta, tb]: [u32; 2], hs: &[u32], around: &mut Vec<(f64, u32)>) {
    let p_tail = mesh.positions[ta as usize];
    let (bx, by) = tangent_basis(mesh.positions[tb as usize] - p_tail);
    around.extend(hs.iter().map(|&h| {
        let (f, k) = (h as usize / 3, h as usize % 3);
        let out = (mesh.positions[mesh.triangles[f][k] as usize] - p_tail).normalize_or_zero();
        (by.dot(out).atan2(bx.dot(out)), h)
    }));
    around.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
}

/// geometry-central's `Vector3::buildTangentBasis`: $x = t \times n / \lVert\cdot\rVert$ with
/// $t = e_x$ (or $e_y$ when $n$ is within 0.9 of $e_x$), $y = n \times x$.
fn tangent_basis(v: DVec3) -> (DVec3, DVec3) {
    let n = v.normalize_or_zero();
    let t = if n.dot(DVec3::X).abs() > 0.9 {
        DVec3::Y
    } else {
        DVec3::X
    };
    let x = t.cross(n).normalize_or_zero();
    let y = n.cross(x).normalize_or_zero();
    (x, y)
}

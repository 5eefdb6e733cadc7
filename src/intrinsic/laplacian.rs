//! L and the barycentric mass of an intrinsic triangulation.

use super::triangulation::{
    IntrinsicTriangulation, cotangents_from_lengths, double_area_from_lengths,
};
use crate::operators::SparseMatrix;
use crate::operators::assemble::PairCounter;

/// The cotan Laplacian of `tri` times `scale` (V×V, weak, positive semidefinite): every edge
/// (two glued sides, or one unglued side) between vertices $i \ne j$ has the weight
/// $w = \tfrac12(\cot\alpha + \cot\beta)$ (one cotangent unglued), and
/// $L_{ij} = -\text{scale}\sum w$ over the intrinsic edges between $i$ and $j$ (more than one
/// after some flips), $L_{ii} = -\sum_{j\ne i} L_{ij}$; edges from a vertex to itself cancel.
/// Edges are taken in the order of their first side (face order) and summed in that order, so
/// the result does not depend on threads; symmetric bit for bit.
pub fn laplacian(tri: &IntrinsicTriangulation, scale: f64) -> SparseMatrix {
    let n = tri.n_vertices();
    let n_sides = 3 * tri.n_faces();
    // The half cotangent of every side, one cotangent computation per face.
    let mut half = vec![0.0f64; n_sides];
    for (f, h) in half.chunks_exact_mut(3).enumerate() {
        let l = tri.face_lengths(f);
        let cot = cotangents_from_lengths(l, double_area_from_lengths(l));
        for k in 0..3 {
            h[k] = 0.5 * cot[k];
        }
    }
    // An edge is met at its first side: an unglued side, or the lower of two glued ones.
    let edge_at = |s: usize| -> Option<(u32, u32, f64)> {
        let (a, b) = (tri.tail(s), tri.head(s));
        if a == b {
            return None;
        }
        match tri.twin(s) {
            None => Some((a, b, half[s])),
            Some(t) if t > s => Some((a, b, half[s] + half[t])),
            Some(_) => None,
        }
    };
    let mut counter = PairCounter::new(n);
    for s in 0..n_sides {
        if let Some((a, b, _)) = edge_at(s) {
            counter.count(a, b);
        }
    }
    let mut columns = counter.columns();
    for s in 0..n_sides {
        if let Some((a, b, w)) = edge_at(s) {
            columns.push(a, b, w);
        }
    }
    drop(half);
    columns.finish(scale)
}

/// The barycentric (lumped) mass times `scale`: every face gives a third of its area to each
/// of its corners (twice to a vertex at two corners), summed in face order.
pub fn barycentric_mass(tri: &IntrinsicTriangulation, scale: f64) -> Vec<f64> {
    let mut m = vec![0.0; tri.n_vertices()];
    for (f, c) in tri.faces().iter().enumerate() {
        let third = tri.double_area(f) / 6.0;
        for &v in c {
            m[v as usize] += third;
        }
    }
    for x in &mut m {
        *x *= scale;
    }
    m
}

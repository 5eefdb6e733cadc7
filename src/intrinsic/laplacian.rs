//! L of an intrinsic triangulation (its masses are in [`super::mass`]).

use super::triangulation::IntrinsicTriangulation;
use crate::operators::SparseMatrix;
use crate::operators::assemble::{PairCounter, Room};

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
        h.copy_from_slice(&tri.half_cotangents(f));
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
    let mut columns = counter
        .columns::<usize>(Room::EveryPair)
        .expect("usize holds every entry");
    for s in 0..n_sides {
        if let Some((a, b, w)) = edge_at(s) {
            columns.push(a, b, w);
        }
    }
    drop(half);
    columns.finish(scale)
}

//! Intrinsic Delaunay by edge flips on edge lengths (Bobenko and Springborn 2007; Fisher,
//! Springborn, Schröder and Bobenko 2007).

use super::triangulation::{IntrinsicTriangulation, UNGLUED};
use crate::error::{Error, Result};
use std::collections::VecDeque;

/// Flip every glued edge whose cotan weight $\tfrac12(\cot\alpha+\cot\beta)$ is below
/// `-tolerance` (opposite angles summing to more than π) until none is; return the number of
/// flips.
///
/// A FIFO queue holds every glued edge in the order of first appearance in the faces (face 0's
/// sides first), so the sequence of flips depends on the face order only, not on vertex labels
/// or threads; after a flip the four outer sides of the quadrilateral are queued (as
/// geometry-central's `flipToDelaunay` does). Unglued sides never flip; an edge whose two sides
/// lie in one face is not flipped either. Lengths of the faces must be valid triangles
/// ([`IntrinsicTriangulation::degenerate_faces`] empty); flips keep them valid.
///
/// Ties: an edge with $-\text{tolerance} \le w < 0$ stays, so a co-circular quadrilateral
/// keeps whichever diagonal it has when the queue reaches it.
///
/// # Errors
/// [`Error::Numerical`] if the flips do not end within $100E + 1000$ flips (which exact
/// arithmetic rules out; a guard against a rounding loop).
pub fn flip_to_delaunay(tri: &mut IntrinsicTriangulation, tolerance: f64) -> Result<usize> {
    let n_sides = 3 * tri.n_faces();
    let mut edge_of_side = vec![UNGLUED; n_sides];
    let mut edge_side: Vec<u32> = Vec::with_capacity(n_sides / 2);
    for s in 0..n_sides {
        if let Some(t) = tri.twin(s)
            && t > s
        {
            let e = edge_side.len() as u32;
            edge_of_side[s] = e;
            edge_of_side[t] = e;
            edge_side.push(s as u32);
        }
    }
    let n_edges = edge_side.len();
    // Every edge's weight before any flip, from one cotangent computation per face (the queue
    // below would otherwise compute each face's three times, once per side); an edge reads it
    // while neither of its faces has been flipped. The same formula on the same lengths, so the
    // same bits as `side_weight(s) + side_weight(t)`.
    let mut weight = vec![0.0f64; n_edges];
    for f in 0..tri.n_faces() {
        for (k, h) in tri.half_cotangents(f).into_iter().enumerate() {
            let e = edge_of_side[3 * f + k];
            if e != UNGLUED {
                weight[e as usize] += h;
            }
        }
    }
    let mut flipped_face = vec![false; tri.n_faces()];
    let mut queue: VecDeque<u32> = (0..n_edges as u32).collect();
    let mut in_queue = vec![true; n_edges];
    let limit = 100 * n_edges + 1000;
    let mut flips = 0usize;
    let mut moves = [(0usize, 0usize); 4];
    while let Some(e) = queue.pop_front() {
        in_queue[e as usize] = false;
        let s = edge_side[e as usize] as usize;
        let Some(t) = tri.twin(s) else { continue };
        if s / 3 == t / 3 {
            continue;
        }
        let w = if flipped_face[s / 3] || flipped_face[t / 3] {
            tri.side_weight(s) + tri.side_weight(t)
        } else {
            weight[e as usize]
        };
        if w >= -tolerance || w.is_nan() {
            continue;
        }
        let new_length = tri.flipped_length(s, t);
        if !new_length.is_finite() {
            continue;
        }
        let mut m = 0;
        tri.flip(s, t, new_length, |o, n| {
            moves[m] = (o, n);
            m += 1;
        });
        let saved = moves.map(|(o, _)| edge_of_side[o]);
        for (&(_, n), &edge) in moves.iter().zip(&saved) {
            edge_of_side[n] = edge;
            if edge != UNGLUED {
                edge_side[edge as usize] = n as u32;
            }
        }
        flipped_face[s / 3] = true;
        flipped_face[t / 3] = true;
        flips += 1;
        if flips > limit {
            return Err(Error::Numerical {
                operation: "intrinsic Delaunay flips".into(),
                message: format!("no end after {flips} flips on {n_edges} edges"),
            });
        }
        let sides = [s - s % 3, t - t % 3];
        for base in sides {
            let k = if base == s - s % 3 { s % 3 } else { t % 3 };
            for d in [1, 2] {
                let edge = edge_of_side[base + (k + d) % 3];
                if edge != UNGLUED && !in_queue[edge as usize] {
                    in_queue[edge as usize] = true;
                    queue.push_back(edge);
                }
            }
        }
    }
    Ok(flips)
}

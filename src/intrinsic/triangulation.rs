//! An intrinsic triangulation: faces on a fixed vertex set, a length on every face side, and the
//! gluing of sides into edges; with the edge flip and the per-triangle formulas from lengths.
//!
//! Sides follow [`crate::topology`]: side `3f + k` of face `f` is opposite its corner `k` and
//! runs from corner `k + 1` to corner `k + 2`, so side `k + 1` follows side `k` around the face.

use crate::error::{Error, Result};

/// No side glued here: a boundary side, or a side on an edge that is kept fixed (non-manifold or
/// inconsistently oriented in the input).
pub const UNGLUED: u32 = u32::MAX;

/// Faces on the vertices `0..n_vertices`, each side with a length and an optional twin.
///
/// Two glued sides ([`IntrinsicTriangulation::twin`]) form one interior edge; they run in opposite
/// directions (the triangulation is oriented). Connectivity may be non-simplicial after flips
/// (two edges between the same vertices, an edge from a vertex to itself), as is usual for
/// intrinsic triangulations.
#[derive(Debug, Clone)]
pub struct IntrinsicTriangulation {
    n_vertices: usize,
    faces: Vec<[u32; 3]>,
    lengths: Vec<f64>,
    twins: Vec<u32>,
}

#[inline]
fn next(s: usize) -> usize {
    s - s % 3 + (s % 3 + 1) % 3
}

#[inline]
fn prev(s: usize) -> usize {
    s - s % 3 + (s % 3 + 2) % 3
}

/// Twice the area of a triangle with side lengths `l`, by Kahan's ordering of Heron's formula:
/// with $a \ge b \ge c$,
/// $4A = \sqrt{(a+(b+c))\,(c-(a-b))\,(c+(a-b))\,(a+(b-c))}$, which loses no accuracy to
/// cancellation on needles (W. Kahan, "Miscalculating area and angles of a needle-like
/// triangle", 2014). Zero when the lengths violate the triangle inequality (the product under
/// the root is then not positive); NaN for a NaN length.
#[inline]
pub fn double_area_from_lengths(l: [f64; 3]) -> f64 {
    let [mut a, mut b, mut c] = l;
    if a < b {
        std::mem::swap(&mut a, &mut b);
    }
    if b < c {
        std::mem::swap(&mut b, &mut c);
    }
    if a < b {
        std::mem::swap(&mut a, &mut b);
    }
    let p = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c));
    if p.is_nan() {
        return f64::NAN;
    }
    0.5 * p.max(0.0).sqrt()
}

/// The cotangents of the corners of a triangle with side lengths `l` (`l[k]` opposite corner
/// `k`) and twice its area `a2`: $\cot\theta_k = (l_{k+1}^2 + l_{k+2}^2 - l_k^2)/(4A)$ (the law of
/// cosines over $\sin\theta_k = 2A/(l_{k+1} l_{k+2})$). The numerator's absolute error is a few
/// ulps of the largest squared length, so the cotangent is accurate to
/// $O(\varepsilon\,l_{\max}^2/A)$.
#[inline]
pub fn cotangents_from_lengths(l: [f64; 3], a2: f64) -> [f64; 3] {
    let q = l.map(|x| x * x);
    let d = 2.0 * a2;
    [
        (q[1] + q[2] - q[0]) / d,
        (q[2] + q[0] - q[1]) / d,
        (q[0] + q[1] - q[2]) / d,
    ]
}

impl IntrinsicTriangulation {
    /// A triangulation from faces, side lengths (`3F`, side `3f + k` opposite corner `k`) and
    /// twins (`3F`, [`UNGLUED`] or the glued side, which must glue back and run the other way).
    pub(crate) fn from_parts(
        n_vertices: usize,
        faces: Vec<[u32; 3]>,
        lengths: Vec<f64>,
        twins: Vec<u32>,
    ) -> IntrinsicTriangulation {
        debug_assert_eq!(lengths.len(), 3 * faces.len());
        debug_assert_eq!(twins.len(), 3 * faces.len());
        let t = IntrinsicTriangulation {
            n_vertices,
            faces,
            lengths,
            twins,
        };
        debug_assert!((0..t.twins.len()).all(|s| {
            let o = t.twins[s];
            o == UNGLUED
                || (t.twins[o as usize] as usize == s
                    && t.tail(s) == t.head(o as usize)
                    && t.head(s) == t.tail(o as usize))
        }));
        t
    }

    /// Number of vertices (the input's, unchanged by flips).
    pub fn n_vertices(&self) -> usize {
        self.n_vertices
    }

    /// Number of faces.
    pub fn n_faces(&self) -> usize {
        self.faces.len()
    }

    /// The corners of every face, counter-clockwise.
    pub fn faces(&self) -> &[[u32; 3]] {
        &self.faces
    }

    /// The length of every side, `3f + k` opposite corner `k` of face `f`.
    pub fn lengths(&self) -> &[f64] {
        &self.lengths
    }

    /// The lengths of face `f`'s sides, `[k]` opposite corner `k`.
    #[inline]
    pub fn face_lengths(&self, f: usize) -> [f64; 3] {
        [
            self.lengths[3 * f],
            self.lengths[3 * f + 1],
            self.lengths[3 * f + 2],
        ]
    }

    /// The side glued to side `s`, or `None` on a boundary or fixed side.
    #[inline]
    pub fn twin(&self, s: usize) -> Option<usize> {
        let t = self.twins[s];
        (t != UNGLUED).then_some(t as usize)
    }

    /// The vertex side `s` starts at.
    #[inline]
    pub fn tail(&self, s: usize) -> u32 {
        self.faces[s / 3][(s % 3 + 1) % 3]
    }

    /// The vertex side `s` ends at.
    #[inline]
    pub fn head(&self, s: usize) -> u32 {
        self.faces[s / 3][(s % 3 + 2) % 3]
    }

    /// Twice the area of face `f` from its lengths ([`double_area_from_lengths`]).
    #[inline]
    pub fn double_area(&self, f: usize) -> f64 {
        double_area_from_lengths(self.face_lengths(f))
    }

    /// The half cotangents of face `f`'s corners, `[k]` opposite side `3f + k`: each side's
    /// share of its edge's weight.
    #[inline]
    pub fn half_cotangents(&self, f: usize) -> [f64; 3] {
        let l = self.face_lengths(f);
        cotangents_from_lengths(l, double_area_from_lengths(l)).map(|c| 0.5 * c)
    }

    /// The half cotangent of the corner opposite side `s`: its share of the side's edge weight.
    #[inline]
    pub fn side_weight(&self, s: usize) -> f64 {
        self.half_cotangents(s / 3)[s % 3]
    }

    /// The cotan weight $w = \tfrac12(\cot\alpha + \cot\beta)$ of the edge of side `s` (one
    /// cotangent on an unglued side).
    #[inline]
    pub fn edge_weight(&self, s: usize) -> f64 {
        match self.twin(s) {
            Some(t) => self.side_weight(s) + self.side_weight(t),
            None => self.side_weight(s),
        }
    }

    /// The faces whose lengths violate the triangle inequality or give zero or non-finite area.
    pub fn degenerate_faces(&self) -> Vec<usize> {
        (0..self.n_faces())
            .filter(|&f| {
                let a2 = self.double_area(f);
                !(a2 > 0.0 && a2.is_finite())
            })
            .collect()
    }

    /// Fail with [`Error::DegenerateFaces`] when a face has no positive finite area.
    pub(crate) fn check_faces(&self) -> Result<()> {
        let bad = self.degenerate_faces();
        if bad.is_empty() {
            Ok(())
        } else {
            Err(Error::DegenerateFaces { faces: bad })
        }
    }

    /// The length of the other diagonal of the quadrilateral made by the two faces of the glued
    /// side `s`, by laying the two triangles out in the plane: with the side's ends at $(0,0)$ and
    /// $(\ell,0)$, the opposite corners are at $(x_c, 2A_f/\ell)$ and $(x_d, -2A_g/\ell)$,
    /// $x = (\ell^2 + p^2 - q^2)/(2\ell)$, and the new length is the hypotenuse of their
    /// differences (the heights add, no cancellation).
    pub(crate) fn flipped_length(&self, s: usize, t: usize) -> f64 {
        // Side s runs a → b in face f with opposite corner c; t runs b → a in g, opposite d.
        let l = self.lengths[s];
        let (bc, ca) = (self.lengths[next(s)], self.lengths[prev(s)]);
        let (ad, db) = (self.lengths[next(t)], self.lengths[prev(t)]);
        let xc = (l * l + ca * ca - bc * bc) / (2.0 * l);
        let yc = self.double_area(s / 3) / l;
        let xd = (l * l + ad * ad - db * db) / (2.0 * l);
        let yd = self.double_area(t / 3) / l;
        (xc - xd).hypot(yc + yd)
    }

    /// Flip the edge of the glued sides `s` and `t` (in different faces) to the other diagonal
    /// of length `new_length`. Side ids `s` and `t` become the new diagonal; the other four sides
    /// of the quadrilateral move, and `moved` is called with (old id, new id) for each.
    pub(crate) fn flip(
        &mut self,
        s: usize,
        t: usize,
        new_length: f64,
        mut moved: impl FnMut(usize, usize),
    ) {
        let (f, i) = (s / 3, s % 3);
        let (g, j) = (t / 3, t % 3);
        debug_assert_ne!(f, g);
        let (a, b, c) = (self.tail(s), self.head(s), self.faces[f][i]);
        let d = self.faces[g][j];
        // Quadrilateral a → d → b → c; the new faces are (a, d, c) in f and (b, c, d) in g.
        let side = |face: usize, k: usize| 3 * face + k % 3;
        let old = [
            side(f, i + 1),
            side(f, i + 2),
            side(g, j + 1),
            side(g, j + 2),
        ];
        let new = [
            side(g, j + 2),
            side(f, i + 1),
            side(f, i + 2),
            side(g, j + 1),
        ];
        let saved: Vec<(f64, u32)> = old
            .iter()
            .map(|&o| (self.lengths[o], self.twins[o]))
            .collect();
        let mut f_corners = [0u32; 3];
        f_corners[i] = a;
        f_corners[(i + 1) % 3] = d;
        f_corners[(i + 2) % 3] = c;
        let mut g_corners = [0u32; 3];
        g_corners[j] = b;
        g_corners[(j + 1) % 3] = c;
        g_corners[(j + 2) % 3] = d;
        self.faces[f] = f_corners;
        self.faces[g] = g_corners;
        let map = |x: u32| -> u32 {
            match old.iter().position(|&o| o as u32 == x) {
                Some(p) => new[p] as u32,
                None => x,
            }
        };
        for (p, &(len, tw)) in saved.iter().enumerate() {
            let n = new[p];
            self.lengths[n] = len;
            let tw = if tw == UNGLUED { UNGLUED } else { map(tw) };
            self.twins[n] = tw;
            if tw != UNGLUED && !old.contains(&(tw as usize)) {
                self.twins[tw as usize] = n as u32;
            }
            moved(old[p], n);
        }
        self.lengths[s] = new_length;
        self.lengths[t] = new_length;
        self.twins[s] = t as u32;
        self.twins[t] = s as u32;
    }
}

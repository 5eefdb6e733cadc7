//! Per-triangle kernels: one function per formula, used by every caller in hodge.
//!
//! A triangle is given by its three corner positions `[p0, p1, p2]`. Edge `k` is opposite corner
//! `k` (it joins corners `k+1` and `k+2`), matching [`crate::topology`].

use glam::DVec3;

/// The edge vectors opposite each corner: `e_k = p_{k+2} − p_{k+1}` (indices mod 3).
#[inline]
pub fn edge_vectors(p: &[DVec3; 3]) -> [DVec3; 3] {
    [p[2] - p[1], p[0] - p[2], p[1] - p[0]]
}

/// Squared lengths of the edges opposite each corner.
#[inline]
pub fn edge_lengths_squared(p: &[DVec3; 3]) -> [f64; 3] {
    edge_vectors(p).map(|e| e.length_squared())
}

/// Twice the area vector, $(p_1-p_0)\times(p_2-p_0)$: normal to the triangle (right-hand rule on
/// the corner order), of length $2A$. Computed from the two *shortest* edges, which keeps it
/// accurate for needle triangles (the cross product of the two shorter edge vectors has the
/// smallest rounding error relative to the area).
#[inline]
pub fn area_vector(p: &[DVec3; 3]) -> DVec3 {
    let e = edge_vectors(p);
    area_vector_from_edges(&e, &e.map(|v| v.length_squared()))
}

/// [`area_vector`] from the triangle's [`edge_vectors`] `e` and their squared lengths `l2` (for
/// callers that already have them; the same formula and the same result).
#[inline]
pub fn area_vector_from_edges(e: &[DVec3; 3], l2: &[f64; 3]) -> DVec3 {
    let l = l2;
    // The longest edge is opposite corner k; the two edges leaving corner k are the shortest
    // pair, e_{k+2} = p_{k+1} − p_k and −e_{k+1} = p_{k+2} − p_k, and their cross product
    // equals (p1−p0)×(p2−p0) for every k. They are picked by value: indexing e by a computed k
    // sent the edges through the stack and made the whole face loop twice as slow.
    let (a, b) = if l[0] >= l[1] && l[0] >= l[2] {
        (e[2], -e[1])
    } else if l[1] >= l[2] {
        (e[0], -e[2])
    } else {
        (e[1], -e[0])
    };
    a.cross(b)
}

/// Squared norms from this value up to [`SQUARED_NORM_MAX`] are taken directly
/// ($2^{-1000}$): their square roots are normal numbers, computed to full precision.
pub const SQUARED_NORM_MIN: f64 = f64::from_bits((1023 - 1000) << 52);
/// The upper end of the directly computed squared norms ($2^{1000}$, about $10^{301}$).
pub const SQUARED_NORM_MAX: f64 = f64::from_bits((1023 + 1000) << 52);

/// $k$ and $2^k$ for a positive finite `m`: $2^k$ is the power of two at or below `m`, with
/// $k$ limited to $[-1000, 1000]$ so that $2^k$ and $2^{-k}$ are normal numbers. Multiplying by
/// `1.0 / 2^k` is then exact and brings `m` into $[1, 2)$ (near it when `m` is subnormal).
#[inline]
pub(crate) fn power_of_two_scale(m: f64) -> (i32, f64) {
    let k = (((m.to_bits() >> 52) & 0x7ff) as i32 - 1023).clamp(-1000, 1000);
    (k, f64::from_bits(((k + 1023) as u64) << 52))
}

/// The Euclidean norm $\lVert v\rVert$ without overflow or underflow in the sum of squares:
/// `v.length()`, bit for bit, when $\lVert v\rVert^2$ lies in
/// [[`SQUARED_NORM_MIN`], [`SQUARED_NORM_MAX`]] (the fast path: one comparison more than
/// `length`); otherwise computed on `v` scaled by an exact power of two. Infinite only when the
/// norm itself exceeds `f64::MAX`; NaN for a NaN component.
#[inline]
pub fn norm(v: DVec3) -> f64 {
    norm_from_squared(v, v.length_squared())
}

/// [`norm`] of `v` given `n2` = `v.length_squared()` (for callers that have it already).
#[inline]
pub(crate) fn norm_from_squared(v: DVec3, n2: f64) -> f64 {
    if (SQUARED_NORM_MIN..=SQUARED_NORM_MAX).contains(&n2) {
        n2.sqrt()
    } else {
        norm_scaled(v)
    }
}

#[cold]
#[inline(never)]
fn norm_scaled(v: DVec3) -> f64 {
    let m = v.abs().max_element();
    if m == 0.0 || !m.is_finite() {
        return if v.is_nan() { f64::NAN } else { m };
    }
    let (_, up) = power_of_two_scale(m);
    (v * (1.0 / up)).length() * up
}

/// `v / ‖v‖`, or zero for a zero or non-finite `v`: `v.normalize_or_zero()`, bit for bit, when
/// $\lVert v\rVert^2$ lies in [[`SQUARED_NORM_MIN`], [`SQUARED_NORM_MAX`]]; otherwise `v` is
/// scaled by an exact power of two first, so that the direction of a very large or very small
/// vector (an area vector at coordinates of $10^{80}$ or $10^{-80}$) is not lost to overflow
/// or underflow of its squared norm.
#[inline]
pub fn normalize_or_zero(v: DVec3) -> DVec3 {
    let n2 = v.length_squared();
    if (SQUARED_NORM_MIN..=SQUARED_NORM_MAX).contains(&n2) {
        v * (1.0 / n2.sqrt())
    } else {
        normalize_scaled(v)
    }
}

#[cold]
#[inline(never)]
fn normalize_scaled(v: DVec3) -> DVec3 {
    let m = v.abs().max_element();
    if m == 0.0 || !m.is_finite() {
        return DVec3::ZERO;
    }
    (v * (1.0 / power_of_two_scale(m).1)).normalize_or_zero()
}

/// Twice the triangle's area, $2A = \lVert (p_1-p_0)\times(p_2-p_0)\rVert$, through [`norm`]
/// (no overflow or underflow of the squared norm: exact where $2A$ is representable).
#[inline]
pub fn double_area(p: &[DVec3; 3]) -> f64 {
    norm(area_vector(p))
}

/// The triangle's area $A = \tfrac12\lVert (p_1-p_0)\times(p_2-p_0)\rVert$.
#[inline]
pub fn area(p: &[DVec3; 3]) -> f64 {
    0.5 * double_area(p)
}

/// Unit normal $(p_1-p_0)\times(p_2-p_0)$ normalised (right-hand rule on the corner order,
/// through [`normalize_or_zero`], so at any scale); zero for a triangle of exactly zero area.
#[inline]
pub fn unit_normal(p: &[DVec3; 3]) -> DVec3 {
    normalize_or_zero(area_vector(p))
}

/// Dot products of the two edge vectors leaving each corner:
/// $d_k = (p_{k+1}-p_k)\cdot(p_{k+2}-p_k)$.
#[inline]
pub fn corner_dots(p: &[DVec3; 3]) -> [f64; 3] {
    corner_dots_from_edges(&edge_vectors(p))
}

/// [`corner_dots`] from the triangle's [`edge_vectors`] (same formula, same result).
#[inline]
pub fn corner_dots_from_edges(e: &[DVec3; 3]) -> [f64; 3] {
    // At corner k the outgoing edges are e_{k+2} and −e_{k+1}.
    [0, 1, 2].map(|k| -e[(k + 2) % 3].dot(e[(k + 1) % 3]))
}

/// Cotangents of the corner angles, $\cot\theta_k = d_k / 2A$ (dot over cross, no trigonometry).
///
/// Infinite or NaN for a degenerate triangle: callers check [`is_degenerate`] first.
#[inline]
pub fn cotangents(p: &[DVec3; 3]) -> [f64; 3] {
    let inv = 1.0 / double_area(p);
    corner_dots(p).map(|d| d * inv)
}

/// Corner angles $\theta_k = \operatorname{atan2}(2A, d_k)$, accurate near 0 and π (unlike acos).
#[inline]
pub fn corner_angles(p: &[DVec3; 3]) -> [f64; 3] {
    corner_angles_from(double_area(p), corner_dots(p))
}

/// [`corner_angles`] from the triangle's double area $2A$ and its [`corner_dots`] (same formula,
/// same result).
#[inline]
pub fn corner_angles_from(double_area: f64, dots: [f64; 3]) -> [f64; 3] {
    // The three in vector lanes, the last corner twice (four lanes vectorise better than three).
    let [a, b, c, _] =
        super::angle::atan2_lanes([double_area; 4], [dots[0], dots[1], dots[2], dots[2]]);
    [a, b, c]
}

/// Relative threshold below which a triangle counts as degenerate: $2A \le \tau\,\ell_{\max}^2$.
pub const DEGENERATE_TOLERANCE: f64 = 1e-14;

/// Whether the triangle has (numerically) zero area: $2A \le 10^{-14}\,\ell_{\max}^2$, or a
/// repeated corner. Such triangles make cotangents infinite.
#[inline]
pub fn is_degenerate(p: &[DVec3; 3]) -> bool {
    is_degenerate_from(double_area(p), edge_lengths_squared(p))
}

/// [`is_degenerate`] from the triangle's double area $2A$ and its [`edge_lengths_squared`]
/// (same test, same result).
#[inline]
pub fn is_degenerate_from(a2: f64, l: [f64; 3]) -> bool {
    let lmax = l[0].max(l[1]).max(l[2]);
    // NaN (from a non-finite input) counts as degenerate.
    a2.is_nan() || lmax.is_nan() || a2 <= DEGENERATE_TOLERANCE * lmax
}

/// Circumcentric (DEC) dual-area shares of a triangle's corners from its corner cotangents and
/// squared edge lengths (edge `k` opposite corner `k`):
/// $\tfrac18(\lvert e_{k+1}\rvert^2\cot\theta_{k+1} + \lvert e_{k+2}\rvert^2\cot\theta_{k+2})$ to corner `k`.
///
/// Signed: an obtuse angle at corner `j` makes the shares of the other two corners smaller,
/// possibly negative. The three shares sum to the triangle's area.
#[inline]
pub fn circumcentric_shares(cot: [f64; 3], l2: [f64; 3]) -> [f64; 3] {
    let w = [0, 1, 2].map(|k| l2[k] * cot[k]);
    [0, 1, 2].map(|k| 0.125 * (w[(k + 1) % 3] + w[(k + 2) % 3]))
}

/// Mixed Voronoi shares (Meyer, Desbrun, Schröder & Barr 2003; libigl's `MASSMATRIX_TYPE_VORONOI`):
/// the circumcentric shares when no angle is obtuse, else A/2 to the obtuse corner and A/4 to the
/// other two. Positive for a non-degenerate triangle. `area` is the triangle's area.
#[inline]
pub fn mixed_shares(cot: [f64; 3], l2: [f64; 3], area: f64) -> [f64; 3] {
    // cot θ has the sign of cos θ, so a negative cotangent marks the obtuse corner.
    if let Some(k) = (0..3).find(|&k| cot[k] < 0.0) {
        let mut out = [0.25 * area; 3];
        out[k] = 0.5 * area;
        out
    } else {
        circumcentric_shares(cot, l2)
    }
}

/// $\lvert\sin\psi\rvert$ below which an edge with $\cos\psi < 0$ counts as folded back onto itself.
pub const FOLD_TOLERANCE: f64 = 1e-12;

/// Turning angle of an edge between two faces with unit normals `n1`, `n2`, where `edge` is the
/// edge vector as face 1 traverses it (any length):
/// $\psi = \operatorname{atan2}\big((n_1\times n_2)\cdot\hat e,\; n_1\cdot n_2\big) \in (-\pi, \pi]$,
/// positive on a convex edge, zero on a flat one; $\pi$ minus the dihedral angle.
///
/// An edge whose faces fold back onto each other ($\cos\psi < 0$, $\lvert\sin\psi\rvert \le$
/// [`FOLD_TOLERANCE`], e.g. a duplicate face of opposite orientation) has a sign that only
/// rounding decides; it gets $+\pi$, so that results do not change under rigid motions.
#[inline]
pub fn turning_angle(n1: DVec3, n2: DVec3, edge: DVec3) -> f64 {
    let [sin, cos] = turning_sin_cos(n1, n2, edge, edge.length());
    super::angle::atan2(sin, cos)
}

/// The point whose `atan2` is [`turning_angle`], given `len` = `edge.length()`:
/// $(\sin\psi, \cos\psi)$, with
/// $\sin\psi$ set to $+0$ on an edge folded back onto itself, whose `atan2` is then exactly π.
/// (Apart from its angle, so that the angles of several edges can be taken at once.)
#[inline(always)]
pub(crate) fn turning_sin_cos(n1: DVec3, n2: DVec3, edge: DVec3, len: f64) -> [f64; 2] {
    let sin = if len > 0.0 {
        n1.cross(n2).dot(edge) / len
    } else {
        0.0
    };
    let cos = n1.dot(n2);
    if cos < 0.0 && sin.abs() <= FOLD_TOLERANCE {
        // atan2(+0, cos < 0) = π exactly.
        return [0.0, cos];
    }
    [sin, cos]
}

/// The turning angle of the same edge once both faces are reversed: $-\psi$, except on an
/// edge folded back onto itself, which keeps $+\pi$ (the rule of [`turning_angle`]). This is
/// exactly what [`turning_angle`] gives for the reversed faces (their normals and the edge's
/// direction all change sign, so the sine does and the cosine does not).
#[inline]
pub fn reversed_turning_angle(psi: f64) -> f64 {
    if psi == std::f64::consts::PI {
        psi
    } else {
        -psi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The edges are picked as `e[(k + 2) % 3]`, `−e[(k + 1) % 3]` with `k` the corner opposite
    /// the longest edge (ties to the lower `k`), bit for bit.
    #[test]
    fn area_vector_uses_the_two_edges_at_the_corner_opposite_the_longest() {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut r = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut tris: Vec<[DVec3; 3]> = (0..2000)
            .map(|_| [0, 1, 2].map(|_| DVec3::new(r(), r(), r())))
            .collect();
        // Ties between edge lengths: equilateral and isosceles triangles in every rotation.
        let h = 3f64.sqrt() / 2.0;
        let eq = [DVec3::ZERO, DVec3::X, DVec3::new(0.5, h, 0.0)];
        let iso = [
            DVec3::ZERO,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(1.0, 5.0, 0.0),
        ];
        for t in [eq, iso] {
            for k in 0..3 {
                tris.push([t[k], t[(k + 1) % 3], t[(k + 2) % 3]]);
            }
        }
        for p in tris {
            let e = edge_vectors(&p);
            let l = e.map(|v| v.length_squared());
            let k = if l[0] >= l[1] && l[0] >= l[2] {
                0
            } else if l[1] >= l[2] {
                1
            } else {
                2
            };
            let want = e[(k + 2) % 3].cross(-e[(k + 1) % 3]);
            let got = area_vector_from_edges(&e, &l);
            assert_eq!(
                got.to_array().map(f64::to_bits),
                want.to_array().map(f64::to_bits)
            );
        }
    }
}

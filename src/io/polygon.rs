//! Splitting polygons into triangles: a fan from the first corner when the polygon is convex,
//! ear clipping otherwise.
//!
//! A fan from corner 0 is what tobj's `triangulate` and most tools produce, so a convex
//! polygon (the common case: planar quads) gets exactly those triangles. A fan over a
//! non-convex polygon can leave the polygon (overlapping, flipped triangles), which ear
//! clipping avoids.

use glam::{DVec2, DVec3};

/// How polygons with more than three corners are split.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Triangulation {
    /// The fan `(p0, p_i, p_{i+1})` from the first corner, whatever the polygon's shape (what
    /// tobj's `triangulate` and most tools do).
    Fan,
    /// The fan where the polygon is convex, ear clipping where it is not (the default).
    #[default]
    EarClip,
}

/// Append the triangles of polygon `poly` (vertex indices into `positions`, in order) to `out`.
///
/// Triangles keep the polygon's orientation. A polygon is projected onto the plane of its
/// Newell normal; if it is convex there (or degenerate: zero normal, repeated corners) it is
/// split as the fan `(p0, p_i, p_{i+1})`; otherwise by ear clipping, trying the ear after the
/// first remaining corner first (which reproduces the fan wherever that is valid). Indices
/// must be in range.
pub fn triangulate_polygon(poly: &[u32], positions: &[DVec3], out: &mut Vec<[u32; 3]>) {
    triangulate_polygon_with(poly, positions, Triangulation::EarClip, out)
}

/// [`triangulate_polygon`] with the method chosen: [`Triangulation::Fan`] always fans.
pub fn triangulate_polygon_with(
    poly: &[u32],
    positions: &[DVec3],
    method: Triangulation,
    out: &mut Vec<[u32; 3]>,
) {
    let n = poly.len();
    if n < 3 {
        return;
    }
    if n == 3 {
        out.push([poly[0], poly[1], poly[2]]);
        return;
    }
    if method == Triangulation::Fan {
        return fan(poly, out);
    }
    match project(poly, positions) {
        Some(pts) if !is_convex(&pts) => ear_clip(poly, &pts, out),
        _ => fan(poly, out),
    }
}

fn fan(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    for i in 1..poly.len() - 1 {
        out.push([poly[0], poly[i], poly[i + 1]]);
    }
}

/// 2D coordinates of the corners in the plane of the Newell normal, counter-clockwise; `None`
/// when the polygon has no well-defined plane or a repeated corner.
fn project(poly: &[u32], positions: &[DVec3]) -> Option<Vec<DVec2>> {
    let p: Vec<DVec3> = poly.iter().map(|&v| positions[v as usize]).collect();
    let n = p.len();
    let mut normal = DVec3::ZERO;
    for i in 0..n {
        normal += p[i].cross(p[(i + 1) % n]);
    }
    let len = normal.length();
    if len.is_nan() || len <= 0.0 || !len.is_finite() {
        return None;
    }
    let w = normal / len;
    let u = w.any_orthonormal_vector();
    let v = w.cross(u);
    let mut sorted: Vec<u32> = poly.to_vec();
    sorted.sort_unstable();
    if sorted.windows(2).any(|s| s[0] == s[1]) {
        return None;
    }
    Some(p.iter().map(|&q| DVec2::new(q.dot(u), q.dot(v))).collect())
}

#[inline]
fn cross(o: DVec2, a: DVec2, b: DVec2) -> f64 {
    (a - o).perp_dot(b - o)
}

fn is_convex(pts: &[DVec2]) -> bool {
    let n = pts.len();
    (0..n).all(|i| cross(pts[i], pts[(i + 1) % n], pts[(i + 2) % n]) >= 0.0)
}

/// Whether `p` lies inside or on triangle `(a, b, c)` (counter-clockwise).
fn in_triangle(p: DVec2, a: DVec2, b: DVec2, c: DVec2) -> bool {
    cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0
}

fn ear_clip(poly: &[u32], pts: &[DVec2], out: &mut Vec<[u32; 3]>) {
    let mut rem: Vec<usize> = (0..poly.len()).collect();
    while rem.len() > 3 {
        let m = rem.len();
        let ear = (1..=m).map(|i| i % m).find(|&i| {
            let (a, b, c) = (rem[(i + m - 1) % m], rem[i], rem[(i + 1) % m]);
            cross(pts[a], pts[b], pts[c]) > 0.0
                && rem.iter().all(|&q| {
                    q == a || q == b || q == c || !in_triangle(pts[q], pts[a], pts[b], pts[c])
                })
        });
        match ear {
            Some(i) => {
                let (a, b, c) = (rem[(i + m - 1) % m], rem[i], rem[(i + 1) % m]);
                out.push([poly[a], poly[b], poly[c]]);
                rem.remove(i);
            }
            None => {
                // Self-intersecting or numerically degenerate remainder: no ear exists.
                let rest: Vec<u32> = rem.iter().map(|&i| poly[i]).collect();
                fan(&rest, out);
                return;
            }
        }
    }
    out.push([poly[rem[0]], poly[rem[1]], poly[rem[2]]]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convex_quad_is_the_fan() {
        let p = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
        ];
        let mut out = Vec::new();
        triangulate_polygon(&[0, 1, 2, 3], &p, &mut out);
        assert_eq!(out, vec![[0, 1, 2], [0, 2, 3]]);
    }

    #[test]
    fn reflex_corner_one_is_not_fanned() {
        // An arrow-head quad whose corner 1 is reflex: the fan from corner 0 would use the
        // diagonal 0-2, which runs outside the polygon; the only valid split is along 1-3.
        let p = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(0.5, 0.3, 0.0), // reflex
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(0.5, 1.0, 0.0),
        ];
        let mut out = Vec::new();
        triangulate_polygon(&[0, 1, 2, 3], &p, &mut out);
        assert_eq!(out.len(), 2);
        assert!(
            out.iter().all(|t| t.contains(&1) && t.contains(&3)),
            "{out:?}"
        );
        let signed = |t: &[u32; 3]| {
            let [a, b, c] = t.map(|v| p[v as usize]);
            (b - a).cross(c - a).z * 0.5
        };
        let area: f64 = out.iter().map(|t| signed(t).abs()).sum();
        // Polygon area by the shoelace formula.
        let shoelace: f64 = (0..4)
            .map(|i| p[i].truncate().perp_dot(p[(i + 1) % 4].truncate()) * 0.5)
            .sum();
        assert!(
            (area - shoelace.abs()).abs() < 1e-12,
            "{area} vs {shoelace}"
        );
        // Every triangle keeps the polygon's orientation.
        for t in &out {
            assert_eq!(
                signed(t).signum(),
                shoelace.signum(),
                "flipped triangle {t:?}"
            );
        }
    }
}

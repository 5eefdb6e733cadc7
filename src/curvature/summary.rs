//! The summary behind `hodge curvature` (and its `--json` form).

use super::Curvature;
use crate::mesh::TriMesh;
use crate::mesh::builtin::Builtin;
use serde::Serialize;

/// Minimum, median, maximum and mean of a set of values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Smallest value (in the total order of `f64::total_cmp`: −0 below +0).
    pub min: f64,
    /// Median (the mean of the two middle values for an even count).
    pub median: f64,
    /// Largest value (in the same order).
    pub max: f64,
    /// Arithmetic mean (unweighted: each vertex counts once).
    pub mean: f64,
}

impl Stats {
    /// Statistics of `values`, `None` when it is empty. Values must be finite.
    pub fn of(values: Vec<f64>) -> Option<Stats> {
        Stats::of_kept(&values, |_| true)
    }

    /// The statistics of the values `values[i]` with `keep(i)`, `None` when no value is kept.
    /// Kept values must be finite. Computed in place: the mean sums them in index order, the
    /// median's middle values are found by a radix selection on their total order (the median
    /// of an even count is the mean of the two middle values), without a copy.
    pub fn of_kept(values: &[f64], keep: impl Fn(usize) -> bool) -> Option<Stats> {
        let keep = &keep;
        let kept = move || {
            (0..values.len())
                .filter(move |&i| keep(i))
                .map(move |i| values[i])
        };
        // Count, sum, min and max in one pass. The sum is `Iterator::sum` written as the left
        // fold it is, from the same starting value (that of an empty sum). The min and max are
        // taken in the total order, as the median is (−0 below +0: `f64::min` returns either
        // zero when they meet, so the sign of a zero minimum depended on the values' order).
        let zero = std::iter::empty::<f64>().sum::<f64>();
        let (n, sum, lo, hi) = kept().fold((0usize, zero, u64::MAX, 0u64), |(n, s, lo, hi), v| {
            let k = order_key(v);
            (n + 1, s + v, lo.min(k), hi.max(k))
        });
        if n == 0 {
            return None;
        }
        let (min, max) = (from_order_key(lo), from_order_key(hi));
        let mean = sum / n as f64;
        let mid = n / 2;
        let median = if n % 2 == 1 {
            select_ranks(kept, [mid, mid])[0]
        } else {
            let [lower, upper] = select_ranks(kept, [mid - 1, mid]);
            0.5 * (lower + upper)
        };
        Some(Stats {
            min,
            median,
            max,
            mean,
        })
    }
}

/// The key of `x` in the total order of `f64::total_cmp`, as an unsigned integer: all bits
/// flipped for a negative `x`, the sign bit set for a positive one (without a branch: the signs
/// of the values are not predictable).
#[inline]
fn order_key(x: f64) -> u64 {
    let b = x.to_bits();
    b ^ (((b as i64 >> 63) as u64) | 1 << 63)
}

/// The value whose key is `k` ([`order_key`]'s inverse).
#[inline]
fn from_order_key(k: u64) -> f64 {
    f64::from_bits(if k >> 63 == 1 { k & !(1 << 63) } else { !k })
}

/// Candidates few enough to be copied out and selected among after a pass (512 KiB of keys).
const GATHER: usize = 1 << 16;

/// The values of ranks `ranks` (0-based, each below the number of values) in the total order
/// of the values `values()` yields, as `select_nth_unstable_by(rank, f64::total_cmp)` would
/// place there. A radix selection on the keys, 12 then 13 bits at a time: each pass counts, among
/// the values whose keys agree with the bits chosen so far for a rank, how many fall in each
/// bucket of the next bits, with the least and largest key there. A rank is found when its
/// bucket holds one key value (the usual case after the first pass where many values are equal,
/// as K's zeros on flat regions), or, once its candidates are at most [`GATHER`], by copying
/// those out and selecting among them.
fn select_ranks<I: Iterator<Item = f64>>(values: impl Fn() -> I, ranks: [usize; 2]) -> [f64; 2] {
    struct Bucket {
        count: usize,
        least: u64,
        largest: u64,
    }
    let empty = || Bucket {
        count: 0,
        least: u64::MAX,
        largest: 0,
    };
    let (mut prefix, mut rank, mut mask) = ([0u64; 2], ranks, 0u64);
    let mut found: [Option<u64>; 2] = [None; 2];
    let mut buckets: [Vec<Bucket>; 2] = [Vec::new(), Vec::new()];
    for (shift, width) in [(52u32, 12u32), (39, 13), (26, 13), (13, 13), (0, 13)] {
        // The prefixes still searched for, once each; `group[j]` is rank j's.
        let one = found[0].is_some() || found[1].is_some() || prefix[0] == prefix[1];
        let group = if one { [0, 0] } else { [0, 1] };
        let lead = if found[0].is_none() { 0 } else { 1 };
        let prefixes = [prefix[lead], prefix[1]];
        for b in &mut buckets {
            b.clear();
            b.resize_with(1 << width, empty);
        }
        let digits = (1u64 << width) - 1;
        for k in values().map(order_key) {
            let g = if k & mask == prefixes[0] {
                0
            } else if !one && k & mask == prefixes[1] {
                1
            } else {
                continue;
            };
            let b = &mut buckets[g][((k >> shift) & digits) as usize];
            b.count += 1;
            b.least = b.least.min(k);
            b.largest = b.largest.max(k);
        }
        mask |= digits << shift;
        let mut left = 0;
        for j in 0..2 {
            if found[j].is_some() {
                continue;
            }
            let bs = &buckets[group[j]];
            let mut digit = 0;
            while rank[j] >= bs[digit].count {
                rank[j] -= bs[digit].count;
                digit += 1;
            }
            prefix[j] |= (digit as u64) << shift;
            if bs[digit].least == bs[digit].largest {
                found[j] = Some(bs[digit].least);
            } else {
                left += bs[digit].count;
            }
        }
        if found.iter().all(Option::is_some) {
            break;
        }
        if left <= GATHER {
            for j in 0..2 {
                if found[j].is_none() {
                    let mut keys: Vec<u64> = values()
                        .map(order_key)
                        .filter(|k| k & mask == prefix[j])
                        .collect();
                    found[j] = Some(*keys.select_nth_unstable(rank[j]).1);
                }
            }
            break;
        }
    }
    found.map(|k| from_order_key(k.expect("every key bit chosen: one key per bucket")))
}

/// Max and root-mean-square errors of H and K against a built-in surface's analytic curvature,
/// over interior vertices (boundary vertices are excluded on open surfaces: see
/// [`crate::curvature`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AnalyticError {
    /// $\max_i \lvert H_i - H(x_i)\rvert$.
    #[serde(rename = "H_max")]
    pub h_max: f64,
    /// $\sqrt{\tfrac1n\sum_i (H_i - H(x_i))^2}$.
    #[serde(rename = "H_rms")]
    pub h_rms: f64,
    /// $\max_i \lvert K_i - K(x_i)\rvert$.
    #[serde(rename = "K_max")]
    pub k_max: f64,
    /// $\sqrt{\tfrac1n\sum_i (K_i - K(x_i))^2}$.
    #[serde(rename = "K_rms")]
    pub k_rms: f64,
    /// Number of vertices compared.
    pub vertices: usize,
}

/// Errors of `curvature` (computed on `mesh`) against the analytic H and K of `builtin`, over
/// interior vertices. `None` for a surface without analytic curvature (the polyhedra) or when
/// no vertex is interior.
pub fn analytic_error(
    mesh: &TriMesh,
    curvature: &Curvature,
    builtin: &Builtin,
) -> Option<AnalyticError> {
    let (mut h_max, mut h_sq, mut k_max, mut k_sq, mut n) = (0.0f64, 0.0, 0.0f64, 0.0, 0usize);
    for (i, &p) in mesh.positions.iter().enumerate() {
        if !curvature.is_interior(i) {
            continue;
        }
        let exact = builtin.analytic_curvature(p)?;
        let dh = curvature.mean_curvature[i] - exact.h;
        let dk = curvature.gaussian_curvature[i] - exact.k;
        h_max = h_max.max(dh.abs());
        k_max = k_max.max(dk.abs());
        h_sq += dh * dh;
        k_sq += dk * dk;
        n += 1;
    }
    (n > 0).then(|| AnalyticError {
        h_max,
        h_rms: (h_sq / n as f64).sqrt(),
        k_max,
        k_rms: (k_sq / n as f64).sqrt(),
        vertices: n,
    })
}

/// Everything `hodge curvature` reports; its JSON form (field names) is a stable interface.
///
/// Pointwise statistics (`mean_curvature`, `gaussian_curvature`) are over the interior vertices
/// (referenced, non-zero mass, not on the boundary); they are `null` when there are none.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CurvatureSummary {
    /// Where the mesh came from (a path or a built-in specification).
    pub source: String,
    /// The mass matrix kind: `barycentric`, `circumcentric` or `mixed`.
    pub mass: String,
    /// Vertices in the mesh (referenced or not).
    pub vertices: usize,
    /// Triangles.
    pub faces: usize,
    /// Unique edges.
    pub edges: usize,
    /// Total area of the faces taking part.
    pub area: f64,
    /// χ of the faces taking part.
    pub euler_characteristic: i64,
    /// $\sum D_i$ over interior vertices (integrated Gaussian curvature, radians).
    pub total_angle_defect: f64,
    /// $\sum (\pi - \sum\theta)$ over boundary vertices (radians; 0 when closed).
    pub total_geodesic_curvature: f64,
    /// total_angle_defect + total_geodesic_curvature − 2πχ.
    pub gauss_bonnet_residual: f64,
    /// $\sum_e \psi_e\lvert e\rvert/2$.
    pub total_mean_curvature: f64,
    /// Vertices the pointwise statistics are over.
    pub interior_vertices: usize,
    /// Statistics of the signed pointwise mean curvature H.
    pub mean_curvature: Option<Stats>,
    /// Statistics of the pointwise Gaussian curvature K.
    pub gaussian_curvature: Option<Stats>,
    /// The mesh-quality counts of [`super::Diagnostics`], as top-level JSON keys
    /// (`negative_cotan_weights`, `degenerate_policy`, ...).
    #[serde(flatten)]
    pub diagnostics: super::Diagnostics,
    /// For a built-in surface with analytic curvature, the errors against it; else `null`.
    pub analytic_error: Option<AnalyticError>,
}

impl CurvatureSummary {
    /// Summarise `curvature`, computed on `mesh` (`n_edges` its number of edges); `source` names
    /// the mesh and `builtin` is the built-in surface it is, if any.
    pub fn new(
        mesh: &TriMesh,
        n_edges: usize,
        curvature: &Curvature,
        source: &str,
        builtin: Option<&Builtin>,
    ) -> CurvatureSummary {
        let c = curvature;
        // The statistics over the interior vertices without a copy of their values (the
        // summary is made while the whole curvature is alive: a copy would be the job's peak).
        // (The interior vertices as bits, read by each pass of the statistics.)
        let n = mesh.n_vertices();
        let mut bits = vec![0u64; n.div_ceil(64)];
        for i in (0..n).filter(|&i| c.is_interior(i)) {
            bits[i / 64] |= 1 << (i % 64);
        }
        let interior = bits.iter().map(|b| b.count_ones() as usize).sum();
        let pick = |v: &[f64]| Stats::of_kept(v, |i| bits[i / 64] >> (i % 64) & 1 == 1);
        CurvatureSummary {
            source: source.to_string(),
            mass: c.mass_kind.name().to_string(),
            vertices: mesh.n_vertices(),
            faces: mesh.n_faces(),
            edges: n_edges,
            area: c.total_area,
            euler_characteristic: c.gauss_bonnet.euler_characteristic,
            total_angle_defect: c.gauss_bonnet.total_angle_defect,
            total_geodesic_curvature: c.gauss_bonnet.total_geodesic_curvature,
            gauss_bonnet_residual: c.gauss_bonnet.residual,
            total_mean_curvature: c.total_mean_curvature,
            interior_vertices: interior,
            mean_curvature: pick(&c.mean_curvature),
            gaussian_curvature: pick(&c.gaussian_curvature),
            diagnostics: c.diagnostics.clone(),
            analytic_error: builtin.and_then(|b| analytic_error(mesh, c, b)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn bits(s: Option<Stats>) -> Option<[u64; 4]> {
        s.map(|s| [s.min, s.median, s.max, s.mean].map(f64::to_bits))
    }

    /// The statistics by sorting a copy (what `Stats::of` did before the selection; the
    /// reference the selection must match bit for bit): the sum in order, the middle by
    /// `select_nth_unstable_by(total_cmp)`, the lower middle of an even count as the largest
    /// (`f64::max`) of the values left of it, which with both zeros there may be either zero
    /// (the middle value is then at least +0, and the sum is the same).
    fn sorted(mut values: Vec<f64>) -> Option<Stats> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        // The extremes in the total order (−0 below +0), independently of the code under test.
        let min = *values.iter().min_by(|a, b| a.total_cmp(b)).unwrap();
        let max = *values.iter().max_by(|a, b| a.total_cmp(b)).unwrap();
        let mid = n / 2;
        let (_, &mut upper, _) = values.select_nth_unstable_by(mid, f64::total_cmp);
        let median = if n % 2 == 1 {
            upper
        } else {
            let lower = values[..mid]
                .iter()
                .copied()
                .fold(f64::NEG_INFINITY, f64::max);
            0.5 * (lower + upper)
        };
        Some(Stats {
            min,
            median,
            max,
            mean,
        })
    }

    /// Values drawn so that ties, both zeros, subnormals and both signs are common.
    fn value() -> impl Strategy<Value = f64> {
        prop_oneof![
            Just(0.0),
            Just(-0.0),
            Just(1.0),
            Just(-1.0),
            Just(f64::MIN_POSITIVE / 4.0),
            Just(-f64::MIN_POSITIVE / 4.0),
            Just(f64::MAX),
            Just(f64::MIN),
            -1e3..1e3f64,
            any::<f64>().prop_filter("finite", |x| x.is_finite()),
        ]
    }

    #[test]
    fn kept_values_give_the_stats_of_their_copy_fixed_cases() {
        let cases: [&[f64]; 9] = [
            &[],
            &[2.5],
            &[-0.0, 0.0],
            &[0.0, -0.0],
            // The zeros' signs in the min and max follow the total order whatever the order of
            // the values (proptest found the first: `f64::min` gave +0 here).
            &[1.0, 0.0, -0.0, 0.0],
            &[-1.0, -0.0, 0.0, -0.0],
            &[0.0, -0.0, -0.0, 0.0, 1.0, -1.0],
            &[3.0, 1.0, 2.0, 1.0, 3.0, 2.0, 1.0, 1.0],
            &[f64::MAX, f64::MIN, 5e-324, -5e-324],
        ];
        for v in cases {
            assert_eq!(
                bits(Stats::of_kept(v, |_| true)),
                bits(sorted(v.to_vec())),
                "{v:?}"
            );
            assert_eq!(
                bits(Stats::of(v.to_vec())),
                bits(sorted(v.to_vec())),
                "{v:?}"
            );
        }
        // Only the kept ones count.
        let v = [9.0, 1.0, -9.0, 2.0, 0.0];
        assert_eq!(
            bits(Stats::of_kept(&v, |i| i % 2 == 1)),
            bits(sorted(vec![1.0, 2.0]))
        );
        assert_eq!(Stats::of_kept(&v, |_| false), None);
    }

    #[test]
    fn kept_values_give_the_stats_of_their_copy_past_the_gather_bound() {
        // More candidates than GATHER in one bucket after the first passes, so that the
        // selection goes on to later passes: a narrow band above 1 (same binade, same next 13
        // bits), the same with both signs around a large block of equal values, and many zeros
        // with both signs among a spread.
        let n = 3 * GATHER + 1001;
        let band: Vec<f64> = (0..n)
            .map(|i| 1.0 + ((i * 7919) % n) as f64 * 1e-12)
            .collect();
        let signed: Vec<f64> = (0..n)
            .map(|i| match i % 5 {
                0 | 1 => 0.75,
                2 => 0.75 + (i % 977) as f64 * 1e-15,
                3 => -0.75 - (i % 613) as f64 * 1e-15,
                _ => (i as f64 - n as f64 / 2.0) * 1e-3,
            })
            .collect();
        let zeros: Vec<f64> = (0..n)
            .map(|i| match i % 7 {
                0..=2 => 0.0,
                3 => -0.0,
                4 => 1e-300 * i as f64,
                _ => -(i as f64),
            })
            .collect();
        for v in [&band, &signed, &zeros] {
            for len in [v.len(), v.len() - 1] {
                let v = &v[..len];
                assert_eq!(
                    bits(Stats::of_kept(v, |_| true)),
                    bits(sorted(v.to_vec())),
                    "{} values from {:?}",
                    len,
                    &v[..4]
                );
                assert_eq!(
                    bits(Stats::of_kept(v, |i| i % 3 != 1)),
                    bits(sorted(
                        (0..len).filter(|i| i % 3 != 1).map(|i| v[i]).collect()
                    )),
                );
            }
        }
    }

    proptest! {
        #[test]
        fn kept_values_give_the_stats_of_their_copy(
            v in proptest::collection::vec(value(), 0..200),
            keep in proptest::collection::vec(any::<bool>(), 200),
        ) {
            let copy: Vec<f64> = (0..v.len()).filter(|&i| keep[i]).map(|i| v[i]).collect();
            prop_assert_eq!(bits(Stats::of_kept(&v, |i| keep[i])), bits(sorted(copy)));
        }
    }
}

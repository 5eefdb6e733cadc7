//! `atan2` for the angle kernels (corner angles and turning angles), without libm's branches.
//!
//! The corner angles of every face and the turning angle of every edge were about a tenth of
//! a whole `hodge curvature` process on one thread (glibc's `__ieee754_atan2_fma`, 27 ns a
//! call at 1.5M triangles). [`atan2`] is a short, mostly branch-free polynomial instead; it
//! stays within 2 ulp of libm on every finite input (tested on random inputs in every octant,
//! near the reduction points and near the axes: `tests` below), and it hands zeros, infinities
//! and NaN to libm, so that its special values are libm's.
//!
//! Method: with $t = \min(|x|,|y|)/\max(|x|,|y|) \in [0, 1]$, reduce once more to
//! $u = (t-1)/(t+1)$ (computed as $(m-M)/(m+M)$) when $t > \tan(\pi/8)$ (then $\arctan t = \pi/4 + \arctan u$), so that
//! $|u| \le \tan(\pi/8)$; there $\arctan u = u + u s P(s)$, $s = u^2$, with $P$ of degree 11
//! interpolating $(\arctan\sqrt s/\sqrt s - 1)/s$ at the Chebyshev points of $[0,
//! \tan^2(\pi/8)]$ (relative error of the approximation below 0.03 ulp with the coefficients
//! rounded to f64). The octant adds a multiple of $\pi/4$, as a two-part constant, in one final
//! rounding.
//!
//! [`atan2_lanes`] evaluates the same formula on several points at once in vector registers (the
//! three corner angles of a face), to the same bits as [`atan2`] point by point.

/// $P(s)$, lowest degree first (see the module documentation).
const P: [f64; 12] = [
    -0.3333333333333333,
    0.19999999999999804,
    -0.14285714285659828,
    0.11111111105155447,
    -0.09090908753500877,
    0.07692296375032143,
    -0.06666424885738255,
    0.05878928997834775,
    -0.05230454270650244,
    0.04551593220626549,
    -0.034570561981427744,
    0.016285756855221028,
];

/// $\pi/4$ rounded to f64 ...
const PI_4_HI: f64 = std::f64::consts::FRAC_PI_4;
/// ... and what the rounding left off. For k = 0..4, k times each part is exact, and k·PI_4_HI
/// is $k\pi/4$ rounded to f64 (`tests::octant_multiples_are_exact`).
const PI_4_LO: f64 = 3.061616997868383e-17;

/// $\tan(\pi/8)$, where the second reduction starts.
const TAN_PI_8: f64 = 0.41421356237309503;

/// The formula of [`atan2`] for one finite input, and whether the input is one of the special
/// values (both zero, an infinity or a NaN) that [`atan2`] hands to libm instead (the value is
/// then meaningless).
///
/// Written with selects, not branches, and without table lookups (the octant's $k\pi/4$ is $k$
/// times the two parts of $\pi/4$, exactly the table's values for $k \le 4$), so that
/// [`atan2_lanes`] compiles to vector instructions on every x86-64 (two lanes with SSE2).
#[inline(always)]
fn kernel(y: f64, x: f64) -> (f64, bool) {
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let mn = if swap { ax } else { ay };
    let mx = if swap { ay } else { ax };
    let special = !(mx > 0.0 && mx < f64::INFINITY && mn <= mx);
    // u = t or (t - 1)/(t + 1) with t = mn/mx, in one division either way.
    let big = mn > TAN_PI_8 * mx;
    let num = if big { mn - mx } else { mn };
    let den = if big { mn + mx } else { mx };
    let u = num / den;
    // The result is C ± (B + atan u), C ∈ {0, π/2, π} by the octant and B ∈ {0, π/4}: that is
    // (k π/4) + v + v s P(s), v = ±u, k = c ∓ big, c ∈ {0, 2, 4}.
    let neg = x < 0.0;
    let flip = swap != neg;
    let c: f64 = if swap {
        2.0
    } else if neg {
        4.0
    } else {
        0.0
    };
    let b = if big { 1.0 } else { 0.0 };
    let k = if flip { c - b } else { c + b };
    let v = if flip { -u } else { u };
    let s = u * u;
    // P(s) by Estrin's scheme (a short dependency chain).
    let s2 = s * s;
    let s4 = s2 * s2;
    let q = |i: usize| P[i] + P[i + 1] * s;
    let p = (q(0) + q(2) * s2) + s4 * ((q(4) + q(6) * s2) + s4 * (q(8) + q(10) * s2));
    let r = k * PI_4_HI + (v + (v * s * p + k * PI_4_LO));
    (r.copysign(y), special)
}

/// The angle of the point (x, y) in $(-\pi, \pi]$, as `y.atan2(x)` within 2 ulp; for zeros,
/// infinities and NaN exactly `y.atan2(x)`.
///
/// Always inlined into the angle kernels, with libm's special cases out of line.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    let (r, special) = kernel(y, x);
    // Both zero, an infinity or a NaN: libm's conventions (rare: the kernels' inputs are
    // finite and not both zero).
    if special { libm_atan2(y, x) } else { r }
}

/// [`atan2`] of `N` points at once, lane by lane (the same bits as `N` calls): a loop the
/// compiler turns into vector instructions, which on this machine's corner angles took about
/// half the time of the scalar calls (BENCHMARKS.md, session 16). Use `N` = 4 (three corner
/// angles and a padding lane: an odd `N` vectorises worse).
#[inline(always)]
pub fn atan2_lanes<const N: usize>(y: [f64; N], x: [f64; N]) -> [f64; N] {
    let mut out = [0.0; N];
    let mut any_special = false;
    for i in 0..N {
        let (r, special) = kernel(y[i], x[i]);
        out[i] = r;
        any_special |= special;
    }
    if any_special {
        for i in 0..N {
            out[i] = atan2(y[i], x[i]);
        }
    }
    out
}

/// libm's `y.atan2(x)`, out of line: the rare special values of [`atan2`].
#[cold]
#[inline(never)]
fn libm_atan2(y: f64, x: f64) -> f64 {
    y.atan2(x)
}

#[cfg(test)]
mod tests {
    use super::{atan2, atan2_lanes};
    use rand::{RngExt, SeedableRng};

    /// Distance in units in the last place between two finite f64 of the same sign (or zero).
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        assert!(a.is_finite() && b.is_finite());
        assert!(a.signum() == b.signum() || a == 0.0 || b == 0.0, "{a} {b}");
        (a.abs().to_bits() as i64 - b.abs().to_bits() as i64).unsigned_abs()
    }

    fn check(y: f64, x: f64, worst: &mut u64) {
        let (got, want) = (atan2(y, x), y.atan2(x));
        let d = ulps(got, want);
        assert!(
            d <= 2,
            "atan2({y:e}, {x:e}) = {got:e}, libm {want:e}: {d} ulp"
        );
        *worst = (*worst).max(d);
    }

    #[test]
    fn within_two_ulp_of_libm_everywhere() {
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(20);
        let mut worst = 0;
        // Uniform angles in every octant, at magnitudes from 1e-300 to 1e300.
        for _ in 0..2_000_000 {
            let a: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            let r = 10f64.powf(rng.random_range(-300.0..300.0));
            check(r * a.sin(), r * a.cos(), &mut worst);
        }
        // Ratios |y/x| near 0, tan(π/8), 1 and their reciprocals (the reduction points), and
        // tiny ratios near the axes.
        for centre in [0.41421356237309503f64, 1.0, 2.414213562373095, 1e-8, 1e-300] {
            for _ in 0..200_000 {
                let t = centre * (1.0 + rng.random_range(-1e-6..1e-6));
                let x: f64 = rng.random_range(-1e3..1e3);
                for (yy, xx) in [(t * x, x), (-t * x, x), (x, t * x), (x, -t * x)] {
                    check(yy, xx, &mut worst);
                }
            }
        }
        // Corner-angle-like inputs: y = 2A > 0, x = a dot product of any sign.
        for _ in 0..500_000 {
            let y: f64 = rng.random_range(0.0..1.0);
            let x: f64 = rng.random_range(-1.0..1.0);
            check(y, x, &mut worst);
        }
        println!("worst difference from libm: {worst} ulp");
        assert!(worst <= 2);
    }

    #[test]
    fn octant_multiples_are_exact() {
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
        // kπ/4 rounded to f64, and the remainders (kπ/4 − that) rounded, for k = 0..4.
        let hi: [f64; 5] = [0.0, FRAC_PI_4, FRAC_PI_2, 2.356194490192345, PI];
        let lo: [f64; 5] = [
            0.0,
            3.061616997868383e-17,
            6.123233995736766e-17,
            9.184850993605148e-17,
            1.2246467991473532e-16,
        ];
        for k in 0..5 {
            assert_eq!((k as f64 * super::PI_4_HI).to_bits(), hi[k].to_bits());
            assert_eq!((k as f64 * super::PI_4_LO).to_bits(), lo[k].to_bits());
        }
    }

    #[test]
    fn lanes_are_the_scalar_bits() {
        let mut rng = rand::rngs::ChaCha8Rng::seed_from_u64(16);
        let special = [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1e-310,
        ];
        for round in 0..200_000 {
            let mut y = [0.0; 4];
            let mut x = [0.0; 4];
            for i in 0..4 {
                let a: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                let r = 10f64.powf(rng.random_range(-5.0..5.0));
                (y[i], x[i]) = (r * a.sin(), r * a.cos());
                // Now and then a lane with a special value among ordinary ones.
                if round % 97 == i {
                    y[i] = special[round % special.len()];
                }
                if round % 89 == i {
                    x[i] = special[(round / 3) % special.len()];
                }
            }
            let lanes = atan2_lanes(y, x);
            for i in 0..4 {
                let one = atan2(y[i], x[i]);
                assert!(
                    lanes[i].to_bits() == one.to_bits() || (lanes[i].is_nan() && one.is_nan()),
                    "lane {i} of atan2_lanes({y:?}, {x:?}): {} against {one}",
                    lanes[i]
                );
            }
        }
    }

    #[test]
    fn special_values_are_libms() {
        let vals = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::MIN_POSITIVE / 4.0,
            f64::MAX,
            -f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for &y in &vals {
            for &x in &vals {
                let (got, want) = (atan2(y, x), y.atan2(x));
                assert!(
                    got.to_bits() == want.to_bits()
                        || (got.is_nan() && want.is_nan())
                        || ulps(got, want) <= 2,
                    "atan2({y:?}, {x:?}) = {got:?}, libm {want:?}"
                );
            }
        }
        // Exact where libm is exact: the axes and the diagonals' signs.
        assert_eq!(atan2(0.0, 1.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(atan2(-0.0, 1.0).to_bits(), (-0.0f64).to_bits());
        assert_eq!(atan2(0.0, -1.0), std::f64::consts::PI);
        assert_eq!(atan2(-0.0, -1.0), -std::f64::consts::PI);
        assert_eq!(atan2(1.0, 0.0), std::f64::consts::FRAC_PI_2);
        assert_eq!(atan2(-1.0, -0.0), -std::f64::consts::FRAC_PI_2);
    }
}

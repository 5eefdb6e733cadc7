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

/// $k\pi/4$ for k = 0..4, rounded to f64 ...
const OCTANT_HI: [f64; 5] = [
    0.0,
    std::f64::consts::FRAC_PI_4,
    std::f64::consts::FRAC_PI_2,
    2.356194490192345,
    std::f64::consts::PI,
];
/// ... and what the rounding left off.
const OCTANT_LO: [f64; 5] = [
    0.0,
    3.061616997868383e-17,
    6.123233995736766e-17,
    9.184850993605148e-17,
    1.2246467991473532e-16,
];

/// $\tan(\pi/8)$, where the second reduction starts.
const TAN_PI_8: f64 = 0.41421356237309503;

/// The angle of the point (x, y) in $(-\pi, \pi]$, as `y.atan2(x)` within 2 ulp; for zeros,
/// infinities and NaN exactly `y.atan2(x)`.
///
/// Always inlined into the angle kernels (once per edge, three times per face), with libm's
/// special cases out of line.
#[inline(always)]
pub fn atan2(y: f64, x: f64) -> f64 {
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (mn, mx) = if swap { (ax, ay) } else { (ay, ax) };
    // Both zero, an infinity or a NaN: libm's conventions (rare: the kernels' inputs are
    // finite and not both zero).
    if !(mx > 0.0 && mx < f64::INFINITY && mn <= mx) {
        return libm_atan2(y, x);
    }
    // u = t or (t - 1)/(t + 1) with t = mn/mx, in one division either way; selects, not
    // branches, since the octants of consecutive inputs are unpredictable.
    let big = mn > TAN_PI_8 * mx;
    let num = if big { mn - mx } else { mn };
    let den = if big { mn + mx } else { mx };
    let u = num / den;
    // The result is C ± (B + atan u), C ∈ {0, π/2, π} by the octant and B ∈ {0, π/4}: that is
    // (k π/4) + v + v s P(s), v = ±u.
    let neg = x < 0.0;
    let flip = swap != neg;
    let c = 2 * swap as usize + 4 * (neg && !swap) as usize;
    let k = if flip {
        c - big as usize
    } else {
        c + big as usize
    };
    let v = if flip { -u } else { u };
    let s = u * u;
    // P(s) by Estrin's scheme (a short dependency chain).
    let s2 = s * s;
    let s4 = s2 * s2;
    let q = |i: usize| P[i] + P[i + 1] * s;
    let p = (q(0) + q(2) * s2) + s4 * ((q(4) + q(6) * s2) + s4 * (q(8) + q(10) * s2));
    let r = OCTANT_HI[k] + (v + (v * s * p + OCTANT_LO[k]));
    r.copysign(y)
}

/// libm's `y.atan2(x)`, out of line: the rare special values of [`atan2`].
#[cold]
#[inline(never)]
fn libm_atan2(y: f64, x: f64) -> f64 {
    y.atan2(x)
}

#[cfg(test)]
mod tests {
    use super::atan2;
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

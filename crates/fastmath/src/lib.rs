//! Inline `sin_cos` and `atan` for roughtraj's per-step hot paths (terrain heights, wheel
//! frames, steering angles), within about one ulp of libm's at a fraction of its cost.
//!
//! Both use the classic fdlibm argument reductions and minimax polynomials; non-finite or huge
//! arguments fall back to std, so special values behave exactly as libm's. The accuracy is
//! absolute for `sin_cos` (2.3e-16: heights and attitudes need absolute accuracy) and relative
//! for `atan` (2.3e-16·|atan x|). [`sin_cos_quarter`] and [`atan_div`] are shorter-latency
//! variants for small angles and for atan(y/x) without forming the quotient.
//!
//! The tests compare every trigonometric function with the `libm` crate (an independent port
//! of musl's libm) over its documented range (tests/libm_oracle.rs). The constants are
//! fdlibm's; its copyright notice is in the crate's NOTICE file.
//!
//! ```
//! let (s, c) = roughtraj_fastmath::sin_cos(0.3);
//! assert!((s - 0.3_f64.sin()).abs() <= 2.3e-16 && (c - 0.3_f64.cos()).abs() <= 2.3e-16);
//! let a = roughtraj_fastmath::atan(-2.0);
//! assert!((a - (-2.0_f64).atan()).abs() <= 2.3e-16 * a.abs());
//! ```

// The constants below (the minimax coefficients of sin, cos and atan, the atan breakpoint
// values and, in `sin_cos`, the split of π/2) are fdlibm's (k_sin.c, k_cos.c, s_atan.c,
// e_rem_pio2.c), which asks that its notice be preserved (also in this crate's NOTICE file):
//
//   Copyright (C) 1993 by Sun Microsystems, Inc. All rights reserved.
//
//   Developed at SunPro, a Sun Microsystems, Inc. business.
//   Permission to use, copy, modify, and distribute this
//   software is freely granted, provided that this notice
//   is preserved.

// sin y ≈ y + y³·(S1 + z·(S2 + … + z·S6)), z = y².
const S1: f64 = -0.16666666666666632;
const S2: f64 = 0.00833333333332249;
const S3: f64 = -0.0001984126982985795;
const S4: f64 = 2.7557313707070068e-06;
const S5: f64 = -2.5050760253406863e-08;
const S6: f64 = 1.58969099521155e-10;
// cos y ≈ 1 − z/2 + z²·(C1 + z·(C2 + … + z·C6)).
const C1: f64 = 0.0416666666666666;
const C2: f64 = -0.001388888888887411;
const C3: f64 = 2.480158728947673e-05;
const C4: f64 = -2.7557314351390663e-07;
const C5: f64 = 2.087572321298175e-09;
const C6: f64 = -1.1359647557788195e-11;

// atan of the breakpoints 1/2, 1, 3/2, ∞, split into high and low parts.
const ATAN_HI: [f64; 4] = [
    4.636_476_090_008_061e-1,
    std::f64::consts::FRAC_PI_4,
    9.827_937_232_473_29e-1,
    std::f64::consts::FRAC_PI_2,
];
const ATAN_LO: [f64; 4] = [
    2.269_877_745_296_168_7e-17,
    3.061_616_997_868_383e-17,
    1.390_331_103_123_099_8e-17,
    6.123_233_995_736_766e-17,
];
const ATAN_T: [f64; 11] = [
    3.333_333_333_333_293e-1,
    -1.999_999_999_987_648_3e-1,
    1.428_571_427_250_346_6e-1,
    -1.111_111_040_546_235_6e-1,
    9.090_887_133_436_507e-2,
    -7.691_876_205_044_83e-2,
    6.661_073_137_387_531e-2,
    -5.833_570_133_790_573e-2,
    4.976_877_994_615_932e-2,
    -3.653_157_274_421_691_6e-2,
    1.628_582_011_536_578_2e-2,
];

/// Largest |x| taken by the inline reduction of [`sin_cos`]; beyond it, libm.
const SIN_COS_INLINE_MAX: f64 = 1.0e5;

/// `(sin x, cos x)` within 2.3e-16 (one ulp of 1) of libm's, absolute — terrain heights and
/// vehicle attitudes need absolute, not relative, accuracy — at about a third of libm's cost.
/// The analytic terrains use it; so may any hot path that needs the same accuracy.
///
/// For |x| ≤ 1e5: x = k·π/2 + y with |y| ≤ π/4, k = round(2x/π) (< 2¹⁶), reduced with π/2 split
/// as P1 + P2 + P2T where P1 and P2 carry 33 significant bits (so k·P1 and k·P2 are exact and,
/// by Sterbenz, so is x − k·P1); then the fdlibm minimax polynomials for sin and cos on
/// [−π/4, π/4] (error below 1 ulp) and the quadrant k mod 4. Larger or non-finite x: libm.
///
/// ```
/// let (s, c) = roughtraj_fastmath::sin_cos(1.0);
/// assert!((s - 1.0_f64.sin()).abs() <= 2.3e-16 && (c - 1.0_f64.cos()).abs() <= 2.3e-16);
/// ```
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    // π/2 = P1 + P2 + P2T (fdlibm's pio2_1, pio2_2, pio2_2t).
    const P1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
    const P2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000);
    const P2T: f64 = f64::from_bits(0x3BA3_198A_2E03_7073);
    // Adding and subtracting 1.5·2⁵² rounds a |v| < 2⁵¹ to the nearest integer.
    const ROUND: f64 = 6_755_399_441_055_744.0;

    // One comparison that also sends NaN to libm (`x.is_nan() ||` costs a few % of a settle).
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(x.abs() <= SIN_COS_INLINE_MAX) {
        return x.sin_cos();
    }
    let k = (x * std::f64::consts::FRAC_2_PI + ROUND) - ROUND;
    let y = ((x - k * P1) - k * P2) - k * P2T;
    let z = y * y;
    let sin = y + y * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let cos = 1.0 - 0.5 * z + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    // |k| < 2¹⁶, so the conversion is exact; the quadrant is k mod 4 (two's complement).
    match (k as i64) & 3 {
        0 => (sin, cos),
        1 => (cos, -sin),
        2 => (-sin, -cos),
        _ => (-cos, sin),
    }
}

/// `atan x` (rad, in [−π/2, π/2]) within ~1 ulp of libm's: fdlibm's reduction to
/// |t| ≤ 7/16 around the breakpoints 0, 1/2, 1, 3/2, ∞ and its 11-term odd polynomial.
#[inline]
pub fn atan(x: f64) -> f64 {
    let a = x.abs();
    // NaN, and |x| ≥ 2⁶⁶ where atan x rounds to ±π/2: std.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(a < 7.378_697_629_483_821e19) {
        return x.atan();
    }
    let (id, t) = if a < 0.4375 {
        if a < 7.450_580_596_923_828e-9 {
            // |x| < 2⁻²⁷: atan x = x to double precision.
            return x;
        }
        (usize::MAX, x)
    } else if a < 1.1875 {
        if a < 0.6875 {
            (0, (2.0 * a - 1.0) / (2.0 + a))
        } else {
            (1, (a - 1.0) / (a + 1.0))
        }
    } else if a < 2.4375 {
        (2, (a - 1.5) / (1.0 + 1.5 * a))
    } else {
        (3, -1.0 / a)
    };
    let z = t * t;
    let w = z * z;
    let s1 = z
        * (ATAN_T[0]
            + w * (ATAN_T[2]
                + w * (ATAN_T[4] + w * (ATAN_T[6] + w * (ATAN_T[8] + w * ATAN_T[10])))));
    let s2 = w * (ATAN_T[1] + w * (ATAN_T[3] + w * (ATAN_T[5] + w * (ATAN_T[7] + w * ATAN_T[9]))));
    match (ATAN_HI.get(id), ATAN_LO.get(id)) {
        (Some(&hi), Some(&lo)) => {
            let r = hi - ((t * (s1 + s2) - lo) - t);
            if x < 0.0 { -r } else { r }
        }
        _ => t - t * (s1 + s2),
    }
}

/// [`sin_cos`] with a shorter chain of dependent operations for |x| ≤ π/4 (steering angles,
/// roll and pitch almost always are): no argument reduction, and the same fdlibm polynomials
/// evaluated in Estrin's scheme (z, z², z⁴ alongside the coefficient pairs) instead of Horner's.
/// Within 2.3e-16 of libm's (absolute); beyond ±π/4, and for NaN, [`sin_cos`].
#[inline(always)]
pub fn sin_cos_quarter(x: f64) -> (f64, f64) {
    // One comparison that also sends NaN to the general routine.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    if !(x.abs() <= std::f64::consts::FRAC_PI_4) {
        return sin_cos(x);
    }
    let z = x * x;
    let z2 = z * z;
    let z4 = z2 * z2;
    let ps = (S1 + z * S2) + z2 * (S3 + z * S4) + z4 * (S5 + z * S6);
    let pc = (C1 + z * C2) + z2 * (C3 + z * C4) + z4 * (C5 + z * C6);
    (x + (x * z) * ps, (1.0 - 0.5 * z) + z2 * pc)
}

/// `atan(y / x)` (rad, in [−π/2, π/2]) for x ≠ 0, within about one ulp, with a single
/// division: fdlibm's reduction around the breakpoints 0, 1/2, 1, 3/2, ∞ of a = |y/x| is
/// written in terms of |y| and |x| (e.g. t = (|y| − |x|)/(|y| + |x|) instead of
/// (a − 1)/(a + 1)), so the quotient y/x is never formed first; its polynomial is evaluated in
/// Estrin's scheme. Magnitudes beyond 1e300 or all below 1e-290 take
/// [`atan`] of the quotient (so an infinite |y| gives ±π/2); NaN gives NaN.
#[inline(always)]
pub fn atan_div(y: f64, x: f64) -> f64 {
    let (ay, ax) = (y.abs(), x.abs());
    let larger = ay.max(ax);
    if !(larger < 1e300 && larger > 1e-290) {
        // Products below could overflow, or lose bits among subnormals: divide first.
        return atan(y / x);
    }
    let (id, t) = if ay < 0.4375 * ax {
        let t = y / x;
        if ay < 7.450_580_596_923_828e-9 * ax {
            // |y/x| < 2⁻²⁷: atan t = t to double precision.
            return t;
        }
        return t - t * atan_series(t * t);
    } else if ay < 1.1875 * ax {
        if ay < 0.6875 * ax {
            // (2a − 1)/(2 + a); 2|y| − |x| is exact here (Sterbenz).
            (0, (2.0 * ay - ax) / (2.0 * ax + ay))
        } else {
            // (a − 1)/(a + 1); |y| − |x| is exact.
            (1, (ay - ax) / (ay + ax))
        }
    } else if ay < 2.4375 * ax {
        // (a − 1.5)/(1 + 1.5·a).
        (2, (ay - 1.5 * ax) / (ax + 1.5 * ay))
    } else {
        // −1/a (also |y| = ∞, and NaN, which propagates).
        (3, -ax / ay)
    };
    let (hi, lo) = (ATAN_HI[id], ATAN_LO[id]);
    let r = hi - ((t * atan_series(t * t) - lo) - t);
    if (y < 0.0) != (x < 0.0) { -r } else { r }
}

/// `angle` wrapped to (−π, π] (rad): unchanged, bit for bit, when already in that range;
/// otherwise `angle.rem_euclid(2π)`, less 2π when above π (the rounded 2π puts the result
/// ~|angle|·2⁻⁵³ off a whole number of exact turns). NaN and infinities give NaN. The one wrap of the workspace: suspension's joint and rim angles use it, and so should
/// every output angle and angle difference.
///
/// ```
/// use roughtraj_fastmath::wrap_angle;
/// use std::f64::consts::PI;
/// assert_eq!(wrap_angle(-0.1), -0.1);
/// assert_eq!(wrap_angle(-PI), PI);
/// assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
/// ```
#[inline]
pub fn wrap_angle(angle: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if angle > -PI && angle <= PI {
        return angle;
    }
    let w = angle.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

/// T0·z + T1·z² + … + T10·z¹¹ in Estrin's scheme.
#[inline(always)]
fn atan_series(z: f64) -> f64 {
    let z2 = z * z;
    let z4 = z2 * z2;
    let z8 = z4 * z4;
    let q0 = (ATAN_T[0] + z * ATAN_T[1]) + z2 * (ATAN_T[2] + z * ATAN_T[3]);
    let q1 = (ATAN_T[4] + z * ATAN_T[5]) + z2 * (ATAN_T[6] + z * ATAN_T[7]);
    let q2 = (ATAN_T[8] + z * ATAN_T[9]) + z2 * ATAN_T[10];
    z * ((q0 + z4 * q1) + z8 * q2)
}

#[cfg(test)]
mod sin_cos_tests {
    use super::sin_cos;
    use proptest::prelude::*;

    /// Two ulps of 1: the bound on |fast − libm| (each within about one ulp of the truth).
    const TOL: f64 = 2.0 * f64::EPSILON;

    fn check(x: f64) {
        let (s, c) = sin_cos(x);
        let (s0, c0) = x.sin_cos();
        assert!((s - s0).abs() <= TOL, "sin({x:e}): {s:e} vs libm {s0:e}");
        assert!((c - c0).abs() <= TOL, "cos({x:e}): {c:e} vs libm {c0:e}");
    }

    proptest! {
        #[test]
        fn sin_cos_matches_libm_on_terrain_arguments(x in -100.0..100.0f64) {
            check(x);
        }

        #[test]
        fn sin_cos_matches_libm_up_to_the_inline_limit(x in -1.0e5..1.0e5f64) {
            check(x);
        }

        #[test]
        fn sin_cos_matches_libm_near_quadrant_boundaries_and_zeros(
            k in -60_000i32..60_000, eighths in 0u8..2, d in -1e-9..1e-9f64,
        ) {
            // Near k·π/2 (zeros of sin or cos) and k·π/2 + π/4 (where the quadrant flips).
            let x = f64::from(k) * std::f64::consts::FRAC_PI_2
                + f64::from(eighths) * std::f64::consts::FRAC_PI_4
                + d;
            check(x);
        }
    }

    #[test]
    fn sin_cos_special_values() {
        for x in [
            0.0,
            -0.0,
            1e-300,
            -1e-300,
            1e-8,
            std::f64::consts::PI,
            1.0e5,
            -1.0e5,
        ] {
            check(x);
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        // Beyond the inline range, and non-finite input, it is libm's answer exactly.
        for x in [1.0e5 + 1.0, -3.0e7, 1e300] {
            assert_eq!(sin_cos(x), x.sin_cos());
        }
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos(f64::INFINITY);
        assert!(s.is_nan() && c.is_nan());
    }
}

#[cfg(test)]
mod atan_tests {
    use super::{atan, sin_cos};
    use proptest::prelude::*;

    /// Deterministic sweep of `n` points over [lo, hi].
    fn sweep(lo: f64, hi: f64, n: u32) -> impl Iterator<Item = f64> {
        (0..=n).map(move |i| lo + (hi - lo) * f64::from(i) / f64::from(n))
    }

    #[test]
    fn sin_cos_matches_std_to_1e_15() {
        for x in sweep(-20.0, 20.0, 200_000).chain(sweep(-1e5, 1e5, 20_000)) {
            let (s, c) = sin_cos(x);
            assert!(
                (s - x.sin()).abs() <= 1e-15,
                "sin({x}) = {s} vs {}",
                x.sin()
            );
            assert!(
                (c - x.cos()).abs() <= 1e-15,
                "cos({x}) = {c} vs {}",
                x.cos()
            );
        }
    }

    #[test]
    fn sin_cos_special_values_follow_std() {
        // Zero's sign is not preserved (sin(−0) gives +0); the value is.
        for x in [0.0, -0.0] {
            assert_eq!(sin_cos(x), (0.0, 1.0));
        }
        for x in [1e6, -3e7, 1e300] {
            let (s, c) = sin_cos(x);
            assert_eq!(s.to_bits(), x.sin().to_bits());
            assert_eq!(c.to_bits(), x.cos().to_bits());
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(x);
            assert!(s.is_nan() && c.is_nan());
        }
    }

    #[test]
    fn atan_matches_std_to_one_ulp_relative() {
        let check = |x: f64| {
            let (a, b) = (atan(x), x.atan());
            assert!(
                (a - b).abs() <= 2.3e-16 * b.abs(),
                "atan({x}) = {a} vs {b}, off by {}",
                (a - b) / b
            );
        };
        for x in sweep(-5.0, 5.0, 400_001) {
            check(x);
        }
        for e in -40..=80 {
            let x = 10f64.powf(f64::from(e) / 4.0);
            check(x);
            check(-x);
        }
        // Breakpoints of the reduction and their neighbours.
        for b in [
            0.4375_f64,
            0.6875,
            1.1875,
            2.4375,
            7.450_580_596_923_828e-9,
            7.378_697_629_483_821e19,
        ] {
            for x in [
                b,
                f64::from_bits(b.to_bits() - 1),
                f64::from_bits(b.to_bits() + 1),
            ] {
                check(x);
                check(-x);
            }
        }
    }

    #[test]
    fn atan_special_values_follow_std() {
        for x in [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
            -1e300,
            1e-300,
        ] {
            assert_eq!(atan(x).to_bits(), x.atan().to_bits(), "x = {x}");
        }
        assert!(atan(f64::NAN).is_nan());
    }

    proptest! {
        #[test]
        fn random_arguments_match_std(x in -10.0..10.0f64, y in -1e5..1e5f64) {
            let (s, c) = sin_cos(y);
            prop_assert!((s - y.sin()).abs() <= 1e-15 && (c - y.cos()).abs() <= 1e-15);
            let (a, b) = (atan(x), x.atan());
            prop_assert!((a - b).abs() <= 2.3e-16 * b.abs());
        }
    }
}

#[cfg(test)]
mod quarter_tests {
    use super::{atan_div, sin_cos_quarter as sin_cos};

    #[test]
    fn atan_div_matches_libm_atan2_in_every_reduction_interval() {
        // Ratios from 1e-12 to 1e12 (every interval and its boundaries), all sign combinations,
        // against libm's atan2 folded to atan(y/x) (atan2 sees the exact quotient, as we do).
        let n = 20_000;
        for i in 0..=n {
            let a = 10f64.powf(-12.0 + 24.0 * f64::from(i) / f64::from(n));
            for (y, x) in [(a, 1.0), (-a, 1.0), (a, -1.0), (-a, -1.0), (0.37 * a, 0.37)] {
                let r = atan_div(y, x);
                let want = if x > 0.0 { y.atan2(x) } else { (-y).atan2(-x) };
                assert!(
                    (r - want).abs() <= 2.3e-16 * want.abs(),
                    "atan({y}/{x}): {r} vs {want}"
                );
            }
        }
        for b in [0.4375, 0.6875, 1.1875, 2.4375, 7.450_580_596_923_828e-9] {
            for y in [b, b * (1.0 + f64::EPSILON), b * (1.0 - f64::EPSILON)] {
                let (r, want) = (atan_div(y, 1.0), y.atan());
                assert!(
                    (r - want).abs() <= 2.3e-16 * want,
                    "atan({y}): {r} vs {want}"
                );
            }
        }
        assert_eq!(atan_div(0.0, 1.0), 0.0);
        assert_eq!(atan_div(1e300, 1e-300), std::f64::consts::FRAC_PI_2);
        assert_eq!(atan_div(-1e300, 1e-300), -std::f64::consts::FRAC_PI_2);
        assert_eq!(atan_div(f64::INFINITY, 2.0), std::f64::consts::FRAC_PI_2);
        assert!(atan_div(f64::NAN, 1.0).is_nan() && atan_div(1.0, f64::NAN).is_nan());
        for (y, x) in [
            (1e305, 2e305),
            (-3e-300, 1e-300),
            (1e-320, 3e-320),
            (5.0, 1e-310),
        ] {
            let (r, want) = (atan_div(y, x), y.atan2(x));
            assert!(
                (r - want).abs() <= 2.3e-16 * want.abs(),
                "atan({y}/{x}): {r} vs {want}"
            );
        }
    }

    #[test]
    fn matches_libm_to_one_ulp_of_one_on_and_beyond_the_quarter_turn() {
        // Dense over ±π/2 (both branches, and the boundary), then a few far and special values.
        let n = 200_000;
        for i in -n..=n {
            let x = std::f64::consts::FRAC_PI_2 * f64::from(i) / f64::from(n);
            let (s, c) = sin_cos(x);
            assert!(
                (s - x.sin()).abs() <= 2.3e-16,
                "sin {x}: {s} vs {}",
                x.sin()
            );
            assert!(
                (c - x.cos()).abs() <= 2.3e-16,
                "cos {x}: {c} vs {}",
                x.cos()
            );
        }
        for x in [
            std::f64::consts::FRAC_PI_4,
            -std::f64::consts::FRAC_PI_4,
            1e-300,
            -0.0,
            0.0,
            12.5,
            -3.0,
        ] {
            let (s, c) = sin_cos(x);
            assert!(
                (s - x.sin()).abs() <= 2.3e-16 && (c - x.cos()).abs() <= 2.3e-16,
                "{x}"
            );
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }
}

#[cfg(test)]
mod wrap_tests {
    use super::wrap_angle;
    use proptest::prelude::*;
    use std::f64::consts::{PI, TAU};

    proptest! {
        #[test]
        fn in_range_angles_are_unchanged(a in -PI..=PI) {
            prop_assume!(a > -PI);
            prop_assert_eq!(wrap_angle(a).to_bits(), a.to_bits());
        }

        #[test]
        fn wrapped_angles_are_in_range_and_a_whole_number_of_turns_away(
            a in -1.0e4..1.0e4f64,
        ) {
            let w = wrap_angle(a);
            prop_assert!(w > -PI && w <= PI, "{a} → {w}");
            let turns = (a - w) / TAU;
            // rem_euclid is exact; the 2π it subtracts is rounded: ~|a|·2⁻⁵² off a whole turn.
            prop_assert!((turns - turns.round()).abs() <= 1e-12, "{a} → {w}: {turns} turns");
        }
    }

    #[test]
    fn boundaries_and_special_values() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert_eq!(wrap_angle(TAU), 0.0);
        assert_eq!(wrap_angle(-1e-300), -1e-300);
        assert!(wrap_angle(f64::NAN).is_nan());
        assert!(wrap_angle(f64::INFINITY).is_nan());
    }
}

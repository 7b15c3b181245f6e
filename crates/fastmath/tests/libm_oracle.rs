//! roughtraj-fastmath against an independent oracle: the `libm` crate (a Rust port of musl's
//! libm), not the platform's libm that the unit tests compare with. Random arguments over each
//! function's documented range, and the bounds its docs claim:
//!
//! - `sin_cos`, `sin_cos_quarter`: |fast − libm| ≤ 2.3e-16, absolute, for every finite x (the
//!   inline path up to |x| = 1e5, std beyond);
//! - `atan`: |fast − libm| ≤ 2.3e-16·|atan x|, relative, for every finite x;
//! - `atan_div(y, x)`: the same relative bound against atan2(y, x) folded to (−π/2, π/2], for
//!   x ≠ 0 and magnitudes from subnormal to 1e308.
//!
//! NaN in, NaN out; infinities as libm.

use proptest::prelude::*;
use roughtraj_fastmath::{atan, atan_div, sin_cos, sin_cos_quarter};

/// The documented bound: about one ulp of 1 (absolute) or of the result (relative).
const BOUND: f64 = 2.3e-16;

/// Cases per property: the functions cost nanoseconds, so many cases stay quick.
const CASES: u32 = 20_000;

fn check_sin_cos(f: fn(f64) -> (f64, f64), name: &str, x: f64) -> Result<(), TestCaseError> {
    let (s, c) = f(x);
    let (s0, c0) = (libm::sin(x), libm::cos(x));
    prop_assert!(
        (s - s0).abs() <= BOUND,
        "{name}: sin({x:e}) = {s:e}, libm {s0:e}"
    );
    prop_assert!(
        (c - c0).abs() <= BOUND,
        "{name}: cos({x:e}) = {c:e}, libm {c0:e}"
    );
    Ok(())
}

fn check_atan(got: f64, want: f64, what: &str) -> Result<(), TestCaseError> {
    prop_assert!(
        (got - want).abs() <= BOUND * want.abs(),
        "{what} = {got:e}, libm {want:e} (relative error {:e})",
        (got - want) / want
    );
    Ok(())
}

/// atan(y/x) from libm's atan2, which sees the exact quotient as `atan_div` does.
fn libm_atan_of_quotient(y: f64, x: f64) -> f64 {
    if x > 0.0 {
        libm::atan2(y, x)
    } else {
        libm::atan2(-y, -x)
    }
}

/// A finite f64 of either sign with a log-uniform magnitude 10^e, e in [lo, hi].
fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo..hi, any::<bool>()).prop_map(|(e, negative)| {
        let m = 10f64.powf(e);
        if negative { -m } else { m }
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    #[test]
    fn sin_cos_within_bound_on_terrain_and_attitude_arguments(x in -100.0..100.0f64) {
        check_sin_cos(sin_cos, "sin_cos", x)?;
    }

    #[test]
    fn sin_cos_within_bound_up_to_the_inline_limit(x in -1.0e5..1.0e5f64) {
        check_sin_cos(sin_cos, "sin_cos", x)?;
    }

    #[test]
    fn sin_cos_within_bound_at_any_magnitude(x in log_uniform(-300.0, 308.0)) {
        check_sin_cos(sin_cos, "sin_cos", x)?;
    }

    #[test]
    fn sin_cos_within_bound_next_to_multiples_of_an_eighth_turn(
        k in -120_000i32..120_000, d in -1e-6..1e-6f64,
    ) {
        // k·π/4: zeros of sin or cos, and where the quadrant of the reduction flips.
        let x = f64::from(k) * std::f64::consts::FRAC_PI_4 + d;
        check_sin_cos(sin_cos, "sin_cos", x)?;
    }

    #[test]
    fn sin_cos_quarter_within_bound_on_and_beyond_the_quarter_turn(x in -4.0..4.0f64) {
        check_sin_cos(sin_cos_quarter, "sin_cos_quarter", x)?;
    }

    #[test]
    fn sin_cos_quarter_within_bound_for_small_angles(x in log_uniform(-300.0, 0.0)) {
        check_sin_cos(sin_cos_quarter, "sin_cos_quarter", x)?;
    }

    #[test]
    fn atan_within_relative_bound_near_the_breakpoints(x in -5.0..5.0f64) {
        check_atan(atan(x), libm::atan(x), &format!("atan({x:e})"))?;
    }

    #[test]
    fn atan_within_relative_bound_at_any_magnitude(x in log_uniform(-300.0, 308.0)) {
        check_atan(atan(x), libm::atan(x), &format!("atan({x:e})"))?;
    }

    #[test]
    fn atan_div_within_relative_bound_for_ratios_of_any_size(
        y in log_uniform(-12.0, 12.0), x in log_uniform(-3.0, 3.0),
    ) {
        let want = libm_atan_of_quotient(y, x);
        check_atan(atan_div(y, x), want, &format!("atan_div({y:e}, {x:e})"))?;
    }

    #[test]
    fn atan_div_within_relative_bound_for_extreme_magnitudes(
        y in log_uniform(-320.0, 308.0), x in log_uniform(-320.0, 308.0),
    ) {
        let want = libm_atan_of_quotient(y, x);
        // Where y/x underflows to zero both give zero; the relative bound covers that too.
        check_atan(atan_div(y, x), want, &format!("atan_div({y:e}, {x:e})"))?;
    }
}

#[test]
fn atan_div_of_an_underflowing_quotient_is_zero() {
    for (y, x) in [(1e-300, 1e300), (-1e-320, 3e10)] {
        assert_eq!(atan_div(y, x), libm_atan_of_quotient(y, x), "{y:e}/{x:e}");
    }
}

#[test]
fn special_values_follow_libm() {
    for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        for (name, (s, c)) in [("sin_cos", sin_cos(x)), ("quarter", sin_cos_quarter(x))] {
            assert!(s.is_nan() && c.is_nan(), "{name}({x}) = ({s}, {c})");
            assert!(libm::sin(x).is_nan() && libm::cos(x).is_nan());
        }
    }
    assert!(atan(f64::NAN).is_nan() && libm::atan(f64::NAN).is_nan());
    for x in [f64::INFINITY, f64::NEG_INFINITY, 0.0, 1e300, -1e-300] {
        assert_eq!(atan(x), libm::atan(x), "atan({x})");
    }
    assert_eq!(
        atan_div(f64::INFINITY, 2.0),
        libm::atan2(f64::INFINITY, 2.0)
    );
    assert!(atan_div(f64::NAN, 1.0).is_nan() && atan_div(1.0, f64::NAN).is_nan());
}

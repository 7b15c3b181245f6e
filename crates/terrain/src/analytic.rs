//! Analytic surfaces with exact gradients: [`Plane`], [`Wave`], [`Bump`], [`Crater`], and the
//! closed enum [`Analytic`] over them (a concrete type for allocation-free, dyn-free sums).
//!
//! All coordinates are world-frame metres (x, y horizontal, z up); gradients are dimensionless.

use crate::{Domain, Terrain, TerrainError, TerrainSample};

/// A constructor parameter that is out of range.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("parameter `{field}` = {value} is invalid: it must be {requirement}")]
pub struct ParameterError {
    /// Name of the offending field (as in [`crate::TerrainSpec`]).
    pub field: &'static str,
    /// The value given.
    pub value: f64,
    /// What the value must satisfy, e.g. "finite and > 0".
    pub requirement: &'static str,
}

/// Requirement text for finite parameters.
pub(crate) const FINITE: &str = "a finite number";
/// Requirement text for strictly positive parameters.
pub(crate) const POSITIVE: &str = "finite and > 0";

pub(crate) fn check_finite(field: &'static str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ParameterError {
            field,
            value,
            requirement: FINITE,
        })
    }
}

pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ParameterError {
            field,
            value,
            requirement: POSITIVE,
        })
    }
}

#[inline]
pub(crate) fn check_point(x: f64, y: f64) -> Result<(), TerrainError> {
    if x.is_finite() && y.is_finite() {
        Ok(())
    } else {
        Err(TerrainError::NonFinite { x, y })
    }
}

/// A plane z = height + slope_x·x + slope_y·y (metres; slopes are dz/dx and dz/dy).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Plane {
    /// Height at the origin, metres.
    pub height: f64,
    /// dz/dx.
    pub slope_x: f64,
    /// dz/dy.
    pub slope_y: f64,
}

impl Plane {
    /// The flat plane z = 0.
    pub const FLAT: Plane = Plane {
        height: 0.0,
        slope_x: 0.0,
        slope_y: 0.0,
    };

    /// A plane with validated (finite) parameters.
    pub fn new(height: f64, slope_x: f64, slope_y: f64) -> Result<Self, ParameterError> {
        Ok(Plane {
            height: check_finite("height", height)?,
            slope_x: check_finite("slope_x", slope_x)?,
            slope_y: check_finite("slope_y", slope_y)?,
        })
    }

    /// Whether the plane is horizontal (both slopes exactly zero), at any height.
    pub fn is_level(&self) -> bool {
        self.slope_x == 0.0 && self.slope_y == 0.0
    }

    #[inline]
    fn eval(&self, x: f64, y: f64) -> TerrainSample {
        TerrainSample {
            height: self.height + self.slope_x * x + self.slope_y * y,
            dz_dx: self.slope_x,
            dz_dy: self.slope_y,
        }
    }
}

impl Terrain for Plane {
    #[inline]
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        check_point(x, y)?;
        Ok(self.eval(x, y))
    }
    fn domain(&self) -> Domain {
        Domain::Unbounded
    }
}

/// A corrugated surface z = A·sin(kx·x + px)·cos(ky·y + py).
///
/// Gradient: ∂z/∂x = A·kx·cos(kx·x + px)·cos(ky·y + py),
/// ∂z/∂y = −A·ky·sin(kx·x + px)·sin(ky·y + py).
/// Wave numbers are in rad/m (wavelength 2π/k); phases in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wave {
    amplitude: f64,
    kx: f64,
    ky: f64,
    phase_x: f64,
    phase_y: f64,
    /// (sin, cos) of the x factor's argument when kx = 0 (it is then the constant phase_x).
    fixed_x: Option<(f64, f64)>,
    /// (sin, cos) of the y factor's argument when ky = 0.
    fixed_y: Option<(f64, f64)>,
}

impl Wave {
    /// A wave with amplitude `amplitude` (m), wave numbers `kx`, `ky` (rad/m) and phases
    /// `phase_x`, `phase_y` (rad). All must be finite.
    pub fn new(
        amplitude: f64,
        kx: f64,
        ky: f64,
        phase_x: f64,
        phase_y: f64,
    ) -> Result<Self, ParameterError> {
        let (kx, ky) = (check_finite("kx", kx)?, check_finite("ky", ky)?);
        let (phase_x, phase_y) = (
            check_finite("phase_x", phase_x)?,
            check_finite("phase_y", phase_y)?,
        );
        // A wave constant along one axis (a corrugation) needs one sin_cos per sample, not two:
        // with k = 0 the argument k·x + p is exactly p for every finite x.
        Ok(Wave {
            amplitude: check_finite("amplitude", amplitude)?,
            kx,
            ky,
            phase_x,
            phase_y,
            fixed_x: (kx == 0.0).then(|| sin_cos(phase_x)),
            fixed_y: (ky == 0.0).then(|| sin_cos(phase_y)),
        })
    }

    /// Amplitude A, metres.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }
    /// Wave numbers (kx, ky), rad/m.
    pub fn wave_numbers(&self) -> (f64, f64) {
        (self.kx, self.ky)
    }
    /// Phases (px, py), radians.
    pub fn phases(&self) -> (f64, f64) {
        (self.phase_x, self.phase_y)
    }

    #[inline]
    fn eval(&self, x: f64, y: f64) -> TerrainSample {
        let (sa, ca) = match self.fixed_x {
            Some(sc) => sc,
            None => sin_cos(self.kx * x + self.phase_x),
        };
        let (sb, cb) = match self.fixed_y {
            Some(sc) => sc,
            None => sin_cos(self.ky * y + self.phase_y),
        };
        TerrainSample {
            height: self.amplitude * sa * cb,
            dz_dx: self.amplitude * self.kx * ca * cb,
            dz_dy: -self.amplitude * self.ky * sa * sb,
        }
    }
}

impl Terrain for Wave {
    #[inline]
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        check_point(x, y)?;
        Ok(self.eval(x, y))
    }
    fn domain(&self) -> Domain {
        Domain::Unbounded
    }
}

/// A Gaussian bump z = A·exp(−((x−cx)² + (y−cy)²)/(2σ²)); a pit when A < 0.
///
/// Gradient: ∂z/∂x = −z·(x−cx)/σ², ∂z/∂y = −z·(y−cy)/σ².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bump {
    amplitude: f64,
    cx: f64,
    cy: f64,
    sigma: f64,
    inv_sigma2: f64,
}

impl Bump {
    /// A bump of peak height `amplitude` (m) centred at (`cx`, `cy`) (m) with standard deviation
    /// `sigma` (m, > 0).
    pub fn new(amplitude: f64, cx: f64, cy: f64, sigma: f64) -> Result<Self, ParameterError> {
        let sigma = check_positive("sigma", sigma)?;
        Ok(Bump {
            amplitude: check_finite("amplitude", amplitude)?,
            cx: check_finite("cx", cx)?,
            cy: check_finite("cy", cy)?,
            sigma,
            inv_sigma2: 1.0 / (sigma * sigma),
        })
    }

    /// Peak height A, metres.
    pub fn amplitude(&self) -> f64 {
        self.amplitude
    }
    /// Centre (cx, cy), metres.
    pub fn centre(&self) -> (f64, f64) {
        (self.cx, self.cy)
    }
    /// Standard deviation σ, metres.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    #[inline]
    fn eval(&self, x: f64, y: f64) -> TerrainSample {
        let (ex, ey) = (x - self.cx, y - self.cy);
        let z = self.amplitude * (-0.5 * (ex * ex + ey * ey) * self.inv_sigma2).exp();
        TerrainSample {
            height: z,
            dz_dx: -z * ex * self.inv_sigma2,
            dz_dy: -z * ey * self.inv_sigma2,
        }
    }
}

impl Terrain for Bump {
    #[inline]
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        check_point(x, y)?;
        Ok(self.eval(x, y))
    }
    fn domain(&self) -> Domain {
        Domain::Unbounded
    }
}

/// A C¹ crater: flat floor, smooth wall, flat rim crest, smooth decay to the far ground z = 0.
///
/// With r the distance to the centre (cx, cy), R the rim radius, u = r/R, D the depth of the floor
/// below the far ground, H the rim height and W the rim width:
///
/// - r ≤ R: z = −D + (D + H)(3u² − 2u³)  (smoothstep from −D at the centre to H at the rim);
/// - r > R: z = H·exp(−((r − R)/W)²).
///
/// dz/dr is 6(D + H)u(1 − u)/R inside and −2H(r − R)/W²·exp(−((r − R)/W)²) outside: both vanish
/// at r = 0 and r = R, so the surface and its gradient are continuous everywhere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crater {
    cx: f64,
    cy: f64,
    radius: f64,
    depth: f64,
    rim_height: f64,
    rim_width: f64,
}

impl Crater {
    /// A crater centred at (`cx`, `cy`) (m) with rim radius `radius` (m, > 0), floor `depth` below
    /// the far ground (m), `rim_height` above it (m) and `rim_width` (m, > 0, the e-folding
    /// distance of the outer slope).
    pub fn new(
        cx: f64,
        cy: f64,
        radius: f64,
        depth: f64,
        rim_height: f64,
        rim_width: f64,
    ) -> Result<Self, ParameterError> {
        Ok(Crater {
            cx: check_finite("cx", cx)?,
            cy: check_finite("cy", cy)?,
            radius: check_positive("radius", radius)?,
            depth: check_finite("depth", depth)?,
            rim_height: check_finite("rim_height", rim_height)?,
            rim_width: check_positive("rim_width", rim_width)?,
        })
    }

    /// Centre (cx, cy), metres.
    pub fn centre(&self) -> (f64, f64) {
        (self.cx, self.cy)
    }
    /// Rim radius R, metres.
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Floor depth D below the far ground, metres.
    pub fn depth(&self) -> f64 {
        self.depth
    }
    /// Rim height H above the far ground, metres.
    pub fn rim_height(&self) -> f64 {
        self.rim_height
    }
    /// Rim width W, metres.
    pub fn rim_width(&self) -> f64 {
        self.rim_width
    }

    #[inline]
    fn eval(&self, x: f64, y: f64) -> TerrainSample {
        let (ex, ey) = (x - self.cx, y - self.cy);
        let r = (ex * ex + ey * ey).sqrt();
        // g = (dz/dr)/r, finite at r = 0 inside the crater.
        let (z, g) = if r <= self.radius {
            let u = r / self.radius;
            let a = self.depth + self.rim_height;
            let z = -self.depth + a * u * u * (3.0 - 2.0 * u);
            (z, 6.0 * a * (1.0 - u) / (self.radius * self.radius))
        } else {
            let s = (r - self.radius) / self.rim_width;
            let z = self.rim_height * (-s * s).exp();
            (z, -2.0 * z * s / (self.rim_width * r))
        };
        TerrainSample {
            height: z,
            dz_dx: g * ex,
            dz_dy: g * ey,
        }
    }
}

impl Terrain for Crater {
    #[inline]
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        check_point(x, y)?;
        Ok(self.eval(x, y))
    }
    fn domain(&self) -> Domain {
        Domain::Unbounded
    }
}

/// Any analytic surface, as a concrete enum: `Sum<Analytic>` is evaluated without dynamic
/// dispatch or allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Analytic {
    /// A [`Plane`].
    Plane(Plane),
    /// A [`Wave`].
    Wave(Wave),
    /// A [`Bump`].
    Bump(Bump),
    /// A [`Crater`].
    Crater(Crater),
}

impl Analytic {
    /// Height and gradient at a point already known to be finite.
    #[inline]
    pub(crate) fn eval(&self, x: f64, y: f64) -> TerrainSample {
        match self {
            Analytic::Plane(p) => p.eval(x, y),
            Analytic::Wave(w) => w.eval(x, y),
            Analytic::Bump(b) => b.eval(x, y),
            Analytic::Crater(c) => c.eval(x, y),
        }
    }
}

impl Terrain for Analytic {
    #[inline]
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        check_point(x, y)?;
        Ok(self.eval(x, y))
    }
    fn domain(&self) -> Domain {
        Domain::Unbounded
    }
}

impl From<Plane> for Analytic {
    fn from(v: Plane) -> Self {
        Analytic::Plane(v)
    }
}
impl From<Wave> for Analytic {
    fn from(v: Wave) -> Self {
        Analytic::Wave(v)
    }
}
impl From<Bump> for Analytic {
    fn from(v: Bump) -> Self {
        Analytic::Bump(v)
    }
}
impl From<Crater> for Analytic {
    fn from(v: Crater) -> Self {
        Analytic::Crater(v)
    }
}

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
/// let (s, c) = roughtraj_terrain::analytic::sin_cos(1.0);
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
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

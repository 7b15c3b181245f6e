//! Analytic surfaces with exact gradients: [`Plane`], [`Wave`], [`Bump`], [`Crater`], and the
//! closed enum [`Analytic`] over them (a concrete type for allocation-free, dyn-free sums).
//!
//! All coordinates are world-frame metres (x, y horizontal, z up); gradients are dimensionless.

use crate::{Domain, Terrain, TerrainError, TerrainSample};

/// A constructor parameter that is out of range.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("parameter `{field}` = {} is invalid: it must be {requirement}", crate::Num(*value))]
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

/// Largest |height| (and amplitude, depth) accepted, m: f64 resolves 10⁶ m to 10⁻¹⁰ m, while at
/// 10¹⁵ m one unit in the last place is 0.125 m and attitudes come out wrong. Express heights
/// relative to a local datum.
pub const MAX_HEIGHT_M: f64 = 1e6;
/// Largest |x|, |y| of a terrain feature or offset accepted, m (covers UTM northings; 10⁻⁹ m
/// resolution).
pub const MAX_COORDINATE_M: f64 = 1e7;
/// Requirement text for heights.
pub(crate) const HEIGHT: &str =
    "finite with |value| <= 1e6 m (larger heights lose precision: subtract a local datum)";
/// Requirement text for horizontal coordinates.
pub(crate) const COORDINATE: &str =
    "finite with |value| <= 1e7 m (larger coordinates lose precision: use a local origin)";

pub(crate) fn check_height(field: &'static str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() && value.abs() <= MAX_HEIGHT_M {
        Ok(value)
    } else {
        Err(ParameterError {
            field,
            value,
            requirement: HEIGHT,
        })
    }
}

pub(crate) fn check_coordinate(field: &'static str, value: f64) -> Result<f64, ParameterError> {
    if value.is_finite() && value.abs() <= MAX_COORDINATE_M {
        Ok(value)
    } else {
        Err(ParameterError {
            field,
            value,
            requirement: COORDINATE,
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
            height: check_height("height", height)?,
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
            amplitude: check_height("amplitude", amplitude)?,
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
    fn feature_length(&self) -> Option<f64> {
        let k = self.kx.abs().max(self.ky.abs());
        (k > 0.0 && self.amplitude != 0.0).then(|| 1.0 / k)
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
            amplitude: check_height("amplitude", amplitude)?,
            cx: check_coordinate("cx", cx)?,
            cy: check_coordinate("cy", cy)?,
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
    fn feature_length(&self) -> Option<f64> {
        (self.amplitude != 0.0).then_some(self.sigma)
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
            cx: check_coordinate("cx", cx)?,
            cy: check_coordinate("cy", cy)?,
            radius: check_positive("radius", radius)?,
            depth: check_height("depth", depth)?,
            rim_height: check_height("rim_height", rim_height)?,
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
    fn feature_length(&self) -> Option<f64> {
        Some(self.rim_width.min(self.radius / 3.0))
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
    fn feature_length(&self) -> Option<f64> {
        match self {
            Analytic::Plane(_) => None,
            Analytic::Wave(w) => w.feature_length(),
            Analytic::Bump(b) => b.feature_length(),
            Analytic::Crater(c) => c.feature_length(),
        }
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

/// `(sin x, cos x)` within 2.3e-16 of libm's (absolute), inline: re-exported from
/// [`roughtraj_fastmath::sin_cos`], where its method and accuracy are documented. The analytic
/// terrains use it.
pub use roughtraj_fastmath::sin_cos;

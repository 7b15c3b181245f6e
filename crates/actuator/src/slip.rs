//! Wheel slip: the fraction of a wheel's rolling speed lost to the ground.
//!
//! The achieved ground speed of a wheel is (1 − s)·(actuator output), with the slip fraction s
//! clipped to [0, [`MAX_SLIP_FRACTION`]].

use crate::{ActuatorError, Attitude};

/// The largest slip fraction applied: slip is clipped to [0, 1), never reaching 1.
pub const MAX_SLIP_FRACTION: f64 = 1.0 - f64::EPSILON;

/// A slip model: the slip fraction at the vehicle's current attitude.
pub trait SlipModel: Clone + Send + Sync + std::fmt::Debug {
    /// The slip fraction s of every wheel at `attitude` (unclipped: the caller clips it to
    /// [0, 1)). NaN is an error reported by the caller.
    ///
    /// Must be a pure function of `attitude`: [`crate::Actuation`] caches the last value and
    /// reuses it while the attitude is unchanged (bit for bit).
    fn slip_fraction(&self, attitude: Attitude) -> f64;

    /// True when the model never slips (s = 0 everywhere).
    fn is_none(&self) -> bool;

    /// The derivatives (∂s/∂roll, ∂s/∂pitch) of the unclipped slip fraction at `attitude`, or
    /// None when the model cannot give them (exact derivatives are then unavailable). Where
    /// the model has a kink (a table's knot, a level attitude) the value is one-sided.
    fn slip_gradient(&self, attitude: Attitude) -> Option<(f64, f64)> {
        let _ = attitude;
        None
    }
}

/// Clip a slip fraction to [0, 1).
#[inline]
#[must_use]
pub fn clip_slip(s: f64) -> f64 {
    s.clamp(0.0, MAX_SLIP_FRACTION)
}

/// Slip as a tabulated function of the slope angle, linearly interpolated and held constant
/// beyond the ends.
#[derive(Debug, Clone, PartialEq)]
pub struct SlipTable {
    slope_rad: Vec<f64>,
    slip: Vec<f64>,
}

impl SlipTable {
    /// A table of slip fractions `slip[i]` at slope angles `slope_rad[i]` (rad, ≥ 0, strictly
    /// increasing).
    ///
    /// # Errors
    /// [`ActuatorError::InvalidSlip`] when the lengths differ, the table is empty, the slopes
    /// are negative, not finite or not strictly increasing, or a slip value is not finite.
    pub fn new(slope_rad: Vec<f64>, slip: Vec<f64>) -> Result<Self, ActuatorError> {
        let invalid = |reason: String| Err(ActuatorError::InvalidSlip { reason });
        if slope_rad.len() != slip.len() {
            return invalid(format!(
                "slip table has {} slopes but {} slip values: give one slip value per slope",
                slope_rad.len(),
                slip.len()
            ));
        }
        if slope_rad.is_empty() {
            return invalid("slip table is empty: give at least one (slope, slip) point".into());
        }
        if slope_rad.iter().chain(&slip).any(|x| !x.is_finite()) {
            return invalid("slip table has a non-finite entry: give finite numbers".into());
        }
        if slope_rad[0] < 0.0 {
            return invalid("slip table slopes must be >= 0 rad (slope angle is unsigned)".into());
        }
        if slope_rad.windows(2).any(|w| w[1] <= w[0]) {
            return invalid("slip table slopes must be strictly increasing".into());
        }
        Ok(Self { slope_rad, slip })
    }

    /// The derivative ds/dα of [`SlipTable::eval`] at `alpha_rad`: the slope of the segment
    /// containing it (the one to its right at a knot), 0 beyond the ends.
    #[must_use]
    pub fn slope(&self, alpha_rad: f64) -> f64 {
        let xs = &self.slope_rad;
        let ys = &self.slip;
        let n = xs.len();
        if alpha_rad.is_nan() || n < 2 || alpha_rad < xs[0] || alpha_rad >= xs[n - 1] {
            return 0.0;
        }
        let i = xs.partition_point(|&x| x <= alpha_rad);
        let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
        (y1 - y0) / (x1 - x0)
    }

    /// Interpolated slip at slope angle `alpha_rad`.
    #[must_use]
    pub fn eval(&self, alpha_rad: f64) -> f64 {
        let xs = &self.slope_rad;
        let ys = &self.slip;
        let n = xs.len();
        if alpha_rad.is_nan() {
            return f64::NAN;
        }
        if alpha_rad <= xs[0] {
            return ys[0];
        }
        if alpha_rad >= xs[n - 1] {
            return ys[n - 1];
        }
        // First index with xs[i] > alpha (1 ≤ i ≤ n − 1 here).
        let i = xs.partition_point(|&x| x <= alpha_rad);
        let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
        y0 + (alpha_rad - x0) / (x1 - x0) * (y1 - y0)
    }
}

/// The built-in slip models.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Slip {
    /// No slip: s = 0.
    #[default]
    None,
    /// A constant slip fraction s.
    Constant(f64),
    /// s(α) = k·10⁻³·|α_deg|ⁿ + c with α the slope angle (see [`Attitude::slope_angle`]) in
    /// degrees; k = 1, n = 2, c = 0.1 is a form used in rover navigation research.
    Slope {
        /// Gain k (per degreeⁿ, times 10⁻³).
        k: f64,
        /// Exponent n.
        n: f64,
        /// Offset c (slip on flat ground).
        c: f64,
    },
    /// Tabulated s(α), α in radians.
    Table(SlipTable),
}

impl Slip {
    /// A constant slip fraction, checked to be in [0, 1).
    ///
    /// # Errors
    /// [`ActuatorError::InvalidSlip`] otherwise.
    pub fn constant(s: f64) -> Result<Self, ActuatorError> {
        if !(0.0..1.0).contains(&s) {
            return Err(ActuatorError::InvalidSlip {
                reason: format!("constant slip fraction {s} must be in [0, 1)"),
            });
        }
        Ok(Self::Constant(s))
    }

    /// The slope-dependent form s = k·10⁻³·|α_deg|ⁿ + c, with finite k, n ≥ 0, c.
    ///
    /// # Errors
    /// [`ActuatorError::InvalidSlip`] for a non-finite parameter or n < 0.
    pub fn slope(k: f64, n: f64, c: f64) -> Result<Self, ActuatorError> {
        if !(k.is_finite() && n.is_finite() && c.is_finite()) || n < 0.0 {
            return Err(ActuatorError::InvalidSlip {
                reason: format!(
                    "slope slip parameters k = {k}, n = {n}, c = {c} must be finite with n >= 0"
                ),
            });
        }
        Ok(Self::Slope { k, n, c })
    }
}

impl SlipModel for Slip {
    #[inline]
    fn slip_fraction(&self, attitude: Attitude) -> f64 {
        match self {
            Self::None => 0.0,
            Self::Constant(s) => *s,
            Self::Slope { k, n, c } => {
                let alpha_deg = attitude.slope_angle().to_degrees().abs();
                // Whole exponents (the usual n = 1 or 2) by multiplication, not libm's pow;
                // the common square first.
                let whole = *n as i32;
                let power = if *n == 2.0 {
                    alpha_deg * alpha_deg
                } else if f64::from(whole) == *n && (0..=8).contains(&whole) {
                    alpha_deg.powi(whole)
                } else {
                    alpha_deg.powf(*n)
                };
                k * 1e-3 * power + c
            }
            Self::Table(t) => t.eval(attitude.slope_angle()),
        }
    }

    fn is_none(&self) -> bool {
        matches!(self, Self::None) || matches!(self, Self::Constant(s) if *s == 0.0)
    }

    fn slip_gradient(&self, attitude: Attitude) -> Option<(f64, f64)> {
        let ds_dalpha = match self {
            Self::None | Self::Constant(_) => return Some((0.0, 0.0)),
            Self::Slope { k, n, .. } => {
                // s = k·1e-3·α_deg^n + c, α_deg = |α|·180/π.
                let alpha_deg = attitude.slope_angle().to_degrees().abs();
                let per_degree = if *n == 0.0 {
                    0.0
                } else if alpha_deg == 0.0 {
                    // The one-sided derivative at level: 0 for n > 1, k·1e-3 for n = 1.
                    if *n == 1.0 { k * 1e-3 } else { 0.0 }
                } else {
                    k * 1e-3 * n * alpha_deg.powf(n - 1.0)
                };
                per_degree * (180.0 / std::f64::consts::PI)
            }
            Self::Table(t) => t.slope(attitude.slope_angle()),
        };
        let (d_roll, d_pitch) = attitude.slope_angle_gradient();
        Some((ds_dalpha * d_roll, ds_dalpha * d_pitch))
    }
}

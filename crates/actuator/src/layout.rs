//! Wheel layout and rate kinematics: body velocity ↔ wheel contact velocities.

use crate::{ActuatorError, BodyVelocity};
use std::f64::consts::FRAC_PI_2;

/// One wheel: its contact point in the body plane, whether it steers and whether it drives.
///
/// A fixed wheel rolls along body x; a steered wheel rolls along its steering angle δ (rad,
/// positive to the left, about body z). A fixed wheel that is not driven rolls freely at
/// whatever speed the body gives it, so it imposes nothing on the body velocity: inverse rate
/// kinematics leaves its equation out. (A steered wheel must be driven: a free steered wheel
/// would constrain only the direction of its contact velocity, which this least-squares model
/// does not express; [`WheelLayout::new`] refuses it.)
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wheel {
    /// Body x of the contact point relative to the reference point (m, forward positive).
    pub x_m: f64,
    /// Body y of the contact point relative to the reference point (m, left positive).
    pub y_m: f64,
    /// Whether the wheel has a steering actuator.
    #[serde(default)]
    pub steered: bool,
    /// Whether the wheel has a drive (default true).
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub driven: bool,
}

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

impl Wheel {
    /// A fixed (non-steered) wheel at body-plane position (x, y) in metres.
    #[must_use]
    pub const fn fixed(x_m: f64, y_m: f64) -> Self {
        Self {
            x_m,
            y_m,
            steered: false,
            driven: true,
        }
    }

    /// A steered wheel at body-plane position (x, y) in metres.
    #[must_use]
    pub const fn steered(x_m: f64, y_m: f64) -> Self {
        Self {
            x_m,
            y_m,
            steered: true,
            driven: true,
        }
    }

    /// This wheel without a drive (a fixed wheel rolling freely).
    #[must_use]
    pub const fn undriven(self) -> Self {
        Self {
            driven: false,
            ..self
        }
    }
}

/// What forward rate kinematics demands of one wheel.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelDemand {
    /// Body-frame x component of the contact-point velocity, v − ω·y (m/s).
    pub velocity_x_mps: f64,
    /// Body-frame y component of the contact-point velocity, ω·x (m/s).
    pub velocity_y_mps: f64,
    /// Signed rolling speed the drive must produce (m/s): for a steered wheel ±|velocity| (negative
    /// when rolling backwards along its steering direction), for a fixed wheel the component
    /// along body x.
    pub speed_mps: f64,
    /// Steering angle (rad, in (−π/2, π/2]) that aligns a steered wheel with its velocity; 0 for
    /// fixed wheels, and 0 when the contact velocity is zero (undefined: [`crate::Actuation`]
    /// then holds the previous steering command).
    pub steer_rad: f64,
    /// Lateral (skid) speed the wheel cannot follow (m/s, along body y): ω·x for a fixed wheel,
    /// 0 for a steered wheel.
    pub skid_mps: f64,
}

/// What one wheel actually does: its rolling speed along its actual steering direction.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct WheelMotion {
    /// Signed rolling speed over the ground (m/s), after actuator dynamics and slip.
    pub speed_mps: f64,
    /// Actual steering angle (rad, about body z); ignored for fixed wheels.
    pub steer_rad: f64,
}

/// The result of inverse rate kinematics.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InverseSolution {
    /// Least-squares body velocity.
    pub velocity: BodyVelocity,
    /// Root-sum-square of the velocity residuals over all wheel equations (m/s): 0 when the
    /// wheel motions are those of a rigid body, positive otherwise.
    pub residual_mps: f64,
}

/// Positions and steering of a vehicle's wheels, in a fixed order.
///
/// # Rate kinematics
/// Forward: the contact point of wheel i at (xᵢ, yᵢ) moves at vᵢ = (v − ω·yᵢ, ω·xᵢ) in the body
/// frame. Inverse: given each wheel's rolling speed sᵢ along its actual direction δᵢ, find
/// (v, ω) minimising Σ‖residual‖², where a steered wheel contributes the vector equation
/// (v − ω·yᵢ, ω·xᵢ) = sᵢ(cos δᵢ, sin δᵢ) and a fixed wheel only its rolling component
/// v − ω·yᵢ = sᵢ (its lateral velocity is a skid, not something the wheel imposes).
#[derive(Debug, Clone, PartialEq)]
pub struct WheelLayout {
    wheels: Vec<Wheel>,
    /// N⁻¹ of the least-squares normal matrix, as (m11, m12, m22).
    inverse_normal: [f64; 3],
}

/// Below this |vx|/vy (vx < 0 < vy), π/2 + atan(|vx|/vy) rounds to the double π/2: half an ulp
/// of π/2 above the double, minus the double's shortfall from π/2 (6.123e-17).
const BACKWARD_RATIO_MIN: f64 = 4.978_996_250_514_79e-17;

/// Determinant of the normal matrix, relative to its diagonal product, below which (v, ω) is
/// considered unobservable.
const SINGULAR_RELATIVE: f64 = 1e-12;

impl WheelLayout {
    /// Validate a layout: at least one wheel, finite positions, every steered wheel driven,
    /// and driven wheels that determine (v, ω) by least squares (a property of the positions
    /// alone, whatever the steering).
    ///
    /// # Errors
    /// [`ActuatorError::EmptyLayout`], [`ActuatorError::NonFiniteWheelPosition`],
    /// [`ActuatorError::UndrivenSteeredWheel`], [`ActuatorError::Unobservable`].
    pub fn new(wheels: Vec<Wheel>) -> Result<Self, ActuatorError> {
        if wheels.is_empty() {
            return Err(ActuatorError::EmptyLayout);
        }
        for (index, w) in wheels.iter().enumerate() {
            if !(w.x_m.is_finite() && w.y_m.is_finite()) {
                return Err(ActuatorError::NonFiniteWheelPosition {
                    index,
                    x_m: w.x_m,
                    y_m: w.y_m,
                });
            }
            if w.steered && !w.driven {
                return Err(ActuatorError::UndrivenSteeredWheel { index });
            }
        }
        let (layout, det, scale) = Self::build(wheels);
        if det.is_nan() || det <= SINGULAR_RELATIVE * scale {
            return Err(ActuatorError::Unobservable { determinant: det });
        }
        Ok(layout)
    }

    /// Precompute the inverse of the normal matrix N = Σ aᵀa over the wheel equations. The
    /// rows a do not depend on the steering angles (a steered wheel contributes (1, −y) and
    /// (0, x), a driven fixed wheel (1, −y), an undriven fixed wheel nothing), so N is a
    /// property of the layout alone.
    /// Returns the layout, det N and N₁₁·N₂₂.
    fn build(wheels: Vec<Wheel>) -> (Self, f64, f64) {
        let (mut n11, mut n12, mut n22) = (0.0, 0.0, 0.0);
        for w in wheels.iter().filter(|w| w.driven) {
            n11 += 1.0;
            n12 -= w.y_m;
            n22 += w.y_m * w.y_m;
            if w.steered {
                n22 += w.x_m * w.x_m;
            }
        }
        let det = n11 * n22 - n12 * n12;
        let inverse_normal = [n22 / det, -n12 / det, n11 / det];
        (
            Self {
                wheels,
                inverse_normal,
            },
            det,
            n11 * n22,
        )
    }

    /// Rocky 7's layout, order LF, LM, LR, RF, RM, RR; the front wheels steer.
    ///
    /// Body-plane contact positions relative to the reference point (midway between the bogie
    /// pivots): front (0.40875, ±0.2) m, middle (0.0689965, ±0.2) m, rear (−0.0690035, ±0.2) m.
    #[must_use]
    pub fn rocky7() -> Self {
        const FRONT_X: f64 = 0.40875;
        const MIDDLE_X: f64 = 0.068_996_5;
        const REAR_X: f64 = -0.069_003_5;
        const HALF_TRACK: f64 = 0.2;
        Self::build(vec![
            Wheel::steered(FRONT_X, HALF_TRACK),
            Wheel::fixed(MIDDLE_X, HALF_TRACK),
            Wheel::fixed(REAR_X, HALF_TRACK),
            Wheel::steered(FRONT_X, -HALF_TRACK),
            Wheel::fixed(MIDDLE_X, -HALF_TRACK),
            Wheel::fixed(REAR_X, -HALF_TRACK),
        ])
        .0
    }

    /// The wheels, in layout order.
    #[must_use]
    pub fn wheels(&self) -> &[Wheel] {
        &self.wheels
    }

    /// Number of wheels.
    #[must_use]
    pub fn len(&self) -> usize {
        self.wheels.len()
    }

    /// Always false: a validated layout has at least one wheel.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.wheels.is_empty()
    }

    /// Forward rate kinematics for one wheel (see [`WheelLayout::forward`]).
    #[must_use]
    pub fn demand(wheel: &Wheel, body: BodyVelocity) -> WheelDemand {
        let vx = body.v - body.omega * wheel.y_m;
        let vy = body.omega * wheel.x_m;
        if wheel.steered {
            let (speed, steer) = Self::steer_demand(vx, vy);
            WheelDemand {
                velocity_x_mps: vx,
                velocity_y_mps: vy,
                speed_mps: speed,
                steer_rad: steer,
                skid_mps: 0.0,
            }
        } else {
            WheelDemand {
                velocity_x_mps: vx,
                velocity_y_mps: vy,
                speed_mps: vx,
                steer_rad: 0.0,
                skid_mps: vy,
            }
        }
    }

    /// Signed drive speed and steering angle (rad, in (−π/2, π/2]) of a steered wheel whose
    /// contact point moves at (vx, vy) (m/s, body frame); (0, 0) for a zero velocity.
    ///
    /// The angle is atan2(vy, vx) folded into (−π/2, π/2] with a negative speed when the wheel
    /// rolls backwards, i.e. atan(vy/vx) with the sign of vx on the speed; vx = 0 gives π/2
    /// with the sign of vy. atan is evaluated inline (fdlibm's method with a single division, ~1 ulp).
    #[inline]
    pub(crate) fn steer_demand(vx: f64, vy: f64) -> (f64, f64) {
        if vx == 0.0 && vy == 0.0 {
            return (0.0, 0.0);
        }
        let magnitude = (vx * vx + vy * vy).sqrt();
        if vx == 0.0 {
            return (if vy > 0.0 { magnitude } else { -magnitude }, FRAC_PI_2);
        }
        if vx < 0.0 && vy > 0.0 && -vx <= BACKWARD_RATIO_MIN * vy {
            // atan2(vy, vx) = π/2 + atan(−vx/vy) rounds to π/2 itself, which is not folded:
            // the wheel rolls forward at +90° (as the atan2 formulation decides).
            return (magnitude, FRAC_PI_2);
        }
        let angle = roughtraj_fastmath::atan_div(vy, vx);
        let speed = if vx > 0.0 { magnitude } else { -magnitude };
        // |vy/vx| huge: atan rounds to −π/2, outside the range. Rolling backwards (vx < 0 < vy,
        // beyond the ratio above) atan2 − π gives the double just above −π/2; rolling forwards
        // (vy < 0 < vx) atan2 gives −π/2, folded to π/2 with the speed reversed.
        if angle <= -FRAC_PI_2 {
            if vx < 0.0 {
                (speed, -FRAC_PI_2 + f64::EPSILON)
            } else {
                (-speed, FRAC_PI_2)
            }
        } else {
            (speed, angle)
        }
    }

    /// Forward rate kinematics: the demand on every wheel for body velocity `body`, into `out`
    /// (layout order).
    ///
    /// # Errors
    /// [`ActuatorError::WheelCountMismatch`] unless `out.len() == self.len()`.
    pub fn forward(
        &self,
        body: BodyVelocity,
        out: &mut [WheelDemand],
    ) -> Result<(), ActuatorError> {
        if out.len() != self.wheels.len() {
            return Err(ActuatorError::WheelCountMismatch {
                expected: self.wheels.len(),
                got: out.len(),
            });
        }
        for (w, o) in self.wheels.iter().zip(out.iter_mut()) {
            *o = Self::demand(w, body);
        }
        Ok(())
    }

    /// Inverse rate kinematics: the least-squares body velocity from every wheel's actual
    /// motion (layout order), with the residual.
    ///
    /// # Errors
    /// [`ActuatorError::WheelCountMismatch`] unless `motions.len() == self.len()`;
    /// [`ActuatorError::NonFiniteCommand`] when a wheel motion is not finite.
    pub fn inverse(&self, motions: &[WheelMotion]) -> Result<InverseSolution, ActuatorError> {
        if motions.len() != self.wheels.len() {
            return Err(ActuatorError::WheelCountMismatch {
                expected: self.wheels.len(),
                got: motions.len(),
            });
        }
        self.inverse_by(|i| {
            let m = motions[i];
            (m.speed_mps, m.steer_rad.cos(), m.steer_rad.sin())
        })
    }

    /// Inverse kinematics with wheel i's (speed, cos δ, sin δ) given by `motion(i)`; allocation-free.
    #[inline]
    pub(crate) fn inverse_by(
        &self,
        mut motion: impl FnMut(usize) -> (f64, f64, f64),
    ) -> Result<InverseSolution, ActuatorError> {
        // Right-hand side r = Σ aᵀb.
        let (mut r1, mut r2) = (0.0, 0.0);
        for (i, w) in self.wheels.iter().enumerate() {
            let (s, c, sn) = motion(i);
            Self::accumulate(w, s, c, sn, &mut r1, &mut r2);
        }
        let velocity = self.solve(r1, r2)?;
        Ok(InverseSolution {
            velocity,
            residual_mps: self.residual_by(velocity, motion),
        })
    }

    /// Add wheel `w`'s term of the right-hand side r = Σ aᵀb of the normal equations, for a
    /// rolling speed `s` (m/s) along (cos δ, sin δ) = (`c`, `sn`) (ignored for a fixed wheel).
    #[inline(always)]
    pub(crate) fn accumulate(w: &Wheel, s: f64, c: f64, sn: f64, r1: &mut f64, r2: &mut f64) {
        if w.steered {
            Self::accumulate_steered(w, s, c, sn, r1, r2);
        } else {
            Self::accumulate_fixed(w, s, r1, r2);
        }
    }

    /// [`WheelLayout::accumulate`] for a steered wheel.
    #[inline(always)]
    pub(crate) fn accumulate_steered(
        w: &Wheel,
        s: f64,
        c: f64,
        sn: f64,
        r1: &mut f64,
        r2: &mut f64,
    ) {
        let (bx, by) = (s * c, s * sn);
        *r1 += bx;
        *r2 += -w.y_m * bx + w.x_m * by;
    }

    /// [`WheelLayout::accumulate`] for a fixed wheel (nothing for an undriven one).
    #[inline(always)]
    pub(crate) fn accumulate_fixed(w: &Wheel, s: f64, r1: &mut f64, r2: &mut f64) {
        if !w.driven {
            return;
        }
        *r1 += s;
        *r2 -= w.y_m * s;
    }

    /// (v, ω) = N⁻¹ r, the least-squares body velocity.
    ///
    /// # Errors
    /// [`ActuatorError::NonFiniteCommand`] when the solution is not finite.
    #[inline(always)]
    pub(crate) fn solve_tangent(&self, r1: f64, r2: f64) -> BodyVelocity {
        // The solve is linear in its right-hand side: derivatives map through the same matrix.
        let [m11, m12, m22] = self.inverse_normal;
        BodyVelocity {
            v: m11 * r1 + m12 * r2,
            omega: m12 * r1 + m22 * r2,
        }
    }

    #[inline(always)]
    pub(crate) fn solve(&self, r1: f64, r2: f64) -> Result<BodyVelocity, ActuatorError> {
        let [m11, m12, m22] = self.inverse_normal;
        let v = m11 * r1 + m12 * r2;
        let omega = m12 * r1 + m22 * r2;
        if !(v.is_finite() && omega.is_finite()) {
            return Err(ActuatorError::NonFiniteCommand {
                quantity: "wheel motion",
                value: v + omega,
            });
        }
        Ok(BodyVelocity { v, omega })
    }

    /// Root-sum-square residual (m/s) of the wheel equations at `body`, with wheel i's
    /// (speed, cos δ, sin δ) given by `motion(i)`.
    pub(crate) fn residual_by(
        &self,
        body: BodyVelocity,
        mut motion: impl FnMut(usize) -> (f64, f64, f64),
    ) -> f64 {
        let BodyVelocity { v, omega } = body;
        let mut sum_sq = 0.0;
        for (i, w) in self.wheels.iter().enumerate() {
            if !w.driven {
                continue;
            }
            let (s, c, sn) = motion(i);
            let ex = v - omega * w.y_m - if w.steered { s * c } else { s };
            sum_sq += ex * ex;
            if w.steered {
                let ey = omega * w.x_m - s * sn;
                sum_sq += ey * ey;
            }
        }
        sum_sq.sqrt()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
    use super::WheelLayout;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// The atan2 formulation: atan2 folded into (−π/2, π/2] with a signed speed.
    fn atan2_fold(vx: f64, vy: f64) -> (f64, f64) {
        let m = (vx * vx + vy * vy).sqrt();
        let a = vy.atan2(vx);
        if a > FRAC_PI_2 {
            (-m, a - PI)
        } else if a <= -FRAC_PI_2 {
            (-m, a + PI)
        } else {
            (m, a)
        }
    }

    #[test]
    fn steer_demand_folds_like_atan2_even_at_the_quarter_turn() {
        // Near-sideways contact velocities, where the fold is decided by rounding.
        for vy in [0.1635, -0.1635, 1.0, -3.7, 1e-3] {
            for e in 0..=400 {
                let r = 10f64.powf(-19.0 + f64::from(e) / 100.0);
                for vx in [r * vy, -r * vy, 0.0, -0.0] {
                    let (s, a) = WheelLayout::steer_demand(vx, vy);
                    let (s_ref, a_ref) = atan2_fold(vx, vy);
                    assert_eq!(s.signum(), s_ref.signum(), "vx {vx}, vy {vy}");
                    assert!((s - s_ref).abs() <= 1e-15 * s_ref.abs(), "vx {vx}, vy {vy}");
                    assert!(
                        (a - a_ref).abs() <= 4.5e-16,
                        "vx {vx}, vy {vy}: {a} vs {a_ref}"
                    );
                }
            }
        }
        // Every direction.
        for k in 0..=7200 {
            let t = -PI + PI * f64::from(k) / 3600.0;
            let (vx, vy) = (0.7 * t.cos(), 0.7 * t.sin());
            let (s, a) = WheelLayout::steer_demand(vx, vy);
            let (s_ref, a_ref) = atan2_fold(vx, vy);
            assert!((s - s_ref).abs() <= 1e-15, "direction {t}");
            assert!(
                (a - a_ref).abs() <= 4.5e-16,
                "direction {t}: {a} vs {a_ref}"
            );
            assert!(a > -FRAC_PI_2 && a <= FRAC_PI_2);
        }
        assert_eq!(WheelLayout::steer_demand(0.0, 0.0), (0.0, 0.0));
    }
}

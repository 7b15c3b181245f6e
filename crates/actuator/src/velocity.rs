//! Body velocities and attitude: the quantities exchanged with the forward simulator.

/// Body-frame velocity of the vehicle's reference point: forward speed and yaw rate.
///
/// Body frame: x forward, y left, z up. Used both for commands and for achieved velocities.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct BodyVelocity {
    /// Forward speed along body x (m/s).
    pub v: f64,
    /// Yaw rate about body z (rad/s, positive turns left).
    pub omega: f64,
}

impl BodyVelocity {
    /// A body velocity from forward speed `v` (m/s) and yaw rate `omega` (rad/s).
    #[must_use]
    pub const fn new(v: f64, omega: f64) -> Self {
        Self { v, omega }
    }

    /// True when both components are finite.
    #[must_use]
    pub fn is_finite(self) -> bool {
        self.v.is_finite() && self.omega.is_finite()
    }
}

/// Roll and pitch of the body (yaw does not matter to actuation).
///
/// Z-Y-X Euler angles of R = Rz(yaw)·Ry(pitch)·Rx(roll); +pitch puts the nose down, +roll lifts
/// the left (+y) side.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Attitude {
    /// Roll φ (rad), positive with the left side up.
    pub roll: f64,
    /// Pitch θ (rad), positive with the nose down.
    pub pitch: f64,
}

impl Attitude {
    /// An attitude from roll and pitch (rad).
    #[must_use]
    pub const fn new(roll: f64, pitch: f64) -> Self {
        Self { roll, pitch }
    }

    /// The slope angle α (rad, in [0, π]) of the body: the angle between body z and world z.
    ///
    /// Body z in world (yaw aside) is (sin θ cos φ, −sin φ, cos θ cos φ), so
    /// α = atan2(√(sin²θ cos²φ + sin²φ), cos θ cos φ); for small angles α ≈ √(φ² + θ²).
    #[must_use]
    #[inline]
    pub fn slope_angle(self) -> f64 {
        // Inline trigonometry (it runs once per simulation step under slope-dependent slip);
        // both components are at most 1, so the plain square root cannot overflow.
        let (sr, cr) = roughtraj_fastmath::sin_cos_quarter(self.roll);
        let (sp, cp) = roughtraj_fastmath::sin_cos_quarter(self.pitch);
        let (hx, up) = (sp * cr, cp * cr);
        let horizontal = (hx * hx + sr * sr).sqrt();
        if up > 0.0 {
            // Body z above the horizon (|α| < 90°): atan of the ratio, in [0, π/2).
            roughtraj_fastmath::atan_div(horizontal, up)
        } else {
            horizontal.atan2(up)
        }
    }

    /// The derivatives (∂α/∂roll, ∂α/∂pitch) of [`Attitude::slope_angle`]: from
    /// cos α = cos θ·cos φ, ∂α/∂φ = cos θ·sin φ / sin α and ∂α/∂θ = sin θ·cos φ / sin α. At a
    /// level attitude (α = 0, where α has a cone's kink) both are 0.
    #[must_use]
    pub fn slope_angle_gradient(self) -> (f64, f64) {
        let (sr, cr) = self.roll.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let (hx, up) = (sp * cr, cp * cr);
        let horizontal = (hx * hx + sr * sr).sqrt();
        if horizontal == 0.0 {
            return (0.0, 0.0);
        }
        // Past 90° (body z below the horizon) α = atan2(horizontal, up) still has these
        // derivatives: d(atan2(h, u)) = (u·dh − h·du)/(h² + u²) with h² + u² = 1.
        let _ = up;
        (cp * sr / horizontal, sp * cr / horizontal)
    }
}

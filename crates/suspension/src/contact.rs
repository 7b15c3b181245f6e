//! Wheel-terrain contact models: where a wheel touches, its clearance, and the clearance's
//! gradient with respect to the solver's unknowns.

use nalgebra::{Matrix3, Vector3};
use roughtraj_terrain::{Terrain, TerrainError, TerrainSample};

/// How a wheel touches the terrain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactModel {
    /// The paper's simplest model: the contact point is a wheel radius straight below the wheel
    /// centre `c`, and the residual is the vertical clearance `c_z − r − h(c_x, c_y)`.
    Vertical,
    /// The wheel is a thin circle of radius r in its wheel plane. The contact point is the rim
    /// point `p(a) = c + r·W·(sin a, 0, −cos a)` that minimises the vertical clearance
    /// `g(a) = p_z − h(p_x, p_y)`; at the minimum the rim's tangent lies in the terrain's tangent
    /// plane. The residual is `min_a g(a)`: zero exactly when the circle touches the surface from
    /// above (and then the same point minimises the normal clearance `g·n_z`).
    #[default]
    Disc,
}

/// Unsuccessful contact evaluation of one wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum ContactFailure {
    /// The terrain could not be sampled there.
    Terrain(TerrainError),
    /// The terrain returned a non-finite height or gradient.
    NonFinite(f64),
    /// The rim search did not converge.
    Search,
}

impl From<TerrainError> for ContactFailure {
    fn from(e: TerrainError) -> Self {
        Self::Terrain(e)
    }
}

/// One wheel's contact: the world point, its terrain sample, the clearance residual and the
/// rim angle it was found at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Contact {
    /// Contact point, world frame, m.
    pub point: Vector3<f64>,
    /// Terrain sample at the contact point's (x, y).
    pub sample: TerrainSample,
    /// Clearance residual, m (negative: the wheel is below the ground).
    pub residual: f64,
    /// Rim angle of the contact point, rad (0 for the vertical model).
    pub angle: f64,
}

/// Samples the terrain and rejects non-finite answers.
fn sample<T: Terrain + ?Sized>(
    terrain: &T,
    x: f64,
    y: f64,
) -> Result<TerrainSample, ContactFailure> {
    let s = terrain.sample(x, y)?;
    for v in [s.height, s.dz_dx, s.dz_dy] {
        if !v.is_finite() {
            return Err(ContactFailure::NonFinite(v));
        }
    }
    Ok(s)
}

/// Wraps an angle to (−π, π].
pub(crate) fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let w = a.rem_euclid(TAU);
    if w > PI { w - TAU } else { w }
}

/// Vertical contact of a wheel centred at `centre` (world) of radius `radius_m`.
pub(crate) fn vertical<T: Terrain + ?Sized>(
    terrain: &T,
    centre: &Vector3<f64>,
    radius_m: f64,
) -> Result<Contact, ContactFailure> {
    let s = sample(terrain, centre.x, centre.y)?;
    let point = Vector3::new(centre.x, centre.y, centre.z - radius_m);
    Ok(Contact {
        point,
        sample: s,
        residual: point.z - s.height,
        angle: 0.0,
    })
}

/// Disc contact: finds the rim angle minimising the vertical clearance of a wheel centred at
/// `centre` (world) whose frame is `rotation` (world ← wheel), starting at `angle0`.
///
/// Each step samples the terrain at the current rim point and moves to the rim point lowest
/// with respect to that point's tangent plane (`a = atan2(−n_x, n_z)` with n the unnormalised
/// normal in the wheel frame); a secant on the fixed-point residual accelerates it. The search
/// stops, at a sampled point, when the next move along the rim is at most `tolerance_m`.
pub(crate) fn disc<T: Terrain + ?Sized>(
    terrain: &T,
    centre: &Vector3<f64>,
    rotation: &Matrix3<f64>,
    radius_m: f64,
    angle0: f64,
    tolerance_m: f64,
    max_iterations: usize,
) -> Result<Contact, ContactFailure> {
    let mut a = if angle0.is_finite() {
        wrap_angle(angle0)
    } else {
        0.0
    };
    let mut previous: Option<(f64, f64)> = None;
    for _ in 0..max_iterations.max(1) {
        let (sa, ca) = a.sin_cos();
        let point = centre + rotation * Vector3::new(sa, 0.0, -ca) * radius_m;
        let s = sample(terrain, point.x, point.y)?;
        let n_wheel = rotation.transpose() * Vector3::new(-s.dz_dx, -s.dz_dy, 1.0);
        let fixed_point_residual = wrap_angle((-n_wheel.x).atan2(n_wheel.z) - a);
        if (fixed_point_residual * radius_m).abs() <= tolerance_m {
            return Ok(Contact {
                point,
                sample: s,
                residual: point.z - s.height,
                angle: a,
            });
        }
        // The fixed-point map a ↦ atan2(−n_x, n_z) contracts with rate ≈ r·curvature; the secant
        // slope estimates (rate − 1) and is used while it is plausible.
        let mut step = fixed_point_residual;
        if let Some((a_prev, f_prev)) = previous {
            let slope = (fixed_point_residual - f_prev) / (a - a_prev);
            if slope.is_finite() && (-10.0..=-0.1).contains(&slope) {
                step = -fixed_point_residual / slope;
            }
        }
        previous = Some((a, fixed_point_residual));
        a = wrap_angle(a + step);
    }
    Err(ContactFailure::Search)
}

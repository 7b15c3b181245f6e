//! Wheel-terrain contact models: where a wheel touches, its clearance, and the clearance's
//! gradient with respect to the solver's unknowns.

use nalgebra::Vector3;
use roughtraj_fastmath::sin_cos;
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
    /// World (x, y) where `sample` was taken, m: the tangent plane `sample` describes touches
    /// the terrain there (the contact point itself may lie a little away from it, see [`disc`]).
    pub sampled_xy: (f64, f64),
}

/// The terrain's tangent plane at a point where it was sampled: what a contact search may use
/// instead of sampling again when its point moved at most the contact tolerance from there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TangentPlane {
    /// World (x, y) of the sample, m.
    pub xy: (f64, f64),
    /// The terrain sample there.
    pub sample: TerrainSample,
}

impl TangentPlane {
    /// Whether the world point `p` lies within `tolerance_m` (horizontally) of the sample.
    fn covers(&self, p: &Vector3<f64>, tolerance_m: f64) -> bool {
        let (dx, dy) = (p.x - self.xy.0, p.y - self.xy.1);
        dx * dx + dy * dy <= tolerance_m * tolerance_m
    }

    /// Vertical clearance of `p` above the plane, m.
    fn clearance(&self, p: &Vector3<f64>) -> f64 {
        let s = &self.sample;
        p.z - (s.height + s.dz_dx * (p.x - self.xy.0) + s.dz_dy * (p.y - self.xy.1))
    }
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

/// Wraps an angle to (−π, π] (fastmath's, the workspace's one wrap).
pub(crate) use roughtraj_fastmath::wrap_angle;

/// Vertical contact of a wheel centred at `centre` (world) of radius `radius_m`. When the
/// contact point lies within `tolerance_m` (horizontally) of `plane`'s sample, the terrain is
/// not sampled again: the clearance is measured to that tangent plane (off by at most
/// `κ·tolerance_m²/2` on a surface of curvature κ).
pub(crate) fn vertical<T: Terrain + ?Sized>(
    terrain: &T,
    centre: &Vector3<f64>,
    radius_m: f64,
    plane: Option<&TangentPlane>,
    tolerance_m: f64,
) -> Result<Contact, ContactFailure> {
    let point = Vector3::new(centre.x, centre.y, centre.z - radius_m);
    if let Some(plane) = plane.filter(|p| p.covers(&point, tolerance_m)) {
        return Ok(Contact {
            point,
            sample: plane.sample,
            residual: plane.clearance(&point),
            angle: 0.0,
            sampled_xy: plane.xy,
        });
    }
    let s = sample(terrain, centre.x, centre.y)?;
    Ok(Contact {
        point,
        sample: s,
        residual: point.z - s.height,
        angle: 0.0,
        sampled_xy: (centre.x, centre.y),
    })
}

/// Where a rim search starts: the previous contact's rim angle, the terrain normal found there
/// (world frame, any positive scale) and the secant slope of the search's fixed-point residual.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RimStart {
    /// Rim angle to start from, rad (used when `normal` is `None`).
    pub angle: f64,
    /// Upward terrain normal near the expected contact, world frame. When given, the search
    /// starts at the rim point lowest with respect to that plane, in the wheel's current frame
    /// (exact for a planar terrain, and it absorbs any rotation of the wheel since).
    pub normal: Option<Vector3<f64>>,
    /// Slope d(T(a) − a)/da of the previous search (0: unknown; any value outside the plausible
    /// range is ignored).
    pub slope: f64,
    /// `(sin angle, cos angle)` when known: the start angle under `normal` is then found as
    /// `angle` plus the (usually small, so trigonometry-free) rotation from it, not by atan2.
    pub angle_sin_cos: Option<(f64, f64)>,
    /// World (x, y) of the previous contact point, m, when known. With a known `slope` the
    /// search then corrects its start for the rim point's horizontal move since (see [`disc`]).
    pub point_xy: Option<(f64, f64)>,
    /// The tangent plane of the previous search's last terrain sample (within one settle).
    /// When the start point lies within the contact tolerance of that sample, the search
    /// returns the start without sampling again (see [`disc`]).
    pub plane: Option<TangentPlane>,
}

impl RimStart {
    /// Start at the wheel frame's lowest point with no other knowledge.
    pub const LOWEST: RimStart = RimStart {
        angle: 0.0,
        normal: None,
        slope: 0.0,
        angle_sin_cos: None,
        point_xy: None,
        plane: None,
    };
}

/// A wheel's rim in the world frame: the circle of radius `radius_m` about `centre` in the plane
/// spanned by `forward` (the wheel frame's x) and `up` (its z), both unit vectors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rim {
    /// Wheel centre, world frame, m.
    pub centre: Vector3<f64>,
    /// The wheel frame's x axis (rolling direction), world frame.
    pub forward: Vector3<f64>,
    /// The wheel frame's z axis (up in the wheel plane), world frame.
    pub up: Vector3<f64>,
    /// Rim radius, m.
    pub radius_m: f64,
}

/// Plausible range of the fixed-point residual's slope `T'(a) − 1`: the map contracts with rate
/// `T' ≈ r·κ` (terrain curvature κ along the rim), so the slope lies near −1 on terrain that is
/// smooth at the wheel's scale.
const SLOPE_RANGE: std::ops::RangeInclusive<f64> = -10.0..=-0.1;

/// Largest start correction for the rim point's move (see [`disc`]), rad; larger predictions
/// (or NaN) are ignored and the search starts uncorrected.
const MAX_START_CORRECTION_RAD: f64 = 0.2;

/// `(sin(a + d), cos(a + d))` from `(sin a, cos a)`; small moves (the common case once the
/// search is close) use a Taylor rotation exact to rounding for |d| ≤ 1e-3 rad.
fn rotate(sin_a: f64, cos_a: f64, a: f64, d: f64) -> (f64, f64) {
    if d.abs() <= 1e-3 {
        let d2 = d * d;
        // Reciprocal constants instead of divisions (the terms they scale are below 1e-6).
        let sd = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0)));
        let cd = 1.0 - d2 * 0.5 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0)));
        (sin_a * cd + cos_a * sd, cos_a * cd - sin_a * sd)
    } else {
        sin_cos(a + d)
    }
}

/// Disc contact: finds the rim angle minimising the vertical clearance of `wheel` (centred at
/// `centre`, world, its wheel plane spanned by the world directions `forward` — wheel x — and
/// `up` — wheel z), starting from `start`. Returns the contact and the last secant slope (0
/// when unknown) and `(sin, cos)` of the contact's rim angle.
///
/// Each step samples the terrain at the current rim point `p(a) = c + r (sin a·forward −
/// cos a·up)` and moves to the rim point lowest with respect to that point's tangent plane,
/// `T(a) = atan2(−N·forward, N·up)` with `N = (−h_x, −h_y, 1)`; a secant on the fixed-point
/// residual `F(a) = T(a) − a` (its slope carried over from the previous search until this one
/// has two samples) turns the contraction into a superlinear one. When the next move along the
/// rim is at most `tolerance_m` the search makes that move without sampling again: the contact
/// is the rim point after the move and its clearance is measured to the last sampled tangent
/// plane, `N·(p(a') − p(a)) + g(a)`. That is exact on a plane; on a surface of curvature κ it is
/// off by about `κ·tolerance_m²/2` (and the contact point by far less than `tolerance_m`).
///
/// For the same reason, when `start.plane` is known and the start point (the rim point lowest
/// with respect to that plane, in the wheel's current frame) lies within `tolerance_m` of that
/// plane's sample, the search returns it without sampling at all: this is what makes the last
/// Newton step of a settle, whose contacts move by micrometres, nearly free.
pub(crate) fn disc<T: Terrain + ?Sized>(
    terrain: &T,
    wheel: &Rim,
    start: &RimStart,
    tolerance_m: f64,
    max_iterations: usize,
) -> Result<(Contact, f64, (f64, f64)), ContactFailure> {
    let (centre, forward, up, radius_m) =
        (&wheel.centre, &wheel.forward, &wheel.up, wheel.radius_m);
    // (sin T, cos T) of the rim point lowest with respect to the plane of normal n; None when
    // the plane is vertical in the wheel plane.
    let lowest_wrt = |n: &Vector3<f64>| {
        let (x, z) = (-n.dot(forward), n.dot(up));
        let norm = (x * x + z * z).sqrt();
        (norm > 0.0 && norm.is_finite()).then(|| {
            let inv = 1.0 / norm;
            (x * inv, z * inv)
        })
    };
    // The angle is tracked both as a number and as (sin a, cos a); moves update both without
    // trigonometric calls in the common case.
    let (mut a, mut sa, mut ca) = match start
        .normal
        .filter(|n| n.dot(up) > 0.0)
        .and_then(|n| lowest_wrt(&n))
    {
        Some((s0, c0)) => {
            let a0 = match start.angle_sin_cos {
                // a0 = angle + (a0 − angle), the difference from the rotation between the two.
                Some((sp, cp)) if start.angle.is_finite() => {
                    wrap_angle(start.angle + angle_between(s0 * cp - c0 * sp, c0 * cp + s0 * sp))
                }
                _ => s0.atan2(c0),
            };
            (a0, s0, c0)
        }
        None => {
            let a0 = if start.angle.is_finite() {
                wrap_angle(start.angle)
            } else {
                0.0
            };
            let (s0, c0) = sin_cos(a0);
            (a0, s0, c0)
        }
    };
    // 0 (outside the range) stands for "unknown".
    let mut slope = if SLOPE_RANGE.contains(&start.slope) {
        start.slope
    } else {
        0.0
    };
    let rim = |sin_a: f64, cos_a: f64| centre + (forward * sin_a - up * cos_a) * radius_m;
    if let Some(plane) = start.plane.filter(|_| start.normal.is_some()) {
        let p = rim(sa, ca);
        if plane.covers(&p, tolerance_m) {
            return Ok((
                Contact {
                    point: p,
                    sample: plane.sample,
                    residual: plane.clearance(&p),
                    angle: a,
                    sampled_xy: plane.xy,
                },
                slope,
                (sa, ca),
            ));
        }
    }
    // The start is exact for the previous tangent plane, but the rim point has moved over the
    // terrain since: by Δ = p(a) − q horizontally (q: the previous contact). Its part along the
    // rim tangent t = dp/da, λ = Δ·t/|t|² (rad; t and Δ horizontal), changes T by about
    // T'·λ = (slope + 1)·λ, so F(a) ≈ (slope + 1)·λ and the secant (Newton) step
    // −F/slope is taken before the first sample. Any lateral part of Δ is left to the search.
    if let (Some((qx, qy)), true) = (start.point_xy, slope != 0.0) {
        let (tx, ty) = (
            (forward.x * ca + up.x * sa) * radius_m,
            (forward.y * ca + up.y * sa) * radius_m,
        );
        let p = rim(sa, ca);
        // d = −(slope + 1)/slope · λ, with the divisions off the path from p to d.
        let gain = -(slope + 1.0) / (slope * (tx * tx + ty * ty));
        let d = gain * ((p.x - qx) * tx + (p.y - qy) * ty);
        // Only plausible corrections (a small move; NaN or infinite when t is vertical).
        if d.abs() <= MAX_START_CORRECTION_RAD {
            (sa, ca) = rotate(sa, ca, a, d);
            a = wrap_angle(a + d);
        }
    }
    let mut previous: Option<(f64, f64)> = None;
    for _ in 0..max_iterations.max(1) {
        let point = rim(sa, ca);
        let s = sample(terrain, point.x, point.y)?;
        let n = Vector3::new(-s.dz_dx, -s.dz_dy, 1.0);
        let Some((st, ct)) = lowest_wrt(&n) else {
            return Err(ContactFailure::Search);
        };
        // F = T − a wrapped to (−π, π], from the two directions.
        let fixed_point_residual = angle_between(st * ca - ct * sa, ct * ca + st * sa);
        if let Some((a_prev, f_prev)) = previous {
            let secant = (fixed_point_residual - f_prev) / (a - a_prev);
            if SLOPE_RANGE.contains(&secant) {
                slope = secant;
            }
        }
        let step = if slope == 0.0 {
            fixed_point_residual
        } else {
            -fixed_point_residual / slope
        };
        if (step * radius_m).abs() <= tolerance_m
            || (fixed_point_residual * radius_m).abs() <= tolerance_m
        {
            let (s_end, c_end) = if slope == 0.0 {
                (st, ct)
            } else {
                rotate(sa, ca, a, step)
            };
            let end = rim(s_end, c_end);
            let residual = n.dot(&(end - point)) + (point.z - s.height);
            return Ok((
                Contact {
                    point: end,
                    sample: s,
                    residual,
                    angle: wrap_angle(a + step),
                    sampled_xy: (point.x, point.y),
                },
                slope,
                (s_end, c_end),
            ));
        }
        previous = Some((a, fixed_point_residual));
        (sa, ca) = if slope == 0.0 {
            (st, ct)
        } else {
            rotate(sa, ca, a, step)
        };
        a = wrap_angle(a + step);
    }
    Err(ContactFailure::Search)
}

/// `atan2(y, x)` in (−π, π]; a Taylor series (exact to rounding) for the small angles the rim
/// search mostly meets.
fn angle_between(y: f64, x: f64) -> f64 {
    if x > 0.0 && y.abs() <= 0.1 * x {
        let t = y / x;
        let t2 = t * t;
        // atan t = t − t³/3 + t⁵/5 − …; the first omitted term is below 1e-16·|t| for |t| ≤ 0.1.
        t * (1.0
            - t2 * (1.0 / 3.0
                - t2 * (1.0 / 5.0
                    - t2 * (1.0 / 7.0 - t2 * (1.0 / 9.0 - t2 * (1.0 / 11.0 - t2 * (1.0 / 13.0)))))))
    } else {
        y.atan2(x)
    }
}

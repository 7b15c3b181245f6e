//! Hazards of a settled configuration: roll, pitch, the tip-over stability margin, the belly
//! clearance, the joint-limit margins and the lifted wheels; the vehicle's body as hazards see
//! it (mass, centre of mass, collision boxes) and the limits that turn the measures into
//! violations.
//!
//! The vehicle description (a vehicle file's `[body]` and `[limits]` tables) fills
//! [`BodyGeometry`] and [`HazardLimits`]; [`evaluate`] computes one [`HazardSample`] from a
//! [`Configuration`], the suspension, the terrain and the body, without allocating.
//!
//! # The measures (docs/hazards.md has the derivations)
//! * **Wheel gap** `g_i`, m: the vertical clearance of wheel `i`'s rim above the terrain,
//!   `g_i = p_z − h(p_x, p_y)` at the rim point `p` the settle found lowest (the configuration's
//!   contact point, the terrain sampled afresh there); for a configuration without contacts
//!   (made by hand), the least clearance of the unsteered rim found by a dense sweep of rim
//!   angles refined by golden-section search (vertical contact model: `c_z − r − h(c_x, c_y)`).
//!   A wheel is **lifted** when `g_i > lift_tolerance_m`.
//! * **Stability margin** `θ`, rad (Papadopoulos & Rey 1996, the force-angle measure's angle,
//!   gravity only): the touching wheels' contact points `p_k`, ordered counter-clockwise seen
//!   from above by their convex hull, make the tip-over axes `â_k = (p_{k+1} − p_k)/|…|`. With
//!   the centre of mass `c` and the net force `f = m·g·(0, 0, −1)`,
//!   `l_k = (I − â_k â_kᵀ)(p_k − c)` (the axis normal from the centre of mass) and
//!   `f_k = (I − â_k â_kᵀ) f`, the angle about axis `k` is
//!   `θ_k = atan2((l_k × f_k)·â_k, l_k·f_k)`: positive while the force line passes inside the
//!   support polygon, 0 at tip-over, negative beyond. `θ = min_k θ_k`. On flat ground with the
//!   centre of mass `h` above the contact plane and `w` from an edge, `θ = atan(w/h)`; on a
//!   slope `α` across that edge, `atan(w/h) − α`.
//! * **Belly clearance**, m: the least vertical gap `p_z − h(p_x, p_y)` between the underside
//!   (the body-frame bottom face) of each collision box and the terrain, over an N × N grid of
//!   the face (corners included) refined around the lowest grid point by golden-section
//!   searches along the face's two axes. Exact on a plane (the gap is then linear over the face
//!   and least at a corner) and at a smooth bump's peak under the face.
//! * **Joint margin**, rad: for each joint `min(q − q_min, q_max − q)` (negative outside the
//!   limit); the sample's margin is the least over the joints.
//!
//! # Example
//! ```
//! use roughtraj_suspension::hazard::{self, BodyGeometry, HazardOptions};
//! use roughtraj_terrain::Plane;
//! use roughtraj_suspension::{ContactModel, PlanarPose, RockerBogie, SettleOptions, Settler};
//!
//! let rover = RockerBogie::rocky7();
//! let mut settler = Settler::new(&rover, ContactModel::Disc, SettleOptions::default()).unwrap();
//! let side_slope = Plane { height: 0.0, slope_x: 0.0, slope_y: 0.3 }; // 16.7°, rising left
//! let config = settler.settle_cold(&side_slope, PlanarPose::default()).unwrap();
//! let body = BodyGeometry::rocky7();
//! let h = hazard::evaluate(&rover, &side_slope, &body, &config, &HazardOptions::default())
//!     .unwrap();
//! // Tipping over the downhill wheels: the centre of mass is 0.135 m above the contact plane and
//! // 0.2 m from the right wheels, so the margin is atan(0.2/0.135) − atan(0.3) ≈ 0.69 rad.
//! assert!((h.stability.angle_rad - ((0.2f64 / 0.135).atan() - 0.3f64.atan())).abs() < 0.01);
//! assert_eq!(h.stability.axis.map(|(i, j)| (i.min(j), i.max(j))), Some((3, 5))); // rf, rr
//! // The underside is 0.175 m from the plane along its normal: 0.175/cos 16.7° vertically.
//! assert!((h.clearance_m - 0.1749694 / 0.3f64.atan().cos()).abs() < 1e-4);
//! assert_eq!(h.lifted_count(), 0);
//! assert!(h.joint_margin_rad > 0.7); // the rockers and bogies stay near 0 on a plane
//! ```

use nalgebra::{Matrix3, Vector3};
use roughtraj_terrain::{Terrain, TerrainError};

use crate::error::GeometryError;
use crate::suspension::{JointLimit, Suspension, WheelFrame};
use crate::{Configuration, ContactModel, MAX_JOINTS, MAX_WHEELS};

/// An axis-aligned box in the body frame (x forward, y left, z up; metres), e.g. the chassis
/// underside, for the belly clearance.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CollisionBox {
    /// Centre of the box, body frame, m.
    pub centre_m: [f64; 3],
    /// Half of the box's extent along the body's x, y and z axes, m (each > 0).
    pub half_extents_m: [f64; 3],
}

/// The rigid body carried by the suspension: its mass, centre of mass and collision boxes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyGeometry {
    /// Total mass, kg (> 0).
    pub mass_kg: f64,
    /// Centre of mass, body frame, m.
    pub com_m: [f64; 3],
    /// Collision boxes of the chassis (at least one for a belly clearance).
    #[serde(default)]
    pub collision_boxes: Vec<CollisionBox>,
}

impl BodyGeometry {
    /// Rocky 7: 14 kg (11 kg body and six 0.5 kg wheels, `shared/reference/rocky7.md`). The
    /// centre of mass and the chassis box are *assumptions* (no source gives them): the centre
    /// of mass midway between the rocker pivots and the reference point, over the middle of the
    /// wheelbase, (0.12, 0, 0.05); one box 0.40 × 0.30 × 0.10 m whose underside is 0.09 m above
    /// the reference point (0.175 m above flat ground).
    pub fn rocky7() -> Self {
        Self {
            mass_kg: 14.0,
            com_m: [0.12, 0.0, 0.05],
            collision_boxes: vec![CollisionBox {
                centre_m: [0.12, 0.0, 0.14],
                half_extents_m: [0.20, 0.15, 0.05],
            }],
        }
    }

    /// Checks that every number is finite, the mass positive and every half extent positive.
    ///
    /// # Errors
    /// [`GeometryError::NonFinite`] or [`GeometryError::Invalid`] naming the field.
    pub fn validate(&self) -> Result<(), GeometryError> {
        if !(self.mass_kg.is_finite() && self.mass_kg > 0.0) {
            return Err(GeometryError::Invalid {
                field: "body.mass_kg",
                reason: "must be a positive number of kilograms",
            });
        }
        if !self.com_m.iter().all(|v| v.is_finite()) {
            return Err(GeometryError::NonFinite { what: "body.com_m" });
        }
        for b in &self.collision_boxes {
            if !b.centre_m.iter().all(|v| v.is_finite()) {
                return Err(GeometryError::NonFinite {
                    what: "body.collision_boxes.centre_m",
                });
            }
            if !b.half_extents_m.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(GeometryError::Invalid {
                    field: "body.collision_boxes.half_extents_m",
                    reason: "every half extent must be a positive number of metres",
                });
            }
        }
        Ok(())
    }
}

/// Limits that make a hazard measure a violation; `None` means "not limited".
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HazardLimits {
    /// Largest allowed |roll|, rad.
    pub max_roll_rad: Option<f64>,
    /// Largest allowed |pitch|, rad.
    pub max_pitch_rad: Option<f64>,
    /// Smallest allowed tip-over stability margin (the force-angle measure, rad).
    pub min_stability_margin_rad: Option<f64>,
    /// Smallest allowed belly clearance (collision boxes to terrain), m.
    pub min_clearance_m: Option<f64>,
    /// Smallest allowed distance of any suspension joint from its limit, rad.
    pub min_joint_margin_rad: Option<f64>,
}

impl HazardLimits {
    /// Checks that every given limit is finite and non-negative.
    ///
    /// # Errors
    /// [`GeometryError::Invalid`] naming the field.
    pub fn validate(&self) -> Result<(), GeometryError> {
        for (field, value) in [
            ("limits.max_roll_rad", self.max_roll_rad),
            ("limits.max_pitch_rad", self.max_pitch_rad),
            (
                "limits.min_stability_margin_rad",
                self.min_stability_margin_rad,
            ),
            ("limits.min_clearance_m", self.min_clearance_m),
            ("limits.min_joint_margin_rad", self.min_joint_margin_rad),
        ] {
            if let Some(v) = value
                && !(v.is_finite() && v >= 0.0)
            {
                return Err(GeometryError::Invalid {
                    field,
                    reason: "must be a finite, non-negative number",
                });
            }
        }
        Ok(())
    }
}

/// Standard gravity, m/s² (the magnitude of the net force is `mass_kg · STANDARD_GRAVITY`; the
/// stability angle does not depend on it).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Settings of the hazard evaluation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HazardOptions {
    /// A wheel whose gap exceeds this is lifted (and not part of the support polygon), m.
    /// Default 1e-3.
    pub lift_tolerance_m: f64,
    /// Grid points along each side of a collision box's underside (≥ 2; the corners are always
    /// included). Default 9.
    pub underside_grid: usize,
}

impl Default for HazardOptions {
    fn default() -> Self {
        Self {
            lift_tolerance_m: 1e-3,
            underside_grid: 9,
        }
    }
}

impl HazardOptions {
    /// Checks the options.
    ///
    /// # Errors
    /// [`HazardError::InvalidOptions`] naming the field.
    pub fn validate(&self) -> Result<(), HazardError> {
        if !(self.lift_tolerance_m.is_finite() && self.lift_tolerance_m >= 0.0) {
            return Err(HazardError::InvalidOptions {
                field: "lift_tolerance_m",
                reason: "must be a finite, non-negative number of metres",
            });
        }
        if !(2..=MAX_UNDERSIDE_GRID).contains(&self.underside_grid) {
            return Err(HazardError::InvalidOptions {
                field: "underside_grid",
                reason: "must be between 2 and 64 points per side",
            });
        }
        Ok(())
    }
}

/// Largest [`HazardOptions::underside_grid`].
pub const MAX_UNDERSIDE_GRID: usize = 64;

/// Why the hazards of a configuration could not be evaluated.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum HazardError {
    /// The terrain could not be sampled under a wheel rim or a collision box.
    #[error("the terrain under the {what} cannot be sampled")]
    Terrain {
        /// `wheel rim` or `collision box`.
        what: &'static str,
        /// The terrain's error.
        source: TerrainError,
    },
    /// The terrain returned a non-finite height.
    #[error("the terrain returned a non-finite height ({value}) under the {what}")]
    NonFiniteTerrain {
        /// `wheel rim` or `collision box`.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// The configuration does not belong to the suspension.
    #[error("{reason}")]
    Mismatch {
        /// What differs, and what to pass instead.
        reason: &'static str,
    },
    /// The configuration, the body or the options hold an invalid value.
    #[error("{field} {reason}")]
    InvalidOptions {
        /// Which field.
        field: &'static str,
        /// What it must be.
        reason: &'static str,
    },
    /// The body geometry or the limits are invalid (the message names the field).
    #[error(transparent)]
    Body(#[from] GeometryError),
}

/// The tip-over stability margin: the least force angle and the axis it belongs to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityMargin {
    /// Least force angle over the tip-over axes, rad (> 0 stable, 0 at tip-over, < 0 tipping);
    /// −∞ with fewer than two distinct support points.
    pub angle_rad: f64,
    /// The critical tip-over axis, as the indices (into the points given) of its two ends,
    /// counter-clockwise seen from above; None with fewer than two distinct support points.
    pub axis: Option<(usize, usize)>,
}

/// The hazard measures of one settled configuration (see the [module docs](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HazardSample {
    /// Roll, rad (+ = left side up).
    pub roll_rad: f64,
    /// Pitch, rad (+ = nose down).
    pub pitch_rad: f64,
    /// Tip-over stability margin over the touching wheels' support polygon.
    pub stability: StabilityMargin,
    /// Least belly clearance over the collision boxes, m (+∞ without boxes; negative when a
    /// box is below the terrain).
    pub clearance_m: f64,
    /// Least joint-limit margin, rad (+∞ without joints or limits; negative outside a limit).
    pub joint_margin_rad: f64,
    /// The joint with the least margin ([`Suspension::joint_names`] index).
    pub critical_joint: Option<usize>,
    joint_margins: [f64; MAX_JOINTS],
    joint_count: usize,
    wheel_gaps: [f64; MAX_WHEELS],
    lifted: [bool; MAX_WHEELS],
    wheel_count: usize,
}

impl HazardSample {
    /// Each joint's limit margin, rad, in [`Suspension::joint_names`] order.
    pub fn joint_margins(&self) -> &[f64] {
        &self.joint_margins[..self.joint_count]
    }

    /// Each wheel's gap (vertical clearance of its rim above the terrain), m, in
    /// [`Suspension::wheel_names`] order.
    pub fn wheel_gaps_m(&self) -> &[f64] {
        &self.wheel_gaps[..self.wheel_count]
    }

    /// Whether each wheel is lifted (gap above the lift tolerance).
    pub fn lifted(&self) -> &[bool] {
        &self.lifted[..self.wheel_count]
    }

    /// How many wheels are lifted.
    pub fn lifted_count(&self) -> usize {
        self.lifted().iter().filter(|l| **l).count()
    }
}

/// The force-angle stability margin of a centre of mass `com` (world frame, m) over the support
/// points `points` (world frame, m; only those with `use_point[i]` true, or all when
/// `use_point` is empty), under gravity alone.
///
/// The support polygon is the convex hull of the points seen from above (counter-clockwise);
/// each of its edges is a tip-over axis through the two 3D points (see the [module
/// docs](self) for the angle). Two distinct points make one axis, taken both ways (the vehicle
/// can tip either side of it). No allocation.
pub fn stability_margin(
    com: &Vector3<f64>,
    points: &[Vector3<f64>],
    use_point: &[bool],
) -> StabilityMargin {
    let mut hull = [0usize; MAX_WHEELS];
    let n = support_hull(points, use_point, &mut hull);
    let mut best = StabilityMargin {
        angle_rad: f64::NEG_INFINITY,
        axis: None,
    };
    if n < 2 {
        return best;
    }
    best.angle_rad = f64::INFINITY;
    let gravity = Vector3::new(0.0, 0.0, -1.0);
    for k in 0..n {
        let (i, j) = (hull[k], hull[(k + 1) % n]);
        let (Some(a), Some(b)) = (points.get(i), points.get(j)) else {
            continue;
        };
        let axis = b - a;
        let len = axis.norm();
        if len <= 0.0 {
            continue;
        }
        let axis = axis / len;
        let project = |v: Vector3<f64>| v - axis * axis.dot(&v);
        let l = project(a - com);
        let f = project(gravity);
        let angle = l.cross(&f).dot(&axis).atan2(l.dot(&f));
        if angle < best.angle_rad {
            best = StabilityMargin {
                angle_rad: angle,
                axis: Some((i, j)),
            };
        }
    }
    if best.axis.is_none() {
        best.angle_rad = f64::NEG_INFINITY;
    }
    best
}

/// Writes into `hull` the indices of the convex hull of the selected points' (x, y),
/// counter-clockwise, collinear points dropped (Andrew's monotone chain on at most
/// [`MAX_WHEELS`] points, on the stack); returns its length (≤ 1 when fewer than two distinct
/// points are selected; 2 for collinear points: the two ends).
fn support_hull(
    points: &[Vector3<f64>],
    use_point: &[bool],
    hull: &mut [usize; MAX_WHEELS],
) -> usize {
    let mut idx = [0usize; MAX_WHEELS];
    let mut m = 0;
    for (i, _) in points.iter().enumerate().take(MAX_WHEELS) {
        if use_point.is_empty() || use_point.get(i).copied().unwrap_or(false) {
            if let Some(slot) = idx.get_mut(m) {
                *slot = i;
            }
            m += 1;
        }
    }
    let at = |i: usize| points.get(i).map_or((0.0, 0.0), |p| (p.x, p.y));
    let sel = idx.get_mut(..m).unwrap_or(&mut []);
    sel.sort_unstable_by(|a, b| {
        let (pa, pb) = (at(*a), at(*b));
        pa.0.total_cmp(&pb.0).then(pa.1.total_cmp(&pb.1))
    });
    let cross = |o: usize, a: usize, b: usize| {
        let (po, pa, pb) = (at(o), at(a), at(b));
        (pa.0 - po.0) * (pb.1 - po.1) - (pa.1 - po.1) * (pb.0 - po.0)
    };
    // Lower then upper chain into a buffer of up to 2·MAX_WHEELS entries.
    let mut chain = [0usize; 2 * MAX_WHEELS];
    let mut k = 0;
    for &p in sel.iter() {
        while k >= 2 && cross(chain[k - 2], chain[k - 1], p) <= 0.0 {
            k -= 1;
        }
        chain[k] = p;
        k += 1;
    }
    let lower = k + 1;
    for &p in sel.iter().rev().skip(1) {
        while k >= lower && cross(chain[k - 2], chain[k - 1], p) <= 0.0 {
            k -= 1;
        }
        chain[k] = p;
        k += 1;
    }
    // The last point repeats the first (when there are at least two points).
    let mut n = if k > 1 { k - 1 } else { k };
    // Coincident points (seen from above) give a one-point "hull".
    if n == 2 {
        let (a, b) = (at(chain[0]), at(chain[1]));
        if a == b {
            n = 1;
        }
    }
    for (h, c) in hull.iter_mut().zip(chain.iter()).take(n) {
        *h = *c;
    }
    n.min(MAX_WHEELS)
}

/// Each joint's margin to its nearest limit, rad (`min(q − min, max − q)`; negative outside),
/// into `out` (joints without a limit get +∞). Returns the least margin and its joint.
pub fn joint_margins(
    joints: &[f64],
    limits: &[JointLimit],
    out: &mut [f64],
) -> (f64, Option<usize>) {
    let mut least = (f64::INFINITY, None);
    for (k, (q, o)) in joints.iter().zip(out.iter_mut()).enumerate() {
        *o = match limits.get(k) {
            Some(l) => (q - l.min_rad).min(l.max_rad - q),
            None => f64::INFINITY,
        };
        if *o < least.0 || (o.is_nan() && least.1.is_none()) {
            least = (*o, Some(k));
        }
    }
    least
}

/// Samples the terrain's height at (x, y), naming `what` on failure.
fn height<T: Terrain + ?Sized>(
    terrain: &T,
    x: f64,
    y: f64,
    what: &'static str,
) -> Result<f64, HazardError> {
    let h = terrain
        .height(x, y)
        .map_err(|source| HazardError::Terrain { what, source })?;
    if h.is_finite() {
        Ok(h)
    } else {
        Err(HazardError::NonFiniteTerrain { what, value: h })
    }
}

/// Golden-section search for the minimum of `f` on `[lo, hi]` (`iterations` shrinkings of the
/// bracket by 0.618); returns the least value found and where.
fn golden_min(
    mut lo: f64,
    mut hi: f64,
    iterations: usize,
    f: &mut dyn FnMut(f64) -> Result<f64, HazardError>,
) -> Result<(f64, f64), HazardError> {
    const INV_PHI: f64 = 0.618_033_988_749_894_9;
    let mut x1 = hi - INV_PHI * (hi - lo);
    let mut x2 = lo + INV_PHI * (hi - lo);
    let (mut f1, mut f2) = (f(x1)?, f(x2)?);
    for _ in 0..iterations {
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - INV_PHI * (hi - lo);
            f1 = f(x1)?;
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + INV_PHI * (hi - lo);
            f2 = f(x2)?;
        }
    }
    Ok(if f1 <= f2 { (f1, x1) } else { (f2, x2) })
}

/// Rim angles swept by [`rim_gap`] over the lower half of the rim before refining.
const RIM_SWEEP: usize = 36;
/// Golden-section shrinkings of the refinements (bracket × 0.618⁴⁰ ≈ 4e-9).
const REFINE_ITERATIONS: usize = 40;

/// The least vertical clearance of a wheel's rim above the terrain, m: the rim is the circle
/// `c + r (sin a · forward − cos a · up)` (world frame), swept over `a ∈ [−π/2, π/2]` at
/// 37 angles (5° apart) and refined by golden-section search around the lowest.
pub fn rim_gap<T: Terrain + ?Sized>(
    terrain: &T,
    centre: &Vector3<f64>,
    forward: &Vector3<f64>,
    up: &Vector3<f64>,
    radius_m: f64,
) -> Result<f64, HazardError> {
    use std::f64::consts::PI;
    let mut gap = |a: f64| {
        let (s, c) = a.sin_cos();
        let p = centre + (forward * s - up * c) * radius_m;
        Ok(p.z - height(terrain, p.x, p.y, "wheel rim")?)
    };
    let step = PI / RIM_SWEEP as f64;
    let (mut best, mut best_a) = (f64::INFINITY, 0.0);
    for k in 0..=RIM_SWEEP {
        let a = -0.5 * PI + step * k as f64;
        let g = gap(a)?;
        if g < best {
            (best, best_a) = (g, a);
        }
    }
    let (refined, _) = golden_min(best_a - step, best_a + step, REFINE_ITERATIONS, &mut gap)?;
    Ok(best.min(refined))
}

/// The least vertical gap between a collision box's underside and the terrain, m, for the body
/// at `origin` (world, m) with body-to-world rotation `rotation`: an `n × n` grid over the
/// box's bottom face (corners included), then golden-section searches along the face's two
/// axes (twice, each within one grid cell of the lowest point so far).
pub fn box_clearance<T: Terrain + ?Sized>(
    terrain: &T,
    collision_box: &CollisionBox,
    origin: &Vector3<f64>,
    rotation: &Matrix3<f64>,
    n: usize,
) -> Result<f64, HazardError> {
    let n = n.clamp(2, MAX_UNDERSIDE_GRID);
    let [cx, cy, cz] = collision_box.centre_m;
    let [hx, hy, hz] = collision_box.half_extents_m;
    // (u, v) ∈ [−1, 1]² over the bottom face.
    let gap = |u: f64, v: f64| {
        let body = Vector3::new(cx + hx * u, cy + hy * v, cz - hz);
        let p = origin + rotation * body;
        Ok::<f64, HazardError>(p.z - height(terrain, p.x, p.y, "collision box")?)
    };
    let cell = 2.0 / (n - 1) as f64;
    let (mut best, mut bu, mut bv) = (f64::INFINITY, 0.0, 0.0);
    for i in 0..n {
        let u = -1.0 + cell * i as f64;
        for j in 0..n {
            let v = -1.0 + cell * j as f64;
            let g = gap(u, v)?;
            if g < best {
                (best, bu, bv) = (g, u, v);
            }
        }
    }
    for _ in 0..2 {
        let (g, u) = golden_min(
            (bu - cell).max(-1.0),
            (bu + cell).min(1.0),
            REFINE_ITERATIONS,
            &mut |u| gap(u, bv),
        )?;
        if g < best {
            (best, bu) = (g, u);
        }
        let (g, v) = golden_min(
            (bv - cell).max(-1.0),
            (bv + cell).min(1.0),
            REFINE_ITERATIONS,
            &mut |v| gap(bu, v),
        )?;
        if g < best {
            (best, bv) = (g, v);
        }
    }
    Ok(best)
}

/// The hazard measures of `configuration` (settled with `suspension` on `terrain`, or made by
/// hand with [`Configuration::from_state`] and a pose), for the vehicle body `body`. No
/// allocation.
///
/// # Errors
/// [`HazardError::Mismatch`] for a configuration of another suspension, [`HazardError::Body`]
/// or [`HazardError::InvalidOptions`] for invalid inputs, [`HazardError::Terrain`] when the
/// terrain cannot be sampled under a rim or a box.
pub fn evaluate<S: Suspension + ?Sized, T: Terrain + ?Sized>(
    suspension: &S,
    terrain: &T,
    body: &BodyGeometry,
    configuration: &Configuration,
    options: &HazardOptions,
) -> Result<HazardSample, HazardError> {
    options.validate()?;
    body.validate()?;
    let joint_count = suspension.joint_names().len().min(MAX_JOINTS);
    let wheel_count = suspension.wheel_count().min(MAX_WHEELS);
    if configuration.joints().len() != joint_count {
        return Err(HazardError::Mismatch {
            reason: "the configuration has another joint count than the suspension; pass a configuration settled with this suspension",
        });
    }
    let contacts = configuration.contacts();
    if !(contacts.is_empty() || contacts.len() == wheel_count) {
        return Err(HazardError::Mismatch {
            reason: "the configuration has another wheel count than the suspension; pass a configuration settled with this suspension",
        });
    }
    let pose = configuration.pose();
    for v in [
        pose.x,
        pose.y,
        pose.yaw,
        configuration.z,
        configuration.roll,
        configuration.pitch,
    ] {
        if !v.is_finite() {
            return Err(HazardError::InvalidOptions {
                field: "configuration",
                reason: "holds a non-finite pose, altitude or attitude",
            });
        }
    }
    let origin = Vector3::new(pose.x, pose.y, configuration.z);
    let rotation = configuration.rotation();

    let mut sample = HazardSample {
        roll_rad: configuration.roll,
        pitch_rad: configuration.pitch,
        stability: StabilityMargin {
            angle_rad: f64::NEG_INFINITY,
            axis: None,
        },
        clearance_m: f64::INFINITY,
        joint_margin_rad: f64::INFINITY,
        critical_joint: None,
        joint_margins: [f64::INFINITY; MAX_JOINTS],
        joint_count,
        wheel_gaps: [f64::INFINITY; MAX_WHEELS],
        lifted: [false; MAX_WHEELS],
        wheel_count,
    };
    (sample.joint_margin_rad, sample.critical_joint) = joint_margins(
        configuration.joints(),
        suspension.joint_limits(),
        &mut sample.joint_margins,
    );

    // Support points: the contacts' rim points, or the rims' lowest points found here.
    let mut points = [Vector3::zeros(); MAX_WHEELS];
    if contacts.is_empty() {
        let mut joints = [0.0; MAX_JOINTS];
        for (j, q) in joints.iter_mut().zip(configuration.joints()) {
            *j = *q;
        }
        let coordinates = suspension.coordinates_from_joints(&joints);
        let mut frames = [WheelFrame::ZERO; MAX_WHEELS];
        suspension.wheel_frames(&coordinates, &[0.0; MAX_WHEELS], &mut frames);
        let vertical = configuration.contact_model() == Some(ContactModel::Vertical);
        for ((frame, gap), point) in frames
            .iter()
            .zip(sample.wheel_gaps.iter_mut())
            .zip(points.iter_mut())
            .take(wheel_count)
        {
            let centre = origin + rotation * frame.centre_m;
            let r = frame.radius_m;
            *gap = if vertical {
                centre.z - r - height(terrain, centre.x, centre.y, "wheel rim")?
            } else {
                let forward = rotation * frame.rotation.column(0);
                let up = rotation * frame.rotation.column(2);
                rim_gap(terrain, &centre, &forward, &up, r)?
            };
            // The support point: below the centre by the radius and the gap (the vertical
            // model's point; for the disc model the rim's lowest point differs from it by
            // less than r·(1 − cos slope) horizontally, immaterial for the axes).
            *point = Vector3::new(centre.x, centre.y, centre.z - r);
        }
    } else {
        for ((c, gap), point) in contacts
            .iter()
            .zip(sample.wheel_gaps.iter_mut())
            .zip(points.iter_mut())
        {
            *gap = c.point.z - height(terrain, c.point.x, c.point.y, "wheel rim")?;
            *point = c.point;
        }
    }
    for (i, (lifted, gap)) in sample.lifted.iter_mut().zip(&sample.wheel_gaps).enumerate() {
        // A settled configuration says which wheels its active set lifted (joint limits,
        // a rigid chassis on three of its wheels); any wheel above the tolerance is lifted too.
        *lifted = *gap > options.lift_tolerance_m
            || (!contacts.is_empty() && !configuration.wheel_in_contact(i));
    }
    let mut touching = [false; MAX_WHEELS];
    for (t, l) in touching.iter_mut().zip(&sample.lifted).take(wheel_count) {
        *t = !*l;
    }
    let com = origin + rotation * Vector3::from(body.com_m);
    sample.stability = stability_margin(&com, &points[..wheel_count], &touching[..wheel_count]);
    for b in &body.collision_boxes {
        let c = box_clearance(terrain, b, &origin, &rotation, options.underside_grid)?;
        sample.clearance_m = sample.clearance_m.min(c);
    }
    Ok(sample)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rocky7_body_is_valid_and_bad_values_are_named() {
        BodyGeometry::rocky7().validate().unwrap();
        let mut body = BodyGeometry::rocky7();
        body.mass_kg = -1.0;
        assert!(body.validate().unwrap_err().to_string().contains("mass_kg"));
        let mut body = BodyGeometry::rocky7();
        body.collision_boxes[0].half_extents_m[2] = 0.0;
        assert!(
            body.validate()
                .unwrap_err()
                .to_string()
                .contains("half_extents")
        );
        let limits = HazardLimits {
            max_roll_rad: Some(f64::NAN),
            ..HazardLimits::default()
        };
        assert!(
            limits
                .validate()
                .unwrap_err()
                .to_string()
                .contains("max_roll")
        );
        HazardLimits::default().validate().unwrap();
    }
}

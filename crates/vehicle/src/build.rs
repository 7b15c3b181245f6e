//! Validation of a [`VehicleFile`] and its models: suspension, wheel layout, actuation.

use std::f64::consts::FRAC_PI_2;
use std::sync::{Arc, Mutex, OnceLock};

use nalgebra::Vector3;
use roughtraj_actuator::{
    Actuation, ActuationSpec, ActuatorError, DynamicsSpec, Rocky7Actuation, StageSpec, Wheel,
    WheelLayout,
};
use roughtraj_suspension::hazard::{BodyGeometry, HazardLimits};
use roughtraj_suspension::{
    GeometryError, JointLimit, MAX_JOINTS, MAX_WHEELS, RigidChassis, RockerBogie,
    RockerBogieGeometry, RockerBogieSide, Suspension, WheelFrame,
};

use crate::error::Issue;
use crate::front_bogie::FrontBogie;
use crate::spec::{
    BogiePosition, RigidSpec, RockerBogieSpec, SideSpec, SteeredWheels, SteeringSpec,
    SuspensionSpec, VehicleFile,
};

/// Largest distance (m) between a wheel position given in `[layout]` and the derived one.
pub const LAYOUT_TOLERANCE_M: f64 = 1e-3;
/// Largest |x| (m) of a fixed wheel under Ackermann steering (the turning centre lies on the
/// fixed axle, which must pass through the reference point).
pub const ACKERMANN_AXLE_TOLERANCE_M: f64 = 1e-3;
/// Longest wheel name accepted (rigid chassis).
pub const MAX_NAME_LEN: usize = 16;

/// How the vehicle steers, once validated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SteeringKind {
    /// Per-wheel steering actuators.
    Explicit,
    /// An Ackermann linkage on two front wheels.
    Ackermann,
    /// No steered wheels; yaw from the sides' speed difference.
    Skid,
}

/// One wheel of a built vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelInfo {
    /// Name (the suspension's wheel name).
    pub name: &'static str,
    /// Centre at zero joint angles, body frame, m.
    pub centre_m: [f64; 3],
    /// Radius, m.
    pub radius_m: f64,
    /// Width, m.
    pub width_m: f64,
    /// Whether it steers.
    pub steered: bool,
    /// Whether it drives (an undriven wheel rolls freely and imposes nothing on the body
    /// velocity; docs/vehicles.md).
    pub driven: bool,
    /// The body-plane position the rate kinematics uses, m (the centre's (x, y), or the
    /// `[layout]` value; for skid steering y times the track multiplier).
    pub layout_xy_m: [f64; 2],
}

/// A validated vehicle: its models and what they were built from.
#[derive(Debug, Clone)]
pub struct VehicleModel {
    /// The description it was built from.
    pub file: VehicleFile,
    /// The suspension kinematics.
    pub suspension: Arc<dyn Suspension>,
    /// Rate kinematics, actuator dynamics and slip (ideal unless `[actuators]` is given).
    pub actuation: Actuation,
    /// The wheels, in the suspension's (and the layout's) order.
    pub wheels: Vec<WheelInfo>,
    /// The steering kind.
    pub steering: SteeringKind,
    /// The rocker-bogie geometry in [`RockerBogie`]'s own terms, for a rocker-bogie.
    pub rocker_bogie: Option<RockerBogieGeometry>,
}

impl VehicleModel {
    /// The vehicle's name.
    pub fn name(&self) -> &str {
        &self.file.name
    }

    /// Mass, centre of mass and collision boxes.
    pub fn body(&self) -> &BodyGeometry {
        &self.file.body
    }

    /// The hazard limits.
    pub fn limits(&self) -> &HazardLimits {
        &self.file.limits
    }

    /// The wheel layout the rate kinematics uses.
    pub fn layout(&self) -> &WheelLayout {
        self.actuation.layout()
    }

    /// An actuation model on this vehicle's wheel layout from the Rocky 7-style shorthand of a
    /// scenario's `[vehicle.actuation]` table (it replaces the file's `[actuators]`, its
    /// `steer_limit_rad` the file's steering-angle limit).
    ///
    /// # Errors
    /// Any invalid setting, as a typed error.
    pub fn actuation_with(&self, settings: &Rocky7Actuation) -> Result<Actuation, ActuatorError> {
        let spec = ActuationSpec {
            wheels: self.layout().wheels().to_vec(),
            ..settings.spec()?
        };
        spec.build()
    }
}

/// `name` as a `&'static str`: each distinct name is allocated once for the whole process
/// (suspension wheel names are `&'static str`; the set of names is small and bounded by the
/// files read).
pub(crate) fn intern(name: &str) -> &'static str {
    static NAMES: OnceLock<Mutex<Vec<&'static str>>> = OnceLock::new();
    let mut names = NAMES
        .get_or_init(|| Mutex::new(Vec::new()))
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(found) = names.iter().find(|n| **n == name) {
        return found;
    }
    let leaked: &'static str = Box::leak(name.to_string().into_boxed_str());
    names.push(leaked);
    leaked
}

fn finite3(issues: &mut Vec<Issue>, field: &str, v: &[f64; 3]) {
    if !v.iter().all(|x| x.is_finite()) {
        issues.push(Issue::new(
            field,
            format!("{v:?} is not finite: give three finite numbers in metres"),
        ));
    }
}

fn positive(issues: &mut Vec<Issue>, field: &str, v: f64, unit: &str) {
    if !(v.is_finite() && v > 0.0) {
        issues.push(Issue::new(
            field,
            format!("{v} must be a positive finite number of {unit}"),
        ));
    }
}

fn limit(issues: &mut Vec<Issue>, field: &str, [min, max]: [f64; 2]) -> JointLimit {
    if !(min.is_finite() && max.is_finite()) {
        issues.push(Issue::new(
            field,
            format!("[{min}, {max}] is not finite: give [min, max] in radians"),
        ));
    } else if min > max {
        issues.push(Issue::new(
            field,
            format!("[{min}, {max}] is inverted: the minimum must not exceed the maximum"),
        ));
    } else if !(min <= 0.0 && max >= 0.0) {
        issues.push(Issue::new(
            field,
            format!(
                "[{min}, {max}] excludes 0 rad, the angle at which the geometry is given: widen it"
            ),
        ));
    }
    JointLimit {
        min_rad: min,
        max_rad: max,
    }
}

fn mirror(side: &SideSpec) -> SideSpec {
    // 0 − y, not −y: a zero offset stays +0.0, as in a hand-written right side.
    let m = |v: [f64; 3]| [v[0], 0.0 - v[1], v[2]];
    SideSpec {
        rocker_pivot_m: m(side.rocker_pivot_m),
        rocker_wheel_m: m(side.rocker_wheel_m),
        bogie_pivot_m: m(side.bogie_pivot_m),
        bogie_front_wheel_m: m(side.bogie_front_wheel_m),
        bogie_rear_wheel_m: m(side.bogie_rear_wheel_m),
    }
}

fn check_side(
    issues: &mut Vec<Issue>,
    at: &str,
    side: &SideSpec,
    bogie: BogiePosition,
    left: bool,
) {
    for (name, v) in [
        ("rocker_pivot_m", &side.rocker_pivot_m),
        ("rocker_wheel_m", &side.rocker_wheel_m),
        ("bogie_pivot_m", &side.bogie_pivot_m),
        ("bogie_front_wheel_m", &side.bogie_front_wheel_m),
        ("bogie_rear_wheel_m", &side.bogie_rear_wheel_m),
    ] {
        finite3(issues, &format!("{at}.{name}"), v);
    }
    let pivot_y = side.rocker_pivot_m[1];
    if (left && pivot_y <= 0.0) || (!left && pivot_y >= 0.0) {
        issues.push(Issue::new(
            format!("{at}.rocker_pivot_m"),
            format!(
                "y = {pivot_y} m puts the {} rocker on the wrong side (body y points left)",
                if left { "left" } else { "right" }
            ),
        ));
    }
    if side.bogie_front_wheel_m[0] <= side.bogie_rear_wheel_m[0] {
        issues.push(Issue::new(
            format!("{at}.bogie_front_wheel_m"),
            "the bogie's front wheel must be ahead of (larger x than) its rear wheel",
        ));
    }
    let (wheel_x, bogie_x) = (side.rocker_wheel_m[0], side.bogie_pivot_m[0]);
    match bogie {
        BogiePosition::Rear if wheel_x <= bogie_x => issues.push(Issue::new(
            format!("{at}.rocker_wheel_m"),
            "with `bogie = \"rear\"` the rocker's wheel must be ahead of the bogie pivot \
             (set `bogie = \"front\"` for a rover whose bogie is in front, like the OSR)",
        )),
        BogiePosition::Front if wheel_x >= bogie_x => issues.push(Issue::new(
            format!("{at}.rocker_wheel_m"),
            "with `bogie = \"front\"` the rocker's wheel must be behind the bogie pivot",
        )),
        _ => {}
    }
}

fn side_geometry(side: &SideSpec) -> RockerBogieSide {
    RockerBogieSide {
        rocker_pivot_m: side.rocker_pivot_m,
        front_wheel_m: side.rocker_wheel_m,
        bogie_pivot_m: side.bogie_pivot_m,
        middle_wheel_m: side.bogie_front_wheel_m,
        rear_wheel_m: side.bogie_rear_wheel_m,
    }
}

/// The suspension, its geometry (rocker-bogie) and the wheel widths.
type BuiltSuspension = (Arc<dyn Suspension>, Option<RockerBogieGeometry>, Vec<f64>);

fn rocker_bogie(issues: &mut Vec<Issue>, spec: &RockerBogieSpec) -> Option<BuiltSuspension> {
    let before = issues.len();
    positive(
        issues,
        "suspension.wheel_radius_m",
        spec.wheel_radius_m,
        "metres",
    );
    let width = spec.wheel_width_m.unwrap_or(spec.wheel_radius_m);
    positive(issues, "suspension.wheel_width_m", width, "metres");
    let rocker_limit = limit(issues, "suspension.rocker_limit_rad", spec.rocker_limit_rad);
    let bogie_limit = limit(issues, "suspension.bogie_limit_rad", spec.bogie_limit_rad);
    let right = spec.right.unwrap_or_else(|| mirror(&spec.left));
    check_side(issues, "suspension.left", &spec.left, spec.bogie, true);
    let right_at = if spec.right.is_some() {
        "suspension.right"
    } else {
        "suspension.left (mirrored as the right side)"
    };
    check_side(issues, right_at, &right, spec.bogie, false);
    if issues.len() > before {
        return None;
    }
    let geometry = RockerBogieGeometry {
        left: side_geometry(&spec.left),
        right: side_geometry(&right),
        wheel_radius_m: spec.wheel_radius_m,
        rocker_limit,
        bogie_limit,
    };
    match RockerBogie::new(geometry) {
        Ok(rb) => {
            let suspension: Arc<dyn Suspension> = match spec.bogie {
                BogiePosition::Rear => Arc::new(rb),
                BogiePosition::Front => Arc::new(FrontBogie::new(rb)),
            };
            Some((suspension, Some(geometry), vec![width; 6]))
        }
        Err(e) => {
            issues.push(Issue::new("suspension", e.to_string()));
            None
        }
    }
}

fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name.len() <= MAX_NAME_LEN
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

fn rigid(issues: &mut Vec<Issue>, spec: &RigidSpec) -> Option<BuiltSuspension> {
    let before = issues.len();
    positive(
        issues,
        "suspension.wheel_radius_m",
        spec.wheel_radius_m,
        "metres",
    );
    let width = spec.wheel_width_m.unwrap_or(spec.wheel_radius_m);
    positive(issues, "suspension.wheel_width_m", width, "metres");
    if !(3..=MAX_WHEELS).contains(&spec.wheels.len()) {
        issues.push(Issue::new(
            "suspension.wheels",
            format!(
                "{} wheels given: a rigid chassis needs 3 to {MAX_WHEELS}",
                spec.wheels.len()
            ),
        ));
    }
    let mut wheels = Vec::new();
    for (i, w) in spec.wheels.iter().enumerate() {
        let at = format!("suspension.wheels[{i}]");
        if !valid_name(&w.name) {
            issues.push(Issue::new(
                format!("{at}.name"),
                format!(
                    "`{}` is not a wheel name: use 1 to {MAX_NAME_LEN} lower-case letters, digits or `_`",
                    w.name
                ),
            ));
        }
        if spec.wheels.iter().take(i).any(|o| o.name == w.name) {
            issues.push(Issue::new(
                format!("{at}.name"),
                format!(
                    "`{}` names two wheels: give each wheel its own name",
                    w.name
                ),
            ));
        }
        finite3(issues, &format!("{at}.centre_m"), &w.centre_m);
        let radius = w.radius_m.unwrap_or(spec.wheel_radius_m);
        if w.radius_m.is_some() {
            positive(issues, &format!("{at}.radius_m"), radius, "metres");
        }
        wheels.push((intern(&w.name), Vector3::from(w.centre_m), radius));
    }
    if issues.len() > before {
        return None;
    }
    match RigidChassis::new(&wheels) {
        Ok(chassis) => Some((Arc::new(chassis), None, vec![width; wheels.len()])),
        Err(e) => {
            issues.push(Issue::new("suspension.wheels", e.to_string()));
            None
        }
    }
}

/// Which wheels drive, in wheel order, with the drive rules checked into `issues`.
fn drive_flags(
    issues: &mut Vec<Issue>,
    suspension: &SuspensionSpec,
    names: &[&'static str],
    steered: &[usize],
    kind: SteeringKind,
    frames: &[WheelFrame],
) -> Vec<bool> {
    // The flags, the field naming wheel k's flag, the field for the whole set.
    let (driven, field, all): (Vec<bool>, fn(usize) -> String, &str) = match suspension {
        SuspensionSpec::RockerBogie(rb) => (
            rb.driven
                .map_or_else(|| vec![true; names.len()], |d| d.to_vec()),
            |_| "suspension.driven".to_string(),
            "suspension.driven",
        ),
        SuspensionSpec::Rigid(r) => (
            r.wheels.iter().map(|w| w.driven).collect(),
            |k| format!("suspension.wheels[{k}].driven"),
            "suspension.wheels",
        ),
    };
    if driven.len() != names.len() {
        // The rigid chassis reported its own wheel-count issue.
        return vec![true; names.len()];
    }
    if !driven.iter().any(|d| *d) {
        issues.push(Issue::new(
            all,
            "no wheel drives: mark at least one wheel driven (the default)",
        ));
    }
    for &k in steered {
        if !driven[k] {
            issues.push(Issue::new(
                field(k),
                format!(
                    "wheel {} steers but does not drive: a free steered wheel (a rear-drive                      car's front wheels) is not modelled yet; mark it driven",
                    names[k]
                ),
            ));
        }
    }
    if kind == SteeringKind::Skid {
        for (side, sign) in [("left (y > 0)", 1.0), ("right (y < 0)", -1.0)] {
            let any = frames
                .iter()
                .zip(&driven)
                .any(|(f, d)| *d && f.centre_m.y * sign > 0.0);
            if !any {
                issues.push(Issue::new(
                    all,
                    format!("skid steering needs a driven wheel on each side: none on the {side}"),
                ));
            }
        }
    }
    driven
}

/// Each wheel's frame at zero joint angles and no steering.
fn zero_frames(suspension: &dyn Suspension) -> Vec<WheelFrame> {
    let mut frames = [WheelFrame::ZERO; MAX_WHEELS];
    suspension.wheel_frames(&[0.0; MAX_JOINTS], &[0.0; MAX_WHEELS], &mut frames);
    frames
        .iter()
        .take(suspension.wheel_count())
        .copied()
        .collect()
}

/// Whether `p` lies inside (or on) the convex hull of `points` (top view).
fn inside_hull(points: &[[f64; 2]], p: [f64; 2]) -> bool {
    // Andrew's monotone chain, then the point against every edge.
    let mut pts: Vec<[f64; 2]> = points.to_vec();
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &q in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], q) <= 0.0
            {
                hull.pop();
            }
            hull.push(q);
        }
        hull.pop();
    }
    if hull.len() < 3 {
        return false;
    }
    (0..hull.len()).all(|i| cross(hull[i], hull[(i + 1) % hull.len()], p) >= 0.0)
}

fn steered_indices(
    issues: &mut Vec<Issue>,
    spec: &SteeredWheels,
    names: &[&'static str],
) -> Vec<usize> {
    let mut out = Vec::new();
    for (i, n) in spec.steered.iter().enumerate() {
        match names.iter().position(|w| w == n) {
            Some(k) if out.contains(&k) => issues.push(Issue::new(
                format!("steering.steered[{i}]"),
                format!("`{n}` is listed twice"),
            )),
            Some(k) => out.push(k),
            None => issues.push(Issue::new(
                format!("steering.steered[{i}]"),
                format!(
                    "no wheel is called `{n}`; the wheels are {}",
                    names.join(", ")
                ),
            )),
        }
    }
    if spec.steered.is_empty() {
        issues.push(Issue::new(
            "steering.steered",
            "no steered wheel: list them, or use `kind = \"skid\"` for a skid-steered vehicle",
        ));
    }
    if let Some(a) = spec.max_angle_rad
        && !(a.is_finite() && a > 0.0 && a <= FRAC_PI_2)
    {
        issues.push(Issue::new(
            "steering.max_angle_rad",
            format!("{a} must be in (0, π/2] rad (steering angles lie in (−π/2, π/2])"),
        ));
    }
    if let Some(r) = spec.max_rate_rad_s {
        positive(issues, "steering.max_rate_rad_s", r, "rad/s");
    }
    out
}

impl VehicleFile {
    /// Validates the description and builds its models.
    ///
    /// # Errors
    /// Every problem found (as many as can be found without the parts that failed).
    pub fn build(&self) -> Result<VehicleModel, Vec<Issue>> {
        let mut issues = Vec::new();
        if !(!self.name.is_empty()
            && self.name.len() <= 64
            && self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-'))
        {
            issues.push(Issue::new(
                "name",
                format!(
                    "`{}` is not a vehicle name: use 1 to 64 letters, digits, `_` or `-`",
                    self.name
                ),
            ));
        }
        for result in [self.body.validate(), self.limits.validate()] {
            match result {
                Ok(()) => {}
                Err(GeometryError::Invalid { field, reason }) => {
                    issues.push(Issue::new(field, reason));
                }
                Err(GeometryError::NonFinite { what }) => {
                    issues.push(Issue::new(what, "is not finite: give finite numbers"));
                }
                Err(e) => issues.push(Issue::new("body", e.to_string())),
            }
        }
        let built = match &self.suspension {
            SuspensionSpec::RockerBogie(rb) => rocker_bogie(&mut issues, rb),
            SuspensionSpec::Rigid(r) => rigid(&mut issues, r),
        };
        let Some((suspension, rocker_bogie, widths)) = built else {
            return Err(issues);
        };
        let names = suspension.wheel_names().to_vec();
        let frames = zero_frames(suspension.as_ref());
        // Wheels inside one another (at zero joint angles).
        for i in 0..frames.len() {
            for j in i + 1..frames.len() {
                let (a, b) = (&frames[i], &frames[j]);
                let d = b.centre_m - a.centre_m;
                let overlap_y = d.y.abs() < 0.5 * (widths[i] + widths[j]);
                let in_plane = (d.x * d.x + d.z * d.z).sqrt();
                if overlap_y && in_plane < a.radius_m + b.radius_m {
                    issues.push(Issue::new(
                        "suspension",
                        format!(
                            "wheels {} and {} overlap: their centres are {:.4} m apart in the \
                             wheel plane, less than the sum of their radii {:.4} m, and {:.4} m \
                             apart across, less than their mean width",
                            names[i],
                            names[j],
                            in_plane,
                            a.radius_m + b.radius_m,
                            d.y.abs()
                        ),
                    ));
                }
            }
        }
        // Steering.
        let (kind, steered, max_angle, max_rate, multiplier) = match &self.steering {
            SteeringSpec::Explicit(s) => (
                SteeringKind::Explicit,
                steered_indices(&mut issues, s, &names),
                s.max_angle_rad,
                s.max_rate_rad_s,
                1.0,
            ),
            SteeringSpec::Ackermann(s) => {
                let idx = steered_indices(&mut issues, s, &names);
                let c = |k: usize| frames[k].centre_m;
                if idx.len() == 2 {
                    let (a, b) = (c(idx[0]), c(idx[1]));
                    if (a.x - b.x).abs() > ACKERMANN_AXLE_TOLERANCE_M
                        || a.y.signum() == b.y.signum()
                        || a.x <= 0.0
                    {
                        issues.push(Issue::new(
                            "steering.steered",
                            "Ackermann steering needs two wheels on one axle ahead of the \
                             reference point, one on each side",
                        ));
                    }
                } else if !idx.is_empty() {
                    issues.push(Issue::new(
                        "steering.steered",
                        "Ackermann steering steers exactly two wheels (one front axle)",
                    ));
                }
                for k in (0..frames.len()).filter(|k| !idx.contains(k)) {
                    if c(k).x.abs() > ACKERMANN_AXLE_TOLERANCE_M {
                        issues.push(Issue::new(
                            "steering",
                            format!(
                                "wheel {} is fixed at x = {:.4} m: under Ackermann steering the \
                                 turning centre lies on the fixed axle, so put the reference \
                                 point (the body origin) on it (x = 0)",
                                names[k],
                                c(k).x
                            ),
                        ));
                    }
                }
                (
                    SteeringKind::Ackermann,
                    idx,
                    s.max_angle_rad,
                    s.max_rate_rad_s,
                    1.0,
                )
            }
            SteeringSpec::Skid(s) => {
                positive(
                    &mut issues,
                    "steering.track_multiplier",
                    s.track_multiplier,
                    "(effective track / track)",
                );
                if !(frames.iter().any(|f| f.centre_m.y > 0.0)
                    && frames.iter().any(|f| f.centre_m.y < 0.0))
                {
                    issues.push(Issue::new(
                        "steering",
                        "skid steering needs wheels on both sides (y > 0 and y < 0)",
                    ));
                }
                (
                    SteeringKind::Skid,
                    Vec::new(),
                    None,
                    None,
                    s.track_multiplier,
                )
            }
        };
        // Drive: which wheels drive (default all); at least one, one per side for skid steering,
        // and no steered wheel without a drive.
        let driven = drive_flags(
            &mut issues,
            &self.suspension,
            &names,
            &steered,
            kind,
            &frames,
        );
        // Layout: derived from the wheel centres at zero joint angles, or given (and checked).
        let derived: Vec<[f64; 2]> = frames
            .iter()
            .map(|f| [f.centre_m.x, multiplier * f.centre_m.y])
            .collect();
        let xy = match &self.layout {
            None => derived.clone(),
            Some(l) => {
                if l.wheel_xy_m.len() != derived.len() {
                    issues.push(Issue::new(
                        "layout.wheel_xy_m",
                        format!(
                            "{} positions given for {} wheels ({})",
                            l.wheel_xy_m.len(),
                            derived.len(),
                            names.join(", ")
                        ),
                    ));
                }
                for (k, (g, d)) in l.wheel_xy_m.iter().zip(&derived).enumerate() {
                    let off = ((g[0] - d[0]).powi(2) + (g[1] - d[1]).powi(2)).sqrt();
                    if off.is_nan() || off > LAYOUT_TOLERANCE_M {
                        issues.push(Issue::new(
                            format!("layout.wheel_xy_m[{k}]"),
                            format!(
                                "{g:?} is {off:.3e} m from wheel {}'s derived position {d:?}: \
                                 it must be within {LAYOUT_TOLERANCE_M} m (or drop [layout])",
                                names[k]
                            ),
                        ));
                    }
                }
                l.wheel_xy_m.clone()
            }
        };
        // Centre of mass over the support polygon of the wheel centres.
        let centres: Vec<[f64; 2]> = frames
            .iter()
            .map(|f| [f.centre_m.x, f.centre_m.y])
            .collect();
        let com = self.body.com_m;
        if com.iter().all(|v| v.is_finite()) && !inside_hull(&centres, [com[0], com[1]]) {
            issues.push(Issue::new(
                "body.com_m",
                format!(
                    "the centre of mass ({}, {}) m lies outside the wheelbase (the wheel \
                     centres' outline seen from above): the vehicle would tip over on flat ground",
                    com[0], com[1]
                ),
            ));
        }
        // Collision boxes above the wheels' lowest point.
        let lowest = frames
            .iter()
            .map(|f| f.centre_m.z - f.radius_m)
            .fold(f64::INFINITY, f64::min);
        for (k, b) in self.body.collision_boxes.iter().enumerate() {
            let bottom = b.centre_m[2] - b.half_extents_m[2];
            if bottom.is_finite() && bottom <= lowest {
                issues.push(Issue::new(
                    format!("body.collision_boxes[{k}].centre_m"),
                    format!(
                        "the box's underside (z = {bottom:.4} m) is not above the wheels' \
                         lowest point (z = {lowest:.4} m): the chassis would rest on flat ground"
                    ),
                ));
            }
        }
        let layout_wheels: Vec<Wheel> = xy
            .iter()
            .enumerate()
            .map(|(k, p)| Wheel {
                x_m: p[0],
                y_m: p[1],
                steered: steered.contains(&k),
                driven: driven[k],
            })
            .collect();
        let layout = match WheelLayout::new(layout_wheels.clone()) {
            Ok(l) => Some(l),
            Err(e) => {
                issues.push(Issue::new("steering", e.to_string()));
                None
            }
        };
        if !issues.is_empty() {
            // The actuation would only repeat them (e.g. a NaN steering limit as a NaN stage).
            return Err(issues);
        }
        let actuation = match (&self.actuators, layout) {
            (_, None) => None,
            (None, Some(layout)) => Some(Actuation::ideal(layout)),
            (Some(a), Some(_)) => {
                let mut steer = Vec::new();
                if let Some(m) = max_angle {
                    steer.push(StageSpec::Saturation {
                        min: Some(-m),
                        max: Some(m),
                    });
                }
                steer.extend(a.steer.stages.iter().cloned());
                if let Some(r) = max_rate {
                    steer.push(StageSpec::RateLimit {
                        max_rate: Some(r),
                        max_accel: None,
                    });
                }
                let spec = ActuationSpec {
                    wheels: layout_wheels,
                    drive: a.drive.clone(),
                    steer: DynamicsSpec { stages: steer },
                    slip: a.slip.clone(),
                };
                match spec.build() {
                    Ok(act) => Some(act),
                    Err(e) => {
                        issues.push(Issue::new("actuators", e.to_string()));
                        None
                    }
                }
            }
        };
        let Some(actuation) = actuation else {
            return Err(issues);
        };
        if !issues.is_empty() {
            return Err(issues);
        }
        let wheels = frames
            .iter()
            .enumerate()
            .map(|(k, f)| WheelInfo {
                name: names[k],
                centre_m: [f.centre_m.x, f.centre_m.y, f.centre_m.z],
                radius_m: f.radius_m,
                width_m: widths[k],
                steered: steered.contains(&k),
                driven: driven[k],
                layout_xy_m: xy[k],
            })
            .collect();
        Ok(VehicleModel {
            file: self.clone(),
            suspension,
            actuation,
            wheels,
            steering: kind,
            rocker_bogie,
        })
    }

    /// Every problem in the description (empty when it builds).
    pub fn check(&self) -> Vec<Issue> {
        self.build().err().unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::inside_hull;

    #[test]
    fn hull_contains_inner_points_only() {
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]];
        assert!(inside_hull(&square, [0.5, 0.5]));
        assert!(inside_hull(&square, [1.0, 0.5]));
        assert!(!inside_hull(&square, [1.01, 0.5]));
        assert!(!inside_hull(&square, [-0.01, 0.99]));
        assert!(!inside_hull(
            &[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]],
            [1.0, 1.0]
        ));
    }
}

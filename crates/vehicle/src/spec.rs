//! The vehicle file's serde types (every table `deny_unknown_fields`).

use roughtraj_actuator::{DynamicsSpec, SlipSpec};
use roughtraj_suspension::hazard::{BodyGeometry, HazardLimits};
use serde::{Deserialize, Serialize};

/// A whole vehicle description, as written in a `.toml` or `.json` file.
///
/// Frames: body x forward, y left, z up, origin at the vehicle's reference point (the point a
/// pose names); lengths in metres, angles in radians (see docs/vehicles.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleFile {
    /// Short name (letters, digits, `_`, `-`), e.g. `rocky7`.
    pub name: String,
    /// One line saying what the vehicle is and where its numbers come from.
    #[serde(default)]
    pub description: String,
    /// The suspension kinematics.
    pub suspension: SuspensionSpec,
    /// Which wheels steer and how.
    pub steering: SteeringSpec,
    /// Actuator dynamics and slip; absent = ideal actuators (no lag, no limits), no slip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actuators: Option<ActuatorsSpec>,
    /// Body-plane wheel positions for the rate kinematics, if not the derived ones.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<LayoutSpec>,
    /// Mass, centre of mass and collision boxes.
    pub body: BodyGeometry,
    /// Hazard limits (all optional).
    #[serde(default)]
    pub limits: HazardLimits,
}

/// The suspension: a rocker-bogie of any geometry or a rigid chassis with N wheels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SuspensionSpec {
    /// A rocker per side, coupled by a differential, carrying one wheel and a bogie with two.
    RockerBogie(Box<RockerBogieSpec>),
    /// Wheels fixed to the body (no joints).
    Rigid(RigidSpec),
}

/// Where the bogie sits on the rocker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BogiePosition {
    /// Behind the rocker pivot (Sojourner, Rocky 7, MER, Curiosity): the rocker carries the front
    /// wheel, the bogie the middle and rear wheels.
    #[default]
    Rear,
    /// In front of the rocker pivot (JPL's Open Source Rover): the rocker carries the rear
    /// wheel, the bogie the front and middle wheels.
    Front,
}

/// The mechanism coupling the two rockers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Differential {
    /// A bar on the body linked to both rockers (Curiosity, OSR).
    #[default]
    Bar,
    /// A gear differential inside the body (Sojourner, Rocky 7, MER).
    Gear,
}

/// A rocker-bogie's geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RockerBogieSpec {
    /// Radius of all six wheels, m.
    pub wheel_radius_m: f64,
    /// Width of the wheels, m (for the overlap check and the plots; default = the radius).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_width_m: Option<f64>,
    /// Where the bogie sits (default `rear`).
    #[serde(default)]
    pub bogie: BogiePosition,
    /// The differential (default `bar`). Both kinds give rocker_left = +ρ, rocker_right = −ρ.
    #[serde(default)]
    pub differential: Differential,
    /// Each rocker angle's [min, max], rad.
    pub rocker_limit_rad: [f64; 2],
    /// Each bogie angle's [min, max] (relative to its rocker), rad.
    pub bogie_limit_rad: [f64; 2],
    /// The left (+y) side.
    pub left: SideSpec,
    /// The right (−y) side; default: the left side mirrored (y → −y).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub right: Option<SideSpec>,
    /// Which of the six wheels drive, in wheel order (lf, lm, lr, rf, rm, rr); default all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub driven: Option<[bool; 6]>,
}

/// One side of a rocker-bogie; each offset is in its parent's frame, every link's rotation the
/// identity at zero joint angle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SideSpec {
    /// Rocker pivot, body frame, m.
    pub rocker_pivot_m: [f64; 3],
    /// The wheel the rocker carries (front for a rear bogie, rear for a front bogie), rocker
    /// frame, m.
    pub rocker_wheel_m: [f64; 3],
    /// Bogie pivot, rocker frame, m.
    pub bogie_pivot_m: [f64; 3],
    /// The bogie's front wheel, bogie frame, m.
    pub bogie_front_wheel_m: [f64; 3],
    /// The bogie's rear wheel, bogie frame, m.
    pub bogie_rear_wheel_m: [f64; 3],
}

/// A rigid chassis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidSpec {
    /// Radius of every wheel that does not give its own, m.
    pub wheel_radius_m: f64,
    /// Width of the wheels, m (default = the radius).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wheel_width_m: Option<f64>,
    /// The wheels (3 to 8), in output order.
    pub wheels: Vec<RigidWheelSpec>,
}

/// One wheel of a rigid chassis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidWheelSpec {
    /// Name (lower-case letters, digits, `_`; at most 16 characters), e.g. `lf`.
    pub name: String,
    /// Wheel centre, body frame, m.
    pub centre_m: [f64; 3],
    /// This wheel's radius, m (default the chassis' `wheel_radius_m`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius_m: Option<f64>,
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

/// How the vehicle steers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SteeringSpec {
    /// Each steered wheel has its own steering actuator, pointed along its contact velocity
    /// (Rocky 7, Mars rovers, OSR): δᵢ = atan2(ω·xᵢ, v − ω·yᵢ).
    Explicit(SteeredWheels),
    /// Two front wheels on an Ackermann linkage about a turning centre on the fixed axle, which
    /// must pass through the reference point (x = 0): δ = atan(L / (R ∓ w)), R = v/ω.
    Ackermann(SteeredWheels),
    /// No steered wheels: the yaw rate comes from the difference of the two sides' wheel speeds
    /// over an effective track, ω = (v_right − v_left) / (multiplier · track).
    Skid(SkidSpec),
}

/// The steered wheels and their limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteeredWheels {
    /// Names of the steered wheels (see the suspension's wheel names).
    pub steered: Vec<String>,
    /// Largest |steering angle|, rad (enforced when `[actuators]` models the dynamics).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_angle_rad: Option<f64>,
    /// Largest steering rate, rad/s (enforced when `[actuators]` models the dynamics).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_rate_rad_s: Option<f64>,
}

/// Skid steering's effective track.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkidSpec {
    /// Effective track over geometric track (≥ 1 on real ground; ROS diff_drive_controller's
    /// `wheel_separation_multiplier`). Default 1.
    #[serde(default = "one")]
    pub track_multiplier: f64,
}

fn one() -> f64 {
    1.0
}

/// Actuator dynamics (pipelines of stages, command end first) and slip.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActuatorsSpec {
    /// Every wheel's drive-speed pipeline, e.g. `[{ kind = "lag", tau_s = 0.1 }]`.
    #[serde(default)]
    pub drive: DynamicsSpec,
    /// Every steered wheel's steering-angle pipeline (the steering limits are added around it).
    #[serde(default)]
    pub steer: DynamicsSpec,
    /// Slip model (default none).
    #[serde(default)]
    pub slip: SlipSpec,
}

/// Body-plane wheel positions the rate kinematics uses instead of the derived ones.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LayoutSpec {
    /// (x, y) of each wheel, m, in wheel order; each within 1 mm of the derived position.
    pub wheel_xy_m: Vec<[f64; 2]>,
}

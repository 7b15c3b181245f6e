//! roughtraj-suspension: where a wheeled rover sits on a known terrain — altitude, attitude and
//! suspension joint angles — for a given planar pose (x, y, yaw). Embeddable alone: it needs only
//! `roughtraj-terrain`.
//!
//! # The model
//! Frames: world x, y horizontal, z up; body x forward, y left, z up, origin at the vehicle's
//! reference point. The body-to-world rotation is `R = Rz(ψ)·Ry(θ)·Rx(φ)` (yaw ψ, pitch θ with
//! + = nose down, roll φ with + = left side up). Wheel `i`'s centre in the world is
//!
//! ```text
//! c_i = (x, y, z) + R(ψ, θ, φ) · b_i(q)
//! ```
//!
//! where `b_i(q)` is its body-frame centre as a function of the suspension coordinates `q` (for
//! a rocker-bogie with a differential: rocker ρ — left +ρ, right −ρ — and the bogies β_l, β_r).
//! With the pose (x, y, ψ) held, [`Settler::settle`] solves for the unknowns `u = (z, φ, θ, q)`
//! such that every wheel touches the terrain `z = h(x, y)`: one contact residual per wheel,
//!
//! * [`ContactModel::Vertical`]: `e_i = c_i,z − r − h(c_i,x, c_i,y)` (contact a radius straight
//!   below the centre);
//! * [`ContactModel::Disc`]: `e_i = min_a [p_i,z(a) − h(p_i,x(a), p_i,y(a))]` over the rim
//!   `p_i(a) = c_i + r·R·W_i·(sin a, 0, −cos a)` in the wheel plane (`W_i`: wheel frame, steering
//!   included). At the minimum the rim is tangent to the local terrain plane.
//!
//! Newton's method drives `e(u) = 0` with the analytic Jacobian
//! `∂e_i/∂u_j = N_i · ∂p_i/∂u_j`, `N_i = (−h_x, −h_y, 1)` at the contact point (by the envelope
//! theorem the rim angle's variation drops out). Rocky 7 has 6 unknowns and 6 residuals.
//!
//! # Joint limits and lifted wheels: the active set
//! A joint stops at its limit and a wheel lifts; a rigid chassis with more than 3 wheels rests
//! on 3 of them on uneven ground. The settle holds an *active set* of as many equations as
//! unknowns — the touching wheels' contacts (`e_i = 0`) and the joints locked at a limit
//! (`j_k = bound`, a linear equation on the coordinates that eliminates one of them, so the
//! joint sits exactly at its bound) — and requires every other wheel's gap `e_i ≥ 0` and every
//! other joint within its limits. Newton solves the set's reduced square system; the most
//! violated inequality then enters the set, and the equation that leaves is chosen by a
//! dual-simplex ratio test on the linearisation (`Gᵀy = g_entering`, `Gᵀλ = ∂z_P/∂u`: among the
//! equations with `y_c > 0`, whose release lets the entering inequality be met with their own
//! margin opening, the one minimising `max(λ_c, 0)/y_c`, `λ` the reactions of a unit weight at
//! the load point P — [`Settler::set_load_point_m`], by default the centroid of the wheel
//! centres; the centre of mass when known). The loop stops when every gap is ≥ 0 and every joint within its limits
//! (at most [`MAX_ACTIVE_SET_CHANGES`] changes; [`SettleError::ActiveSetNotSettled`] otherwise).
//! Each set is solved exactly, not penalised. The weight only chooses between feasible sets (a
//! four-wheeler on a twisted surface rocks on its high diagonal: it takes the side whose support
//! triangle holds the load point); whether the centre of mass is over the support is for the
//! hazard measures. [`Configuration::wheel_in_contact`], [`Configuration::wheel_gap_m`]
//! (clearance ≥ 0) and [`Configuration::joint_at_limit`] report the set, a warm start re-solves
//! the seed's set (no search along a path), and [`Settler::sensitivity`] differentiates the
//! set's system (a locked joint's derivative is zero; a lifted wheel's equation drops out).
//! Where no joint reaches a limit and there are as many wheels as unknowns the set is every
//! wheel and the settle is the plain Newton solve, bit for bit.
//!
//! # Precision
//! The default tolerance is 1e-9 m on every contact residual ([`SettleOptions::tolerance_m`]).
//! Newton converges quadratically, so that costs one more Jacobian solve than a 1 µm tolerance
//! and, since the contacts then move by less than [`SettleOptions::contact_tolerance_m`] from the
//! terrain's last sample under each wheel, no more terrain samples: the last evaluation
//! measures each clearance on the last sampled tangent plane (off by at most `κ·(1 µm)²/2` on a
//! surface of curvature κ).
//!
//! # Sensitivities
//! [`Settler::sensitivity`] differentiates a settled configuration with respect to its pose
//! (x, y, yaw) and each wheel's steering angle by the implicit function theorem on the converged
//! contact system: `du/dpose = −(∂e/∂u)⁻¹ ∂e/∂pose`, with `∂e/∂u` the settle's Jacobian and
//! `∂e_i/∂pose = N_i·∂p_i/∂pose` from the same rigid-motion kinematics (`∂p/∂x = e_x`,
//! `∂p/∂y = e_y`, `∂p/∂yaw = e_z × (p − o)`; steering turns the rim about the wheel frame's z
//! axis through the centre). No allocation; verified against central differences of settles.
//!
//! # Example
//! ```
//! use roughtraj_suspension::{ContactModel, PlanarPose, RockerBogie, SettleOptions, Settler};
//! use roughtraj_terrain::Plane;
//!
//! let mut settler = Settler::new(RockerBogie::rocky7(), ContactModel::Disc, SettleOptions::default()).unwrap();
//! let ground = Plane { height: 0.0, slope_x: 0.1, slope_y: 0.0 }; // 10 % uphill along +x
//! let pose = PlanarPose { x: 1.0, y: 2.0, yaw: 0.0 };
//! let first = settler.settle_cold(&ground, pose).unwrap();
//! assert!(first.max_residual <= 1e-9);
//! assert!((first.pitch + 0.1_f64.atan()).abs() < 1e-3); // nose up on the slope
//! // Warm start from the previous configuration, a little further along.
//! let next = settler.settle_from(&ground, PlanarPose { x: 1.01, ..pose }, &first).unwrap();
//! assert_eq!(next.joints().len(), 4); // rocker_left, rocker_right, bogie_left, bogie_right
//! assert!(next.iterations <= 3);
//! // On a plane every wheel touches and no joint is at a stop.
//! assert_eq!(next.wheels_in_contact(), 6);
//! assert!((0..6).all(|i| next.wheel_in_contact(i) && next.wheel_gap_m(i) == 0.0));
//! assert!((0..4).all(|k| !next.joint_at_limit(k)));
//! // How the configuration moves with the pose: on this plane, climbing 1 m along +x raises
//! // the rover 0.1 m, and turning it changes roll and pitch but not the altitude's slope.
//! let d = settler.sensitivity(&ground, &next, &[]).unwrap();
//! assert!((d.x.z - 0.1).abs() < 1e-9 && d.y.z.abs() < 1e-9);
//! assert!(d.x.pitch.abs() < 1e-9 && d.yaw.roll.abs() > 0.01);
//! assert_eq!(d.x.joints().len(), 4);
//! // A path of poses, each warm-started from the previous success when close.
//! let poses = (0..5).map(|k| PlanarPose { x: 1.0 + 0.025 * f64::from(k), ..pose });
//! let path: Vec<_> = settler.settle_path(&ground, poses, &[]).collect();
//! assert!(path.iter().all(|c| c.as_ref().is_ok_and(|c| c.max_residual <= 1e-9)));
//! ```

mod active_set;
mod contact;
mod error;
pub mod hazard;
mod rigid;
mod rocker_bogie;
mod settle;
mod square;
mod suspension;

pub use contact::ContactModel;
pub use error::{GeometryError, SettleError, StopReason};
pub use rigid::RigidChassis;
pub use rocker_bogie::{RockerBogie, RockerBogieGeometry, RockerBogieSide};
pub use settle::{
    Evaluation, MAX_ACTIVE_SET_CHANGES, MAX_UNKNOWNS, Sensitivity, SettleOptions, Settler,
    StateDerivative, SuspensionState,
};
pub use settle::{PATH_WARM_START_DISTANCE_M, PATH_WARM_START_YAW_RAD};
pub use suspension::{JointLimit, Suspension, WheelFrame};

use nalgebra::Vector3;

/// Most wheels a suspension may have (fixed capacity: [`Configuration`] is `Copy`, no heap).
pub const MAX_WHEELS: usize = 8;
/// Most joints (and independent coordinates) a suspension may have.
pub const MAX_JOINTS: usize = 8;

/// The vehicle's planar pose: the reference point's horizontal position and the heading.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct PlanarPose {
    /// World x of the reference point, m.
    pub x: f64,
    /// World y of the reference point, m.
    pub y: f64,
    /// Yaw (heading), rad, counter-clockwise from world +x.
    pub yaw: f64,
}

/// One wheel's contact with the terrain (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelContact {
    /// Contact point, world frame, m.
    pub point: Vector3<f64>,
    /// Upward unit terrain normal at the contact point.
    pub normal: Vector3<f64>,
    /// Contact residual (vertical clearance of the wheel's lowest point above the terrain), m;
    /// negative when the wheel is below the ground.
    pub residual: f64,
}

impl WheelContact {
    /// No contact computed yet (zero point, upward normal, zero residual).
    pub const NONE: WheelContact = WheelContact {
        point: Vector3::new(0.0, 0.0, 0.0),
        normal: Vector3::new(0.0, 0.0, 1.0),
        residual: 0.0,
    };
}

/// A settled configuration: the vehicle's altitude, attitude and joint angles at a pose, with
/// every wheel's contact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Configuration {
    /// Altitude of the reference point, world frame, m.
    pub z: f64,
    /// Roll, rad (+ = left side up), wrapped to (−π, π].
    pub roll: f64,
    /// Pitch, rad (+ = nose down), wrapped to (−π, π].
    pub pitch: f64,
    /// Newton iterations taken.
    pub iterations: usize,
    /// Largest |contact residual|, m.
    pub max_residual: f64,
    pose: PlanarPose,
    joints: [f64; MAX_JOINTS],
    joint_count: usize,
    contacts: [WheelContact; MAX_WHEELS],
    contact_angles: [f64; MAX_WHEELS],
    /// What a settle seeded with this configuration starts from besides the state itself.
    warm: settle::WarmStart,
    wheel_count: usize,
    contact_model: Option<ContactModel>,
    /// The settle's active set (which wheels touched, which joints were locked); `None` for a
    /// hand-made seed. A warm start re-solves it.
    active: Option<active_set::ActiveSet>,
    /// The settle's tolerance, m: a lifted wheel whose gap is within it also counts as touching.
    touch_tolerance_m: f64,
    /// Bit `k`: joint `k` is at (or, with limits unchecked, beyond) one of its limits.
    joints_at_limit: u16,
}

/// A placeholder to settle into ([`Settler::settle_into`]): `from_state(0, 0, 0, &[])` — level,
/// at z = 0, no joints, no contacts, an infinite residual.
impl Default for Configuration {
    fn default() -> Self {
        Self {
            z: 0.0,
            roll: 0.0,
            pitch: 0.0,
            iterations: 0,
            max_residual: f64::INFINITY,
            pose: PlanarPose {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
            },
            joints: [0.0; MAX_JOINTS],
            joint_count: 0,
            contacts: [WheelContact::NONE; MAX_WHEELS],
            contact_angles: [0.0; MAX_WHEELS],
            warm: settle::WarmStart::NONE,
            wheel_count: 0,
            contact_model: None,
            active: None,
            touch_tolerance_m: 0.0,
            joints_at_limit: 0,
        }
    }
}

impl Configuration {
    /// A configuration to seed [`Settler::settle`] with, from an altitude (m), an attitude
    /// (rad) and joint angles (rad, in [`Suspension::joint_names`] order). It has no contacts
    /// and an infinite residual.
    ///
    /// # Errors
    /// [`SettleError::InvalidSuspension`] if more than [`MAX_JOINTS`] joints are given,
    /// [`SettleError::NonFinite`] for a non-finite number.
    pub fn from_state(z: f64, roll: f64, pitch: f64, joints: &[f64]) -> Result<Self, SettleError> {
        if joints.len() > MAX_JOINTS {
            return Err(SettleError::InvalidSuspension {
                reason: "more than MAX_JOINTS joint angles given",
            });
        }
        for (what, value) in [("z", z), ("roll", roll), ("pitch", pitch)]
            .into_iter()
            .chain(joints.iter().map(|j| ("joint angle", *j)))
        {
            if !value.is_finite() {
                return Err(SettleError::NonFinite { what, value });
            }
        }
        let mut j = [0.0; MAX_JOINTS];
        for (d, s) in j.iter_mut().zip(joints) {
            *d = *s;
        }
        Ok(Self {
            z,
            roll,
            pitch,
            joints: j,
            joint_count: joints.len(),
            ..Self::default()
        })
    }

    /// Joint angles, rad, in [`Suspension::joint_names`] order (Rocky 7: rocker_left,
    /// rocker_right, bogie_left, bogie_right).
    pub fn joints(&self) -> &[f64] {
        &self.joints[..self.joint_count]
    }

    /// Each wheel's contact, in [`Suspension::wheel_names`] order.
    pub fn contacts(&self) -> &[WheelContact] {
        &self.contacts[..self.wheel_count]
    }

    /// The pose this configuration was settled at.
    pub fn pose(&self) -> PlanarPose {
        self.pose
    }

    /// Rim angle of each wheel's contact point (disc model), rad: 0 is the wheel frame's
    /// lowest point, positive is forward. Zero for the vertical model.
    pub fn contact_angles(&self) -> &[f64] {
        &self.contact_angles[..self.wheel_count]
    }

    /// The contact model the configuration was settled with (`None` for a hand-made seed).
    pub fn contact_model(&self) -> Option<ContactModel> {
        self.contact_model
    }

    /// Whether wheel `i` ([`Suspension::wheel_names`] order) touches the terrain: the settle
    /// held it on the ground (its residual within the tolerance), or it was free and its gap is
    /// within the tolerance anyway. False for a lifted wheel, an index out of range and a
    /// hand-made configuration.
    pub fn wheel_in_contact(&self, i: usize) -> bool {
        i < self.wheel_count
            && (self.active.is_some_and(|s| s.touches(i))
                || self
                    .contacts
                    .get(i)
                    .is_some_and(|c| c.residual <= self.touch_tolerance_m))
    }

    /// Wheel `i`'s gap, m: the vertical clearance of its lowest point (the contact point) above
    /// the terrain, ≥ 0 — the clearance of a lifted wheel, 0 for a touching one (whose residual,
    /// within the tolerance, is in [`contacts`](Self::contacts)). NaN for an index out of range
    /// or a hand-made configuration.
    pub fn wheel_gap_m(&self, i: usize) -> f64 {
        match self.contacts().get(i) {
            Some(_) if self.wheel_in_contact(i) => 0.0,
            Some(c) => c.residual.max(0.0),
            None => f64::NAN,
        }
    }

    /// Whether joint `k` ([`Suspension::joint_names`] order) is at one of its limits: locked
    /// there by the settle (a wheel lifted instead), or coupled to a locked joint and so at its
    /// own bound (Rocky 7's rocker_right when rocker_left is locked). False for an index out of
    /// range and a hand-made configuration.
    pub fn joint_at_limit(&self, k: usize) -> bool {
        k < self.joint_count && k < 16 && self.joints_at_limit & (1 << k) != 0
    }

    /// Number of wheels touching the terrain ([`wheel_in_contact`](Self::wheel_in_contact)).
    pub fn wheels_in_contact(&self) -> usize {
        (0..self.wheel_count)
            .filter(|&i| self.wheel_in_contact(i))
            .count()
    }

    /// How this configuration's roll and pitch move with its pose, when the settle kept it:
    /// `[[∂roll/∂x, ∂roll/∂y, ∂roll/∂yaw], [∂pitch/∂x, ∂pitch/∂y, ∂pitch/∂yaw]]` (per m, m,
    /// rad), the implicit function theorem on the converged contact system (the warm start's
    /// first-order rates, see [`Settler::settle`]). `None` for a hand-made configuration, one
    /// settled with a lifted wheel or a locked joint, or a cold settle that took no Newton step.
    /// To about 1e-5 relative (the factors are those of the settle's last step); use
    /// [`Settler::sensitivity`] for the exact derivatives, steering included.
    pub fn attitude_rates(&self) -> Option<[[f64; 3]; 2]> {
        self.warm.pose_rates.map(|r| [r[1], r[2]])
    }

    /// Body-to-world rotation `Rz(yaw)·Ry(pitch)·Rx(roll)`.
    pub fn rotation(&self) -> nalgebra::Matrix3<f64> {
        suspension::rot_z(self.pose.yaw)
            * suspension::rot_y(self.pitch)
            * suspension::rot_x(self.roll)
    }
}

//! The [`Suspension`] trait: a vehicle's joints, wheels and their analytic derivatives.

use nalgebra::{Matrix3, Vector3};
use roughtraj_fastmath::sin_cos;

use crate::{MAX_JOINTS, MAX_WHEELS};

/// Range a joint angle may take, radians (inclusive at both ends).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JointLimit {
    /// Smallest allowed angle, rad.
    pub min_rad: f64,
    /// Largest allowed angle, rad.
    pub max_rad: f64,
}

impl JointLimit {
    /// A symmetric limit `[-half_range_rad, +half_range_rad]`.
    pub const fn symmetric(half_range_rad: f64) -> Self {
        Self {
            min_rad: -half_range_rad,
            max_rad: half_range_rad,
        }
    }

    /// Whether `angle_rad` lies within the limit (NaN never does).
    pub fn contains(&self, angle_rad: f64) -> bool {
        angle_rad >= self.min_rad && angle_rad <= self.max_rad
    }
}

/// One wheel's frame in the body frame at a given set of suspension coordinates, with its
/// analytic derivatives with respect to those coordinates.
///
/// The wheel frame has its origin at the wheel centre; its x axis points along the rolling
/// direction, its y axis along the axle (to the vehicle's left for an unsteered wheel) and its z
/// axis up in the wheel plane. The rim is the circle of radius [`radius_m`](Self::radius_m) in the
/// wheel frame's x-z plane.
///
/// Derivatives: for any point rigidly attached to the wheel frame at body-frame position `s`,
/// `∂s/∂q_k = d_centre[k] + d_rotation[k] × (s − centre_m)` (see [`point_derivative`](Self::point_derivative)).
/// `d_rotation[k]` is the body-frame angular displacement of the wheel frame per unit of
/// coordinate `k`: `∂rotation/∂q_k = [d_rotation[k]]× · rotation`. Entries at `k ≥`
/// [`Suspension::coordinate_count`] are not used (the settler's frames start as
/// [`WheelFrame::ZERO`] and are reused between calls, so they stay zero there).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelFrame {
    /// Wheel centre, body frame, metres.
    pub centre_m: Vector3<f64>,
    /// Rotation taking wheel-frame vectors to the body frame (its column 1 is the axle).
    pub rotation: Matrix3<f64>,
    /// Wheel radius, metres.
    pub radius_m: f64,
    /// ∂centre/∂q_k, body frame, metres per coordinate unit (rad for revolute joints).
    pub d_centre: [Vector3<f64>; MAX_JOINTS],
    /// Angular displacement of the wheel frame per unit of coordinate `k`, body frame.
    pub d_rotation: [Vector3<f64>; MAX_JOINTS],
}

impl WheelFrame {
    /// A wheel of radius zero at the body origin, not depending on any coordinate.
    pub const ZERO: WheelFrame = WheelFrame {
        centre_m: Vector3::new(0.0, 0.0, 0.0),
        rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        radius_m: 0.0,
        d_centre: [Vector3::new(0.0, 0.0, 0.0); MAX_JOINTS],
        d_rotation: [Vector3::new(0.0, 0.0, 0.0); MAX_JOINTS],
    };

    /// The axle direction (unit vector, body frame).
    pub fn axle(&self) -> Vector3<f64> {
        self.rotation.column(1).into_owned()
    }

    /// The rim point at rim angle `angle_rad`, body frame, metres. Angle 0 is the wheel
    /// frame's lowest point (−z); positive angles move the point forward (+x of the wheel frame):
    /// `centre + radius · rotation · (sin a, 0, −cos a)`.
    pub fn rim_point(&self, angle_rad: f64) -> Vector3<f64> {
        let (s, c) = angle_rad.sin_cos();
        self.centre_m + self.rotation * Vector3::new(s, 0.0, -c) * self.radius_m
    }

    /// ∂s/∂q_k for a point rigidly attached to the wheel frame at body-frame position `point_m`,
    /// body frame, metres per coordinate unit. Zero for `k ≥ MAX_JOINTS`.
    pub fn point_derivative(&self, point_m: &Vector3<f64>, k: usize) -> Vector3<f64> {
        match (self.d_centre.get(k), self.d_rotation.get(k)) {
            (Some(dc), Some(dw)) => dc + dw.cross(&(point_m - self.centre_m)),
            _ => Vector3::zeros(),
        }
    }
}

/// A vehicle's suspension: its joints, its wheels as functions of its independent coordinates,
/// joint limits, and the analytic derivatives of the wheel frames.
///
/// The solver works on *coordinates* `q` — the suspension's independent degrees of freedom (for
/// a rocker-bogie with a differential: the rocker angle ρ and the two bogie angles) — and reports
/// *joint angles* (for a rocker-bogie: rocker_left = +ρ, rocker_right = −ρ, bogie_left,
/// bogie_right). [`joints_from_coordinates`](Self::joints_from_coordinates) and
/// [`coordinates_from_joints`](Self::coordinates_from_joints) map between the two.
///
/// Fixed-capacity arrays ([`MAX_JOINTS`], [`MAX_WHEELS`]) keep every call allocation-free;
/// entries beyond [`coordinate_count`](Self::coordinate_count), the joint count or
/// [`wheel_count`](Self::wheel_count) are ignored on input and left as they are (or zero) on output.
///
/// The trait is object safe; `&S`, `Box<S>` and `Arc<S>` (also of `dyn Suspension`) implement it.
pub trait Suspension: Send + Sync + std::fmt::Debug {
    /// Names of the reported joint angles, in the order of [`crate::Configuration::joints`].
    fn joint_names(&self) -> &[&'static str];

    /// Names of the wheels, in the order of [`crate::Configuration::contacts`] and of the
    /// steering angles passed to [`crate::Settler::settle`].
    fn wheel_names(&self) -> &[&'static str];

    /// Number of wheels (≤ [`MAX_WHEELS`]).
    fn wheel_count(&self) -> usize;

    /// Number of independent suspension coordinates (≤ [`MAX_JOINTS`]). The solver's unknowns
    /// are z, roll, pitch and these coordinates, so `3 + coordinate_count() ≤ wheel_count()`.
    fn coordinate_count(&self) -> usize;

    /// Limits of the reported joint angles, in [`joint_names`](Self::joint_names) order.
    fn joint_limits(&self) -> &[JointLimit];

    /// Reported joint angles (rad) from the coordinates.
    fn joints_from_coordinates(&self, coordinates: &[f64; MAX_JOINTS]) -> [f64; MAX_JOINTS];

    /// Coordinates from reported joint angles (rad); the inverse of
    /// [`joints_from_coordinates`](Self::joints_from_coordinates) on joint sets that satisfy the
    /// suspension's couplings (others are projected onto them, e.g. ρ = (left − right)/2).
    fn coordinates_from_joints(&self, joints: &[f64; MAX_JOINTS]) -> [f64; MAX_JOINTS];

    /// Rates of the reported joint angles for the coordinate rates `coordinate_rates` (the
    /// Jacobian of [`joints_from_coordinates`](Self::joints_from_coordinates) applied to them).
    /// The default assumes that map is affine (true of both suspensions here) and takes the
    /// difference of two calls; override it for a non-linear map.
    fn joint_rates(&self, coordinate_rates: &[f64; MAX_JOINTS]) -> [f64; MAX_JOINTS] {
        let mut rates = self.joints_from_coordinates(coordinate_rates);
        let offset = self.joints_from_coordinates(&[0.0; MAX_JOINTS]);
        for (r, o) in rates.iter_mut().zip(offset) {
            *r -= o;
        }
        rates
    }

    /// Every wheel's frame (body frame) and its derivatives at `coordinates`, with wheel `i`
    /// steered by `steering_rad[i]` about its steering axis (zero for fixed wheels). The
    /// steering axis is the wheel frame's own z axis through the wheel centre (steering turns
    /// the wheel frame about it and does not move the centre): [`crate::Settler::sensitivity`]
    /// relies on that for its steering derivatives.
    fn wheel_frames(
        &self,
        coordinates: &[f64; MAX_JOINTS],
        steering_rad: &[f64; MAX_WHEELS],
        frames: &mut [WheelFrame; MAX_WHEELS],
    );
}

/// Forwards [`Suspension`] through a pointer type.
macro_rules! forward_suspension {
    ($($ptr:ty),*) => {$(
        impl<S: Suspension + ?Sized> Suspension for $ptr {
            fn joint_names(&self) -> &[&'static str] {
                (**self).joint_names()
            }
            fn wheel_names(&self) -> &[&'static str] {
                (**self).wheel_names()
            }
            fn wheel_count(&self) -> usize {
                (**self).wheel_count()
            }
            fn coordinate_count(&self) -> usize {
                (**self).coordinate_count()
            }
            fn joint_limits(&self) -> &[JointLimit] {
                (**self).joint_limits()
            }
            fn joints_from_coordinates(&self, coordinates: &[f64; MAX_JOINTS]) -> [f64; MAX_JOINTS] {
                (**self).joints_from_coordinates(coordinates)
            }
            fn coordinates_from_joints(&self, joints: &[f64; MAX_JOINTS]) -> [f64; MAX_JOINTS] {
                (**self).coordinates_from_joints(joints)
            }
            fn joint_rates(&self, coordinate_rates: &[f64; MAX_JOINTS]) -> [f64; MAX_JOINTS] {
                (**self).joint_rates(coordinate_rates)
            }
            fn wheel_frames(
                &self,
                coordinates: &[f64; MAX_JOINTS],
                steering_rad: &[f64; MAX_WHEELS],
                frames: &mut [WheelFrame; MAX_WHEELS],
            ) {
                (**self).wheel_frames(coordinates, steering_rad, frames)
            }
        }
    )*};
}

forward_suspension!(&S, Box<S>, std::sync::Arc<S>);

/// Rotation about x by `a` rad (right-handed).
pub(crate) fn rot_x(a: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(a);
    Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about y by `a` rad (right-handed; positive puts +x down).
pub(crate) fn rot_y(a: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(a);
    rot_y_sin_cos(s, c)
}

/// [`rot_y`] from `(sin a, cos a)`.
pub(crate) fn rot_y_sin_cos(s: f64, c: f64) -> Matrix3<f64> {
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// Rotation about z by `a` rad (right-handed).
pub(crate) fn rot_z(a: f64) -> Matrix3<f64> {
    let (s, c) = sin_cos(a);
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

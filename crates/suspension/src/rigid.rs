//! A rigid chassis: N wheels fixed to the body, no joints.

use nalgebra::Vector3;

use crate::error::GeometryError;
use crate::suspension::{JointLimit, Suspension, WheelFrame, rot_z};
use crate::{MAX_JOINTS, MAX_WHEELS};

/// A rigid chassis with 3 to [`MAX_WHEELS`] wheels fixed to the body (no suspension joints).
///
/// The unknowns are z, roll and pitch only: three wheels determine them exactly. With more
/// wheels the chassis rests on three of them and the others hang (a four-wheeled chassis on a
/// twisted surface cannot touch with all four): the settle's active set finds the three whose
/// plane leaves every other wheel on or above the terrain (see [`crate::Settler::settle`]) and
/// [`crate::Configuration::wheel_in_contact`] reports them. Each wheel's axle is the body's y axis, turned by its steering
/// angle about the body's z axis through the wheel centre.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidChassis {
    names: [&'static str; MAX_WHEELS],
    centres_m: [Vector3<f64>; MAX_WHEELS],
    radii_m: [f64; MAX_WHEELS],
    count: usize,
}

impl RigidChassis {
    /// A chassis with the given wheels: `(name, centre in the body frame (m), radius (m))`.
    ///
    /// # Errors
    /// [`GeometryError`] if there are fewer than 3 or more than [`MAX_WHEELS`] wheels, a centre
    /// is not finite, a radius is not positive, or all wheel centres lie on one line seen from
    /// above (roll or pitch would be undetermined).
    pub fn new(wheels: &[(&'static str, Vector3<f64>, f64)]) -> Result<Self, GeometryError> {
        if wheels.len() < 3 || wheels.len() > MAX_WHEELS {
            return Err(GeometryError::WheelCount {
                count: wheels.len(),
                min: 3,
                max: MAX_WHEELS,
            });
        }
        let mut names = [""; MAX_WHEELS];
        let mut centres_m = [Vector3::zeros(); MAX_WHEELS];
        let mut radii_m = [0.0; MAX_WHEELS];
        for (i, &(name, centre, radius)) in wheels.iter().enumerate() {
            if !centre.iter().all(|v| v.is_finite()) {
                return Err(GeometryError::NonFinite {
                    what: "rigid chassis wheel centre",
                });
            }
            if !(radius.is_finite() && radius > 0.0) {
                return Err(GeometryError::BadRadius {
                    wheel: name,
                    radius_m: radius,
                });
            }
            if let (Some(n), Some(c), Some(r)) =
                (names.get_mut(i), centres_m.get_mut(i), radii_m.get_mut(i))
            {
                *n = name;
                *c = centre;
                *r = radius;
            }
        }
        // Twice the largest triangle area spanned by three wheel centres (top view).
        let mut largest = 0.0_f64;
        let mut span = 0.0_f64;
        for a in wheels {
            for b in wheels {
                span = span.max((b.1 - a.1).xy().norm());
                for c in wheels {
                    let (u, v) = ((b.1 - a.1).xy(), (c.1 - a.1).xy());
                    largest = largest.max((u.x * v.y - u.y * v.x).abs());
                }
            }
        }
        if largest <= 1e-9 * span.max(1e-3).powi(2) {
            return Err(GeometryError::Collinear);
        }
        Ok(Self {
            names,
            centres_m,
            radii_m,
            count: wheels.len(),
        })
    }

    /// A rectangular four-wheeled chassis: wheels `lf, lr, rf, rr` at (±wheelbase/2,
    /// ±track/2, axle_z) in the body frame, all of radius `radius_m`.
    ///
    /// # Errors
    /// As [`RigidChassis::new`] (e.g. a zero track or wheelbase makes the wheels collinear).
    pub fn four_wheeled(
        wheelbase_m: f64,
        track_m: f64,
        axle_z_m: f64,
        radius_m: f64,
    ) -> Result<Self, GeometryError> {
        let (hx, hy) = (0.5 * wheelbase_m, 0.5 * track_m);
        Self::new(&[
            ("lf", Vector3::new(hx, hy, axle_z_m), radius_m),
            ("lr", Vector3::new(-hx, hy, axle_z_m), radius_m),
            ("rf", Vector3::new(hx, -hy, axle_z_m), radius_m),
            ("rr", Vector3::new(-hx, -hy, axle_z_m), radius_m),
        ])
    }
}

impl Suspension for RigidChassis {
    fn joint_names(&self) -> &[&'static str] {
        &[]
    }
    fn wheel_names(&self) -> &[&'static str] {
        &self.names[..self.count]
    }
    fn wheel_count(&self) -> usize {
        self.count
    }
    fn coordinate_count(&self) -> usize {
        0
    }
    fn joint_limits(&self) -> &[JointLimit] {
        &[]
    }
    fn joints_from_coordinates(&self, _coordinates: &[f64; MAX_JOINTS]) -> [f64; MAX_JOINTS] {
        [0.0; MAX_JOINTS]
    }
    fn coordinates_from_joints(&self, _joints: &[f64; MAX_JOINTS]) -> [f64; MAX_JOINTS] {
        [0.0; MAX_JOINTS]
    }
    fn wheel_frames(
        &self,
        _coordinates: &[f64; MAX_JOINTS],
        steering_rad: &[f64; MAX_WHEELS],
        frames: &mut [WheelFrame; MAX_WHEELS],
    ) {
        for (((frame, centre), radius), steer) in frames
            .iter_mut()
            .zip(&self.centres_m)
            .zip(&self.radii_m)
            .zip(steering_rad)
            .take(self.count)
        {
            frame.centre_m = *centre;
            frame.rotation = rot_z(*steer);
            frame.radius_m = *radius;
            // No coordinates: every derivative entry is ignored (left as it is).
        }
    }
}

//! A rocker-bogie whose bogie is in front of the rocker pivot (JPL's Open Source Rover).
//!
//! [`RockerBogie`] names its wheels after the usual layout (the rocker carries the front wheel,
//! the bogie the middle and rear ones). The same kinematics describe a front bogie — the
//! rocker's wheel then lies behind the pivot and the bogie's two wheels ahead of it — only the
//! wheel order differs. This wrapper reorders the wheels so that they are reported front to
//! back (`lf, lm, lr, rf, rm, rr`) whatever the bogie's position.

use roughtraj_suspension::{
    JointLimit, MAX_JOINTS, MAX_WHEELS, RockerBogie, Suspension, WheelFrame,
};

/// Wheel names, front to back on each side.
const WHEELS: [&str; 6] = ["lf", "lm", "lr", "rf", "rm", "rr"];

/// For output wheel `i`, the index of the inner [`RockerBogie`] wheel (its order: rocker wheel,
/// bogie front wheel, bogie rear wheel, per side). With a front bogie the rocker wheel is the
/// rear one.
const INNER_OF: [usize; 6] = [1, 2, 0, 4, 5, 3];

/// A [`RockerBogie`] with its bogie in front of the rocker pivot; wheels reported front to back.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontBogie {
    inner: RockerBogie,
}

impl FrontBogie {
    /// Wraps `inner`, whose "front wheel" is the rocker's (rear) wheel and whose "middle" and
    /// "rear" wheels are the bogie's front and rear wheels.
    pub fn new(inner: RockerBogie) -> Self {
        Self { inner }
    }

    /// The rocker-bogie in its own wheel order.
    pub fn inner(&self) -> &RockerBogie {
        &self.inner
    }
}

impl Suspension for FrontBogie {
    fn joint_names(&self) -> &[&'static str] {
        self.inner.joint_names()
    }
    fn wheel_names(&self) -> &[&'static str] {
        &WHEELS
    }
    fn wheel_count(&self) -> usize {
        WHEELS.len()
    }
    fn coordinate_count(&self) -> usize {
        self.inner.coordinate_count()
    }
    fn joint_limits(&self) -> &[JointLimit] {
        self.inner.joint_limits()
    }
    fn joints_from_coordinates(&self, coordinates: &[f64; MAX_JOINTS]) -> [f64; MAX_JOINTS] {
        self.inner.joints_from_coordinates(coordinates)
    }
    fn coordinates_from_joints(&self, joints: &[f64; MAX_JOINTS]) -> [f64; MAX_JOINTS] {
        self.inner.coordinates_from_joints(joints)
    }
    fn joint_rates(&self, coordinate_rates: &[f64; MAX_JOINTS]) -> [f64; MAX_JOINTS] {
        self.inner.joint_rates(coordinate_rates)
    }
    fn wheel_frames(
        &self,
        coordinates: &[f64; MAX_JOINTS],
        steering_rad: &[f64; MAX_WHEELS],
        frames: &mut [WheelFrame; MAX_WHEELS],
    ) {
        let mut steering = [0.0; MAX_WHEELS];
        for (i, &inner) in INNER_OF.iter().enumerate() {
            if let (Some(s), Some(given)) = (steering.get_mut(inner), steering_rad.get(i)) {
                *s = *given;
            }
        }
        let mut inner_frames = *frames;
        self.inner
            .wheel_frames(coordinates, &steering, &mut inner_frames);
        for (i, &inner) in INNER_OF.iter().enumerate() {
            if let (Some(out), Some(f)) = (frames.get_mut(i), inner_frames.get(inner)) {
                *out = *f;
            }
        }
    }
}

//! The cold start: the terrain's least-squares plane under the wheels.

use nalgebra::{Matrix3, Vector3};
use roughtraj_terrain::Terrain;

use super::Settler;
use super::results::SuspensionState;
use crate::error::SettleError;
use crate::suspension::{Suspension, WheelFrame, rot_x, rot_y, rot_z};
use crate::{MAX_JOINTS, MAX_WHEELS, PlanarPose};

impl<S: Suspension> Settler<S> {
    /// Cold start: zero coordinates, attitude of the least-squares plane through the terrain
    /// under the wheels, altitude that puts the wheels' lowest points on it on average.
    pub(super) fn cold_guess(
        &self,
        terrain: &dyn Terrain,
        pose: &PlanarPose,
        steering: &[f64; MAX_WHEELS],
    ) -> Result<(SuspensionState, [Vector3<f64>; MAX_WHEELS]), SettleError> {
        let coordinates = [0.0; MAX_JOINTS];
        let mut frames = [WheelFrame::ZERO; MAX_WHEELS];
        self.suspension
            .wheel_frames(&coordinates, steering, &mut frames);
        let mut normals = [Vector3::z(); MAX_WHEELS];
        let rz = rot_z(pose.yaw);
        let wheels = self.suspension.wheel_count();
        let mut heights = [0.0; MAX_WHEELS];
        let mut normal_matrix = Matrix3::zeros();
        let mut rhs = Vector3::zeros();
        for (i, ((f, h), normal)) in frames
            .iter()
            .zip(heights.iter_mut())
            .zip(normals.iter_mut())
            .enumerate()
            .take(wheels)
        {
            let c = rz * f.centre_m;
            let s = terrain
                .sample(pose.x + c.x, pose.y + c.y)
                .map_err(|source| SettleError::OffTerrain {
                    wheel: self.wheel_name(i),
                    source,
                })?;
            if !s.height.is_finite() {
                return Err(SettleError::NonFinite {
                    what: "terrain height",
                    value: s.height,
                });
            }
            *h = s.height;
            if s.dz_dx.is_finite() && s.dz_dy.is_finite() {
                *normal = Vector3::new(-s.dz_dx, -s.dz_dy, 1.0);
            }
            let row = Vector3::new(1.0, c.x, c.y);
            normal_matrix += row * row.transpose();
            rhs += row * s.height;
        }
        let (mut roll, mut pitch) = (0.0, 0.0);
        if let Some(fit) = normal_matrix
            .lu()
            .solve(&rhs)
            .filter(|v| v.iter().all(|x| x.is_finite()))
        {
            // Plane normal (−h_x, −h_y, 1) seen in the yaw-aligned frame: R e_z = (sinθ cosφ, −sinφ, cosθ cosφ).
            let n = rz.transpose() * Vector3::new(-fit.y, -fit.z, 1.0).normalize();
            roll = (-n.y).clamp(-1.0, 1.0).asin();
            pitch = n.x.atan2(n.z);
        }
        let r = rz * rot_y(pitch) * rot_x(roll);
        let mut z_sum = 0.0;
        for (f, h) in frames.iter().zip(heights).take(wheels) {
            z_sum += h + f.radius_m - (r * f.centre_m).z;
        }
        Ok((
            SuspensionState {
                z: z_sum / wheels.max(1) as f64,
                roll,
                pitch,
                coordinates,
            },
            normals,
        ))
    }
}

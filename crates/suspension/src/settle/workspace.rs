//! One evaluation of the contact system: every wheel's contact at a state, the Jacobian rows
//! and the pose derivatives, in scratch kept between evaluations.

use nalgebra::{Matrix3, Vector3};
use roughtraj_terrain::Terrain;

use super::results::{EMPTY_EVALUATION, Evaluation, SuspensionState};
use super::{MAX_UNKNOWNS, SettleOptions};
use crate::active_set::ActiveSet;
use crate::contact::{self, Contact, ContactFailure, ContactModel, RimStart, TangentPlane};
use crate::suspension::{Suspension, WheelFrame, rot_x, rot_y, rot_z};
use crate::{MAX_JOINTS, MAX_WHEELS, PlanarPose, WheelContact};

/// Failure of one evaluation: which wheel, and why.
#[derive(Debug, Clone, Copy, thiserror::Error)]
#[error("contact evaluation failed on wheel {wheel}")]
pub(super) struct EvalFailure {
    pub(super) wheel: usize,
    pub(super) failure: ContactFailure,
}

/// One wheel's contact as found by the last evaluation, with what its Jacobian row needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct WheelEval {
    /// The contact (world frame).
    pub(super) contact: Contact,
    /// World point rigidly attached to the wheel whose motion moves the contact: the wheel
    /// centre (vertical model: the contact stays a radius straight below it) or the contact
    /// point itself (disc model; the rim angle's own variation does not change the minimum
    /// clearance to first order).
    pub(super) moving_point: Vector3<f64>,
    /// Wheel centre, world frame, m.
    pub(super) centre: Vector3<f64>,
}

impl WheelEval {
    pub(super) const NONE: WheelEval = WheelEval {
        contact: Contact {
            point: Vector3::new(0.0, 0.0, 0.0),
            sample: roughtraj_terrain::TerrainSample {
                height: 0.0,
                dz_dx: 0.0,
                dz_dy: 0.0,
            },
            residual: 0.0,
            angle: 0.0,
            sampled_xy: (0.0, 0.0),
        },
        moving_point: Vector3::new(0.0, 0.0, 0.0),
        centre: Vector3::new(0.0, 0.0, 0.0),
    };
}

/// What an evaluation needs besides the state: the vehicle, the ground, how the wheels touch
/// it, the settle's options, the pose and the steering angles (type-erased so that the Newton
/// engine is instantiated once per system size, not once per terrain and suspension type).
#[derive(Clone, Copy)]
pub(super) struct Scene<'a> {
    pub(super) suspension: &'a dyn Suspension,
    pub(super) terrain: &'a dyn Terrain,
    pub(super) model: ContactModel,
    pub(super) options: &'a SettleOptions,
    pub(super) pose: PlanarPose,
    /// One angle per wheel, rad (zero beyond the wheels).
    pub(super) steering: &'a [f64; MAX_WHEELS],
}

/// Scratch kept between evaluations and settles: the wheel frames (written in place by the
/// suspension), each wheel's contact, the rim searches' warm starts and the body rotation of
/// the last evaluation. Nothing in it is zeroed or copied per evaluation.
#[derive(Debug, Clone)]
pub(super) struct Workspace {
    pub(super) frames: [WheelFrame; MAX_WHEELS],
    pub(super) wheels: [WheelEval; MAX_WHEELS],
    pub(super) rim: [RimStart; MAX_WHEELS],
    pub(super) slopes: [f64; MAX_WHEELS],
    /// Body-to-world rotation R at the last evaluated state.
    pub(super) rotation: Matrix3<f64>,
    /// ∂(R s)/∂roll = roll_axis × (R s), world frame.
    pub(super) roll_axis: Vector3<f64>,
    /// ∂(R s)/∂pitch = pitch_axis × (R s), world frame.
    pub(super) pitch_axis: Vector3<f64>,
    /// Reference point, world frame, m.
    pub(super) origin: Vector3<f64>,
    /// Yaw of the last evaluated pose, rad, and its rotation Rz(yaw).
    pub(super) yaw_rad: f64,
    pub(super) rot_yaw: Matrix3<f64>,
    pub(super) rows: usize,
    pub(super) coords: usize,
}

impl Workspace {
    pub(super) fn new() -> Self {
        Self {
            frames: [WheelFrame::ZERO; MAX_WHEELS],
            wheels: [WheelEval::NONE; MAX_WHEELS],
            rim: [RimStart::LOWEST; MAX_WHEELS],
            slopes: [0.0; MAX_WHEELS],
            rotation: Matrix3::identity(),
            roll_axis: Vector3::x(),
            pitch_axis: Vector3::y(),
            origin: Vector3::zeros(),
            yaw_rad: 0.0,
            rot_yaw: Matrix3::identity(),
            rows: 0,
            coords: 0,
        }
    }

    /// The vehicle's kinematics at `state` (wheel frames, body rotation and its axes, origin,
    /// sizes), without any contact.
    pub(super) fn place(
        &mut self,
        suspension: &dyn Suspension,
        pose: &PlanarPose,
        state: &SuspensionState,
        steering: &[f64; MAX_WHEELS],
    ) {
        suspension.wheel_frames(&state.coordinates, steering, &mut self.frames);
        // The yaw is fixed during a settle: Rz is recomputed only when it changes.
        if pose.yaw.to_bits() != self.yaw_rad.to_bits() {
            self.yaw_rad = pose.yaw;
            self.rot_yaw = rot_z(pose.yaw);
        }
        let (rz, ry, rx) = (self.rot_yaw, rot_y(state.pitch), rot_x(state.roll));
        let rzy = rz * ry;
        self.rotation = rzy * rx;
        self.roll_axis = rzy.column(0).into_owned();
        self.pitch_axis = rz.column(1).into_owned();
        self.origin = Vector3::new(pose.x, pose.y, state.z);
        self.rows = suspension.wheel_count().min(MAX_WHEELS);
        self.coords = suspension.coordinate_count().min(MAX_JOINTS);
    }

    /// Contacts and residuals at `state` in `scene` (the Jacobian is formed on demand by
    /// [`jacobian_row`](Self::jacobian_row)); the rim searches start from, and update, `rim`.
    pub(super) fn evaluate(
        &mut self,
        scene: &Scene<'_>,
        state: &SuspensionState,
    ) -> Result<(), EvalFailure> {
        let Scene {
            suspension,
            terrain,
            model,
            options: o,
            pose,
            steering,
        } = *scene;
        self.place(suspension, &pose, state, steering);
        let r = self.rotation;
        for (i, ((frame, wheel), (rim, slope))) in self
            .frames
            .iter()
            .zip(self.wheels.iter_mut())
            .zip(self.rim.iter_mut().zip(self.slopes.iter_mut()))
            .enumerate()
            .take(self.rows)
        {
            let centre = self.origin + r * frame.centre_m;
            let found = match model {
                ContactModel::Vertical => contact::vertical(
                    terrain,
                    &centre,
                    frame.radius_m,
                    rim.plane.as_ref(),
                    o.contact_tolerance_m,
                )
                .map(|c| (c, 0.0, (0.0, 1.0))),
                ContactModel::Disc => {
                    let w = r * frame.rotation;
                    let wheel = contact::Rim {
                        centre,
                        forward: w.column(0).into_owned(),
                        up: w.column(2).into_owned(),
                        radius_m: frame.radius_m,
                    };
                    contact::disc(
                        terrain,
                        &wheel,
                        rim,
                        o.contact_tolerance_m,
                        o.max_contact_iterations,
                    )
                }
            };
            let (c, found_slope, angle_sin_cos) =
                found.map_err(|failure| EvalFailure { wheel: i, failure })?;
            *rim = RimStart {
                angle: c.angle,
                normal: Some(Vector3::new(-c.sample.dz_dx, -c.sample.dz_dy, 1.0)),
                slope: found_slope,
                angle_sin_cos: Some(angle_sin_cos),
                point_xy: Some((c.point.x, c.point.y)),
                plane: Some(TangentPlane {
                    xy: c.sampled_xy,
                    sample: c.sample,
                }),
            };
            *slope = found_slope;
            *wheel = WheelEval {
                contact: c,
                moving_point: match model {
                    ContactModel::Vertical => centre,
                    ContactModel::Disc => c.point,
                },
                centre,
            };
        }
        Ok(())
    }

    /// Row `i` of the contact Jacobian at the last evaluated state:
    /// `∂e_i/∂u_j = N_i · ∂q_i/∂u_j`, `N_i = (−h_x, −h_y, 1)`, for the wheel's moving point q_i.
    pub(super) fn jacobian_row(&self, i: usize) -> [f64; MAX_UNKNOWNS] {
        let mut row = [0.0; MAX_UNKNOWNS];
        let (w, frame) = (&self.wheels[i], &self.frames[i]);
        let s = &w.contact.sample;
        let n = Vector3::new(-s.dz_dx, -s.dz_dy, 1.0);
        let arm = w.moving_point - self.origin;
        let offset = w.moving_point - w.centre;
        row[0] = 1.0;
        row[1] = n.dot(&self.roll_axis.cross(&arm));
        row[2] = n.dot(&self.pitch_axis.cross(&arm));
        // World-frame ∂q/∂q_k = R·dc + (R·dω) × (q − c), so with the body-frame normal
        // n_b = Rᵀ N and offset o_b = Rᵀ (q − c) (R a rotation: (R a) × (R b) = R (a × b)):
        // N·∂q/∂q_k = n_b·dc + n_b·(dω × o_b) = n_b·dc + dω·(o_b × n_b).
        let n_body = self.rotation.tr_mul(&n);
        let twist = self.rotation.tr_mul(&offset).cross(&n_body);
        for ((out, dc), dw) in row
            .iter_mut()
            .skip(3)
            .zip(&frame.d_centre)
            .zip(&frame.d_rotation)
            .take(self.coords)
        {
            *out = n_body.dot(dc) + dw.dot(&twist);
        }
        row
    }

    /// Row `i` of the contact residuals' derivatives with respect to the pose and to wheel
    /// `i`'s own steering angle, at the last evaluated state: `(∂e_i/∂x, ∂e_i/∂y, ∂e_i/∂yaw)`
    /// (per m, m, rad) and `∂e_i/∂δ_i` (per rad). The pose moves every point of the vehicle
    /// rigidly, `∂q/∂x = e_x`, `∂q/∂y = e_y`, `∂q/∂yaw = e_z × (q − o)`; steering turns the
    /// wheel frame about its z axis through the centre, which moves the disc contact's rim
    /// point by `(R·W·e_z) × (q − c)` and the vertical model's contact not at all. As for
    /// [`jacobian_row`](Self::jacobian_row), the rim angle's own variation drops out.
    pub(super) fn pose_row(&self, i: usize, model: ContactModel) -> ([f64; 3], f64) {
        let d_pose = self.pose_gradient(i);
        let d_steer = match model {
            ContactModel::Disc => {
                let (w, frame) = (&self.wheels[i], &self.frames[i]);
                let s = &w.contact.sample;
                let n = Vector3::new(-s.dz_dx, -s.dz_dy, 1.0);
                let axis = self.rotation * frame.rotation.column(2);
                n.dot(&axis.cross(&(w.moving_point - w.centre)))
            }
            ContactModel::Vertical => 0.0,
        };
        (d_pose, d_steer)
    }

    /// The pose part of [`pose_row`](Self::pose_row): `(∂e_i/∂x, ∂e_i/∂y, ∂e_i/∂yaw)`.
    pub(super) fn pose_gradient(&self, i: usize) -> [f64; 3] {
        let w = &self.wheels[i];
        let s = &w.contact.sample;
        let arm = w.moving_point - self.origin;
        // N = (−h_x, −h_y, 1); N·(e_z × arm) = N_y·arm_x − N_x·arm_y.
        [-s.dz_dx, -s.dz_dy, -s.dz_dy * arm.x + s.dz_dx * arm.y]
    }

    /// Largest |contact residual| of the wheels `set` holds on the ground.
    pub(super) fn max_abs_residual(&self, set: &ActiveSet) -> f64 {
        self.wheels
            .iter()
            .take(self.rows)
            .enumerate()
            .filter(|(i, _)| set.touches(*i))
            .fold(0.0, |m, (_, w)| m.max(w.contact.residual.abs()))
    }

    /// The full [`Evaluation`] of the last evaluated state.
    pub(super) fn evaluation(&self) -> Evaluation {
        let mut eval = EMPTY_EVALUATION;
        eval.rows = self.rows;
        eval.cols = 3 + self.coords;
        for (i, w) in self.wheels.iter().enumerate().take(self.rows) {
            let row = self.jacobian_row(i);
            for (j, v) in row.iter().enumerate().take(eval.cols) {
                eval.jacobian[(i, j)] = *v;
            }
            eval.residuals_m[i] = w.contact.residual;
            if let (Some(contact), Some(angle)) =
                (eval.contacts.get_mut(i), eval.contact_angles_rad.get_mut(i))
            {
                *contact = w.wheel_contact();
                *angle = w.contact.angle;
            }
        }
        eval
    }
}

impl WheelEval {
    pub(super) fn wheel_contact(&self) -> WheelContact {
        WheelContact {
            point: self.contact.point,
            normal: self.contact.sample.normal(),
            residual: self.contact.residual,
        }
    }
}

/// The state of the solver's parameter vector (z, roll, pitch, coordinates…).
pub(super) fn state_from_params(p: &[f64]) -> SuspensionState {
    // Every system has at least z, roll and pitch as unknowns.
    let (&[z, roll, pitch], coordinates) = p
        .split_first_chunk::<3>()
        .expect("invariant: a settle's parameter vector holds at least z, roll and pitch");
    let mut s = SuspensionState {
        z,
        roll,
        pitch,
        coordinates: [0.0; MAX_JOINTS],
    };
    for (c, v) in s.coordinates.iter_mut().zip(coordinates) {
        *c = *v;
    }
    s
}

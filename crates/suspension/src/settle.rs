//! The settle solver: Newton / Gauss-Newton on the contact residuals.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use roughtraj_newton::{
    FixedSolver, JacobianMut, Problem, Report, SolveError, Solver, SolverOptions, Termination,
};
use roughtraj_terrain::Terrain;

use crate::active_set::{ActiveSet, Constraint, Reduction};
use crate::contact::{
    self, Contact, ContactFailure, ContactModel, RimStart, TangentPlane, wrap_angle,
};
use crate::error::{SettleError, StopReason};
use crate::square::{self, SquareLu};
use crate::suspension::{Suspension, WheelFrame, rot_x, rot_y, rot_z};
use crate::{Configuration, MAX_JOINTS, MAX_WHEELS, PlanarPose, WheelContact};

/// Most unknowns the solver can carry: z, roll, pitch and [`MAX_JOINTS`] coordinates.
pub const MAX_UNKNOWNS: usize = 3 + MAX_JOINTS;

/// Most changes of the active set (a wheel lifting or touching down, a joint locking or
/// unlocking) one settle may make before it fails with [`SettleError::ActiveSetNotSettled`].
/// Each change costs one Newton solve of the new set; a real rover needs one per joint that
/// reaches its limit (a rigid chassis: one or two to find its three supporting wheels).
pub const MAX_ACTIVE_SET_CHANGES: usize = 16;

/// The private part of a [`Configuration`] that a settle seeded with it starts from, kept apart
/// from the configuration's public data: the rim searches' secant slopes and the `(sin, cos)`
/// of their contact angles, and how the settled unknowns move with the pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WarmStart {
    /// Secant slopes of the rim searches (disc model; 0 when unknown): the next settle's
    /// searches start with them.
    pub slopes: [f64; MAX_WHEELS],
    /// `(sin, cos)` of each contact angle (disc model): the next settle's searches start from
    /// them without an atan2.
    pub sin_cos: [(f64, f64); MAX_WHEELS],
    /// `d(z, roll, pitch, coordinates…)/d(x, y, yaw)` at the configuration, when known: the
    /// implicit function theorem on its contact system, `−(∂e/∂u)⁻¹ ∂e/∂pose`, with the
    /// settle's last LU factors. A settle seeded with the configuration at another pose starts
    /// from the first-order prediction `u + (du/dpose)·Δpose` instead of `u` (see
    /// [`Settler::settle`]).
    pub pose_rates: Option<[[f64; 3]; MAX_UNKNOWNS]>,
}

impl WarmStart {
    /// Nothing known (a hand-made configuration).
    pub const NONE: WarmStart = WarmStart {
        slopes: [0.0; MAX_WHEELS],
        sin_cos: [(0.0, 1.0); MAX_WHEELS],
        pose_rates: None,
    };
}

/// A free joint beyond its limit by more than this (rad) makes the active set lock it.
const JOINT_LIMIT_SLACK_RAD: f64 = 1e-12;

/// Solver options. Every field has a default (serde too: a table may give any subset of them);
/// [`SettleOptions::validate`] checks them.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SettleOptions {
    /// Converged when every contact residual is at most this, m. Default 1e-9: Newton
    /// converges quadratically, so the step from a micrometre residual to this one costs one
    /// Jacobian solve and, with the contacts then moving by micrometres, no terrain sample (the
    /// last evaluation measures the clearances to the terrain's last sampled tangent planes,
    /// see `contact_tolerance_m`).
    pub tolerance_m: f64,
    /// Newton iterations allowed. Default 30.
    pub max_iterations: usize,
    /// Disc model: the rim search stops when its next move along the rim is at most this, m,
    /// and makes that last move on the terrain's last sampled tangent plane (exact on a plane;
    /// on a surface of curvature κ the clearance is off by about `κ·contact_tolerance_m²/2`,
    /// 5e-13 m at the default on a 1 m⁻¹ surface). Likewise, within one settle a contact point
    /// that moved at most this (horizontally) from the terrain's last sample under that wheel
    /// is measured against that sample's tangent plane without sampling again (both contact
    /// models; same bound). Default 1e-6.
    pub contact_tolerance_m: f64,
    /// Disc model: rim search steps allowed per wheel and evaluation. Default 40.
    pub max_contact_iterations: usize,
    /// Step halvings allowed in the line search. Default 12.
    pub max_step_halvings: usize,
    /// Whether the joint limits are physical stops. Default true: a joint that would pass its
    /// limit is locked there and a wheel lifts instead (the active set, see
    /// [`Settler::settle`]). False: the limits are ignored (joints may end beyond them).
    pub check_joint_limits: bool,
}

impl SettleOptions {
    /// Checks the options: both tolerances positive and finite, at least one Newton and one
    /// rim-search iteration.
    ///
    /// # Errors
    /// [`SettleError::InvalidOptions`] naming the first bad field.
    pub fn validate(&self) -> Result<(), SettleError> {
        let length = "give a positive finite length in metres";
        let count = "give at least 1";
        for (field, value, good, hint) in [
            (
                "tolerance_m",
                self.tolerance_m,
                self.tolerance_m > 0.0 && self.tolerance_m.is_finite(),
                length,
            ),
            (
                "contact_tolerance_m",
                self.contact_tolerance_m,
                self.contact_tolerance_m > 0.0 && self.contact_tolerance_m.is_finite(),
                length,
            ),
            (
                "max_contact_iterations",
                self.max_contact_iterations as f64,
                self.max_contact_iterations >= 1,
                count,
            ),
        ] {
            if !good {
                return Err(SettleError::InvalidOptions { field, value, hint });
            }
        }
        Ok(())
    }
}

impl Default for SettleOptions {
    fn default() -> Self {
        Self {
            tolerance_m: 1e-9,
            max_iterations: 30,
            contact_tolerance_m: 1e-6,
            max_contact_iterations: 40,
            max_step_halvings: 12,
            check_joint_limits: true,
        }
    }
}

/// The solver's unknowns: reference point altitude, attitude and suspension coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SuspensionState {
    /// Altitude of the reference point, world frame, m.
    pub z: f64,
    /// Roll, rad (+ = left side up).
    pub roll: f64,
    /// Pitch, rad (+ = nose down).
    pub pitch: f64,
    /// Suspension coordinates ([`Suspension::coordinate_count`] used; the rest zero).
    pub coordinates: [f64; MAX_JOINTS],
}

impl SuspensionState {
    /// The state of a configuration (its joints mapped to coordinates by `suspension`).
    pub fn from_configuration<S: Suspension + ?Sized>(
        configuration: &Configuration,
        suspension: &S,
    ) -> Self {
        let mut joints = [0.0; MAX_JOINTS];
        for (j, v) in joints.iter_mut().zip(configuration.joints()) {
            *j = *v;
        }
        Self {
            z: configuration.z,
            roll: configuration.roll,
            pitch: configuration.pitch,
            coordinates: suspension.coordinates_from_joints(&joints),
        }
    }

    fn is_finite(&self) -> bool {
        self.z.is_finite()
            && self.roll.is_finite()
            && self.pitch.is_finite()
            && self.coordinates.iter().all(|c| c.is_finite())
    }
}

/// Contact residuals and their analytic Jacobian at one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// Contact residual of each wheel (rows `0..wheel_count`), m.
    pub residuals_m: SVector<f64, MAX_WHEELS>,
    /// ∂residual_i/∂unknown_j; columns are z (m), roll, pitch (rad), then the coordinates.
    pub jacobian: SMatrix<f64, MAX_WHEELS, MAX_UNKNOWNS>,
    /// Each wheel's contact (world frame).
    pub contacts: [WheelContact; MAX_WHEELS],
    /// Rim angle of each contact, rad (disc model; 0 for vertical).
    pub contact_angles_rad: [f64; MAX_WHEELS],
    /// Number of residuals (wheels).
    pub rows: usize,
    /// Number of unknowns (3 + coordinates).
    pub cols: usize,
}

const EMPTY_EVALUATION: Evaluation = Evaluation {
    residuals_m: SVector::<f64, MAX_WHEELS>::from_array_storage(nalgebra::ArrayStorage(
        [[0.0; MAX_WHEELS]; 1],
    )),
    jacobian: SMatrix::<f64, MAX_WHEELS, MAX_UNKNOWNS>::from_array_storage(nalgebra::ArrayStorage(
        [[0.0; MAX_WHEELS]; MAX_UNKNOWNS],
    )),
    contacts: [WheelContact::NONE; MAX_WHEELS],
    contact_angles_rad: [0.0; MAX_WHEELS],
    rows: 0,
    cols: 0,
};

/// Derivatives of the settled unknowns with respect to one input (a pose component or one
/// wheel's steering angle), at a converged configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateDerivative {
    /// ∂z, m per unit of the input (m for x and y, rad for yaw and steering).
    pub z: f64,
    /// ∂roll, rad per unit of the input.
    pub roll: f64,
    /// ∂pitch, rad per unit of the input.
    pub pitch: f64,
    coordinates: [f64; MAX_JOINTS],
    joints: [f64; MAX_JOINTS],
    coordinate_count: usize,
    joint_count: usize,
}

impl StateDerivative {
    const ZERO: StateDerivative = StateDerivative {
        z: 0.0,
        roll: 0.0,
        pitch: 0.0,
        coordinates: [0.0; MAX_JOINTS],
        joints: [0.0; MAX_JOINTS],
        coordinate_count: 0,
        joint_count: 0,
    };

    /// ∂ of the suspension coordinates (the solver's unknowns after z, roll, pitch), in the
    /// suspension's coordinate order, per unit of the input.
    pub fn coordinates(&self) -> &[f64] {
        self.coordinates.get(..self.coordinate_count).unwrap_or(&[])
    }

    /// ∂ of the reported joint angles ([`Configuration::joints`] order), rad per unit of the
    /// input.
    pub fn joints(&self) -> &[f64] {
        self.joints.get(..self.joint_count).unwrap_or(&[])
    }

    /// ∂ of the solver's unknowns `(z, roll, pitch, coordinates…)` in that order.
    pub fn unknowns(&self) -> impl Iterator<Item = f64> + '_ {
        [self.z, self.roll, self.pitch]
            .into_iter()
            .chain(self.coordinates().iter().copied())
    }
}

/// How a settled configuration moves with its pose and steering angles: the implicit function
/// theorem on the converged contact system `e(u, pose, δ) = 0`,
/// `du/dpose = −(∂e/∂u)⁻¹ ∂e/∂pose` (see [`Settler::sensitivity`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensitivity {
    /// ∂/∂x (world x of the reference point), per m.
    pub x: StateDerivative,
    /// ∂/∂y (world y of the reference point), per m.
    pub y: StateDerivative,
    /// ∂/∂yaw, per rad.
    pub yaw: StateDerivative,
    /// Largest |contact residual| at the configuration the derivatives were taken at, m.
    pub max_residual: f64,
    steering: [StateDerivative; MAX_WHEELS],
    wheel_count: usize,
}

impl Sensitivity {
    /// ∂/∂δ_i for each wheel's steering angle δ_i ([`Suspension::wheel_names`] order), per
    /// rad. Zero for every wheel with the vertical contact model (its contact point stays a
    /// radius below the wheel centre, which steering does not move).
    pub fn steering(&self) -> &[StateDerivative] {
        self.steering.get(..self.wheel_count).unwrap_or(&[])
    }
}

/// Right-hand sides of the sensitivity system: x, y, yaw and one per wheel's steering.
const SENSITIVITY_INPUTS: usize = 3 + MAX_WHEELS;

/// Solves `A X = B` in place (`n` unknowns, `k` right-hand sides, the solution left in `b`) by
/// Gaussian elimination with partial pivoting; `false` if a pivot is below `1e-13` times the
/// largest entry of `A` (numerically singular).
///
/// Hand-written rather than nalgebra's fixed-size LU because the size is only known at run
/// time (3 + the suspension's coordinates) and the arrays must stay on the stack; at ≤ 11
/// unknowns partial pivoting is as stable as anything fancier.
#[allow(clippy::needless_range_loop)]
fn solve_in_place(
    a: &mut [[f64; MAX_UNKNOWNS]; MAX_UNKNOWNS],
    b: &mut [[f64; SENSITIVITY_INPUTS]; MAX_UNKNOWNS],
    n: usize,
    k: usize,
) -> bool {
    let n = n.min(MAX_UNKNOWNS);
    let k = k.min(SENSITIVITY_INPUTS);
    let scale = a
        .iter()
        .take(n)
        .flat_map(|row| row.iter().take(n))
        .fold(0.0_f64, |m, v| m.max(v.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return false;
    }
    for col in 0..n {
        let mut pivot = col;
        for row in col + 1..n {
            if a[row][col].abs() > a[pivot][col].abs() {
                pivot = row;
            }
        }
        if a[pivot][col].abs() <= 1e-13 * scale {
            return false;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        let inv = 1.0 / a[col][col];
        for row in col + 1..n {
            let f = a[row][col] * inv;
            if f != 0.0 {
                for j in col..n {
                    a[row][j] -= f * a[col][j];
                }
                for j in 0..k {
                    b[row][j] -= f * b[col][j];
                }
            }
        }
    }
    for col in (0..n).rev() {
        let inv = 1.0 / a[col][col];
        for j in 0..k {
            let mut v = b[col][j];
            for c in col + 1..n {
                v -= a[col][c] * b[c][j];
            }
            b[col][j] = v * inv;
        }
    }
    true
}

/// What one Newton solve of an active set's system did.
#[derive(Debug, Clone, Copy)]
struct SetOutcome {
    /// The state reached (the workspace holds its contacts).
    state: SuspensionState,
    iterations: usize,
    evaluations: usize,
    /// Why it stopped short of the tolerance (`None`: converged).
    reason: Option<StopReason>,
}

/// Failure of one evaluation: which wheel, and why.
#[derive(Debug, Clone, Copy, thiserror::Error)]
#[error("contact evaluation failed on wheel {wheel}")]
struct EvalFailure {
    wheel: usize,
    failure: ContactFailure,
}

/// One wheel's contact as found by the last evaluation, with what its Jacobian row needs.
#[derive(Debug, Clone, Copy, PartialEq)]
struct WheelEval {
    /// The contact (world frame).
    contact: Contact,
    /// World point rigidly attached to the wheel whose motion moves the contact: the wheel
    /// centre (vertical model: the contact stays a radius straight below it) or the contact
    /// point itself (disc model; the rim angle's own variation does not change the minimum
    /// clearance to first order).
    moving_point: Vector3<f64>,
    /// Wheel centre, world frame, m.
    centre: Vector3<f64>,
}

impl WheelEval {
    const NONE: WheelEval = WheelEval {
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

/// Scratch kept between evaluations and settles: the wheel frames (written in place by the
/// suspension), each wheel's contact, the rim searches' warm starts and the body rotation of
/// the last evaluation. Nothing in it is zeroed or copied per evaluation.
#[derive(Debug, Clone)]
struct Workspace {
    frames: [WheelFrame; MAX_WHEELS],
    wheels: [WheelEval; MAX_WHEELS],
    rim: [RimStart; MAX_WHEELS],
    slopes: [f64; MAX_WHEELS],
    /// Body-to-world rotation R at the last evaluated state.
    rotation: Matrix3<f64>,
    /// ∂(R s)/∂roll = roll_axis × (R s), world frame.
    roll_axis: Vector3<f64>,
    /// ∂(R s)/∂pitch = pitch_axis × (R s), world frame.
    pitch_axis: Vector3<f64>,
    /// Reference point, world frame, m.
    origin: Vector3<f64>,
    /// Yaw of the last evaluated pose, rad, and its rotation Rz(yaw).
    yaw_rad: f64,
    rot_yaw: Matrix3<f64>,
    rows: usize,
    coords: usize,
}

impl Workspace {
    fn new() -> Self {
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
    fn place(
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

    /// Contacts and residuals at `state` (the Jacobian is formed on demand by
    /// [`jacobian_row`](Self::jacobian_row)); the rim searches start from, and update, `rim`.
    #[allow(clippy::too_many_arguments)]
    fn evaluate(
        &mut self,
        suspension: &dyn Suspension,
        terrain: &dyn Terrain,
        model: ContactModel,
        o: &SettleOptions,
        pose: &PlanarPose,
        state: &SuspensionState,
        steering: &[f64; MAX_WHEELS],
    ) -> Result<(), EvalFailure> {
        self.place(suspension, pose, state, steering);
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
                    contact::disc(
                        terrain,
                        &centre,
                        &w.column(0).into_owned(),
                        &w.column(2).into_owned(),
                        frame.radius_m,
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
    fn jacobian_row(&self, i: usize) -> [f64; MAX_UNKNOWNS] {
        let mut row = [0.0; MAX_UNKNOWNS];
        let (Some(w), Some(frame)) = (self.wheels.get(i), self.frames.get(i)) else {
            return row;
        };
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
    fn pose_row(&self, i: usize, model: ContactModel) -> ([f64; 3], f64) {
        let d_pose = self.pose_gradient(i);
        let d_steer = match (model, self.wheels.get(i), self.frames.get(i)) {
            (ContactModel::Disc, Some(w), Some(frame)) => {
                let s = &w.contact.sample;
                let n = Vector3::new(-s.dz_dx, -s.dz_dy, 1.0);
                let axis = self.rotation * frame.rotation.column(2);
                n.dot(&axis.cross(&(w.moving_point - w.centre)))
            }
            _ => 0.0,
        };
        (d_pose, d_steer)
    }

    /// The pose part of [`pose_row`](Self::pose_row): `(∂e_i/∂x, ∂e_i/∂y, ∂e_i/∂yaw)`.
    fn pose_gradient(&self, i: usize) -> [f64; 3] {
        let Some(w) = self.wheels.get(i) else {
            return [0.0; 3];
        };
        let s = &w.contact.sample;
        let arm = w.moving_point - self.origin;
        // N = (−h_x, −h_y, 1); N·(e_z × arm) = N_y·arm_x − N_x·arm_y.
        [-s.dz_dx, -s.dz_dy, -s.dz_dy * arm.x + s.dz_dx * arm.y]
    }

    /// Largest |contact residual| of the wheels `set` holds on the ground.
    fn max_abs_residual(&self, set: &ActiveSet) -> f64 {
        self.wheels
            .iter()
            .take(self.rows)
            .enumerate()
            .filter(|(i, _)| set.touches(*i))
            .fold(0.0, |m, (_, w)| m.max(w.contact.residual.abs()))
    }

    /// The full [`Evaluation`] of the last evaluated state.
    fn evaluation(&self) -> Evaluation {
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
    fn wheel_contact(&self) -> WheelContact {
        WheelContact {
            point: self.contact.point,
            normal: self.contact.sample.normal(),
            residual: self.contact.residual,
        }
    }
}

/// Everything an evaluation needs besides the state (type-erased so that the Newton engine is
/// instantiated once per system size, not once per terrain and suspension type).
struct ContactProblem<'a> {
    suspension: &'a dyn Suspension,
    terrain: &'a dyn Terrain,
    contact: ContactModel,
    options: &'a SettleOptions,
    pose: PlanarPose,
    steering: &'a [f64; MAX_WHEELS],
    work: &'a mut Workspace,
    /// The reduced system of an active set with lifted wheels or locked joints; `None` for
    /// every wheel touching and no lock (the plain system, unknowns and residuals as they are).
    reduction: Option<&'a Reduction>,
}

impl ContactProblem<'_> {
    fn state(&self, p: &[f64]) -> SuspensionState {
        state_from_params(p)
    }

    fn evaluate_state(&mut self, state: &SuspensionState) -> Result<(), EvalFailure> {
        self.work.evaluate(
            self.suspension,
            self.terrain,
            self.contact,
            self.options,
            &self.pose,
            state,
            self.steering,
        )
    }
}

/// The state of the solver's parameter vector (z, roll, pitch, coordinates…).
fn state_from_params(p: &[f64]) -> SuspensionState {
    let mut s = SuspensionState {
        z: 0.0,
        roll: 0.0,
        pitch: 0.0,
        coordinates: [0.0; MAX_JOINTS],
    };
    let mut it = p.iter().copied();
    s.z = it.next().unwrap_or(0.0);
    s.roll = it.next().unwrap_or(0.0);
    s.pitch = it.next().unwrap_or(0.0);
    for (c, v) in s.coordinates.iter_mut().zip(it) {
        *c = v;
    }
    s
}

impl square::SquareSystem for ContactProblem<'_> {
    type Error = EvalFailure;

    fn residuals(
        &mut self,
        p: &[f64; MAX_UNKNOWNS],
        r: &mut [f64; MAX_UNKNOWNS],
    ) -> Result<(), EvalFailure> {
        // Entries beyond the unknowns are zero (the solver never moves them).
        let state = state_from_params(p);
        self.evaluate_state(&state)?;
        for (r, w) in r
            .iter_mut()
            .zip(self.work.wheels.iter())
            .take(self.work.rows)
        {
            *r = w.contact.residual;
        }
        Ok(())
    }

    fn jacobian_row(&self, i: usize) -> [f64; MAX_UNKNOWNS] {
        self.work.jacobian_row(i)
    }
}

impl Problem for ContactProblem<'_> {
    type Error = EvalFailure;

    fn num_params(&self) -> usize {
        match self.reduction {
            Some(r) => r.free_count(),
            None => 3 + self.suspension.coordinate_count(),
        }
    }

    fn num_residuals(&self) -> usize {
        match self.reduction {
            Some(r) => r.rows().len(),
            None => self.suspension.wheel_count(),
        }
    }

    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), EvalFailure> {
        let Some(reduction) = self.reduction else {
            let state = self.state(p);
            self.evaluate_state(&state)?;
            for (r, w) in r.iter_mut().zip(self.work.wheels.iter()) {
                *r = w.contact.residual;
            }
            return Ok(());
        };
        // Every wheel is evaluated (the lifted ones' gaps are reported), the touching ones
        // are the residuals.
        let state = self.state(&reduction.full(p));
        self.evaluate_state(&state)?;
        for (r, i) in r.iter_mut().zip(reduction.rows()) {
            *r = self.work.wheels.get(*i).map_or(0.0, |w| w.contact.residual);
        }
        Ok(())
    }

    fn jacobian(&mut self, _p: &[f64], mut jacobian: JacobianMut<'_>) -> Result<bool, EvalFailure> {
        // The engine calls this right after a successful `residuals` at the same point, whose
        // contacts and frames are still in the workspace.
        let cols = jacobian.ncols().min(MAX_UNKNOWNS);
        let Some(reduction) = self.reduction else {
            for i in 0..jacobian.nrows().min(self.work.rows) {
                let row = self.work.jacobian_row(i);
                for (j, v) in row.iter().enumerate().take(cols) {
                    jacobian.set(i, j, *v);
                }
            }
            return Ok(true);
        };
        for (k, i) in reduction.rows().iter().enumerate().take(jacobian.nrows()) {
            let row = reduction.reduce_row(&self.work.jacobian_row(*i));
            for (j, v) in row.iter().enumerate().take(cols) {
                jacobian.set(k, j, *v);
            }
        }
        Ok(true)
    }
}

/// The Newton engine for the suspension's system size: fixed-size (inline, const-generic LU or
/// Cholesky) for the common shapes, the dense solver (allocated once here) otherwise.
// Inline on purpose: the fixed-size variants are a few KiB, kept next to the settler's other
// state rather than behind a pointer.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
enum Engine {
    F3x3(FixedSolver<3, 3>),
    F4x4(FixedSolver<4, 4>),
    F5x5(FixedSolver<5, 5>),
    F6x6(FixedSolver<6, 6>),
    Dense(Solver),
}

impl Engine {
    fn build(n: usize, m: usize, o: &SettleOptions) -> Option<Engine> {
        let mut so = SolverOptions::uniform(m, o.tolerance_m);
        so.max_iterations = o.max_iterations;
        so.line_search.max_backtracks = o.max_step_halvings;
        so.record_history = false;
        // Trust limit: 0.25 m of altitude, 0.5 rad of any angle per step.
        so.max_step = Some((0..n).map(|j| if j == 0 { 0.25 } else { 0.5 }).collect());
        // Least squares (more wheels than unknowns): stop at the minimum of the residual norm.
        // Square: 0 selects the engine's lean Newton path (no column norms; a local minimum
        // only where the gradient is exactly zero — any non-root ends in an error anyway).
        so.gradient_tolerance = match m.cmp(&n) {
            std::cmp::Ordering::Greater => 1e-9,
            std::cmp::Ordering::Equal => 0.0,
            std::cmp::Ordering::Less => 1e-13,
        };
        so.step_tolerance = 1e-14;
        Some(match (n, m) {
            (3, 3) => Engine::F3x3(FixedSolver::new(&so).ok()?),
            (4, 4) => Engine::F4x4(FixedSolver::new(&so).ok()?),
            (5, 5) => Engine::F5x5(FixedSolver::new(&so).ok()?),
            (6, 6) => Engine::F6x6(FixedSolver::new(&so).ok()?),
            _ => Engine::Dense(Solver::new(n, m, so).ok()?),
        })
    }

    fn solve(
        &mut self,
        problem: &mut ContactProblem<'_>,
        params: &mut [f64; MAX_UNKNOWNS],
    ) -> Option<Result<Report, SolveError<EvalFailure>>> {
        macro_rules! fixed {
            ($solver:expr, $n:literal) => {{
                let mut p = [0.0; $n];
                p.copy_from_slice(params.get(..$n)?);
                let result = $solver.solve(problem, &mut p);
                params.get_mut(..$n)?.copy_from_slice(&p);
                Some(result)
            }};
        }
        match self {
            Engine::F3x3(s) => fixed!(s, 3),
            Engine::F4x4(s) => fixed!(s, 4),
            Engine::F5x5(s) => fixed!(s, 5),
            Engine::F6x6(s) => fixed!(s, 6),
            Engine::Dense(s) => {
                let n = s.num_params();
                Some(s.solve(problem, params.get_mut(..n)?))
            }
        }
    }
}

/// Settles a suspension on a terrain: finds z, roll, pitch and the suspension coordinates such
/// that every wheel touches the ground, for a given planar pose (x, y, yaw).
///
/// The solve is `roughtraj-newton`'s Newton iteration on the contact residuals of the active
/// set (the touching wheels; joints at a limit locked there, see [`settle`](Self::settle)),
/// with the analytic Jacobian, a trust limit and a backtracking line search; the fixed-size
/// engines keep it allocation-free (a reduced system's engine is built on its first use). Clone
/// it to use one per thread.
#[derive(Debug)]
pub struct Settler<S: Suspension> {
    suspension: S,
    contact: ContactModel,
    options: SettleOptions,
    /// LU factors of the plain system's last Newton step (see [`square`]).
    lu: SquareLu,
    /// Engines for the square reduced systems of active sets with lifted wheels or locked
    /// joints, by size (built on first use: each allocates at most once per settler).
    square_engines: Vec<(usize, Engine)>,
    /// Where the weight that chooses between feasible active sets acts, body frame, m (`None`:
    /// the centroid of the wheel centres at zero coordinates).
    load_point_m: Option<Vector3<f64>>,
    /// The default load point (see [`load_point_m`](Self::load_point_m)).
    centroid_m: Vector3<f64>,
    last_evaluations: usize,
    last_set_changes: usize,
    work: Workspace,
}

impl<S: Suspension + Clone> Clone for Settler<S> {
    fn clone(&self) -> Self {
        let mut s = Self::new(self.suspension.clone(), self.contact, self.options);
        s.load_point_m = self.load_point_m;
        s
    }
}

impl<S: Suspension> Settler<S> {
    /// A settler for `suspension` with the given contact model and options. Invalid options or
    /// an unusable suspension are reported by [`settle`](Self::settle).
    pub fn new(suspension: S, contact: ContactModel, options: SettleOptions) -> Self {
        let centroid_m = Self::centroid(&suspension);
        let mut s = Self {
            centroid_m,
            suspension,
            contact,
            options,
            lu: SquareLu::new(),
            square_engines: Vec::new(),
            load_point_m: None,
            last_evaluations: 0,
            last_set_changes: 0,
            work: Workspace::new(),
        };
        s.rebuild();
        s
    }

    fn rebuild(&mut self) {
        self.square_engines.clear();
        self.lu.invalidate();
    }

    /// The suspension.
    pub fn suspension(&self) -> &S {
        &self.suspension
    }

    /// The contact model.
    pub fn contact_model(&self) -> ContactModel {
        self.contact
    }

    /// The options.
    pub fn options(&self) -> &SettleOptions {
        &self.options
    }

    /// Where the vehicle's weight acts, body frame, m: the point whose height the active set's
    /// choices lower (see [`settle`](Self::settle)). By default the centroid of the wheel
    /// centres at zero joint angles; give the centre of mass when it is known.
    pub fn load_point_m(&self) -> Vector3<f64> {
        self.load_point_m.unwrap_or(self.centroid_m)
    }

    /// The centroid of the wheel centres at zero joint angles, body frame, m.
    fn centroid(suspension: &S) -> Vector3<f64> {
        let mut frames = [WheelFrame::ZERO; MAX_WHEELS];
        suspension.wheel_frames(&[0.0; MAX_JOINTS], &[0.0; MAX_WHEELS], &mut frames);
        let n = suspension.wheel_count().clamp(1, MAX_WHEELS);
        frames
            .iter()
            .take(n)
            .map(|f| f.centre_m)
            .sum::<Vector3<f64>>()
            / n as f64
    }

    /// Sets the load point (see [`load_point_m`](Self::load_point_m)), body frame, m; the
    /// centre of mass is the physical choice.
    ///
    /// # Errors
    /// [`SettleError::NonFinite`] for a non-finite coordinate (the load point is unchanged).
    pub fn set_load_point_m(&mut self, body_m: Vector3<f64>) -> Result<(), SettleError> {
        if let Some(v) = body_m.iter().find(|v| !v.is_finite()) {
            return Err(SettleError::NonFinite {
                what: "load point",
                value: *v,
            });
        }
        self.load_point_m = Some(body_m);
        Ok(())
    }

    /// Replaces the options (rebuilds the solver; allocates only for unusual system sizes).
    pub fn set_options(&mut self, options: SettleOptions) {
        self.options = options;
        self.rebuild();
    }

    /// Residual evaluations (one contact computation per wheel each) used by the last call to
    /// [`settle`](Self::settle).
    pub fn last_evaluations(&self) -> usize {
        self.last_evaluations
    }

    /// Changes of the active set (a joint locking at its limit, a wheel lifting or touching
    /// down) made by the last call to [`settle`](Self::settle): 0 when every wheel touches and
    /// no joint reaches its limit, and 0 when a warm start's set still holds.
    pub fn last_set_changes(&self) -> usize {
        self.last_set_changes
    }

    /// The contact residuals and their analytic Jacobian at `state`, for the vehicle at `pose`
    /// with the given steering angles (one per wheel, or empty for all zero).
    ///
    /// # Errors
    /// As [`settle`](Self::settle) for invalid inputs, a wheel off the terrain, or a failed rim
    /// search.
    pub fn evaluate<T: Terrain + ?Sized>(
        &self,
        terrain: &T,
        pose: PlanarPose,
        state: &SuspensionState,
        steering_rad: &[f64],
    ) -> Result<Evaluation, SettleError> {
        self.validate()?;
        check_pose(&pose)?;
        if !state.is_finite() {
            return Err(SettleError::NonFinite {
                what: "state",
                value: f64::NAN,
            });
        }
        let steering = self.steering(steering_rad)?;
        let mut work = Workspace::new();
        let terrain: &dyn Terrain = &terrain;
        work.evaluate(
            &self.suspension,
            terrain,
            self.contact,
            &self.options,
            &pose,
            state,
            &steering,
        )
        .map_err(|f| self.failure(f))?;
        Ok(work.evaluation())
    }

    /// How the settled configuration moves with its pose and steering: the derivatives of
    /// `(z, roll, pitch, coordinates…)` — and of the joint angles — with respect to the pose's
    /// x, y and yaw and to each wheel's steering angle, at `configuration` (a converged result
    /// of [`settle`](Self::settle) with this settler's suspension and contact model;
    /// `steering_rad` as given to that settle).
    ///
    /// By the implicit function theorem on the contact system `e(u, pose, δ) = 0`:
    /// `du/dpose = −(∂e/∂u)⁻¹ ∂e/∂pose`, with `∂e/∂u` the settle's analytic Jacobian and
    /// `∂e_i/∂pose = N_i·∂q_i/∂pose` from the same rigid-motion kinematics (`N_i` the terrain
    /// gradient normal at the contact; for the disc model the envelope theorem removes the rim
    /// angle, as in the settle). The contacts are found again at the configuration (starting
    /// from its own, about one terrain sample per wheel; a hand-made configuration from
    /// [`Configuration::from_state`] has none and starts from the wheels' lowest points), so
    /// the terrain normals are sampled at the contacts (the rim searches run to 1e-9 m here,
    /// or the settle's `contact_tolerance_m` if tighter). No allocation.
    ///
    /// The system is the configuration's active set (see [`settle`](Self::settle)): only the
    /// touching wheels' equations take part, and a joint locked at its limit keeps it (its
    /// derivative is zero; the coordinate it fixes leaves the unknowns). That is the derivative
    /// while the set holds; at a pose where it changes (a wheel just touching, a joint just
    /// reaching its stop) the settled configuration has a kink and this is its one-sided
    /// derivative on the configuration's side. A hand-made configuration (no set) is taken with
    /// every wheel touching (a rigid chassis with more than 3 wheels: the three the settle
    /// would start from).
    ///
    /// # Errors
    /// As [`evaluate`](Self::evaluate); [`SettleError::InvalidSuspension`] for a configuration
    /// of another suspension; [`SettleError::SingularContactJacobian`] where the derivatives do
    /// not exist.
    pub fn sensitivity<T: Terrain + ?Sized>(
        &self,
        terrain: &T,
        configuration: &Configuration,
        steering_rad: &[f64],
    ) -> Result<Sensitivity, SettleError> {
        self.validate()?;
        let pose = configuration.pose();
        check_pose(&pose)?;
        if configuration.joints().len() != self.suspension.joint_names().len() {
            return Err(SettleError::InvalidSuspension {
                reason: "the configuration has another joint count than this suspension; pass a configuration this settler settled",
            });
        }
        let state = SuspensionState::from_configuration(configuration, &self.suspension);
        if !state.is_finite() {
            return Err(SettleError::NonFinite {
                what: "configuration",
                value: f64::NAN,
            });
        }
        let steering = self.steering(steering_rad)?;
        let mut work = Workspace::new();
        let rows = self.suspension.wheel_count().min(MAX_WHEELS);
        let same_model = configuration.contacts().len() == rows
            && configuration.contact_model == Some(self.contact);
        // Find the contacts again, starting from the configuration's own: its stored normals
        // may come from a tangent plane sampled up to `contact_tolerance_m` away (see
        // `SettleOptions`), which would cost ~1e-6 of relative accuracy here.
        for (i, rim) in work.rim.iter_mut().enumerate().take(rows) {
            if let (true, Some(c)) = (same_model, configuration.contacts.get(i)) {
                *rim = RimStart {
                    angle: configuration.contact_angles.get(i).copied().unwrap_or(0.0),
                    normal: Some(c.normal),
                    slope: configuration.warm.slopes.get(i).copied().unwrap_or(0.0),
                    angle_sin_cos: configuration.warm.sin_cos.get(i).copied(),
                    point_xy: Some((c.point.x, c.point.y)),
                    plane: None,
                };
            }
        }
        let terrain: &dyn Terrain = &terrain;
        // Rim searches to 1e-9 m (or the settle's tighter tolerance): the derivatives' accuracy
        // is about the terrain curvature times the distance of the sampled normal from the
        // exact contact.
        let options = SettleOptions {
            contact_tolerance_m: self.options.contact_tolerance_m.min(1e-9),
            ..self.options
        };
        work.evaluate(
            &self.suspension,
            terrain,
            self.contact,
            &options,
            &pose,
            &state,
            &steering,
        )
        .map_err(|f| self.failure(f))?;
        let cols = 3 + work.coords;
        let inputs = 3 + rows;
        // The configuration's active set: touching wheels are the rows, locked joints drop
        // their coordinate (its derivative is zero), lifted wheels drop out.
        let joints = self.suspension.joint_names().len();
        let set = configuration
            .active
            .filter(|s| s.fits(rows, joints, cols))
            .unwrap_or_else(|| self.default_set(&steering));
        // Every wheel touching, no lock, as many wheels as unknowns: the plain system.
        let reduction = if rows == cols && set == ActiveSet::all_contacts(rows) {
            None
        } else {
            Some(
                Reduction::new(&set, &self.suspension, cols)
                    .filter(|r| r.rows().len() == r.free_count())
                    .ok_or(SettleError::SingularContactJacobian)?,
            )
        };
        let free = reduction.as_ref().map_or(cols, |r| r.free_count());
        let mut a = [[0.0; MAX_UNKNOWNS]; MAX_UNKNOWNS];
        let mut b = [[0.0; SENSITIVITY_INPUTS]; MAX_UNKNOWNS];
        for (k, (ar, br)) in a.iter_mut().zip(b.iter_mut()).enumerate().take(free) {
            let i = reduction
                .as_ref()
                .map_or(Some(k), |r| r.rows().get(k).copied())
                .unwrap_or(0);
            let row = work.jacobian_row(i);
            *ar = match &reduction {
                None => row,
                Some(r) => r.reduce_row(&row),
            };
            let (d_pose, d_steer) = work.pose_row(i, self.contact);
            br[..3].copy_from_slice(&d_pose);
            if let Some(v) = br.get_mut(3 + i) {
                *v = d_steer;
            }
        }
        if !solve_in_place(&mut a, &mut b, free, inputs) {
            return Err(SettleError::SingularContactJacobian);
        }
        let joint_count = self.suspension.joint_names().len().min(MAX_JOINTS);
        let derivative = |input: usize| {
            // du = −(∂e/∂u)⁻¹ ∂e/∂input (with locks: on the free unknowns, expanded through
            // the eliminated ones).
            let expanded = reduction.as_ref().map(|r| {
                let mut dw = [0.0; MAX_UNKNOWNS];
                for (d, row) in dw.iter_mut().zip(&b).take(free) {
                    *d = -row.get(input).copied().unwrap_or(0.0);
                }
                r.expand_derivative(&dw)
            });
            let column = |j: usize| match &expanded {
                None => -b.get(j).and_then(|r| r.get(input)).copied().unwrap_or(0.0),
                Some(du) => du.get(j).copied().unwrap_or(0.0),
            };
            let mut d = StateDerivative {
                z: column(0),
                roll: column(1),
                pitch: column(2),
                coordinate_count: work.coords,
                joint_count,
                ..StateDerivative::ZERO
            };
            for (k, c) in d.coordinates.iter_mut().enumerate().take(work.coords) {
                *c = column(3 + k);
            }
            d.joints = self.suspension.joint_rates(&d.coordinates);
            d
        };
        let mut steering_derivatives = [StateDerivative::ZERO; MAX_WHEELS];
        for (i, d) in steering_derivatives.iter_mut().enumerate().take(rows) {
            *d = derivative(3 + i);
        }
        Ok(Sensitivity {
            x: derivative(0),
            y: derivative(1),
            yaw: derivative(2),
            max_residual: work.max_abs_residual(&set),
            steering: steering_derivatives,
            wheel_count: rows,
        })
    }

    /// Settles the vehicle at `pose` on `terrain`.
    ///
    /// `seed` is a previous configuration to start from (warm start; the forward simulator
    /// passes the previous step's; a seed this settler settled also carries how its unknowns
    /// move with the pose, and the solve starts from that first-order prediction at `pose`,
    /// whose residual is second order in the move: along a path of 2.5 cm steps one Newton step
    /// then reaches the tolerance) or `None` to start from the terrain's best-fit plane under
    /// the wheels with the suspension at zero joint angles. `steering_rad` holds one steering
    /// angle per wheel in [`Suspension::wheel_names`] order (0 for fixed wheels), or is empty for
    /// all zero.
    ///
    /// # Joint limits and lifted wheels: the active set
    /// The solve holds an *active set* of equations, as many as unknowns: the touching wheels'
    /// contacts (gap = 0) and the joints locked at a limit (angle = bound, its coordinate
    /// eliminated, so the joint sits exactly there). Every other wheel is free (gap ≥ 0) and
    /// every other joint within its limits. Newton solves the set's (reduced) system; then the
    /// most violated inequality — a free joint beyond its limit (first), else a free wheel below
    /// the terrain by more than the tolerance — enters the set, and the equation that leaves is
    /// chosen by a dual-simplex ratio test on the linearisation at the solution: among the
    /// equations whose release lets the entering one be met with the released gap or joint
    /// margin opening (≥ 0), the one whose load vanishes first, the loads being the contact
    /// and lock reactions `λ` of a unit weight at the load point ([`load_point_m`](Self::load_point_m);
    /// `Gᵀλ = ∂z_load/∂u`, `G` the set's constraint gradients). The loop repeats until every gap is ≥ 0 and every joint
    /// within its limits, at most [`MAX_ACTIVE_SET_CHANGES`] times. The start is the seed's set
    /// (a warm start re-solves the same set: along a path no search is repeated), else every
    /// wheel touching (a rigid chassis with more than 3 wheels: the three wheels whose triangle
    /// best contains the load point, seen from above). The result's
    /// [`Configuration::wheel_in_contact`], [`Configuration::wheel_gap_m`] and
    /// [`Configuration::joint_at_limit`] report the set; `max_residual` is over the touching
    /// wheels. With [`SettleOptions::check_joint_limits`] false no joint is ever locked.
    ///
    /// When no joint reaches its limit on a suspension with as many unknowns as wheels (Rocky
    /// 7), the set is every wheel and the solve is exactly the plain one.
    ///
    /// # Errors
    /// [`SettleError`]: non-finite inputs, a steering slice of the wrong length, a seed of
    /// another suspension, a wheel off the terrain, no convergence (with the best configuration
    /// found), a joint that must pass its limit with no wheel able to lift
    /// ([`SettleError::JointLimit`]), an active set that does not settle
    /// ([`SettleError::ActiveSetNotSettled`]), or an unusable suspension.
    pub fn settle<T: Terrain + ?Sized>(
        &mut self,
        terrain: &T,
        pose: PlanarPose,
        seed: Option<&Configuration>,
        steering_rad: &[f64],
    ) -> Result<Configuration, SettleError> {
        self.last_evaluations = 0;
        self.last_set_changes = 0;
        self.validate()?;
        check_pose(&pose)?;
        let steering = self.steering(steering_rad)?;
        let (rows, cols) = (
            self.suspension.wheel_count(),
            3 + self.suspension.coordinate_count(),
        );
        let joint_count = self.suspension.joint_names().len();
        let terrain: &dyn Terrain = &terrain;

        // The seed's pose and its first-order rates, for the prediction below.
        let mut seed_motion: Option<(PlanarPose, [[f64; 3]; MAX_UNKNOWNS])> = None;
        let (state, seed_set) = match seed {
            Some(seed) => {
                if seed.joints().len() != self.suspension.joint_names().len() {
                    return Err(SettleError::InvalidSuspension {
                        reason: "the seed configuration has another joint count than this suspension; seed with a configuration of the same suspension",
                    });
                }
                let state = SuspensionState::from_configuration(seed, &self.suspension);
                if !state.is_finite() {
                    return Err(SettleError::NonFinite {
                        what: "seed configuration",
                        value: f64::NAN,
                    });
                }
                // Rim searches start from the seed's contacts: their angles (with their sin and
                // cos), the terrain normals found there (seen in the wheels' new frames), the
                // searches' secant slopes and the contact points.
                let same_model =
                    seed.contacts().len() == rows && seed.contact_model == Some(self.contact);
                for (i, rim) in self.work.rim.iter_mut().enumerate() {
                    *rim = match (same_model, seed.contacts.get(i)) {
                        (true, Some(c)) => RimStart {
                            angle: seed.contact_angles.get(i).copied().unwrap_or(0.0),
                            normal: Some(c.normal),
                            slope: seed.warm.slopes.get(i).copied().unwrap_or(0.0),
                            angle_sin_cos: seed.warm.sin_cos.get(i).copied(),
                            point_xy: Some((c.point.x, c.point.y)),
                            // The pose moved: the seed's tangent planes are not reused.
                            plane: None,
                        },
                        _ => RimStart::LOWEST,
                    };
                }
                seed_motion = seed
                    .warm
                    .pose_rates
                    .filter(|_| same_model)
                    .map(|r| (seed.pose, r));
                (state, seed.active.filter(|_| same_model))
            }
            None => {
                let (state, normals) = self.cold_guess(terrain, &pose, &steering)?;
                // The terrain normal under each wheel centre predicts its contact's rim angle.
                for (rim, n) in self.work.rim.iter_mut().zip(normals) {
                    *rim = RimStart {
                        angle: 0.0,
                        normal: Some(n),
                        slope: 0.0,
                        angle_sin_cos: Some((0.0, 1.0)),
                        point_xy: None,
                        plane: None,
                    };
                }
                (state, None)
            }
        };

        let mut initial = [0.0; MAX_UNKNOWNS];
        initial[0] = state.z;
        initial[1] = state.roll;
        initial[2] = state.pitch;
        for (p, c) in initial.iter_mut().skip(3).zip(state.coordinates) {
            *p = c;
        }
        let default_set = self.default_set(&steering);
        let check_limits = self.options.check_joint_limits;
        let seed_set = seed_set
            .filter(|s| s.fits(rows, joint_count, cols) && (check_limits || !s.has_locks()));
        let mut set = seed_set.unwrap_or(default_set);
        // A seed that knows how its unknowns move with the pose starts the solve from the
        // first-order prediction (its error is second order in the pose's move instead of first).
        if let (Some((seed_pose, rates)), Some(_)) = (seed_motion, seed_set) {
            predict(&mut initial, &rates, &seed_pose, &pose, cols);
        }
        // A seed's set that no longer solves is dropped once for the default one.
        let mut may_restart = set != default_set;
        let mut params = initial;
        let (mut iterations, mut changes) = (0, 0);
        loop {
            let outcome = self.solve_set(terrain, pose, &steering, &set, &mut params)?;
            self.last_evaluations += outcome.evaluations;
            iterations += outcome.iterations;
            let final_state = outcome.state;
            if let Some(reason) = outcome.reason {
                if may_restart {
                    may_restart = false;
                    set = default_set;
                    params = initial;
                    continue;
                }
                let configuration = self.configuration(&pose, &final_state, iterations, &set);
                self.last_set_changes = changes;
                return Err(SettleError::NotConverged {
                    max_residual: configuration.max_residual,
                    best: Box::new(configuration),
                    reason,
                });
            }
            let configuration = self.configuration(&pose, &final_state, iterations, &set);
            let Some(entering) = self.violation(&configuration, &set) else {
                // Every gap ≥ 0 and every joint within its limits; now the other half of the
                // complementarity: no touching wheel may pull on the ground (nor a stop on its
                // joint). A negative reaction releases that constraint, and the first margin
                // the released motion closes takes its place.
                if changes < MAX_ACTIVE_SET_CHANGES
                    && let Some((leaving, entering)) = self.pulling(&set, &configuration, cols)
                {
                    set = set.without(leaving).with(entering);
                    changes += 1;
                    continue;
                }
                self.last_set_changes = changes;
                let mut configuration = configuration;
                configuration.warm.pose_rates = self.pose_rates(&set, cols).or_else(|| {
                    seed_motion
                        .filter(|_| Some(set) == seed_set)
                        .map(|(_, r)| r)
                });
                return Ok(configuration);
            };
            let leaving = if changes < MAX_ACTIVE_SET_CHANGES {
                self.leaving(&set, entering, cols)
            } else {
                None
            };
            let Some(leaving) = leaving else {
                self.last_set_changes = changes;
                return Err(match entering {
                    Constraint::Lock { joint, .. } if changes < MAX_ACTIVE_SET_CHANGES => {
                        let limit = self.suspension.joint_limits().get(joint).copied();
                        SettleError::JointLimit {
                            joint: self
                                .suspension
                                .joint_names()
                                .get(joint)
                                .copied()
                                .unwrap_or("?"),
                            angle_rad: configuration
                                .joints()
                                .get(joint)
                                .copied()
                                .unwrap_or(f64::NAN),
                            min_rad: limit.map_or(f64::NAN, |l| l.min_rad),
                            max_rad: limit.map_or(f64::NAN, |l| l.max_rad),
                            configuration: Box::new(configuration),
                        }
                    }
                    _ => SettleError::ActiveSetNotSettled {
                        changes,
                        best: Box::new(configuration),
                    },
                });
            };
            set = set.without(leaving).with(entering);
            changes += 1;
        }
    }

    /// One Newton solve of `set`'s system from `params` (all unknowns; left at the solution,
    /// the workspace holding every wheel's contact there).
    fn solve_set(
        &mut self,
        terrain: &dyn Terrain,
        pose: PlanarPose,
        steering: &[f64; MAX_WHEELS],
        set: &ActiveSet,
        params: &mut [f64; MAX_UNKNOWNS],
    ) -> Result<SetOutcome, SettleError> {
        let (rows, cols) = (
            self.suspension.wheel_count(),
            3 + self.suspension.coordinate_count(),
        );
        let plain = rows == cols && *set == ActiveSet::all_contacts(rows);
        let reduction = if plain {
            None
        } else {
            Some(
                Reduction::new(set, &self.suspension, cols)
                    .filter(|r| r.rows().len() == r.free_count())
                    .ok_or(SettleError::InvalidSuspension {
                        reason: "the locked joints' equations are dependent or do not move any coordinate; give joints that each depend on the coordinates through their own combination",
                    })?,
            )
        };
        let mut problem = ContactProblem {
            suspension: &self.suspension,
            terrain,
            contact: self.contact,
            options: &self.options,
            pose,
            steering,
            work: &mut self.work,
            reduction: reduction.as_ref(),
        };
        let (termination, iterations, evaluations) = match &reduction {
            None => {
                // The plain square system: the settle's own Newton iteration, which keeps the
                // last step's LU factors for the contact reactions.
                let mut max_step = [0.5; MAX_UNKNOWNS];
                max_step[0] = 0.25;
                let settings = square::Settings {
                    n: cols,
                    tolerance: self.options.tolerance_m,
                    max_iterations: self.options.max_iterations,
                    max_backtracks: self.options.max_step_halvings,
                    max_step,
                };
                self.lu.invalidate();
                match square::solve(&mut problem, &settings, params, &mut self.lu) {
                    Ok(o) => (o.termination, o.iterations, o.evaluations),
                    Err(square::Start::Failed(f)) => return Err(self.failure(f)),
                    Err(square::Start::NonFinite(value)) => {
                        return Err(SettleError::NonFinite {
                            what: "initial guess",
                            value,
                        });
                    }
                }
            }
            Some(r) => {
                self.lu.invalidate();
                let size = r.free_count();
                let index = match self.square_engines.iter().position(|(n, _)| *n == size) {
                    Some(i) => Some(i),
                    None => Engine::build(size, size, &self.options).map(|e| {
                        self.square_engines.push((size, e));
                        self.square_engines.len() - 1
                    }),
                };
                let Some(engine) = index
                    .and_then(|i| self.square_engines.get_mut(i))
                    .map(|(_, e)| e)
                else {
                    return Err(SettleError::InvalidOptions {
                        field: "tolerance_m",
                        value: self.options.tolerance_m,
                        hint: "the Newton solver rejected the options; give positive finite tolerances",
                    });
                };
                let mut p = r.reduce(params);
                let outcome = engine.solve(&mut problem, &mut p);
                *params = r.full(&p);
                match outcome {
                    Some(Ok(report)) => (
                        report.termination,
                        report.iterations,
                        report.residual_evaluations,
                    ),
                    Some(Err(SolveError::InitialEvaluation(f))) => return Err(self.failure(f)),
                    Some(Err(SolveError::Jacobian { source, .. })) => {
                        return Err(self.failure(source));
                    }
                    Some(Err(SolveError::NonFiniteInitialPoint { value, .. })) => {
                        return Err(SettleError::NonFinite {
                            what: "initial guess",
                            value,
                        });
                    }
                    Some(Err(_)) | None => {
                        return Err(SettleError::InvalidSuspension {
                            reason: "the suspension's sizes changed after the settler was built; build a new Settler",
                        });
                    }
                }
            }
        };
        let final_state = state_from_params(params.get(..cols).unwrap_or(&[]));
        // On convergence the best iterate is the last evaluated point; otherwise evaluate it
        // again to report its contacts.
        let reevaluated =
            (termination != Termination::Converged).then(|| problem.evaluate_state(&final_state));
        if let Some(Err(f)) = reevaluated {
            return Err(self.failure(f));
        }
        let equations = reduction.as_ref().map_or(rows, |r| r.rows().len());
        let unknowns = reduction.as_ref().map_or(cols, |r| r.free_count());
        let least_squares_minimum = equations > unknowns
            && matches!(
                termination,
                Termination::LocalMinimum | Termination::Stalled
            );
        let reason = match termination {
            Termination::Converged => None,
            _ if least_squares_minimum => None,
            Termination::IterationLimit => Some(StopReason::MaxIterations),
            Termination::SingularJacobian => Some(StopReason::SingularJacobian),
            Termination::LocalMinimum => Some(StopReason::LocalMinimum),
            Termination::Stalled | Termination::Diverging => Some(StopReason::LineSearchFailed),
            Termination::NonFiniteResidual | Termination::NonFiniteJacobian => {
                Some(StopReason::NonFinite)
            }
        };
        Ok(SetOutcome {
            state: final_state,
            iterations,
            evaluations: evaluations + usize::from(reevaluated.is_some()),
            reason,
        })
    }

    /// The set a settle starts from without a seed's: every wheel touching when there are as
    /// many wheels as unknowns; for a rigid chassis with more wheels, the three whose triangle
    /// (seen from above, at zero coordinates) best contains the load point — largest
    /// smallest barycentric coordinate; otherwise the first `unknowns` wheels.
    fn default_set(&self, steering: &[f64; MAX_WHEELS]) -> ActiveSet {
        let (rows, cols) = (
            self.suspension.wheel_count().min(MAX_WHEELS),
            3 + self.suspension.coordinate_count(),
        );
        if rows <= cols {
            return ActiveSet::all_contacts(rows);
        }
        if cols != 3 {
            return ActiveSet::all_contacts(cols);
        }
        let mut frames = [WheelFrame::ZERO; MAX_WHEELS];
        self.suspension
            .wheel_frames(&[0.0; MAX_JOINTS], steering, &mut frames);
        let load = self.load_point_m();
        let xy: [(f64, f64); MAX_WHEELS] =
            std::array::from_fn(|i| (frames[i].centre_m.x - load.x, frames[i].centre_m.y - load.y));
        let cross = |a: (f64, f64), b: (f64, f64)| a.0 * b.1 - a.1 * b.0;
        let mut best = (f64::NEG_INFINITY, ActiveSet::all_contacts(3));
        for i in 0..rows {
            for j in i + 1..rows {
                for k in j + 1..rows {
                    let (a, b, c) = (xy[i], xy[j], xy[k]);
                    let d = cross((b.0 - a.0, b.1 - a.1), (c.0 - a.0, c.1 - a.1));
                    if d.abs() <= 1e-12 {
                        continue;
                    }
                    // Barycentric coordinates of the load point.
                    let score = (cross(b, c) / d).min(cross(c, a) / d).min(cross(a, b) / d);
                    if score > best.0 {
                        best = (
                            score,
                            ActiveSet {
                                contacts: (1 << i) | (1 << j) | (1 << k),
                                at_min: 0,
                                at_max: 0,
                            },
                        );
                    }
                }
            }
        }
        best.1
    }

    /// The most violated inequality outside `set` at `state` (whose contacts are the
    /// workspace's): a free joint beyond its limit by more than [`JOINT_LIMIT_SLACK_RAD`]
    /// (when limits are checked), else a free wheel more than the tolerance below the terrain.
    fn violation(&self, configuration: &Configuration, set: &ActiveSet) -> Option<Constraint> {
        // The configuration flags every joint at or beyond a limit: only those are looked at.
        let locked = set.at_min | set.at_max;
        if self.options.check_joint_limits && configuration.joints_at_limit & !locked != 0 {
            let mut worst = (JOINT_LIMIT_SLACK_RAD, None);
            for (k, (limit, angle)) in self
                .suspension
                .joint_limits()
                .iter()
                .zip(configuration.joints())
                .enumerate()
            {
                if set.lock(k).is_some() {
                    continue;
                }
                for (excess, upper) in [
                    (angle - limit.max_rad, true),
                    (limit.min_rad - angle, false),
                ] {
                    if excess > worst.0 {
                        worst = (excess, Some(Constraint::Lock { joint: k, upper }));
                    }
                }
            }
            if worst.1.is_some() {
                return worst.1;
            }
        }
        let rows = self.work.rows;
        if set.contacts == ActiveSet::all_contacts(rows).contacts {
            return None;
        }
        let mut worst = (self.options.tolerance_m, None);
        for (i, w) in self.work.wheels.iter().enumerate().take(rows) {
            if !set.touches(i) && -w.contact.residual > worst.0 {
                worst = (-w.contact.residual, Some(Constraint::Contact(i)));
            }
        }
        worst.1
    }

    /// The quasi-static reactions of `set`'s constraints at the workspace's last evaluation:
    /// the multipliers λ of `∇z_load = Σ λ_c ∇margin_c` (the weight, acting at the load point,
    /// balanced by the contacts' normal forces and the stops' torques; λ ≥ 0 pushes). The plain
    /// system reuses the LU factors of its last Newton step (a Jacobian a micrometre from the
    /// solution: the multipliers are good to ~1e-6 relative, plenty for their signs); other
    /// sets form the gradients. `None` for a set that is not square or singular.
    /// `du/d(x, y, yaw)` at the last solve's solution (see [`WarmStart::pose_rates`]), from the
    /// LU factors of its last Newton step; `None` off the plain system (every wheel touching,
    /// no lock) or when the solve took no step (no factors).
    fn pose_rates(&self, set: &ActiveSet, cols: usize) -> Option<[[f64; 3]; MAX_UNKNOWNS]> {
        let rows = self.work.rows;
        if rows != cols || *set != ActiveSet::all_contacts(rows) || !self.lu.is_factored() {
            return None;
        }
        let mut b = [[0.0; MAX_UNKNOWNS]; 3];
        for i in 0..rows {
            let d_pose = self.work.pose_gradient(i);
            for (column, d) in b.iter_mut().zip(d_pose) {
                column[i] = d;
            }
        }
        if !self.lu.solve_many(&mut b) {
            return None;
        }
        let mut rates = [[0.0; 3]; MAX_UNKNOWNS];
        for (c, column) in b.iter().enumerate() {
            for (rate, v) in rates.iter_mut().zip(column.iter()).take(cols) {
                rate[c] = -v;
            }
        }
        rates
            .iter()
            .take(cols)
            .all(|r| r.iter().all(|v| v.is_finite()))
            .then_some(rates)
    }

    fn reactions(
        &self,
        set: &ActiveSet,
        cols: usize,
    ) -> Option<([Constraint; MAX_UNKNOWNS], [f64; MAX_UNKNOWNS])> {
        let mut active = [Constraint::Contact(0); MAX_UNKNOWNS];
        let mut count = 0;
        for c in set.constraints() {
            *active.get_mut(count)? = c;
            count += 1;
        }
        if count != cols {
            return None;
        }
        let arm = self.work.rotation * self.load_point_m();
        let mut load = [0.0; MAX_UNKNOWNS];
        load[0] = 1.0;
        load[1] = self.work.roll_axis.cross(&arm).z;
        load[2] = self.work.pitch_axis.cross(&arm).z;
        let plain = active
            .iter()
            .take(count)
            .enumerate()
            .all(|(i, c)| *c == Constraint::Contact(i));
        if plain && self.lu.solve_transposed(&mut load) {
            return Some((active, load));
        }
        // Gᵀ λ = ∇z_load, G's rows the constraints' margin gradients.
        let mut a = [[0.0; MAX_UNKNOWNS]; MAX_UNKNOWNS];
        let mut b = [[0.0; SENSITIVITY_INPUTS]; MAX_UNKNOWNS];
        for (c, con) in active.iter().enumerate().take(count) {
            let g = self.margin_gradient(*con);
            for (r, v) in g.iter().enumerate().take(cols) {
                a[r][c] = *v;
            }
        }
        for (row, v) in b.iter_mut().zip(&load).take(cols) {
            row[0] = *v;
        }
        if !solve_in_place(&mut a, &mut b, cols, 1) {
            return None;
        }
        let mut lambda = [0.0; MAX_UNKNOWNS];
        for (l, row) in lambda.iter_mut().zip(&b).take(cols) {
            *l = row[0];
        }
        Some((active, lambda))
    }

    /// The dual step of the active set: the constraint of `set` with the most negative
    /// reaction (below −1e-6 of the largest), and the inactive one that the motion releasing it
    /// (its margin opening, every other active margin held) closes first — a lifted wheel
    /// coming down, a free joint reaching a stop. `None` when every reaction pushes, or when the
    /// released motion closes no margin (no other equilibrium nearby: the vehicle would tip
    /// over; the set is kept, and the hazards' stability margin reports it).
    fn pulling(
        &self,
        set: &ActiveSet,
        configuration: &Configuration,
        cols: usize,
    ) -> Option<(Constraint, Constraint)> {
        if self.lu.is_factored() && *set == ActiveSet::all_contacts(self.work.rows) {
            // The plain system (its set has no inactive constraint but the joint limits): a
            // cheap first look at the reactions' signs, with the last step's factors.
            let arm = self.work.rotation * self.load_point_m();
            let mut load = [0.0; MAX_UNKNOWNS];
            load[0] = 1.0;
            load[1] = self.work.roll_axis.cross(&arm).z;
            load[2] = self.work.pitch_axis.cross(&arm).z;
            if self.lu.solve_transposed(&mut load) {
                let largest = load.iter().fold(0.0_f64, |m, l| m.max(l.abs()));
                if load.iter().all(|l| *l >= -1e-6 * largest) {
                    return None;
                }
            }
        }
        let (active, lambda) = self.reactions(set, cols)?;
        let largest = lambda
            .iter()
            .take(cols)
            .fold(0.0_f64, |m, l| m.max(l.abs()));
        let (mut worst, mut leaving) = (-1e-6 * largest, None);
        for (k, l) in lambda.iter().enumerate().take(cols) {
            if *l < worst {
                worst = *l;
                leaving = Some(k);
            }
        }
        let leaving = leaving?;
        // The released motion d: G d = e_leaving.
        let mut a = [[0.0; MAX_UNKNOWNS]; MAX_UNKNOWNS];
        let mut b = [[0.0; SENSITIVITY_INPUTS]; MAX_UNKNOWNS];
        for (c, con) in active.iter().enumerate().take(cols) {
            if let Some(row) = a.get_mut(c) {
                *row = self.margin_gradient(*con);
            }
        }
        if let Some(row) = b.get_mut(leaving) {
            row[0] = 1.0;
        }
        if !solve_in_place(&mut a, &mut b, cols, 1) {
            return None;
        }
        let mut d = [0.0; MAX_UNKNOWNS];
        for (v, row) in d.iter_mut().zip(&b).take(cols) {
            *v = row[0];
        }
        let rate = |g: &[f64; MAX_UNKNOWNS]| -> f64 {
            g.iter().zip(&d).take(cols).map(|(g, d)| g * d).sum()
        };
        // First margin to close along d (the primal ratio test, linearised).
        let mut first: Option<(f64, Constraint)> = None;
        let mut consider = |margin: f64, r: f64, c: Constraint| {
            if r < -1e-12 {
                let t = margin.max(0.0) / -r;
                if first.is_none_or(|(best, _)| t < best) {
                    first = Some((t, c));
                }
            }
        };
        for i in 0..self.work.rows {
            if !set.touches(i) {
                let gap = self.work.wheels.get(i).map_or(0.0, |w| w.contact.residual);
                consider(
                    gap,
                    rate(&self.work.jacobian_row(i)),
                    Constraint::Contact(i),
                );
            }
        }
        if self.options.check_joint_limits {
            for (k, (limit, angle)) in self
                .suspension
                .joint_limits()
                .iter()
                .zip(configuration.joints())
                .enumerate()
            {
                if set.lock(k).is_some() {
                    continue;
                }
                for (margin, upper) in [
                    (limit.max_rad - angle, true),
                    (angle - limit.min_rad, false),
                ] {
                    let c = Constraint::Lock { joint: k, upper };
                    consider(margin, rate(&self.margin_gradient(c)), c);
                }
            }
        }
        let (_, entering) = first?;
        Some((*active.get(leaving)?, entering))
    }

    /// Gradient of constraint `c`'s margin (a wheel's gap, a joint's distance to its limit)
    /// with respect to the unknowns, at the workspace's last evaluation.
    fn margin_gradient(&self, c: Constraint) -> [f64; MAX_UNKNOWNS] {
        match c {
            Constraint::Contact(i) => self.work.jacobian_row(i),
            Constraint::Lock { joint, upper } => {
                let mut g = [0.0; MAX_UNKNOWNS];
                let sign = if upper { -1.0 } else { 1.0 };
                for (i, v) in g.iter_mut().skip(3).enumerate().take(self.work.coords) {
                    let mut unit = [0.0; MAX_JOINTS];
                    unit[i] = 1.0;
                    let rate = self.suspension.joint_rates(&unit);
                    *v = sign * rate.get(joint).copied().unwrap_or(0.0);
                }
                g
            }
        }
    }

    /// The equation of `set` to release for `entering`: the dual-simplex ratio test on the
    /// linearisation at the workspace's state (see [`settle`](Self::settle)). `None` when no
    /// release lets the entering inequality be met with the released margin opening.
    fn leaving(&self, set: &ActiveSet, entering: Constraint, cols: usize) -> Option<Constraint> {
        let mut active = [Constraint::Contact(0); MAX_UNKNOWNS];
        let mut count = 0;
        for c in set.constraints() {
            *active.get_mut(count)? = c;
            count += 1;
        }
        if count != cols {
            return None;
        }
        // Gᵀ [y λ] = [g_e, ∂z/∂u]: g_e = Σ y_c g_c, ∂z/∂u = Σ λ_c g_c.
        let mut a = [[0.0; MAX_UNKNOWNS]; MAX_UNKNOWNS];
        let mut b = [[0.0; SENSITIVITY_INPUTS]; MAX_UNKNOWNS];
        for (c, con) in active.iter().enumerate().take(count) {
            let g = self.margin_gradient(*con);
            for (r, v) in g.iter().enumerate().take(cols) {
                a[r][c] = *v;
            }
        }
        let ge = self.margin_gradient(entering);
        // ∂(height of the load point P)/∂u: 1 for z, (axis × R·P)_z for roll and pitch.
        let arm = self.work.rotation * self.load_point_m();
        let load = [
            1.0,
            self.work.roll_axis.cross(&arm).z,
            self.work.pitch_axis.cross(&arm).z,
        ];
        for (r, v) in ge.iter().enumerate().take(cols) {
            b[r][0] = *v;
            b[r][1] = load.get(r).copied().unwrap_or(0.0);
        }
        if !solve_in_place(&mut a, &mut b, cols, 2) {
            return None;
        }
        let scale = b.iter().take(cols).fold(0.0_f64, |m, r| m.max(r[0].abs()));
        let mut best: Option<(f64, f64, Constraint)> = None;
        for (con, r) in active.iter().zip(&b).take(count) {
            let (y, load) = (r[0], r[1]);
            if y.is_nan() || y <= 1e-9 * scale {
                continue;
            }
            let ratio = load.max(0.0) / y;
            let better = match best {
                None => true,
                Some((q, yb, _)) => ratio < q || (ratio == q && y > yb),
            };
            if better {
                best = Some((ratio, y, *con));
            }
        }
        best.map(|(_, _, c)| c)
    }

    fn validate(&self) -> Result<(), SettleError> {
        let s = &self.suspension;
        let (wheels, coords, joints) =
            (s.wheel_count(), s.coordinate_count(), s.joint_names().len());
        let reason = if wheels == 0 || wheels > MAX_WHEELS {
            "wheel_count() must be between 1 and MAX_WHEELS"
        } else if s.wheel_names().len() != wheels {
            "wheel_names() must have wheel_count() entries"
        } else if coords > MAX_JOINTS || joints > MAX_JOINTS {
            "coordinate_count() and the joint count must be at most MAX_JOINTS"
        } else if s.joint_limits().len() != joints {
            "joint_limits() must have one entry per joint name"
        } else if 3 + coords > wheels {
            "fewer wheels than unknowns (3 + coordinate_count()): the configuration is under-determined"
        } else {
            ""
        };
        if !reason.is_empty() {
            return Err(SettleError::InvalidSuspension { reason });
        }
        self.options.validate()
    }

    fn steering(&self, steering_rad: &[f64]) -> Result<[f64; MAX_WHEELS], SettleError> {
        let wheels = self.suspension.wheel_count();
        let mut out = [0.0; MAX_WHEELS];
        if steering_rad.is_empty() {
            return Ok(out);
        }
        if steering_rad.len() != wheels {
            return Err(SettleError::SteeringLength {
                got: steering_rad.len(),
                wheels,
            });
        }
        for (o, s) in out.iter_mut().zip(steering_rad) {
            if !s.is_finite() {
                return Err(SettleError::NonFinite {
                    what: "steering angle",
                    value: *s,
                });
            }
            *o = *s;
        }
        Ok(out)
    }

    fn wheel_name(&self, i: usize) -> &'static str {
        self.suspension.wheel_names().get(i).copied().unwrap_or("?")
    }

    fn failure(&self, f: EvalFailure) -> SettleError {
        match f.failure {
            ContactFailure::Terrain(source) => SettleError::OffTerrain {
                wheel: self.wheel_name(f.wheel),
                source,
            },
            ContactFailure::NonFinite(value) => SettleError::NonFinite {
                what: "terrain sample (height or gradient)",
                value,
            },
            ContactFailure::Search => SettleError::ContactSearchFailed {
                wheel: self.wheel_name(f.wheel),
            },
        }
    }

    /// Cold start: zero coordinates, attitude of the least-squares plane through the terrain
    /// under the wheels, altitude that puts the wheels' lowest points on it on average.
    fn cold_guess(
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

    /// The configuration at `state`, whose contacts are the workspace's last evaluation.
    fn configuration(
        &self,
        pose: &PlanarPose,
        state: &SuspensionState,
        iterations: usize,
        set: &ActiveSet,
    ) -> Configuration {
        let mut joints = self.suspension.joints_from_coordinates(&state.coordinates);
        for j in joints.iter_mut() {
            *j = wrap_angle(*j);
        }
        // Locked joints, and any joint at or beyond a limit (e.g. coupled to a locked one).
        let mut joints_at_limit = set.at_min | set.at_max;
        for (k, (limit, angle)) in self
            .suspension
            .joint_limits()
            .iter()
            .zip(joints)
            .enumerate()
            .take(16)
        {
            let inside = (limit.min_rad < angle) & (angle < limit.max_rad);
            joints_at_limit |= u16::from(!inside) << k;
        }
        let w = &self.work;
        let mut contacts = [WheelContact::NONE; MAX_WHEELS];
        let mut angles = [0.0; MAX_WHEELS];
        let mut angle_sin_cos = [(0.0, 1.0); MAX_WHEELS];
        for (((c, a), sc), (e, rim)) in contacts
            .iter_mut()
            .zip(angles.iter_mut())
            .zip(angle_sin_cos.iter_mut())
            .zip(w.wheels.iter().zip(&w.rim))
            .take(w.rows)
        {
            *c = e.wheel_contact();
            *a = e.contact.angle;
            // The rim start of the last evaluation holds the (sin, cos) of its contact angle.
            if let Some(v) = rim.angle_sin_cos {
                *sc = v;
            }
        }
        Configuration {
            pose: *pose,
            z: state.z,
            roll: wrap_angle(state.roll),
            pitch: wrap_angle(state.pitch),
            iterations,
            max_residual: w.max_abs_residual(set),
            joints,
            joint_count: self.suspension.joint_names().len().min(MAX_JOINTS),
            contacts,
            contact_angles: angles,
            warm: WarmStart {
                slopes: w.slopes,
                sin_cos: angle_sin_cos,
                pose_rates: None,
            },
            wheel_count: w.rows,
            contact_model: Some(self.contact),
            active: Some(*set),
            touch_tolerance_m: self.options.tolerance_m,
            joints_at_limit,
        }
    }
}

/// Moves the unknowns `u` (z, roll, pitch, coordinates…) of a configuration settled at `from`
/// to their first-order prediction at `to`, `u + (du/dpose)·Δpose` (the yaw's change wrapped).
/// A prediction that moves z by more than 0.25 m or an angle by more than 0.5 rad (the settle's
/// trust limits per Newton step) is scaled down to them: far from the seed it is no better
/// than the seed itself.
fn predict(
    u: &mut [f64; MAX_UNKNOWNS],
    rates: &[[f64; 3]; MAX_UNKNOWNS],
    from: &PlanarPose,
    to: &PlanarPose,
    cols: usize,
) {
    let d = [to.x - from.x, to.y - from.y, wrap_angle(to.yaw - from.yaw)];
    let mut du = [0.0; MAX_UNKNOWNS];
    let mut scale = 1.0_f64;
    for (j, (out, r)) in du.iter_mut().zip(rates).enumerate().take(cols) {
        *out = r[0] * d[0] + r[1] * d[1] + r[2] * d[2];
        let limit = if j == 0 { 0.25 } else { 0.5 };
        if out.abs() > limit {
            scale = scale.min(limit / out.abs());
        }
    }
    if !du.iter().all(|v| v.is_finite()) {
        return;
    }
    for (v, d) in u.iter_mut().zip(du).take(cols) {
        *v += scale * d;
    }
}

fn check_pose(pose: &PlanarPose) -> Result<(), SettleError> {
    for (what, value) in [
        ("pose.x", pose.x),
        ("pose.y", pose.y),
        ("pose.yaw", pose.yaw),
    ] {
        if !value.is_finite() {
            return Err(SettleError::NonFinite { what, value });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ContactModel, RockerBogie};

    /// The first-order rates a settle keeps for its warm starts are the implicit function
    /// theorem's derivatives: they agree with [`Settler::sensitivity`], which finds the
    /// contacts again (to 1e-9 m) and solves its own system at the solution.
    #[test]
    fn the_kept_pose_rates_are_the_sensitivity() {
        let terrain = roughtraj_testkit::oracle_waves().expect("valid waves");
        let mut settler = Settler::new(
            RockerBogie::rocky7(),
            ContactModel::Disc,
            SettleOptions::default(),
        );
        let mut seed = None;
        for k in 0..8 {
            let pose = PlanarPose {
                x: -0.6 + 0.1 * f64::from(k),
                y: 0.2 - 0.05 * f64::from(k),
                yaw: 0.4 + 0.02 * f64::from(k),
            };
            let c = settler
                .settle(&terrain, pose, seed.as_ref(), &[])
                .expect("settles");
            let rates = c.warm.pose_rates.expect("the settle took a Newton step");
            let s = settler.sensitivity(&terrain, &c, &[]).expect("derivatives");
            for (axis, d) in [&s.x, &s.y, &s.yaw].into_iter().enumerate() {
                let expected = [d.z, d.roll, d.pitch]
                    .into_iter()
                    .chain(d.coordinates().iter().copied());
                for (j, e) in expected.enumerate() {
                    let got = rates[j][axis];
                    assert!(
                        (got - e).abs() <= 1e-5 * (1.0 + e.abs()),
                        "pose {k}, unknown {j}, axis {axis}: kept {got}, sensitivity {e}"
                    );
                }
            }
            seed = Some(c);
        }
    }
}

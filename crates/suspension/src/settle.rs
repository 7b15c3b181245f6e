//! The settle solver: Newton / Gauss-Newton on the contact residuals.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use roughtraj_newton::{
    FixedSolver, JacobianMut, Problem, Report, SolveError, Solver, SolverOptions, Termination,
};
use roughtraj_terrain::Terrain;

use crate::contact::{self, Contact, ContactFailure, ContactModel, wrap_angle};
use crate::error::{SettleError, StopReason};
use crate::suspension::{Suspension, WheelFrame, rot_x, rot_y, rot_z};
use crate::{Configuration, MAX_JOINTS, MAX_WHEELS, PlanarPose, WheelContact};

/// Most unknowns the solver can carry: z, roll, pitch and [`MAX_JOINTS`] coordinates.
pub const MAX_UNKNOWNS: usize = 3 + MAX_JOINTS;

/// Solver options.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SettleOptions {
    /// Converged when every contact residual is at most this, m. Default 1e-6.
    pub tolerance_m: f64,
    /// Newton iterations allowed. Default 30.
    pub max_iterations: usize,
    /// Disc model: the rim search stops when its next move along the rim is at most this, m.
    /// Default 1e-10.
    pub contact_tolerance_m: f64,
    /// Disc model: rim search steps allowed per wheel and evaluation. Default 40.
    pub max_contact_iterations: usize,
    /// Step halvings allowed in the line search. Default 12.
    pub max_step_halvings: usize,
    /// Whether a solution with a joint outside its limit is an error. Default true.
    pub check_joint_limits: bool,
}

impl Default for SettleOptions {
    fn default() -> Self {
        Self {
            tolerance_m: 1e-6,
            max_iterations: 30,
            contact_tolerance_m: 1e-10,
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

impl Evaluation {
    fn max_abs_residual(&self) -> f64 {
        self.residuals_m
            .iter()
            .take(self.rows)
            .fold(0.0, |m, r| m.max(r.abs()))
    }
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

/// Failure of one evaluation: which wheel, and why.
#[derive(Debug, Clone, Copy, thiserror::Error)]
#[error("contact evaluation failed on wheel {wheel}")]
struct EvalFailure {
    wheel: usize,
    failure: ContactFailure,
}

/// Everything an evaluation needs besides the state (type-erased so that the Newton engine is
/// instantiated once per system size, not once per terrain and suspension type).
struct ContactProblem<'a> {
    suspension: &'a dyn Suspension,
    terrain: &'a dyn Terrain,
    contact: ContactModel,
    options: &'a SettleOptions,
    pose: PlanarPose,
    steering: [f64; MAX_WHEELS],
    /// Rim angles of the last successful evaluation (warm start of the next rim search).
    angles: [f64; MAX_WHEELS],
    /// The last successful evaluation (the engine asks for the Jacobian right after it).
    last: Evaluation,
}

impl ContactProblem<'_> {
    fn state(&self, p: &[f64]) -> SuspensionState {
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

    fn evaluate_state(&mut self, state: &SuspensionState) -> Result<(), EvalFailure> {
        let mut eval = EMPTY_EVALUATION;
        evaluate_into(
            self.suspension,
            self.terrain,
            self.contact,
            self.options,
            &self.pose,
            state,
            &self.steering,
            &self.angles,
            &mut eval,
        )?;
        self.angles = eval.contact_angles_rad;
        self.last = eval;
        Ok(())
    }
}

impl Problem for ContactProblem<'_> {
    type Error = EvalFailure;

    fn num_params(&self) -> usize {
        3 + self.suspension.coordinate_count()
    }

    fn num_residuals(&self) -> usize {
        self.suspension.wheel_count()
    }

    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), EvalFailure> {
        let state = self.state(p);
        self.evaluate_state(&state)?;
        for (r, e) in r.iter_mut().zip(self.last.residuals_m.iter()) {
            *r = *e;
        }
        Ok(())
    }

    fn jacobian(&mut self, _p: &[f64], mut jacobian: JacobianMut<'_>) -> Result<bool, EvalFailure> {
        // The engine calls this right after a successful `residuals` at the same point.
        for i in 0..jacobian.nrows().min(MAX_WHEELS) {
            for j in 0..jacobian.ncols().min(MAX_UNKNOWNS) {
                jacobian.set(i, j, self.last.jacobian[(i, j)]);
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
    F3x4(FixedSolver<3, 4>),
    F3x5(FixedSolver<3, 5>),
    F3x6(FixedSolver<3, 6>),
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
        so.gradient_tolerance = if m > n { 1e-9 } else { 1e-13 };
        so.step_tolerance = 1e-14;
        Some(match (n, m) {
            (3, 3) => Engine::F3x3(FixedSolver::new(&so).ok()?),
            (3, 4) => Engine::F3x4(FixedSolver::new(&so).ok()?),
            (3, 5) => Engine::F3x5(FixedSolver::new(&so).ok()?),
            (3, 6) => Engine::F3x6(FixedSolver::new(&so).ok()?),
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
            Engine::F3x4(s) => fixed!(s, 3),
            Engine::F3x5(s) => fixed!(s, 3),
            Engine::F3x6(s) => fixed!(s, 3),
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
/// The solve is `roughtraj-newton`'s Newton iteration (Gauss-Newton when there are more wheels
/// than unknowns) on the contact residuals, with the analytic Jacobian, a trust limit and a
/// backtracking line search; the fixed-size engine keeps it allocation-free. Clone it to use
/// one per thread.
#[derive(Debug)]
pub struct Settler<S: Suspension> {
    suspension: S,
    contact: ContactModel,
    options: SettleOptions,
    engine: Option<Engine>,
    last_evaluations: usize,
}

impl<S: Suspension + Clone> Clone for Settler<S> {
    fn clone(&self) -> Self {
        Self::new(self.suspension.clone(), self.contact, self.options)
    }
}

impl<S: Suspension> Settler<S> {
    /// A settler for `suspension` with the given contact model and options. Invalid options or
    /// an unusable suspension are reported by [`settle`](Self::settle).
    pub fn new(suspension: S, contact: ContactModel, options: SettleOptions) -> Self {
        let mut s = Self {
            suspension,
            contact,
            options,
            engine: None,
            last_evaluations: 0,
        };
        s.rebuild();
        s
    }

    fn rebuild(&mut self) {
        self.engine = match self.validate() {
            Ok(()) => Engine::build(
                3 + self.suspension.coordinate_count(),
                self.suspension.wheel_count(),
                &self.options,
            ),
            Err(_) => None,
        };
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
        let mut eval = EMPTY_EVALUATION;
        let angles = [0.0; MAX_WHEELS];
        let terrain: &dyn Terrain = &terrain;
        evaluate_into(
            &self.suspension,
            terrain,
            self.contact,
            &self.options,
            &pose,
            state,
            &steering,
            &angles,
            &mut eval,
        )
        .map_err(|f| self.failure(f))?;
        Ok(eval)
    }

    /// Settles the vehicle at `pose` on `terrain`.
    ///
    /// `seed` is a previous configuration to start from (warm start; the forward simulator
    /// passes the previous step's) or `None` to start from the terrain's best-fit plane under
    /// the wheels with the suspension at zero joint angles. `steering_rad` holds one steering
    /// angle per wheel in [`Suspension::wheel_names`] order (0 for fixed wheels), or is empty for
    /// all zero.
    ///
    /// With more wheels than unknowns (a rigid chassis with 4+ wheels) the result is the
    /// least-squares configuration and `max_residual` may exceed the tolerance.
    ///
    /// # Errors
    /// [`SettleError`]: non-finite inputs, a steering slice of the wrong length, a seed of
    /// another suspension, a wheel off the terrain, no convergence (with the best configuration
    /// found), a joint outside its limit (with the configuration), or an unusable suspension.
    pub fn settle<T: Terrain + ?Sized>(
        &mut self,
        terrain: &T,
        pose: PlanarPose,
        seed: Option<&Configuration>,
        steering_rad: &[f64],
    ) -> Result<Configuration, SettleError> {
        self.last_evaluations = 0;
        self.validate()?;
        check_pose(&pose)?;
        let steering = self.steering(steering_rad)?;
        let (rows, cols) = (
            self.suspension.wheel_count(),
            3 + self.suspension.coordinate_count(),
        );
        let terrain: &dyn Terrain = &terrain;

        let mut angles = [0.0; MAX_WHEELS];
        let state = match seed {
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
                if seed.contacts().len() == rows && seed.contact_model == Some(self.contact) {
                    angles = seed.contact_angles;
                }
                state
            }
            None => self.cold_guess(terrain, &pose, &steering)?,
        };

        let mut params = [0.0; MAX_UNKNOWNS];
        params[0] = state.z;
        params[1] = state.roll;
        params[2] = state.pitch;
        for (p, c) in params.iter_mut().skip(3).zip(state.coordinates) {
            *p = c;
        }
        let mut problem = ContactProblem {
            suspension: &self.suspension,
            terrain,
            contact: self.contact,
            options: &self.options,
            pose,
            steering,
            angles,
            last: EMPTY_EVALUATION,
        };
        let Some(engine) = self.engine.as_mut() else {
            return Err(SettleError::InvalidOptions {
                field: "tolerance_m",
                value: self.options.tolerance_m,
                hint: "the Newton solver rejected the options; give positive finite tolerances",
            });
        };
        let outcome = engine.solve(&mut problem, &mut params);
        let report = match outcome {
            Some(Ok(report)) => report,
            Some(Err(SolveError::InitialEvaluation(f))) => return Err(self.failure(f)),
            Some(Err(SolveError::Jacobian { source, .. })) => return Err(self.failure(source)),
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
        };
        self.last_evaluations = report.residual_evaluations;
        let final_state = problem.state(&params[..cols]);
        // The engine returns the best iterate, which is the last evaluated point on
        // convergence; otherwise evaluate it again to report its contacts.
        if report.termination != Termination::Converged {
            problem
                .evaluate_state(&final_state)
                .map_err(|f| self.failure(f))?;
        }
        let eval = problem.last;
        let least_squares_minimum = rows > cols
            && matches!(
                report.termination,
                Termination::LocalMinimum | Termination::Stalled
            );
        let reason = match report.termination {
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
        let configuration = self.configuration(&pose, &final_state, &eval, report.iterations);
        match reason {
            None => self.check_limits(configuration),
            Some(reason) => Err(SettleError::NotConverged {
                max_residual: configuration.max_residual,
                best: Box::new(configuration),
                reason,
            }),
        }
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
        let o = &self.options;
        for (field, value, good) in [
            (
                "tolerance_m",
                o.tolerance_m,
                o.tolerance_m > 0.0 && o.tolerance_m.is_finite(),
            ),
            (
                "contact_tolerance_m",
                o.contact_tolerance_m,
                o.contact_tolerance_m > 0.0 && o.contact_tolerance_m.is_finite(),
            ),
        ] {
            if !good {
                return Err(SettleError::InvalidOptions {
                    field,
                    value,
                    hint: "give a positive finite length in metres",
                });
            }
        }
        Ok(())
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
    ) -> Result<SuspensionState, SettleError> {
        let coordinates = [0.0; MAX_JOINTS];
        let mut frames = [WheelFrame::ZERO; MAX_WHEELS];
        self.suspension
            .wheel_frames(&coordinates, steering, &mut frames);
        let rz = rot_z(pose.yaw);
        let wheels = self.suspension.wheel_count();
        let mut heights = [0.0; MAX_WHEELS];
        let mut normal_matrix = Matrix3::zeros();
        let mut rhs = Vector3::zeros();
        for (i, (f, h)) in frames
            .iter()
            .zip(heights.iter_mut())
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
        Ok(SuspensionState {
            z: z_sum / wheels.max(1) as f64,
            roll,
            pitch,
            coordinates,
        })
    }

    fn configuration(
        &self,
        pose: &PlanarPose,
        state: &SuspensionState,
        eval: &Evaluation,
        iterations: usize,
    ) -> Configuration {
        let mut joints = self.suspension.joints_from_coordinates(&state.coordinates);
        for j in joints.iter_mut() {
            *j = wrap_angle(*j);
        }
        Configuration {
            pose: *pose,
            z: state.z,
            roll: wrap_angle(state.roll),
            pitch: wrap_angle(state.pitch),
            iterations,
            max_residual: eval.max_abs_residual(),
            joints,
            joint_count: self.suspension.joint_names().len().min(MAX_JOINTS),
            contacts: eval.contacts,
            contact_angles: eval.contact_angles_rad,
            wheel_count: eval.rows.min(MAX_WHEELS),
            contact_model: Some(self.contact),
        }
    }

    fn check_limits(&self, configuration: Configuration) -> Result<Configuration, SettleError> {
        if self.options.check_joint_limits {
            for ((name, limit), angle) in self
                .suspension
                .joint_names()
                .iter()
                .zip(self.suspension.joint_limits())
                .zip(configuration.joints())
            {
                if !limit.contains(*angle) {
                    return Err(SettleError::JointLimit {
                        joint: name,
                        angle_rad: *angle,
                        min_rad: limit.min_rad,
                        max_rad: limit.max_rad,
                        configuration: Box::new(configuration),
                    });
                }
            }
        }
        Ok(configuration)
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

/// Residuals, Jacobian and contacts at `state`; `angles` warm-starts the rim searches.
#[allow(clippy::too_many_arguments)]
fn evaluate_into(
    suspension: &dyn Suspension,
    terrain: &dyn Terrain,
    model: ContactModel,
    o: &SettleOptions,
    pose: &PlanarPose,
    state: &SuspensionState,
    steering: &[f64; MAX_WHEELS],
    angles: &[f64; MAX_WHEELS],
    out: &mut Evaluation,
) -> Result<(), EvalFailure> {
    let mut frames = [WheelFrame::ZERO; MAX_WHEELS];
    suspension.wheel_frames(&state.coordinates, steering, &mut frames);
    let (rz, ry, rx) = (rot_z(pose.yaw), rot_y(state.pitch), rot_x(state.roll));
    let rzy = rz * ry;
    let r = rzy * rx;
    // ∂(R s)/∂roll = (Rz Ry e_x) × (R s);  ∂(R s)/∂pitch = (Rz e_y) × (R s).
    let roll_axis = rzy.column(0).into_owned();
    let pitch_axis = rz.column(1).into_owned();
    let origin = Vector3::new(pose.x, pose.y, state.z);
    let wheels = suspension.wheel_count().min(MAX_WHEELS);
    let coords = suspension.coordinate_count().min(MAX_JOINTS);
    out.rows = wheels;
    out.cols = 3 + coords;
    for (i, frame) in frames.iter().enumerate().take(wheels) {
        let centre = origin + r * frame.centre_m;
        let found = match model {
            ContactModel::Vertical => contact::vertical(terrain, &centre, frame.radius_m),
            ContactModel::Disc => contact::disc(
                terrain,
                &centre,
                &(r * frame.rotation),
                frame.radius_m,
                angles.get(i).copied().unwrap_or(0.0),
                o.contact_tolerance_m,
                o.max_contact_iterations,
            ),
        };
        let c: Contact = found.map_err(|failure| EvalFailure { wheel: i, failure })?;
        // Body-frame point whose motion moves the contact: the centre (vertical model: the
        // contact stays a radius straight below it) or the rim point (disc model; the rim
        // angle's own variation does not change the minimum clearance to first order).
        let body_point = match model {
            ContactModel::Vertical => frame.centre_m,
            ContactModel::Disc => frame.rim_point(c.angle),
        };
        let n = Vector3::new(-c.sample.dz_dx, -c.sample.dz_dy, 1.0);
        let world_arm = r * body_point;
        out.residuals_m[i] = c.residual;
        out.jacobian[(i, 0)] = 1.0;
        out.jacobian[(i, 1)] = n.dot(&roll_axis.cross(&world_arm));
        out.jacobian[(i, 2)] = n.dot(&pitch_axis.cross(&world_arm));
        for k in 0..coords {
            out.jacobian[(i, 3 + k)] = n.dot(&(r * frame.point_derivative(&body_point, k)));
        }
        if let (Some(contact), Some(angle)) =
            (out.contacts.get_mut(i), out.contact_angles_rad.get_mut(i))
        {
            *contact = WheelContact {
                point: c.point,
                normal: c.sample.normal(),
                residual: c.residual,
            };
            *angle = c.angle;
        }
    }
    Ok(())
}

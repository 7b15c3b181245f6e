//! The [`Settler`]: construction, settling, evaluation and sensitivities.

use nalgebra::Vector3;
use roughtraj_terrain::Terrain;

use super::dense::{SENSITIVITY_INPUTS, solve_in_place};
use super::problem::Engine;
use super::results::{StateDerivative, SuspensionState};
use super::warm::{bend, predict, rim_start};
use super::workspace::{EvalFailure, Scene, Workspace};
use super::{Evaluation, MAX_ACTIVE_SET_CHANGES, MAX_UNKNOWNS, Sensitivity, SettleOptions};
use crate::active_set::{ActiveSet, Constraint, Reduction};
use crate::contact::{ContactFailure, ContactModel, RimStart, wrap_angle};
use crate::error::SettleError;
use crate::square::SquareLu;
use crate::suspension::{Suspension, WheelFrame};
use crate::{Configuration, MAX_JOINTS, MAX_WHEELS, PlanarPose, WheelContact};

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
    pub(super) suspension: S,
    pub(super) contact: ContactModel,
    pub(super) options: SettleOptions,
    /// LU factors of the plain system's last Newton step (see [`crate::square`]).
    pub(super) lu: SquareLu,
    /// Engines for the square reduced systems of active sets with lifted wheels or locked
    /// joints, by size (built on first use: each allocates at most once per settler).
    pub(super) square_engines: Vec<(usize, Engine)>,
    /// Where the weight that chooses between feasible active sets acts, body frame, m (`None`:
    /// the centroid of the wheel centres at zero coordinates).
    pub(super) load_point_m: Option<Vector3<f64>>,
    /// The default load point (see [`load_point_m`](Self::load_point_m)).
    pub(super) centroid_m: Vector3<f64>,
    pub(super) last_evaluations: usize,
    pub(super) last_set_changes: usize,
    pub(super) work: Workspace,
}

impl<S: Suspension + Clone> Clone for Settler<S> {
    fn clone(&self) -> Self {
        // Already validated: the clone has the same suspension and options.
        let mut s = Self::assemble(self.suspension.clone(), self.contact, self.options);
        s.load_point_m = self.load_point_m;
        s
    }
}

impl<S: Suspension> Settler<S> {
    /// A settler for `suspension` with the given contact model and options.
    ///
    /// # Errors
    /// [`SettleError::InvalidOptions`] naming the first bad option (see
    /// [`SettleOptions::validate`]); [`SettleError::InvalidSuspension`] for a suspension that
    /// does not fit the solver: more than [`MAX_WHEELS`](crate::MAX_WHEELS) wheels or
    /// [`MAX_JOINTS`](crate::MAX_JOINTS) joints or coordinates, name or limit lists of the
    /// wrong length, or fewer wheels than unknowns (`3 + coordinate_count()`).
    pub fn new(
        suspension: S,
        contact: ContactModel,
        options: SettleOptions,
    ) -> Result<Self, SettleError> {
        check_suspension(&suspension)?;
        options.validate()?;
        Ok(Self::assemble(suspension, contact, options))
    }

    /// The settler, from a suspension and options already checked.
    fn assemble(suspension: S, contact: ContactModel, options: SettleOptions) -> Self {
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
    ///
    /// # Errors
    /// [`SettleError::InvalidOptions`] naming the first bad option (the old options are kept).
    pub fn set_options(&mut self, options: SettleOptions) -> Result<(), SettleError> {
        options.validate()?;
        self.options = options;
        self.rebuild();
        Ok(())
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
        check_pose(&pose)?;
        if let Some(value) = state.non_finite() {
            return Err(SettleError::NonFinite {
                what: "state",
                value,
            });
        }
        let steering = self.steering(steering_rad)?;
        let mut work = Workspace::new();
        let terrain: &dyn Terrain = &terrain;
        let scene = Scene {
            suspension: &self.suspension,
            terrain,
            model: self.contact,
            options: &self.options,
            pose,
            steering: &steering,
        };
        work.evaluate(&scene, state).map_err(|f| self.failure(f))?;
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
        let pose = configuration.pose();
        check_pose(&pose)?;
        if configuration.joints().len() != self.suspension.joint_names().len() {
            return Err(SettleError::InvalidSuspension {
                reason: "the configuration has another joint count than this suspension; pass a configuration this settler settled",
            });
        }
        let state = SuspensionState::from_configuration(configuration, &self.suspension);
        if let Some(value) = state.non_finite() {
            return Err(SettleError::NonFinite {
                what: "configuration",
                value,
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
        if same_model {
            for (i, rim) in work.rim.iter_mut().enumerate().take(rows) {
                *rim = rim_start(configuration, i);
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
        let scene = Scene {
            suspension: &self.suspension,
            terrain,
            model: self.contact,
            options: &options,
            pose,
            steering: &steering,
        };
        work.evaluate(&scene, &state).map_err(|f| self.failure(f))?;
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
            // The reduction has as many rows as free unknowns (checked above).
            let i = reduction.as_ref().map_or(k, |r| r.rows()[k]);
            let row = work.jacobian_row(i);
            *ar = match &reduction {
                None => row,
                Some(r) => r.reduce_row(&row),
            };
            let (d_pose, d_steer) = work.pose_row(i, self.contact);
            br[..3].copy_from_slice(&d_pose);
            br[3 + i] = d_steer;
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
                    *d = -row[input];
                }
                r.expand_derivative(&dw)
            });
            let column = |j: usize| match &expanded {
                None => -b[j][input],
                Some(du) => du[j],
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
    /// then reaches the tolerance; with the second-order term along the seed's own last move
    /// added, often on 10 cm steps too — docs/models.md §3) or `None` to start from the terrain's best-fit plane under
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
        let mut out = Configuration::default();
        self.settle_into(terrain, pose, seed, steering_rad, &mut out)?;
        Ok(out)
    }

    /// [`settle`](Self::settle), writing the configuration into `out` (its old contents are
    /// ignored; on an error it holds an unspecified intermediate state). A configuration is
    /// about a kilobyte: loops that keep theirs in place (the forward simulator's stages) save
    /// its copies.
    ///
    /// # Errors
    /// As [`settle`](Self::settle).
    pub fn settle_into<T: Terrain + ?Sized>(
        &mut self,
        terrain: &T,
        pose: PlanarPose,
        seed: Option<&Configuration>,
        steering_rad: &[f64],
        out: &mut Configuration,
    ) -> Result<(), SettleError> {
        self.last_evaluations = 0;
        self.last_set_changes = 0;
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
        let mut seed_bend = None;
        let (state, seed_set) = match seed {
            Some(seed) => {
                if seed.joints().len() != self.suspension.joint_names().len() {
                    return Err(SettleError::InvalidSuspension {
                        reason: "the seed configuration has another joint count than this suspension; seed with a configuration of the same suspension",
                    });
                }
                let state = SuspensionState::from_configuration(seed, &self.suspension);
                if let Some(value) = state.non_finite() {
                    return Err(SettleError::NonFinite {
                        what: "seed configuration",
                        value,
                    });
                }
                // Rim searches start from the seed's contacts: their angles (with their sin and
                // cos), the terrain normals found there (seen in the wheels' new frames), the
                // searches' secant slopes and the contact points.
                let same_model =
                    seed.contacts().len() == rows && seed.contact_model == Some(self.contact);
                for (i, rim) in self.work.rim.iter_mut().enumerate() {
                    *rim = if same_model {
                        rim_start(seed, i)
                    } else {
                        RimStart::LOWEST
                    };
                }
                seed_motion = seed
                    .warm
                    .pose_rates
                    .filter(|_| same_model)
                    .map(|r| (seed.pose, r));
                seed_bend = seed.warm.bend.filter(|_| same_model);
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
            predict(
                &mut initial,
                &rates,
                seed_bend.as_ref(),
                &seed_pose,
                &pose,
                cols,
            );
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
                self.configuration_into(&pose, &final_state, iterations, &set, out);
                self.last_set_changes = changes;
                return Err(SettleError::NotConverged {
                    max_residual: out.max_residual,
                    best: Box::new(*out),
                    reason,
                });
            }
            self.configuration_into(&pose, &final_state, iterations, &set, out);
            let configuration = &*out;
            let Some(entering) = self.violation(configuration, &set) else {
                // Every gap ≥ 0 and every joint within its limits; now the other half of the
                // complementarity: no touching wheel may pull on the ground (nor a stop on its
                // joint). A negative reaction releases that constraint, and the first margin
                // the released motion closes takes its place.
                if changes < MAX_ACTIVE_SET_CHANGES
                    && let Some((leaving, entering)) = self.pulling(&set, configuration, cols)
                {
                    set = set.without(leaving).with(entering);
                    changes += 1;
                    continue;
                }
                self.last_set_changes = changes;
                // Fresh rates from this solve's factors, and the bend they make with the
                // seed's; a solve that took no step keeps the seed's rates and bend.
                let same_set_seed = seed_motion.filter(|_| Some(set) == seed_set);
                let fresh = self.pose_rates(&set, cols);
                out.warm.bend = match fresh {
                    Some(a) => bend(&a, same_set_seed.as_ref(), seed_bend, &pose, cols),
                    None => seed_bend.filter(|_| same_set_seed.is_some()),
                };
                out.warm.pose_rates = fresh.or(same_set_seed.map(|(_, r)| r));
                return Ok(());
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
                        // One name and one limit per joint (checked by `Settler::new`).
                        let limit = self.suspension.joint_limits()[joint];
                        SettleError::JointLimit {
                            joint: self.suspension.joint_names()[joint],
                            angle_rad: configuration.joints()[joint],
                            min_rad: limit.min_rad,
                            max_rad: limit.max_rad,
                            configuration: Box::new(*configuration),
                        }
                    }
                    _ => SettleError::ActiveSetNotSettled {
                        changes,
                        best: Box::new(*configuration),
                    },
                });
            };
            set = set.without(leaving).with(entering);
            changes += 1;
        }
    }

    pub(super) fn steering(&self, steering_rad: &[f64]) -> Result<[f64; MAX_WHEELS], SettleError> {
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

    pub(super) fn wheel_name(&self, i: usize) -> &'static str {
        // One name per wheel (checked by `Settler::new`).
        self.suspension.wheel_names()[i]
    }

    pub(super) fn failure(&self, f: EvalFailure) -> SettleError {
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

    /// The configuration at `state`, whose contacts are the workspace's last evaluation,
    /// written into `out`.
    pub(super) fn configuration_into(
        &self,
        pose: &PlanarPose,
        state: &SuspensionState,
        iterations: usize,
        set: &ActiveSet,
        out: &mut Configuration,
    ) {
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
        // Field by field, in place (no kilobyte temporary); entries beyond the wheels are reset,
        // so the result does not depend on what `out` held.
        for (i, (e, rim)) in w.wheels.iter().zip(&w.rim).enumerate() {
            let wheel = i < w.rows;
            out.contacts[i] = if wheel {
                e.wheel_contact()
            } else {
                WheelContact::NONE
            };
            out.contact_angles[i] = if wheel { e.contact.angle } else { 0.0 };
            // The rim start of the last evaluation holds the (sin, cos) of its contact angle.
            out.warm.sin_cos[i] = rim.angle_sin_cos.filter(|_| wheel).unwrap_or((0.0, 1.0));
        }
        out.pose = *pose;
        out.z = state.z;
        out.roll = wrap_angle(state.roll);
        out.pitch = wrap_angle(state.pitch);
        out.iterations = iterations;
        out.max_residual = w.max_abs_residual(set);
        out.joints = joints;
        out.joint_count = self.suspension.joint_names().len().min(MAX_JOINTS);
        out.warm.slopes = w.slopes;
        out.warm.pose_rates = None;
        out.warm.bend = None;
        out.wheel_count = w.rows;
        out.contact_model = Some(self.contact);
        out.active = Some(*set);
        out.touch_tolerance_m = self.options.tolerance_m;
        out.joints_at_limit = joints_at_limit;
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

/// Checks that `s` fits the solver's fixed capacities and is not under-determined.
fn check_suspension<S: Suspension + ?Sized>(s: &S) -> Result<(), SettleError> {
    let (wheels, coords, joints) = (s.wheel_count(), s.coordinate_count(), s.joint_names().len());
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
        return Ok(());
    };
    Err(SettleError::InvalidSuspension { reason })
}

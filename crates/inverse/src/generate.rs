//! The trajectory generator: closed-form guess → flat (2D) solve → full (3D) solve.

use roughtraj_actuator::ActuationModel;
use roughtraj_forward::{
    Controls, ForwardError, IdentityActuation, Integrator, PolynomialControls, SimOptions,
    Simulator, SpeedProfile, StartState, TerrainMode, Trajectory,
};
use roughtraj_newton::{IterationRecord, Termination};
use roughtraj_suspension::{Settler, Suspension};
use roughtraj_terrain::{Plane, Terrain};

use crate::goal::{Component, Constraints, Goal, TerminalError, Tolerances};
use crate::guess::flat_guess;
use crate::planar::FlatModel;
use crate::problem::{KnownEvaluation, TrajectoryProblem};

/// How the commanded speed profile is parameterised in the 3D solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedFreedom {
    /// Tie d to v_f when the actuation is the identity and v is not constrained (the paper's
    /// 4×4 case); otherwise free d (the 4×5 minimum-norm case, or 5×5 with v constrained).
    #[default]
    Auto,
    /// Always tie d = (v_f − v0)/t_f.
    Tied,
    /// Always free d.
    Free,
}

/// How the 3D solve obtains its Jacobians. Every strategy evaluates the residuals with the full
/// model, so all converge to the same tolerances; they differ in how many simulations the
/// derivatives cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JacobianStrategy {
    /// Forward differences of the full model at every iteration (the paper's method): n extra
    /// simulations per iteration, quadratic convergence.
    FiniteDifference,
    /// Forward differences of the full model at the first iteration, then Broyden's rank-one
    /// updates from each accepted step; exact again whenever the scaled residual fails to halve
    /// or a step fails.
    Broyden,
    /// Forward differences of a cheap surrogate of the full model at every iteration: the
    /// *frozen-attitude* model, which replays the roll and pitch the last full simulation
    /// recorded step by step instead of settling the suspension (~20–40× cheaper per
    /// simulation; for Euler steps it reproduces that simulation's motion exactly, and misses
    /// only how the attitude changes with the path). Every full-model simulation is then a
    /// Newton step; the full model is differentiated only when progress stalls or a step
    /// fails. The default.
    #[default]
    Surrogate,
}

/// Settings of the generator.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GeneratorOptions {
    /// Constrained terminal components.
    pub constraints: Constraints,
    /// Tolerances per component.
    pub tolerances: Tolerances,
    /// Newton iterations allowed in the 3D solve.
    pub max_iterations: usize,
    /// Newton iterations allowed in the flat solve.
    pub max_flat_iterations: usize,
    /// Finite-difference probe size of the 3D solve (terminal effect, rad or m).
    pub fd_effect: f64,
    /// Finite-difference probe size of the flat solve (its model is noise-free).
    pub flat_fd_effect: f64,
    /// Tolerance factor of the flat solve (its tolerances are the 3D ones times this).
    pub flat_tolerance_factor: f64,
    /// Speed profile freedom in the 3D solve.
    pub speed: SpeedFreedom,
    /// Degree of the ω polynomial (3 = the paper's cubic).
    pub omega_degree: usize,
    /// Integrator of the flat (2D) model; None (the default) uses the 3D model's, so the flat
    /// and 3D models differ only by the terrain and the actuation and the "2D miss" measures
    /// the terrain's effect alone. For planar-only use (state lattices on flat ground) choose
    /// `Some(Integrator::Rk4)` with `flat_max_step_m = Some(0.2)`: ~10× fewer steps, and more
    /// exact — the flat motion has no terrain to resolve.
    pub flat_integrator: Option<Integrator>,
    /// Longest step of the flat model, m (its time step is capped at this over 0.2 m/s); None
    /// uses the 3D model's step limits.
    pub flat_max_step_m: Option<f64>,
    /// Skip the 3D solve (return the flat solution, driven on the terrain).
    pub flat_only: bool,
    /// How the 3D solve obtains its Jacobians.
    pub jacobian: JacobianStrategy,
    /// Estimate the integration error of every solution (the final controls re-simulated at
    /// half the step: one extra terminal-only simulation); see [`IntegrationEstimate`].
    pub check_integration: bool,
    /// Make an integration-error estimate above the tolerances an error
    /// ([`InverseError::IntegrationError`]) instead of a flag on the solution.
    pub reject_integration_error: bool,
    /// Make a plan that violates the vehicle's hazard limits an error. Not read by the
    /// generator: the facade (`roughtraj::Planner::plan_checked`) evaluates the hazards of the
    /// solved trajectory and applies it.
    pub reject_hazards: bool,
    /// The model of the flat (2D) solve: the flat simulator, or the closed-form flat model
    /// (continuous time, analytic Jacobian; see [`crate::planar`]).
    pub flat_model: FlatModel,
}

impl GeneratorOptions {
    /// The defaults with the fast, exact flat model for planar-only use: the flat solve on the
    /// closed-form model, and flat trajectories recorded by RK4 with 20 cm steps.
    pub fn fast_flat() -> Self {
        Self {
            flat_integrator: Some(Integrator::Rk4),
            flat_max_step_m: Some(0.2),
            flat_model: FlatModel::ClosedForm,
            ..Self::default()
        }
    }
}

impl Default for GeneratorOptions {
    fn default() -> Self {
        Self {
            constraints: Constraints::default(),
            tolerances: Tolerances::default(),
            max_iterations: 25,
            max_flat_iterations: 40,
            fd_effect: 1e-4,
            flat_fd_effect: 1e-6,
            flat_tolerance_factor: 0.1,
            speed: SpeedFreedom::Auto,
            omega_degree: 3,
            flat_integrator: None,
            flat_max_step_m: None,
            flat_only: false,
            jacobian: JacobianStrategy::default(),
            check_integration: true,
            reject_integration_error: false,
            reject_hazards: false,
            flat_model: FlatModel::default(),
        }
    }
}

/// One Newton iteration of a solve, for reports and plots.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IterationSummary {
    /// 0 for the initial point.
    pub iteration: usize,
    /// Largest |r_i| / tol_i (≤ 1 ⇔ converged).
    pub max_scaled_error: f64,
    /// Position miss √(Δx² + Δy²) if x and y are constrained, else 0, m.
    pub position_error_m: f64,
    /// Fraction of the Newton step taken.
    pub step_fraction: f64,
    /// Forward simulations so far.
    pub simulations: usize,
}

/// The outcome of one Newton solve (flat or 3D).
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    /// Why the solver stopped.
    pub termination: Termination,
    /// Newton iterations (accepted steps).
    pub iterations: usize,
    /// Full-model forward simulations run (a known result reused is not counted).
    pub simulations: usize,
    /// Jacobians by finite differences of the full model.
    pub exact_jacobians: usize,
    /// Jacobians by Broyden updates, or from the surrogate model.
    pub approximate_jacobians: usize,
    /// Simulations of the surrogate model (frozen-attitude or flat-terrain; for its Jacobians).
    pub surrogate_simulations: usize,
    /// Terminal error of the returned controls (achieved − goal).
    pub error: TerminalError,
    /// The controls (the best iterate when not converged).
    pub controls: PolynomialControls,
    /// Per-iteration summaries, the initial point first.
    pub history: Vec<IterationSummary>,
}

impl IterationSummary {
    /// The residual indices of x and y when both are constrained (for `position_error_m`).
    pub(crate) fn position_indices(components: &[Component]) -> Option<(usize, usize)> {
        let ix = components.iter().position(|c| *c == Component::X)?;
        let iy = components.iter().position(|c| *c == Component::Y)?;
        Some((ix, iy))
    }

    /// The summary of one Newton iteration; `xy` from [`IterationSummary::position_indices`].
    pub(crate) fn of(r: &IterationRecord<'_>, xy: Option<(usize, usize)>) -> Self {
        Self {
            iteration: r.iteration,
            max_scaled_error: r.max_scaled_residual,
            position_error_m: xy.map_or(0.0, |(ix, iy)| r.residuals[ix].hypot(r.residuals[iy])),
            step_fraction: r.step_fraction,
            simulations: r.residual_evaluations,
        }
    }
}

impl Stage {
    /// Whether every constrained component is within tolerance.
    pub fn converged(&self) -> bool {
        self.termination.is_converged()
    }
}

/// Where the flat (2D) solution takes the vehicle on the real terrain: the paper's headline.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatMiss {
    /// Terminal error of the 2D controls simulated with the full model.
    pub error: TerminalError,
    /// Position miss, m.
    pub distance_m: f64,
    /// Position miss as a percentage of the arc length of that motion.
    pub percent_of_arc: f64,
    /// The motion itself.
    pub trajectory: Trajectory,
}

/// How far the forward model's terminal posture lies from the continuous-time model's, for the
/// solution's controls: the discretisation error that the terminal error does not show.
///
/// Estimated by Richardson extrapolation. The solution's controls are simulated again with
/// twice the steps (n → 2n); with the global error e(h) ≈ C h^p of an order-p integrator,
/// e(h) ≈ (y_n − y_2n) · 2^p / (2^p − 1). The order used is the integrator's *observed* order
/// on this model ([`observed_order`]; docs/models.md's integrator study).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IntegrationEstimate {
    /// Steps of the solution's simulation (n).
    pub steps: usize,
    /// The order p assumed for the extrapolation.
    pub order: u32,
    /// Estimated terminal position error, m.
    pub position_m: f64,
    /// Estimated terminal yaw error, rad.
    pub yaw_rad: f64,
    /// Whether the estimate is within the tolerances of the constrained components (position
    /// against the smaller of the x and y tolerances, yaw against the yaw tolerance).
    pub within_tolerance: bool,
}

/// A generated trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The flat, ideal-actuator (2D) solve that seeded the 3D solve.
    pub flat: Stage,
    /// The 2D solution driven over the real terrain with the full model (None when that
    /// motion fails, e.g. leaves the map; see `flat_miss_error`).
    pub flat_miss: Option<FlatMiss>,
    /// Why the 2D solution could not be driven on the terrain, if it could not.
    pub flat_miss_error: Option<String>,
    /// The 3D solve (a copy of the flat stage when `flat_only`).
    pub stage: Stage,
    /// The full trajectory of the final controls on the real terrain.
    pub trajectory: Trajectory,
    /// The integration-error estimate of the final controls (None when
    /// `GeneratorOptions::check_integration` is off, or when the half-step simulation failed).
    pub integration: Option<IntegrationEstimate>,
}

impl Solution {
    /// Whether the final controls meet every constrained component within tolerance.
    pub fn converged(&self) -> bool {
        self.stage.converged()
    }

    /// The final controls.
    pub fn controls(&self) -> &PolynomialControls {
        &self.stage.controls
    }

    /// The final terminal error.
    pub fn error(&self) -> &TerminalError {
        &self.stage.error
    }
}

/// Why trajectory generation failed.
#[derive(Debug, thiserror::Error)]
pub enum InverseError {
    /// A goal or start component is NaN or infinite.
    #[error("the goal or start has a non-finite component `{field}`")]
    NonFinite {
        /// The offending field.
        field: &'static str,
    },
    /// The goal cannot be approached by the primitive (e.g. zero mean speed, goal at the start).
    #[error("no initial guess for this goal: {reason}")]
    NoInitialGuess {
        /// Why.
        reason: &'static str,
    },
    /// The options are invalid.
    #[error("invalid generator option `{field}`: {reason}")]
    InvalidOption {
        /// The option.
        field: &'static str,
        /// What a valid value is.
        reason: &'static str,
    },
    /// No component is constrained.
    #[error("no terminal component is constrained; constrain at least one of x, y, yaw, omega, v")]
    NothingConstrained,
    /// The forward model failed at the initial point of a solve (e.g. the guess leaves the map).
    #[error("the {stage} solve could not start: {source}")]
    Start {
        /// "flat" or "3D".
        stage: &'static str,
        /// The forward model's error.
        source: Box<ForwardError>,
    },
    /// The Newton solver rejected its set-up.
    #[error("the {stage} Newton solver could not run: {message}")]
    Solver {
        /// "flat" or "3D".
        stage: &'static str,
        /// The solver's message.
        message: String,
    },
    /// The solution converged in the forward model, but the model's integration error is
    /// estimated above the tolerances (raised only with
    /// `GeneratorOptions::reject_integration_error`); the solution is attached.
    #[error(
        "the plan meets the tolerances in the discretised model, but its integration error is estimated at {:.2e} m and {:.2e} rad (n = {} steps), above the tolerances; use smaller steps (`max_ds_m`, `max_dt_s`) or a higher-order integrator",
        estimate.position_m, estimate.yaw_rad, estimate.steps
    )]
    IntegrationError {
        /// The estimate.
        estimate: IntegrationEstimate,
        /// The solution.
        solution: Box<Solution>,
    },
    /// The closed-form flat model could not evaluate the flat solve's initial point.
    #[error("the flat solve could not start on the closed-form flat model: {source}")]
    FlatModel {
        /// The model's error.
        source: crate::planar::PlanarError,
    },
    /// The solve ran but did not converge: the best iterate is attached.
    #[error(
        "the {stage} solve did not converge ({termination:?} after {iterations} iterations); best terminal error: x {:.4} m, y {:.4} m, yaw {:.4} rad, omega {:.4} rad/s, v {:.4} m/s",
        best.error().x, best.error().y, best.error().yaw, best.error().omega, best.error().v
    )]
    NotConverged {
        /// "flat" or "3D".
        stage: &'static str,
        /// Why the solver stopped.
        termination: Termination,
        /// Iterations taken.
        iterations: usize,
        /// The best iterate: its controls, error and trajectory.
        best: Box<Solution>,
    },
}

/// Trajectory generator for a vehicle (suspension `S`, actuation `A`).
///
/// Holds two forward models: the full one (terrain, suspension, actuation) and the flat,
/// ideal-actuator one used for the 2D solve that seeds it.
#[derive(Debug, Clone)]
pub struct Generator<S: Suspension + Clone, A: ActuationModel> {
    full: Simulator<S, A>,
    flat: Simulator<S, IdentityActuation>,
    options: GeneratorOptions,
}

impl<S: Suspension + Clone, A: ActuationModel> Generator<S, A> {
    /// A generator for the vehicle made of `settler` and `actuation`, simulated with `sim`.
    pub fn new(
        settler: Settler<S>,
        actuation: A,
        sim: SimOptions,
        options: GeneratorOptions,
    ) -> Result<Self, InverseError> {
        validate(&options)?;
        let flat_opts = flat_sim_options(&sim, &options);
        let full = Simulator::new(settler.clone(), actuation, sim).map_err(|source| {
            InverseError::Start {
                stage: "3D",
                source: Box::new(source),
            }
        })?;
        let flat = Simulator::new(settler, IdentityActuation, flat_opts).map_err(|source| {
            InverseError::Start {
                stage: "flat",
                source: Box::new(source),
            }
        })?;
        Ok(Self {
            full,
            flat,
            options,
        })
    }

    /// The settings.
    pub fn options(&self) -> &GeneratorOptions {
        &self.options
    }

    /// Replaces the settings.
    pub fn set_options(&mut self, options: GeneratorOptions) -> Result<(), InverseError> {
        validate(&options)?;
        let flat_opts = flat_sim_options(self.full.options(), &options);
        self.flat
            .set_options(flat_opts)
            .map_err(|source| InverseError::Start {
                stage: "flat",
                source: Box::new(source),
            })?;
        self.options = options;
        Ok(())
    }

    /// The full forward model.
    pub fn simulator(&mut self) -> &mut Simulator<S, A> {
        &mut self.full
    }

    /// The flat (2D) forward model of the flat solve: terrain skipped, ideal actuation.
    pub fn flat_simulator(&mut self) -> &mut Simulator<S, IdentityActuation> {
        &mut self.flat
    }

    /// Solves the flat, ideal-actuator problem only (seeded by the closed-form guess).
    pub fn solve_flat(&mut self, start: &StartState, goal: &Goal) -> Result<Stage, InverseError> {
        check_inputs(start, goal)?;
        let o = &self.options;
        let guess = flat_guess(
            goal.x,
            goal.y,
            goal.yaw,
            goal.omega,
            start.velocity.v,
            goal.v,
            start.velocity.omega,
        )
        .ok_or(InverseError::NoInitialGuess {
            reason: "the goal is at the start, or the mean of v0 and v_f is not positive \
                     (the linear speed profile cannot reach it)",
        })?;
        let mut controls = PolynomialControls::new(
            start.velocity.v,
            start.velocity.omega,
            o.omega_degree,
            SpeedProfile::TerminalSpeed { v_f: goal.v },
            guess.t_f,
        )
        .map_err(|source| InverseError::Start {
            stage: "flat",
            source: Box::new(source),
        })?;
        let mut p = controls.params().to_vec();
        for (k, c) in guess.abc.iter().enumerate().take(o.omega_degree) {
            p[k] = *c;
        }
        controls
            .set_params(&p)
            .map_err(|source| InverseError::Start {
                stage: "flat",
                source: Box::new(source),
            })?;
        let components: Vec<Component> = o
            .constraints
            .components()
            .filter(|c| *c != Component::V)
            .collect();
        if components.is_empty() {
            return Err(InverseError::NothingConstrained);
        }
        let mut tolerances = o.tolerances;
        for t in [
            &mut tolerances.x_m,
            &mut tolerances.y_m,
            &mut tolerances.yaw_rad,
            &mut tolerances.omega_rad_s,
        ] {
            *t *= o.flat_tolerance_factor;
        }
        let (fd, iters) = (o.flat_fd_effect, o.max_flat_iterations);
        if o.flat_model == FlatModel::ClosedForm {
            return crate::planar::solve_flat_stage(
                goal,
                &components,
                &tolerances,
                controls,
                iters,
            );
        }
        let (stage, _) = newton_stage(
            "flat",
            &mut self.flat,
            &Plane::FLAT,
            start,
            goal,
            &components,
            &tolerances,
            controls,
            fd,
            iters,
            false,
            None,
            None,
            None,
        )?;
        Ok(stage)
    }

    /// Generates a trajectory on `terrain`: closed-form guess → flat solve → 3D solve.
    ///
    /// Returns the solution when it converges, and [`InverseError::NotConverged`] with the best
    /// iterate otherwise.
    pub fn generate<T: Terrain + ?Sized>(
        &mut self,
        terrain: &T,
        start: &StartState,
        goal: &Goal,
    ) -> Result<Solution, InverseError> {
        let flat = self.solve_flat(start, goal)?;
        if !flat.converged() && flat.error.distance() > 0.25 * goal.distance() {
            // A flat solution this far off is no seed; report it rather than chase it in 3D.
            let trajectory = self
                .flat
                .simulate_trajectory(&Plane::FLAT, start, &flat.controls, None)
                .map_err(|source| InverseError::Start {
                    stage: "flat",
                    source: Box::new(source),
                })?;
            let iterations = flat.iterations;
            let termination = flat.termination;
            let best = Solution {
                stage: flat.clone(),
                flat,
                flat_miss: None,
                flat_miss_error: Some("the flat solve did not converge".to_string()),
                trajectory,
                integration: None,
            };
            return Err(InverseError::NotConverged {
                stage: "flat",
                termination,
                iterations,
                best: Box::new(best),
            });
        }
        let o = self.options.clone();
        let tie = match o.speed {
            SpeedFreedom::Tied => true,
            SpeedFreedom::Free => false,
            SpeedFreedom::Auto => self.full.actuation().is_identity() && !o.constraints.v,
        };
        // The 3D solve's parameterisation of the flat solution (a free speed slope starts at
        // the tied value): the same motion, so its drive is the 3D solve's first evaluation.
        let controls = if tie || o.flat_only {
            flat.controls
        } else {
            flat.controls
                .with_speed_profile(SpeedProfile::Polynomial { degree: 1 })
                .map_err(|source| InverseError::Start {
                    stage: "3D",
                    source: Box::new(source),
                })?
        };
        let (flat_miss, flat_miss_error) = match self.drive(terrain, start, goal, &controls) {
            Ok(m) => (Some(m), None),
            Err(e) => (None, Some(e.to_string())),
        };
        let (stage, trajectory) = if o.flat_only {
            let mut s = flat.clone();
            s.error = flat_miss.as_ref().map_or(s.error, |m| m.error);
            s.termination = if s.error.within(&o.constraints, &o.tolerances) {
                Termination::Converged
            } else {
                Termination::IterationLimit
            };
            (s, flat_miss.as_ref().map(|m| m.trajectory.clone()))
        } else {
            let components: Vec<Component> = o.constraints.components().collect();
            let known = match (&flat_miss, self.full.step_count(terrain, &controls)) {
                (Some(m), Ok(steps)) => m.trajectory.terminal().map(|state| {
                    let mut p = [f64::NAN; roughtraj_forward::MAX_PARAMS];
                    p[..controls.params().len()].copy_from_slice(controls.params());
                    KnownEvaluation {
                        p,
                        steps,
                        state: *state,
                        attitudes: m
                            .trajectory
                            .samples
                            .iter()
                            .map(|s| roughtraj_actuator::Attitude::new(s.roll, s.pitch))
                            .collect(),
                    }
                }),
                _ => None,
            };
            let (stage, trajectory) = newton_stage(
                "3D",
                &mut self.full,
                terrain,
                start,
                goal,
                &components,
                &o.tolerances,
                controls,
                o.fd_effect,
                o.max_iterations,
                true,
                Some(o.jacobian),
                known,
                flat_miss.as_ref().map(|m| &m.trajectory),
            )?;
            (stage, trajectory)
        };
        let trajectory = match trajectory {
            Some(t) => t,
            None => self
                .full
                .simulate_trajectory(terrain, start, &stage.controls, None)
                .map_err(|source| InverseError::Start {
                    stage: "3D",
                    source: Box::new(source),
                })?,
        };
        let converged = stage.converged();
        let (termination, iterations) = (stage.termination, stage.iterations);
        let integration = if o.check_integration {
            self.integration_estimate(terrain, start, &stage.controls, &trajectory)
        } else {
            None
        };
        let solution = Solution {
            flat,
            flat_miss,
            flat_miss_error,
            stage,
            trajectory,
            integration,
        };
        if converged {
            match solution.integration {
                Some(estimate) if o.reject_integration_error && !estimate.within_tolerance => {
                    Err(InverseError::IntegrationError {
                        estimate,
                        solution: Box::new(solution),
                    })
                }
                _ => Ok(solution),
            }
        } else {
            Err(InverseError::NotConverged {
                stage: "3D",
                termination,
                iterations,
                best: Box::new(solution),
            })
        }
    }

    /// The integration-error estimate of `controls`, whose simulation is `trajectory` (see
    /// [`IntegrationEstimate`]): one terminal-only simulation with twice the steps. None when
    /// that simulation fails.
    pub fn integration_estimate<T: Terrain + ?Sized>(
        &mut self,
        terrain: &T,
        start: &StartState,
        controls: &PolynomialControls,
        trajectory: &Trajectory,
    ) -> Option<IntegrationEstimate> {
        let end = trajectory.terminal()?;
        let steps = trajectory.samples.len().checked_sub(1)?.max(1);
        let fine = self
            .full
            .simulate_terminal(terrain, start, controls, Some(2 * steps))
            .ok()?;
        let order = observed_order(
            self.full.options().integrator,
            self.full.actuation().is_memoryless(),
        );
        let factor = {
            let q = f64::from(1u32 << order);
            q / (q - 1.0)
        };
        let position_m = factor * (end.x - fine.x).hypot(end.y - fine.y);
        let yaw_rad =
            factor * roughtraj_forward::wrap_angle(end.yaw_unwrapped - fine.yaw_unwrapped).abs();
        let (c, t) = (&self.options.constraints, &self.options.tolerances);
        let position_tol = match (c.x, c.y) {
            (true, true) => t.x_m.min(t.y_m),
            (true, false) => t.x_m,
            (false, true) => t.y_m,
            (false, false) => f64::INFINITY,
        };
        let yaw_tol = if c.yaw { t.yaw_rad } else { f64::INFINITY };
        Some(IntegrationEstimate {
            steps,
            order,
            position_m,
            yaw_rad,
            within_tolerance: position_m <= position_tol && yaw_rad <= yaw_tol,
        })
    }

    /// Drives `controls` over `terrain` with the full model and measures the miss.
    fn drive<T: Terrain + ?Sized>(
        &mut self,
        terrain: &T,
        start: &StartState,
        goal: &Goal,
        controls: &PolynomialControls,
    ) -> Result<FlatMiss, ForwardError> {
        let trajectory = self
            .full
            .simulate_trajectory(terrain, start, controls, None)?;
        let end = trajectory
            .terminal()
            .copied()
            .ok_or(ForwardError::InvalidDuration {
                duration: controls.duration(),
            })?;
        let error = TerminalError::between(&end, start.pose, goal);
        let arc = trajectory.arc_length();
        let distance_m = error.distance();
        let percent_of_arc = if arc > 0.0 {
            100.0 * distance_m / arc
        } else {
            f64::NAN
        };
        Ok(FlatMiss {
            error,
            distance_m,
            percent_of_arc,
            trajectory,
        })
    }
}

/// The integrator's observed global order on the kinetic model (docs/models.md, the
/// integrator study): Euler 1, midpoint 2; RK4 4 with memoryless actuation (ideal, slip) and
/// 2 when the actuators have dynamics (the lag's linear hold is second order).
pub fn observed_order(integrator: Integrator, memoryless_actuation: bool) -> u32 {
    match integrator {
        Integrator::Euler => 1,
        Integrator::Midpoint => 2,
        Integrator::Rk4 if memoryless_actuation => 4,
        Integrator::Rk4 => 2,
    }
}

/// The flat model's simulation settings: the 3D ones with the terrain skipped and the flat
/// integrator and step.
fn flat_sim_options(sim: &SimOptions, o: &GeneratorOptions) -> SimOptions {
    let mut flat = SimOptions {
        terrain_mode: TerrainMode::Flat,
        ..*sim
    };
    if let Some(integrator) = o.flat_integrator {
        flat.integrator = integrator;
    }
    if let Some(step) = o.flat_max_step_m {
        flat.max_ds_m = step;
        flat.max_dt_s = step / 0.2;
    }
    flat
}

fn validate(o: &GeneratorOptions) -> Result<(), InverseError> {
    if let Some(step) = o.flat_max_step_m
        && !(step.is_finite() && step > 0.0)
    {
        return Err(InverseError::InvalidOption {
            field: "flat_max_step_m",
            reason: "must be a positive number of metres",
        });
    }
    let t = &o.tolerances;
    for (field, v) in [
        ("tolerances.x_m", t.x_m),
        ("tolerances.y_m", t.y_m),
        ("tolerances.yaw_rad", t.yaw_rad),
        ("tolerances.omega_rad_s", t.omega_rad_s),
        ("tolerances.v_m_s", t.v_m_s),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(InverseError::InvalidOption {
                field,
                reason: "must be positive",
            });
        }
    }
    if !(o.fd_effect.is_finite() && o.fd_effect > 0.0) {
        return Err(InverseError::InvalidOption {
            field: "fd_effect",
            reason: "must be positive",
        });
    }
    if !(o.flat_fd_effect.is_finite() && o.flat_fd_effect > 0.0) {
        return Err(InverseError::InvalidOption {
            field: "flat_fd_effect",
            reason: "must be positive",
        });
    }
    if !(o.flat_tolerance_factor.is_finite() && o.flat_tolerance_factor > 0.0) {
        return Err(InverseError::InvalidOption {
            field: "flat_tolerance_factor",
            reason: "must be positive",
        });
    }
    if o.omega_degree == 0 || o.omega_degree > roughtraj_forward::MAX_DEGREE {
        return Err(InverseError::InvalidOption {
            field: "omega_degree",
            reason: "must be between 1 and 7",
        });
    }
    if o.max_iterations == 0 || o.max_flat_iterations == 0 {
        return Err(InverseError::InvalidOption {
            field: "max_iterations",
            reason: "must be at least 1",
        });
    }
    if o.constraints.count() == 0 {
        return Err(InverseError::NothingConstrained);
    }
    Ok(())
}

fn check_inputs(start: &StartState, goal: &Goal) -> Result<(), InverseError> {
    for (field, v) in [
        ("start.x", start.pose.x),
        ("start.y", start.pose.y),
        ("start.yaw", start.pose.yaw),
        ("start.v", start.velocity.v),
        ("start.omega", start.velocity.omega),
        ("goal.x", goal.x),
        ("goal.y", goal.y),
        ("goal.yaw", goal.yaw),
        ("goal.v", goal.v),
        ("goal.omega", goal.omega),
    ] {
        if !v.is_finite() {
            return Err(InverseError::NonFinite { field });
        }
    }
    Ok(())
}

/// Runs one Newton solve of `controls` against the goal on `terrain`. The returned point is
/// simulated once more for its full terminal error — as a recorded trajectory when `record`
/// (the caller needs it anyway), terminal-only otherwise.
#[allow(clippy::too_many_arguments)]
fn newton_stage<S: Suspension, A: ActuationModel, T: Terrain + ?Sized>(
    stage: &'static str,
    sim: &mut Simulator<S, A>,
    terrain: &T,
    start: &StartState,
    goal: &Goal,
    components: &[Component],
    tolerances: &Tolerances,
    controls: PolynomialControls,
    fd_effect: f64,
    max_iterations: usize,
    record: bool,
    jacobian: Option<JacobianStrategy>,
    known: Option<KnownEvaluation>,
    known_trajectory: Option<&Trajectory>,
) -> Result<(Stage, Option<Trajectory>), InverseError> {
    let initial_params = known.as_ref().map(|k| k.p);
    let n = controls.params().len();
    let m = components.len();
    let tol: Vec<f64> = components.iter().map(|c| tolerances.of(*c)).collect();
    let mut options = roughtraj_newton::SolverOptions::new(tol.clone());
    options.max_iterations = max_iterations;
    // Trust limit per step: the duration may change by at most 50% per step.
    let t0 = controls.duration();
    let mut max_step = vec![f64::INFINITY; n];
    max_step[n - 1] = 0.5 * t0.max(0.1);
    options.max_step = Some(max_step);
    let mut p = controls.params().to_vec();
    let min_duration = 1e-3 * t0.max(1e-3);
    let mut problem = TrajectoryProblem::new(
        sim,
        terrain,
        start,
        goal,
        components,
        &tol,
        controls,
        fd_effect,
        min_duration,
    )
    .with_known(known);
    problem = match jacobian {
        None | Some(JacobianStrategy::FiniteDifference) => problem,
        Some(JacobianStrategy::Broyden) => problem.with_broyden(),
        Some(JacobianStrategy::Surrogate) => problem.with_surrogate(),
    };
    if record {
        problem = problem.recording();
    }
    let mut history: Vec<IterationSummary> = Vec::new();
    let xy = IterationSummary::position_indices(components);
    let mut observer = |r: &IterationRecord<'_>| history.push(IterationSummary::of(r, xy));
    let mut solver =
        roughtraj_newton::Solver::new(n, m, options).map_err(|e| InverseError::Solver {
            stage,
            message: e.to_string(),
        })?;
    let report = solver.solve_observed(&mut problem, &mut p, &mut observer);
    let report = match report {
        Ok(r) => r,
        Err(roughtraj_newton::SolveError::InitialEvaluation(source)) => {
            return Err(InverseError::Start {
                stage,
                source: Box::new(source),
            });
        }
        Err(e) => {
            return Err(InverseError::Solver {
                stage,
                message: e.to_string(),
            });
        }
    };
    // The terminal state at the returned point: the last residual evaluation's when it was
    // there (and its recorded samples), else one more simulation.
    let mut controls = problem.controls;
    controls
        .set_params(&p)
        .map_err(|source| InverseError::Start {
            stage,
            source: Box::new(source),
        })?;
    let to_error = |source| InverseError::Start {
        stage,
        source: Box::new(source),
    };
    let at_last = problem.last_params() == Some(&p[..]);
    let reused = match (record, at_last) {
        (true, true) => problem.take_recorded(&p).and_then(|samples| {
            let end = samples.last().copied()?;
            let suspension = problem.sim.settler().suspension();
            Some((
                end,
                Some(Trajectory {
                    samples,
                    joint_names: suspension.joint_names().to_vec(),
                    wheel_names: suspension.wheel_names().to_vec(),
                }),
            ))
        }),
        (false, true) => problem.last_state().map(|s| (*s, None)),
        _ => None,
    };
    // Converged where it started (the known evaluation): its recorded trajectory is the answer.
    let reused = reused.or_else(|| {
        let start_p = initial_params?;
        let t = known_trajectory.filter(|_| start_p.get(..p.len()) == Some(&p[..]))?;
        Some((*t.terminal()?, Some(t.clone())))
    });
    let (end, trajectory) = match reused {
        Some(x) => x,
        None if record => {
            problem.evaluations += 1;
            let t = problem
                .sim
                .simulate_trajectory(terrain, start, &controls, None)
                .map_err(to_error)?;
            let end = t.terminal().copied().ok_or(InverseError::Solver {
                stage,
                message: "the final simulation recorded no samples".to_string(),
            })?;
            (end, Some(t))
        }
        None => {
            problem.evaluations += 1;
            let end = problem
                .sim
                .simulate_terminal(terrain, start, &controls, None)
                .map_err(to_error)?;
            (end, None)
        }
    };
    let error = TerminalError::between(&end, start.pose, goal);
    let stage = Stage {
        termination: report.termination,
        iterations: report.iterations,
        simulations: problem.evaluations,
        exact_jacobians: problem.exact_jacobians,
        approximate_jacobians: problem.approximate_jacobians,
        surrogate_simulations: problem.surrogate_evaluations,
        error,
        controls,
        history,
    };
    Ok((stage, trajectory))
}

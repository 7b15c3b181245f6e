//! The trajectory generator: closed-form guess → flat (2D) solve → full (3D) solve.

use roughtraj_actuator::ActuationModel;
use roughtraj_forward::{
    Controls, ForwardError, IdentityActuation, PolynomialControls, SimOptions, Simulator,
    SpeedProfile, StartState, Trajectory,
};
use roughtraj_newton::Termination;
use roughtraj_suspension::{Settler, Suspension};
use roughtraj_terrain::{Plane, Terrain};

use crate::goal::{Component, Goal, TerminalError};
use crate::guess::flat_guess;
use crate::options::{flat_sim_options, validate};
use crate::planar::FlatModel;
use crate::problem::KnownEvaluation;
use crate::stage::{KnownStart, StageConfig, newton_stage};
use crate::{
    FlatMiss, FlatMissError, GeneratorOptions, IntegrationEstimate, InverseError, JacobianStrategy,
    Plan, SpeedFreedom, StageKind, StageSummary, observed_order,
};

/// The hint for a failed forward plan to a goal behind the start: a cubic yaw-rate profile
/// driven forwards must loop around to reach it, which it rarely can; backing up can.
fn behind_hint(start: &StartState, goal: &Goal) -> Option<&'static str> {
    (start.velocity.v > 0.0 && goal.v >= 0.0 && goal.x < 0.0 && goal.x.abs() > goal.y.abs())
        .then_some(
            "the goal is behind the start and the speeds are forward: a forward plan would have \
             to loop around to it; give negative start and goal speeds (v < 0) to back up to it",
        )
}

/// A flat solve that did not converge still seeds the 3D solve if its position error is at
/// most this fraction of the goal distance; farther off it is reported as the failure.
const FLAT_SEED_MAX_MISS: f64 = 0.25;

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
                stage: StageKind::Full,
                source: Box::new(source),
            }
        })?;
        let flat = Simulator::new(settler, IdentityActuation, flat_opts).map_err(|source| {
            InverseError::Start {
                stage: StageKind::Flat,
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
                stage: StageKind::Flat,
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
    pub fn solve_flat(
        &mut self,
        start: &StartState,
        goal: &Goal,
    ) -> Result<StageSummary, InverseError> {
        self.solve_flat_from(start, goal, None)
    }

    /// [`Generator::solve_flat`] from a given initial guess instead of the closed-form one:
    /// `initial` is the flat stage's parameter vector `[ω₁ … ω_n, t_f]` (the ω coefficients of
    /// degree `omega_degree`, then the duration; the speed is tied to v0 → v_f), e.g. from a
    /// lookup table of solved goals, or None for the closed-form guess.
    ///
    /// # Errors
    /// As [`Generator::solve_flat`]; [`InverseError::Start`] when `initial` has the wrong
    /// length, a non-finite value or a duration that is not positive.
    pub fn solve_flat_from(
        &mut self,
        start: &StartState,
        goal: &Goal,
        initial: Option<&[f64]>,
    ) -> Result<StageSummary, InverseError> {
        check_inputs(start, goal)?;
        let o = &self.options;
        if let Some(p) = initial {
            let mut controls = PolynomialControls::new(
                start.velocity.v,
                start.velocity.omega,
                o.omega_degree,
                SpeedProfile::TerminalSpeed { v_f: goal.v },
                1.0,
            )
            .map_err(|source| InverseError::Start {
                stage: StageKind::Flat,
                source: Box::new(source),
            })?;
            controls
                .set_params(p)
                .map_err(|source| InverseError::Start {
                    stage: StageKind::Flat,
                    source: Box::new(source),
                })?;
            return self.solve_flat_controls(start, goal, controls);
        }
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
            reason: "the goal is at the start, the start and goal speeds are both zero, or \
                     they have opposite signs (a cusp, where the vehicle stops and the steering \
                     is undetermined: plan the forward and the reverse legs separately)",
        })?;
        let mut controls = PolynomialControls::new(
            start.velocity.v,
            start.velocity.omega,
            o.omega_degree,
            SpeedProfile::TerminalSpeed { v_f: goal.v },
            guess.t_f,
        )
        .map_err(|source| InverseError::Start {
            stage: StageKind::Flat,
            source: Box::new(source),
        })?;
        let mut p = controls.params().to_vec();
        for (k, c) in guess.abc.iter().enumerate().take(o.omega_degree) {
            p[k] = *c;
        }
        controls
            .set_params(&p)
            .map_err(|source| InverseError::Start {
                stage: StageKind::Flat,
                source: Box::new(source),
            })?;
        self.solve_flat_controls(start, goal, controls)
    }

    /// The flat solve from `controls`.
    fn solve_flat_controls(
        &mut self,
        start: &StartState,
        goal: &Goal,
        controls: PolynomialControls,
    ) -> Result<StageSummary, InverseError> {
        let o = &self.options;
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
            *t *= o.flat.tolerance_factor;
        }
        let (fd, iters) = (o.flat.fd_effect, o.flat.max_iterations);
        if o.flat.model == FlatModel::ClosedForm {
            return crate::planar::solve_flat_stage(
                goal,
                &components,
                &tolerances,
                controls,
                iters,
            );
        }
        let (stage, _) = newton_stage(
            &mut self.flat,
            &Plane::FLAT,
            start,
            goal,
            StageConfig {
                kind: StageKind::Flat,
                components: &components,
                tolerances: &tolerances,
                fd_effect: fd,
                max_iterations: iters,
                record: false,
                jacobian: JacobianStrategy::FiniteDifference,
            },
            controls,
            KnownStart::default(),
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
    ) -> Result<Plan, InverseError> {
        self.generate_from(terrain, start, goal, None)
    }

    /// [`Generator::generate`] with the flat stage started from `initial` (see
    /// [`Generator::solve_flat_from`]) instead of the closed-form guess.
    ///
    /// # Errors
    /// As [`Generator::generate`] and [`Generator::solve_flat_from`].
    pub fn generate_from<T: Terrain + ?Sized>(
        &mut self,
        terrain: &T,
        start: &StartState,
        goal: &Goal,
        initial: Option<&[f64]>,
    ) -> Result<Plan, InverseError> {
        let flat = self.solve_flat_from(start, goal, initial)?;
        if !flat.converged() && flat.error.distance() > FLAT_SEED_MAX_MISS * goal.distance() {
            // A flat solution this far off is no seed; report it rather than chase it in 3D.
            let trajectory = self
                .flat
                .simulate_trajectory(&Plane::FLAT, start, &flat.controls, None)
                .map_err(|source| InverseError::FinalSimulation {
                    stage: StageKind::Flat,
                    source: Box::new(source),
                })?;
            let iterations = flat.iterations;
            let termination = flat.termination;
            let best = Plan {
                stage: flat.clone(),
                flat,
                flat_miss: None,
                flat_miss_error: Some(FlatMissError::FlatNotConverged),
                trajectory,
                integration: None,
            };
            return Err(InverseError::NotConverged {
                hint: behind_hint(start, goal),
                stage: StageKind::Flat,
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
                    stage: StageKind::Full,
                    source: Box::new(source),
                })?
        };
        let (flat_miss, flat_miss_error, drive_jacobian) =
            match self.drive(terrain, start, goal, &controls) {
                Ok((m, j)) => (Some(m), None, j),
                Err(e) => (None, Some(FlatMissError::Drive(e)), None),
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
                        jacobian: drive_jacobian,
                        attitudes: m
                            .trajectory
                            .samples
                            .iter()
                            .map(roughtraj_forward::ReplayPoint::of)
                            .collect(),
                    }
                }),
                _ => None,
            };
            let (stage, trajectory) = newton_stage(
                &mut self.full,
                terrain,
                start,
                goal,
                StageConfig {
                    kind: StageKind::Full,
                    components: &components,
                    tolerances: &o.tolerances,
                    fd_effect: o.fd_effect,
                    max_iterations: o.max_iterations,
                    record: true,
                    jacobian: o.jacobian,
                },
                controls,
                KnownStart {
                    evaluation: known,
                    trajectory: flat_miss.as_ref().map(|m| &m.trajectory),
                },
            )?;
            (stage, trajectory)
        };
        let trajectory = match trajectory {
            Some(t) => t,
            None => self
                .full
                .simulate_trajectory(terrain, start, &stage.controls, None)
                .map_err(|source| InverseError::FinalSimulation {
                    stage: StageKind::Full,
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
        let solution = Plan {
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
                hint: behind_hint(start, goal),
                stage: StageKind::Full,
                termination,
                iterations,
                best: Box::new(solution),
            })
        }
    }

    /// The integration-error estimate of `controls`, whose simulation is `trajectory` (see
    /// [`IntegrationEstimate`]): one terminal-only simulation with half the steps for memoryless
    /// actuation, twice the steps with actuator dynamics (or when there are too few to halve,
    /// or the coarse simulation fails). None when that simulation fails.
    pub fn integration_estimate<T: Terrain + ?Sized>(
        &mut self,
        terrain: &T,
        start: &StartState,
        controls: &PolynomialControls,
        trajectory: &Trajectory,
    ) -> Option<IntegrationEstimate> {
        let end = trajectory.terminal()?;
        let steps = trajectory.samples.len().checked_sub(1)?.max(1);
        let order = observed_order(
            self.full.options().integrator,
            self.full.actuation().discretisation_order(),
        );
        // The companion simulation: half the steps (a quarter of the cost of twice the steps)
        // with memoryless actuation, whose error is in its asymptotic range at half the steps
        // (estimate / true 0.91–1.01 on the crater); else — actuator dynamics, whose error
        // ratio on halving the steps is still far from 2^p there (the cubic-hold lag: ~6, so
        // the coarse estimate would be a third of the error), too few steps to halve, or the
        // coarse drive fails — twice the steps.
        let coarse = (steps >= 2 && self.full.actuation().is_memoryless())
            .then(|| {
                self.full
                    .simulate_terminal(terrain, start, controls, Some(steps / 2))
                    .ok()
                    .map(|s| (s, steps / 2))
            })
            .flatten();
        let (other, other_steps) = match coarse {
            Some(c) => c,
            None => (
                self.full
                    .simulate_terminal(terrain, start, controls, Some(2 * steps))
                    .ok()?,
                2 * steps,
            ),
        };
        // e(h) ≈ C·h^p with h ∝ 1/steps: y_other − y_n = e_n·((n/m)^p − 1).
        let q = (steps as f64 / other_steps as f64).powi(i32::try_from(order).unwrap_or(1));
        let factor = 1.0 / (q - 1.0).abs();
        let position_m = factor * (end.x - other.x).hypot(end.y - other.y);
        let yaw_rad =
            factor * roughtraj_forward::wrap_angle(end.yaw_unwrapped - other.yaw_unwrapped).abs();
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
    ) -> Result<(FlatMiss, Option<roughtraj_forward::TerminalJacobian>), ForwardError> {
        // With exact Jacobians the drive (the 3D solve's first evaluation) also yields its
        // Jacobian, from the same simulation.
        let (trajectory, jacobian) = if self.options.jacobian == JacobianStrategy::Sensitivity {
            let steps = self.full.step_count(terrain, controls)?;
            let mut samples = Vec::with_capacity((steps + 1).min(1 << 16));
            let jacobian = self.full.simulate_with_jacobian(
                terrain,
                start,
                controls,
                Some(steps),
                &mut |s| samples.push(*s),
            )?;
            let suspension = self.full.settler().suspension();
            let trajectory = Trajectory {
                samples,
                joint_names: suspension.joint_names().to_vec(),
                wheel_names: suspension.wheel_names().to_vec(),
            };
            (trajectory, Some(jacobian))
        } else {
            let trajectory = self
                .full
                .simulate_trajectory(terrain, start, controls, None)?;
            (trajectory, None)
        };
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
        Ok((
            FlatMiss {
                error,
                distance_m,
                percent_of_arc,
                trajectory,
            },
            jacobian,
        ))
    }
}

pub(crate) fn check_inputs(start: &StartState, goal: &Goal) -> Result<(), InverseError> {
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

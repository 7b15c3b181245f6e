//! roughtraj: trajectory generation for wheeled robots on rough terrain.
//!
//! Given a start and a goal posture, a terrain whose 3D shape is known and a vehicle model, find
//! the controls — a cubic angular-velocity polynomial ω(t) = ω0 + a t + b t² + c t³ and a linear
//! speed profile v(t) = v0 + d t over a duration t_f — whose *predicted* motion ends at the goal.
//! The prediction runs through terrain-following suspension (attitude, altitude and joint angles
//! from making every wheel touch the terrain), actuator dynamics and wheel slip; the generator
//! inverts it numerically (Howard & Kelly, "Trajectory Generation on Rough Terrain Considering
//! Actuator Dynamics").
//!
//! This facade re-exports the workspace's crates under one roof and adds:
//! - [`Vehicle`]: suspension + contact model + actuation + simulation settings, from a vehicle
//!   file ([`Vehicle::from_file`], docs/vehicles.md) or a preset ([`Vehicle::preset`]: `rocky7`,
//!   JPL's Rocky 7 rocker-bogie rover, the reference vehicle; `osr`, `curiosity`, `husky`);
//! - [`Planner`]: terrain + vehicle + settings, with a one-call [`Planner::plan`] of a
//!   [`PlanRequest`] (start state and goal; [`Planner::plan_scenario`] takes a scenario's) and
//!   [`Planner::plan_batch`] for many requests in parallel;
//! - [`Scenario`]: the serde description of a planning problem (TOML or JSON files);
//! - [`hazards`]: roll, pitch, tip-over stability margin, belly clearance, joint margins and
//!   lifted wheels along a trajectory, checked against the vehicle's limits
//!   ([`Planner::plan_checked`], `[solver] reject_hazards`).
//!
//! | crate | what it does |
//! |---|---|
//! | [`terrain`] | height fields: analytic surfaces, DEM grids, file readers |
//! | [`newton`] | dense Newton / Gauss–Newton / minimum-norm solver |
//! | [`suspension`] | suspension kinematics and the contact solver |
//! | [`actuator`] | rate kinematics, actuator dynamics, wheel slip |
//! | [`forward`] | control primitives and forward simulation |
//! | [`inverse`] | trajectory generation by inverting the forward model |
//! | [`vehicles`] | vehicle description files and the shipped presets |
//!
//! # Example: the paper's crater
//! ```
//! use roughtraj::{Planner, Scenario};
//!
//! let scenario = Scenario::crater_demo();
//! let mut planner = scenario.planner(std::path::Path::new(".")).unwrap();
//! let solution = planner.plan_scenario(&scenario).unwrap();
//! assert!(solution.converged());
//! let miss = solution.flat_miss.as_ref().unwrap();
//! println!(
//!     "3D: {} iterations, error {:.2e} m; 2D solution on the crater misses by {:.3} m ({:.1}%)",
//!     solution.stage.iterations,
//!     solution.error().distance(),
//!     miss.distance_m,
//!     miss.percent_of_arc
//! );
//! ```

pub mod hazards;
mod scenario;
mod vehicle;

use std::sync::Arc;

use rayon::prelude::*;
use roughtraj_actuator::{Actuation, ActuatorError};
use roughtraj_forward::{StartState, Trajectory};
use roughtraj_inverse::{Generator, GeneratorOptions, Goal, InverseError, Plan};
use roughtraj_suspension::hazard::{HazardError, HazardOptions};
use roughtraj_suspension::{Configuration, PlanarPose, SettleError, Settler};
use roughtraj_terrain::{Terrain, TerrainBuildError};

pub use hazards::{HazardRejection, HazardReport};
pub use scenario::{
    CRATER_TOML, InvalidField, Preset, Scenario, ScenarioError, Start, VehicleSpec, line_column,
    toml_field_line,
};
pub use vehicle::{SharedSuspension, Vehicle};

pub use roughtraj_actuator as actuator;
pub use roughtraj_forward as forward;
pub use roughtraj_inverse as inverse;
pub use roughtraj_newton as newton;
pub use roughtraj_suspension as suspension;
pub use roughtraj_terrain as terrain;
pub use roughtraj_vehicle as vehicles;

/// The message of `error` followed by its chain of sources, `: `-separated: the whole story of
/// a failure in one line, e.g. `the 3D solve could not start: the vehicle left the terrain at
/// step 12, …: wheel 3 is off the terrain: (7.2, 1.0) is outside the domain …`.
///
/// The workspace's errors follow one convention: a variant's message says what failed in its own
/// layer and does not repeat its cause, which is its [`source`](std::error::Error::source).
/// Whoever shows an error to a person walks the chain, with this function (or anyhow's `{:#}`).
/// A source whose text the message already contains (a foreign error that prints its own cause)
/// is not repeated.
///
/// ```
/// let e = roughtraj::Scenario::from_path(std::path::Path::new("no/such/file.toml")).unwrap_err();
/// let report = roughtraj::error_report(&e);
/// assert!(report.starts_with("cannot read scenario file no/such/file.toml: "));
/// ```
pub fn error_report(error: &(dyn std::error::Error + 'static)) -> String {
    let mut message = error.to_string();
    let mut next = error.source();
    while let Some(source) = next {
        let text = source.to_string();
        if !message.contains(&text) {
            message.push_str(": ");
            message.push_str(&text);
        }
        next = source.source();
    }
    message
}

/// Why planning (or setting up a planner) failed.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The terrain could not be built.
    #[error("the terrain could not be built")]
    Terrain(#[source] TerrainBuildError),
    /// The actuation settings are invalid.
    #[error("the vehicle's actuation settings are invalid")]
    Actuation(#[source] ActuatorError),
    /// The vehicle (preset or file) could not be read or is invalid.
    #[error("the vehicle could not be read or is invalid")]
    Vehicle(#[source] roughtraj_vehicle::VehicleError),
    /// The generator failed (including non-convergence, with the best iterate).
    #[error(transparent)]
    Inverse(#[from] InverseError),
    /// The hazards of the solved trajectory could not be evaluated.
    #[error("the hazards of the planned trajectory could not be evaluated")]
    Hazards(#[source] HazardError),
    /// The plan violates the vehicle's hazard limits and `[solver] reject_hazards` is set: the
    /// offending sample, measure, value and limit, with the solution.
    #[error(transparent)]
    HazardLimit(#[from] Box<HazardRejection>),
}

impl PlanError {
    /// The solution a failed plan carries: the best iterate of a plan that did not converge
    /// ([`InverseError::NotConverged`]) or whose integration error is above the tolerances
    /// ([`InverseError::IntegrationError`]), or the converged plan `reject_hazards` refused
    /// ([`PlanError::HazardLimit`]); None for the other failures.
    pub fn solution(&self) -> Option<&Plan> {
        match self {
            Self::Inverse(e) => e.solution(),
            Self::HazardLimit(r) => Some(&r.solution),
            _ => None,
        }
    }
}

/// One planning problem on a planner's terrain: where the vehicle starts (pose in the world and
/// current velocity) and the goal, relative to the start.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanRequest {
    /// The start state (actuators in steady state at its velocity).
    pub start: StartState,
    /// The goal, in the start's frame.
    pub goal: Goal,
}

impl PlanRequest {
    /// A request from `start` to `goal` (relative to the start).
    pub fn new(start: StartState, goal: Goal) -> Self {
        Self { start, goal }
    }
}

/// A plan with the hazards along its trajectory ([`Planner::plan_checked`]).
#[derive(Debug, Clone)]
pub struct CheckedPlan {
    /// The converged solution.
    pub solution: Plan,
    /// The hazards of its trajectory, with any violations of the vehicle's limits (allowed
    /// when `reject_hazards` is off).
    pub hazards: HazardReport,
}

/// Terrain + vehicle + generator settings: plans trajectories with one call.
#[derive(Debug, Clone)]
pub struct Planner {
    terrain: Arc<dyn Terrain>,
    vehicle: Vehicle,
    generator: Generator<SharedSuspension, Actuation>,
    settler: Settler<SharedSuspension>,
    hazard_options: HazardOptions,
}

impl Planner {
    /// A planner for `vehicle` on `terrain`.
    pub fn new(
        terrain: Arc<dyn Terrain>,
        vehicle: Vehicle,
        options: GeneratorOptions,
    ) -> Result<Self, PlanError> {
        let generator = Generator::new(
            vehicle.settler(),
            vehicle.actuation.clone(),
            vehicle.simulation,
            options,
        )?;
        let settler = vehicle.settler();
        Ok(Self {
            terrain,
            vehicle,
            generator,
            settler,
            hazard_options: HazardOptions::default(),
        })
    }

    /// Plans `request` on this planner's terrain. On non-convergence the error carries the
    /// best iterate ([`PlanError::solution`]). Hazards are not evaluated here, and
    /// `reject_hazards` is not applied: use [`plan_checked`](Self::plan_checked).
    ///
    /// # Errors
    /// [`PlanError::Inverse`]: the generator's error ([`InverseError::NotConverged`] with the
    /// best iterate, a start or goal that is not finite, a motion that leaves the map, …).
    pub fn plan(&mut self, request: &PlanRequest) -> Result<Plan, PlanError> {
        self.plan_from(request, None)
    }

    /// Plans a scenario's start → goal (its `start` and `goal`; the terrain, vehicle and
    /// settings are this planner's).
    ///
    /// # Errors
    /// As [`plan`](Self::plan).
    pub fn plan_scenario(&mut self, scenario: &Scenario) -> Result<Plan, PlanError> {
        self.plan(&scenario.request())
    }

    /// [`plan`](Self::plan) with the flat stage started from `initial` (its parameters
    /// `[ω₁ … ω_n, t_f]`, e.g. a lookup table's interpolated seed) instead of the closed-form
    /// guess; None plans as `plan` does.
    ///
    /// # Errors
    /// As [`plan`](Self::plan); [`InverseError::Start`] for a malformed `initial`.
    pub fn plan_from(
        &mut self,
        request: &PlanRequest,
        initial: Option<&[f64]>,
    ) -> Result<Plan, PlanError> {
        Ok(self.generator.generate_from(
            self.terrain.as_ref(),
            &request.start,
            &request.goal,
            initial,
        )?)
    }

    /// Plans every request on rayon's thread pool, each from a fresh copy of this planner's
    /// generator, so the results are those of [`plan`](Self::plan) for each request alone, in
    /// the order of `requests`, whatever the thread count.
    pub fn plan_batch(&self, requests: &[PlanRequest]) -> Vec<Result<Plan, PlanError>> {
        requests
            .par_iter()
            .map(|request| {
                let mut generator = self.generator.clone();
                Ok(generator.generate(self.terrain.as_ref(), &request.start, &request.goal)?)
            })
            .collect()
    }

    /// Plans like [`plan`](Self::plan), then evaluates the hazards along the trajectory
    /// against the vehicle's [`limits`](Vehicle::limits). With `[solver] reject_hazards`
    /// (`GeneratorOptions::reject_hazards`) a violation is an error,
    /// [`PlanError::HazardLimit`], naming the first violating sample, the measure, its value
    /// and the limit (the solution attached); without it the violations are in
    /// [`CheckedPlan::hazards`].
    ///
    /// # Errors
    /// [`PlanError::Inverse`] as [`plan`](Self::plan); [`PlanError::Hazards`] when the hazards
    /// cannot be evaluated; [`PlanError::HazardLimit`] as above.
    pub fn plan_checked(&mut self, request: &PlanRequest) -> Result<CheckedPlan, PlanError> {
        let solution = self.plan(request)?;
        let report = self
            .hazards(&solution.trajectory)
            .map_err(PlanError::Hazards)?;
        if self.generator.options().reject_hazards {
            let (solution, hazards) = hazards::reject_violations(solution, report)?;
            Ok(CheckedPlan { solution, hazards })
        } else {
            Ok(CheckedPlan {
                solution,
                hazards: report,
            })
        }
    }

    /// The hazards along `trajectory` (simulated with this planner's vehicle and terrain),
    /// against the vehicle's limits.
    ///
    /// # Errors
    /// [`HazardError`] when a sample's measures cannot be computed.
    pub fn hazards(&self, trajectory: &Trajectory) -> Result<HazardReport, HazardError> {
        hazards::evaluate_trajectory(
            self.vehicle.suspension.as_ref(),
            self.terrain.as_ref(),
            &self.vehicle.body,
            &self.vehicle.limits,
            trajectory,
            &self.hazard_options,
        )
    }

    /// The hazard evaluation's settings (lift tolerance, underside grid).
    pub fn hazard_options(&self) -> &HazardOptions {
        &self.hazard_options
    }

    /// Replaces the hazard evaluation's settings.
    ///
    /// # Errors
    /// [`HazardError::InvalidOptions`] for an invalid setting (the old ones are kept).
    pub fn set_hazard_options(&mut self, options: HazardOptions) -> Result<(), HazardError> {
        options.validate()?;
        self.hazard_options = options;
        Ok(())
    }

    /// Settles the vehicle's suspension at one pose (cold start).
    pub fn settle(&mut self, pose: PlanarPose) -> Result<Configuration, SettleError> {
        self.settler.settle(self.terrain.as_ref(), pose, None, &[])
    }

    /// The terrain.
    pub fn terrain(&self) -> &Arc<dyn Terrain> {
        &self.terrain
    }

    /// The vehicle.
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }

    /// The generator (for finer control: flat solves, options).
    pub fn generator(&mut self) -> &mut Generator<SharedSuspension, Actuation> {
        &mut self.generator
    }
}

/// The README's code examples, compiled as doctests so the README stays true.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;

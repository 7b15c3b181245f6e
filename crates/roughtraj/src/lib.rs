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
//! - [`Planner`]: terrain + vehicle + settings, with a one-call [`Planner::plan`];
//! - [`Scenario`]: the serde description of a planning problem (TOML or JSON files).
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
//! let solution = planner.plan(&scenario.start, &scenario.goal).unwrap();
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

mod scenario;
mod vehicle;

use std::sync::Arc;

use roughtraj_actuator::{Actuation, ActuatorError};
use roughtraj_inverse::{Generator, GeneratorOptions, Goal, InverseError, Solution};
use roughtraj_suspension::{Configuration, PlanarPose, SettleError, Settler};
use roughtraj_terrain::{Terrain, TerrainBuildError};

pub use scenario::{
    InvalidField, Preset, Scenario, ScenarioError, Start, VehicleSpec, line_column, toml_field_line,
};
pub use vehicle::{SharedSuspension, Vehicle};

pub use roughtraj_actuator as actuator;
pub use roughtraj_forward as forward;
pub use roughtraj_inverse as inverse;
pub use roughtraj_newton as newton;
pub use roughtraj_suspension as suspension;
pub use roughtraj_terrain as terrain;
pub use roughtraj_vehicle as vehicles;

/// Why planning (or setting up a planner) failed.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The terrain could not be built.
    #[error("terrain: {0}")]
    Terrain(#[source] TerrainBuildError),
    /// The actuation settings are invalid.
    #[error("vehicle actuation: {0}")]
    Actuation(#[source] ActuatorError),
    /// The vehicle (preset or file) could not be read or is invalid.
    #[error("vehicle: {0}")]
    Vehicle(#[source] roughtraj_vehicle::VehicleError),
    /// The generator failed (including non-convergence, with the best iterate).
    #[error(transparent)]
    Inverse(#[from] InverseError),
}

/// Terrain + vehicle + generator settings: plans trajectories with one call.
#[derive(Debug, Clone)]
pub struct Planner {
    terrain: Arc<dyn Terrain>,
    vehicle: Vehicle,
    generator: Generator<SharedSuspension, Actuation>,
    settler: Settler<SharedSuspension>,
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
        })
    }

    /// Plans from `start` to `goal` (relative to the start). On non-convergence the error
    /// carries the best iterate ([`InverseError::NotConverged`]).
    pub fn plan(&mut self, start: &Start, goal: &Goal) -> Result<Solution, InverseError> {
        self.generator
            .generate(self.terrain.as_ref(), &start.state(), goal)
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

//! Why trajectory generation failed.

use roughtraj_forward::ForwardError;
use roughtraj_newton::{SolveError, Termination};

use crate::planar::PlanarError;

use crate::{IntegrationEstimate, Plan};

/// Which of the two Newton solves a report or an error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StageKind {
    /// The flat-ground, ideal-actuator (2D) solve that seeds the 3D one.
    Flat,
    /// The full-model (3D) solve on the terrain.
    Full,
}

impl std::fmt::Display for StageKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Flat => "flat",
            Self::Full => "3D",
        })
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
    #[error("the {stage} solve could not start")]
    Start {
        /// Which solve.
        stage: StageKind,
        /// The forward model's error.
        #[source]
        source: Box<ForwardError>,
    },
    /// The Newton solver could not run the solve on the forward model: its options do not fit
    /// the problem, or a Jacobian could not be evaluated.
    #[error("the {stage} Newton solver could not run")]
    Solver {
        /// Which solve.
        stage: StageKind,
        /// The solver's error.
        #[source]
        source: Box<SolveError<ForwardError>>,
    },
    /// The Newton solver could not run the flat solve on the closed-form flat model
    /// ([`FlatModel::ClosedForm`](crate::FlatModel::ClosedForm)).
    #[error("the flat Newton solver could not run on the closed-form flat model")]
    FlatModelSolver {
        /// The solver's error.
        #[source]
        source: Box<SolveError<PlanarError>>,
    },
    /// The solve ran, but its final controls could not be simulated again to record the
    /// returned trajectory (or, for a failed flat solve, the best iterate's).
    #[error("the {stage} solve's final controls could not be simulated")]
    FinalSimulation {
        /// Which solve.
        stage: StageKind,
        /// The forward model's error.
        #[source]
        source: Box<ForwardError>,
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
        solution: Box<Plan>,
    },
    /// The closed-form flat model could not evaluate the flat solve's initial point.
    #[error("the flat solve could not start on the closed-form flat model")]
    FlatModel {
        /// The model's error.
        #[source]
        source: PlanarError,
    },
    /// The solve ran but did not converge: the best iterate is attached.
    #[error(
        "the {stage} solve did not converge ({termination:?} after {iterations} iterations); best terminal error: x {:.4} m, y {:.4} m, yaw {:.4} rad, omega {:.4} rad/s, v {:.4} m/s{}",
        best.error().x, best.error().y, best.error().yaw, best.error().omega, best.error().v,
        hint.map_or(String::new(), |h| format!(" ({h})"))
    )]
    NotConverged {
        /// A suggestion for what to change, when the failure has a recognisable cause (e.g. a
        /// goal behind the start with forward speeds).
        hint: Option<&'static str>,
        /// Which solve.
        stage: StageKind,
        /// Why the solver stopped.
        termination: Termination,
        /// Iterations taken.
        iterations: usize,
        /// The best iterate: its controls, error and trajectory.
        best: Box<Plan>,
    },
}

impl InverseError {
    /// The solution the error carries: the best iterate of a solve that did not converge, or
    /// the converged solution whose integration error is above the tolerances; None otherwise.
    pub fn solution(&self) -> Option<&Plan> {
        match self {
            Self::NotConverged { best, .. } => Some(best),
            Self::IntegrationError { solution, .. } => Some(solution),
            _ => None,
        }
    }
}

//! What a solve returns: the stages' reports, the 2D miss, the integration-error estimate and
//! the solution.

use roughtraj_forward::{ForwardError, Integrator, PolynomialControls, Trajectory};
use roughtraj_newton::{IterationRecord, Termination};

use crate::goal::{Component, TerminalError};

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
pub struct StageSummary {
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

impl StageSummary {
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

/// Why the flat (2D) solution was not driven over the real terrain ([`Plan::flat_miss`] is
/// None).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FlatMissError {
    /// The flat solve did not converge close enough to seed the 3D solve, so its answer was not
    /// driven.
    #[error("the flat solve did not converge")]
    FlatNotConverged,
    /// The drive failed (e.g. it left the map): the forward model's error.
    #[error(transparent)]
    Drive(ForwardError),
}

/// How far the forward model's terminal posture lies from the continuous-time model's, for the
/// solution's controls: the discretisation error that the terminal error does not show.
///
/// Estimated by Richardson extrapolation. The solution's controls are simulated again with
/// half the steps for memoryless actuation (n → m = ⌊n/2⌋), twice the steps with actuator
/// dynamics (whose error is not yet in its asymptotic range at half the default steps: the
/// cubic-hold lag's error shrinks ~6× on halving where 2^4 = 16 is assumed) or when n < 2 or
/// the coarse simulation fails; with
/// the global error e(h) ≈ C h^p of an order-p integrator and h ∝ 1/steps,
/// e(h_n) ≈ |y_m − y_n| / ((n/m)^p − 1) — for m = n/2, |y_m − y_n| / (2^p − 1). The coarse
/// companion costs a quarter of the fine one (n/2 steps instead of 2n) and measured as well on
/// the §6.1 crater: estimate / true error 0.91–1.01 against RK4 at 2 mm steps, for Euler 2.5 cm
/// and RK4 with and without lags (crates/inverse/tests/it/integration.rs). The order used is
/// the integrator's *observed* order on this model ([`observed_order`]; docs/models.md's
/// integrator study).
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
pub struct Plan {
    /// The flat, ideal-actuator (2D) solve that seeded the 3D solve.
    pub flat: StageSummary,
    /// The 2D solution driven over the real terrain with the full model (None when that
    /// motion fails, e.g. leaves the map; see `flat_miss_error`).
    pub flat_miss: Option<FlatMiss>,
    /// Why the 2D solution was not driven on the terrain, if it was not.
    pub flat_miss_error: Option<FlatMissError>,
    /// The 3D solve (a copy of the flat stage when `flat_only`).
    pub stage: StageSummary,
    /// The full trajectory of the final controls on the real terrain.
    pub trajectory: Trajectory,
    /// The integration-error estimate of the final controls (None when
    /// `GeneratorOptions::check_integration` is off, or when the half-step simulation failed).
    pub integration: Option<IntegrationEstimate>,
}

impl Plan {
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

/// The forward model's global order (docs/models.md, the integrator study): the integrator's
/// (Euler 1, midpoint 2, RK4 4), or the actuators' discretisation order where it is lower
/// (`actuation_order`, from `ActuationModel::discretisation_order`: None for memoryless
/// actuation — ideal, slip —; a lag's hold degree + 1, so 4 for the default cubic hold and 2 for
/// the linear one; 2 for delays and rate limits).
pub fn observed_order(integrator: Integrator, actuation_order: Option<u32>) -> u32 {
    let own = match integrator {
        Integrator::Euler => 1,
        Integrator::Midpoint => 2,
        Integrator::Rk4 => 4,
    };
    actuation_order.map_or(own, |a| own.min(a.max(1)))
}

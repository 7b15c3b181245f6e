//! What a solve returns: the termination reason, counts, and per-iteration records.

use serde::{Deserialize, Serialize};

/// Why the solver stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Termination {
    /// Every |r_i| ≤ tol_i.
    Converged,
    /// `max_iterations` accepted steps without convergence.
    IterationLimit,
    /// No further progress: the line search (or damping) could not find an acceptable trial
    /// point (merit not decreased, evaluations failed), or the step became negligible
    /// (`step_tolerance`). Failed trial evaluations are counted in
    /// [`Report::failed_evaluations`].
    Stalled,
    /// The merit grew beyond `divergence_factor` × its initial value (only without line search).
    Diverging,
    /// The (weighted) Jacobian is rank deficient (pivot ratio ≤ `rank_tolerance`) and no damping
    /// is configured: the Newton step is undefined.
    SingularJacobian,
    /// A residual was NaN or infinite at a point with no way to back off (the initial point, or
    /// a full step without line search).
    NonFiniteResidual,
    /// The Jacobian has a NaN or infinite entry.
    NonFiniteJacobian,
    /// The merit gradient vanished (`gradient_tolerance`) with residuals above tolerance: a
    /// least-squares minimum of an inconsistent system, or a local minimum of the merit.
    LocalMinimum,
}

impl Termination {
    /// True only for [`Termination::Converged`].
    pub fn is_converged(self) -> bool {
        self == Self::Converged
    }
}

/// Summary of one solve. It owns no heap memory; the final parameters are written back into
/// the caller's parameter slice and the final residuals are available from the solver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Why the solver stopped.
    pub termination: Termination,
    /// Accepted Newton steps.
    pub iterations: usize,
    /// Calls to `Problem::residuals`, including finite-difference probes and failed calls.
    pub residual_evaluations: usize,
    /// Of those, calls that returned an error.
    pub failed_evaluations: usize,
    /// Jacobians formed (analytic or finite-difference).
    pub jacobian_evaluations: usize,
    /// Merit φ = ½ Σ (w_i r_i)² at the returned point (dimensionless with the default weights).
    pub merit: f64,
    /// max_i |r_i| / tol_i at the returned point (≤ 1 ⇔ converged).
    pub max_scaled_residual: f64,
}

impl Report {
    /// Shorthand for `self.termination.is_converged()`.
    pub fn is_converged(&self) -> bool {
        self.termination.is_converged()
    }
}

/// What an observer sees after the initial evaluation (iteration 0) and after every accepted
/// step.
#[derive(Debug, Clone, Copy)]
pub struct IterationRecord<'a> {
    /// 0 for the initial point, k after the k-th accepted step.
    pub iteration: usize,
    /// Current parameters.
    pub params: &'a [f64],
    /// Residuals at `params`.
    pub residuals: &'a [f64],
    /// Merit ½ Σ (w_i r_i)².
    pub merit: f64,
    /// max_i |r_i| / tol_i.
    pub max_scaled_residual: f64,
    /// Fraction of the (trust-limited) Newton step taken (1 = full step; 0 at iteration 0).
    pub step_fraction: f64,
    /// Levenberg–Marquardt λ used for the accepted step (0 when undamped).
    pub damping: f64,
    /// Residual evaluations so far.
    pub residual_evaluations: usize,
}

/// The scalar part of an [`IterationRecord`], stored in a solver's history.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HistoryEntry {
    /// 0 for the initial point, k after the k-th accepted step.
    pub iteration: usize,
    /// Merit ½ Σ (w_i r_i)².
    pub merit: f64,
    /// max_i |r_i| / tol_i.
    pub max_scaled_residual: f64,
    /// Fraction of the Newton step taken.
    pub step_fraction: f64,
    /// Levenberg–Marquardt λ of the accepted step.
    pub damping: f64,
    /// Residual evaluations so far.
    pub residual_evaluations: usize,
}

impl From<&IterationRecord<'_>> for HistoryEntry {
    fn from(r: &IterationRecord<'_>) -> Self {
        Self {
            iteration: r.iteration,
            merit: r.merit,
            max_scaled_residual: r.max_scaled_residual,
            step_fraction: r.step_fraction,
            damping: r.damping,
            residual_evaluations: r.residual_evaluations,
        }
    }
}

//! Typed errors: bad options, bad inputs, and the caller's evaluation errors.

use thiserror::Error;

/// Inconsistent [`SolverOptions`](crate::SolverOptions) (checked once, when a solver is built).
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum OptionsError {
    /// The problem has no parameters or no residuals.
    #[error(
        "the problem has {num_params} parameters and {num_residuals} residuals; both must be at least 1"
    )]
    EmptyProblem {
        /// Number of parameters n.
        num_params: usize,
        /// Number of residuals m.
        num_residuals: usize,
    },
    /// A per-residual or per-parameter vector has the wrong length.
    #[error(
        "`{name}` has {found} entries but the problem needs {expected}; give one per residual (tolerances, weights) or per parameter (steps, bounds)"
    )]
    Length {
        /// The option's field name.
        name: &'static str,
        /// Required length.
        expected: usize,
        /// Given length.
        found: usize,
    },
    /// An entry that must be strictly positive is not (or is NaN).
    #[error("`{name}[{index}]` is {value}; it must be a positive number")]
    NotPositive {
        /// The option's field name.
        name: &'static str,
        /// Offending index.
        index: usize,
        /// Offending value.
        value: f64,
    },
    /// A bound is NaN.
    #[error("`{name}[{index}]` is NaN; use ±infinity for an absent bound")]
    NotANumber {
        /// The option's field name.
        name: &'static str,
        /// Offending index.
        index: usize,
    },
    /// A lower bound exceeds its upper bound.
    #[error(
        "parameter {index} has lower bound {lower} above upper bound {upper}; swap or widen them"
    )]
    InvertedBounds {
        /// Parameter index.
        index: usize,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// A scalar option is outside its documented range.
    #[error(
        "`{name}` = {value} is outside its allowed range; see the field's documentation in SolverOptions"
    )]
    OutOfRange {
        /// The option's field name.
        name: &'static str,
        /// Offending value.
        value: f64,
    },
}

/// Why a solve could not run (as opposed to a solve that ran and did not converge, which is an
/// `Ok(Report)` with a non-converged [`Termination`](crate::Termination)).
#[derive(Debug, Error)]
pub enum SolveError<E: std::error::Error + 'static> {
    /// The options do not fit the problem.
    #[error("invalid solver options")]
    Options(#[from] OptionsError),
    /// The problem's size differs from the size the solver was built for.
    #[error(
        "the solver was built for {expected_params} parameters and {expected_residuals} residuals but the problem has {found_params} and {found_residuals}; build a solver for this problem's size"
    )]
    SizeMismatch {
        /// Parameters the solver was built for.
        expected_params: usize,
        /// Residuals the solver was built for.
        expected_residuals: usize,
        /// The problem's parameters (or the initial point's length).
        found_params: usize,
        /// The problem's residuals.
        found_residuals: usize,
    },
    /// The initial point has a NaN or infinite entry.
    #[error("initial parameter {index} is {value}; start from a finite point")]
    NonFiniteInitialPoint {
        /// Offending index.
        index: usize,
        /// Offending value.
        value: f64,
    },
    /// The residuals could not be evaluated at the initial point.
    #[error(
        "the residuals could not be evaluated at the initial point (start from a point the problem can evaluate)"
    )]
    InitialEvaluation(#[source] E),
    /// The Jacobian could not be evaluated (analytic: the problem's error; finite differences:
    /// both probe directions of one parameter failed). The parameters passed to the solver hold
    /// the best iterate found so far.
    #[error(
        "the Jacobian could not be evaluated at iteration {iteration} ({}); use smaller finite-difference steps or keep the iterate away from the problem's domain edge",
        jacobian_failure_site(*.param)
    )]
    Jacobian {
        /// Iteration at which the Jacobian was needed.
        iteration: usize,
        /// Parameter whose finite-difference probe failed (`None` for an analytic Jacobian).
        param: Option<usize>,
        /// The problem's error.
        #[source]
        source: E,
    },
}

/// Where a Jacobian evaluation failed, for [`SolveError::Jacobian`]'s message.
fn jacobian_failure_site(param: Option<usize>) -> String {
    match param {
        Some(j) => format!("both finite-difference probes of parameter {j} failed"),
        None => "the analytic Jacobian failed".to_string(),
    }
}

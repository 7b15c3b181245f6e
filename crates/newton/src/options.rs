//! Solver options: tolerances, weights, finite differences, line search, damping, bounds.

use serde::{Deserialize, Serialize};

use crate::error::OptionsError;

/// Finite-difference scheme for the Jacobian when the problem supplies none.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum FdScheme {
    /// (r(p + h e_j) − r(p)) / h: one extra evaluation per parameter (r(p) is reused).
    /// If p + h e_j is out of bounds or fails to evaluate, the backward step −h is tried.
    #[default]
    Forward,
    /// (r(p + h e_j) − r(p − h e_j)) / 2h: two evaluations per parameter, error O(h²).
    /// Falls back to a one-sided difference when one side fails.
    Central,
}

/// Finite-difference step sizes h_j (in each parameter's own unit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub enum FdSteps {
    /// h_j = c · max(|p_j|, 1) with c = √ε ≈ 1.5e-8 (forward) or ε^{1/3} ≈ 6e-6 (central).
    #[default]
    Automatic,
    /// h_j = c · max(|p_j|, 1) with the given c > 0.
    Relative(f64),
    /// h_j given per parameter (> 0), in the parameter's unit.
    Absolute(Vec<f64>),
}

/// How the Jacobian is obtained when [`Problem::jacobian`](crate::Problem::jacobian) returns
/// `Ok(false)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct FiniteDifference {
    /// Forward (default) or central differences.
    pub scheme: FdScheme,
    /// Step sizes.
    pub steps: FdSteps,
}

/// Backtracking line search on the merit φ(p) = ½ Σ (w_i r_i(p))².
///
/// A trial point p + α Δp is accepted when φ(trial) ≤ φ(p) + c α ∇φᵀΔp (Armijo); otherwise α is
/// reduced by safeguarded quadratic interpolation to within [0.1, `shrink`]·α. A trial point
/// whose evaluation fails or is non-finite counts as "too long" and α ← `shrink`·α.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LineSearch {
    /// Maximum number of step reductions per iteration; 0 disables the line search (every
    /// finite full step is accepted: plain Newton).
    pub max_backtracks: usize,
    /// Upper bound of the reduction factor, in (0, 1).
    pub shrink: f64,
    /// Armijo constant c, in [0, 1).
    pub sufficient_decrease: f64,
}

impl Default for LineSearch {
    fn default() -> Self {
        Self {
            max_backtracks: 10,
            shrink: 0.5,
            sufficient_decrease: 1e-4,
        }
    }
}

/// Optional Levenberg–Marquardt damping.
///
/// With λ > 0 the step solves min ‖W(JΔp + r)‖² + λ‖DΔp‖² with D = diag(‖column j of WJ‖)
/// (Marquardt's scaling, so λ is dimensionless). A rejected trial step raises λ and re-solves
/// with the same Jacobian (instead of shortening the step); an accepted step lowers it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub enum Damping {
    /// Undamped Newton / Gauss–Newton / minimum-norm steps (default); a rank-deficient
    /// Jacobian ends the solve with [`Termination::SingularJacobian`](crate::Termination).
    #[default]
    None,
    /// Levenberg–Marquardt.
    LevenbergMarquardt {
        /// Initial λ (> 0), e.g. 1e-3.
        initial: f64,
        /// Factor (> 1) applied to λ when a trial step is rejected, e.g. 10.
        increase: f64,
        /// Factor in (0, 1] applied to λ after an accepted step, e.g. 0.1.
        decrease: f64,
    },
}

impl Damping {
    /// Levenberg–Marquardt with λ₀ = 1e-3, ×10 on rejection, ×0.1 on acceptance.
    pub fn levenberg_marquardt() -> Self {
        Self::LevenbergMarquardt {
            initial: 1e-3,
            increase: 10.0,
            decrease: 0.1,
        }
    }
}

/// Everything that configures a solve. Sized per problem: vectors indexed by residual have m
/// entries, vectors indexed by parameter have n entries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolverOptions {
    /// Per-residual tolerances tol_i > 0 (residual units): converged when |r_i| ≤ tol_i for all
    /// i. Length m.
    pub tolerances: Vec<f64>,
    /// Per-residual merit weights w_i > 0 (1/residual unit); `None` → w_i = 1/tol_i, which
    /// makes every residual dimensionless. Also used to weight rows of least-squares steps.
    pub weights: Option<Vec<f64>>,
    /// Maximum number of Newton iterations (accepted steps). 0 only evaluates the initial point.
    pub max_iterations: usize,
    /// Finite-difference settings (used when the problem has no analytic Jacobian).
    pub finite_difference: FiniteDifference,
    /// Backtracking line search.
    pub line_search: LineSearch,
    /// Optional Levenberg–Marquardt damping.
    pub damping: Damping,
    /// Per-parameter lower bounds (length n; −∞ allowed); trial points are clamped to them.
    pub lower_bounds: Option<Vec<f64>>,
    /// Per-parameter upper bounds (length n; +∞ allowed); trial points are clamped to them.
    pub upper_bounds: Option<Vec<f64>>,
    /// Per-parameter trust limit |Δp_j| ≤ max_step_j (length n, > 0): a longer step is scaled
    /// down as a whole, keeping its direction.
    pub max_step: Option<Vec<f64>>,
    /// Stalled when every |Δp_j| ≤ `step_tolerance` · (1 + |p_j|) for the trial step (> 0).
    pub step_tolerance: f64,
    /// Local minimum of the merit when max_j |g_j| / (‖WJ e_j‖ ‖W r‖) ≤ `gradient_tolerance`,
    /// g = (WJ)ᵀ W r, and the residuals are not within tolerance (≥ 0). With 0 on a square
    /// undamped problem the test is exactly g = 0 and the solver skips the column norms (the
    /// lean Newton path; a square non-singular system has g = 0 only at a root).
    pub gradient_tolerance: f64,
    /// Diverging when the merit exceeds `divergence_factor` × its initial value (> 1; only
    /// reachable without a line search).
    pub divergence_factor: f64,
    /// Rank tolerance: the Jacobian is singular when the smallest pivot of its (weighted) LU
    /// or QR factor is ≤ `rank_tolerance` × the largest (in (0, 1)).
    pub rank_tolerance: f64,
    /// Record per-iteration history in [`Solver`](crate::Solver) (its storage is reserved once
    /// at construction). The fixed-size solver never records history.
    pub record_history: bool,
}

impl SolverOptions {
    /// Defaults with the given per-residual tolerances: 20 iterations, forward differences,
    /// line search on, no damping, no bounds.
    pub fn new(tolerances: Vec<f64>) -> Self {
        Self {
            tolerances,
            weights: None,
            max_iterations: 20,
            finite_difference: FiniteDifference::default(),
            line_search: LineSearch::default(),
            damping: Damping::None,
            lower_bounds: None,
            upper_bounds: None,
            max_step: None,
            step_tolerance: 1e-14,
            gradient_tolerance: 1e-10,
            divergence_factor: 1e8,
            rank_tolerance: 1e-12,
            record_history: true,
        }
    }

    /// Defaults with the same tolerance for all `num_residuals` residuals.
    pub fn uniform(num_residuals: usize, tolerance: f64) -> Self {
        Self::new(vec![tolerance; num_residuals])
    }

    /// Check the options against a problem of `n` parameters and `m` residuals.
    ///
    /// # Errors
    /// The first inconsistency found, with how to fix it.
    pub fn validate(&self, n: usize, m: usize) -> Result<(), OptionsError> {
        if n == 0 || m == 0 {
            return Err(OptionsError::EmptyProblem {
                num_params: n,
                num_residuals: m,
            });
        }
        check_len("tolerances", &self.tolerances, m)?;
        check_positive("tolerances", &self.tolerances)?;
        if let Some(w) = &self.weights {
            check_len("weights", w, m)?;
            check_positive("weights", w)?;
        }
        match &self.finite_difference.steps {
            FdSteps::Automatic => {}
            FdSteps::Relative(c) => {
                check_scalar("finite_difference.steps (relative)", *c, *c > 0.0)?
            }
            FdSteps::Absolute(h) => {
                check_len("finite_difference.steps (absolute)", h, n)?;
                check_positive("finite_difference.steps (absolute)", h)?;
            }
        }
        let ls = &self.line_search;
        check_scalar(
            "line_search.shrink",
            ls.shrink,
            ls.shrink > 0.0 && ls.shrink < 1.0,
        )?;
        check_scalar(
            "line_search.sufficient_decrease",
            ls.sufficient_decrease,
            (0.0..1.0).contains(&ls.sufficient_decrease),
        )?;
        if let Damping::LevenbergMarquardt {
            initial,
            increase,
            decrease,
        } = self.damping
        {
            check_scalar(
                "damping.initial",
                initial,
                initial > 0.0 && initial.is_finite(),
            )?;
            check_scalar(
                "damping.increase",
                increase,
                increase > 1.0 && increase.is_finite(),
            )?;
            check_scalar(
                "damping.decrease",
                decrease,
                decrease > 0.0 && decrease <= 1.0,
            )?;
        }
        for (name, b) in [
            ("lower_bounds", &self.lower_bounds),
            ("upper_bounds", &self.upper_bounds),
        ] {
            if let Some(b) = b {
                check_len(name, b, n)?;
                if let Some(index) = b.iter().position(|x| x.is_nan()) {
                    return Err(OptionsError::NotANumber { name, index });
                }
            }
        }
        if let (Some(lo), Some(hi)) = (&self.lower_bounds, &self.upper_bounds)
            && let Some(index) = lo.iter().zip(hi).position(|(l, h)| l > h)
        {
            return Err(OptionsError::InvertedBounds {
                index,
                lower: lo[index],
                upper: hi[index],
            });
        }
        if let Some(s) = &self.max_step {
            check_len("max_step", s, n)?;
            check_positive("max_step", s)?;
        }
        check_scalar(
            "step_tolerance",
            self.step_tolerance,
            self.step_tolerance > 0.0,
        )?;
        check_scalar(
            "gradient_tolerance",
            self.gradient_tolerance,
            self.gradient_tolerance >= 0.0,
        )?;
        check_scalar(
            "divergence_factor",
            self.divergence_factor,
            self.divergence_factor > 1.0,
        )?;
        check_scalar(
            "rank_tolerance",
            self.rank_tolerance,
            self.rank_tolerance > 0.0 && self.rank_tolerance < 1.0,
        )?;
        Ok(())
    }
}

fn check_len(name: &'static str, v: &[f64], expected: usize) -> Result<(), OptionsError> {
    if v.len() == expected {
        Ok(())
    } else {
        Err(OptionsError::Length {
            name,
            expected,
            found: v.len(),
        })
    }
}

fn check_positive(name: &'static str, v: &[f64]) -> Result<(), OptionsError> {
    match v.iter().position(|x| x.is_nan() || *x <= 0.0) {
        Some(index) => Err(OptionsError::NotPositive {
            name,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

fn check_scalar(name: &'static str, value: f64, ok: bool) -> Result<(), OptionsError> {
    if ok {
        Ok(())
    } else {
        Err(OptionsError::OutOfRange { name, value })
    }
}

/// Validated options as plain numbers, shared by the dense and the fixed-size solvers.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scalars {
    pub max_iterations: usize,
    pub fd_scheme: FdScheme,
    /// Relative FD factor c (used when no absolute steps are given).
    pub fd_relative: f64,
    pub line_search: LineSearch,
    pub damping: Damping,
    pub step_tolerance: f64,
    pub gradient_tolerance: f64,
    pub divergence_factor: f64,
    pub rank_tolerance: f64,
}

impl Scalars {
    pub(crate) fn from_options(o: &SolverOptions) -> Self {
        let fd_relative = match o.finite_difference.steps {
            FdSteps::Relative(c) => c,
            _ => match o.finite_difference.scheme {
                FdScheme::Forward => f64::EPSILON.sqrt(),
                FdScheme::Central => f64::EPSILON.cbrt(),
            },
        };
        Self {
            max_iterations: o.max_iterations,
            fd_scheme: o.finite_difference.scheme,
            fd_relative,
            line_search: o.line_search,
            damping: o.damping,
            step_tolerance: o.step_tolerance,
            gradient_tolerance: o.gradient_tolerance,
            divergence_factor: o.divergence_factor,
            rank_tolerance: o.rank_tolerance,
        }
    }
}

/// Fill the per-index vectors of validated options into caller storage (Vec or array).
pub(crate) struct VectorFill<'a> {
    pub tolerances: &'a mut [f64],
    pub weights: &'a mut [f64],
    pub lower: &'a mut [f64],
    pub upper: &'a mut [f64],
    pub max_step: &'a mut [f64],
    /// Absolute FD steps; 0 means "relative".
    pub fd_abs: &'a mut [f64],
}

impl VectorFill<'_> {
    pub(crate) fn fill(self, o: &SolverOptions) {
        self.tolerances.copy_from_slice(&o.tolerances);
        match &o.weights {
            Some(w) => self.weights.copy_from_slice(w),
            None => {
                for (w, t) in self.weights.iter_mut().zip(&o.tolerances) {
                    *w = 1.0 / t;
                }
            }
        }
        fill_or(self.lower, o.lower_bounds.as_deref(), f64::NEG_INFINITY);
        fill_or(self.upper, o.upper_bounds.as_deref(), f64::INFINITY);
        fill_or(self.max_step, o.max_step.as_deref(), f64::INFINITY);
        match &o.finite_difference.steps {
            FdSteps::Absolute(h) => self.fd_abs.copy_from_slice(h),
            _ => self.fd_abs.fill(0.0),
        }
    }
}

fn fill_or(dst: &mut [f64], src: Option<&[f64]>, default: f64) {
    match src {
        Some(s) => dst.copy_from_slice(s),
        None => dst.fill(default),
    }
}

//! The fixed-size solver: N unknowns, M residuals known at compile time, all storage inline
//! (no heap at all after construction), same iteration logic as [`Solver`](crate::Solver).

use crate::engine::{self, Buffers, Vectors};
use crate::error::{OptionsError, SolveError};
use crate::fixed_kernel::FixedKernel;
use crate::options::{Scalars, SolverOptions, VectorFill};
use crate::problem::Problem;
use crate::report::{IterationRecord, Report};

/// Newton / Gauss–Newton / minimum-norm solver for N unknowns and M residuals with inline
/// storage. Steps use a const-generic LU with partial pivoting when M = N, Cholesky of the
/// normal equations (WJ)ᵀWJ (+ λD²) when M > N or damped, and Cholesky of WJ(WJ)ᵀ for
/// minimum-norm steps when M < N. The normal equations square the condition number, so the
/// rank test of the non-square paths triggers at cond(WJ) ≈ 10⁷ (use [`Solver`](crate::Solver)
/// for ill-conditioned non-square problems). No history is recorded; use an observer.
///
/// ```
/// use roughtraj_newton::{FixedSolver, FnProblem, SolverOptions};
/// // x³ = 8, y = x + 1.
/// let mut problem = FnProblem::new(2, 2, |p: &[f64], r: &mut [f64]| {
///     r[0] = p[0].powi(3) - 8.0;
///     r[1] = p[1] - p[0] - 1.0;
///     Ok::<(), std::convert::Infallible>(())
/// });
/// let mut solver = FixedSolver::<2, 2>::new(&SolverOptions::uniform(2, 1e-12)).unwrap();
/// let mut p = [1.0, 0.0];
/// assert!(solver.solve(&mut problem, &mut p).unwrap().is_converged());
/// assert!((p[0] - 2.0).abs() < 1e-12 && (p[1] - 3.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct FixedSolver<const N: usize, const M: usize> {
    scalars: Scalars,
    tolerances: [f64; M],
    weights: [f64; M],
    lower: [f64; N],
    upper: [f64; N],
    max_step: [f64; N],
    fd_abs: [f64; N],
    kernel: FixedKernel<N, M>,
    p_trial: [f64; N],
    best_p: [f64; N],
    r: [f64; M],
    r_trial: [f64; M],
    best_r: [f64; M],
    jac: [[f64; M]; N],
    jw: [[f64; M]; N],
    rw: [f64; M],
    step: [f64; N],
    grad: [f64; N],
    col_scale: [f64; N],
    fd_a: [f64; M],
    fd_b: [f64; M],
}

/// Fixed-size solver for square systems (Newton with LU).
pub type SquareSolver<const N: usize> = FixedSolver<N, N>;

impl<const N: usize, const M: usize> FixedSolver<N, M> {
    /// Build the solver (the options' vectors are copied into inline arrays; `record_history`
    /// is ignored).
    ///
    /// # Errors
    /// [`OptionsError`] when the options do not fit N parameters and M residuals.
    pub fn new(options: &SolverOptions) -> Result<Self, OptionsError> {
        options.validate(N, M)?;
        let mut s = Self {
            scalars: Scalars::from_options(options),
            tolerances: [0.0; M],
            weights: [0.0; M],
            lower: [0.0; N],
            upper: [0.0; N],
            max_step: [0.0; N],
            fd_abs: [0.0; N],
            kernel: FixedKernel::new(),
            p_trial: [0.0; N],
            best_p: [0.0; N],
            r: [0.0; M],
            r_trial: [0.0; M],
            best_r: [0.0; M],
            jac: [[0.0; M]; N],
            jw: [[0.0; M]; N],
            rw: [0.0; M],
            step: [0.0; N],
            grad: [0.0; N],
            col_scale: [0.0; N],
            fd_a: [0.0; M],
            fd_b: [0.0; M],
        };
        VectorFill {
            tolerances: &mut s.tolerances,
            weights: &mut s.weights,
            lower: &mut s.lower,
            upper: &mut s.upper,
            max_step: &mut s.max_step,
            fd_abs: &mut s.fd_abs,
        }
        .fill(options);
        Ok(s)
    }

    /// Solve from the initial point in `params`; on return `params` holds the converged point
    /// or the best iterate by merit, and [`FixedSolver::residuals`] its residuals.
    ///
    /// # Errors
    /// [`SolveError`] when the solve cannot run (size mismatch, non-finite initial point,
    /// the problem fails at the initial point or while forming a Jacobian).
    pub fn solve<P: Problem + ?Sized>(
        &mut self,
        problem: &mut P,
        params: &mut [f64; N],
    ) -> Result<Report, SolveError<P::Error>> {
        self.solve_observed(problem, params, |_| {})
    }

    /// [`FixedSolver::solve`] with an observer called at the initial point and after every
    /// accepted step.
    ///
    /// # Errors
    /// As [`FixedSolver::solve`].
    pub fn solve_observed<P, O>(
        &mut self,
        problem: &mut P,
        params: &mut [f64; N],
        mut observer: O,
    ) -> Result<Report, SolveError<P::Error>>
    where
        P: Problem + ?Sized,
        O: FnMut(&IterationRecord<'_>),
    {
        if problem.num_params() != N || problem.num_residuals() != M {
            return Err(SolveError::SizeMismatch {
                expected_params: N,
                expected_residuals: M,
                found_params: problem.num_params(),
                found_residuals: problem.num_residuals(),
            });
        }
        let v = Vectors {
            tolerances: &self.tolerances,
            weights: &self.weights,
            lower: &self.lower,
            upper: &self.upper,
            max_step: &self.max_step,
            fd_abs: &self.fd_abs,
        };
        let mut b = Buffers {
            p_trial: &mut self.p_trial,
            best_p: &mut self.best_p,
            r: &mut self.r,
            r_trial: &mut self.r_trial,
            best_r: &mut self.best_r,
            jac: self.jac.as_flattened_mut(),
            jw: self.jw.as_flattened_mut(),
            rw: &mut self.rw,
            step: &mut self.step,
            grad: &mut self.grad,
            col_scale: &mut self.col_scale,
            fd_a: &mut self.fd_a,
            fd_b: &mut self.fd_b,
        };
        engine::run(
            problem,
            &self.scalars,
            &v,
            &mut b,
            &mut self.kernel,
            params,
            &mut observer,
        )
    }

    /// Residuals at the point returned by the last solve.
    pub fn residuals(&self) -> &[f64; M] {
        &self.r
    }
}

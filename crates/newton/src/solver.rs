//! The dense solver: any size, faer kernels, workspace sized once, optional history.

use crate::dense_kernel::DenseKernel;
use crate::engine::{self, Buffers, Vectors};
use crate::error::{OptionsError, SolveError};
use crate::options::{Scalars, SolverOptions, VectorFill};
use crate::problem::Problem;
use crate::report::{HistoryEntry, IterationRecord, Report};

/// A reusable dense solver for problems of `num_params` unknowns and `num_residuals`
/// residuals. All storage (faer factorisations, their `MemStack` scratch, the history) is
/// allocated in [`Solver::new`]; [`Solver::solve`] does not allocate.
///
/// ```
/// use roughtraj_newton::{FnProblem, Solver, SolverOptions};
/// // Intersection of the circles x² + y² = 4 and (x − 2)² + y² = 4: (1, √3).
/// let mut problem = FnProblem::new(2, 2, |p: &[f64], r: &mut [f64]| {
///     r[0] = p[0] * p[0] + p[1] * p[1] - 4.0;
///     r[1] = (p[0] - 2.0).powi(2) + p[1] * p[1] - 4.0;
///     Ok::<(), std::convert::Infallible>(())
/// });
/// let mut solver = Solver::new(2, 2, SolverOptions::uniform(2, 1e-12)).unwrap();
/// let mut p = [0.5, 1.0];
/// let report = solver.solve(&mut problem, &mut p).unwrap();
/// assert!(report.is_converged());
/// assert!((p[0] - 1.0).abs() < 1e-9 && (p[1] - 3f64.sqrt()).abs() < 1e-9);
/// ```
#[derive(Debug)]
pub struct Solver {
    n: usize,
    m: usize,
    options: SolverOptions,
    scalars: Scalars,
    tolerances: Vec<f64>,
    weights: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    max_step: Vec<f64>,
    fd_abs: Vec<f64>,
    kernel: DenseKernel,
    // Work vectors.
    p_trial: Vec<f64>,
    best_p: Vec<f64>,
    r: Vec<f64>,
    r_trial: Vec<f64>,
    best_r: Vec<f64>,
    jac: Vec<f64>,
    jw: Vec<f64>,
    rw: Vec<f64>,
    step: Vec<f64>,
    grad: Vec<f64>,
    col_scale: Vec<f64>,
    fd_a: Vec<f64>,
    fd_b: Vec<f64>,
    // History (capacity reserved for max_iterations + 1 records).
    history: Vec<HistoryEntry>,
    history_params: Vec<f64>,
    history_residuals: Vec<f64>,
}

impl Solver {
    /// Build a solver for `num_params` unknowns and `num_residuals` residuals.
    ///
    /// # Errors
    /// [`OptionsError`] when the options do not fit the size (see
    /// [`SolverOptions::validate`]).
    pub fn new(
        num_params: usize,
        num_residuals: usize,
        options: SolverOptions,
    ) -> Result<Self, OptionsError> {
        let (n, m) = (num_params, num_residuals);
        options.validate(n, m)?;
        let z = |k: usize| vec![0.0; k];
        let mut s = Self {
            n,
            m,
            scalars: Scalars::from_options(&options),
            tolerances: z(m),
            weights: z(m),
            lower: z(n),
            upper: z(n),
            max_step: z(n),
            fd_abs: z(n),
            kernel: DenseKernel::new(n, m),
            p_trial: z(n),
            best_p: z(n),
            r: z(m),
            r_trial: z(m),
            best_r: z(m),
            jac: z(m * n),
            jw: z(m * n),
            rw: z(m),
            step: z(n),
            grad: z(n),
            col_scale: z(n),
            fd_a: z(m),
            fd_b: z(m),
            history: Vec::new(),
            history_params: Vec::new(),
            history_residuals: Vec::new(),
            options,
        };
        VectorFill {
            tolerances: &mut s.tolerances,
            weights: &mut s.weights,
            lower: &mut s.lower,
            upper: &mut s.upper,
            max_step: &mut s.max_step,
            fd_abs: &mut s.fd_abs,
        }
        .fill(&s.options);
        if s.options.record_history {
            // Reserve for a typical solve only: a huge iteration budget must not allocate its
            // whole history up front (the vectors grow if a solve really runs that long).
            const RESERVED_RECORDS: usize = 256;
            let records = s
                .options
                .max_iterations
                .saturating_add(1)
                .min(RESERVED_RECORDS);
            s.history.reserve_exact(records);
            s.history_params.reserve_exact(records.saturating_mul(n));
            s.history_residuals.reserve_exact(records.saturating_mul(m));
        }
        Ok(s)
    }

    /// Build a solver sized for `problem`.
    ///
    /// # Errors
    /// As [`Solver::new`].
    pub fn for_problem<P: Problem + ?Sized>(
        problem: &P,
        options: SolverOptions,
    ) -> Result<Self, OptionsError> {
        Self::new(problem.num_params(), problem.num_residuals(), options)
    }

    /// Number of unknowns n this solver was built for.
    pub fn num_params(&self) -> usize {
        self.n
    }

    /// Number of residuals m this solver was built for.
    pub fn num_residuals(&self) -> usize {
        self.m
    }

    /// The options this solver was built with.
    pub fn options(&self) -> &SolverOptions {
        &self.options
    }

    /// Solve from the initial point in `params`; on return `params` holds the returned point
    /// (the converged point, or the best iterate by merit) and [`Solver::residuals`] its
    /// residuals.
    ///
    /// # Errors
    /// [`SolveError`] when the solve cannot run (size mismatch, non-finite initial point,
    /// the problem fails at the initial point or while forming a Jacobian).
    pub fn solve<P: Problem + ?Sized>(
        &mut self,
        problem: &mut P,
        params: &mut [f64],
    ) -> Result<Report, SolveError<P::Error>> {
        self.solve_observed(problem, params, |_| {})
    }

    /// [`Solver::solve`] with an observer called at the initial point and after every
    /// accepted step.
    ///
    /// # Errors
    /// As [`Solver::solve`].
    pub fn solve_observed<P, O>(
        &mut self,
        problem: &mut P,
        params: &mut [f64],
        mut observer: O,
    ) -> Result<Report, SolveError<P::Error>>
    where
        P: Problem + ?Sized,
        O: FnMut(&IterationRecord<'_>),
    {
        if problem.num_params() != self.n
            || problem.num_residuals() != self.m
            || params.len() != self.n
        {
            return Err(SolveError::SizeMismatch {
                expected_params: self.n,
                expected_residuals: self.m,
                found_params: if params.len() == self.n {
                    problem.num_params()
                } else {
                    params.len()
                },
                found_residuals: problem.num_residuals(),
            });
        }
        self.history.clear();
        self.history_params.clear();
        self.history_residuals.clear();
        let record = self.options.record_history;
        let history = &mut self.history;
        let history_params = &mut self.history_params;
        let history_residuals = &mut self.history_residuals;
        let mut obs = |rec: &IterationRecord<'_>| {
            if record && history.len() < history.capacity() {
                history.push(HistoryEntry::from(rec));
                history_params.extend_from_slice(rec.params);
                history_residuals.extend_from_slice(rec.residuals);
            }
            observer(rec);
        };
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
            jac: &mut self.jac,
            jw: &mut self.jw,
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
            &mut obs,
        )
    }

    /// Residuals at the point returned by the last solve (m entries; meaningless before the
    /// first solve or after a `SolveError` other than `Jacobian`).
    pub fn residuals(&self) -> &[f64] {
        &self.r
    }

    /// Per-iteration history of the last solve (empty unless `record_history`).
    pub fn history(&self) -> History<'_> {
        History {
            entries: &self.history,
            params: &self.history_params,
            residuals: &self.history_residuals,
            n: self.n,
            m: self.m,
        }
    }
}

/// Borrowed per-iteration history: one record for the initial point and one per accepted step.
#[derive(Debug, Clone, Copy)]
pub struct History<'a> {
    entries: &'a [HistoryEntry],
    params: &'a [f64],
    residuals: &'a [f64],
    n: usize,
    m: usize,
}

impl<'a> History<'a> {
    /// Number of records.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Scalar summaries, in iteration order.
    pub fn entries(&self) -> &'a [HistoryEntry] {
        self.entries
    }

    /// Parameters of record k (n entries), if any.
    pub fn params(&self, k: usize) -> Option<&'a [f64]> {
        self.params.get(k * self.n..(k + 1) * self.n)
    }

    /// Residuals of record k (m entries), if any.
    pub fn residuals(&self, k: usize) -> Option<&'a [f64]> {
        self.residuals.get(k * self.m..(k + 1) * self.m)
    }
}

/// An owned result of [`solve`]: report, returned point, its residuals and the history.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Solution {
    /// Termination reason and counts.
    pub report: Report,
    /// Returned parameters (converged point, or best iterate by merit).
    pub params: Vec<f64>,
    /// Residuals at `params`.
    pub residuals: Vec<f64>,
    /// One entry for the initial point and one per accepted step.
    pub history: Vec<HistoryEntry>,
    /// Residual vector of each history entry.
    pub residual_history: Vec<Vec<f64>>,
}

/// One-shot convenience: build a [`Solver`], solve from `initial`, return owned results
/// (allocates; for repeated solves keep a [`Solver`]).
///
/// # Errors
/// As [`Solver::new`] and [`Solver::solve`].
pub fn solve<P: Problem + ?Sized>(
    problem: &mut P,
    initial: &[f64],
    options: SolverOptions,
) -> Result<Solution, SolveError<P::Error>> {
    let mut solver = Solver::for_problem(problem, options)?;
    let mut params = initial.to_vec();
    let report = solver.solve(problem, &mut params)?;
    let h = solver.history();
    Ok(Solution {
        report,
        params,
        residuals: solver.residuals().to_vec(),
        history: h.entries().to_vec(),
        residual_history: (0..h.len())
            .filter_map(|k| h.residuals(k).map(<[f64]>::to_vec))
            .collect(),
    })
}

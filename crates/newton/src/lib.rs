//! # roughtraj-newton
//!
//! A small dense solver for nonlinear systems r(p) = 0 of a few to a few dozen unknowns,
//! allocation-free after set-up. It is the numerical core of roughtraj's trajectory inversion
//! (4–5 control parameters vs 4–5 terminal constraints, each residual a forward simulation) and
//! of the suspension contact solver (6 joint/attitude unknowns vs 6 wheel contacts, solved
//! millions of times).
//!
//! ## Model
//! With p ∈ ℝⁿ, r ∈ ℝᵐ, J = ∂r/∂p and row weights W = diag(w) (default w_i = 1/tol_i), each
//! iteration takes the step Δp that solves, in the least-squares / minimum-norm sense,
//!
//! ```text
//! W J Δp = −W r
//!   m = n : Newton, Δp = −J⁻¹ r                          (LU with partial pivoting)
//!   m > n : Gauss–Newton, Δp = −argmin ‖W (J Δp + r)‖     (Householder QR of W J)
//!   m < n : minimum norm, Δp = −Jᵀ (J Jᵀ)⁻¹ r              (QR of (W J)ᵀ: Δp = −Q R⁻ᵀ W r)
//! damped  : Δp = −argmin ‖W (J Δp + r)‖² + λ ‖D Δp‖²,  D = diag ‖W J e_j‖   (Levenberg–Marquardt)
//! ```
//!
//! J is the problem's analytic Jacobian or a finite difference (forward
//! (r(p + h_j e_j) − r(p))/h_j, or central), column by column with per-parameter steps h_j. A
//! per-parameter trust limit scales Δp down as a whole, then a backtracking line search on the
//! merit φ(p) = ½ ‖W r(p)‖² accepts p + αΔp when φ decreases sufficiently (Armijo), with
//! bounds and the problem's projection applied to each trial point. A trial point whose
//! evaluation fails counts as "step too long". The solve stops when |r_i| ≤ tol_i for every i,
//! or reports why not ([`Termination`]).
//!
//! ## Two front ends, one iteration
//! - [`Solver`]: any size, faer's `*_in_place` LU/QR with a `MemStack` sized once, optional
//!   per-iteration history.
//! - [`FixedSolver<N, M>`](FixedSolver): compile-time sizes, inline arrays, const-generic LU
//!   (square) or Cholesky of normal equations (non-square), for tiny hot systems.
//!
//! ## Example
//! ```
//! use roughtraj_newton::{FnProblem, Solver, SolverOptions, Termination};
//! // Minimum-norm solution of one equation in two unknowns: x + 2y = 5 → (1, 2).
//! let mut line = FnProblem::new(2, 1, |p: &[f64], r: &mut [f64]| {
//!     r[0] = p[0] + 2.0 * p[1] - 5.0;
//!     Ok::<(), std::convert::Infallible>(())
//! });
//! let mut solver = Solver::for_problem(&line, SolverOptions::uniform(1, 1e-12)).unwrap();
//! let mut p = [0.0, 0.0];
//! let report = solver.solve(&mut line, &mut p).unwrap();
//! assert_eq!(report.termination, Termination::Converged);
//! assert_eq!(report.iterations, 1);
//! assert!((p[0] - 1.0).abs() < 1e-12 && (p[1] - 2.0).abs() < 1e-12);
//! ```

mod dense_kernel;
mod engine;
mod error;
mod fixed;
mod fixed_kernel;
mod options;
mod problem;
mod report;
mod solver;

pub use error::{OptionsError, SolveError};
pub use fixed::{FixedSolver, SquareSolver};
pub use options::{Damping, FdScheme, FdSteps, FiniteDifference, LineSearch, SolverOptions};
pub use problem::{FnProblem, JacobianMut, Problem};
pub use report::{HistoryEntry, IterationRecord, Report, Termination};
pub use solver::{History, Solution, Solver, solve};

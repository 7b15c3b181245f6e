//! The approximate-Jacobian hook: a failed step from an approximate Jacobian is retried with an
//! exact one.
#![allow(clippy::needless_range_loop)] // index loops mirror the matrix formulas

use roughtraj_newton::{FixedSolver, JacobianMut, Problem, Solver, SolverOptions, Termination};
use std::convert::Infallible;

/// r = A p − b (2×2) whose first Jacobian is a deliberately wrong approximation (−A: every
/// step it gives points uphill, so the line search must fail), and exact afterwards when the
/// solver asks for a refresh.
struct WrongFirst {
    refreshable: bool,
    exact_next: bool,
    approximate_out: bool,
    refreshes: usize,
    jacobian_calls: usize,
    residual_calls: usize,
    last_p: [f64; 2],
}

const A: [[f64; 2]; 2] = [[2.0, 1.0], [-1.0, 3.0]];
const B: [f64; 2] = [1.0, 2.0];

impl WrongFirst {
    fn new(refreshable: bool) -> Self {
        Self {
            refreshable,
            exact_next: false,
            approximate_out: false,
            refreshes: 0,
            jacobian_calls: 0,
            residual_calls: 0,
            last_p: [f64::NAN; 2],
        }
    }
}

impl Problem for WrongFirst {
    type Error = Infallible;
    fn num_params(&self) -> usize {
        2
    }
    fn num_residuals(&self) -> usize {
        2
    }
    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), Infallible> {
        self.residual_calls += 1;
        self.last_p = [p[0], p[1]];
        for i in 0..2 {
            r[i] = A[i][0] * p[0] + A[i][1] * p[1] - B[i];
        }
        Ok(())
    }
    fn jacobian(&mut self, p: &[f64], mut j: JacobianMut<'_>) -> Result<bool, Infallible> {
        // The documented guarantee holds on retries too: r was just evaluated at p.
        assert_eq!(self.last_p, [p[0], p[1]]);
        self.jacobian_calls += 1;
        let sign = if self.exact_next { 1.0 } else { -1.0 };
        self.approximate_out = !self.exact_next;
        self.exact_next = false;
        for i in 0..2 {
            for k in 0..2 {
                j.set(i, k, sign * A[i][k]);
            }
        }
        Ok(true)
    }
    fn refresh_jacobian(&mut self) -> bool {
        if self.refreshable && self.approximate_out {
            self.refreshes += 1;
            self.exact_next = true;
            true
        } else {
            false
        }
    }
}

fn options() -> SolverOptions {
    let mut o = SolverOptions::uniform(2, 1e-12);
    o.line_search.max_backtracks = 3;
    o
}

// Closed form of A p = b.
const SOLUTION: [f64; 2] = [1.0 / 7.0, 5.0 / 7.0];

#[test]
fn a_failed_step_from_an_approximate_jacobian_is_retried_with_an_exact_one() {
    let mut problem = WrongFirst::new(true);
    let mut solver = Solver::new(2, 2, options()).unwrap();
    let mut p = [0.0, 0.0];
    let report = solver.solve(&mut problem, &mut p).unwrap();
    assert_eq!(report.termination, Termination::Converged);
    assert_eq!(problem.refreshes, 1);
    // The wrong Jacobian, then the exact one (a linear system: one exact step).
    assert_eq!(problem.jacobian_calls, 2);
    assert_eq!(report.iterations, 1);
    for (x, e) in p.iter().zip(SOLUTION) {
        assert!((x - e).abs() < 1e-12, "{p:?}");
    }
}

#[test]
fn without_a_refresh_the_failure_stands() {
    let mut problem = WrongFirst::new(false);
    let mut solver = Solver::new(2, 2, options()).unwrap();
    let mut p = [0.0, 0.0];
    let report = solver.solve(&mut problem, &mut p).unwrap();
    assert_eq!(report.termination, Termination::Stalled);
    assert_eq!(problem.jacobian_calls, 1);
    assert_eq!(p, [0.0, 0.0]);
}

#[test]
fn the_fixed_size_solver_retries_the_same_way() {
    let mut problem = WrongFirst::new(true);
    let mut solver = FixedSolver::<2, 2>::new(&options()).unwrap();
    let mut p = [0.0, 0.0];
    let report = solver.solve(&mut problem, &mut p).unwrap();
    assert_eq!(report.termination, Termination::Converged);
    assert_eq!(problem.refreshes, 1);
    for (x, e) in p.iter().zip(SOLUTION) {
        assert!((x - e).abs() < 1e-12, "{p:?}");
    }
}

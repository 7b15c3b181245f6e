//! The lean square path (gradient_tolerance = 0, square, undamped) against the full path.
use crate::common::Circles;
use roughtraj_newton::{FixedSolver, FnProblem, Report, Solver, SolverOptions, Termination};
use std::convert::Infallible;

/// The accepted iterates (params, residuals) of one solve, bit for bit.
type Trace = Vec<(Vec<f64>, Vec<f64>)>;

fn fixed_trace(opts: &SolverOptions, prob: &mut Circles, start: [f64; 2]) -> (Report, Trace) {
    let mut solver = FixedSolver::<2, 2>::new(opts).unwrap();
    let mut p = start;
    let mut trace = Trace::new();
    let rep = solver
        .solve_observed(prob, &mut p, |rec| {
            trace.push((rec.params.to_vec(), rec.residuals.to_vec()));
        })
        .unwrap();
    (rep, trace)
}

fn dense_trace(opts: &SolverOptions, prob: &mut Circles, start: [f64; 2]) -> (Report, Trace) {
    let mut solver = Solver::for_problem(prob, opts.clone()).unwrap();
    let mut p = start;
    let mut trace = Trace::new();
    let rep = solver
        .solve_observed(prob, &mut p, |rec| {
            trace.push((rec.params.to_vec(), rec.residuals.to_vec()));
        })
        .unwrap();
    (rep, trace)
}

#[test]
fn lean_path_takes_exactly_the_full_paths_steps() {
    // Away from a stationary point the two paths differ only in skipped work: the same
    // gradient, the same LU step, the same line search, hence bit-identical iterates.
    let starts = [[1.0, 1.0], [2.5, 3.0], [-4.0, 7.0], [9.0, -0.5], [3.0, 0.1]];
    let mut converged = 0;
    for analytic in [false, true] {
        for max_step in [None, Some(vec![0.3, 0.3])] {
            for start in starts {
                let mut full = SolverOptions::uniform(2, 1e-12);
                full.max_step = max_step.clone();
                full.gradient_tolerance = f64::MIN_POSITIVE;
                let mut lean = full.clone();
                lean.gradient_tolerance = 0.0;
                let mut prob = Circles {
                    c1: [0.0, 0.0],
                    r1: 5.0,
                    c2: [6.0, 0.0],
                    r2: 5.0,
                    analytic,
                };
                let (rf, tf) = fixed_trace(&full, &mut prob, start);
                let (rl, tl) = fixed_trace(&lean, &mut prob, start);
                assert_eq!(rf, rl, "fixed, start {start:?}");
                assert_eq!(tf, tl, "fixed, start {start:?}");
                converged += usize::from(rl.is_converged());
                let (rf, tf) = dense_trace(&full, &mut prob, start);
                let (rl, tl) = dense_trace(&lean, &mut prob, start);
                assert_eq!(rf, rl, "dense, start {start:?}");
                assert_eq!(tf, tl, "dense, start {start:?}");
            }
        }
    }
    // Most of these solves reach the root (3, ±4); the comparison is not between failures.
    assert!(converged >= 15, "{converged} of 20 converged");
}

#[test]
fn lean_path_reports_a_local_minimum_where_the_gradient_vanishes() {
    // r(x, y) = (x⁴ + 1, y) with forward differences (h ≈ 1.5e-8, so 1 + h⁴ rounds to 1 and
    // ∂r₀/∂x is exactly 0 at x = 0): at (0, 0) the merit's gradient is exactly zero although
    // r ≠ 0 — a local minimum, not a root. At (0, ½) it is not (y contributes) and the zero
    // Jacobian column makes the Newton step singular. Both paths agree on both.
    for gradient_tolerance in [0.0, 1e-13] {
        let mut opts = SolverOptions::uniform(2, 1e-9);
        opts.gradient_tolerance = gradient_tolerance;
        let mut prob = FnProblem::new(2, 2, |p: &[f64], r: &mut [f64]| {
            r[0] = p[0].powi(4) + 1.0;
            r[1] = p[1];
            Ok::<(), Infallible>(())
        });
        let mut solver = FixedSolver::<2, 2>::new(&opts).unwrap();
        let mut p = [0.0, 0.0];
        let rep = solver.solve(&mut prob, &mut p).unwrap();
        assert_eq!(rep.termination, Termination::LocalMinimum, "{rep:?}");
        assert_eq!(rep.iterations, 0);
        assert_eq!(p, [0.0, 0.0]);
        let mut p = [0.0, 0.5];
        let rep = solver.solve(&mut prob, &mut p).unwrap();
        assert_eq!(rep.termination, Termination::SingularJacobian, "{rep:?}");
        assert_eq!(p, [0.0, 0.5]);
    }
}

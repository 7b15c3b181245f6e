//! Failing evaluations, bounds, trust limits, bad inputs and options.
use crate::common::{Circles, OffMap};
use roughtraj_newton::{
    FdSteps, FixedSolver, FnProblem, OptionsError, Problem, SolveError, Solver, SolverOptions,
    Termination,
};
use std::convert::Infallible;

/// r = x² − 4 (root x = 2), but evaluation fails for x > 3.
fn fenced() -> impl Problem<Error = OffMap> {
    FnProblem::new(1, 1, |p: &[f64], r: &mut [f64]| {
        if p[0] > 3.0 {
            return Err(OffMap(p[0]));
        }
        r[0] = p[0] * p[0] - 4.0;
        Ok(())
    })
}

#[test]
fn failure_at_the_initial_point_is_returned_with_the_callers_error() {
    let mut prob = fenced();
    let mut solver = Solver::new(1, 1, SolverOptions::uniform(1, 1e-9)).unwrap();
    match solver.solve(&mut prob, &mut [5.0]) {
        Err(SolveError::InitialEvaluation(OffMap(x))) => assert_eq!(x, 5.0),
        other => panic!("{other:?}"),
    }
    let mut fixed = FixedSolver::<1, 1>::new(&SolverOptions::uniform(1, 1e-9)).unwrap();
    assert!(matches!(
        fixed.solve(&mut prob, &mut [5.0]),
        Err(SolveError::InitialEvaluation(OffMap(_)))
    ));
}

#[test]
fn failed_trial_evaluation_shortens_the_step() {
    // From x = 0.5 the Newton step lands at 4.25: outside the domain, so it must be shortened.
    let mut prob = fenced();
    let mut solver = Solver::new(1, 1, SolverOptions::uniform(1, 1e-10)).unwrap();
    let mut p = [0.5];
    let rep = solver.solve(&mut prob, &mut p).unwrap();
    assert!(rep.is_converged(), "{rep:?}");
    assert!(rep.failed_evaluations >= 1);
    assert!((p[0] - 2.0).abs() < 1e-10);
    let mut q = [0.5];
    let rep = FixedSolver::<1, 1>::new(&SolverOptions::uniform(1, 1e-10))
        .unwrap()
        .solve(&mut prob, &mut q)
        .unwrap();
    assert!(rep.is_converged() && rep.failed_evaluations >= 1);
}

#[test]
fn forward_difference_at_the_domain_edge_falls_back_to_a_backward_probe() {
    // At x = 3 exactly, x + h fails; the Jacobian must still be formed.
    let mut prob = FnProblem::new(1, 1, |p: &[f64], r: &mut [f64]| {
        if p[0] > 3.0 {
            return Err(OffMap(p[0]));
        }
        r[0] = p[0] - 2.0;
        Ok(())
    });
    let mut p = [3.0];
    let rep = Solver::new(1, 1, SolverOptions::uniform(1, 1e-10))
        .unwrap()
        .solve(&mut prob, &mut p)
        .unwrap();
    assert!(rep.is_converged());
    assert_eq!(rep.failed_evaluations, 1);
    assert!((p[0] - 2.0).abs() < 1e-10);
}

#[test]
fn jacobian_failure_on_both_sides_is_a_typed_error_and_keeps_the_best_iterate() {
    let mut prob = FnProblem::new(1, 1, |p: &[f64], r: &mut [f64]| {
        if p[0] != 1.0 {
            return Err(OffMap(p[0]));
        }
        r[0] = 1.0;
        Ok(())
    });
    let mut p = [1.0];
    match Solver::new(1, 1, SolverOptions::uniform(1, 1e-10))
        .unwrap()
        .solve(&mut prob, &mut p)
    {
        Err(
            e @ SolveError::Jacobian {
                iteration: 0,
                param: Some(0),
                source: OffMap(_),
            },
        ) => {
            let message = e.to_string();
            assert!(
                message.contains("probes of parameter 0 failed") && !message.contains("Some"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(p, [1.0]);
}

/// A huge iteration budget with history recording must not allocate the whole history up
/// front (it once asked for ~48 GB and aborted): the solver is built, and a solve records
/// only the iterations it takes.
#[test]
fn a_huge_iteration_budget_allocates_nothing_up_front() {
    let mut options = SolverOptions::uniform(1, 1e-12);
    options.max_iterations = usize::MAX;
    options.record_history = true;
    let mut solver = Solver::new(1, 1, options).unwrap();
    let mut prob = FnProblem::new(1, 1, |p: &[f64], r: &mut [f64]| -> Result<(), Infallible> {
        r[0] = p[0] * p[0] - 4.0;
        Ok(())
    });
    let mut p = [3.0];
    let report = solver.solve(&mut prob, &mut p).unwrap();
    assert_eq!(report.termination, Termination::Converged);
    assert!((p[0] - 2.0).abs() < 1e-9);
}

#[test]
fn lower_bound_keeps_a_duration_positive() {
    // r = ln(t) − ln(0.01): the root t = 0.01 is approached from t = 1; the unbounded Newton
    // step would go negative (where ln is NaN).
    let mut prob = FnProblem::new(1, 1, |p: &[f64], r: &mut [f64]| {
        r[0] = p[0].ln() - 0.01f64.ln();
        Ok::<(), Infallible>(())
    });
    let mut opts = SolverOptions::uniform(1, 1e-10);
    opts.lower_bounds = Some(vec![1e-6]);
    opts.max_iterations = 60;
    let mut seen_min = f64::INFINITY;
    let mut p = [1.0];
    let rep = Solver::new(1, 1, opts)
        .unwrap()
        .solve_observed(&mut prob, &mut p, |r| seen_min = seen_min.min(r.params[0]))
        .unwrap();
    assert!(rep.is_converged(), "{rep:?}");
    assert!(seen_min >= 1e-6);
    assert!((p[0] - 0.01).abs() < 1e-10);
}

#[test]
fn projection_hook_is_applied_to_every_trial_point() {
    // Root of x² − 2 with a problem that projects onto x ≥ 1 (so the negative root is excluded).
    struct Projected(usize);
    impl Problem for Projected {
        type Error = Infallible;
        fn num_params(&self) -> usize {
            1
        }
        fn num_residuals(&self) -> usize {
            1
        }
        fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), Infallible> {
            assert!(p[0] >= 1.0 || self.0 > 0, "unprojected point {p:?}");
            r[0] = p[0] * p[0] - 2.0;
            Ok(())
        }
        fn project(&self, p: &mut [f64]) {
            p[0] = p[0].max(1.0);
        }
    }
    let mut prob = Projected(0);
    let mut p = [-3.0];
    let rep = Solver::new(1, 1, SolverOptions::uniform(1, 1e-10))
        .unwrap()
        .solve(&mut prob, &mut p)
        .unwrap();
    assert!(rep.is_converged());
    assert!((p[0] - 2f64.sqrt()).abs() < 1e-10);
}

#[test]
fn trust_limit_caps_every_step_component() {
    let mut prob = Circles {
        c1: [0.0, 0.0],
        r1: 5.0,
        c2: [6.0, 0.0],
        r2: 5.0,
        analytic: true,
    };
    let mut opts = SolverOptions::uniform(2, 1e-10);
    opts.max_step = Some(vec![0.5, 0.25]);
    opts.max_iterations = 100;
    let mut prev: Option<[f64; 2]> = None;
    let mut worst = [0.0f64; 2];
    let mut p = [10.0, 20.0];
    let rep = Solver::new(2, 2, opts)
        .unwrap()
        .solve_observed(&mut prob, &mut p, |r| {
            if let Some(q) = prev {
                worst[0] = worst[0].max((r.params[0] - q[0]).abs());
                worst[1] = worst[1].max((r.params[1] - q[1]).abs());
            }
            prev = Some([r.params[0], r.params[1]]);
        })
        .unwrap();
    assert!(rep.is_converged());
    assert!(
        worst[0] <= 0.5 + 1e-12 && worst[1] <= 0.25 + 1e-12,
        "{worst:?}"
    );
    assert!(
        rep.iterations >= 60,
        "the capped y step needs ≥ 16/0.25 steps: {rep:?}"
    );
}

#[test]
fn absolute_fd_steps_are_used() {
    // r = x² − 1: the forward difference with step h is exactly 2x + h, so the first Newton
    // step from x = 2 with h = 0.5 is Δ = −3 / 4.5.
    let mut prob = FnProblem::new(1, 1, |p: &[f64], r: &mut [f64]| {
        r[0] = p[0] * p[0] - 1.0;
        Ok::<(), Infallible>(())
    });
    let mut opts = SolverOptions::uniform(1, 1e-10);
    opts.finite_difference.steps = FdSteps::Absolute(vec![0.5]);
    opts.max_iterations = 1;
    let mut p = [2.0];
    Solver::new(1, 1, opts)
        .unwrap()
        .solve(&mut prob, &mut p)
        .unwrap();
    assert!((p[0] - (2.0 - 3.0 / 4.5)).abs() < 1e-12, "{p:?}");
}

#[test]
fn non_finite_inputs_are_reported() {
    let mut prob = FnProblem::new(1, 1, |p: &[f64], r: &mut [f64]| {
        r[0] = p[0].sqrt() - 1.0;
        Ok::<(), Infallible>(())
    });
    let mut solver = Solver::new(1, 1, SolverOptions::uniform(1, 1e-9)).unwrap();
    assert!(matches!(
        solver.solve(&mut prob, &mut [f64::NAN]),
        Err(SolveError::NonFiniteInitialPoint { index: 0, .. })
    ));
    let rep = solver.solve(&mut prob, &mut [-1.0]).unwrap();
    assert_eq!(rep.termination, Termination::NonFiniteResidual);
}

#[test]
fn bad_options_and_sizes_are_rejected_with_the_offending_field() {
    assert!(matches!(
        Solver::new(2, 3, SolverOptions::uniform(2, 1e-3)),
        Err(OptionsError::Length {
            name: "tolerances",
            expected: 3,
            found: 2
        })
    ));
    let mut o = SolverOptions::new(vec![1e-3, 0.0]);
    assert!(matches!(
        o.validate(2, 2),
        Err(OptionsError::NotPositive {
            name: "tolerances",
            index: 1,
            ..
        })
    ));
    o = SolverOptions::uniform(2, 1e-3);
    o.lower_bounds = Some(vec![0.0, 2.0]);
    o.upper_bounds = Some(vec![1.0, 1.0]);
    assert!(matches!(
        o.validate(2, 2),
        Err(OptionsError::InvertedBounds { index: 1, .. })
    ));
    o = SolverOptions::uniform(2, 1e-3);
    o.line_search.shrink = 1.0;
    assert!(matches!(
        o.validate(2, 2),
        Err(OptionsError::OutOfRange {
            name: "line_search.shrink",
            ..
        })
    ));
    o = SolverOptions::uniform(2, 1e-3);
    o.weights = Some(vec![1.0, f64::NAN]);
    assert!(o.validate(2, 2).is_err());
    assert!(matches!(
        o.validate(0, 2),
        Err(OptionsError::EmptyProblem { .. })
    ));
    assert!(FixedSolver::<3, 2>::new(&SolverOptions::uniform(3, 1e-3)).is_err());
    // A solver built for one size refuses another problem.
    let mut prob = Circles {
        c1: [0.0; 2],
        r1: 1.0,
        c2: [1.0, 0.0],
        r2: 1.0,
        analytic: false,
    };
    let mut s = Solver::new(3, 2, SolverOptions::uniform(2, 1e-3)).unwrap();
    assert!(matches!(
        s.solve(&mut prob, &mut [0.0; 3]),
        Err(SolveError::SizeMismatch { .. })
    ));
    // Error messages say what to do.
    let msg = OptionsError::Length {
        name: "tolerances",
        expected: 3,
        found: 2,
    }
    .to_string();
    assert!(msg.contains("tolerances") && msg.contains("per residual"));
}

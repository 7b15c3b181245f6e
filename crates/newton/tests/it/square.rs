//! Square systems: Newton with LU (dense faer path and fixed-size path).
use crate::common::{Circles, Linear, matrix6, matvec};
use roughtraj_newton::{
    FdScheme, FixedSolver, FnProblem, HistoryEntry, LineSearch, Solver, SolverOptions, Termination,
};
use std::convert::Infallible;

fn circles(analytic: bool) -> Circles {
    // |p| = 5 and |p − (6, 0)| = 5 meet at (3, ±4).
    Circles {
        c1: [0.0, 0.0],
        r1: 5.0,
        c2: [6.0, 0.0],
        r2: 5.0,
        analytic,
    }
}

#[test]
fn circle_intersection_converges_to_closed_form_dense_and_fixed() {
    for analytic in [false, true] {
        for scheme in [FdScheme::Forward, FdScheme::Central] {
            let mut opts = SolverOptions::uniform(2, 1e-10);
            opts.finite_difference.scheme = scheme;
            let mut prob = circles(analytic);
            let mut dense = Solver::for_problem(&prob, opts.clone()).unwrap();
            let mut p = [1.0, 1.0];
            let rep = dense.solve(&mut prob, &mut p).unwrap();
            assert_eq!(rep.termination, Termination::Converged);
            assert!(
                (p[0] - 3.0).abs() < 1e-9 && (p[1] - 4.0).abs() < 1e-9,
                "{p:?}"
            );
            let mut fixed = FixedSolver::<2, 2>::new(&opts).unwrap();
            let mut q = [1.0, -1.0];
            let rep = fixed.solve(&mut prob, &mut q).unwrap();
            assert!(rep.is_converged());
            assert!(
                (q[0] - 3.0).abs() < 1e-9 && (q[1] + 4.0).abs() < 1e-9,
                "{q:?}"
            );
            assert!(fixed.residuals().iter().all(|r| r.abs() <= 1e-10));
        }
    }
}

#[test]
fn newton_converges_quadratically_with_analytic_jacobian() {
    let mut prob = circles(true);
    let mut solver = Solver::for_problem(&prob, SolverOptions::uniform(2, 1e-13)).unwrap();
    let mut p = [2.5, 3.0];
    let rep = solver.solve(&mut prob, &mut p).unwrap();
    assert!(rep.is_converged());
    // Near the root the error e_{k+1} ≈ C e_k²: check on the scaled residual norms.
    let h: Vec<f64> = solver
        .history()
        .entries()
        .iter()
        .map(|e| e.max_scaled_residual)
        .collect();
    let k = h.iter().position(|&x| x < 1e9).unwrap();
    if k + 2 < h.len() {
        let ratio0 = h[k + 1] / h[k] / h[k];
        let ratio1 = h[k + 2] / h[k + 1] / h[k + 1];
        assert!(ratio1 < 10.0 * ratio0.max(1e-30) + 1e-10, "{h:?}");
    }
    assert!(rep.iterations <= 6, "{rep:?}");
}

#[test]
fn linear_6x6_is_solved_in_one_step_with_exact_evaluation_counts() {
    let a = matrix6();
    let x_true = [1.0, -2.0, 0.5, 3.0, -1.5, 0.25];
    let b = matvec(&a, &x_true);
    // (analytic, scheme, expected residual evaluations: 1 initial + FD probes + 1 trial).
    for (analytic, scheme, evals) in [
        (true, FdScheme::Forward, 2),
        (false, FdScheme::Forward, 8),
        (false, FdScheme::Central, 14),
    ] {
        let mut prob = Linear {
            a: a.clone(),
            b: b.clone(),
            n: 6,
            analytic,
        };
        let mut opts = SolverOptions::uniform(6, 1e-9);
        opts.finite_difference.scheme = scheme;
        let mut dense = Solver::for_problem(&prob, opts.clone()).unwrap();
        let mut p = [0.0; 6];
        let rep = dense.solve(&mut prob, &mut p).unwrap();
        assert_eq!(rep.termination, Termination::Converged);
        assert_eq!(rep.iterations, 1);
        assert_eq!(rep.residual_evaluations, evals);
        assert_eq!(rep.jacobian_evaluations, 1);
        for (x, t) in p.iter().zip(x_true) {
            assert!((x - t).abs() < 1e-9, "{p:?}");
        }
        let mut fixed = FixedSolver::<6, 6>::new(&opts).unwrap();
        let mut q = [0.0; 6];
        let rep = fixed.solve(&mut prob, &mut q).unwrap();
        assert_eq!(
            (rep.termination, rep.iterations, rep.residual_evaluations),
            (Termination::Converged, 1, evals)
        );
        for (x, t) in q.iter().zip(x_true) {
            assert!((x - t).abs() < 1e-9, "{q:?}");
        }
    }
}

#[test]
fn rank_deficient_jacobian_is_reported_singular() {
    // Rows 2 = 2 × row 1: rank 1.
    let a = vec![1.0, 2.0, 2.0, 4.0];
    let mut prob = Linear {
        a,
        b: vec![1.0, 3.0],
        n: 2,
        analytic: true,
    };
    let opts = SolverOptions::uniform(2, 1e-9);
    let mut p = [0.0, 0.0];
    let rep = Solver::for_problem(&prob, opts.clone())
        .unwrap()
        .solve(&mut prob, &mut p)
        .unwrap();
    assert_eq!(rep.termination, Termination::SingularJacobian);
    assert_eq!(p, [0.0, 0.0], "the initial point is the best iterate");
    let mut q = [0.0, 0.0];
    let rep = FixedSolver::<2, 2>::new(&opts)
        .unwrap()
        .solve(&mut prob, &mut q)
        .unwrap();
    assert_eq!(rep.termination, Termination::SingularJacobian);
    // Also the 6×6 with two equal columns.
    let mut a6 = matrix6();
    for i in 0..6 {
        a6[i * 6 + 5] = a6[i * 6 + 2];
    }
    let mut prob6 = Linear {
        a: a6,
        b: vec![1.0; 6],
        n: 6,
        analytic: false,
    };
    let opts6 = SolverOptions::uniform(6, 1e-9);
    let mut p6 = [0.0; 6];
    let rep = Solver::for_problem(&prob6, opts6.clone())
        .unwrap()
        .solve(&mut prob6, &mut p6)
        .unwrap();
    assert_eq!(rep.termination, Termination::SingularJacobian);
    let rep = FixedSolver::<6, 6>::new(&opts6)
        .unwrap()
        .solve(&mut prob6, &mut [0.0; 6])
        .unwrap();
    assert_eq!(rep.termination, Termination::SingularJacobian);
}

fn atan_problem() -> impl roughtraj_newton::Problem<Error = Infallible> {
    FnProblem::new(1, 1, |p: &[f64], r: &mut [f64]| {
        r[0] = p[0].atan();
        Ok::<(), Infallible>(())
    })
}

#[test]
fn plain_newton_on_cube_root_diverges_and_is_reported() {
    // r = ∛x: the Newton step gives x_{k+1} = −2 x_k, so |r| grows by 2^{1/3} per step.
    let mut prob = FnProblem::new(1, 1, |p: &[f64], r: &mut [f64]| {
        r[0] = p[0].cbrt();
        Ok::<(), Infallible>(())
    });
    let mut opts = SolverOptions::uniform(1, 1e-10);
    opts.line_search = LineSearch {
        max_backtracks: 0,
        ..LineSearch::default()
    };
    opts.divergence_factor = 10.0;
    opts.max_iterations = 50;
    let mut p = [1.0];
    let rep = Solver::new(1, 1, opts.clone())
        .unwrap()
        .solve(&mut prob, &mut p)
        .unwrap();
    assert_eq!(rep.termination, Termination::Diverging);
    // φ ∝ |x|^{2/3} and |x| = 2^k: first k with 2^{2k/3} > 10 is k = 5.
    assert_eq!(rep.iterations, 5);
    assert_eq!(p, [1.0], "best iterate is the start");
    let rep = FixedSolver::<1, 1>::new(&opts)
        .unwrap()
        .solve(&mut prob, &mut [1.0])
        .unwrap();
    assert_eq!(
        (rep.termination, rep.iterations),
        (Termination::Diverging, 5)
    );
}

#[test]
fn line_search_rescues_newton_on_arctan() {
    // Plain Newton on atan(x) from |x0| > 1.39 overshoots with growing |x|.
    let mut opts = SolverOptions::uniform(1, 1e-10);
    opts.max_iterations = 50;
    let mut prob = atan_problem();
    let mut plain = opts.clone();
    plain.line_search.max_backtracks = 0;
    let mut p = [3.0];
    let rep = Solver::new(1, 1, plain)
        .unwrap()
        .solve(&mut prob, &mut p)
        .unwrap();
    assert!(!rep.is_converged(), "{rep:?}");
    let mut p = [3.0];
    let rep = Solver::new(1, 1, opts.clone())
        .unwrap()
        .solve(&mut prob, &mut p)
        .unwrap();
    assert!(rep.is_converged(), "{rep:?}");
    assert!(p[0].abs() < 1e-10);
    let mut q = [3.0];
    assert!(
        FixedSolver::<1, 1>::new(&opts)
            .unwrap()
            .solve(&mut prob, &mut q)
            .unwrap()
            .is_converged()
    );
}

#[test]
fn merit_is_monotone_and_history_matches_the_observer() {
    let mut prob = circles(false);
    let mut solver = Solver::for_problem(&prob, SolverOptions::uniform(2, 1e-10)).unwrap();
    let mut seen: Vec<HistoryEntry> = Vec::new();
    let mut p = [10.0, 30.0];
    let rep = solver
        .solve_observed(&mut prob, &mut p, |r| seen.push(HistoryEntry::from(r)))
        .unwrap();
    assert!(rep.is_converged());
    assert_eq!(seen.len(), rep.iterations + 1);
    assert_eq!(solver.history().entries(), &seen[..]);
    for w in seen.windows(2) {
        assert!(w[1].merit < w[0].merit);
    }
    let last = solver.history().len() - 1;
    assert_eq!(solver.history().params(last).unwrap(), &p[..]);
    assert_eq!(
        solver.history().residuals(last).unwrap(),
        solver.residuals()
    );
}

#[test]
fn iteration_limit_returns_the_best_iterate() {
    let mut prob = circles(true);
    let mut opts = SolverOptions::uniform(2, 1e-12);
    opts.max_iterations = 2;
    let mut solver = Solver::for_problem(&prob, opts).unwrap();
    let mut p = [10.0, 30.0];
    let rep = solver.solve(&mut prob, &mut p).unwrap();
    assert_eq!(rep.termination, Termination::IterationLimit);
    assert_eq!(rep.iterations, 2);
    let best = solver
        .history()
        .entries()
        .iter()
        .map(|e| e.merit)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(rep.merit, best);
    // The returned residuals belong to the returned point.
    let mut r = [0.0; 2];
    roughtraj_newton::Problem::residuals(&mut prob, &p, &mut r).unwrap();
    assert_eq!(&r, solver.residuals());
}

mod prop {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn random_diagonally_dominant_4x4_solves_in_one_step(
            off in proptest::collection::vec(-1.0f64..1.0, 16),
            x in proptest::collection::vec(-10.0f64..10.0, 4),
        ) {
            let mut a = off;
            for i in 0..4 { a[i * 4 + i] += 5.0; }
            let b = matvec(&a, &x);
            let mut prob = Linear { a, b, n: 4, analytic: true };
            let opts = SolverOptions::uniform(4, 1e-9);
            let mut p = [0.0; 4];
            let rep = FixedSolver::<4, 4>::new(&opts).unwrap().solve(&mut prob, &mut p).unwrap();
            prop_assert_eq!(rep.iterations, 1);
            let mut q = [0.0; 4];
            let rep2 = Solver::new(4, 4, opts).unwrap().solve(&mut prob, &mut q).unwrap();
            prop_assert_eq!(rep2.iterations, 1);
            for k in 0..4 {
                prop_assert!((p[k] - x[k]).abs() < 1e-9);
                prop_assert!((q[k] - x[k]).abs() < 1e-9);
            }
        }
    }
}

//! Over-determined systems (Gauss–Newton via QR / normal equations) and damping.
use roughtraj_newton::{
    Damping, FixedSolver, FnProblem, JacobianMut, Problem, Solver, SolverOptions, Termination,
};
use std::convert::Infallible;

/// Rosenbrock as least squares: r = (10 (y − x²), 1 − x, plus a third consistent residual
/// (x − 1)(y + 2)); minimum (1, 1) with zero residual.
struct Rosenbrock {
    third: bool,
}

impl Problem for Rosenbrock {
    type Error = Infallible;
    fn num_params(&self) -> usize {
        2
    }
    fn num_residuals(&self) -> usize {
        if self.third { 3 } else { 2 }
    }
    fn residuals(&mut self, p: &[f64], r: &mut [f64]) -> Result<(), Infallible> {
        r[0] = 10.0 * (p[1] - p[0] * p[0]);
        r[1] = 1.0 - p[0];
        if self.third {
            r[2] = (p[0] - 1.0) * (p[1] + 2.0);
        }
        Ok(())
    }
    fn jacobian(&mut self, p: &[f64], mut j: JacobianMut<'_>) -> Result<bool, Infallible> {
        j.set(0, 0, -20.0 * p[0]);
        j.set(0, 1, 10.0);
        j.set(1, 0, -1.0);
        j.set(1, 1, 0.0);
        if self.third {
            j.set(2, 0, p[1] + 2.0);
            j.set(2, 1, p[0] - 1.0);
        }
        Ok(true)
    }
}

#[test]
fn rosenbrock_least_squares_reaches_the_minimum() {
    for damping in [Damping::None, Damping::levenberg_marquardt()] {
        let mut opts = SolverOptions::uniform(3, 1e-10);
        opts.damping = damping;
        opts.max_iterations = 100;
        let mut prob = Rosenbrock { third: true };
        let mut p = [-1.2, 1.0];
        let rep = Solver::for_problem(&prob, opts.clone())
            .unwrap()
            .solve(&mut prob, &mut p)
            .unwrap();
        assert!(rep.is_converged(), "{damping:?} {rep:?}");
        assert!((p[0] - 1.0).abs() < 1e-9 && (p[1] - 1.0).abs() < 1e-9);
        let mut q = [-1.2, 1.0];
        let rep = FixedSolver::<2, 3>::new(&opts)
            .unwrap()
            .solve(&mut prob, &mut q)
            .unwrap();
        assert!(rep.is_converged(), "{damping:?} {rep:?}");
        assert!((q[0] - 1.0).abs() < 1e-9 && (q[1] - 1.0).abs() < 1e-9);
    }
    // Square 2×2 Rosenbrock with Levenberg–Marquardt.
    let mut opts = SolverOptions::uniform(2, 1e-10);
    opts.damping = Damping::levenberg_marquardt();
    opts.max_iterations = 100;
    let mut prob = Rosenbrock { third: false };
    let mut p = [-1.2, 1.0];
    let rep = Solver::for_problem(&prob, opts.clone())
        .unwrap()
        .solve(&mut prob, &mut p)
        .unwrap();
    assert!(rep.is_converged(), "{rep:?}");
    let mut q = [-1.2, 1.0];
    assert!(
        FixedSolver::<2, 2>::new(&opts)
            .unwrap()
            .solve(&mut prob, &mut q)
            .unwrap()
            .is_converged()
    );
}

/// Line fit y ≈ c0 + c1 t to points that are not collinear: residuals cannot vanish.
fn line_fit() -> (impl Problem<Error = Infallible>, [f64; 2]) {
    let t = [0.0, 1.0, 2.0, 3.0, 4.0];
    let y = [1.0, 2.9, 5.2, 6.8, 9.1];
    // Closed form of simple linear regression.
    let nf = t.len() as f64;
    let tm = t.iter().sum::<f64>() / nf;
    let ym = y.iter().sum::<f64>() / nf;
    let sxy: f64 = t.iter().zip(&y).map(|(a, b)| (a - tm) * (b - ym)).sum();
    let sxx: f64 = t.iter().map(|a| (a - tm) * (a - tm)).sum();
    let c1 = sxy / sxx;
    let c0 = ym - c1 * tm;
    let prob = FnProblem::new(2, 5, move |p: &[f64], r: &mut [f64]| {
        for i in 0..5 {
            r[i] = p[0] + p[1] * t[i] - y[i];
        }
        Ok::<(), Infallible>(())
    });
    (prob, [c0, c1])
}

#[test]
fn inconsistent_least_squares_matches_regression_and_reports_local_minimum() {
    let opts = SolverOptions::uniform(5, 1e-6);
    let (mut prob, expect) = line_fit();
    let mut p = [0.0, 0.0];
    let rep = Solver::new(2, 5, opts.clone())
        .unwrap()
        .solve(&mut prob, &mut p)
        .unwrap();
    assert!(
        matches!(
            rep.termination,
            Termination::LocalMinimum | Termination::Stalled
        ),
        "{rep:?}"
    );
    assert!(
        (p[0] - expect[0]).abs() < 1e-7 && (p[1] - expect[1]).abs() < 1e-7,
        "{p:?} {expect:?}"
    );
    assert!(rep.max_scaled_residual > 1.0);
    let mut q = [0.0, 0.0];
    let rep = FixedSolver::<2, 5>::new(&opts)
        .unwrap()
        .solve(&mut prob, &mut q)
        .unwrap();
    assert!(matches!(
        rep.termination,
        Termination::LocalMinimum | Termination::Stalled
    ));
    assert!((q[0] - expect[0]).abs() < 1e-7 && (q[1] - expect[1]).abs() < 1e-7);
}

#[test]
fn weights_change_the_least_squares_answer_as_weighted_regression_predicts() {
    // Fit a constant c to observations 0 and 3 with weights 1 and 2:
    // argmin (c − 0)² + (2 (c − 3))² = 12/5.
    let mut prob = FnProblem::new(1, 2, |p: &[f64], r: &mut [f64]| {
        r[0] = p[0];
        r[1] = p[0] - 3.0;
        Ok::<(), Infallible>(())
    });
    let mut opts = SolverOptions::uniform(2, 1e-9);
    opts.weights = Some(vec![1.0, 2.0]);
    let mut p = [0.0];
    Solver::new(1, 2, opts.clone())
        .unwrap()
        .solve(&mut prob, &mut p)
        .unwrap();
    assert!((p[0] - 2.4).abs() < 1e-9, "{p:?}");
    let mut q = [0.0];
    FixedSolver::<1, 2>::new(&opts)
        .unwrap()
        .solve(&mut prob, &mut q)
        .unwrap();
    assert!((q[0] - 2.4).abs() < 1e-9, "{q:?}");
}

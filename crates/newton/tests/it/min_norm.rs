//! Under-determined systems: minimum-norm steps J^T (J J^T)^-1.
use crate::common::Linear;
use roughtraj_newton::{FixedSolver, FnProblem, Solver, SolverOptions, Termination};
use std::convert::Infallible;

/// Closed form x = Aᵀ (A Aᵀ)⁻¹ b for a 2×n A (row-major), with the 2×2 inverse written out.
fn min_norm_2xn(a: &[f64], b: [f64; 2], n: usize) -> Vec<f64> {
    let r0 = &a[..n];
    let r1 = &a[n..2 * n];
    let dot = |u: &[f64], v: &[f64]| u.iter().zip(v).map(|(x, y)| x * y).sum::<f64>();
    let (g00, g01, g11) = (dot(r0, r0), dot(r0, r1), dot(r1, r1));
    let det = g00 * g11 - g01 * g01;
    let y0 = (g11 * b[0] - g01 * b[1]) / det;
    let y1 = (-g01 * b[0] + g00 * b[1]) / det;
    (0..n).map(|j| r0[j] * y0 + r1[j] * y1).collect()
}

#[test]
fn linear_2x4_min_norm_solution_matches_closed_form() {
    let a = vec![1.0, 2.0, -1.0, 0.5, 0.0, 1.0, 3.0, -2.0];
    let b = [4.0, -1.0];
    let expect = min_norm_2xn(&a, b, 4);
    for analytic in [true, false] {
        let mut prob = Linear {
            a: a.clone(),
            b: b.to_vec(),
            n: 4,
            analytic,
        };
        let opts = SolverOptions::uniform(2, 1e-10);
        let mut p = [0.0; 4];
        let rep = Solver::for_problem(&prob, opts.clone())
            .unwrap()
            .solve(&mut prob, &mut p)
            .unwrap();
        assert_eq!(
            (rep.termination, rep.iterations),
            (Termination::Converged, 1)
        );
        let mut q = [0.0; 4];
        let rep = FixedSolver::<4, 2>::new(&opts)
            .unwrap()
            .solve(&mut prob, &mut q)
            .unwrap();
        assert_eq!(
            (rep.termination, rep.iterations),
            (Termination::Converged, 1)
        );
        for j in 0..4 {
            assert!((p[j] - expect[j]).abs() < 1e-8, "dense {p:?} vs {expect:?}");
            assert!((q[j] - expect[j]).abs() < 1e-8, "fixed {q:?} vs {expect:?}");
        }
    }
}

#[test]
fn min_norm_step_from_a_nonzero_start_is_the_smallest_correction() {
    // From p0 the step is the minimum-norm Δ with A Δ = b − A p0.
    let a = vec![1.0, 1.0, 1.0, 1.0, -1.0, 2.0];
    let b = [3.0, 1.0];
    let p0 = [5.0, -1.0, 2.0];
    let a_p0 = crate::common::matvec(&a, &p0);
    let delta = min_norm_2xn(&a, [b[0] - a_p0[0], b[1] - a_p0[1]], 3);
    let mut prob = Linear {
        a,
        b: b.to_vec(),
        n: 3,
        analytic: true,
    };
    let opts = SolverOptions::uniform(2, 1e-10);
    let mut p = p0;
    Solver::new(3, 2, opts.clone())
        .unwrap()
        .solve(&mut prob, &mut p)
        .unwrap();
    let mut q = p0;
    FixedSolver::<3, 2>::new(&opts)
        .unwrap()
        .solve(&mut prob, &mut q)
        .unwrap();
    for j in 0..3 {
        assert!((p[j] - p0[j] - delta[j]).abs() < 1e-9);
        assert!((q[j] - p0[j] - delta[j]).abs() < 1e-9);
    }
}

#[test]
fn nonlinear_min_norm_moves_radially_onto_the_circle() {
    // |p|² = 4 from (1, 1): every minimum-norm step is along ∇ = 2p, so the iterates stay on
    // the diagonal and converge to (√2, √2).
    let mut prob = FnProblem::new(2, 1, |p: &[f64], r: &mut [f64]| {
        r[0] = p[0] * p[0] + p[1] * p[1] - 4.0;
        Ok::<(), Infallible>(())
    });
    let opts = SolverOptions::uniform(1, 1e-12);
    let mut p = [1.0, 1.0];
    let rep = Solver::new(2, 1, opts.clone())
        .unwrap()
        .solve(&mut prob, &mut p)
        .unwrap();
    assert!(rep.is_converged());
    let s = 2f64.sqrt();
    assert!((p[0] - s).abs() < 1e-7 && (p[1] - s).abs() < 1e-7, "{p:?}");
    let mut q = [1.0, 1.0];
    assert!(
        FixedSolver::<2, 1>::new(&opts)
            .unwrap()
            .solve(&mut prob, &mut q)
            .unwrap()
            .is_converged()
    );
    assert!((q[0] - s).abs() < 1e-7 && (q[1] - s).abs() < 1e-7, "{q:?}");
}

#[test]
fn rank_deficient_wide_jacobian_is_singular() {
    let a = vec![1.0, 2.0, 3.0, 2.0, 4.0, 6.0];
    let mut prob = Linear {
        a,
        b: vec![1.0, 1.0],
        n: 3,
        analytic: true,
    };
    let opts = SolverOptions::uniform(2, 1e-9);
    let rep = Solver::new(3, 2, opts.clone())
        .unwrap()
        .solve(&mut prob, &mut [0.0; 3])
        .unwrap();
    assert_eq!(rep.termination, Termination::SingularJacobian);
    let rep = FixedSolver::<3, 2>::new(&opts)
        .unwrap()
        .solve(&mut prob, &mut [0.0; 3])
        .unwrap();
    assert_eq!(rep.termination, Termination::SingularJacobian);
}

//! The paper's §6.1 experiment.

use roughtraj_inverse::Plan;

use crate::common::{CRATER_GOAL as GOAL, crater, ideal, lag_and_slip, origin};

fn check_on_goal(solution: &Plan) {
    let e = solution.error();
    assert!(e.x.abs() < 1e-3 && e.y.abs() < 1e-3, "position error {e:?}");
    assert!(
        e.yaw.abs() < 0.01 && e.omega.abs() < 0.01,
        "heading error {e:?}"
    );
    // the recorded trajectory ends where the solver says it does
    let end = solution.trajectory.terminal().unwrap();
    assert!((end.x - 3.0).abs() < 1e-3 && (end.y - 5.0).abs() < 1e-3);
    // and every wheel of every sample is on the crater
    let crater = crater();
    for s in &solution.trajectory.samples {
        for c in s.configuration.unwrap().contacts() {
            let h = roughtraj_terrain::Terrain::height(&crater, c.point.x, c.point.y).unwrap();
            assert!(
                (c.point.z - h).abs() < 1e-5,
                "wheel off the ground at t = {}",
                s.t
            );
        }
    }
}

#[test]
fn crater_2d_solution_misses_and_3d_solve_converges_in_a_handful_of_iterations() {
    let solution = ideal().generate(&crater(), &origin(1.0), &GOAL).unwrap();
    let miss = solution.flat_miss.as_ref().unwrap();
    // the paper saw 6.2% (45.3 cm); the issue asks for 3–10%
    assert!(
        miss.percent_of_arc > 3.0 && miss.percent_of_arc < 10.0,
        "2D miss {:.3} m = {:.2}%",
        miss.distance_m,
        miss.percent_of_arc
    );
    assert!(solution.flat.converged(), "the flat solve itself converged");
    assert!(solution.flat.error.distance() < 1e-4);
    assert!(
        solution.stage.iterations <= 5,
        "{} iterations",
        solution.stage.iterations
    );
    // 4×4: a, b, c, t_f
    assert_eq!(
        roughtraj_forward::Controls::params(solution.controls()).len(),
        4
    );
    check_on_goal(&solution);
    // the history starts at the 2D miss and ends within tolerance
    let h = &solution.stage.history;
    assert!((h[0].position_error_m - miss.distance_m).abs() < 1e-9);
    assert!(h.last().unwrap().max_scaled_error <= 1.0);
}

#[test]
fn crater_with_actuator_lag_and_slip_converges_as_a_minimum_norm_problem() {
    let solution = lag_and_slip()
        .generate(&crater(), &origin(1.0), &GOAL)
        .unwrap();
    // 4×5: a, b, c, d, t_f
    assert_eq!(
        roughtraj_forward::Controls::params(solution.controls()).len(),
        5
    );
    assert!(
        solution.stage.iterations <= 10,
        "{} iterations",
        solution.stage.iterations
    );
    check_on_goal(&solution);
    // lag and slip make the 2D answer miss by more than the terrain alone
    let miss = solution.flat_miss.as_ref().unwrap();
    assert!(miss.distance_m > 0.3, "2D miss {}", miss.distance_m);
}

#[test]
fn every_jacobian_strategy_reaches_the_goal_and_the_surrogate_needs_fewest_simulations() {
    use roughtraj_forward::Controls;
    use roughtraj_inverse::JacobianStrategy;
    for make in [ideal, lag_and_slip] {
        let mut results = Vec::new();
        let mut iterations = Vec::new();
        for strategy in [
            JacobianStrategy::FiniteDifference,
            JacobianStrategy::Broyden,
            JacobianStrategy::Surrogate,
            JacobianStrategy::Sensitivity,
        ] {
            let mut generator = make();
            let mut options = generator.options().clone();
            options.jacobian = strategy;
            generator.set_options(options).unwrap();
            let solution = generator.generate(&crater(), &origin(1.0), &GOAL).unwrap();
            check_on_goal(&solution);
            let stage = &solution.stage;
            let n = solution.controls().params().len();
            // Accounting: the flat solution's drive is the first evaluation and the last
            // evaluation is the returned one, so every full-model simulation is a Newton step
            // (or a line-search trial) or a finite-difference probe.
            if strategy != JacobianStrategy::Sensitivity {
                assert!(
                    stage.simulations >= stage.iterations + n * stage.exact_jacobians,
                    "{strategy:?}: {stage:?}"
                );
            }
            match strategy {
                JacobianStrategy::FiniteDifference => {
                    assert_eq!(stage.approximate_jacobians, 0);
                    assert_eq!(stage.exact_jacobians, stage.iterations);
                    assert_eq!(stage.surrogate_simulations, 0);
                }
                JacobianStrategy::Broyden => {
                    assert!(stage.exact_jacobians >= 1, "the first one is exact");
                    assert_eq!(stage.surrogate_simulations, 0);
                }
                JacobianStrategy::Surrogate => {
                    // One frozen-attitude residual and n probes per surrogate Jacobian.
                    assert!(stage.approximate_jacobians >= 1);
                    assert_eq!(
                        stage.surrogate_simulations,
                        (n + 1) * stage.approximate_jacobians
                    );
                }
                JacobianStrategy::Sensitivity => {
                    // Exact Jacobians from the residual evaluations' tangents: no probes, and
                    // at most one extra simulation (the first point's result was known).
                    assert_eq!(stage.approximate_jacobians, 0);
                    assert_eq!(stage.surrogate_simulations, 0);
                    assert_eq!(stage.exact_jacobians, stage.iterations);
                    assert!(
                        stage.simulations <= stage.iterations + 1 + stage.history.len(),
                        "{stage:?}"
                    );
                }
            }
            results.push((strategy, stage.simulations, *solution.controls()));
            iterations.push(stage.iterations);
        }
        // Exact derivatives take Newton's own path: the iterations of finite differences of
        // the full model (whose Jacobians are within ~1e-6 of exact), never more.
        assert_eq!(
            iterations[3], iterations[0],
            "sensitivity vs finite differences"
        );
        let fd = results[0].1;
        let (_, surrogate, _) = results[2];
        assert!(
            2 * surrogate <= fd,
            "surrogate {surrogate} vs finite differences {fd} simulations"
        );
        // The same trajectory, found three ways: the controls agree closely (the goal pins
        // them down up to the tolerances; the 4×5 problem's minimum-norm steps may leave a
        // different point of the solution set, so only the square case is compared).
        if results[0].2.params().len() == 4 {
            for (strategy, _, c) in &results[1..] {
                let d = (c.duration() - results[0].2.duration()).abs();
                assert!(d < 0.01, "{strategy:?}: durations differ by {d} s");
            }
        }
    }
}

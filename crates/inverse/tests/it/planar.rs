//! The flat, ideal-actuator solver on the standard planar target grid.

use roughtraj_inverse::Goal;

use crate::common::{ideal, origin};

#[test]
fn planar_solver_converges_on_the_whole_standard_target_grid() {
    let mut generator = ideal();
    let start = origin(1.0);
    let mut failures = Vec::new();
    let mut total = 0;
    let mut max_iterations = 0;
    for x in [5.0, 10.0, 15.0, 20.0, 25.0, 30.0] {
        for y in [-10.0, -5.0, 0.0, 5.0, 10.0] {
            for yaw_deg in [-60.0_f64, -30.0, 0.0, 30.0, 60.0] {
                total += 1;
                let goal = Goal {
                    x,
                    y,
                    yaw: yaw_deg.to_radians(),
                    v: 1.0,
                    omega: 0.0,
                };
                match generator.solve_flat(&start, &goal) {
                    Ok(stage) if stage.converged() => {
                        // independent check: the returned error really is within tolerance
                        let e = stage.error;
                        assert!(e.x.abs() <= 1e-3 && e.y.abs() <= 1e-3 && e.yaw.abs() <= 0.01);
                        max_iterations = max_iterations.max(stage.iterations);
                    }
                    other => failures.push((x, y, yaw_deg, format!("{other:?}"))),
                }
            }
        }
    }
    assert_eq!(total, 150);
    assert!(
        failures.is_empty(),
        "{} of 150 failed: {failures:#?}",
        failures.len()
    );
    assert!(max_iterations <= 15, "max iterations {max_iterations}");
}

#[test]
fn straight_goal_is_solved_by_the_closed_form_guess_alone() {
    let stage = ideal()
        .solve_flat(
            &origin(1.0),
            &Goal {
                x: 6.0,
                y: 0.0,
                yaw: 0.0,
                v: 1.0,
                omega: 0.0,
            },
        )
        .unwrap();
    assert!(stage.converged());
    assert_eq!(
        stage.iterations, 0,
        "the guess is exact for a straight line"
    );
    let p = roughtraj_forward::Controls::params(&stage.controls);
    assert!(p[..3].iter().all(|c| c.abs() < 1e-12));
    assert!((p[3] - 6.0).abs() < 1e-6);
}

#[test]
fn circular_arc_goal_recovers_constant_curvature() {
    // a quarter circle of radius 4 m at 1 m/s: x = y = 4, yaw = π/2, and ω = 0.25 throughout
    let start = roughtraj_forward::StartState::new(
        roughtraj_suspension::PlanarPose::default(),
        roughtraj_actuator::BodyVelocity::new(1.0, 0.25),
    );
    let goal = Goal {
        x: 4.0,
        y: 4.0,
        yaw: std::f64::consts::FRAC_PI_2,
        v: 1.0,
        omega: 0.25,
    };
    let mut generator = ideal();
    let mut options = generator.options().clone();
    options.tolerances.x_m = 1e-5;
    options.tolerances.y_m = 1e-5;
    options.tolerances.yaw_rad = 1e-5;
    options.tolerances.omega_rad_s = 1e-5;
    generator.set_options(options).unwrap();
    let stage = generator.solve_flat(&start, &goal).unwrap();
    assert!(stage.converged());
    let p = roughtraj_forward::Controls::params(&stage.controls);
    // Euler with 2.5 cm steps: the arc is exact to O(ds), so a, b, c are small and t_f ≈ 2π
    assert!(
        (p[3] - std::f64::consts::PI * 2.0).abs() < 0.02,
        "t_f {}",
        p[3]
    );
    assert!(
        p[0].abs() < 5e-3 && p[1].abs() < 5e-3 && p[2].abs() < 5e-3,
        "{p:?}"
    );
}

#[test]
fn fast_flat_model_solves_the_same_problem_to_within_the_euler_error() {
    use roughtraj_inverse::{Generator, GeneratorOptions};
    let goal = Goal {
        x: 8.0,
        y: 3.0,
        yaw: 0.5,
        v: 1.0,
        omega: 0.0,
    };
    let settler = roughtraj_suspension::Settler::new(
        roughtraj_suspension::RockerBogie::rocky7(),
        roughtraj_suspension::ContactModel::Disc,
        roughtraj_suspension::SettleOptions::default(),
    )
    .unwrap();
    let mut fast = Generator::new(
        settler,
        roughtraj_actuator::Actuation::rocky7_ideal(),
        roughtraj_forward::SimOptions::default(),
        GeneratorOptions::fast_flat(),
    )
    .unwrap();
    // The paper's Euler model (2.5 cm steps) as the comparison.
    let mut default = Generator::new(
        roughtraj_suspension::Settler::new(
            roughtraj_suspension::RockerBogie::rocky7(),
            roughtraj_suspension::ContactModel::Disc,
            roughtraj_suspension::SettleOptions::default(),
        )
        .unwrap(),
        roughtraj_actuator::Actuation::rocky7_ideal(),
        roughtraj_forward::SimOptions::paper(),
        GeneratorOptions::default(),
    )
    .unwrap();
    let a = fast.solve_flat(&origin(1.0), &goal).unwrap();
    let b = default.solve_flat(&origin(1.0), &goal).unwrap();
    assert!(a.converged() && b.converged());
    // fast_flat solves on the closed-form model; its flat simulator (for recordings) takes
    // RK4 steps ~8× longer than the paper's Euler (20 cm vs 2.5 cm)
    let flat = roughtraj_terrain::Plane::FLAT;
    let n_fast = fast
        .flat_simulator()
        .step_count(&flat, &a.controls)
        .unwrap();
    let n_default = default
        .flat_simulator()
        .step_count(&flat, &b.controls)
        .unwrap();
    assert!(n_default >= 7 * n_fast, "{n_default} vs {n_fast}");
    // the exact answer driven by the Euler model misses by Euler's O(ds) error only
    let end = default
        .flat_simulator()
        .simulate_terminal(
            &roughtraj_terrain::Plane::FLAT,
            &origin(1.0),
            &a.controls,
            None,
        )
        .unwrap();
    let e = roughtraj_inverse::TerminalError::between(&end, origin(1.0).pose, &goal);
    assert!(e.distance() < 0.03 && e.distance() > 1e-4, "{e:?}");
}

#[test]
fn on_flat_ground_the_3d_solve_reuses_the_flat_solutions_drive_and_simulates_nothing_more() {
    // On a plane the 3D model reaches where the flat model does (to the flat solve's 0.1×
    // tolerances), so the 3D solve converges at its initial point: the drive of the flat
    // solution is its only evaluation and its trajectory the returned one.
    let goal = Goal {
        x: 6.0,
        y: 2.0,
        yaw: 0.4,
        v: 1.0,
        omega: 0.0,
    };
    let solution = ideal()
        .generate(&roughtraj_terrain::Plane::FLAT, &origin(1.0), &goal)
        .unwrap();
    assert_eq!(solution.stage.iterations, 0);
    assert_eq!(solution.stage.simulations, 0, "{:?}", solution.stage);
    let miss = solution.flat_miss.as_ref().unwrap();
    assert_eq!(solution.trajectory, miss.trajectory);
    assert_eq!(
        solution.trajectory.terminal().unwrap().t,
        roughtraj_forward::Controls::duration(solution.controls())
    );
}

/// A seeded solve (as from a lookup table): started at a solved goal's parameters it needs no
/// iteration; started there for a neighbouring goal it starts exactly that far off and
/// converges; a malformed seed is a typed start error.
#[test]
fn a_seeded_flat_solve_starts_from_the_given_parameters() {
    use roughtraj_forward::Controls;
    let mut g = crate::common::ideal();
    let start = crate::common::origin(1.0);
    let goal = roughtraj_inverse::Goal {
        x: 4.0,
        y: 2.5,
        yaw: 1.2,
        v: 1.0,
        omega: 0.0,
    };
    let cold = g.solve_flat(&start, &goal).unwrap();
    assert!(cold.converged() && cold.iterations >= 1, "{cold:?}");
    let solved = cold.controls.params().to_vec();
    let again = g.solve_flat_from(&start, &goal, Some(&solved)).unwrap();
    assert!(again.converged());
    assert_eq!(again.iterations, 0, "{again:?}");
    let near = roughtraj_inverse::Goal {
        x: 4.1,
        y: 2.6,
        ..goal
    };
    let seeded = g.solve_flat_from(&start, &near, Some(&solved)).unwrap();
    assert!(seeded.converged());
    let first = seeded.history[0].position_error_m;
    assert!(
        (first - 0.1_f64.hypot(0.1)).abs() < 1e-4,
        "seeded start {first} m off"
    );
    let err = g
        .solve_flat_from(&start, &near, Some(&solved[..2]))
        .unwrap_err();
    let err = crate::common::report(&err);
    assert!(err.contains("parameter"), "{err}");
}

//! Property tests: no goal, however unreasonable, makes the generator panic, and whatever it
//! claims as converged really is at the goal.

use proptest::prelude::*;
use roughtraj_forward::{Controls, StartState, TerrainMode};
use roughtraj_inverse::{Goal, InverseError, StageKind, TerminalError, Termination};

use crate::common::{ideal, origin};

fn check_flat_claim(start: &StartState, goal: &Goal, stage: &roughtraj_inverse::StageSummary) {
    // re-simulate the returned controls with a fresh flat model, independently of the solver's
    // bookkeeping
    let mut g = ideal();
    assert_eq!(g.flat_simulator().options().terrain_mode, TerrainMode::Flat);
    let end = g
        .flat_simulator()
        .simulate_terminal(
            &roughtraj_terrain::Plane::FLAT,
            start,
            &stage.controls,
            None,
        )
        .unwrap();
    let e = roughtraj_inverse::TerminalError::between(&end, start.pose, goal);
    assert!(
        e.x.abs() <= 1e-3 && e.y.abs() <= 1e-3 && e.yaw.abs() <= 0.01,
        "{goal:?} from {:?}: re-simulated {e:?}, solver said {:?} after {} iterations ({:?})",
        start.velocity,
        stage.error,
        stage.iterations,
        stage.termination
    );
    assert!(stage.controls.duration() > 0.0);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn flat_solver_never_panics_and_never_lies(
        x in -40.0..40.0f64, y in -40.0..40.0f64, yaw in -3.2..3.2f64,
        omega in -1.0..1.0f64, v0 in -0.5..2.0f64, v_f in -0.5..2.0f64,
    ) {
        let goal = Goal { x, y, yaw, v: v_f, omega };
        let start = origin(v0);
        match ideal().solve_flat(&start, &goal) {
            Ok(stage) if stage.converged() => check_flat_claim(&start, &goal, &stage),
            Ok(_) => {}
            Err(InverseError::NoInitialGuess { .. } | InverseError::Start { .. }) => {}
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }

}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Short goals (within 3 m, any heading change) with few iterations allowed: some are
    /// reached, some are not — but every outcome is a typed, truthful one. A success is at the
    /// goal when its controls are re-simulated independently; a failure is `NotConverged` from
    /// a named stage, within that stage's iteration budget, for a reason other than
    /// convergence, and carries a best iterate whose error is its controls' error and misses.
    #[test]
    fn short_goals_either_converge_truly_or_fail_as_not_converged_with_the_best_iterate(
        x in -3.0..3.0f64, y in -3.0..3.0f64, yaw in -3.2..3.2f64,
    ) {
        const MAX_ITERATIONS: usize = 4;
        const MAX_FLAT_ITERATIONS: usize = 10;
        let goal = Goal { x, y, yaw, v: 1.0, omega: 0.0 };
        let start = origin(1.0);
        let mut g = ideal();
        let mut options = g.options().clone();
        options.max_iterations = MAX_ITERATIONS;
        options.flat.max_iterations = MAX_FLAT_ITERATIONS;
        g.set_options(options).unwrap();
        let tolerances = g.options().tolerances;
        let flat = roughtraj_terrain::Plane::FLAT;
        // The terminal error of `controls` on flat ground, from a fresh full-model simulator.
        let resimulated = |controls: &roughtraj_forward::PolynomialControls| {
            let end = ideal().simulator().simulate_terminal(&flat, &start, controls, None).unwrap();
            TerminalError::between(&end, start.pose, &goal)
        };
        let within = |e: &TerminalError| {
            e.x.abs() <= tolerances.x_m && e.y.abs() <= tolerances.y_m
                && e.yaw.abs() <= tolerances.yaw_rad && e.omega.abs() <= tolerances.omega_rad_s
        };
        match g.generate(&flat, &start, &goal) {
            Ok(solution) => {
                let e = resimulated(solution.controls());
                prop_assert!(within(&e), "{goal:?}: claimed converged, re-simulated {e:?}");
                prop_assert!(solution.stage.iterations <= MAX_ITERATIONS);
            }
            Err(InverseError::NotConverged { stage, termination, iterations, best, .. }) => {
                let budget = match stage {
                    StageKind::Flat => MAX_FLAT_ITERATIONS,
                    StageKind::Full => MAX_ITERATIONS,
                };
                prop_assert!(iterations <= budget, "{stage}: {iterations} iterations > {budget}");
                prop_assert_ne!(termination, Termination::Converged);
                if termination == Termination::IterationLimit {
                    prop_assert_eq!(iterations, budget);
                }
                prop_assert!(!best.converged());
                prop_assert!(!best.trajectory.samples.is_empty());
                // The attached error is its controls' (the flat stage's model agrees with the full
                // one on level ground to ~1e-7), and they do miss.
                let e = resimulated(best.controls());
                let reported = best.error();
                for (a, b) in [(e.x, reported.x), (e.y, reported.y), (e.yaw, reported.yaw), (e.omega, reported.omega)] {
                    prop_assert!((a - b).abs() <= 1e-5, "{stage}: best error {reported:?}, re-simulated {e:?}");
                }
                prop_assert!(!within(&e), "{goal:?}: reported not converged, re-simulated {e:?}");
            }
            Err(e) => prop_assert!(false, "{goal:?}: unexpected error {e}"),
        }
    }
}

//! Property tests: no goal, however unreasonable, makes the generator panic, and whatever it
//! claims as converged really is at the goal.

use proptest::prelude::*;
use roughtraj_forward::{Controls, StartState, TerrainMode};
use roughtraj_inverse::{Goal, InverseError};

use crate::common::{ideal, origin};

fn check_flat_claim(start: &StartState, goal: &Goal, stage: &roughtraj_inverse::Stage) {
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
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    #[test]
    fn generator_never_panics_on_short_goals(
        x in -3.0..3.0f64, y in -3.0..3.0f64, yaw in -3.2..3.2f64,
    ) {
        let goal = Goal { x, y, yaw, v: 1.0, omega: 0.0 };
        let mut g = ideal();
        let mut options = g.options().clone();
        options.max_iterations = 4;
        options.max_flat_iterations = 10;
        g.set_options(options).unwrap();
        match g.generate(&roughtraj_terrain::Plane::FLAT, &origin(1.0), &goal) {
            Ok(solution) => {
                let e = solution.error();
                prop_assert!(e.distance() <= 1.5e-3 && e.yaw.abs() <= 0.01);
            }
            Err(InverseError::NotConverged { best, .. }) => prop_assert!(!best.converged()),
            Err(_) => {}
        }
    }
}

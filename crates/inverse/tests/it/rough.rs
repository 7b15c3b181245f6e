//! §6.2: random smooth terrains of increasing roughness (roughtraj-testkit's family, as the
//! experiment's sweep), random *reachable* goals.

use roughtraj_forward::{PolynomialControls, StartState};
use roughtraj_inverse::Goal;
use roughtraj_testkit::{SeededRng, rough_terrain};

use crate::common::{ideal, origin};

#[test]
fn reachable_goals_converge_and_iterations_do_not_grow_with_roughness() {
    let mut rng = SeededRng::new(2024);
    let mut generator = ideal();
    let start: StartState = origin(1.0);
    let levels = [0.02, 0.1, 0.2];
    let trials = 5;
    let mut mean_iterations = Vec::new();
    let mut mean_miss = Vec::new();
    for &roughness in &levels {
        let (mut iterations, mut miss) = (0.0, 0.0);
        for trial in 0..trials {
            let ground = rough_terrain(&mut rng, roughness).unwrap();
            // random controls → their terminal state on this terrain is a reachable goal
            let t_f = rng.uniform(3.0, 8.0);
            let s = 0.4;
            let abc = [
                rng.uniform(-s, s) / t_f,
                rng.uniform(-s, s) / (t_f * t_f),
                rng.uniform(-s, s) / t_f.powi(3),
            ];
            let controls = PolynomialControls::cubic_to_speed(1.0, 0.0, 1.0, abc, t_f).unwrap();
            let end = generator
                .simulator()
                .simulate_terminal(&ground, &start, &controls, None)
                .unwrap();
            let goal = Goal {
                x: end.x,
                y: end.y,
                yaw: end.yaw,
                v: 1.0,
                omega: end.omega,
            };
            let solution = generator
                .generate(&ground, &start, &goal)
                .unwrap_or_else(|e| panic!("roughness {roughness}, trial {trial}: {e}"));
            assert!(solution.error().distance() <= 1.5e-3);
            iterations += solution.stage.iterations as f64 / trials as f64;
            miss += solution.flat_miss.as_ref().unwrap().distance_m / trials as f64;
        }
        mean_iterations.push(iterations);
        mean_miss.push(miss);
    }
    eprintln!("iterations by level {mean_iterations:?}, 2D miss {mean_miss:?}");
    // the 2D error grows with roughness …
    assert!(
        mean_miss[2] > 2.0 * mean_miss[0],
        "2D miss by level {mean_miss:?}"
    );
    // … while the iteration count stays flat
    assert!(
        mean_iterations[2] <= mean_iterations[0] + 2.0,
        "iterations by level {mean_iterations:?} (2D miss {mean_miss:?})"
    );
    assert!(
        mean_iterations.iter().all(|&i| i <= 6.0),
        "{mean_iterations:?}"
    );
}

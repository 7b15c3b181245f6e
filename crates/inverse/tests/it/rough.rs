//! §6.2: random smooth terrains of increasing roughness, random *reachable* goals.

use roughtraj_forward::{PolynomialControls, StartState};
use roughtraj_inverse::Goal;
use roughtraj_terrain::{Bump, Sum, Terrain, Wave};

use crate::common::{ideal, origin};

/// SplitMix64: a tiny deterministic generator, so the test needs no RNG crate.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Roughness family: three waves (wavelengths 3–12 m) and two Gaussian bumps (σ 0.8–2 m), all
/// with amplitudes proportional to `roughness` (m).
fn terrain(rng: &mut Rng, roughness: f64) -> Sum {
    let mut terms: Vec<Box<dyn Terrain>> = Vec::new();
    for _ in 0..3 {
        let k = std::f64::consts::TAU / rng.uniform(3.0, 12.0);
        let dir = rng.uniform(0.0, std::f64::consts::PI);
        terms.push(Box::new(
            Wave::new(
                roughness * rng.uniform(0.5, 1.0),
                k * dir.cos(),
                k * dir.sin(),
                rng.uniform(0.0, 6.3),
                rng.uniform(0.0, 6.3),
            )
            .unwrap(),
        ));
    }
    for _ in 0..2 {
        terms.push(Box::new(
            Bump::new(
                roughness * rng.uniform(-1.5, 1.5),
                rng.uniform(1.0, 7.0),
                rng.uniform(-3.0, 3.0),
                rng.uniform(0.8, 2.0),
            )
            .unwrap(),
        ));
    }
    Sum::new(terms)
}

#[test]
fn reachable_goals_converge_and_iterations_do_not_grow_with_roughness() {
    let mut rng = Rng(2024);
    let mut generator = ideal();
    let start: StartState = origin(1.0);
    let levels = [0.02, 0.1, 0.2];
    let trials = 5;
    let mut mean_iterations = Vec::new();
    let mut mean_miss = Vec::new();
    for &roughness in &levels {
        let (mut iterations, mut miss) = (0.0, 0.0);
        for trial in 0..trials {
            let ground = terrain(&mut rng, roughness);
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

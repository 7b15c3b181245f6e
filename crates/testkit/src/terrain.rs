//! Random and fixed smooth terrains for tests and benchmarks.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use roughtraj_terrain::{Analytic, Bump, ParameterError, Sum, Wave};

use crate::SeededRng;

/// A terrain of the roughness family of the §6.2 sweep, with roughness `rho_m` (m):
///
/// h(x, y) = Σ_{i=1..3} A_i sin(k_i cos α_i · x + φ_i) cos(k_i sin α_i · y + χ_i)
///         + Σ_{j=1..2} B_j exp(−((x − x_j)² + (y − y_j)²)/(2σ_j²))
///
/// with A_i ~ ρ·U(0.5, 1), wavelength 2π/k_i ~ U(3, 12) m, direction α_i ~ U(0, π), phases
/// φ_i, χ_i ~ U(0, 2π); B_j ~ ρ·U(−1.5, 1.5), x_j ~ U(0, 9) m, y_j ~ U(−4, 4) m,
/// σ_j ~ U(0.8, 2) m. The draws are taken in that order (per wave: A, wavelength, α, φ, χ;
/// per bump: B, x, y, σ), 23 in all, so a seed always gives the same terrain.
///
/// # Errors
/// [`ParameterError`] only for a non-finite `rho_m` (the amplitudes are then not finite).
pub fn rough_terrain(rng: &mut SeededRng, rho_m: f64) -> Result<Sum<Analytic>, ParameterError> {
    let mut terms: Vec<Analytic> = Vec::with_capacity(5);
    for _ in 0..3 {
        let amplitude = rho_m * rng.uniform(0.5, 1.0);
        let k = TAU / rng.uniform(3.0, 12.0);
        let dir = rng.uniform(0.0, PI);
        let (px, py) = (rng.uniform(0.0, TAU), rng.uniform(0.0, TAU));
        terms.push(Wave::new(amplitude, k * dir.cos(), k * dir.sin(), px, py)?.into());
    }
    for _ in 0..2 {
        let amplitude = rho_m * rng.uniform(-1.5, 1.5);
        let (cx, cy, sigma) = (
            rng.uniform(0.0, 9.0),
            rng.uniform(-4.0, 4.0),
            rng.uniform(0.8, 2.0),
        );
        terms.push(Bump::new(amplitude, cx, cy, sigma)?.into());
    }
    Ok(Sum::new(terms))
}

/// The smooth terrain of the suspension oracles and benchmarks:
/// 0.08·sin(1.3x + 0.5)·cos(0.9y − 0.2) + 0.04·sin(π/2)·cos(2.7y + 1.1) (m), curvature far
/// below one over Rocky 7's wheel radius.
///
/// # Errors
/// None in practice (the parameters are finite); typed so callers need not panic.
pub fn oracle_waves() -> Result<Sum<Wave>, ParameterError> {
    Ok(Sum::new(vec![
        Wave::new(0.08, 1.3, 0.9, 0.5, -0.2)?,
        Wave::new(0.04, 0.0, 2.7, FRAC_PI_2, 1.1)?,
    ]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use roughtraj_terrain::Terrain;

    #[test]
    fn rough_terrain_heights_stay_within_the_family_bound_and_scale_with_roughness() {
        for seed in 0..20 {
            let t1 = rough_terrain(&mut SeededRng::new(seed), 0.1).unwrap();
            let t2 = rough_terrain(&mut SeededRng::new(seed), 0.2).unwrap();
            for (x, y) in [(0.0, 0.0), (3.0, -2.0), (7.5, 3.5), (-4.0, 9.0)] {
                let (h1, h2) = (t1.sample(x, y).unwrap(), t2.sample(x, y).unwrap());
                // |h| ≤ ρ·(3·1 + 2·1.5); the same draws at twice ρ give twice the height.
                assert!(h1.height.abs() <= 0.1 * 6.0);
                assert!(
                    (h2.height - 2.0 * h1.height).abs() <= 1e-12,
                    "{h1:?} {h2:?}"
                );
                assert!((h2.dz_dx - 2.0 * h1.dz_dx).abs() <= 1e-12);
            }
        }
    }

    #[test]
    fn rough_terrain_draws_the_terrains_of_the_results() {
        // Height, gradient at (2.5, −1.25) m and the next draw, from the sweep's generator
        // (benches/src/sweep.rs, as docs/results.md was made) before it moved here: the same
        // streams give the same terrains and leave the generator in the same state.
        let cases = [
            (
                (2026, 0, 0, 0.02),
                [
                    -0.0039273447901706235,
                    -0.01594136820061109,
                    0.00563567051561598,
                ],
                3794370531623285806,
            ),
            (
                (2026, 3, 17, 0.2),
                [
                    0.03996610296751933,
                    -0.04392450395705077,
                    0.0376267907375506,
                ],
                27618652388476826,
            ),
            (
                (1, 6, 999, 0.5),
                [
                    0.020256284842553332,
                    -0.19306529261039146,
                    -0.13101090074425473,
                ],
                2887106335486034383,
            ),
        ];
        for ((seed, level, trial, rho), [h, dx, dy], next) in cases {
            let mut rng = SeededRng::stream(seed, (level << 32) | trial);
            let s = rough_terrain(&mut rng, rho)
                .unwrap()
                .sample(2.5, -1.25)
                .unwrap();
            assert_eq!(
                [s.height, s.dz_dx, s.dz_dy],
                [h, dx, dy],
                "stream ({seed}, {level}, {trial})"
            );
            assert_eq!(rng.next_u64(), next);
        }
    }

    #[test]
    fn rough_terrain_is_a_function_of_the_seed() {
        let a = rough_terrain(&mut SeededRng::new(3), 0.1).unwrap();
        let b = rough_terrain(&mut SeededRng::new(3), 0.1).unwrap();
        let c = rough_terrain(&mut SeededRng::new(4), 0.1).unwrap();
        let h = |t: &Sum<Analytic>| t.sample(1.7, -0.4).unwrap().height;
        assert_eq!(h(&a), h(&b));
        assert_ne!(h(&a), h(&c));
    }

    #[test]
    fn rough_terrain_rejects_a_non_finite_roughness() {
        assert!(rough_terrain(&mut SeededRng::new(1), f64::NAN).is_err());
    }

    #[test]
    fn oracle_waves_matches_its_closed_form() {
        let t = oracle_waves().unwrap();
        for (x, y) in [(0.0, 0.0), (1.2, -0.7), (-3.0, 2.5)] {
            let want = 0.08 * (1.3 * x + 0.5_f64).sin() * (0.9 * y - 0.2_f64).cos()
                + 0.04 * FRAC_PI_2.sin() * (2.7 * y + 1.1_f64).cos();
            assert!((t.sample(x, y).unwrap().height - want).abs() <= 1e-15);
        }
    }
}

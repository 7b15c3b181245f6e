//! The planar (flat, ideal-actuator) solver on the standard target grid: start at the origin at
//! 1 m/s, goals x ∈ {5, 10, …, 30} m × y ∈ {−10, −5, 0, 5, 10} m × yaw ∈ {−60°, −30°, 0°, 30°,
//! 60°}, v_f = 1 m/s, ω_f = 0; `Generator::solve_flat` from the closed-form guess.
//!
//! [`profile`] solves the grid on one thread with either flat model ([`FlatModel`]) and reports
//! the median time per solve (`experiment profile-planar [closed-form|simulated] [REPEATS]`, also
//! the command to run under callgrind).

use std::time::Instant;

use roughtraj_actuator::Actuation;
use roughtraj_forward::SimOptions;
use roughtraj_inverse::{FlatModel, Generator, GeneratorOptions, Goal, InverseError};
use roughtraj_suspension::RockerBogie;

use crate::setup::{origin, rocky7_settler};
use crate::stats::Quantiles;

/// The 150 goals of the standard grid, x-major.
pub fn grid() -> Vec<Goal> {
    let mut goals = Vec::with_capacity(150);
    for x in [5.0, 10.0, 15.0, 20.0, 25.0, 30.0] {
        for y in [-10.0, -5.0, 0.0, 5.0, 10.0] {
            for yaw_deg in [-60.0_f64, -30.0, 0.0, 30.0, 60.0] {
                goals.push(Goal {
                    x,
                    y,
                    yaw: yaw_deg.to_radians(),
                    v: 1.0,
                    omega: 0.0,
                });
            }
        }
    }
    goals
}

/// One planar solve.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PlanarTrial {
    /// Goal x, m.
    pub goal_x_m: f64,
    /// Goal y, m.
    pub goal_y_m: f64,
    /// Goal yaw, degrees.
    pub goal_yaw_deg: f64,
    /// Whether it converged.
    pub converged: bool,
    /// Termination, or the error.
    pub reason: String,
    /// Newton iterations.
    pub iterations: usize,
    /// Forward simulations.
    pub simulations: usize,
    /// Final position error, m.
    pub error_m: f64,
    /// Final |yaw error|, rad.
    pub yaw_error_rad: f64,
    /// Duration t_f of the solution, s.
    pub t_f_s: f64,
    /// Wall time of `solve_flat`, measured in the worker, s.
    pub time_s: f64,
}

/// A not-converged record for `goal` (no solve ran; `reason` to fill).
pub fn failed(goal: &Goal) -> PlanarTrial {
    PlanarTrial {
        goal_x_m: goal.x,
        goal_y_m: goal.y,
        goal_yaw_deg: goal.yaw.to_degrees().round(),
        converged: false,
        reason: String::new(),
        iterations: 0,
        simulations: 0,
        error_m: f64::NAN,
        yaw_error_rad: f64::NAN,
        t_f_s: f64::NAN,
        time_s: f64::NAN,
    }
}

/// Solves one grid goal.
pub fn solve(generator: &mut Generator<RockerBogie, Actuation>, goal: &Goal) -> PlanarTrial {
    let t0 = Instant::now();
    let r = generator.solve_flat(&origin(1.0), goal);
    let time_s = t0.elapsed().as_secs_f64();
    let mut out = PlanarTrial {
        time_s,
        ..failed(goal)
    };
    match r {
        Ok(stage) => {
            out.converged = stage.converged();
            out.reason = format!("{:?}", stage.termination);
            out.iterations = stage.iterations;
            out.simulations = stage.simulations;
            out.error_m = stage.error.distance();
            out.yaw_error_rad = stage.error.yaw.abs();
            out.t_f_s = roughtraj_forward::Controls::duration(&stage.controls);
        }
        Err(e) => out.reason = e.to_string(),
    }
    out
}

/// A planar-only Rocky 7 generator ([`GeneratorOptions::fast_flat`]) whose flat solve runs on
/// `model` (the flat simulator then integrates by RK4 with 20 cm steps).
pub fn generator(model: FlatModel) -> Result<Generator<RockerBogie, Actuation>, InverseError> {
    Generator::new(
        rocky7_settler(),
        Actuation::rocky7_ideal(),
        SimOptions::default(),
        {
            let mut o = GeneratorOptions::fast_flat();
            o.flat.model = model;
            o
        },
    )
}

/// The grid solved `repeats` times on one thread.
#[derive(Debug, Clone)]
pub struct PlanarProfile {
    /// Solves run (150 × repeats).
    pub solves: usize,
    /// Of those, converged.
    pub converged: usize,
    /// Wall time per solve, s.
    pub time_s: Option<Quantiles>,
    /// Newton iterations per converged solve.
    pub iterations: Option<Quantiles>,
    /// Model evaluations per converged solve.
    pub simulations: Option<Quantiles>,
}

/// Solves the grid `repeats` times (at least once) with the flat solve on `model`.
pub fn profile(model: FlatModel, repeats: usize) -> Result<PlanarProfile, InverseError> {
    let mut generator = generator(model)?;
    let goals = grid();
    let mut trials = Vec::with_capacity(goals.len() * repeats.max(1));
    for _ in 0..repeats.max(1) {
        trials.extend(goals.iter().map(|g| solve(&mut generator, g)));
    }
    let converged: Vec<&PlanarTrial> = trials.iter().filter(|t| t.converged).collect();
    Ok(PlanarProfile {
        solves: trials.len(),
        converged: converged.len(),
        time_s: Quantiles::of(trials.iter().map(|t| t.time_s)),
        iterations: Quantiles::of(converged.iter().map(|t| t.iterations as f64)),
        simulations: Quantiles::of(converged.iter().map(|t| t.simulations as f64)),
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_grid_has_150_distinct_goals_with_the_standard_ranges() {
        let g = super::grid();
        assert_eq!(g.len(), 150);
        for (i, a) in g.iter().enumerate() {
            assert!((5.0..=30.0).contains(&a.x) && a.y.abs() <= 10.0);
            assert!(a.yaw.abs() <= 60f64.to_radians() + 1e-12 && a.omega == 0.0 && a.v == 1.0);
            assert!(g[i + 1..].iter().all(|b| b != a));
        }
    }

    #[test]
    fn the_closed_form_flat_model_solves_the_whole_grid() {
        let p = super::profile(roughtraj_inverse::FlatModel::ClosedForm, 1).unwrap();
        assert_eq!((p.solves, p.converged), (150, 150));
    }
}

//! The planar (flat, ideal-actuator) solver on the standard target grid: start at the origin at
//! 1 m/s, goals x ∈ {5, 10, …, 30} m × y ∈ {−10, −5, 0, 5, 10} m × yaw ∈ {−60°, −30°, 0°, 30°,
//! 60°}, v_f = 1 m/s, ω_f = 0; `Generator::solve_flat` from the closed-form guess.

use std::time::Instant;

use roughtraj_actuator::Actuation;
use roughtraj_inverse::{Generator, Goal};
use roughtraj_suspension::RockerBogie;

use crate::setup::origin;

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
}

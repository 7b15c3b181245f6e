//! §6.2: the roughness sweep. Random smooth terrains of growing roughness, random reachable
//! goals, the full generator (2D seed → 3D solve) with ideal actuators.
//!
//! # The terrain family (roughness ρ, m)
//! [`rough_terrain`] (from roughtraj-testkit, where its definition and draw order are
//! documented): three waves of wavelength 3–12 m and amplitude ρ·U(0.5, 1), and two Gaussian
//! bumps of σ 0.8–2 m and peak ρ·U(−1.5, 1.5).
//!
//! # Goals
//! From the origin heading +x at 1 m/s, random ideal-actuator controls are simulated on the
//! trial's terrain with the full model; the terminal state is the goal (x, y, yaw, ω; v_f =
//! 1 m/s), so a solution exists. Controls: t_f ~ U(2.5, 10.5) s, ω(t) = a t + b t² + c t³ with
//! a = 2κ₁/t_f², b = 3κ₂/t_f³, c = 4κ₃/t_f⁴, κ ~ U(−0.7, 0.7) rad (κ_i is term i's share of
//! the heading change). Draws whose goal is not 2–10 m away, or whose simulation fails (a
//! joint limit, a wheel that cannot touch), are redrawn, up to [`GOAL_ATTEMPTS`] times.

use std::time::Instant;

use roughtraj_actuator::Actuation;
use roughtraj_forward::{PolynomialControls, wrap_angle};
use roughtraj_inverse::{Generator, Goal, InverseError};
use roughtraj_suspension::RockerBogie;
use roughtraj_testkit::SeededRng;
pub use roughtraj_testkit::rough_terrain;

use crate::setup::origin;
use crate::stats::Quantiles;

/// Goal draws allowed per trial before it is recorded as `no_goal`.
pub const GOAL_ATTEMPTS: usize = 50;

/// Random ideal-actuator controls of the goal family (see the module docs), from 1 m/s to
/// 1 m/s.
pub fn random_controls(rng: &mut SeededRng) -> Option<PolynomialControls> {
    let t_f = rng.uniform(2.5, 10.5);
    let k: [f64; 3] = [
        rng.uniform(-0.7, 0.7),
        rng.uniform(-0.7, 0.7),
        rng.uniform(-0.7, 0.7),
    ];
    let abc = [
        2.0 * k[0] / t_f.powi(2),
        3.0 * k[1] / t_f.powi(3),
        4.0 * k[2] / t_f.powi(4),
    ];
    PolynomialControls::cubic_to_speed(1.0, 0.0, 1.0, abc, t_f).ok()
}

/// One trial of the sweep. Every trial is recorded, failed ones with their reason.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SweepTrial {
    /// Roughness level index.
    pub level: usize,
    /// Roughness ρ, m.
    pub roughness_m: f64,
    /// Trial index within the level.
    pub trial: usize,
    /// `converged`, `not_converged`, `error` or `no_goal`.
    pub outcome: &'static str,
    /// Why it failed (empty when converged).
    pub reason: String,
    /// Goal draws used (1 = the first draw was usable).
    pub goal_attempts: usize,
    /// Goal x, m (start frame).
    pub goal_x_m: f64,
    /// Goal y, m.
    pub goal_y_m: f64,
    /// Goal yaw, rad.
    pub goal_yaw_rad: f64,
    /// Goal ω, rad/s.
    pub goal_omega_rad_s: f64,
    /// Straight-line goal distance, m.
    pub goal_distance_m: f64,
    /// Flat (2D) solve iterations.
    pub flat_iterations: usize,
    /// 3D Newton iterations.
    pub iterations: usize,
    /// Forward simulations of the 3D solve.
    pub simulations: usize,
    /// The 2D solution's terminal miss on the real terrain, m (NaN if not available).
    pub miss_2d_m: f64,
    /// The same as a percentage of its arc length.
    pub miss_2d_percent: f64,
    /// Final position error, m.
    pub final_error_m: f64,
    /// Final |yaw error|, rad.
    pub final_yaw_error_rad: f64,
    /// Wall time of `generate`, measured in the worker, s.
    pub time_s: f64,
}

impl SweepTrial {
    fn empty(level: usize, roughness_m: f64, trial: usize) -> Self {
        Self {
            level,
            roughness_m,
            trial,
            outcome: "no_goal",
            reason: String::new(),
            goal_attempts: 0,
            goal_x_m: f64::NAN,
            goal_y_m: f64::NAN,
            goal_yaw_rad: f64::NAN,
            goal_omega_rad_s: f64::NAN,
            goal_distance_m: f64::NAN,
            flat_iterations: 0,
            iterations: 0,
            simulations: 0,
            miss_2d_m: f64::NAN,
            miss_2d_percent: f64::NAN,
            final_error_m: f64::NAN,
            final_yaw_error_rad: f64::NAN,
            time_s: f64::NAN,
        }
    }
}

/// A trial that could not start because the generator could not be built (`reason` to fill).
pub fn trial_setup_error(level: usize, roughness_m: f64, trial: usize) -> SweepTrial {
    SweepTrial {
        outcome: "error",
        ..SweepTrial::empty(level, roughness_m, trial)
    }
}

/// Runs trial `trial` of level `level` (roughness `rho_m`), its random numbers drawn from
/// stream (level, trial) of `seed`.
pub fn trial(
    generator: &mut Generator<RockerBogie, Actuation>,
    seed: u64,
    level: usize,
    rho_m: f64,
    trial: usize,
) -> SweepTrial {
    let mut out = SweepTrial::empty(level, rho_m, trial);
    let mut rng = SeededRng::stream(seed, ((level as u64) << 32) | trial as u64);
    let terrain = match rough_terrain(&mut rng, rho_m) {
        Ok(t) => t,
        Err(e) => {
            out.outcome = "error";
            out.reason = format!("terrain: {e}");
            return out;
        }
    };
    let start = origin(1.0);
    let mut goal = None;
    let mut last_reason = String::from("no usable goal drawn");
    for attempt in 1..=GOAL_ATTEMPTS {
        out.goal_attempts = attempt;
        let Some(controls) = random_controls(&mut rng) else {
            continue;
        };
        match generator
            .simulator()
            .simulate_terminal(&terrain, &start, &controls, None)
        {
            Ok(end) => {
                let g = Goal {
                    x: end.x,
                    y: end.y,
                    yaw: wrap_angle(end.yaw),
                    v: 1.0,
                    omega: end.omega,
                };
                if (2.0..=10.0).contains(&g.distance()) {
                    goal = Some(g);
                    break;
                }
                last_reason = format!("goal {:.2} m away (outside 2–10 m)", g.distance());
            }
            Err(e) => last_reason = format!("goal simulation failed: {e}"),
        }
    }
    let Some(goal) = goal else {
        out.reason = format!("{GOAL_ATTEMPTS} goal draws failed; last: {last_reason}");
        return out;
    };
    out.goal_x_m = goal.x;
    out.goal_y_m = goal.y;
    out.goal_yaw_rad = goal.yaw;
    out.goal_omega_rad_s = goal.omega;
    out.goal_distance_m = goal.distance();
    let t0 = Instant::now();
    let result = generator.generate(&terrain, &start, &goal);
    out.time_s = t0.elapsed().as_secs_f64();
    let solution = match result {
        Ok(s) => {
            out.outcome = "converged";
            s
        }
        Err(InverseError::NotConverged {
            stage,
            termination,
            best,
            ..
        }) => {
            out.outcome = "not_converged";
            out.reason = format!("{stage} solve: {termination:?}");
            *best
        }
        Err(e) => {
            out.outcome = "error";
            out.reason = e.to_string();
            return out;
        }
    };
    out.flat_iterations = solution.flat.iterations;
    out.iterations = solution.stage.iterations;
    out.simulations = solution.stage.simulations;
    if let Some(m) = &solution.flat_miss {
        out.miss_2d_m = m.distance_m;
        out.miss_2d_percent = m.percent_of_arc;
    } else if let Some(e) = &solution.flat_miss_error
        && out.reason.is_empty()
    {
        out.reason = format!("2D miss unavailable: {e}");
    }
    out.final_error_m = solution.error().distance();
    out.final_yaw_error_rad = solution.error().yaw.abs();
    out
}

/// Statistics of one roughness level.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LevelSummary {
    /// Roughness ρ, m.
    pub roughness_m: f64,
    /// Trials run (all recorded).
    pub trials: usize,
    /// Trials with a goal (the rest could not draw one: `no_goal`).
    pub with_goal: usize,
    /// Converged 3D solves.
    pub converged: usize,
    /// converged / with_goal.
    pub convergence_rate: f64,
    /// 3D iterations of the converged trials.
    pub iterations: Option<Quantiles>,
    /// Mean 3D iterations of the converged trials.
    pub mean_iterations: f64,
    /// Mean full-model simulations of the converged trials' 3D solves (the drive of the 2D
    /// answer, which every trial runs, not included).
    pub mean_simulations: f64,
    /// 2D miss, m (trials with a goal and a 2D miss).
    pub miss_2d_m: Option<Quantiles>,
    /// 2D miss, % of arc length.
    pub miss_2d_percent: Option<Quantiles>,
    /// Solve time, ms (every attempted solve).
    pub time_ms: Option<Quantiles>,
    /// Failure reasons with their counts.
    pub failures: Vec<(String, usize)>,
}

/// Summarises the trials of one level.
pub fn summarise(roughness_m: f64, trials: &[&SweepTrial]) -> LevelSummary {
    let with_goal: Vec<&&SweepTrial> = trials.iter().filter(|t| t.outcome != "no_goal").collect();
    let conv: Vec<&&SweepTrial> = trials.iter().filter(|t| t.outcome == "converged").collect();
    let mut failures: Vec<(String, usize)> = Vec::new();
    for t in trials.iter().filter(|t| t.outcome != "converged") {
        let key = format!(
            "{}: {}",
            t.outcome,
            t.reason.split(" at step").next().unwrap_or("") // drop step, time and position
        );
        let key: String = key.chars().take(160).collect();
        match failures.iter_mut().find(|(k, _)| *k == key) {
            Some((_, n)) => *n += 1,
            None => failures.push((key, 1)),
        }
    }
    failures.sort_by_key(|f| std::cmp::Reverse(f.1));
    let n_conv = conv.len();
    LevelSummary {
        roughness_m,
        trials: trials.len(),
        with_goal: with_goal.len(),
        converged: n_conv,
        convergence_rate: if with_goal.is_empty() {
            f64::NAN
        } else {
            n_conv as f64 / with_goal.len() as f64
        },
        iterations: Quantiles::of(conv.iter().map(|t| t.iterations as f64)),
        mean_iterations: if n_conv == 0 {
            f64::NAN
        } else {
            conv.iter().map(|t| t.iterations as f64).sum::<f64>() / n_conv as f64
        },
        mean_simulations: if n_conv == 0 {
            f64::NAN
        } else {
            conv.iter().map(|t| t.simulations as f64).sum::<f64>() / n_conv as f64
        },
        miss_2d_m: Quantiles::of(with_goal.iter().map(|t| t.miss_2d_m)),
        miss_2d_percent: Quantiles::of(with_goal.iter().map(|t| t.miss_2d_percent)),
        time_ms: Quantiles::of(with_goal.iter().map(|t| 1e3 * t.time_s)),
        failures,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_controls_turn_by_the_sum_of_the_kappas() {
        // ∫ω dt = a t_f²/2 + b t_f³/3 + c t_f⁴/4 = κ₁ + κ₂ + κ₃, each |κ| ≤ 0.7 rad.
        let mut g = SeededRng::new(5);
        for _ in 0..100 {
            let c = random_controls(&mut g).unwrap();
            let p = roughtraj_forward::Controls::params(&c).to_vec();
            let t = p[3];
            assert!((2.5..10.5).contains(&t));
            let turn = p[0] * t * t / 2.0 + p[1] * t.powi(3) / 3.0 + p[2] * t.powi(4) / 4.0;
            assert!(turn.abs() <= 2.1 + 1e-9, "turn {turn}");
            // v stays 1 m/s: arc length t_f
            let v = roughtraj_forward::Controls::command(&c, 0.5 * t).v;
            assert!((v - 1.0).abs() < 1e-12);
        }
    }
}

//! The integrator study (`experiment integrators`): how far each forward-model discretisation's
//! terminal posture lies from the continuous-time model's, for the same controls.
//!
//! The *integration error* of a candidate (integrator, step rule) is the distance between its
//! terminal posture and the reference's — RK4 with 1 mm steps, checked against 2 mm steps
//! (their difference is reported, so the reference's own error is known). It is measured on
//! the §6.1 crater for the four actuator variants (controls: the crater plan), on the three
//! example scenarios, and on random trials of the §6.2 sweep (the goal-drawing controls on the
//! trial's terrain). Cost is the mean wall time of one terminal-only simulation.

use std::time::Instant;

use rayon::prelude::*;
use roughtraj_actuator::{Actuation, ActuationModel};
use roughtraj_forward::{
    Integrator, PolynomialControls, SimOptions, Simulator, StartState, wrap_angle,
};
use roughtraj_suspension::Suspension;
use roughtraj_terrain::Terrain;

use crate::setup::{ActuatorVariant, ExperimentError, crater, origin, rocky7_settler};
use roughtraj_testkit::SeededRng;

/// One forward-model discretisation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Candidate {
    /// The integrator.
    pub integrator: Integrator,
    /// Longest distance step, m.
    pub max_ds_m: f64,
    /// Longest time step, s.
    pub max_dt_s: f64,
    /// The full default step rule (terrain and actuator fractions on) rather than fixed steps.
    pub default_rule: bool,
    /// RK4's third stage predicted from the second (the default) rather than settled
    /// ([`SimOptions::predict_third_stage`]).
    pub predict_third_stage: bool,
}

/// The default forward model, with its whole step rule.
pub fn default_candidate() -> Candidate {
    let d = SimOptions::default();
    Candidate {
        integrator: d.integrator,
        max_ds_m: d.max_ds_m,
        max_dt_s: d.max_dt_s,
        default_rule: true,
        predict_third_stage: d.predict_third_stage,
    }
}

impl Candidate {
    /// The simulation options of this candidate: fixed steps (the terrain and actuator
    /// fractions switched off), or the default rule.
    pub fn options(&self) -> SimOptions {
        if self.default_rule {
            return SimOptions {
                predict_third_stage: self.predict_third_stage,
                ..SimOptions::default()
            };
        }
        SimOptions {
            integrator: self.integrator,
            max_ds_m: self.max_ds_m,
            max_dt_s: self.max_dt_s,
            terrain_step_fraction: 1e12,
            actuator_step_fraction: 1e12,
            predict_third_stage: self.predict_third_stage,
            ..SimOptions::default()
        }
    }

    /// A label such as `rk4 5 cm / 100 ms`.
    pub fn label(&self) -> String {
        let settled = if self.integrator == Integrator::Rk4 && !self.predict_third_stage {
            ", every stage settled"
        } else {
            ""
        };
        if self.default_rule {
            return format!("**default** (rk4 ≤ 20 cm, ≤ ½ cell, cubic-hold lags{settled})");
        }
        let name = match self.integrator {
            Integrator::Euler => "euler",
            Integrator::Midpoint => "midpoint",
            Integrator::Rk4 => "rk4",
        };
        format!(
            "{name} {:.1} cm / {:.0} ms{settled}",
            100.0 * self.max_ds_m,
            1e3 * self.max_dt_s
        )
    }
}

/// The candidates of the study.
pub fn candidates() -> Vec<Candidate> {
    let c = |integrator, max_ds_m, max_dt_s| Candidate {
        integrator,
        max_ds_m,
        max_dt_s,
        default_rule: false,
        predict_third_stage: true,
    };
    vec![
        default_candidate(),
        Candidate {
            predict_third_stage: false,
            ..default_candidate()
        },
        c(Integrator::Euler, 0.025, 0.05),
        c(Integrator::Euler, 0.01, 0.02),
        c(Integrator::Euler, 0.005, 0.01),
        c(Integrator::Midpoint, 0.1, 0.2),
        c(Integrator::Midpoint, 0.05, 0.1),
        c(Integrator::Midpoint, 0.025, 0.05),
        c(Integrator::Rk4, 0.2, 0.4),
        c(Integrator::Rk4, 0.1, 0.2),
        c(Integrator::Rk4, 0.05, 0.1),
        c(Integrator::Rk4, 0.025, 0.05),
    ]
}

/// The reference: RK4 with 1 mm / 1 ms steps, every stage settled.
pub const REFERENCE: Candidate = Candidate {
    integrator: Integrator::Rk4,
    max_ds_m: 0.001,
    max_dt_s: 0.001,
    default_rule: false,
    predict_third_stage: false,
};

/// The reference's own check: RK4 with 2 mm / 2 ms steps, every stage settled.
pub const REFERENCE_CHECK: Candidate = Candidate {
    integrator: Integrator::Rk4,
    max_ds_m: 0.002,
    max_dt_s: 0.002,
    default_rule: false,
    predict_third_stage: false,
};

/// One case's measurement for one candidate.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Measurement {
    /// The candidate's label.
    pub candidate: String,
    /// Terminal position distance from the reference, m.
    pub position_m: f64,
    /// Terminal yaw difference from the reference (wrapped, absolute), rad.
    pub yaw_rad: f64,
    /// Steps taken.
    pub steps: usize,
    /// Mean wall time of one terminal-only simulation, s.
    pub time_s: f64,
}

/// One case: terrain, vehicle, controls; every candidate measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct CaseResult {
    /// Which case.
    pub name: String,
    /// The reference minus its 2 mm check: position, m.
    pub reference_check_m: f64,
    /// Per candidate, in [`candidates`] order; None where that simulation failed.
    pub measurements: Vec<Option<Measurement>>,
}

fn terminal<S: Suspension, A: ActuationModel, T: Terrain + ?Sized>(
    sim: &mut Simulator<S, A>,
    terrain: &T,
    start: &StartState,
    controls: &PolynomialControls,
    candidate: Candidate,
) -> Option<(roughtraj_forward::VehicleState, usize)> {
    sim.set_options(candidate.options()).ok()?;
    let steps = sim.step_count(terrain, controls).ok()?;
    let s = sim.simulate_terminal(terrain, start, controls, None).ok()?;
    Some((s, steps))
}

/// Measures every candidate on one case.
pub fn measure<S: Suspension, A: ActuationModel, T: Terrain + ?Sized>(
    name: &str,
    sim: &mut Simulator<S, A>,
    terrain: &T,
    start: &StartState,
    controls: &PolynomialControls,
    repeats: usize,
) -> Option<CaseResult> {
    let (reference, _) = terminal(sim, terrain, start, controls, REFERENCE)?;
    let (check, _) = terminal(sim, terrain, start, controls, REFERENCE_CHECK)?;
    let reference_check_m = (check.x - reference.x).hypot(check.y - reference.y);
    let measurements = candidates()
        .into_iter()
        .map(|c| {
            let (s, steps) = terminal(sim, terrain, start, controls, c)?;
            let started = Instant::now();
            for _ in 0..repeats {
                std::hint::black_box(sim.simulate_terminal(terrain, start, controls, None).ok()?);
            }
            let time_s = started.elapsed().as_secs_f64() / repeats.max(1) as f64;
            Some(Measurement {
                candidate: c.label(),
                position_m: (s.x - reference.x).hypot(s.y - reference.y),
                yaw_rad: wrap_angle(s.yaw - reference.yaw).abs(),
                steps,
                time_s,
            })
        })
        .collect();
    Some(CaseResult {
        name: name.to_string(),
        reference_check_m,
        measurements,
    })
}

/// The whole study's results.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Study {
    /// Candidate labels, in column order.
    pub candidates: Vec<String>,
    /// The crater (four actuator variants) and the examples.
    pub cases: Vec<CaseResult>,
    /// The sweep trials.
    pub sweep: Vec<CaseResult>,
}

fn crater_cases(repeats: usize) -> Result<Vec<CaseResult>, ExperimentError> {
    let terrain = crater()?;
    let goal = crate::setup::crater_goal()?;
    let mut out = Vec::new();
    for variant in ActuatorVariant::ALL {
        let mut generator = crate::setup::rocky7_generator(variant.actuation()?)?;
        let start = origin(1.0);
        let controls = match generator.generate(&terrain, &start, &goal) {
            Ok(s) => s.stage.controls,
            Err(roughtraj_inverse::InverseError::NotConverged { best, .. }) => best.stage.controls,
            Err(e) => return Err(e.into()),
        };
        let mut sim = Simulator::new(
            rocky7_settler(),
            variant.actuation()?,
            SimOptions::default(),
        )?;
        if let Some(r) = measure(
            &format!("crater, {}", variant.label()),
            &mut sim,
            &terrain,
            &start,
            &controls,
            repeats,
        ) {
            out.push(r);
        }
    }
    Ok(out)
}

fn example_cases(repeats: usize) -> Vec<CaseResult> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples");
    let mut out = Vec::new();
    for file in ["crater.toml", "rolling-hills.toml", "grid.toml"] {
        let path = dir.join(file);
        let Ok(scenario) = roughtraj::Scenario::from_path(&path) else {
            continue;
        };
        let Ok(mut planner) = scenario.planner(&dir) else {
            continue;
        };
        let controls = match planner.plan_scenario(&scenario) {
            Ok(s) => s.stage.controls,
            Err(roughtraj::PlanError::Inverse(roughtraj_inverse::InverseError::NotConverged {
                best,
                ..
            })) => best.stage.controls,
            Err(_) => continue,
        };
        let terrain = planner.terrain().clone();
        let start = scenario.start.state();
        let sim = planner.generator().simulator();
        if let Some(r) = measure(
            &format!("examples/{file}"),
            sim,
            terrain.as_ref(),
            &start,
            &controls,
            repeats,
        ) {
            out.push(r);
        }
    }
    out
}

fn sweep_cases(trials: usize, seed: u64, levels: &[f64]) -> Vec<CaseResult> {
    let jobs: Vec<(usize, f64, usize)> = levels
        .iter()
        .enumerate()
        .flat_map(|(l, &rho)| (0..trials).map(move |i| (l, rho, i)))
        .collect();
    jobs.par_iter()
        .filter_map(|&(l, rho, i)| {
            let mut rng = SeededRng::stream(seed, (l * 1_000_000 + i) as u64);
            let terrain = crate::sweep::rough_terrain(&mut rng, rho).ok()?;
            let mut sim = Simulator::new(
                rocky7_settler(),
                Actuation::rocky7_ideal(),
                SimOptions::default(),
            )
            .ok()?;
            let start = origin(1.0);
            for _ in 0..crate::sweep::GOAL_ATTEMPTS {
                let Some(controls) = crate::sweep::random_controls(&mut rng) else {
                    continue;
                };
                if let Some(r) = measure(
                    &format!("sweep rho {rho:.2} #{i}"),
                    &mut sim,
                    &terrain,
                    &start,
                    &controls,
                    0,
                ) {
                    return Some(r);
                }
            }
            None
        })
        .collect()
}

/// Runs the study: the crater and examples (timed over `repeats` simulations) and `trials`
/// sweep trials per roughness level.
pub fn run(
    repeats: usize,
    trials: usize,
    seed: u64,
    levels: &[f64],
) -> Result<Study, ExperimentError> {
    let mut cases = crater_cases(repeats)?;
    cases.extend(example_cases(repeats));
    let sweep = sweep_cases(trials, seed, levels);
    Ok(Study {
        candidates: candidates().iter().map(Candidate::label).collect(),
        cases,
        sweep,
    })
}

/// The study as Markdown tables: per case, position error (mm) per candidate and time; and for
/// the sweep, the share of trials under ¼ of the default tolerances (0.25 mm, 2.5 mrad) and the
/// 95th-percentile errors.
pub fn markdown(study: &Study) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| case | ref. check | {} |",
        study.candidates.join(" | ")
    );
    let _ = writeln!(
        s,
        "|---|---|{}",
        study.candidates.iter().map(|_| "---|").collect::<String>()
    );
    for c in &study.cases {
        let cells: Vec<String> = c
            .measurements
            .iter()
            .map(|m| {
                m.as_ref().map_or("failed".into(), |m| {
                    format!(
                        "{:.3} mm, {:.2} mrad, {:.2} ms",
                        1e3 * m.position_m,
                        1e3 * m.yaw_rad,
                        1e3 * m.time_s
                    )
                })
            })
            .collect();
        let _ = writeln!(
            s,
            "| {} | {:.1e} m | {} |",
            c.name,
            c.reference_check_m,
            cells.join(" | ")
        );
    }
    let n = study.sweep.len();
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "Sweep: {n} trials. Per candidate: share with position error < 0.25 mm and yaw error < 2.5 mrad; 95th percentile of the position error."
    );
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "| candidate | share within ¼ tol | p95 position | p95 yaw | max position |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for (j, label) in study.candidates.iter().enumerate() {
        let mut pos: Vec<f64> = Vec::new();
        let mut yaw: Vec<f64> = Vec::new();
        let mut ok = 0usize;
        for c in &study.sweep {
            if let Some(Some(m)) = c.measurements.get(j) {
                pos.push(m.position_m);
                yaw.push(m.yaw_rad);
                if m.position_m < 0.25e-3 && m.yaw_rad < 2.5e-3 {
                    ok += 1;
                }
            }
        }
        pos.sort_by(f64::total_cmp);
        yaw.sort_by(f64::total_cmp);
        let q = |v: &[f64], p: f64| crate::stats::quantile_sorted(v, p);
        let _ = writeln!(
            s,
            "| {label} | {:.1}% | {:.3} mm | {:.2} mrad | {:.3} mm |",
            100.0 * ok as f64 / n.max(1) as f64,
            1e3 * q(&pos, 0.95),
            1e3 * q(&yaw, 0.95),
            1e3 * pos.last().copied().unwrap_or(f64::NAN)
        );
    }
    s
}

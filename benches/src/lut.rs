//! Lookup tables for initial guesses (`cargo xtask experiment lut`): on a polar goal set wider
//! than the 150-goal planar grid — goals all around the vehicle, behind and beside it, every
//! relative heading including U-turns — the flat solve's convergence rate, iterations and time
//! from the closed-form guess and from a lookup table's seed ([`roughtraj_lattice::lut`]), for
//! both flat models. Writes its section of `docs/results.md` (between the `lut` markers; the
//! other sections are untouched).

use std::path::Path;
use std::time::Instant;

use roughtraj_forward::StartState;
use roughtraj_inverse::{FlatModel, Generator, Goal, InverseError, StageSummary};
use roughtraj_lattice::lut::Lut;
use roughtraj_lattice::{LatticeProblem, LatticeSpec, NoProgress};

use crate::setup::{ExperimentError, origin};
use crate::stats::Quantiles;

/// The table's spec: Rocky 7 (ideal actuators) at 1 m/s; x, y ∈ [−7, 7] m every 0.5 m, yaw
/// every 15°.
pub const TABLE_SPEC: &str = r#"
[grid]
resolution_m = 0.25
[headings]
kind = "uniform"
count = 8
[ends]
kind = "band"
min_radius_m = 0.9
max_radius_m = 1.3
max_heading_change_rad = 0.8
[motion]
start_speed_m_s = 1.0
[lut]
x_m = { min = -7.0, max = 7.0, count = 29 }
y_m = { min = -7.0, max = 7.0, count = 29 }
yaw_rad = { min = -3.141592653589793, max = 3.141592653589793, count = 25 }
symmetry_checks = 200
"#;

/// The goal set: radii 1.3, 2.1, …, 5.3 m (6), bearings 10° + k·30° (12), relative headings
/// 5° + k·30° (12) — 864 goals off the table's nodes, v_f = 1 m/s, ω_f = 0.
pub fn goals() -> Vec<Goal> {
    let mut out = Vec::with_capacity(864);
    for i in 0..6 {
        let r = 1.3 + 0.8 * i as f64;
        for b in 0..12 {
            let bearing = (10.0 + 30.0 * b as f64 - 180.0_f64).to_radians();
            for h in 0..12 {
                let yaw = (5.0 + 30.0 * h as f64 - 180.0_f64).to_radians();
                out.push(Goal {
                    x: r * bearing.cos(),
                    y: r * bearing.sin(),
                    yaw,
                    v: 1.0,
                    omega: 0.0,
                });
            }
        }
    }
    out
}

/// How a solve is started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Policy {
    /// The closed-form guess (no table).
    ClosedForm,
    /// The table's seed.
    Table,
    /// The table's seed; the closed-form guess when that fails.
    TableThenClosedForm,
    /// The closed-form guess; the table's seed when that fails.
    ClosedFormThenTable,
}

impl Policy {
    /// Every policy.
    pub const ALL: [Policy; 4] = [
        Policy::ClosedForm,
        Policy::Table,
        Policy::TableThenClosedForm,
        Policy::ClosedFormThenTable,
    ];

    /// The table's label.
    pub fn label(self) -> &'static str {
        match self {
            Policy::ClosedForm => "closed-form guess (no table)",
            Policy::Table => "table seed",
            Policy::TableThenClosedForm => "table seed, then closed form if it fails",
            Policy::ClosedFormThenTable => "closed form, then table seed if it fails",
        }
    }
}

/// One policy's results over the goal set.
#[derive(Debug, Clone)]
pub struct PolicyResult {
    /// The policy.
    pub policy: Policy,
    /// Goals.
    pub goals: usize,
    /// Converged goals.
    pub converged: usize,
    /// Newton iterations per converged goal (all attempts).
    pub iterations: Option<Quantiles>,
    /// Mean iterations per converged goal.
    pub mean_iterations: f64,
    /// Wall time per goal (seed lookup and every attempt), µs.
    pub time_us: Option<Quantiles>,
}

/// One flat model's study.
#[derive(Debug, Clone)]
pub struct ModelStudy {
    /// The flat model.
    pub model: FlatModel,
    /// Table nodes, converged nodes, solves run to build it.
    pub table: (usize, usize, usize),
    /// Symmetry checks, mismatches, largest deviation.
    pub symmetry: (usize, usize, f64),
    /// Build time, s.
    pub build_s: f64,
    /// Per policy.
    pub policies: Vec<PolicyResult>,
}

fn attempt<S, A>(
    g: &mut Generator<S, A>,
    start: &StartState,
    goal: &Goal,
    seed: Option<&[f64]>,
) -> (bool, usize)
where
    S: roughtraj_suspension::Suspension + Clone,
    A: roughtraj_actuator::ActuationModel,
{
    let r: Result<StageSummary, InverseError> = g.solve_flat_from(start, goal, seed);
    match r {
        Ok(s) => (s.converged(), s.iterations),
        Err(InverseError::NotConverged { iterations, .. }) => (false, iterations),
        Err(_) => (false, 0),
    }
}

/// Builds the table with `model` and solves the goal set with every policy on one thread.
pub fn run(model: FlatModel) -> Result<ModelStudy, ExperimentError> {
    let mut spec = LatticeSpec::from_toml_str(TABLE_SPEC, "lut-experiment.toml".as_ref())?;
    spec.solver.flat.model = model;
    let problem = LatticeProblem::new(spec, Path::new("."))?;
    let t0 = Instant::now();
    let table = Lut::build(&problem, &NoProgress)?;
    let build_s = t0.elapsed().as_secs_f64();
    let mut g = problem.flat_generator().clone();
    let start = origin(1.0);
    let goals = goals();
    let mut policies = Vec::new();
    for policy in Policy::ALL {
        let (mut converged, mut iters, mut times) = (0, Vec::new(), Vec::new());
        for goal in &goals {
            let t = Instant::now();
            let cold = |g: &mut Generator<_, _>| attempt(g, &start, goal, None);
            let seeded = |g: &mut Generator<_, _>| {
                let seed = table.seed(goal, start.velocity);
                attempt(g, &start, goal, seed.as_deref())
            };
            let (ok, n) = match policy {
                Policy::ClosedForm => cold(&mut g),
                Policy::Table => seeded(&mut g),
                Policy::TableThenClosedForm => match seeded(&mut g) {
                    (true, n) => (true, n),
                    (false, n) => {
                        let (ok, m) = cold(&mut g);
                        (ok, n + m)
                    }
                },
                Policy::ClosedFormThenTable => match cold(&mut g) {
                    (true, n) => (true, n),
                    (false, n) => {
                        let (ok, m) = seeded(&mut g);
                        (ok, n + m)
                    }
                },
            };
            times.push(1e6 * t.elapsed().as_secs_f64());
            if ok {
                converged += 1;
                iters.push(n as f64);
            }
        }
        let mean = iters.iter().sum::<f64>() / iters.len().max(1) as f64;
        policies.push(PolicyResult {
            policy,
            goals: goals.len(),
            converged,
            iterations: Quantiles::of(iters.iter().copied()),
            mean_iterations: mean,
            time_us: Quantiles::of(times),
        });
    }
    let s = table.stats;
    Ok(ModelStudy {
        model,
        table: (s.cells, s.converged, s.solves),
        symmetry: (
            s.symmetry_checked,
            s.symmetry_mismatches,
            s.max_symmetry_deviation,
        ),
        build_s,
        policies,
    })
}

/// The markdown section (between the markers).
pub fn markdown(studies: &[ModelStudy]) -> String {
    let mut s = String::new();
    s.push_str(BEGIN);
    s.push_str("\n## 5. Lookup tables for initial guesses\n\n");
    s.push_str(&format!(
        "Generated by `cargo xtask experiment lut` (release; the table built on the rayon pool of {} threads, the goals solved on one thread; see docs/lattice.md). A table \
         (`roughtraj lattice SPEC --format lut`) for Rocky 7 at v0 = v_f = 1 m/s over goal x, y ∈ \
         [−7, 7] m every 0.5 m and yaw every 15° (29 × 29 × 25 nodes, half of them solved by \
         warm-started continuation, the other half by the mirror y → −y), then the flat solve \
         (`Generator::solve_flat_from`, `GeneratorOptions::fast_flat` tolerances) of 864 goals off \
         the nodes: radii 1.3–5.3 m, bearings every 30° from −170° (behind, beside and ahead), \
         relative headings every 30° from −175° (U-turns included), v_f = 1 m/s, ω_f = 0.\n\n",
        rayon::current_num_threads()
    ));
    s.push_str("| flat model | table nodes | converged nodes | build solves | build time (s) | symmetry checks (mismatches, max deviation) |\n|---|---|---|---|---|---|\n");
    for m in studies {
        s.push_str(&format!(
            "| {:?} | {} | {} | {} | {:.2} | {} ({}, {:.1e}) |\n",
            m.model,
            m.table.0,
            m.table.1,
            m.table.2,
            m.build_s,
            m.symmetry.0,
            m.symmetry.1,
            m.symmetry.2
        ));
    }
    s.push_str("\n| flat model | start | converged | iterations median / p90 / max | mean iterations | time per goal (µs) median / p90 / max |\n|---|---|---|---|---|---|\n");
    let q = |q: Option<Quantiles>, d: usize| {
        q.map_or("-".to_string(), |q| {
            format!("{:.d$} / {:.d$} / {:.d$}", q.median, q.p90, q.max, d = d)
        })
    };
    for m in studies {
        for p in &m.policies {
            s.push_str(&format!(
                "| {:?} | {} | {} / {} ({:.1}%) | {} | {:.2} | {} |\n",
                m.model,
                p.policy.label(),
                p.converged,
                p.goals,
                100.0 * p.converged as f64 / p.goals as f64,
                q(p.iterations, 0),
                p.mean_iterations,
                q(p.time_us, 1)
            ));
        }
    }
    s.push('\n');
    s.push_str(END);
    s.push('\n');
    s
}

/// The section's markers in `docs/results.md`.
pub const BEGIN: &str = "<!-- lut:begin (cargo xtask experiment lut) -->";
/// The end marker.
pub const END: &str = "<!-- lut:end -->";

/// `report` with its `lut` section replaced by `section` (appended when absent).
pub fn replace_section(report: &str, section: &str) -> String {
    match (report.find(BEGIN), report.find(END)) {
        (Some(a), Some(b)) if b > a => {
            format!(
                "{}{}{}",
                &report[..a],
                section,
                &report[b + END.len()..].trim_start_matches('\n')
            )
        }
        _ => format!("{}\n{}", report.trim_end(), "\n".to_string() + section),
    }
}

/// The `lut` section of `old` (empty when absent), to carry over when the rest of the report is
/// regenerated.
pub fn section_of(old: &str) -> Option<&str> {
    let a = old.find(BEGIN)?;
    let b = old[a..].find(END)? + a;
    Some(&old[a..b + END.len()])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_section_is_appended_once_replaced_in_place_and_carried_over() {
        let section = |body: &str| format!("{BEGIN}\n{body}\n{END}\n");
        let report = "# Results\n\n## 4. Suspension\n\ntext\n";
        let once = replace_section(report, &section("one"));
        assert!(once.starts_with(report.trim_end()) && once.contains("one"));
        let twice = replace_section(&once, &section("two"));
        assert_eq!(twice.matches(BEGIN).count(), 1);
        assert!(twice.contains("two") && !twice.contains("one"));
        assert_eq!(section_of(&twice), Some(section("two").trim_end()));
        assert_eq!(section_of(report), None);
    }

    #[test]
    fn the_goal_set_surrounds_the_vehicle_off_the_nodes() {
        let g = goals();
        assert_eq!(g.len(), 864);
        assert!(g.iter().any(|q| q.x < -5.0) && g.iter().any(|q| q.y.abs() > 5.0));
        assert!(g.iter().any(|q| q.yaw.abs() > 3.0));
        // No goal on a node of the table's 0.5 m grid.
        assert!(
            g.iter()
                .all(|q| (2.0 * q.x).fract().abs() > 1e-6 || (2.0 * q.y).fract().abs() > 1e-6)
        );
    }
}

//! `roughtraj plan`: solve a scenario, report, write the trajectory and the figure.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use roughtraj::forward::{Controls, IdentityActuation, Simulator, Trajectory};
use roughtraj::hazards::{self, HazardMeasure, MeasureSummary, Violation};
use roughtraj::inverse::{
    Component, Constraints, Generator, InverseError, IterationSummary, Plan, StageSummary,
    TerminalError, Tolerances,
};
use roughtraj::suspension::hazard::{HazardError, HazardLimits, HazardOptions};
use roughtraj::suspension::{PlanarPose, SettleError};
use roughtraj::terrain::io::limits::read_to_string_bounded;
use roughtraj::terrain::{Domain, Plane, ReadLimits, Terrain, TerrainBuildError, TerrainSpec};
use roughtraj::{HazardReport, PlanError, Scenario, Vehicle};

use crate::CliError;
use crate::cli::PlanArgs;
use crate::error::{BestTrajectory, OffMapError, PlanFailure, ScenarioProblem};
use crate::output::{self, Inputs, PendingFile};
use crate::plot::{self, Figure};
use crate::table::{self, JsonSamples};

/// A finished solve (converged or not) with everything needed to report and plot it.
#[derive(Debug)]
pub struct PlanRun {
    /// The scenario file (or a name for a built-in scenario).
    pub source: PathBuf,
    /// The scenario.
    pub scenario: Scenario,
    /// The solution, or the best iterate when the solve did not converge.
    pub solution: Plan,
    /// Why the plan failed (not converged, or refused by `reject_hazards`), None when it
    /// converged.
    pub failure: Option<PlanFailure>,
    /// Wall-clock time of the solve.
    pub elapsed: Duration,
    /// The terrain.
    pub terrain: Arc<dyn Terrain>,
    /// The vehicle.
    pub vehicle: Vehicle,
}

impl PlanRun {
    /// Whether the 3D solve converged.
    pub fn converged(&self) -> bool {
        self.failure.is_none()
    }

    /// The start pose (world frame).
    pub fn start_pose(&self) -> PlanarPose {
        let s = &self.scenario.start;
        PlanarPose {
            x: s.x,
            y: s.y,
            yaw: s.yaw,
        }
    }

    /// The goal pose in the world frame (start ⊕ relative goal).
    pub fn goal_pose(&self) -> PlanarPose {
        self.scenario.goal.to_world(self.start_pose())
    }

    /// The flat-ground (2D) solution simulated on flat ground with ideal actuators: the path the
    /// 2D planner *believes* it drives (it ends at the goal). Simulated by the flat model the
    /// solve used: the generator's own flat simulator, built from the same simulation and
    /// solver options (so `solver.flat_integrator` and `solver.flat_max_step_m` apply).
    pub fn flat_prediction(&self) -> Option<Trajectory> {
        let mut generator = Generator::new(
            self.vehicle.settler(),
            IdentityActuation,
            self.vehicle.simulation,
            self.scenario.solver.clone(),
        )
        .ok()?;
        generator
            .flat_simulator()
            .simulate_trajectory(
                &Plane::FLAT,
                &self.scenario.start.state(),
                &self.solution.flat.controls,
                None,
            )
            .ok()
    }

    /// The hazards along the solution's trajectory against the vehicle's limits (None when no
    /// sample has a settled configuration: a flat-ground trajectory).
    pub fn hazards(&self) -> Option<Result<HazardReport, HazardError>> {
        let trajectory = &self.solution.trajectory;
        trajectory
            .samples
            .iter()
            .any(|s| s.configuration.is_some())
            .then(|| {
                hazards::evaluate_trajectory(
                    self.vehicle.suspension.as_ref(),
                    self.terrain.as_ref(),
                    &self.vehicle.body,
                    &self.vehicle.limits,
                    trajectory,
                    &HazardOptions::default(),
                )
            })
    }

    /// The report of this run.
    pub fn report(&self) -> PlanReport {
        PlanReport::new(self)
    }

    /// The figure's data.
    pub fn figure(&self) -> Figure<'_> {
        let miss = self.solution.flat_miss.as_ref();
        Figure {
            title: format!(
                "{} on {}: 2D (flat-ground) solution vs 3D (rough-terrain) solution",
                plot::vehicle_label(&self.scenario.vehicle, &self.vehicle),
                terrain_name(&self.scenario)
            ),
            terrain: self.terrain.as_ref(),
            start: self.start_pose(),
            goal: self.goal_pose(),
            flat_prediction: self.flat_prediction(),
            flat_on_terrain: miss.map(|m| &m.trajectory),
            flat_miss: miss.map(|m| (m.distance_m, m.percent_of_arc)),
            solution: &self.solution.trajectory,
            converged: self.converged(),
            flat_history: &self.solution.flat.history,
            history: &self.solution.stage.history,
            position_tolerance_m: self
                .scenario
                .solver
                .tolerances
                .x_m
                .min(self.scenario.solver.tolerances.y_m),
            hazards: None,
        }
    }
}

fn terrain_name(scenario: &Scenario) -> &'static str {
    use roughtraj::terrain::TerrainSpec as T;
    match &scenario.terrain {
        T::Plane { .. } => "a plane",
        T::Wave { .. } | T::Bump { .. } => "rolling terrain",
        T::Crater { .. } => "the crater",
        T::Sum { terms } if terms.iter().all(|t| matches!(t, T::Wave { .. })) => "rolling hills",
        T::Sum { .. } | T::Transformed { .. } => "rough terrain",
        T::Grid { .. } => "a terrain map",
    }
}

/// Solves `scenario` (read from `source`; grid paths relative to `base_dir`).
///
/// Checks that the start and the goal are on the map first. A non-converged solve is returned
/// as a run with `failure` set (so its best iterate can still be written); other failures are
/// errors.
pub fn solve(scenario: Scenario, source: &Path, base_dir: &Path) -> Result<PlanRun, CliError> {
    solve_with(scenario, source, base_dir, &ReadLimits::default(), None)
}

/// [`solve`], reading grid files within `limits`.
///
/// The goal's yaw is an angle: it is wrapped to (−π, π] first (the run's scenario holds the
/// wrapped value), so a goal yaw of 1 + 2π plans exactly like 1.
pub fn solve_with(
    mut scenario: Scenario,
    source: &Path,
    base_dir: &Path,
    limits: &ReadLimits,
    lut: Option<&roughtraj_lattice::lut::Lut>,
) -> Result<PlanRun, CliError> {
    let invalid = |problem: ScenarioProblem| CliError::ScenarioSetup {
        path: source.to_path_buf(),
        source: Box::new(problem),
    };
    scenario.validate().map_err(|e| invalid(e.into()))?;
    scenario.goal = scenario.wrapped_goal();
    if let Err(e) = scenario.vehicle.simulation.validate() {
        return Err(invalid(ScenarioProblem::Simulation(e)));
    }
    let mut planner = scenario
        .planner_with(base_dir, limits)
        .map_err(|e| match e {
            PlanError::Terrain(e) => invalid(locate_terrain_error(source, limits, e)),
            e => invalid(e.into()),
        })?;
    let start = scenario.start;
    let start_pose = PlanarPose {
        x: start.x,
        y: start.y,
        yaw: start.yaw,
    };
    let goal_pose = scenario.goal.to_world(start_pose);
    for (field, pose) in [("start", start_pose), ("goal", goal_pose)] {
        check_on_map(&mut planner, pose).map_err(|e| CliError::OffMap {
            path: source.to_path_buf(),
            field,
            source: Box::new(e),
        })?;
    }
    // A lookup table seeds the flat stage with its interpolation at the goal (no converged node
    // near it: the closed-form guess, as without a table).
    let seed = lut.and_then(|t| {
        t.seed(
            &scenario.goal,
            roughtraj::actuator::BodyVelocity::new(scenario.start.v, scenario.start.omega),
        )
    });
    let started = Instant::now();
    let result = planner.plan_from(&scenario.request(), seed.as_deref());
    let elapsed = started.elapsed();
    let (mut solution, error) = match result {
        Ok(s) => (s, None),
        Err(PlanError::Inverse(e)) => match e.solution() {
            Some(best) => (best.clone(), Some(e)),
            None => {
                return Err(match e {
                    InverseError::NonFinite { field } => CliError::InvalidScenario {
                        path: source.to_path_buf(),
                        message: format!("`{field}` is not a finite number; give a finite value"),
                    },
                    e => CliError::PlanFailed {
                        path: source.to_path_buf(),
                        source: Box::new(e),
                    },
                });
            }
        },
        Err(e) => return Err(invalid(e.into())),
    };
    let mut written = None;
    if error.is_some()
        && solution
            .trajectory
            .samples
            .iter()
            .any(|s| s.configuration.is_none())
    {
        // The best iterate is a flat-model trajectory (the flat solve failed): drive its controls
        // on the real terrain, so the written trajectory is settled like any other.
        let vehicle = planner.vehicle();
        let driven = Simulator::new(
            vehicle.settler(),
            vehicle.actuation.clone(),
            vehicle.simulation,
        )
        .and_then(|mut sim| {
            sim.simulate_trajectory(
                planner.terrain().as_ref(),
                &scenario.start.state(),
                &solution.stage.controls,
                None,
            )
        });
        written = Some(match driven {
            Ok(t) => {
                solution.trajectory = t;
                BestTrajectory::Driven
            }
            Err(e) => BestTrajectory::FlatGround(e),
        });
    }
    let failure = error.map(|error| PlanFailure::Solve { error, written });
    let mut run = PlanRun {
        source: source.to_path_buf(),
        terrain: planner.terrain().clone(),
        vehicle: planner.vehicle().clone(),
        scenario,
        solution,
        failure,
        elapsed,
    };
    apply_reject_hazards(&mut run);
    Ok(run)
}

/// `[solver] reject_hazards`: a converged run whose trajectory violates the vehicle's hazard
/// limits becomes a failed one (exit code 3, outputs still written) whose message is the typed
/// [`roughtraj::HazardRejection`]'s (the offending sample, measure, value and limit); so does
/// one whose hazards cannot be evaluated.
pub fn apply_reject_hazards(run: &mut PlanRun) {
    if !run.scenario.solver.reject_hazards || run.failure.is_some() {
        return;
    }
    run.failure = match run.hazards() {
        None => None,
        Some(Err(e)) => Some(PlanFailure::HazardsUnknown(e)),
        Some(Ok(report)) => match report.first_violation() {
            None => None,
            Some(_) => match hazards::reject_violations(run.solution.clone(), report) {
                Err(rejection) => Some(PlanFailure::Hazards(rejection)),
                Ok(_) => None,
            },
        },
    };
}

/// The terrain error, with the line of the offending value when the scenario is a TOML file
/// that writes it (the error is found after parsing, when spans are gone).
fn locate_terrain_error(
    source: &Path,
    limits: &ReadLimits,
    e: TerrainBuildError,
) -> ScenarioProblem {
    if let TerrainBuildError::InvalidParameter { at, source: p } = &e
        && extension(source).as_deref() == Some("toml")
        && let Ok(text) = read_to_string_bounded(source, limits.max_bytes)
        && let Some(line) = roughtraj::toml_field_line(&text, at, p.field)
    {
        return ScenarioProblem::TerrainAt { line, source: e };
    }
    ScenarioProblem::Terrain(e)
}

/// Why the rover cannot stand at `pose`: the pose or a wheel is off the map. Non-finite poses
/// are left to the generator (which names the field).
fn check_on_map(planner: &mut roughtraj::Planner, pose: PlanarPose) -> Result<(), OffMapError> {
    if !(pose.x.is_finite() && pose.y.is_finite() && pose.yaw.is_finite()) {
        return Ok(());
    }
    let domain = planner.terrain().domain();
    if !domain.contains(pose.x, pose.y) {
        return Err(OffMapError::Outside {
            x: pose.x,
            y: pose.y,
            domain,
        });
    }
    match planner.settle(pose) {
        Err(SettleError::OffTerrain { wheel, source }) => Err(OffMapError::Wheel {
            x: pose.x,
            y: pose.y,
            yaw: pose.yaw,
            wheel,
            terrain: source,
        }),
        _ => Ok(()),
    }
}

/// `x ∈ [a, b] m, y ∈ [c, d] m` or `the whole plane`.
pub fn describe_domain(domain: &Domain) -> String {
    domain.to_string()
}

/// Terminal error per component, with its tolerance and whether it is constrained.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ComponentError {
    /// Achieved − goal, in the start's frame (m, rad, rad/s or m/s).
    pub error: f64,
    /// Tolerance (same unit).
    pub tolerance: f64,
    /// Whether the solver constrains this component.
    pub constrained: bool,
    /// The unit.
    pub unit: &'static str,
}

fn component_errors(
    error: &TerminalError,
    constraints: &Constraints,
    tolerances: &Tolerances,
) -> BTreeMap<&'static str, ComponentError> {
    Component::ALL
        .iter()
        .map(|c| {
            (
                c.name(),
                ComponentError {
                    error: error.of(*c),
                    tolerance: tolerances.of(*c),
                    constrained: constraints.contains(*c),
                    unit: c.unit(),
                },
            )
        })
        .collect()
}

/// One Newton solve in the report.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StageReport {
    /// Why the solver stopped (`Converged`, `IterationLimit`, …).
    pub termination: String,
    /// Accepted Newton iterations.
    pub iterations: usize,
    /// Forward simulations run.
    pub simulations: usize,
    /// Per-iteration summaries, the initial point first.
    pub history: Vec<IterationSummary>,
}

impl StageReport {
    fn new(stage: &StageSummary) -> Self {
        Self {
            termination: format!("{:?}", stage.termination),
            iterations: stage.iterations,
            simulations: stage.simulations,
            history: stage.history.clone(),
        }
    }
}

/// Where the 2D solution ends when driven on the real terrain.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FlatMissReport {
    /// Position miss, m.
    pub distance_m: f64,
    /// Position miss as a percentage of that motion's arc length.
    pub percent_of_arc: f64,
    /// Arc length of that motion, m.
    pub arc_length_m: f64,
    /// Its terminal error per component (start frame).
    pub error: TerminalError,
}

/// A pose in the report (world frame; z m when known).
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct PoseReport {
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// Yaw, rad.
    pub yaw: f64,
}

impl From<PlanarPose> for PoseReport {
    fn from(p: PlanarPose) -> Self {
        Self {
            x: p.x,
            y: p.y,
            yaw: p.yaw,
        }
    }
}

/// The report of a plan: what `--json` prints and what a `.json` trajectory file holds.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PlanReport {
    /// The scenario file.
    pub scenario: String,
    /// Whether every constrained terminal component is within tolerance.
    pub converged: bool,
    /// The generator's message when it did not converge.
    pub failure: Option<String>,
    /// The 3D solve.
    pub solve: StageReport,
    /// The flat (2D) solve that seeded it.
    pub flat_solve: StageReport,
    /// Final terminal error per component (`x`, `y`, `yaw`, `omega`, `v`).
    pub terminal_error: BTreeMap<&'static str, ComponentError>,
    /// Position miss √(Δx² + Δy²), m.
    pub position_error_m: f64,
    /// Arc length ∫|v| dt of the trajectory, m.
    pub arc_length_m: f64,
    /// Duration t_f, s.
    pub duration_s: f64,
    /// Number of samples (simulation steps + 1).
    pub samples: usize,
    /// The 2D solution driven on the real terrain (None if it could not be driven).
    pub flat_miss: Option<FlatMissReport>,
    /// Why the 2D solution could not be driven on the terrain, if it could not.
    pub flat_miss_error: Option<String>,
    /// The forward model's integration-error estimate at the final controls (None when not
    /// checked or when the half-step simulation failed).
    pub integration_error: Option<roughtraj::inverse::IntegrationEstimate>,
    /// True when that estimate exceeds the tolerances: the terminal error above is then not
    /// the plan's true error.
    pub integration_warning: bool,
    /// Start pose (world).
    pub start: PoseReport,
    /// Goal pose (world).
    pub goal: PoseReport,
    /// The solved control parameters by name (a, b, c in rad/s², rad/s³, rad/s⁴; d in m/s²;
    /// t_f in s), plus the fixed v0 (m/s) and omega0 (rad/s).
    pub parameters: BTreeMap<String, f64>,
    /// Wall-clock time of the solve, ms.
    pub solve_time_ms: f64,
    /// The hazards along the trajectory: worst values, limits, violations (None for a
    /// flat-ground trajectory or when they could not be evaluated, see `hazards_error`).
    pub hazards: Option<HazardsReport>,
    /// Why the hazards could not be evaluated, if they could not.
    pub hazards_error: Option<String>,
}

/// The `hazards` object of the report.
#[derive(Debug, Clone, serde::Serialize)]
pub struct HazardsReport {
    /// The worst value of each measure and where (`roll`, `pitch` as magnitudes, rad;
    /// `stability_margin`, rad; `clearance`, m; `joint_margin`, rad; `lifted_wheels`).
    pub worst: BTreeMap<&'static str, MeasureSummary>,
    /// The vehicle's limits (null: not limited).
    pub limits: HazardLimits,
    /// The limits violated, each with its first and worst sample.
    pub violations: Vec<Violation>,
    /// Whether `[solver] reject_hazards` refuses a violating plan.
    pub reject_hazards: bool,
    /// A wheel is lifted when its rim clears the terrain by more than this, m.
    pub lift_tolerance_m: f64,
}

impl HazardsReport {
    fn new(report: &HazardReport, reject_hazards: bool) -> Self {
        Self {
            worst: report
                .worst
                .iter()
                .map(|m| (m.measure.name(), *m))
                .collect(),
            limits: report.limits,
            violations: report.violations.clone(),
            reject_hazards,
            lift_tolerance_m: HazardOptions::default().lift_tolerance_m,
        }
    }
}

impl PlanReport {
    /// The report of `run`.
    pub fn new(run: &PlanRun) -> Self {
        let s = &run.solution;
        let o = &run.scenario.solver;
        let controls = s.controls();
        let mut parameters: BTreeMap<String, f64> = controls
            .params()
            .iter()
            .enumerate()
            .map(|(i, v)| (controls.param_name(i), *v))
            .collect();
        parameters.insert("v0".to_string(), controls.v0());
        parameters.insert("omega0".to_string(), controls.omega0());
        let (hazards, hazards_error) = match run.hazards() {
            None => (None, None),
            Some(Ok(h)) => (Some(HazardsReport::new(&h, o.reject_hazards)), None),
            Some(Err(e)) => (None, Some(roughtraj::error_report(&e))),
        };
        Self {
            scenario: run.source.display().to_string(),
            converged: run.converged(),
            failure: run.failure.as_ref().map(|f| roughtraj::error_report(f)),
            solve: StageReport::new(&s.stage),
            flat_solve: StageReport::new(&s.flat),
            terminal_error: component_errors(s.error(), &o.constraints, &o.tolerances),
            position_error_m: s.error().distance(),
            arc_length_m: s.trajectory.arc_length(),
            duration_s: controls.duration(),
            samples: s.trajectory.samples.len(),
            flat_miss: s.flat_miss.as_ref().map(|m| FlatMissReport {
                distance_m: m.distance_m,
                percent_of_arc: m.percent_of_arc,
                arc_length_m: m.trajectory.arc_length(),
                error: m.error,
            }),
            flat_miss_error: s
                .flat_miss_error
                .as_ref()
                .map(|e| roughtraj::error_report(e)),
            integration_error: s.integration,
            integration_warning: s.integration.is_some_and(|e| !e.within_tolerance),
            start: run.start_pose().into(),
            goal: run.goal_pose().into(),
            parameters,
            solve_time_ms: run.elapsed.as_secs_f64() * 1e3,
            hazards,
            hazards_error,
        }
    }

    /// The human summary (several lines).
    pub fn summary(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::new();
        let status = if self.converged { "yes" } else { "NO" };
        let _ = writeln!(out, "scenario      {}", self.scenario);
        let _ = writeln!(
            out,
            "converged     {status} ({}) after {} iterations, {} simulations, {:.1} ms (2D seed: {} iterations)",
            self.solve.termination,
            self.solve.iterations,
            self.solve.simulations,
            self.solve_time_ms,
            self.flat_solve.iterations
        );
        let errors: Vec<String> = Component::ALL
            .iter()
            .filter_map(|c| {
                let e = self.terminal_error.get(c.name())?;
                e.constrained.then(|| {
                    format!(
                        "{} {:+.2e} {} (tol {:.0e})",
                        c.name(),
                        e.error,
                        e.unit,
                        e.tolerance
                    )
                })
            })
            .collect();
        let _ = writeln!(out, "terminal err  {}", errors.join(", "));
        if let Some(e) = &self.integration_error {
            let _ = writeln!(
                out,
                "integration   est. {:.1e} m, {:.1e} rad from the continuous-time model ({} steps){}",
                e.position_m,
                e.yaw_rad,
                e.steps,
                if e.within_tolerance {
                    ""
                } else {
                    " -- WARNING: above the tolerance, the terminal error understates the true miss; use smaller steps"
                }
            );
        }
        let _ = writeln!(out, "arc length    {:.3} m", self.arc_length_m);
        let _ = writeln!(
            out,
            "duration      {:.3} s ({} samples)",
            self.duration_s, self.samples
        );
        match (&self.flat_miss, &self.flat_miss_error) {
            (Some(m), _) => {
                let _ = writeln!(
                    out,
                    "2D solution   driven on this terrain it misses the goal by {:.3} m = {:.1}% of its {:.3} m arc (x {:+.3} m, y {:+.3} m, yaw {:+.3} rad)",
                    m.distance_m,
                    m.percent_of_arc,
                    m.arc_length_m,
                    m.error.x,
                    m.error.y,
                    m.error.yaw
                );
            }
            (None, Some(e)) => {
                let _ = writeln!(out, "2D solution   cannot be driven on this terrain: {e}");
            }
            (None, None) => {}
        }
        if let Some(h) = &self.hazards {
            h.summary_lines(&mut out);
        }
        if let Some(e) = &self.hazards_error {
            let _ = writeln!(out, "hazards       cannot be evaluated: {e}");
        }
        let params: Vec<String> = self
            .parameters
            .iter()
            .filter(|(k, _)| !matches!(k.as_str(), "v0" | "omega0"))
            .map(|(k, v)| format!("{k} = {v:.5} {}", parameter_unit(k)))
            .collect();
        let _ = writeln!(out, "controls      {}", params.join(", "));
        out
    }
}

impl HazardsReport {
    /// The summary's hazard lines: the worst of each measure on one line, then one line per
    /// violated limit.
    fn summary_lines(&self, out: &mut String) {
        use std::fmt::Write as _;
        let worst = |m: HazardMeasure| {
            self.worst
                .get(m.name())
                .and_then(|s| s.worst)
                .map_or(f64::NAN, |p| p.value)
        };
        let _ = writeln!(
            out,
            "hazards       |roll| <= {:.3} rad, |pitch| <= {:.3} rad, stability margin >= {:.3} rad, clearance >= {:.3} m, joint margin >= {:.3} rad, at most {} wheel(s) lifted",
            worst(HazardMeasure::Roll),
            worst(HazardMeasure::Pitch),
            worst(HazardMeasure::StabilityMargin),
            worst(HazardMeasure::Clearance),
            worst(HazardMeasure::JointMargin),
            worst(HazardMeasure::LiftedWheels),
        );
        for v in &self.violations {
            let _ = writeln!(out, "VIOLATION     {v}");
        }
    }
}

fn parameter_unit(name: &str) -> &'static str {
    match name {
        "a" => "rad/s²",
        "b" => "rad/s³",
        "c" => "rad/s⁴",
        "d" => "m/s²",
        "t_f" => "s",
        _ => "",
    }
}

/// The trajectory JSON file: report, parameters and samples.
#[derive(serde::Serialize)]
struct TrajectoryJson<'a> {
    report: &'a PlanReport,
    columns: Vec<String>,
    samples: JsonSamples<'a>,
}

/// Writes the trajectory of `run` to `path` (`.csv` or `.json`), atomically.
pub fn write_trajectory(
    trajectory: &Trajectory,
    report: &PlanReport,
    path: &Path,
) -> Result<(), CliError> {
    prepare_trajectory(trajectory, report, path)?.commit()
}

/// Writes the trajectory into a temporary file for `path`, to be committed by the caller.
pub fn prepare_trajectory(
    trajectory: &Trajectory,
    report: &PlanReport,
    path: &Path,
) -> Result<PendingFile, CliError> {
    prepare_trajectory_with(trajectory, None, report, path)
}

/// [`prepare_trajectory`] with the hazard columns ([`table::hazard_columns`]) at the end of each
/// sample when `hazards` is given.
pub fn prepare_trajectory_with(
    trajectory: &Trajectory,
    hazards: Option<&HazardReport>,
    report: &PlanReport,
    path: &Path,
) -> Result<PendingFile, CliError> {
    match extension(path).as_deref() {
        Some("csv") => table::prepare_csv_file(trajectory, hazards, path),
        Some("json") => {
            let doc = TrajectoryJson {
                report,
                columns: table::columns(trajectory, hazards.is_some()),
                samples: JsonSamples(trajectory, hazards),
            };
            let mut pending = PendingFile::create(path)?;
            let mut w = std::io::BufWriter::new(pending.file());
            serde_json::to_writer_pretty(&mut w, &doc).map_err(|e| CliError::output(path, e))?;
            std::io::Write::flush(&mut w).map_err(|e| CliError::output(path, e))?;
            drop(w);
            Ok(pending)
        }
        _ => Err(CliError::UnknownFormat {
            path: path.to_path_buf(),
            expected: ".csv or .json",
        }),
    }
}

/// The grid files a terrain spec reads (resolved against `base_dir`).
pub fn grid_files(spec: &TerrainSpec, base_dir: &Path, out: &mut Vec<PathBuf>) {
    match spec {
        TerrainSpec::Grid { path, .. } => {
            let path = base_dir.join(path);
            if extension(&path).as_deref() == Some("png") {
                out.push(roughtraj::terrain::io::png::sidecar_path(&path));
            }
            out.push(path);
        }
        TerrainSpec::Sum { terms } => {
            for t in terms {
                grid_files(t, base_dir, out);
            }
        }
        TerrainSpec::Transformed { terrain, .. } => grid_files(terrain, base_dir, out),
        _ => {}
    }
}

/// Lower-cased extension of `path`.
pub fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

/// Runs `roughtraj plan`.
///
/// Outputs are checked before the solve (names, not an input, distinct), written to temporary
/// files after it, and renamed into place only when all of them are complete: a failing
/// `--plot` leaves an existing `--out` untouched.
pub fn run(args: &PlanArgs, limits: &ReadLimits) -> Result<(), CliError> {
    // Check output names before the solve, so a typo does not cost a solve.
    if let Some(out) = &args.out
        && !matches!(extension(out).as_deref(), Some("csv" | "json"))
    {
        return Err(CliError::UnknownFormat {
            path: out.clone(),
            expected: ".csv or .json",
        });
    }
    if let Some(p) = &args.plot {
        plot::check_extension(p)?;
    }
    if let Some(v) = &args.view {
        crate::view::check_extension(v)?;
    }
    if let (Some(out), Some(p)) = (&args.out, &args.plot) {
        output::check_distinct(out, p)?;
    }
    let scenario = Scenario::from_path_with(&args.scenario, limits)?;
    let base = args.scenario.parent().unwrap_or(Path::new("."));
    let mut inputs = Inputs::default();
    inputs.add(&args.scenario);
    let mut grids = Vec::new();
    grid_files(&scenario.terrain, base, &mut grids);
    for g in &grids {
        inputs.add(g);
    }
    for out in args.out.iter().chain(&args.plot).chain(&args.view) {
        inputs.check_output(out)?;
    }
    let lut = match &args.lut {
        Some(path) => {
            inputs.add(path);
            let table = roughtraj_lattice::lut::Lut::from_path(path).map_err(|source| {
                CliError::Lattice {
                    path: path.clone(),
                    source: Box::new(source),
                }
            })?;
            table
                .check_options(&scenario.solver)
                .map_err(|source| CliError::Lattice {
                    path: path.clone(),
                    source: Box::new(source),
                })?;
            Some(table)
        }
        None => None,
    };
    let run = solve_with(scenario, &args.scenario, base, limits, lut.as_ref())?;
    let report = run.report();
    let hazards = run.hazards().and_then(Result::ok);
    let mut pending = Vec::new();
    if let Some(out) = &args.out {
        pending.push(prepare_trajectory_with(
            &run.solution.trajectory,
            hazards.as_ref(),
            &report,
            out,
        )?);
    }
    if let Some(p) = &args.plot {
        let mut figure = run.figure();
        figure.hazards = hazards.as_ref();
        pending.push(plot::prepare(&figure, p)?);
    }
    output::commit_all(pending)?;
    if args.json {
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| CliError::output(Path::new(output::STDOUT), e))?;
        output::print(&format!("{text}\n"))?;
    } else {
        output::print(&report.summary())?;
    }
    if let Some(v) = &args.view {
        crate::view::write_plan_view(&run, v)?;
    }
    match run.failure {
        None => Ok(()),
        Some(failure) => Err(CliError::NotConverged {
            path: args.scenario.clone(),
            source: Box::new(failure),
        }),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::panic)]

    use super::*;

    /// The crater demo solved, then given `limits` and `reject_hazards` as the vehicle file and
    /// the scenario would (the `[limits]` table is the vehicle file's).
    fn crater_run(limits: HazardLimits, reject: bool) -> PlanRun {
        let mut run = solve(
            Scenario::crater_demo(),
            Path::new("crater.toml"),
            Path::new("."),
        )
        .unwrap();
        assert!(run.failure.is_none());
        run.vehicle.limits = limits;
        run.scenario.solver.reject_hazards = reject;
        apply_reject_hazards(&mut run);
        run
    }

    fn svg(run: &PlanRun, hazards: Option<&HazardReport>) -> String {
        let mut figure = run.figure();
        figure.hazards = hazards;
        let path = std::env::temp_dir().join(format!(
            "roughtraj-plan-hazards-{}-{}.svg",
            std::process::id(),
            hazards.map_or(0, |h| h.violations.len())
        ));
        plot::draw(&figure, &path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        text
    }

    #[test]
    fn reject_hazards_refuses_a_crater_plan_with_a_tight_pitch_limit() {
        let limits = HazardLimits {
            max_pitch_rad: Some(0.2),
            ..HazardLimits::default()
        };
        let run = crater_run(limits, true);
        let message = roughtraj::error_report(run.failure.as_ref().expect("the plan is refused"));
        // The first sample beyond the limit, from the trajectory itself.
        let samples = &run.solution.trajectory.samples;
        let first = samples.iter().position(|s| s.pitch.abs() > 0.2).unwrap();
        assert!(
            message.contains(&format!("at sample {first} "))
                && message.contains("pitch")
                && message.contains("max allowed 0.2000 rad"),
            "{message}"
        );
        let report = run.report();
        assert!(!report.converged);
        let h = report.hazards.as_ref().unwrap();
        assert_eq!(h.violations.len(), 1);
        assert!(h.reject_hazards);
        let summary = report.summary();
        assert_eq!(summary.matches("VIOLATION").count(), 1, "{summary}");
        let json = serde_json::to_value(&report).unwrap();
        assert_eq!(json["hazards"]["violations"][0]["measure"], "pitch");
        assert_eq!(
            json["hazards"]["violations"][0]["first"]["sample"],
            first as u64
        );
        assert_eq!(json["hazards"]["limits"]["max_pitch_rad"], 0.2);
        // The CSV flags exactly the samples beyond the limit (bit 2: pitch).
        let hazards = run.hazards().unwrap().unwrap();
        let mut csv = Vec::new();
        table::write_csv(&run.solution.trajectory, Some(&hazards), &mut csv).unwrap();
        let text = String::from_utf8(csv).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let flags = header.iter().position(|c| *c == "hazard_flags").unwrap();
        for (line, s) in lines.zip(samples) {
            let flag: f64 = line.split(',').nth(flags).unwrap().parse().unwrap();
            assert_eq!(flag, if s.pitch.abs() > 0.2 { 2.0 } else { 0.0 });
        }
        // The plot shades the violating samples; without violations it does not.
        let crimson = |t: &str| t.contains("#DC143C") || t.contains("rgb(220,20,60)");
        assert!(crimson(&svg(&run, Some(&hazards))));
        let clean = crater_run(HazardLimits::default(), true);
        let none = clean.hazards().unwrap().unwrap();
        assert!(!crimson(&svg(&clean, Some(&none))));
    }

    #[test]
    fn without_reject_hazards_a_violation_is_reported_not_refused() {
        let limits = HazardLimits {
            max_pitch_rad: Some(0.2),
            min_clearance_m: Some(1.0), // every sample: the chassis is never 1 m up
            ..HazardLimits::default()
        };
        let run = crater_run(limits, false);
        assert!(run.failure.is_none());
        let report = run.report();
        assert!(report.converged);
        let h = report.hazards.unwrap();
        assert_eq!(h.violations.len(), 2);
        let clearance = h
            .violations
            .iter()
            .find(|v| v.measure == HazardMeasure::Clearance)
            .unwrap();
        assert_eq!(clearance.samples, run.solution.trajectory.samples.len());
        assert_eq!(clearance.first.sample, 0);
    }

    #[test]
    fn reject_hazards_without_limits_changes_nothing() {
        let plain = solve(
            Scenario::crater_demo(),
            Path::new("crater.toml"),
            Path::new("."),
        )
        .unwrap();
        let run = crater_run(HazardLimits::default(), true);
        assert!(run.failure.is_none());
        assert_eq!(run.solution.trajectory, plain.solution.trajectory);
    }
}

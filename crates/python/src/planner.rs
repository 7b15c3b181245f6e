//! `roughtraj.Planner`, `Plan`, `PlanBatch` and `Scenario`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use roughtraj::HazardReport;
use roughtraj::forward::Trajectory;
use roughtraj::hazards::{self, HazardMeasure};
use roughtraj::inverse::{Component, GeneratorOptions, Goal, InverseError};
use roughtraj::suspension::{PlanarPose, SettleError};
use roughtraj::terrain::TerrainSpec;
use roughtraj::terrain::{Domain, TerrainError};
use roughtraj::{PlanError, Scenario, Start};
use roughtraj_cli::error::PlanFailure;
use roughtraj_cli::plan::{PlanReport, PlanRun};
use roughtraj_cli::table;

use crate::convert::{
    from_py, input_error, plan_error, real_array, require_finite, to_py, vec_to_numpy,
};
use crate::errors::{HazardError, NotConvergedError};
use crate::parallel::{Panicked, map_items};
use crate::terrain::{PyTerrain, Recipe};
use crate::vehicle::PyVehicle;

/// Why one plan failed before it produced a trajectory.
#[derive(Debug, thiserror::Error)]
enum Failure {
    /// The start or goal pose is not finite: `RoughtrajInputError`.
    #[error("the {field} pose is not finite; give finite numbers")]
    NotFinite {
        /// `start` or `goal`.
        field: &'static str,
    },
    /// The start or goal is outside the terrain: `RoughtrajPlanError`.
    #[error(
        "the {field} ({x:.3}, {y:.3}) m (world frame) is outside the terrain, which covers {domain}; move it or extend the map"
    )]
    Outside {
        /// `start` or `goal`.
        field: &'static str,
        /// World x, m.
        x: f64,
        /// World y, m.
        y: f64,
        /// The terrain's domain.
        domain: Domain,
    },
    /// A wheel of the rover standing at the start or goal is off the terrain (the terrain's
    /// error is part of the sentence): `RoughtrajPlanError`.
    #[error(
        "with the rover at the {field} ({x:.3}, {y:.3}) m, yaw {yaw:.3} rad, wheel {wheel} is off the terrain ({terrain}); move it inward or extend the map"
    )]
    Wheel {
        /// `start` or `goal`.
        field: &'static str,
        /// World x, m.
        x: f64,
        /// World y, m.
        y: f64,
        /// Heading, rad.
        yaw: f64,
        /// The wheel.
        wheel: &'static str,
        /// The terrain's error there.
        terrain: TerrainError,
    },
    /// Bad input (non-finite, invalid option): `RoughtrajInputError`.
    #[error(transparent)]
    Input(InverseError),
    /// Could not plan (no guess, forward model failed): `RoughtrajPlanError`.
    #[error(transparent)]
    Plan(PlanError),
    /// A batch item's solver panicked: `RoughtrajPlanError`.
    #[error(transparent)]
    Panicked(#[from] Panicked),
    /// The single plan's solver panicked: `RoughtrajPlanError`.
    #[error("internal error (please report it): the solver panicked")]
    PlanPanicked,
}

impl Failure {
    /// The message Python shows: the error's chain walked.
    fn message(&self) -> String {
        roughtraj::error_report(self)
    }

    fn into_err(self) -> PyErr {
        match self {
            Failure::NotFinite { .. } | Failure::Input(_) => input_error(self.message()),
            _ => plan_error(self.message()),
        }
    }
}

/// The first violating sample of a plan refused by `reject_hazards` (the fields of
/// `roughtraj::HazardRejection`); all None when the hazards could not be evaluated.
#[derive(Debug, Clone, Default)]
struct Rejection {
    sample: Option<usize>,
    t_s: Option<f64>,
    x_m: Option<f64>,
    y_m: Option<f64>,
    measure: Option<&'static str>,
    value: Option<f64>,
    limit: Option<f64>,
}

/// One solved problem: the run, its report and hazards (computed once, in the worker thread,
/// outside the GIL), and the `reject_hazards` verdict.
#[derive(Debug)]
struct Solved {
    run: PlanRun,
    report: PlanReport,
    /// The hazards along the trajectory (None for a flat-ground trajectory or when they could
    /// not be evaluated; the report's `hazards_error` says why).
    hazards: Option<HazardReport>,
    /// Set when `reject_hazards` refused the plan (`run.failure` holds the message).
    rejection: Option<Rejection>,
}

impl Solved {
    /// Evaluates the hazards of `run`, applies `[solver] reject_hazards` as the CLI does (a
    /// violating or uncheckable converged plan gets the rejection's message as its failure),
    /// and builds the report.
    fn new(mut run: PlanRun) -> Self {
        let evaluated = run.hazards();
        let mut rejection = None;
        if run.scenario.solver.reject_hazards && run.failure.is_none() {
            match &evaluated {
                None => {}
                Some(Err(e)) => {
                    run.failure = Some(PlanFailure::HazardsUnknown(*e));
                    rejection = Some(Rejection::default());
                }
                Some(Ok(report)) => {
                    if report.first_violation().is_some()
                        && let Err(r) =
                            hazards::reject_violations(run.solution.clone(), report.clone())
                    {
                        rejection = Some(Rejection {
                            sample: Some(r.sample),
                            t_s: Some(r.t_s),
                            x_m: Some(r.x_m),
                            y_m: Some(r.y_m),
                            measure: Some(r.measure.name()),
                            value: Some(r.value),
                            limit: Some(r.limit),
                        });
                        run.failure = Some(PlanFailure::Hazards(r));
                    }
                }
            }
        }
        let report = run.report();
        Self {
            run,
            report,
            hazards: evaluated.and_then(Result::ok),
            rejection,
        }
    }

    /// The batch status: `converged`, `rejected` (by `reject_hazards`) or `not_converged`.
    fn status(&self) -> &'static str {
        if self.rejection.is_some() {
            "rejected"
        } else if self.run.converged() {
            "converged"
        } else {
            "not_converged"
        }
    }
}

/// The planner of one thread: the facade's planner plus what a report needs.
#[derive(Debug, Clone)]
struct Worker {
    planner: roughtraj::Planner,
    spec: TerrainSpec,
    vehicle_spec: roughtraj::VehicleSpec,
    options: GeneratorOptions,
}

impl Worker {
    /// Plans one problem (checking first that the start and goal are on the map, as the CLI
    /// does) and evaluates its hazards; a non-converged or hazard-refused solve is a run with
    /// `failure` set.
    fn solve(&mut self, row: &[f64; 5], goal_row: &[f64; 5]) -> Result<Solved, Failure> {
        let start = Start {
            x: row[0],
            y: row[1],
            yaw: row[2],
            v: row[3],
            omega: row[4],
        };
        let goal = Goal {
            x: goal_row[0],
            y: goal_row[1],
            yaw: goal_row[2],
            v: goal_row[3],
            omega: goal_row[4],
        };
        let start_pose = PlanarPose {
            x: start.x,
            y: start.y,
            yaw: start.yaw,
        };
        for (field, pose) in [("start", start_pose), ("goal", goal.to_world(start_pose))] {
            self.check_on_map(field, pose)?;
        }
        let started = Instant::now();
        let result = self
            .planner
            .plan(&roughtraj::PlanRequest::new(start.state(), goal));
        let elapsed = started.elapsed();
        let (solution, failure) = match result {
            Ok(s) => (s, None),
            Err(PlanError::Inverse(error @ InverseError::NotConverged { .. })) => {
                let best = error
                    .solution()
                    .expect("invariant: a NotConverged error carries its best iterate")
                    .clone();
                let written = None;
                (best, Some(PlanFailure::Solve { error, written }))
            }
            Err(PlanError::Inverse(
                e @ (InverseError::NonFinite { .. } | InverseError::InvalidOption { .. }),
            )) => {
                return Err(Failure::Input(e));
            }
            Err(e) => return Err(Failure::Plan(e)),
        };
        Ok(Solved::new(PlanRun {
            source: PathBuf::from("<python>"),
            scenario: Scenario {
                terrain: self.spec.clone(),
                vehicle: self.vehicle_spec.clone(),
                start,
                goal,
                solver: self.options.clone(),
            },
            solution,
            failure,
            elapsed,
            terrain: self.planner.terrain().clone(),
            vehicle: self.planner.vehicle().clone(),
        }))
    }

    fn check_on_map(&mut self, field: &'static str, pose: PlanarPose) -> Result<(), Failure> {
        if !(pose.x.is_finite() && pose.y.is_finite() && pose.yaw.is_finite()) {
            return Err(Failure::NotFinite { field });
        }
        let domain = self.planner.terrain().domain();
        if !domain.contains(pose.x, pose.y) {
            return Err(Failure::Outside {
                field,
                x: pose.x,
                y: pose.y,
                domain,
            });
        }
        if let Err(SettleError::OffTerrain { wheel, source }) = self.planner.settle(pose) {
            return Err(Failure::Wheel {
                field,
                x: pose.x,
                y: pose.y,
                yaw: pose.yaw,
                wheel,
                terrain: source,
            });
        }
        Ok(())
    }
}

/// Rows (x, y, yaw, v, omega) from a dict, a sequence of 4 or 5 numbers, a list of dicts, or an
/// (N, 4|5) array. Returns the rows and whether the input was a single item (broadcastable).
fn rows_from(value: &Bound<'_, PyAny>, name: &str, goal: bool) -> PyResult<(Vec<[f64; 5]>, bool)> {
    let one = |v: &Bound<'_, PyAny>| -> PyResult<[f64; 5]> {
        if goal {
            let g: Goal = from_py(v, name)?;
            Ok([g.x, g.y, g.yaw, g.v, g.omega])
        } else {
            let s: Start = from_py(v, name)?;
            Ok([s.x, s.y, s.yaw, s.v, s.omega])
        }
    };
    if value.is_instance_of::<PyDict>() {
        return Ok((vec![one(value)?], true));
    }
    if let Ok(list) = value.cast::<pyo3::types::PyList>()
        && list.len() > 0
        && list.iter().all(|item| item.is_instance_of::<PyDict>())
    {
        return Ok((
            list.iter().map(|i| one(&i)).collect::<PyResult<_>>()?,
            false,
        ));
    }
    let array = real_array(value, name)?;
    require_finite(&array, name)?;
    let columns = "(x, y, yaw, v) or (x, y, yaw, v, omega)";
    let (rows, width, single) = match array.shape[..] {
        [w] => (1, w, true),
        [n, w] => (n, w, false),
        _ => {
            return Err(input_error(format!(
                "`{name}` must be a dict, {columns}, or an (N, 4|5) array; got shape {:?}",
                array.shape
            )));
        }
    };
    if !(width == 4 || width == 5) {
        return Err(input_error(format!(
            "`{name}` must have 4 or 5 columns {columns}; got {width}"
        )));
    }
    let out = (0..rows)
        .map(|r| {
            let v = &array.data[r * width..(r + 1) * width];
            [v[0], v[1], v[2], v[3], if width == 5 { v[4] } else { 0.0 }]
        })
        .collect();
    Ok((out, single))
}

/// One problem: the start row and the goal row, each (x, y, yaw, v, omega).
type Problem = ([f64; 5], [f64; 5]);

/// The problems of a batch: (start, goal) rows, single ones broadcast (to `n` if given).
fn problems(
    starts: &Bound<'_, PyAny>,
    goals: &Bound<'_, PyAny>,
    n: Option<usize>,
) -> PyResult<Vec<Problem>> {
    let (s, s_one) = rows_from(starts, "starts", false)?;
    let (g, g_one) = rows_from(goals, "goals", true)?;
    let count = match (s.len(), g.len(), s_one, g_one) {
        (_, _, true, true) => n.unwrap_or(1),
        (_, k, true, false) | (k, _, false, true) => k,
        (a, b, _, _) if a == b => a,
        (a, b, _, _) => {
            return Err(input_error(format!(
                "`starts` has {a} rows but `goals` has {b}; give one of each per problem (or a single start or goal to share)"
            )));
        }
    };
    if let Some(n) = n
        && n != count
    {
        return Err(input_error(format!(
            "{count} problems given for {n} terrains; give one start and goal per terrain (or a single one to share)"
        )));
    }
    Ok((0..count)
        .map(|k| (s[if s_one { 0 } else { k }], g[if g_one { 0 } else { k }]))
        .collect())
}

/// One trajectory's columns (the CSV's: t, x, y, z, roll, pitch, yaw, v_cmd, omega_cmd, v,
/// omega, joints, contacts, then with `hazards` the hazard columns) as a dict of 1-D float64
/// arrays.
pub fn samples_dict<'py>(
    py: Python<'py>,
    trajectory: &Trajectory,
    hazards: Option<&HazardReport>,
) -> PyResult<Bound<'py, PyDict>> {
    let columns = table::columns(trajectory, hazards.is_some());
    let (nj, nw) = (trajectory.joint_names.len(), trajectory.wheel_names.len());
    let n = trajectory.samples.len();
    let mut by_column: Vec<Vec<f64>> = (0..columns.len()).map(|_| Vec::with_capacity(n)).collect();
    let mut row = Vec::with_capacity(columns.len());
    for (i, s) in trajectory.samples.iter().enumerate() {
        row.clear();
        table::push_sample(s, nj, nw, &mut row);
        if let Some(h) = hazards {
            table::push_hazards(h, i, nw, &mut row);
        }
        for (c, v) in by_column.iter_mut().zip(&row) {
            c.push(*v);
        }
    }
    let dict = PyDict::new(py);
    for (name, values) in columns.iter().zip(by_column) {
        dict.set_item(name, vec_to_numpy(py, values))?;
    }
    Ok(dict)
}

/// The result of one plan: the trajectory, the control parameters and the report.
///
/// `converged` is False only for the best iterate carried by a `NotConvergedError` (or an item
/// of a `PlanBatch` whose status is `"not_converged"`).
#[pyclass(frozen, module = "roughtraj._roughtraj", name = "Plan")]
pub struct PyPlan {
    run: PlanRun,
    report: PlanReport,
    hazards: Option<HazardReport>,
}

impl PyPlan {
    fn new(solved: Solved) -> Self {
        Self {
            run: solved.run,
            report: solved.report,
            hazards: solved.hazards,
        }
    }

    fn parameters_map(&self) -> BTreeMap<String, f64> {
        self.report.parameters.clone()
    }
}

#[pymethods]
impl PyPlan {
    /// Whether every constrained terminal component is within its tolerance.
    #[getter]
    fn converged(&self) -> bool {
        self.run.converged()
    }

    /// The generator's message when the solve did not converge (None otherwise).
    #[getter]
    fn failure(&self) -> Option<String> {
        self.run
            .failure
            .as_ref()
            .map(|f| roughtraj::error_report(f))
    }

    /// Trajectory samples: a dict of 1-D float64 arrays keyed by the CSV's column names
    /// (`t, x, y, z, roll, pitch, yaw, v_cmd, omega_cmd, v, omega`, the joints, each wheel's
    /// contact point `lf_x, lf_y, lf_z, ...`, then the hazard columns `stability_margin,
    /// clearance, joint_margin, lifted_wheels, hazard_flags, lf_gap, ...`: docs/hazards.md;
    /// NaN where a sample has no settled configuration). SI units, world frame.
    #[getter]
    fn samples<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        samples_dict(py, &self.run.solution.trajectory, self.hazards.as_ref())
    }

    /// The 2D (flat-ground) solution driven on this terrain, as `samples` (None if it could
    /// not be driven).
    #[getter]
    fn flat_samples<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.run
            .solution
            .flat_miss
            .as_ref()
            .map(|m| samples_dict(py, &m.trajectory, None))
            .transpose()
    }

    /// The report, as the CLI's `--json` prints it (a dict; `report["hazards"]` holds the
    /// worst value of each hazard measure, the vehicle's limits and their violations).
    #[getter]
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.report)
    }

    /// The solved control parameters by name (`a`, `b`, `c` in rad/s², rad/s³, rad/s⁴; `d` in
    /// m/s² when the speed is free; `t_f` in s) plus the fixed `v0` (m/s) and `omega0` (rad/s).
    #[getter]
    fn parameters(&self) -> BTreeMap<String, f64> {
        self.parameters_map()
    }

    /// Terminal error per component (`x`, `y` in m, `yaw` in rad, `omega` in rad/s, `v` in
    /// m/s; achieved − goal in the start's frame).
    #[getter]
    fn terminal_error(&self) -> BTreeMap<&'static str, f64> {
        let e = self.run.solution.error();
        Component::ALL
            .iter()
            .map(|c| (c.name(), e.of(*c)))
            .collect()
    }

    /// Accepted Newton iterations of the 3D solve.
    #[getter]
    fn iterations(&self) -> usize {
        self.run.solution.stage.iterations
    }

    /// Writes the trajectory to `path`: `.csv` (the CLI's columns) or `.json` (report + samples).
    fn to_csv(&self, path: PathBuf) -> PyResult<()> {
        self.write(&path, "csv")
    }

    /// Writes the report and samples to a `.json` file (as `roughtraj plan --out x.json`).
    fn to_json(&self, path: PathBuf) -> PyResult<()> {
        self.write(&path, "json")
    }

    /// Draws the plan with matplotlib (`pip install matplotlib`): the 2D solution driven on the
    /// terrain and the 3D solution over the terrain's height map. Returns the axes.
    #[pyo3(signature = (ax = None))]
    fn plot<'py>(
        slf: &Bound<'py, Self>,
        ax: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let module = slf.py().import("roughtraj._plot")?;
        module.call_method1("plot_plan", (slf, ax))
    }

    fn __repr__(&self) -> String {
        let p = self.parameters_map();
        let e = self.run.solution.error();
        format!(
            "Plan(converged={}, iterations={}, t_f={:.4} s, position error {:.2e} m, yaw error {:.2e} rad, {} samples)",
            if self.run.converged() {
                "True"
            } else {
                "False"
            },
            self.run.solution.stage.iterations,
            p.get("t_f").copied().unwrap_or(f64::NAN),
            e.distance(),
            e.yaw,
            self.run.solution.trajectory.samples.len()
        )
    }
}

impl PyPlan {
    fn write(&self, path: &Path, expected: &str) -> PyResult<()> {
        let ext = roughtraj_cli::plan::extension(path);
        if ext.as_deref() != Some(expected) {
            return Err(input_error(format!(
                "{}: give a .{expected} file name",
                path.display()
            )));
        }
        roughtraj_cli::plan::prepare_trajectory_with(
            &self.run.solution.trajectory,
            self.hazards.as_ref(),
            &self.report,
            path,
        )
        .and_then(|pending| pending.commit())
        .map_err(|e| pyo3::exceptions::PyOSError::new_err(e.report()))
    }
}

/// Plans trajectories for a vehicle on a terrain.
///
/// `Planner(terrain, vehicle=None, **options)`: `vehicle` defaults to Rocky 7; `options` are
/// the scenario file's `[solver]` fields (`tolerances={"x_m": 1e-3, ...}`, `max_iterations`,
/// `constraints`, `jacobian`, `speed`, ...). Thread-safe: `plan` and `plan_many` release the
/// GIL, so Python threads plan in parallel.
#[pyclass(frozen, module = "roughtraj._roughtraj", name = "Planner")]
pub struct PyPlanner {
    terrain: Py<PyTerrain>,
    vehicle: Py<PyVehicle>,
    worker: Worker,
}

#[pymethods]
impl PyPlanner {
    #[new]
    #[pyo3(signature = (terrain, vehicle = None, **options))]
    fn new(
        py: Python<'_>,
        terrain: Bound<'_, PyTerrain>,
        vehicle: Option<Bound<'_, PyVehicle>>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let options: GeneratorOptions = match options {
            Some(o) => from_py(o.as_any(), "planner options")?,
            None => GeneratorOptions::default(),
        };
        let vehicle = match vehicle {
            Some(v) => v.unbind(),
            None => Py::new(py, PyVehicle::rocky7()?)?,
        };
        let (t, v) = (terrain.get(), vehicle.get());
        let planner =
            roughtraj::Planner::new(t.terrain.clone(), v.vehicle.clone(), options.clone())
                .map_err(|e| input_error(roughtraj::error_report(&e)))?;
        let spec = t.spec().cloned().unwrap_or_else(|| match &t.recipe {
            // Reports name the terrain by its spec; a file or array terrain is reported as a
            // grid (the report's numbers do not depend on it).
            Recipe::File {
                path,
                interpolation,
            } => TerrainSpec::Grid {
                path: path.clone(),
                interpolation: *interpolation,
                edge_mode: Default::default(),
                window: None,
            },
            _ => TerrainSpec::Grid {
                path: PathBuf::from("<array>"),
                interpolation: Default::default(),
                edge_mode: Default::default(),
                window: None,
            },
        });
        let worker = Worker {
            planner,
            spec,
            vehicle_spec: v.spec.clone(),
            options,
        };
        Ok(Self {
            terrain: terrain.unbind(),
            vehicle,
            worker,
        })
    }

    /// Plans from `start` to `goal` and returns a `Plan`.
    ///
    /// `start`: dict `{x, y, yaw, v, omega}` (world frame; m, rad, m/s, rad/s) or a sequence
    /// `(x, y, yaw, v[, omega])`; `goal`: the same, relative to the start (x ahead, y to the left,
    /// yaw change, terminal v and omega). Raises `NotConvergedError` (its `plan` is the best
    /// iterate), `RoughtrajPlanError` (off the map, no guess) or `RoughtrajInputError`.
    fn plan(
        &self,
        py: Python<'_>,
        start: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
    ) -> PyResult<PyPlan> {
        let (s, _) = rows_from(start, "start", false)?;
        let (g, _) = rows_from(goal, "goal", true)?;
        let (s, g) = match (&s[..], &g[..]) {
            ([s], [g]) => (*s, *g),
            _ => {
                return Err(input_error(
                    "`plan` takes one start and one goal; use `plan_many` for batches",
                ));
            }
        };
        let mut worker = self.worker.clone();
        let solved = py
            .detach(|| {
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| worker.solve(&s, &g)))
                    .unwrap_or_else(|_| Err(Failure::PlanPanicked))
            })
            .map_err(Failure::into_err)?;
        let Some(message) = solved
            .run
            .failure
            .as_ref()
            .map(|f| roughtraj::error_report(f))
        else {
            return Ok(PyPlan::new(solved));
        };
        match solved.rejection.clone() {
            None => {
                let plan = Py::new(py, PyPlan::new(solved))?;
                let err = NotConvergedError::new_err(message);
                err.value(py).setattr("plan", plan)?;
                Err(err)
            }
            Some(r) => {
                let violations = match &solved.hazards {
                    Some(h) => to_py(py, &h.violations)?,
                    None => pyo3::types::PyList::empty(py).into_any(),
                };
                let plan = Py::new(py, PyPlan::new(solved))?;
                let err = HazardError::new_err(message);
                let value = err.value(py);
                value.setattr("plan", plan)?;
                value.setattr("sample", r.sample)?;
                value.setattr("t_s", r.t_s)?;
                value.setattr("x_m", r.x_m)?;
                value.setattr("y_m", r.y_m)?;
                value.setattr("measure", r.measure)?;
                value.setattr("value", r.value)?;
                value.setattr("limit", r.limit)?;
                value.setattr("violations", violations)?;
                Err(err)
            }
        }
    }

    /// Plans many problems in parallel (rayon, GIL released): `starts` and `goals` are lists of
    /// dicts or (N, 4|5) arrays `(x, y, yaw, v[, omega])`; a single start or goal is broadcast.
    /// `threads`: None = one per core. Every item is solved independently (no warm start), so
    /// the results do not depend on the thread count or on how a batch is split. Returns a
    /// `PlanBatch`; a failed item records its error and the rest go on.
    #[pyo3(signature = (starts, goals, threads = None))]
    fn plan_many(
        &self,
        py: Python<'_>,
        starts: &Bound<'_, PyAny>,
        goals: &Bound<'_, PyAny>,
        threads: Option<usize>,
    ) -> PyResult<PyPlanBatch> {
        let items = problems(starts, goals, None)?;
        let outcomes = py
            .detach(|| map_items(&items, threads, &self.worker, |w, (s, g)| w.solve(s, g)))
            .map_err(|e| input_error(roughtraj::error_report(&e)))?;
        PyPlanBatch::new(py, outcomes)
    }

    /// `starts`, `goals` (as for `plan_many`) checked and broadcast to two (N, 5) float64 arrays
    /// of (x, y, yaw, v, omega); `n` forces N (a single start or goal is repeated).
    #[staticmethod]
    #[pyo3(signature = (starts, goals, n = None))]
    fn _problems<'py>(
        py: Python<'py>,
        starts: &Bound<'py, PyAny>,
        goals: &Bound<'py, PyAny>,
        n: Option<usize>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let items = problems(starts, goals, n)?;
        let to_array = |pick: fn(&Problem) -> [f64; 5]| {
            let flat: Vec<f64> = items.iter().flat_map(pick).collect();
            vec_to_numpy(py, flat).call_method1("reshape", ((items.len(), 5),))
        };
        Ok((to_array(|p| p.0)?, to_array(|p| p.1)?))
    }

    /// The terrain.
    #[getter]
    fn terrain(&self, py: Python<'_>) -> Py<PyTerrain> {
        self.terrain.clone_ref(py)
    }

    /// The vehicle.
    #[getter]
    fn vehicle(&self, py: Python<'_>) -> Py<PyVehicle> {
        self.vehicle.clone_ref(py)
    }

    /// The options (every field of the scenario's `[solver]` table, defaults filled in).
    #[getter]
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.worker.options)
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let t = self.terrain.bind(py).repr()?;
        let v = self.vehicle.bind(py).repr()?;
        Ok(format!("Planner({t}, {v})"))
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let cls = py.get_type::<PyPlanner>();
        let rebuild = py.import("roughtraj._pickle")?.getattr("planner")?;
        let args = PyTuple::new(
            py,
            [
                cls.into_any(),
                self.terrain.bind(py).clone().into_any(),
                self.vehicle.bind(py).clone().into_any(),
                to_py(py, &self.worker.options)?,
            ],
        )?;
        PyTuple::new(py, [rebuild, args.into_any()])
    }
}

/// The results of `Planner.plan_many`, in input order.
///
/// Per item: `status[i]` is `"converged"`, `"not_converged"` (`plans[i]` is the best iterate),
/// `"rejected"` (converged, but refused by `reject_hazards`: `errors[i]` names the offending
/// sample) or `"error"` (`plans[i]` is None, `errors[i]` says why). Arrays: `converged`,
/// `iterations`, `position_error_m`, `arc_length_m`, `solve_time_ms`, `violations` (violated
/// hazard limits; −1 without hazards) and the dicts `parameters`, `terminal_error` and `hazards`
/// (the worst value of each hazard measure, as in the report) of (N,) arrays (NaN where an item
/// failed). `to_dict()` gives all of them
/// (not the plans) as plain picklable objects.
#[pyclass(frozen, module = "roughtraj._roughtraj", name = "PlanBatch")]
pub struct PyPlanBatch {
    plans: Vec<Option<Py<PyPlan>>>,
    status: Vec<&'static str>,
    errors: Vec<Option<String>>,
    iterations: Vec<i64>,
    position_error_m: Vec<f64>,
    arc_length_m: Vec<f64>,
    solve_time_ms: Vec<f64>,
    parameters: BTreeMap<String, Vec<f64>>,
    terminal_error: BTreeMap<&'static str, Vec<f64>>,
    /// Worst value of each hazard measure per item (NaN without hazards).
    hazards: BTreeMap<&'static str, Vec<f64>>,
    /// Violated hazard limits per item (−1 without hazards).
    violations: Vec<i64>,
}

impl PyPlanBatch {
    fn new(py: Python<'_>, outcomes: Vec<Result<Solved, Failure>>) -> PyResult<Self> {
        let n = outcomes.len();
        let names: Vec<String> = outcomes
            .iter()
            .find_map(|o| o.as_ref().ok())
            .map(|r| r.report.parameters.keys().cloned().collect())
            .unwrap_or_default();
        let mut batch = Self {
            plans: Vec::with_capacity(n),
            status: Vec::with_capacity(n),
            errors: Vec::with_capacity(n),
            iterations: Vec::with_capacity(n),
            position_error_m: Vec::with_capacity(n),
            arc_length_m: Vec::with_capacity(n),
            solve_time_ms: Vec::with_capacity(n),
            parameters: names
                .iter()
                .map(|k| (k.clone(), Vec::with_capacity(n)))
                .collect(),
            terminal_error: Component::ALL
                .iter()
                .map(|c| (c.name(), Vec::with_capacity(n)))
                .collect(),
            hazards: HazardMeasure::ALL
                .iter()
                .map(|m| (m.name(), Vec::with_capacity(n)))
                .collect(),
            violations: Vec::with_capacity(n),
        };
        for outcome in outcomes {
            match outcome {
                Ok(solved) => {
                    let status = solved.status();
                    let Solved {
                        run,
                        report,
                        hazards,
                        ..
                    } = &solved;
                    batch.status.push(status);
                    batch
                        .errors
                        .push(run.failure.as_ref().map(|f| roughtraj::error_report(f)));
                    for m in HazardMeasure::ALL {
                        let worst = hazards
                            .as_ref()
                            .and_then(|h| h.summary(m))
                            .and_then(|s| s.worst)
                            .map_or(f64::NAN, |w| w.value);
                        if let Some(v) = batch.hazards.get_mut(m.name()) {
                            v.push(worst);
                        }
                    }
                    batch
                        .violations
                        .push(hazards.as_ref().map_or(-1, |h| h.violations.len() as i64));
                    batch.iterations.push(report.solve.iterations as i64);
                    batch.position_error_m.push(report.position_error_m);
                    batch.arc_length_m.push(report.arc_length_m);
                    batch.solve_time_ms.push(report.solve_time_ms);
                    for (k, v) in &mut batch.parameters {
                        v.push(report.parameters.get(k).copied().unwrap_or(f64::NAN));
                    }
                    let e = run.solution.error();
                    for c in Component::ALL.iter() {
                        if let Some(v) = batch.terminal_error.get_mut(c.name()) {
                            v.push(e.of(*c));
                        }
                    }
                    batch.plans.push(Some(Py::new(py, PyPlan::new(solved))?));
                }
                Err(failure) => {
                    batch.status.push("error");
                    batch.errors.push(Some(failure.message()));
                    batch.iterations.push(-1);
                    batch.violations.push(-1);
                    for v in [
                        &mut batch.position_error_m,
                        &mut batch.arc_length_m,
                        &mut batch.solve_time_ms,
                    ] {
                        v.push(f64::NAN);
                    }
                    for v in batch
                        .parameters
                        .values_mut()
                        .chain(batch.terminal_error.values_mut())
                        .chain(batch.hazards.values_mut())
                    {
                        v.push(f64::NAN);
                    }
                    batch.plans.push(None);
                }
            }
        }
        Ok(batch)
    }
}

fn columns_dict<'py, K: pyo3::IntoPyObject<'py> + Clone>(
    py: Python<'py>,
    columns: &BTreeMap<K, Vec<f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in columns {
        d.set_item(k.clone(), vec_to_numpy(py, v.clone()))?;
    }
    Ok(d)
}

#[pymethods]
impl PyPlanBatch {
    /// The plans (None where an item failed before producing one).
    #[getter]
    fn plans(&self, py: Python<'_>) -> Vec<Option<Py<PyPlan>>> {
        self.plans
            .iter()
            .map(|p| p.as_ref().map(|p| p.clone_ref(py)))
            .collect()
    }

    /// Per-item status: `"converged"`, `"not_converged"` or `"error"`.
    #[getter]
    fn status(&self) -> Vec<&'static str> {
        self.status.clone()
    }

    /// Per-item error message (None for converged items).
    #[getter]
    fn errors(&self) -> Vec<Option<String>> {
        self.errors.clone()
    }

    /// (N,) bool array: converged items.
    #[getter]
    fn converged<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let v: Vec<bool> = self.status.iter().map(|s| *s == "converged").collect();
        numpy::PyArray1::from_vec(py, v).into_any()
    }

    /// (N,) int64 array: Newton iterations of the 3D solve (−1 for errors).
    #[getter]
    fn iterations<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        numpy::PyArray1::from_vec(py, self.iterations.clone()).into_any()
    }

    /// (N,) array: terminal position error, m.
    #[getter]
    fn position_error_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vec_to_numpy(py, self.position_error_m.clone())
    }

    /// (N,) array: arc length of each trajectory, m.
    #[getter]
    fn arc_length_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vec_to_numpy(py, self.arc_length_m.clone())
    }

    /// (N,) array: wall-clock time of each solve, ms.
    #[getter]
    fn solve_time_ms<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vec_to_numpy(py, self.solve_time_ms.clone())
    }

    /// Control parameters by name → (N,) arrays.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        columns_dict(py, &self.parameters)
    }

    /// Terminal error by component → (N,) arrays.
    #[getter]
    fn terminal_error<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        columns_dict(py, &self.terminal_error)
    }

    /// Worst value of each hazard measure (`roll`, `pitch` as magnitudes, `stability_margin`,
    /// `joint_margin` in rad; `clearance` in m; `lifted_wheels`) → (N,) arrays (NaN without
    /// hazards).
    #[getter]
    fn hazards<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        columns_dict(py, &self.hazards)
    }

    /// (N,) int64 array: number of hazard limits each trajectory violates (−1 without hazards).
    #[getter]
    fn violations<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        numpy::PyArray1::from_vec(py, self.violations.clone()).into_any()
    }

    /// Everything but the plans, as plain (picklable) Python objects.
    fn to_dict<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(slf.py());
        for key in [
            "status",
            "errors",
            "converged",
            "iterations",
            "position_error_m",
            "arc_length_m",
            "solve_time_ms",
            "parameters",
            "terminal_error",
            "hazards",
            "violations",
        ] {
            d.set_item(key, slf.getattr(key)?)?;
        }
        Ok(d)
    }

    fn __len__(&self) -> usize {
        self.status.len()
    }

    fn __getitem__(&self, py: Python<'_>, index: isize) -> PyResult<Option<Py<PyPlan>>> {
        let n = self.plans.len() as isize;
        let k = if index < 0 { index + n } else { index };
        if !(0..n).contains(&k) {
            return Err(pyo3::exceptions::PyIndexError::new_err(format!(
                "PlanBatch index {index} out of range for {n} items"
            )));
        }
        Ok(self.plans[k as usize].as_ref().map(|p| p.clone_ref(py)))
    }

    fn __repr__(&self) -> String {
        let count = |s: &str| self.status.iter().filter(|x| **x == s).count();
        format!(
            "PlanBatch({} items: {} converged, {} not converged, {} rejected, {} errors)",
            self.status.len(),
            count("converged"),
            count("not_converged"),
            count("rejected"),
            count("error")
        )
    }
}

/// A scenario file (TOML or JSON): terrain, vehicle, start, goal, solver options.
#[pyclass(frozen, module = "roughtraj._roughtraj", name = "Scenario")]
pub struct PyScenario {
    scenario: Scenario,
    base_dir: PathBuf,
}

#[pymethods]
impl PyScenario {
    /// Reads a `.toml` or `.json` scenario (grid paths relative to the file).
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let scenario =
            Scenario::from_path(&path).map_err(|e| input_error(roughtraj::error_report(&e)))?;
        let base_dir = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        let base_dir = std::path::absolute(&base_dir).unwrap_or(base_dir);
        Ok(Self { scenario, base_dir })
    }

    /// The paper's §6.1 crater example (the CLI's `roughtraj demo`).
    #[staticmethod]
    fn crater_demo() -> Self {
        Self {
            scenario: Scenario::crater_demo(),
            base_dir: PathBuf::from("."),
        }
    }

    /// The terrain.
    #[getter]
    fn terrain(&self, py: Python<'_>) -> PyResult<PyTerrain> {
        let spec = to_py(py, &self.scenario.terrain)?;
        PyTerrain::from_spec_in(&spec, &self.base_dir)
    }

    /// The vehicle.
    #[getter]
    fn vehicle(&self) -> PyResult<PyVehicle> {
        PyVehicle::from_vehicle_spec(self.scenario.vehicle.clone())
    }

    /// The start (dict; world frame).
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.scenario.start)
    }

    /// The goal (dict; relative to the start).
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.scenario.goal)
    }

    /// The solver options (dict).
    #[getter]
    fn options<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.scenario.solver)
    }

    /// A `Planner` for this scenario's terrain, vehicle and options.
    fn planner(&self, py: Python<'_>) -> PyResult<PyPlanner> {
        let terrain = Bound::new(py, self.terrain(py)?)?;
        let vehicle = Bound::new(py, self.vehicle()?)?;
        let options = self.options(py)?;
        let options = options
            .cast_into::<PyDict>()
            .map_err(|e| input_error(e.to_string()))?;
        PyPlanner::new(py, terrain, Some(vehicle), Some(&options))
    }

    /// Plans this scenario's start → goal.
    fn plan(&self, py: Python<'_>) -> PyResult<PyPlan> {
        let planner = self.planner(py)?;
        planner.plan(py, &self.start(py)?, &self.goal(py)?)
    }

    fn __repr__(&self) -> String {
        let text = self.scenario.to_toml_string().unwrap_or_default();
        format!("Scenario(<<<\n{text}>>>)")
    }
}

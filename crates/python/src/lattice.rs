//! `roughtraj.LatticeProblem`, `LatticeResult` and `LookupTable`: the lattice crate's motion
//! primitives, terrain-aware primitive sets and lookup tables (the CLI's `roughtraj lattice`),
//! with the same files as outputs and numpy columns for analysis.

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use roughtraj_lattice::{
    Lattice, LatticeProblem, LatticeSpec, Lut, NoProgress, RunOutput, Shard, ShardFile, TerrainSet,
    output,
};

use crate::convert::{from_py, to_py, vec_to_numpy};
use crate::errors::LatticeError;

fn lattice_error(e: impl std::fmt::Display) -> PyErr {
    LatticeError::new_err(e.to_string())
}

/// A `LatticeError` exception for a lattice error, its chain of causes walked.
fn lattice_failure(e: roughtraj_lattice::LatticeError) -> PyErr {
    LatticeError::new_err(roughtraj::error_report(&e))
}

/// Runs `f` outside the GIL on `threads` rayon threads (None = one per core), catching a panic.
fn detached<R: Send>(
    py: Python<'_>,
    threads: Option<usize>,
    f: impl FnOnce() -> Result<R, roughtraj_lattice::LatticeError> + Send,
) -> PyResult<R> {
    if threads == Some(0) {
        return Err(crate::convert::input_error(
            "`threads` must be at least 1 (or None for one per core)",
        ));
    }
    let outcome = py.detach(|| {
        // The lattice error crosses threads as its message (it is what Python shows).
        let run = || {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                f().map_err(|e| roughtraj::error_report(&e))
            }))
            .map_err(|_| {
                "internal error (please report it): the lattice solver panicked".to_string()
            })
        };
        match threads {
            None => run(),
            Some(n) => rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| format!("cannot start {n} threads: {e}"))
                .and_then(|pool| pool.install(run)),
        }
    });
    match outcome {
        Ok(Ok(r)) => Ok(r),
        Ok(Err(e)) => Err(lattice_error(e)),
        Err(message) => Err(crate::convert::plan_error(message)),
    }
}

/// A CSV table (header + rows) as a dict of columns: float64 arrays for numeric columns (an
/// empty cell is NaN), lists of str otherwise.
fn csv_columns<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyDict>> {
    let mut reader = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = reader
        .headers()
        .map_err(lattice_error)?
        .iter()
        .map(str::to_string)
        .collect();
    let mut cells: Vec<Vec<String>> = vec![Vec::new(); header.len()];
    for record in reader.records() {
        let record = record.map_err(lattice_error)?;
        for (column, value) in cells.iter_mut().zip(record.iter()) {
            column.push(value.to_string());
        }
    }
    let dict = PyDict::new(py);
    for (name, values) in header.iter().zip(cells) {
        let numbers: Option<Vec<f64>> = values
            .iter()
            .map(|v| {
                if v.is_empty() {
                    Some(f64::NAN)
                } else {
                    v.parse::<f64>().ok()
                }
            })
            .collect();
        match numbers {
            Some(n) if values.iter().any(|v| !v.is_empty()) || values.is_empty() => {
                dict.set_item(name, vec_to_numpy(py, n))?;
            }
            _ => dict.set_item(name, values)?,
        }
    }
    Ok(dict)
}

/// A lattice problem: a lattice spec (the `roughtraj lattice` file: grid, headings, ends,
/// filters, motion, vehicle, optional terrain and region, optional `[lut]` axes) with its
/// vehicle and models built and checked. Immutable and picklable (it pickles as its spec).
#[pyclass(frozen, module = "roughtraj._roughtraj", name = "LatticeProblem")]
pub struct PyLatticeProblem {
    problem: LatticeProblem,
    base_dir: PathBuf,
}

#[pymethods]
impl PyLatticeProblem {
    /// A problem from a spec dict (the TOML file's tables as dicts); terrain files and vehicle
    /// files relative to `base_dir` (default: the working directory).
    #[staticmethod]
    #[pyo3(signature = (spec, base_dir = None))]
    fn from_spec(spec: &Bound<'_, PyAny>, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let spec: LatticeSpec = from_py(spec, "lattice spec")?;
        spec.validate().map_err(lattice_failure)?;
        let base_dir = base_dir.unwrap_or_else(|| PathBuf::from("."));
        let base_dir = std::path::absolute(&base_dir).unwrap_or(base_dir);
        let problem = LatticeProblem::new(spec, &base_dir).map_err(lattice_failure)?;
        Ok(Self { problem, base_dir })
    }

    /// A problem from a `.toml` or `.json` spec file (paths in it relative to the file).
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let spec = LatticeSpec::from_path(&path).map_err(lattice_failure)?;
        let base_dir = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        let base_dir = std::path::absolute(&base_dir).unwrap_or(base_dir);
        let problem = LatticeProblem::new(spec, &base_dir).map_err(lattice_failure)?;
        Ok(Self { problem, base_dir })
    }

    /// The spec (every field, defaults filled in).
    #[getter]
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, self.problem.spec())
    }

    /// The heading angles, rad, in [0, 2π).
    #[getter]
    fn headings<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vec_to_numpy(py, self.problem.headings().angles().to_vec())
    }

    /// Whether the spec has a terrain (a terrain-aware set) rather than flat ground.
    #[getter]
    fn has_terrain(&self) -> bool {
        self.problem.spec().terrain.is_some()
    }

    /// Number of flat solves (the jobs a flat run shards; a terrain run shards its 3D solves).
    #[getter]
    fn flat_jobs(&self) -> usize {
        self.problem.flat_jobs().len()
    }

    /// Solves the lattice (rayon, GIL released; `threads` None = one per core; the result does
    /// not depend on it): a flat lattice, or a terrain-aware set when the spec has a terrain.
    /// `shard=(i, n)` (or `"i/n"`) solves only part i of n and returns a shard (`kind ==
    /// "shard"`) for `merge`. Raises `LatticeError` (no feasible primitive for a heading, a
    /// failed symmetry check).
    #[pyo3(signature = (shard = None, threads = None))]
    fn run(
        &self,
        py: Python<'_>,
        shard: Option<&Bound<'_, PyAny>>,
        threads: Option<usize>,
    ) -> PyResult<PyLatticeResult> {
        let shard = match shard {
            None => Shard::ALL,
            Some(s) if s.is_none() => Shard::ALL,
            Some(s) => match s.extract::<String>() {
                Ok(text) => Shard::parse(&text).map_err(lattice_error)?,
                Err(_) => {
                    let (index, count): (usize, usize) = s.extract().map_err(|_| {
                        crate::convert::input_error(
                            "`shard` must be (index, count) or \"index/count\", e.g. (0, 2)",
                        )
                    })?;
                    Shard::parse(&format!("{index}/{count}")).map_err(lattice_error)?
                }
            },
        };
        let problem = &self.problem;
        let output = detached(py, threads, || {
            roughtraj_lattice::run(problem, shard, &NoProgress)
        })?;
        Ok(PyLatticeResult {
            output,
            spec: self.problem.spec().clone(),
        })
    }

    /// Merges the shards of one run (`LatticeResult`s of kind `"shard"`, shard-file JSON
    /// strings, or paths of shard files written by `roughtraj lattice --shard`) into the result
    /// an unsharded run gives, bit for bit.
    #[pyo3(signature = (shards, threads = None))]
    fn merge(
        &self,
        py: Python<'_>,
        shards: &Bound<'_, PyAny>,
        threads: Option<usize>,
    ) -> PyResult<PyLatticeResult> {
        let mut files = Vec::new();
        for item in shards.try_iter()? {
            let item = item?;
            if let Ok(result) = item.cast::<PyLatticeResult>() {
                match &result.get().output {
                    RunOutput::Shard(file) => files.push((**file).clone()),
                    _ => {
                        return Err(lattice_error(
                            "shards: a whole lattice was given where a shard was expected; pass the results of run(shard=...)",
                        ));
                    }
                }
                continue;
            }
            let text: String = if let Ok(path) = item.extract::<PathBuf>()
                && !item.is_instance_of::<pyo3::types::PyString>()
            {
                read_text(&path)?
            } else {
                let s: String = item.extract().map_err(|_| {
                    crate::convert::input_error(
                        "`shards` must hold LatticeResults, shard JSON strings or paths",
                    )
                })?;
                if s.trim_start().starts_with('{') {
                    s
                } else {
                    read_text(Path::new(&s))?
                }
            };
            let file: ShardFile = serde_json::from_str(&text)
                .map_err(|e| lattice_error(format!("shards: not a shard file: {e}")))?;
            files.push(file);
        }
        let problem = &self.problem;
        let output = detached(py, threads, || {
            roughtraj_lattice::merge(problem, &files, &NoProgress)
        })?;
        Ok(PyLatticeResult {
            output,
            spec: self.problem.spec().clone(),
        })
    }

    /// Builds the lookup table over the spec's `[lut]` axes (the CLI's `--format lut`; flat
    /// ground only), GIL released.
    #[pyo3(signature = (threads = None))]
    fn lookup_table(&self, py: Python<'_>, threads: Option<usize>) -> PyResult<PyLookupTable> {
        if self.problem.spec().terrain.is_some() {
            return Err(lattice_error(
                "a lookup table holds flat-ground solutions; remove `terrain` and `region` from the spec",
            ));
        }
        let problem = &self.problem;
        let table = detached(py, threads, || Lut::build(problem, &NoProgress))?;
        Ok(PyLookupTable { table })
    }

    fn __repr__(&self) -> String {
        let spec = self.problem.spec();
        format!(
            "LatticeProblem({} headings, {} m grid, {} flat solves, {})",
            self.problem.headings().len(),
            spec.grid.resolution_m,
            self.problem.flat_jobs().len(),
            if spec.terrain.is_some() {
                "on terrain"
            } else {
                "flat ground"
            }
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let ctor = py.get_type::<PyLatticeProblem>().getattr("from_spec")?;
        let args = PyTuple::new(
            py,
            [
                to_py(py, self.problem.spec())?,
                self.base_dir.clone().into_pyobject(py)?.into_any(),
            ],
        )?;
        PyTuple::new(py, [ctor, args.into_any()])
    }
}

fn read_text(path: &Path) -> PyResult<String> {
    std::fs::read_to_string(path)
        .map_err(|e| crate::convert::input_error(format!("cannot read {}: {e}", path.display())))
}

/// The result of `LatticeProblem.run` or `.merge`: a flat lattice (`kind == "flat"`), a
/// terrain-aware set (`"terrain"`) or one shard's part (`"shard"`). Shards pickle (as their
/// shard file); a whole result is sent as its `to_json()` text.
#[pyclass(frozen, module = "roughtraj._roughtraj", name = "LatticeResult")]
pub struct PyLatticeResult {
    output: RunOutput,
    spec: LatticeSpec,
}

impl PyLatticeResult {
    fn lattice(&self) -> PyResult<&Lattice> {
        match &self.output {
            RunOutput::Flat(l) => Ok(l),
            RunOutput::Terrain(set) => Ok(&set.lattice),
            RunOutput::Shard(_) => Err(lattice_error(
                "a shard holds part of the solves, not a lattice; merge the shards first",
            )),
        }
    }

    fn terrain_set(&self) -> Option<&TerrainSet> {
        match &self.output {
            RunOutput::Terrain(set) => Some(set),
            _ => None,
        }
    }

    /// The file text in `format` (nav2, sbpl, csv, json), as the CLI writes it.
    fn text(&self, format: &str, date: Option<String>) -> PyResult<String> {
        if let RunOutput::Shard(file) = &self.output {
            return match format {
                "json" => serde_json::to_string(file).map_err(lattice_error),
                _ => Err(lattice_error(
                    "a shard is written as json (the shard file); merge the shards for the other formats",
                )),
            };
        }
        let lattice = self.lattice()?;
        let set = self.terrain_set();
        let flat_only = |name: &str| {
            lattice_error(format!(
                "{name} is a flat-ground format; a terrain set is written as csv or json (remove the terrain for a planner file)"
            ))
        };
        match (format, set) {
            ("nav2", None) => {
                output::nav2_json(lattice, &date.unwrap_or_else(roughtraj_cli::lattice::today))
            }
            ("sbpl", None) => output::sbpl_mprim(lattice),
            ("nav2" | "sbpl", Some(_)) => return Err(flat_only(format)),
            ("csv", None) => output::flat_csv(lattice),
            ("csv", Some(set)) => output::terrain_csv(set),
            ("json", set) => output::json(&self.spec, lattice, set),
            _ => {
                return Err(crate::convert::input_error(format!(
                    "unknown lattice format {format:?}; use \"nav2\", \"sbpl\", \"csv\" or \"json\""
                )));
            }
        }
        .map_err(lattice_error)
    }
}

#[pymethods]
impl PyLatticeResult {
    /// `"flat"`, `"terrain"` or `"shard"`.
    #[getter]
    fn kind(&self) -> &'static str {
        match &self.output {
            RunOutput::Flat(_) => "flat",
            RunOutput::Terrain(_) => "terrain",
            RunOutput::Shard(_) => "shard",
        }
    }

    /// The primitives, one entry per primitive, keyed by the CLI's flat CSV columns
    /// (`trajectory_id, start_angle_index, end_angle_index, dx_cells, ...`): float64 arrays for
    /// numbers, lists of str otherwise.
    #[getter]
    fn primitives<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let text = output::flat_csv(self.lattice()?).map_err(lattice_error)?;
        csv_columns(py, &text)
    }

    /// Each primitive's poses relative to its start, about one cell apart (start left out, the
    /// last one the end state on the grid): a list of (M, 3) float64 arrays (x m, y m, yaw rad).
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let lattice = self.lattice()?;
        let arrays = lattice
            .primitives
            .iter()
            .map(|p| {
                let flat: Vec<f64> = p.poses.iter().flatten().copied().collect();
                vec_to_numpy(py, flat).call_method1("reshape", ((p.poses.len(), 3),))
            })
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, arrays)
    }

    /// The terrain-aware rows (one per start cell and primitive), keyed by the CLI's terrain
    /// CSV columns; None for a flat lattice.
    #[getter]
    fn rows<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.terrain_set()
            .map(|set| {
                let text = output::terrain_csv(set).map_err(lattice_error)?;
                csv_columns(py, &text)
            })
            .transpose()
    }

    /// The heading angles, rad.
    #[getter]
    fn headings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(vec_to_numpy(py, self.lattice()?.heading_angles.clone()))
    }

    /// Counts of the build (solved, converged, feasible, kept, mirrored, max deviation).
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.lattice()?.stats)
    }

    /// Nav2 Smac State Lattice JSON (flat only); `date` (YYYY-MM-DD) defaults to today, UTC
    /// (`SOURCE_DATE_EPOCH` overrides the clock, as for the CLI).
    #[pyo3(signature = (date = None))]
    fn to_nav2(&self, date: Option<String>) -> PyResult<String> {
        self.text("nav2", date)
    }

    /// SBPL `.mprim` text (flat only).
    fn to_sbpl(&self) -> PyResult<String> {
        self.text("sbpl", None)
    }

    /// Our CSV (one row per primitive, or per start cell and primitive on terrain).
    fn to_csv(&self) -> PyResult<String> {
        self.text("csv", None)
    }

    /// Our JSON (spec, primitives with poses and controls, terrain rows with paths), or the
    /// shard file for a shard.
    fn to_json(&self) -> PyResult<String> {
        self.text("json", None)
    }

    /// Writes the result as `roughtraj lattice --out path` does: the format from `format` or
    /// from the extension (`.mprim` SBPL, `.csv` ours, `.json` Nav2 on flat ground and ours on
    /// terrain or for a shard).
    #[pyo3(signature = (path, format = None, date = None))]
    fn write(&self, path: PathBuf, format: Option<String>, date: Option<String>) -> PyResult<()> {
        let ext = roughtraj_cli::plan::extension(&path);
        let format = match (format, ext.as_deref()) {
            (Some(f), _) => f,
            (None, Some("mprim")) => "sbpl".to_string(),
            (None, Some("csv")) => "csv".to_string(),
            (None, Some("json")) if matches!(self.output, RunOutput::Flat(_)) => "nav2".to_string(),
            (None, Some("json")) => "json".to_string(),
            _ => {
                return Err(crate::convert::input_error(format!(
                    "{}: give a .json (nav2 or ours), .mprim (sbpl) or .csv file name, or a format",
                    path.display()
                )));
            }
        };
        let text = self.text(&format, date)?;
        std::fs::write(&path, text).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!("cannot write {}: {e}", path.display()))
        })
    }

    fn __len__(&self) -> usize {
        match &self.output {
            RunOutput::Flat(l) => l.primitives.len(),
            RunOutput::Terrain(set) => set.rows.len(),
            RunOutput::Shard(file) => file.flat.len() + file.terrain.len(),
        }
    }

    fn __repr__(&self) -> String {
        match &self.output {
            RunOutput::Flat(l) => format!(
                "LatticeResult(flat: {} primitives over {} headings, {} m grid, {})",
                l.primitives.len(),
                l.heading_angles.len(),
                l.resolution_m,
                l.vehicle
            ),
            RunOutput::Terrain(set) => format!(
                "LatticeResult(terrain: {} rows, {} feasible, from {} flat primitives)",
                set.rows.len(),
                set.rows.iter().filter(|r| r.feasible).count(),
                set.lattice.primitives.len()
            ),
            RunOutput::Shard(file) => format!(
                "LatticeResult(shard {}/{}: {} of {} jobs)",
                file.shard.index,
                file.shard.count,
                file.flat.len() + file.terrain.len(),
                file.jobs
            ),
        }
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        // A shard pickles as its shard file (exact floats, what a Dask task returns); a whole
        // lattice's statistics may hold NaN, which its JSON writes as null and cannot read back.
        let py = slf.py();
        let this = slf.get();
        let RunOutput::Shard(file) = &this.output else {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "a whole LatticeResult does not pickle; send to_json() (or the shards, which do) instead",
            ));
        };
        let payload = serde_json::to_string(file).map_err(lattice_error)?;
        let spec = serde_json::to_string(&this.spec).map_err(lattice_error)?;
        let ctor = py
            .get_type::<PyLatticeResult>()
            .getattr("_shard_from_json")?;
        let args = PyTuple::new(py, [payload, spec])?;
        PyTuple::new(py, [ctor, args.into_any()])
    }

    /// Rebuilds a shard from `__reduce__`'s JSON (floats round-trip exactly).
    #[staticmethod]
    fn _shard_from_json(payload: &str, spec: &str) -> PyResult<Self> {
        let file: ShardFile = serde_json::from_str(payload).map_err(lattice_error)?;
        let spec = serde_json::from_str(spec).map_err(lattice_error)?;
        Ok(Self {
            output: RunOutput::Shard(Box::new(file)),
            spec,
        })
    }
}

/// A lookup table of solved flat goals over (x, y, yaw, v0, ω0) (`LatticeProblem.lookup_table`,
/// the CLI's `--format lut`): seeds for `roughtraj plan --lut`.
#[pyclass(frozen, module = "roughtraj._roughtraj", name = "LookupTable")]
pub struct PyLookupTable {
    table: Lut,
}

#[pymethods]
impl PyLookupTable {
    /// Reads a table written by `to_json` or `roughtraj lattice --format lut`.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let table = Lut::from_path(&path).map_err(lattice_error)?;
        Ok(Self { table })
    }

    /// The nodes, keyed by the CLI's table CSV columns (`cell, x_m, y_m, yaw_rad,
    /// start_speed_m_s, start_yaw_rate_rad_s, status, source, from, iterations`, then the
    /// parameters; NaN where a node failed).
    #[getter]
    fn nodes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let text = self.table.to_csv().map_err(lattice_error)?;
        csv_columns(py, &text)
    }

    /// Names of the solved parameters (`omega_1_rad_s2`, …, `t_f_s`).
    #[getter]
    fn parameters(&self) -> Vec<String> {
        self.table.parameters.clone()
    }

    /// Counts of the build (nodes, converged, by continuation, by the mirror, symmetry checks).
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.table.stats)
    }

    /// The table's JSON (the `--format lut` file).
    fn to_json(&self) -> PyResult<String> {
        self.table.to_json().map_err(lattice_error)
    }

    /// The table's CSV (one row per node).
    fn to_csv(&self) -> PyResult<String> {
        self.table.to_csv().map_err(lattice_error)
    }

    /// Writes `path`: CSV for a `.csv` name, the JSON table otherwise (as the CLI does).
    fn write(&self, path: PathBuf) -> PyResult<()> {
        let text = if roughtraj_cli::plan::extension(&path).as_deref() == Some("csv") {
            self.to_csv()?
        } else {
            self.to_json()?
        };
        std::fs::write(&path, text).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!("cannot write {}: {e}", path.display()))
        })
    }

    fn __len__(&self) -> usize {
        self.table.cells.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "LookupTable({} nodes for {}, {} converged)",
            self.table.stats.cells, self.table.vehicle, self.table.stats.converged
        )
    }
}

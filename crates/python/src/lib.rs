//! roughtraj-python: the `roughtraj` Python package's native module (`roughtraj._roughtraj`).
//!
//! Thin PyO3 (abi3) bindings over the `roughtraj` facade: every spec (terrain, vehicle, solver
//! options, start, goal) crosses the boundary as a plain Python dict deserialised by the Rust
//! library's own serde types, so a field added in Rust is available in Python with no binding
//! code; reports, CSV files and column names are the CLI's (`roughtraj_cli::plan`, `::table`).
//!
//! - `Terrain.from_spec(dict)`, `.from_file(path)`, `.from_array(heights, cellsize, origin)`;
//!   `terrain.height(x, y)`, `terrain.sample(xs, ys)`;
//! - `Vehicle.preset("rocky7", **fields)`, `Vehicle.from_file(path)`;
//! - `Planner(terrain, vehicle, **options).plan(start, goal) -> Plan`, `.plan_many(...)`;
//! - `settle(terrain, vehicle, poses)`;
//! - `LatticeProblem.from_file(path)` / `.from_spec(dict)` → `.run(shard=None)` (a
//!   `LatticeResult`: Nav2 / SBPL / CSV / JSON text, primitives as numpy columns), `.merge`,
//!   `.lookup_table()`;
//! - exceptions `RoughtrajInputError(ValueError)`, `RoughtrajPlanError(RuntimeError)`,
//!   `NotConvergedError(RoughtrajPlanError)` with the best plan as `err.plan`,
//!   `HazardError(RoughtrajPlanError)` (a plan refused by `reject_hazards`, with the offending
//!   sample), `LatticeError(RoughtrajInputError)`.
//!
//! Batch calls release the GIL and run on rayon; every solve is independent of the others, so
//! results are bit-identical whatever the thread count or the split of a batch (which is what
//! `roughtraj.distributed` relies on). No Rust panic reaches the interpreter: PyO3 turns one
//! into `PanicException`, and batch items catch their own and report an internal error.
//!
//! The Python API, its docstrings and type stubs are in `python/roughtraj/`; its tests are the
//! pytest suite in `tests/` (`cargo xtask test` builds the module and runs them), e.g.:
//!
//! ```python
//! import roughtraj as rt
//! terrain = rt.Terrain.from_spec({"kind": "crater", "cx": 1.0, "cy": 0.5, "radius": 4.5,
//!                                 "depth": 1.5, "rim_height": 0.4, "rim_width": 1.0})
//! plan = rt.Planner(terrain, rt.Vehicle.preset("rocky7")).plan(
//!     {"x": 0, "y": 0, "yaw": 0, "v": 1.0}, {"x": 3.0, "y": 5.0, "yaw": 1.0, "v": 1.0})
//! print(plan.iterations, plan.parameters["t_f"], plan.samples["z"].min())
//! ```

mod convert;
mod errors;
mod lattice;
mod parallel;
mod planner;
mod settle;
mod terrain;
mod vehicle;

use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _roughtraj(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<terrain::PyTerrain>()?;
    m.add_class::<vehicle::PyVehicle>()?;
    m.add_class::<planner::PyPlanner>()?;
    m.add_class::<planner::PyPlan>()?;
    m.add_class::<planner::PyPlanBatch>()?;
    m.add_class::<planner::PyScenario>()?;
    m.add_class::<settle::PySettleBatch>()?;
    m.add_class::<lattice::PyLatticeProblem>()?;
    m.add_class::<lattice::PyLatticeResult>()?;
    m.add_class::<lattice::PyLookupTable>()?;
    m.add_function(wrap_pyfunction!(settle::settle, m)?)?;
    m.add(
        "RoughtrajInputError",
        py.get_type::<errors::RoughtrajInputError>(),
    )?;
    m.add(
        "RoughtrajPlanError",
        py.get_type::<errors::RoughtrajPlanError>(),
    )?;
    m.add(
        "NotConvergedError",
        py.get_type::<errors::NotConvergedError>(),
    )?;
    m.add("HazardError", py.get_type::<errors::HazardError>())?;
    m.add("LatticeError", py.get_type::<errors::LatticeError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

//! The Python exceptions of roughtraj.
//!
//! - `RoughtrajInputError(ValueError)`: bad input (a spec field, an array's shape or dtype, a
//!   non-finite number, an unreadable file); the message is the Rust library's.
//! - `RoughtrajPlanError(RuntimeError)`: a plan that could not be computed at all (the start is
//!   off the map, no initial guess, ...).
//! - `NotConvergedError(RoughtrajPlanError)`: the solve ran but missed a tolerance; its `plan`
//!   attribute is the best iterate (a `Plan`, with `converged == False`).
//! - `HazardError(RoughtrajPlanError)`: `reject_hazards` refused a converged plan that violates
//!   the vehicle's hazard limits; its attributes name the first offending sample (`sample`,
//!   `t_s`, `x_m`, `y_m`, `measure`, `value`, `limit`), every `violation`, and the `plan`.
//! - `LatticeError(RoughtrajInputError)`: a lattice or lookup-table spec that cannot be built.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};

create_exception!(
    _roughtraj,
    RoughtrajInputError,
    PyValueError,
    "Bad input to roughtraj (a spec field, an array's shape or dtype, a non-finite number, an unreadable file). The message says what to change."
);
create_exception!(
    _roughtraj,
    RoughtrajPlanError,
    PyRuntimeError,
    "A plan could not be computed (the start or goal is off the map, no initial guess, the forward model failed)."
);
create_exception!(
    _roughtraj,
    NotConvergedError,
    RoughtrajPlanError,
    "The solve did not reach every tolerance. `err.plan` is the best iterate (a Plan with converged == False)."
);
create_exception!(
    _roughtraj,
    HazardError,
    RoughtrajPlanError,
    "`reject_hazards` refused a plan that violates the vehicle's hazard limits (or whose hazards cannot be evaluated). `err.sample`, `err.t_s`, `err.x_m`, `err.y_m`, `err.measure`, `err.value`, `err.limit` name the first violating sample along the trajectory (None when the hazards could not be evaluated); `err.violations` lists every violated limit; `err.plan` is the refused plan."
);
create_exception!(
    _roughtraj,
    LatticeError,
    RoughtrajInputError,
    "A lattice or lookup-table spec that cannot be built or solved (a bad field, a heading without a feasible primitive, a failed symmetry check, mismatched shard files). The message says what to change."
);

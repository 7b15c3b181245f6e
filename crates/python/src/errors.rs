//! The Python exceptions of roughtraj.
//!
//! - `RoughtrajInputError(ValueError)`: bad input (a spec field, an array's shape or dtype, a
//!   non-finite number, an unreadable file); the message is the Rust library's.
//! - `RoughtrajPlanError(RuntimeError)`: a plan that could not be computed at all (the start is
//!   off the map, no initial guess, ...).
//! - `NotConvergedError(RoughtrajPlanError)`: the solve ran but missed a tolerance; its `plan`
//!   attribute is the best iterate (a `Plan`, with `converged == False`).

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

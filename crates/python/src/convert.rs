//! Conversions at the FFI boundary: Python objects ⇄ serde types (through JSON, so every serde
//! field of the Rust library is reachable from Python without binding code), numpy arrays ⇄
//! `Vec<f64>`, and the typed exceptions.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::errors::{RoughtrajInputError, RoughtrajPlanError};

/// A `RoughtrajInputError` (a `ValueError`) with `message`.
pub fn input_error(message: impl Into<String>) -> PyErr {
    RoughtrajInputError::new_err(message.into())
}

/// A `RoughtrajPlanError` (a `RuntimeError`) with `message`.
pub fn plan_error(message: impl Into<String>) -> PyErr {
    RoughtrajPlanError::new_err(message.into())
}

/// Deserialises a Python value (dict, list, str, number; numpy scalars are floats) into `T`, as
/// if it had been written in a scenario file. `what` names it in error messages.
pub fn from_py<T: DeserializeOwned>(value: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    let json = value.py().import("json")?;
    let kwargs = PyDict::new(value.py());
    kwargs.set_item("allow_nan", false)?;
    let text: String = json
        .call_method("dumps", (value,), Some(&kwargs))
        .map_err(|e| {
            input_error(format!(
                "{what}: cannot read {}: {e} (give plain numbers, strings, lists and dicts; numbers must be finite)",
                describe(value)
            ))
        })?
        .extract()?;
    // serde_path_to_error names the failing field (`tolerances.x_m: invalid type ...`).
    let mut de = serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        let message = strip_position(&inner);
        if path == "." || path.is_empty() {
            input_error(format!("{what}: {message}"))
        } else {
            input_error(format!("{what}: `{path}`: {message}"))
        }
    })
}

/// serde_json's message without its " at line 1 column 40" suffix (the JSON is ours, not the
/// user's, so the position means nothing to them).
fn strip_position(e: &serde_json::Error) -> String {
    let text = e.to_string();
    match text.rfind(" at line ") {
        Some(k) => text[..k].to_string(),
        None => text,
    }
}

/// Serialises `value` into plain Python objects (dicts, lists, floats, None for NaN).
pub fn to_py<'py, T: Serialize + ?Sized>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| plan_error(format!("internal error: cannot serialise a result: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A short description of a Python value's type for error messages.
pub fn describe(value: &Bound<'_, PyAny>) -> String {
    value
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "a value".to_string())
}

/// A real-valued numpy array copied out as row-major `f64`s with its shape.
#[derive(Debug, Clone)]
pub struct Array {
    /// Row-major values.
    pub data: Vec<f64>,
    /// The shape.
    pub shape: Vec<usize>,
}

/// Reads any array-like of real numbers (float16/32/64, integers; any memory layout, alignment
/// or byte order) as float64. Widening to float64 is exact; complex, boolean, object and string arrays
/// are refused with a `RoughtrajInputError` naming `name`.
pub fn real_array(value: &Bound<'_, PyAny>, name: &str) -> PyResult<Array> {
    let np = value.py().import("numpy")?;
    let array = np.call_method1("asarray", (value,)).map_err(|e| {
        input_error(format!(
            "`{name}` must be an array of numbers; numpy could not read this {}: {e}",
            describe(value)
        ))
    })?;
    let dtype = array.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        return Err(input_error(format!(
            "`{name}` must hold real numbers (a float or integer dtype); got dtype {}",
            dtype.str()?
        )));
    }
    // C order, native float64 and aligned (arrays unpickled from a network buffer may not be).
    let kwargs = PyDict::new(value.py());
    kwargs.set_item("dtype", "float64")?;
    kwargs.set_item("requirements", ["C", "A"])?;
    let array = np.call_method("require", (array,), Some(&kwargs))?;
    let array = array
        .cast_into::<numpy::PyArrayDyn<f64>>()
        .map_err(|e| input_error(format!("`{name}`: {e}")))?;
    use numpy::{PyArrayMethods, PyUntypedArrayMethods};
    let readonly = array.readonly();
    let shape = readonly.shape().to_vec();
    let data = readonly
        .as_slice()
        .map_err(|e| input_error(format!("`{name}`: {e}")))?
        .to_vec();
    Ok(Array { data, shape })
}

/// Checks that every value is finite; the error names the row of a 2-D array.
pub fn require_finite(array: &Array, name: &str) -> PyResult<()> {
    if let Some(k) = array.data.iter().position(|v| !v.is_finite()) {
        let width = array.shape.get(1).copied().unwrap_or(1).max(1);
        let where_ = if array.shape.len() == 2 {
            format!("row {}, column {}", k / width, k % width)
        } else {
            format!("index {k}")
        };
        return Err(input_error(format!(
            "`{name}` has a non-finite value ({}) at {where_}; give finite numbers",
            array.data[k]
        )));
    }
    Ok(())
}

/// A 1-D float64 numpy array holding `data`.
pub fn vec_to_numpy<'py>(py: Python<'py>, data: Vec<f64>) -> Bound<'py, PyAny> {
    numpy::PyArray1::from_vec(py, data).into_any()
}

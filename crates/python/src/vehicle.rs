//! `roughtraj.Vehicle`: a vehicle spec (the scenario file's `[vehicle]` table) and its model.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use roughtraj::suspension::hazard::HazardLimits;
use roughtraj::{Preset, Vehicle, VehicleSpec};

use crate::convert::{from_py, input_error, to_py};

/// A vehicle: suspension, contact model, actuator dynamics and slip, simulation settings.
///
/// `Vehicle.preset("rocky7", contact="disc", actuation={...})` or `Vehicle.from_file(path)`
/// (a TOML/JSON file holding a scenario's `[vehicle]` table, or a vehicle description with its
/// `[limits]`); `vehicle.with_limits(max_pitch_rad=0.3)` replaces the hazard limits. Immutable
/// and picklable.
#[pyclass(frozen, module = "roughtraj._roughtraj", name = "Vehicle")]
#[derive(Debug, Clone)]
pub struct PyVehicle {
    pub(crate) spec: VehicleSpec,
    pub(crate) vehicle: Vehicle,
    /// Limits set by `with_limits` (replacing the vehicle file's `[limits]`); kept to pickle.
    limits_override: Option<HazardLimits>,
}

impl PyVehicle {
    pub(crate) fn from_vehicle_spec(spec: VehicleSpec) -> PyResult<Self> {
        let vehicle = spec
            .build()
            .map_err(|e| input_error(roughtraj::error_report(&e)))?;
        if let Err(e) = vehicle.simulation.validate() {
            return Err(input_error(format!("vehicle.simulation: {e}")));
        }
        Ok(Self {
            spec,
            vehicle,
            limits_override: None,
        })
    }

    fn replace_limits(&self, limits: HazardLimits) -> PyResult<Self> {
        limits
            .validate()
            .map_err(|e| input_error(format!("limits: {}", roughtraj::error_report(&e))))?;
        let mut out = self.clone();
        out.vehicle.limits = limits;
        out.limits_override = Some(limits);
        Ok(out)
    }

    /// Rocky 7 with the defaults.
    pub fn rocky7() -> PyResult<Self> {
        Self::from_vehicle_spec(VehicleSpec::default())
    }
}

#[pymethods]
impl PyVehicle {
    /// A preset vehicle (`"rocky7"`: JPL's Rocky 7 rocker-bogie rover; `"osr"`, `"curiosity"`,
    /// `"husky"`: docs/vehicles.md), with any field of the
    /// scenario file's `[vehicle]` table as a keyword: `contact` (`"disc"` or `"vertical"`),
    /// `actuation` (a dict: `drive_tau_s`, `steer_tau_s`, `slip`, ...), `simulation`, `settle`.
    #[staticmethod]
    #[pyo3(signature = (name = "rocky7", **fields))]
    fn preset(py: Python<'_>, name: &str, fields: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let spec = PyDict::new(py);
        spec.set_item("preset", name)?;
        if let Some(f) = fields {
            spec.update(f.as_mapping())?;
        }
        Self::from_spec(spec.as_any(), None)
    }

    /// A vehicle from a spec dict (the scenario file's `[vehicle]` table); `limits` (a dict of
    /// `HazardLimits` fields) replaces the vehicle's hazard limits.
    #[staticmethod]
    #[pyo3(signature = (spec, limits = None))]
    fn from_spec(spec: &Bound<'_, PyAny>, limits: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let vehicle = Self::from_vehicle_spec(from_py(spec, "vehicle spec")?)?;
        match limits {
            None => Ok(vehicle),
            Some(l) if l.is_none() => Ok(vehicle),
            Some(l) => vehicle.replace_limits(from_py(l, "limits")?),
        }
    }

    /// The names of the preset vehicles (`Vehicle.preset(name)`; docs/vehicles.md).
    #[staticmethod]
    fn presets() -> Vec<&'static str> {
        Preset::ALL.iter().map(|p| p.name()).collect()
    }

    /// This vehicle with other hazard limits (the vehicle file's `[limits]` fields, all
    /// optional: `max_roll_rad`, `max_pitch_rad`, `min_stability_margin_rad`,
    /// `min_clearance_m`, `min_joint_margin_rad`; a field left out is not limited).
    #[pyo3(signature = (**limits))]
    fn with_limits(&self, limits: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let limits: HazardLimits = match limits {
            Some(l) => from_py(l.as_any(), "limits")?,
            None => HazardLimits::default(),
        };
        self.replace_limits(limits)
    }

    /// The hazard limits (a dict; None = not limited): the vehicle file's `[limits]`, or
    /// `with_limits`'s. Plans report violations of them; `Planner(..., reject_hazards=True)`
    /// refuses a violating plan with `HazardError`.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.vehicle.limits)
    }

    /// The body used by the hazard measures: `mass_kg`, `com_m` (centre of mass, body frame, m)
    /// and `collision_boxes` (body frame, m).
    #[getter]
    fn body<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.vehicle.body)
    }

    /// A vehicle from a `.toml` or `.json` file: a vehicle description (docs/vehicles.md: a
    /// file with a `[suspension]` table) or a `[vehicle]` table's fields (`preset` or `file`,
    /// `contact`, `actuation`, ...).
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            input_error(format!("cannot read vehicle file {}: {e}", path.display()))
        })?;
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let describes_vehicle = match ext.as_deref() {
            Some("toml") => {
                toml::from_str::<toml::Table>(&text).is_ok_and(|t| t.contains_key("suspension"))
            }
            Some("json") => serde_json::from_str::<serde_json::Value>(&text)
                .is_ok_and(|v| v.get("suspension").is_some()),
            _ => false,
        };
        if describes_vehicle {
            let absolute = std::path::absolute(&path).unwrap_or(path);
            return Self::from_vehicle_spec(VehicleSpec {
                file: Some(absolute),
                ..VehicleSpec::default()
            });
        }
        let spec: VehicleSpec = match ext.as_deref() {
            Some("toml") => toml::from_str(&text)
                .map_err(|e| input_error(format!("{}: {e}", path.display())))?,
            Some("json") => serde_json::from_str(&text)
                .map_err(|e| input_error(format!("{}: {e}", path.display())))?,
            _ => {
                return Err(input_error(format!(
                    "{}: unknown vehicle file format; use a .toml or .json file",
                    path.display()
                )));
            }
        };
        Self::from_vehicle_spec(spec)
    }

    /// The vehicle's name (`"rocky7"`).
    #[getter]
    fn name(&self) -> String {
        self.vehicle.name.clone()
    }

    /// The spec dict (every field, defaults filled in).
    #[getter]
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.spec)
    }

    /// Names of the suspension joints, in the order of the joint columns.
    #[getter]
    fn joint_names(&self) -> Vec<&'static str> {
        self.vehicle.suspension.joint_names().to_vec()
    }

    /// Names of the wheels, in the order of the contact columns.
    #[getter]
    fn wheel_names(&self) -> Vec<&'static str> {
        self.vehicle.suspension.wheel_names().to_vec()
    }

    fn __repr__(&self) -> String {
        let contact = serde_json::to_value(self.spec.contact)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        let actuation = if self.spec.actuation.is_some() {
            "with actuator dynamics"
        } else {
            "ideal actuators"
        };
        format!(
            "Vehicle({:?}, contact={contact:?}, {actuation})",
            self.vehicle.name
        )
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let ctor = py.get_type::<PyVehicle>().getattr("from_spec")?;
        let limits = match &self.limits_override {
            Some(l) => to_py(py, l)?,
            None => py.None().into_bound(py),
        };
        let args = PyTuple::new(py, [to_py(py, &self.spec)?, limits])?;
        PyTuple::new(py, [ctor, args.into_any()])
    }
}

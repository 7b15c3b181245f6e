//! `roughtraj.settle`: the suspension solve at a batch of poses, in parallel.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use roughtraj::suspension::PlanarPose;
use roughtraj_cli::settle::{PoseFailure, PoseRow, SettleOutcome, write_table};
use roughtraj_cli::table::contact_columns;

use crate::convert::{input_error, real_array, require_finite, vec_to_numpy};
use crate::parallel::{Panicked, map_items};
use crate::terrain::PyTerrain;
use crate::vehicle::PyVehicle;

/// The results of `settle`, in input order.
///
/// `columns` is a dict of (N,) arrays keyed like the CLI's settle CSV: `x, y, yaw, z, roll,
/// pitch`, the joints, each wheel's contact point `lf_x, ..., rr_z`, `max_residual` (m) — NaN
/// where a pose could not be settled — and `iterations` (int64, −1 there). `ok` is the (N,) bool
/// mask of settled poses; `errors[i]` says why pose i failed (None if it did not).
#[pyclass(frozen, module = "roughtraj._roughtraj", name = "SettleBatch")]
pub struct PySettleBatch {
    joint_names: Vec<&'static str>,
    wheel_names: Vec<&'static str>,
    poses: Vec<PlanarPose>,
    outcomes: Vec<SettleOutcome>,
}

#[pymethods]
impl PySettleBatch {
    /// Column name → (N,) array (see the class docs).
    #[getter]
    fn columns<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mut names: Vec<String> = ["x", "y", "yaw", "z", "roll", "pitch"]
            .iter()
            .map(|s| (*s).to_string())
            .collect();
        names.extend(self.joint_names.iter().map(|s| (*s).to_string()));
        names.extend(contact_columns(&self.wheel_names));
        names.push("max_residual".to_string());
        let n = self.poses.len();
        let mut columns: Vec<Vec<f64>> = names.iter().map(|_| Vec::with_capacity(n)).collect();
        let mut iterations: Vec<i64> = Vec::with_capacity(n);
        let (nj, nw) = (self.joint_names.len(), self.wheel_names.len());
        let mut row: Vec<f64> = Vec::with_capacity(names.len());
        for (p, outcome) in self.poses.iter().zip(&self.outcomes) {
            row.clear();
            row.extend_from_slice(&[p.x, p.y, p.yaw]);
            match outcome {
                Ok(c) => {
                    row.extend_from_slice(&[c.z, c.roll, c.pitch]);
                    row.extend((0..nj).map(|k| c.joints().get(k).copied().unwrap_or(f64::NAN)));
                    for k in 0..nw {
                        match c.contacts().get(k) {
                            Some(w) => row.extend_from_slice(&[w.point.x, w.point.y, w.point.z]),
                            None => row.extend_from_slice(&[f64::NAN; 3]),
                        }
                    }
                    row.push(c.max_residual);
                    iterations.push(c.iterations as i64);
                }
                Err(_) => {
                    row.extend(std::iter::repeat_n(f64::NAN, names.len() - 3));
                    iterations.push(-1);
                }
            }
            for (c, v) in columns.iter_mut().zip(&row) {
                c.push(*v);
            }
        }
        let dict = PyDict::new(py);
        for (name, values) in names.iter().zip(columns) {
            dict.set_item(name, vec_to_numpy(py, values))?;
        }
        dict.set_item("iterations", numpy::PyArray1::from_vec(py, iterations))?;
        Ok(dict)
    }

    /// (N,) bool array: poses that were settled.
    #[getter]
    fn ok<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        let v: Vec<bool> = self.outcomes.iter().map(Result::is_ok).collect();
        numpy::PyArray1::from_vec(py, v).into_any()
    }

    /// Per-pose error message (None where the pose was settled).
    #[getter]
    fn errors(&self) -> Vec<Option<String>> {
        self.outcomes
            .iter()
            .map(|o| o.as_ref().err().map(|e| roughtraj::error_report(e)))
            .collect()
    }

    /// `columns`, `ok` and `errors` in one picklable dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("columns", self.columns(py)?)?;
        d.set_item("ok", self.ok(py))?;
        d.set_item("errors", self.errors())?;
        Ok(d)
    }

    /// Writes the CLI's settle CSV (`roughtraj settle --out`).
    fn to_csv(&self, path: PathBuf) -> PyResult<()> {
        let rows: Vec<PoseRow> = self
            .poses
            .iter()
            .enumerate()
            .map(|(k, pose)| PoseRow {
                line: k as u64 + 2,
                pose: *pose,
            })
            .collect();
        let file = std::fs::File::create(&path).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!("cannot write {}: {e}", path.display()))
        })?;
        write_table(
            &self.joint_names,
            &self.wheel_names,
            &rows,
            &self.outcomes,
            std::io::BufWriter::new(file),
        )
        .map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!("cannot write {}: {e}", path.display()))
        })
    }

    fn __len__(&self) -> usize {
        self.poses.len()
    }

    fn __repr__(&self) -> String {
        let ok = self.outcomes.iter().filter(|o| o.is_ok()).count();
        format!(
            "SettleBatch({} poses: {ok} settled, {} failed)",
            self.poses.len(),
            self.poses.len() - ok
        )
    }
}

/// Settles `vehicle`'s suspension on `terrain` at each pose of `poses` ((N, 3) array-like of
/// x, y, yaw in the world frame; m, rad): altitude, roll, pitch, joint angles and contact
/// points. Runs in parallel (rayon, GIL released; `threads`: None = one per core). Every pose
/// is solved from a cold start, so results do not depend on the order, the thread count or the
/// split of the batch. A pose off the map or that cannot be settled records its error and the
/// rest go on. Non-finite poses raise `RoughtrajInputError`.
#[pyfunction]
#[pyo3(signature = (terrain, vehicle, poses, threads = None))]
pub fn settle(
    py: Python<'_>,
    terrain: Bound<'_, PyTerrain>,
    vehicle: Option<Bound<'_, PyVehicle>>,
    poses: &Bound<'_, PyAny>,
    threads: Option<usize>,
) -> PyResult<PySettleBatch> {
    let array = real_array(poses, "poses")?;
    let n = match array.shape[..] {
        [n, 3] => n,
        [3] => 1,
        _ => {
            return Err(input_error(format!(
                "`poses` must be an (N, 3) array of x, y, yaw (m, m, rad); got shape {:?}",
                array.shape
            )));
        }
    };
    require_finite(&array, "poses")?;
    let poses: Vec<PlanarPose> = array
        .data
        .chunks(3)
        .take(n)
        .map(|p| PlanarPose {
            x: p[0],
            y: p[1],
            yaw: p[2],
        })
        .collect();
    let vehicle = match vehicle {
        Some(v) => v.get().vehicle.clone(),
        None => PyVehicle::rocky7()?.vehicle,
    };
    let terrain = terrain.get().terrain.clone();
    let settler = vehicle.settler();
    let domain = terrain.domain();
    let outcomes = py
        .detach(|| {
            map_items(&poses, threads, &settler, |s, p| {
                if !domain.contains(p.x, p.y) {
                    return Err(PoseFailure::OffMap {
                        x: p.x,
                        y: p.y,
                        domain,
                    });
                }
                s.settle(terrain.as_ref(), *p, None, &[])
                    .map_err(PoseFailure::Settle)
            })
        })
        .map_err(|e| input_error(roughtraj::error_report(&e)))?;
    Ok(PySettleBatch {
        joint_names: vehicle.suspension.joint_names().to_vec(),
        wheel_names: vehicle.suspension.wheel_names().to_vec(),
        poses,
        outcomes,
    })
}

impl From<Panicked> for PoseFailure {
    fn from(p: Panicked) -> Self {
        PoseFailure::Panicked(p.0)
    }
}

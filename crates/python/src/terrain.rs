//! `roughtraj.Terrain`: a height field from a spec dict, a file or a numpy array.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::PyTuple;
use roughtraj::terrain::{
    Domain, EdgeMode, Grid, GridGeometry, GridTerrain, Interpolation, Terrain, TerrainSpec,
};

use crate::convert::{Array, from_py, input_error, real_array, to_py, vec_to_numpy};

/// How a terrain was made: what pickling replays (so a Dask worker rebuilds the same terrain).
#[derive(Debug, Clone)]
pub enum Recipe {
    /// `Terrain.from_spec(spec, base_dir)`.
    Spec {
        /// The spec.
        spec: TerrainSpec,
        /// Directory grid paths are relative to.
        base_dir: PathBuf,
    },
    /// `Terrain.from_file(path, interpolation)`.
    File {
        /// Absolute path.
        path: PathBuf,
        /// Interpolation of a grid file.
        interpolation: Interpolation,
    },
    /// `Terrain.from_array(...)`: the grid itself (row 0 = south).
    Array {
        /// Heights, row-major, row 0 = south, NaN = no data.
        heights: Vec<f64>,
        /// Placement.
        geometry: GridGeometry,
        /// Interpolation.
        interpolation: Interpolation,
        /// Outside the grid.
        edge_mode: EdgeMode,
    },
}

/// A terrain z = h(x, y) (world frame: x, y horizontal, z up, metres).
///
/// Make one with `Terrain.from_spec(dict)`, `Terrain.from_file(path)` or
/// `Terrain.from_array(heights, cellsize, origin)`. Terrains are immutable, thread-safe and
/// picklable (a pickled file terrain re-reads its file).
#[pyclass(frozen, module = "roughtraj._roughtraj", name = "Terrain")]
#[derive(Debug, Clone)]
pub struct PyTerrain {
    pub(crate) terrain: Arc<dyn Terrain>,
    pub(crate) recipe: Recipe,
}

fn interpolation_from(name: &str) -> PyResult<Interpolation> {
    serde_json::from_value(serde_json::Value::String(name.to_string()))
        .map_err(|e| input_error(format!("interpolation: {e}")))
}

fn edge_mode_from(name: &str) -> PyResult<EdgeMode> {
    serde_json::from_value(serde_json::Value::String(name.to_string()))
        .map_err(|e| input_error(format!("edge_mode: {e}")))
}

fn name_of<T: serde::Serialize>(value: &T) -> String {
    serde_json::to_value(value)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// Reads a terrain file: a spec (`.toml`, `.json`) or a grid (`.asc`, `.tif`, `.tiff`).
pub fn load_file(path: &Path, interpolation: Interpolation) -> PyResult<Arc<dyn Terrain>> {
    roughtraj_cli::settle::load_terrain(
        path,
        interpolation,
        &roughtraj::terrain::ReadLimits::default(),
    )
    .map_err(|e| input_error(e.report()))
}

impl PyTerrain {
    fn from_recipe(recipe: Recipe) -> PyResult<Self> {
        let terrain: Arc<dyn Terrain> = match &recipe {
            Recipe::Spec { spec, base_dir } => spec
                .build(base_dir)
                .map_err(|e| input_error(roughtraj::error_report(&e)))?,
            Recipe::File {
                path,
                interpolation,
            } => load_file(path, *interpolation)?,
            Recipe::Array {
                heights,
                geometry,
                interpolation,
                edge_mode,
            } => {
                let grid = Grid::new(*geometry, heights.clone())
                    .map_err(|e| input_error(format!("heights: {e}")))?;
                Arc::new(GridTerrain::new(grid, *interpolation).with_edge_mode(*edge_mode))
            }
        };
        Ok(Self { terrain, recipe })
    }

    /// `Terrain.from_spec(spec, base_dir)`.
    pub fn from_spec_in(spec: &Bound<'_, PyAny>, base_dir: &Path) -> PyResult<Self> {
        Self::from_spec(spec, Some(base_dir.to_path_buf()))
    }

    /// The spec, when the terrain was made from one (scenario reports name it).
    pub fn spec(&self) -> Option<&TerrainSpec> {
        match &self.recipe {
            Recipe::Spec { spec, .. } => Some(spec),
            _ => None,
        }
    }
}

#[pymethods]
impl PyTerrain {
    /// A terrain from a spec dict, as in a scenario file's `[terrain]` table, e.g.
    /// `{"kind": "crater", "cx": 1, "cy": 0.5, "radius": 4.5, "depth": 1.5, "rim_height": 0.4,
    /// "rim_width": 1}`. Grid paths are relative to `base_dir` (default: the current directory).
    #[staticmethod]
    #[pyo3(signature = (spec, base_dir = None))]
    fn from_spec(spec: &Bound<'_, PyAny>, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let spec: TerrainSpec = from_py(spec, "terrain spec")?;
        let base_dir = match base_dir {
            Some(d) => d,
            None => std::env::current_dir().map_err(|e| input_error(e.to_string()))?,
        };
        Self::from_recipe(Recipe::Spec { spec, base_dir })
    }

    /// A terrain from a file: a spec (`.toml`, `.json`; grid paths relative to the file) or a
    /// grid (`.asc` ESRI ASCII, `.tif`/`.tiff` GeoTIFF) interpolated with `interpolation`
    /// (`"bicubic"` or `"bilinear"`).
    #[staticmethod]
    #[pyo3(signature = (path, interpolation = "bicubic"))]
    fn from_file(path: PathBuf, interpolation: &str) -> PyResult<Self> {
        let interpolation = interpolation_from(interpolation)?;
        let path = std::path::absolute(&path).unwrap_or(path);
        Self::from_recipe(Recipe::File {
            path,
            interpolation,
        })
    }

    /// A DEM from a 2-D array `heights[row, col]` (metres; any real dtype, converted to
    /// float64). Node (row, col) is at `x = origin[0] + col·dx`, `y = origin[1] + row·dy` with
    /// `cellsize` = d or (dx, dy); `row_order="south_first"` (row 0 = south, like
    /// `np.meshgrid(xs, ys)`) or `"north_first"` (raster order: row 0 = north, origin still the
    /// south-west node). NaN heights, and heights equal to `nodata`, are no-data cells.
    /// `interpolation`: `"bicubic"` (C¹) or `"bilinear"`; `edge_mode`: `"error"` or `"clamp"`
    /// outside the grid.
    #[staticmethod]
    #[pyo3(signature = (heights, cellsize, origin = (0.0, 0.0), interpolation = "bicubic", nodata = None, edge_mode = "error", row_order = "south_first"))]
    fn from_array(
        heights: &Bound<'_, PyAny>,
        cellsize: &Bound<'_, PyAny>,
        origin: (f64, f64),
        interpolation: &str,
        nodata: Option<f64>,
        edge_mode: &str,
        row_order: &str,
    ) -> PyResult<Self> {
        let Array { mut data, shape } = real_array(heights, "heights")?;
        let [nrows, ncols] = shape[..] else {
            return Err(input_error(format!(
                "`heights` must be a 2-D array [row, col]; got shape {shape:?}"
            )));
        };
        let (spacing_x, spacing_y) = match cellsize.extract::<f64>() {
            Ok(d) => (d, d),
            Err(_) => cellsize.extract::<(f64, f64)>().map_err(|_| {
                input_error("`cellsize` must be a number or a pair (dx, dy) of numbers, metres")
            })?,
        };
        match row_order {
            "south_first" => {}
            "north_first" => {
                let flipped: Vec<f64> =
                    data.chunks(ncols.max(1)).rev().flatten().copied().collect();
                data = flipped;
            }
            other => {
                return Err(input_error(format!(
                    "row_order: unknown value `{other}`, expected `south_first` or `north_first`"
                )));
            }
        }
        if let Some(nd) = nodata {
            for h in &mut data {
                if *h == nd {
                    *h = f64::NAN;
                }
            }
        }
        let geometry = GridGeometry {
            origin_x: origin.0,
            origin_y: origin.1,
            spacing_x,
            spacing_y,
            ncols,
            nrows,
        };
        Self::from_recipe(Recipe::Array {
            heights: data,
            geometry,
            interpolation: interpolation_from(interpolation)?,
            edge_mode: edge_mode_from(edge_mode)?,
        })
    }

    /// Height h(x, y), metres. Raises `RoughtrajInputError` off the map, in a no-data cell or at
    /// a non-finite point.
    fn height(&self, x: f64, y: f64) -> PyResult<f64> {
        self.terrain
            .height(x, y)
            .map_err(|e| input_error(roughtraj::error_report(&e)))
    }

    /// Heights at many points: `xs`, `ys` arrays of one shape → an array of that shape (NaN where
    /// the terrain has no answer: off the map, no data, non-finite point). With
    /// `gradient=True`, returns `(h, dh_dx, dh_dy)`.
    #[pyo3(signature = (xs, ys, gradient = false))]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        xs: &Bound<'py, PyAny>,
        ys: &Bound<'py, PyAny>,
        gradient: bool,
    ) -> PyResult<Bound<'py, PyAny>> {
        let xs = real_array(xs, "xs")?;
        let ys = real_array(ys, "ys")?;
        if xs.shape != ys.shape {
            return Err(input_error(format!(
                "`xs` and `ys` must have the same shape; got {:?} and {:?}",
                xs.shape, ys.shape
            )));
        }
        let terrain = &self.terrain;
        let (h, dx, dy) = py.detach(|| {
            let n = xs.data.len();
            let (mut h, mut dx, mut dy) = (
                Vec::with_capacity(n),
                Vec::with_capacity(n),
                Vec::with_capacity(n),
            );
            for (x, y) in xs.data.iter().zip(&ys.data) {
                match terrain.sample(*x, *y) {
                    Ok(s) => {
                        h.push(s.height);
                        dx.push(s.dz_dx);
                        dy.push(s.dz_dy);
                    }
                    Err(_) => {
                        h.push(f64::NAN);
                        dx.push(f64::NAN);
                        dy.push(f64::NAN);
                    }
                }
            }
            (h, dx, dy)
        });
        let shape = PyTuple::new(py, &xs.shape)?;
        let reshape = |v: Vec<f64>| vec_to_numpy(py, v).call_method1("reshape", (&shape,));
        if gradient {
            Ok(PyTuple::new(py, [reshape(h)?, reshape(dx)?, reshape(dy)?])?.into_any())
        } else {
            reshape(h)
        }
    }

    /// The domain: `(x_min, x_max, y_min, y_max)` in metres, or None for the whole plane.
    #[getter]
    fn domain(&self) -> Option<(f64, f64, f64, f64)> {
        match self.terrain.domain() {
            Domain::Unbounded => None,
            Domain::Rect {
                x_min,
                x_max,
                y_min,
                y_max,
            } => Some((x_min, x_max, y_min, y_max)),
        }
    }

    /// The spec dict, for terrains made from a spec (None otherwise).
    #[getter(spec)]
    fn spec_dict<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.spec().map(|s| to_py(py, s)).transpose()
    }

    fn __repr__(&self) -> String {
        match &self.recipe {
            Recipe::Spec { spec, .. } => {
                let text = serde_json::to_string(spec).unwrap_or_default();
                format!("Terrain.from_spec({text})")
            }
            Recipe::File {
                path,
                interpolation,
            } => format!(
                "Terrain.from_file({:?}, interpolation={:?})",
                path.display().to_string(),
                name_of(interpolation)
            ),
            Recipe::Array {
                geometry,
                interpolation,
                ..
            } => format!(
                "Terrain.from_array(<{} x {} heights>, cellsize=({}, {}), origin=({}, {}), interpolation={:?})",
                geometry.nrows,
                geometry.ncols,
                geometry.spacing_x,
                geometry.spacing_y,
                geometry.origin_x,
                geometry.origin_y,
                name_of(interpolation)
            ),
        }
    }

    /// Pickling replays the constructor (see the class docs).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let cls = py.get_type::<PyTerrain>();
        match &self.recipe {
            Recipe::Spec { spec, base_dir } => {
                let ctor = cls.getattr("from_spec")?;
                let args = PyTuple::new(
                    py,
                    [
                        to_py(py, spec)?,
                        base_dir.clone().into_pyobject(py)?.into_any(),
                    ],
                )?;
                PyTuple::new(py, [ctor, args.into_any()])
            }
            Recipe::File {
                path,
                interpolation,
            } => {
                let ctor = cls.getattr("from_file")?;
                let args = PyTuple::new(
                    py,
                    [
                        path.clone().into_pyobject(py)?.into_any(),
                        name_of(interpolation).into_pyobject(py)?.into_any(),
                    ],
                )?;
                PyTuple::new(py, [ctor, args.into_any()])
            }
            Recipe::Array {
                heights,
                geometry,
                interpolation,
                edge_mode,
            } => {
                let ctor = cls.getattr("_from_grid")?;
                let g = geometry;
                let array = vec_to_numpy(py, heights.clone())
                    .call_method1("reshape", ((g.nrows, g.ncols),))?;
                let args = PyTuple::new(
                    py,
                    [
                        array,
                        (g.spacing_x, g.spacing_y).into_pyobject(py)?.into_any(),
                        (g.origin_x, g.origin_y).into_pyobject(py)?.into_any(),
                        name_of(interpolation).into_pyobject(py)?.into_any(),
                        name_of(edge_mode).into_pyobject(py)?.into_any(),
                    ],
                )?;
                PyTuple::new(py, [ctor, args.into_any()])
            }
        }
    }

    /// Unpickling helper: `from_array` with NaN no-data and south-first rows.
    #[staticmethod]
    fn _from_grid(
        heights: &Bound<'_, PyAny>,
        cellsize: &Bound<'_, PyAny>,
        origin: (f64, f64),
        interpolation: &str,
        edge_mode: &str,
    ) -> PyResult<Self> {
        Self::from_array(
            heights,
            cellsize,
            origin,
            interpolation,
            None,
            edge_mode,
            "south_first",
        )
    }
}

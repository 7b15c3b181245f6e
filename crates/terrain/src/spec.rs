//! [`TerrainSpec`]: a serde description of a terrain for scenario files (TOML, JSON).
//!
//! ```toml
//! kind = "sum"
//! terms = [
//!   { kind = "plane", slope_x = 0.05 },
//!   { kind = "crater", cx = 0.0, cy = 0.0, radius = 4.0, depth = 0.5, rim_height = 0.3, rim_width = 1.0 },
//!   { kind = "transformed", dx = 10.0, rotation = 0.5, terrain = { kind = "wave", amplitude = 0.1, kx = 1.0, ky = 0.5 } },
//!   { kind = "grid", path = "maps/site.asc", interpolation = "bicubic" },
//! ]
//! ```
//! A complete example is `docs/terrain-spec-example.toml` in the repository.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::Terrain;
use crate::analytic::{Analytic, Bump, Crater, ParameterError, Plane, Wave};
use crate::compose::{Sum, Transformed};
use crate::grid::{EdgeMode, GridTerrain, Interpolation};
use crate::io::{GridIoError, ReadLimits, Window, read_grid_file_window_with, read_grid_file_with};

/// A terrain description, internally tagged by `kind`. Lengths in metres, wave numbers in rad/m,
/// angles in radians. Unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TerrainSpec {
    /// [`Plane`]: z = height + slope_x·x + slope_y·y (all default to 0: flat ground).
    Plane {
        /// Height at the origin, m.
        #[serde(default)]
        height: f64,
        /// dz/dx.
        #[serde(default)]
        slope_x: f64,
        /// dz/dy.
        #[serde(default)]
        slope_y: f64,
    },
    /// [`Wave`]: z = amplitude·sin(kx·x + phase_x)·cos(ky·y + phase_y).
    Wave {
        /// Amplitude, m.
        amplitude: f64,
        /// Wave number along x, rad/m.
        kx: f64,
        /// Wave number along y, rad/m.
        ky: f64,
        /// Phase along x, rad (default 0).
        #[serde(default)]
        phase_x: f64,
        /// Phase along y, rad (default 0).
        #[serde(default)]
        phase_y: f64,
    },
    /// [`Bump`]: z = amplitude·exp(−((x−cx)² + (y−cy)²)/(2·sigma²)).
    Bump {
        /// Peak height, m.
        amplitude: f64,
        /// Centre x, m.
        cx: f64,
        /// Centre y, m.
        cy: f64,
        /// Standard deviation, m (> 0).
        sigma: f64,
    },
    /// [`Crater`] centred at (cx, cy).
    Crater {
        /// Centre x, m.
        cx: f64,
        /// Centre y, m.
        cy: f64,
        /// Rim radius, m (> 0).
        radius: f64,
        /// Floor depth below the far ground, m.
        depth: f64,
        /// Rim height above the far ground, m.
        rim_height: f64,
        /// Rim width, m (> 0).
        rim_width: f64,
    },
    /// [`Sum`] of the terms.
    Sum {
        /// The terms.
        terms: Vec<TerrainSpec>,
    },
    /// A grid file ([`GridTerrain`]): `.asc` (ESRI ASCII) or `.tif`/`.tiff` (GeoTIFF).
    Grid {
        /// File path, relative to the scenario's directory (the `base_dir` of
        /// [`TerrainSpec::build`]) unless absolute.
        path: PathBuf,
        /// `"bilinear"` or `"bicubic"`.
        interpolation: Interpolation,
        /// `"error"` (default) or `"clamp"` outside the grid.
        #[serde(default)]
        edge_mode: EdgeMode,
        /// Load only this bounding box of the file (`{ x_min, x_max, y_min, y_max }`, m; plus
        /// two nodes of margin, see [`Window`]); the cell limit then applies to the window.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        window: Option<Window>,
    },
    /// [`Transformed`]: `terrain` rotated by `rotation` (rad, counter-clockwise about the origin)
    /// then translated by (`dx`, `dy`) (m); all default to 0.
    Transformed {
        /// Translation along x, m.
        #[serde(default)]
        dx: f64,
        /// Translation along y, m.
        #[serde(default)]
        dy: f64,
        /// Rotation, rad.
        #[serde(default)]
        rotation: f64,
        /// The terrain to move.
        terrain: Box<TerrainSpec>,
    },
}

/// Why a [`TerrainSpec`] could not be built.
#[derive(Debug, thiserror::Error)]
pub enum TerrainBuildError {
    /// A parameter is out of range.
    #[error("{at}")]
    InvalidParameter {
        /// Where in the spec, e.g. `terrain.terms[1]`.
        at: String,
        /// Which parameter and why.
        #[source]
        source: ParameterError,
    },
    /// A grid file could not be read.
    #[error("{at}: cannot read grid {}", path.display())]
    Grid {
        /// Where in the spec.
        at: String,
        /// The resolved path.
        path: PathBuf,
        /// The reader's error.
        #[source]
        source: GridIoError,
    },
}

/// A built node: analytic terms stay concrete so sums of them avoid dynamic dispatch.
enum Built {
    Analytic(Analytic),
    Dyn(Arc<dyn Terrain>),
}

impl Built {
    fn into_arc(self) -> Arc<dyn Terrain> {
        match self {
            Built::Analytic(a) => Arc::new(a),
            Built::Dyn(d) => d,
        }
    }
}

impl TerrainSpec {
    /// Flat ground z = 0.
    pub fn flat() -> Self {
        TerrainSpec::Plane {
            height: 0.0,
            slope_x: 0.0,
            slope_y: 0.0,
        }
    }

    /// Whether the spec is horizontal everywhere (zero gradient), decided without building it or
    /// reading files: level planes, zero-amplitude waves and bumps, craters with zero depth and
    /// rim, sums and transforms of those. Grids are never reported flat.
    pub fn is_flat(&self) -> bool {
        match self {
            TerrainSpec::Plane {
                slope_x, slope_y, ..
            } => *slope_x == 0.0 && *slope_y == 0.0,
            TerrainSpec::Wave { amplitude, .. } | TerrainSpec::Bump { amplitude, .. } => {
                *amplitude == 0.0
            }
            TerrainSpec::Crater {
                depth, rim_height, ..
            } => *depth == 0.0 && *rim_height == 0.0,
            TerrainSpec::Sum { terms } => terms.iter().all(TerrainSpec::is_flat),
            TerrainSpec::Grid { .. } => false,
            TerrainSpec::Transformed { terrain, .. } => terrain.is_flat(),
        }
    }

    /// Builds the terrain, validating every parameter; grid paths are resolved against
    /// `base_dir`. Errors name the place in the spec (`terrain.terms[2].terrain`) and the field.
    pub fn build(&self, base_dir: &Path) -> Result<Arc<dyn Terrain>, TerrainBuildError> {
        self.build_with(base_dir, &ReadLimits::default())
    }

    /// [`TerrainSpec::build`], reading grid files within `limits`.
    pub fn build_with(
        &self,
        base_dir: &Path,
        limits: &ReadLimits,
    ) -> Result<Arc<dyn Terrain>, TerrainBuildError> {
        Ok(self.build_at(base_dir, "terrain", limits)?.into_arc())
    }

    fn build_at(
        &self,
        base_dir: &Path,
        at: &str,
        limits: &ReadLimits,
    ) -> Result<Built, TerrainBuildError> {
        let param = |source: ParameterError| TerrainBuildError::InvalidParameter {
            at: at.to_string(),
            source,
        };
        Ok(match self {
            TerrainSpec::Plane {
                height,
                slope_x,
                slope_y,
            } => Built::Analytic(
                Plane::new(*height, *slope_x, *slope_y)
                    .map_err(param)?
                    .into(),
            ),
            TerrainSpec::Wave {
                amplitude,
                kx,
                ky,
                phase_x,
                phase_y,
            } => Built::Analytic(
                Wave::new(*amplitude, *kx, *ky, *phase_x, *phase_y)
                    .map_err(param)?
                    .into(),
            ),
            TerrainSpec::Bump {
                amplitude,
                cx,
                cy,
                sigma,
            } => Built::Analytic(
                Bump::new(*amplitude, *cx, *cy, *sigma)
                    .map_err(param)?
                    .into(),
            ),
            TerrainSpec::Crater {
                cx,
                cy,
                radius,
                depth,
                rim_height,
                rim_width,
            } => Built::Analytic(
                Crater::new(*cx, *cy, *radius, *depth, *rim_height, *rim_width)
                    .map_err(param)?
                    .into(),
            ),
            TerrainSpec::Sum { terms } => {
                let built = terms
                    .iter()
                    .enumerate()
                    .map(|(k, t)| t.build_at(base_dir, &format!("{at}.terms[{k}]"), limits))
                    .collect::<Result<Vec<_>, _>>()?;
                if built.iter().all(|b| matches!(b, Built::Analytic(_))) {
                    let terms: Sum<Analytic> = built
                        .into_iter()
                        .filter_map(|b| match b {
                            Built::Analytic(a) => Some(a),
                            Built::Dyn(_) => None,
                        })
                        .collect();
                    Built::Dyn(Arc::new(terms))
                } else {
                    let terms: Sum = built
                        .into_iter()
                        .map(|b| -> Box<dyn Terrain> {
                            match b {
                                Built::Analytic(a) => Box::new(a),
                                Built::Dyn(d) => Box::new(d),
                            }
                        })
                        .collect();
                    Built::Dyn(Arc::new(terms))
                }
            }
            TerrainSpec::Grid {
                path,
                interpolation,
                edge_mode,
                window,
            } => {
                let full = base_dir.join(path);
                let grid = match window {
                    Some(w) => read_grid_file_window_with(&full, w, limits),
                    None => read_grid_file_with(&full, limits),
                };
                let grid = grid.map_err(|source| TerrainBuildError::Grid {
                    at: at.to_string(),
                    path: full.clone(),
                    source,
                })?;
                Built::Dyn(Arc::new(
                    GridTerrain::new(grid, *interpolation).with_edge_mode(*edge_mode),
                ))
            }
            TerrainSpec::Transformed {
                dx,
                dy,
                rotation,
                terrain,
            } => match terrain.build_at(base_dir, &format!("{at}.terrain"), limits)? {
                Built::Analytic(a) => Built::Dyn(Arc::new(
                    Transformed::new(a, *dx, *dy, *rotation).map_err(param)?,
                )),
                Built::Dyn(d) => Built::Dyn(Arc::new(
                    Transformed::new(d, *dx, *dy, *rotation).map_err(param)?,
                )),
            },
        })
    }
}

impl Default for TerrainSpec {
    fn default() -> Self {
        TerrainSpec::flat()
    }
}

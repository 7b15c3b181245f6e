//! roughtraj-terrain: height fields z = h(x, y) for rough-terrain trajectory generation.
//!
//! Everything a vehicle model needs from the ground: the height **and its gradient** at a world
//! point (x, y) in one call, the upward unit normal, and the domain on which the answer exists.
//! World frame: x, y horizontal, z up, metres (ROS REP 103).
//!
//! # The model
//! A terrain is a height field z = h(x, y). [`Terrain::sample`] returns
//! [`TerrainSample`] { h, ∂h/∂x, ∂h/∂y }; the upward unit normal is
//! n = (−∂h/∂x, −∂h/∂y, 1)/√(1 + ∂h/∂x² + ∂h/∂y²). Queries are fallible: outside a bounded
//! terrain ([`TerrainError::OutOfBounds`]), in a grid's no-data cell ([`TerrainError::NoData`]) or
//! at a NaN/∞ point ([`TerrainError::NonFinite`]); nothing is silently extrapolated (grids can opt
//! in to [`EdgeMode::Clamp`]).
//!
//! Surfaces, all with exact analytic gradients:
//! - [`Plane`]: z = z₀ + sₓ·x + s_y·y;
//! - [`Wave`]: z = A·sin(kx·x + px)·cos(ky·y + py);
//! - [`Bump`]: z = A·exp(−((x−cx)² + (y−cy)²)/(2σ²));
//! - [`Crater`]: with u = r/R, z = −D + (D + H)(3u² − 2u³) for r ≤ R and
//!   z = H·exp(−((r − R)/W)²) outside (C¹: flat floor, flat rim crest at z = H, smooth decay);
//! - [`Sum`] of terrains and [`Transformed`] (rotated by θ, then translated) copies:
//!   h'(p) = h(R(θ)ᵀ(p − d)), ∇h' = R(θ)∇h;
//! - [`GridTerrain`]: a regular DEM [`Grid`] (row 0 = south) with bilinear or bicubic (Keys cubic
//!   convolution, C¹) interpolation and the gradient of that interpolant; read and written as
//!   ESRI ASCII ([`io::esri`], rows north to south in the file) or GeoTIFF ([`io::geotiff`], as
//!   GDAL writes them), read from 8/16-bit PNG heightmaps with a sidecar ([`io::png`]), whole or
//!   a bounding box of them ([`Window`]), within [`ReadLimits`].
//!
//! [`TerrainSpec`] describes any of these in a scenario file (TOML/JSON, tagged by `kind`) and
//! [`TerrainSpec::build`] turns it into an `Arc<dyn Terrain>`.
//!
//! # Example
//! ```
//! use roughtraj_terrain::{Crater, Terrain, TerrainSpec};
//!
//! // A crater of rim radius 4 m, floor 0.5 m deep, rim 0.3 m high.
//! let crater = Crater::new(0.0, 0.0, 4.0, 0.5, 0.3, 1.0)?;
//! let floor = crater.sample(0.0, 0.0)?;
//! assert_eq!(floor.height, -0.5);
//! assert_eq!((floor.dz_dx, floor.dz_dy), (0.0, 0.0));
//! assert!((crater.height(4.0, 0.0)? - 0.3).abs() < 1e-12); // the rim crest
//!
//! // The same from a scenario file.
//! let spec: TerrainSpec = serde_json::from_str(
//!     r#"{"kind": "sum", "terms": [
//!         {"kind": "crater", "cx": 0, "cy": 0, "radius": 4, "depth": 0.5, "rim_height": 0.3, "rim_width": 1},
//!         {"kind": "plane", "slope_x": 0.1}]}"#,
//! )?;
//! let terrain = spec.build(std::path::Path::new("."))?;
//! let s = terrain.sample(2.0, 1.0)?;
//! assert!((s.dz_dx - (crater.sample(2.0, 1.0)?.dz_dx + 0.1)).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod analytic;
pub mod compose;
pub mod fmt;
pub mod grid;
pub mod io;
pub mod spec;

pub use analytic::{Analytic, Bump, Crater, ParameterError, Plane, Wave};
pub use compose::{Sum, Transformed};
pub use fmt::Num;
pub use grid::{EdgeMode, Grid, GridError, GridGeometry, GridTerrain, Interpolation};
pub use io::{
    GridIoError, ReadLimits, Window, read_grid_file, read_grid_file_window_with,
    read_grid_file_with,
};
pub use spec::{TerrainBuildError, TerrainSpec};

use nalgebra::Vector3;

/// Height and gradient of a terrain at one point of the world's horizontal plane.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct TerrainSample {
    /// Height z = h(x, y), metres (world frame, z up).
    pub height: f64,
    /// ∂h/∂x, dimensionless.
    pub dz_dx: f64,
    /// ∂h/∂y, dimensionless.
    pub dz_dy: f64,
}

impl TerrainSample {
    /// The upward unit normal (−h_x, −h_y, 1)/‖·‖ of the surface at this sample.
    pub fn normal(&self) -> Vector3<f64> {
        Vector3::new(-self.dz_dx, -self.dz_dy, 1.0).normalize()
    }
}

/// The part of the horizontal plane on which a terrain is defined.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Domain {
    /// Defined everywhere (analytic surfaces).
    Unbounded,
    /// Defined on the closed rectangle [x_min, x_max] × [y_min, y_max] (metres).
    Rect {
        /// Smallest x, metres.
        x_min: f64,
        /// Largest x, metres.
        x_max: f64,
        /// Smallest y, metres.
        y_min: f64,
        /// Largest y, metres.
        y_max: f64,
    },
}

impl std::fmt::Display for Domain {
    /// `x ∈ [a, b] m, y ∈ [c, d] m`, or `the whole plane`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Domain::Unbounded => write!(f, "the whole plane"),
            Domain::Rect {
                x_min,
                x_max,
                y_min,
                y_max,
            } => write!(
                f,
                "x ∈ [{}, {}] m, y ∈ [{}, {}] m",
                Num(x_min),
                Num(x_max),
                Num(y_min),
                Num(y_max)
            ),
        }
    }
}

impl Domain {
    /// Whether (x, y) lies in the domain (NaN coordinates never do).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        match *self {
            Domain::Unbounded => x.is_finite() && y.is_finite(),
            Domain::Rect {
                x_min,
                x_max,
                y_min,
                y_max,
            } => x >= x_min && x <= x_max && y >= y_min && y <= y_max,
        }
    }

    /// The intersection of two domains (an empty intersection is a rectangle with min > max,
    /// which contains no point).
    pub fn intersect(&self, other: &Domain) -> Domain {
        match (*self, *other) {
            (Domain::Unbounded, d) | (d, Domain::Unbounded) => d,
            (
                Domain::Rect {
                    x_min: a0,
                    x_max: a1,
                    y_min: b0,
                    y_max: b1,
                },
                Domain::Rect {
                    x_min: c0,
                    x_max: c1,
                    y_min: d0,
                    y_max: d1,
                },
            ) => Domain::Rect {
                x_min: a0.max(c0),
                x_max: a1.min(c1),
                y_min: b0.max(d0),
                y_max: b1.min(d1),
            },
        }
    }
}

/// Why a terrain query failed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum TerrainError {
    /// The point lies outside the terrain's domain.
    #[error(
        "point ({x:.4}, {y:.4}) m is outside the terrain, which covers {domain}; extend the map or keep the vehicle on it"
    )]
    OutOfBounds {
        /// x of the query, metres.
        x: f64,
        /// y of the query, metres.
        y: f64,
        /// The terrain's domain.
        domain: Domain,
    },
    /// The point falls in (or interpolates from) a no-data cell of a grid.
    #[error("point ({x:.4}, {y:.4}) m touches a no-data cell of the grid")]
    NoData {
        /// x of the query, metres.
        x: f64,
        /// y of the query, metres.
        y: f64,
    },
    /// The query coordinates are NaN or infinite.
    #[error("terrain queried at a non-finite point ({x}, {y})")]
    NonFinite {
        /// x of the query.
        x: f64,
        /// y of the query.
        y: f64,
    },
}

/// A height field z = h(x, y) over the world's horizontal plane (world frame: x, y horizontal,
/// z up, metres).
///
/// Queries are fallible: a point outside a bounded terrain or in a no-data cell is an error,
/// never a silent extrapolation.
pub trait Terrain: Send + Sync + std::fmt::Debug {
    /// Height and gradient at (x, y) in one call (the hot path needs both).
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError>;

    /// The domain the terrain is defined on.
    fn domain(&self) -> Domain;

    /// Height at (x, y), metres.
    fn height(&self, x: f64, y: f64) -> Result<f64, TerrainError> {
        self.sample(x, y).map(|s| s.height)
    }

    /// Upward unit normal at (x, y).
    fn normal(&self, x: f64, y: f64) -> Result<Vector3<f64>, TerrainError> {
        self.sample(x, y).map(|s| s.normal())
    }

    /// The terrain's *feature length*, m: the shortest horizontal distance over which its
    /// slope changes appreciably — a wave's 1/k (its wavelength over 2π), a bump's σ, a crater's
    /// rim width or a third of its radius (whichever is shorter), a grid's cell spacing; the
    /// shortest of a sum's terms; None for a plane (no features) and by default. The forward
    /// simulator keeps its steps a fraction of it, so a feature is never stepped over.
    fn feature_length(&self) -> Option<f64> {
        None
    }
}

/// The shorter of two optional feature lengths (None = no features).
pub fn shorter_feature(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, None) => a,
        (None, b) => b,
    }
}

impl<T: Terrain + ?Sized> Terrain for &T {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        (**self).sample(x, y)
    }
    fn domain(&self) -> Domain {
        (**self).domain()
    }
    fn feature_length(&self) -> Option<f64> {
        (**self).feature_length()
    }
}

impl<T: Terrain + ?Sized> Terrain for Box<T> {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        (**self).sample(x, y)
    }
    fn domain(&self) -> Domain {
        (**self).domain()
    }
    fn feature_length(&self) -> Option<f64> {
        (**self).feature_length()
    }
}

impl<T: Terrain + ?Sized> Terrain for std::sync::Arc<T> {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        (**self).sample(x, y)
    }
    fn domain(&self) -> Domain {
        (**self).domain()
    }
    fn feature_length(&self) -> Option<f64> {
        (**self).feature_length()
    }
}

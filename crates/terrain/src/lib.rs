//! roughtraj-terrain: height fields z = h(x, y) for rough-terrain trajectory generation.
//!
//! (Crate documentation is being written; the `Terrain` trait below is the contract the other
//! crates build on.)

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

impl Domain {
    /// Whether (x, y) lies in the domain (NaN coordinates never do).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        match *self {
            Domain::Unbounded => x.is_finite() && y.is_finite(),
            Domain::Rect { x_min, x_max, y_min, y_max } => {
                x >= x_min && x <= x_max && y >= y_min && y <= y_max
            }
        }
    }
}

/// Why a terrain query failed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum TerrainError {
    /// The point lies outside the terrain's domain.
    #[error("point ({x:.4}, {y:.4}) m is outside the terrain's domain {domain:?}; extend the map or keep the vehicle on it")]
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
}

impl<T: Terrain + ?Sized> Terrain for &T {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        (**self).sample(x, y)
    }
    fn domain(&self) -> Domain {
        (**self).domain()
    }
}

impl<T: Terrain + ?Sized> Terrain for Box<T> {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        (**self).sample(x, y)
    }
    fn domain(&self) -> Domain {
        (**self).domain()
    }
}

impl<T: Terrain + ?Sized> Terrain for std::sync::Arc<T> {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        (**self).sample(x, y)
    }
    fn domain(&self) -> Domain {
        (**self).domain()
    }
}

/// A plane z = height + slope_x·x + slope_y·y (metres; slopes are dz/dx and dz/dy).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Plane {
    /// Height at the origin, metres.
    pub height: f64,
    /// dz/dx.
    pub slope_x: f64,
    /// dz/dy.
    pub slope_y: f64,
}

impl Plane {
    /// The flat plane z = 0.
    pub const FLAT: Plane = Plane { height: 0.0, slope_x: 0.0, slope_y: 0.0 };
}

impl Terrain for Plane {
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        if !(x.is_finite() && y.is_finite()) {
            return Err(TerrainError::NonFinite { x, y });
        }
        Ok(TerrainSample {
            height: self.height + self.slope_x * x + self.slope_y * y,
            dz_dx: self.slope_x,
            dz_dy: self.slope_y,
        })
    }
    fn domain(&self) -> Domain {
        Domain::Unbounded
    }
}

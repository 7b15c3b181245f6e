//! Regular height grids (DEMs) and their bilinear / bicubic interpolants.
//!
//! # Layout
//! A [`Grid`] holds `nrows × ncols` height *nodes* (metres). Node (col c, row r) sits at world
//! position (origin_x + c·spacing_x, origin_y + r·spacing_y): **row 0 is the southern row (smallest
//! y)** and rows go northwards; `heights[r·ncols + c]`. (File readers flip north-to-south rasters
//! into this order.) NaN marks a no-data node. The grid is defined on the closed rectangle spanned
//! by its nodes.
//!
//! # Interpolants
//! With (tx, ty) ∈ [0, 1]² the position inside a cell:
//! - [`Interpolation::Bilinear`]: z = Σ wᵢ(tx) wⱼ(ty) z_ij with w₀(t) = 1 − t, w₁(t) = t. C⁰;
//!   reproduces planes exactly; gradient discontinuous across cell edges.
//! - [`Interpolation::Bicubic`]: Keys cubic convolution (a = −½, Catmull-Rom) over the 4×4
//!   neighbourhood, weights w₋₁ = (−t + 2t² − t³)/2, w₀ = (2 − 5t² + 3t³)/2,
//!   w₁ = (t + 4t² − 3t³)/2, w₂ = (−t² + t³)/2. C¹ everywhere; reproduces planes (and quadratics)
//!   exactly; at the border, the missing outer node is extrapolated as f₋₁ = 3f₀ − 3f₁ + f₂
//!   (Keys' boundary condition; 2f₀ − f₁ when only two nodes exist along that axis).
//!
//! Both return the exact gradient of the interpolant (derivatives of the weights), not a finite
//! difference. A query whose stencil touches a no-data node fails with [`TerrainError::NoData`].

use crate::analytic::check_point;
use crate::{Domain, Terrain, TerrainError, TerrainSample};

/// Why a grid could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// A spacing is zero, negative or not finite.
    #[error("grid `{field}` = {} must be finite and > 0 (metres between adjacent nodes)", crate::Num(*value))]
    NonPositiveSpacing {
        /// `spacing_x` or `spacing_y`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The origin is not finite.
    #[error("grid `{field}` = {} must be finite (world coordinate of node (0, 0), metres)", crate::Num(*value))]
    NonFiniteOrigin {
        /// `origin_x` or `origin_y`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// The origin is so far from (0, 0) that f64 coordinates lose precision.
    #[error(
        "grid `{field}` = {} m is beyond ±1e7 m, where coordinates lose precision; use a local origin",
        crate::Num(*value)
    )]
    FarOrigin {
        /// `origin_x` or `origin_y`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A height so large that f64 loses sub-millimetre precision.
    #[error(
        "grid height {} m at column {col}, row {row} (row 0 = south) is beyond ±1e6 m, where heights lose precision; subtract a local datum",
        crate::Num(*value)
    )]
    FarHeight {
        /// Column index.
        col: usize,
        /// Row index (0 = south).
        row: usize,
        /// The height.
        value: f64,
    },
    /// Fewer than 2 nodes along an axis: no cell to interpolate in.
    #[error("grid has {ncols} column(s) × {nrows} row(s); at least 2 × 2 nodes are needed")]
    TooFewNodes {
        /// Columns given.
        ncols: usize,
        /// Rows given.
        nrows: usize,
    },
    /// ncols·nrows overflows or cannot be allocated.
    #[error(
        "grid of {ncols} × {nrows} nodes is too large to hold in memory; crop or downsample it"
    )]
    TooLarge {
        /// Columns given.
        ncols: usize,
        /// Rows given.
        nrows: usize,
    },
    /// The height vector's length is not ncols·nrows.
    #[error("grid expects ncols·nrows = {expected} heights but got {found}")]
    HeightCount {
        /// ncols·nrows.
        expected: usize,
        /// Length given.
        found: usize,
    },
    /// A height is ±∞ (use NaN for no-data).
    #[error(
        "grid height at column {col}, row {row} (row 0 = south) is infinite; use NaN for no-data"
    )]
    InfiniteHeight {
        /// Column index.
        col: usize,
        /// Row index (0 = south).
        row: usize,
    },
}

/// Placement and size of a regular grid (world frame, metres).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GridGeometry {
    /// x of node (0, 0) — the south-west node — metres.
    pub origin_x: f64,
    /// y of node (0, 0), metres.
    pub origin_y: f64,
    /// Distance between columns along x, metres (> 0).
    pub spacing_x: f64,
    /// Distance between rows along y, metres (> 0).
    pub spacing_y: f64,
    /// Number of columns (nodes along x), ≥ 2.
    pub ncols: usize,
    /// Number of rows (nodes along y), ≥ 2.
    pub nrows: usize,
}

impl GridGeometry {
    /// Checks spacings, origin and node counts; returns ncols·nrows.
    pub fn validate(&self) -> Result<usize, GridError> {
        for (field, value) in [("spacing_x", self.spacing_x), ("spacing_y", self.spacing_y)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(GridError::NonPositiveSpacing { field, value });
            }
        }
        for (field, value) in [("origin_x", self.origin_x), ("origin_y", self.origin_y)] {
            if !value.is_finite() {
                return Err(GridError::NonFiniteOrigin { field, value });
            }
            if value.abs() > crate::analytic::MAX_COORDINATE_M {
                return Err(GridError::FarOrigin { field, value });
            }
        }
        let (ncols, nrows) = (self.ncols, self.nrows);
        if ncols < 2 || nrows < 2 {
            return Err(GridError::TooFewNodes { ncols, nrows });
        }
        ncols
            .checked_mul(nrows)
            .ok_or(GridError::TooLarge { ncols, nrows })
    }

    /// The closed rectangle spanned by the nodes.
    pub fn domain(&self) -> Domain {
        Domain::Rect {
            x_min: self.origin_x,
            x_max: self.origin_x + (self.ncols.saturating_sub(1)) as f64 * self.spacing_x,
            y_min: self.origin_y,
            y_max: self.origin_y + (self.nrows.saturating_sub(1)) as f64 * self.spacing_y,
        }
    }

    /// World position (x, y) of node (`col`, `row`), metres (row 0 = south).
    pub fn node_position(&self, col: usize, row: usize) -> (f64, f64) {
        (
            self.origin_x + col as f64 * self.spacing_x,
            self.origin_y + row as f64 * self.spacing_y,
        )
    }
}

/// A regular grid of height nodes; see the [module docs](self) for the layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    geometry: GridGeometry,
    heights: Vec<f64>,
}

impl Grid {
    /// A grid from row-major heights, **row 0 = south** (`heights[row·ncols + col]`, metres; NaN
    /// = no data).
    pub fn new(geometry: GridGeometry, heights: Vec<f64>) -> Result<Self, GridError> {
        let expected = geometry.validate()?;
        if heights.len() != expected {
            return Err(GridError::HeightCount {
                expected,
                found: heights.len(),
            });
        }
        if let Some(k) = heights.iter().position(|h| h.is_infinite()) {
            return Err(GridError::InfiniteHeight {
                col: k % geometry.ncols,
                row: k / geometry.ncols,
            });
        }
        if let Some(k) = heights
            .iter()
            .position(|h| h.abs() > crate::analytic::MAX_HEIGHT_M)
        {
            return Err(GridError::FarHeight {
                col: k % geometry.ncols,
                row: k / geometry.ncols,
                value: heights[k],
            });
        }
        Ok(Grid { geometry, heights })
    }

    /// Samples `terrain` at every node of `geometry`. Nodes where the terrain has no answer
    /// (outside its domain, no-data) become no-data nodes; check [`Grid::no_data_count`].
    pub fn sample_terrain<T: Terrain + ?Sized>(
        terrain: &T,
        geometry: GridGeometry,
    ) -> Result<Self, GridError> {
        let n = geometry.validate()?;
        let mut heights = Vec::new();
        heights
            .try_reserve_exact(n)
            .map_err(|_| GridError::TooLarge {
                ncols: geometry.ncols,
                nrows: geometry.nrows,
            })?;
        for row in 0..geometry.nrows {
            for col in 0..geometry.ncols {
                let (x, y) = geometry.node_position(col, row);
                heights.push(terrain.height(x, y).unwrap_or(f64::NAN));
            }
        }
        Grid::new(geometry, heights)
    }

    /// Placement and size.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// All heights, row-major, row 0 = south, metres (NaN = no data).
    pub fn heights(&self) -> &[f64] {
        &self.heights
    }

    /// Height of node (`col`, `row`) (row 0 = south), metres; `None` if out of range or no data.
    pub fn node_height(&self, col: usize, row: usize) -> Option<f64> {
        if col >= self.geometry.ncols || row >= self.geometry.nrows {
            return None;
        }
        self.heights
            .get(row * self.geometry.ncols + col)
            .copied()
            .filter(|h| !h.is_nan())
    }

    /// Number of no-data nodes.
    pub fn no_data_count(&self) -> usize {
        self.heights.iter().filter(|h| h.is_nan()).count()
    }

    /// Moves the heights out (row-major, row 0 = south).
    pub fn into_heights(self) -> Vec<f64> {
        self.heights
    }
}

/// How a grid is interpolated between nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// Bilinear: C⁰, 2×2 stencil.
    Bilinear,
    /// Keys cubic convolution: C¹, 4×4 stencil.
    #[default]
    Bicubic,
}

/// What a grid does with a query outside its domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EdgeMode {
    /// Return [`TerrainError::OutOfBounds`] (the default: never extrapolate silently).
    #[default]
    Error,
    /// Clamp the query onto the domain's border: the height is the border's height and the
    /// gradient component along each clamped axis is zero (the gradient of the clamped surface).
    Clamp,
}

/// A [`Grid`] seen as a [`Terrain`] through an [`Interpolation`] and an [`EdgeMode`].
#[derive(Debug, Clone, PartialEq)]
pub struct GridTerrain {
    grid: Grid,
    interpolation: Interpolation,
    edge_mode: EdgeMode,
    domain: Domain,
    inv_dx: f64,
    inv_dy: f64,
}

impl GridTerrain {
    /// `grid` interpolated with `interpolation`, erroring outside its domain.
    pub fn new(grid: Grid, interpolation: Interpolation) -> Self {
        let g = grid.geometry;
        GridTerrain {
            domain: g.domain(),
            inv_dx: 1.0 / g.spacing_x,
            inv_dy: 1.0 / g.spacing_y,
            grid,
            interpolation,
            edge_mode: EdgeMode::Error,
        }
    }

    /// The same terrain with another edge mode.
    pub fn with_edge_mode(mut self, edge_mode: EdgeMode) -> Self {
        self.edge_mode = edge_mode;
        self
    }

    /// The underlying grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    /// The interpolation in use.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }
    /// The edge mode in use.
    pub fn edge_mode(&self) -> EdgeMode {
        self.edge_mode
    }
    /// Moves the grid out.
    pub fn into_grid(self) -> Grid {
        self.grid
    }

    #[inline]
    fn at(&self, col: usize, row: usize) -> f64 {
        // Indices are kept in range by the callers; NaN (treated as no-data) if not.
        self.grid
            .heights
            .get(row * self.grid.geometry.ncols + col)
            .copied()
            .unwrap_or(f64::NAN)
    }

    /// Interpolated (z, ∂z/∂tx, ∂z/∂ty) in cell (i, j) at local (tx, ty).
    #[inline]
    fn bilinear(&self, i: usize, j: usize, tx: f64, ty: f64) -> (f64, f64, f64) {
        let nc = self.grid.geometry.ncols;
        let k = j * nc + i;
        let h = &self.grid.heights;
        let (Some(&[z00, z10]), Some(&[z01, z11])) = (h.get(k..k + 2), h.get(k + nc..k + nc + 2))
        else {
            return (f64::NAN, f64::NAN, f64::NAN);
        };
        let south = z00 + tx * (z10 - z00);
        let north = z01 + tx * (z11 - z01);
        let z = south + ty * (north - south);
        let dtx = (1.0 - ty) * (z10 - z00) + ty * (z11 - z01);
        let dty = north - south;
        (z, dtx, dty)
    }

    /// The four nodes of row `row` at columns i−1 ..= i+2, extrapolating past the borders.
    #[inline]
    fn row4(&self, row: usize, i: usize) -> [f64; 4] {
        let n = self.grid.geometry.ncols;
        let f = |c: usize| self.at(c, row);
        let left = if i >= 1 {
            f(i - 1)
        } else {
            extrapolate(f(0), f(1), (n >= 3).then(|| f(2)))
        };
        let right = if i + 2 < n {
            f(i + 2)
        } else {
            extrapolate(f(n - 1), f(n - 2), (n >= 3).then(|| f(n - 3)))
        };
        [left, f(i), f(i + 1), right]
    }

    /// The 4×4 stencil p[b][a] = node (i − 1 + a, j − 1 + b), with border extrapolation.
    #[inline]
    fn stencil(&self, i: usize, j: usize) -> [[f64; 4]; 4] {
        let g = &self.grid.geometry;
        let (nc, nr) = (g.ncols, g.nrows);
        if i >= 1 && i + 2 < nc && j >= 1 && j + 2 < nr {
            let h = &self.grid.heights;
            let mut p = [[f64::NAN; 4]; 4];
            for (b, row) in p.iter_mut().enumerate() {
                let start = (j - 1 + b) * nc + (i - 1);
                if let Some(s) = h.get(start..start + 4) {
                    row.copy_from_slice(s);
                }
            }
            return p;
        }
        let r = |row: usize| self.row4(row, i);
        let below = if j >= 1 {
            r(j - 1)
        } else {
            extrapolate4(r(0), r(1), (nr >= 3).then(|| r(2)))
        };
        let above = if j + 2 < nr {
            r(j + 2)
        } else {
            extrapolate4(r(nr - 1), r(nr - 2), (nr >= 3).then(|| r(nr - 3)))
        };
        [below, r(j), r(j + 1), above]
    }

    #[inline]
    fn bicubic(&self, i: usize, j: usize, tx: f64, ty: f64) -> (f64, f64, f64) {
        let p = self.stencil(i, j);
        let (wx, dwx) = keys_weights(tx);
        let (wy, dwy) = keys_weights(ty);
        let (mut z, mut dtx, mut dty) = (0.0, 0.0, 0.0);
        for b in 0..4 {
            let row = &p[b];
            let rz = wx[0] * row[0] + wx[1] * row[1] + wx[2] * row[2] + wx[3] * row[3];
            let rd = dwx[0] * row[0] + dwx[1] * row[1] + dwx[2] * row[2] + dwx[3] * row[3];
            z += wy[b] * rz;
            dty += dwy[b] * rz;
            dtx += wy[b] * rd;
        }
        (z, dtx, dty)
    }
}

/// Value one node beyond `f0` (away from `f1`): Keys' 3f₀ − 3f₁ + f₂, or 2f₀ − f₁ without f₂.
#[inline]
fn extrapolate(f0: f64, f1: f64, f2: Option<f64>) -> f64 {
    match f2 {
        Some(f2) => 3.0 * f0 - 3.0 * f1 + f2,
        None => 2.0 * f0 - f1,
    }
}

#[inline]
fn extrapolate4(f0: [f64; 4], f1: [f64; 4], f2: Option<[f64; 4]>) -> [f64; 4] {
    std::array::from_fn(|k| extrapolate(f0[k], f1[k], f2.map(|f| f[k])))
}

/// Keys (a = −½) cubic-convolution weights for nodes −1, 0, 1, 2 and their t-derivatives.
#[inline]
fn keys_weights(t: f64) -> ([f64; 4], [f64; 4]) {
    let t2 = t * t;
    let t3 = t2 * t;
    (
        [
            0.5 * (-t + 2.0 * t2 - t3),
            0.5 * (2.0 - 5.0 * t2 + 3.0 * t3),
            0.5 * (t + 4.0 * t2 - 3.0 * t3),
            0.5 * (t3 - t2),
        ],
        [
            0.5 * (-1.0 + 4.0 * t - 3.0 * t2),
            0.5 * (-10.0 * t + 9.0 * t2),
            0.5 * (1.0 + 8.0 * t - 9.0 * t2),
            0.5 * (3.0 * t2 - 2.0 * t),
        ],
    )
}

/// Cell index along one axis and the local coordinate in it, for a normalised coordinate
/// f = (x − origin)/spacing ∈ [0, n − 1].
#[inline]
fn locate(f: f64, n: usize) -> (usize, f64) {
    // f ≥ 0 here; `as` saturates, and the min keeps the last node inside the last cell.
    let i = (f.floor() as usize).min(n - 2);
    (i, f - i as f64)
}

impl Terrain for GridTerrain {
    #[inline]
    fn sample(&self, x: f64, y: f64) -> Result<TerrainSample, TerrainError> {
        check_point(x, y)?;
        let Domain::Rect {
            x_min,
            x_max,
            y_min,
            y_max,
        } = self.domain
        else {
            return Err(TerrainError::OutOfBounds {
                x,
                y,
                domain: self.domain,
            });
        };
        let (mut qx, mut qy) = (x, y);
        let (mut keep_x, mut keep_y) = (1.0, 1.0);
        if !self.domain.contains(x, y) {
            if self.edge_mode == EdgeMode::Error {
                return Err(TerrainError::OutOfBounds {
                    x,
                    y,
                    domain: self.domain,
                });
            }
            if !(x_min..=x_max).contains(&x) {
                qx = x.clamp(x_min, x_max);
                keep_x = 0.0;
            }
            if !(y_min..=y_max).contains(&y) {
                qy = y.clamp(y_min, y_max);
                keep_y = 0.0;
            }
        }
        let g = &self.grid.geometry;
        let (i, tx) = locate((qx - g.origin_x) * self.inv_dx, g.ncols);
        let (j, ty) = locate((qy - g.origin_y) * self.inv_dy, g.nrows);
        let (z, dtx, dty) = match self.interpolation {
            Interpolation::Bilinear => self.bilinear(i, j, tx, ty),
            Interpolation::Bicubic => self.bicubic(i, j, tx, ty),
        };
        if z.is_nan() || dtx.is_nan() || dty.is_nan() {
            return Err(TerrainError::NoData { x, y });
        }
        Ok(TerrainSample {
            height: z,
            dz_dx: keep_x * dtx * self.inv_dx,
            dz_dy: keep_y * dty * self.inv_dy,
        })
    }

    fn domain(&self) -> Domain {
        self.domain
    }

    /// The shorter cell spacing: interpolation changes its polynomial piece at every cell edge.
    fn feature_length(&self) -> Option<f64> {
        let g = self.grid.geometry;
        Some(g.spacing_x.min(g.spacing_y))
    }
}

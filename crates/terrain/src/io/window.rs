//! [`Window`]: a bounding box of a grid file to load, so a map much larger than memory (or than
//! [`ReadLimits::max_cells`](super::ReadLimits::max_cells)) can be used one region at a time.
//!
//! The readers load the nodes of the cells that hold the box **plus two nodes of margin** on
//! every side (clipped to the grid): bilinear and bicubic interpolation (a 4 × 4 stencil) then give,
//! everywhere inside the box, exactly the heights and gradients of the whole grid. The cell limit
//! applies to the window, not to the file; a GeoTIFF window decodes only the strips or tiles it
//! touches, an ESRI grid is streamed and only the window's values are kept.

use std::ops::Range;

use super::{GridIoError, ReadLimits};
use crate::grid::GridError;
use crate::grid::GridGeometry;

/// Nodes of margin loaded beyond each side of a [`Window`].
pub const WINDOW_MARGIN_NODES: usize = 2;

/// An axis-aligned bounding box in world coordinates (metres), `x_min < x_max`, `y_min < y_max`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Window {
    /// West edge, m.
    pub x_min: f64,
    /// East edge, m.
    pub x_max: f64,
    /// South edge, m.
    pub y_min: f64,
    /// North edge, m.
    pub y_max: f64,
}

impl Window {
    /// A checked window: every bound finite, `x_min < x_max` and `y_min < y_max`.
    pub fn new(x_min: f64, x_max: f64, y_min: f64, y_max: f64) -> Result<Self, GridIoError> {
        let w = Window {
            x_min,
            x_max,
            y_min,
            y_max,
        };
        w.check()?;
        Ok(w)
    }

    /// Checks the bounds (see [`Window::new`]).
    pub fn check(&self) -> Result<(), GridIoError> {
        let finite = [self.x_min, self.x_max, self.y_min, self.y_max]
            .iter()
            .all(|v| v.is_finite());
        if !finite || self.x_min >= self.x_max || self.y_min >= self.y_max {
            return Err(GridIoError::BadWindow {
                window: self.describe(),
            });
        }
        Ok(())
    }

    pub(crate) fn describe(&self) -> String {
        format!(
            "x ∈ [{}, {}] m, y ∈ [{}, {}] m",
            crate::Num(self.x_min),
            crate::Num(self.x_max),
            crate::Num(self.y_min),
            crate::Num(self.y_max)
        )
    }

    /// The node ranges (columns west to east, rows **south to north**, as in
    /// [`Grid`](crate::Grid)) this window loads from a grid of geometry `g`: the nodes of the
    /// cells holding the box plus [`WINDOW_MARGIN_NODES`] on each side, clipped to the grid.
    ///
    /// Fails with [`GridIoError::BadWindow`] for a malformed box and
    /// [`GridIoError::WindowOutside`] when it does not overlap the grid's nodes.
    pub fn node_ranges(
        &self,
        g: &GridGeometry,
    ) -> Result<(Range<usize>, Range<usize>), GridIoError> {
        self.check()?;
        let cols = axis_range(self.x_min, self.x_max, g.origin_x, g.spacing_x, g.ncols);
        let rows = axis_range(self.y_min, self.y_max, g.origin_y, g.spacing_y, g.nrows);
        match (cols, rows) {
            (Some(c), Some(r)) => Ok((c, r)),
            _ => Err(GridIoError::WindowOutside {
                window: self.describe(),
                domain: g.domain().to_string(),
            }),
        }
    }
}

/// Nodes k of an axis (positions origin + k·spacing, 0 ≤ k < n) covering [lo, hi] with the
/// margin, or `None` if [lo, hi] misses the nodes' span.
fn axis_range(lo: f64, hi: f64, origin: f64, spacing: f64, n: usize) -> Option<Range<usize>> {
    let last = n.checked_sub(1)?;
    let span_end = origin + last as f64 * spacing;
    if hi < origin || lo > span_end {
        return None;
    }
    let margin = WINDOW_MARGIN_NODES as f64;
    // Clamped in f64 first, so the casts cannot saturate on huge boxes.
    let first = ((lo - origin) / spacing).floor() - margin;
    let end = ((hi - origin) / spacing).ceil() + margin + 1.0;
    let first = first.clamp(0.0, last as f64) as usize;
    let end = end.clamp(1.0, n as f64) as usize;
    (first < end).then_some(first..end)
}

/// What a reader fills: the node ranges of `window` in the whole raster (all of it for `None`),
/// the kept part's geometry, and its heights, allocated (NaN) only after the kept size has passed
/// `limits`.
pub(crate) struct Windowed {
    /// Kept columns of the whole raster (west to east).
    pub cols: Range<usize>,
    /// Kept rows of the whole raster (south to north).
    pub rows: Range<usize>,
    /// The kept part's geometry.
    pub geometry: GridGeometry,
    /// Its heights, row-major from the south-west node, all NaN.
    pub values: Vec<f64>,
}

impl Windowed {
    /// The part of `full` (already validated) that `window` keeps.
    pub(crate) fn new(
        full: &GridGeometry,
        window: Option<&Window>,
        limits: &ReadLimits,
    ) -> Result<Self, GridIoError> {
        let (cols, rows) = match window {
            Some(w) => w.node_ranges(full)?,
            None => (0..full.ncols, 0..full.nrows),
        };
        let (ncols, nrows) = (cols.len(), rows.len());
        GridIoError::check_cells(ncols, nrows, limits)?;
        let geometry = GridGeometry {
            origin_x: full.origin_x + cols.start as f64 * full.spacing_x,
            origin_y: full.origin_y + rows.start as f64 * full.spacing_y,
            ncols,
            nrows,
            ..*full
        };
        let cells = geometry.validate()?;
        let mut values: Vec<f64> = Vec::new();
        values
            .try_reserve_exact(cells)
            .map_err(|_| GridError::TooLarge { ncols, nrows })?;
        values.resize(cells, f64::NAN);
        Ok(Self {
            cols,
            rows,
            geometry,
            values,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry() -> GridGeometry {
        GridGeometry {
            origin_x: 10.0,
            origin_y: -5.0,
            spacing_x: 0.5,
            spacing_y: 2.0,
            ncols: 100,
            nrows: 40,
        }
    }

    #[test]
    fn a_window_covers_its_box_with_two_nodes_of_margin() {
        // x ∈ [20, 21]: nodes 20..=22 inside, so 18..25 with the margin; y ∈ [1, 3]: nodes 3..=4.
        let w = Window::new(20.0, 21.0, 1.0, 3.0).unwrap();
        let (c, r) = w.node_ranges(&geometry()).unwrap();
        assert_eq!((c, r), (18..25, 1..7));
        // Off-node bounds round outwards.
        let w = Window::new(20.1, 20.9, 1.1, 2.9).unwrap();
        assert_eq!(w.node_ranges(&geometry()).unwrap(), (18..25, 1..7));
    }

    #[test]
    fn a_window_is_clipped_to_the_grid_and_refused_off_it() {
        let g = geometry();
        let all = Window::new(-1e9, 1e9, -1e9, 1e9).unwrap();
        assert_eq!(all.node_ranges(&g).unwrap(), (0..100, 0..40));
        let edge = Window::new(59.5, 70.0, 73.0, 80.0).unwrap(); // the north-east node only
        assert_eq!(edge.node_ranges(&g).unwrap(), (97..100, 37..40));
        let off = Window::new(60.0, 70.0, 0.0, 1.0).unwrap();
        assert!(matches!(
            off.node_ranges(&g),
            Err(GridIoError::WindowOutside { .. })
        ));
    }

    #[test]
    fn malformed_windows_are_refused() {
        for (a, b, c, d) in [
            (1.0, 1.0, 0.0, 1.0),
            (2.0, 1.0, 0.0, 1.0),
            (0.0, 1.0, 0.0, f64::NAN),
            (f64::NEG_INFINITY, 1.0, 0.0, 1.0),
        ] {
            assert!(matches!(
                Window::new(a, b, c, d),
                Err(GridIoError::BadWindow { .. })
            ));
        }
    }
}

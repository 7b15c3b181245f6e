//! The terrain mesh: the terrain sampled on a regular grid over the region a view shows.

use roughtraj_terrain::{Domain, Terrain};

use crate::{ViewError, ViewOptions};

/// The no-data marker of a quantised height.
pub(crate) const NO_DATA: u16 = u16::MAX;

/// A rectangle of the world's horizontal plane, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Region {
    /// Smallest x, m.
    pub x_min: f64,
    /// Largest x, m.
    pub x_max: f64,
    /// Smallest y, m.
    pub y_min: f64,
    /// Largest y, m.
    pub y_max: f64,
}

impl Region {
    /// The smallest region holding every point, grown on each side by `margin_m` or by
    /// `margin_fraction` of its longer side, whichever is more, and clipped to `domain`; None
    /// when there is no point or the clipped region is empty.
    pub fn around(
        points: impl IntoIterator<Item = (f64, f64)>,
        margin_m: f64,
        margin_fraction: f64,
        domain: &Domain,
    ) -> Option<Region> {
        let mut r = Region {
            x_min: f64::INFINITY,
            x_max: f64::NEG_INFINITY,
            y_min: f64::INFINITY,
            y_max: f64::NEG_INFINITY,
        };
        for (x, y) in points {
            if x.is_finite() && y.is_finite() {
                r.x_min = r.x_min.min(x);
                r.x_max = r.x_max.max(x);
                r.y_min = r.y_min.min(y);
                r.y_max = r.y_max.max(y);
            }
        }
        if r.x_min > r.x_max {
            return None;
        }
        let margin_m = margin_m.max(margin_fraction * (r.x_max - r.x_min).max(r.y_max - r.y_min));
        r.x_min -= margin_m;
        r.x_max += margin_m;
        r.y_min -= margin_m;
        r.y_max += margin_m;
        if let Domain::Rect {
            x_min,
            x_max,
            y_min,
            y_max,
        } = *domain
        {
            r.x_min = r.x_min.max(x_min);
            r.x_max = r.x_max.min(x_max);
            r.y_min = r.y_min.max(y_min);
            r.y_max = r.y_max.min(y_max);
        }
        (r.x_min < r.x_max && r.y_min < r.y_max).then_some(r)
    }
}

/// Heights on a regular grid: point (i, j) is at (x0 + i·dx, y0 + j·dy), row-major in j
/// (`heights[j·nx + i]`); NaN where the terrain has no data.
#[derive(Debug, Clone, PartialEq)]
pub struct HeightMesh {
    /// x of the first column, m.
    pub x0: f64,
    /// y of the first row, m.
    pub y0: f64,
    /// Column spacing, m.
    pub dx: f64,
    /// Row spacing, m.
    pub dy: f64,
    /// Points per row (columns).
    pub nx: usize,
    /// Rows.
    pub ny: usize,
    /// Heights, m, `ny` rows of `nx`; NaN for no data.
    pub heights: Vec<f64>,
}

impl HeightMesh {
    /// Samples `terrain` over `region` at the finest spacing the options allow: cells of
    /// `finest_cell_m`, coarsened so that neither side has more than `max_mesh_side` cells.
    /// The grid spans the region exactly (the spacing is adjusted per axis).
    ///
    /// # Errors
    /// [`ViewError::InvalidOption`] for bad options, [`ViewError::NoTerrain`] if no point of the
    /// grid has data.
    pub fn sample(
        terrain: &dyn Terrain,
        region: Region,
        options: &ViewOptions,
    ) -> Result<HeightMesh, ViewError> {
        check_options(options)?;
        let (wx, wy) = (region.x_max - region.x_min, region.y_max - region.y_min);
        let cell = options
            .finest_cell_m
            .max(wx.max(wy) / options.max_mesh_side as f64);
        // Points = cells + 1; at least one cell per axis.
        let nx = ((wx / cell).ceil() as usize).clamp(1, options.max_mesh_side) + 1;
        let ny = ((wy / cell).ceil() as usize).clamp(1, options.max_mesh_side) + 1;
        let (dx, dy) = (wx / (nx - 1) as f64, wy / (ny - 1) as f64);
        let mut heights = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            // The last row and column land exactly on the region's edge (no round-off outside a
            // bounded map).
            let y = if j + 1 == ny {
                region.y_max
            } else {
                region.y_min + j as f64 * dy
            };
            for i in 0..nx {
                let x = if i + 1 == nx {
                    region.x_max
                } else {
                    region.x_min + i as f64 * dx
                };
                let h = terrain.height(x, y).ok().filter(|h| h.is_finite());
                heights.push(h.unwrap_or(f64::NAN));
            }
        }
        if heights.iter().all(|h| h.is_nan()) {
            return Err(ViewError::NoTerrain {
                x_min: region.x_min,
                x_max: region.x_max,
                y_min: region.y_min,
                y_max: region.y_max,
            });
        }
        Ok(HeightMesh {
            x0: region.x_min,
            y0: region.y_min,
            dx,
            dy,
            nx,
            ny,
            heights,
        })
    }

    /// (smallest, largest) height with data, m.
    pub fn height_range(&self) -> (f64, f64) {
        self.heights
            .iter()
            .filter(|h| !h.is_nan())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), h| {
                (lo.min(*h), hi.max(*h))
            })
    }

    /// The heights quantised to 16 bits: h ≈ z_min + k·z_step, k ∈ 0..=65534, with
    /// z_step = (z_max − z_min)/65534 (1 when flat); k = 65535 is no data. Returns
    /// (z_min, z_step, k).
    pub fn quantised(&self) -> (f64, f64, Vec<u16>) {
        let (lo, hi) = self.height_range();
        let steps = f64::from(NO_DATA - 1);
        let step = if hi > lo { (hi - lo) / steps } else { 1.0 };
        let k = self
            .heights
            .iter()
            .map(|h| {
                if h.is_nan() {
                    NO_DATA
                } else {
                    // In 0..=65534 by construction of `step`; the clamp only guards round-off.
                    ((h - lo) / step).round().clamp(0.0, steps) as u16
                }
            })
            .collect();
        (lo, step, k)
    }
}

fn check_options(o: &ViewOptions) -> Result<(), ViewError> {
    if !(2..=2048).contains(&o.max_mesh_side) {
        return Err(ViewError::InvalidOption {
            field: "max_mesh_side",
            reason: "must be in 2..=2048 cells",
        });
    }
    if !(o.finest_cell_m.is_finite() && o.finest_cell_m > 0.0) {
        return Err(ViewError::InvalidOption {
            field: "finest_cell_m",
            reason: "must be a positive number of metres",
        });
    }
    if !(o.margin_fraction.is_finite() && o.margin_fraction >= 0.0) {
        return Err(ViewError::InvalidOption {
            field: "margin_fraction",
            reason: "must be a non-negative fraction",
        });
    }
    if !(o.margin_m.is_finite() && o.margin_m >= 0.0) {
        return Err(ViewError::InvalidOption {
            field: "margin_m",
            reason: "must be a non-negative number of metres",
        });
    }
    Ok(())
}

/// A round contour interval (1, 2 or 5 × 10ᵏ m) giving at most about `target_lines` contour
/// lines over a height range of `range_m`; 0 when the range is zero or not finite (no lines).
pub fn nice_contour_interval(range_m: f64, target_lines: usize) -> f64 {
    if !(range_m.is_finite() && range_m > 0.0) || target_lines == 0 {
        return 0.0;
    }
    let raw = range_m / target_lines as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|step| *step >= raw * (1.0 - 1e-12))
        .unwrap_or(10.0 * magnitude)
}

#[cfg(test)]
mod tests {
    use super::*;
    use roughtraj_terrain::Plane;

    #[test]
    fn contour_interval_is_round_and_gives_at_most_the_target() {
        assert_eq!(nice_contour_interval(1.9, 12), 0.2);
        assert_eq!(nice_contour_interval(12.0, 12), 1.0);
        assert_eq!(nice_contour_interval(0.3, 12), 0.05);
        assert_eq!(nice_contour_interval(0.0, 12), 0.0);
        for range in [0.013, 0.7, 3.3, 45.0, 999.0] {
            let step = nice_contour_interval(range, 10);
            assert!(range / step <= 10.0 + 1e-9, "{range}: {step}");
            assert!(range / step > 2.0, "{range}: {step}");
        }
    }

    #[test]
    fn region_is_the_bounding_box_plus_margin_clipped_to_the_map() {
        let map = Domain::Rect {
            x_min: -1.0,
            x_max: 10.0,
            y_min: 0.0,
            y_max: 3.0,
        };
        let r = Region::around([(0.0, 1.0), (4.0, 2.0), (f64::NAN, 100.0)], 1.5, 0.0, &map);
        assert_eq!(
            r,
            Some(Region {
                x_min: -1.0,
                x_max: 5.5,
                y_min: 0.0,
                y_max: 3.0
            })
        );
        assert_eq!(Region::around([(50.0, 1.0)], 1.0, 0.0, &map), None);
        assert_eq!(Region::around([], 1.0, 0.0, &Domain::Unbounded), None);
        // A quarter of the longer side (4 m) is more than 0.5 m.
        let r = Region::around([(0.0, 1.0), (4.0, 2.0)], 0.5, 0.25, &Domain::Unbounded);
        assert_eq!(
            r,
            Some(Region {
                x_min: -1.0,
                x_max: 5.0,
                y_min: 0.0,
                y_max: 3.0
            })
        );
    }

    #[test]
    fn a_plane_is_sampled_exactly_and_quantised_within_half_a_step() {
        let plane = Plane::new(0.3, 0.1, -0.05).expect("finite");
        let region = Region {
            x_min: -2.0,
            x_max: 3.0,
            y_min: 1.0,
            y_max: 2.0,
        };
        let options = ViewOptions {
            max_mesh_side: 100,
            finest_cell_m: 0.01,
            margin_m: 0.0,
            margin_fraction: 0.0,
        };
        let m = HeightMesh::sample(&plane, region, &options).expect("plane");
        // 5 m at most 100 cells: 5 cm cells; 1 m over the same spacing: 20 cells.
        assert_eq!((m.nx, m.ny), (101, 21));
        assert!((m.dx - 0.05).abs() < 1e-12 && (m.dy - 0.05).abs() < 1e-12);
        let (z0, step, k) = m.quantised();
        for j in 0..m.ny {
            for i in 0..m.nx {
                let (x, y) = (m.x0 + i as f64 * m.dx, m.y0 + j as f64 * m.dy);
                let exact = 0.3 + 0.1 * x - 0.05 * y;
                let h = m.heights[j * m.nx + i];
                assert!((h - exact).abs() < 1e-12);
                let back = z0 + f64::from(k[j * m.nx + i]) * step;
                assert!((back - exact).abs() <= 0.5 * step + 1e-12);
            }
        }
        let (lo, hi) = m.height_range();
        assert!((lo - (0.3 - 0.2 - 0.1)).abs() < 1e-12);
        assert!((hi - (0.3 + 0.3 - 0.05)).abs() < 1e-12);
        assert_eq!(k.iter().copied().max(), Some(NO_DATA - 1));
    }

    #[test]
    fn bad_options_are_named() {
        let plane = Plane::FLAT;
        let region = Region {
            x_min: 0.0,
            x_max: 1.0,
            y_min: 0.0,
            y_max: 1.0,
        };
        let bad = ViewOptions {
            finest_cell_m: 0.0,
            ..ViewOptions::default()
        };
        assert!(matches!(
            HeightMesh::sample(&plane, region, &bad),
            Err(ViewError::InvalidOption {
                field: "finest_cell_m",
                ..
            })
        ));
    }
}

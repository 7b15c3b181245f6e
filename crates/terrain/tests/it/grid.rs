//! Grid interpolants: exactness, continuity, gradients, bounds, no-data.

use proptest::prelude::*;
use roughtraj_terrain::{
    EdgeMode, Grid, GridError, GridGeometry, GridTerrain, Interpolation, Plane, Terrain,
    TerrainError, Wave,
};

const BOTH: [Interpolation; 2] = [Interpolation::Bilinear, Interpolation::Bicubic];

fn geometry(ncols: usize, nrows: usize) -> GridGeometry {
    GridGeometry {
        origin_x: -3.0,
        origin_y: 2.0,
        spacing_x: 0.5,
        spacing_y: 0.25,
        ncols,
        nrows,
    }
}

/// Heights from a deterministic pseudo-random sequence in [−1, 1] (seeded).
fn random_heights(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (0..n)
        .map(|_| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        })
        .collect()
}

fn random_grid(ncols: usize, nrows: usize, seed: u64, interp: Interpolation) -> GridTerrain {
    let g = geometry(ncols, nrows);
    GridTerrain::new(
        Grid::new(g, random_heights(ncols * nrows, seed)).unwrap(),
        interp,
    )
}

proptest! {
    #[test]
    fn both_interpolants_reproduce_any_plane(
        z0 in -5.0..5.0f64, sx in -2.0..2.0f64, sy in -2.0..2.0f64,
        ncols in 2usize..7, nrows in 2usize..7, fx in 0.0..=1.0f64, fy in 0.0..=1.0f64,
    ) {
        let plane = Plane::new(z0, sx, sy).unwrap();
        let g = geometry(ncols, nrows);
        let grid = Grid::sample_terrain(&plane, g).unwrap();
        let x = g.origin_x + fx * (ncols - 1) as f64 * g.spacing_x;
        let y = g.origin_y + fy * (nrows - 1) as f64 * g.spacing_y;
        for interp in BOTH {
            let s = GridTerrain::new(grid.clone(), interp).sample(x, y).unwrap();
            prop_assert!((s.height - plane.height(x, y).unwrap()).abs() < 1e-11, "{interp:?}");
            prop_assert!((s.dz_dx - sx).abs() < 1e-10 && (s.dz_dy - sy).abs() < 1e-10, "{interp:?} {s:?}");
        }
    }

    #[test]
    fn bicubic_reproduces_quadratics_including_border_cells(
        a in -1.0..1.0f64, b in -1.0..1.0f64, c in -1.0..1.0f64,
        fx in 0.0..=1.0f64, fy in 0.0..=1.0f64,
    ) {
        // Keys' cubic convolution with its boundary rule is exact for degree ≤ 2 per axis.
        let q = |x: f64, y: f64| a * x * x + b * x * y + c * y * y;
        let g = geometry(6, 5);
        let mut heights = Vec::new();
        for row in 0..g.nrows {
            for col in 0..g.ncols {
                let (x, y) = g.node_position(col, row);
                heights.push(q(x, y));
            }
        }
        let t = GridTerrain::new(Grid::new(g, heights).unwrap(), Interpolation::Bicubic);
        let x = g.origin_x + fx * 5.0 * g.spacing_x;
        let y = g.origin_y + fy * 4.0 * g.spacing_y;
        let s = t.sample(x, y).unwrap();
        prop_assert!((s.height - q(x, y)).abs() < 1e-10);
        prop_assert!((s.dz_dx - (2.0 * a * x + b * y)).abs() < 1e-9);
        prop_assert!((s.dz_dy - (b * x + 2.0 * c * y)).abs() < 1e-9);
    }

    #[test]
    fn interpolant_gradients_match_finite_differences_of_the_interpolant(
        seed in 0u64..1000, ci in 0usize..5, cj in 0usize..4, tx in 0.01..0.99f64, ty in 0.01..0.99f64,
    ) {
        let g = geometry(6, 5);
        let (x, y) = g.node_position(ci, cj);
        let (x, y) = (x + tx * g.spacing_x, y + ty * g.spacing_y);
        for interp in BOTH {
            let t = random_grid(6, 5, seed, interp);
            // Step well inside the cell (≥ 1 % of it from every edge) so the FD sees one cubic.
            crate::assert_gradient_matches_fd(&t, x, y, 1e-6, 1e-5);
        }
    }
}

#[test]
fn both_interpolants_pass_through_every_node() {
    for interp in BOTH {
        for (nc, nr) in [(2, 2), (3, 2), (5, 4), (7, 6)] {
            let t = random_grid(nc, nr, 42 + nc as u64, interp);
            let g = *t.grid().geometry();
            for row in 0..nr {
                for col in 0..nc {
                    let (x, y) = g.node_position(col, row);
                    let z = t.height(x, y).unwrap();
                    let node = t.grid().node_height(col, row).unwrap();
                    assert!(
                        (z - node).abs() < 1e-12,
                        "{interp:?} {nc}x{nr} node ({col},{row}): {z} vs {node}"
                    );
                }
            }
        }
    }
}

/// Gradient just left/below and right/above of every interior cell edge.
fn max_gradient_jump(t: &GridTerrain) -> (f64, f64) {
    let g = *t.grid().geometry();
    let eps = 1e-9;
    let (mut jump_value, mut jump_gradient) = (0.0f64, 0.0f64);
    for col in 1..g.ncols - 1 {
        for k in 0..7 {
            let (x, _) = g.node_position(col, 0);
            let y = g.origin_y + (k as f64 + 0.37) / 7.0 * (g.nrows - 1) as f64 * g.spacing_y;
            let (a, b) = (t.sample(x - eps, y).unwrap(), t.sample(x + eps, y).unwrap());
            jump_value = jump_value.max((a.height - b.height).abs());
            jump_gradient = jump_gradient
                .max((a.dz_dx - b.dz_dx).abs())
                .max((a.dz_dy - b.dz_dy).abs());
        }
    }
    for row in 1..g.nrows - 1 {
        for k in 0..7 {
            let (_, y) = g.node_position(0, row);
            let x = g.origin_x + (k as f64 + 0.37) / 7.0 * (g.ncols - 1) as f64 * g.spacing_x;
            let (a, b) = (t.sample(x, y - eps).unwrap(), t.sample(x, y + eps).unwrap());
            jump_value = jump_value.max((a.height - b.height).abs());
            jump_gradient = jump_gradient
                .max((a.dz_dx - b.dz_dx).abs())
                .max((a.dz_dy - b.dz_dy).abs());
        }
    }
    (jump_value, jump_gradient)
}

#[test]
fn bicubic_is_c1_across_cell_edges() {
    for seed in 0..5 {
        let (jv, jg) = max_gradient_jump(&random_grid(7, 6, seed, Interpolation::Bicubic));
        assert!(jv < 1e-7, "value jump {jv}");
        assert!(jg < 1e-6, "gradient jump {jg}");
    }
}

#[test]
fn bilinear_is_c0_with_gradient_jumps_across_cell_edges() {
    // The same probe detects the bilinear kink: it is sensitive enough to catch a non-C¹ scheme.
    let (jv, jg) = max_gradient_jump(&random_grid(7, 6, 3, Interpolation::Bilinear));
    assert!(jv < 1e-7, "value jump {jv}");
    assert!(jg > 1e-2, "expected a gradient jump, got {jg}");
}

#[test]
fn bicubic_approximates_a_smooth_surface_better_than_bilinear() {
    let w = Wave::new(0.5, 0.8, 0.6, 0.1, 0.2).unwrap();
    let g = GridGeometry {
        origin_x: 0.0,
        origin_y: 0.0,
        spacing_x: 0.2,
        spacing_y: 0.2,
        ncols: 51,
        nrows: 51,
    };
    let grid = Grid::sample_terrain(&w, g).unwrap();
    let err = |interp| {
        let t = GridTerrain::new(grid.clone(), interp);
        let mut e = 0.0f64;
        for k in 0..400 {
            let (x, y) = (0.3 + (k % 20) as f64 * 0.47, 0.2 + (k / 20) as f64 * 0.48);
            e = e.max((t.sample(x, y).unwrap().dz_dx - w.sample(x, y).unwrap().dz_dx).abs());
        }
        e
    };
    let (bl, bc) = (err(Interpolation::Bilinear), err(Interpolation::Bicubic));
    assert!(bc < 0.2 * bl, "bicubic slope error {bc} vs bilinear {bl}");
    assert!(bc < 5e-3, "bicubic slope error {bc}");
}

#[test]
fn out_of_bounds_is_an_error_and_clamp_mode_clamps() {
    let t = random_grid(4, 3, 7, Interpolation::Bicubic);
    let g = *t.grid().geometry();
    let (x_max, y_max) = g.node_position(3, 2);
    assert!(t.sample(x_max, y_max).is_ok());
    for (x, y) in [
        (g.origin_x - 0.01, 2.2),
        (x_max + 1e-9, 2.2),
        (-2.0, g.origin_y - 1.0),
        (-2.0, y_max + 3.0),
    ] {
        assert!(
            matches!(t.sample(x, y), Err(TerrainError::OutOfBounds { .. })),
            "({x}, {y})"
        );
    }
    for interp in BOTH {
        let t = random_grid(4, 3, 7, interp).with_edge_mode(EdgeMode::Clamp);
        // East of the grid: the height of the east border, zero x-slope, border y-slope.
        let border = t.sample(x_max, 2.2).unwrap();
        let out = t.sample(x_max + 5.0, 2.2).unwrap();
        assert_eq!(out.height, border.height);
        assert_eq!(out.dz_dx, 0.0);
        assert_eq!(out.dz_dy, border.dz_dy);
        // South-west corner region: the corner node, flat.
        let corner = t.sample(g.origin_x - 1.0, g.origin_y - 1.0).unwrap();
        assert_eq!(corner.height, t.grid().node_height(0, 0).unwrap());
        assert_eq!((corner.dz_dx, corner.dz_dy), (0.0, 0.0));
        assert!(matches!(
            t.sample(f64::NAN, 2.2),
            Err(TerrainError::NonFinite { .. })
        ));
    }
}

#[test]
fn no_data_nodes_fail_queries_that_touch_them() {
    // 6 × 6 grid, node (1, 1) missing.
    let g = GridGeometry {
        origin_x: 0.0,
        origin_y: 0.0,
        spacing_x: 1.0,
        spacing_y: 1.0,
        ncols: 6,
        nrows: 6,
    };
    let mut h = random_heights(36, 9);
    h[6 + 1] = f64::NAN;
    let grid = Grid::new(g, h).unwrap();
    assert_eq!(grid.no_data_count(), 1);
    assert_eq!(grid.node_height(1, 1), None);
    let bl = GridTerrain::new(grid.clone(), Interpolation::Bilinear);
    let bc = GridTerrain::new(grid, Interpolation::Bicubic);
    // Cells touching node (1, 1): all four around it.
    for (x, y) in [(0.5, 0.5), (1.5, 0.5), (0.5, 1.5), (1.5, 1.5), (1.0, 1.0)] {
        assert!(
            matches!(bl.sample(x, y), Err(TerrainError::NoData { .. })),
            "bilinear ({x},{y})"
        );
        assert!(
            matches!(bc.sample(x, y), Err(TerrainError::NoData { .. })),
            "bicubic ({x},{y})"
        );
    }
    // Two cells away: bilinear fine, bicubic's 4×4 stencil still reaches it from cell (2, 2).
    assert!(bl.sample(2.5, 2.5).is_ok());
    assert!(matches!(
        bc.sample(2.5, 2.5),
        Err(TerrainError::NoData { .. })
    ));
    assert!(bc.sample(3.5, 3.5).is_ok());
    assert!(bl.sample(4.5, 0.5).is_ok() && bc.sample(4.5, 0.5).is_ok());
}

#[test]
fn grid_construction_errors_name_the_problem() {
    let ok = geometry(3, 3);
    let e = Grid::new(
        GridGeometry {
            spacing_x: 0.0,
            ..ok
        },
        vec![0.0; 9],
    )
    .unwrap_err();
    assert_eq!(
        e,
        GridError::NonPositiveSpacing {
            field: "spacing_x",
            value: 0.0
        }
    );
    let e = Grid::new(
        GridGeometry {
            spacing_y: -1.0,
            ..ok
        },
        vec![0.0; 9],
    )
    .unwrap_err();
    assert_eq!(
        e,
        GridError::NonPositiveSpacing {
            field: "spacing_y",
            value: -1.0
        }
    );
    assert_eq!(
        Grid::new(ok, vec![0.0; 8]).unwrap_err(),
        GridError::HeightCount {
            expected: 9,
            found: 8
        }
    );
    assert_eq!(
        Grid::new(GridGeometry { ncols: 1, ..ok }, vec![0.0; 3]).unwrap_err(),
        GridError::TooFewNodes { ncols: 1, nrows: 3 }
    );
    let mut h = vec![0.0; 9];
    h[5] = f64::INFINITY;
    assert_eq!(
        Grid::new(ok, h).unwrap_err(),
        GridError::InfiniteHeight { col: 2, row: 1 }
    );
    assert!(matches!(
        Grid::new(
            GridGeometry {
                ncols: usize::MAX,
                nrows: 3,
                ..ok
            },
            vec![]
        ),
        Err(GridError::TooLarge { .. })
    ));
}

#[test]
fn sampling_a_bounded_terrain_marks_unanswerable_nodes_as_no_data() {
    let src = random_grid(4, 4, 1, Interpolation::Bilinear);
    // A wider grid: nodes outside the source become no-data.
    let g = GridGeometry {
        origin_x: -3.5,
        ..*src.grid().geometry()
    };
    let resampled = Grid::sample_terrain(&src, g).unwrap();
    assert_eq!(resampled.no_data_count(), 4); // the western column
    assert_eq!(resampled.node_height(1, 2), src.grid().node_height(0, 2));
}

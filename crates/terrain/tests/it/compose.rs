//! Sum and Transformed combinators.

use proptest::prelude::*;
use roughtraj_terrain::{
    Analytic, Bump, Crater, Domain, Grid, GridGeometry, GridTerrain, Interpolation, Plane, Sum,
    Terrain, TerrainError, Transformed, Wave,
};

use crate::assert_gradient_matches_fd;

fn parts() -> (Wave, Bump, Crater) {
    (
        Wave::new(0.2, 1.1, 0.7, 0.3, -0.4).unwrap(),
        Bump::new(-0.5, 1.0, 2.0, 0.8).unwrap(),
        Crater::new(-2.0, 1.0, 3.0, 0.4, 0.2, 0.9).unwrap(),
    )
}

proptest! {
    #[test]
    fn sum_is_the_sum_of_its_terms(x in -10.0..10.0f64, y in -10.0..10.0f64) {
        let (w, b, c) = parts();
        let sum: Sum<Analytic> = [w.into(), b.into(), c.into()].into_iter().collect();
        let s = sum.sample(x, y).unwrap();
        let parts = [w.sample(x, y).unwrap(), b.sample(x, y).unwrap(), c.sample(x, y).unwrap()];
        let expect = |f: fn(&roughtraj_terrain::TerrainSample) -> f64| parts.iter().map(f).sum::<f64>();
        prop_assert!((s.height - expect(|p| p.height)).abs() < 1e-12);
        prop_assert!((s.dz_dx - expect(|p| p.dz_dx)).abs() < 1e-12);
        prop_assert!((s.dz_dy - expect(|p| p.dz_dy)).abs() < 1e-12);
        assert_gradient_matches_fd(&sum, x, y, 1e-6, 2e-5);
    }

    #[test]
    fn transformed_gradient_matches_central_differences(
        dx in -5.0..5.0f64, dy in -5.0..5.0f64, theta in -3.2..3.2f64,
        x in -10.0..10.0f64, y in -10.0..10.0f64,
    ) {
        let (w, b, _) = parts();
        let boxed: Sum = Sum::new(vec![Box::new(w) as Box<dyn Terrain>, Box::new(b)]);
        let t = Transformed::new(boxed, dx, dy, theta).unwrap();
        assert_gradient_matches_fd(&t, x, y, 1e-6, 2e-5);
    }

    #[test]
    fn rotating_a_plane_rotates_its_gradient(
        sx in -1.0..1.0f64, sy in -1.0..1.0f64, theta in -3.2..3.2f64,
        dx in -5.0..5.0f64, dy in -5.0..5.0f64, qx in -5.0..5.0f64, qy in -5.0..5.0f64,
    ) {
        let plane = Plane::new(0.3, sx, sy).unwrap();
        let t = Transformed::new(plane, dx, dy, theta).unwrap();
        let (c, s) = (theta.cos(), theta.sin());
        // The inner point q lands at p = R q + d, with the same height.
        let (px, py) = (c * qx - s * qy + dx, s * qx + c * qy + dy);
        let out = t.sample(px, py).unwrap();
        prop_assert!((out.height - plane.height(qx, qy).unwrap()).abs() < 1e-12);
        prop_assert!((out.dz_dx - (c * sx - s * sy)).abs() < 1e-12);
        prop_assert!((out.dz_dy - (s * sx + c * sy)).abs() < 1e-12);
        // Rotation preserves the slope magnitude.
        prop_assert!((out.dz_dx.hypot(out.dz_dy) - sx.hypot(sy)).abs() < 1e-12);
    }
}

#[test]
fn quarter_turn_maps_x_slope_to_y_slope() {
    let t = Transformed::new(
        Plane::new(0.0, 0.2, 0.0).unwrap(),
        0.0,
        0.0,
        std::f64::consts::FRAC_PI_2,
    )
    .unwrap();
    let s = t.sample(1.0, 1.0).unwrap();
    assert!(s.dz_dx.abs() < 1e-15 && (s.dz_dy - 0.2).abs() < 1e-15);
    // Uphill is now +y: height at (0, 1) = 0.2.
    assert!((t.height(0.0, 1.0).unwrap() - 0.2).abs() < 1e-15);
}

fn small_grid() -> GridTerrain {
    let g = GridGeometry {
        origin_x: 0.0,
        origin_y: 0.0,
        spacing_x: 1.0,
        spacing_y: 1.0,
        ncols: 5,
        nrows: 3,
    };
    GridTerrain::new(
        Grid::new(g, vec![0.0; 15]).unwrap(),
        Interpolation::Bilinear,
    )
}

#[test]
fn sum_domain_is_the_intersection_and_is_enforced() {
    let sum: Sum = Sum::new(vec![
        Box::new(Plane::FLAT) as Box<dyn Terrain>,
        Box::new(small_grid()),
    ]);
    assert_eq!(
        sum.domain(),
        Domain::Rect {
            x_min: 0.0,
            x_max: 4.0,
            y_min: 0.0,
            y_max: 2.0
        }
    );
    assert!(sum.sample(4.0, 2.0).is_ok());
    assert!(matches!(
        sum.sample(4.5, 1.0),
        Err(TerrainError::OutOfBounds { .. })
    ));
    let empty: Sum = Sum::default();
    assert_eq!(empty.sample(3.0, -2.0).unwrap().height, 0.0);
}

#[test]
fn transformed_grid_reports_bounding_box_and_outer_coordinates() {
    // A 4 m × 2 m grid turned by 90°: it covers x ∈ [−2, 0], y ∈ [0, 4], then shifted by (10, 0).
    let t = Transformed::new(small_grid(), 10.0, 0.0, std::f64::consts::FRAC_PI_2).unwrap();
    let Domain::Rect {
        x_min,
        x_max,
        y_min,
        y_max,
    } = t.domain()
    else {
        panic!("bounded")
    };
    for (got, want) in [(x_min, 8.0), (x_max, 10.0), (y_min, 0.0), (y_max, 4.0)] {
        assert!((got - want).abs() < 1e-12, "{got} vs {want}");
    }
    assert!(t.sample(9.0, 3.0).is_ok());
    match t.sample(11.0, 3.0) {
        Err(TerrainError::OutOfBounds { x, y, .. }) => assert_eq!((x, y), (11.0, 3.0)),
        other => panic!("expected OutOfBounds, got {other:?}"),
    }
}

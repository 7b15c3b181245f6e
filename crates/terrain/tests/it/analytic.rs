//! Analytic surfaces: gradients against central differences, closed-form values.

use proptest::prelude::*;
use roughtraj_terrain::{Bump, Crater, Plane, Terrain, TerrainError, Wave};

use crate::assert_gradient_matches_fd;

const H: f64 = 1e-6;
const TOL: f64 = 2e-5;

proptest! {
    #[test]
    fn plane_gradient_matches_central_differences(
        z0 in -10.0..10.0f64, sx in -2.0..2.0f64, sy in -2.0..2.0f64,
        x in -50.0..50.0f64, y in -50.0..50.0f64,
    ) {
        let p = Plane::new(z0, sx, sy).unwrap();
        assert_gradient_matches_fd(&p, x, y, H, TOL);
        prop_assert!((p.height(x, y).unwrap() - (z0 + sx * x + sy * y)).abs() < 1e-12);
    }

    #[test]
    fn wave_gradient_matches_central_differences(
        a in -1.0..1.0f64, kx in -3.0..3.0f64, ky in -3.0..3.0f64,
        px in -3.2..3.2f64, py in -3.2..3.2f64, x in -20.0..20.0f64, y in -20.0..20.0f64,
    ) {
        let w = Wave::new(a, kx, ky, px, py).unwrap();
        assert_gradient_matches_fd(&w, x, y, H, TOL);
    }

    #[test]
    fn axis_aligned_wave_matches_its_one_dimensional_closed_form(
        a in -1.0..1.0f64, k in -3.0..3.0f64, px in -3.2..3.2f64, py in -3.2..3.2f64,
        x in -20.0..20.0f64, y in -20.0..20.0f64,
    ) {
        // kx = 0: z = A·sin(px)·cos(k·y + py), ∂z/∂x = 0, ∂z/∂y = −A·k·sin(px)·sin(k·y + py).
        let w = Wave::new(a, 0.0, k, px, py).unwrap();
        let s = w.sample(x, y).unwrap();
        let arg = k * y + py;
        prop_assert!((s.height - a * px.sin() * arg.cos()).abs() <= 1e-15);
        prop_assert_eq!(s.dz_dx, 0.0);
        prop_assert!((s.dz_dy + a * k * px.sin() * arg.sin()).abs() <= 1e-15);
        assert_gradient_matches_fd(&w, x, y, H, TOL);
        // ky = 0: z = A·sin(k·x + px)·cos(py), ∂z/∂y = 0.
        let w = Wave::new(a, k, 0.0, px, py).unwrap();
        let s = w.sample(x, y).unwrap();
        let arg = k * x + px;
        prop_assert!((s.height - a * arg.sin() * py.cos()).abs() <= 1e-15);
        prop_assert!((s.dz_dx - a * k * arg.cos() * py.cos()).abs() <= 1e-15);
        prop_assert_eq!(s.dz_dy, 0.0);
        assert_gradient_matches_fd(&w, x, y, H, TOL);
    }

    #[test]
    fn bump_gradient_matches_central_differences(
        a in -2.0..2.0f64, cx in -5.0..5.0f64, cy in -5.0..5.0f64, sigma in 0.2..5.0f64,
        x in -10.0..10.0f64, y in -10.0..10.0f64,
    ) {
        let b = Bump::new(a, cx, cy, sigma).unwrap();
        assert_gradient_matches_fd(&b, x, y, H, TOL);
    }

    #[test]
    fn crater_gradient_matches_central_differences(
        radius in 0.5..10.0f64, depth in 0.0..2.0f64, rim in 0.0..1.0f64, width in 0.2..3.0f64,
        r_over_radius in 0.0..3.0f64, angle in -3.2..3.2f64,
    ) {
        let c = Crater::new(1.0, -2.0, radius, depth, rim, width).unwrap();
        let r = r_over_radius * radius;
        assert_gradient_matches_fd(&c, 1.0 + r * angle.cos(), -2.0 + r * angle.sin(), H, TOL);
    }

    #[test]
    fn normal_is_unit_and_orthogonal_to_the_surface_tangents(
        a in -1.0..1.0f64, kx in -3.0..3.0f64, ky in -3.0..3.0f64, x in -5.0..5.0f64, y in -5.0..5.0f64,
    ) {
        let w = Wave::new(a, kx, ky, 0.3, -0.2).unwrap();
        let s = w.sample(x, y).unwrap();
        let n = w.normal(x, y).unwrap();
        prop_assert!((n.norm() - 1.0).abs() < 1e-12);
        prop_assert!(n.z > 0.0);
        let tx = nalgebra::Vector3::new(1.0, 0.0, s.dz_dx);
        let ty = nalgebra::Vector3::new(0.0, 1.0, s.dz_dy);
        prop_assert!(n.dot(&tx).abs() < 1e-12 && n.dot(&ty).abs() < 1e-12);
    }
}

#[test]
fn wave_closed_form_values() {
    let (a, kx, ky) = (0.3, 2.0, 0.5);
    let w = Wave::new(a, kx, ky, 0.0, 0.0).unwrap();
    // Crest at kx·x = π/2, ky·y = 0; zero crossing at x = 0; trough at y = π/ky.
    let crest = w.sample(std::f64::consts::FRAC_PI_2 / kx, 0.0).unwrap();
    assert!(
        (crest.height - a).abs() < 1e-15 && crest.dz_dx.abs() < 1e-15 && crest.dz_dy.abs() < 1e-15
    );
    assert!(w.height(0.0, 1.234).unwrap().abs() < 1e-15);
    assert!(
        (w.height(std::f64::consts::FRAC_PI_2 / kx, std::f64::consts::PI / ky)
            .unwrap()
            + a)
            .abs()
            < 1e-15
    );
    // Phases shift the pattern: sin(kx x + π/2) = cos(kx x).
    let shifted = Wave::new(a, kx, ky, std::f64::consts::FRAC_PI_2, 0.0).unwrap();
    assert!((shifted.height(0.0, 0.0).unwrap() - a).abs() < 1e-15);
}

#[test]
fn bump_peak_and_one_sigma_values() {
    let b = Bump::new(0.8, 1.0, 2.0, 0.5).unwrap();
    let peak = b.sample(1.0, 2.0).unwrap();
    assert_eq!((peak.height, peak.dz_dx, peak.dz_dy), (0.8, 0.0, 0.0));
    let at_sigma = b.height(1.5, 2.0).unwrap();
    assert!((at_sigma - 0.8 * (-0.5f64).exp()).abs() < 1e-15);
}

#[test]
fn crater_has_flat_floor_at_minus_depth() {
    let (d, h) = (0.7, 0.25);
    let c = Crater::new(3.0, 4.0, 5.0, d, h, 1.5).unwrap();
    let s = c.sample(3.0, 4.0).unwrap();
    assert_eq!(s.height, -d);
    assert_eq!((s.dz_dx, s.dz_dy), (0.0, 0.0));
    // Near the centre the floor is flat to second order: z + D ≈ 3(D + H)(r/R)².
    let r: f64 = 1e-3;
    let z = c.height(3.0 + r, 4.0).unwrap();
    assert!((z + d - 3.0 * (d + h) * (r / 5.0).powi(2)).abs() < 1e-9);
}

#[test]
fn crater_is_c1_across_the_rim_with_crest_at_rim_height() {
    let (radius, d, h, w) = (4.0, 0.5, 0.3, 1.2);
    let c = Crater::new(0.0, 0.0, radius, d, h, w).unwrap();
    for angle in [0.0, 0.7, 2.0, -2.5] {
        let (ux, uy) = (f64::cos(angle), f64::sin(angle));
        let crest = c.sample(radius * ux, radius * uy).unwrap();
        assert!(
            (crest.height - h).abs() < 1e-12,
            "crest height {}",
            crest.height
        );
        assert!(crest.dz_dx.abs() < 1e-12 && crest.dz_dy.abs() < 1e-12);
        let eps = 1e-7;
        let inside = c.sample((radius - eps) * ux, (radius - eps) * uy).unwrap();
        let outside = c.sample((radius + eps) * ux, (radius + eps) * uy).unwrap();
        assert!((inside.height - outside.height).abs() < 1e-12);
        // Both one-sided slopes vanish at the crest, so across it the gradient changes by O(eps).
        assert!((inside.dz_dx - outside.dz_dx).abs() < 1e-5);
        assert!((inside.dz_dy - outside.dz_dy).abs() < 1e-5);
        // And from inside the slope points outward (uphill), from outside inward.
        let radial_in = inside.dz_dx * ux + inside.dz_dy * uy;
        let radial_out = outside.dz_dx * ux + outside.dz_dy * uy;
        assert!(radial_in > 0.0 && radial_out < 0.0);
    }
    // Far away the ground returns to z = 0.
    assert!(c.height(radius + 10.0 * w, 0.0).unwrap().abs() < 1e-40);
    // Mid-wall: smoothstep at u = 1/2 gives −D + (D + H)/2.
    assert!((c.height(radius / 2.0, 0.0).unwrap() - (-d + 0.5 * (d + h))).abs() < 1e-12);
}

#[test]
fn invalid_parameters_name_the_field() {
    assert_eq!(Bump::new(1.0, 0.0, 0.0, 0.0).unwrap_err().field, "sigma");
    assert_eq!(Bump::new(1.0, 0.0, 0.0, -1.0).unwrap_err().field, "sigma");
    assert_eq!(
        Crater::new(0.0, 0.0, 0.0, 1.0, 0.1, 1.0).unwrap_err().field,
        "radius"
    );
    assert_eq!(
        Crater::new(0.0, 0.0, 1.0, 1.0, 0.1, 0.0).unwrap_err().field,
        "rim_width"
    );
    assert_eq!(
        Crater::new(0.0, 0.0, 1.0, f64::NAN, 0.1, 1.0)
            .unwrap_err()
            .field,
        "depth"
    );
    assert_eq!(
        Wave::new(1.0, f64::INFINITY, 0.0, 0.0, 0.0)
            .unwrap_err()
            .field,
        "kx"
    );
    assert_eq!(Plane::new(0.0, 0.0, f64::NAN).unwrap_err().field, "slope_y");
}

#[test]
fn non_finite_queries_are_errors() {
    let w = Wave::new(1.0, 1.0, 1.0, 0.0, 0.0).unwrap();
    assert!(matches!(
        w.sample(f64::NAN, 0.0),
        Err(TerrainError::NonFinite { .. })
    ));
    assert!(matches!(
        Plane::FLAT.sample(0.0, f64::INFINITY),
        Err(TerrainError::NonFinite { .. })
    ));
}

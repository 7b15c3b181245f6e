//! Integration tests for roughtraj-terrain: analytic gradients, grids, file formats, specs.
#![allow(clippy::unwrap_used, clippy::panic)]

mod analytic;
mod compose;
mod esri;
mod gdal;
mod geotiff;
mod grid;
mod heightmap_png;
mod spec;
mod window;

use roughtraj_terrain::Terrain;

/// `e` and its chain of sources, `: `-separated (what roughtraj's `error_report` prints).
pub fn report(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut next = e.source();
    while let Some(cause) = next {
        text.push_str(": ");
        text.push_str(&cause.to_string());
        next = cause.source();
    }
    text
}

/// Central-difference gradient of `t`'s height with step `h` (m).
pub fn central_gradient<T: Terrain + ?Sized>(t: &T, x: f64, y: f64, h: f64) -> (f64, f64) {
    let gx = (t.height(x + h, y).unwrap() - t.height(x - h, y).unwrap()) / (2.0 * h);
    let gy = (t.height(x, y + h).unwrap() - t.height(x, y - h).unwrap()) / (2.0 * h);
    (gx, gy)
}

/// Asserts the analytic gradient of `t` at (x, y) matches central differences.
pub fn assert_gradient_matches_fd<T: Terrain + ?Sized>(t: &T, x: f64, y: f64, h: f64, tol: f64) {
    let s = t.sample(x, y).unwrap();
    let (gx, gy) = central_gradient(t, x, y, h);
    assert!(
        (s.dz_dx - gx).abs() <= tol * (1.0 + gx.abs())
            && (s.dz_dy - gy).abs() <= tol * (1.0 + gy.abs()),
        "gradient at ({x}, {y}): analytic ({}, {}) vs central difference ({gx}, {gy}) for {t:?}",
        s.dz_dx,
        s.dz_dy
    );
}

/// A unique scratch directory for a test.
pub fn scratch_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("roughtraj-terrain-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

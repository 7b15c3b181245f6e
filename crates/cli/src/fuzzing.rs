//! Fuzz entry points: one function per parser or solver entry, taking arbitrary bytes. Each must
//! return without panicking, within a step budget, and checks what it can of every `Ok` result
//! (a panic *is* the failure a fuzzer reports). The cargo-fuzz targets in `fuzz/` call these,
//! and `tests/it/fuzz_corpus.rs` replays the committed corpus (`fuzz/corpus/<target>/`) through
//! them as plain regression tests, so CI needs no nightly toolchain.
#![allow(clippy::panic)]

use std::io::Cursor;
use std::path::Path;

use roughtraj::inverse::Goal;
use roughtraj::suspension::PlanarPose;
use roughtraj::terrain::io::{esri, geotiff, png};
use roughtraj::terrain::{
    Domain, Grid, GridTerrain, Interpolation, ReadLimits, Terrain, TerrainSpec, Window,
};
use roughtraj::{Scenario, Start, Vehicle};

/// Limits small enough that no input can make a fuzz run slow or large.
pub const FUZZ_LIMITS: ReadLimits = ReadLimits {
    max_bytes: 1 << 20,
    max_cells: 1 << 16,
};

/// A fuzz entry point.
pub type Target = fn(&[u8]);

/// The fuzz targets by name (the directory names under `fuzz/corpus/`).
pub const TARGETS: [(&str, Target); 8] = [
    ("scenario_toml", scenario_toml),
    ("scenario_json", scenario_json),
    ("terrain_spec", terrain_spec),
    ("esri_ascii", esri_ascii),
    ("geotiff", geotiff_raster),
    ("png_heightmap", png_heightmap),
    ("poses_csv", poses_csv),
    ("settle_plan", settle_plan),
];

/// Runs the target `name` on `data` (unknown names do nothing).
pub fn run(name: &str, data: &[u8]) {
    if let Some((_, f)) = TARGETS.iter().find(|(n, _)| *n == name) {
        f(data);
    }
}

fn has_grid(spec: &TerrainSpec) -> bool {
    match spec {
        TerrainSpec::Grid { .. } => true,
        TerrainSpec::Sum { terms } => terms.iter().any(has_grid),
        TerrainSpec::Transformed { terrain, .. } => has_grid(terrain),
        _ => false,
    }
}

/// Size of a spec (nodes), to skip building absurdly large sums in a fuzz step.
fn spec_size(spec: &TerrainSpec) -> usize {
    match spec {
        TerrainSpec::Sum { terms } => 1 + terms.iter().map(spec_size).sum::<usize>(),
        TerrainSpec::Transformed { terrain, .. } => 1 + spec_size(terrain),
        _ => 1,
    }
}

/// Builds a spec without files and checks a few samples: a height is finite, and a sample's
/// height agrees with `height`.
fn check_spec(spec: &TerrainSpec) {
    if has_grid(spec) || spec_size(spec) > 1000 {
        return;
    }
    let Ok(terrain) = spec.build(Path::new("/nonexistent")) else {
        return;
    };
    for (x, y) in [(0.0, 0.0), (1.5, -2.25), (-7.0, 3.0)] {
        if let Ok(s) = terrain.sample(x, y) {
            assert!(s.height.is_finite(), "non-finite height at ({x}, {y})");
            let h = terrain
                .height(x, y)
                .expect("sample succeeded, height must too");
            assert!(
                (h - s.height).abs() <= 1e-9 * (1.0 + h.abs()),
                "height {h} vs sample {}",
                s.height
            );
        }
    }
}

fn check_scenario(scenario: &Scenario) {
    if scenario.validate().is_ok() {
        let g = scenario.wrapped_goal();
        assert!(g.yaw > -std::f64::consts::PI - 1e-12 && g.yaw <= std::f64::consts::PI);
    }
    check_spec(&scenario.terrain);
}

/// A scenario in TOML.
pub fn scenario_toml(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(s) = Scenario::from_toml_str(text, Path::new("fuzz.toml")) {
        check_scenario(&s);
    }
}

/// A scenario in JSON.
pub fn scenario_json(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(s) = Scenario::from_json_str(text, Path::new("fuzz.json")) {
        check_scenario(&s);
    }
}

/// A terrain spec in TOML.
pub fn terrain_spec(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(spec) = toml::from_str::<TerrainSpec>(text) {
        check_spec(&spec);
    }
}

/// A grid read: node count as the geometry says, finite or NaN heights, interpolation at the
/// domain's centre works unless no-data.
fn check_grid(grid: Grid) {
    let g = *grid.geometry();
    assert_eq!(grid.heights().len(), g.ncols * g.nrows);
    assert!(grid.heights().iter().all(|h| !h.is_infinite()));
    let terrain = GridTerrain::new(grid, Interpolation::Bicubic);
    if let Domain::Rect {
        x_min,
        x_max,
        y_min,
        y_max,
    } = terrain.domain()
        && let Ok(s) = terrain.sample(0.5 * (x_min + x_max), 0.5 * (y_min + y_max))
    {
        assert!(s.height.is_finite());
    }
}

/// An ESRI ASCII grid.
pub fn esri_ascii(data: &[u8]) {
    if let Ok(grid) = esri::read_with(Cursor::new(data), &FUZZ_LIMITS) {
        check_grid(grid);
    }
}

/// The window of a grid's middle half (a quarter of its area), if it has one.
fn middle_window(grid: &Grid) -> Option<Window> {
    let Domain::Rect {
        x_min,
        x_max,
        y_min,
        y_max,
    } = grid.geometry().domain()
    else {
        return None;
    };
    let (dx, dy) = (x_max - x_min, y_max - y_min);
    Window::new(
        x_min + 0.25 * dx,
        x_max - 0.25 * dx,
        y_min + 0.25 * dy,
        y_max - 0.25 * dy,
    )
    .ok()
}

/// A window read must be the matching part of the whole read (same heights, bit for bit).
fn check_window(whole: &Grid, part: Result<Grid, roughtraj::terrain::GridIoError>) {
    let part = part.unwrap_or_else(|e| panic!("the whole grid reads but its window fails: {e}"));
    let (g, p) = (whole.geometry(), part.geometry());
    let ci = ((p.origin_x - g.origin_x) / g.spacing_x).round() as usize;
    let rj = ((p.origin_y - g.origin_y) / g.spacing_y).round() as usize;
    for j in 0..p.nrows {
        for i in 0..p.ncols {
            let (a, b) = (part.node_height(i, j), whole.node_height(ci + i, rj + j));
            assert_eq!(
                a.map(f64::to_bits),
                b.map(f64::to_bits),
                "window node ({i}, {j})"
            );
        }
    }
}

/// A GeoTIFF raster; when it reads, its middle window must read as the matching part.
pub fn geotiff_raster(data: &[u8]) {
    if let Ok(grid) = geotiff::read_with(Cursor::new(data), &FUZZ_LIMITS) {
        if let Some(w) = middle_window(&grid) {
            check_window(
                &grid,
                geotiff::read_window_with(Cursor::new(data), &w, &FUZZ_LIMITS),
            );
        }
        check_grid(grid);
    }
}

/// A PNG heightmap (with a fixed sidecar); when it reads, its middle window must read as the
/// matching part.
pub fn png_heightmap(data: &[u8]) {
    let sidecar = png::Sidecar {
        cell_size: Some(0.5),
        cell_size_x: None,
        cell_size_y: None,
        origin_x: 10.0,
        origin_y: -3.0,
        scale: 0.01,
        offset: -100.0,
        nodata: Some(0),
    };
    if let Ok(grid) = png::read_with(Cursor::new(data), &sidecar, None, &FUZZ_LIMITS) {
        if let Some(w) = middle_window(&grid) {
            check_window(
                &grid,
                png::read_with(Cursor::new(data), &sidecar, Some(&w), &FUZZ_LIMITS),
            );
        }
        check_grid(grid);
    }
}

/// A poses CSV: every pose read is finite.
pub fn poses_csv(data: &[u8]) {
    let Ok(mut reader) = crate::settle::PoseReader::from_reader(
        Box::new(Cursor::new(data.to_vec())),
        Path::new("fuzz.csv"),
    ) else {
        return;
    };
    let mut n = 0;
    while let Ok(Some(row)) = reader.next_pose() {
        let p = row.pose;
        assert!(p.x.is_finite() && p.y.is_finite() && p.yaw.is_finite());
        n += 1;
        if n > 10_000 {
            break;
        }
    }
}

/// Bytes to numbers in a range.
struct Unstructured<'a> {
    data: &'a [u8],
}

impl Unstructured<'_> {
    fn unit(&mut self) -> f64 {
        let (head, rest) = self.data.split_at(self.data.len().min(2));
        self.data = rest;
        let mut v = 0u16;
        for b in head {
            v = (v << 8) | u16::from(*b);
        }
        f64::from(v) / f64::from(u16::MAX)
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

/// Structured: a random finite terrain (a plane plus waves and bumps), a pose and a goal.
/// Settle: every `Ok` configuration has each wheel on the terrain within the solver's tolerance.
/// Plan (small iteration budgets): an `Ok` solution's reported terminal error is within the
/// tolerances and matches its trajectory's end; a failure is a typed error, never a panic.
pub fn settle_plan(data: &[u8]) {
    let mut u = Unstructured { data };
    let mut terms = vec![TerrainSpec::Plane {
        height: u.range(-2.0, 2.0),
        slope_x: u.range(-0.3, 0.3),
        slope_y: u.range(-0.3, 0.3),
    }];
    for _ in 0..(u.unit() * 3.0) as usize {
        terms.push(TerrainSpec::Wave {
            amplitude: u.range(0.0, 0.3),
            kx: u.range(-2.0, 2.0),
            ky: u.range(-2.0, 2.0),
            phase_x: u.range(0.0, 6.3),
            phase_y: 0.0,
        });
    }
    for _ in 0..(u.unit() * 3.0) as usize {
        terms.push(TerrainSpec::Bump {
            amplitude: u.range(-0.5, 0.5),
            cx: u.range(-5.0, 5.0),
            cy: u.range(-5.0, 5.0),
            sigma: u.range(0.3, 3.0),
        });
    }
    let spec = TerrainSpec::Sum { terms };
    let terrain = spec
        .build(Path::new("."))
        .expect("invariant: the fuzz terrain's parameters are in range");
    let vehicle = Vehicle::rocky7();
    let tolerance = vehicle.settle_options().tolerance_m;
    let mut settler = vehicle.settler();
    let pose = PlanarPose {
        x: u.range(-5.0, 5.0),
        y: u.range(-5.0, 5.0),
        yaw: u.range(-10.0, 10.0),
    };
    if let Ok(c) = settler.settle(terrain.as_ref(), pose, None, &[]) {
        assert!(c.max_residual <= tolerance, "residual {}", c.max_residual);
        for w in c.contacts() {
            let p = w.point;
            let h = terrain
                .height(p.x, p.y)
                .expect("analytic terrain is unbounded");
            assert!(
                (p.z - h).abs() <= tolerance + 1e-9,
                "contact {} m off the terrain",
                p.z - h
            );
        }
    }
    if u.data.is_empty() {
        return;
    }
    let start = Start {
        x: pose.x,
        y: pose.y,
        yaw: pose.yaw,
        v: 1.0,
        omega: 0.0,
    };
    let goal = Goal {
        x: u.range(1.0, 6.0),
        y: u.range(-4.0, 4.0),
        yaw: u.range(-12.0, 12.0),
        v: 1.0,
        omega: 0.0,
    };
    let mut scenario = Scenario::crater_demo();
    scenario.terrain = spec;
    scenario.start = start;
    scenario.goal = goal;
    scenario.solver.max_iterations = 6;
    scenario.solver.flat.max_iterations = 12;
    if scenario.validate().is_err() {
        return;
    }
    let goal = scenario.wrapped_goal();
    let Ok(mut planner) = scenario.planner(Path::new(".")) else {
        return;
    };
    // A failure (not converged, off the map…) is a typed error: nothing more to check.
    if let Ok(solution) = planner.plan(&roughtraj::PlanRequest::new(start.state(), goal)) {
        let t = &scenario.solver.tolerances;
        let e = solution.error();
        assert!(
            e.x.abs() <= t.x_m && e.y.abs() <= t.y_m,
            "converged with {e:?}"
        );
        let end = solution
            .trajectory
            .samples
            .last()
            .expect("a solution has samples");
        let world = goal.to_world(PlanarPose {
            x: start.x,
            y: start.y,
            yaw: start.yaw,
        });
        let miss = (end.x - world.x).hypot(end.y - world.y);
        assert!(
            (miss - e.distance()).abs() <= 1e-6,
            "reported miss {} vs trajectory end {miss}",
            e.distance()
        );
    }
}

//! The figures: a PNG is its SVG rasterised (anti-aliased, text in the embedded font), the
//! hazard markers sit over the samples the CSV flags, the plotted 2D prediction is the flat
//! model the solve used, and the title names the plan's vehicle.

use std::path::Path;

use roughtraj::forward::{IdentityActuation, SimOptions, Simulator, TerrainMode, Trajectory};
use roughtraj::suspension::hazard::{HazardLimits, HazardOptions};
use roughtraj::terrain::Plane;
use roughtraj::{Preset, Scenario, VehicleSpec};
use roughtraj_cli::plan::{self, PlanRun};
use roughtraj_cli::plot::{self, HAZARD, HAZARD_MARKER_RADIUS_PX, SIZE};

use crate::common::{Table, outcome, run, tmpdir, workspace};

/// An RGBA image.
struct Image {
    width: u32,
    height: u32,
    rgba: Vec<u8>,
}

impl Image {
    fn decode(path: &Path) -> Image {
        let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
        let mut reader = decoder.read_info().unwrap();
        let mut rgba = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut rgba).unwrap();
        assert_eq!(
            (info.color_type, info.bit_depth),
            (png::ColorType::Rgba, png::BitDepth::Eight)
        );
        rgba.truncate(info.buffer_size());
        Image {
            width: info.width,
            height: info.height,
            rgba,
        }
    }

    fn from_svg(svg: &str) -> Image {
        let pixmap = plot::rasterise(svg).unwrap();
        // Opaque figures: premultiplied = straight RGBA.
        Image {
            width: pixmap.width(),
            height: pixmap.height(),
            rgba: pixmap.data().to_vec(),
        }
    }

    /// RGB at column `x`, row `y` (None outside).
    fn at(&self, x: i32, y: i32) -> Option<[f64; 3]> {
        if x < 0 || y < 0 || x as u32 >= self.width || y as u32 >= self.height {
            return None;
        }
        let k = 4 * (y as usize * self.width as usize + x as usize);
        let p = &self.rgba[k..k + 3];
        Some([p[0] as f64, p[1] as f64, p[2] as f64])
    }
}

fn rgb(c: plotters::style::RGBColor) -> [f64; 3] {
    [c.0 as f64, c.1 as f64, c.2 as f64]
}

/// The opacity `a` with `after ≈ before + a·(colour − before)` (the colour composited over
/// what was there), if every channel agrees within `tol` levels.
fn composited(before: [f64; 3], after: [f64; 3], colour: [f64; 3], tol: f64) -> Option<f64> {
    let d: Vec<f64> = (0..3).map(|k| colour[k] - before[k]).collect();
    let norm: f64 = d.iter().map(|v| v * v).sum();
    if norm < 30.0 * 30.0 {
        return None;
    }
    let a = (0..3).map(|k| (after[k] - before[k]) * d[k]).sum::<f64>() / norm;
    (0..3)
        .all(|k| (before[k] + a * d[k] - after[k]).abs() <= tol)
        .then_some(a)
}

const WHITE: [f64; 3] = [255.0, 255.0, 255.0];

/// The crater demo, solved once (shared by the tests that need a 3D solve).
fn crater() -> &'static PlanRun {
    static RUN: std::sync::OnceLock<PlanRun> = std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let run = plan::solve(
            Scenario::crater_demo(),
            Path::new("crater.toml"),
            Path::new("."),
        )
        .unwrap();
        assert!(run.failure.is_none(), "{:?}", run.failure);
        run
    })
}

#[test]
fn the_demo_png_is_its_svg_rasterised_smooth_and_with_text() {
    let dir = tmpdir("figures-demo");
    let (code, _, stderr) = outcome(&run(&["demo", "--out-dir", dir.to_str().unwrap()]));
    assert_eq!(code, 0, "{stderr}");
    let png = Image::decode(&dir.join("crater.png"));
    assert_eq!((png.width, png.height), SIZE);

    // The PNG is the SVG written beside it, rasterised: within 1 level per channel.
    let svg = std::fs::read_to_string(dir.join("crater.svg")).unwrap();
    let from_svg = Image::from_svg(&svg);
    assert_eq!((from_svg.width, from_svg.height), SIZE);
    let worst = png
        .rgba
        .iter()
        .zip(&from_svg.rgba)
        .map(|(a, b)| a.abs_diff(*b))
        .max()
        .unwrap();
    assert!(
        worst <= 1,
        "PNG and rasterised SVG differ by {worst} levels"
    );

    // Anti-aliased: the 3D solution's blue over the white panels comes in many partial
    // coverages (a bitmap backend without anti-aliasing draws it opaque: at most the one
    // opacity the figure asks for).
    let blue = rgb(plot::chart::SOLUTION_3D);
    let mut levels = std::collections::BTreeSet::new();
    for y in 0..png.height as i32 {
        for x in 0..png.width as i32 {
            let p = png.at(x, y).unwrap();
            if let Some(a) = composited(WHITE, p, blue, 2.5)
                && (0.05..0.95).contains(&a)
            {
                levels.insert((a * 100.0).round() as i32);
            }
        }
    }
    assert!(
        levels.len() >= 30,
        "{} partial coverages of the blue line: not anti-aliased",
        levels.len()
    );

    // Text is drawn: the title band (top 40 px, middle of the figure) holds dark glyph pixels
    // and their anti-aliased grey edges.
    let mut dark = 0;
    let mut greys = std::collections::BTreeSet::new();
    for y in 0..40 {
        for x in 300..1500 {
            let p = png.at(x, y).unwrap();
            if p.iter().all(|&c| c < 80.0) {
                dark += 1;
            }
            if p[0] == p[1] && p[1] == p[2] && p[0] > 60.0 && p[0] < 200.0 {
                greys.insert(p[0] as i32);
            }
        }
    }
    assert!(dark > 500, "{dark} dark pixels in the title band: no title");
    assert!(
        greys.len() >= 10,
        "{} grey levels in the title",
        greys.len()
    );
}

#[test]
fn the_top_view_mapping_puts_the_3d_path_where_it_is_drawn() {
    let run = crater();
    let mut figure = run.figure();
    // Without the dashed prediction drawn over it, the 3D path is blue at every sample but
    // under the start and goal markers.
    figure.flat_prediction = None;
    let drawn = plot::render(&figure).unwrap();
    let image = Image::from_svg(&drawn.svg);
    let blue = rgb(plot::chart::SOLUTION_3D);
    let mapping = &drawn.top_view;
    let markers = [figure.start, figure.goal].map(|p| mapping.pixel(p.x, p.y));
    let mut checked = 0;
    for s in &run.solution.trajectory.samples {
        let (x, y) = mapping.pixel(s.x, s.y);
        if markers
            .iter()
            .any(|m| ((x - m.0) as f64).hypot((y - m.1) as f64) < 60.0)
        {
            continue;
        }
        let p = image.at(x, y).unwrap();
        assert!(
            (0..3).all(|k| (p[k] - blue[k]).abs() < 40.0),
            "sample at ({}, {}) m maps to ({x}, {y}) px, coloured {p:?}, not the path's blue",
            s.x,
            s.y
        );
        checked += 1;
    }
    assert!(checked > 20, "{checked} samples checked");
}

#[test]
fn hazard_markers_lie_over_the_samples_the_csv_flags() {
    let run = crater();
    let max_pitch = run
        .solution
        .trajectory
        .samples
        .iter()
        .map(|s| s.pitch.abs())
        .fold(0.0, f64::max);
    // Two pitch limits: the tighter flags a superset of the looser's samples. The figures
    // differ only by the markers of the samples between (same legend: both have violations).
    let hazards_at = |limit: f64| {
        let limits = HazardLimits {
            max_pitch_rad: Some(limit),
            ..HazardLimits::default()
        };
        roughtraj::hazards::evaluate_trajectory(
            run.vehicle.suspension.as_ref(),
            run.terrain.as_ref(),
            &run.vehicle.body,
            &limits,
            &run.solution.trajectory,
            &HazardOptions::default(),
        )
        .unwrap()
    };
    let tight = hazards_at(0.6 * max_pitch);
    let loose = hazards_at(0.85 * max_pitch);

    // The flagged samples, from the CSV the CLI writes.
    let dir = tmpdir("figures-hazards");
    let csv = dir.join("tight.csv");
    roughtraj_cli::table::write_csv_file(&run.solution.trajectory, Some(&tight), &csv).unwrap();
    let table = Table::read(&csv);
    let flagged = |t: &roughtraj::HazardReport| -> Vec<usize> {
        (0..table.rows.len()).filter(|&i| t.flags(i) != 0).collect()
    };
    let only_tight: Vec<usize> = (0..table.rows.len())
        .filter(|&i| table.num(i, "hazard_flags") != 0.0 && loose.flags(i) == 0)
        .collect();
    assert!(!flagged(&loose).is_empty() && !only_tight.is_empty());

    let mut figure = run.figure();
    figure.hazards = Some(&tight);
    let png = dir.join("tight.png");
    plot::draw(&figure, &png).unwrap();
    let with = Image::decode(&png);
    let mapping = plot::render(&figure).unwrap().top_view;
    figure.hazards = Some(&loose);
    let without = Image::from_svg(&plot::render(&figure).unwrap().svg);

    let centres: Vec<(i32, i32)> = only_tight
        .iter()
        .map(|&i| mapping.pixel(table.num(i, "x"), table.num(i, "y")))
        .collect();
    let radius = HAZARD_MARKER_RADIUS_PX as f64;
    let near = |(x, y): (i32, i32), r: f64| {
        centres
            .iter()
            .any(|&(cx, cy)| ((x - cx) as f64).hypot((y - cy) as f64) <= r)
    };
    let (cols, rows) = mapping.plot_area();
    let mut marker_pixels = Vec::new();
    for y in rows.clone() {
        for x in cols.clone() {
            let (a, b) = (without.at(x, y).unwrap(), with.at(x, y).unwrap());
            if a != b
                && let Some(opacity) = composited(a, b, rgb(HAZARD), 3.0)
                && (0.05..=0.6).contains(&opacity)
            {
                marker_pixels.push((x, y));
            }
        }
    }
    assert!(
        marker_pixels.len() > 50,
        "{} hazard-coloured pixels added",
        marker_pixels.len()
    );
    // Every added hazard-coloured pixel is on a marker of a sample the CSV flags…
    let stray: Vec<_> = marker_pixels
        .iter()
        .filter(|&&p| !near(p, radius + 1.5))
        .collect();
    assert!(
        stray.is_empty(),
        "{} hazard pixels away from the flagged samples, e.g. {:?}",
        stray.len(),
        &stray[..stray.len().min(5)]
    );
    // …and every such sample in view has hazard colour added on its marker (but under the
    // start and goal markers, drawn over it).
    let postures = [figure.start, figure.goal].map(|p| mapping.pixel(p.x, p.y));
    let mut checked = 0;
    for (&i, &c) in only_tight.iter().zip(&centres) {
        let distance = |p: (i32, i32)| ((p.0 - c.0) as f64).hypot((p.1 - c.1) as f64);
        if cols.contains(&c.0)
            && rows.contains(&c.1)
            && postures.iter().all(|&p| distance(p) > radius + 2.0)
        {
            assert!(
                marker_pixels.iter().any(|&p| distance(p) <= radius),
                "sample {i} at {c:?} px: no hazard marker"
            );
            checked += 1;
        }
    }
    assert!(checked > 0);
}

/// The crater with non-default flat-model options, solved flat only (quick).
fn flat_only(vehicle: VehicleSpec) -> PlanRun {
    let mut scenario = Scenario::crater_demo();
    scenario.vehicle = vehicle;
    scenario.solver.flat_only = true;
    scenario.solver.flat.integrator = Some(roughtraj::forward::Integrator::Euler);
    scenario.solver.flat.max_step_m = Some(0.4);
    plan::solve(scenario, &workspace().join("scenario.toml"), &workspace()).unwrap()
}

fn end(t: &Trajectory) -> (f64, f64) {
    let s = t.samples.last().unwrap();
    (s.x, s.y)
}

#[test]
fn the_plotted_2d_prediction_is_the_flat_model_the_solve_used() {
    let run = flat_only(VehicleSpec::default());
    let figure = run.figure();
    let predicted = figure.flat_prediction.as_ref().unwrap();
    // The solve's reported flat end: the goal plus the flat stage's terminal error (start
    // frame), in the world frame.
    let (start, goal, e) = (
        run.start_pose(),
        &run.scenario.goal,
        &run.solution.flat.error,
    );
    let (sin, cos) = start.yaw.sin_cos();
    let (rx, ry) = (goal.x + e.x, goal.y + e.y);
    let reported = (start.x + cos * rx - sin * ry, start.y + sin * rx + cos * ry);
    let (px, py) = end(predicted);
    assert!(
        (px - reported.0).hypot(py - reported.1) < 1e-9,
        "plotted 2D prediction ends at ({px}, {py}), the solve reports {reported:?}"
    );
    // The vehicle's own simulation settings (ignoring the flat options) are another model:
    // with them the 2D prediction would end elsewhere.
    let options = SimOptions {
        terrain_mode: TerrainMode::Flat,
        ..run.vehicle.simulation
    };
    let other = Simulator::new(run.vehicle.settler(), IdentityActuation, options)
        .unwrap()
        .simulate_trajectory(
            &Plane::FLAT,
            &run.scenario.start.state(),
            &run.solution.flat.controls,
            None,
        )
        .unwrap();
    let (ox, oy) = end(&other);
    assert!((ox - px).hypot(oy - py) > 1e-3);
}

#[test]
fn the_title_names_the_plans_vehicle() {
    let title = |vehicle: VehicleSpec| {
        let run = flat_only(vehicle);
        let svg = plot::render(&run.figure()).unwrap().svg;
        let at = svg.find(" on the crater: 2D").unwrap();
        let start = svg[..at].rfind('>').unwrap() + 1;
        svg[start..at].trim().to_string()
    };
    assert_eq!(title(VehicleSpec::default()), "Rocky 7");
    let osr = VehicleSpec {
        preset: Some(Preset::Osr),
        ..VehicleSpec::default()
    };
    assert_eq!(title(osr), "the Open Source Rover");
    let file = VehicleSpec {
        file: Some("vehicles/husky.toml".into()),
        ..VehicleSpec::default()
    };
    assert_eq!(title(file), "husky (vehicles/husky.toml)");
}

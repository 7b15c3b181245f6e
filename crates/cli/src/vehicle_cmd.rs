//! `roughtraj vehicle list|show|check`: the presets, a vehicle's derived geometry and limits
//! (with a side- and top-view drawing), and the validation of a vehicle file.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use plotters::coord::Shift;
use plotters::prelude::*;
use roughtraj::Preset;
use roughtraj::suspension::{
    Configuration, ContactModel, MAX_JOINTS, MAX_WHEELS, PlanarPose, SettleOptions, Settler,
    WheelFrame,
};
use roughtraj::terrain::Plane;
use roughtraj::vehicles::{
    Format, SteeringKind, SuspensionSpec, VehicleError, VehicleFile, VehicleModel, locate,
};

use crate::CliError;
use crate::plot::{FONT, check_extension, draw_to};

/// Help text shown after `roughtraj vehicle --help`.
pub const HELP: &str = "\
Examples:
  roughtraj vehicle list
  roughtraj vehicle show osr --plot osr.svg
  roughtraj vehicle show examples/my-rover.toml
  roughtraj vehicle check examples/my-rover.toml

A vehicle is a preset name (rocky7, osr, curiosity, husky: the files in vehicles/) or a vehicle
file (.toml or .json) describing the suspension (rocker_bogie of any geometry, or rigid with 3 to
8 wheels), the steering (explicit, ackermann or skid), the actuators, the body (mass, centre of
mass, collision boxes) and the hazard limits. docs/vehicles.md documents every field. Scenarios
name one with [vehicle] preset = \"osr\" or [vehicle] file = \"my-rover.toml\" (relative to the
scenario); `roughtraj settle --vehicle` takes either.

Exit codes:
  0 ok, 1 unknown preset, unreadable or invalid file (check lists every problem), 2 usage.";

/// `roughtraj vehicle …`.
#[derive(Debug, Subcommand)]
pub enum VehicleCommand {
    /// The shipped presets, one per line: name and description.
    List,
    /// A vehicle's derived geometry: wheel positions, joints and limits, steering, actuators,
    /// body, hazard limits and its pose settled on flat ground.
    Show(ShowArgs),
    /// Validate a vehicle file: every problem, with its line and field.
    Check(CheckArgs),
}

/// Arguments of `roughtraj vehicle show`.
#[derive(Debug, Args)]
pub struct ShowArgs {
    /// A preset name or a vehicle file (.toml, .json).
    #[arg(value_name = "NAME|FILE")]
    pub vehicle: String,
    /// Draw a side view and a top view, settled on flat ground: .svg or .png.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

/// Arguments of `roughtraj vehicle check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The vehicle file (.toml, .json).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
}

/// The CLI error for a vehicle that could not be read or built (file, line, field).
pub fn vehicle_error(e: VehicleError) -> CliError {
    let (path, message) = match &e {
        VehicleError::Parse {
            origin,
            line,
            column,
            message,
        } => (
            origin.clone(),
            format!("line {line}, column {column}: {message}"),
        ),
        VehicleError::Invalid { origin, line, .. } => {
            let text = e.to_string();
            let shown = origin.display().to_string();
            let rest = text
                .strip_prefix(&shown)
                .unwrap_or(&text)
                .trim_start_matches(':')
                .trim_start();
            let rest = match line {
                Some(l) => rest
                    .strip_prefix(&format!("{l}: "))
                    .map_or_else(|| rest.to_string(), |r| format!("line {l}: {r}")),
                None => rest.to_string(),
            };
            (origin.clone(), rest)
        }
        VehicleError::Io { path, .. } | VehicleError::UnknownFormat { path } => {
            return CliError::InvalidScenario {
                path: path.clone(),
                message: e.to_string(),
            };
        }
        VehicleError::UnknownPreset { .. } => (PathBuf::from("--vehicle"), e.to_string()),
    };
    CliError::InvalidScenario { path, message }
}

/// A preset name, or else a vehicle file.
pub fn resolve(name_or_path: &str) -> Result<(VehicleModel, String), CliError> {
    if let Some(p) = Preset::from_name(name_or_path) {
        let model = roughtraj::vehicles::preset(p.name()).map_err(vehicle_error)?;
        return Ok((model, format!("preset (vehicles/{}.toml)", p.name())));
    }
    let path = Path::new(name_or_path);
    if Format::of(path).is_err() {
        let names: Vec<&str> = Preset::ALL.iter().map(|p| p.name()).collect();
        return Err(CliError::InvalidScenario {
            path: path.to_path_buf(),
            message: format!(
                "not a vehicle: give a preset ({}) or a .toml/.json vehicle file",
                names.join(", ")
            ),
        });
    }
    let model = roughtraj::vehicles::from_path(path).map_err(vehicle_error)?;
    Ok((model, format!("file {}", path.display())))
}

/// Runs `roughtraj vehicle …`.
pub fn run(command: &VehicleCommand) -> Result<(), CliError> {
    match command {
        VehicleCommand::List => {
            for p in Preset::ALL {
                let m = roughtraj::vehicles::preset(p.name()).map_err(vehicle_error)?;
                println!("{:<10} {}", p.name(), m.file.description);
            }
            Ok(())
        }
        VehicleCommand::Show(args) => show(args),
        VehicleCommand::Check(args) => check(args),
    }
}

fn check(args: &CheckArgs) -> Result<(), CliError> {
    let (file, text) = VehicleFile::read(&args.file).map_err(vehicle_error)?;
    let format = Format::of(&args.file).map_err(vehicle_error)?;
    let issues = file.check();
    if issues.is_empty() {
        println!("{}: ok (vehicle `{}`)", args.file.display(), file.name);
        return Ok(());
    }
    for (line, issue) in locate(&text, format, &issues) {
        match line {
            Some(l) => println!("{}:{l}: {issue}", args.file.display()),
            None => println!("{}: {issue}", args.file.display()),
        }
    }
    Err(CliError::InvalidScenario {
        path: args.file.clone(),
        message: format!("{} problem(s), listed above", issues.len()),
    })
}

/// The vehicle settled on flat ground at the origin (disc contact).
fn settle_flat(model: &VehicleModel) -> Option<Configuration> {
    let ground = Plane {
        height: 0.0,
        slope_x: 0.0,
        slope_y: 0.0,
    };
    let mut settler = Settler::new(
        model.suspension.clone(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .ok()?;
    settler
        .settle(&ground, PlanarPose::default(), None, &[])
        .ok()
}

/// World positions (x, z) and (x, y) of body-frame points for a settled configuration.
fn to_world(c: &Configuration, p: [f64; 3]) -> [f64; 3] {
    let r = c.rotation();
    let row = |i: usize| r[(i, 0)] * p[0] + r[(i, 1)] * p[1] + r[(i, 2)] * p[2];
    [row(0), row(1), row(2) + c.z]
}

/// Wheel frames (body frame) at a settled configuration.
fn frames_at(model: &VehicleModel, c: &Configuration) -> Vec<WheelFrame> {
    let mut joints = [0.0; MAX_JOINTS];
    for (j, v) in joints.iter_mut().zip(c.joints()) {
        *j = *v;
    }
    let q = model.suspension.coordinates_from_joints(&joints);
    let mut frames = [WheelFrame::ZERO; MAX_WHEELS];
    model
        .suspension
        .wheel_frames(&q, &[0.0; MAX_WHEELS], &mut frames);
    frames
        .iter()
        .take(model.suspension.wheel_count())
        .copied()
        .collect()
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or_else(|| "none".to_string(), |v| format!("{v} {unit}"))
}

fn show(args: &ShowArgs) -> Result<(), CliError> {
    if let Some(p) = &args.plot {
        check_extension(p)?;
    }
    let (model, source) = resolve(&args.vehicle)?;
    let f = &model.file;
    println!("vehicle      {} — {}", f.name, f.description);
    println!("source       {source}");
    match &f.suspension {
        SuspensionSpec::RockerBogie(rb) => {
            println!(
                "suspension   rocker_bogie, bogie at the {}, {} differential (rocker_left = +ρ, rocker_right = −ρ)",
                format!("{:?}", rb.bogie).to_lowercase(),
                format!("{:?}", rb.differential).to_lowercase()
            );
            println!(
                "joint limits rocker [{}, {}] rad, bogie [{}, {}] rad",
                rb.rocker_limit_rad[0],
                rb.rocker_limit_rad[1],
                rb.bogie_limit_rad[0],
                rb.bogie_limit_rad[1]
            );
        }
        SuspensionSpec::Rigid(r) => {
            println!(
                "suspension   rigid chassis, {} wheels, no joints",
                r.wheels.len()
            );
        }
    }
    let steered: Vec<&str> = model
        .wheels
        .iter()
        .filter(|w| w.steered)
        .map(|w| w.name)
        .collect();
    match (&f.steering, model.steering) {
        (roughtraj::vehicles::SteeringSpec::Skid(s), _) => println!(
            "steering     skid: no steered wheels; ω = (v_right − v_left) / ({} × track)",
            s.track_multiplier
        ),
        (
            roughtraj::vehicles::SteeringSpec::Explicit(s)
            | roughtraj::vehicles::SteeringSpec::Ackermann(s),
            kind,
        ) => println!(
            "steering     {}: {} steer; angle limit {}, rate limit {}",
            if kind == SteeringKind::Ackermann {
                "ackermann (δ = atan(L / (R ∓ w)))"
            } else {
                "explicit (δᵢ = atan2(ω·xᵢ, v − ω·yᵢ))"
            },
            steered.join(", "),
            opt(s.max_angle_rad, "rad"),
            opt(s.max_rate_rad_s, "rad/s")
        ),
    }
    match &f.actuators {
        None => println!("actuators    ideal (no lag, delay or limits), no slip"),
        Some(a) => println!(
            "actuators    drive {}; steer {}; slip {}",
            serde_json::to_string(&a.drive).unwrap_or_default(),
            serde_json::to_string(&a.steer).unwrap_or_default(),
            serde_json::to_string(&a.slip).unwrap_or_default()
        ),
    }
    println!(
        "wheels       (body frame at zero joint angles, m; layout: the rate kinematics' x, y)"
    );
    println!(
        "             {:<6} {:>9} {:>9} {:>9} {:>7} {:>7} {:>6} {:>9} {:>9} {:>6}",
        "name", "x", "y", "z", "radius", "width", "steers", "layout x", "layout y", "drives"
    );
    for w in &model.wheels {
        println!(
            "             {:<6} {:>9.5} {:>9.5} {:>9.5} {:>7.4} {:>7.4} {:>6} {:>9.5} {:>9.5} {:>6}",
            w.name,
            w.centre_m[0],
            w.centre_m[1],
            w.centre_m[2],
            w.radius_m,
            w.width_m,
            if w.steered { "yes" } else { "no" },
            w.layout_xy_m[0],
            w.layout_xy_m[1],
            if w.driven { "yes" } else { "no" }
        );
    }
    let xs = model.wheels.iter().map(|w| w.centre_m[0]);
    let ys = model.wheels.iter().map(|w| w.centre_m[1]);
    let span = |it: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = it.fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
        hi - lo
    };
    println!(
        "footprint    wheelbase {:.4} m, track {:.4} m (wheel centres)",
        span(&mut xs.clone()),
        span(&mut ys.clone())
    );
    let b = &f.body;
    println!(
        "body         {} kg, centre of mass ({}, {}, {}) m, {} collision box(es)",
        b.mass_kg,
        b.com_m[0],
        b.com_m[1],
        b.com_m[2],
        b.collision_boxes.len()
    );
    for (k, c) in b.collision_boxes.iter().enumerate() {
        println!(
            "             box {k}: centre ({}, {}, {}) m, size {} × {} × {} m",
            c.centre_m[0],
            c.centre_m[1],
            c.centre_m[2],
            2.0 * c.half_extents_m[0],
            2.0 * c.half_extents_m[1],
            2.0 * c.half_extents_m[2]
        );
    }
    let l = &f.limits;
    println!(
        "limits       max roll {}, max pitch {}, min stability margin {}, min clearance {}, min joint margin {}",
        opt(l.max_roll_rad, "rad"),
        opt(l.max_pitch_rad, "rad"),
        opt(l.min_stability_margin_rad, "rad"),
        opt(l.min_clearance_m, "m"),
        opt(l.min_joint_margin_rad, "rad")
    );
    let settled = settle_flat(&model);
    match &settled {
        Some(c) => {
            let clearance = belly_clearance(&model, c);
            let joints: Vec<String> = model
                .suspension
                .joint_names()
                .iter()
                .zip(c.joints())
                .map(|(n, v)| format!("{n} {v:+.3e}"))
                .collect();
            println!(
                "flat ground  reference point {:.5} m above the ground, roll {:+.3e}, pitch {:+.3e} rad{}{}",
                c.z,
                c.roll,
                c.pitch,
                if joints.is_empty() {
                    String::new()
                } else {
                    format!(", {}", joints.join(", "))
                },
                clearance.map_or_else(String::new, |v| format!("; belly clearance {v:.4} m"))
            );
        }
        None => println!("flat ground  could not be settled"),
    }
    if let Some(path) = &args.plot {
        draw_vehicle(&model, settled.as_ref(), path)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}

/// Corners of a collision box, body frame.
fn corners(b: &roughtraj::suspension::hazard::CollisionBox) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(8);
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                out.push([
                    b.centre_m[0] + sx * b.half_extents_m[0],
                    b.centre_m[1] + sy * b.half_extents_m[1],
                    b.centre_m[2] + sz * b.half_extents_m[2],
                ]);
            }
        }
    }
    out
}

/// Least height of any collision-box corner above flat ground (z = 0).
fn belly_clearance(model: &VehicleModel, c: &Configuration) -> Option<f64> {
    model
        .file
        .body
        .collision_boxes
        .iter()
        .flat_map(corners)
        .map(|p| to_world(c, p)[2])
        .reduce(f64::min)
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw_vehicle(
    model: &VehicleModel,
    c: Option<&Configuration>,
    path: &Path,
) -> Result<(), CliError> {
    let Some(c) = c else {
        return Err(CliError::output(
            path,
            "the vehicle could not be settled on flat ground, so there is nothing to draw",
        ));
    };
    draw_to(path, (1400, 700), |root| {
        draw_views(root, model, c).map_err(|e| e.to_string())
    })
}

const WHEEL: RGBColor = RGBColor(60, 60, 60);
const LINK: RGBColor = RGBColor(0, 82, 204);
const CHASSIS: RGBColor = RGBColor(214, 39, 40);
const COM: RGBColor = RGBColor(0, 140, 60);

/// Side (x-z, left side) and top (x-y) views of the vehicle settled on flat ground.
fn draw_views<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    model: &VehicleModel,
    c: &Configuration,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let body = root.titled(
        &format!(
            "{} — side view (left side) and top view, settled on flat ground; m",
            model.file.name
        ),
        (FONT, 24),
    )?;
    let (side, top) = body.split_horizontally(700);
    let frames = frames_at(model, c);
    let centres: Vec<[f64; 3]> = frames
        .iter()
        .map(|f| to_world(c, [f.centre_m.x, f.centre_m.y, f.centre_m.z]))
        .collect();
    let box_pts: Vec<[f64; 3]> = model
        .file
        .body
        .collision_boxes
        .iter()
        .flat_map(corners)
        .map(|p| to_world(c, p))
        .collect();
    let r_max = frames.iter().map(|f| f.radius_m).fold(0.0, f64::max);
    let all: Vec<[f64; 3]> = centres.iter().chain(&box_pts).copied().collect();
    let range = |k: usize| {
        let lo = all.iter().map(|p| p[k]).fold(f64::MAX, f64::min) - r_max;
        let hi = all.iter().map(|p| p[k]).fold(f64::MIN, f64::max) + r_max;
        (lo, hi)
    };
    let ((x0, x1), (y0, y1), (_, z1)) = (range(0), range(1), range(2));
    let pad = 0.1 * (x1 - x0);
    let half = 0.5 * (x1 - x0 + 2.0 * pad).max(y1 - y0 + 2.0 * pad).max(z1 + pad);
    let xc = 0.5 * (x0 + x1);
    // Side view: x horizontal, z up; the ground at z = 0.
    let mut chart = ChartBuilder::on(&side)
        .margin(20)
        .caption("side (x forward →, z up)", (FONT, 20))
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(xc - half..xc + half, -0.1 * half..1.9 * half)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style((FONT, 14))
        .draw()?;
    chart.draw_series(LineSeries::new(
        [(xc - half, 0.0), (xc + half, 0.0)],
        BLACK.stroke_width(1),
    ))?;
    for (k, (f, p)) in frames.iter().zip(&centres).enumerate() {
        if p[1] < 0.0 {
            continue; // left side only
        }
        let n = 48;
        let rim: Vec<(f64, f64)> = (0..=n)
            .map(|i| {
                let a = std::f64::consts::TAU * f64::from(i) / f64::from(n);
                (p[0] + f.radius_m * a.cos(), p[2] + f.radius_m * a.sin())
            })
            .collect();
        chart.draw_series(LineSeries::new(rim, WHEEL.stroke_width(2)))?;
        chart.draw_series(std::iter::once(Text::new(
            model.wheels.get(k).map_or("", |w| w.name).to_string(),
            (p[0], p[2] + 1.15 * f.radius_m),
            (FONT, 14),
        )))?;
    }
    if let Some(g) = &model.rocker_bogie {
        // The left side's links at the settled joint angles, in RockerBogie's own terms.
        let s = &g.left;
        // A rocker-bogie's joints: rocker left, rocker right, bogie left, bogie right.
        let joint = |k: usize| {
            c.joints()
                .get(k)
                .copied()
                .expect("invariant: a rocker-bogie configuration has its four joint angles")
        };
        let (rho, beta) = (joint(0), joint(2));
        let ry = |a: f64, v: [f64; 3]| {
            let (sn, cs) = a.sin_cos();
            [cs * v[0] + sn * v[2], v[1], -sn * v[0] + cs * v[2]]
        };
        let add = |a: [f64; 3], b: [f64; 3]| [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
        let pivot = s.rocker_pivot_m;
        let rocker_wheel = add(pivot, ry(rho, s.front_wheel_m));
        let bogie = add(pivot, ry(rho, s.bogie_pivot_m));
        let m = add(bogie, ry(rho + beta, s.middle_wheel_m));
        let r = add(bogie, ry(rho + beta, s.rear_wheel_m));
        for (a, b) in [
            (pivot, rocker_wheel),
            (pivot, bogie),
            (bogie, m),
            (bogie, r),
        ] {
            let (a, b) = (to_world(c, a), to_world(c, b));
            chart.draw_series(LineSeries::new(
                [(a[0], a[2]), (b[0], b[2])],
                LINK.stroke_width(3),
            ))?;
        }
        for p in [pivot, bogie] {
            let p = to_world(c, p);
            chart.draw_series(std::iter::once(Circle::new((p[0], p[2]), 5, LINK.filled())))?;
        }
    }
    for b in &model.file.body.collision_boxes {
        let pts = corners(b);
        // The box's x-z outline (y = max side), closed.
        let idx = [2, 3, 7, 6, 2];
        let outline: Vec<(f64, f64)> = idx
            .iter()
            .filter_map(|&i| pts.get(i))
            .map(|p| {
                let w = to_world(c, *p);
                (w[0], w[2])
            })
            .collect();
        chart.draw_series(LineSeries::new(outline, CHASSIS.stroke_width(2)))?;
    }
    let com = to_world(c, model.file.body.com_m);
    chart.draw_series(std::iter::once(Cross::new(
        (com[0], com[2]),
        8,
        COM.stroke_width(3),
    )))?;
    // Top view: x up the page would rotate; keep x to the right, y up.
    let yc = 0.5 * (y0 + y1);
    let mut chart = ChartBuilder::on(&top)
        .margin(20)
        .caption("top (x forward →, y left ↑)", (FONT, 20))
        .x_label_area_size(35)
        .y_label_area_size(50)
        .build_cartesian_2d(xc - half..xc + half, yc - half..yc + half)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style((FONT, 14))
        .draw()?;
    for (k, (f, p)) in frames.iter().zip(&centres).enumerate() {
        let w = model.wheels.get(k).map_or(0.1, |w| w.width_m);
        let colour = if model.wheels.get(k).is_some_and(|w| w.steered) {
            LINK
        } else {
            WHEEL
        };
        chart.draw_series(std::iter::once(Rectangle::new(
            [
                (p[0] - f.radius_m, p[1] - 0.5 * w),
                (p[0] + f.radius_m, p[1] + 0.5 * w),
            ],
            colour.stroke_width(2),
        )))?;
        chart.draw_series(std::iter::once(Text::new(
            model.wheels.get(k).map_or("", |w| w.name).to_string(),
            (p[0] - f.radius_m, p[1] + 0.5 * w + 0.02 * half),
            (FONT, 14),
        )))?;
    }
    for b in &model.file.body.collision_boxes {
        let pts = corners(b);
        let idx = [0, 2, 6, 4, 0];
        let outline: Vec<(f64, f64)> = idx
            .iter()
            .filter_map(|&i| pts.get(i))
            .map(|p| {
                let w = to_world(c, *p);
                (w[0], w[1])
            })
            .collect();
        chart.draw_series(LineSeries::new(outline, CHASSIS.stroke_width(2)))?;
    }
    chart.draw_series(std::iter::once(Cross::new(
        (com[0], com[1]),
        8,
        COM.stroke_width(3),
    )))?;
    chart.draw_series(std::iter::once(Circle::new((0.0, 0.0), 4, BLACK.filled())))?;
    Ok(())
}

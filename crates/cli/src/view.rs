//! The 3D view (`plan --view`, `view`, the demo's page): one self-contained HTML file built by
//! `roughtraj-view`.

use std::path::{Path, PathBuf};

use roughtraj::Scenario;
use roughtraj::forward::{Trajectory, VehicleState};
use roughtraj::suspension::{Configuration, PlanarPose, RockerBogieGeometry};
use roughtraj::terrain::Terrain;
use roughtraj_view::{Scene, ViewOptions, render_html};

use crate::CliError;
use crate::cli::ViewArgs;
use crate::plan::{PlanRun, extension};

/// The rover geometry the view draws for `vehicle`: a rocker-bogie preset's (the view draws
/// rocker-bogies only; vehicle files other than the presets are not drawn yet).
fn rover_geometry(vehicle: &str, source: &Path) -> Result<RockerBogieGeometry, CliError> {
    if vehicle == "rocky7" {
        return Ok(RockerBogieGeometry::rocky7());
    }
    roughtraj::vehicles::preset(vehicle)
        .ok()
        .and_then(|m| m.rocker_bogie)
        .ok_or_else(|| CliError::InvalidScenario {
            path: source.to_path_buf(),
            message: format!(
                "the 3D view cannot draw vehicle `{vehicle}` yet (only the rocker-bogie presets)"
            ),
        })
}

/// Fails unless `path` ends in `.html` (checked before a solve, so a typo costs nothing).
pub fn check_extension(path: &Path) -> Result<(), CliError> {
    match extension(path).as_deref() {
        Some("html" | "htm") => Ok(()),
        _ => Err(CliError::UnknownFormat {
            path: path.to_path_buf(),
            expected: ".html",
        }),
    }
}

fn write(html: &str, path: &Path) -> Result<(), CliError> {
    std::fs::write(path, html).map_err(|e| CliError::output(path, e))
}

/// Writes the view of a finished plan (converged or not) to `path`.
pub fn write_plan_view(run: &PlanRun, path: &Path) -> Result<(), CliError> {
    let geometry = rover_geometry(&run.vehicle.name, &run.source)?;
    let flat = run.flat_prediction();
    let title = format!(
        "roughtraj: {} — {}",
        run.source.file_name().map_or_else(
            || run.source.display().to_string(),
            |n| n.to_string_lossy().into_owned()
        ),
        if run.converged() {
            "3D solution"
        } else {
            "best iterate (did not converge)"
        }
    );
    let scene = Scene {
        title: &title,
        terrain: run.terrain.as_ref(),
        rover: &geometry,
        trajectory: &run.solution.trajectory,
        flat_solution: flat.as_ref(),
        flat_on_terrain: run.solution.flat_miss.as_ref().map(|m| &m.trajectory),
        start: run.start_pose(),
        goal: run.goal_pose(),
    };
    let html =
        render_html(&scene, &ViewOptions::default()).map_err(|e| CliError::output(path, e))?;
    write(&html, path)
}

/// The parts of a plan JSON (`roughtraj plan --out FILE.json`) the view reads.
#[derive(serde::Deserialize)]
struct PlanJson {
    report: ReportJson,
    samples: Vec<serde_json::Map<String, serde_json::Value>>,
}

#[derive(serde::Deserialize)]
struct ReportJson {
    scenario: PathBuf,
    start: PoseJson,
    goal: PoseJson,
    converged: bool,
}

#[derive(serde::Deserialize)]
struct PoseJson {
    x: f64,
    y: f64,
    yaw: f64,
}

const ROCKY7_JOINTS: [&str; 4] = ["rocker_left", "rocker_right", "bogie_left", "bogie_right"];

/// The trajectory of a plan JSON's samples (state, joints; contacts are not needed).
fn trajectory_of(
    samples: &[serde_json::Map<String, serde_json::Value>],
    path: &Path,
) -> Result<Trajectory, CliError> {
    let bad = |message: String| CliError::Terrain {
        path: path.to_path_buf(),
        message,
    };
    let mut out = Vec::with_capacity(samples.len());
    for (i, s) in samples.iter().enumerate() {
        let get = |key: &str| -> Result<f64, CliError> {
            s.get(key).and_then(serde_json::Value::as_f64).ok_or_else(|| {
                bad(format!(
                    "sample {i}: `{key}` is missing or not a number (is this a plan written by `roughtraj plan --out FILE.json` on a terrain?)"
                ))
            })
        };
        let joints = ROCKY7_JOINTS
            .iter()
            .map(|j| get(j))
            .collect::<Result<Vec<f64>, _>>()?;
        let (z, roll, pitch, yaw) = (get("z")?, get("roll")?, get("pitch")?, get("yaw")?);
        let configuration = Configuration::from_state(z, roll, pitch, &joints)
            .map_err(|e| bad(format!("sample {i}: {e}")))?;
        out.push(VehicleState {
            t: get("t")?,
            x: get("x")?,
            y: get("y")?,
            z,
            roll,
            pitch,
            yaw,
            yaw_unwrapped: yaw,
            v_cmd: get("v_cmd")?,
            omega_cmd: get("omega_cmd")?,
            v: get("v")?,
            omega: get("omega")?,
            arc_length: 0.0,
            step: i,
            configuration: Some(configuration),
        });
    }
    Ok(Trajectory {
        samples: out,
        joint_names: ROCKY7_JOINTS.to_vec(),
        wheel_names: Vec::new(),
    })
}

/// Runs `roughtraj view PLAN.json --out view.html`.
pub fn run(args: &ViewArgs) -> Result<(), CliError> {
    check_extension(&args.out)?;
    let input = &args.input;
    let bad = |message: String| CliError::Terrain {
        path: input.clone(),
        message,
    };
    match extension(input).as_deref() {
        Some("json") => {}
        _ => {
            return Err(CliError::UnknownFormat {
                path: input.clone(),
                expected: ".json (a plan written by `roughtraj plan SCENARIO --out FILE.json`)",
            });
        }
    }
    let text = std::fs::read_to_string(input).map_err(|e| bad(format!("cannot read: {e}")))?;
    let plan: PlanJson = serde_json::from_str(&text).map_err(|e| {
        bad(format!(
            "not a plan file ({e}); give a plan written by `roughtraj plan SCENARIO --out FILE.json` (lattice files are not viewable yet)"
        ))
    })?;
    // The scenario: --scenario, else the report's path as given, else beside the plan file.
    let scenario_path = match &args.scenario {
        Some(p) => p.clone(),
        None => {
            let beside = input
                .parent()
                .unwrap_or(Path::new("."))
                .join(plan.report.scenario.file_name().unwrap_or_default());
            if plan.report.scenario.is_file() {
                plan.report.scenario.clone()
            } else if beside.is_file() {
                beside
            } else {
                return Err(bad(format!(
                    "its scenario {} is not found (nor beside the plan); pass it with --scenario FILE",
                    plan.report.scenario.display()
                )));
            }
        }
    };
    let scenario = Scenario::from_path(&scenario_path)?;
    let base = scenario_path.parent().unwrap_or(Path::new("."));
    let terrain: std::sync::Arc<dyn Terrain> =
        scenario
            .terrain
            .build(base)
            .map_err(|e| CliError::InvalidScenario {
                path: scenario_path.clone(),
                message: e.to_string(),
            })?;
    let vehicle = scenario
        .vehicle
        .build_in(base)
        .map_err(|e| CliError::InvalidScenario {
            path: scenario_path.clone(),
            message: e.to_string(),
        })?;
    let geometry = rover_geometry(&vehicle.name, &scenario_path)?;
    let trajectory = trajectory_of(&plan.samples, input)?;
    let pose = |p: &PoseJson| PlanarPose {
        x: p.x,
        y: p.y,
        yaw: p.yaw,
    };
    let title = format!(
        "roughtraj: {} — {}",
        input.file_name().map_or_else(
            || input.display().to_string(),
            |n| n.to_string_lossy().into_owned()
        ),
        if plan.report.converged {
            "3D solution"
        } else {
            "best iterate (did not converge)"
        }
    );
    let scene = Scene {
        title: &title,
        terrain: terrain.as_ref(),
        rover: &geometry,
        trajectory: &trajectory,
        flat_solution: None,
        flat_on_terrain: None,
        start: pose(&plan.report.start),
        goal: pose(&plan.report.goal),
    };
    let html = render_html(&scene, &ViewOptions::default()).map_err(|e| bad(e.to_string()))?;
    write(&html, &args.out)?;
    println!("wrote {}", args.out.display());
    Ok(())
}

//! The 3D view (`plan --view`, `view`, the demo's page): one self-contained HTML file built by
//! `roughtraj-view`.

use std::path::{Path, PathBuf};

use roughtraj::forward::{Trajectory, VehicleState};
use roughtraj::hazards::HazardReport;
use roughtraj::suspension::hazard::{HazardLimits, HazardOptions};
use roughtraj::suspension::{Configuration, PlanarPose};
use roughtraj::terrain::{Plane, Terrain, TerrainSpec};
use roughtraj::vehicles::{BogiePosition, SuspensionSpec, VehicleModel};
use roughtraj::{Scenario, VehicleSpec};
use roughtraj_view::{
    LatticePath, LatticeScene, PathHazards, RigidWheel, Rover, RoverShape, Scene, ViewOptions,
    render_html, render_lattice_html,
};

use crate::CliError;
use crate::cli::ViewArgs;
use crate::plan::{PlanRun, extension};

/// The vehicle model a scenario's `[vehicle]` names (a preset, or a file relative to `base`).
fn vehicle_model(spec: &VehicleSpec, base: &Path, source: &Path) -> Result<VehicleModel, CliError> {
    match &spec.file {
        Some(file) => roughtraj::vehicles::from_path(&base.join(file)),
        None => roughtraj::vehicles::preset(spec.preset.unwrap_or_default().name()),
    }
    .map_err(|e| CliError::InvalidScenario {
        path: source.to_path_buf(),
        message: e.to_string(),
    })
}

/// The rover the view draws for a vehicle model: a rocker-bogie's chain (either bogie position),
/// or a rigid chassis' wheels; the body's collision boxes.
pub fn rover_of(model: &VehicleModel) -> Rover {
    let shape = match (&model.rocker_bogie, &model.file.suspension) {
        (Some(geometry), SuspensionSpec::RockerBogie(spec)) => RoverShape::RockerBogie {
            geometry: Box::new(*geometry),
            bogie_front: spec.bogie == BogiePosition::Front,
        },
        _ => RoverShape::Rigid {
            wheels: model
                .wheels
                .iter()
                .map(|w| RigidWheel {
                    name: w.name.to_string(),
                    centre_m: w.centre_m,
                    radius_m: w.radius_m,
                })
                .collect(),
        },
    };
    Rover {
        name: model.name().to_string(),
        shape,
        wheel_width_m: model.wheels.first().map(|w| w.width_m),
        body_boxes: model.body().collision_boxes.clone(),
    }
}

/// The page's hazard columns from a trajectory's hazard report (`wheel_names`: the trajectory's).
fn path_hazards(report: &HazardReport, wheel_names: &[&str]) -> PathHazards {
    let n = report.samples.len();
    let mut h = PathHazards {
        stability_margin_rad: Vec::with_capacity(n),
        clearance_m: Vec::with_capacity(n),
        joint_margin_rad: Vec::with_capacity(n),
        lifted_wheels: Vec::with_capacity(n),
        flags: Vec::with_capacity(n),
        wheel_gaps_m: Vec::with_capacity(n),
        wheel_names: wheel_names.iter().map(|w| w.to_string()).collect(),
        lift_tolerance_m: HazardOptions::default().lift_tolerance_m,
        limits: report.limits,
    };
    for (i, s) in report.samples.iter().enumerate() {
        match s {
            Some(s) => {
                h.stability_margin_rad.push(s.stability.angle_rad);
                h.clearance_m.push(s.clearance_m);
                h.joint_margin_rad.push(s.joint_margin_rad);
                h.lifted_wheels.push(s.lifted_count() as f64);
                let gaps = s.wheel_gaps_m();
                h.wheel_gaps_m.push(
                    (0..wheel_names.len())
                        .map(|k| gaps.get(k).copied().unwrap_or(f64::NAN))
                        .collect(),
                );
            }
            None => {
                for c in [
                    &mut h.stability_margin_rad,
                    &mut h.clearance_m,
                    &mut h.joint_margin_rad,
                    &mut h.lifted_wheels,
                ] {
                    c.push(f64::NAN);
                }
                h.wheel_gaps_m.push(vec![f64::NAN; wheel_names.len()]);
            }
        }
        h.flags.push(report.flags(i));
    }
    h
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
    let base = run.source.parent().unwrap_or(Path::new("."));
    let rover = rover_of(&vehicle_model(&run.scenario.vehicle, base, &run.source)?);
    let trajectory = &run.solution.trajectory;
    let hazards = run
        .hazards()
        .and_then(Result::ok)
        .map(|r| path_hazards(&r, &trajectory.wheel_names));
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
        rover: &rover,
        trajectory,
        flat_solution: flat.as_ref(),
        flat_on_terrain: run.solution.flat_miss.as_ref().map(|m| &m.trajectory),
        start: run.start_pose(),
        goal: run.goal_pose(),
        hazards: hazards.as_ref(),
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
    #[serde(default)]
    hazards: Option<HazardsJson>,
}

#[derive(serde::Deserialize)]
struct HazardsJson {
    limits: HazardLimits,
    lift_tolerance_m: f64,
}

#[derive(serde::Deserialize)]
struct PoseJson {
    x: f64,
    y: f64,
    yaw: f64,
}

/// The trajectory of a plan JSON's samples (state, joints named `joint_names`; contacts are not
/// needed).
fn trajectory_of(
    samples: &[serde_json::Map<String, serde_json::Value>],
    joint_names: &[&'static str],
    wheel_names: &[&'static str],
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
                    "sample {i}: `{key}` is missing or not a number (is this a plan written by `roughtraj plan --out FILE.json` on a terrain, with the scenario's vehicle?)"
                ))
            })
        };
        let joints = joint_names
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
        joint_names: joint_names.to_vec(),
        wheel_names: wheel_names.to_vec(),
    })
}

/// The hazard columns of a plan JSON's samples, if it has them. JSON has no ±∞: a `null`
/// stability margin is −∞ (fewer than two wheels touch), a `null` clearance or joint margin +∞
/// (no collision box, no joint), a `null` gap or lifted-wheel count NaN.
fn hazards_of(
    samples: &[serde_json::Map<String, serde_json::Value>],
    report: Option<&HazardsJson>,
    wheel_names: &[&str],
) -> Option<PathHazards> {
    let report = report?;
    if !samples.first()?.contains_key("hazard_flags") {
        return None;
    }
    let value = |s: &serde_json::Map<String, serde_json::Value>, key: &str, null: f64| {
        s.get(key)
            .and_then(serde_json::Value::as_f64)
            .unwrap_or(null)
    };
    Some(PathHazards {
        stability_margin_rad: samples
            .iter()
            .map(|s| value(s, "stability_margin", f64::NEG_INFINITY))
            .collect(),
        clearance_m: samples
            .iter()
            .map(|s| value(s, "clearance", f64::INFINITY))
            .collect(),
        joint_margin_rad: samples
            .iter()
            .map(|s| value(s, "joint_margin", f64::INFINITY))
            .collect(),
        lifted_wheels: samples
            .iter()
            .map(|s| value(s, "lifted_wheels", f64::NAN))
            .collect(),
        flags: samples
            .iter()
            .map(|s| {
                s.get("hazard_flags")
                    .and_then(serde_json::Value::as_f64)
                    .map_or(0, |f| f as u32)
            })
            .collect(),
        wheel_gaps_m: samples
            .iter()
            .map(|s| {
                wheel_names
                    .iter()
                    .map(|w| value(s, &format!("{}_gap", w.to_ascii_lowercase()), f64::NAN))
                    .collect()
            })
            .collect(),
        wheel_names: wheel_names.iter().map(|w| w.to_string()).collect(),
        lift_tolerance_m: report.lift_tolerance_m,
        limits: report.limits,
    })
}

/// Runs `roughtraj view PLAN.json|LATTICE.json --out view.html`.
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
                expected: ".json (a plan written by `roughtraj plan SCENARIO --out FILE.json`, or a lattice by `roughtraj lattice SPEC --out FILE.json`)",
            });
        }
    }
    let text = std::fs::read_to_string(input).map_err(|e| bad(format!("cannot read: {e}")))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| bad(format!("not JSON: {e}")))?;
    if value.get("format").and_then(serde_json::Value::as_str) == Some("roughtraj-lattice")
        || value.get("lattice_metadata").is_some()
    {
        return run_lattice(args, &value);
    }
    let plan: PlanJson = serde_json::from_value(value).map_err(|e| {
        bad(format!(
            "not a plan file ({e}); give a plan written by `roughtraj plan SCENARIO --out FILE.json` or a lattice by `roughtraj lattice SPEC --out FILE.json`"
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
                message: roughtraj::error_report(&e),
            })?;
    let model = vehicle_model(&scenario.vehicle, base, &scenario_path)?;
    let rover = rover_of(&model);
    let joint_names = model.suspension.joint_names().to_vec();
    let wheel_names = model.suspension.wheel_names().to_vec();
    let trajectory = trajectory_of(&plan.samples, &joint_names, &wheel_names, input)?;
    let hazards = hazards_of(&plan.samples, plan.report.hazards.as_ref(), &wheel_names);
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
        rover: &rover,
        trajectory: &trajectory,
        flat_solution: None,
        flat_on_terrain: None,
        start: pose(&plan.report.start),
        goal: pose(&plan.report.goal),
        hazards: hazards.as_ref(),
    };
    let html = render_html(&scene, &ViewOptions::default()).map_err(|e| bad(e.to_string()))?;
    write(&html, &args.out)?;
    println!("wrote {}", args.out.display());
    Ok(())
}

/// A primitive of a lattice file (ours or Nav2's): poses relative to the start, which is
/// (0, 0) with the start heading.
#[derive(serde::Deserialize)]
struct PrimitiveJson {
    trajectory_id: usize,
    start_angle_index: usize,
    end_angle_index: usize,
    poses: Vec<[f64; 3]>,
}

/// A row of a terrain-aware set: one primitive solved from one start cell (world path).
#[derive(serde::Deserialize)]
struct TerrainRowJson {
    trajectory_id: usize,
    start_angle_index: usize,
    end_angle_index: usize,
    feasible: bool,
    status: serde_json::Value,
    #[serde(default)]
    path: Vec<[f64; 3]>,
}

/// Runs `roughtraj view LATTICE.json`: a flat lattice (ours or Nav2's) on flat ground, or a
/// terrain-aware set over its terrain.
fn run_lattice(args: &ViewArgs, value: &serde_json::Value) -> Result<(), CliError> {
    let input = &args.input;
    let bad = |message: String| CliError::Terrain {
        path: input.clone(),
        message,
    };
    let parse = |v: Option<&serde_json::Value>,
                 what: &str|
     -> Result<serde_json::Value, CliError> {
        v.cloned().ok_or_else(|| {
            bad(format!(
                "a lattice file without `{what}`; give a file written by `roughtraj lattice SPEC --out FILE.json`"
            ))
        })
    };
    let (lattice, headings_key) = if value.get("lattice_metadata").is_some() {
        (value.clone(), "lattice_metadata")
    } else {
        (parse(value.get("lattice"), "lattice")?, "")
    };
    let heading_angles: Vec<f64> = {
        let h = if headings_key.is_empty() {
            lattice.get("heading_angles")
        } else {
            lattice
                .get(headings_key)
                .and_then(|m| m.get("heading_angles"))
        };
        serde_json::from_value(parse(h, "heading_angles")?)
            .map_err(|e| bad(format!("`heading_angles`: {e}")))?
    };
    let rows: Option<Vec<TerrainRowJson>> = match value.get("terrain") {
        Some(v) if !v.is_null() => Some(
            serde_json::from_value(v.clone()).map_err(|e| bad(format!("the terrain rows: {e}")))?,
        ),
        _ => None,
    };
    let (terrain, primitives): (std::sync::Arc<dyn Terrain>, Vec<LatticePath>) = match rows {
        Some(rows) => {
            let spec: TerrainSpec = serde_json::from_value(parse(
                value.get("spec").and_then(|s| s.get("terrain")),
                "spec.terrain",
            )?)
            .map_err(|e| bad(format!("`spec.terrain`: {e}")))?;
            let terrain = lattice_terrain(&spec, args)?;
            let primitives = rows
                .into_iter()
                .map(|r| LatticePath {
                    trajectory_id: r.trajectory_id,
                    start_heading: r.start_angle_index,
                    end_heading: r.end_angle_index,
                    feasible: Some(r.feasible),
                    status: r.status.as_str().map(str::to_string),
                    points: r.path,
                })
                .collect();
            (terrain, primitives)
        }
        None => {
            let prims: Vec<PrimitiveJson> =
                serde_json::from_value(parse(lattice.get("primitives"), "primitives")?)
                    .map_err(|e| bad(format!("`primitives`: {e}")))?;
            let primitives = prims
                .into_iter()
                .map(|p| LatticePath {
                    trajectory_id: p.trajectory_id,
                    start_heading: p.start_angle_index,
                    end_heading: p.end_angle_index,
                    feasible: None,
                    status: None,
                    points: std::iter::once([0.0, 0.0, 0.0])
                        .chain(p.poses.iter().map(|q| [q[0], q[1], 0.0]))
                        .collect(),
                })
                .collect();
            (std::sync::Arc::new(Plane::FLAT), primitives)
        }
    };
    let terrain_aware = primitives.iter().any(|p| p.feasible.is_some());
    let title = format!(
        "roughtraj: {} — {}",
        input.file_name().map_or_else(
            || input.display().to_string(),
            |n| n.to_string_lossy().into_owned()
        ),
        if terrain_aware {
            "terrain-aware primitives"
        } else {
            "lattice on flat ground"
        }
    );
    let scene = LatticeScene {
        title: &title,
        terrain: terrain.as_ref(),
        terrain_aware,
        heading_angles: &heading_angles,
        primitives: &primitives,
    };
    let html =
        render_lattice_html(&scene, &ViewOptions::default()).map_err(|e| bad(e.to_string()))?;
    write(&html, &args.out)?;
    println!("wrote {}", args.out.display());
    Ok(())
}

/// The terrain of a lattice's spec: its file relative to `--scenario SPEC`'s directory if given,
/// else to the lattice file's directory, else to the working directory.
fn lattice_terrain(
    spec: &TerrainSpec,
    args: &ViewArgs,
) -> Result<std::sync::Arc<dyn Terrain>, CliError> {
    let beside = args.input.parent().unwrap_or(Path::new(".")).to_path_buf();
    let bases: Vec<PathBuf> = match &args.scenario {
        Some(s) => vec![s.parent().unwrap_or(Path::new(".")).to_path_buf()],
        None => vec![beside, PathBuf::from(".")],
    };
    let mut last = String::new();
    for base in &bases {
        match spec.build(base) {
            Ok(t) => return Ok(t),
            Err(e) => last = roughtraj::error_report(&e),
        }
    }
    Err(CliError::Terrain {
        path: args.input.clone(),
        message: format!(
            "the lattice's terrain cannot be built ({last}); pass the lattice's spec with --scenario SPEC so that its terrain file is found relative to it"
        ),
    })
}

//! Integration tests of the roughtraj facade: scenarios, vehicles, the planner.
#![allow(clippy::unwrap_used, clippy::panic)]

mod batch;
mod errors;
mod hazards;

mod vehicles;

use std::path::Path;

use roughtraj::inverse::InverseError;
use roughtraj::suspension::PlanarPose;
use roughtraj::{PlanError, Scenario, ScenarioError, Vehicle};
// examples/crater.toml, the file the README and the tests' crater come from.
use roughtraj_testkit::CRATER_TOML;

#[test]
fn the_documented_crater_scenario_is_the_built_in_demo() {
    let parsed = Scenario::from_toml_str(CRATER_TOML, Path::new("crater.toml")).unwrap();
    assert_eq!(parsed, Scenario::crater_demo());
}

#[test]
fn the_crates_bundled_crater_file_is_the_example_file() {
    assert_eq!(roughtraj::CRATER_TOML, CRATER_TOML);
}

#[test]
fn scenarios_round_trip_through_toml_and_json() {
    let demo = Scenario::crater_demo();
    let toml_text = demo.to_toml_string().unwrap();
    assert_eq!(
        Scenario::from_toml_str(&toml_text, Path::new("x.toml")).unwrap(),
        demo
    );
    let json = serde_json::to_string(&demo).unwrap();
    assert_eq!(
        Scenario::from_json_str(&json, Path::new("x.json")).unwrap(),
        demo
    );
}

#[test]
fn unknown_and_missing_fields_are_errors_naming_the_field() {
    let unknown = CRATER_TOML.replace("rim_width = 1.0", "rim_width = 1.0\nrim_widht = 2.0");
    assert_ne!(unknown, CRATER_TOML);
    match Scenario::from_toml_str(&unknown, Path::new("bad.toml")) {
        Err(ScenarioError::Toml { message, path }) => {
            assert!(message.contains("rim_widht"), "{message}");
            assert_eq!(path, Path::new("bad.toml"));
        }
        other => panic!("expected a TOML error, got {other:?}"),
    }
    // The goal's x (the start's is 0.0).
    let missing = CRATER_TOML.replace("\nx = 3.0\n", "\n");
    assert_ne!(missing, CRATER_TOML);
    match Scenario::from_toml_str(&missing, Path::new("bad.toml")) {
        Err(ScenarioError::Toml { message, .. }) => assert!(message.contains("`x`"), "{message}"),
        other => panic!("expected a TOML error, got {other:?}"),
    }
    let json = r#"{"terrain": {"kind": "plane"}, "start": {"v": 1.0}, "goal": {"x": 1, "y": 0, "v": 1, "bogus": 3}}"#;
    match Scenario::from_json_str(json, Path::new("bad.json")) {
        Err(ScenarioError::Json { message, line, .. }) => {
            assert!(message.contains("bogus"), "{message}");
            assert_eq!(line, 1);
        }
        other => panic!("expected a JSON error, got {other:?}"),
    }
    assert!(matches!(
        Scenario::from_path(Path::new("scenario.yaml")),
        Err(ScenarioError::Io { .. } | ScenarioError::UnknownFormat { .. })
    ));
}

#[test]
fn invalid_terrain_parameters_fail_when_the_planner_is_built() {
    let bad = CRATER_TOML.replace("radius = 4.5", "radius = -4.5");
    assert_ne!(bad, CRATER_TOML);
    let scenario = Scenario::from_toml_str(&bad, Path::new("bad.toml")).unwrap();
    let err = roughtraj::error_report(&scenario.planner(Path::new(".")).unwrap_err());
    assert!(err.contains("radius"), "{err}");
}

#[test]
fn planner_plans_the_crater_and_settles_poses() {
    let scenario = Scenario::crater_demo();
    let mut planner = scenario.planner(Path::new(".")).unwrap();
    let solution = planner.plan_scenario(&scenario).unwrap();
    assert!(solution.converged());
    let end = solution.trajectory.terminal().unwrap();
    assert!((end.x - 3.0).abs() < 1e-3 && (end.y - 5.0).abs() < 1e-3);
    assert!((end.yaw - 1.0).abs() < 0.01);
    // the crater floor is 1.5 m down: the path goes through it
    assert!(solution.trajectory.samples.iter().any(|s| s.z < -0.5));
    let c = planner
        .settle(PlanarPose {
            x: 1.0,
            y: 0.5,
            yaw: 0.3,
        })
        .unwrap();
    // at the crater's centre the floor is at −1.5 m and curves up (3u² − 2u³) under the wheels,
    // so the rover stands a little higher than on flat ground
    assert!(
        c.z > -1.5 + 0.0849694 && c.z < -1.5 + 0.0849694 + 0.06,
        "z {}",
        c.z
    );
    for contact in c.contacts() {
        let h = planner
            .terrain()
            .height(contact.point.x, contact.point.y)
            .unwrap();
        assert!((contact.point.z - h).abs() < 1e-5);
    }
}

#[test]
fn rocky7_presets_have_the_documented_joints_and_wheels() {
    let v = Vehicle::rocky7();
    assert_eq!(
        v.suspension.joint_names(),
        ["rocker_left", "rocker_right", "bogie_left", "bogie_right"]
    );
    assert_eq!(
        v.suspension.wheel_names(),
        ["lf", "lm", "lr", "rf", "rm", "rr"]
    );
    let lagged = Vehicle::rocky7_with(&roughtraj::actuator::Rocky7Actuation::default()).unwrap();
    assert!(!roughtraj::actuator::ActuationModel::is_identity(
        &lagged.actuation
    ));
    assert!(roughtraj::actuator::ActuationModel::is_identity(
        &v.actuation
    ));
}

#[test]
fn non_converging_plans_carry_the_best_iterate() {
    let mut scenario = Scenario::crater_demo();
    scenario.solver.max_iterations = 1;
    scenario.solver.tolerances.x_m = 1e-9;
    scenario.solver.tolerances.y_m = 1e-9;
    let mut planner = scenario.planner(Path::new(".")).unwrap();
    match planner.plan_scenario(&scenario) {
        Err(PlanError::Inverse(InverseError::NotConverged {
            best, iterations, ..
        })) => {
            assert_eq!(iterations, 1);
            assert!(best.error().distance() < 0.1, "one Newton step gets close");
            assert!(!best.trajectory.samples.is_empty());
        }
        other => panic!("expected NotConverged, got {other:?}"),
    }
}

#[test]
fn solver_keys_stay_flat_in_files_and_fill_the_nested_flat_options() {
    let text = format!(
        "{CRATER_TOML}\n[solver]\nmax_flat_iterations = 7\nflat_fd_effect = 1e-5\nflat_tolerance_factor = 0.5\nflat_integrator = \"rk4\"\nflat_max_step_m = 0.3\nflat_model = \"closed_form\"\nmax_iterations = 9\n"
    );
    let scenario = Scenario::from_toml_str(&text, Path::new("s.toml")).unwrap();
    let o = &scenario.solver;
    assert_eq!(o.flat.max_iterations, 7);
    assert_eq!(o.flat.fd_effect, 1e-5);
    assert_eq!(o.flat.tolerance_factor, 0.5);
    assert_eq!(o.flat.integrator, Some(roughtraj::forward::Integrator::Rk4));
    assert_eq!(o.flat.max_step_m, Some(0.3));
    assert_eq!(o.flat.model, roughtraj::inverse::FlatModel::ClosedForm);
    assert_eq!(o.max_iterations, 9);
    // Written back with the same flat keys, and read again to the same options.
    let written = scenario.to_toml_string().unwrap();
    assert!(written.contains("max_flat_iterations = 7"), "{written}");
    assert!(
        written.contains("flat_model = \"closed_form\""),
        "{written}"
    );
    assert_eq!(
        Scenario::from_toml_str(&written, Path::new("w.toml")).unwrap(),
        scenario
    );
    // The nested name is not a file key.
    let nested = format!("{CRATER_TOML}\n[solver.flat]\nmax_iterations = 7\n");
    assert!(Scenario::from_toml_str(&nested, Path::new("n.toml")).is_err());
}

#[test]
fn every_example_scenario_loads() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut loaded = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap_or_default();
        if path.extension().is_some_and(|e| e == "toml") && text.contains("[start]") {
            let scenario = Scenario::from_path(&path).unwrap();
            scenario.validate().unwrap();
            loaded += 1;
        }
    }
    assert!(loaded >= 5, "{loaded} example scenarios");
}

//! Vehicles from files: every preset and the user-written example plan the crater demo; the
//! scenario's `[vehicle]` table names a preset or a file.

use std::path::{Path, PathBuf};

use roughtraj::{Preset, Scenario, Vehicle, VehicleSpec};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// Front-to-rear wheel-centre distance, m.
fn wheelbase(v: &Vehicle) -> f64 {
    let xs: Vec<f64> = v
        .actuation
        .layout()
        .wheels()
        .iter()
        .map(|w| w.x_m)
        .collect();
    xs.iter().copied().fold(f64::MIN, f64::max) - xs.iter().copied().fold(f64::MAX, f64::min)
}

#[test]
fn every_preset_plans_the_crater_demo_scaled_by_its_wheelbase() {
    let rocky7 = wheelbase(&Vehicle::rocky7());
    for preset in Preset::ALL {
        let vehicle = Vehicle::preset(preset.name()).unwrap();
        assert_eq!(vehicle.name, preset.name());
        let scale = wheelbase(&vehicle) / rocky7;
        let spec = VehicleSpec {
            preset: Some(preset),
            ..VehicleSpec::default()
        };
        let scenario = Scenario::crater_demo_scaled(scale, spec);
        let mut planner = scenario.planner(Path::new(".")).unwrap();
        let solution = planner
            .plan_scenario(&scenario)
            .unwrap_or_else(|e| panic!("{}: {e}", preset.name()));
        assert!(solution.converged(), "{}", preset.name());
        let end = solution.trajectory.terminal().unwrap();
        assert!(
            (end.x - scenario.goal.x).abs() < 1e-3 && (end.y - scenario.goal.y).abs() < 1e-3,
            "{}: {end:?}",
            preset.name()
        );
        // The path goes down into the crater (its floor is 1.5·scale m deep).
        assert!(
            solution
                .trajectory
                .samples
                .iter()
                .any(|s| s.z < -0.3 * scale),
            "{}",
            preset.name()
        );
    }
}

#[test]
fn the_user_written_example_vehicle_plans_end_to_end() {
    let path = examples().join("my-rover-crater.toml");
    let scenario = Scenario::from_path(&path).unwrap();
    assert_eq!(
        scenario.vehicle.file.as_deref(),
        Some(Path::new("my-rover.toml"))
    );
    let mut planner = scenario.planner(path.parent().unwrap()).unwrap();
    assert_eq!(planner.vehicle().name, "my-rover");
    assert!(!roughtraj::actuator::ActuationModel::is_identity(
        &planner.vehicle().actuation
    ));
    let solution = planner.plan_scenario(&scenario).unwrap();
    assert!(solution.converged());
    // The example is a scaled copy of the crater demo (1.256 × every length).
    let scaled = Scenario::crater_demo_scaled(1.256, scenario.vehicle.clone());
    let numbers = |t: &roughtraj::terrain::TerrainSpec| match *t {
        roughtraj::terrain::TerrainSpec::Crater {
            cx,
            cy,
            radius,
            depth,
            rim_height,
            rim_width,
        } => [cx, cy, radius, depth, rim_height, rim_width],
        _ => panic!("not a crater"),
    };
    for (a, b) in numbers(&scaled.terrain)
        .iter()
        .zip(numbers(&scenario.terrain))
    {
        assert!((a - b).abs() < 1e-12, "{a} vs {b}");
    }
    assert!((scaled.goal.x - scenario.goal.x).abs() < 1e-12);
}

#[test]
fn a_scenario_names_a_preset_or_a_file_not_both() {
    let path = examples().join("my-rover-crater.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let both = text.replace(
        "file = \"my-rover.toml\"",
        "file = \"my-rover.toml\"\npreset = \"osr\"",
    );
    let s = Scenario::from_toml_str(&both, &path).unwrap();
    let e = s.validate().unwrap_err();
    assert_eq!(e.field, "vehicle.file");
    assert!(s.planner(&examples()).is_err());
    // A relative file is resolved against the scenario's directory, not the working directory.
    let s = Scenario::from_toml_str(&text, &path).unwrap();
    let e = roughtraj::error_report(&s.planner(Path::new("/nonexistent")).unwrap_err());
    assert!(e.contains("/nonexistent/my-rover.toml"), "{e}");
    // An unknown preset lists the known ones.
    let bad = text.replace("file = \"my-rover.toml\"", "preset = \"rocky8\"");
    let e = Scenario::from_toml_str(&bad, &path)
        .unwrap_err()
        .to_string();
    assert!(e.contains("rocky8") && e.contains("husky"), "{e}");
}

#[test]
fn settle_options_are_checked_when_the_scenario_is_read() {
    let path = examples().join("crater.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let bad = text.replace(
        "contact = \"disc\"       # or \"vertical\"",
        "contact = \"disc\"\nsettle = { tolerance_m = -1e-9 }",
    );
    let s = Scenario::from_toml_str(&bad, &path).unwrap();
    let e = s.validate().unwrap_err();
    assert_eq!(e.field, "vehicle.settle.tolerance_m");
    let dir = tempdir();
    let file = dir.join("bad-settle.toml");
    std::fs::write(&file, bad).unwrap();
    let e = roughtraj::error_report(&Scenario::from_path(&file).unwrap_err());
    assert!(e.contains("vehicle.settle.tolerance_m"), "{e}");
    std::fs::remove_file(&file).unwrap();
}

fn tempdir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("roughtraj-vehicles-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn vehicles_parse_from_text_and_actuation_overrides_keep_the_layout() {
    let text = std::fs::read_to_string(examples().join("my-rover.toml")).unwrap();
    let v: Vehicle = text.parse().unwrap();
    assert_eq!(v.name, "my-rover");
    let husky = Vehicle::preset("husky").unwrap();
    let lagged = husky
        .clone()
        .with_actuation(&roughtraj::actuator::Rocky7Actuation::default())
        .unwrap();
    assert_eq!(lagged.actuation.layout(), husky.actuation.layout());
    // Rocky 7 through the file equals the actuator crate's built-in model.
    let r = Vehicle::rocky7_with(&roughtraj::actuator::Rocky7Actuation::default()).unwrap();
    assert_eq!(
        r.actuation.layout(),
        roughtraj::actuator::Actuation::rocky7(&Default::default())
            .unwrap()
            .layout()
    );
}

#[test]
fn invalid_settle_options_are_refused_when_set_and_the_settler_cannot_fail() {
    let mut vehicle = roughtraj::Vehicle::rocky7();
    let before = *vehicle.settle_options();
    let bad = roughtraj::suspension::SettleOptions {
        contact_tolerance_m: -1.0,
        ..before
    };
    match vehicle.set_settle_options(bad) {
        Err(roughtraj::suspension::SettleError::InvalidOptions { field, .. }) => {
            assert_eq!(field, "contact_tolerance_m");
        }
        other => panic!("expected InvalidOptions, got {other:?}"),
    }
    assert_eq!(
        *vehicle.settle_options(),
        before,
        "a refused change keeps the old options"
    );
    let tighter = roughtraj::suspension::SettleOptions {
        tolerance_m: 1e-11,
        ..before
    };
    vehicle.set_settle_options(tighter).unwrap();
    assert_eq!(vehicle.settler().options().tolerance_m, 1e-11);
}

//! Validation: every mistake `roughtraj vehicle check` promises to catch, named by field and line.

use std::path::Path;

use roughtraj_vehicle::{Format, VehicleError, VehicleFile, from_text, presets};

const ROCKY7: &str = include_str!("../../../../vehicles/rocky7.toml");
const HUSKY: &str = include_str!("../../../../vehicles/husky.toml");

fn error_of(text: &str) -> String {
    from_text(text, Format::Toml, Path::new("v.toml"))
        .unwrap_err()
        .to_string()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn every_preset_passes_the_check() {
    for (name, text) in presets::PRESETS {
        let file = VehicleFile::parse(text, Format::Toml, Path::new(name)).unwrap();
        assert_eq!(file.check(), vec![], "{name}");
        assert_eq!(file.name, name);
    }
}

#[test]
fn an_unknown_field_is_named_with_its_line() {
    let text = ROCKY7.replace("wheel_width_m = 0.08", "wheel_widht_m = 0.08");
    let e = error_of(&text);
    let line = line_of(&text, "wheel_widht_m");
    // Internally tagged tables are parsed as a whole: the line is the table's or the field's.
    assert!(e.contains("wheel_widht_m"), "{e}");
    assert!(e.starts_with("v.toml:"), "{e}");
    let at: usize = e.split(':').nth(1).unwrap().parse().unwrap();
    assert!(at <= line, "{e}");
}

#[test]
fn an_inverted_joint_limit_is_named_with_its_line() {
    let text = ROCKY7.replace(
        "bogie_limit_rad = [-1.0471975511965979, 1.0471975511965979]",
        "bogie_limit_rad = [1.0, -1.0]",
    );
    let e = error_of(&text);
    let line = line_of(&text, "bogie_limit_rad");
    assert!(
        e.starts_with(&format!("v.toml:{line}: `suspension.bogie_limit_rad`")),
        "{e}"
    );
    assert!(e.contains("inverted"), "{e}");
}

#[test]
fn nan_is_refused_with_the_field() {
    let text = ROCKY7.replace(
        "rocker_pivot_m = [0.12075, 0.2, 0.105]",
        "rocker_pivot_m = [nan, 0.2, 0.105]",
    );
    let e = error_of(&text);
    let line = line_of(&text, "rocker_pivot_m = [nan");
    assert!(
        e.starts_with(&format!("v.toml:{line}: `suspension.left.rocker_pivot_m`")),
        "{e}"
    );
    assert!(e.contains("not finite"), "{e}");
}

#[test]
fn a_wheel_inside_another_is_refused() {
    // Move the bogie's middle wheel onto its rear wheel.
    let text = ROCKY7.replace(
        "bogie_front_wheel_m = [0.069, 0.0, -0.02]",
        "bogie_front_wheel_m = [-0.01, 0.0, -0.02]",
    );
    let e = error_of(&text);
    assert!(e.contains("wheels lm and lr overlap"), "{e}");
}

#[test]
fn a_centre_of_mass_outside_the_wheelbase_is_refused() {
    let text = HUSKY.replace(
        "com_m = [-0.00065, -0.085, 0.062]",
        "com_m = [0.3, -0.085, 0.062]",
    );
    let e = error_of(&text);
    let line = line_of(&text, "com_m = [0.3");
    assert!(
        e.starts_with(&format!("v.toml:{line}: `body.com_m`")),
        "{e}"
    );
    assert!(e.contains("outside the wheelbase"), "{e}");
}

#[test]
fn several_problems_are_all_listed_by_check() {
    let text = ROCKY7
        .replace(
            "rocker_limit_rad = [-0.7853981633974483, 0.7853981633974483]",
            "rocker_limit_rad = [0.5, 0.1]",
        )
        .replace("steered = [\"lf\", \"rf\"]", "steered = [\"lf\", \"xx\"]")
        .replace("mass_kg = 14.0", "mass_kg = -1.0");
    let file = VehicleFile::parse(&text, Format::Toml, Path::new("v.toml")).unwrap();
    let fields: Vec<String> = file.check().into_iter().map(|i| i.field).collect();
    assert!(
        fields.contains(&"suspension.rocker_limit_rad".to_string()),
        "{fields:?}"
    );
    assert!(fields.contains(&"body.mass_kg".to_string()), "{fields:?}");
    let e = error_of(&text);
    assert!(e.contains("more problem"), "{e}");
    // With the suspension fixed, the unknown steered wheel is named.
    let text = ROCKY7.replace("steered = [\"lf\", \"rf\"]", "steered = [\"lf\", \"xx\"]");
    let e = error_of(&text);
    assert!(
        e.contains("`steering.steered[1]`") && e.contains("lf, lm, lr, rf, rm, rr"),
        "{e}"
    );
}

#[test]
fn a_layout_far_from_the_derived_wheel_centres_is_refused() {
    let text = ROCKY7.replace("[0.40875, 0.2], [0.0689965", "[0.41, 0.2], [0.0689965");
    let e = error_of(&text);
    assert!(e.contains("`layout.wheel_xy_m[0]`"), "{e}");
}

#[test]
fn a_rear_bogie_layout_given_as_front_is_explained() {
    let text = ROCKY7.replace("bogie = \"rear\"", "bogie = \"front\"");
    let e = error_of(&text);
    assert!(e.contains("`suspension.left.rocker_wheel_m`"), "{e}");
}

#[test]
fn json_files_read_like_toml_and_report_lines() {
    let file = VehicleFile::parse(ROCKY7, Format::Toml, Path::new("r.toml")).unwrap();
    let json = serde_json::to_string_pretty(&file).unwrap();
    let back = VehicleFile::parse(&json, Format::Json, Path::new("r.json")).unwrap();
    assert_eq!(back, file);
    let bad = json.replacen("\"name\"", "\"nmae\"", 1);
    match VehicleFile::parse(&bad, Format::Json, Path::new("r.json")).unwrap_err() {
        VehicleError::Parse { line, message, .. } => {
            assert_eq!(line, 2);
            assert!(message.contains("nmae"), "{message}");
        }
        other => panic!("{other}"),
    }
    // TOML round trip too (what `vehicle show --toml` would print).
    let again = toml::to_string_pretty(&file).unwrap();
    assert_eq!(
        VehicleFile::parse(&again, Format::Toml, Path::new("x.toml")).unwrap(),
        file
    );
}

#[test]
fn unknown_presets_list_the_known_ones() {
    let e = roughtraj_vehicle::preset("rocky8").unwrap_err().to_string();
    assert!(e.contains("rocky7, osr, curiosity, husky"), "{e}");
}

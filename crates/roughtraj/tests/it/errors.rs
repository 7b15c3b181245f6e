//! The error convention: a message says what failed in its own layer, its cause is its
//! `source()`, and `roughtraj::error_report` walks the chain, so no sentence appears twice.

use std::error::Error;
use std::path::Path;

use roughtraj::Scenario;

/// The chain of `e`, outermost first.
fn chain(e: &(dyn Error + 'static)) -> Vec<String> {
    let mut layers = Vec::new();
    let mut next = Some(e);
    while let Some(layer) = next {
        layers.push(layer.to_string());
        next = layer.source();
    }
    layers
}

/// Every layer's message leaves its cause out, and the report is the layers joined once each.
fn assert_said_once(e: &(dyn Error + 'static)) {
    let layers = chain(e);
    for pair in layers.windows(2) {
        assert!(
            !pair[0].contains(&pair[1]),
            "`{}` repeats its source `{}`",
            pair[0],
            pair[1]
        );
    }
    let report = roughtraj::error_report(e);
    assert_eq!(report, layers.join(": "));
    for layer in &layers {
        assert_eq!(report.matches(layer.as_str()).count(), 1, "{report}");
    }
}

#[test]
fn a_plan_off_the_map_reports_each_cause_once() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/grid.toml");
    let mut scenario = Scenario::from_path(&path).unwrap();
    // 10 m ahead of a start 1.5 m into an 8 m map: every motion to it leaves the map.
    scenario.goal.x = 10.0;
    let mut planner = scenario.planner(path.parent().unwrap()).unwrap();
    let err = planner.plan_scenario(&scenario).unwrap_err();
    let layers = chain(&err);
    assert!(layers.len() >= 3, "a chain of causes: {layers:?}");
    assert!(
        layers.iter().any(|l| l.contains("left the terrain")),
        "{layers:?}"
    );
    assert!(
        layers.iter().any(|l| l.contains("outside")),
        "the terrain's own error is in the chain: {layers:?}"
    );
    assert_said_once(&err);
}

#[test]
fn a_missing_grid_reports_the_spec_the_file_and_the_os_error_once() {
    let toml = r#"
        [terrain]
        kind = "grid"
        path = "no-such-grid.asc"
        interpolation = "bilinear"
        [start]
        v = 1.0
        [goal]
        x = 3.0
        y = 1.0
        v = 1.0
    "#;
    let scenario = Scenario::from_toml_str(toml, Path::new("missing.toml")).unwrap();
    let err = scenario.planner(Path::new(".")).unwrap_err();
    let layers = chain(&err);
    assert!(layers.len() >= 3, "{layers:?}");
    assert!(
        layers.iter().any(|l| l.contains("no-such-grid.asc")),
        "{layers:?}"
    );
    assert_said_once(&err);
}

#[test]
fn an_unreadable_scenario_file_names_it_then_the_os_error() {
    let err = Scenario::from_path(Path::new("no/such/scenario.toml")).unwrap_err();
    let layers = chain(&err);
    assert_eq!(layers[0], "cannot read scenario file no/such/scenario.toml");
    assert_eq!(layers.len(), 2, "{layers:?}");
    assert_said_once(&err);
}

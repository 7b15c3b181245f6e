//! Bad input: a clear message naming the file and the field or line, the right exit code, and
//! never a panic.

use std::path::PathBuf;

use crate::common::{outcome, run, tmpdir, workspace};

const CRATER: &str = "
[terrain]
kind = \"crater\"
cx = 1.0
cy = 0.5
radius = 4.5
depth = 1.5
rim_height = 0.4
rim_width = 1.0

[start]
v = 1.0

[goal]
x = 3.0
y = 5.0
yaw = 1.0
v = 1.0
";

fn write(dir: &std::path::Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn plan(path: &std::path::Path) -> (i32, String) {
    let (code, _, stderr) = outcome(&run(&["plan", path.to_str().unwrap()]));
    (code, stderr)
}

#[test]
fn unknown_field_names_the_file_and_the_field() {
    let dir = tmpdir("unknown-field");
    let p = write(
        &dir,
        "s.toml",
        &CRATER.replace("rim_width = 1.0", "rim_width = 1.0\nrim_wdth = 2.0"),
    );
    let (code, stderr) = plan(&p);
    assert_eq!(code, 1);
    assert!(
        stderr.contains("s.toml") && stderr.contains("rim_wdth"),
        "{stderr}"
    );
}

#[test]
fn missing_field_names_the_field() {
    let dir = tmpdir("missing-field");
    let p = write(&dir, "s.toml", &CRATER.replace("x = 3.0\n", ""));
    let (code, stderr) = plan(&p);
    assert_eq!(code, 1);
    assert!(
        stderr.contains("s.toml") && stderr.contains("`x`"),
        "{stderr}"
    );
}

#[test]
fn nan_goal_names_the_field() {
    let dir = tmpdir("nan-goal");
    let p = write(&dir, "s.toml", &CRATER.replace("y = 5.0", "y = nan"));
    let (code, stderr) = plan(&p);
    assert_eq!(code, 1);
    assert!(
        stderr.contains("s.toml") && stderr.contains("goal.y"),
        "{stderr}"
    );
}

#[test]
fn negative_time_step_names_the_setting() {
    let dir = tmpdir("negative-dt");
    let p = write(
        &dir,
        "s.json",
        r#"{
        "terrain": {"kind": "plane"},
        "vehicle": {"simulation": {"max_dt_s": -0.05}},
        "start": {"v": 1.0},
        "goal": {"x": 3.0, "y": 1.0, "v": 1.0}
    }"#,
    );
    let (code, stderr) = plan(&p);
    assert_eq!(code, 1);
    assert!(
        stderr.contains("s.json") && stderr.contains("max_dt_s"),
        "{stderr}"
    );
}

#[test]
fn negative_actuator_lag_names_the_file() {
    let dir = tmpdir("negative-tau");
    let text = format!("{CRATER}\n[vehicle]\nactuation = {{ drive_tau_s = -0.1 }}\n");
    let p = write(&dir, "s.toml", &text);
    let (code, stderr) = plan(&p);
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("s.toml") && stderr.contains("actuation"),
        "{stderr}"
    );
}

#[test]
fn malformed_grid_names_the_grid_file_and_line() {
    let dir = tmpdir("bad-grid");
    write(
        &dir,
        "map.asc",
        "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n0 0 0\n0 oops 0\n",
    );
    let p = write(
        &dir,
        "s.toml",
        &format!(
            "[terrain]\nkind = \"grid\"\npath = \"map.asc\"\ninterpolation = \"bilinear\"\n{}",
            &CRATER[CRATER.find("[start]").unwrap()..]
        ),
    );
    let (code, stderr) = plan(&p);
    assert_eq!(code, 1);
    assert!(
        stderr.contains("map.asc") && stderr.contains("line 7") && stderr.contains("oops"),
        "{stderr}"
    );
}

#[test]
fn goal_off_the_map_is_refused_before_planning() {
    let grid = workspace().join("examples/grid.toml");
    let dir = tmpdir("goal-off-map");
    let text = std::fs::read_to_string(&grid)
        .unwrap()
        .replace(
            "path = \"hills.asc\"",
            &format!("path = {:?}", workspace().join("examples/hills.asc")),
        )
        .replace("x = 3.5", "x = 30.0");
    let p = write(&dir, "s.toml", &text);
    let (code, stderr) = plan(&p);
    assert_eq!(code, 1);
    assert!(
        stderr.contains("s.toml") && stderr.contains("`goal` is off the map"),
        "{stderr}"
    );
}

#[test]
fn non_converging_plan_exits_3_with_the_best_error_and_still_writes_it() {
    let dir = tmpdir("no-converge");
    let p = write(
        &dir,
        "s.toml",
        &format!("{CRATER}\n[solver]\nmax_iterations = 1\n"),
    );
    let out = dir.join("best.csv");
    let (code, stdout, stderr) = outcome(&run(&[
        "plan",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert_eq!(code, 3, "{stderr}");
    assert!(
        stderr.contains("did not converge") && stderr.contains("best terminal error"),
        "{stderr}"
    );
    assert!(stdout.contains("converged     NO"), "{stdout}");
    assert!(out.exists());
}

#[test]
fn usage_errors_exit_2() {
    let (code, _, stderr) = outcome(&run(&["plan", "x.toml", "--frobnicate"]));
    assert_eq!(code, 2, "{stderr}");
    let (code, _, _) = outcome(&run(&["settle", "--poses", "p.csv"]));
    assert_eq!(code, 2);
}

#[test]
fn missing_scenario_file_names_it() {
    let (code, _, stderr) = outcome(&run(&["plan", "no/such/scenario.toml"]));
    assert_eq!(code, 1);
    assert!(stderr.contains("no/such/scenario.toml"), "{stderr}");
}

#[test]
fn every_subcommand_has_help_with_an_example_and_the_exit_codes() {
    for sub in ["plan", "settle", "demo"] {
        let (code, stdout, _) = outcome(&run(&[sub, "--help"]));
        assert_eq!(code, 0);
        assert!(
            stdout.contains("Example") && stdout.contains("Exit codes"),
            "{sub}: {stdout}"
        );
    }
    let (code, stdout, _) = outcome(&run(&["--help"]));
    assert_eq!(code, 0);
    assert!(stdout.contains("3  the plan did not converge"), "{stdout}");
    let (code, stdout, _) = outcome(&run(&["--version"]));
    assert_eq!(code, 0);
    assert!(stdout.starts_with("roughtraj ") && stdout.contains(env!("CARGO_PKG_VERSION")));
}

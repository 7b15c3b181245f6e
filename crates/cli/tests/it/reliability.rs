//! Hostile and careless input (issue 16): never crash, never lie, never lose a file. Each test
//! is named after the defect it pins.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{Table, WHEELS, contacts_on_terrain, outcome, run, tmpdir, workspace};

/// A quick scenario: a gentle slope, goal 3 m ahead and 1 m left.
const SLOPE: &str = "
[terrain]
kind = \"plane\"
slope_x = 0.05
slope_y = 0.02

[start]
v = 1.0

[goal]
x = 3.0
y = 1.0
yaw = 0.5
v = 1.0
";

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_roughtraj"));
    c.current_dir(workspace());
    c
}

/// Files in `dir` whose name starts with the partial-output prefix.
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.starts_with(".roughtraj-partial-"))
        .collect()
}

// ---- 1. Crashes ---------------------------------------------------------------------------

#[test]
fn plan_into_a_full_stdout_is_an_error_not_a_panic() {
    let dir = tmpdir("rel-dev-full");
    let p = write(&dir, "s.toml", SLOPE);
    for json in [false, true] {
        let mut c = bin();
        c.arg("plan").arg(&p);
        if json {
            c.arg("--json");
        }
        let out = c
            .stdout(std::fs::File::create("/dev/full").unwrap())
            .output()
            .unwrap();
        let (code, _, stderr) = outcome(&out);
        assert_eq!(code, 1, "{stderr}");
        assert!(stderr.contains("cannot write <stdout>"), "{stderr}");
    }
}

#[test]
fn plan_json_into_a_closed_pipe_is_an_error_not_a_panic() {
    let dir = tmpdir("rel-pipe");
    let p = write(&dir, "s.toml", SLOPE);
    // While other tests spawn processes in parallel, a sibling's fork can briefly hold a copy
    // of the pipe's read end, so a fast plan may still write successfully (exit 0). Never a
    // panic; and within a few attempts the closed pipe must be seen as exit code 1.
    for _ in 0..8 {
        let mut child = bin()
            .args(["plan", s(&p), "--json"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Close the reading end before the solve finishes (as `| true` does).
        drop(child.stdout.take());
        let mut stderr = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut stderr)
            .unwrap();
        let status = child.wait().unwrap();
        assert!(!stderr.contains("panicked"), "{stderr}");
        match status.code() {
            Some(1) => {
                assert!(stderr.contains("cannot write"), "{stderr}");
                return;
            }
            Some(0) => continue,
            other => panic!("exit {other:?}: {stderr}"),
        }
    }
    panic!("the closed pipe was never reported as an error in 8 attempts");
}

#[test]
fn absurd_iteration_limits_are_refused_naming_the_field() {
    let dir = tmpdir("rel-iterations");
    for (key, value) in [
        ("max_iterations", "1000000000"),
        ("max_iterations", "18446744073709551615"),
        ("max_flat_iterations", "1000000000"),
        ("max_flat_iterations", "0"),
    ] {
        let p = write(
            &dir,
            "s.toml",
            &format!("{SLOPE}\n[solver]\n{key} = {value}\n"),
        );
        let started = Instant::now();
        let (code, _, stderr) = outcome(&run(&["plan", s(&p)]));
        assert_eq!(code, 1, "{key} = {value}: {stderr}");
        assert!(
            stderr.contains(&format!("`solver.{key}`")) && stderr.contains("10000"),
            "{key} = {value}: {stderr}"
        );
        assert!(started.elapsed() < Duration::from_secs(20));
    }
}

// ---- 2. Files -----------------------------------------------------------------------------

#[test]
fn out_equal_to_the_input_is_refused_and_the_input_kept() {
    let dir = tmpdir("rel-out-is-input");
    let text = r#"{"terrain": {"kind": "plane"}, "start": {"v": 1.0}, "goal": {"x": 3.0, "y": 1.0, "v": 1.0}}"#;
    let p = write(&dir, "s.json", text);
    let (code, _, stderr) = outcome(&run(&["plan", s(&p), "--out", s(&p)]));
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("refusing to write"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&p).unwrap(), text);
    // The same file under another name (a hard link) is recognised too.
    let link = dir.join("link.json");
    std::fs::hard_link(&p, &link).unwrap();
    let (code, _, stderr) = outcome(&run(&["plan", s(&p), "--out", s(&link)]));
    assert_eq!(code, 1, "{stderr}");
    assert_eq!(std::fs::read_to_string(&p).unwrap(), text);
    // settle: --out equal to the poses file.
    let terrain = write(&dir, "t.toml", "kind = \"plane\"\n");
    let poses_text = "x,y,yaw\n0,0,0\n";
    let poses = write(&dir, "p.csv", poses_text);
    let (code, _, stderr) = outcome(&run(&[
        "settle",
        "--terrain",
        s(&terrain),
        "--poses",
        s(&poses),
        "--out",
        s(&poses),
    ]));
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("refusing to write"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&poses).unwrap(), poses_text);
}

#[test]
fn a_failing_plot_after_a_good_solve_leaves_the_existing_out_untouched() {
    let dir = tmpdir("rel-plot-fails");
    let p = write(&dir, "s.toml", SLOPE);
    let out = write(&dir, "traj.csv", "previous contents\n");
    let plot = dir.join("no-such-dir").join("plot.svg");
    let (code, _, stderr) = outcome(&run(&["plan", s(&p), "--out", s(&out), "--plot", s(&plot)]));
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("plot.svg"), "{stderr}");
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        "previous contents\n"
    );
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
    // With a good plot path both are written, and no partial file is left behind.
    let plot = dir.join("plot.svg");
    let (code, _, stderr) = outcome(&run(&["plan", s(&p), "--out", s(&out), "--plot", s(&plot)]));
    assert_eq!(code, 0, "{stderr}");
    assert!(std::fs::read_to_string(&out).unwrap().starts_with("t,x,y"));
    assert!(leftovers(&dir).is_empty(), "{:?}", leftovers(&dir));
}

// ---- 3. Silently wrong --------------------------------------------------------------------

fn json_report(path: &Path) -> serde_json::Value {
    let (code, stdout, stderr) = outcome(&run(&["plan", s(path), "--json"]));
    assert_eq!(code, 0, "{stderr}");
    serde_json::from_str(&stdout).unwrap()
}

#[test]
fn goal_yaw_is_an_angle_so_a_full_turn_more_plans_the_same() {
    let dir = tmpdir("rel-yaw-wrap");
    let tau = std::f64::consts::TAU;
    let base = json_report(&write(&dir, "a.toml", SLOPE));
    // One or two turns more wrap back to 0.5 exactly: the same plan bit for bit.
    for yaw in [0.5 + tau, 0.5 - 2.0 * tau] {
        let p = write(
            &dir,
            "b.toml",
            &SLOPE.replace("yaw = 0.5", &format!("yaw = {yaw}")),
        );
        let r = json_report(&p);
        assert_eq!(r["converged"], true);
        assert_eq!(r["parameters"], base["parameters"], "goal yaw {yaw}");
        assert_eq!(r["arc_length_m"], base["arc_length_m"], "goal yaw {yaw}");
    }
    // Fifteen turns: 0.5 + 15·2π is not representable exactly, so the wrapped yaw is 0.5 up to
    // ~1e-14 rad, and the plan agrees to that order.
    let p = write(
        &dir,
        "c.toml",
        &SLOPE.replace("yaw = 0.5", &format!("yaw = {}", 0.5 + 15.0 * tau)),
    );
    let r = json_report(&p);
    assert_eq!(r["converged"], true);
    for (k, v) in base["parameters"].as_object().unwrap() {
        let (a, b) = (v.as_f64().unwrap(), r["parameters"][k].as_f64().unwrap());
        assert!((a - b).abs() <= 1e-9 * (1.0 + a.abs()), "{k}: {a} vs {b}");
    }
}

#[test]
fn a_large_goal_yaw_does_not_drive_a_spiral() {
    let dir = tmpdir("rel-yaw-spiral");
    let p = write(&dir, "s.toml", &SLOPE.replace("yaw = 0.5", "yaw = 100.0"));
    let r = json_report(&p);
    assert_eq!(r["converged"], true);
    // The goal is √10 m away: the arc is a gentle curve, not tens of metres of circles.
    let arc = r["arc_length_m"].as_f64().unwrap();
    assert!(arc < 6.0, "arc {arc} m");
    let wrapped = 100.0 - 16.0 * std::f64::consts::TAU;
    assert!((r["goal"]["yaw"].as_f64().unwrap() - wrapped).abs() < 1e-9);
}

#[test]
fn a_non_converged_best_iterate_is_written_settled_on_the_terrain() {
    let dir = tmpdir("rel-best-iterate");
    // One flat iteration cannot reach a goal behind the start: the flat stage fails.
    let text = "
[terrain]
kind = \"wave\"
amplitude = 0.1
kx = 0.5
ky = 0.3

[start]
v = 1.0

[goal]
x = -2.0
y = 4.0
yaw = 2.5
v = 1.0

[solver]
max_flat_iterations = 1
max_iterations = 1
";
    let p = write(&dir, "s.toml", text);
    let out = dir.join("best.csv");
    let (code, _, stderr) = outcome(&run(&["plan", s(&p), "--out", s(&out)]));
    assert_eq!(code, 3, "{stderr}");
    let table = Table::read(&out);
    let terrain = roughtraj::Scenario::from_path(&p)
        .unwrap()
        .terrain
        .build(&dir)
        .unwrap();
    for r in 0..table.rows.len() {
        for c in ["z", "roll", "pitch", "rocker_left", "bogie_right"] {
            let v = table.num(r, c);
            assert!(v.is_finite(), "row {r} {c} = {v}");
        }
    }
    // Not the flat model: z follows the wave, and every wheel touches it.
    let zs: Vec<f64> = (0..table.rows.len()).map(|r| table.num(r, "z")).collect();
    assert!(zs.iter().any(|z| z.abs() > 1e-3));
    assert!(WHEELS.len() == 6);
    contacts_on_terrain(&table, terrain.as_ref());
}

#[test]
fn a_plane_a_quadrillion_metres_up_is_refused_not_solved_with_a_wrong_roll() {
    let dir = tmpdir("rel-high-plane");
    let p = write(
        &dir,
        "s.toml",
        &SLOPE.replace("slope_x = 0.05", "height = 1e15\nslope_x = 0.05"),
    );
    let (code, _, stderr) = outcome(&run(&["plan", s(&p)]));
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("height") && stderr.contains("1e15") && stderr.contains("precision"),
        "{stderr}"
    );
}

#[test]
fn esri_grid_with_swapped_ncols_and_nrows_is_rejected() {
    let dir = tmpdir("rel-esri-swapped");
    let mut rows = String::new();
    for r in 0..8 {
        let row: Vec<String> = (0..4)
            .map(|c| format!("{}", 0.01 * (r + c) as f64))
            .collect();
        rows.push_str(&row.join(" "));
        rows.push('\n');
    }
    let grid = write(
        &dir,
        "g.asc",
        &format!("ncols 8\nnrows 4\nxllcorner 0\nyllcorner 0\ncellsize 1\n{rows}"),
    );
    let poses = write(&dir, "p.csv", "x,y,yaw\n1,1,0\n");
    let (code, _, stderr) = outcome(&run(&[
        "settle",
        "--terrain",
        s(&grid),
        "--poses",
        s(&poses),
    ]));
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("swapped"), "{stderr}");
}

#[test]
fn a_poses_csv_with_two_x_columns_is_rejected() {
    let dir = tmpdir("rel-dup-columns");
    let terrain = write(&dir, "t.toml", "kind = \"plane\"\n");
    let poses = write(&dir, "p.csv", "x,y,yaw,x\n0,0,0,5\n");
    let (code, _, stderr) = outcome(&run(&[
        "settle",
        "--terrain",
        s(&terrain),
        "--poses",
        s(&poses),
    ]));
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("two `x` columns"), "{stderr}");
}

#[test]
fn settle_writes_yaw_wrapped_to_minus_pi_pi() {
    let dir = tmpdir("rel-settle-yaw");
    let terrain = write(&dir, "t.toml", "kind = \"plane\"\nslope_y = 0.1\n");
    let poses = write(&dir, "p.csv", "x,y,yaw\n0,0,7.0\n0,0,-4.0\n0,0,3.5\n");
    let out = dir.join("o.csv");
    let (code, _, stderr) = outcome(&run(&[
        "settle",
        "--terrain",
        s(&terrain),
        "--poses",
        s(&poses),
        "--out",
        s(&out),
    ]));
    assert_eq!(code, 0, "{stderr}");
    let t = Table::read(&out);
    let tau = std::f64::consts::TAU;
    for (r, raw) in [7.0, -4.0, 3.5].into_iter().enumerate() {
        let yaw = t.num(r, "yaw");
        assert!(yaw > -std::f64::consts::PI && yaw <= std::f64::consts::PI);
        let turns = (raw - yaw) / tau;
        assert!((turns - turns.round()).abs() < 1e-12, "{raw} -> {yaw}");
    }
}

#[test]
fn slip_above_one_and_absurd_slope_gain_are_refused_like_constant_slip() {
    let dir = tmpdir("rel-slip");
    for (slip, field) in [
        (
            "kind = \"table\"\nslope_rad = [0.0, 0.3]\nslip = [0.1, 2.0]",
            "vehicle.actuation.slip.slip[1]",
        ),
        (
            "kind = \"slope\"\nk = 1e9\nn = 1.0\nc = 0.0",
            "vehicle.actuation.slip.k",
        ),
        (
            "kind = \"slope\"\nk = 0.1\nn = 1.0\nc = 1.5",
            "vehicle.actuation.slip.c",
        ),
    ] {
        let p = write(
            &dir,
            "s.toml",
            &format!("{SLOPE}\n[vehicle.actuation.slip]\n{slip}\n"),
        );
        let (code, _, stderr) = outcome(&run(&["plan", s(&p)]));
        assert_eq!(code, 1, "{slip}: {stderr}");
        assert!(stderr.contains(&format!("`{field}`")), "{slip}: {stderr}");
    }
}

// ---- 4. Memory and time -------------------------------------------------------------------

#[test]
fn a_scenario_or_grid_that_is_a_symlink_to_dev_zero_fails_fast() {
    if !Path::new("/dev/zero").exists() {
        return;
    }
    let dir = tmpdir("rel-dev-zero");
    let scenario = dir.join("s.toml");
    std::os::unix::fs::symlink("/dev/zero", &scenario).unwrap();
    let started = Instant::now();
    let (code, _, stderr) = outcome(&run(&["plan", s(&scenario), "--max-input-mb", "8"]));
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("limit of 8 MiB"), "{stderr}");
    let grid = dir.join("g.asc");
    std::os::unix::fs::symlink("/dev/zero", &grid).unwrap();
    let poses = write(&dir, "p.csv", "x,y,yaw\n0,0,0\n");
    let (code, _, stderr) = outcome(&run(&[
        "settle",
        "--terrain",
        s(&grid),
        "--poses",
        s(&poses),
        "--max-input-mb",
        "8",
    ]));
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("--max-input-mb"), "{stderr}");
    assert!(started.elapsed() < Duration::from_secs(30));
}

#[test]
fn the_input_limit_can_be_raised() {
    let dir = tmpdir("rel-raise-limit");
    let terrain = write(&dir, "t.toml", "kind = \"plane\"\n");
    // A 1.2 MiB poses file: over a 1 MiB limit, under the default.
    let mut text = String::from("x,y,yaw,comment\n");
    while text.len() < 1_200_000 {
        text.push_str("0,0,0,padding padding padding padding padding padding padding\n");
    }
    let poses = write(&dir, "p.csv", &text);
    let out = dir.join("o.csv");
    let args = |limit: &'static str| {
        vec![
            "settle".to_string(),
            "--terrain".into(),
            s(&terrain).into(),
            "--poses".into(),
            s(&poses).into(),
            "--out".into(),
            s(&out).into(),
            "--max-input-mb".into(),
            limit.into(),
        ]
    };
    let a = args("1");
    let (code, _, stderr) = outcome(&run(&a.iter().map(String::as_str).collect::<Vec<_>>()));
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("limit of 1 MiB"), "{stderr}");
    assert!(!out.exists());
    let a = args("2");
    let (code, _, stderr) = outcome(&run(&a.iter().map(String::as_str).collect::<Vec<_>>()));
    assert_eq!(code, 0, "{stderr}");
}

#[test]
fn a_grid_above_the_cell_limit_is_refused_before_decoding() {
    let dir = tmpdir("rel-cells");
    let poses = write(&dir, "p.csv", "x,y,yaw\n5,5,0\n");
    let (code, _, stderr) = outcome(&run(&[
        "settle",
        "--terrain",
        "examples/hills.asc",
        "--poses",
        s(&poses),
        "--max-grid-cells",
        "100",
    ]));
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("--max-grid-cells"), "{stderr}");
}

#[test]
fn a_sum_of_a_hundred_thousand_terms_loads_in_reasonable_time() {
    let dir = tmpdir("rel-big-sum");
    let mut text = String::from("kind = \"sum\"\n");
    for k in 0..100_000 {
        text.push_str(&format!(
            "[[terms]]\nkind = \"bump\"\namplitude = 0.001\ncx = {}\ncy = 0.0\nsigma = 1.0\n",
            k % 100
        ));
    }
    let terrain = write(&dir, "t.toml", &text);
    let poses = write(&dir, "p.csv", "x,y,yaw\n0,0,0\n");
    let started = Instant::now();
    let (code, _, stderr) = outcome(&run(&["terrain", "info", s(&terrain)]));
    let _ = poses;
    assert_eq!(code, 0, "{stderr}");
    assert!(
        started.elapsed() < Duration::from_secs(15),
        "{:?}",
        started.elapsed()
    );
}

// ---- 5. Messages --------------------------------------------------------------------------

#[test]
fn huge_numbers_are_printed_short() {
    let dir = tmpdir("rel-short-numbers");
    let p = write(&dir, "s.toml", &SLOPE.replace("x = 3.0", "x = 1e308"));
    let (code, _, stderr) = outcome(&run(&["plan", s(&p)]));
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("`goal.x`") && stderr.contains("1e308"),
        "{stderr}"
    );
    assert!(stderr.len() < 400, "{stderr}");
}

#[test]
fn a_long_delay_names_the_delay_not_min_dt() {
    let dir = tmpdir("rel-delay");
    let p = write(
        &dir,
        "s.toml",
        &format!("{SLOPE}\n[vehicle.actuation]\ndelay_s = 1e6\n"),
    );
    let (code, _, stderr) = outcome(&run(&["plan", s(&p)]));
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("`vehicle.actuation.delay_s`"), "{stderr}");
}

#[test]
fn a_bad_value_inside_terrain_is_located_at_its_line() {
    let dir = tmpdir("rel-terrain-line");
    let text = "[terrain]\nkind = \"crater\"\ncx = 0.0\ncy = 0.0\nradius = -4.0\ndepth = 1.0\nrim_height = 0.3\nrim_width = 1.0\n\n[start]\nv = 1.0\n\n[goal]\nx = 3.0\ny = 1.0\nv = 1.0\n";
    let p = write(&dir, "s.toml", text);
    let (code, _, stderr) = outcome(&run(&["plan", s(&p)]));
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("line 5") && stderr.contains("radius"),
        "{stderr}"
    );
}

#[test]
fn a_scenario_given_as_settle_terrain_gets_a_hint() {
    let dir = tmpdir("rel-settle-hint");
    let poses = write(&dir, "p.csv", "x,y,yaw\n0,0,0\n");
    let (code, _, stderr) = outcome(&run(&[
        "settle",
        "--terrain",
        "examples/crater.toml",
        "--poses",
        s(&poses),
    ]));
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("looks like a scenario"), "{stderr}");
}

#[test]
fn a_deeply_nested_toml_does_not_echo_megabytes() {
    let dir = tmpdir("rel-deep-toml");
    let mut text = String::from("[terrain]\nkind = \"plane\"\nx = ");
    for _ in 0..40 {
        text.push_str("{ a = ");
    }
    text.push_str(&"9".repeat(3_000_000));
    let p = write(&dir, "s.toml", &text);
    let (code, _, stderr) = outcome(&run(&["plan", s(&p)]));
    assert_eq!(code, 1);
    assert!(stderr.len() < 2_000, "{} bytes of stderr", stderr.len());
}

// ---- 6. terrain info / sample -------------------------------------------------------------

#[test]
fn terrain_info_reports_size_cell_bounds_and_heights() {
    let dir = tmpdir("rel-terrain-info");
    let grid = write(
        &dir,
        "g.asc",
        "ncols 3\nnrows 2\nxllcorner 10\nyllcorner 20\ncellsize 0.5\nNODATA_value -9999\n1 2 3\n4 -9999 6\n",
    );
    let (code, stdout, stderr) = outcome(&run(&["terrain", "info", s(&grid)]));
    assert_eq!(code, 0, "{stderr}");
    for needle in [
        "3 columns × 2 rows = 6 nodes",
        "0.5 m (x) × 0.5 m (y)",
        "x ∈ [10.25, 11.25] m, y ∈ [20.25, 20.75] m",
        "1 of 6 nodes",
        "1 .. 6 m",
    ] {
        assert!(stdout.contains(needle), "{needle}: {stdout}");
    }
}

#[test]
fn terrain_sample_gives_heights_and_gradients_north_up() {
    let dir = tmpdir("rel-terrain-sample");
    // z = 2x + 3y on a 4×4 grid: the first data row is the north (largest y).
    let mut rows = String::new();
    for r in (0..4).rev() {
        let row: Vec<String> = (0..4).map(|c| format!("{}", 2 * c + 3 * r)).collect();
        rows.push_str(&row.join(" "));
        rows.push('\n');
    }
    let grid = write(
        &dir,
        "g.asc",
        &format!("ncols 4\nnrows 4\nxllcenter 0\nyllcenter 0\ncellsize 1\n{rows}"),
    );
    let points = write(&dir, "pts.csv", "x,y\n1.5,1.25\n0.5,2.5\n9,9\n");
    let out = dir.join("o.csv");
    let (code, _, stderr) = outcome(&run(&[
        "terrain",
        "sample",
        s(&grid),
        "--points",
        s(&points),
        "--interpolation",
        "bilinear",
        "--out",
        s(&out),
    ]));
    assert_eq!(code, 0, "{stderr}");
    let t = Table::read(&out);
    for (r, (x, y)) in [(1.5, 1.25), (0.5, 2.5)].into_iter().enumerate() {
        assert!((t.num(r, "z") - (2.0 * x + 3.0 * y)).abs() < 1e-12);
        assert!((t.num(r, "dz_dx") - 2.0).abs() < 1e-12);
        assert!((t.num(r, "dz_dy") - 3.0).abs() < 1e-12);
    }
    assert!(t.rows[2][t.col("error")].contains("outside"));
}

// ---- 7. Real DEM files: GDAL GeoTIFFs, PNG heightmaps, windows ------------------------------

fn gdal_fixture(name: &str) -> PathBuf {
    workspace()
        .join("crates/terrain/tests/fixtures/gdal")
        .join(name)
}

#[test]
fn a_south_up_gdal_geotiff_samples_as_gdal_reads_it() {
    // From expected.txt (gdallocationinfo): pixel (5, 6) of f32_south_up.tif, centred at
    // (500011, 4100013), holds 102.285713195801; pixel (0, 0) at (500001, 4100001) holds 100.
    let dir = tmpdir("rel-gdal-south-up");
    let points = write(&dir, "p.csv", "x,y\n500011,4100013\n500001,4100001\n");
    let (code, stdout, stderr) = outcome(&run(&[
        "terrain",
        "sample",
        s(&gdal_fixture("f32_south_up.tif")),
        "--points",
        s(&points),
        "--interpolation",
        "bilinear",
    ]));
    assert_eq!(code, 0, "{stderr}");
    let z: Vec<f64> = stdout
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    assert_eq!(z.len(), 2, "{stdout}");
    assert!((z[0] - 102.285713195801).abs() < 1e-9, "{stdout}");
    assert_eq!(z[1], 100.0, "{stdout}");
}

#[test]
fn a_rotated_geotiff_is_refused_with_a_hint() {
    let (code, _, stderr) = outcome(&run(&["terrain", "info", s(&gdal_fixture("rotated.tif"))]));
    assert_eq!(code, 1, "{stderr}");
    assert!(
        stderr.contains("rotated") && stderr.contains("gdalwarp"),
        "{stderr}"
    );
}

#[test]
fn a_png_heightmap_with_its_sidecar_is_a_terrain_and_the_sidecar_an_input() {
    let dir = tmpdir("rel-png");
    let png = dir.join("site.png");
    // A 12 × 9 16-bit PNG written by gdal_translate (the fuzz corpus).
    std::fs::copy(workspace().join("fuzz/corpus/png_heightmap/u16.png"), &png).unwrap();
    let sidecar = write(
        &dir,
        "site.png.toml",
        "cell_size = 0.5\norigin_x = 10.0\norigin_y = 20.0\nscale = 0.01\noffset = -5.0\n",
    );
    let (code, stdout, stderr) = outcome(&run(&["terrain", "info", s(&png)]));
    assert_eq!(code, 0, "{stderr}");
    for needle in [
        "12 columns × 9 rows = 108 nodes",
        "x ∈ [10, 15.5] m, y ∈ [20, 24] m",
    ] {
        assert!(stdout.contains(needle), "{needle}: {stdout}");
    }
    // The sidecar is an input: `--out` may not overwrite it.
    let points = write(&dir, "p.csv", "x,y\n11,21\n");
    let before = std::fs::read(&sidecar).unwrap();
    let (code, _, stderr) = outcome(&run(&[
        "terrain",
        "sample",
        s(&png),
        "--points",
        s(&points),
        "--out",
        s(&sidecar),
    ]));
    assert_eq!(code, 1, "{stderr}");
    assert_eq!(std::fs::read(&sidecar).unwrap(), before);
    // Without its sidecar the message says what is needed.
    std::fs::remove_file(&sidecar).unwrap();
    let (code, _, stderr) = outcome(&run(&["terrain", "info", s(&png)]));
    assert_eq!(code, 1);
    assert!(
        stderr.contains("site.png.toml") && stderr.contains("cell_size"),
        "{stderr}"
    );
}

#[test]
fn a_terrain_spec_window_loads_part_of_a_grid_under_a_small_cell_limit() {
    let dir = tmpdir("rel-window");
    std::fs::copy(gdal_fixture("f32_tiled_lzw.tif"), dir.join("dem.tif")).unwrap();
    let whole = write(
        &dir,
        "whole.toml",
        "kind = \"grid\"\npath = \"dem.tif\"\ninterpolation = \"bilinear\"\n",
    );
    let part = write(
        &dir,
        "part.toml",
        "kind = \"grid\"\npath = \"dem.tif\"\ninterpolation = \"bilinear\"\nwindow = { x_min = 500020.0, x_max = 500026.0, y_min = 4100010.0, y_max = 4100012.0 }\n",
    );
    let limit = ["--max-grid-cells", "100"];
    let (code, _, stderr) = outcome(&run(&[&["terrain", "info", s(&whole)][..], &limit].concat()));
    assert_eq!(code, 1, "{stderr}");
    assert!(stderr.contains("--max-grid-cells"), "{stderr}");
    let (code, stdout, stderr) =
        outcome(&run(&[&["terrain", "info", s(&part)][..], &limit].concat()));
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("x ∈ [500015, 500031] m"), "{stdout}");
}

//! `roughtraj plan` on the example scenarios.

use crate::common::{check_trajectory, outcome, run, tmpdir, workspace};

fn plan_example(name: &str, out_ext: &str, plot_ext: &str) -> (std::path::PathBuf, String) {
    let dir = tmpdir(&format!("plan-{name}-{out_ext}"));
    let out = dir.join(format!("traj.{out_ext}"));
    let plot = dir.join(format!("plot.{plot_ext}"));
    let scenario = workspace().join("examples").join(format!("{name}.toml"));
    let (code, stdout, stderr) = outcome(&run(&[
        "plan",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]));
    assert_eq!(code, 0, "stderr: {stderr}");
    assert!(stdout.contains("converged     yes"), "{stdout}");
    let bytes = std::fs::read(&plot).unwrap();
    match plot_ext {
        "png" => assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n"),
        _ => assert!(String::from_utf8_lossy(&bytes).starts_with("<svg")),
    }
    (out, stdout)
}

#[test]
fn crater_example_ends_at_the_goal_with_every_wheel_on_the_crater() {
    let (csv, stdout) = plan_example("crater", "csv", "svg");
    check_trajectory(&csv, &workspace().join("examples/crater.toml"));
    // The summary names the 2D miss in metres and percent of arc length.
    assert!(stdout.contains("misses the goal by"), "{stdout}");
}

#[test]
fn rolling_hills_example_ends_at_the_goal_with_every_wheel_on_the_hills() {
    let (csv, _) = plan_example("rolling-hills", "csv", "png");
    check_trajectory(&csv, &workspace().join("examples/rolling-hills.toml"));
}

#[test]
fn grid_example_ends_at_the_goal_with_every_wheel_on_the_map() {
    let (csv, _) = plan_example("grid", "csv", "svg");
    check_trajectory(&csv, &workspace().join("examples/grid.toml"));
}

#[test]
fn json_trajectory_holds_samples_report_and_parameters() {
    let (json, _) = plan_example("rolling-hills", "json", "svg");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    assert_eq!(doc["report"]["converged"], true);
    let params = doc["report"]["parameters"].as_object().unwrap();
    for name in ["a", "b", "c", "t_f"] {
        assert!(params[name].is_f64(), "parameter {name} missing");
    }
    let samples = doc["samples"].as_array().unwrap();
    let last = samples.last().unwrap();
    // t_f of the parameters is the time of the last sample.
    assert!((last["t"].as_f64().unwrap() - params["t_f"].as_f64().unwrap()).abs() < 1e-9);
    assert!(last["rr_z"].is_f64() && last["bogie_right"].is_f64());
    // The existing columns, then 5 hazard columns and a gap per wheel.
    assert_eq!(
        doc["columns"].as_array().unwrap().len(),
        11 + 4 + 18 + 5 + 6
    );
    assert!(last["stability_margin"].is_f64() && last["rr_gap"].is_f64());
    assert_eq!(last["hazard_flags"], 0.0);
    assert!(
        doc["report"]["hazards"]["violations"]
            .as_array()
            .unwrap()
            .is_empty()
    );
}

#[test]
fn hazard_columns_agree_with_the_trajectory_and_the_report() {
    let dir = tmpdir("plan-crater-hazards");
    let csv = dir.join("traj.csv");
    let scenario = workspace().join("examples/crater.toml");
    let (code, stdout, stderr) = outcome(&run(&[
        "plan",
        scenario.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap(),
    ]));
    assert_eq!(code, 0, "{stderr}");
    let table = crate::common::Table::read(&csv);
    let (_, terrain) = crate::common::scenario_terrain(&workspace().join("examples/crater.toml"));
    // Gaps: each wheel's contact point above the terrain, from the file's own numbers.
    let mut largest_pitch: f64 = 0.0;
    for r in 0..table.rows.len() {
        for w in crate::common::WHEELS {
            let (x, y, z) = (
                table.num(r, &format!("{w}_x")),
                table.num(r, &format!("{w}_y")),
                table.num(r, &format!("{w}_z")),
            );
            let gap = z - terrain.height(x, y).unwrap();
            assert!((table.num(r, &format!("{w}_gap")) - gap).abs() < 1e-12);
        }
        assert_eq!(table.num(r, "lifted_wheels"), 0.0);
        assert_eq!(table.num(r, "hazard_flags"), 0.0);
        // Rocky 7's chassis underside is 0.175 m above flat ground; the crater's curvature
        // under it (up on the floor, down near the lip) changes that by a few centimetres.
        let clearance = table.num(r, "clearance");
        assert!(clearance > 0.12 && clearance < 0.23, "row {r}: {clearance}");
        let margin = table.num(r, "stability_margin");
        assert!(margin > 0.3 && margin < 1.2, "row {r}: {margin}");
        largest_pitch = largest_pitch.max(table.num(r, "pitch").abs());
    }
    // The summary's hazards line quotes the largest |pitch| of the file.
    assert!(
        stdout.contains(&format!("|pitch| <= {largest_pitch:.3} rad")),
        "{stdout}"
    );
    assert!(!stdout.contains("VIOLATION"), "{stdout}");
}

#[test]
fn json_report_of_the_crater_shows_the_papers_2d_miss() {
    let scenario = workspace().join("examples/crater.toml");
    let (code, stdout, stderr) = outcome(&run(&["plan", scenario.to_str().unwrap(), "--json"]));
    assert_eq!(code, 0, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["converged"], true);
    // The paper: 6.2% of the arc length (45.3 cm); the 3D solve converges in a few iterations.
    let miss = &report["flat_miss"];
    let pct = miss["percent_of_arc"].as_f64().unwrap();
    assert!((4.0..9.0).contains(&pct), "2D miss {pct}%");
    let ratio =
        100.0 * miss["distance_m"].as_f64().unwrap() / miss["arc_length_m"].as_f64().unwrap();
    assert!((ratio - pct).abs() < 1e-9);
    assert!(report["solve"]["iterations"].as_u64().unwrap() <= 5);
    let e = &report["terminal_error"];
    assert!(e["x"]["error"].as_f64().unwrap().abs() <= 1e-3);
    assert!(e["y"]["error"].as_f64().unwrap().abs() <= 1e-3);
}

#[test]
fn reverse_example_backs_up_to_the_goal_with_every_wheel_on_the_ground() {
    let (csv, _) = plan_example("reverse", "csv", "svg");
    check_trajectory(&csv, &workspace().join("examples/reverse.toml"));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let v = header.iter().position(|h| *h == "v").unwrap();
    for line in lines {
        let speed: f64 = line.split(',').nth(v).unwrap().parse().unwrap();
        assert!(speed < 0.0, "every sample backs up: {line}");
    }
}

/// A vehicle file's `[limits]` turn into flagged violations, and `[solver] reject_hazards`
/// makes the plan a failure (exit 3, outputs written, the message naming the measure): the
/// whole path from a user's vehicle file, not a limit set in code.
#[test]
fn a_vehicle_files_limits_reject_a_plan_that_violates_them() {
    let dir = tmpdir("plan-vehicle-limits");
    let rover = std::fs::read_to_string(workspace().join("examples/my-rover.toml")).unwrap();
    let tight = rover.replace("max_pitch_rad = 0.5", "max_pitch_rad = 0.1");
    assert_ne!(
        rover, tight,
        "examples/my-rover.toml sets max_pitch_rad = 0.5"
    );
    std::fs::write(dir.join("tight-rover.toml"), tight).unwrap();
    let scenario = std::fs::read_to_string(workspace().join("examples/my-rover-crater.toml"))
        .unwrap()
        .replace("file = \"my-rover.toml\"", "file = \"tight-rover.toml\"");
    for (name, reject) in [("flagged", false), ("rejected", true)] {
        let text = if reject {
            format!("{scenario}\n[solver]\nreject_hazards = true\n")
        } else {
            scenario.clone()
        };
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let out = dir.join(format!("{name}.csv"));
        let (code, stdout, stderr) = outcome(&run(&[
            "plan",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]));
        assert!(stdout.contains("VIOLATION"), "{name}: {stdout}");
        assert!(stdout.contains("pitch"), "{name}: {stdout}");
        if reject {
            assert_eq!(code, 3, "stdout: {stdout}\nstderr: {stderr}");
            assert!(stderr.contains("pitch"), "{stderr}");
        } else {
            assert_eq!(code, 0, "stderr: {stderr}");
        }
        assert!(out.exists(), "{name}: the trajectory is written either way");
    }
}

/// `plan --lut`: a goal that the closed-form guess cannot reach (behind and beside the rover,
/// turned the other way) plans when the flat stage starts from a lookup table's seed.
#[test]
fn a_lookup_table_seeds_a_plan_the_closed_form_guess_cannot_start() {
    let dir = tmpdir("plan-lut");
    let table = dir.join("table.json");
    let spec = workspace().join("examples/lattice-rocky7-lut.toml");
    let (code, _, stderr) = outcome(&run(&[
        "lattice",
        spec.to_str().unwrap(),
        "--format",
        "lut",
        "--out",
        table.to_str().unwrap(),
    ]));
    assert_eq!(code, 0, "{stderr}");
    let scenario = dir.join("behind.toml");
    std::fs::write(
        &scenario,
        "[terrain]\nkind = \"plane\"\n[vehicle]\npreset = \"rocky7\"\n\
         [start]\nx = 0.0\ny = 0.0\nyaw = 0.0\nv = 1.0\n\
         [goal]\nx = -1.0\ny = 1.5\nyaw = -2.0\nv = 1.0\n",
    )
    .unwrap();
    let out = dir.join("traj.csv");
    let plan = |lut: Option<&std::path::Path>| {
        let mut args = vec![
            "plan",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        if let Some(l) = lut {
            args.extend(["--lut", l.to_str().unwrap()]);
        }
        outcome(&run(&args))
    };
    let (cold, stdout, _) = plan(None);
    assert_eq!(cold, 3, "the closed-form guess fails here: {stdout}");
    let (seeded, stdout, stderr) = plan(Some(&table));
    assert_eq!(seeded, 0, "{stdout}\n{stderr}");
    assert!(stdout.contains("converged     yes"), "{stdout}");
    check_trajectory(&out, &scenario);
    // A table that is not a table is a clear error naming the file.
    let (code, _, stderr) = plan(Some(&scenario));
    assert_ne!(code, 0);
    assert!(stderr.contains("behind.toml"), "{stderr}");
}

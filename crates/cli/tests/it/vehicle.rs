//! `roughtraj vehicle list|show|check`, `settle --vehicle NAME|FILE`, `plan` with a vehicle file.

use crate::common::{Table, outcome, run, tmpdir, workspace};

#[test]
fn vehicle_list_names_every_preset() {
    let (code, stdout, stderr) = outcome(&run(&["vehicle", "list"]));
    assert_eq!(code, 0, "{stderr}");
    for name in ["rocky7", "osr", "curiosity", "husky"] {
        assert!(
            stdout.lines().any(|l| l.starts_with(name)),
            "{name}: {stdout}"
        );
    }
}

#[test]
fn vehicle_show_prints_the_derived_geometry_and_draws_it() {
    let dir = tmpdir("vehicle-show");
    let svg = dir.join("osr.svg");
    let (code, stdout, stderr) = outcome(&run(&[
        "vehicle",
        "show",
        "osr",
        "--plot",
        svg.to_str().unwrap(),
    ]));
    assert_eq!(code, 0, "{stderr}");
    // O1's front-left wheel position, the front bogie, the limits.
    assert!(stdout.contains("bogie at the front"), "{stdout}");
    let lf = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("lf "))
        .unwrap();
    assert!(lf.contains("0.27400") && lf.contains("0.17700"), "{lf}");
    assert!(stdout.contains("max pitch 0.5236 rad"), "{stdout}");
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.contains("side"), "svg");
    // A file works the same way; a bad plot extension is refused before anything is done.
    let file = workspace().join("examples/my-rover.toml");
    let (code, stdout, _) = outcome(&run(&["vehicle", "show", file.to_str().unwrap()]));
    assert_eq!(code, 0);
    assert!(stdout.contains("ackermann"), "{stdout}");
    let (code, _, stderr) = outcome(&run(&["vehicle", "show", "osr", "--plot", "x.pdf"]));
    assert_eq!(code, 1, "{stderr}");
    let (code, _, stderr) = outcome(&run(&["vehicle", "show", "rocky8"]));
    assert_eq!(code, 1);
    assert!(stderr.contains("rocky7, osr, curiosity, husky"), "{stderr}");
}

#[test]
fn vehicle_check_lists_every_problem_with_its_line() {
    let dir = tmpdir("vehicle-check");
    let good = workspace().join("examples/my-rover.toml");
    let (code, stdout, _) = outcome(&run(&["vehicle", "check", good.to_str().unwrap()]));
    assert_eq!(code, 0);
    assert!(stdout.contains("ok"), "{stdout}");
    let text = std::fs::read_to_string(&good).unwrap();
    let bad = text
        .replace("com_m = [0.3, 0.0, 0.1]", "com_m = [1.3, 0.0, 0.1]")
        .replace("max_angle_rad = 0.6", "max_angle_rad = nan");
    let path = dir.join("bad.toml");
    std::fs::write(&path, &bad).unwrap();
    let (code, stdout, stderr) = outcome(&run(&["vehicle", "check", path.to_str().unwrap()]));
    assert_eq!(code, 1, "{stderr}");
    let line = |needle: &str| bad.lines().position(|l| l.contains(needle)).unwrap() + 1;
    assert!(
        stdout.contains(&format!("bad.toml:{}: `body.com_m`", line("com_m = [1.3"))),
        "{stdout}"
    );
    assert!(
        stdout.contains(&format!(
            "bad.toml:{}: `steering.max_angle_rad`",
            line("max_angle_rad = nan")
        )),
        "{stdout}"
    );
    assert!(stderr.contains("2 problem(s)"), "{stderr}");
}

#[test]
fn settle_takes_a_preset_name_or_a_vehicle_file() {
    let dir = tmpdir("vehicle-settle");
    let terrain = dir.join("flat.toml");
    std::fs::write(&terrain, "kind = \"plane\"\n").unwrap();
    let poses = dir.join("poses.csv");
    std::fs::write(&poses, "x,y,yaw\n0,0,0\n1,0.5,0.3\n").unwrap();
    let rover = workspace().join("examples/my-rover.toml");
    for (vehicle, height, wheels) in [
        ("husky", 0.13228, vec!["lf", "lr", "rf", "rr"]),
        (rover.to_str().unwrap(), 0.1, vec!["lf", "rf", "lr", "rr"]),
    ] {
        let out = dir.join("out.csv");
        let (code, _, stderr) = outcome(&run(&[
            "settle",
            "--terrain",
            terrain.to_str().unwrap(),
            "--poses",
            poses.to_str().unwrap(),
            "--vehicle",
            vehicle,
            "--out",
            out.to_str().unwrap(),
        ]));
        assert_eq!(code, 0, "{vehicle}: {stderr}");
        let table = Table::read(&out);
        for w in &wheels {
            assert!(
                table.header.contains(&format!("{w}_z")),
                "{:?}",
                table.header
            );
        }
        let z = table.header.iter().position(|h| h == "z").unwrap();
        for row in &table.rows {
            let v: f64 = row[z].parse().unwrap();
            assert!((v - height).abs() < 1e-9, "{vehicle}: z {v}");
        }
    }
    let (code, _, stderr) = outcome(&run(&[
        "settle",
        "--terrain",
        terrain.to_str().unwrap(),
        "--poses",
        poses.to_str().unwrap(),
        "--vehicle",
        "sojourner",
    ]));
    assert_eq!(code, 1);
    assert!(
        stderr.contains("preset") && stderr.contains("husky"),
        "{stderr}"
    );
}

#[test]
fn plan_runs_the_user_written_vehicle_example() {
    let scenario = workspace().join("examples/my-rover-crater.toml");
    let (code, stdout, stderr) = outcome(&run(&["plan", scenario.to_str().unwrap(), "--json"]));
    assert_eq!(code, 0, "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(report["converged"], true);
}

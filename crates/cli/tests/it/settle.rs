//! `roughtraj settle`: batch suspension solves.

use roughtraj::terrain::{GridTerrain, Interpolation, read_grid_file};

use crate::common::{JOINTS, Table, WHEELS, contacts_on_terrain, outcome, run, tmpdir, workspace};

#[test]
fn grid_poses_settle_on_the_map_and_an_off_map_pose_gets_its_error() {
    let dir = tmpdir("settle-grid");
    let poses = dir.join("poses.csv");
    // A short path (warm starts), a jump, and one pose off the 8.2 m x 7.2 m map.
    std::fs::write(
        &poses,
        "x,y,yaw\n2,2,0\n2.1,2.05,0.1\n2.2,2.1,0.2\n5,4,-2\n20,3,0\n4,3,1.5\n",
    )
    .unwrap();
    let asc = workspace().join("examples/hills.asc");
    let out = dir.join("out.csv");
    let (code, _, stderr) = outcome(&run(&[
        "settle",
        "--terrain",
        asc.to_str().unwrap(),
        "--poses",
        poses.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert_eq!(code, 4, "{stderr}");
    assert!(
        stderr.contains("poses.csv") && stderr.contains("1 of 6") && stderr.contains("line 6"),
        "{stderr}"
    );
    let table = Table::read(&out);
    let mut expected = vec!["x", "y", "yaw", "z", "roll", "pitch"];
    expected.extend(JOINTS);
    let contacts: Vec<String> = WHEELS
        .iter()
        .flat_map(|w| ["x", "y", "z"].map(|c| format!("{w}_{c}")))
        .collect();
    let mut expected: Vec<String> = expected.iter().map(|s| s.to_string()).collect();
    expected.extend(contacts);
    expected.extend(["iterations", "max_residual", "error"].map(String::from));
    assert_eq!(table.header, expected);
    assert_eq!(table.rows.len(), 6);
    let bad = &table.rows[4];
    assert!(bad[table.col("error")].contains("off the map"), "{bad:?}");
    assert!(bad[table.col("z")].is_empty());
    let good = Table {
        header: table.header.clone(),
        rows: table
            .rows
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != 4)
            .map(|(_, r)| r.clone())
            .collect(),
    };
    for r in 0..good.rows.len() {
        assert!(good.rows[r][good.col("error")].is_empty());
        assert!(good.num(r, "max_residual") <= 1e-5);
    }
    let terrain = GridTerrain::new(read_grid_file(&asc).unwrap(), Interpolation::Bicubic);
    contacts_on_terrain(&good, &terrain);
}

#[test]
fn terrain_spec_file_on_a_side_slope_gives_roll_not_pitch() {
    let dir = tmpdir("settle-slope");
    // z = 0.1·y: heading +x, the left side (+y) is higher: roll = +atan(0.1), pitch 0.
    std::fs::write(
        dir.join("slope.json"),
        r#"{"kind": "sum", "terms": [{"kind": "plane", "slope_y": 0.1}]}"#,
    )
    .unwrap();
    std::fs::write(dir.join("poses.csv"), "yaw,x,y,note\n0,0,0,a\n0,5,-3,b\n").unwrap();
    std::fs::write(dir.join("flat.toml"), "kind = \"plane\"\n").unwrap();
    let settle = |terrain: &str| {
        let out = dir.join(format!("{terrain}.csv"));
        let (code, _, stderr) = outcome(&run(&[
            "settle",
            "--terrain",
            dir.join(terrain).to_str().unwrap(),
            "--poses",
            dir.join("poses.csv").to_str().unwrap(),
            "--contact",
            "vertical",
            "--out",
            out.to_str().unwrap(),
        ]));
        assert_eq!(code, 0, "{stderr}");
        Table::read(&out)
    };
    let table = settle("slope.json");
    // Rocky 7's zero-joint geometry is itself pitched by a hair on flat ground: compare to that.
    let flat = settle("flat.toml");
    for r in 0..2 {
        assert!((table.num(r, "roll") - 0.1_f64.atan()).abs() < 1e-6);
        assert!(flat.num(r, "roll").abs() < 1e-9);
        assert!((table.num(r, "pitch") - flat.num(r, "pitch")).abs() < 1e-6);
        for w in WHEELS {
            let (y, z) = (
                table.num(r, &format!("{w}_y")),
                table.num(r, &format!("{w}_z")),
            );
            assert!((z - 0.1 * y).abs() < 1e-5);
        }
    }
}

#[test]
fn malformed_poses_name_the_line() {
    let dir = tmpdir("settle-bad-poses");
    std::fs::write(dir.join("t.toml"), "kind = \"plane\"\n").unwrap();
    std::fs::write(dir.join("poses.csv"), "x,y,yaw\n0,0,0\n1,abc,0\n").unwrap();
    let (code, _, stderr) = outcome(&run(&[
        "settle",
        "--terrain",
        dir.join("t.toml").to_str().unwrap(),
        "--poses",
        dir.join("poses.csv").to_str().unwrap(),
    ]));
    assert_eq!(code, 1);
    assert!(
        stderr.contains("poses.csv:3") && stderr.contains("abc"),
        "{stderr}"
    );
    std::fs::write(dir.join("poses.csv"), "x,y,heading\n0,0,0\n").unwrap();
    let (code, _, stderr) = outcome(&run(&[
        "settle",
        "--terrain",
        dir.join("t.toml").to_str().unwrap(),
        "--poses",
        dir.join("poses.csv").to_str().unwrap(),
    ]));
    assert_eq!(code, 1);
    assert!(stderr.contains("`yaw`"), "{stderr}");
}

#[test]
fn terrain_spec_with_unknown_field_names_the_file() {
    let dir = tmpdir("settle-bad-terrain");
    std::fs::write(dir.join("t.toml"), "kind = \"plane\"\nslope = 0.1\n").unwrap();
    std::fs::write(dir.join("poses.csv"), "x,y,yaw\n0,0,0\n").unwrap();
    let (code, _, stderr) = outcome(&run(&[
        "settle",
        "--terrain",
        dir.join("t.toml").to_str().unwrap(),
        "--poses",
        dir.join("poses.csv").to_str().unwrap(),
    ]));
    assert_eq!(code, 1);
    assert!(
        stderr.contains("t.toml") && stderr.contains("slope"),
        "{stderr}"
    );
}

#[test]
fn settle_meets_its_default_and_given_tolerances_and_rejects_a_bad_one() {
    let dir = tmpdir("settle-tolerance");
    let poses = dir.join("poses.csv");
    std::fs::write(&poses, "x,y,yaw\n2,2,0\n2.1,2.05,0.1\n4,3,1.5\n").unwrap();
    let asc = workspace().join("examples/hills.asc");
    for (tolerance, bound) in [(None, 1e-9), (Some("1e-11"), 1e-11)] {
        let out = dir.join("out.csv");
        let mut args = vec![
            "settle",
            "--terrain",
            asc.to_str().unwrap(),
            "--poses",
            poses.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        if let Some(t) = tolerance {
            args.extend(["--tolerance", t]);
        }
        let (code, _, stderr) = outcome(&run(&args));
        assert_eq!(code, 0, "{stderr}");
        let table = Table::read(&out);
        for r in 0..table.rows.len() {
            assert!(table.num(r, "max_residual") <= bound, "{tolerance:?}");
        }
    }
    let (code, _, stderr) = outcome(&run(&[
        "settle",
        "--terrain",
        asc.to_str().unwrap(),
        "--poses",
        poses.to_str().unwrap(),
        "--tolerance=0",
    ]));
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("positive finite length"), "{stderr}");
}

//! `roughtraj lattice`: formats from the extension, shards merged by the command, the plot,
//! and errors.

use crate::common::{outcome, run, tmpdir};

const SPEC: &str = r#"
[grid]
resolution_m = 0.25
[headings]
kind = "uniform"
count = 8
[ends]
kind = "band"
min_radius_m = 0.9
max_radius_m = 1.3
max_heading_change_rad = 0.8
[filters]
max_per_heading = 4
[motion]
start_speed_m_s = 0.5
"#;

#[test]
fn lattice_writes_nav2_sbpl_csv_and_a_plot() {
    let dir = tmpdir("lattice-formats");
    let spec = dir.join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let s = spec.to_str().unwrap();
    let nav2 = dir.join("l.json");
    let mprim = dir.join("l.mprim");
    let csv = dir.join("l.csv");
    let svg = dir.join("l.svg");
    let (code, stdout, stderr) = outcome(&run(&[
        "lattice",
        s,
        "--out",
        nav2.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
        "--threads",
        "2",
    ]));
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("32 primitives over 8 headings"), "{stdout}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&nav2).unwrap()).unwrap();
    assert_eq!(v["lattice_metadata"]["number_of_trajectories"], 32);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));
    let (code, _, stderr) = outcome(&run(&["lattice", s, "--out", mprim.to_str().unwrap()]));
    assert_eq!(code, 0, "{stderr}");
    assert!(
        std::fs::read_to_string(&mprim).unwrap().starts_with(
            "resolution_m: 0.250000\nnumberofangles: 8\ntotalnumberofprimitives: 32\n"
        )
    );
    let (code, _, stderr) = outcome(&run(&["lattice", s, "--out", csv.to_str().unwrap()]));
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 33);
}

#[test]
fn lattice_shards_merged_by_the_command_give_the_same_file() {
    let dir = tmpdir("lattice-shards");
    let spec = dir.join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let s = spec.to_str().unwrap();
    let whole = dir.join("whole.json");
    let merged = dir.join("merged.json");
    let env_date = [("SOURCE_DATE_EPOCH", "1700000000")];
    let go = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_roughtraj"))
            .args(args)
            .envs(env_date)
            .output()
            .unwrap();
        let (code, _, stderr) = outcome(&out);
        assert_eq!(code, 0, "{stderr}");
    };
    go(&[
        "lattice",
        s,
        "--out",
        whole.to_str().unwrap(),
        "--threads",
        "1",
    ]);
    let parts: Vec<_> = (0..2).map(|i| dir.join(format!("part{i}.json"))).collect();
    for (i, p) in parts.iter().enumerate() {
        go(&[
            "lattice",
            s,
            "--shard",
            &format!("{i}/2"),
            "--out",
            p.to_str().unwrap(),
        ]);
    }
    go(&[
        "lattice",
        s,
        "--merge",
        parts[1].to_str().unwrap(),
        "--merge",
        parts[0].to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
        "--threads",
        "2",
    ]);
    let a = std::fs::read_to_string(&whole).unwrap();
    assert!(a.contains("\"date_generated\": \"2023-11-14\""));
    assert_eq!(a, std::fs::read_to_string(&merged).unwrap());
}

#[test]
fn lattice_errors_name_the_field_and_refuse_planner_formats_on_terrain() {
    let dir = tmpdir("lattice-errors");
    let spec = dir.join("bad.toml");
    std::fs::write(&spec, SPEC.replace("count = 8", "count = 9")).unwrap();
    let (code, _, stderr) = outcome(&run(&["lattice", spec.to_str().unwrap()]));
    assert_eq!(code, 1);
    assert!(stderr.contains("headings.count"), "{stderr}");
    let spec = dir.join("terrain.toml");
    std::fs::write(
        &spec,
        format!("{SPEC}\n[terrain]\nkind = \"plane\"\n[region]\ncells = [[0, 0]]\n"),
    )
    .unwrap();
    let out = dir.join("t.mprim");
    let (code, _, stderr) = outcome(&run(&[
        "lattice",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert_eq!(code, 1);
    assert!(stderr.contains("flat-ground formats"), "{stderr}");
    let (code, _, stderr) = outcome(&run(&["lattice", spec.to_str().unwrap(), "--shard", "2/2"]));
    assert_eq!(code, 1);
    assert!(stderr.contains("i/n"), "{stderr}");
}

#[test]
fn lattice_writes_a_lookup_table_that_loads_back() {
    let dir = tmpdir("lattice-lut");
    let spec = dir.join("spec.toml");
    let lut = "[lut]\nx_m = { min = 1.0, max = 5.0, count = 5 }\ny_m = { min = -2.0, max = 2.0, count = 5 }\nyaw_rad = { min = -1.0, max = 1.0, count = 3 }\n";
    std::fs::write(&spec, format!("{SPEC}{lut}")).unwrap();
    let s = spec.to_str().unwrap();
    let json = dir.join("t.json");
    let csv = dir.join("t.csv");
    let (code, stdout, stderr) = outcome(&run(&[
        "lattice",
        s,
        "--format",
        "lut",
        "--out",
        json.to_str().unwrap(),
    ]));
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("lut          75 nodes"), "{stdout}");
    let table =
        roughtraj_lattice::Lut::from_json_str(&std::fs::read_to_string(&json).unwrap(), &json)
            .unwrap();
    assert_eq!(table.cells.len(), 75);
    assert!(table.cells.iter().all(|c| c.converged()));
    let (code, _, stderr) = outcome(&run(&[
        "lattice",
        s,
        "--format",
        "lut",
        "--out",
        csv.to_str().unwrap(),
    ]));
    assert_eq!(code, 0, "{stderr}");
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), 76);
    // Without a [lut] section: a spec error naming the section.
    let plain = dir.join("plain.toml");
    std::fs::write(&plain, SPEC).unwrap();
    let (code, _, stderr) = outcome(&run(&[
        "lattice",
        plain.to_str().unwrap(),
        "--format",
        "lut",
        "--out",
        json.to_str().unwrap(),
    ]));
    assert_eq!(code, 1);
    assert!(stderr.contains("[lut]"), "{stderr}");
}

#[test]
fn lattice_resume_reuses_the_shards_of_an_earlier_run() {
    let dir = tmpdir("lattice-resume");
    let spec = dir.join("spec.toml");
    std::fs::write(&spec, SPEC).unwrap();
    let s = spec.to_str().unwrap();
    let shards = dir.join("run.d");
    let _ = std::fs::remove_dir_all(&shards);
    let (whole, resumed) = (dir.join("whole.csv"), dir.join("resumed.csv"));
    let (code, _, stderr) = outcome(&run(&["lattice", s, "--out", whole.to_str().unwrap()]));
    assert_eq!(code, 0, "{stderr}");
    let go = || {
        outcome(&run(&[
            "lattice",
            s,
            "--resume",
            shards.to_str().unwrap(),
            "--chunks",
            "3",
            "--out",
            resumed.to_str().unwrap(),
        ]))
    };
    let (code, stdout, stderr) = go();
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("0 of 3 shards reused, 3 solved"),
        "{stdout}"
    );
    std::fs::remove_file(shards.join("shard-0001-of-0003.json")).unwrap();
    let (code, stdout, stderr) = go();
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("2 of 3 shards reused, 1 solved"),
        "{stdout}"
    );
    assert_eq!(
        std::fs::read_to_string(&whole).unwrap(),
        std::fs::read_to_string(&resumed).unwrap()
    );
}

#[test]
fn lattice_reverse_writes_sbpl_and_refuses_nav2_before_solving() {
    let dir = tmpdir("lattice-reverse");
    let spec = dir.join("spec.toml");
    std::fs::write(
        &spec,
        SPEC.replace(
            "start_speed_m_s = 0.5\n",
            "start_speed_m_s = 0.5\nreverse = true\n",
        ),
    )
    .unwrap();
    let s = spec.to_str().unwrap();
    let mprim = dir.join("r.mprim");
    let (code, stdout, stderr) = outcome(&run(&["lattice", s, "--out", mprim.to_str().unwrap()]));
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("64 primitives over 8 headings"), "{stdout}");
    let text = std::fs::read_to_string(&mprim).unwrap();
    assert!(
        text.starts_with(
            "resolution_m: 0.250000\nnumberofangles: 8\ntotalnumberofprimitives: 64\n"
        )
    );
    assert_eq!(text.matches("additionalactioncostmult: 5\n").count(), 32);
    let json = dir.join("r.json");
    let (code, _, stderr) = outcome(&run(&["lattice", s, "--out", json.to_str().unwrap()]));
    assert_eq!(code, 1);
    assert!(stderr.contains("allow_reverse_expansion"), "{stderr}");
    assert!(!json.exists());
}

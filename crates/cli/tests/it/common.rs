//! Helpers: run the binary, read CSV tables, check trajectories against the terrain.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Arc;

use roughtraj::Scenario;
use roughtraj::terrain::Terrain;

/// Runs the built binary with `args`.
pub fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_roughtraj"))
        .args(args)
        .current_dir(workspace())
        .output()
        .expect("run the roughtraj binary")
}

/// Exit code, stdout and stderr of a run; checks that nothing panicked.
pub fn outcome(out: &Output) -> (i32, String, String) {
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(
        !stderr.contains("panicked"),
        "the binary panicked:\n{stderr}"
    );
    (out.status.code().unwrap_or(-1), stdout, stderr)
}

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap()
}

/// A fresh temporary directory for one test.
pub fn tmpdir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("roughtraj-cli-it-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A CSV table: header and rows of raw fields.
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    pub fn read(path: &Path) -> Table {
        let mut r = csv::Reader::from_path(path).unwrap();
        let header = r.headers().unwrap().iter().map(str::to_string).collect();
        let rows = r
            .records()
            .map(|rec| rec.unwrap().iter().map(str::to_string).collect())
            .collect();
        Table { header, rows }
    }

    pub fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }

    pub fn num(&self, row: usize, name: &str) -> f64 {
        self.rows[row][self.col(name)].parse().unwrap()
    }
}

/// The terrain of a scenario file, built from its spec (paths relative to the file).
pub fn scenario_terrain(path: &Path) -> (Scenario, Arc<dyn Terrain>) {
    let scenario = Scenario::from_path(path).unwrap();
    let terrain = scenario.terrain.build(path.parent().unwrap()).unwrap();
    (scenario, terrain)
}

pub const WHEELS: [&str; 6] = ["lf", "lm", "lr", "rf", "rm", "rr"];
pub const JOINTS: [&str; 4] = ["rocker_left", "rocker_right", "bogie_left", "bogie_right"];

/// Every wheel contact of every row lies on `terrain` within 1e-5 m; returns the worst gap.
pub fn contacts_on_terrain(table: &Table, terrain: &dyn Terrain) -> f64 {
    let mut worst: f64 = 0.0;
    for r in 0..table.rows.len() {
        for w in WHEELS {
            let (x, y, z) = (
                table.num(r, &format!("{w}_x")),
                table.num(r, &format!("{w}_y")),
                table.num(r, &format!("{w}_z")),
            );
            let gap = (z - terrain.height(x, y).unwrap()).abs();
            assert!(
                gap < 1e-5,
                "row {r} wheel {w}: contact {gap:e} m off the terrain"
            );
            worst = worst.max(gap);
        }
    }
    worst
}

/// Checks a trajectory CSV written for `scenario_path`: the header, the first row at the start,
/// the last row at the goal (the goal composed with the start here, independently), time
/// increasing, and every wheel contact on the terrain.
pub fn check_trajectory(csv: &Path, scenario_path: &Path) {
    let table = Table::read(csv);
    let mut expected: Vec<String> = "t,x,y,z,roll,pitch,yaw,v_cmd,omega_cmd,v,omega"
        .split(',')
        .map(str::to_string)
        .collect();
    expected.extend(JOINTS.iter().map(|j| j.to_string()));
    for w in WHEELS {
        for c in ["x", "y", "z"] {
            expected.push(format!("{w}_{c}"));
        }
    }
    // The hazard columns come after the existing ones.
    for c in [
        "stability_margin",
        "clearance",
        "joint_margin",
        "lifted_wheels",
        "hazard_flags",
    ] {
        expected.push(c.to_string());
    }
    expected.extend(WHEELS.iter().map(|w| format!("{w}_gap")));
    assert_eq!(table.header, expected);
    assert!(table.rows.len() > 10);
    let (scenario, terrain) = scenario_terrain(scenario_path);
    let (s, g) = (scenario.start, scenario.goal);
    assert_eq!(table.num(0, "t"), 0.0);
    assert!((table.num(0, "x") - s.x).abs() < 1e-12 && (table.num(0, "y") - s.y).abs() < 1e-12);
    let (sin, cos) = s.yaw.sin_cos();
    let (gx, gy) = (s.x + cos * g.x - sin * g.y, s.y + sin * g.x + cos * g.y);
    let last = table.rows.len() - 1;
    let (x, y, yaw) = (
        table.num(last, "x"),
        table.num(last, "y"),
        table.num(last, "yaw"),
    );
    assert!(
        (x - gx).abs() <= 1e-3 && (y - gy).abs() <= 1e-3,
        "end ({x}, {y}) vs goal ({gx}, {gy})"
    );
    let dyaw = (yaw - (s.yaw + g.yaw)).sin().asin();
    assert!(
        dyaw.abs() <= 0.01,
        "end yaw {yaw} vs goal {}",
        s.yaw + g.yaw
    );
    for r in 1..table.rows.len() {
        assert!(table.num(r, "t") > table.num(r - 1, "t"));
    }
    contacts_on_terrain(&table, terrain.as_ref());
}

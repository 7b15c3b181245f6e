//! `roughtraj demo`: writes its scenario, trajectories and figure; the scenario reproduces it.

use crate::common::{check_trajectory, outcome, run, tmpdir};

#[test]
fn demo_writes_its_files_and_its_scenario_reproduces_the_plan() {
    let dir = tmpdir("demo");
    let (code, stdout, stderr) = outcome(&run(&["demo", "--out-dir", dir.to_str().unwrap()]));
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("misses the goal by") && stdout.contains("converged     yes"));
    for f in roughtraj_cli::demo::DEMO_FILES {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let page = std::fs::metadata(dir.join("crater.html")).unwrap().len();
    assert!(
        page <= 2_000_000,
        "the crater demo page is {page} bytes (budget 2 MB)"
    );
    assert_eq!(
        &std::fs::read(dir.join("crater.png")).unwrap()[..4],
        b"\x89PNG"
    );
    check_trajectory(&dir.join("trajectory-3d.csv"), &dir.join("crater.toml"));
    // The 2D solution driven on the crater ends away from the goal (the paper's point).
    let (code, _, _) = outcome(&run(&["plan", dir.join("crater.toml").to_str().unwrap()]));
    assert_eq!(code, 0);
    let t = crate::common::Table::read(&dir.join("trajectory-2d.csv"));
    let last = t.rows.len() - 1;
    let miss = (t.num(last, "x") - 3.0).hypot(t.num(last, "y") - 5.0);
    assert!(miss > 0.2, "2D miss {miss} m");
}

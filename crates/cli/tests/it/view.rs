//! `plan --view`, `view PLAN.json` and the demo's page: written, self-contained, small.

use crate::common::{outcome, run, tmpdir, workspace};

#[test]
fn plan_view_and_view_of_a_plan_json_write_self_contained_pages() {
    let dir = tmpdir("view");
    let scenario = workspace().join("examples/grid.toml");
    let (json, page) = (dir.join("plan.json"), dir.join("plan.html"));
    let (code, _, stderr) = outcome(&run(&[
        "plan",
        scenario.to_str().unwrap(),
        "--out",
        json.to_str().unwrap(),
        "--view",
        page.to_str().unwrap(),
    ]));
    assert_eq!(code, 0, "{stderr}");
    let viewed = dir.join("viewed.html");
    let (code, _, stderr) = outcome(&run(&[
        "view",
        json.to_str().unwrap(),
        "--out",
        viewed.to_str().unwrap(),
    ]));
    assert_eq!(code, 0, "{stderr}");
    for p in [&page, &viewed] {
        let html = std::fs::read_to_string(p).unwrap();
        assert!(html.starts_with("<!DOCTYPE html>"));
        assert!(
            !html.contains("https:") && !html.contains("src="),
            "{}",
            p.display()
        );
        assert!(
            html.len() < 2_000_000,
            "{}: {} bytes",
            p.display(),
            html.len()
        );
    }
    // Only `plan --view` knows the 2D solution; both draw the same 3D samples.
    let plan_page = std::fs::read_to_string(&page).unwrap();
    let viewed_page = std::fs::read_to_string(&viewed).unwrap();
    assert!(!plan_page.contains("\"flat_solution\":null"));
    assert!(viewed_page.contains("\"flat_solution\":null"));
    let samples = |html: &str| {
        let i = html.find("\"trajectory\":").unwrap();
        let j = html[i..].find("\"flat_solution\"").unwrap() + i;
        html[i..j].to_string()
    };
    assert_eq!(samples(&plan_page), samples(&viewed_page));
}

#[test]
fn view_refuses_what_is_not_a_plan_json_and_names_the_fix() {
    let dir = tmpdir("view-errors");
    let csv = dir.join("plan.csv");
    std::fs::write(&csv, "t,x\n0,0\n").unwrap();
    let out = dir.join("v.html");
    let (code, _, stderr) = outcome(&run(&[
        "view",
        csv.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert_eq!(code, 1);
    assert!(
        stderr.contains("roughtraj plan SCENARIO --out FILE.json"),
        "{stderr}"
    );
    let json = dir.join("other.json");
    std::fs::write(&json, "{\"primitives\": []}").unwrap();
    let (code, _, stderr) = outcome(&run(&[
        "view",
        json.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert_eq!(code, 1);
    assert!(stderr.contains("not a plan file"), "{stderr}");
    let (code, _, stderr) = outcome(&run(&[
        "plan",
        "x.toml",
        "--view",
        dir.join("v.png").to_str().unwrap(),
    ]));
    assert_eq!(code, 1);
    assert!(stderr.contains(".html"), "{stderr}");
}

/// The page's data (the JSON in `#roughtraj-data`).
fn page_data(html: &str) -> serde_json::Value {
    let open = "<script type=\"application/json\" id=\"roughtraj-data\">";
    let start = html.find(open).unwrap() + open.len();
    let end = html[start..].find("</script>").unwrap() + start;
    serde_json::from_str(&html[start..end]).unwrap()
}

/// A rigid rover whose pitch limit its plan violates: the page draws its wheels (no joints) and
/// carries the CSV's hazard flags sample by sample, from `plan --view` and from `view PLAN.json`.
#[test]
fn a_violating_rigid_rover_s_page_carries_its_hazard_flags() {
    let dir = tmpdir("view-hazards");
    let rover = std::fs::read_to_string(workspace().join("examples/my-rover.toml")).unwrap();
    std::fs::write(
        dir.join("tight-rover.toml"),
        rover.replace("max_pitch_rad = 0.5", "max_pitch_rad = 0.1"),
    )
    .unwrap();
    let scenario = std::fs::read_to_string(workspace().join("examples/my-rover-crater.toml"))
        .unwrap()
        .replace("file = \"my-rover.toml\"", "file = \"tight-rover.toml\"");
    let path = dir.join("tight.toml");
    std::fs::write(&path, scenario).unwrap();
    let (csv, json, page, viewed) = (
        dir.join("t.csv"),
        dir.join("t.json"),
        dir.join("t.html"),
        dir.join("v.html"),
    );
    for args in [
        vec![
            "--out",
            csv.to_str().unwrap(),
            "--view",
            page.to_str().unwrap(),
        ],
        vec!["--out", json.to_str().unwrap()],
    ] {
        let mut all = vec!["plan", path.to_str().unwrap()];
        all.extend(args);
        let (code, _, stderr) = outcome(&run(&all));
        assert_eq!(code, 0, "{stderr}");
    }
    let (code, _, stderr) = outcome(&run(&[
        "view",
        json.to_str().unwrap(),
        "--out",
        viewed.to_str().unwrap(),
    ]));
    assert_eq!(code, 0, "{stderr}");
    let table = crate::common::Table::read(&csv);
    let flags: Vec<f64> = (0..table.rows.len())
        .map(|i| table.num(i, "hazard_flags"))
        .collect();
    assert!(flags.contains(&2.0), "the pitch limit is violated");
    for p in [&page, &viewed] {
        let d = page_data(&std::fs::read_to_string(p).unwrap());
        assert_eq!(d["rover"]["kind"], "rigid", "{}", p.display());
        assert_eq!(d["rover"]["wheels"].as_array().map(Vec::len), Some(4));
        let got: Vec<f64> = d["hazards"]["hazard_flags"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        assert_eq!(got, flags, "{}", p.display());
        assert_eq!(d["hazards"]["limits"]["max_pitch_rad"], 0.1);
        // No joints: the joint margin is +∞ at every sample.
        assert!(
            d["hazards"]["joint_margin"]
                .as_array()
                .unwrap()
                .iter()
                .all(|v| v == "Infinity")
        );
    }
}

/// `view LATTICE.json` of a flat lattice (Nav2's file) draws each of its primitives from the
/// origin, with its start heading.
#[test]
fn view_of_a_lattice_carries_its_primitives_and_headings() {
    let dir = tmpdir("view-lattice");
    let (lattice, page) = (dir.join("flat.json"), dir.join("flat.html"));
    let spec = workspace().join("examples/lattice-rocky7-flat.toml");
    let (code, _, stderr) = outcome(&run(&[
        "lattice",
        spec.to_str().unwrap(),
        "--out",
        lattice.to_str().unwrap(),
    ]));
    assert_eq!(code, 0, "{stderr}");
    let (code, _, stderr) = outcome(&run(&[
        "view",
        lattice.to_str().unwrap(),
        "--out",
        page.to_str().unwrap(),
    ]));
    assert_eq!(code, 0, "{stderr}");
    let file: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&lattice).unwrap()).unwrap();
    let d = page_data(&std::fs::read_to_string(&page).unwrap());
    assert_eq!(d["kind"], "lattice");
    assert_eq!(
        d["lattice"]["heading_angles"],
        file["lattice_metadata"]["heading_angles"]
    );
    let want = file["primitives"].as_array().unwrap();
    let got = d["lattice"]["primitives"].as_array().unwrap();
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(want) {
        assert_eq!(g["start_heading"], w["start_angle_index"]);
        assert_eq!(g["feasible"], serde_json::Value::Null);
        // The start, then every pose on flat ground.
        let points = g["points"].as_array().unwrap();
        assert_eq!(points[0], serde_json::json!([0.0, 0.0, 0.0]));
        assert_eq!(points.len(), w["poses"].as_array().unwrap().len() + 1);
        let last = &points[points.len() - 1];
        let pose = &w["poses"][w["poses"].as_array().unwrap().len() - 1];
        assert_eq!((&last[0], &last[1]), (&pose[0], &pose[1]));
    }
}

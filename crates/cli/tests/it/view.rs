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

//! Integration tests of roughtraj-view: the page is self-contained and its data is the plan's.
#![allow(clippy::unwrap_used, clippy::panic)]

use base64::Engine as _;
use roughtraj_actuator::{Actuation, BodyVelocity};
use roughtraj_forward::{PolynomialControls, SimOptions, Simulator, StartState, Trajectory};
use roughtraj_suspension::{
    ContactModel, PlanarPose, RockerBogie, RockerBogieGeometry, SettleOptions, Settler,
};
use roughtraj_terrain::{Crater, Domain, Terrain};
use roughtraj_view::{Rover, RoverShape, Scene, ViewError, ViewOptions, render_html};
use serde_json::Value;

/// The paper's §6.1 crater, from `examples/crater.toml`.
fn crater() -> Crater {
    roughtraj_testkit::crater_example()
        .expect("the crater example")
        .terrain
}

/// Rocky 7 driving 2 s at 1 m/s, turning, from inside the crater.
fn drive(terrain: &dyn Terrain) -> Trajectory {
    let settler = Settler::new(
        RockerBogie::rocky7(),
        ContactModel::Disc,
        SettleOptions::default(),
    )
    .unwrap();
    let mut sim = Simulator::new(settler, Actuation::rocky7_ideal(), SimOptions::default())
        .expect("valid options");
    let start = StartState::new(PlanarPose::default(), BodyVelocity::new(1.0, 0.0));
    let controls =
        PolynomialControls::cubic_linear(1.0, 0.0, [0.3, 0.0, 0.0, 0.0], 2.0).expect("controls");
    sim.simulate_trajectory(terrain, &start, &controls, None)
        .expect("drives on the crater")
}

fn scene<'a>(terrain: &'a dyn Terrain, geometry: &'a Rover, t: &'a Trajectory) -> Scene<'a> {
    Scene {
        title: "crater <test> & co",
        terrain,
        rover: geometry,
        trajectory: t,
        flat_solution: Some(t),
        flat_on_terrain: None,
        start: PlanarPose::default(),
        goal: PlanarPose {
            x: 3.0,
            y: 5.0,
            yaw: 1.0,
        },
        hazards: None,
    }
}

/// The text between `open` and the next `</script>`.
fn script<'a>(html: &'a str, open: &str) -> &'a str {
    let start = html.find(open).expect("script element") + open.len();
    let end = html[start..].find("</script>").expect("closed") + start;
    &html[start..end]
}

fn page_data(html: &str) -> Value {
    serde_json::from_str(script(
        html,
        "<script type=\"application/json\" id=\"roughtraj-data\">",
    ))
    .expect("the data is JSON")
}

#[test]
fn the_page_is_self_contained_and_names_no_address() {
    let ground = crater();
    let geometry = Rover::rocky7();
    let t = drive(&ground);
    let html = render_html(&scene(&ground, &geometry, &t), &ViewOptions::default()).expect("page");
    // No external resource of any kind, and no address to fetch one from: the vendored modules
    // are base64 data: URLs, and the page's own text has no URL.
    for needle in [
        "http:", "https:", "//cdn", "src=", "href=", "@import", "url(", "fetch(",
    ] {
        assert!(!html.contains(needle), "the page contains `{needle}`");
    }
    assert_eq!(
        html.matches("<script").count(),
        3,
        "import map, data, module"
    );
    // The import map resolves every module the page imports to a data: URL of the vendored file.
    let map: Value = serde_json::from_str(script(&html, "<script type=\"importmap\">"))
        .expect("the import map is JSON");
    let imports = map["imports"].as_object().expect("imports");
    assert_eq!(imports.len(), 3);
    for (name, url) in imports {
        let url = url.as_str().expect("a string");
        let body = url
            .strip_prefix("data:text/javascript;base64,")
            .unwrap_or_else(|| panic!("{name} is not an inlined module"));
        let source = base64::engine::general_purpose::STANDARD
            .decode(body)
            .expect("base64");
        let source = String::from_utf8(source).expect("utf-8");
        for import in source
            .match_indices("from\"")
            .chain(source.match_indices("from '"))
        {
            let spec = &source[import.0 + 5..];
            assert!(
                !spec.starts_with("\"./") && !spec.starts_with("'./"),
                "{name} imports a relative path"
            );
        }
    }
    assert!(html.contains("<title>crater &lt;test&gt; &amp; co</title>"));
    assert!(html.contains("three.js authors") || html.contains("three.js Authors"));
    // The crater demo's page must stay under 2 MB; this 2 s drive is smaller still.
    assert!(html.len() < 2_000_000, "{} bytes", html.len());
}

#[test]
fn the_samples_are_the_trajectory_s_exact_values() {
    let ground = crater();
    let geometry = Rover::rocky7();
    let t = drive(&ground);
    let html = render_html(&scene(&ground, &geometry, &t), &ViewOptions::default()).expect("page");
    let d = page_data(&html);
    let tr = &d["trajectory"];
    assert_eq!(tr["t"].as_array().map(Vec::len), Some(t.samples.len()));
    for (i, s) in t.samples.iter().enumerate() {
        let c = s.configuration.as_ref().expect("settled");
        for (key, value) in [
            ("t", s.t),
            ("x", s.x),
            ("y", s.y),
            ("z", s.z),
            ("roll", s.roll),
            ("pitch", s.pitch),
            ("yaw", s.yaw),
        ] {
            assert_eq!(tr[key][i].as_f64(), Some(value), "{key}[{i}] round-trips");
        }
        for (k, j) in c.joints().iter().enumerate() {
            assert_eq!(tr["joints"][i][k].as_f64(), Some(*j));
        }
    }
    assert_eq!(
        tr["joint_names"],
        serde_json::json!(["rocker_left", "rocker_right", "bogie_left", "bogie_right"])
    );
    // The rover geometry is the model's.
    let g: RockerBogieGeometry =
        serde_json::from_value(d["rover"]["geometry"].clone()).expect("geometry");
    assert_eq!(g, RockerBogieGeometry::rocky7());
    assert_eq!(
        d["rover"]["wheel_order"],
        serde_json::json!(["f", "m", "r"])
    );
    // The draped 2D path lies on the terrain.
    for p in d["flat_solution"].as_array().expect("path") {
        let p: [f64; 3] = serde_json::from_value(p.clone()).expect("a point");
        assert_eq!(ground.height(p[0], p[1]).ok(), Some(p[2]));
    }
}

#[test]
fn the_terrain_heights_decode_to_the_terrain_within_half_a_quantum() {
    let ground = crater();
    let geometry = Rover::rocky7();
    let t = drive(&ground);
    let html = render_html(&scene(&ground, &geometry, &t), &ViewOptions::default()).expect("page");
    let d = page_data(&html)["terrain"].clone();
    let f = |k: &str| d[k].as_f64().expect("number");
    let (nx, ny) = (f("nx") as usize, f("ny") as usize);
    assert!(nx <= 257 && ny <= 257 && nx > 100, "{nx} × {ny}");
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(d["heights_u16le_base64"].as_str().expect("string"))
        .expect("base64");
    assert_eq!(bytes.len(), 2 * nx * ny);
    let (x0, y0, dx, dy, z0, step) = (f("x0"), f("y0"), f("dx"), f("dy"), f("z_min"), f("z_step"));
    // The region holds the paths, start and goal with the default 1.5 m margin.
    assert!(x0 <= -1.5 && y0 <= -1.5);
    assert!(y0 + (ny - 1) as f64 * dy >= 5.0 + 1.5 - 1e-9);
    let mut worst = 0.0_f64;
    for j in 0..ny {
        for i in 0..nx {
            let k = u16::from_le_bytes([bytes[2 * (j * nx + i)], bytes[2 * (j * nx + i) + 1]]);
            let z = z0 + f64::from(k) * step;
            let exact = ground
                .height(x0 + i as f64 * dx, y0 + j as f64 * dy)
                .expect("analytic");
            worst = worst.max((z - exact).abs());
        }
    }
    assert!(worst <= 0.5 * step + 1e-9, "worst {worst}, step {step}");
    // Contours: a round interval, about a dozen lines over the crater's ~1.9 m.
    assert_eq!(f("contour_interval_m"), 0.2);
}

#[test]
fn a_bounded_map_is_clipped_and_its_no_data_is_marked() {
    use roughtraj_terrain::{Grid, GridGeometry, GridTerrain, Interpolation};
    let ground = crater();
    let t = drive(&ground);
    // A 12 × 12 m map around the drive at 0.25 m, with one no-data cell.
    let (nx, ny, cell) = (49, 49, 0.25);
    let mut heights = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = (-4.0 + i as f64 * cell, -4.0 + j as f64 * cell);
            heights.push(ground.height(x, y).expect("analytic"));
        }
    }
    heights[20 * nx + 47] = f64::NAN;
    let geometry = GridGeometry {
        origin_x: -4.0,
        origin_y: -4.0,
        spacing_x: cell,
        spacing_y: cell,
        ncols: nx,
        nrows: ny,
    };
    let grid = Grid::new(geometry, heights);
    let Ok(grid) = grid else {
        panic!("grid: {grid:?}")
    };
    let map = GridTerrain::new(grid, Interpolation::Bilinear);
    let rover = Rover::rocky7();
    let mut s = scene(&map, &rover, &t);
    s.flat_solution = None;
    let options = ViewOptions {
        margin_m: 100.0,
        ..ViewOptions::default()
    };
    let html = render_html(&s, &options).expect("page");
    let d = page_data(&html)["terrain"].clone();
    let Domain::Rect {
        x_min,
        x_max,
        y_min,
        y_max,
    } = map.domain()
    else {
        panic!("a grid is bounded")
    };
    let f = |k: &str| d[k].as_f64().expect("number");
    assert_eq!((f("x0"), f("y0")), (x_min, y_min));
    assert!((f("x0") + (f("nx") - 1.0) * f("dx") - x_max).abs() < 1e-9);
    assert!((f("y0") + (f("ny") - 1.0) * f("dy") - y_max).abs() < 1e-9);
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(d["heights_u16le_base64"].as_str().expect("string"))
        .expect("base64");
    let no_data = bytes
        .chunks(2)
        .filter(|b| u16::from_le_bytes([b[0], b[1]]) == u16::MAX)
        .count();
    assert!(no_data > 0, "the no-data cell is marked");
}

#[test]
fn flat_mode_trajectories_and_empty_ones_are_refused_with_the_reason() {
    let ground = crater();
    let geometry = Rover::rocky7();
    let mut t = drive(&ground);
    t.samples[3].configuration = None;
    assert_eq!(
        render_html(&scene(&ground, &geometry, &t), &ViewOptions::default()),
        Err(ViewError::MissingConfiguration { index: 3 })
    );
    t.samples.clear();
    assert_eq!(
        render_html(&scene(&ground, &geometry, &t), &ViewOptions::default()),
        Err(ViewError::EmptyTrajectory)
    );
    let t = drive(&ground);
    let mut bad = geometry;
    if let RoverShape::RockerBogie { geometry, .. } = &mut bad.shape {
        geometry.wheel_radius_m = -1.0;
    }
    assert!(matches!(
        render_html(&scene(&ground, &bad, &t), &ViewOptions::default()),
        Err(ViewError::NonFinite { .. })
    ));
}

/// Hazards of `t`'s samples, made up so that each column is recognisable; sample 5 violates.
fn made_up_hazards(t: &Trajectory) -> roughtraj_view::PathHazards {
    let n = t.samples.len();
    roughtraj_view::PathHazards {
        stability_margin_rad: (0..n).map(|i| 0.5 - 0.001 * i as f64).collect(),
        clearance_m: (0..n)
            .map(|i| if i == 2 { f64::INFINITY } else { 0.1 })
            .collect(),
        joint_margin_rad: (0..n)
            .map(|i| if i == 3 { f64::NEG_INFINITY } else { 0.7 })
            .collect(),
        lifted_wheels: (0..n)
            .map(|i| if i == 4 { f64::NAN } else { 0.0 })
            .collect(),
        flags: (0..n).map(|i| if i == 5 { 2 } else { 0 }).collect(),
        wheel_gaps_m: (0..n).map(|_| vec![0.0; 6]).collect(),
        wheel_names: ["lf", "lm", "lr", "rf", "rm", "rr"]
            .map(String::from)
            .to_vec(),
        lift_tolerance_m: 1e-3,
        limits: roughtraj_suspension::hazard::HazardLimits {
            max_pitch_rad: Some(0.2),
            ..Default::default()
        },
    }
}

#[test]
fn hazards_reach_the_page_exactly_with_their_infinities_spelled_out() {
    let ground = crater();
    let rover = Rover::rocky7();
    let t = drive(&ground);
    let h = made_up_hazards(&t);
    let mut s = scene(&ground, &rover, &t);
    s.hazards = Some(&h);
    let d = page_data(&render_html(&s, &ViewOptions::default()).expect("page"));
    let hz = &d["hazards"];
    // JavaScript's Number() reads these strings back as ±Infinity and NaN.
    assert_eq!(hz["clearance"][2], "Infinity");
    assert_eq!(hz["joint_margin"][3], "-Infinity");
    assert_eq!(hz["lifted_wheels"][4], "NaN");
    assert_eq!(hz["stability_margin"][7].as_f64(), Some(0.5 - 0.007));
    assert_eq!(hz["hazard_flags"][5], 2);
    assert_eq!(hz["hazard_flags"][6], 0);
    assert_eq!(hz["limits"]["max_pitch_rad"], 0.2);
    assert_eq!(hz["wheel_names"][0], "lf");
    // Without hazards the page has none (one colour for the path).
    let d = page_data(&render_html(&scene(&ground, &rover, &t), &ViewOptions::default()).unwrap());
    assert!(d.get("hazards").is_none());
}

#[test]
fn hazards_of_the_wrong_length_are_refused() {
    let ground = crater();
    let rover = Rover::rocky7();
    let t = drive(&ground);
    let mut h = made_up_hazards(&t);
    h.flags.pop();
    let mut s = scene(&ground, &rover, &t);
    s.hazards = Some(&h);
    let e = render_html(&s, &ViewOptions::default()).unwrap_err();
    assert!(
        matches!(e, ViewError::HazardColumns { field: "flags", .. }),
        "{e}"
    );
    let mut h = made_up_hazards(&t);
    h.wheel_gaps_m[3].pop();
    s.hazards = Some(&h);
    assert!(matches!(
        render_html(&s, &ViewOptions::default()),
        Err(ViewError::HazardColumns { .. })
    ));
}

#[test]
fn a_rigid_chassis_and_a_front_bogie_are_described_to_the_page() {
    let ground = crater();
    let t = drive(&ground);
    let rigid = Rover {
        name: "cart".to_string(),
        shape: RoverShape::Rigid {
            wheels: vec![
                roughtraj_view::RigidWheel {
                    name: "front".to_string(),
                    centre_m: [0.5, 0.0, 0.0],
                    radius_m: 0.1,
                },
                roughtraj_view::RigidWheel {
                    name: "left".to_string(),
                    centre_m: [0.0, 0.2, 0.0],
                    radius_m: 0.12,
                },
            ],
        },
        wheel_width_m: Some(0.05),
        body_boxes: Vec::new(),
    };
    let d = page_data(&render_html(&scene(&ground, &rigid, &t), &ViewOptions::default()).unwrap());
    assert_eq!(d["rover"]["kind"], "rigid");
    assert_eq!(d["rover"]["wheels"][1]["name"], "left");
    assert_eq!(d["rover"]["wheels"][1]["radius_m"], 0.12);
    assert_eq!(d["rover"]["wheel_width_m"], 0.05);
    // A front bogie: the rocker's wheel is the rear one, the bogie's the front and middle.
    let mut osr = Rover::rocky7();
    if let RoverShape::RockerBogie { bogie_front, .. } = &mut osr.shape {
        *bogie_front = true;
    }
    let d = page_data(&render_html(&scene(&ground, &osr, &t), &ViewOptions::default()).unwrap());
    assert_eq!(
        d["rover"]["wheel_order"],
        serde_json::json!(["r", "f", "m"])
    );
    // Rocky 7's body box is the hazard model's.
    assert_eq!(
        d["rover"]["body_boxes"][0]["half_extents_m"],
        serde_json::json!([0.2, 0.15, 0.05])
    );
    // A bad wheel is refused.
    let mut bad = rigid.clone();
    if let RoverShape::Rigid { wheels } = &mut bad.shape {
        wheels[0].radius_m = 0.0;
    }
    assert!(matches!(
        render_html(&scene(&ground, &bad, &t), &ViewOptions::default()),
        Err(ViewError::NonFinite { .. })
    ));
}

#[test]
fn a_lattice_page_carries_every_primitive_and_its_headings() {
    use roughtraj_view::{LatticePath, LatticeScene, render_lattice_html};
    let ground = crater();
    let headings = [0.0, std::f64::consts::FRAC_PI_2];
    let prim = |id: usize, start: usize, feasible: bool| LatticePath {
        trajectory_id: id,
        start_heading: start,
        end_heading: 1 - start,
        feasible: Some(feasible),
        status: Some(if feasible { "feasible" } else { "over_limit" }.to_string()),
        points: vec![[0.0, 0.0, 0.1], [0.5, 0.1 * id as f64, 0.2]],
    };
    let primitives = [prim(0, 0, true), prim(1, 0, false), prim(2, 1, true)];
    let scene = LatticeScene {
        title: "lattice",
        terrain: &ground,
        terrain_aware: true,
        heading_angles: &headings,
        primitives: &primitives,
    };
    let html = render_lattice_html(&scene, &ViewOptions::default()).expect("page");
    let d = page_data(&html);
    assert_eq!(d["kind"], "lattice");
    assert_eq!(d["lattice"]["primitives"].as_array().map(Vec::len), Some(3));
    assert_eq!(d["lattice"]["primitives"][1]["feasible"], false);
    assert_eq!(d["lattice"]["primitives"][1]["status"], "over_limit");
    assert_eq!(
        d["lattice"]["heading_angles"][1],
        std::f64::consts::FRAC_PI_2
    );
    assert!(d.get("trajectory").is_none());
    // A heading index beyond the headings, and an empty lattice, are refused.
    let wrong = [LatticePath {
        start_heading: 2,
        ..prim(7, 0, true)
    }];
    let e = render_lattice_html(
        &LatticeScene {
            primitives: &wrong,
            ..scene
        },
        &ViewOptions::default(),
    )
    .unwrap_err();
    assert_eq!(
        e,
        ViewError::HeadingIndex {
            trajectory_id: 7,
            headings: 2
        }
    );
    assert_eq!(
        render_lattice_html(
            &LatticeScene {
                primitives: &[],
                ..scene
            },
            &ViewOptions::default()
        ),
        Err(ViewError::EmptyLattice)
    );
}

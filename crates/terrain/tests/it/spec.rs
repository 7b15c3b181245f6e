//! TerrainSpec: parsing (TOML, JSON), validation, building.

use std::path::Path;

use roughtraj_terrain::io::esri;
use roughtraj_terrain::{
    Bump, Crater, Grid, GridGeometry, Plane, Terrain, TerrainBuildError, TerrainError, TerrainSpec,
    Transformed, Wave,
};

const EXAMPLE: &str = include_str!("../../../../docs/terrain-spec-example.toml");

#[test]
fn example_file_parses_builds_and_matches_its_terms() {
    let spec: TerrainSpec = toml::from_str(EXAMPLE).unwrap();
    let TerrainSpec::Sum { terms } = &spec else {
        panic!("example is a sum: {spec:?}")
    };
    assert_eq!(terms.len(), 5);
    assert!(!spec.is_flat());
    let t = spec.build(Path::new("/nonexistent")).unwrap();
    let parts: Vec<Box<dyn Terrain>> = vec![
        Box::new(Plane::new(0.0, 0.02, -0.01).unwrap()),
        Box::new(Crater::new(0.0, 0.0, 4.0, 0.6, 0.3, 1.5).unwrap()),
        Box::new(Wave::new(0.05, 1.3, 0.9, 0.4, 0.0).unwrap()),
        Box::new(Bump::new(0.25, 6.0, 5.5, 0.6).unwrap()),
        Box::new(
            Transformed::new(
                Wave::new(0.1, 2.0, 0.0, 0.0, 0.0).unwrap(),
                8.0,
                0.0,
                30f64.to_radians(),
            )
            .unwrap(),
        ),
    ];
    for (x, y) in [(0.0, 0.0), (3.0, 5.0), (-2.5, 1.0), (6.0, 5.5), (9.0, -3.0)] {
        let s = t.sample(x, y).unwrap();
        let h: f64 = parts.iter().map(|p| p.height(x, y).unwrap()).sum();
        let gx: f64 = parts.iter().map(|p| p.sample(x, y).unwrap().dz_dx).sum();
        assert!((s.height - h).abs() < 1e-12 && (s.dz_dx - gx).abs() < 1e-12);
    }
    // Serialising and parsing again gives the same spec.
    let again: TerrainSpec = toml::from_str(&toml::to_string(&spec).unwrap()).unwrap();
    assert_eq!(again, spec);
}

#[test]
fn json_specs_use_the_documented_field_names_and_defaults() {
    let w: TerrainSpec =
        serde_json::from_str(r#"{"kind":"wave","amplitude":0.1,"kx":1,"ky":2}"#).unwrap();
    assert_eq!(
        w,
        TerrainSpec::Wave {
            amplitude: 0.1,
            kx: 1.0,
            ky: 2.0,
            phase_x: 0.0,
            phase_y: 0.0
        }
    );
    let p: TerrainSpec = serde_json::from_str(r#"{"kind":"plane"}"#).unwrap();
    assert_eq!(p, TerrainSpec::flat());
    assert!(p.is_flat());
    let t: TerrainSpec = serde_json::from_str(
        r#"{"kind":"transformed","rotation":1.0,"terrain":{"kind":"plane","height":2}}"#,
    )
    .unwrap();
    assert!(t.is_flat());
    assert_eq!(
        t.build(Path::new(".")).unwrap().height(5.0, -3.0).unwrap(),
        2.0
    );
}

#[test]
fn unknown_fields_and_kinds_are_rejected() {
    assert!(
        serde_json::from_str::<TerrainSpec>(
            r#"{"kind":"bump","amplitude":1,"cx":0,"cy":0,"sigma":1,"sgima":2}"#
        )
        .is_err()
    );
    assert!(serde_json::from_str::<TerrainSpec>(r#"{"kind":"volcano"}"#).is_err());
    assert!(
        serde_json::from_str::<TerrainSpec>(r#"{"kind":"bump","amplitude":1,"cx":0,"cy":0}"#)
            .is_err()
    );
    assert!(
        toml::from_str::<TerrainSpec>(
            "kind = \"grid\"\npath = \"a.asc\"\ninterpolation = \"nearest\"\n"
        )
        .is_err()
    );
}

#[test]
fn invalid_parameters_name_the_place_and_the_field() {
    let spec: TerrainSpec = serde_json::from_str(
        r#"{"kind":"sum","terms":[{"kind":"plane"},{"kind":"transformed","terrain":{"kind":"bump","amplitude":1,"cx":0,"cy":0,"sigma":0}}]}"#,
    )
    .unwrap();
    match spec.build(Path::new(".")) {
        Err(TerrainBuildError::InvalidParameter { at, source }) => {
            assert_eq!(at, "terrain.terms[1].terrain");
            assert_eq!(source.field, "sigma");
        }
        other => panic!("expected InvalidParameter, got {other:?}"),
    }
    let crater = TerrainSpec::Crater {
        cx: 0.0,
        cy: 0.0,
        radius: -1.0,
        depth: 1.0,
        rim_height: 0.0,
        rim_width: 1.0,
    };
    let err = crate::report(&crater.build(Path::new(".")).map(|_| ()).unwrap_err());
    assert!(err.contains("radius"), "{err}");
    let wave = TerrainSpec::Wave {
        amplitude: f64::NAN,
        kx: 1.0,
        ky: 1.0,
        phase_x: 0.0,
        phase_y: 0.0,
    };
    assert!(matches!(
        wave.build(Path::new(".")),
        Err(TerrainBuildError::InvalidParameter { .. })
    ));
}

#[test]
fn grid_paths_resolve_against_the_base_dir() {
    let dir = crate::scratch_dir("spec-grid");
    std::fs::create_dir_all(dir.join("maps")).unwrap();
    let g = GridGeometry {
        origin_x: 0.0,
        origin_y: 0.0,
        spacing_x: 1.0,
        spacing_y: 1.0,
        ncols: 4,
        nrows: 3,
    };
    let grid = Grid::sample_terrain(&Plane::new(1.0, 0.5, -0.25).unwrap(), g).unwrap();
    esri::write_file(
        &grid,
        &dir.join("maps/site.asc"),
        esri::WriteOptions::default(),
    )
    .unwrap();
    let text = "kind = \"sum\"\nterms = [\n { kind = \"grid\", path = \"maps/site.asc\", interpolation = \"bilinear\" },\n { kind = \"bump\", amplitude = 0.1, cx = 1.0, cy = 1.0, sigma = 0.5 },\n]\n";
    let spec: TerrainSpec = toml::from_str(text).unwrap();
    assert!(!spec.is_flat());
    let t = spec.build(&dir).unwrap();
    let s = t.sample(2.5, 1.5).unwrap();
    let bump = Bump::new(0.1, 1.0, 1.0, 0.5)
        .unwrap()
        .sample(2.5, 1.5)
        .unwrap();
    assert!((s.height - (1.0 + 0.5 * 2.5 - 0.25 * 1.5 + bump.height)).abs() < 1e-12);
    assert!((s.dz_dx - (0.5 + bump.dz_dx)).abs() < 1e-12);
    assert!(matches!(
        t.sample(3.5, 1.0),
        Err(TerrainError::OutOfBounds { .. })
    ));
    let clamp: TerrainSpec = toml::from_str("kind = \"grid\"\npath = \"maps/site.asc\"\ninterpolation = \"bicubic\"\nedge_mode = \"clamp\"\n").unwrap();
    assert_eq!(
        clamp.build(&dir).unwrap().sample(10.0, 1.0).unwrap().dz_dx,
        0.0
    );
    match spec.build(Path::new("/definitely/not/here")) {
        Err(TerrainBuildError::Grid { at, path, .. }) => {
            assert_eq!(at, "terrain.terms[0]");
            assert!(path.ends_with("maps/site.asc"));
        }
        other => panic!("expected a Grid error, got {other:?}"),
    }
}

#[test]
fn a_plane_a_quadrillion_metres_up_is_refused_with_a_short_number() {
    let spec: TerrainSpec = toml::from_str("kind = \"plane\"\nheight = 1e15\n").unwrap();
    let err = crate::report(&spec.build(std::path::Path::new(".")).err().unwrap());
    assert!(
        err.contains("height") && err.contains("1e15") && err.contains("datum"),
        "{err}"
    );
    let spec: TerrainSpec = toml::from_str("kind = \"plane\"\nheight = 1e300\n").unwrap();
    let err = crate::report(&spec.build(std::path::Path::new(".")).err().unwrap());
    assert!(err.contains("1e300") && err.len() < 300, "{err}");
}

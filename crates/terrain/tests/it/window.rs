//! Windows (bounding boxes) of grid files: the part read equals the matching part of the whole,
//! interpolation inside the box is unchanged, the cell limit applies to the window, and the
//! spec's `window` field reaches the readers.

use std::io::Cursor;

use roughtraj_terrain::io::{esri, geotiff};
use roughtraj_terrain::{
    Grid, GridGeometry, GridIoError, GridTerrain, Interpolation, ReadLimits, Terrain,
    TerrainBuildError, TerrainSpec, Window,
};

/// A 60 × 45 grid of smooth heights with a no-data node.
fn big() -> Grid {
    let g = GridGeometry {
        origin_x: -30.0,
        origin_y: 12.5,
        spacing_x: 0.5,
        spacing_y: 0.75,
        ncols: 60,
        nrows: 45,
    };
    let mut h: Vec<f64> = (0..60 * 45)
        .map(|k| {
            let (i, j) = ((k % 60) as f64, (k / 60) as f64);
            (0.3 * i).sin() * (0.2 * j).cos() + 0.01 * i * j
        })
        .collect();
    h[10 * 60 + 40] = f64::NAN;
    Grid::new(g, h).unwrap()
}

fn assert_part_of(part: &Grid, whole: &Grid) {
    let (g, p) = (whole.geometry(), part.geometry());
    assert_eq!((p.spacing_x, p.spacing_y), (g.spacing_x, g.spacing_y));
    let fi = (p.origin_x - g.origin_x) / g.spacing_x;
    let fj = (p.origin_y - g.origin_y) / g.spacing_y;
    assert!((fi - fi.round()).abs() < 1e-9 && (fj - fj.round()).abs() < 1e-9);
    let (ci, rj) = (fi.round() as usize, fj.round() as usize);
    for j in 0..p.nrows {
        for i in 0..p.ncols {
            assert_eq!(
                part.node_height(i, j).map(f64::to_bits),
                whole.node_height(ci + i, rj + j).map(f64::to_bits),
                "node ({i}, {j})"
            );
        }
    }
}

#[test]
fn esri_and_geotiff_windows_are_parts_of_the_whole_and_interpolate_the_same() {
    let whole = big();
    let mut asc = Vec::new();
    esri::write(
        &whole,
        &mut asc,
        esri::WriteOptions {
            registration: esri::Registration::Centre,
            ..Default::default()
        },
    )
    .unwrap();
    let mut tif = Cursor::new(Vec::new());
    geotiff::write(&whole, &mut tif).unwrap();
    let tif = tif.into_inner();
    let limits = ReadLimits::default();
    let whole_tif = geotiff::read(Cursor::new(&tif)).unwrap();
    let w = Window::new(-21.3, -12.2, 18.1, 26.0).unwrap();
    let parts = [
        (
            esri::read_window_with(Cursor::new(&asc), &w, &limits).unwrap(),
            esri::read(Cursor::new(&asc)).unwrap(),
        ),
        (
            geotiff::read_window_with(Cursor::new(&tif), &w, &limits).unwrap(),
            whole_tif,
        ),
    ];
    for (part, whole) in &parts {
        assert_part_of(part, whole);
        assert!(part.heights().len() < whole.heights().len() / 4);
        // Inside the box, bilinear and bicubic heights and gradients are the whole grid's.
        for interp in [Interpolation::Bilinear, Interpolation::Bicubic] {
            let a = GridTerrain::new(part.clone(), interp);
            let b = GridTerrain::new(whole.clone(), interp);
            for k in 0..=20 {
                for l in 0..=20 {
                    let x = w.x_min + (w.x_max - w.x_min) * k as f64 / 20.0;
                    let y = w.y_min + (w.y_max - w.y_min) * l as f64 / 20.0;
                    // Equal up to the rounding of the cell coordinate (x − origin)/spacing,
                    // whose origin differs.
                    let (sa, sb) = (a.sample(x, y).unwrap(), b.sample(x, y).unwrap());
                    for (p, q) in [
                        (sa.height, sb.height),
                        (sa.dz_dx, sb.dz_dx),
                        (sa.dz_dy, sb.dz_dy),
                    ] {
                        assert!(
                            (p - q).abs() <= 1e-12 * q.abs().max(1.0),
                            "{interp:?} at ({x}, {y}): {p} vs {q}"
                        );
                    }
                }
            }
        }
    }
    // A window reaching past the grid is clipped; one off it is refused.
    let edge = Window::new(-100.0, -29.0, 0.0, 13.0).unwrap();
    let corner = esri::read_window_with(Cursor::new(&asc), &edge, &limits).unwrap();
    assert_eq!(
        (corner.geometry().ncols, corner.geometry().nrows),
        (5, 4),
        "columns 0..=2 (x ≤ −29) and rows 0..=1 (y ≤ 13, rounded out), two more each"
    );
    let off = Window::new(100.0, 200.0, 0.0, 1.0).unwrap();
    let err = geotiff::read_window_with(Cursor::new(&tif), &off, &limits).unwrap_err();
    assert!(matches!(err, GridIoError::WindowOutside { .. }), "{err}");
    assert!(err.to_string().contains("x ∈ [100, 200] m"), "{err}");
}

#[test]
fn the_cell_limit_applies_to_the_window_not_the_file() {
    let whole = big();
    let mut asc = Vec::new();
    esri::write(&whole, &mut asc, Default::default()).unwrap();
    let limits = ReadLimits {
        max_cells: 500,
        ..ReadLimits::default()
    };
    assert!(matches!(
        esri::read_with(Cursor::new(&asc), &limits),
        Err(GridIoError::TooManyCells { cells: 2700, .. })
    ));
    let small = Window::new(-20.0, -15.0, 20.0, 25.0).unwrap();
    assert!(esri::read_window_with(Cursor::new(&asc), &small, &limits).is_ok());
    let large = Window::new(-30.0, 0.0, 0.0, 100.0).unwrap();
    assert!(matches!(
        esri::read_window_with(Cursor::new(&asc), &large, &limits),
        Err(GridIoError::TooManyCells { .. })
    ));
}

#[test]
fn the_spec_window_field_loads_a_window() {
    let dir = crate::scratch_dir("window-spec");
    geotiff::write_file(&big(), &dir.join("big.tif")).unwrap();
    let spec: TerrainSpec = toml::from_str(
        r#"
        kind = "grid"
        path = "big.tif"
        interpolation = "bicubic"
        window = { x_min = -20.0, x_max = -15.0, y_min = 20.0, y_max = 25.0 }
        "#,
    )
    .unwrap();
    let limits = ReadLimits {
        max_cells: 500,
        ..ReadLimits::default()
    };
    let terrain = spec.build_with(&dir, &limits).unwrap();
    let full = GridTerrain::new(big(), Interpolation::Bicubic);
    let (a, b) = (
        terrain.sample(-17.3, 22.2).unwrap(),
        full.sample(-17.3, 22.2).unwrap(),
    );
    assert!((a.height - b.height).abs() < 1e-12 && (a.dz_dx - b.dz_dx).abs() < 1e-12);
    // Outside the window (and its margin) there is no terrain.
    assert!(terrain.height(-5.0, 22.0).is_err());
    // A bad window names the spec's place.
    let spec: TerrainSpec = toml::from_str(
        "kind = \"grid\"\npath = \"big.tif\"\ninterpolation = \"bilinear\"\nwindow = { x_min = 1.0, x_max = 0.0, y_min = 0.0, y_max = 1.0 }\n",
    )
    .unwrap();
    let err = spec.build(&dir).unwrap_err();
    assert!(
        matches!(
            &err,
            TerrainBuildError::Grid {
                source: GridIoError::BadWindow { .. },
                ..
            }
        ),
        "{err}"
    );
    // Serialising a spec without a window writes no `window` key.
    let plain: TerrainSpec =
        toml::from_str("kind = \"grid\"\npath = \"a.asc\"\ninterpolation = \"bilinear\"\n")
            .unwrap();
    assert!(!toml::to_string(&plain).unwrap().contains("window"));
}

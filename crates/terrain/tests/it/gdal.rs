//! GeoTIFFs written by GDAL (tests/fixtures/gdal/make.sh), checked against the values and pixel
//! centres GDAL itself reports (gdallocationinfo, gdalinfo's geotransform) in expected.txt.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use roughtraj_terrain::io::geotiff;
use roughtraj_terrain::{
    Grid, GridIoError, GridTerrain, Interpolation, ReadLimits, Terrain, Window, read_grid_file,
    read_grid_file_window_with,
};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/gdal")
}

/// One line of expected.txt: pixel (col, row), its centre (x, y), GDAL's value (None: no-data).
#[derive(Debug)]
struct Expected {
    col: usize,
    row: usize,
    x: f64,
    y: f64,
    value: Option<f64>,
}

fn expected() -> BTreeMap<String, Vec<Expected>> {
    let text = std::fs::read_to_string(dir().join("expected.txt")).unwrap();
    let mut out: BTreeMap<String, Vec<Expected>> = BTreeMap::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(f.len(), 6, "{line}");
        out.entry(f[0].to_string()).or_default().push(Expected {
            col: f[1].parse().unwrap(),
            row: f[2].parse().unwrap(),
            x: f[3].parse().unwrap(),
            y: f[4].parse().unwrap(),
            value: (f[5] != "nodata").then(|| f[5].parse().unwrap()),
        });
    }
    out
}

/// The grid node at world (x, y), which must be a node (to 1e-9 of a cell).
fn node_at(grid: &Grid, x: f64, y: f64) -> (usize, usize) {
    let g = grid.geometry();
    let fi = (x - g.origin_x) / g.spacing_x;
    let fj = (y - g.origin_y) / g.spacing_y;
    assert!(
        (fi - fi.round()).abs() < 1e-9 && (fj - fj.round()).abs() < 1e-9,
        "({x}, {y}) is not a node of {g:?}"
    );
    assert!(
        fi.round() >= 0.0 && fj.round() >= 0.0,
        "({x}, {y}) off {g:?}"
    );
    (fi.round() as usize, fj.round() as usize)
}

fn assert_matches(file: &str, grid: &Grid, rows: &[Expected], float32: bool) {
    let terrain = GridTerrain::new(grid.clone(), Interpolation::Bilinear);
    for e in rows {
        let (i, j) = node_at(grid, e.x, e.y);
        let h = grid.node_height(i, j);
        match (e.value, h) {
            (None, None) => {
                assert!(terrain.height(e.x, e.y).is_err(), "{file} {e:?}: no-data");
            }
            (Some(v), Some(h)) => {
                let ok = if float32 {
                    (h as f32) == (v as f32)
                } else {
                    (h - v).abs() <= 1e-12 * v.abs().max(1.0)
                };
                assert!(ok, "{file} pixel ({}, {}): {h} vs GDAL's {v}", e.col, e.row);
                // The same through the terrain at the pixel centre's world coordinates.
                let t = terrain.height(e.x, e.y).unwrap();
                assert!(
                    (t - h).abs() <= 1e-9 * h.abs().max(1.0),
                    "{file} {e:?}: {t}"
                );
            }
            (v, h) => panic!("{file} pixel ({}, {}): {h:?} vs GDAL's {v:?}", e.col, e.row),
        }
    }
}

#[test]
fn every_gdal_fixture_reads_as_gdal_reads_it() {
    let all = expected();
    // Stripped and tiled; none, LZW, Deflate (predictors 2 and 3), PackBits; Int16, UInt16,
    // Int32, Float32, Float64; no-data; scale and offset; PixelIsPoint; south-up; non-square.
    assert!(all.len() >= 13, "{:?}", all.keys());
    for (file, rows) in &all {
        let (tif, float32) = match file.strip_suffix(".unscaled") {
            Some(tif) => (tif, false),
            None if file == "i16_scale_offset.tif" => continue, // raw values: see `.unscaled`
            None => (file.as_str(), file.starts_with("f32")),
        };
        let grid = read_grid_file(&dir().join(tif)).unwrap_or_else(|e| panic!("{tif}: {e}"));
        let g = grid.geometry();
        assert_eq!((g.ncols, g.nrows), (20, 15), "{tif}");
        assert_matches(file, &grid, rows, float32);
    }
}

/// Same geometry and the same heights bit for bit (NaN no-data included).
fn assert_same(a: &Grid, b: &Grid, what: &str) {
    assert_eq!(a.geometry(), b.geometry(), "{what}");
    let bits = |g: &Grid| g.heights().iter().map(|h| h.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(a), bits(b), "{what}");
}

#[test]
fn orientation_and_registration_come_out_right() {
    // North-up, south-up and PixelIsPoint files of the same heights give the same grid.
    let north = read_grid_file(&dir().join("f32_strip_none.tif")).unwrap();
    let point = read_grid_file(&dir().join("f32_pixel_is_point.tif")).unwrap();
    assert_same(&north, &point, "PixelIsPoint");
    let g = north.geometry();
    assert_eq!(
        (g.origin_x, g.origin_y, g.spacing_x, g.spacing_y),
        (500_001.0, 4_100_001.0, 2.0, 2.0)
    );
    // The source's first (northern) row starts with 100; its last (southern) row with 89.5.
    assert_eq!(north.node_height(0, 14), Some(100.0));
    assert_eq!(north.node_height(0, 0), Some(89.5));
    // South-up: the file's first row is the southern one.
    let south = read_grid_file(&dir().join("f32_south_up.tif")).unwrap();
    assert_eq!(south.geometry(), north.geometry());
    assert_eq!(south.node_height(0, 0), Some(100.0));
    let nonsquare = read_grid_file(&dir().join("f32_nonsquare.tif")).unwrap();
    let n = nonsquare.geometry();
    assert_eq!((n.spacing_x, n.spacing_y), (1.5, 2.5));
    let bits = |g: &Grid| g.heights().iter().map(|h| h.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&nonsquare), bits(&north));
    // Every compression and layout of the float32 heights decodes to the same grid.
    for f in ["f32_tiled_lzw.tif", "f32_deflate_pred3.tif"] {
        assert_same(&read_grid_file(&dir().join(f)).unwrap(), &north, f);
    }
}

#[test]
fn a_rotated_raster_is_refused_with_a_clear_error() {
    let err = read_grid_file(&dir().join("rotated.tif")).unwrap_err();
    assert!(matches!(err, GridIoError::RotatedRaster { .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("rotated") && msg.contains("gdalwarp"), "{msg}");
}

#[test]
fn a_window_of_a_tiled_file_is_the_matching_part_of_the_whole() {
    let limits = ReadLimits::default();
    for f in [
        "f32_tiled_lzw.tif",
        "i32_tiled_lzw_pred2.tif",
        "f32_south_up.tif",
        "i16_deflate_pred2.tif",
    ] {
        let path = dir().join(f);
        let whole = read_grid_file(&path).unwrap();
        let w = Window::new(500_020.0, 500_026.0, 4_100_010.0, 4_100_012.0).unwrap();
        let part = read_grid_file_window_with(&path, &w, &limits).unwrap();
        let (g, p) = (whole.geometry(), part.geometry());
        // The cells holding the box (nodes 9..=13 × 4..=6, x = 500 019 … 500 027, y = 4 100 009 …
        // 4 100 013) and two more nodes on each side.
        assert_eq!((p.ncols, p.nrows), (9, 7), "{f}");
        assert_eq!((p.origin_x, p.origin_y), (500_015.0, 4_100_005.0), "{f}");
        let (ci, rj) = (
            ((p.origin_x - g.origin_x) / g.spacing_x) as usize,
            ((p.origin_y - g.origin_y) / g.spacing_y) as usize,
        );
        for j in 0..p.nrows {
            for i in 0..p.ncols {
                assert_eq!(
                    part.node_height(i, j),
                    whole.node_height(ci + i, rj + j),
                    "{f} ({i}, {j})"
                );
            }
        }
        // The whole file is 300 pixels; the window (63) fits a limit of 63.
        let tight = ReadLimits {
            max_cells: 63,
            ..limits
        };
        assert!(read_grid_file_window_with(&path, &w, &tight).is_ok());
        assert!(matches!(
            roughtraj_terrain::read_grid_file_with(&path, &tight),
            Err(GridIoError::TooManyCells { .. })
        ));
    }
}

#[test]
fn a_float32_no_data_value_is_compared_in_float32() {
    // GDAL's fixture stores -9999.900390625; a file naming it "-9999.9" (as other tools write
    // it) must match the float32 pixels too.
    let path = dir().join("f32_nodata_inexact.tif");
    let mut bytes = std::fs::read(&path).unwrap();
    let from = b"-9999.900390625\0";
    let at = bytes
        .windows(from.len())
        .position(|w| w == from)
        .expect("the fixture's no-data string");
    bytes[at..at + from.len()].copy_from_slice(b"-9999.9\0\0\0\0\0\0\0\0\0");
    let grid = geotiff::read(std::io::Cursor::new(bytes)).unwrap();
    assert_eq!(grid.no_data_count(), 1);
}

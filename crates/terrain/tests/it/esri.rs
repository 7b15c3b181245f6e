//! ESRI ASCII grids: round trips, row order, registration, malformed files.

use std::io::Cursor;

use roughtraj_terrain::io::esri::{self, Registration, WriteOptions};
use roughtraj_terrain::{Grid, GridGeometry, GridIoError, read_grid_file};

fn read_str(s: &str) -> Result<Grid, GridIoError> {
    esri::read(Cursor::new(s.as_bytes()))
}

fn sample_grid(spacing_y: f64) -> Grid {
    let g = GridGeometry {
        origin_x: 100.25,
        origin_y: -20.5,
        spacing_x: 0.5,
        spacing_y,
        ncols: 5,
        nrows: 4,
    };
    let mut h: Vec<f64> = (0..20)
        .map(|k| (k as f64 * 0.731).sin() * 3.0 + 1.0 / 3.0)
        .collect();
    h[7] = f64::NAN;
    h[0] = -1e-7;
    h[19] = 12345.678901234567;
    Grid::new(g, h).unwrap()
}

fn assert_same_grid(a: &Grid, b: &Grid) {
    let (ga, gb) = (a.geometry(), b.geometry());
    assert_eq!((ga.ncols, ga.nrows), (gb.ncols, gb.nrows));
    for (p, q) in [
        (ga.origin_x, gb.origin_x),
        (ga.origin_y, gb.origin_y),
        (ga.spacing_x, gb.spacing_x),
        (ga.spacing_y, gb.spacing_y),
    ] {
        assert!((p - q).abs() <= 1e-12 * (1.0 + p.abs()), "{p} vs {q}");
    }
    let bits = |g: &Grid| {
        g.heights()
            .iter()
            .map(|h| if h.is_nan() { u64::MAX } else { h.to_bits() })
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(a), bits(b));
}

#[test]
fn round_trip_corner_and_centre_registration() {
    for spacing_y in [0.5, 0.75] {
        let grid = sample_grid(spacing_y);
        for registration in [Registration::Corner, Registration::Centre] {
            let mut out = Vec::new();
            esri::write(
                &grid,
                &mut out,
                WriteOptions {
                    registration,
                    nodata_value: -9999.0,
                },
            )
            .unwrap();
            let text = String::from_utf8(out).unwrap();
            let key = if registration == Registration::Corner {
                "xllcorner"
            } else {
                "xllcenter"
            };
            assert!(text.contains(key), "{text}");
            let back = read_str(&text).unwrap();
            assert_same_grid(&grid, &back);
        }
    }
}

#[test]
fn round_trip_through_a_file_and_the_extension_dispatch() {
    let dir = crate::scratch_dir("esri-file");
    let path = dir.join("g.asc");
    let grid = sample_grid(0.5);
    esri::write_file(&grid, &path, WriteOptions::default()).unwrap();
    assert_same_grid(&grid, &read_grid_file(&path).unwrap());
    assert!(matches!(
        read_grid_file(&dir.join("g.xyz")),
        Err(GridIoError::UnknownFormat { .. })
    ));
    assert!(matches!(
        read_grid_file(&dir.join("missing.asc")),
        Err(GridIoError::Io { .. })
    ));
}

const NORTH_FIRST: &str = "ncols 3\nnrows 2\nxllcorner 10\nyllcorner 20\ncellsize 2\nNODATA_value -9999\n1 2 3\n4 5 -9999\n";

#[test]
fn first_data_row_is_the_northern_row_and_corner_registration_offsets_half_a_cell() {
    let g = read_str(NORTH_FIRST).unwrap();
    let geo = g.geometry();
    // Cell centres: south-west node at (10 + 1, 20 + 1).
    assert_eq!(
        (
            geo.origin_x,
            geo.origin_y,
            geo.spacing_x,
            geo.ncols,
            geo.nrows
        ),
        (11.0, 21.0, 2.0, 3, 2)
    );
    // Row 0 (south) is the file's last line.
    assert_eq!(g.node_height(0, 0), Some(4.0));
    assert_eq!(g.node_height(2, 0), None);
    assert_eq!(g.node_height(0, 1), Some(1.0));
    assert_eq!(g.node_height(2, 1), Some(3.0));
    let centred = read_str(
        &NORTH_FIRST
            .replace("xllcorner", "XLLCENTER")
            .replace("yllcorner", "yllcenter"),
    )
    .unwrap();
    assert_eq!(
        (centred.geometry().origin_x, centred.geometry().origin_y),
        (10.0, 20.0)
    );
}

#[test]
fn rows_may_wrap_lines_and_nan_nodata_is_accepted() {
    let g = read_str("ncols 3\nnrows 2\nxllcenter 0\nyllcenter 0\ncellsize 1\nnodata_value nan\n1 2\n3\nNaN\n\n5 6\n").unwrap();
    assert_eq!(g.node_height(0, 1), Some(1.0));
    assert_eq!(g.node_height(2, 1), Some(3.0));
    assert_eq!(g.node_height(0, 0), None);
    assert_eq!(g.node_height(2, 0), Some(6.0));
}

#[test]
fn each_malformed_file_gives_its_own_error_with_the_line() {
    let hdr = "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n";
    type Check = Box<dyn Fn(&GridIoError) -> bool>;
    let cases: Vec<(String, Check)> = vec![
        (
            "ncols\nnrows 2\n".into(),
            Box::new(|e| matches!(e, GridIoError::BadHeader { line: 1, .. })),
        ),
        (
            "ncols 3\nnrows two\n".into(),
            Box::new(|e| matches!(e, GridIoError::BadHeader { line: 2, .. })),
        ),
        (
            "ncols 3\nfoo 2\n".into(),
            Box::new(
                |e| matches!(e, GridIoError::BadHeader { line: 2, message } if message.contains("foo")),
            ),
        ),
        (
            "ncols 3\nncols 3\n".into(),
            Box::new(|e| matches!(e, GridIoError::DuplicateField { line: 2, .. })),
        ),
        (
            "ncols 3\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n".into(),
            Box::new(|e| matches!(e, GridIoError::MissingField { field: "nrows" })),
        ),
        (
            hdr.replace("cellsize 1", "cellsize 0") + "1 2 3\n4 5 6\n",
            Box::new(
                |e| matches!(e, GridIoError::NonPositiveSpacing { location, .. } if location == "line 5"),
            ),
        ),
        (
            hdr.replace("cellsize 1", "cellsize -2") + "1 2 3\n4 5 6\n",
            Box::new(
                |e| matches!(e, GridIoError::NonPositiveSpacing { value, .. } if *value == -2.0),
            ),
        ),
        (
            format!("{hdr}1 2 3\n4 x5 6\n"),
            Box::new(|e| matches!(e, GridIoError::JunkToken { line: 7, token } if token == "x5")),
        ),
        (
            format!("{hdr}1 2 3\n4 5\n"),
            Box::new(|e| {
                matches!(
                    e,
                    GridIoError::TooFewValues {
                        expected: 6,
                        found: 5
                    }
                )
            }),
        ),
        (
            format!("{hdr}1 2 3\n4 5 6\n7\n"),
            Box::new(|e| {
                matches!(
                    e,
                    GridIoError::TooManyValues {
                        expected: 6,
                        line: 8
                    }
                )
            }),
        ),
        (
            format!("{hdr}1 2 3\n4 nan 6\n"),
            Box::new(
                |e| matches!(e, GridIoError::UndeclaredNan { location } if location == "line 7"),
            ),
        ),
        (
            format!("{hdr}NODATA_value -9999\n1 2 3\n4 NaN 6\n"),
            Box::new(
                |e| matches!(e, GridIoError::UndeclaredNan { location } if location == "line 8"),
            ),
        ),
        (
            format!("{hdr}1 inf 3\n4 5 6\n"),
            Box::new(
                |e| matches!(e, GridIoError::InfiniteValue { location } if location == "line 6"),
            ),
        ),
        (
            hdr.replace("ncols 3", "ncols 1") + "1\n2\n",
            Box::new(|e| matches!(e, GridIoError::Grid(_))),
        ),
    ];
    for (text, check) in &cases {
        let err = read_str(text).unwrap_err();
        assert!(check(&err), "wrong error {err:?} for\n{text}");
        assert!(!err.to_string().is_empty());
    }
}

#[test]
fn writer_rejects_a_nodata_value_that_is_a_real_height() {
    let g = GridGeometry {
        origin_x: 0.0,
        origin_y: 0.0,
        spacing_x: 1.0,
        spacing_y: 1.0,
        ncols: 2,
        nrows: 2,
    };
    let grid = Grid::new(g, vec![1.0, -9999.0, 2.0, 3.0]).unwrap();
    let err = esri::write(&grid, Vec::new(), WriteOptions::default()).unwrap_err();
    assert!(matches!(err, GridIoError::BadNoDataValue { value } if value == -9999.0));
    assert!(
        esri::write(
            &grid,
            Vec::new(),
            WriteOptions {
                nodata_value: -1.0,
                ..Default::default()
            }
        )
        .is_ok()
    );
}

#[test]
fn swapped_ncols_and_nrows_are_rejected_at_the_first_row_that_ends_mid_line() {
    // A 3-column × 5-row grid written one row per line, with the header's counts swapped.
    let data = "1 2 3\n4 5 6\n7 8 9\n10 11 12\n13 14 15\n";
    let good = format!("ncols 3\nnrows 5\nxllcorner 0\nyllcorner 0\ncellsize 1\n{data}");
    assert!(read_str(&good).is_ok());
    let swapped = format!("ncols 5\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 1\n{data}");
    let err = read_str(&swapped).unwrap_err();
    assert!(
        matches!(
            err,
            GridIoError::RaggedRows {
                line: 7,
                row: 1,
                position: 2,
                count: 3,
                ncols: 5
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("swapped"), "{err}");
}

#[test]
fn a_header_promising_more_cells_than_the_limit_is_refused_before_reading() {
    use roughtraj_terrain::ReadLimits;
    let text = "ncols 100000\nnrows 100000\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n";
    let limits = ReadLimits::default();
    let err = roughtraj_terrain::io::esri::read_with(text.as_bytes(), &limits).unwrap_err();
    assert!(
        matches!(
            err,
            GridIoError::TooManyCells {
                cells: 10_000_000_000,
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn heights_beyond_a_million_metres_are_refused_for_precision() {
    let text = "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1e15 1e15\n1e15 1e15\n";
    let err = crate::report(&read_str(text).unwrap_err());
    assert!(err.contains("1e15"), "{err}");
    assert!(err.contains("precision"), "{err}");
}

#[test]
fn swapped_counts_are_rejected_even_when_rows_would_wrap_evenly() {
    // 4 columns × 8 rows one row per line, the header saying ncols 8, nrows 4: every "row" of 8
    // would span two whole lines, so only the line shape gives the swap away.
    let mut data = String::new();
    for r in 0..8 {
        data.push_str(&format!("{r} {r} {r} {r}\n"));
    }
    let good = format!("ncols 4\nnrows 8\nxllcorner 0\nyllcorner 0\ncellsize 1\n{data}");
    assert!(read_str(&good).is_ok());
    let swapped = format!("ncols 8\nnrows 4\nxllcorner 0\nyllcorner 0\ncellsize 1\n{data}");
    let err = read_str(&swapped).unwrap_err();
    assert!(
        matches!(err, GridIoError::SwappedCounts { ncols: 8, nrows: 4 }),
        "{err:?}"
    );
}

//! GeoTIFF: round trip, georeferencing conventions, malformed rasters.

use std::io::Cursor;

use roughtraj_terrain::io::geotiff;
use roughtraj_terrain::{Grid, GridGeometry, GridIoError};
use tiff::encoder::{TiffEncoder, colortype};
use tiff::tags::Tag;

fn grid() -> Grid {
    let g = GridGeometry {
        origin_x: 500.25,
        origin_y: 4000.5,
        spacing_x: 0.5,
        spacing_y: 0.25,
        ncols: 4,
        nrows: 3,
    };
    let mut h: Vec<f64> = (0..12).map(|k| (k as f64 * 1.37).cos() / 7.0).collect();
    h[5] = f64::NAN;
    Grid::new(g, h).unwrap()
}

#[test]
fn round_trip_preserves_heights_no_data_and_geometry() {
    let grid = grid();
    let mut buf = Cursor::new(Vec::new());
    geotiff::write(&grid, &mut buf).unwrap();
    let back = geotiff::read(Cursor::new(buf.into_inner())).unwrap();
    let (a, b) = (grid.geometry(), back.geometry());
    assert_eq!(
        (a.ncols, a.nrows, a.spacing_x, a.spacing_y),
        (b.ncols, b.nrows, b.spacing_x, b.spacing_y)
    );
    assert!((a.origin_x - b.origin_x).abs() < 1e-9 && (a.origin_y - b.origin_y).abs() < 1e-9);
    for (p, q) in grid.heights().iter().zip(back.heights()) {
        assert!(
            p.to_bits() == q.to_bits() || (p.is_nan() && q.is_nan()),
            "{p} vs {q}"
        );
    }
    let dir = crate::scratch_dir("tiff-file");
    let path = dir.join("g.tif");
    geotiff::write_file(&grid, &path).unwrap();
    assert_eq!(
        roughtraj_terrain::read_grid_file(&path)
            .unwrap()
            .no_data_count(),
        1
    );
}

/// A 3 × 2 float32 raster written directly with the tiff crate.
fn raw_tiff(
    values: &[f32],
    scale: Option<[f64; 3]>,
    pixel_is_point: bool,
    nodata: Option<&str>,
) -> Vec<u8> {
    let mut buf = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut buf).unwrap();
    let mut image = enc.new_image::<colortype::Gray32Float>(3, 2).unwrap();
    if let Some(s) = scale {
        image
            .encoder()
            .write_tag(Tag::ModelPixelScaleTag, &s[..])
            .unwrap();
    }
    // Raster (0, 0) ↔ model (100, 50).
    image
        .encoder()
        .write_tag(
            Tag::ModelTiepointTag,
            &[0.0, 0.0, 0.0, 100.0, 50.0, 0.0][..],
        )
        .unwrap();
    let raster_type = if pixel_is_point { 2u16 } else { 1 };
    image
        .encoder()
        .write_tag(
            Tag::GeoKeyDirectoryTag,
            &[1u16, 1, 0, 1, 1025, 0, 1, raster_type][..],
        )
        .unwrap();
    if let Some(nd) = nodata {
        image.encoder().write_tag(Tag::GdalNodata, nd).unwrap();
    }
    image.write_data(values).unwrap();
    buf.into_inner()
}

#[test]
fn float32_raster_rows_go_north_to_south_and_raster_type_sets_the_node_offset() {
    let values = [1.0f32, 2.0, 3.0, 4.0, 5.0, -32768.0];
    let area = geotiff::read(Cursor::new(raw_tiff(
        &values,
        Some([2.0, 1.0, 0.0]),
        false,
        Some("-32768"),
    )))
    .unwrap();
    let g = area.geometry();
    // PixelIsArea: the tiepoint is the NW corner; the SW pixel centre is at (101, 50 − 1.5).
    assert_eq!(
        (g.origin_x, g.origin_y, g.spacing_x, g.spacing_y),
        (101.0, 48.5, 2.0, 1.0)
    );
    assert_eq!(area.node_height(0, 1), Some(1.0)); // first raster row = north
    assert_eq!(area.node_height(0, 0), Some(4.0));
    assert_eq!(area.node_height(2, 0), None); // declared no-data
    let point = geotiff::read(Cursor::new(raw_tiff(
        &values,
        Some([2.0, 1.0, 0.0]),
        true,
        Some("-32768"),
    )))
    .unwrap();
    // PixelIsPoint: the tiepoint is the NW pixel's centre.
    assert_eq!(
        (point.geometry().origin_x, point.geometry().origin_y),
        (100.0, 49.0)
    );
}

#[test]
fn malformed_rasters_give_typed_errors() {
    let ok = [1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0];
    let read = |bytes: Vec<u8>| geotiff::read(Cursor::new(bytes)).unwrap_err();
    assert!(matches!(
        read(raw_tiff(&ok, None, false, None)),
        GridIoError::MissingTag {
            tag: "ModelPixelScale"
        }
    ));
    assert!(matches!(
        read(raw_tiff(&ok, Some([0.0, 1.0, 0.0]), false, None)),
        GridIoError::NonPositiveSpacing { field, .. } if field == "ScaleX"
    ));
    assert!(matches!(
        read(raw_tiff(&ok, Some([1.0, -1.0, 0.0]), false, None)),
        GridIoError::NonPositiveSpacing { field, .. } if field == "ScaleY"
    ));
    let with_nan = [1.0f32, f32::NAN, 3.0, 4.0, 5.0, 6.0];
    assert!(matches!(
        read(raw_tiff(&with_nan, Some([1.0, 1.0, 0.0]), false, None)),
        GridIoError::UndeclaredNan { location } if location.contains("(1, 0)")
    ));
    assert!(
        geotiff::read(Cursor::new(raw_tiff(
            &with_nan,
            Some([1.0, 1.0, 0.0]),
            false,
            Some("nan")
        )))
        .is_ok()
    );
    assert!(matches!(
        read(raw_tiff(&ok, Some([1.0, 1.0, 0.0]), false, Some("none"))),
        GridIoError::BadTag {
            tag: "GDAL_NODATA",
            ..
        }
    ));
    // 16-bit integer samples (SRTM-style DEMs) are heights in metres.
    let mut buf = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut buf).unwrap();
    let mut image = enc.new_image::<colortype::Gray16>(2, 2).unwrap();
    image
        .encoder()
        .write_tag(Tag::ModelPixelScaleTag, &[1.0, 1.0, 0.0][..])
        .unwrap();
    image
        .encoder()
        .write_tag(Tag::ModelTiepointTag, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0][..])
        .unwrap();
    image.write_data(&[1u16, 2, 3, 4]).unwrap();
    let ints = geotiff::read(Cursor::new(buf.into_inner())).unwrap();
    // Raster row 0 (1, 2) is the north row: grid row 1.
    assert_eq!(ints.node_height(0, 1), Some(1.0));
    assert_eq!(ints.node_height(1, 0), Some(4.0));
    // RGB samples are not heights.
    let mut buf = Cursor::new(Vec::new());
    let mut enc = TiffEncoder::new(&mut buf).unwrap();
    let mut image = enc.new_image::<colortype::RGB8>(2, 2).unwrap();
    image
        .encoder()
        .write_tag(Tag::ModelPixelScaleTag, &[1.0, 1.0, 0.0][..])
        .unwrap();
    image
        .encoder()
        .write_tag(Tag::ModelTiepointTag, &[0.0, 0.0, 0.0, 0.0, 0.0, 0.0][..])
        .unwrap();
    image.write_data(&[1u8; 12]).unwrap();
    assert!(matches!(
        read(buf.into_inner()),
        GridIoError::UnsupportedSampleType { .. }
    ));
    assert!(matches!(read(b"not a tiff".to_vec()), GridIoError::Tiff(_)));
}

#[test]
fn a_raster_larger_than_the_cell_limit_is_refused_before_decoding() {
    use roughtraj_terrain::ReadLimits;
    let ok = [1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0];
    let bytes = raw_tiff(&ok, Some([1.0, 1.0, 0.0]), false, None);
    let limits = ReadLimits {
        max_cells: 5,
        ..ReadLimits::default()
    };
    let err = geotiff::read_with(Cursor::new(bytes.clone()), &limits).unwrap_err();
    assert!(
        matches!(
            err,
            GridIoError::TooManyCells {
                cells: 6,
                limit: 5,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(geotiff::read_with(Cursor::new(bytes), &ReadLimits::default()).is_ok());
}

//! PNG heightmaps with a sidecar: written here with the `png` encoder, heights checked against
//! the closed form of the values written.

use std::path::{Path, PathBuf};

use roughtraj_terrain::io::png::sidecar_path;
use roughtraj_terrain::{
    GridIoError, ReadLimits, Terrain, TerrainSpec, Window, read_grid_file,
    read_grid_file_window_with, read_grid_file_with,
};

const W: usize = 20;
const H: usize = 15;

/// Raw value of image pixel (c, r) (r = 0 the top row): linear in both, so bilinear
/// interpolation of the heights is exact everywhere.
fn raw(c: usize, r: usize) -> u16 {
    (1000 + 37 * c + 2011 * r) as u16
}

fn write_png(path: &Path, color: png::ColorType, depth: png::BitDepth) {
    let file = std::fs::File::create(path).unwrap();
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), W as u32, H as u32);
    enc.set_color(color);
    enc.set_depth(depth);
    let channels = match color {
        png::ColorType::Rgb => 3,
        png::ColorType::GrayscaleAlpha => 2,
        _ => 1,
    };
    let mut data = Vec::new();
    for r in 0..H {
        for c in 0..W {
            let v = raw(c, r);
            for _ in 0..channels {
                match depth {
                    png::BitDepth::Sixteen => data.extend_from_slice(&v.to_be_bytes()),
                    _ => data.push((v % 251) as u8),
                }
            }
        }
    }
    let mut w = enc.write_header().unwrap();
    w.write_image_data(&data).unwrap();
    w.finish().unwrap();
}

const SIDECAR: &str = "cell_size_x = 0.5\ncell_size_y = 0.25\norigin_x = 100.0\norigin_y = -40.0\nscale = 0.001\noffset = -20.0\n";

fn fixture(name: &str, sidecar: &str) -> PathBuf {
    let dir = crate::scratch_dir("png");
    let path = dir.join(format!("{name}.png"));
    write_png(&path, png::ColorType::Grayscale, png::BitDepth::Sixteen);
    std::fs::write(sidecar_path(&path), sidecar).unwrap();
    path
}

/// The closed form: height at world (x, y) of the image written by `write_png` (16-bit).
fn closed_form(x: f64, y: f64) -> f64 {
    let c = (x - 100.0) / 0.5;
    let r = (H - 1) as f64 - (y + 40.0) / 0.25; // image row 0 = north
    -20.0 + 0.001 * (1000.0 + 37.0 * c + 2011.0 * r)
}

#[test]
fn a_16_bit_heightmap_reads_with_its_sidecar() {
    let path = fixture("linear", SIDECAR);
    assert_eq!(sidecar_path(&path).extension().unwrap(), "toml");
    let grid = read_grid_file(&path).unwrap();
    let g = grid.geometry();
    assert_eq!((g.ncols, g.nrows), (W, H));
    assert_eq!(
        (g.origin_x, g.origin_y, g.spacing_x, g.spacing_y),
        (100.0, -40.0, 0.5, 0.25)
    );
    // Node (0, 0) is the image's bottom-left pixel: raw(0, H − 1).
    let bottom_left = -20.0 + 0.001 * f64::from(raw(0, H - 1));
    assert_eq!(grid.node_height(0, 0), Some(bottom_left));
    let top_right = -20.0 + 0.001 * f64::from(raw(W - 1, 0));
    assert_eq!(grid.node_height(W - 1, H - 1), Some(top_right));
    // Between nodes, through the spec, with its gradient (the heights are linear).
    let dir = path.parent().unwrap();
    let spec: TerrainSpec =
        toml::from_str("kind = \"grid\"\npath = \"linear.png\"\ninterpolation = \"bilinear\"\n")
            .unwrap();
    let terrain = spec.build(dir).unwrap();
    for (x, y) in [(100.3, -39.9), (104.1, -37.3), (109.4, -36.55)] {
        let s = terrain.sample(x, y).unwrap();
        assert!((s.height - closed_form(x, y)).abs() < 1e-9, "({x}, {y})");
        assert!((s.dz_dx - 0.001 * 37.0 / 0.5).abs() < 1e-9);
        assert!((s.dz_dy + 0.001 * 2011.0 / 0.25).abs() < 1e-9);
    }
}

#[test]
fn no_data_and_8_bit_images() {
    let dir = crate::scratch_dir("png-nodata");
    let path = dir.join("nd.png");
    write_png(&path, png::ColorType::Grayscale, png::BitDepth::Sixteen);
    let nodata = raw(3, 4);
    std::fs::write(
        sidecar_path(&path),
        format!(
            "cell_size = 1.0\norigin_x = 0.0\norigin_y = 0.0\nscale = 1.0\nnodata = {nodata}\n"
        ),
    )
    .unwrap();
    let grid = read_grid_file(&path).unwrap();
    assert_eq!(grid.no_data_count(), 1);
    assert_eq!(grid.node_height(3, H - 1 - 4), None);
    let eight = dir.join("eight.png");
    write_png(&eight, png::ColorType::Grayscale, png::BitDepth::Eight);
    std::fs::write(
        sidecar_path(&eight),
        "cell_size = 2.0\norigin_x = 0.0\norigin_y = 0.0\nscale = 0.5\noffset = 1.0\n",
    )
    .unwrap();
    let grid = read_grid_file(&eight).unwrap();
    assert_eq!(
        grid.node_height(5, H - 1 - 2),
        Some(1.0 + 0.5 * f64::from(raw(5, 2) % 251))
    );
}

#[test]
fn a_window_keeps_its_part_and_the_limit_applies_to_it() {
    let path = fixture("window", SIDECAR);
    let whole = read_grid_file(&path).unwrap();
    let w = Window::new(103.0, 104.0, -38.0, -37.5).unwrap();
    let tight = ReadLimits {
        max_cells: 100,
        ..ReadLimits::default()
    };
    let part = read_grid_file_window_with(&path, &w, &tight).unwrap();
    let p = part.geometry();
    // x: nodes 6..=8 plus 2 → 4..=10; y: nodes 8..=10 plus 2 → 6..=12.
    assert_eq!(
        (p.ncols, p.nrows, p.origin_x, p.origin_y),
        (7, 7, 102.0, -38.5)
    );
    for j in 0..p.nrows {
        for i in 0..p.ncols {
            assert_eq!(part.node_height(i, j), whole.node_height(i + 4, j + 6));
        }
    }
    assert!(matches!(
        read_grid_file_with(&path, &tight),
        Err(GridIoError::TooManyCells { .. })
    ));
}

#[test]
fn the_size_is_refused_from_the_header_before_any_pixel_is_decoded() {
    let path = fixture("truncated", SIDECAR);
    let bytes = std::fs::read(&path).unwrap();
    let idat = bytes.windows(4).position(|w| w == b"IDAT").unwrap();
    // Cut inside the image data: decoding would fail, the size check must come first.
    std::fs::write(&path, &bytes[..idat + 12]).unwrap();
    let tight = ReadLimits {
        max_cells: 100,
        ..ReadLimits::default()
    };
    assert!(matches!(
        read_grid_file_with(&path, &tight),
        Err(GridIoError::TooManyCells { .. })
    ));
    assert!(matches!(read_grid_file(&path), Err(GridIoError::Png(_))));
}

#[test]
fn bad_images_and_sidecars_are_refused_clearly() {
    let dir = crate::scratch_dir("png-bad");
    let rgb = dir.join("rgb.png");
    write_png(&rgb, png::ColorType::Rgb, png::BitDepth::Eight);
    std::fs::write(sidecar_path(&rgb), SIDECAR).unwrap();
    let err = read_grid_file(&rgb).unwrap_err();
    assert!(matches!(err, GridIoError::UnsupportedPng { .. }), "{err}");
    let lonely = dir.join("lonely.png");
    write_png(&lonely, png::ColorType::Grayscale, png::BitDepth::Sixteen);
    let _ = std::fs::remove_file(sidecar_path(&lonely));
    let msg = read_grid_file(&lonely).unwrap_err().to_string();
    assert!(
        msg.contains("lonely.png.toml") && msg.contains("cell_size"),
        "{msg}"
    );
    for (sidecar, needle) in [
        ("cell_size = 1.0\norigin_x = 0.0\norigin_y = 0.0\n", "scale"),
        (
            "cell_size = -1.0\norigin_x = 0.0\norigin_y = 0.0\nscale = 1.0\n",
            "cell sizes",
        ),
        (
            "cell_size = 1.0\norigin_x = 0.0\norigin_y = 0.0\nscale = 0.0\n",
            "scale",
        ),
        (
            "cell_size = 1.0\ncell_size_x = 1.0\norigin_x = 0.0\norigin_y = 0.0\nscale = 1.0\n",
            "either",
        ),
        (
            "cell_size = 1.0\norigin_x = 0.0\norigin_y = 0.0\nscale = 1.0\ncolour = 3\n",
            "colour",
        ),
    ] {
        std::fs::write(sidecar_path(&lonely), sidecar).unwrap();
        let err = read_grid_file(&lonely).unwrap_err();
        assert!(matches!(err, GridIoError::Sidecar { .. }), "{err}");
        assert!(err.to_string().contains(needle), "{err}");
    }
}

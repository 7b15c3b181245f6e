//! 16-bit (or 8-bit) greyscale PNG heightmaps with a TOML sidecar giving the georeferencing and
//! the height encoding: the image-DEM path (game engines, image editors and many simulators
//! write heightmaps this way).
//!
//! `site.png` is read with its sidecar `site.png.toml` (the PNG's full name plus `.toml`, like
//! GDAL's `site.png.aux.xml`):
//!
//! ```toml
//! cell_size = 0.5       # m between pixel centres (or cell_size_x and cell_size_y)
//! origin_x = 100.0      # x of the centre of the image's bottom-left (south-west) pixel, m
//! origin_y = 200.0      # y of that pixel's centre, m
//! scale = 0.001         # m per count: height = offset + scale · value
//! offset = -20.0        # m (default 0)
//! nodata = 0            # optional: the raw value of missing pixels
//! ```
//!
//! The image's first row is the northern row (image top = north, left = west). Values are the
//! PNG's samples (16-bit samples are big-endian, as the format stores them); colour, palette and
//! alpha images are refused. The image size is checked against [`ReadLimits::max_cells`] from the
//! header, before any pixel is decoded; rows are decoded one at a time (a [`Window`] keeps only its
//! rows and columns).

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

use super::limits::{open_bounded, read_to_string_bounded};
use super::window::Windowed;
use super::{GridIoError, ReadLimits, Window};
use crate::grid::{Grid, GridGeometry};

/// The sidecar of a PNG heightmap (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidecar {
    /// Distance between pixel centres, m (both axes), unless `cell_size_x`/`cell_size_y` are given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_size: Option<f64>,
    /// Distance between columns, m (with `cell_size_y`, instead of `cell_size`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_size_x: Option<f64>,
    /// Distance between rows, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_size_y: Option<f64>,
    /// x of the centre of the bottom-left (south-west) pixel, m.
    pub origin_x: f64,
    /// y of the centre of the bottom-left (south-west) pixel, m.
    pub origin_y: f64,
    /// Metres per count (height = offset + scale · value), non-zero.
    pub scale: f64,
    /// Metres added to every height.
    #[serde(default)]
    pub offset: f64,
    /// Raw value of missing pixels, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodata: Option<u16>,
}

/// The sidecar path of a PNG heightmap: its full name plus `.toml`.
pub fn sidecar_path(png: &Path) -> PathBuf {
    let mut name = png.as_os_str().to_owned();
    name.push(".toml");
    PathBuf::from(name)
}

impl Sidecar {
    /// Reads and checks `path` (TOML, at most `limits.max_bytes`).
    pub fn read(path: &Path, limits: &ReadLimits) -> Result<Sidecar, GridIoError> {
        let bad = |message: String| GridIoError::Sidecar {
            path: path.to_path_buf(),
            message,
        };
        let text = read_to_string_bounded(path, limits.max_bytes).map_err(|e| {
            match GridIoError::from_io(None, e) {
                GridIoError::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound => {
                    bad("not found: a PNG heightmap needs a sidecar giving cell_size, origin_x, origin_y, scale (and offset, nodata); see docs/reliability.md".into())
                }
                GridIoError::Io { source, .. } => bad(source.to_string()),
                other => other,
            }
        })?;
        let sidecar: Sidecar = toml::from_str(&text).map_err(|e| {
            bad(e
                .to_string()
                .lines()
                .collect::<Vec<_>>()
                .join(" ")
                .chars()
                .take(500)
                .collect())
        })?;
        sidecar.spacing().map_err(|m| bad(m.to_string()))?;
        if !(sidecar.scale.is_finite() && sidecar.scale != 0.0) {
            return Err(bad(format!(
                "scale = {} must be finite and non-zero (m per count)",
                crate::Num(sidecar.scale)
            )));
        }
        if !sidecar.offset.is_finite() {
            return Err(bad("offset must be finite (m)".into()));
        }
        Ok(sidecar)
    }

    /// (cell_size_x, cell_size_y), checked.
    fn spacing(&self) -> Result<(f64, f64), &'static str> {
        let (sx, sy) = match (self.cell_size, self.cell_size_x, self.cell_size_y) {
            (Some(c), None, None) => (c, c),
            (None, Some(x), Some(y)) => (x, y),
            (None, None, None) => return Err("give cell_size (or cell_size_x and cell_size_y)"),
            _ => return Err("give either cell_size or both cell_size_x and cell_size_y"),
        };
        if [sx, sy].iter().all(|v| v.is_finite() && *v > 0.0) {
            Ok((sx, sy))
        } else {
            Err("cell sizes must be finite and > 0 (m)")
        }
    }
}

/// Reads a PNG heightmap and its sidecar ([`sidecar_path`]) within the default [`ReadLimits`].
pub fn read_file(path: &Path) -> Result<Grid, GridIoError> {
    read_file_with(path, &ReadLimits::default())
}

/// Reads a PNG heightmap and its sidecar within `limits`.
pub fn read_file_with(path: &Path, limits: &ReadLimits) -> Result<Grid, GridIoError> {
    let sidecar = Sidecar::read(&sidecar_path(path), limits)?;
    let file = open_bounded(path, limits.max_bytes).map_err(GridIoError::io(None))?;
    read_with(BufReader::new(file), &sidecar, None, limits)
}

/// Reads the part of a PNG heightmap covering `window` (see [`Window`]) within `limits`.
pub fn read_file_window_with(
    path: &Path,
    window: &Window,
    limits: &ReadLimits,
) -> Result<Grid, GridIoError> {
    let sidecar = Sidecar::read(&sidecar_path(path), limits)?;
    let file = open_bounded(path, limits.max_bytes).map_err(GridIoError::io(None))?;
    read_with(BufReader::new(file), &sidecar, Some(window), limits)
}

/// Reads a PNG heightmap from `reader` with the georeferencing of `sidecar` (a checked one:
/// [`Sidecar::read`]), the whole image or the part covering `window`.
pub fn read_with<R: BufRead + Read>(
    reader: R,
    sidecar: &Sidecar,
    window: Option<&Window>,
    limits: &ReadLimits,
) -> Result<Grid, GridIoError> {
    if let Some(w) = window {
        w.check()?;
    }
    let (spacing_x, spacing_y) = sidecar.spacing().map_err(|m| GridIoError::Sidecar {
        path: PathBuf::from("<sidecar>"),
        message: m.into(),
    })?;
    let mut decoder = png::Decoder::new(reader);
    decoder.set_transformations(png::Transformations::IDENTITY);
    let mut reader = decoder.read_info()?;
    let info = reader.info();
    let (ncols, nrows) = (info.width as usize, info.height as usize);
    let depth = match (info.color_type, info.bit_depth) {
        (png::ColorType::Grayscale, png::BitDepth::Sixteen) => 2,
        (png::ColorType::Grayscale, png::BitDepth::Eight) => 1,
        (color, bits) => {
            return Err(GridIoError::UnsupportedPng {
                found: format!("{color:?} with {} bits per sample", bits as u8),
            });
        }
    };
    if window.is_none() {
        GridIoError::check_cells(ncols, nrows, limits)?;
    }
    let interlaced = info.interlaced;
    let full = GridGeometry {
        origin_x: sidecar.origin_x,
        origin_y: sidecar.origin_y,
        spacing_x,
        spacing_y,
        ncols,
        nrows,
    };
    full.validate()?;
    let Windowed {
        cols,
        rows,
        geometry,
        mut values,
    } = Windowed::new(&full, window, limits)?;
    let wcols = geometry.ncols;
    let height = |raw: u16| -> f64 {
        if sidecar.nodata == Some(raw) {
            f64::NAN
        } else {
            sidecar.offset + sidecar.scale * f64::from(raw)
        }
    };
    let mut store = |r: usize, data: &[u8]| -> Result<(), GridIoError> {
        // Image row r (0 = top = north) is grid row nrows − 1 − r.
        let j = nrows - 1 - r;
        if !rows.contains(&j) {
            return Ok(());
        }
        let row =
            data.get(cols.start * depth..cols.end * depth)
                .ok_or(GridIoError::UnsupportedPng {
                    found: format!("a row of {} bytes for {ncols} pixels", data.len()),
                })?;
        let base = (j - rows.start) * wcols;
        let out = values
            .get_mut(base..base + wcols)
            .expect("invariant: the window's rows fit its buffer");
        for (slot, sample) in out.iter_mut().zip(row.chunks_exact(depth)) {
            // One byte, or two big-endian bytes.
            let raw = sample
                .iter()
                .fold(0u16, |acc, &b| (acc << 8) | u16::from(b));
            *slot = height(raw);
        }
        Ok(())
    };
    if interlaced {
        // Adam7 rows come in passes: decode the whole frame (within the cell limit) instead.
        GridIoError::check_cells(ncols, nrows, limits)?;
        let mut buf = vec![0u8; reader.output_buffer_size()];
        let frame = reader.next_frame(&mut buf)?;
        for (r, line) in buf
            .chunks_exact(frame.line_size.max(1))
            .take(nrows)
            .enumerate()
        {
            store(r, line)?;
        }
    } else {
        for r in 0..nrows {
            let row = reader.next_row()?.ok_or(GridIoError::UnsupportedPng {
                found: format!("{r} rows of image data for a height of {nrows}"),
            })?;
            store(r, row.data())?;
        }
    }
    if values.iter().any(|v| v.is_infinite()) {
        return Err(GridIoError::InfiniteValue {
            location: "the sidecar's scale and offset".into(),
        });
    }
    Ok(Grid::new(geometry, values)?)
}

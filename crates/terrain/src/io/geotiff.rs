//! GeoTIFF rasters (single-band float32 / float64, or 8/16/32-bit integers) georeferenced by the ModelPixelScale and
//! ModelTiepoint tags, through the `tiff` crate.
//!
//! Raster row 0 is the northern row. With scale (Sx, Sy) and tiepoint raster (I, J) ↔ model
//! (X, Y), pixel (col, row) has its centre at x = X + (col + o − I)·Sx, y = Y − (row + o − J)·Sy,
//! where o = ½ for the default PixelIsArea raster type and o = 0 for PixelIsPoint
//! (GTRasterTypeGeoKey in the GeoKeyDirectory). Pixel centres become the grid's nodes. The GDAL
//! no-data tag (42113) is honoured; a NaN pixel without a NaN no-data declaration is an error.
//! Rotated rasters (ModelTransformation) are not supported.
//!
//! [`read_file_with`] refuses a raster of more than [`ReadLimits::max_cells`] pixels from its
//! header, before decoding (a small compressed file can expand to gigabytes), and caps the
//! decoder's buffers accordingly.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, Write};
use std::path::Path;

use tiff::decoder::{Decoder, DecodingResult, Limits};
use tiff::encoder::{TiffEncoder, colortype};
use tiff::tags::Tag;

use super::limits::read_bounded;
use super::{GridIoError, ReadLimits, flip_rows};
use crate::grid::{Grid, GridError, GridGeometry};

/// GTRasterTypeGeoKey.
const RASTER_TYPE_KEY: u16 = 1025;
/// RasterPixelIsPoint.
const PIXEL_IS_POINT: u16 = 2;

/// Reads a GeoTIFF file within the default [`ReadLimits`].
pub fn read_file(path: &Path) -> Result<Grid, GridIoError> {
    read_file_with(path, &ReadLimits::default())
}

/// Reads a GeoTIFF file within `limits`: a regular file larger than `max_bytes` is refused from
/// its size; anything else (a pipe, a device) is read into memory up to `max_bytes` (the decoder
/// needs to seek).
pub fn read_file_with(path: &Path, limits: &ReadLimits) -> Result<Grid, GridIoError> {
    let meta = std::fs::metadata(path).map_err(GridIoError::io(None))?;
    if meta.is_file() {
        if meta.len() > limits.max_bytes {
            return Err(GridIoError::InputTooLarge(super::InputTooLarge {
                limit: limits.max_bytes,
            }));
        }
        let file = File::open(path).map_err(GridIoError::io(None))?;
        read_with(BufReader::new(file), limits)
    } else {
        let bytes = read_bounded(path, limits.max_bytes).map_err(GridIoError::io(None))?;
        read_with(std::io::Cursor::new(bytes), limits)
    }
}

fn bad(tag: &'static str, message: impl Into<String>) -> GridIoError {
    GridIoError::BadTag {
        tag,
        message: message.into(),
    }
}

/// Reads a single-band GeoTIFF within the default [`ReadLimits`]. See the [module docs](self).
pub fn read<R: Read + Seek>(reader: R) -> Result<Grid, GridIoError> {
    read_with(reader, &ReadLimits::default())
}

/// [`read`], refusing rasters of more than `limits.max_cells` pixels before decoding.
pub fn read_with<R: Read + Seek>(reader: R, limits: &ReadLimits) -> Result<Grid, GridIoError> {
    let mut decoder_limits = Limits::default();
    // 8 bytes per sample at most (float64); a little slack for the decoder's own rounding.
    let budget = limits.max_cells.saturating_mul(8).saturating_add(1 << 16);
    decoder_limits.decoding_buffer_size = budget;
    decoder_limits.intermediate_buffer_size = budget.min(decoder_limits.intermediate_buffer_size);
    let mut dec = Decoder::new(reader)?.with_limits(decoder_limits);
    let (width, height) = dec.dimensions()?;
    let (ncols, nrows) = (width as usize, height as usize);
    GridIoError::check_cells(ncols, nrows, limits)?;
    let scale = dec
        .find_tag(Tag::ModelPixelScaleTag)?
        .ok_or(GridIoError::MissingTag {
            tag: "ModelPixelScale",
        })?
        .into_f64_vec()?;
    let tie = dec
        .find_tag(Tag::ModelTiepointTag)?
        .ok_or(GridIoError::MissingTag {
            tag: "ModelTiepoint",
        })?
        .into_f64_vec()?;
    let (&[sx, sy, ..], &[ti, tj, _, tx, ty, ..]) = (scale.as_slice(), tie.as_slice()) else {
        return Err(bad(
            "ModelPixelScale/ModelTiepoint",
            "expected ≥ 2 scales and ≥ 6 tiepoint values",
        ));
    };
    for (field, value) in [("ScaleX", sx), ("ScaleY", sy)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(GridIoError::NonPositiveSpacing {
                location: "tag ModelPixelScale".into(),
                field: field.into(),
                value,
            });
        }
    }
    let mut offset = 0.5;
    if let Some(keys) = dec.find_tag(Tag::GeoKeyDirectoryTag)? {
        let keys = keys.into_u16_vec()?;
        for k in keys.get(4..).unwrap_or(&[]).chunks_exact(4) {
            if let &[id, 0, 1, value] = k
                && id == RASTER_TYPE_KEY
                && value == PIXEL_IS_POINT
            {
                offset = 0.0;
            }
        }
    }
    let nodata = match dec.find_tag(Tag::GdalNodata)? {
        None => None,
        Some(v) => {
            let s = v.into_string()?;
            let s = s.trim_matches(|c: char| c == '\0' || c.is_whitespace());
            Some(
                s.parse::<f64>()
                    .map_err(|_| bad("GDAL_NODATA", format!("`{s}` is not a number")))?,
            )
        }
    };
    let mut values: Vec<f64> = match dec.read_image()? {
        DecodingResult::F64(v) => v,
        DecodingResult::F32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U8(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U16(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::I32(v) => v.into_iter().map(f64::from).collect(),
        DecodingResult::U32(v) => v.into_iter().map(f64::from).collect(),
        other => {
            let name = format!("{other:?}");
            return Err(GridIoError::UnsupportedSampleType {
                found: name.split('(').next().unwrap_or("?").to_string(),
            });
        }
    };
    let expected = ncols
        .checked_mul(nrows)
        .ok_or(GridError::TooLarge { ncols, nrows })?;
    if values.len() != expected {
        return Err(GridIoError::UnsupportedSampleType {
            found: format!(
                "{} samples for {ncols}×{nrows} pixels (multi-band?)",
                values.len()
            ),
        });
    }
    for (k, v) in values.iter_mut().enumerate() {
        let declared = nodata.is_some_and(|nd| *v == nd || (v.is_nan() && nd.is_nan()));
        if declared {
            *v = f64::NAN;
        } else if !v.is_finite() {
            let location = format!(
                "pixel ({}, {}) (row 0 = north)",
                k % ncols.max(1),
                k / ncols.max(1)
            );
            return Err(if v.is_nan() {
                GridIoError::UndeclaredNan { location }
            } else {
                GridIoError::InfiniteValue { location }
            });
        }
    }
    flip_rows(&mut values, ncols);
    let geometry = GridGeometry {
        origin_x: tx + (offset - ti) * sx,
        origin_y: ty - ((nrows as f64 - 1.0) + offset - tj) * sy,
        spacing_x: sx,
        spacing_y: sy,
        ncols,
        nrows,
    };
    Ok(Grid::new(geometry, values)?)
}

/// Writes `grid` as a float64 GeoTIFF (PixelIsArea; rows north to south). If the grid has no-data
/// nodes the GDAL no-data tag is set to `nan`. [`read`] gives back the same heights bit for bit
/// (the origin up to a rounding error: it is stored as a pixel corner).
pub fn write<W: Write + Seek>(grid: &Grid, writer: W) -> Result<(), GridIoError> {
    let g = grid.geometry();
    let too_large = || {
        GridIoError::Grid(GridError::TooLarge {
            ncols: g.ncols,
            nrows: g.nrows,
        })
    };
    let width = u32::try_from(g.ncols).map_err(|_| too_large())?;
    let height = u32::try_from(g.nrows).map_err(|_| too_large())?;
    let mut enc = TiffEncoder::new(writer)?;
    let mut image = enc.new_image::<colortype::Gray64Float>(width, height)?;
    let top = g.origin_y + (g.nrows as f64 - 1.0) * g.spacing_y;
    {
        let d = image.encoder();
        d.write_tag(
            Tag::ModelPixelScaleTag,
            &[g.spacing_x, g.spacing_y, 0.0][..],
        )?;
        d.write_tag(
            Tag::ModelTiepointTag,
            &[
                0.0,
                0.0,
                0.0,
                g.origin_x - 0.5 * g.spacing_x,
                top + 0.5 * g.spacing_y,
                0.0,
            ][..],
        )?;
        // GeoKeyDirectory v1.1.0 with one key: GTRasterTypeGeoKey = RasterPixelIsArea.
        d.write_tag(
            Tag::GeoKeyDirectoryTag,
            &[1u16, 1, 0, 1, RASTER_TYPE_KEY, 0, 1, 1][..],
        )?;
        if grid.no_data_count() > 0 {
            d.write_tag(Tag::GdalNodata, "nan")?;
        }
    }
    image.rows_per_strip(1)?;
    for row in grid.heights().chunks_exact(g.ncols).rev() {
        image.write_strip(row)?;
    }
    image.finish()?;
    Ok(())
}

/// Writes `grid` to a GeoTIFF file; see [`write()`].
pub fn write_file(grid: &Grid, path: &Path) -> Result<(), GridIoError> {
    let file = File::create(path).map_err(GridIoError::io(None))?;
    let mut w = BufWriter::new(file);
    write(grid, &mut w)?;
    w.flush().map_err(GridIoError::io(None))
}

//! GeoTIFF rasters (single band of float32 / float64 or 8/16/32-bit integers), as GDAL and other
//! GIS tools write them, through the `tiff` crate: stripped or tiled; uncompressed, LZW, Deflate
//! (with the horizontal and floating-point predictors) or PackBits; little- or big-endian.
//!
//! # Georeferencing
//! A raster pixel (col, row) (row 0 = the file's first row) has its centre at raster coordinates
//! (col + o, row + o), with o = ½ for the default PixelIsArea raster type and o = 0 for
//! PixelIsPoint (GTRasterTypeGeoKey in the GeoKeyDirectory). Raster coordinates (i, j) map to the
//! world by either
//! - ModelPixelScale (Sx, Sy) and ModelTiepoint raster (I, J) ↔ model (X, Y):
//!   x = X + (i − I)·Sx, y = Y − (j − J)·Sy, with Sx, Sy > 0 (a negative Sy is ambiguous — the
//!   GeoTIFF specification makes it south-up, GDAL reads it as north-up — and is refused); or
//! - ModelTransformation (a 4 × 4 matrix, row-major, first rows [a b 0 c] and [d e 0 f]):
//!   x = a·i + b·j + c, y = d·i + e·j + f. Rotated or sheared rasters (b or d ≠ 0) are refused
//!   ([`GridIoError::RotatedRaster`]): resample them with `gdalwarp`.
//!
//! Pixel centres become the grid's nodes, whatever the raster's orientation (north-up rows are
//! flipped, south-up are not; a mirrored x axis is flipped too).
//!
//! # Values
//! The GDAL no-data tag (42113) is honoured, compared in the band's own type as GDAL does (a
//! float32 band with no-data "-9999.9" matches the float32 value nearest −9999.9); a NaN pixel
//! without a NaN no-data declaration is an error. GDAL's scale and offset (the GDAL_METADATA tag
//! 42112, `gdal_translate -a_scale/-a_offset`) are applied: height = offset + scale·value.
//!
//! # Bounds
//! [`read_file_with`] refuses a raster of more than [`ReadLimits::max_cells`] pixels from its
//! header, before decoding (a small compressed file can expand to gigabytes), and decodes one
//! strip or tile at a time into the grid (no intermediate copy of the raster).
//! [`read_file_window_with`] loads a [`Window`]: only the strips or tiles it touches are decoded,
//! the cell limit applies to the window, and a regular file of any size may be used.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, Write};
use std::ops::Range;
use std::path::Path;

use tiff::ColorType;
use tiff::decoder::{ChunkType, Decoder, DecodingResult, Limits};
use tiff::encoder::{TiffEncoder, colortype};
use tiff::tags::Tag;

use super::limits::read_bounded;
use super::window::Windowed;
use super::{GridIoError, ReadLimits, Window};
use crate::grid::{Grid, GridError, GridGeometry};

/// GTRasterTypeGeoKey.
const RASTER_TYPE_KEY: u16 = 1025;
/// RasterPixelIsPoint.
const PIXEL_IS_POINT: u16 = 2;
/// Pixels of a strip or tile always accepted, whatever [`ReadLimits::max_cells`].
const MIN_CHUNK_PIXELS: u64 = 1 << 16;
/// GDAL's metadata tag (XML: scale, offset, …).
const GDAL_METADATA_TAG: u16 = 42112;

/// Reads a GeoTIFF file within the default [`ReadLimits`].
pub fn read_file(path: &Path) -> Result<Grid, GridIoError> {
    read_file_with(path, &ReadLimits::default())
}

/// Reads a GeoTIFF file within `limits`: a regular file larger than `max_bytes` is refused from
/// its size; anything else (a pipe, a device) is read into memory up to `max_bytes` (the decoder
/// needs to seek).
pub fn read_file_with(path: &Path, limits: &ReadLimits) -> Result<Grid, GridIoError> {
    read_file_impl(path, None, limits)
}

/// Reads the part of a GeoTIFF file covering `window` (see [`Window`] for the margin), within
/// `limits`: the window must hold at most `limits.max_cells` nodes; a regular file is not
/// size-limited (only the strips or tiles of the window are read), anything else is read into
/// memory up to `limits.max_bytes`.
pub fn read_file_window_with(
    path: &Path,
    window: &Window,
    limits: &ReadLimits,
) -> Result<Grid, GridIoError> {
    read_file_impl(path, Some(window), limits)
}

fn read_file_impl(
    path: &Path,
    window: Option<&Window>,
    limits: &ReadLimits,
) -> Result<Grid, GridIoError> {
    let meta = std::fs::metadata(path).map_err(GridIoError::io(None))?;
    if meta.is_file() {
        if window.is_none() && meta.len() > limits.max_bytes {
            return Err(GridIoError::InputTooLarge(super::InputTooLarge {
                limit: limits.max_bytes,
            }));
        }
        let file = File::open(path).map_err(GridIoError::io(None))?;
        read_impl(BufReader::new(file), window, limits)
    } else {
        let bytes = read_bounded(path, limits.max_bytes).map_err(GridIoError::io(None))?;
        read_impl(std::io::Cursor::new(bytes), window, limits)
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
    read_impl(reader, None, limits)
}

/// [`read`] of the part covering `window` (at most `limits.max_cells` nodes).
pub fn read_window_with<R: Read + Seek>(
    reader: R,
    window: &Window,
    limits: &ReadLimits,
) -> Result<Grid, GridIoError> {
    read_impl(reader, Some(window), limits)
}

/// Axis-aligned raster → world map x = a·i + c, y = e·j + f (raster coordinates i, j; the
/// rotation terms b, d are 0).
#[derive(Debug, Clone, Copy)]
struct Affine {
    a: f64,
    c: f64,
    e: f64,
    f: f64,
}

fn affine<R: Read + Seek>(dec: &mut Decoder<R>) -> Result<Affine, GridIoError> {
    let scale = dec.find_tag(Tag::ModelPixelScaleTag)?;
    let tie = dec.find_tag(Tag::ModelTiepointTag)?;
    let matrix = dec.find_tag(Tag::ModelTransformationTag)?;
    match (scale, tie, matrix) {
        (Some(scale), Some(tie), _) => {
            let (scale, tie) = (scale.into_f64_vec()?, tie.into_f64_vec()?);
            let (&[sx, sy, ..], &[ti, tj, _, tx, ty, ..]) = (scale.as_slice(), tie.as_slice())
            else {
                return Err(bad(
                    "ModelPixelScale/ModelTiepoint",
                    "expected ≥ 2 scales and ≥ 6 tiepoint values",
                ));
            };
            for (field, value) in [("ScaleX", sx), ("ScaleY", sy)] {
                // A negative ScaleY is ambiguous (the GeoTIFF specification makes it south-up,
                // GDAL reads it as north-up by default): refused rather than guessed.
                if !(value.is_finite() && value > 0.0) {
                    return Err(GridIoError::NonPositiveSpacing {
                        location: "tag ModelPixelScale".into(),
                        field: field.into(),
                        value,
                    });
                }
            }
            Ok(Affine {
                a: sx,
                c: tx - ti * sx,
                e: -sy,
                f: ty + tj * sy,
            })
        }
        (_, _, Some(m)) => {
            let m = m.into_f64_vec()?;
            let &[a, b, _, c, d, e, _, f, ..] = m.as_slice() else {
                return Err(bad("ModelTransformation", "expected 16 values"));
            };
            if ![a, b, c, d, e, f].iter().all(|v| v.is_finite()) {
                return Err(bad("ModelTransformation", "a term is not finite"));
            }
            if b != 0.0 || d != 0.0 {
                return Err(GridIoError::RotatedRaster { b, d });
            }
            for (field, value) in [("a (x per column)", a), ("e (y per row)", e)] {
                if value == 0.0 {
                    return Err(GridIoError::NonPositiveSpacing {
                        location: "tag ModelTransformation".into(),
                        field: field.into(),
                        value,
                    });
                }
            }
            Ok(Affine { a, c, e, f })
        }
        (None, _, None) => Err(GridIoError::MissingTag {
            tag: "ModelPixelScale",
        }),
        (Some(_), None, None) => Err(GridIoError::MissingTag {
            tag: "ModelTiepoint",
        }),
    }
}

/// GDAL's `<Item name="SCALE" …>v</Item>` / `OFFSET` of band 0 in the GDAL_METADATA XML. A
/// targeted scan of GDAL's fixed, flat layout (an XML parser dependency for two numbers is not
/// worth it); an item that is present but not a number is an error.
fn gdal_scale_offset(xml: &str) -> Result<(f64, f64), GridIoError> {
    let item = |role: &str, default: f64| -> Result<f64, GridIoError> {
        let needle = format!("role=\"{role}\"");
        for piece in xml.split("<Item").skip(1) {
            let Some((attrs, rest)) = piece.split_once('>') else {
                continue;
            };
            let band0 = !attrs.contains("sample=") || attrs.contains("sample=\"0\"");
            if attrs.contains(&needle) && band0 {
                let text = rest.split('<').next().unwrap_or("").trim();
                return match text.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(bad(
                        "GDAL_METADATA",
                        format!(
                            "{role} `{}` is not a finite number",
                            text.chars().take(32).collect::<String>()
                        ),
                    )),
                };
            }
        }
        Ok(default)
    };
    let scale = item("scale", 1.0)?;
    if scale == 0.0 {
        return Err(bad("GDAL_METADATA", "scale 0 would flatten every height"));
    }
    Ok((scale, item("offset", 0.0)?))
}

fn read_impl<R: Read + Seek>(
    reader: R,
    window: Option<&Window>,
    limits: &ReadLimits,
) -> Result<Grid, GridIoError> {
    if let Some(w) = window {
        w.check()?;
    }
    let mut decoder_limits = Limits::default();
    // 8 bytes per sample at most (float64); a little slack for the decoder's own rounding.
    let budget = limits.max_cells.saturating_mul(8).saturating_add(1 << 16);
    decoder_limits.decoding_buffer_size = budget;
    decoder_limits.intermediate_buffer_size = budget.min(decoder_limits.intermediate_buffer_size);
    let mut dec = Decoder::new(reader)?.with_limits(decoder_limits);
    let (width, height) = dec.dimensions()?;
    let (ncols, nrows) = (width as usize, height as usize);
    if window.is_none() {
        GridIoError::check_cells(ncols, nrows, limits)?;
    }
    let samples = match dec.find_tag(Tag::SamplesPerPixel)? {
        Some(v) => v.into_u16()?,
        None => 1,
    };
    match dec.colortype()? {
        ColorType::Gray(_) if samples == 1 => {}
        other => {
            return Err(GridIoError::UnsupportedSampleType {
                found: format!("{other:?} with {samples} samples per pixel (multi-band?)"),
            });
        }
    }
    let t = affine(&mut dec)?;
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
    let (scale, add) = match dec.find_tag(Tag::Unknown(GDAL_METADATA_TAG))? {
        None => (1.0, 0.0),
        Some(v) => gdal_scale_offset(&v.into_string()?)?,
    };
    // Nodes: column i west to east, row j south to north.
    let flip_x = t.a < 0.0;
    let flip_y = t.e < 0.0; // north-up: raster row 0 is the northern row
    let col_of = |i: usize| if flip_x { ncols - 1 - i } else { i };
    let row_of = |j: usize| if flip_y { nrows - 1 - j } else { j };
    let full = GridGeometry {
        origin_x: t.a * (col_of(0) as f64 + offset) + t.c,
        origin_y: t.e * (row_of(0) as f64 + offset) + t.f,
        spacing_x: t.a.abs(),
        spacing_y: t.e.abs(),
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
    let cells = values.len();
    // The raster's pixel ranges of the window.
    let raster_cols = if flip_x {
        ncols - cols.end..ncols - cols.start
    } else {
        cols.clone()
    };
    let raster_rows = if flip_y {
        nrows - rows.end..nrows - rows.start
    } else {
        rows.clone()
    };
    let sink = Sink {
        nodata,
        scale,
        add,
        ncols,
        nrows,
        flip_x,
        flip_y,
        cols,
        rows,
    };
    let written = decode_chunks(
        &mut dec,
        &raster_cols,
        &raster_rows,
        limits,
        &sink,
        &mut values,
    )?;
    if written != cells {
        return Err(bad(
            "StripOffsets/TileOffsets",
            format!("the strips or tiles cover {written} of the {cells} pixels"),
        ));
    }
    Ok(Grid::new(geometry, values)?)
}

/// Where decoded pixels go: value conversion and the raster → window mapping.
struct Sink {
    nodata: Option<f64>,
    scale: f64,
    add: f64,
    ncols: usize,
    nrows: usize,
    flip_x: bool,
    flip_y: bool,
    cols: Range<usize>,
    rows: Range<usize>,
}

impl Sink {
    /// Stores raster pixel (`col`, `row`)'s `raw` value (`f32_nodata`: compare the no-data value
    /// in float32, the band's type).
    fn put(
        &self,
        values: &mut [f64],
        col: usize,
        row: usize,
        raw: f64,
        f32_band: bool,
    ) -> Result<(), GridIoError> {
        let declared = self.nodata.is_some_and(|nd| {
            if f32_band {
                (raw as f32) == (nd as f32) || (raw.is_nan() && nd.is_nan())
            } else {
                raw == nd || (raw.is_nan() && nd.is_nan())
            }
        });
        let v = if declared {
            f64::NAN
        } else {
            let v = if self.scale == 1.0 && self.add == 0.0 {
                raw
            } else {
                self.add + self.scale * raw
            };
            if !v.is_finite() {
                let location = format!("pixel ({col}, {row}) (row 0 = the file's first row)");
                return Err(if raw.is_nan() {
                    GridIoError::UndeclaredNan { location }
                } else {
                    GridIoError::InfiniteValue { location }
                });
            }
            v
        };
        let i = if self.flip_x {
            self.ncols - 1 - col
        } else {
            col
        };
        let j = if self.flip_y {
            self.nrows - 1 - row
        } else {
            row
        };
        let k = (j - self.rows.start) * self.cols.len() + (i - self.cols.start);
        if let Some(slot) = values.get_mut(k) {
            *slot = v;
        }
        Ok(())
    }
}

/// Decodes the strips or tiles meeting raster columns `rc` × rows `rr` into `values`; returns
/// the number of pixels stored.
fn decode_chunks<R: Read + Seek>(
    dec: &mut Decoder<R>,
    rc: &Range<usize>,
    rr: &Range<usize>,
    limits: &ReadLimits,
    sink: &Sink,
    values: &mut [f64],
) -> Result<usize, GridIoError> {
    let (width, height) = (sink.ncols as u64, sink.nrows as u64);
    // Chunk size from the tags (the decoder's own accessor panics on malformed files).
    let (cw, ch) = match dec.get_chunk_type() {
        ChunkType::Strip => {
            let rps = match dec.find_tag(Tag::RowsPerStrip)? {
                Some(v) => v.into_u64()?,
                None => height,
            };
            (width, rps.clamp(1, height.max(1)))
        }
        ChunkType::Tile => (
            dec.get_tag_u64(Tag::TileWidth)?,
            dec.get_tag_u64(Tag::TileLength)?,
        ),
    };
    if cw == 0 || ch == 0 {
        return Err(bad(
            "RowsPerStrip/TileWidth/TileLength",
            "a chunk size is 0",
        ));
    }
    // A chunk's decoded buffer is bounded too (a 64 Ki-pixel chunk is always allowed, so a small
    // window of an ordinary tiled file fits a small cell limit).
    if cw.saturating_mul(ch) > (limits.max_cells as u64).max(MIN_CHUNK_PIXELS) {
        return Err(GridIoError::ChunkTooLarge {
            width: cw,
            height: ch,
            limit: limits.max_cells,
        });
    }
    let across = width.div_ceil(cw);
    let (c0, c1) = (rc.start as u64 / cw, (rc.end as u64).div_ceil(cw));
    let (r0, r1) = (rr.start as u64 / ch, (rr.end as u64).div_ceil(ch));
    let mut written = 0usize;
    for tr in r0..r1 {
        for tc in c0..c1 {
            let index = u32::try_from(tr * across + tc)
                .map_err(|_| bad("TileOffsets", "too many tiles"))?;
            let x0 = tc * cw;
            let y0 = tr * ch;
            let dw = cw.min(width - x0) as usize;
            let dh = ch.min(height - y0) as usize;
            let chunk = dec.read_chunk(index)?;
            let (x0, y0) = (x0 as usize, y0 as usize);
            let mut store = |k: usize, raw: f64, f32_band: bool| -> Result<(), GridIoError> {
                let (col, row) = (x0 + k % dw, y0 + k / dw);
                if rc.contains(&col) && rr.contains(&row) {
                    sink.put(values, col, row, raw, f32_band)?;
                    written += 1;
                }
                Ok(())
            };
            let n = match &chunk {
                DecodingResult::U8(v) => v.len(),
                DecodingResult::I8(v) => v.len(),
                DecodingResult::U16(v) => v.len(),
                DecodingResult::I16(v) => v.len(),
                DecodingResult::U32(v) => v.len(),
                DecodingResult::I32(v) => v.len(),
                DecodingResult::F32(v) => v.len(),
                DecodingResult::F64(v) => v.len(),
                other => {
                    let name = format!("{other:?}");
                    return Err(GridIoError::UnsupportedSampleType {
                        found: name.split('(').next().unwrap_or("?").to_string(),
                    });
                }
            };
            if n != dw * dh {
                return Err(bad(
                    "StripByteCounts/TileByteCounts",
                    format!("chunk {index} decodes to {n} samples, not {dw} × {dh}"),
                ));
            }
            match &chunk {
                DecodingResult::U8(v) => {
                    for (k, &x) in v.iter().enumerate() {
                        store(k, f64::from(x), false)?;
                    }
                }
                DecodingResult::I8(v) => {
                    for (k, &x) in v.iter().enumerate() {
                        store(k, f64::from(x), false)?;
                    }
                }
                DecodingResult::U16(v) => {
                    for (k, &x) in v.iter().enumerate() {
                        store(k, f64::from(x), false)?;
                    }
                }
                DecodingResult::I16(v) => {
                    for (k, &x) in v.iter().enumerate() {
                        store(k, f64::from(x), false)?;
                    }
                }
                DecodingResult::U32(v) => {
                    for (k, &x) in v.iter().enumerate() {
                        store(k, f64::from(x), false)?;
                    }
                }
                DecodingResult::I32(v) => {
                    for (k, &x) in v.iter().enumerate() {
                        store(k, f64::from(x), false)?;
                    }
                }
                DecodingResult::F32(v) => {
                    for (k, &x) in v.iter().enumerate() {
                        store(k, f64::from(x), true)?;
                    }
                }
                DecodingResult::F64(v) => {
                    for (k, &x) in v.iter().enumerate() {
                        store(k, x, false)?;
                    }
                }
                _ => {}
            }
        }
    }
    Ok(written)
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

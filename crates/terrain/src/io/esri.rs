//! ESRI ASCII grids (`.asc`, "AAIGrid").
//!
//! ```text
//! ncols         4
//! nrows         3
//! xllcorner     100.0        (or xllcenter)
//! yllcorner     200.0        (or yllcenter)
//! cellsize      0.5          (or dx / dy, GDAL's extension for non-square cells)
//! NODATA_value  -9999        (optional)
//! 1.0 2.0 3.0 4.0            <- first data row: the NORTHERN row (largest y)
//! ...                        <- last data row: the southern row (smallest y)
//! ```
//!
//! Keys are case-insensitive and may come in any order. Each value is a cell, and the grid's
//! nodes are the cell centres: with corner registration (`xllcorner`) the south-west node is at
//! (xllcorner + cellsize/2, yllcorner + cellsize/2); with centre registration (`xllcenter`) it is at
//! (xllcenter, yllcenter). Values equal to `NODATA_value` become no-data nodes. A row may be
//! wrapped over several lines, but every row must end at a line break: a row boundary in the
//! middle of a line ([`GridIoError::RaggedRows`]) means ncols does not match the data (most often
//! ncols and nrows swapped), and the total count must be ncols·nrows. A file whose every line
//! holds nrows values on ncols lines is refused as swapped ([`GridIoError::SwappedCounts`]).
//!
//! The reader streams the file through a [`BufRead`] line by line and stores each value once;
//! [`read_file_with`] bounds the bytes read and the grid size ([`ReadLimits`]) before any height
//! is stored.

use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::Path;

use super::limits::open_bounded;
use super::window::Windowed;
use super::{GridIoError, ReadLimits, Window};
use crate::grid::{Grid, GridGeometry};

/// Where the header's lower-left coordinates point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Registration {
    /// `xllcorner`/`yllcorner`: the outer corner of the south-west cell.
    #[default]
    Corner,
    /// `xllcenter`/`yllcenter`: the centre of the south-west cell (= the south-west node).
    Centre,
}

/// Options for [`write()`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WriteOptions {
    /// Header registration to write.
    pub registration: Registration,
    /// Value written for no-data nodes (must be finite and differ from every real height).
    pub nodata_value: f64,
}

impl Default for WriteOptions {
    fn default() -> Self {
        WriteOptions {
            registration: Registration::Corner,
            nodata_value: -9999.0,
        }
    }
}

/// Reads an ESRI ASCII grid file (buffered, streamed) within the default [`ReadLimits`].
pub fn read_file(path: &Path) -> Result<Grid, GridIoError> {
    read_file_with(path, &ReadLimits::default())
}

/// Reads an ESRI ASCII grid file within `limits` (file size, grid size).
pub fn read_file_with(path: &Path, limits: &ReadLimits) -> Result<Grid, GridIoError> {
    let file = open_bounded(path, limits.max_bytes).map_err(GridIoError::io(None))?;
    read_with(BufReader::with_capacity(1 << 16, file), limits)
}

/// Reads the part of an ESRI ASCII grid file covering `window` (see [`Window`] for the margin):
/// the whole file is parsed and checked (within `limits.max_bytes`), only the window's values
/// are kept (at most `limits.max_cells`).
pub fn read_file_window_with(
    path: &Path,
    window: &Window,
    limits: &ReadLimits,
) -> Result<Grid, GridIoError> {
    let file = open_bounded(path, limits.max_bytes).map_err(GridIoError::io(None))?;
    read_window_with(BufReader::with_capacity(1 << 16, file), window, limits)
}

#[derive(Default)]
struct Header {
    ncols: Option<usize>,
    nrows: Option<usize>,
    xll: Option<(f64, Registration)>,
    yll: Option<(f64, Registration)>,
    cellsize: Option<f64>,
    dx: Option<f64>,
    dy: Option<f64>,
    nodata: Option<f64>,
}

fn truncate(token: &str) -> String {
    token.chars().take(32).collect()
}

/// Whether a line's first token starts the data section (a number, or nan/inf).
fn is_data(token: &str) -> bool {
    let lower = token.to_ascii_lowercase();
    token.starts_with(|c: char| c.is_ascii_digit() || c == '-' || c == '+' || c == '.')
        || lower.starts_with("nan")
        || lower.starts_with("inf")
}

fn parse_header_line(h: &mut Header, line_no: usize, line: &str) -> Result<(), GridIoError> {
    let mut it = line.split_ascii_whitespace();
    let (Some(key), Some(value), None) = (it.next(), it.next(), it.next()) else {
        return Err(GridIoError::BadHeader {
            line: line_no,
            message: format!(
                "expected `<key> <value>`, found `{}`",
                truncate(line.trim())
            ),
        });
    };
    let lower = key.to_ascii_lowercase();
    let num = |v: &str| {
        v.parse::<f64>().map_err(|_| GridIoError::BadHeader {
            line: line_no,
            message: format!("value `{}` of `{key}` is not a number", truncate(v)),
        })
    };
    let count = |v: &str| {
        v.parse::<usize>().map_err(|_| GridIoError::BadHeader {
            line: line_no,
            message: format!(
                "value `{}` of `{key}` is not a non-negative integer",
                truncate(v)
            ),
        })
    };
    let dup = || GridIoError::DuplicateField {
        line: line_no,
        field: key.to_string(),
    };
    fn set<T>(
        slot: &mut Option<T>,
        v: T,
        dup: impl FnOnce() -> GridIoError,
    ) -> Result<(), GridIoError> {
        if slot.is_some() {
            return Err(dup());
        }
        *slot = Some(v);
        Ok(())
    }
    match lower.as_str() {
        "ncols" => set(&mut h.ncols, count(value)?, dup),
        "nrows" => set(&mut h.nrows, count(value)?, dup),
        "xllcorner" => set(&mut h.xll, (num(value)?, Registration::Corner), dup),
        "xllcenter" | "xllcentre" => set(&mut h.xll, (num(value)?, Registration::Centre), dup),
        "yllcorner" => set(&mut h.yll, (num(value)?, Registration::Corner), dup),
        "yllcenter" | "yllcentre" => set(&mut h.yll, (num(value)?, Registration::Centre), dup),
        "cellsize" => set(&mut h.cellsize, num(value)?, dup),
        "dx" => set(&mut h.dx, num(value)?, dup),
        "dy" => set(&mut h.dy, num(value)?, dup),
        "nodata_value" => set(&mut h.nodata, num(value)?, dup),
        _ => Err(GridIoError::BadHeader {
            line: line_no,
            message: format!(
                "unknown key `{}`; expected ncols, nrows, xllcorner/xllcenter, yllcorner/yllcenter, cellsize (or dx, dy), NODATA_value",
                truncate(key)
            ),
        }),
    }
}

fn positive(line: usize, field: &str, value: f64) -> Result<f64, GridIoError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(GridIoError::NonPositiveSpacing {
            location: format!("line {line}"),
            field: field.to_string(),
            value,
        })
    }
}

/// Reads an ESRI ASCII grid from a buffered reader. See the [module docs](self) for the format.
///
/// Errors name the line: [`GridIoError::BadHeader`], [`GridIoError::MissingField`],
/// [`GridIoError::DuplicateField`], [`GridIoError::NonPositiveSpacing`],
/// [`GridIoError::JunkToken`], [`GridIoError::UndeclaredNan`], [`GridIoError::InfiniteValue`],
/// [`GridIoError::TooFewValues`], [`GridIoError::TooManyValues`], [`GridIoError::RaggedRows`].
pub fn read<R: BufRead>(reader: R) -> Result<Grid, GridIoError> {
    read_with(reader, &ReadLimits::default())
}

/// [`read`] refusing grids larger than `limits.max_cells` before storing any height (the byte
/// bound is the caller's reader: see [`read_file_with`]).
pub fn read_with<R: BufRead>(reader: R, limits: &ReadLimits) -> Result<Grid, GridIoError> {
    read_impl(reader, None, limits)
}

/// [`read`] keeping only the part covering `window` (at most `limits.max_cells` nodes).
pub fn read_window_with<R: BufRead>(
    reader: R,
    window: &Window,
    limits: &ReadLimits,
) -> Result<Grid, GridIoError> {
    read_impl(reader, Some(window), limits)
}

fn read_impl<R: BufRead>(
    mut reader: R,
    window: Option<&Window>,
    limits: &ReadLimits,
) -> Result<Grid, GridIoError> {
    if let Some(w) = window {
        w.check()?;
    }
    let mut h = Header::default();
    let mut buf = String::new();
    let mut line_no = 0usize;
    let mut header_lines: Vec<(usize, &'static str)> = Vec::new();
    // Header: until the first data line (kept in `buf`).
    let mut eof = false;
    loop {
        buf.clear();
        line_no += 1;
        if reader
            .read_line(&mut buf)
            .map_err(GridIoError::io(Some(line_no)))?
            == 0
        {
            eof = true;
            break;
        }
        let Some(first) = buf.split_ascii_whitespace().next() else {
            continue;
        };
        if is_data(first) {
            break;
        }
        parse_header_line(&mut h, line_no, &buf)?;
        if first.eq_ignore_ascii_case("cellsize") {
            header_lines.push((line_no, "cellsize"));
        } else if first.eq_ignore_ascii_case("dx") {
            header_lines.push((line_no, "dx"));
        } else if first.eq_ignore_ascii_case("dy") {
            header_lines.push((line_no, "dy"));
        }
    }
    let line_of = |f: &str| {
        header_lines
            .iter()
            .find(|(_, n)| *n == f)
            .map_or(0, |(l, _)| *l)
    };
    let ncols = h
        .ncols
        .ok_or(GridIoError::MissingField { field: "ncols" })?;
    let nrows = h
        .nrows
        .ok_or(GridIoError::MissingField { field: "nrows" })?;
    let (xll, xreg) = h.xll.ok_or(GridIoError::MissingField {
        field: "xllcorner/xllcenter",
    })?;
    let (yll, yreg) = h.yll.ok_or(GridIoError::MissingField {
        field: "yllcorner/yllcenter",
    })?;
    let (sx, sy) = match (h.cellsize, h.dx, h.dy) {
        (Some(c), None, None) => {
            let c = positive(line_of("cellsize"), "cellsize", c)?;
            (c, c)
        }
        (None, Some(dx), Some(dy)) => (
            positive(line_of("dx"), "dx", dx)?,
            positive(line_of("dy"), "dy", dy)?,
        ),
        (None, None, None) => return Err(GridIoError::MissingField { field: "cellsize" }),
        (Some(_), _, _) => {
            return Err(GridIoError::DuplicateField {
                line: line_of("dx").max(line_of("dy")),
                field: "dx/dy (with cellsize)".into(),
            });
        }
        (None, None, Some(_)) => return Err(GridIoError::MissingField { field: "dx" }),
        (None, Some(_), None) => return Err(GridIoError::MissingField { field: "dy" }),
    };
    let origin_x = if xreg == Registration::Corner {
        xll + 0.5 * sx
    } else {
        xll
    };
    let origin_y = if yreg == Registration::Corner {
        yll + 0.5 * sy
    } else {
        yll
    };
    let geometry = GridGeometry {
        origin_x,
        origin_y,
        spacing_x: sx,
        spacing_y: sy,
        ncols,
        nrows,
    };
    let expected = geometry.validate()?;
    let Windowed {
        cols,
        rows,
        geometry: kept,
        mut values,
    } = Windowed::new(&geometry, window, limits)?;
    let wcols = kept.ncols;
    // Values read so far (file order: rows north to south).
    let mut count = 0usize;
    let nodata = h.nodata;
    // Values per data line: Some(Some(w)) while every line holds w, Some(None) once they differ.
    let mut line_width: Option<Option<usize>> = None;
    let mut data_lines = 0usize;
    if !eof {
        loop {
            let mut tokens = buf.split_ascii_whitespace().enumerate().peekable();
            if tokens.peek().is_some() {
                let count = buf.split_ascii_whitespace().count();
                data_lines += 1;
                line_width = match line_width {
                    None => Some(Some(count)),
                    Some(Some(w)) if w == count => Some(Some(w)),
                    _ => Some(None),
                };
            }
            while let Some((position, token)) = tokens.next() {
                let v: f64 = token.parse().map_err(|_| GridIoError::JunkToken {
                    line: line_no,
                    token: truncate(token),
                })?;
                let v = match nodata {
                    Some(nd) if v == nd || (v.is_nan() && nd.is_nan()) => f64::NAN,
                    _ if v.is_nan() => {
                        return Err(GridIoError::UndeclaredNan {
                            location: format!("line {line_no}"),
                        });
                    }
                    _ if v.is_infinite() => {
                        return Err(GridIoError::InfiniteValue {
                            location: format!("line {line_no}"),
                        });
                    }
                    _ => v,
                };
                if count == expected {
                    return Err(GridIoError::TooManyValues {
                        expected,
                        line: line_no,
                    });
                }
                let (col, j) = (count % ncols, nrows - 1 - count / ncols);
                if cols.contains(&col)
                    && rows.contains(&j)
                    && let Some(slot) =
                        values.get_mut((j - rows.start) * wcols + (col - cols.start))
                {
                    *slot = v;
                }
                count += 1;
                if count.is_multiple_of(ncols) && count < expected && tokens.peek().is_some() {
                    return Err(GridIoError::RaggedRows {
                        line: line_no,
                        row: count / ncols,
                        position: position + 1,
                        count: buf.split_ascii_whitespace().count(),
                        ncols,
                    });
                }
            }
            buf.clear();
            line_no += 1;
            if reader
                .read_line(&mut buf)
                .map_err(GridIoError::io(Some(line_no)))?
                == 0
            {
                break;
            }
        }
    }
    if line_width == Some(Some(nrows)) && nrows != ncols && data_lines == ncols {
        return Err(GridIoError::SwappedCounts { ncols, nrows });
    }
    if count < expected {
        return Err(GridIoError::TooFewValues {
            expected,
            found: count,
        });
    }
    Ok(Grid::new(kept, values)?)
}

/// Writes `grid` as an ESRI ASCII grid (rows north to south). Heights are written with Rust's
/// shortest round-trip formatting, so [`read`] gives back the same heights bit for bit; with
/// corner registration the origin may differ by a rounding error (it is stored as a cell corner).
/// Non-square cells are written with GDAL's `dx`/`dy` keys instead of `cellsize`.
pub fn write<W: Write>(grid: &Grid, writer: W, options: WriteOptions) -> Result<(), GridIoError> {
    let nd = options.nodata_value;
    if !nd.is_finite() || grid.heights().contains(&nd) {
        return Err(GridIoError::BadNoDataValue { value: nd });
    }
    let g = grid.geometry();
    let mut w = writer;
    let io = GridIoError::io(None);
    let (key, xll, yll) = match options.registration {
        Registration::Corner => (
            "corner",
            g.origin_x - 0.5 * g.spacing_x,
            g.origin_y - 0.5 * g.spacing_y,
        ),
        Registration::Centre => ("center", g.origin_x, g.origin_y),
    };
    let mut header = format!(
        "ncols {}\nnrows {}\nxll{key} {xll}\nyll{key} {yll}\n",
        g.ncols, g.nrows
    );
    if g.spacing_x == g.spacing_y {
        header.push_str(&format!("cellsize {}\n", g.spacing_x));
    } else {
        header.push_str(&format!("dx {}\ndy {}\n", g.spacing_x, g.spacing_y));
    }
    header.push_str(&format!("NODATA_value {nd}\n"));
    let result = (|| -> std::io::Result<()> {
        w.write_all(header.as_bytes())?;
        for row in grid.heights().chunks_exact(g.ncols).rev() {
            let mut first = true;
            for &v in row {
                if !first {
                    w.write_all(b" ")?;
                }
                first = false;
                if v.is_nan() {
                    write!(w, "{nd}")?;
                } else {
                    write!(w, "{v}")?;
                }
            }
            w.write_all(b"\n")?;
        }
        w.flush()
    })();
    result.map_err(io)
}

/// Writes `grid` to a file as an ESRI ASCII grid (buffered); see [`write()`].
pub fn write_file(grid: &Grid, path: &Path, options: WriteOptions) -> Result<(), GridIoError> {
    let file = File::create(path).map_err(GridIoError::io(None))?;
    write(grid, BufWriter::new(file), options)
}

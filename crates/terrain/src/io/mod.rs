//! Reading and writing grids: ESRI ASCII grids ([`esri`]) and GeoTIFF rasters ([`geotiff`]).
//!
//! Both formats store rasters **north to south** (the first row is the largest y); readers flip
//! them into [`Grid`]'s south-to-north order and writers flip them back.

pub mod esri;
pub mod geotiff;

use std::path::{Path, PathBuf};

use crate::grid::{Grid, GridError};

/// Why a grid file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum GridIoError {
    /// An I/O failure (file missing, unreadable, disk full…).
    #[error("I/O error{}: {source}", line.map(|l| format!(" at line {l}")).unwrap_or_default())]
    Io {
        /// 1-based line being read, if known.
        line: Option<usize>,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A header line that cannot be understood.
    #[error("line {line}: bad header: {message}")]
    BadHeader {
        /// 1-based line number.
        line: usize,
        /// What is wrong and how to fix it.
        message: String,
    },
    /// A required header field is absent.
    #[error("header field `{field}` is missing; add a `{field} <value>` line before the data")]
    MissingField {
        /// The field's name.
        field: &'static str,
    },
    /// A header field appears twice (or two fields that exclude each other both appear).
    #[error("line {line}: header field `{field}` conflicts with an earlier line; keep only one")]
    DuplicateField {
        /// 1-based line number of the second occurrence.
        line: usize,
        /// The field's name.
        field: String,
    },
    /// A spacing (cell size, pixel scale) is zero, negative or not finite.
    #[error("{location}: `{field}` = {value} must be > 0 (cell size in metres)")]
    NonPositiveSpacing {
        /// Where: "line N" or the TIFF tag's name.
        location: String,
        /// The field's name.
        field: String,
        /// The value read.
        value: f64,
    },
    /// A data token that is not a number.
    #[error("line {line}: `{token}` is not a number; data values must be decimal numbers")]
    JunkToken {
        /// 1-based line number.
        line: usize,
        /// The token (truncated to 32 characters).
        token: String,
    },
    /// A NaN value while NaN is not the declared no-data value.
    #[error(
        "{location}: NaN value but NaN is not the declared no-data value; declare it (NODATA_value nan / GDAL_NODATA \"nan\") or fix the value"
    )]
    UndeclaredNan {
        /// "line N" (ASCII) or "pixel (col, row)" (raster, row 0 = north).
        location: String,
    },
    /// An infinite data value.
    #[error("{location}: infinite height; use the no-data value for missing cells")]
    InfiniteValue {
        /// "line N" (ASCII) or "pixel (col, row)" (raster, row 0 = north).
        location: String,
    },
    /// The data section ends before ncols·nrows values.
    #[error(
        "the header promises ncols·nrows = {expected} values but the data has only {found}; check ncols/nrows or the file is truncated"
    )]
    TooFewValues {
        /// ncols·nrows.
        expected: usize,
        /// Values read.
        found: usize,
    },
    /// More than ncols·nrows values.
    #[error("line {line}: more than ncols·nrows = {expected} values; check ncols/nrows")]
    TooManyValues {
        /// ncols·nrows.
        expected: usize,
        /// 1-based line of the first extra value.
        line: usize,
    },
    /// The header describes an invalid grid (spacing, size…).
    #[error("invalid grid: {0}")]
    Grid(#[from] GridError),
    /// A GeoTIFF tag is missing.
    #[error(
        "GeoTIFF tag {tag} is missing; the raster must be georeferenced with ModelPixelScale and ModelTiepoint"
    )]
    MissingTag {
        /// The tag's name.
        tag: &'static str,
    },
    /// A GeoTIFF tag has an unusable value.
    #[error("GeoTIFF tag {tag}: {message}")]
    BadTag {
        /// The tag's name.
        tag: &'static str,
        /// What is wrong.
        message: String,
    },
    /// A raster whose samples are not single-band float32/float64.
    #[error("unsupported raster sample type {found}; convert to single-band float32 or float64")]
    UnsupportedSampleType {
        /// Description of what was found.
        found: String,
    },
    /// The TIFF decoder or encoder failed.
    #[error("TIFF error: {0}")]
    Tiff(#[from] tiff::TiffError),
    /// No reader for this file extension.
    #[error(
        "cannot tell the format of {path:?}: use a .asc (ESRI ASCII) or .tif/.tiff (GeoTIFF) file"
    )]
    UnknownFormat {
        /// The path given.
        path: PathBuf,
    },
    /// The chosen no-data value is also a real height of the grid (or not finite).
    #[error(
        "no-data value {value} is not finite or equals a real height of the grid; pick another (e.g. -9999)"
    )]
    BadNoDataValue {
        /// The value chosen.
        value: f64,
    },
}

impl GridIoError {
    pub(crate) fn io(line: Option<usize>) -> impl FnOnce(std::io::Error) -> GridIoError {
        move |source| GridIoError::Io { line, source }
    }
}

/// Reads a grid file, choosing the reader from the extension: `.asc` → [`esri::read_file`],
/// `.tif` / `.tiff` → [`geotiff::read_file`] (case-insensitive).
pub fn read_grid_file(path: &Path) -> Result<Grid, GridIoError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("asc") => esri::read_file(path),
        Some("tif" | "tiff") => geotiff::read_file(path),
        _ => Err(GridIoError::UnknownFormat {
            path: path.to_path_buf(),
        }),
    }
}

/// Flips row-major rows in place (north-to-south ⇄ south-to-north).
pub(crate) fn flip_rows(values: &mut [f64], ncols: usize) {
    let nrows = values.len() / ncols.max(1);
    for r in 0..nrows / 2 {
        let (a, b) = values.split_at_mut((nrows - 1 - r) * ncols);
        if let (Some(top), Some(bottom)) =
            (a.get_mut(r * ncols..(r + 1) * ncols), b.get_mut(..ncols))
        {
            top.swap_with_slice(bottom);
        }
    }
}

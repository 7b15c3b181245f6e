//! Reading and writing grids: ESRI ASCII grids ([`esri`]) and GeoTIFF rasters ([`geotiff`]);
//! reading PNG heightmaps with a sidecar ([`png`]); loading a [`Window`] of any of them.
//!
//! Both formats store rasters **north to south** (the first row is the largest y); readers flip
//! them into [`Grid`]'s south-to-north order and writers flip them back.

pub mod esri;
pub mod geotiff;
pub mod limits;
pub mod png;
pub mod window;

pub use limits::{InputTooLarge, ReadLimits};
pub use window::Window;

use std::path::{Path, PathBuf};

use crate::grid::{Grid, GridError};

/// Why a grid file could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum GridIoError {
    /// An I/O failure (file missing, unreadable, disk full…).
    #[error("I/O error{}", line.map(|l| format!(" at line {l}")).unwrap_or_default())]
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
    #[error("{location}: `{field}` = {} must be > 0 (cell size in metres)", crate::Num(*value))]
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
    #[error("invalid grid")]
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
    /// A raster whose samples are not single-band floats or ≤ 32-bit integers.
    #[error(
        "unsupported raster sample type {found}; convert to a single band of float32, float64 or 8/16/32-bit integers"
    )]
    UnsupportedSampleType {
        /// Description of what was found.
        found: String,
    },
    /// The TIFF decoder or encoder failed.
    #[error("TIFF error")]
    Tiff(#[from] tiff::TiffError),
    /// No reader for this file extension.
    #[error(
        "cannot tell the format of {path:?}: use a .asc (ESRI ASCII), .tif/.tiff (GeoTIFF) or .png (heightmap with a .png.toml sidecar) file"
    )]
    UnknownFormat {
        /// The path given.
        path: PathBuf,
    },
    /// The file is larger than [`ReadLimits::max_bytes`].
    #[error("{0}")]
    InputTooLarge(InputTooLarge),
    /// The grid has more nodes than [`ReadLimits::max_cells`] (checked before reading heights).
    #[error(
        "the grid has {ncols} × {nrows} = {cells} nodes, more than the limit of {limit}; crop or downsample it, or raise ReadLimits::max_cells (the command's --max-grid-cells)"
    )]
    TooManyCells {
        /// Columns.
        ncols: usize,
        /// Rows.
        nrows: usize,
        /// ncols·nrows (saturated).
        cells: usize,
        /// The limit.
        limit: usize,
    },
    /// A data row of an ESRI grid does not end at a line break: the rows do not hold `ncols`
    /// values each (ncols and nrows swapped?).
    #[error(
        "line {line}: data row {row} (counting from 1, north first) ends after value {position} of the {count} on this line, not at a line break; each row must hold ncols = {ncols} values: check ncols and nrows (swapped?)"
    )]
    RaggedRows {
        /// 1-based line.
        line: usize,
        /// 1-based data row (north first) that ends mid-line.
        row: usize,
        /// Position on the line of the row's last value (1-based).
        position: usize,
        /// Values on that line.
        count: usize,
        /// The header's ncols.
        ncols: usize,
    },
    /// Every data line holds nrows values and there are ncols lines: the header's counts are
    /// swapped.
    #[error(
        "every data line holds nrows = {nrows} values and there are ncols = {ncols} lines: ncols and nrows look swapped; ncols is the number of values per row (west to east), nrows the number of rows (north to south)"
    )]
    SwappedCounts {
        /// The header's ncols.
        ncols: usize,
        /// The header's nrows.
        nrows: usize,
    },
    /// A PNG heightmap's sidecar is missing or wrong.
    #[error("sidecar {}: {message}", path.display())]
    Sidecar {
        /// The sidecar's path.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A PNG that is not a single-channel 8- or 16-bit greyscale image.
    #[error(
        "unsupported PNG heightmap ({found}); it must be one 8- or 16-bit grey channel without alpha (e.g. `gdal_translate -ot UInt16 -of PNG in.tif out.png`)"
    )]
    UnsupportedPng {
        /// What was found.
        found: String,
    },
    /// The PNG decoder failed.
    #[error("PNG error")]
    Png(#[from] ::png::DecodingError),
    /// A [`Window`] with a non-finite bound or an empty extent.
    #[error(
        "window {window} is empty or not finite; give x_min < x_max and y_min < y_max in metres"
    )]
    BadWindow {
        /// The window as given.
        window: String,
    },
    /// A [`Window`] that does not overlap the grid.
    #[error(
        "window {window} does not overlap the grid's nodes ({domain}); check the window's coordinates (same frame and units as the file)"
    )]
    WindowOutside {
        /// The window as given.
        window: String,
        /// The grid's node span.
        domain: String,
    },
    /// A GeoTIFF whose ModelTransformation rotates or shears the raster.
    #[error(
        "the raster is rotated or sheared (ModelTransformation terms b = {}, d = {}); only north-up or south-up rasters are supported: resample it onto a north-up grid (e.g. `gdalwarp -r bilinear in.tif out.tif`)",
        crate::Num(*b), crate::Num(*d)
    )]
    RotatedRaster {
        /// x's coefficient of the raster row (0 for an axis-aligned raster).
        b: f64,
        /// y's coefficient of the raster column (0 for an axis-aligned raster).
        d: f64,
    },
    /// A strip or tile of a GeoTIFF larger than [`ReadLimits::max_cells`] (and than 65 536
    /// pixels).
    #[error(
        "a {width} × {height} strip or tile is larger than the limit of {limit} cells; re-tile the file (e.g. `gdal_translate -co TILED=YES in.tif out.tif`) or raise ReadLimits::max_cells (the command's --max-grid-cells)"
    )]
    ChunkTooLarge {
        /// Chunk width, pixels.
        width: u64,
        /// Chunk height, pixels.
        height: u64,
        /// The limit.
        limit: usize,
    },
    /// The chosen no-data value is also a real height of the grid (or not finite).
    #[error(
        "no-data value {} is not finite or equals a real height of the grid; pick another (e.g. -9999)", crate::Num(*value)
    )]
    BadNoDataValue {
        /// The value chosen.
        value: f64,
    },
}

impl GridIoError {
    pub(crate) fn io(line: Option<usize>) -> impl FnOnce(std::io::Error) -> GridIoError {
        move |source| GridIoError::from_io(line, source)
    }

    /// An I/O error, or [`GridIoError::InputTooLarge`] when it is a bounded read's limit.
    pub(crate) fn from_io(line: Option<usize>, source: std::io::Error) -> GridIoError {
        match source
            .get_ref()
            .and_then(|e| e.downcast_ref::<InputTooLarge>())
        {
            Some(t) => GridIoError::InputTooLarge(*t),
            None => GridIoError::Io { line, source },
        }
    }

    /// Checks a grid size against `limits` (before anything is allocated).
    pub(crate) fn check_cells(
        ncols: usize,
        nrows: usize,
        limits: &ReadLimits,
    ) -> Result<(), GridIoError> {
        let cells = ncols.saturating_mul(nrows);
        if cells > limits.max_cells {
            return Err(GridIoError::TooManyCells {
                ncols,
                nrows,
                cells,
                limit: limits.max_cells,
            });
        }
        Ok(())
    }
}

/// Reads a grid file, choosing the reader from the extension: `.asc` → [`esri::read_file`],
/// `.tif` / `.tiff` → [`geotiff::read_file`], `.png` → [`png::read_file`] (case-insensitive).
pub fn read_grid_file(path: &Path) -> Result<Grid, GridIoError> {
    read_grid_file_with(path, &ReadLimits::default())
}

/// [`read_grid_file`] within `limits` (file size, grid size).
pub fn read_grid_file_with(path: &Path, limits: &ReadLimits) -> Result<Grid, GridIoError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("asc") => esri::read_file_with(path, limits),
        Some("tif" | "tiff") => geotiff::read_file_with(path, limits),
        Some("png") => png::read_file_with(path, limits),
        _ => Err(GridIoError::UnknownFormat {
            path: path.to_path_buf(),
        }),
    }
}

/// Reads the part of a grid file covering `window` (see [`Window`]), choosing the reader from
/// the extension like [`read_grid_file`]: at most `limits.max_cells` nodes are kept.
pub fn read_grid_file_window_with(
    path: &Path,
    window: &Window,
    limits: &ReadLimits,
) -> Result<Grid, GridIoError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("asc") => esri::read_file_window_with(path, window, limits),
        Some("tif" | "tiff") => geotiff::read_file_window_with(path, window, limits),
        Some("png") => png::read_file_window_with(path, window, limits),
        _ => Err(GridIoError::UnknownFormat {
            path: path.to_path_buf(),
        }),
    }
}

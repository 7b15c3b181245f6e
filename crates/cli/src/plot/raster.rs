//! The output of every figure the CLI draws (`plan --plot`, `demo`, `lattice --plot`,
//! `vehicle show --plot`): drawn once to SVG text by [`roughtraj_figures::draw_svg`]; a `.svg`
//! is that text, a `.png` is that text rasterised ([`roughtraj_figures::png_bytes`]: resvg,
//! anti-aliased, text in the embedded DejaVu Sans, no system fonts), written atomically.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, SVGBackend};
pub use roughtraj_figures::{FONT, Pixmap, RasterError, draw_svg, png_bytes, rasterise};

use crate::CliError;
use crate::output::PendingFile;
use crate::plan::extension;

/// Writes the figure `svg` to a temporary file for `path` (`.svg`: the text; `.png`: the text
/// rasterised), to be committed by the caller.
pub(crate) fn prepare(svg: &str, path: &Path) -> Result<PendingFile, CliError> {
    let bytes = match extension(path).as_deref() {
        Some("png") => png_bytes(svg).map_err(|e| CliError::output(path, e))?,
        _ => svg.as_bytes().to_vec(),
    };
    let mut pending = PendingFile::create(path)?;
    std::io::Write::write_all(pending.file(), &bytes).map_err(|e| CliError::output(path, e))?;
    Ok(pending)
}

/// Draws with `draw` on a canvas of `size` px and writes it to `path` (`.svg` or `.png`),
/// atomically (see [`PendingFile`]).
pub(crate) fn draw_to(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<(), String>,
) -> Result<(), CliError> {
    let (svg, ()) = draw_svg(size, draw).map_err(|e| CliError::output(path, e))?;
    prepare(&svg, path)?.commit()
}

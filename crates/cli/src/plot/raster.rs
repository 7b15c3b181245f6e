//! The output of every figure the CLI draws (`plan --plot`, `demo`, `lattice --plot`,
//! `vehicle show --plot`): plotters draws it once, to SVG text; a `.svg` is that text, a `.png`
//! is that text rasterised by resvg (anti-aliased, with tiny-skia) and PNG-encoded, so the PNG
//! is the SVG.
//!
//! Text is in one font everywhere: DejaVu Sans, embedded in the binary. plotters measures text
//! with it (registered under the family [`FONT`] = `sans-serif`, the family the SVG names) and
//! the rasteriser draws with exactly those bytes: its font database holds that one face and
//! resolves every family to it; system fonts are never loaded, so a figure comes out the same
//! on any machine, with or without fonts installed.

use std::path::Path;
use std::sync::{Arc, OnceLock};

use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, IntoDrawingArea, SVGBackend};
use resvg::tiny_skia::{Pixmap, Transform};
use resvg::usvg::{self, fontdb};

use crate::CliError;
use crate::output::PendingFile;
use crate::plan::extension;

/// The font family the figures' text uses (plotters' name for the embedded font; the SVG's
/// `font-family`).
pub(crate) const FONT: &str = "sans-serif";

/// The embedded font's own family name (what the rasteriser's database knows it as).
const FONT_FAMILY: &str = "DejaVu Sans";

/// DejaVu Sans (Bitstream Vera licence, see assets/DejaVuSans-LICENSE.txt), embedded so that
/// drawing text needs no system font: plotters measures and lays out text with it (ab_glyph),
/// the rasteriser draws it.
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// A figure that could not be rasterised.
#[derive(Debug, thiserror::Error)]
pub enum RasterError {
    /// The SVG text did not parse (a bug in the drawing code: plotters wrote it).
    #[error("the figure's SVG does not parse: {0}")]
    Svg(#[from] usvg::Error),
    /// The SVG's size is not a drawable pixel size.
    #[error("the figure's size {width}×{height} px cannot be rasterised (zero or too large)")]
    Size {
        /// Width, px.
        width: f32,
        /// Height, px.
        height: f32,
    },
    /// The embedded font did not load.
    #[error("the embedded font (DejaVu Sans) could not be loaded")]
    Font,
    /// PNG encoding failed.
    #[error("PNG encoding failed: {0}")]
    Encode(String),
}

/// Registers the embedded font with plotters under [`FONT`], once per process.
pub(crate) fn register_font() -> Result<(), RasterError> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT, plotters::style::FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok { Ok(()) } else { Err(RasterError::Font) }
}

/// The rasteriser's font database: the embedded face only, every generic family (and usvg's
/// serif fallback) resolved to it. Built once per process.
fn font_database() -> Result<Arc<fontdb::Database>, RasterError> {
    static DATABASE: OnceLock<Option<Arc<fontdb::Database>>> = OnceLock::new();
    DATABASE
        .get_or_init(|| {
            let mut db = fontdb::Database::new();
            db.load_font_data(FONT_BYTES.to_vec());
            let found = db
                .faces()
                .any(|f| f.families.iter().any(|(name, _)| name == FONT_FAMILY));
            db.set_sans_serif_family(FONT_FAMILY);
            db.set_serif_family(FONT_FAMILY);
            db.set_monospace_family(FONT_FAMILY);
            db.set_cursive_family(FONT_FAMILY);
            db.set_fantasy_family(FONT_FAMILY);
            found.then(|| Arc::new(db))
        })
        .clone()
        .ok_or(RasterError::Font)
}

/// Draws with `draw` on an SVG canvas of `size` px; returns the SVG text and what `draw`
/// returned.
pub(crate) fn draw_svg<T>(
    size: (u32, u32),
    draw: impl FnOnce(&DrawingArea<SVGBackend<'_>, Shift>) -> Result<T, String>,
) -> Result<(String, T), String> {
    register_font().map_err(|e| e.to_string())?;
    let mut text = String::new();
    let out = {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        let out = draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
        out
    };
    Ok((text, out))
}

/// Rasterises SVG text at its own size (1 px per SVG unit), text in the embedded font.
///
/// This is how every `.png` figure is made; tests compare a `.png` with the `.svg` through it.
pub fn rasterise(svg: &str) -> Result<Pixmap, RasterError> {
    let options = usvg::Options {
        font_family: FONT_FAMILY.to_string(),
        fontdb: font_database()?,
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(svg, &options)?;
    let size = tree.size();
    let int = size.to_int_size();
    let mut pixmap = Pixmap::new(int.width(), int.height()).ok_or_else(|| RasterError::Size {
        width: size.width(),
        height: size.height(),
    })?;
    resvg::render(&tree, Transform::identity(), &mut pixmap.as_mut());
    Ok(pixmap)
}

/// SVG text rasterised ([`rasterise`]) and encoded as PNG.
pub fn png_bytes(svg: &str) -> Result<Vec<u8>, RasterError> {
    rasterise(svg)?
        .encode_png()
        .map_err(|e| RasterError::Encode(e.to_string()))
}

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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    #[test]
    fn the_font_database_holds_the_embedded_face_only() {
        let db = font_database().unwrap();
        assert_eq!(db.len(), 1);
        let face = db.faces().next().unwrap();
        assert!(face.families.iter().any(|(n, _)| n == FONT_FAMILY));
        assert_eq!(db.family_name(&fontdb::Family::SansSerif), FONT_FAMILY);
    }

    #[test]
    fn text_in_any_family_is_drawn_in_the_embedded_font() {
        // Same text, two family names: both resolve to the one face, so the pixels agree; and
        // text is drawn at all (dark pixels on the white page).
        let page = |family: &str| {
            format!(
                r#"<svg xmlns="http://www.w3.org/2000/svg" width="200" height="60">
                <rect width="200" height="60" fill="white"/>
                <text x="10" y="40" font-family="{family}" font-size="30">Rocky 7</text></svg>"#
            )
        };
        let a = rasterise(&page("sans-serif")).unwrap();
        let b = rasterise(&page("Some Font Nobody Has")).unwrap();
        assert_eq!(a.data(), b.data());
        let dark = a.pixels().iter().filter(|p| p.red() < 100).count();
        assert!(dark > 100, "{dark} dark pixels: no text drawn");
    }

    #[test]
    fn a_bad_svg_is_an_error_not_a_panic() {
        assert!(matches!(rasterise("<svg"), Err(RasterError::Svg(_))));
        let empty = r#"<svg xmlns="http://www.w3.org/2000/svg" width="0" height="10"/>"#;
        assert!(rasterise(empty).is_err());
    }
}

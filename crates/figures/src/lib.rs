//! roughtraj-figures: how roughtraj draws its figures (the CLI's `--plot` and demo figures, the
//! experiment report's plots).
//!
//! plotters draws a figure once, to SVG text ([`draw_svg`]); a PNG is that text rasterised by
//! resvg with tiny-skia ([`rasterise`], [`png_bytes`]): anti-aliased, one pixel per SVG unit, so
//! the PNG is the SVG.
//!
//! Text is in one font everywhere: DejaVu Sans, embedded in the crate. plotters measures and
//! lays out text with it (registered under the family [`FONT`] = `sans-serif`, the family the
//! SVG names) and the rasteriser draws with exactly those bytes: its font database holds that
//! one face and resolves every family to it. System fonts are never loaded, so a figure comes out
//! the same on any machine, with or without fonts installed. (The font's licence, Bitstream
//! Vera's, is in `assets/DejaVuSans-LICENSE.txt`.)
//!
//! # Example
//! A blue diagonal on white, rasterised: its pixels on the line are blue, with anti-aliased
//! (partly covered) pixels beside it.
//! ```
//! use plotters::prelude::*;
//!
//! let (svg, ()) = roughtraj_figures::draw_svg((100, 100), |root| {
//!     root.fill(&WHITE).map_err(|e| e.to_string())?;
//!     root.draw(&PathElement::new(vec![(0, 0), (100, 100)], BLUE.stroke_width(3)))
//!         .map_err(|e| e.to_string())
//! })?;
//! assert!(svg.starts_with("<svg"));
//! let pixmap = roughtraj_figures::rasterise(&svg)?;
//! assert_eq!((pixmap.width(), pixmap.height()), (100, 100));
//! let at = |x: u32, y: u32| pixmap.pixel(x, y).unwrap();
//! assert_eq!((at(50, 50).red(), at(50, 50).blue()), (0, 255));
//! assert_eq!(at(90, 10).red(), 255); // background
//! let partial = (0..100).filter(|&x| (1..255).contains(&at(x, 48).red())).count();
//! assert!(partial >= 2, "anti-aliased edges");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::sync::{Arc, OnceLock};

use plotters::coord::Shift;
use plotters::prelude::{DrawingArea, IntoDrawingArea, SVGBackend};
pub use resvg::tiny_skia::Pixmap;
use resvg::tiny_skia::Transform;
use resvg::usvg::{self, fontdb};

/// The font family the figures' text uses: plotters' name for the embedded font, and the SVG's
/// `font-family`.
pub const FONT: &str = "sans-serif";

/// The embedded font's own family name (what the rasteriser's database knows it as).
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// DejaVu Sans (Bitstream Vera licence, see assets/DejaVuSans-LICENSE.txt).
static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// A figure that could not be drawn or rasterised.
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

/// Registers the embedded font with plotters under [`FONT`], once per process (every drawing
/// that lays out text needs it; [`draw_svg`] calls it).
pub fn register_font() -> Result<(), RasterError> {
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

/// Draws with `draw` on an SVG canvas of `size` px (text in the embedded font); returns the
/// SVG text and what `draw` returned.
pub fn draw_svg<T>(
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

/// SVG text rasterised ([`rasterise`]) and encoded as PNG (8-bit RGBA).
pub fn png_bytes(svg: &str) -> Result<Vec<u8>, RasterError> {
    rasterise(svg)?
        .encode_png()
        .map_err(|e| RasterError::Encode(e.to_string()))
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

    #[test]
    fn png_bytes_decode_to_the_pixmap() {
        let svg = r#"<svg xmlns="http://www.w3.org/2000/svg" width="3" height="2">
            <rect width="3" height="2" fill="rgb(10,20,30)"/></svg>"#;
        let png = png_bytes(svg).unwrap();
        let back = Pixmap::decode_png(&png).unwrap();
        assert_eq!(back.data(), rasterise(svg).unwrap().data());
        assert_eq!(&back.data()[..4], &[10, 20, 30, 255]);
    }
}

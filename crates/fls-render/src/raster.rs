//! Rasterising our SVG figures with resvg, and small pixel helpers shared by the raster pictures.
//!
//! Text needs a font: the system fonts are loaded once per process (fontdb scans the usual
//! folders, e.g. `/usr/share/fonts`), preferring DejaVu Sans (Debian `fonts-dejavu-core`). With no
//! font at all, [`svg_to_png`] refuses with [`RenderError::NoFonts`] instead of silently drawing a
//! figure without its labels.

use std::sync::{Arc, OnceLock};

use resvg::tiny_skia;
use resvg::usvg;

use crate::RenderError;

/// The system font database, loaded on first use.
fn fonts() -> Arc<usvg::fontdb::Database> {
    static FONTS: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            let mut db = usvg::fontdb::Database::new();
            db.load_system_fonts();
            let has = |family: &str| {
                db.faces().any(|f| f.families.iter().any(|(name, _)| name.eq_ignore_ascii_case(family)))
            };
            if let Some(family) = ["DejaVu Sans", "Liberation Sans", "Noto Sans"].into_iter().find(|f| has(f))
            {
                db.set_sans_serif_family(family);
            }
            Arc::new(db)
        })
        .clone()
}

/// True when at least one font face is installed, so figures get their text.
pub fn fonts_available() -> bool {
    !fonts().is_empty()
}

/// Renders an SVG document (as written by this crate) to a pixmap at its own size × `scale`.
pub fn svg_to_pixmap(svg: &str, scale: f32) -> Result<tiny_skia::Pixmap, RenderError> {
    let db = fonts();
    if db.is_empty() && svg.contains("<text") {
        return Err(RenderError::NoFonts);
    }
    let options = usvg::Options { fontdb: db, font_family: "DejaVu Sans".into(), ..usvg::Options::default() };
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| RenderError::Svg(e.to_string()))?;
    let size =
        tree.size().to_int_size().scale_by(scale).ok_or_else(|| RenderError::Svg("empty picture".into()))?;
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height()).ok_or_else(|| {
        RenderError::Svg(format!("cannot allocate {}×{} pixels", size.width(), size.height()))
    })?;
    resvg::render(&tree, tiny_skia::Transform::from_scale(scale, scale), &mut pixmap.as_mut());
    Ok(pixmap)
}

/// Renders an SVG document to PNG bytes at its own size.
pub fn svg_to_png(svg: &str) -> Result<Vec<u8>, RenderError> {
    encode_png(&svg_to_pixmap(svg, 1.0)?)
}

/// Encodes a pixmap as PNG.
pub fn encode_png(pixmap: &tiny_skia::Pixmap) -> Result<Vec<u8>, RenderError> {
    pixmap.encode_png().map_err(|e| RenderError::Image(e.to_string()))
}

/// Decodes PNG bytes (for tests and for checking written files).
pub fn decode_png(bytes: &[u8]) -> Result<tiny_skia::Pixmap, RenderError> {
    tiny_skia::Pixmap::decode_png(bytes).map_err(|e| RenderError::Image(e.to_string()))
}

/// Parses a colour as every `fls` command takes it: `#RRGGBB` (the `#` optional) or `R,G,B` (0–255
/// each).
///
/// # Errors
/// A message quoting the text and showing both forms.
pub fn parse_colour(text: &str) -> Result<[u8; 3], String> {
    let bad = || format!("{text:?} is not a colour: use #RRGGBB or R,G,B, e.g. #FFA500 or 255,165,0");
    if text.contains(',') {
        let v: Vec<u8> =
            text.split(',').map(|p| p.trim().parse::<u8>()).collect::<Result<_, _>>().map_err(|_| bad())?;
        return <[u8; 3]>::try_from(v).map_err(|_| bad());
    }
    parse_hex_color(&format!("#{}", text.trim_start_matches('#'))).ok_or_else(bad)
}

/// Parses a `#RRGGBB` colour.
pub fn parse_hex_color(text: &str) -> Option<[u8; 3]> {
    let hex = text.strip_prefix('#')?;
    if hex.len() != 6 || !hex.is_ascii() {
        return None;
    }
    let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).ok();
    Some([byte(0)?, byte(2)?, byte(4)?])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_are_hex_with_or_without_hash_or_three_numbers() {
        for text in ["#FFA500", "ffa500", "255,165,0", " 255, 165 ,0"] {
            assert_eq!(parse_colour(text), Ok([255, 165, 0]), "{text}");
        }
        for bad in ["#FFA50", "orange", "255,165", "256,0,0", "1,2,3,4", "#GGGGGG"] {
            let e = parse_colour(bad).unwrap_err();
            assert!(e.starts_with(&format!("{bad:?} is not a colour")), "{e}");
        }
    }
}

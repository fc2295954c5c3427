//! The one style of every softjet figure: sizes for a paper column, the colour-blind-safe
//! palette, the bundled font, and the rendering of plotters' SVG into the files on disk.
//!
//! Sizes are in *print pixels*: a figure is [`WIDTH`] = 1050 px wide, 3.5 in at [`DPI`] = 300
//! px/in; 8-9 pt text at that resolution is 33-38 px. Plotters works in whole pixels, so the
//! figures are drawn on a canvas [`SUPERSAMPLE`] times larger (every size below multiplied by
//! it, see [`px`]) and the SVG's `viewBox` keeps that canvas while its `width`/`height` say the
//! print size in inches: SVG coordinates are exact to 1/[`SUPERSAMPLE`] of a print pixel
//! (0.02 mm on paper). The PNG is that SVG rasterised by resvg (anti-aliased, text shaped with
//! the same bundled DejaVu Sans loaded from bytes: no system fonts) at 300 px/in.

use plotters::style::FontStyle;
use resvg::{tiny_skia, usvg};
use std::path::Path;
use std::sync::{Arc, Once, OnceLock};

/// Figure width, print px (3.5 in at 300 px/in).
pub const WIDTH: u32 = 1050;
/// Height of one time-series panel, print px.
pub const PANEL_HEIGHT: u32 = 400;
/// Axis-label font size, print px (≈ 9 pt at 300 px/in).
pub const LABEL_FONT: u32 = 36;
/// Tick-label font size, print px (≈ 7.5 pt).
pub const TICK_FONT: u32 = 30;
/// Legend and caption font size, print px (≈ 7 pt).
pub const LEGEND_FONT: u32 = 28;
/// Line width, print px (≈ 0.7 pt).
pub const LINE_WIDTH: u32 = 3;
/// Print resolution of the PNGs, px/in.
pub const DPI: u32 = 300;
/// Factor between the drawing canvas and print pixels (see the module docs).
pub const SUPERSAMPLE: u32 = 4;
/// Font family name under which the bundled font is registered (plotters and resvg).
pub const FONT_FAMILY: &str = "sans-serif";

/// Okabe-Ito colours (distinguishable with colour-vision deficiencies), black first.
pub const PALETTE: [plotters::style::RGBColor; 8] = [
    plotters::style::RGBColor(0, 0, 0),
    plotters::style::RGBColor(0, 114, 178),
    plotters::style::RGBColor(213, 94, 0),
    plotters::style::RGBColor(0, 158, 115),
    plotters::style::RGBColor(204, 121, 167),
    plotters::style::RGBColor(230, 159, 0),
    plotters::style::RGBColor(86, 180, 233),
    plotters::style::RGBColor(240, 228, 66),
];
/// Grid lines.
pub const GRID: plotters::style::RGBColor = plotters::style::RGBColor(225, 225, 225);
/// Shaded x intervals (e.g. slack cables), drawn at 35 % opacity.
pub const SHADE: plotters::style::RGBColor = plotters::style::RGBColor(255, 170, 120);
/// Horizontal bands of reference values (e.g. the paper's measured speeds), 30 % opacity.
pub const BAND: plotters::style::RGBColor = plotters::style::RGBColor(150, 150, 150);
/// Vertical reference marks (e.g. the paper's inflation time).
pub const MARK: plotters::style::RGBColor = plotters::style::RGBColor(90, 90, 90);

static FONT_BYTES: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// A print-pixel length on the drawing canvas.
pub fn px(print_px: f64) -> i32 {
    (print_px * f64::from(SUPERSAMPLE)).round() as i32
}

/// A print-pixel size (font, stroke) on the drawing canvas.
pub fn upx(print_px: u32) -> u32 {
    print_px * SUPERSAMPLE
}

/// Registers the bundled font as plotters' "sans-serif" (once per process).
pub fn register_bundled_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_BYTES).is_err() {
            panic!("the bundled DejaVu Sans must parse as a font");
        }
    });
}

/// Width and height (print px) of `text` at font size `size` (print px), as plotters lays it
/// out; an upper bound of what the SVG shows (plotters writes `font-size` as size / 1.24).
pub fn text_size(text: &str, size: u32) -> (f64, f64) {
    register_bundled_font();
    let font = plotters::style::FontDesc::new(
        plotters::style::FontFamily::Name(FONT_FAMILY),
        f64::from(upx(size)),
        FontStyle::Normal,
    );
    let s = f64::from(SUPERSAMPLE);
    match font.box_size(text) {
        Ok((w, h)) => (f64::from(w) / s, f64::from(h) / s),
        // The font parses (registered above); a glyph it lacks still has an advance.
        Err(_) => (
            0.6 * f64::from(size) * text.chars().count() as f64,
            f64::from(size),
        ),
    }
}

/// `text` broken at spaces into lines no wider than `width` print px at font size `size`.
pub fn wrap(text: &str, size: u32, width: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut current = String::new();
    for word in text.split(' ') {
        let trial = if current.is_empty() {
            word.to_string()
        } else {
            format!("{current} {word}")
        };
        if text_size(&trial, size).0 <= width || current.is_empty() {
            current = trial;
        } else {
            lines.push(std::mem::take(&mut current));
            current = word.to_string();
        }
    }
    if !current.is_empty() || lines.is_empty() {
        lines.push(current);
    }
    lines
}

/// The font database of the rasteriser: only the bundled font, as the sans-serif family.
pub fn font_database() -> Arc<usvg::fontdb::Database> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_font_data(FONT_BYTES.to_vec());
        let family = db
            .faces()
            .next()
            .and_then(|f| f.families.first().map(|(name, _)| name.clone()))
            .expect("the bundled DejaVu Sans must load into the font database");
        db.set_sans_serif_family(family.clone());
        db.set_serif_family(family.clone());
        db.set_monospace_family(family);
        Arc::new(db)
    })
    .clone()
}

/// Parses an SVG written by plotters (or by [`print_svg`]) with the bundled font.
pub fn parse_svg(svg: &str) -> Result<usvg::Tree, String> {
    let options = usvg::Options {
        font_family: FONT_FAMILY.into(),
        fontdb: font_database(),
        ..usvg::Options::default()
    };
    usvg::Tree::from_str(svg, &options).map_err(|e| format!("the SVG does not parse: {e}"))
}

/// Plotters' SVG of the drawing canvas, with `width`/`height` set to the print size in inches
/// (the `viewBox` stays the canvas, so nothing moves).
pub fn print_svg(canvas_svg: &str, size: (u32, u32)) -> String {
    let (w, h) = (upx(size.0), upx(size.1));
    let inches = |v: u32| format!("{:.4}in", f64::from(v) / f64::from(DPI));
    canvas_svg.replacen(
        &format!("width=\"{w}\" height=\"{h}\""),
        &format!("width=\"{}\" height=\"{}\"", inches(size.0), inches(size.1)),
        1,
    )
}

/// The PNG of an SVG at `size` print px (300 px/in): resvg, anti-aliased, on white.
pub fn rasterise(svg: &str, size: (u32, u32)) -> Result<Vec<u8>, String> {
    let tree = parse_svg(svg)?;
    let mut pixmap = tiny_skia::Pixmap::new(size.0, size.1)
        .ok_or_else(|| format!("cannot allocate a {} x {} px image", size.0, size.1))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    let sx = size.0 as f32 / tree.size().width();
    let sy = size.1 as f32 / tree.size().height();
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(sx, sy),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(|e| e.to_string())
}

/// Writes `svg` (print size) and its PNG.
pub fn write_svg_and_png(
    svg: &str,
    size: (u32, u32),
    svg_path: &Path,
    png_path: &Path,
) -> Result<(), (std::path::PathBuf, String)> {
    std::fs::write(svg_path, svg).map_err(|e| (svg_path.to_path_buf(), e.to_string()))?;
    let png = rasterise(svg, size).map_err(|e| (png_path.to_path_buf(), e))?;
    std::fs::write(png_path, png).map_err(|e| (png_path.to_path_buf(), e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapped_lines_fit_and_keep_every_word() {
        let text = "horizontal: y (mm), vertical: z (mm); dashed: lumped arc-of-circle lobes \
                    (R = 40 mm, travel c/2); solid: ring mid-surface";
        let lines = wrap(text, LEGEND_FONT, 600.0);
        assert!(lines.len() >= 2, "{lines:?}");
        for l in &lines {
            assert!(text_size(l, LEGEND_FONT).0 <= 600.0, "{l}");
        }
        assert_eq!(lines.join(" "), text);
    }

    #[test]
    fn the_rasteriser_finds_the_bundled_font() {
        let db = font_database();
        let query = usvg::fontdb::Query {
            families: &[usvg::fontdb::Family::SansSerif],
            ..usvg::fontdb::Query::default()
        };
        assert!(db.query(&query).is_some());
        let svg = "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"200\" height=\"50\" \
                   viewBox=\"0 0 200 50\"><text x=\"10\" y=\"30\" font-family=\"sans-serif\" \
                   font-size=\"20\">thrust</text></svg>";
        let png = rasterise(svg, (200, 50)).unwrap();
        assert!(png.len() > 100);
        let tree = parse_svg(svg).unwrap();
        let bbox = tree.root().abs_bounding_box().expect("the text has a box");
        assert!(bbox.width() > 40.0 && bbox.width() < 120.0, "{bbox:?}");
    }
}

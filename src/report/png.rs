//! PNG copies of the SVG figures (feature `png`, which `cli` enables): each SVG is rendered
//! by resvg at [`PNG_SCALE`] times its declared pixel size, on white, with DejaVu Sans as
//! the sans-serif font (built in: the figures name the generic family, and a fresh machine
//! may have no fonts installed).

use std::path::{Path, PathBuf};

use resvg::tiny_skia;
use resvg::usvg;

use super::PlotError;

/// Device pixels per declared pixel of a PNG (2: sharp on high-density screens and in
/// slides; a 900 px wide figure becomes 1800 px).
pub const PNG_SCALE: f32 = 2.0;

/// The fonts the figures' text is set in: DejaVu Sans for `sans-serif`.
fn fonts() -> usvg::fontdb::Database {
    let mut db = usvg::fontdb::Database::new();
    db.load_font_data(dejavu::sans::regular().to_vec());
    db.load_font_data(dejavu::sans::bold().to_vec());
    db.set_sans_serif_family("DejaVu Sans");
    db
}

/// Renders the SVG file `svg` into the PNG file `png`.
///
/// # Errors
/// [`PlotError::Draw`] naming the file when it cannot be read, parsed, rendered or written.
pub fn svg_to_png(svg: &Path, png: &Path) -> Result<(), PlotError> {
    let err = |message: String| PlotError::Draw { path: png.display().to_string(), message };
    let data = std::fs::read(svg).map_err(|e| err(format!("cannot read {}: {e}", svg.display())))?;
    let resolver = usvg::FontdbResolver::new(fonts);
    let resolvers = usvg::Resolvers { font: &resolver, ..usvg::Resolvers::default() };
    let tree = usvg::Tree::from_data(&data, &usvg::Options::default(), &resolvers).map_err(|e| err(format!("cannot parse {}: {e}", svg.display())))?;
    let size = tree.size().to_int_size().scale_by(PNG_SCALE).ok_or_else(|| err("the figure has no size".into()))?;
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height()).ok_or_else(|| err("the figure has no size".into()))?;
    pixmap.fill(tiny_skia::Color::WHITE);
    resvg::render(&tree, tiny_skia::Transform::from_scale(PNG_SCALE, PNG_SCALE), &mut pixmap.as_mut());
    pixmap.save_png(png).map_err(|e| err(e.to_string()))
}

/// A PNG beside every SVG file directly in `dir` (`states.svg` -> `states.png`); returns
/// the PNG paths, sorted.
///
/// # Errors
/// As [`svg_to_png`], and when `dir` cannot be listed.
pub fn png_copies(dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    let listing = std::fs::read_dir(dir).map_err(|e| PlotError::Draw { path: dir.display().to_string(), message: e.to_string() })?;
    let mut svgs: Vec<PathBuf> = listing.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "svg")).collect();
    svgs.sort();
    let mut out = Vec::with_capacity(svgs.len());
    for svg in svgs {
        let png = svg.with_extension("png");
        svg_to_png(&svg, &png)?;
        out.push(png);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The number of pixels of `png` darker than mid-grey.
    fn dark_pixels(png: &Path) -> usize {
        let pixmap = tiny_skia::Pixmap::decode_png(&std::fs::read(png).unwrap()).unwrap();
        pixmap.pixels().iter().filter(|p| u32::from(p.red()) + u32::from(p.green()) + u32::from(p.blue()) < 3 * 128).count()
    }

    #[test]
    fn text_in_the_generic_sans_serif_family_is_drawn_with_the_built_in_font() {
        let dir = std::env::temp_dir().join(format!("pontryagin-png-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let write = |name: &str, body: &str| {
            let p = dir.join(name);
            std::fs::write(&p, format!("<svg width=\"120\" height=\"40\" viewBox=\"0 0 480 160\" xmlns=\"http://www.w3.org/2000/svg\">{body}</svg>")).unwrap();
            p
        };
        let text = write("text.svg", "<text x=\"10\" y=\"120\" font-family=\"sans-serif\" font-size=\"100\">Jg 0.4</text>");
        let blank = write("blank.svg", "");
        let copies = png_copies(&dir).unwrap();
        assert_eq!(copies, vec![dir.join("blank.png"), dir.join("text.png")]);
        let pixmap = tiny_skia::Pixmap::decode_png(&std::fs::read(dir.join("text.png")).unwrap()).unwrap();
        assert_eq!((pixmap.width(), pixmap.height()), (240, 80));
        assert_eq!(dark_pixels(&blank.with_extension("png")), 0);
        // The glyphs cover some hundreds of the 240 x 80 pixels.
        let dark = dark_pixels(&text.with_extension("png"));
        assert!(dark > 300, "{dark} dark pixels");
        let missing = svg_to_png(&dir.join("none.svg"), &dir.join("none.png")).unwrap_err().to_string();
        assert!(missing.contains("none.svg"), "{missing}");
    }
}

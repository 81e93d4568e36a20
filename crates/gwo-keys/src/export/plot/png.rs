//! The same picture as PNG: the SVG rasterised by resvg at [`PNG_SCALE`]
//! times its size, so a 1,020 px wide sheet is 2,040 px wide, sharp when
//! pasted into slides or an issue. Text uses the system's fonts (the first
//! of [`SANS`] installed stands for `sans-serif`); the same fonts give the
//! same bytes.

use std::path::Path;

use crate::error::{Error, Result};

/// Pixels of the PNG per SVG pixel.
pub const PNG_SCALE: f32 = 2.0;

/// Faces tried, in order, for `sans-serif`.
const SANS: [&str; 6] = [
    "DejaVu Sans",
    "Liberation Sans",
    "Noto Sans",
    "Arial",
    "Helvetica",
    "FreeSans",
];

/// What a picture file holds, from its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Picture {
    /// `.svg`, or standard output (`-`).
    Svg,
    /// `.png`.
    Png,
}

impl Picture {
    /// The picture `path` names (`-` is SVG on standard output); any other
    /// extension is refused in one line naming `flag`.
    pub fn of(path: &Path, flag: &str) -> Result<Picture> {
        if path.as_os_str() == "-" {
            return Ok(Picture::Svg);
        }
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        if ext.eq_ignore_ascii_case("svg") {
            Ok(Picture::Svg)
        } else if ext.eq_ignore_ascii_case("png") {
            Ok(Picture::Png)
        } else {
            Err(Error::Config(format!(
                "{flag} {}: a picture is SVG or PNG; give the file a .svg or .png name",
                path.display()
            )))
        }
    }

    /// `svg` as the bytes of this kind of file.
    pub fn encode(self, svg: String) -> Result<Vec<u8>> {
        match self {
            Picture::Svg => Ok(svg.into_bytes()),
            Picture::Png => to_png(&svg),
        }
    }
}

/// `svg` rasterised at [`PNG_SCALE`] on its own (white) background, as PNG bytes.
pub fn to_png(svg: &str) -> Result<Vec<u8>> {
    let fail = |what: String| Error::Config(format!("could not draw the PNG: {what}"));
    let mut options = resvg::usvg::Options::default();
    let fonts = options.fontdb_mut();
    fonts.load_system_fonts();
    if let Some(family) = SANS.iter().find(|name| {
        fonts
            .faces()
            .any(|f| f.families.iter().any(|(n, _)| n == *name))
    }) {
        fonts.set_sans_serif_family(*family);
    }
    let tree = resvg::usvg::Tree::from_str(svg, &options).map_err(|e| fail(e.to_string()))?;
    let size = tree.size();
    let (w, h) = (
        (size.width() * PNG_SCALE).ceil() as u32,
        (size.height() * PNG_SCALE).ceil() as u32,
    );
    let mut pixmap = resvg::tiny_skia::Pixmap::new(w, h)
        .ok_or_else(|| fail(format!("a {w} x {h} image is too large")))?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::from_scale(PNG_SCALE, PNG_SCALE),
        &mut pixmap.as_mut(),
    );
    // The background is opaque, so the pixels are stored as RGB; with the
    // best compression a sheet is about a quarter of its RGBA size.
    let rgb: Vec<u8> = pixmap
        .data()
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Best);
    encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut writer = encoder.write_header().map_err(|e| fail(e.to_string()))?;
    writer
        .write_image_data(&rgb)
        .map_err(|e| fail(e.to_string()))?;
    writer.finish().map_err(|e| fail(e.to_string()))?;
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_give_the_kind_and_others_are_refused() {
        let of = |p: &str| Picture::of(Path::new(p), "--plot");
        assert_eq!(of("a.svg").unwrap(), Picture::Svg);
        assert_eq!(of("A.SVG").unwrap(), Picture::Svg);
        assert_eq!(of("-").unwrap(), Picture::Svg);
        assert_eq!(of("dir/a.Png").unwrap(), Picture::Png);
        for bad in ["a.jpg", "a", "a.svg.gz"] {
            let e = of(bad).unwrap_err().to_string();
            assert!(
                e.contains(&format!("--plot {bad}: a picture is SVG or PNG")) && !e.contains('\n'),
                "{e}"
            );
        }
    }

    /// A 10 x 5 SVG with a black square: a 20 x 10 PNG, white but for the square.
    #[test]
    fn png_is_the_svg_at_twice_its_size() {
        let svg = r#"<svg width="10" height="5" xmlns="http://www.w3.org/2000/svg"><rect x="0" y="0" width="2" height="2" fill="black"/></svg>"#;
        let png = to_png(svg).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let w = u32::from_be_bytes(png[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(png[20..24].try_into().unwrap());
        assert_eq!((w, h), (20, 10));
        let image = resvg::tiny_skia::Pixmap::decode_png(&png).unwrap();
        let dark = image.pixels().iter().filter(|p| p.red() < 128).count();
        assert_eq!(dark, 16);
        assert_eq!(to_png(svg).unwrap(), png);
    }
}

//! The drawing kit of `suspension validate` and the study's figures: the embedded font, the
//! palette, and PNG + SVG output of one drawing.
//!
//! The font is DejaVu Sans from the `dejavu` crate (crate MIT/Apache-2.0; the font under the
//! Bitstream Vera / DejaVu licence, free to embed and redistribute), registered with plotters'
//! `ab_glyph` text renderer, so no system font library is needed. SVG files name the generic
//! `sans-serif` family and are rendered with the viewer's font.

use crate::output::write_file_atomically;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// Anything that went wrong while drawing or writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The drawing backend failed (message from plotters, whose error types are generic over
    /// the backend).
    #[error("drawing failed: {0}")]
    Draw(String),
    /// Writing the PNG or SVG file failed.
    #[error("cannot write figure {}", path.display())]
    Io {
        /// File being written.
        path: PathBuf,
        /// Cause.
        #[source]
        source: std::io::Error,
    },
    /// PNG encoding failed.
    #[error("cannot encode PNG {}", path.display())]
    Png {
        /// File being written.
        path: PathBuf,
        /// Encoder error.
        #[source]
        source: png::EncodingError,
    },
}

/// Turns any displayable drawing error into a [`PlotError`].
pub trait OrPlot<T> {
    /// Map the error.
    fn or_plot(self) -> Result<T, PlotError>;
}

impl<T, E: std::fmt::Display> OrPlot<T> for Result<T, E> {
    fn or_plot(self) -> Result<T, PlotError> {
        self.map_err(|e| PlotError::Draw(e.to_string()))
    }
}

static FONT: Once = Once::new();

/// Register the embedded DejaVu Sans as plotters' `sans-serif` (idempotent, thread-safe).
pub fn ensure_font() {
    FONT.call_once(|| {
        // The bytes are a valid TTF shipped by the crate: failure here would be a build defect.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Italic,
            dejavu::sans::oblique(),
        );
    });
}

/// A figure that can draw itself on any plotters backend.
pub trait Figure {
    /// Pixel size (width, height) of the PNG; the SVG uses the same units.
    fn size(&self) -> (u32, u32);
    /// Draw on the root area (already filled white).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>;
}

/// Write `stem.png` and `stem.svg`, each atomically; returns both paths.
pub fn save(fig: &impl Figure, stem: &Path) -> Result<[PathBuf; 2], PlotError> {
    ensure_font();
    let (w, h) = fig.size();
    let png_path = stem.with_extension("png");
    let svg_path = stem.with_extension("svg");
    let mut buf = vec![255u8; (w as usize) * (h as usize) * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).or_plot()?;
        fig.draw(&root)?;
        root.present().or_plot()?;
    }
    write_png(&png_path, &buf, w, h)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).or_plot()?;
        fig.draw(&root)?;
        root.present().or_plot()?;
    }
    write_file_atomically(&svg_path, svg.as_bytes()).map_err(|source| PlotError::Io {
        path: svg_path.clone(),
        source,
    })?;
    Ok([png_path, svg_path])
}

fn write_png(path: &Path, rgb: &[u8], w: u32, h: u32) -> Result<(), PlotError> {
    let mut encoded = Vec::new();
    let mut enc = png::Encoder::new(&mut encoded, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let png_err = |source| PlotError::Png {
        path: path.to_path_buf(),
        source,
    };
    let mut writer = enc.write_header().map_err(png_err)?;
    writer.write_image_data(rgb).map_err(png_err)?;
    writer.finish().map_err(png_err)?;
    write_file_atomically(path, &encoded).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Ten distinguishable colours (the "tab10" cycle).
pub const TAB10: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Colour `i` of the [`TAB10`] cycle.
pub fn palette(i: usize) -> RGBColor {
    TAB10[i % TAB10.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Dot;

    impl Figure for Dot {
        fn size(&self) -> (u32, u32) {
            (20, 10)
        }

        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
            root.draw(&Circle::new((10, 5), 3, palette(0).filled()))
                .or_plot()
        }
    }

    #[test]
    fn a_figure_is_saved_as_png_and_svg() {
        let dir = tempfile::tempdir().unwrap();
        let [png, svg] = save(&Dot, &dir.path().join("dot")).unwrap();
        assert_eq!(&std::fs::read(png).unwrap()[1..4], b"PNG");
        assert!(std::fs::read_to_string(svg).unwrap().contains("<svg"));
        let e = save(&Dot, &dir.path().join("missing/dot")).unwrap_err();
        assert!(e.to_string().contains("missing/dot.png"), "{e}");
        assert!(std::error::Error::source(&e).is_some());
    }
}

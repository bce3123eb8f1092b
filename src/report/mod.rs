//! Figures (PNG) and reports for the experiments and the demo: heatmaps of a grid with a
//! colour bar ([`heatmap()`]), dive tracks with their swaths over a map ([`tracks()`]), line
//! charts of per-dive series ([`chart`]), a self-contained HTML page ([`html`]), and the
//! standard figure set of one survey in one call ([`survey`], for the demo).
//!
//! Drawn with `plotters` on its in-memory bitmap backend and encoded with `png`: no system
//! library, no font. The only text inside the images is numbers (tick and colour-bar
//! labels), drawn with the small built-in pixel font of [`glyphs`]; titles, axis names and
//! legends go in the HTML or markdown around the figures, where they can be read, searched
//! and translated — and no font file has to be shipped or found on the machine.
//!
//! Pure: figures are returned as PNG bytes; the caller writes them.

pub mod chart;
pub mod glyphs;
pub mod heatmap;
pub mod html;
pub mod survey;
pub mod tracks;

pub use chart::{line_chart, Series};
pub use heatmap::{heatmap, Palette};
pub use html::{html_page, Block};
pub use survey::{survey_figures, DiveSeries, NamedFigure};
pub use tracks::tracks;

/// A file of a report (a figure, a page, a table), to be written under the output directory.
#[derive(Debug, Clone, PartialEq)]
pub struct OutFile {
    /// File name under the output directory.
    pub name: String,
    /// Its content.
    pub bytes: Vec<u8>,
}

/// A drawn figure: PNG bytes, their size, and the value range of its colour scale or y axis
/// (for the caption).
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The PNG file's bytes.
    pub png: Vec<u8>,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `(low, high)` of the colour bar or the y axis.
    pub range: (f64, f64),
}

/// Failures drawing or encoding a figure.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Drawing failed.
    #[error("drawing the figure: {0}")]
    Draw(String),
    /// PNG encoding failed.
    #[error("encoding the PNG: {0}")]
    Encode(String),
    /// The input cannot be drawn (sizes that disagree, a figure beyond the size limit).
    #[error("{0}")]
    Input(String),
}

/// Largest side of a figure, pixels (a grid is scaled to fit).
pub const MAX_SIDE: u32 = 4000;

/// Encode an RGB8 buffer as PNG.
pub fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>, ReportError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc
            .write_header()
            .map_err(|e| ReportError::Encode(e.to_string()))?;
        w.write_image_data(rgb)
            .map_err(|e| ReportError::Encode(e.to_string()))?;
    }
    Ok(out)
}

/// A short label for a tick or colour-bar value: enough digits to tell neighbours apart.
pub fn tick_label(v: f64, step: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    let step = step.abs();
    let decimals = if step >= 1.0 || step == 0.0 {
        0
    } else {
        (-step.log10()).ceil().clamp(0.0, 6.0) as usize
    };
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// "Nice" tick positions covering `[lo, hi]`, about `n` of them.
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> (Vec<f64>, f64) {
    let span = (hi - lo).abs().max(1e-12);
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() * step;
    let mut t = Vec::new();
    let mut k = 0;
    while first + k as f64 * step <= hi + step * 1e-9 && k < 100 {
        t.push(first + k as f64 * step);
        k += 1;
    }
    (t, step)
}

fn draw_err<E: std::fmt::Debug>(e: E) -> ReportError {
    ReportError::Draw(format!("{e:?}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        let (t, s) = nice_ticks(0.13, 0.87, 5);
        assert_eq!(s, 0.2);
        assert!((t[0] - 0.2).abs() < 1e-12 && (t.last().unwrap() - 0.8).abs() < 1e-12);
        let (t, s) = nice_ticks(0.0, 1234.0, 4);
        assert_eq!((s, t.len()), (500.0, 3));
        assert_eq!(tick_label(0.25, 0.05), "0.25");
        assert_eq!(tick_label(1500.0, 500.0), "1500");
        assert_eq!(tick_label(-0.0001, 0.1), "0.0");
    }
}

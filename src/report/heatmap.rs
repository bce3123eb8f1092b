//! Heatmaps of a grid (north up, one block of pixels per cell) with a colour bar and its
//! numeric labels. Non-finite values (off the bed) are drawn grey.

use plotters::prelude::*;

use super::glyphs::{draw_text, text_height, text_width};
use super::{draw_err, encode_png, nice_ticks, tick_label, Figure, ReportError, MAX_SIDE};
use crate::grid::Grid;

/// Colour scales.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Palette {
    /// Depth: pale (shallow) to dark blue (deep).
    Depth,
    /// Variance and other magnitudes: dark purple (low) through teal to yellow (high).
    Magnitude,
    /// Signed error: blue (map too shallow) – white (0) – red (map too deep); the range is
    /// made symmetric about 0.
    Diverging,
}

const DEPTH: [[u8; 3]; 4] = [
    [237, 248, 251],
    [140, 200, 222],
    [44, 127, 184],
    [8, 48, 107],
];
const MAGNITUDE: [[u8; 3]; 5] = [
    [68, 1, 84],
    [59, 82, 139],
    [33, 145, 140],
    [94, 201, 98],
    [253, 231, 37],
];
const DIVERGING: [[u8; 3]; 3] = [[33, 102, 172], [247, 247, 247], [178, 24, 43]];

/// Grey for cells without a value.
pub const NO_DATA: RGBColor = RGBColor(160, 160, 160);

impl Palette {
    fn stops(self) -> &'static [[u8; 3]] {
        match self {
            Palette::Depth => &DEPTH,
            Palette::Magnitude => &MAGNITUDE,
            Palette::Diverging => &DIVERGING,
        }
    }

    /// Colour at `t` in `[0, 1]` (clamped), linear between the stops.
    pub fn at(self, t: f64) -> RGBColor {
        let s = self.stops();
        let t = if t.is_finite() {
            t.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let f = t * (s.len() - 1) as f64;
        let i = (f.floor() as usize).min(s.len() - 2);
        let u = f - i as f64;
        let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * u).round() as u8;
        RGBColor(
            mix(s[i][0], s[i + 1][0]),
            mix(s[i][1], s[i + 1][1]),
            mix(s[i][2], s[i + 1][2]),
        )
    }
}

/// Range of the finite values (symmetric about 0 for [`Palette::Diverging`]); a flat field
/// gets a small span so it still maps to colours.
pub fn value_range(values: &[f64], palette: Palette) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    if !lo.is_finite() {
        return None;
    }
    let (lo, hi) = if palette == Palette::Diverging {
        let m = lo.abs().max(hi.abs()).max(1e-9);
        (-m, m)
    } else {
        (lo, hi)
    };
    Some(if hi - lo < 1e-12 {
        (lo - 0.5, hi + 0.5)
    } else {
        (lo, hi)
    })
}

/// Pixels per cell so the longer side is about 640 px.
pub fn cell_px(grid: &Grid) -> u32 {
    let n = grid.nx.max(grid.ny).max(1) as u32;
    (640 / n).max(1)
}

/// Layout of a map panel with a colour bar beside it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    pub pad: i32,
    pub cell: i32,
    pub map_w: i32,
    pub map_h: i32,
    pub bar_x: i32,
    pub bar_w: i32,
    pub bar_h: i32,
    pub width: u32,
    pub height: u32,
}

pub(crate) const LABEL_SCALE: u32 = 2;

pub(crate) fn layout(grid: &Grid, range: (f64, f64)) -> Result<Layout, ReportError> {
    let cell = cell_px(grid) as i32;
    let (map_w, map_h) = (grid.nx as i32 * cell, grid.ny as i32 * cell);
    let pad = 10;
    let bar_w = 16;
    let bar_x = pad + map_w + 16;
    let bar_h = map_h.max(120);
    let (ticks, step) = nice_ticks(range.0, range.1, 5);
    let label_w = ticks
        .iter()
        .map(|&t| text_width(&tick_label(t, step), LABEL_SCALE))
        .max()
        .unwrap_or(0) as i32;
    let width = (bar_x + bar_w + 6 + label_w + pad) as u32;
    let height = (pad * 2 + bar_h) as u32;
    if width > MAX_SIDE || height > MAX_SIDE {
        return Err(ReportError::Input(format!(
            "a {} × {} grid makes a {width} × {height} px figure: more than {MAX_SIDE} px",
            grid.nx, grid.ny
        )));
    }
    Ok(Layout {
        pad,
        cell,
        map_w,
        map_h,
        bar_x,
        bar_w,
        bar_h,
        width,
        height,
    })
}

/// Draw the cells of `values` (row-major from the south-west) at the layout's map position.
pub(crate) fn draw_cells<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    lay: &Layout,
    grid: &Grid,
    values: &[f64],
    palette: Palette,
    range: (f64, f64),
) -> Result<(), ReportError> {
    let top = lay.pad + (lay.bar_h - lay.map_h) / 2;
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let v = values[grid.index(i, j)];
            let c = if v.is_finite() {
                palette.at((v - range.0) / (range.1 - range.0))
            } else {
                NO_DATA
            };
            let x0 = lay.pad + i as i32 * lay.cell;
            // North up: row 0 (ymin) at the bottom.
            let y0 = top + (grid.ny - 1 - j) as i32 * lay.cell;
            root.draw(&Rectangle::new(
                [(x0, y0), (x0 + lay.cell, y0 + lay.cell)],
                c.filled(),
            ))
            .map_err(draw_err)?;
        }
    }
    Ok(())
}

/// Draw the colour bar and its labels.
pub(crate) fn draw_bar<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    lay: &Layout,
    palette: Palette,
    range: (f64, f64),
) -> Result<(), ReportError> {
    let (x0, y0) = (lay.bar_x, lay.pad);
    for k in 0..lay.bar_h {
        let t = 1.0 - k as f64 / (lay.bar_h - 1).max(1) as f64;
        root.draw(&Rectangle::new(
            [(x0, y0 + k), (x0 + lay.bar_w, y0 + k + 1)],
            palette.at(t).filled(),
        ))
        .map_err(draw_err)?;
    }
    root.draw(&Rectangle::new(
        [(x0, y0), (x0 + lay.bar_w, y0 + lay.bar_h)],
        BLACK.stroke_width(1),
    ))
    .map_err(draw_err)?;
    let (ticks, step) = nice_ticks(range.0, range.1, 5);
    let th = text_height(LABEL_SCALE) as i32;
    for t in ticks {
        let f = (t - range.0) / (range.1 - range.0);
        let y = y0 + ((1.0 - f) * (lay.bar_h - 1) as f64).round() as i32;
        root.draw(&PathElement::new(
            vec![(x0 + lay.bar_w, y), (x0 + lay.bar_w + 4, y)],
            BLACK.stroke_width(1),
        ))
        .map_err(draw_err)?;
        let ty = (y - th / 2).clamp(0, lay.height as i32 - th);
        text(root, &tick_label(t, step), x0 + lay.bar_w + 6, ty)?;
    }
    Ok(())
}

/// Numbers in black at `(x, y)` (top-left).
pub(crate) fn text<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    s: &str,
    x: i32,
    y: i32,
) -> Result<(), ReportError> {
    let mut res = Ok(());
    draw_text(s, x, y, LABEL_SCALE, |px, py, sz| {
        if res.is_ok() {
            res = root
                .draw(&Rectangle::new(
                    [(px, py), (px + sz, py + sz)],
                    BLACK.filled(),
                ))
                .map(|_| ())
                .map_err(draw_err);
        }
    });
    res
}

/// The colour scale of `values` over `grid`: `range` when it is a valid one, else the values'
/// own range; an error when the values do not fit the grid.
pub(super) fn colour_range(
    grid: &Grid,
    values: &[f64],
    palette: Palette,
    range: Option<(f64, f64)>,
) -> Result<(f64, f64), ReportError> {
    if values.len() != grid.len() {
        return Err(ReportError::Input(format!(
            "{} values for a grid of {} cells",
            values.len(),
            grid.len()
        )));
    }
    match range {
        Some(r) if r.0.is_finite() && r.1.is_finite() && r.1 > r.0 => Ok(r),
        Some(r) => Err(ReportError::Input(format!(
            "colour range {} .. {}: need finite low < high",
            r.0, r.1
        ))),
        None => Ok(value_range(values, palette).unwrap_or((0.0, 1.0))),
    }
}

/// A heatmap of `values` over `grid` (row-major from the south-west, `grid.len()` of them)
/// with a colour bar; `range` fixes the colour scale (default: the values' range).
pub fn heatmap(
    grid: &Grid,
    values: &[f64],
    palette: Palette,
    range: Option<(f64, f64)>,
) -> Result<Figure, ReportError> {
    let range = colour_range(grid, values, palette, range)?;
    let lay = layout(grid, range)?;
    let mut buf = vec![255u8; (lay.width * lay.height * 3) as usize];
    {
        let root =
            BitMapBackend::with_buffer(&mut buf, (lay.width, lay.height)).into_drawing_area();
        draw_cells(&root, &lay, grid, values, palette, range)?;
        draw_bar(&root, &lay, palette, range)?;
        root.present().map_err(draw_err)?;
    }
    Ok(Figure {
        png: encode_png(&buf, lay.width, lay.height)?,
        width: lay.width,
        height: lay.height,
        range,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode(png_bytes: &[u8]) -> (u32, u32, Vec<u8>) {
        let mut r = png::Decoder::new(std::io::Cursor::new(png_bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        let info = r.next_frame(&mut buf).unwrap();
        buf.truncate(info.buffer_size());
        (info.width, info.height, buf)
    }

    #[test]
    fn cells_are_drawn_north_up_in_their_palette_colour() {
        // 2 × 2 cells: south-west 0, south-east 1, north-west 2, north-east 3.
        let grid = Grid::new(0.0, 0.0, 2.0, 2.0, 1.0).unwrap();
        let f = heatmap(&grid, &[0.0, 1.0, 2.0, 3.0], Palette::Magnitude, None).unwrap();
        let (w, h, rgb) = decode(&f.png);
        assert_eq!((w, h), (f.width, f.height));
        assert_eq!(f.range, (0.0, 3.0));
        let lay = layout(&grid, f.range).unwrap();
        let top = lay.pad + (lay.bar_h - lay.map_h) / 2;
        let at = |x: i32, y: i32| {
            let k = ((y as u32 * w + x as u32) * 3) as usize;
            RGBColor(rgb[k], rgb[k + 1], rgb[k + 2])
        };
        let c = lay.cell;
        let mid = |i: i32, row: i32| at(lay.pad + i * c + c / 2, top + row * c + c / 2);
        assert_eq!(mid(0, 1), Palette::Magnitude.at(0.0)); // bottom-left: south-west
        assert_eq!(mid(1, 1), Palette::Magnitude.at(1.0 / 3.0));
        assert_eq!(mid(0, 0), Palette::Magnitude.at(2.0 / 3.0)); // top-left: north-west
        assert_eq!(mid(1, 0), Palette::Magnitude.at(1.0));
        // The colour bar runs from the high colour at the top to the low at the bottom.
        let bx = lay.bar_x + lay.bar_w / 2;
        assert_eq!(
            at(bx, lay.pad + 1),
            Palette::Magnitude.at(1.0 - 1.0 / (lay.bar_h - 1) as f64)
        );
        assert_eq!(at(bx, lay.pad + lay.bar_h - 1), Palette::Magnitude.at(0.0));
    }

    #[test]
    fn missing_values_are_grey_and_bad_input_is_an_error() {
        let grid = Grid::new(0.0, 0.0, 2.0, 1.0, 1.0).unwrap();
        let f = heatmap(&grid, &[1.0, f64::NAN], Palette::Depth, None).unwrap();
        let (w, _, rgb) = decode(&f.png);
        let lay = layout(&grid, f.range).unwrap();
        let top = lay.pad + (lay.bar_h - lay.map_h) / 2;
        let (x, y) = (lay.pad + lay.cell + lay.cell / 2, top + lay.cell / 2);
        let k = ((y as u32 * w + x as u32) * 3) as usize;
        assert_eq!(RGBColor(rgb[k], rgb[k + 1], rgb[k + 2]), NO_DATA);
        assert!(heatmap(&grid, &[1.0], Palette::Depth, None).is_err());
        assert!(heatmap(&grid, &[1.0, 2.0], Palette::Depth, Some((2.0, 1.0))).is_err());
        // A diverging scale is symmetric about zero.
        assert_eq!(
            value_range(&[-1.0, 3.0], Palette::Diverging),
            Some((-3.0, 3.0))
        );
    }
}

//! Line charts of per-dive series (total variance or RMSE after each dive, one line per
//! strategy): numbered axes with light grid lines; names and units go in the caption.

use plotters::prelude::*;

use super::glyphs::{text_height, text_width};
use super::heatmap::{text, LABEL_SCALE};
use super::{draw_err, encode_png, nice_ticks, tick_label, Figure, ReportError};

/// One line: a name (for the caption's legend), an RGB colour and `(x, y)` points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend name.
    pub name: String,
    /// Line colour, RGB.
    pub colour: [u8; 3],
    /// `(x, y)` points in data units, drawn in order.
    pub points: Vec<(f64, f64)>,
}

/// Colours for up to eight series (a colour-blind-safe qualitative set), then repeating.
pub const COLOURS: [[u8; 3]; 8] = [
    [0, 114, 178],
    [230, 159, 0],
    [0, 158, 115],
    [204, 121, 167],
    [86, 180, 233],
    [213, 94, 0],
    [120, 120, 120],
    [240, 228, 66],
];

/// Chart size, pixels.
pub const WIDTH: u32 = 640;
pub(crate) const HEIGHT: u32 = 400;

/// A line chart of `series`; the y axis starts at 0 when every value is ≥ 0.
pub fn line_chart(series: &[Series]) -> Result<Figure, ReportError> {
    let pts = || {
        series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| p.0.is_finite() && p.1.is_finite())
    };
    if pts().next().is_none() {
        return Err(ReportError::Input(
            "a chart needs at least one finite point".into(),
        ));
    }
    let (mut x0, mut x1, mut y0, mut y1) = pts().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, b, c, d), p| (a.min(p.0), b.max(p.0), c.min(p.1), d.max(p.1)),
    );
    if y0 >= 0.0 {
        y0 = 0.0;
    }
    y1 += (y1 - y0).max(1e-9) * 0.05;
    if x1 - x0 < 1e-9 {
        x0 -= 0.5;
        x1 += 0.5;
    }
    let (yt, ys) = nice_ticks(y0, y1, 6);
    let (xt, xs) = nice_ticks(x0, x1, 10);
    let xs = xs.max(1.0);
    let xt: Vec<f64> = if xs > 1.0 {
        xt
    } else {
        xt.into_iter().filter(|v| v.fract() == 0.0).collect()
    };
    let label_w = yt
        .iter()
        .map(|&t| text_width(&tick_label(t, ys), LABEL_SCALE))
        .max()
        .unwrap_or(0) as i32;
    let th = text_height(LABEL_SCALE) as i32;
    let (left, right, top, bottom) = (label_w + 16, 16, 12, th + 16);
    let (pw, ph) = (WIDTH as i32 - left - right, HEIGHT as i32 - top - bottom);
    let fx = |x: f64| left + ((x - x0) / (x1 - x0) * pw as f64).round() as i32;
    let fy = |y: f64| top + ((1.0 - (y - y0) / (y1 - y0)) * ph as f64).round() as i32;
    let mut buf = vec![255u8; (WIDTH * HEIGHT * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
        let grid = RGBColor(225, 225, 225);
        for &t in &yt {
            let y = fy(t);
            root.draw(&PathElement::new(
                vec![(left, y), (left + pw, y)],
                grid.stroke_width(1),
            ))
            .map_err(draw_err)?;
            let s = tick_label(t, ys);
            text(
                &root,
                &s,
                left - 6 - text_width(&s, LABEL_SCALE) as i32,
                y - th / 2,
            )?;
        }
        for &t in &xt {
            let x = fx(t);
            root.draw(&PathElement::new(
                vec![(x, top), (x, top + ph)],
                grid.stroke_width(1),
            ))
            .map_err(draw_err)?;
            let s = tick_label(t, xs);
            text(
                &root,
                &s,
                x - text_width(&s, LABEL_SCALE) as i32 / 2,
                top + ph + 6,
            )?;
        }
        root.draw(&PathElement::new(
            vec![(left, top), (left, top + ph), (left + pw, top + ph)],
            BLACK.stroke_width(1),
        ))
        .map_err(draw_err)?;
        for s in series {
            let c = RGBColor(s.colour[0], s.colour[1], s.colour[2]);
            let p: Vec<(i32, i32)> = s
                .points
                .iter()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .map(|&(x, y)| (fx(x), fy(y)))
                .collect();
            root.draw(&PathElement::new(p.clone(), c.stroke_width(2)))
                .map_err(draw_err)?;
            for q in p {
                root.draw(&Circle::new(q, 3, c.filled()))
                    .map_err(draw_err)?;
            }
        }
        root.present().map_err(draw_err)?;
    }
    Ok(Figure {
        png: encode_png(&buf, WIDTH, HEIGHT)?,
        width: WIDTH,
        height: HEIGHT,
        range: (y0, y1),
    })
}

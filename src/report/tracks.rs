//! Dive tracks with their sidescan swaths over a map: the background is a heatmap (usually
//! the variance or the depth), each dive a black line from a dot at its start, each side's
//! swath `[min, max]` a translucent white band.

use plotters::prelude::*;

use super::heatmap::{colour_range, draw_bar, draw_cells, layout, Palette};
use super::{draw_err, encode_png, Figure, ReportError};
use crate::grid::Grid;
use crate::plan::Dive;

/// Tracks over a heatmap of `background` (see [`super::heatmap()`]; `range` fixes its colour
/// scale, default the values' range); `swath` is the ground range `[min, max]` seen on each
/// side, m.
pub fn tracks(
    grid: &Grid,
    background: &[f64],
    palette: Palette,
    range: Option<(f64, f64)>,
    dives: &[Dive],
    swath: [f64; 2],
) -> Result<Figure, ReportError> {
    let range = colour_range(grid, background, palette, range)?;
    let lay = layout(grid, range)?;
    let mut buf = vec![255u8; (lay.width * lay.height * 3) as usize];
    {
        let root =
            BitMapBackend::with_buffer(&mut buf, (lay.width, lay.height)).into_drawing_area();
        draw_cells(&root, &lay, grid, background, palette, range)?;
        draw_bar(&root, &lay, palette, range)?;
        let top = lay.pad + (lay.bar_h - lay.map_h) / 2;
        // Clip the swaths to the map.
        let map = root
            .clone()
            .shrink((lay.pad, top), (lay.map_w as u32, lay.map_h as u32));
        let px = |x: f64, y: f64| -> (i32, i32) {
            let s = lay.cell as f64 / grid.res;
            (
                ((x - grid.xmin) * s).round() as i32,
                ((grid.ymax() - y) * s).round() as i32,
            )
        };
        for d in dives {
            let (dx, dy) = (d.end[0] - d.start[0], d.end[1] - d.start[1]);
            let len = dx.hypot(dy);
            if len.is_nan() || len <= 0.0 {
                continue;
            }
            let (lx, ly) = (-dy / len, dx / len);
            for side in [-1.0, 1.0] {
                let at = |p: [f64; 2], r: f64| px(p[0] + side * lx * r, p[1] + side * ly * r);
                let poly = vec![
                    at(d.start, swath[0]),
                    at(d.end, swath[0]),
                    at(d.end, swath[1]),
                    at(d.start, swath[1]),
                ];
                map.draw(&Polygon::new(poly.clone(), WHITE.mix(0.2).filled()))
                    .map_err(draw_err)?;
                let mut outline = poly;
                outline.push(outline[0]);
                map.draw(&PathElement::new(outline, WHITE.mix(0.8).stroke_width(1)))
                    .map_err(draw_err)?;
            }
        }
        for d in dives {
            let (a, b) = (px(d.start[0], d.start[1]), px(d.end[0], d.end[1]));
            map.draw(&PathElement::new(vec![a, b], BLACK.stroke_width(2)))
                .map_err(draw_err)?;
            map.draw(&Circle::new(a, 4, BLACK.filled()))
                .map_err(draw_err)?;
        }
        root.present().map_err(draw_err)?;
    }
    Ok(Figure {
        png: encode_png(&buf, lay.width, lay.height)?,
        width: lay.width,
        height: lay.height,
        range,
    })
}

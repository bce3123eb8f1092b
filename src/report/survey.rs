//! The standard figure set of one survey, in one call (for `bathyplan demo` and the like):
//! the true bed, the final depth map, its variance, the error map, the tracks with their
//! swaths over the variance, and total variance and RMSE after each dive per strategy.

use super::chart::COLOURS;
use super::{heatmap, line_chart, tracks, Block, Figure, Palette, ReportError, Series};
use crate::grid::GridMap;
use crate::plan::Dive;

/// One strategy's per-dive figures: `(dive number, total variance m⁴, RMSE m)`.
#[derive(Debug, Clone, PartialEq)]
pub struct DiveSeries {
    /// Strategy name (legend).
    pub name: String,
    /// Per dive: `(dive number, total variance m⁴, RMSE m)`.
    pub dives: Vec<(usize, f64, f64)>,
}

/// A figure with the file name and caption it is written under.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedFigure {
    /// File name of the figure.
    pub name: String,
    /// Its caption.
    pub caption: String,
    /// The figure.
    pub figure: Figure,
}

/// The figure set: `truth` is the true depth at `map`'s cells (NaN off the bed), `flown` the
/// dives in flight order, `swath` the ground range `[min, max]` seen on each side.
pub fn survey_figures(
    truth: &[f64],
    map: &GridMap,
    flown: &[Dive],
    swath: [f64; 2],
    series: &[DiveSeries],
) -> Result<Vec<NamedFigure>, ReportError> {
    let g = &map.grid;
    if truth.len() != g.len() || map.depth.len() != g.len() || map.variance.len() != g.len() {
        return Err(ReportError::Input(format!(
            "truth ({}), depth ({}) and variance ({}) must each have the grid's {} cells",
            truth.len(),
            map.depth.len(),
            map.variance.len(),
            g.len()
        )));
    }
    let depth_range = heatmap::value_range(truth, Palette::Depth)
        .or_else(|| heatmap::value_range(&map.depth, Palette::Depth));
    let err: Vec<f64> = map.depth.iter().zip(truth).map(|(d, t)| d - t).collect();
    let fig = |name: &str, caption: &str, figure: Figure| NamedFigure {
        name: name.into(),
        caption: caption.into(),
        figure,
    };
    let mut out = vec![
        fig(
            "truth.png",
            "True bed: depth (m), north up",
            heatmap(g, truth, Palette::Depth, depth_range)?,
        ),
        fig(
            "depth.png",
            "Final map: depth (m), the true bed's colour scale",
            heatmap(g, &map.depth, Palette::Depth, depth_range)?,
        ),
        fig(
            "variance.png",
            "Final map: latent variance (m²)",
            heatmap(g, &map.variance, Palette::Magnitude, None)?,
        ),
        fig(
            "error.png",
            "Final map − true depth (m; red: map deeper than the bed)",
            heatmap(g, &err, Palette::Diverging, None)?,
        ),
        fig(
            "tracks.png",
            &format!(
                "The {} dives flown (dot at the start) with their swaths ({}–{} m each side) over the final variance (m²)",
                flown.len(),
                swath[0],
                swath[1]
            ),
            tracks(g, &map.variance, Palette::Magnitude, None, flown, swath)?,
        ),
    ];
    if !series.is_empty() {
        for (rmse, name, caption) in [
            (
                false,
                "total_variance.png",
                "Total variance (m⁴, y) after each dive (x)",
            ),
            (
                true,
                "rmse.png",
                "RMSE against the true bed (m, y) after each dive (x)",
            ),
        ] {
            let s: Vec<Series> = series
                .iter()
                .enumerate()
                .map(|(k, s)| Series {
                    name: s.name.clone(),
                    colour: COLOURS[k % COLOURS.len()],
                    points: s
                        .dives
                        .iter()
                        .map(|&(n, tv, r)| (n as f64, if rmse { r } else { tv }))
                        .collect(),
                })
                .collect();
            out.push(fig(name, caption, line_chart(&s)?));
        }
    }
    Ok(out)
}

/// The legend of [`survey_figures`]' line charts, as a report block.
pub fn legend(series: &[DiveSeries]) -> Block {
    Block::Legend(
        series
            .iter()
            .enumerate()
            .map(|(k, s)| (s.name.clone(), COLOURS[k % COLOURS.len()]))
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;

    #[test]
    fn the_set_has_every_figure_and_checks_sizes() {
        let grid = Grid::new(0.0, 0.0, 20.0, 10.0, 1.0).unwrap();
        let n = grid.len();
        let truth: Vec<f64> = (0..n).map(|k| 5.0 + (k % 7) as f64 * 0.1).collect();
        let map = GridMap {
            grid,
            depth: truth.iter().map(|d| d + 0.05).collect(),
            variance: (0..n).map(|k| (k % 5) as f64 * 0.01).collect(),
        };
        let dives = [Dive::new([2.0, 5.0], [18.0, 5.0])];
        let series = [
            DiveSeries {
                name: "a".into(),
                dives: vec![(1, 10.0, 0.5), (2, 4.0, 0.3)],
            },
            DiveSeries {
                name: "b".into(),
                dives: vec![(1, 10.0, 0.5), (2, 6.0, 0.4)],
            },
        ];
        let figs = survey_figures(&truth, &map, &dives, [1.0, 4.0], &series).unwrap();
        let names: Vec<&str> = figs.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "truth.png",
                "depth.png",
                "variance.png",
                "error.png",
                "tracks.png",
                "total_variance.png",
                "rmse.png"
            ]
        );
        assert!(figs.iter().all(|f| f.figure.png.starts_with(b"\x89PNG")));
        // The track figure differs from the plain variance heatmap: the swaths are drawn.
        assert_ne!(figs[2].figure.png, figs[4].figure.png);
        assert!(survey_figures(&truth[1..], &map, &dives, [1.0, 4.0], &series).is_err());
        assert!(matches!(legend(&series), Block::Legend(l) if l.len() == 2));
    }
}

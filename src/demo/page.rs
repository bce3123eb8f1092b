//! The demo's report: the standard survey figures ([`crate::report::survey_figures`]) of the
//! daemon's final map and tracks, and the comparison's per-dive charts, on one
//! self-contained HTML page (PNGs embedded; also returned as files to write beside it).

use crate::grid::GridMap;
use crate::plan::Dive;
use crate::report::survey::legend;
use crate::report::{
    html_page, survey_figures, Block, DiveSeries, NamedFigure, OutFile, ReportError,
};

use super::compare::Arm;

/// What the page shows besides the figures.
#[derive(Debug, Clone)]
pub struct PageInput<'a> {
    /// The lakebed's name.
    pub lakebed: &'a str,
    /// The demo's seed.
    pub seed: u64,
    /// Ground range `[min, max]` the sidescan sees on each side, m.
    pub swath: [f64; 2],
    /// Dive length, m.
    pub dive_length: f64,
    /// The true depth at the map's cells, NaN off the bed.
    pub truth: &'a [f64],
    /// The daemon's final map and the dives it flew.
    pub map: &'a GridMap,
    /// The dives the daemon flew, in order.
    pub flown: &'a [Dive],
    /// The comparison arms, the mission's first.
    pub arms: &'a [Arm],
    /// The comparison model's hyperparameters.
    pub model: &'a str,
    /// The summary lines, shown as paragraphs.
    pub summary: &'a [String],
}

/// `report.html` and the PNGs.
pub fn files(inp: &PageInput<'_>) -> Result<Vec<OutFile>, ReportError> {
    let series: Vec<DiveSeries> = inp
        .arms
        .iter()
        .map(|a| DiveSeries {
            name: a.name.clone(),
            dives: a
                .dives
                .iter()
                .map(|d| (d.n, d.total_variance, d.rmse))
                .collect(),
        })
        .collect();
    let figs = survey_figures(inp.truth, inp.map, inp.flown, inp.swath, &series)?;
    let mut blocks = vec![
        Block::Paragraph(format!(
            "The simulator flew the vehicle over the {} lakebed (seed {}) on pseudo-terminals; the onboard daemon (`bathyplan run`) mapped while it dived and chose the next dives at each surfacing. Dives are {} m long; the sidescan sees {}–{} m on each side.",
            inp.lakebed, inp.seed, inp.dive_length, inp.swath[0], inp.swath[1]
        )),
        Block::Heading("Summary".into()),
    ];
    blocks.extend(inp.summary.iter().map(|l| Block::Paragraph(l.clone())));
    blocks.push(Block::Heading("The daemon's map".into()));
    let (maps, charts): (Vec<&NamedFigure>, Vec<&NamedFigure>) = figs
        .iter()
        .partition(|f| !matches!(f.name.as_str(), "total_variance.png" | "rmse.png"));
    for f in maps {
        blocks.push(Block::Figure {
            figure: f.figure.clone(),
            caption: f.caption.clone(),
        });
    }
    blocks.push(Block::Heading(
        "Against the lawnmower and overlap patterns".into(),
    ));
    blocks.push(Block::Paragraph(format!(
        "Each arm starts from the same initial survey and flies the same number of dives; every dive is flown again by the simulator's record mode, reconstructed from its sonar and DVL bytes and mapped under one model learned from the initial dives ({}), so the total variances compare. The daemon itself re-learns its model at each surfacing: its own map's figures are in the summary above.",
        inp.model
    )));
    blocks.push(Block::Table {
        header: ["arm", "dives", "total variance (m⁴)", "RMSE (m)"]
            .map(String::from)
            .to_vec(),
        rows: inp
            .arms
            .iter()
            .filter_map(|a| {
                let d = a.dives.last()?;
                Some(vec![
                    a.name.clone(),
                    d.n.to_string(),
                    format!("{:.1}", d.total_variance),
                    format!("{:.3}", d.rmse),
                ])
            })
            .collect(),
    });
    blocks.push(legend(&series));
    for f in charts {
        blocks.push(Block::Figure {
            figure: f.figure.clone(),
            caption: f.caption.clone(),
        });
    }
    let html = html_page("bathyplan demo: an adaptive survey", &blocks);
    let mut out: Vec<OutFile> = figs
        .into_iter()
        .map(|f| OutFile {
            name: f.name,
            bytes: f.figure.png,
        })
        .collect();
    out.push(OutFile {
        name: "report.html".into(),
        bytes: html.into_bytes(),
    });
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::DiveMetrics;
    use crate::grid::Grid;

    #[test]
    fn the_page_embeds_every_figure_and_the_table() {
        let grid = Grid::new(0.0, 0.0, 20.0, 10.0, 1.0).unwrap();
        let truth: Vec<f64> = (0..grid.len()).map(|k| 4.0 + (k % 3) as f64).collect();
        let map = GridMap {
            grid,
            depth: truth.iter().map(|t| t + 0.1).collect(),
            variance: vec![0.01; grid.len()],
        };
        let m = |n, tv| DiveMetrics {
            n,
            total_variance: tv,
            rmse: 0.1,
        };
        let arms = [
            Arm {
                name: "mission".into(),
                flown: vec![],
                dives: vec![m(1, 9.0), m(2, 5.0)],
            },
            Arm {
                name: "lawnmower".into(),
                flown: vec![],
                dives: vec![m(1, 9.0), m(2, 7.0)],
            },
        ];
        let summary = vec!["dives flown: 2 of 2".to_string()];
        let flown = [Dive::new([1.0, 5.0], [19.0, 5.0])];
        let f = files(&PageInput {
            lakebed: "x <y>",
            seed: 1,
            swath: [1.0, 3.0],
            dive_length: 18.0,
            truth: &truth,
            map: &map,
            flown: &flown,
            arms: &arms,
            model: "σf 1",
            summary: &summary,
        })
        .unwrap();
        assert_eq!(f.len(), 8);
        let html = String::from_utf8(f.last().unwrap().bytes.clone()).unwrap();
        assert_eq!(html.matches("data:image/png;base64,").count(), 7);
        assert!(
            html.contains("x &lt;y&gt;")
                && html.contains("<td>lawnmower</td><td>2</td><td>7.0</td>")
        );
        assert!(f[..7].iter().all(|o| o.bytes.starts_with(b"\x89PNG")));
    }
}

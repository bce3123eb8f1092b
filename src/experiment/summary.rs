//! What an experiment writes: `metrics.json`, the PNG figures, `report.md` (the table and what
//! it shows) and the same as a self-contained `report.html`. Returned as named byte buffers;
//! the CLI writes them.

use crate::report::chart::COLOURS;
use crate::report::{
    self, heatmap, line_chart, Block, Figure, OutFile, Palette, ReportError, Series,
};

use super::metrics::{spread, DiveMetrics, Metrics, Run};
use super::{DepthSource, ExperimentOutput, ExperimentSettings, Kind, Site};

fn colour_of(strategies: &[String], s: &str) -> [u8; 3] {
    let k = strategies.iter().position(|x| x == s).unwrap_or(0);
    COLOURS[k % COLOURS.len()]
}

fn fmt_spread(v: &[f64], digits: usize) -> String {
    let (m, lo, hi) = spread(v);
    if v.len() <= 1 {
        format!("{m:.digits$}")
    } else {
        format!("{m:.digits$} [{lo:.digits$}–{hi:.digits$}]")
    }
}

/// Mean over seeds of a strategy's series, dive by dive.
fn mean_series(m: &Metrics, strategy: &str, source: DepthSource, rmse: bool) -> Vec<(f64, f64)> {
    let runs: Vec<_> = m
        .runs
        .iter()
        .filter(|r| r.strategy == strategy && r.depth_source == source)
        .collect();
    let n = runs.iter().map(|r| r.dives.len()).min().unwrap_or(0);
    (0..n)
        .map(|k| {
            let v: Vec<f64> = runs
                .iter()
                .map(|r| {
                    let d = r.dives[k];
                    if rmse {
                        d.rmse
                    } else {
                        d.total_variance
                    }
                })
                .collect();
            ((k + 1) as f64, spread(&v).0)
        })
        .collect()
}

/// How many seeds `a` ends strictly lower than every one of `others` on a measure.
fn wins(m: &Metrics, a: &str, others: &[&str], source: DepthSource, rmse: bool) -> (usize, usize) {
    let pick = |s: &str, seed: u64| {
        m.runs
            .iter()
            .find(|r| r.strategy == s && r.depth_source == source && r.seed == seed)
            .and_then(|r| r.dives.last())
            .map(|d| if rmse { d.rmse } else { d.total_variance })
    };
    let seeds: Vec<u64> = m
        .runs
        .iter()
        .filter(|r| r.strategy == a && r.depth_source == source)
        .map(|r| r.seed)
        .collect();
    let w = seeds
        .iter()
        .filter(|&&s| {
            let Some(va) = pick(a, s) else { return false };
            others.iter().all(|o| pick(o, s).is_none_or(|vo| va < vo))
        })
        .count();
    (w, seeds.len())
}

/// The findings in words, computed from the metrics (nothing here is written by hand).
fn findings(kind: Kind, m: &Metrics, sources: &[DepthSource]) -> Vec<String> {
    let mut out = Vec::new();
    let (lead, rivals): (&str, Vec<&str>) = match kind {
        Kind::Dives => ("variance", vec!["overlap", "lawnmower"]),
        Kind::Replan => ("selective", vec!["replan-0", "replan-1", "replan-2"]),
    };
    for &src in sources {
        let (wv, n) = wins(m, lead, &rivals, src, false);
        let (wr, _) = wins(m, lead, &rivals, src, true);
        out.push(format!(
            "{} arm: `{lead}` ends with less total variance than {} in {wv} of {n} seeds, and with a lower RMSE in {wr} of {n}.",
            src.name(),
            rivals.join(" and ")
        ));
        // Which strategy brought variance down soonest (mean over the run's dives and seeds).
        let mut avg: Vec<(f64, String)> = m
            .strategies()
            .into_iter()
            .filter(|s| s != "exhaustive")
            .map(|s| {
                let v: Vec<f64> = m
                    .runs
                    .iter()
                    .filter(|r| r.strategy == s && r.depth_source == src)
                    .flat_map(|r| r.dives.iter().map(|d| d.total_variance))
                    .collect();
                (spread(&v).0, s)
            })
            .filter(|(v, _)| v.is_finite())
            .collect();
        avg.sort_by(|a, b| a.0.total_cmp(&b.0));
        let list: Vec<String> = avg.iter().map(|(v, s)| format!("`{s}` {v:.1}")).collect();
        out.push(format!(
            "{} arm: total variance averaged over the dives, lowest first: {} m⁴.",
            src.name(),
            list.join(", ")
        ));
        if kind == Kind::Replan {
            let (w0, n) = wins(m, "replan-2", &["replan-0"], src, false);
            out.push(format!(
                "{} arm: two re-planning cycles end with less total variance than none in {w0} of {n} seeds.",
                src.name()
            ));
        }
        if kind == Kind::Dives {
            let ex = m.finals("exhaustive", src);
            let va = m.finals(lead, src);
            if let (Some(e), false) = (ex.first(), va.is_empty()) {
                let ev: Vec<f64> = ex.iter().map(|d| d.rmse).collect();
                let vv: Vec<f64> = va.iter().map(|d| d.rmse).collect();
                out.push(format!(
                    "{} arm: the exhaustive pattern ({} dives) reaches RMSE {:.3} m against {:.3} m for `{lead}` with {} dives.",
                    src.name(),
                    e.n,
                    spread(&ev).0,
                    spread(&vv).0,
                    va[0].n
                ));
            }
        }
    }
    out
}

/// One table row from the runs of one strategy (or ablation) and source, over seeds.
fn row(source: DepthSource, label: String, runs: &[&Run]) -> Option<Vec<String>> {
    let last: Vec<DiveMetrics> = runs
        .iter()
        .filter_map(|r| r.dives.last().copied())
        .collect();
    let first = last.first()?;
    let tv: Vec<f64> = last.iter().map(|d| d.total_variance).collect();
    let rm: Vec<f64> = last.iter().map(|d| d.rmse).collect();
    let area: Vec<f64> = runs
        .iter()
        .map(|r| spread(&r.dives.iter().map(|d| d.total_variance).collect::<Vec<_>>()).0)
        .collect();
    Some(vec![
        source.name().to_string(),
        label,
        first.n.to_string(),
        fmt_spread(&tv, 1),
        fmt_spread(&rm, 3),
        fmt_spread(&area, 1),
    ])
}

fn table(m: &Metrics, sources: &[DepthSource]) -> (Vec<String>, Vec<Vec<String>>) {
    let header = [
        "depth source",
        "strategy",
        "dives",
        "final total variance (m⁴)",
        "final RMSE (m)",
        "total variance averaged over the dives (m⁴)",
    ]
    .map(String::from)
    .to_vec();
    let mut rows = Vec::new();
    for &src in sources {
        for s in m.strategies() {
            let runs: Vec<&Run> = m
                .runs
                .iter()
                .filter(|r| r.strategy == s && r.depth_source == src)
                .collect();
            rows.extend(row(src, s.clone(), &runs));
        }
        let mut variants: Vec<String> = Vec::new();
        for a in m.ablations.iter().filter(|a| a.run.depth_source == src) {
            if !variants.contains(&a.variant) {
                variants.push(a.variant.clone());
            }
        }
        for v in variants {
            let runs: Vec<&Run> = m
                .ablations
                .iter()
                .filter(|a| a.variant == v && a.run.depth_source == src)
                .map(|a| &a.run)
                .collect();
            rows.extend(row(src, format!("variance, {v}"), &runs));
        }
    }
    (header, rows)
}

fn markdown_table(header: &[String], rows: &[Vec<String>]) -> String {
    let mut s = format!(
        "| {} |\n|{}\n",
        header.join(" | "),
        " --- |".repeat(header.len())
    );
    for r in rows {
        s.push_str(&format!("| {} |\n", r.join(" | ")));
    }
    s
}

/// Every output file of an experiment.
pub fn files(
    kind: Kind,
    site: &Site,
    settings: &ExperimentSettings,
    out: &ExperimentOutput,
    seconds: f64,
) -> Result<Vec<OutFile>, ReportError> {
    let m = &out.metrics;
    let mut files = vec![OutFile {
        name: "metrics.json".into(),
        bytes: m.to_json().into_bytes(),
    }];
    let mut md = String::new();
    let mut blocks = Vec::new();
    let title = format!("bathyplan experiment {} — {}", kind.name(), site.name);
    md.push_str(&format!("# {title}\n\n"));
    let para = |md: &mut String, blocks: &mut Vec<Block>, t: String| {
        md.push_str(&t);
        md.push_str("\n\n");
        blocks.push(Block::Paragraph(t));
    };
    let intro = match kind {
        Kind::Dives => "§4.2: evenly spaced initial dives, then each strategy's dives; every dive flown by the simulator and reconstructed from its sonar and DVL bytes (sonar arm), or sampled from the true bed at the same footprint with the reconstruction's noise model (oracle arm). Total variance is ∑ latent variance × cell area of the GP map; RMSE is against the true bed over every cell.",
        Kind::Replan => "§4.3: six dives chosen from pre-run crisscross candidates over a square area, with 0, 1 or 2 re-planning cycles or the selective policy.",
    };
    para(&mut md, &mut blocks, intro.to_string());
    for n in &out.notes {
        para(&mut md, &mut blocks, n.clone());
    }
    para(
        &mut md,
        &mut blocks,
        format!(
            "{} seed(s); computed in {seconds:.1} s. Table: mean over seeds [min–max]; `dives` counts every dive of the run, the shared first ones included; the last column averages the total variance after each of them (lower: variance came down sooner).",
            settings.seeds
        ),
    );
    let (header, rows) = table(m, &settings.sources);
    md.push_str(&markdown_table(&header, &rows));
    md.push('\n');
    blocks.push(Block::Table {
        header: header.clone(),
        rows: rows.clone(),
    });
    md.push_str("## What it shows\n\n");
    blocks.push(Block::Heading("What it shows".into()));
    for f in findings(kind, m, &settings.sources) {
        para(&mut md, &mut blocks, format!("- {f}"));
    }

    let add = |files: &mut Vec<OutFile>,
               md: &mut String,
               blocks: &mut Vec<Block>,
               name: String,
               fig: Figure,
               caption: String| {
        md.push_str(&format!("![{caption}]({name})\n\n*{caption}*\n\n"));
        files.push(OutFile {
            name,
            bytes: fig.png.clone(),
        });
        blocks.push(Block::Figure {
            figure: fig,
            caption,
        });
    };
    md.push_str("## Figures\n\n");
    blocks.push(Block::Heading("Figures".into()));
    let strategies = m.strategies();
    let legend: Vec<(String, [u8; 3])> = strategies
        .iter()
        .map(|s| (s.clone(), colour_of(&strategies, s)))
        .collect();
    let legend_md: Vec<String> = legend
        .iter()
        .map(|(n, c)| format!("{n} (#{:02x}{:02x}{:02x})", c[0], c[1], c[2]))
        .collect();
    md.push_str(&format!("Line colours: {}.\n\n", legend_md.join(", ")));
    blocks.push(Block::Legend(legend));
    for &src in &settings.sources {
        for (rmse, what, unit) in [(false, "total variance", "m⁴"), (true, "RMSE", "m")] {
            let series: Vec<Series> = strategies
                .iter()
                .map(|s| Series {
                    name: s.clone(),
                    colour: colour_of(&strategies, s),
                    points: mean_series(m, s, src, rmse),
                })
                .filter(|s| !s.points.is_empty())
                .collect();
            if series.is_empty() {
                continue;
            }
            let fig = line_chart(&series)?;
            let caption = format!(
                "{} arm: {what} ({unit}, y axis) after each dive (x axis), mean over seeds",
                src.name()
            );
            let name = format!(
                "{}_{}.png",
                if rmse { "rmse" } else { "variance" },
                src.name()
            );
            add(&mut files, &mut md, &mut blocks, name, fig, caption);
        }
    }
    // Maps of seed 1: the true bed, then per source the lead strategy's depth, variance and
    // error, and every strategy's tracks over its final variance (one colour scale per source).
    let grid = out.finals.first().map(|f| f.map.grid).unwrap_or(site.grid);
    let truth: Vec<f64> = (0..grid.len())
        .map(|k| {
            let (x, y) = grid.centre_of(k);
            site.bed.depth(x, y).unwrap_or(f64::NAN)
        })
        .collect();
    let depth_range = heatmap::value_range(&truth, Palette::Depth);
    let fig = report::heatmap(&grid, &truth, Palette::Depth, depth_range)?;
    add(
        &mut files,
        &mut md,
        &mut blocks,
        "truth.png".into(),
        fig,
        "True bed: depth (m), north up".into(),
    );
    let lead = match kind {
        Kind::Dives => "variance",
        Kind::Replan => "selective",
    };
    for &src in &settings.sources {
        let finals: Vec<_> = out
            .finals
            .iter()
            .filter(|f| f.seed == 1 && f.depth_source == src)
            .collect();
        if let Some(f) = finals.iter().find(|f| f.strategy == lead) {
            let fig = report::heatmap(&grid, &f.map.depth, Palette::Depth, depth_range)?;
            add(&mut files, &mut md, &mut blocks, format!("depth_{lead}_{}.png", src.name()), fig,
                format!("{} arm, `{lead}`, seed 1: final map depth (m), same colour scale as the true bed", src.name()));
            let err: Vec<f64> = f.map.depth.iter().zip(&truth).map(|(d, t)| d - t).collect();
            let fig = report::heatmap(&grid, &err, Palette::Diverging, None)?;
            add(
                &mut files,
                &mut md,
                &mut blocks,
                format!("error_{lead}_{}.png", src.name()),
                fig,
                format!(
                    "{} arm, `{lead}`, seed 1: map − true depth (m; red: map deeper than the bed)",
                    src.name()
                ),
            );
        }
        let vmax = finals
            .iter()
            .flat_map(|f| f.map.variance.iter())
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0_f64, f64::max)
            .max(1e-9);
        for f in &finals {
            // The same colour scale for every strategy of a source.
            let fig = report::tracks(
                &grid,
                &f.map.variance,
                Palette::Magnitude,
                Some((0.0, vmax)),
                &f.flown,
                settings.swath,
            )?;
            add(&mut files, &mut md, &mut blocks, format!("tracks_{}_{}.png", f.strategy, src.name()), fig,
                format!("{} arm, `{}`, seed 1: the {} dives flown (dot at the start) with their swaths ({}–{} m each side) over the final variance (m²)",
                    src.name(), f.strategy, f.flown.len(), settings.swath[0], settings.swath[1]));
        }
    }
    files.push(OutFile {
        name: "report.md".into(),
        bytes: md.into_bytes(),
    });
    files.push(OutFile {
        name: "report.html".into(),
        bytes: report::html_page(&title, &blocks).into_bytes(),
    });
    Ok(files)
}

//! `metrics.json`: per run (seed, strategy, depth source) the map's total variance and RMSE
//! against the true bed after every dive, and the summaries the report's table shows.

use serde::Serialize;

use super::DepthSource;

/// The map after dive `n` (1-based, counting every dive of the run).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DiveMetrics {
    /// Dives flown so far, 1-based.
    pub n: usize,
    /// ∑ latent variance × cell area over the grid, m⁴.
    pub total_variance: f64,
    /// Root mean square of map depth − true depth over the cells on the bed, m.
    pub rmse: f64,
}

/// One run: a seed, a strategy and a depth source.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Run {
    /// The seed.
    pub seed: u64,
    /// Strategy name (see `STRATEGIES` in `dives`, or the re-planning policy's name).
    pub strategy: String,
    /// Sonar or oracle depths.
    pub depth_source: DepthSource,
    /// The map's figures after each dive.
    pub dives: Vec<DiveMetrics>,
}

/// An ablation run: a [`Run`] of the variance strategy with one setting changed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AblationRun {
    /// What was changed: `augmented`, `objective=exact`, `alpha=A`.
    pub variant: String,
    /// The run, its fields flattened into the ablation's JSON object.
    #[serde(flatten)]
    pub run: Run,
}

/// The whole `metrics.json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// `dives` or `replan`.
    pub experiment: &'static str,
    /// The lakebed's name.
    pub lakebed: String,
    /// Every strategy's run, per seed and depth source.
    pub runs: Vec<Run>,
    /// Ablations (only `dives`); separate from `runs` so `runs` holds the strategies alone.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub ablations: Vec<AblationRun>,
}

impl Metrics {
    /// Pretty JSON, with a trailing newline.
    pub fn to_json(&self) -> String {
        let mut s = serde_json::to_string_pretty(self).expect("metrics serialise");
        s.push('\n');
        s
    }

    /// Strategy names in first-seen order.
    pub fn strategies(&self) -> Vec<String> {
        let mut out: Vec<String> = Vec::new();
        for r in &self.runs {
            if !out.contains(&r.strategy) {
                out.push(r.strategy.clone());
            }
        }
        out
    }

    /// Final dive of every run of `strategy` and `source`, over seeds.
    pub fn finals(&self, strategy: &str, source: DepthSource) -> Vec<DiveMetrics> {
        self.runs
            .iter()
            .filter(|r| r.strategy == strategy && r.depth_source == source)
            .filter_map(|r| r.dives.last().copied())
            .collect()
    }
}

/// Mean, minimum and maximum of some values (`NaN`s if empty).
pub fn spread(v: &[f64]) -> (f64, f64, f64) {
    if v.is_empty() {
        return (f64::NAN, f64::NAN, f64::NAN);
    }
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    (mean, lo, hi)
}

/// Total variance and RMSE of a map against the true bed at its cells.
pub fn measure(map: &crate::grid::GridMap, truth: &[Option<f64>], n: usize) -> DiveMetrics {
    let (mut se, mut k) = (0.0, 0usize);
    for (d, t) in map.depth.iter().zip(truth) {
        if let Some(t) = t {
            se += (d - t).powi(2);
            k += 1;
        }
    }
    DiveMetrics {
        n,
        total_variance: map.total_variance(),
        rmse: if k == 0 {
            f64::NAN
        } else {
            (se / k as f64).sqrt()
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Grid, GridMap};

    #[test]
    fn rmse_counts_only_cells_on_the_bed() {
        let grid = Grid::new(0.0, 0.0, 3.0, 1.0, 1.0).unwrap();
        let map = GridMap {
            grid,
            depth: vec![1.0, 2.0, 100.0],
            variance: vec![0.5, 0.25, 0.25],
        };
        let m = measure(&map, &[Some(2.0), Some(4.0), None], 7);
        assert_eq!(m.n, 7);
        assert!((m.rmse - (2.5f64).sqrt()).abs() < 1e-12);
        assert!((m.total_variance - 1.0).abs() < 1e-12);
        assert_eq!(spread(&[3.0, 1.0, 2.0]), (2.0, 1.0, 3.0));
    }
}

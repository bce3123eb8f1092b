//! The paper's experiments reproduced through the pipeline: §4.2 ([`dives`]: strategies
//! compared dive by dive) and §4.3 ([`replan`]: re-planning cycles over pre-run dives).
//!
//! Every dive is flown by the simulator's offline record mode, its sonar and DVL bytes are
//! decoded and reconstructed into depth points ([`sonar`]), the points go into a GP map and
//! the planner chooses from that map. An *oracle* arm ([`oracle`]) samples the true bed at the
//! same sonar footprints instead, so what the planner is worth is separated from how good the
//! reconstruction is. After every dive the map's total variance and its RMSE against the true
//! bed are recorded ([`metrics`]).
//!
//! Pure: no file, clock or thread of its own (the map's tile solver may use its threads);
//! the CLI writes what [`ExperimentOutput`] holds.

pub mod dives;
pub mod flight;
pub mod metrics;
pub mod model;
pub mod oracle;
pub mod replan;
pub mod sonar;
pub mod summary;
pub mod world;

use serde::Serialize;

use crate::config::Config;
use crate::grid::{Grid, GridMap};
use crate::lakebed::Lakebed;
use crate::plan::Dive;

pub use metrics::{DiveMetrics, Metrics, Run};

/// Where a run's depth points come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DepthSource {
    /// Simulated sonar and DVL bytes, decoded and reconstructed (shape-from-shading).
    Sonar,
    /// The true bed sampled at the sonar footprint, with the reconstruction's noise model.
    Oracle,
}

impl DepthSource {
    /// The name in `metrics.json` and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            DepthSource::Sonar => "sonar",
            DepthSource::Oracle => "oracle",
        }
    }

    /// The map settings for this source's points: the reconstruction's errors are shared
    /// within `map.point_error_length`; the oracle's soundings get independent noise by
    /// construction, so its map takes them as independent.
    pub fn map_config(self, mc: &crate::gp::MapConfig) -> crate::gp::MapConfig {
        match self {
            DepthSource::Sonar => mc.clone(),
            DepthSource::Oracle => crate::gp::MapConfig {
                point_error_length: 0.0,
                ..mc.clone()
            },
        }
    }
}

impl std::str::FromStr for DepthSource {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "sonar" => Ok(DepthSource::Sonar),
            "oracle" => Ok(DepthSource::Oracle),
            _ => Err(format!("depth source `{s}`: expected sonar or oracle")),
        }
    }
}

/// Which experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// §4.2: initial dives, then strategies compared dive by dive.
    Dives,
    /// §4.3: six of twenty pre-run crisscross dives, with re-planning.
    Replan,
}

impl Kind {
    /// The name in `metrics.json` and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Dives => "dives",
            Kind::Replan => "replan",
        }
    }
}

/// The experiment's own geometry and budgets (the `[map]`, `[plan]` and `[recon]` sections
/// of the config supply everything else; these override `plan.dive_length` and the swath so
/// the default is the paper-like setting whatever the config's survey defaults are).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExperimentSettings {
    /// Dive length of `dives` (initial dives, planner candidates, patterns), m.
    pub dive_length: f64,
    /// Ground range `[min, max]` the sidescan sees on each side, m: the planner's swath, the
    /// reconstruction's cut-off and the oracle's footprint.
    pub swath: [f64; 2],
    /// Evenly spaced dives flown before any strategy chooses (`dives`).
    pub initial_dives: usize,
    /// Dives each strategy then chooses (`dives`).
    pub strategy_dives: usize,
    /// Dives chosen from the candidates (`replan`).
    pub replan_budget: usize,
    /// Pre-run dives per direction (N–S and E–W) in `replan`.
    pub replan_lines: usize,
    /// `selective` re-plans when a fresh plan's predicted reduction beats the kept plan's by
    /// more than this fraction.
    pub selective_threshold: f64,
    /// Seeds `1..=seeds`.
    pub seeds: u64,
    /// Depth sources to run.
    pub sources: Vec<DepthSource>,
    /// Ablations of `dives` (augmented kernel, exact objective, α) on the oracle arm.
    pub ablations: bool,
    /// α values of the α ablation.
    pub alphas: Vec<f64>,
    /// Spacing of the oracle's soundings along and across the swath, m.
    pub oracle_spacing: f64,
}

impl Default for ExperimentSettings {
    fn default() -> Self {
        ExperimentSettings {
            dive_length: 50.0,
            swath: [2.0, 12.0],
            initial_dives: 3,
            strategy_dives: 3,
            replan_budget: 6,
            replan_lines: 10,
            selective_threshold: 0.05,
            seeds: 1,
            sources: vec![DepthSource::Sonar, DepthSource::Oracle],
            ablations: true,
            alphas: vec![0.5, 2.0],
            oracle_spacing: 0.5,
        }
    }
}

impl ExperimentSettings {
    /// Check values that would make the experiment meaningless; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        let pos = |v: f64, k: &str| crate::validate::positive(k, v);
        pos(self.dive_length, "dive length")?;
        pos(self.swath[1], "swath max")?;
        pos(self.oracle_spacing, "oracle spacing")?;
        if !(self.swath[0].is_finite() && self.swath[0] >= 0.0 && self.swath[0] < self.swath[1]) {
            return Err(format!(
                "swath {},{}: need 0 ≤ MIN < MAX",
                self.swath[0], self.swath[1]
            ));
        }
        if self.initial_dives == 0 || self.strategy_dives == 0 || self.replan_budget == 0 {
            return Err("dive budgets must be at least 1".into());
        }
        if self.replan_lines < 2 {
            return Err(format!(
                "replan lines = {}: need at least 2 per direction",
                self.replan_lines
            ));
        }
        if !(self.selective_threshold.is_finite() && self.selective_threshold >= 0.0) {
            return Err(format!(
                "selective threshold = {}: must be ≥ 0",
                self.selective_threshold
            ));
        }
        if self.seeds == 0 {
            return Err("seeds = 0: run at least one".into());
        }
        if self.sources.is_empty() {
            return Err("no depth source to run".into());
        }
        for &a in &self.alphas {
            pos(a, "alpha")?;
        }
        Ok(())
    }
}

/// A lakebed with its name and the survey grid over it (also the operating area).
#[derive(Debug, Clone)]
pub struct Site {
    /// Name for the report: a built-in bed's name or the file name.
    pub name: String,
    /// The true bed.
    pub bed: Lakebed,
    /// The grid the maps and metrics use.
    pub grid: Grid,
}

impl Site {
    /// A built-in bed over the simulator's default extent (`0,0,100,50`), or `None`.
    pub fn built_in(name: &str, resolution: f64) -> Option<Result<Site, String>> {
        let bed = Lakebed::built_in(name)?;
        Some(
            Grid::new(0.0, 0.0, 100.0, 50.0, resolution).map(|grid| Site {
                name: name.to_string(),
                bed,
                grid,
            }),
        )
    }

    /// A gridded bed over its own extent, mapped at `resolution`.
    pub fn from_asc(
        name: &str,
        asc: crate::grid::AscGrid,
        resolution: f64,
    ) -> Result<Site, String> {
        let g = asc.grid;
        let grid = Grid::new(g.xmin, g.ymin, g.xmax(), g.ymax(), resolution)?;
        Ok(Site {
            name: name.to_string(),
            bed: Lakebed::Grid(asc),
            grid,
        })
    }

    /// The true bed at the survey grid's cell centres (`None` off a gridded bed).
    pub fn truth(&self) -> Vec<Option<f64>> {
        (0..self.grid.len())
            .map(|k| {
                let (x, y) = self.grid.centre_of(k);
                self.bed.depth(x, y)
            })
            .collect()
    }
}

/// Failures of an experiment, with what was being done.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// The experiment settings are invalid.
    #[error("experiment settings: {0}")]
    Settings(String),
    /// The configuration is invalid for the experiment.
    #[error("config: {0}")]
    Config(String),
    /// A step of one run failed.
    #[error("seed {seed}, {source_name} arm: {what}: {msg}")]
    Step {
        /// The run's seed.
        seed: u64,
        /// The arm's depth source (`sonar`, `oracle`).
        source_name: &'static str,
        /// The step that failed.
        what: String,
        /// Its error.
        msg: String,
    },
}

/// The final state of one run, for the figures.
#[derive(Debug, Clone)]
pub struct FinalRun {
    /// The run's seed.
    pub seed: u64,
    /// Strategy or policy name, as in [`Run::strategy`].
    pub strategy: String,
    /// Sonar or oracle depths.
    pub depth_source: DepthSource,
    /// Dives in the order flown.
    pub flown: Vec<Dive>,
    /// The map after the last dive.
    pub map: GridMap,
}

/// What an experiment produced: the metrics, the last maps and tracks, and counts for the
/// report.
#[derive(Debug, Clone)]
pub struct ExperimentOutput {
    /// The figures of every run (`metrics.json`).
    pub metrics: Metrics,
    /// The final state of every run, for the figures.
    pub finals: Vec<FinalRun>,
    /// Lines of facts for the report (hyperparameters learned, re-plans made, points).
    pub notes: Vec<String>,
}

impl ExperimentOutput {
    /// Record one finished run: its per-dive figures in the metrics and its final state for
    /// the figures.
    pub(crate) fn push_run(
        &mut self,
        seed: u64,
        strategy: String,
        depth_source: DepthSource,
        f: flight::Flight,
    ) {
        self.finals.push(FinalRun {
            seed,
            strategy: strategy.clone(),
            depth_source,
            flown: f.flown,
            map: f.map.map().clone(),
        });
        self.metrics.runs.push(Run {
            seed,
            strategy,
            depth_source,
            dives: f.series,
        });
    }
}

/// Run one experiment on one site.
pub fn run(
    kind: Kind,
    site: &Site,
    cfg: &Config,
    settings: &ExperimentSettings,
) -> Result<ExperimentOutput, ExperimentError> {
    settings.validate().map_err(ExperimentError::Settings)?;
    cfg.validate().map_err(ExperimentError::Config)?;
    match kind {
        Kind::Dives => dives::run(site, cfg, settings),
        Kind::Replan => replan::run(site, cfg, settings),
    }
}

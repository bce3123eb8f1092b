//! `bathyplan demo`: a whole adaptive mission (the simulator on pseudo-terminals, the onboard
//! daemon against it) compared with the lawnmower and overlap patterns at the same budget.
//! This module holds the demo's pure parts: the set-up both programs get ([`Setup`]), the
//! comparison through the experiment pipeline ([`compare`]), the report page ([`page`]) and
//! the five-line summary ([`summary`]). The CLI (`src/cli/demo.rs`) runs the processes,
//! shows progress and writes the files.

pub mod compare;
pub mod page;
pub mod summary;

use std::path::{Path, PathBuf};

use crate::config::Config;
use crate::experiment::{ExperimentSettings, Site};
use crate::grid::AscGrid;
use crate::lakebed::Lakebed;
use crate::policy::PolicyKind;
use crate::sim::Scenario;

/// Dives in all (the initial survey included) when `--budget` is not given.
pub const DEFAULT_BUDGET: usize = 6;

/// Where the demo's lakebed comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum BedSource {
    /// A built-in bed by name, over the simulator's default extent (100 m × 50 m).
    BuiltIn(String),
    /// An ESRI ASCII grid of depth, over its own extent.
    File(PathBuf),
}

impl BedSource {
    /// A built-in bed's name, or else a path to an `.asc` file.
    pub fn parse(spec: &str) -> BedSource {
        if Lakebed::built_in(spec).is_some() {
            BedSource::BuiltIn(spec.to_string())
        } else {
            BedSource::File(PathBuf::from(spec))
        }
    }
}

/// Why the demo cannot start: each message names the flag, file or key.
#[derive(Debug, thiserror::Error)]
pub enum DemoError {
    /// The `--lakebed` cannot be used.
    #[error("--lakebed {path}: {msg}")]
    Lakebed {
        /// The `--lakebed` argument.
        path: String,
        /// Why not.
        msg: String,
    },
    /// A budget below two dives.
    #[error("--budget {0}: need at least 2 dives (an initial survey and one planned dive)")]
    Budget(usize),
    /// The demo's configuration failed validation.
    #[error("demo configuration: {0}")]
    Config(String),
}

/// What was asked on the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// The lakebed to survey.
    pub bed: BedSource,
    /// `None`: the configuration's `policy.kind`.
    pub policy: Option<PolicyKind>,
    /// Seed of the simulator and the comparison.
    pub seed: u64,
    /// Dives in all, initial survey included.
    pub budget: usize,
}

/// Everything the two programs and the comparison share, checked before anything runs.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The lakebed, its name and its grid.
    pub site: Site,
    /// The daemon's configuration: the site's bounds, the budget, the policy, the demo's
    /// dive length and swath.
    pub cfg: Config,
    /// The simulator's scenario (seed, lakebed, sonar range matched to the swath).
    pub scenario: Scenario,
    /// The experiment geometry the comparison flies (dive length, swath).
    pub settings: ExperimentSettings,
    /// Seed of the simulator and the comparison.
    pub seed: u64,
    /// Dives in all, initial survey included.
    pub budget: usize,
}

/// Initial dives for a budget: three (the paper's) when the budget allows three planned
/// ones after them, else half the budget, at least one.
pub fn initial_count(budget: usize) -> usize {
    (budget / 2).clamp(1, 3)
}

impl Setup {
    /// Build and check the set-up from the request and the base configuration (`--config`
    /// or the defaults). The dive length and swath are the experiment's defaults
    /// ([`ExperimentSettings`]): with the survey defaults of `[plan]` (100 m dives, 30 m swath) the
    /// initial survey alone would cover the paper's site, leaving nothing to choose.
    pub fn new(req: &Request, base: &Config) -> Result<Setup, DemoError> {
        if req.budget < 2 {
            return Err(DemoError::Budget(req.budget));
        }
        let res = base.map.resolution;
        let site = match &req.bed {
            BedSource::BuiltIn(name) => Site::built_in(name, res)
                .expect("a built-in name")
                .map_err(DemoError::Config)?,
            BedSource::File(path) => site_from_file(path, res)?,
        };
        let settings = ExperimentSettings::default();
        let g = site.grid;
        let mut cfg = base.clone();
        cfg.mission.bounds = [g.xmin, g.ymin, g.xmax(), g.ymax()];
        cfg.mission.budget = req.budget;
        cfg.mission.initial_dives = initial_count(req.budget);
        cfg.mission.initial_plan = None;
        if let Some(p) = req.policy {
            cfg.policy.kind = p;
        }
        cfg.plan.dive_length = settings.dive_length;
        cfg.plan.swath_min = settings.swath[0];
        cfg.plan.swath_max = settings.swath[1];
        // The reconstruction keeps what the planner assumes the sonar sees (as the
        // experiment's sonar arm does).
        cfg.recon = cfg.recon.clone().within_swath(settings.swath[1]);
        let long_side = (g.xmax() - g.xmin).max(g.ymax() - g.ymin);
        if long_side < settings.dive_length {
            return Err(DemoError::Lakebed {
                path: site.name.clone(),
                msg: format!(
                    "the bed is {long_side:.1} m on its long side; the demo's dives are {} m long",
                    settings.dive_length
                ),
            });
        }

        let mut scenario = Scenario {
            seed: req.seed,
            ..Scenario::default()
        };
        match &req.bed {
            BedSource::BuiltIn(name) => {
                scenario.lakebed.name = Some(name.clone());
                scenario.lakebed.file = None;
            }
            BedSource::File(path) => {
                scenario.lakebed.name = None;
                scenario.lakebed.file =
                    Some(std::fs::canonicalize(path).unwrap_or_else(|_| path.clone()));
            }
        }
        // The comparison's world picks the sonar range for this bed and swath; the live
        // simulator must fly the same sonar.
        let world = crate::experiment::world::World::new(&site, &cfg, &settings, req.seed);
        scenario.sonar.range = world.sonar_range();
        cfg.mission.origin = Some(scenario.origin);
        cfg.validate().map_err(DemoError::Config)?;
        Ok(Setup {
            site,
            cfg,
            scenario,
            settings,
            seed: req.seed,
            budget: req.budget,
        })
    }

    /// The scenario as a TOML file for `bathyplan sim --scenario` (absolute lakebed path).
    pub fn scenario_toml(&self) -> String {
        let body = toml::to_string(&self.scenario).expect("a scenario serialises");
        format!("# Written by `bathyplan demo`: the simulator's scenario.\n{body}")
    }

    /// The true depth at the survey grid's cells, NaN off the bed (for the figures).
    pub fn truth_nan(&self) -> Vec<f64> {
        self.site
            .truth()
            .into_iter()
            .map(|t| t.unwrap_or(f64::NAN))
            .collect()
    }
}

fn site_from_file(path: &Path, res: f64) -> Result<Site, DemoError> {
    let err = |msg: String| DemoError::Lakebed {
        path: path.display().to_string(),
        msg,
    };
    if !path.exists() {
        return Err(err(format!(
            "no such file (and not a built-in bed: {})",
            Lakebed::BUILT_IN.join(", ")
        )));
    }
    let asc = AscGrid::read(path).map_err(|e| err(e.to_string()))?;
    if asc.values.iter().all(|v| v.is_none()) {
        return Err(err("the grid has no depth values (all NODATA)".into()));
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string());
    Site::from_asc(&name, asc, res).map_err(err)
}

/// RMSE of a constant guess at the true bed's mean depth (its standard deviation over the
/// cells on the bed): what a map that learned nothing but the mean would score.
pub fn flat_guess_rmse(truth: &[Option<f64>]) -> f64 {
    let v: Vec<f64> = truth.iter().flatten().copied().collect();
    if v.is_empty() {
        return f64::NAN;
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    (v.iter().map(|z| (z - mean).powi(2)).sum::<f64>() / n).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn req(bed: BedSource, budget: usize) -> Request {
        Request {
            bed,
            policy: Some(PolicyKind::Selective),
            seed: 7,
            budget,
        }
    }

    #[test]
    fn the_setup_carries_bounds_budget_policy_and_geometry_to_both_programs() {
        let s = Setup::new(
            &req(BedSource::BuiltIn("paper-site".into()), 6),
            &Config::default(),
        )
        .unwrap();
        assert_eq!(s.cfg.mission.bounds, [0.0, 0.0, 100.0, 50.0]);
        assert_eq!((s.cfg.mission.budget, s.cfg.mission.initial_dives), (6, 3));
        assert_eq!(s.cfg.policy.kind, PolicyKind::Selective);
        assert_eq!(s.cfg.plan.dive_length, s.settings.dive_length);
        assert_eq!(
            [s.cfg.plan.swath_min, s.cfg.plan.swath_max],
            s.settings.swath
        );
        assert_eq!(s.cfg.mission.origin, Some(s.scenario.origin));
        assert_eq!(s.scenario.seed, 7);
        // The scenario file reads back as the same scenario.
        let back = Scenario::parse(&s.scenario_toml(), Path::new("demo.toml")).unwrap();
        assert_eq!(back, s.scenario);
        assert_eq!(back.load_lakebed().unwrap(), Lakebed::PaperSite);
    }

    #[test]
    fn initial_survey_shrinks_with_the_budget() {
        assert_eq!([2, 3, 4, 5, 6, 9].map(initial_count), [1, 1, 2, 2, 3, 3]);
    }

    #[test]
    fn bad_requests_name_the_flag_or_file() {
        let e = Setup::new(
            &req(BedSource::File("/nonexistent/bed.asc".into()), 6),
            &Config::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("--lakebed /nonexistent/bed.asc") && e.contains("no such file"));
        let e = Setup::new(
            &req(BedSource::BuiltIn("flat".into()), 1),
            &Config::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("--budget 1"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let bad = dir.path().join("bad.asc");
        std::fs::write(&bad, "ncols 3\nnrows x\n").unwrap();
        let e = Setup::new(&req(BedSource::File(bad), 6), &Config::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.asc"), "{e}");
    }

    #[test]
    fn the_flat_guess_is_the_standard_deviation() {
        let t = [Some(1.0), None, Some(3.0)];
        assert!((flat_guess_rmse(&t) - 1.0).abs() < 1e-12);
        assert!(flat_guess_rmse(&[None]).is_nan());
    }
}

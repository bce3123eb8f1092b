//! The demo's comparison, through the experiment pipeline (sonar arm: each dive flown by the
//! simulator's record mode and reconstructed): the mission's own dives, and the lawnmower and
//! overlap strategies after the same initial survey, at the same budget — all mapped under
//! one model learned from the initial dives, so their total variances compare (the daemon
//! re-learns its hyperparameters as it goes, so its own map's variance is under another).
//!
//! The baselines need only the initial survey, so they can run while the mission flies;
//! [`Comparer::mission`] then re-flies the mission's dives.

use crate::config::Config;
use crate::experiment::flight::{plan_config, step_err, Flight};
use crate::experiment::model::{describe, Model};
use crate::experiment::world::World;
use crate::experiment::{DepthSource, DiveMetrics, ExperimentError, ExperimentSettings, Site};
use crate::plan::{plan, Dive, PlanConfig, PlanRequest, Strategy};

/// One arm of the comparison: its dives in flight order and the map's figures after each.
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    /// Arm name (`mission`, `lawnmower`, `overlap`).
    pub name: String,
    /// Its dives in flight order.
    pub flown: Vec<Dive>,
    /// The map's figures after each dive.
    pub dives: Vec<DiveMetrics>,
}

impl Arm {
    /// The figures after `n` dives (the last ones if the arm flew fewer).
    pub fn at(&self, n: usize) -> Option<DiveMetrics> {
        self.dives.iter().rev().find(|d| d.n <= n).copied()
    }
}

/// The comparison of one seed, stepped: the baselines first, the mission's dives later.
#[derive(Debug)]
pub struct Comparer<'a> {
    world: World<'a>,
    truth: Vec<Option<f64>>,
    pc: PlanConfig,
    initial: Vec<Dive>,
    base: Flight,
    /// The model's hyperparameters, for the report.
    pub model: String,
}

const SOURCE: DepthSource = DepthSource::Sonar;

impl<'a> Comparer<'a> {
    /// Fly the initial survey and learn the comparison's model from its points.
    pub fn new(
        site: &'a Site,
        cfg: &Config,
        settings: &ExperimentSettings,
        seed: u64,
        initial: &[Dive],
    ) -> Result<Self, ExperimentError> {
        let mut world = World::new(site, cfg, settings, seed);
        let truth = site.truth();
        let err = |what: &str| step_err(seed, SOURCE, what.to_string());
        let pts: Vec<_> = initial
            .iter()
            .flat_map(|d| world.points(SOURCE, d).as_ref().clone())
            .collect();
        let model = Model::learn(&pts, site.grid, &cfg.map, seed, false)
            .map_err(|e| err("learning the comparison model")(e.to_string()))?;
        let empty = model
            .map(site.grid, &cfg.map, false)
            .map_err(|e| err("map")(e.to_string()))?;
        let mut base = Flight::new(empty);
        base.fly(&mut world, SOURCE, &truth, initial)?;
        tracing::info!(points = pts.len(), model = %describe(&model.plain), "comparison model learned");
        Ok(Comparer {
            pc: plan_config(cfg, settings, settings.dive_length),
            world,
            truth,
            initial: initial.to_vec(),
            base,
            model: describe(&model.plain),
        })
    }

    /// Lawnmower and overlap: `more` dives each after the initial survey.
    pub fn baselines(&mut self, more: usize) -> Result<Vec<Arm>, ExperimentError> {
        let mut out = Vec::new();
        for (name, strategy) in [
            ("lawnmower", Strategy::Lawnmower),
            ("overlap", Strategy::Overlap),
        ] {
            let mut f = self.base.clone();
            if more > 0 {
                let mut req = PlanRequest::new(more);
                req.strategy = strategy;
                req.flown = self.initial.clone();
                let p = plan(f.map.map(), &self.pc, &req).map_err(|e| {
                    step_err(self.world.seed, SOURCE, format!("planning {name}"))(e.to_string())
                })?;
                f.fly(&mut self.world, SOURCE, &self.truth, &p.dives)?;
            }
            out.push(Arm {
                name: name.to_string(),
                flown: f.flown,
                dives: f.series,
            });
        }
        Ok(out)
    }

    /// The mission's dives (all of them, in flight order; the first are the initial survey
    /// this comparer has flown) under the comparison's model.
    pub fn mission(&mut self, name: &str, flown: &[Dive]) -> Result<Arm, ExperimentError> {
        let mut f = self.base.clone();
        let k = self.initial.len().min(flown.len());
        if flown[..k] != self.initial[..k] {
            tracing::warn!("the mission's first dives are not the initial survey compared");
        }
        f.fly(&mut self.world, SOURCE, &self.truth, &flown[k..])?;
        Ok(Arm {
            name: name.to_string(),
            flown: f.flown,
            dives: f.series,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_arm_answers_at_a_dive_count() {
        let m = |n| DiveMetrics {
            n,
            total_variance: 10.0 / n as f64,
            rmse: 1.0,
        };
        let a = Arm {
            name: "a".into(),
            flown: vec![],
            dives: vec![m(1), m(2), m(3)],
        };
        assert_eq!(a.at(2).unwrap().n, 2);
        assert_eq!(a.at(9).unwrap().n, 3);
        assert_eq!(a.at(0), None);
    }
}

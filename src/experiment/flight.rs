//! What every experiment does between surfacings: fly dives into a map (points from the
//! world, one refresh per dive, the metrics after each) and plan from the map.

use crate::config::Config;
use crate::gp::DepthMap;
use crate::plan::transect::Transect;
use crate::plan::{Dive, PlanConfig};

use super::metrics::{measure, DiveMetrics};
use super::world::World;
use super::{DepthSource, ExperimentError, ExperimentSettings};

/// The `[plan]` settings with the experiment's dive length and swath.
pub fn plan_config(cfg: &Config, settings: &ExperimentSettings, dive_length: f64) -> PlanConfig {
    PlanConfig {
        dive_length,
        swath_min: settings.swath[0],
        swath_max: settings.swath[1],
        ..cfg.plan.clone()
    }
}

/// Errors of one seed and source, with what was being done.
pub fn step_err(
    seed: u64,
    source: DepthSource,
    what: impl Into<String>,
) -> impl FnOnce(String) -> ExperimentError {
    let what = what.into();
    move |msg| ExperimentError::Step {
        seed,
        source_name: source.name(),
        what,
        msg,
    }
}

/// A map being flown: the GP map, the dives so far and the metrics after each.
#[derive(Debug, Clone)]
pub struct Flight {
    /// The GP map of the dives so far.
    pub map: DepthMap,
    /// Dives flown, in order.
    pub flown: Vec<Dive>,
    /// The map's figures after each dive.
    pub series: Vec<DiveMetrics>,
}

impl Flight {
    /// A flight on `map` with nothing flown yet.
    pub fn new(map: DepthMap) -> Self {
        Flight {
            map,
            flown: Vec::new(),
            series: Vec::new(),
        }
    }

    /// Fly `dives` in order: insert each one's points, refresh, measure.
    pub fn fly(
        &mut self,
        world: &mut World<'_>,
        source: DepthSource,
        truth: &[Option<f64>],
        dives: &[Dive],
    ) -> Result<(), ExperimentError> {
        for d in dives {
            let pts = world.points(source, d);
            self.map.insert(&pts);
            self.map
                .refresh()
                .map_err(|e| e.to_string())
                .map_err(step_err(
                    world.seed,
                    source,
                    format!("map after dive {}", self.flown.len() + 1),
                ))?;
            self.flown.push(*d);
            self.series
                .push(measure(self.map.map(), truth, self.flown.len()));
        }
        Ok(())
    }
}

/// Dives as plan dives.
pub fn to_dives(t: &[Transect]) -> Vec<Dive> {
    t.iter().map(|t| t.to_dive()).collect()
}

//! The world an experiment flies in: the site, the simulator scenario and reconstruction
//! settings derived from the experiment's swath, and a memo of each dive's depth points per
//! source (a dive's points depend only on the seed and the dive, so runs share them).

use std::rc::Rc;

use crate::config::Config;
use crate::plan::Dive;
use crate::points::DepthPoint;
use crate::sim::Scenario;
use crate::sonar::ReconConfig;

use super::oracle::{self, OracleModel};
use super::sonar::{self, DiveStats};
use super::{DepthSource, ExperimentSettings, Site};

/// SportScan range settings, metres per side.
const SONAR_RANGES: [u8; 5] = [15, 30, 60, 90, 120];

/// One seed's world.
#[derive(Debug)]
pub struct World<'a> {
    /// The site flown.
    pub site: &'a Site,
    /// The seed of the simulator and the oracle.
    pub seed: u64,
    scenario: Scenario,
    recon: ReconConfig,
    oracle: OracleModel,
    memo: Vec<(DepthSource, Dive, Rc<Vec<DepthPoint>>)>,
    /// Dives recorded and reconstructed so far, and what they saw.
    pub sonar_dives: Vec<DiveStats>,
}

impl<'a> World<'a> {
    /// One seed's world on `site`: the simulator scenario and reconstruction settings from `cfg`
    /// and `settings`.
    pub fn new(site: &'a Site, cfg: &Config, settings: &ExperimentSettings, seed: u64) -> Self {
        let mut scenario = Scenario {
            seed,
            ..Scenario::default()
        };
        // The smallest range setting whose slant range reaches the swath's edge on the
        // deepest part of the bed.
        let deepest = site.truth().into_iter().flatten().fold(0.0_f64, f64::max);
        let altitude = (deepest - scenario.vehicle.dive_depth).max(0.0);
        let slant = settings.swath[1].hypot(altitude) * 1.05;
        scenario.sonar.range = SONAR_RANGES
            .into_iter()
            .find(|&r| r as f64 >= slant)
            .unwrap_or(120);
        let recon = cfg.recon.clone().within_swath(settings.swath[1]);
        World {
            site,
            seed,
            oracle: OracleModel::new(settings.swath, settings.oracle_spacing, &recon),
            scenario,
            recon,
            memo: Vec::new(),
            sonar_dives: Vec::new(),
        }
    }

    /// The sonar's range setting chosen for this site and swath, m.
    pub fn sonar_range(&self) -> u8 {
        self.scenario.sonar.range
    }

    /// The depth points `source` gives for `dive`.
    pub fn points(&mut self, source: DepthSource, dive: &Dive) -> Rc<Vec<DepthPoint>> {
        if let Some((_, _, p)) = self
            .memo
            .iter()
            .find(|(s, d, _)| *s == source && d.start == dive.start && d.end == dive.end)
        {
            return Rc::clone(p);
        }
        let pts = match source {
            DepthSource::Oracle => oracle::points(&self.site.bed, &self.oracle, dive, self.seed),
            DepthSource::Sonar => {
                let (p, st) = sonar::dive_points(&self.scenario, &self.site.bed, &self.recon, dive);
                self.sonar_dives.push(st);
                p
            }
        };
        let pts = Rc::new(pts);
        self.memo.push((source, *dive, Rc::clone(&pts)));
        pts
    }
}

//! The sonar arm: a dive flown by the simulator's offline record mode, its `.81S` and PD0
//! bytes decoded and reconstructed into depth points by [`crate::fusion::DepthStream`], the
//! same streaming fusion `bathyplan recon --dvl` runs (DVL dead reckoning started from the
//! first ping's position, DVL beams as cross-track anchors, shape-from-shading per ping).
//!
//! Each dive is recorded and reconstructed on its own (its own surfacing fix, its own beam
//! pattern warm-up), so its points depend only on the seed and the dive: a dive several runs
//! share is flown once.

use crate::fusion::logs::reconstruct;
use crate::lakebed::Lakebed;
use crate::nav::DvlRecord;
use crate::plan::{Dive, PlanFile};
use crate::points::DepthPoint;
use crate::sim::{self, Scenario};
use crate::sonar::ReconConfig;
use crate::stream::{Decoder, DropCounts};

/// What one dive's recording and reconstruction saw.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DiveStats {
    /// Sonar pings decoded.
    pub pings: usize,
    /// DVL records decoded.
    pub dvl_records: usize,
    /// Depth points reconstructed.
    pub points: usize,
    /// Drop events of the sonar decoder, every reason (see [`DropCounts`]).
    pub sonar_drops: u64,
    /// Drop events of the DVL decoder, every reason (see [`DropCounts`]).
    pub dvl_drops: u64,
    /// Simulated seconds flown.
    pub duration: f64,
    /// Whether the simulated vehicle finished the dive.
    pub completed: bool,
}

fn decode_all<D: Decoder>(mut dec: D, bytes: &[u8]) -> (Vec<D::Record>, DropCounts) {
    let out = dec.decode_all(bytes);
    (out, dec.drops().clone())
}

/// Fly `dive` in `scenario` over `bed` and reconstruct its depth points.
pub fn dive_points(
    scenario: &Scenario,
    bed: &Lakebed,
    rc: &ReconConfig,
    dive: &Dive,
) -> (Vec<DepthPoint>, DiveStats) {
    let plan = PlanFile::new(vec![*dive]);
    // Generous: the transect at cruise speed three times over, plus diving and surfacing.
    let limit = 3.0 * dive.length() / scenario.vehicle.speed + 600.0;
    let rec = sim::record(scenario.clone(), bed.clone(), &plan, Some(limit));
    let (mut pings, sd) = decode_all(crate::sonar::s81::S81Decoder::s81(), &rec.sonar);
    let (ens, dd) = decode_all(crate::nav::pd0::Pd0Decoder::pd0(), &rec.dvl);
    let mut dvl: Vec<DvlRecord> = ens.into_iter().map(|e| e.dvl).collect();
    pings.sort_by_key(|p| p.t_us);
    dvl.sort_by_key(|r| r.t_us);
    let (n_pings, n_dvl) = (pings.len(), dvl.len());
    // What `bathyplan recon --dvl` runs: dead reckoning from the first ping's position, DVL
    // beams as cross-track anchors.
    let frame = crate::geo::LocalFrame::new(scenario.origin());
    let points = reconstruct(rc.clone(), frame, pings, Some(dvl)).points;
    let stats = DiveStats {
        pings: n_pings,
        dvl_records: n_dvl,
        points: points.len(),
        sonar_drops: sd.total_events(),
        dvl_drops: dd.total_events(),
        duration: rec.duration,
        completed: rec.completed,
    };
    tracing::debug!(?stats, "dive reconstructed");
    (points, stats)
}

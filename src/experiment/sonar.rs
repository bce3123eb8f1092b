//! The sonar arm: a dive flown by the simulator's offline record mode, its `.81S` and PD0
//! bytes decoded and reconstructed into depth points the way `bathyplan recon --dvl` does
//! (DVL dead reckoning started from the first ping's position, DVL beams as cross-track
//! anchors, shape-from-shading per ping).
//!
//! Each dive is recorded and reconstructed on its own (its own surfacing fix, its own beam
//! pattern warm-up), so its points depend only on the seed and the dive: a dive several runs
//! share is flown once.

use crate::lakebed::Lakebed;
use crate::nav::{DvlRecord, GpsFix, Pose, Track};
use crate::plan::{Dive, PlanFile};
use crate::points::DepthPoint;
use crate::sim::{self, Scenario};
use crate::sonar::recon::{dvl_anchors, Reconstructor};
use crate::sonar::{Ping, ReconConfig};
use crate::stream::{Decoder, DropCounts};

/// What one dive's recording and reconstruction saw.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DiveStats {
    pub pings: usize,
    pub dvl_records: usize,
    pub points: usize,
    pub sonar_drops: u64,
    pub dvl_drops: u64,
    /// Simulated seconds flown.
    pub duration: f64,
    pub completed: bool,
}

fn decode_all<D: Decoder>(mut dec: D, bytes: &[u8]) -> (Vec<D::Record>, DropCounts) {
    dec.push(bytes);
    let mut out = Vec::new();
    while let Some(r) = dec.next_record() {
        out.push(r);
    }
    dec.finish();
    while let Some(r) = dec.next_record() {
        out.push(r);
    }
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
    let points = fuse(scenario, rc, &pings, &dvl);
    let stats = DiveStats {
        pings: pings.len(),
        dvl_records: dvl.len(),
        points: points.len(),
        sonar_drops: sd.total_events(),
        dvl_drops: dd.total_events(),
        duration: rec.duration,
        completed: rec.completed,
    };
    tracing::debug!(?stats, "dive reconstructed");
    (points, stats)
}

/// Sonar + DVL fusion, as `bathyplan recon` does it (until the library has a streaming type
/// for it): a GPS fix at the first ping with a position, DVL velocities up to a second past
/// each ping, the ping's pose interpolated on the track, DVL beam anchors within 0.5 s.
fn fuse(
    scenario: &Scenario,
    rc: &ReconConfig,
    pings: &[Ping],
    dvl: &[DvlRecord],
) -> Vec<DepthPoint> {
    let frame = crate::geo::LocalFrame::new(scenario.origin());
    let mut recon = Reconstructor::new(rc.clone(), frame);
    let mut track = Track::new(rc.nav.clone(), frame);
    let mut out = Vec::new();
    let mut j = 0;
    let mut started = false;
    for ping in pings {
        if !started {
            if let (Some(lat), Some(lon)) = (ping.nav.lat, ping.nav.lon) {
                if lat.is_finite() && lon.is_finite() && !(lat == 0.0 && lon == 0.0) {
                    track.push_fix(&GpsFix {
                        t_us: ping.t_us,
                        lat,
                        lon,
                        h_acc: Some(rc.sonar_nav_std),
                    });
                    started = true;
                }
            }
        }
        let horizon = ping.t_us + 1_000_000;
        while j < dvl.len() && dvl[j].t_us <= horizon {
            if started {
                track.push_dvl(&dvl[j]);
            }
            j += 1;
        }
        let Some(mut pose) = started.then(|| track.pose_at(ping.t_us)).flatten() else {
            continue;
        };
        fill_from_ping(&mut pose, ping);
        let anchors = nearest(dvl, ping.t_us, 500_000)
            .map(|r| dvl_anchors(rc, r, &pose))
            .unwrap_or_default();
        recon.push_ping_into(ping, &pose, &anchors, &mut out);
    }
    recon.finish(&mut out);
    out
}

fn fill_from_ping(pose: &mut Pose, ping: &Ping) {
    if let Some(d) = ping.nav.depth {
        pose.depth = d;
    }
    if pose.altitude.is_none() {
        pose.altitude = ping.nav.altitude.filter(|a| *a > 0.0);
    }
}

/// The DVL record nearest `t_us`, within `within_us`.
fn nearest(recs: &[DvlRecord], t_us: u64, within_us: u64) -> Option<&DvlRecord> {
    let i = recs.partition_point(|r| r.t_us < t_us);
    [i.checked_sub(1), Some(i)]
        .into_iter()
        .flatten()
        .filter_map(|k| recs.get(k))
        .filter(|r| r.t_us.abs_diff(t_us) <= within_us)
        .min_by_key(|r| r.t_us.abs_diff(t_us))
}

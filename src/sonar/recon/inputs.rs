//! Inputs of the reconstructor from other sources: poses from a sonar record's own
//! navigation, cross-track anchors from DVL beam ranges, and a check of sample order.

use super::{Anchor, Side};
use crate::geo::{LatLon, LocalFrame};
use crate::nav::{DvlRecord, Pose};
use crate::sonar::{Ping, ReconConfig};

/// A pose from a sonar record's own navigation (see [`super::Reconstructor::pose_from_ping`]).
pub fn pose_from_ping_nav(frame: &LocalFrame, ping: &Ping, pos_std: f64) -> Option<Pose> {
    let n = &ping.nav;
    let (lat, lon) = (n.lat?, n.lon?);
    if !(lat.is_finite() && lon.is_finite()) || (lat == 0.0 && lon == 0.0) {
        return None;
    }
    let (x, y) = frame.to_local(LatLon::new(lat, lon));
    Some(Pose {
        t_us: ping.t_us,
        x,
        y,
        depth: n.depth.filter(|d| d.is_finite())?,
        altitude: n.altitude.filter(|a| a.is_finite() && *a > 0.0),
        heading: crate::geo::wrap_heading(n.heading.filter(|h| h.is_finite())?),
        pitch: n.pitch.filter(|v| v.is_finite()).unwrap_or(0.0),
        roll: n.roll.filter(|v| v.is_finite()).unwrap_or(0.0),
        pos_std,
    })
}

/// Cross-track anchors from a DVL report's beam ranges (beams within 30° of athwartships).
/// The beam ranges are vertical; each footprint lies `range·tan(angle)` to its side, the
/// angle corrected for roll.
pub fn dvl_anchors(cfg: &ReconConfig, rec: &DvlRecord, pose: &Pose) -> Vec<Anchor> {
    let mut out = Vec::new();
    // The record's own geometry (a PD0 fixed leader) before the config's.
    let (beam_angle, azimuths) = rec
        .beams
        .map_or((cfg.dvl_beam_angle_deg, cfg.dvl_beam_azimuth_deg), |b| {
            (b.angle_deg, b.azimuth_deg)
        });
    for (range, az) in rec.beam_range.iter().zip(azimuths) {
        let Some(range) = range.filter(|r| r.is_finite() && *r > 0.0) else {
            continue;
        };
        let sa = az.to_radians().sin();
        if sa.abs() < 0.5 {
            continue;
        }
        let side = if sa > 0.0 {
            Side::Starboard
        } else {
            Side::Port
        };
        let angle = (beam_angle - side.sign() * pose.roll * sa.abs()).to_radians();
        out.push(Anchor {
            side,
            ground_range: range * angle.tan() * sa.abs(),
            depth: pose.depth + range,
            std: cfg.dvl_range_std,
        });
    }
    out
}

/// Whether the port channel holds its samples far-to-near (some XTF writers do): over the
/// first pings, the dark water column sits at the end of port but the start of starboard.
pub fn port_stored_far_first(pings: &[Ping]) -> bool {
    // Medians: the transmit pulse saturates a few samples at the nadir end.
    let median = |s: &[f32]| {
        let mut v: Vec<f32> = s.iter().copied().filter(|v| v.is_finite()).collect();
        v.sort_by(f32::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(0.0)
    };
    let (mut rev, mut n) = (0, 0);
    for p in pings
        .iter()
        .filter(|p| p.port.len() >= 64 && p.starboard.len() >= 64)
        .take(50)
    {
        let (kp, ks) = (p.port.len() / 16, p.starboard.len() / 16);
        let (ps, pe) = (median(&p.port[..kp]), median(&p.port[p.port.len() - kp..]));
        let (ss, se) = (
            median(&p.starboard[..ks]),
            median(&p.starboard[p.starboard.len() - ks..]),
        );
        n += 1;
        if pe < 0.2 * ps && ss < 0.2 * se {
            rev += 1;
        }
    }
    n > 0 && rev * 2 > n
}

//! Whole logs → depth points, the offline job `bathyplan recon` and the experiments' sonar
//! arm run: checks on what the logs hold, then one [`DepthStream`] over their records in
//! time order. Pure; the caller reads the files and says what happened.

use crate::geo::{LatLon, LocalFrame};
use crate::nav::track::TrackStats;
use crate::nav::DvlRecord;
use crate::points::DepthPoint;
use crate::sonar::recon::{port_stored_far_first, ReconStats};
use crate::sonar::{Ping, ReconConfig};

use super::{merge_by_time, DepthStream, NavSource, StreamStats};

/// Why a pair of logs cannot be reconstructed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LogsError {
    /// No ping carries a position (no origin for the local frame).
    #[error("no ping carries a position; pass --origin LAT,LON")]
    NoPosition,
    /// The DVL log decoded to no record.
    #[error("no DVL records")]
    NoDvl,
    /// The DVL log's time span does not overlap the sonar log's.
    #[error(
        "the DVL log ({:.1} .. {:.1} s since the epoch) does not overlap the sonar log ({:.1} .. {:.1} s): nothing to dead-reckon the pings with",
        dvl_s[0], dvl_s[1], sonar_s[0], sonar_s[1]
    )]
    NoOverlap {
        /// First and last DVL record time, s since the Unix epoch.
        dvl_s: [f64; 2],
        /// First and last ping time, s since the Unix epoch.
        sonar_s: [f64; 2],
    },
}

/// Put decoded pings in the order the reconstruction needs: port samples nearest-first (some
/// files store them far-to-near) and pings by time. Returns whether port was reversed.
pub fn order_pings(pings: &mut [Ping]) -> bool {
    let reversed = port_stored_far_first(pings);
    if reversed {
        for p in pings.iter_mut() {
            p.port.reverse();
        }
    }
    pings.sort_by_key(|p| p.t_us);
    reversed
}

/// The first ping's position (0, 0 is a missing fix, not the Gulf of Guinea).
pub fn first_position(pings: &[Ping]) -> Result<LatLon, LogsError> {
    pings
        .iter()
        .find_map(|p| match (p.nav.lat, p.nav.lon) {
            (Some(la), Some(lo)) if !(la == 0.0 && lo == 0.0) => Some(LatLon::new(la, lo)),
            _ => None,
        })
        .ok_or(LogsError::NoPosition)
}

/// The DVL records sorted by time; an error if there are none or they miss the pings' span.
pub fn order_dvl(pings: &[Ping], dvl: &mut [DvlRecord]) -> Result<(), LogsError> {
    dvl.sort_by_key(|r| r.t_us);
    let (Some(a), Some(b)) = (dvl.first(), dvl.last()) else {
        return Err(LogsError::NoDvl);
    };
    let (p0, p1) = match (pings.first(), pings.last()) {
        (Some(f), Some(l)) => (f.t_us, l.t_us),
        _ => return Ok(()),
    };
    if a.t_us <= p1 && b.t_us >= p0 {
        Ok(())
    } else {
        Err(LogsError::NoOverlap {
            dvl_s: [a.t_us as f64 * 1e-6, b.t_us as f64 * 1e-6],
            sonar_s: [p0 as f64 * 1e-6, p1 as f64 * 1e-6],
        })
    }
}

/// What a reconstruction of whole logs gave.
#[derive(Debug, Clone)]
pub struct Reconstruction {
    /// The depth points, in the local frame.
    pub points: Vec<DepthPoint>,
    /// The stream's counts.
    pub stream: StreamStats,
    /// The reconstruction's counts.
    pub recon: ReconStats,
    /// The DVL dead reckoning's counts, when there was a DVL log.
    pub track: Option<TrackStats>,
}

/// Fuse time-ordered pings (and DVL records, for dead reckoning and anchors; without them the
/// sonar records' own navigation is used) into depth points.
pub fn reconstruct(
    cfg: ReconConfig,
    frame: LocalFrame,
    pings: Vec<Ping>,
    dvl: Option<Vec<DvlRecord>>,
) -> Reconstruction {
    let mut points = Vec::new();
    let (stream, track) = match dvl {
        Some(recs) => {
            let mut s = DepthStream::new(cfg, frame, NavSource::Dvl);
            for input in merge_by_time(pings, recs) {
                s.push(input, &mut points);
            }
            s.finish(&mut points);
            let t = s.track().stats();
            (s, Some(t))
        }
        None => {
            let mut s = DepthStream::new(cfg, frame, NavSource::SonarRecords);
            for ping in pings {
                s.push_ping(ping, &mut points);
            }
            s.finish(&mut points);
            (s, None)
        }
    };
    Reconstruction {
        points,
        stream: stream.stats(),
        recon: stream.recon_stats(),
        track,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sonar::PingNav;

    fn ping(t_us: u64, lat: Option<f64>) -> Ping {
        Ping {
            t_us,
            port: Vec::new(),
            starboard: Vec::new(),
            range_start: 0.0,
            range_end: 30.0,
            frequency_hz: None,
            sound_speed: None,
            nav: PingNav {
                lat,
                lon: lat,
                ..PingNav::default()
            },
        }
    }

    fn dvl(t_us: u64) -> DvlRecord {
        DvlRecord {
            t_us,
            ..DvlRecord::default()
        }
    }

    #[test]
    fn logs_are_ordered_and_checked_before_they_are_fused() {
        let mut pings = vec![ping(3, Some(0.0)), ping(1, None), ping(2, Some(45.0))];
        order_pings(&mut pings);
        assert_eq!(pings.iter().map(|p| p.t_us).collect::<Vec<_>>(), [1, 2, 3]);
        // The (0, 0) of a missing fix is skipped.
        assert_eq!(first_position(&pings).unwrap(), LatLon::new(45.0, 45.0));
        assert_eq!(
            first_position(&pings[..1]).unwrap_err(),
            LogsError::NoPosition
        );
        let mut recs = vec![dvl(2_000_000), dvl(1)];
        assert_eq!(order_dvl(&pings, &mut recs), Ok(()));
        assert_eq!(recs[0].t_us, 1);
        let mut late = vec![dvl(5_000_000)];
        let e = order_dvl(&pings, &mut late).unwrap_err();
        assert!(e.to_string().contains("does not overlap"), "{e}");
        assert_eq!(order_dvl(&pings, &mut []), Err(LogsError::NoDvl));
    }
}

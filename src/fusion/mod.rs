//! Sonar + DVL + GPS → georeferenced depth points, as a stream: [`DepthStream`] takes pings,
//! DVL records and GPS fixes as they arrive (in time order) and hands out depth points once
//! the navigation around each ping is known. `bathyplan recon`, the onboard daemon and log
//! replay all run this one type, so offline and live reconstruction cannot drift apart;
//! [`logs`] runs it over whole logs (`bathyplan recon`, the experiments' sonar arm).
//!
//! Pure: no clock, no I/O. Time is the records' own.

pub mod logs;

use std::collections::VecDeque;

use crate::geo::LocalFrame;
use crate::nav::{DvlRecord, GpsFix, Pose, Track};
use crate::points::DepthPoint;
use crate::sonar::recon::{dvl_anchors, ReconStats, Reconstructor};
use crate::sonar::{Ping, ReconConfig};

/// How far past a ping the DVL must have reported before the ping's pose is interpolated.
const HORIZON_US: u64 = 1_000_000;
/// DVL beams anchor a ping when the record is this close in time.
const ANCHOR_WITHIN_US: u64 = 500_000;
/// A compass-less DVL takes heading and attitude from a ping this close in time.
const ATTITUDE_WITHIN_US: u64 = 1_000_000;
/// Pings wait at most this long (ping time) for the DVL before they are reconstructed on
/// whatever navigation there is — so a dead DVL port cannot hold pings forever.
const MAX_WAIT_US: u64 = 5_000_000;

/// Where poses come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NavSource {
    /// The navigation inside the sonar records (XTF carries position, depth, attitude).
    SonarRecords,
    /// DVL dead reckoning, reset by GPS fixes; started at the first fix or the first ping
    /// that carries a position.
    Dvl,
}

/// What the stream could not use, beside the reconstructor's own counts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StreamStats {
    /// Pings taken in.
    pub pings_in: u64,
    /// DVL records taken in (also those ignored when poses come from the sonar records).
    pub dvl_in: u64,
    /// GPS fixes taken in.
    pub fixes_in: u64,
    /// Pings with no pose (no navigation yet, or the track had no record near them).
    pub no_navigation: u64,
    /// Pings older than one already reconstructed (the stream is in time order).
    pub out_of_order: u64,
    /// DVL records that received heading/attitude from a sonar record.
    pub attitude_from_sonar: u64,
    /// Depth points emitted.
    pub points: u64,
}

/// The streaming sonar/DVL/GPS fusion.
#[derive(Debug)]
pub struct DepthStream {
    nav: NavSource,
    recon: Reconstructor,
    track: Track,
    started: bool,
    cfg_nav_std: f64,
    /// Pings waiting for the DVL to pass them.
    waiting: VecDeque<Ping>,
    /// Recent DVL records, for anchors.
    dvl: VecDeque<DvlRecord>,
    /// Recent sonar attitude `(t, heading, pitch, roll)`, for a compass-less DVL.
    attitude: VecDeque<(u64, f64, Option<f64>, Option<f64>)>,
    last_done_us: u64,
    stats: StreamStats,
}

impl DepthStream {
    /// A stream reconstructing with `cfg` in `frame`, its poses from `nav`.
    pub fn new(cfg: ReconConfig, frame: LocalFrame, nav: NavSource) -> Self {
        DepthStream {
            nav,
            track: Track::new(cfg.nav.clone(), frame),
            cfg_nav_std: cfg.sonar_nav_std,
            recon: Reconstructor::new(cfg, frame),
            started: false,
            waiting: VecDeque::new(),
            dvl: VecDeque::new(),
            attitude: VecDeque::new(),
            last_done_us: 0,
            stats: StreamStats::default(),
        }
    }

    /// The counts so far.
    pub fn stats(&self) -> StreamStats {
        self.stats
    }

    pub(crate) fn recon_stats(&self) -> ReconStats {
        self.recon.stats()
    }

    /// The dead-reckoned track the stream keeps.
    pub fn track(&self) -> &Track {
        &self.track
    }

    /// Take a ping; points that became ready are appended to `out`.
    pub fn push_ping(&mut self, ping: Ping, out: &mut Vec<DepthPoint>) {
        self.stats.pings_in += 1;
        if let Some(h) = ping.nav.heading.filter(|h| h.is_finite()) {
            self.attitude
                .push_back((ping.t_us, h, ping.nav.pitch, ping.nav.roll));
            while self
                .attitude
                .front()
                .is_some_and(|a| a.0 + 2 * ATTITUDE_WITHIN_US < ping.t_us)
            {
                self.attitude.pop_front();
            }
        }
        match self.nav {
            NavSource::SonarRecords => {
                let n = out.len();
                match self.recon.pose_from_ping(&ping) {
                    Some(pose) => self.recon.push_ping_into(&ping, &pose, &[], out),
                    None => self.stats.no_navigation += 1,
                }
                self.stats.points += (out.len() - n) as u64;
            }
            NavSource::Dvl => {
                if !self.started {
                    // Only the position is needed to start: .81S records carry no depth
                    // (the DVL reports it).
                    if let (Some(lat), Some(lon)) = (ping.nav.lat, ping.nav.lon) {
                        if lat.is_finite() && lon.is_finite() && !(lat == 0.0 && lon == 0.0) {
                            self.push_fix(&GpsFix {
                                t_us: ping.t_us,
                                lat,
                                lon,
                                h_acc: Some(self.cfg_nav_std),
                            });
                        }
                    }
                }
                let newest = ping.t_us;
                self.waiting.push_back(ping);
                // A DVL that stopped reporting must not hold the pings forever.
                while self
                    .waiting
                    .front()
                    .is_some_and(|p| p.t_us + MAX_WAIT_US < newest)
                {
                    let p = self.waiting.pop_front().expect("front exists");
                    self.reconstruct(p, out);
                }
            }
        }
    }

    /// Take a DVL record; pings it has passed are reconstructed into `out`.
    pub fn push_dvl(&mut self, mut rec: DvlRecord, out: &mut Vec<DepthPoint>) {
        self.stats.dvl_in += 1;
        if self.nav == NavSource::SonarRecords {
            return;
        }
        // Pings whose look-ahead this record goes beyond: their pose is known now.
        while self
            .waiting
            .front()
            .is_some_and(|p| p.t_us + HORIZON_US < rec.t_us)
        {
            let p = self.waiting.pop_front().expect("front exists");
            self.reconstruct(p, out);
        }
        if rec.heading.is_none() {
            let near = self
                .attitude
                .iter()
                .filter(|a| a.0.abs_diff(rec.t_us) <= ATTITUDE_WITHIN_US)
                .min_by_key(|a| a.0.abs_diff(rec.t_us));
            if let Some(&(_, h, pitch, roll)) = near {
                rec.heading = Some(h);
                rec.pitch = rec.pitch.or(pitch);
                rec.roll = rec.roll.or(roll);
                self.stats.attitude_from_sonar += 1;
            }
        }
        if self.started {
            self.track.push_dvl(&rec);
        }
        self.dvl.push_back(rec);
        let oldest_needed = self
            .waiting
            .front()
            .map_or(rec.t_us, |p| p.t_us)
            .saturating_sub(ANCHOR_WITHIN_US);
        while self.dvl.len() > 1 && self.dvl[1].t_us <= oldest_needed {
            self.dvl.pop_front();
        }
    }

    /// Take a GPS fix (at the surface): starts dead reckoning or resets its position.
    pub fn push_fix(&mut self, fix: &GpsFix) {
        self.stats.fixes_in += 1;
        if self.track.push_fix(fix).is_some() {
            self.started = true;
        }
    }

    /// End of the stream: reconstruct every waiting ping and release what warm-up held back.
    pub fn finish(&mut self, out: &mut Vec<DepthPoint>) {
        while let Some(p) = self.waiting.pop_front() {
            self.reconstruct(p, out);
        }
        let n = out.len();
        self.recon.finish(out);
        self.stats.points += (out.len() - n) as u64;
    }

    fn reconstruct(&mut self, ping: Ping, out: &mut Vec<DepthPoint>) {
        if ping.t_us < self.last_done_us {
            self.stats.out_of_order += 1;
            return;
        }
        self.last_done_us = ping.t_us;
        let Some(mut pose) = self
            .started
            .then(|| self.track.pose_at(ping.t_us))
            .flatten()
        else {
            self.stats.no_navigation += 1;
            return;
        };
        fill_from_ping(&mut pose, &ping);
        let near = self
            .dvl
            .iter()
            .filter(|r| r.t_us.abs_diff(ping.t_us) <= ANCHOR_WITHIN_US)
            .min_by_key(|r| r.t_us.abs_diff(ping.t_us));
        let anchors = near
            .map(|r| dvl_anchors(self.recon.config(), r, &pose))
            .unwrap_or_default();
        let n = out.len();
        self.recon.push_ping_into(&ping, &pose, &anchors, out);
        self.stats.points += (out.len() - n) as u64;
    }
}

/// DVL-mode poses lack what only the sonar record or its vehicle knows: take depth and (if
/// the DVL gave none) altitude from the ping's own navigation.
fn fill_from_ping(pose: &mut Pose, ping: &Ping) {
    if let Some(d) = ping.nav.depth {
        pose.depth = d;
    }
    if pose.altitude.is_none() {
        pose.altitude = ping.nav.altitude.filter(|a| *a > 0.0);
    }
}

/// One time-ordered input of a [`DepthStream`].
#[derive(Debug, Clone)]
pub enum SensorRecord {
    /// A sidescan ping.
    Ping(Ping),
    /// A DVL record.
    Dvl(DvlRecord),
    /// A GPS fix.
    Fix(GpsFix),
}

impl SensorRecord {
    /// The input's time, µs since the Unix epoch.
    pub fn t_us(&self) -> u64 {
        match self {
            SensorRecord::Ping(p) => p.t_us,
            SensorRecord::Dvl(d) => d.t_us,
            SensorRecord::Fix(f) => f.t_us,
        }
    }
}

impl DepthStream {
    /// Push one input of any kind.
    pub fn push(&mut self, input: SensorRecord, out: &mut Vec<DepthPoint>) {
        match input {
            SensorRecord::Ping(p) => self.push_ping(p, out),
            SensorRecord::Dvl(d) => self.push_dvl(d, out),
            SensorRecord::Fix(f) => self.push_fix(&f),
        }
    }
}

/// Merge time-sorted pings and DVL records into one time-ordered input sequence (a ping
/// before a DVL record of the same time), for logs read whole.
pub fn merge_by_time(pings: Vec<Ping>, dvl: Vec<DvlRecord>) -> Vec<SensorRecord> {
    let mut out = Vec::with_capacity(pings.len() + dvl.len());
    let mut d = dvl.into_iter().peekable();
    for p in pings {
        while d.peek().is_some_and(|r| r.t_us < p.t_us) {
            out.push(SensorRecord::Dvl(d.next().expect("peeked")));
        }
        out.push(SensorRecord::Ping(p));
    }
    out.extend(d.map(SensorRecord::Dvl));
    out
}

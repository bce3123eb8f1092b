//! Dead reckoning from DVL bottom-track velocity with GPS resets, and pose interpolation.
//!
//! [`Track`] is pure: records go in with their own timestamps, poses come out. It keeps a
//! bounded history of poses (a ring of `history_len`) so a daemon can feed it for hours, and
//! answers [`Track::pose_at`] for any time inside that history (sonar pings and DVL reports
//! arrive at different rates).

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use super::{DvlRecord, GpsFix, Velocity};
use crate::geo::{wrap_heading, LatLon, LocalFrame};

/// Settings of dead reckoning (`[recon.nav]` in the config file).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackConfig {
    /// Horizontal position error per metre travelled since the last fix (1σ, m/m). A
    /// bottom-locked DVL with a good compass drifts about 0.3–1 % of distance.
    pub drift_fraction: f64,
    /// 1σ of a GPS fix that does not state its accuracy, m.
    pub gps_std: f64,
    /// Longest time (s) to coast on the last valid velocity (and to extrapolate a pose past
    /// the newest record); beyond it a position is not made up.
    pub max_gap_s: f64,
    /// Poses kept for interpolation (a ring: the oldest are forgotten).
    pub history_len: usize,
}

impl Default for TrackConfig {
    fn default() -> Self {
        TrackConfig {
            drift_fraction: 0.01,
            gps_std: 3.0,
            max_gap_s: 5.0,
            history_len: 4096,
        }
    }
}

impl TrackConfig {
    /// Check the ranges; the error names the key.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.drift_fraction >= 0.0 && self.drift_fraction.is_finite()) {
            return Err("recon.nav.drift_fraction must be a finite number >= 0".into());
        }
        if !(self.gps_std > 0.0 && self.gps_std.is_finite()) {
            return Err("recon.nav.gps_std must be a finite number > 0".into());
        }
        if !(self.max_gap_s > 0.0 && self.max_gap_s.is_finite()) {
            return Err("recon.nav.max_gap_s must be a finite number > 0".into());
        }
        if self.history_len < 2 {
            return Err("recon.nav.history_len must be at least 2".into());
        }
        Ok(())
    }
}

/// Where the vehicle was at one instant, in the local ENU frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Microseconds since the Unix epoch.
    pub t_us: u64,
    /// East, metres.
    pub x: f64,
    /// North, metres.
    pub y: f64,
    /// Vehicle depth below the surface, m (0 until a record reports one).
    pub depth: f64,
    /// Altitude above the bed, m, when a sensor reported it.
    pub altitude: Option<f64>,
    /// Degrees clockwise from north, `[0, 360)`.
    pub heading: f64,
    /// Degrees, positive bow up.
    pub pitch: f64,
    /// Degrees, positive starboard down.
    pub roll: f64,
    /// Horizontal position uncertainty (1σ), m; infinite before the first fix.
    pub pos_std: f64,
}

impl Pose {
    /// Linear interpolation at fraction `f` from `a` to `b`; heading along the shorter arc.
    pub fn lerp(a: &Pose, b: &Pose, f: f64, t_us: u64) -> Pose {
        let l = |p: f64, q: f64| p + (q - p) * f;
        let dh = (b.heading - a.heading + 540.0).rem_euclid(360.0) - 180.0;
        Pose {
            t_us,
            x: l(a.x, b.x),
            y: l(a.y, b.y),
            depth: l(a.depth, b.depth),
            altitude: match (a.altitude, b.altitude) {
                (Some(p), Some(q)) => Some(l(p, q)),
                (p, q) => p.or(q),
            },
            heading: wrap_heading(a.heading + dh * f),
            pitch: l(a.pitch, b.pitch),
            roll: l(a.roll, b.roll),
            pos_std: l(a.pos_std, b.pos_std),
        }
    }
}

/// Counts of what the track could not use, by reason.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TrackStats {
    /// DVL records whose velocity the track took (valid, and rotated into the local frame).
    pub dvl_used: u64,
    /// GPS fixes taken (position resets).
    pub fixes: u64,
    /// Records older than the newest one already taken.
    pub out_of_order: u64,
    /// DVL records without a valid velocity (the track coasted or held still).
    pub no_velocity: u64,
    /// Body- or beam-frame velocities that could not be rotated (no heading yet, or beam
    /// coordinates, which need the instrument's beam geometry).
    pub unusable_frame: u64,
    /// Intervals longer than `max_gap_s` with no velocity to integrate.
    pub gaps: u64,
}

/// Dead-reckoned track with GPS resets and a bounded pose history.
#[derive(Debug, Clone)]
pub struct Track {
    cfg: TrackConfig,
    frame: LocalFrame,
    cur: Option<Pose>,
    /// Last valid earth-frame velocity (east, north) and when it was measured.
    vel: Option<([f64; 2], u64)>,
    fix_std: f64,
    dist_since_fix: f64,
    /// Extra variance (m²) for stretches crossed without any velocity.
    gap_var: f64,
    has_heading: bool,
    history: VecDeque<Pose>,
    stats: TrackStats,
}

impl Track {
    /// An empty track in `frame`.
    pub fn new(cfg: TrackConfig, frame: LocalFrame) -> Self {
        let cap = cfg.history_len;
        Track {
            cfg,
            frame,
            cur: None,
            vel: None,
            fix_std: f64::INFINITY,
            dist_since_fix: 0.0,
            gap_var: 0.0,
            has_heading: false,
            history: VecDeque::with_capacity(cap),
            stats: TrackStats::default(),
        }
    }

    /// The counts so far.
    pub fn stats(&self) -> TrackStats {
        self.stats
    }

    /// The local frame positions are in.
    pub fn frame(&self) -> &LocalFrame {
        &self.frame
    }

    /// The newest pose, if any record has been taken.
    pub fn current(&self) -> Option<Pose> {
        self.cur
    }

    /// Distance travelled (m) since the last GPS fix.
    pub fn distance_since_fix(&self) -> f64 {
        self.dist_since_fix
    }

    fn pos_std(&self) -> f64 {
        (self.fix_std.powi(2)
            + (self.cfg.drift_fraction * self.dist_since_fix).powi(2)
            + self.gap_var)
            .sqrt()
    }

    fn is_stale(&mut self, t_us: u64) -> bool {
        if self.cur.is_some_and(|c| t_us < c.t_us) {
            self.stats.out_of_order += 1;
            return true;
        }
        false
    }

    /// Reset the position to a GPS fix (uncertainty back to the fix's own).
    pub fn push_fix(&mut self, fix: &GpsFix) -> Option<Pose> {
        if self.is_stale(fix.t_us) || !fix.lat.is_finite() || !fix.lon.is_finite() {
            return None;
        }
        let (x, y) = self.frame.to_local(LatLon::new(fix.lat, fix.lon));
        self.stats.fixes += 1;
        self.fix_std = fix
            .h_acc
            .filter(|a| a.is_finite() && *a > 0.0)
            .unwrap_or(self.cfg.gps_std);
        self.dist_since_fix = 0.0;
        self.gap_var = 0.0;
        let mut p = self.cur.unwrap_or(Pose {
            t_us: fix.t_us,
            x,
            y,
            depth: 0.0,
            altitude: None,
            heading: 0.0,
            pitch: 0.0,
            roll: 0.0,
            pos_std: 0.0,
        });
        p.t_us = fix.t_us;
        p.x = x;
        p.y = y;
        p.pos_std = self.pos_std();
        Some(self.record(p))
    }

    /// Take one DVL report: update attitude, depth and altitude, and integrate the velocity
    /// (trapezoid between this and the previous valid velocity) since the last record.
    pub fn push_dvl(&mut self, r: &DvlRecord) -> Option<Pose> {
        if self.is_stale(r.t_us) {
            return None;
        }
        let mut p = self.cur.unwrap_or(Pose {
            t_us: r.t_us,
            x: 0.0,
            y: 0.0,
            depth: 0.0,
            altitude: None,
            heading: 0.0,
            pitch: 0.0,
            roll: 0.0,
            pos_std: f64::INFINITY,
        });
        if let Some(h) = r.heading.filter(|h| h.is_finite()) {
            p.heading = wrap_heading(h);
            self.has_heading = true;
        }
        let have_heading = self.has_heading;
        if let Some(v) = r.pitch.filter(|v| v.is_finite()) {
            p.pitch = v;
        }
        if let Some(v) = r.roll.filter(|v| v.is_finite()) {
            p.roll = v;
        }
        if let Some(v) = r.depth.filter(|v| v.is_finite()) {
            p.depth = v;
        }
        p.altitude = r.altitude.filter(|v| v.is_finite() && *v > 0.0);
        let new_vel = match r.velocity {
            None => {
                self.stats.no_velocity += 1;
                None
            }
            Some(Velocity::Earth(v)) if v.iter().all(|c| c.is_finite()) => Some([v[0], v[1]]),
            Some(Velocity::Body(v)) if v.iter().all(|c| c.is_finite()) && have_heading => {
                let e = body_to_enu(v, p.heading, p.pitch, p.roll);
                Some([e[0], e[1]])
            }
            Some(_) => {
                self.stats.unusable_frame += 1;
                None
            }
        };
        let dt = self
            .cur
            .map(|c| (r.t_us - c.t_us) as f64 * 1e-6)
            .unwrap_or(0.0);
        let old_vel = self
            .vel
            .filter(|(_, t)| (r.t_us - t) as f64 * 1e-6 <= self.cfg.max_gap_s)
            .map(|(v, _)| v);
        let step = match (old_vel, new_vel) {
            (Some(a), Some(b)) => Some([(a[0] + b[0]) * 0.5, (a[1] + b[1]) * 0.5]),
            (Some(a), None) => Some(a),
            (None, Some(b)) if dt <= self.cfg.max_gap_s => Some(b),
            _ => None,
        };
        if dt > 0.0 {
            match step {
                Some(v) => {
                    let (dx, dy) = (v[0] * dt, v[1] * dt);
                    p.x += dx;
                    p.y += dy;
                    self.dist_since_fix += dx.hypot(dy);
                }
                None => {
                    // Nothing to integrate over this stretch: the position stays, and its
                    // uncertainty takes the distance the vehicle could have covered at the
                    // newest known speed.
                    self.stats.gaps += 1;
                    let speed = new_vel.map(|b| b[0].hypot(b[1])).unwrap_or(0.0);
                    self.gap_var += (speed * dt).powi(2);
                }
            }
        }
        if let Some(b) = new_vel {
            self.vel = Some((b, r.t_us));
            self.stats.dvl_used += 1;
        }
        p.t_us = r.t_us;
        p.pos_std = self.pos_std();
        Some(self.record(p))
    }

    fn record(&mut self, p: Pose) -> Pose {
        if self.history.len() == self.cfg.history_len {
            self.history.pop_front();
        }
        // Same timestamp twice (a fix and a DVL report together): the newer state wins.
        if self.history.back().is_some_and(|b| b.t_us == p.t_us) {
            self.history.pop_back();
        }
        self.history.push_back(p);
        self.cur = Some(p);
        p
    }

    /// The pose at `t_us`: interpolated between recorded poses, or extrapolated on the last
    /// velocity up to `max_gap_s` past the newest. `None` outside that span or before the
    /// oldest pose kept.
    pub fn pose_at(&self, t_us: u64) -> Option<Pose> {
        let first = self.history.front()?;
        let last = self.history.back()?;
        if t_us < first.t_us {
            return None;
        }
        if t_us >= last.t_us {
            let dt = (t_us - last.t_us) as f64 * 1e-6;
            if dt > self.cfg.max_gap_s {
                return None;
            }
            let mut p = *last;
            p.t_us = t_us;
            if let Some((v, _)) = self.vel {
                p.x += v[0] * dt;
                p.y += v[1] * dt;
                let d = self.dist_since_fix + v[0].hypot(v[1]) * dt;
                p.pos_std =
                    (self.fix_std.powi(2) + (self.cfg.drift_fraction * d).powi(2) + self.gap_var)
                        .sqrt();
            }
            return Some(p);
        }
        let i = self.history.partition_point(|p| p.t_us <= t_us);
        let (a, b) = (&self.history[i - 1], &self.history[i]);
        let f = (t_us - a.t_us) as f64 / (b.t_us - a.t_us) as f64;
        Some(Pose::lerp(a, b, f, t_us))
    }
}

/// Rotate a body (forward, starboard, down) vector to (east, north, up) with heading, pitch,
/// roll in degrees (ZYX Euler angles, the aerospace convention).
pub fn body_to_enu(v: [f64; 3], heading: f64, pitch: f64, roll: f64) -> [f64; 3] {
    let (sy, cy) = heading.to_radians().sin_cos();
    let (sp, cp) = pitch.to_radians().sin_cos();
    let (sr, cr) = roll.to_radians().sin_cos();
    let n = cp * cy * v[0] + (sr * sp * cy - cr * sy) * v[1] + (cr * sp * cy + sr * sy) * v[2];
    let e = cp * sy * v[0] + (sr * sp * sy + cr * cy) * v[1] + (cr * sp * sy - sr * cy) * v[2];
    let d = -sp * v[0] + sr * cp * v[1] + cr * cp * v[2];
    [e, n, -d]
}

#[cfg(test)]
#[path = "track_tests.rs"]
mod tests;

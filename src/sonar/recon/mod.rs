//! Shape-from-shading: sidescan pings + poses → georeferenced depth points with honest noise.
//!
//! Per ping and side the intensities are decimated; the first bottom return ends the nadir
//! gap and is cross-checked against the nav altitude; the beam pattern `K·R·Φ(β)` is learned
//! online with a range gain ([`pattern`]); each sample's shading `cos θ = I / (G·K·R·Φ)`
//! (averaged with the preceding pings' at the same slant range over a short stretch of track,
//! `cross_ping_window`)
//! gives the slope (`geometry::slope_from_shading`, shrunk toward flat by the measured
//! shading noise) and the profile is integrated outward from the nadir
//! anchor (vehicle depth + altitude), corrected onto any DVL beam anchors, and given a noise
//! variance that grows with distance from the nearest anchor. Shadows yield no points.
//!
//! Streaming and pure: [`Reconstructor::push_ping`] takes one ping and its pose; the first
//! `warmup_pings` are held back (bounded) until the pattern is learned, then released.

pub(crate) mod fuse;
pub(crate) mod geometry;
mod inputs;
mod integrate;
mod mapped;
pub mod pattern;
mod profile;
pub(crate) mod relief;

pub use inputs::{dvl_anchors, port_stored_far_first, pose_from_ping_nav};

use crate::geo::LocalFrame;
use crate::nav::track::body_to_enu;
use crate::nav::Pose;
use crate::points::DepthPoint;
use crate::sonar::{Ping, ReconConfig};
use fuse::{ReliefPrior, Smoother};
use geometry::{decimate_into, first_return};
use pattern::{BeamPattern, RangeGain};
use relief::ReliefStats;

/// Which side of the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Left of the track, looking forward.
    Port = 0,
    /// Right of the track, looking forward.
    Starboard = 1,
}

impl Side {
    fn sign(self) -> f64 {
        match self {
            Side::Port => -1.0,
            Side::Starboard => 1.0,
        }
    }
}

/// An absolute bed depth beside the track (a DVL beam footprint): the profile of `side` is
/// corrected to pass through it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    /// The side whose profile it anchors.
    pub side: Side,
    /// Horizontal distance across-track from the sonar, m.
    pub ground_range: f64,
    /// Bed depth there, m below the surface.
    pub depth: f64,
    /// 1σ of that depth, m.
    pub std: f64,
}

/// How one side's gain was calibrated on its farthest DVL anchor (see `profile.rs`), for
/// analysis of what a calibration does to the far range.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum GainCalibration {
    /// No DVL anchor on this side: gain 1.
    #[default]
    NoAnchor,
    /// The anchor determined the gain.
    Calibrated {
        /// The log gain used: the fit shrunk toward gain 1.
        log_gain: f64,
        /// The log gain that puts the linearised profile through the anchor.
        fit: f64,
        /// That profile's depth at the anchor at gain 1 less the anchor's, m (positive: too
        /// deep).
        miss: f64,
    },
    /// The profile did not cross the anchor for gains 0.5–2 (gain 1 kept).
    Undetermined {
        /// Its depth at the anchor less the anchor's at gain 0.5, m (NaN: did not reach it).
        miss_lo: f64,
        /// The same at gain 2.
        miss_hi: f64,
    },
}

/// What happened to the input, by reason.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReconStats {
    /// Pings taken in.
    pub pings: u64,
    /// Pings that gave a profile (the rest are counted by the `dropped_*` reasons).
    pub pings_used: u64,
    /// Empty sides, non-finite or inverted range, non-finite pose.
    pub dropped_bad_geometry: u64,
    /// Neither a nav altitude nor a clear first return.
    pub dropped_no_altitude: u64,
    /// First bottom return inconsistent with the nav altitude.
    pub dropped_nadir_mismatch: u64,
    /// The stream ended before anything of the beam pattern was learned.
    pub dropped_no_pattern: u64,
    /// Pings whose nadir came from the sonar's first return (no nav altitude).
    pub altitude_from_sonar: u64,
    /// Sides with no clear water-to-bed step (not dropped: the altitude anchors them).
    pub sides_without_first_return: u64,
    /// DVL anchors placed on a profile.
    pub anchors_used: u64,
    /// Profile samples anchored on what an earlier pass mapped near its track.
    pub mapped_anchors: u64,
    /// Sides with a DVL anchor on which this ping's gain was calibrated.
    pub sides_gain_calibrated: u64,
    /// Sides with a DVL anchor that did not determine the gain (the profile's depth there
    /// does not cross the anchor for gains 0.5–2, e.g. an anchor near nadir on an up-slope):
    /// they keep gain 1, and their points carry the depth spread of the whole gain range.
    pub sides_gain_undetermined: u64,
    /// Samples inside the water column (slant range within the altitude or before the
    /// first bottom return).
    pub samples_water_column: u64,
    /// Samples in acoustic shadow: no slope of their own (the profile carries on).
    pub samples_shadow: u64,
    /// Non-finite intensities (set to missing, not used).
    pub samples_non_finite: u64,
    /// Samples beyond the ground range the profile is integrated to (`recon.max_ground_range`).
    pub samples_beyond_range: u64,
    /// Depth points delivered.
    pub points: u64,
}

/// What a learning pass updates: online both (small steps, so updating both from each
/// other's current value converges); the warm-up relearning alternates whole passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Learn {
    Online,
    Pattern,
    Gain,
}

/// Per-ping geometry shared by both sides.
#[derive(Debug, Clone, Copy)]
struct PingGeom {
    /// Sonar position: east, north, depth.
    sx: f64,
    sy: f64,
    sz: f64,
    /// Fan-plane slant range of the nadir anchor.
    v0: f64,
    cos_p: f64,
    sin_p: f64,
    fwd: (f64, f64),
    stbd: (f64, f64),
    /// Roll as (sin, cos), to key the pattern by the transducer-relative depression.
    roll: (f64, f64),
    r0: f64,
    dr: f64,
    /// Per side: where the water column ends (first return, or the nadir anchor).
    wc_end: [f64; 2],
    /// Ground ranges of the port and starboard DVL footprints the nadir depth was
    /// interpolated between (0, 0 when it came from the altitude).
    nadir_between: (f64, f64),
}

impl PingGeom {
    /// Local-frame (x, y) of the bed point at ground range `u` on side `s` and fan-plane depth
    /// `v` below the sonar (the fan tilts fore and aft with pitch).
    #[inline]
    fn place(&self, s: f64, u: f64, v: f64) -> (f64, f64) {
        (
            self.sx + s * u * self.stbd.0 + v * self.sin_p * self.fwd.0,
            self.sy + s * u * self.stbd.1 + v * self.sin_p * self.fwd.1,
        )
    }

    /// `sin(β − side·roll)`: the pattern key of a point at depression `sin β` on side `s`.
    #[inline]
    fn key(&self, s: f64, sin_b: f64) -> f64 {
        if self.roll.0 == 0.0 {
            sin_b
        } else {
            let cos_b = (1.0 - sin_b * sin_b).max(0.0).sqrt();
            sin_b * self.roll.1 - s * cos_b * self.roll.0
        }
    }

    /// [`Self::key`] given `cos β` too (`cos_b` = √(1 − sin²β), as `key` works it out).
    #[inline]
    fn key_cs(&self, s: f64, sin_b: f64, cos_b: f64) -> f64 {
        if self.roll.0 == 0.0 {
            sin_b
        } else {
            sin_b * self.roll.1 - s * cos_b * self.roll.0
        }
    }
}

/// Slant range and its reciprocal at each decimated sample's centre, on the grid (range start,
/// sample width, samples) they were worked out for: the grid rarely changes from ping to ping,
/// so the divisions are done only when it does.
#[derive(Debug, Default)]
struct RangeGrid {
    grid: (f64, f64, usize),
    at: Vec<(f64, f64)>,
}

impl RangeGrid {
    fn set(&mut self, r0: f64, dr: f64, n: usize) {
        if self.grid != (r0, dr, n) {
            self.grid = (r0, dr, n);
            self.at.clear();
            self.at.extend((0..n).map(|k| {
                let r = r0 + (k as f64 + 0.5) * dr;
                (r, 1.0 / r)
            }));
        }
    }
}

/// One integrated profile sample.
#[derive(Debug, Clone, Copy)]
struct ProfPt {
    u: f64,
    v: f64,
    tan_a: f64,
    /// Output it (lit bed, not water, not shadow, in range).
    lit: bool,
    after_shadow: bool,
    /// The slope this sample's shading measures (dz/du, positive falling away; NaN where
    /// shading says nothing) and its noise variance, for the fusion.
    slope: f64,
    slope_var: f64,
    /// The slope's dependence on the bed's depth, `∂slope/∂depth` (see `integrate`; 0: none).
    slope_z: f64,
    /// Depth variance from a cross-track tilt the inversion did not see (see `integrate`).
    tilt_var: f64,
}

/// The streaming shape-from-shading reconstructor.
#[derive(Debug)]
pub struct Reconstructor {
    cfg: ReconConfig,
    frame: LocalFrame,
    patterns: [BeamPattern; 2],
    gains: [RangeGain; 2],
    pending: Vec<(Ping, Pose, Vec<Anchor>)>,
    warm: bool,
    stats: ReconStats,
    dec: [Vec<f32>; 2],
    /// Slant ranges of the decimated samples (both sides share the grid).
    ranges: RangeGrid,
    /// Per side and decimated sample: `sin β` over the flat bed through the nadir anchor
    /// (`v0 / r`) and its pattern key, worked out once per ping for the learner, the
    /// flat-bed prediction and the albedo normalisation.
    flat: [Vec<(f64, f64)>; 2],
    /// Decimated intensities smoothed along range, for the inversion.
    sm: [Vec<f32>; 2],
    /// Per side and decimated sample: the learned range gain `G(r)` (this ping's table).
    rg: [Vec<f64>; 2],
    scratch: Vec<i32>,
    /// Per side: the integrated profile.
    prof: [Vec<ProfPt>; 2],
    /// The profile at the low end of the gain range while the high end is integrated
    /// (reused, so calibration allocates nothing per ping).
    prof_lo: Vec<ProfPt>,
    /// Smoothing scratch.
    tbar: Vec<f64>,
    prefix: Vec<(f64, u32)>,
    qbuf: Vec<f64>,
    pred: Vec<f64>,
    /// Per side: variance of the shading ratio's small-scale noise (NaN until estimated).
    qnoise: [f64; 2],
    /// Per side and decimated sample: forgetting sums of the shading ratio and its weight
    /// (the along-track mean taken as reflectivity).
    qmean: [Vec<(f64, f64)>; 2],
    /// Per side and decimated sample: the relative shading offset divided out as albedo
    /// (it could as well have been slope, so its integral widens the variance).
    qdev: [Vec<f64>; 2],
    /// Per side: the recent pings' shading ratios, for the cross-ping average.
    xping: [profile::PingRows; 2],
    /// Mean distance between consecutive pings' sonar positions (NaN until two are seen),
    /// and the last position.
    spacing: f64,
    last_xy: Option<(f64, f64)>,
    /// How the bed varies along the track (the fusion's relief prior).
    relief: ReliefStats,
    smoother: Smoother,
    /// The relief prior of the ping being inverted (sets the model error of its slopes).
    cur_prior: ReliefPrior,
    /// How far the fusion takes each shading slope as depending on the depth of its bed point
    /// (0–1: the ping's `tilt_determined`; see `integrate`).
    depression_term: f64,
    /// Some ping has come with DVL anchors (the cross-track slope is measured).
    dvl_seen: bool,
    /// Per side, the gain calibration of the last ping inverted.
    last_cal: [GainCalibration; 2],
    obs: Vec<fuse::Obs>,
    fused: Vec<(f64, f64)>,
    /// What earlier passes mapped well near their tracks (anchors for far range).
    mapped: mapped::SwathMemory,
}

impl Reconstructor {
    /// `frame` places sonar-record positions (see [`Reconstructor::pose_from_ping`]). `cfg`
    /// should have passed [`ReconConfig::validate`] (the config file loader does that);
    /// out-of-range values are clamped here rather than trusted.
    pub fn new(cfg: ReconConfig, frame: LocalFrame) -> Self {
        let p = BeamPattern::new(cfg.pattern_bins, cfg.pattern_memory_pings);
        Reconstructor {
            patterns: [p.clone(), p],
            gains: {
                let g = RangeGain::new(
                    cfg.pattern_max_range,
                    cfg.pattern_range_bin,
                    cfg.pattern_memory_pings,
                );
                [g.clone(), g]
            },
            pending: Vec::with_capacity(cfg.warmup_pings),
            warm: false,
            stats: ReconStats::default(),
            dec: [Vec::new(), Vec::new()],
            ranges: RangeGrid::default(),
            flat: [Vec::new(), Vec::new()],
            sm: [Vec::new(), Vec::new()],
            rg: [Vec::new(), Vec::new()],
            scratch: Vec::new(),
            prof: [Vec::new(), Vec::new()],
            prof_lo: Vec::new(),
            tbar: Vec::new(),
            prefix: Vec::new(),
            qbuf: Vec::new(),
            pred: Vec::new(),
            qnoise: [f64::NAN; 2],
            qmean: [Vec::new(), Vec::new()],
            qdev: [Vec::new(), Vec::new()],
            xping: Default::default(),
            spacing: f64::NAN,
            last_xy: None,
            relief: ReliefStats::new(
                cfg.relief_length,
                cfg.relief_min_slope_deg,
                cfg.relief_memory,
            ),
            smoother: Smoother::default(),
            cur_prior: ReliefPrior {
                slope_var: 0.0,
                length: 1.0,
                regional_var: 0.0,
            },
            depression_term: 0.0,
            dvl_seen: false,
            last_cal: [GainCalibration::NoAnchor; 2],
            obs: Vec::new(),
            fused: Vec::new(),
            mapped: mapped::SwathMemory::new(cfg.swath_memory_cell),
            cfg,
            frame,
        }
    }

    /// What happened to the input so far, by reason.
    pub fn stats(&self) -> ReconStats {
        self.stats
    }

    /// Per side (port, starboard), how the gain of the last ping inverted was calibrated on its
    /// DVL anchor (during warm-up the held-back pings are inverted at once: the last of them).
    pub fn last_calibration(&self) -> [GainCalibration; 2] {
        self.last_cal
    }

    /// The settings it runs with.
    pub fn config(&self) -> &ReconConfig {
        &self.cfg
    }

    /// The learned `K·R·Φ(β)` of one side.
    pub fn pattern(&self, side: Side) -> &BeamPattern {
        &self.patterns[self.table_of(side as usize)]
    }

    /// The learned range gain `G(r)` of one side.
    pub fn range_gain(&self, side: Side) -> &RangeGain {
        &self.gains[self.table_of(side as usize)]
    }

    /// A pose from the navigation a sonar record carries (XTF): `None` without position,
    /// depth or heading. `(0, 0)` positions are treated as missing (unfilled records).
    pub fn pose_from_ping(&self, ping: &Ping) -> Option<Pose> {
        pose_from_ping_nav(&self.frame, ping, self.cfg.sonar_nav_std)
    }

    /// Take one ping and its pose; returns the points now ready (none during warm-up, then
    /// the held-back pings' points at once).
    pub fn push_ping(&mut self, ping: &Ping, pose: &Pose) -> Vec<DepthPoint> {
        let mut out = Vec::new();
        self.push_ping_into(ping, pose, &[], &mut out);
        out
    }

    /// [`Reconstructor::push_ping`] with absolute anchors beside the track (DVL beams), and
    /// appending to a caller's buffer.
    pub fn push_ping_into(
        &mut self,
        ping: &Ping,
        pose: &Pose,
        anchors: &[Anchor],
        out: &mut Vec<DepthPoint>,
    ) {
        self.stats.pings += 1;
        let Some(g) = self.prepare(ping, pose, anchors, true) else {
            return;
        };
        if !self.warm {
            self.pending.push((ping.clone(), *pose, anchors.to_vec()));
            if self.pending.len() >= self.cfg.warmup_pings {
                self.release(out);
            }
            return;
        }
        self.invert(ping, pose, &g, anchors, out);
    }

    /// End of the stream: release pings still held for warm-up, with what was learned.
    pub fn finish(&mut self, out: &mut Vec<DepthPoint>) {
        if !self.warm {
            self.release(out);
        }
    }

    fn release(&mut self, out: &mut Vec<DepthPoint>) {
        self.warm = true;
        let pending = std::mem::take(&mut self.pending);
        // The pattern and range gain were learned one ping at a time, each from the other's
        // early estimate: relearn both over the held-back pings a few times (alternating
        // averages converge to the separable fit).
        for _ in 0..3 {
            for what in [Learn::Pattern, Learn::Gain] {
                for side in 0..2 {
                    match what {
                        Learn::Pattern => self.patterns[side].clear_moments(),
                        _ => self.gains[side].clear_moments(),
                    }
                }
                for (ping, pose, anchors) in &pending {
                    if let Some(g) = self.prepare(ping, pose, anchors, false) {
                        self.learn(&g, what);
                    }
                }
                for side in 0..2 {
                    match what {
                        Learn::Pattern => self.patterns[side].rebuild(),
                        _ => self.gains[side].rebuild(),
                    }
                }
            }
        }
        let learned = self.patterns.iter().any(|p| p.peak() > 0.0);
        for (ping, pose, anchors) in &pending {
            if !learned {
                self.stats.dropped_no_pattern += 1;
                continue;
            }
            if let Some(g) = self.prepare(ping, pose, anchors, false) {
                self.invert(ping, pose, &g, anchors, out);
            }
        }
        tracing::debug!(pings = pending.len(), "beam pattern warm-up done");
    }

    /// The relief prior the fusion uses now.
    fn relief_prior(&self) -> ReliefPrior {
        let tan2 = |deg: f64| deg.to_radians().tan().powi(2);
        let regional = if self.dvl_seen {
            self.cfg.regional_slope_deg
        } else {
            self.cfg.regional_slope_no_dvl_deg
        };
        self.relief.prior(ReliefPrior {
            slope_var: tan2(self.cfg.slope_prior_deg),
            length: self.cfg.relief_length,
            regional_var: tan2(regional),
        })
    }

    /// Decimation of a side of `n` samples: `decimate`, but never below
    /// `min_decimated_samples` samples (a 200-sample `.81S` side is not coarsened 8-fold).
    fn decimation(&self, n: usize) -> usize {
        (n / self.cfg.min_decimated_samples.max(1)).clamp(1, self.cfg.decimate.max(1))
    }

    /// Validate, decimate both sides, find the nadir and (first time only) learn the pattern.
    fn prepare(
        &mut self,
        ping: &Ping,
        pose: &Pose,
        anchors: &[Anchor],
        first: bool,
    ) -> Option<PingGeom> {
        let n = ping.port.len().max(ping.starboard.len());
        let span = ping.range_end - ping.range_start;
        let pose_ok = [
            pose.x,
            pose.y,
            pose.depth,
            pose.heading,
            pose.pitch,
            pose.roll,
        ]
        .iter()
        .all(|v| v.is_finite());
        if n == 0
            || span.is_nan()
            || span <= 0.0
            || span > 1e5
            || ping.range_start.is_nan()
            || ping.range_start.abs() >= 1e5
            || !pose_ok
        {
            if first {
                self.stats.dropped_bad_geometry += 1;
            }
            return None;
        }
        let dec = self.decimation(n);
        for (side, src) in [&ping.port, &ping.starboard].into_iter().enumerate() {
            let bad = decimate_into(src, dec, &mut self.dec[side]);
            if first {
                self.stats.samples_non_finite += bad as u64;
            }
        }
        // Sample width of the decimated series (each side has the same range span).
        let dr = span / n as f64 * dec as f64;
        let r0 = ping.range_start;
        self.ranges
            .set(r0, dr, self.dec[0].len().max(self.dec[1].len()));
        let lever = body_to_enu(self.cfg.lever_arm, pose.heading, pose.pitch, pose.roll);
        let (sx, sy, sz) = (pose.x + lever[0], pose.y + lever[1], pose.depth - lever[2]);
        let (sin_p, cos_p) = pose.pitch.to_radians().sin_cos();
        let cos_p = cos_p.max(0.2);
        // The nadir depth: between the DVL's port and starboard footprints when it saw both
        // (on a slope the beams' mean range is not the range straight down), else the
        // altitude.
        let side_anchor = |side: Side| {
            anchors
                .iter()
                .filter(|a| {
                    a.side == side
                        && a.ground_range > 0.0
                        && a.ground_range.is_finite()
                        && a.depth.is_finite()
                })
                .min_by(|a, b| a.ground_range.total_cmp(&b.ground_range))
        };
        let mut nadir_between = (0.0, 0.0);
        let between = match (side_anchor(Side::Port), side_anchor(Side::Starboard)) {
            (Some(p), Some(s)) => {
                let w = p.ground_range + s.ground_range;
                nadir_between = (p.ground_range, s.ground_range);
                Some((p.depth * s.ground_range + s.depth * p.ground_range) / w)
            }
            _ => None,
        };
        let v_alt = between
            .or_else(|| {
                pose.altitude
                    .filter(|h| h.is_finite() && *h > 0.0)
                    .map(|h| pose.depth + h)
            })
            .map(|z| (z - sz) / cos_p)
            .filter(|v| *v > 0.0 && v.is_finite());
        let mut fr = [None, None];
        for (side, f) in fr.iter_mut().enumerate() {
            *f = first_return(
                &self.dec[side],
                r0,
                dr,
                self.cfg.blanking_range,
                v_alt,
                &mut self.scratch,
            )
            .or_else(|| {
                // The altitude may be wrong: look again without it, for the cross-check.
                v_alt.and_then(|_| {
                    first_return(
                        &self.dec[side],
                        r0,
                        dr,
                        self.cfg.blanking_range,
                        None,
                        &mut self.scratch,
                    )
                })
            });
            if f.is_none() && first {
                self.stats.sides_without_first_return += 1;
            }
        }
        let nearest = fr.iter().flatten().copied().reduce(f64::min);
        let v0 = match (v_alt, nearest) {
            (Some(v), Some(f)) => {
                // The first return is the nearest bed point: on a slope nearer than the one
                // straight below (down to v·cos(max slope)), never farther.
                let tol = self.cfg.nadir_tolerance + self.cfg.nadir_tolerance_frac * v;
                let nearest_possible = v * self.cfg.max_slope_deg.to_radians().cos();
                if f > v + tol || f < nearest_possible - tol {
                    if first {
                        self.stats.dropped_nadir_mismatch += 1;
                        tracing::debug!(
                            t_us = ping.t_us,
                            first_return = f,
                            nadir = v,
                            "nadir mismatch"
                        );
                    }
                    return None;
                }
                v
            }
            (Some(v), None) => v,
            (None, Some(f)) => {
                if first {
                    self.stats.altitude_from_sonar += 1;
                }
                f
            }
            (None, None) => {
                if first {
                    self.stats.dropped_no_altitude += 1;
                }
                return None;
            }
        };
        // The bed must lie inside the recorded range, and the geometry be sane.
        let nadir_depth = sz + v0 * cos_p;
        let sane = v0.is_finite()
            && v0 < ping.range_end
            && nadir_depth.is_finite()
            && sx.is_finite()
            && sy.is_finite();
        if !sane {
            if first {
                self.stats.dropped_bad_geometry += 1;
            }
            return None;
        }
        let (sh, ch) = pose.heading.to_radians().sin_cos();
        let g = PingGeom {
            sx,
            sy,
            sz,
            v0,
            cos_p,
            sin_p,
            fwd: (sh, ch),
            stbd: (ch, -sh),
            roll: pose.roll.to_radians().sin_cos(),
            r0,
            dr,
            wc_end: [fr[0].unwrap_or(v0).max(v0), fr[1].unwrap_or(v0).max(v0)],
            nadir_between: if between.is_some() && v_alt.is_some() {
                nadir_between
            } else {
                (0.0, 0.0)
            },
        };
        for side in 0..2 {
            let s = if side == 0 { -1.0 } else { 1.0 };
            let flat = &mut self.flat[side];
            flat.clear();
            flat.extend(
                self.ranges.at[..self.dec[side].len()]
                    .iter()
                    .map(|&(_, inv_r)| {
                        let sin_b = g.v0 * inv_r;
                        (sin_b, g.key(s, sin_b))
                    }),
            );
        }
        if first {
            self.learn(&g, Learn::Online);
        }
        Some(g)
    }

    /// Flat-bed statistics of this ping into the pattern and range gain of each side;
    /// `end`: close the ping (age and refit), else the caller refits after a pass.
    fn learn(&mut self, g: &PingGeom, what: Learn) {
        for side in 0..2 {
            let ti = self.table_of(side);
            let (p, gain) = (&mut self.patterns[ti], &mut self.gains[ti]);
            // `I / (sin β·cos p)` with sin β = v0 / r (at most 1000, as `BeamPattern::add`
            // bounds it), and the two ratios to the tables over one division.
            let inv_flat = 1.0 / (g.v0 * g.cos_p);
            for ((&i, &(_, beta)), &(r, _)) in self.dec[side]
                .iter()
                .zip(&self.flat[side])
                .zip(&self.ranges.at)
            {
                if r <= g.wc_end[side] || !i.is_finite() {
                    continue;
                }
                let y = i as f64 * (r * inv_flat).min(1e3);
                let phi = p.value(beta).filter(|v| *v > 0.0);
                // (The tables are refitted only at the end of a ping or pass.)
                let gv = gain.value(r);
                match phi.filter(|_| what != Learn::Pattern) {
                    Some(phi) => {
                        let y_over = y / (phi * gv);
                        gain.add(r, y_over * gv);
                        if what != Learn::Gain {
                            p.add_ratio(beta, y_over * phi);
                        }
                    }
                    None if what != Learn::Gain => p.add_ratio(beta, y / gv),
                    None => {}
                }
            }
            // A shared table is closed once, after both sides.
            if what == Learn::Online && (side == 1 || self.cfg.pattern_per_side) {
                p.end_ping();
                gain.end_ping();
            }
        }
    }

    /// Which learned table serves side `si`: its own, or the shared one (index 0).
    fn table_of(&self, si: usize) -> usize {
        if self.cfg.pattern_per_side {
            si
        } else {
            0
        }
    }
}

#[cfg(test)]
mod tests;

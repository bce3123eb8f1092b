//! Per-ping inversion: shading ratios smoothed against speckle, the shading noise, the
//! profile integrated outward from the nadir anchor (with DVL-anchor gain calibration), the
//! noise variance of each point, and georeferencing into the local frame.

use super::{fuse, Anchor, GainCalibration, PingGeom, Reconstructor, Side};
use crate::nav::Pose;
use crate::points::DepthPoint;
use crate::sonar::Ping;

/// Largest relative reflectivity offset the along-track normalisation divides out.
const ALBEDO_MAX: f64 = 0.25;

/// A mapped depth anchors a profile only where it lies at least this fraction of the nadir's
/// depth below the sonar.
const MAPPED_MIN_BELOW: f64 = 0.3;

impl Reconstructor {
    pub(super) fn invert(
        &mut self,
        ping: &Ping,
        pose: &Pose,
        g: &PingGeom,
        anchors: &[Anchor],
        out: &mut Vec<DepthPoint>,
    ) {
        self.stats.pings_used += 1;
        let t = ping.t_us as f64 * 1e-6;
        let mut var0 = self.cfg.anchor_std.powi(2);
        let shadow_var = self.cfg.shadow_std.powi(2);
        let tan_max2 = self.cfg.max_slope_deg.to_radians().tan().powi(2);
        let pos_var = if pose.pos_std.is_finite() {
            pose.pos_std * pose.pos_std
        } else {
            0.0
        };
        // What this ping adds to the relief statistics, then the prior for its profiles.
        let foot = |side: Side| {
            anchors
                .iter()
                .filter(|a| a.side == side && a.ground_range > 0.0 && a.depth.is_finite())
                .min_by(|a, b| a.ground_range.total_cmp(&b.ground_range))
        };
        let feet = (foot(Side::Port), foot(Side::Starboard));
        let cross = match feet {
            (Some(p), Some(q)) => {
                let base = p.ground_range + q.ground_range;
                Some(((q.depth - p.depth) / base, base))
            }
            _ => None,
        };
        self.relief
            .push(g.sx, g.sy, g.sz + g.v0 * g.cos_p, cross, g.stbd);
        if let ((Some(p), Some(q)), Some(h)) =
            (feet, pose.altitude.filter(|h| h.is_finite() && *h > 0.0))
        {
            self.relief
                .push_curvature(cross_curvature(p, q, pose.depth + h));
        }
        self.dvl_seen |= !anchors.is_empty();
        let prior = self.relief_prior();
        self.cur_prior = prior;
        let determined = self.relief.tilt_determined(g.stbd);
        self.depression_term = determined;
        let mut regional_length = fuse::regional_length(determined);
        if let Some(k) = self.relief.curvature() {
            regional_length = fuse::curved_length(regional_length, prior.regional_var, k);
        }
        // Between the DVL footprints the bed is not a straight line: the nadir depth
        // interpolated there is off by the relief the prior expects between them.
        var0 += bridge_var(prior, g.nadir_between.0, g.nadir_between.1);
        // Without DVL anchors nothing absolute beside the track checks the fusion (see
        // below): the points follow the shading-only profile.
        let fused_depth = self.dvl_seen;
        // ...and the shading-only profile's model error grows faster with range.
        let growth = if fused_depth {
            self.cfg.noise_growth
        } else {
            self.cfg.noise_growth_no_dvl
        };
        let reach = self.cfg.swath_memory_reach;
        let remember = fused_depth && self.mapped.is_on();
        // The nadir point itself.
        let (x, y) = g.place(0.0, 0.0, g.v0);
        let nadir = DepthPoint {
            x,
            y,
            depth: g.sz + g.v0 * g.cos_p,
            noise_var: Some(var0),
            t: Some(t),
        };
        if remember {
            self.mapped.add(nadir.x, nadir.y, nadir.depth, var0, t);
        }
        out.push(nadir);
        self.stats.points += 1;
        self.track_spacing(g);
        for si in 0..2 {
            self.smooth_shading(si, g);
        }
        let mut gains = [1.0f64; 2];
        self.last_cal = [GainCalibration::NoAnchor; 2];
        // Per side, when the anchor did not determine the gain: the profiles at both ends of
        // the gain range, so its points can carry the spread between them (`gain_var`).
        let mut gain_ends: [Option<(Vec<_>, Vec<_>)>; 2] = [None, None];
        for side in [Side::Port, Side::Starboard] {
            let si = side as usize;
            let mine = || {
                anchors.iter().filter(move |a| {
                    a.side == side && a.ground_range > 0.0 && a.depth.is_finite() && a.std > 0.0
                })
            };
            // With an anchor beside the track, calibrate this ping's gain on this side so
            // the profile passes through the farthest one (a gain error bends the whole
            // profile, most near nadir, so a straight-line correction would not do), then
            // take out what is left at each anchor with a piecewise-linear correction.
            if let Some(far) = mine().max_by(|a, b| a.ground_range.total_cmp(&b.ground_range)) {
                // The first (linearised) pass only: its depth is monotonic in the gain.
                let miss = |me: &mut Self, gain: f64| {
                    me.calibration_pass(si, g, gain);
                    me.profile_depth_at(si, g, far.ground_range)
                        .map(|z| z - far.depth)
                };
                // Depth at the anchor rises with the gain: bisect on log(gain).
                // Symmetric in log gain, so the first midpoint is gain 1 exactly.
                let (mut lo, mut hi) = (-std::f64::consts::LN_2, std::f64::consts::LN_2);
                let m_lo = miss(self, lo.exp());
                let mut prof_lo = std::mem::take(&mut self.prof_lo);
                prof_lo.clone_from(&self.prof[si]);
                let m_hi = miss(self, hi.exp());
                match (m_lo, m_hi) {
                    (Some(m_lo), Some(m_hi)) if m_lo < 0.0 && m_hi > 0.0 => {
                        // The miss at gain 1 (the first midpoint) also weighs the fit.
                        let mut m_one = f64::NAN;
                        for step in 0..14 {
                            let mid = 0.5 * (lo + hi);
                            let m = miss(self, mid.exp());
                            if step == 0 {
                                m_one = m.unwrap_or(f64::NAN);
                            }
                            match m {
                                Some(m) if m < 0.0 => lo = mid,
                                Some(_) => hi = mid,
                                None => break,
                            }
                        }
                        // The anchor's miss is partly local relief between nadir and
                        // the footprint, not gain: shrink the fitted log gain toward 1 by
                        // its prior against that relief's variance (as a miss, through the
                        // profile's sensitivity to the gain). On planes the relief prior is
                        // small and the fit stands; on rough beds a gain fitted to the relief
                        // would bend the whole far range.
                        let fit = 0.5 * (lo + hi);
                        let sens = (m_hi - m_lo) / 4f64.ln();
                        let relief =
                            ou_increment_var(prior, far.ground_range) + far.std * far.std + var0;
                        let pg = self.cfg.gain_log_std.powi(2);
                        let k = pg / (pg + relief / (sens * sens).max(1e-12))
                            * relief_tail(m_one, relief, determined);
                        gains[si] = (k * fit).exp();
                        self.last_cal[si] = GainCalibration::Calibrated {
                            log_gain: k * fit,
                            fit,
                            miss: m_one,
                        };
                        self.stats.sides_gain_calibrated += 1;
                        self.prof_lo = prof_lo;
                    }
                    // The anchor does not pin the gain (recon5 traced a demo ping whose
                    // up-slope side kept gain 1 and rose at the slope limit to 1 m below the
                    // vehicle): keep gain 1 but do not claim it, see `gain_var`.
                    _ => {
                        gain_ends[si] = Some((prof_lo, self.prof[si].clone()));
                        self.last_cal[si] = GainCalibration::Undetermined {
                            miss_lo: m_lo.unwrap_or(f64::NAN),
                            miss_hi: m_hi.unwrap_or(f64::NAN),
                        };
                        self.stats.sides_gain_undetermined += 1;
                    }
                }
            }
        }
        self.integrate_both(g, gains);
        for side in [Side::Port, Side::Starboard] {
            let si = side as usize;
            let s = side.sign();
            // Fuse: shading slopes + nadir + this side's anchors + the relief prior.
            let z0 = g.sz + g.v0 * g.cos_p;
            self.obs.clear();
            self.obs.extend(self.prof[si].iter().map(|p| fuse::Obs {
                u: p.u,
                slope: p.slope,
                slope_var: p.slope_var,
                slope_z: p.slope_z,
                z: f64::NAN,
                z_var: f64::NAN,
            }));
            let n_anchors = self.place_anchors(anchors, side, z0);
            self.stats.anchors_used += n_anchors;
            if remember && !self.mapped.is_empty() {
                self.stats.mapped_anchors +=
                    self.place_mapped_anchors(side, g, z0, prior, pos_var, t);
            }
            self.smoother
                .run(&self.obs, prior, var0, regional_length, &mut self.fused);
            // Not iterated: placing the samples on the fused profile and re-reading their
            // slopes at the depression seen there (as tried on the way to issue 12) helps
            // steep planes but is a positive feedback on relief (a point too high looks more
            // grazing and reads as a steeper rise): on the simulator's paper site and ridge it
            // ran 1.3-2x worse than the flat guess, and it cost 4 smoother runs a side.
            // Without DVL anchors nothing absolute beside the track checks the fusion's
            // relief prior: a narrow one shrinks clean shading toward flat, a wide one lets
            // texture read as a regional slope pull even the near range off (the Iver2 log).
            // There the points follow the shading-only profile (its own Wiener shrink per
            // sample, which weighs the slope's model error too, see `integrate`) and the
            // fusion, with the wide `regional_slope_no_dvl_deg` prior, says only how
            // uncertain they are.
            let ends = gain_ends[si].take();
            for ((p, o), &(dz, zvar)) in self.prof[si]
                .iter()
                .zip(&self.obs)
                .zip(&self.fused)
                .filter(|((p, _), _)| p.lit)
            {
                let u = o.u;
                if !(u.is_finite() && p.v.is_finite() && u >= 0.0 && dz.is_finite()) {
                    continue; // absurd geometry (e.g. an altitude of 1e300): no point
                }
                let v = if fused_depth {
                    (z0 + dz - g.sz) / g.cos_p
                } else {
                    p.v
                };
                let slope2 = (p.tan_a * p.tan_a).min(tan_max2);
                let mut var = zvar + pos_var * slope2 + (growth * u).powi(2) + p.tilt_var;
                if let Some((lo, hi)) = &ends {
                    var += gain_var(lo, hi, u, g.cos_p);
                }
                if p.after_shadow {
                    var += shadow_var;
                }
                let (x, y) = g.place(s, u, v);
                let pt = DepthPoint {
                    x,
                    y,
                    depth: g.sz + v * g.cos_p,
                    noise_var: Some(var),
                    t: Some(t),
                };
                if remember && u <= reach {
                    self.mapped.add(pt.x, pt.y, pt.depth, var, t);
                }
                out.push(pt);
                self.stats.points += 1;
            }
        }
    }

    /// This side's anchors as depth measurements of the fusion, at the sample nearest beyond
    /// each; returns how many were placed.
    fn place_anchors(&mut self, anchors: &[Anchor], side: Side, z0: f64) -> u64 {
        let mut n = 0;
        for a in anchors.iter().filter(|a| {
            a.side == side && a.ground_range > 0.0 && a.depth.is_finite() && a.std > 0.0
        }) {
            let k = self.obs.partition_point(|o| o.u < a.ground_range);
            if k < self.obs.len() {
                self.obs[k].z = a.depth - z0;
                self.obs[k].z_var = a.std * a.std;
                n += 1;
            }
        }
        n
    }

    /// Beyond the swath memory's reach, where an earlier pass mapped the bed well: `side`'s
    /// fusion observations get that depth as an anchor (once per cell crossed), with the
    /// relief inside a cell and both passes' position error on top of the mapped variance;
    /// returns how many were placed.
    fn place_mapped_anchors(
        &mut self,
        side: Side,
        g: &PingGeom,
        z0: f64,
        prior: fuse::ReliefPrior,
        pos_var: f64,
        t: f64,
    ) -> u64 {
        let (si, s) = (side as usize, side.sign());
        let reach = self.cfg.swath_memory_reach;
        let slope2 = prior.slope_var + prior.regional_var;
        let c = self.mapped.cell();
        let extra = slope2 * (c * c / 6.0 + 2.0 * pos_var);
        let (mut last, mut n) = (None, 0);
        for (o, p) in self.obs.iter_mut().zip(&self.prof[si]) {
            if o.u <= reach || !o.z.is_nan() || !p.v.is_finite() {
                continue;
            }
            let (x, y) = g.place(s, o.u, p.v);
            let Some(key) = self.mapped.key(x, y) else {
                continue;
            };
            if last == Some(key) {
                continue;
            }
            last = Some(key);
            // A bed nearly level with the sonar (or above it) is not what a sidescan looking
            // down sees at that range (a steep up-slope beside an earlier line: on plane-25
            // such anchors made the far range 3 m too shallow): only beds at least 0.3 × this
            // ping's nadir depth below it.
            if let Some((z, var)) = self
                .mapped
                .get(key, t)
                .filter(|(z, _)| *z - g.sz > MAPPED_MIN_BELOW * g.v0 * g.cos_p)
            {
                o.z = z - z0;
                o.z_var = var + extra;
                n += 1;
            }
        }
        n
    }

    /// Depth of the current profile at ground range `u`, linearly interpolated.
    fn profile_depth_at(&self, si: usize, g: &PingGeom, u: f64) -> Option<f64> {
        slant_at(&self.prof[si], u).map(|v| g.sz + v * g.cos_p)
    }

    /// Smooth side `si` along range against speckle, as the ratio `q` of intensity to its
    /// flat-bed prediction (nearly constant, so a moving mean does not bend it the way it
    /// would bend the steep raw intensity near nadir); `self.sm` = smoothed q × prediction.
    fn smooth_shading(&mut self, si: usize, g: &PingGeom) {
        let ti = self.table_of(si);
        let (pat, rgain) = (&self.patterns[ti], &self.gains[ti]);
        let dec = &self.dec[si];
        // (Filled by `extend` over zipped slices, not pushed sample by sample: one length
        // check per buffer, not one per sample.) The range gain at each sample is kept for
        // the integration passes too.
        let ranges = &self.ranges.at[..dec.len()];
        let rg = &mut self.rg[si];
        rg.clear();
        rg.extend(ranges.iter().map(|&(r, _)| rgain.value(r)));
        self.pred.clear();
        self.pred
            .extend(self.flat[si].iter().zip(ranges).zip(&*rg).map(
                |((&(sin_b, key), &(r, _)), &rg)| {
                    if r > g.wc_end[si] && sin_b < 1.0 {
                        pat.value(key)
                            .filter(|p| *p > 0.0)
                            .map(|p| p * rg * sin_b * g.cos_p)
                            .unwrap_or(f64::NAN)
                    } else {
                        f64::NAN
                    }
                },
            ));
        self.qbuf.clear();
        self.qbuf
            .extend(dec.iter().zip(&self.pred).map(|(&i, &p)| i as f64 / p));
        // The noise is measured on this ping's own ratios, before the cross-ping average:
        // the Wiener shrink and the fusion keep it (with the measured noise lowered by the
        // average, the shrink toward flat eases and the planes' tilt, which shading reads
        // flatter than it is, shows: plane-10's bias at 20-30 m went from 0.13 to 0.19 m).
        self.estimate_shading_noise(si);
        self.normalise_albedo(si);
        let n = self.cross_ping_count();
        if n > 1 {
            let lo = self.cfg.shadow_ratio;
            self.xping[si].push_average(&mut self.qbuf, n, (g.r0, g.dr), lo);
        }
        smooth_f64(
            &self.qbuf,
            self.cfg.smooth_samples / 2,
            &mut self.prefix,
            &mut self.tbar,
        );
        let sm = &mut self.sm[si];
        sm.clear();
        sm.extend(
            self.dec[si]
                .iter()
                .zip(&self.pred)
                .zip(&self.tbar)
                .map(|((&i, &p), &q)| {
                    if p.is_finite() && q.is_finite() && i.is_finite() {
                        (q * p) as f32
                    } else {
                        i
                    }
                }),
        );
    }

    /// The ping spacing from consecutive sonar positions; a jump (a new line, a gap) clears the
    /// cross-ping windows.
    fn track_spacing(&mut self, g: &PingGeom) {
        if let Some((px, py)) = self.last_xy {
            let d = (g.sx - px).hypot(g.sy - py);
            if d > CROSS_PING_JUMP {
                self.xping.iter_mut().for_each(PingRows::clear);
            } else if self.spacing.is_nan() {
                self.spacing = d;
            } else {
                self.spacing = 0.9 * self.spacing + 0.1 * d;
            }
        }
        self.last_xy = Some((g.sx, g.sy));
    }

    /// How many pings (this one and those before it) a shading ratio is averaged over:
    /// those within `cross_ping_window × relief_length` along the track.
    fn cross_ping_count(&self) -> usize {
        let w = self.cfg.cross_ping_window * self.cfg.relief_length;
        if w.is_nan() || w <= 0.0 || self.spacing.is_nan() {
            return 1;
        }
        let n = 1.0 + (w / self.spacing.max(1e-3)).floor();
        (n as usize).clamp(1, CROSS_PING_MAX)
    }

    /// Divide the ratios `self.qbuf` of side `si` by (a fraction of) their along-track mean
    /// at the same range over the last `albedo_window_pings`: slow reflectivity variation
    /// seen the same way ping after ping is albedo, not a slope (the learned pattern only
    /// takes out the mean over the whole record, shared by both sides).
    fn normalise_albedo(&mut self, si: usize) {
        let flat = &self.flat[si];
        let (w, hp) = (self.cfg.albedo_window_pings, self.cfg.albedo_highpass);
        self.qdev[si].clear();
        self.qdev[si].resize(self.qbuf.len(), 0.0);
        if w < 1.0 || hp <= 0.0 {
            return;
        }
        let keep = 1.0 - 1.0 / w;
        let lo = self.cfg.shadow_ratio;
        let acc = &mut self.qmean[si];
        acc.resize(self.qbuf.len(), (0.0, 0.0));
        let dev = &mut self.qdev[si];
        for (k, (q, a)) in self.qbuf.iter_mut().zip(acc.iter_mut()).enumerate() {
            a.0 *= keep;
            a.1 *= keep;
            // Shadows and outliers are not reflectivity.
            if q.is_finite() && *q > lo && *q < 5.0 {
                a.0 += *q;
                a.1 += 1.0;
            }
            if a.1 >= 3.0 {
                // Near nadir the shading is well anchored and little affected (the albedo
                // error integrates as tan β·Δu); far out it is all that is wrong: ramp the
                // fraction with 1 − sin β.
                let f = (hp * (1.0 - flat[k].0.min(1.0))).min(1.0);
                // Bounded: reflectivity varies by tens of percent; a mean beyond that is a
                // shadow or a bright face passing through the window, not albedo.
                let m = (a.0 / a.1 - 1.0).clamp(-ALBEDO_MAX, ALBEDO_MAX);
                *q /= 1.0 + f * m;
                dev[k] = f * m;
            }
        }
    }

    /// Shading noise of side `si` from the raw ratios `self.qbuf` (filled by
    /// [`Self::smooth_shading`]): white (speckle) noise from first differences, which smooth
    /// slopes hardly touch, as the inversion sees it after the `smooth_samples` moving
    /// mean; averaged over recent pings.
    fn estimate_shading_noise(&mut self, si: usize) {
        let (mut ss, mut n) = (0.0, 0usize);
        for w in self.qbuf.windows(2) {
            let (a, b) = (w[0], w[1]);
            if a > self.cfg.shadow_ratio && b > self.cfg.shadow_ratio && a < 5.0 && b < 5.0 {
                ss += 0.5 * (b - a) * (b - a);
                n += 1;
            }
        }
        if n >= 16 {
            let v = ss / n as f64 / self.cfg.smooth_samples.max(1) as f64;
            let old = self.qnoise[si];
            self.qnoise[si] = if old.is_nan() {
                v
            } else {
                0.95 * old + 0.05 * v
            };
        }
    }
}

/// Most pings a cross-ping window holds.
const CROSS_PING_MAX: usize = 16;

/// A move between consecutive pings longer than this (m) starts the windows afresh.
const CROSS_PING_JUMP: f64 = 5.0;

/// One side's shading ratios of the last [`CROSS_PING_MAX`] pings (a ring), on one
/// slant-range grid.
#[derive(Debug, Default)]
pub(super) struct PingRows {
    rows: Vec<Vec<f64>>,
    next: usize,
    filled: usize,
    /// Range start and sample width of the rows held.
    grid: (f64, f64),
    /// Per sample: the sum and count of the lit ratios averaged (apart, so the sums
    /// vectorise across samples; each sample's sum is still taken newest row first).
    sum: Vec<f64>,
    count: Vec<u32>,
}

impl PingRows {
    fn clear(&mut self) {
        self.filled = 0;
    }

    /// Keep `q` as the newest row, then replace each of its lit ratios (above `lo`, below 5)
    /// by the mean of the lit ratios of the newest `n` rows at the same sample.
    fn push_average(&mut self, q: &mut [f64], n: usize, grid: (f64, f64), lo: f64) {
        if grid != self.grid {
            self.filled = 0;
            self.grid = grid;
        }
        if self.rows.len() < CROSS_PING_MAX {
            self.rows.resize_with(CROSS_PING_MAX, Vec::new);
        }
        let slot = self.next;
        self.rows[slot].clear();
        self.rows[slot].extend_from_slice(q);
        self.next = (slot + 1) % CROSS_PING_MAX;
        self.filled = (self.filled + 1).min(CROSS_PING_MAX);
        let n = n.min(self.filled);
        if n <= 1 {
            return;
        }
        let lit = |v: f64| v > lo && v < 5.0;
        self.sum.clear();
        self.sum.resize(q.len(), 0.0);
        self.count.clear();
        self.count.resize(q.len(), 0);
        for j in 0..n {
            let row = &self.rows[(slot + CROSS_PING_MAX - j) % CROSS_PING_MAX];
            let m = row.len().min(q.len());
            let (sum, count, row) = (&mut self.sum[..m], &mut self.count[..m], &row[..m]);
            // Branch-free, so it vectorises: an unlit ratio is masked to +0.0, and adding
            // that leaves a sum (never −0.0, it starts at +0.0) as it is.
            for k in 0..m {
                let v = row[k];
                let l = lit(v);
                sum[k] += f64::from_bits(v.to_bits() & u64::from(l).wrapping_neg());
                count[k] += u32::from(l);
            }
        }
        for ((v, &a), &c) in q.iter_mut().zip(&self.sum).zip(&self.count) {
            if lit(*v) && c > 0 {
                *v = a / c as f64;
            }
        }
    }
}

/// Weight of a gain fit whose profile missed the anchor by `miss` (m, at gain 1) against the
/// relief variance `relief` the prior expects there: `1 / (1 + miss²/relief)`, a Cauchy tail
/// at the relief's own scale, except as far as the DVL has determined a plane (`determined`,
/// `ReliefStats::tilt_determined`), where the miss is the tilt's shading the gain compensates.
///
/// Why: a miss well beyond that relief is relief the prior did not expect (a channel wall
/// under the footprint), not gain, and such fits are one-sided: an anchor shallower than the
/// profile even at gain 0.5 leaves the side undetermined (gain 1), a deeper one is always
/// reached (the profile falls easily and rises little near nadir). A gain bends the far range
/// about ten times what it moves the profile at the anchor (~17 m per unit log gain at 20–30 m
/// at 8 m altitude): on the channels bed the sides fitted above +0.04 read +1.4 to +2.1 m
/// there and carried all of its +0.29 m bias. A plain Gaussian shrink cannot tell them from
/// the small fits the terraces need (0.72 × the flat guess, 0.81 with gain 1).
fn relief_tail(miss: f64, relief: f64, determined: f64) -> f64 {
    if !(miss.is_finite() && relief > 0.0) {
        return 1.0;
    }
    let d = if determined.is_finite() {
        determined.clamp(0.0, 1.0)
    } else {
        0.0
    };
    d + (1.0 - d) / (1.0 + miss * miss / relief)
}

/// The bed's curvature across the track (1/m, positive: falling away to both sides, a
/// crest) from the DVL's port and starboard footprints `p`, `q` and its mean depth over its
/// four beams `mean4`
/// (the altitude of a 4-beam DVL is the mean of its vertical ranges): the fore and aft
/// beams' mean `z_fa = (4·mean4 − z_p − z_q)/2` is the depth at the track (a bed's along-track
/// slope cancels between them), and `z(x) = z_fa + c·x + κx²/2` through the three gives
/// `κ = 2·((z_p − z_fa)/b_p + (z_q − z_fa)/b_q)/(b_p + b_q)` (0 on a plane, whatever its
/// tilt). NaN for a degenerate baseline.
fn cross_curvature(p: &Anchor, q: &Anchor, mean4: f64) -> f64 {
    let (bp, bq) = (p.ground_range, q.ground_range);
    if !(bp > 0.0 && bq > 0.0) {
        return f64::NAN;
    }
    let z_fa = 0.5 * (4.0 * mean4 - p.depth - q.depth);
    2.0 * ((p.depth - z_fa) / bp + (q.depth - z_fa) / bq) / (bp + bq)
}

/// Variance of a bed's departure, at the point `p` from one end and `q` from the other,
/// from the straight line between two depths: the local relief of `prior` as an integrated
/// Ornstein–Uhlenbeck process, whose increments over a lag ℓ have variance
/// `γ(ℓ) = 2σ_s²L²(ℓ/L − 1 + e^(−ℓ/L))` (the regional slope is a straight line, taken out
/// exactly). For a process with stationary increments the departure at the point is
/// `(q·γ(p) + p·γ(q) − p·q·γ(p+q)/(p+q)) / (p+q)` (0 at either end).
fn bridge_var(prior: fuse::ReliefPrior, p: f64, q: f64) -> f64 {
    let gamma = |d: f64| ou_increment_var(prior, d);
    let w = p + q;
    if !(p > 0.0 && q > 0.0 && w.is_finite()) {
        return 0.0;
    }
    ((q * gamma(p) + p * gamma(q) - p * q * gamma(w) / w) / w).max(0.0)
}

/// Variance `γ(d)` of the local relief's depth increment over a lag `d` (see [`bridge_var`]).
fn ou_increment_var(prior: fuse::ReliefPrior, d: f64) -> f64 {
    let l = prior.length.max(0.05);
    2.0 * prior.slope_var * l * l * (d / l - 1.0 + (-d / l).exp())
}

/// Centred moving mean of the finite values within ±`half` (NaN where there are none);
/// `pre` is scratch for the prefix sums.
fn smooth_f64(src: &[f64], half: usize, pre: &mut Vec<(f64, u32)>, out: &mut Vec<f64>) {
    out.clear();
    let n = src.len();
    pre.clear();
    let (mut s, mut c) = (0.0f64, 0u32);
    pre.push((s, c));
    for &v in src {
        if v.is_finite() {
            s += v;
            c += 1;
        }
        pre.push((s, c));
    }
    for k in 0..n {
        let (a, b) = (k.saturating_sub(half), (k + half + 1).min(n));
        let cnt = pre[b].1 - pre[a].1;
        out.push(if cnt > 0 {
            (pre[b].0 - pre[a].0) / cnt as f64
        } else {
            f64::NAN
        });
    }
}

/// Fan-plane slant depth of a profile at ground range `u`, linearly interpolated.
fn slant_at(prof: &[super::ProfPt], u: f64) -> Option<f64> {
    let j = prof.partition_point(|p| p.u < u);
    if j == 0 || j >= prof.len() {
        return None;
    }
    let (p, q) = (prof[j - 1], prof[j]);
    let f = (u - p.u) / (q.u - p.u).max(1e-9);
    Some(p.v + (q.v - p.v) * f)
}

/// Depth variance at ground range `u` of a side whose gain its anchor did not determine:
/// the gain is taken as uniform in log over the calibration's range (0.5–2), and the depth
/// as linear in it between the two end profiles, so the variance is their spread² / 12.
/// Where an end profile stops short, its last depth stands for the rest (the spread only
/// grows outward).
pub(super) fn gain_var(lo: &[super::ProfPt], hi: &[super::ProfPt], u: f64, cos_p: f64) -> f64 {
    let at = |prof: &[super::ProfPt]| match slant_at(prof, u) {
        Some(v) => Some(v),
        None => prof.last().filter(|p| p.u < u).map(|p| p.v),
    };
    match (at(lo), at(hi)) {
        (Some(a), Some(b)) => ((b - a) * cos_p).powi(2) / 12.0,
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prior(slope_var: f64, length: f64) -> fuse::ReliefPrior {
        fuse::ReliefPrior {
            slope_var,
            length,
            regional_var: 0.01,
        }
    }

    #[test]
    fn the_cross_ping_average_takes_lit_ratios_of_the_newest_rows_only() {
        let mut w = PingRows::default();
        let grid = (0.0, 0.1);
        for v in [0.8, 1.0, 1.2] {
            let mut q = vec![v, v, 0.01];
            w.push_average(&mut q, 2, grid, 0.1);
            if v == 0.8 {
                assert_eq!(q, vec![0.8, 0.8, 0.01]);
            }
        }
        // The newest two rows, this one and the last: (1.2 + 1.4) / 2; a shadow stays one.
        let mut q = vec![1.4, 0.05, 0.01];
        w.push_average(&mut q, 2, grid, 0.1);
        assert!((q[0] - 1.3).abs() < 1e-12, "{q:?}");
        assert_eq!(q[1..], [0.05, 0.01]);
        // A new slant-range grid starts afresh.
        let mut q = vec![2.0, 2.0, 2.0];
        w.push_average(&mut q, 3, (0.0, 0.2), 0.1);
        assert_eq!(q, vec![2.0; 3]);
    }

    #[test]
    fn a_miss_beyond_the_expected_relief_is_not_trusted_as_gain_unless_a_plane_is_determined() {
        assert_eq!(relief_tail(0.0, 0.04, 0.0), 1.0);
        // One relief σ off: half the weight; three: a tenth.
        assert!((relief_tail(0.2, 0.04, 0.0) - 0.5).abs() < 1e-12);
        assert!((relief_tail(-0.6, 0.04, 0.0) - 0.1).abs() < 1e-12);
        // A determined plane keeps the fit.
        assert_eq!(relief_tail(0.6, 0.04, 1.0), 1.0);
        assert!((relief_tail(0.6, 0.04, 0.5) - 0.55).abs() < 1e-12);
        // Nothing to weigh by: the fit stands.
        assert_eq!(relief_tail(f64::NAN, 0.04, 0.0), 1.0);
        assert_eq!(relief_tail(0.3, 0.0, 0.0), 1.0);
        assert_eq!(
            relief_tail(0.3, 0.04, f64::NAN),
            relief_tail(0.3, 0.04, 0.0)
        );
    }

    #[test]
    fn the_dvl_curvature_is_zero_on_any_plane_and_the_quadratic_s_on_a_crest() {
        let anchor = |side, ground_range: f64, depth: f64| Anchor {
            side,
            ground_range,
            depth,
            std: 0.05,
        };
        // z(x) = 10 + c·x + κx²/2 across (port at x = −b_p), linear along the track: the fore
        // and aft beams at z(0) + and − the along-track drop, which cancels.
        for (c, k) in [
            (0.0, 0.0),
            (0.47, 0.0),
            (-0.2, 0.0),
            (0.2, 0.03),
            (0.0, -0.01),
        ] {
            let z = |x: f64| 10.0 + c * x + 0.5 * k * x * x;
            let (bp, bq) = (3.9, 5.6);
            let (p, q) = (
                anchor(Side::Port, bp, z(-bp)),
                anchor(Side::Starboard, bq, z(bq)),
            );
            let (fore, aft) = (z(0.0) - 0.3, z(0.0) + 0.3);
            let mean4 = (p.depth + q.depth + fore + aft) / 4.0;
            let got = cross_curvature(&p, &q, mean4);
            assert!((got - k).abs() < 1e-12, "c {c} κ {k}: {got}");
        }
        let p = anchor(Side::Port, 0.0, 10.0);
        assert!(cross_curvature(&p, &p, 10.0).is_nan());
    }

    #[test]
    fn the_bridge_between_two_footprints_is_certain_at_them_and_brownian_far_apart() {
        let p = prior(0.04, 2.0);
        assert_eq!(bridge_var(p, 0.0, 4.0), 0.0);
        assert!(bridge_var(p, 1e-9, 4.0) < 1e-9);
        assert!((bridge_var(p, 1.5, 3.0) - bridge_var(p, 3.0, 1.5)).abs() < 1e-12);
        // Far apart against L the relief is a random walk of diffusion 2σ²L: a Brownian
        // bridge, variance 2σ²L·p·q/(p+q).
        let (a, b) = (400.0, 600.0);
        let want = 2.0 * 0.04 * 2.0 * a * b / (a + b);
        assert!((bridge_var(p, a, b) / want - 1.0).abs() < 0.01);
        // Well inside L the slope hardly changes between the footprints: the straight line
        // is nearly right (an order below the random walk's figure).
        let near = bridge_var(p, 0.2, 0.2);
        assert!(near > 0.0 && near < 0.1 * 2.0 * 0.04 * 2.0 * 0.1, "{near}");
        // Bad geometry gives nothing rather than a NaN.
        assert_eq!(bridge_var(p, f64::NAN, 1.0), 0.0);
        assert_eq!(bridge_var(p, 1.0, f64::INFINITY), 0.0);
    }
}

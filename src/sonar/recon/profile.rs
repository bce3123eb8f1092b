//! Per-ping inversion: shading ratios smoothed against speckle, the shading noise, the
//! profile integrated outward from the nadir anchor (with DVL-anchor gain calibration), the
//! noise variance of each point, and georeferencing into the local frame.

use super::geometry::{slope_from_shading, step_to_range};
use super::{fuse, Anchor, PingGeom, ProfPt, Reconstructor, Side};
use crate::nav::Pose;
use crate::points::DepthPoint;
use crate::sonar::Ping;

/// Largest relative reflectivity offset the along-track normalisation divides out.
const ALBEDO_MAX: f64 = 0.25;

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
        let var0 = self.cfg.anchor_std.powi(2);
        let growth = self.cfg.noise_growth;
        let shadow_var = self.cfg.shadow_std.powi(2);
        let tan_max2 = self.cfg.max_slope_deg.to_radians().tan().powi(2);
        let pos_var = if pose.pos_std.is_finite() {
            pose.pos_std * pose.pos_std
        } else {
            0.0
        };
        // The nadir point itself.
        out.push(DepthPoint {
            x: g.sx + g.v0 * g.sin_p * g.fwd.0,
            y: g.sy + g.v0 * g.sin_p * g.fwd.1,
            depth: g.sz + g.v0 * g.cos_p,
            noise_var: Some(var0),
            t: Some(t),
        });
        self.stats.points += 1;
        // What this ping adds to the relief statistics, then the prior for its profiles.
        let foot = |side: Side| {
            anchors
                .iter()
                .filter(|a| a.side == side && a.ground_range > 0.0 && a.depth.is_finite())
                .min_by(|a, b| a.ground_range.total_cmp(&b.ground_range))
        };
        let cross = match (foot(Side::Port), foot(Side::Starboard)) {
            (Some(p), Some(q)) => {
                let base = p.ground_range + q.ground_range;
                Some(((q.depth - p.depth) / base, base))
            }
            _ => None,
        };
        self.relief.push(g.sx, g.sy, g.sz + g.v0 * g.cos_p, cross);
        self.dvl_seen |= !anchors.is_empty();
        let prior = self.relief_prior();
        self.cur_prior = prior;
        for si in 0..2 {
            self.smooth_shading(si, g);
        }
        for side in [Side::Port, Side::Starboard] {
            let si = side as usize;
            let s = side.sign();
            let mine = || {
                anchors.iter().filter(move |a| {
                    a.side == side && a.ground_range > 0.0 && a.depth.is_finite() && a.std > 0.0
                })
            };
            // With an anchor beside the track, calibrate this ping's gain on this side so
            // the profile passes through the farthest one (a gain error bends the whole
            // profile, most near nadir, so a straight-line correction would not do), then
            // take out what is left at each anchor with a piecewise-linear correction.
            let mut gain = 1.0;
            if let Some(far) = mine().max_by(|a, b| a.ground_range.total_cmp(&b.ground_range)) {
                // The first (linearised) pass only: its depth is monotonic in the gain.
                let miss = |me: &mut Self, gain: f64| {
                    me.integrate_pass(si, g, gain, false);
                    me.profile_depth_at(g, far.ground_range)
                        .map(|z| z - far.depth)
                };
                // Depth at the anchor rises with the gain: bisect on log(gain).
                let (mut lo, mut hi) = (0.5f64.ln(), 2.0f64.ln());
                if let (Some(m_lo), Some(m_hi)) = (miss(self, lo.exp()), miss(self, hi.exp())) {
                    if m_lo < 0.0 && m_hi > 0.0 {
                        for _ in 0..14 {
                            let mid = 0.5 * (lo + hi);
                            match miss(self, mid.exp()) {
                                Some(m) if m < 0.0 => lo = mid,
                                Some(_) => hi = mid,
                                None => break,
                            }
                        }
                        gain = (0.5 * (lo + hi)).exp();
                    }
                }
            }
            self.integrate(si, g, gain, true);
            // Fuse: shading slopes + nadir + this side's anchors + the relief prior.
            let z0 = g.sz + g.v0 * g.cos_p;
            self.obs.clear();
            self.obs.extend(self.prof.iter().map(|p| fuse::Obs {
                u: p.u,
                slope: p.slope,
                slope_var: p.slope_var,
                z: f64::NAN,
                z_var: f64::NAN,
            }));
            let n_anchors = self.place_anchors(anchors, side, z0);
            self.stats.anchors_used += n_anchors;
            self.smoother.run(&self.obs, prior, var0, &mut self.fused);
            // Not iterated: placing the samples on the fused profile and re-reading their
            // slopes at the depression seen there (as tried on the way to issue 12) helps
            // steep planes but is a positive feedback on relief (a point too high looks more
            // grazing and reads as a steeper rise): on the simulator's paper site and ridge it
            // ran 1.3-2x worse than the flat guess, and it cost 4 smoother runs a side.
            // Without DVL anchors nothing absolute beside the track checks the fusion's
            // relief prior: a narrow one shrinks clean shading toward flat, a wide one lets
            // texture read as a regional slope pull even the near range off (the Iver2 log).
            // There the points follow the shading-only profile (its own Wiener shrink per
            // sample) and the fusion, with the wide `regional_slope_no_dvl_deg` prior, says
            // only how uncertain they are.
            let fused_depth = self.dvl_seen;
            for ((p, o), &(dz, zvar)) in self
                .prof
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
                let mut var = zvar + pos_var * slope2 + (growth * u).powi(2);
                if p.after_shadow {
                    var += shadow_var;
                }
                out.push(DepthPoint {
                    x: g.sx + s * u * g.stbd.0 + v * g.sin_p * g.fwd.0,
                    y: g.sy + s * u * g.stbd.1 + v * g.sin_p * g.fwd.1,
                    depth: g.sz + v * g.cos_p,
                    noise_var: Some(var),
                    t: Some(t),
                });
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

    /// Depth of the current profile at ground range `u`, linearly interpolated.
    fn profile_depth_at(&self, g: &PingGeom, u: f64) -> Option<f64> {
        let j = self.prof.partition_point(|p| p.u < u);
        if j == 0 || j >= self.prof.len() {
            return None;
        }
        let (p, q) = (self.prof[j - 1], self.prof[j]);
        let f = (u - p.u) / (q.u - p.u).max(1e-9);
        Some(g.sz + (p.v + (q.v - p.v) * f) * g.cos_p)
    }

    /// Integrate side `si` outward from the nadir anchor into `self.prof`, the shading
    /// divided by `gain`. `count`: record sample statistics (the final pass only).
    fn integrate(&mut self, si: usize, g: &PingGeom, gain: f64, count: bool) {
        self.integrate_pass(si, g, gain, count);
    }

    /// Smooth side `si` along range against speckle, as the ratio `q` of intensity to its
    /// flat-bed prediction (nearly constant, so a moving mean does not bend it the way it
    /// would bend the steep raw intensity near nadir); `self.sm` = smoothed q × prediction.
    fn smooth_shading(&mut self, si: usize, g: &PingGeom) {
        let s = if si == 0 { -1.0 } else { 1.0 };
        let ti = self.table_of(si);
        let (pat, rgain) = (&self.patterns[ti], &self.gains[ti]);
        self.qbuf.clear();
        self.pred.clear();
        for (k, &i) in self.dec[si].iter().enumerate() {
            let r = g.r0 + (k as f64 + 0.5) * g.dr;
            let sin_b = g.v0 / r;
            let pred = if r > g.wc_end[si] && sin_b < 1.0 {
                pat.value(g.key(s, sin_b))
                    .filter(|p| *p > 0.0)
                    .map(|p| p * rgain.value(r) * sin_b * g.cos_p)
                    .unwrap_or(f64::NAN)
            } else {
                f64::NAN
            };
            self.pred.push(pred);
            self.qbuf.push(i as f64 / pred);
        }
        self.estimate_shading_noise(si);
        self.normalise_albedo(si, g);
        smooth_f64(
            &self.qbuf,
            self.cfg.smooth_samples / 2,
            &mut self.prefix,
            &mut self.tbar,
        );
        self.sm[si].clear();
        for (k, &i) in self.dec[si].iter().enumerate() {
            let (p, q) = (self.pred[k], self.tbar[k]);
            self.sm[si].push(if p.is_finite() && q.is_finite() && i.is_finite() {
                (q * p) as f32
            } else {
                i
            });
        }
    }

    /// Divide the ratios `self.qbuf` of side `si` by (a fraction of) their along-track mean
    /// at the same range over the last `albedo_window_pings`: slow reflectivity variation
    /// seen the same way ping after ping is albedo, not a slope (the learned pattern only
    /// takes out the mean over the whole record, shared by both sides).
    fn normalise_albedo(&mut self, si: usize, g: &PingGeom) {
        let (r0, dr, v0) = (g.r0, g.dr, g.v0);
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
                let r = r0 + (k as f64 + 0.5) * dr;
                let f = (hp * (1.0 - (v0 / r).min(1.0))).min(1.0);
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

    fn integrate_pass(&mut self, si: usize, g: &PingGeom, gain: f64, count: bool) {
        let cfg = &self.cfg;
        let s = if si == 0 { -1.0 } else { 1.0 };
        let ti = self.table_of(si);
        let (pat, rgain) = (&self.patterns[ti], &self.gains[ti]);
        let floor = cfg.pattern_floor * pat.peak();
        let sin_cone = cfg.nadir_cone_deg.to_radians().sin();
        let tan_max = cfg.max_slope_deg.to_radians().tan();
        let max_u = if cfg.max_ground_range > 0.0 {
            cfg.max_ground_range
        } else {
            f64::INFINITY
        };
        let (mut water, mut shadow, mut beyond) = (0u64, 0u64, 0u64);
        self.prof.clear();
        let (mut u, mut v) = (0.0f64, g.v0);
        let (mut sa, mut ca) = (0.0f64, 1.0f64);
        let mut after_shadow = false;
        let prior_var = cfg.slope_prior_deg.to_radians().tan().powi(2);
        let qnoise = if self.qnoise[si].is_finite() {
            self.qnoise[si]
        } else {
            0.0
        };
        let corr = cfg.smooth_samples as f64;
        // Reflectivity error coherent over `albedo_length`: as white noise per sample, its
        // variance times 2L/Δu.
        let albedo_var = cfg.albedo_std * cfg.albedo_std;
        let albedo_white = albedo_var * 2.0 * cfg.albedo_length;
        let feedback = cfg.depression_feedback;
        let relief = self.cur_prior;
        // Running mean of the slope over ~2 m: the even non-linear term of the inversion.
        let keep_t = (-g.dr / 2.0).exp();
        let mut t_smooth = 0.0f64;
        let dec = &self.sm[si];
        for (k, &i) in dec.iter().enumerate() {
            let r = g.r0 + (k as f64 + 0.5) * g.dr;
            if r <= g.v0 {
                water += 1;
                continue;
            }
            // Depression of this sample's bed point, from the depth reached so far (the
            // beam pattern there matters as much as the slope), but held within
            // `depression_feedback` of the flat bed through the nadir anchor: the error of a
            // point too high makes it look more grazing, its shading then reads as an even
            // steeper rise, and on textured real beds that feedback runs away.
            let (va, vb) = (g.v0 * (1.0 - feedback), g.v0 * (1.0 + feedback));
            // max/min, not clamp: fuzzed geometry (a negative range start) must not panic.
            let v_ref = v.max(va.min(vb)).min(va.max(vb));
            let sin_b = (v_ref / r).min(1.0);
            let cos_b = (1.0 - sin_b * sin_b).sqrt();
            let mut lit = r > g.wc_end[si];
            if !lit {
                water += 1;
            }
            let (mut m_slope, mut m_var, mut m_tan2) = (f64::NAN, f64::NAN, 0.0f64);
            let mut m_model = 0.0f64;
            if sin_b >= sin_cone {
                // Near nadir: shading cannot tell slopes apart; continue flat.
                (sa, ca) = (0.0, 1.0);
            } else if !i.is_finite() {
                lit = false; // keep the last slope across a missing sample
            } else {
                if let Some(phi) = pat.value(g.key(s, sin_b)).filter(|&p| p > floor && p > 0.0) {
                    let c = i as f64 / (phi * gain * rgain.value(r));
                    let c_flat = sin_b * g.cos_p;
                    if c < cfg.shadow_ratio * c_flat {
                        // Shadow: the bed is hidden below the grazing ray.
                        (sa, ca) = (-sin_b, cos_b);
                        if lit {
                            shadow += 1;
                        }
                        lit = false;
                        after_shadow = true;
                    } else {
                        let tan_b = sin_b / cos_b.max(1e-9);
                        // Steepest facing slope: α ≤ 88° − β.
                        let tan_face = face_limit(tan_b);
                        // Shrink toward flat by the Wiener factor: the shading noise in
                        // tan α is σq·tan β, ruinous near nadir, mild far out.
                        let (pv, nv) = (prior_var, (qnoise + albedo_var) * tan_b * tan_b);
                        let wf = pv / (pv + nv);
                        let t_raw = slope_from_shading(
                            c / c_flat,
                            tan_b,
                            g.cos_p,
                            t_smooth,
                            -tan_max,
                            tan_max.min(tan_face),
                        );
                        let t = wf * t_raw;
                        // For the fusion: the raw slope (it has its own prior) and its noise
                        // (white speckle over the smoothing window, coherent reflectivity);
                        // the white-equivalent of the latter needs the ground step, below.
                        m_slope = -t_raw;
                        m_var = qnoise * corr * tan_b * tan_b;
                        m_tan2 = tan_b * tan_b;
                        // Model error: the sample was inverted at the depression of
                        // `v_ref`, the bed may lie elsewhere by δv — the profile's own
                        // departure beyond the feedback bound, and the local relief the
                        // prior expects at this range — and a depression error δv reads as
                        // a slope error of about (1 + γ)·δv/u: 1 from cos θ ≈ sin β, γ the
                        // learned pattern's log-slope in sin β (the same error a point too
                        // high feeds back, see `depression_feedback`).
                        let gam = pat.log_slope(g.key(s, sin_b)).clamp(-3.0, 3.0);
                        let uu = u.max(g.dr);
                        let dv2 = (v - v_ref).powi(2) + 2.0 * relief.slope_var * relief.length * uu;
                        m_model = (1.0 + gam).powi(2) * dv2 / (uu * uu);
                        t_smooth = keep_t * t_smooth + (1.0 - keep_t) * t;
                        ca = 1.0 / (1.0 + t * t).sqrt();
                        sa = t * ca;
                    }
                } // else a beam null: keep the last slope
            }
            let u_before = u;
            (u, v) = step_to_range(u, v, sa, ca, r);
            if u > max_u {
                beyond += (dec.len() - k) as u64;
                break;
            }
            let nq = qnoise * corr + albedo_white / (u - u_before).max(0.02);
            if m_var.is_finite() {
                // The model error follows the bed's height off `v_ref`, which changes
                // slowly: coherent over a quarter of the range (at least the relief's
                // correlation length), as white noise its variance times 2·Lc/Δu. (Half
                // the range did better on the terrain set but took the simulator paper
                // site's whole-swath RMSE from 1.90 to 2.00 m, its bound.)
                let white = 2.0 * relief.length.max(0.25 * u) / (u - u_before).max(0.02);
                m_var = nq * m_tan2 + m_model * white;
            }
            self.prof.push(ProfPt {
                u,
                v,
                tan_a: sa / ca.max(1e-6),
                lit,
                after_shadow,
                slope: m_slope,
                slope_var: m_var,
            });
        }
        if count {
            self.stats.samples_water_column += water;
            self.stats.samples_shadow += shadow;
            self.stats.samples_beyond_range += beyond;
        }
    }
}

/// Steepest slope that can face a sonar seen at depression `tan β`: α ≤ 88° − β.
fn face_limit(tan_b: f64) -> f64 {
    // tan 88°.
    const T88: f64 = 28.636_253_282_915_604;
    (T88 - tan_b) / (1.0 + T88 * tan_b)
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

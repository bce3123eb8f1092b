//! The profile integrated outward from the nadir anchor, one side at a time or both sides
//! in lock step.
//!
//! Why in lock step: each sample's depression depends on the depth the previous one
//! reached, so one side's pass is a chain of dependent square roots and divisions that
//! leaves the core mostly waiting. The two sides are independent; stepping both in one loop
//! lets the core overlap the two chains. Each side's arithmetic is exactly the single-side
//! pass's (same operations, same order), so the output is bit for bit the same.
//!
//! Within a step the chain from one depth to the next is kept short: the slope is carried
//! as `tan α` (the step to the next range circle then takes one square root and one
//! division), `1/r` comes from the ping's range grid, and what only the fusion or the
//! variances need (divisions by the ground step) is worked out beside the chain, over one
//! common denominator each.

use super::fuse::ReliefPrior;
use super::geometry::{slope_from_shading, step_to_range};
use super::pattern::BeamPattern;
use super::{PingGeom, ProfPt, Reconstructor};

/// One side's pass: its constants and the state carried from sample to sample.
struct Pass<'a> {
    g: PingGeom,
    dec: &'a [f32],
    /// Per sample: slant range and its reciprocal.
    ranges: &'a [(f64, f64)],
    pat: &'a BeamPattern,
    /// Per sample: the range gain.
    rg: &'a [f64],
    /// Side sign (−1 port, +1 starboard) and where its water column ends.
    s: f64,
    wc_end: f64,
    /// The shading gain times cos p (what a sample's ratio is divided by besides the
    /// pattern, range gain and sin β).
    gain_cos_p: f64,
    floor: f64,
    sin_cone: f64,
    /// Weight of the depression term of the slopes given to the fusion (see `step`).
    depression_term: f64,
    /// The profile goes to the fusion (the final pass), which needs each slope's noise and
    /// depression term; a calibration pass needs only the depths.
    fusion: bool,
    tan_max: f64,
    /// Depressions (as tan β) beyond which the facing limit is steeper than `tan_max`
    /// (`face_limit` is its own inverse): from here in the limit must be worked out.
    face_from: f64,
    max_u: f64,
    shadow_ratio: f64,
    prior_var: f64,
    qnoise: f64,
    corr: f64,
    /// The Wiener shrink weighs the slopes' model error too (no DVL anchor yet: see
    /// [`Pass::new`]).
    shrink_model: bool,
    albedo_var: f64,
    albedo_white: f64,
    /// Depression-feedback bounds of `v` (low, high).
    v_lo: f64,
    v_hi: f64,
    relief: ReliefPrior,
    /// Spread of the regional slope across the track (see `ReliefStats`).
    cross_var: f64,
    keep_t: f64,
    // State.
    /// `(1 + γ)²` of the last shading sample, and where shading was first used (NaN: not
    /// yet).
    gain2: f64,
    u_shading: f64,
    u: f64,
    v: f64,
    /// The slope carried from sample to sample, `tan α`.
    t: f64,
    t_smooth: f64,
    after_shadow: bool,
    water: u64,
    shadow: u64,
    beyond: u64,
    /// Beyond `max_u`: nothing more is integrated.
    done: bool,
}

impl<'a> Pass<'a> {
    fn new(r: &'a Reconstructor, si: usize, g: &PingGeom, gain: f64, fusion: bool) -> Self {
        let cfg = &r.cfg;
        let ti = r.table_of(si);
        let pat = &r.patterns[ti];
        let feedback = cfg.depression_feedback;
        let (va, vb) = (g.v0 * (1.0 - feedback), g.v0 * (1.0 + feedback));
        // Reflectivity error coherent over `albedo_length`: as white noise per sample, its
        // variance times 2L/Δu.
        let albedo_var = cfg.albedo_std * cfg.albedo_std;
        Pass {
            g: *g,
            dec: &r.sm[si],
            ranges: &r.ranges.at,
            pat,
            rg: &r.rg[si],
            s: if si == 0 { -1.0 } else { 1.0 },
            wc_end: g.wc_end[si],
            gain_cos_p: gain * g.cos_p,
            floor: cfg.pattern_floor * pat.peak(),
            sin_cone: cfg.nadir_cone_deg.to_radians().sin(),
            depression_term: r.depression_term,
            fusion,
            tan_max: cfg.max_slope_deg.to_radians().tan(),
            face_from: face_limit(cfg.max_slope_deg.to_radians().tan()),
            max_u: if cfg.max_ground_range > 0.0 {
                cfg.max_ground_range
            } else {
                f64::INFINITY
            },
            shadow_ratio: cfg.shadow_ratio,
            prior_var: cfg.slope_prior_deg.to_radians().tan().powi(2),
            qnoise: if r.qnoise[si].is_finite() {
                r.qnoise[si]
            } else {
                0.0
            },
            corr: cfg.smooth_samples as f64,
            // Without DVL anchors the points are this profile (see `invert`), not the
            // fusion's, so only the shrink can weigh the error the fusion would give each
            // slope besides its speckle: the model error of the depression it was inverted
            // at. With anchors the fusion weighs it, and this profile is the linearised
            // pass the gain is calibrated on: more shrink there is paid for with a steeper
            // gain on the fusion's unshrunk slopes (recon9a: the model error in this shrink
            // with anchors too took plane-15's 20–30 m bias from +0.19 to +0.29 m, past its
            // bound, and mixed from 0.63 to 0.66 × the flat guess; a threefold speckle noise
            // in the calibration passes alone, plane-15's to +0.56 m).
            shrink_model: !r.dvl_seen,
            albedo_var,
            albedo_white: albedo_var * 2.0 * cfg.albedo_length,
            // max/min, not clamp: fuzzed geometry (a negative range start) must not panic.
            v_lo: va.min(vb),
            v_hi: va.max(vb),
            relief: r.cur_prior,
            cross_var: r.relief.cross_regional_var(),
            // Running mean of the slope over ~2 m: the even non-linear term of the inversion.
            keep_t: (-g.dr / 2.0).exp(),
            gain2: 1.0,
            u_shading: f64::NAN,
            u: 0.0,
            v: g.v0,
            t: 0.0,
            t_smooth: 0.0,
            after_shadow: false,
            water: 0,
            shadow: 0,
            beyond: 0,
            done: false,
        }
    }

    /// Integrate sample `k` (samples are taken in order) onto `prof`.
    #[inline(always)]
    fn step(&mut self, k: usize, prof: &mut Vec<ProfPt>) {
        let g = &self.g;
        let i = self.dec[k];
        let (r, inv_r) = self.ranges[k];
        if r <= g.v0 {
            self.water += 1;
            return;
        }
        let (u, v) = (self.u, self.v);
        // Depression of this sample's bed point, from the depth reached so far (the beam
        // pattern there matters as much as the slope), but held within `depression_feedback`
        // of the flat bed through the nadir anchor: the error of a point too high makes it
        // look more grazing, its shading then reads as an even steeper rise, and on textured
        // real beds that feedback runs away.
        let v_ref = v.max(self.v_lo).min(self.v_hi);
        let sin_b = (v_ref * inv_r).min(1.0);
        let cos_b = (1.0 - sin_b * sin_b).sqrt();
        let mut lit = r > self.wc_end;
        if !lit {
            self.water += 1;
        }
        let (mut m_slope, mut m_tan2) = (f64::NAN, 0.0f64);
        let mut m_z = 0.0f64;
        // The model error's numerator (see below) and the squared ground range it is over.
        let (mut m_model, mut uu2) = (0.0f64, 1.0f64);
        if sin_b >= self.sin_cone {
            // Near nadir: shading cannot tell slopes apart; continue flat.
            self.t = 0.0;
        } else if !i.is_finite() {
            lit = false; // keep the last slope across a missing sample
        } else {
            let key = g.key_cs(self.s, sin_b, cos_b);
            if let Some(phi) = self.pat.value(key).filter(|&p| p > self.floor && p > 0.0) {
                // The shading ratio to a flat bed's, cos θ / (sin β·cos p).
                let q = i as f64 / (phi * sin_b * self.gain_cos_p * self.rg[k]);
                let tan_b = sin_b / cos_b.max(1e-9);
                if q < self.shadow_ratio {
                    // Shadow: the bed is hidden below the grazing ray.
                    self.t = -tan_b;
                    if lit {
                        self.shadow += 1;
                    }
                    lit = false;
                    self.after_shadow = true;
                } else {
                    // Steepest facing slope: α ≤ 88° − β.
                    let tan_hi = if tan_b > self.face_from {
                        self.tan_max.min(face_limit(tan_b))
                    } else {
                        self.tan_max
                    };
                    // Model error: the sample was inverted at the depression of `v_ref`,
                    // the bed may lie elsewhere by δv — the profile's own departure beyond
                    // the feedback bound, and the local relief the prior expects at this
                    // range — and a depression error δv reads as a slope error of about
                    // (1 + γ)·δv/u: 1 from cos θ ≈ sin β, γ the learned pattern's log-slope
                    // in sin β (the same error a point too high feeds back, see
                    // `depression_feedback`). Kept as the numerator (1 + γ)²·δv² over u²,
                    // so the shrink and the fusion's variance each take one division.
                    let gam = self.pat.log_slope(key).clamp(-3.0, 3.0);
                    let uu = u.max(g.dr);
                    uu2 = uu * uu;
                    let dv2 =
                        (v - v_ref).powi(2) + 2.0 * self.relief.slope_var * self.relief.length * uu;
                    self.gain2 = (1.0 + gam).powi(2);
                    m_model = self.gain2 * dv2;
                    m_tan2 = tan_b * tan_b;
                    // Shrink toward flat by the Wiener factor pv / (pv + nv): the shading
                    // noise in tan α is σq·tan β, ruinous near nadir, mild far out (and,
                    // without anchors, the model error on top), all over u².
                    let model = if self.shrink_model { m_model } else { 0.0 };
                    let pv = self.prior_var;
                    let nv_u2 = (self.qnoise + self.albedo_var) * m_tan2 * uu2 + model;
                    let wf = pv * uu2 / (pv * uu2 + nv_u2);
                    let t_raw =
                        slope_from_shading(q, tan_b, g.cos_p, self.t_smooth, -self.tan_max, tan_hi);
                    let t = wf * t_raw;
                    // For the fusion: the raw slope (it has its own prior); its noise is
                    // worked out after the step, which it needs.
                    m_slope = -t_raw;
                    // The slope was read at the depression of `v_ref`; a bed `δv` deeper
                    // reads (1 + γ)·δv/u flatter (the model error above, as an angle;
                    // × sec²α in tan α). Clamped (`depression_feedback`), `v_ref` holds a
                    // tilted plane's far range near the flat bed through nadir, and every
                    // slope there reads the tilt away (plane-25: 2° for 25° at 25 m). The
                    // fusion, which knows the depth better (the DVL's tilt, held rigid across
                    // the swath where it is determined), is told so: the slope it gets is
                    // `s + g − a·(z − z_ref)`, a row `[−a, 1, 1]` of its state. This leaves
                    // the tilt itself (z ∝ u) to the anchors and the regional prior, as it
                    // should (a plane's shading `cos θ = d⊥/r` does not show its tilt), so
                    // it is weighed by how far the DVL has determined the tilt: elsewhere
                    // nothing pins that direction (everywhere, the simulator's paper site
                    // went from 1.68 to 2.06 m at 10–20 m).
                    if self.fusion && self.depression_term > 0.0 {
                        let a = self.depression_term * (1.0 + gam) * (1.0 + t_raw * t_raw) / uu;
                        m_slope -= a * (v_ref - g.v0);
                        m_z = -a / g.cos_p;
                    }
                    if self.u_shading.is_nan() {
                        self.u_shading = u;
                    }
                    self.t_smooth = self.keep_t * self.t_smooth + (1.0 - self.keep_t) * t;
                    self.t = t;
                }
            } // else a beam null: keep the last slope
        }
        let u_before = u;
        let (u, v) = step_to_range(u, v, self.t, r);
        (self.u, self.v) = (u, v);
        if u > self.max_u {
            self.beyond += (self.dec.len() - k) as u64;
            self.done = true;
            return;
        }
        let m_var = if self.fusion && m_slope.is_finite() {
            // The slope's noise: white speckle over the smoothing window, and as white
            // noise per ground step `du` the coherent reflectivity error (its variance
            // times 2L/du) and the model error. The model error follows the bed's height
            // off `v_ref`, which changes slowly: coherent over a quarter of the range (at
            // least the relief's correlation length), its variance times 2·Lc/du. (Half
            // the range did better on the terrain set but took the simulator paper site's
            // whole-swath RMSE from 1.90 to 2.00 m, its bound.) Over the common
            // denominator u²·du.
            let du = (u - u_before).max(0.02);
            let lc2 = 2.0 * self.relief.length.max(0.25 * u);
            self.qnoise * self.corr * m_tan2
                + (self.albedo_white * m_tan2 * uu2 + lc2 * m_model) / (uu2 * du)
        } else {
            f64::NAN
        };
        // A cross-track tilt of the bed puts it `c·u` off the depression the samples were
        // inverted at, a slope error of (1 + γ)·c integrated from where shading took over:
        // not in the fusion's slope noise (on beds whose tilt changes within the swath, the
        // simulator's paper site, leaning on the anchors' regional slope instead did worse),
        // but in the points' variance.
        let du = if self.u_shading.is_nan() {
            0.0
        } else {
            u - self.u_shading
        };
        prof.push(ProfPt {
            u,
            v,
            tilt_var: self.gain2 * self.cross_var * du * du,
            tan_a: self.t,
            lit,
            after_shadow: self.after_shadow,
            slope: m_slope,
            slope_var: m_var,
            slope_z: m_z,
        });
    }
}

impl Reconstructor {
    /// A gain calibration pass: integrate side `si` outward from the nadir anchor into
    /// `self.prof[si]`, the shading divided by `gain`. Only its depths are read (the slopes'
    /// noise and depression term, which the fusion of the final pass needs, are not worked
    /// out), and its samples are not counted in the statistics.
    pub(super) fn calibration_pass(&mut self, si: usize, g: &PingGeom, gain: f64) {
        let mut prof = std::mem::take(&mut self.prof[si]);
        prof.clear();
        let mut p = Pass::new(self, si, g, gain, false);
        for k in 0..p.dec.len() {
            p.step(k, &mut prof);
            if p.done {
                break;
            }
        }
        self.prof[si] = prof;
    }

    /// Both sides' final passes in lock step (see the module note), with `gains[si]`;
    /// records the sample statistics.
    pub(super) fn integrate_both(&mut self, g: &PingGeom, gains: [f64; 2]) {
        let [mut p0, mut p1] = std::mem::take(&mut self.prof);
        p0.clear();
        p1.clear();
        let (mut a, mut b) = (
            Pass::new(self, 0, g, gains[0], true),
            Pass::new(self, 1, g, gains[1], true),
        );
        let n = a.dec.len().max(b.dec.len());
        for k in 0..n {
            if !a.done && k < a.dec.len() {
                a.step(k, &mut p0);
            }
            if !b.done && k < b.dec.len() {
                b.step(k, &mut p1);
            }
        }
        let (ca, cb) = ((a.water, a.shadow, a.beyond), (b.water, b.shadow, b.beyond));
        for (water, shadow, beyond) in [ca, cb] {
            self.stats.samples_water_column += water;
            self.stats.samples_shadow += shadow;
            self.stats.samples_beyond_range += beyond;
        }
        self.prof = [p0, p1];
    }
}

/// Steepest slope that can face a sonar seen at depression `tan β`: α ≤ 88° − β.
fn face_limit(tan_b: f64) -> f64 {
    // tan 88°.
    const T88: f64 = 28.636_253_282_915_604;
    (T88 - tan_b) / (1.0 + T88 * tan_b)
}

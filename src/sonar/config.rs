//! The `[recon]` section of `config/bathyplan.toml`: shape-from-shading and dead-reckoning
//! settings.

use serde::{Deserialize, Serialize};

use crate::nav::TrackConfig;

/// Settings of the `[recon]` section; every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReconConfig {
    /// Sonar transducers relative to the navigation reference, body frame
    /// `[forward, starboard, down]`, metres.
    pub lever_arm: [f64; 3],
    /// Samples averaged into one (1 = full resolution), at most. 8 turns 1024 samples into
    /// 128 of ~23 cm at 30 m range (far finer than any map cell) and cuts speckle noise by ~3.
    pub decimate: usize,
    /// ...but a side is never decimated below this many samples (a 200-sample `.81S` side
    /// stays at full resolution instead of 25 bins of 1.2 m).
    pub min_decimated_samples: usize,
    /// Decimated samples averaged (centred window) before the shading is inverted; against
    /// speckle, whose noise would otherwise bias slopes (the inversion is convex).
    pub smooth_samples: usize,
    /// Points farther than this horizontal range from the track are not output, m (0 = the
    /// whole swath here; `Config::recon_resolved` makes 0 the planner's `swath_max`).
    pub max_ground_range: f64,
    /// Samples nearer than this slant range are transmit ringing, never bed, m.
    pub blanking_range: f64,
    /// Depression angles steeper than this (near nadir) are too ill-conditioned for shading
    /// (cos θ ≈ 1 whatever the slope): the bed continues flat from the nadir anchor, degrees.
    pub nadir_cone_deg: f64,
    /// Prior spread (1σ) of bed slopes, degrees: the shading-derived slope is shrunk toward
    /// flat by `prior / (prior + noise)`, the noise of the shading ratio (measured from the
    /// data) times tan β — strong near nadir, weak far out; before any DVL anchor, plus the
    /// slope's model error from the depression it was inverted at (as the fusion weighs it).
    pub slope_prior_deg: f64,
    /// The depression at which a sample is inverted follows the profile being integrated,
    /// but only within this fraction of the nadir-anchor depth of the flat bed (bounded
    /// feedback: unbounded, texture on real beds makes profiles run away).
    pub depression_feedback: f64,
    /// Slopes are clamped to ± this, degrees.
    pub max_slope_deg: f64,
    /// A sample whose intensity is below this fraction of the flat-bed prediction is shadow:
    /// no point, and the profile follows the grazing ray across it.
    pub shadow_ratio: f64,
    /// Where the learned beam pattern is below this fraction of its peak the intensity says
    /// nothing about slope (beam nulls): the profile continues straight.
    pub pattern_floor: f64,
    /// The first bottom return is the nearest bed point: on a slope nearer than the one
    /// below (down to altitude × cos `max_slope_deg`), never farther; beyond that, give or
    /// take this plus `nadir_tolerance_frac` × altitude, the ping is dropped, m.
    pub nadir_tolerance: f64,
    /// Relative part of the nadir cross-check tolerance.
    pub nadir_tolerance_frac: f64,
    /// Learn a beam pattern per side (`true`), or one shared by both (`false`, default):
    /// with a shared pattern a cross-track slope shows as a left/right difference and is
    /// reconstructed; per side, each side's gain absorbs it (use only if the two channels'
    /// gains really differ).
    pub pattern_per_side: bool,
    /// Beam-pattern bins over depression angle 0–90°.
    pub pattern_bins: usize,
    /// Range bins of the learned range gain `G(r)` (what the sonar's TVG leaves over), m.
    pub pattern_range_bin: f64,
    /// Longest slant range the range gain covers, m (beyond it the last bin holds).
    pub pattern_max_range: f64,
    /// Pings learned (and held back) before the first points are produced.
    pub warmup_pings: usize,
    /// Memory of the online beam-pattern average, in pings (exponential forgetting), so the
    /// pattern follows gain changes during a long mission.
    pub pattern_memory_pings: f64,
    /// Memory (pings, exponential) of the per-side, per-range mean shading ratio: a bed's
    /// reflectivity varies slowly and, read as slope, tilts whole profiles (one side deeper,
    /// the other shallower); 0 turns the normalisation off.
    pub albedo_window_pings: f64,
    /// How much of that along-track mean is taken as reflectivity and divided out: this
    /// times `1 − sin β` (capped at all of it), so little near nadir, where the shading is
    /// well anchored, and most far out; the rest is left as slope (a slope that persists
    /// along track looks the same as albedo). 0–10.
    pub albedo_highpass: f64,
    /// Relative 1σ of the slow reflectivity variation (and beam-pattern error) that remains:
    /// a slope error coherent over `albedo_length` metres of the profile.
    pub albedo_std: f64,
    /// Correlation length of that reflectivity error along a profile, m.
    pub albedo_length: f64,
    /// Relief prior of the fusion (shading slopes weighed against how beds vary): the local
    /// relief slope's correlation length, m. Its spread and the regional slope's are learned
    /// from the nadir depths along the track and the DVL's cross-track slope.
    pub relief_length: f64,
    /// The least spread (1σ) of local relief slopes assumed, degrees (relief running along
    /// the track is invisible in its nadir depths).
    pub relief_min_slope_deg: f64,
    /// Memory of the relief statistics, in pings (exponential).
    pub relief_memory: f64,
    /// Along-track window over which each shading ratio is averaged with the preceding
    /// pings' at the same slant range, as a fraction of `relief_length` (0 = off; the ping
    /// count follows from the measured ping spacing, at most 16). Speckle and the DVL's
    /// range noise are independent ping to ping (pings are a fraction of a metre apart and
    /// see nearly the same bed), relief and reflectivity are not.
    pub cross_ping_window: f64,
    /// Spread (1σ) of the regional slope assumed before the track has shown it, degrees
    /// (`slope_prior_deg` is the local slopes' spread until then).
    pub regional_slope_deg: f64,
    /// The same without DVL anchors, when nothing but the shading ever measures the slope
    /// across the track, degrees: wide. Without anchors the points follow the shading-only
    /// profile, and the fusion with this prior gives only their variance.
    pub regional_slope_no_dvl_deg: f64,
    /// 1σ of the nadir anchor (altimeter + depth sensor), m.
    pub anchor_std: f64,
    /// Prior 1σ of a ping's log gain calibrated on a DVL anchor: the fitted gain is shrunk
    /// toward 1 by this against the local relief's share of the anchor's miss.
    pub gain_log_std: f64,
    /// What the survey has mapped well (nadir and points within `swath_memory_reach` of the
    /// track, with DVL anchors) is kept on a grid of this cell size, m, and anchors later
    /// passes whose far range crosses it; 0 = off.
    pub swath_memory_cell: f64,
    /// Ground range from the track within which points are kept for that, m.
    pub swath_memory_reach: f64,
    /// Extra growth of the 1σ depth error per metre of ground range (model error the
    /// fusion does not see), m/m.
    pub noise_growth: f64,
    /// The same without DVL anchors (the points follow the shading-only profile, which
    /// nothing absolute beside the track checks), m/m.
    pub noise_growth_no_dvl: f64,
    /// Extra 1σ (m) for points beyond a shadow, where the bed hidden in it is a guess.
    pub shadow_std: f64,
    /// 1σ of the horizontal position carried by sonar records (XTF nav), m; it enters a
    /// point's variance through the local slope.
    pub sonar_nav_std: f64,
    /// DVL beam angle from the vertical, degrees (RDI WorkHorse 20°, Water Linked A50 22.5°);
    /// a PD0 log's fixed leader overrides it (and the azimuths) when it states them.
    pub dvl_beam_angle_deg: f64,
    /// Azimuth of each DVL beam, degrees clockwise from the bow (beams 1–4). Beams more than
    /// 30° off the beam (athwartships) line give no cross-track anchor.
    pub dvl_beam_azimuth_deg: [f64; 4],
    /// 1σ of a DVL beam range, m.
    pub dvl_range_std: f64,
    /// Dead reckoning.
    pub nav: TrackConfig,
}

impl Default for ReconConfig {
    fn default() -> Self {
        ReconConfig {
            lever_arm: [0.0, 0.0, 0.0],
            decimate: 8,
            min_decimated_samples: 128,
            smooth_samples: 3,
            max_ground_range: 0.0,
            blanking_range: 0.5,
            nadir_cone_deg: 75.0,
            slope_prior_deg: 10.0,
            depression_feedback: 0.15,
            max_slope_deg: 40.0,
            shadow_ratio: 0.1,
            pattern_floor: 0.05,
            nadir_tolerance: 0.5,
            nadir_tolerance_frac: 0.15,
            pattern_per_side: false,
            pattern_bins: 90,
            pattern_range_bin: 1.0,
            pattern_max_range: 200.0,
            warmup_pings: 50,
            pattern_memory_pings: 2000.0,
            albedo_window_pings: 50.0,
            albedo_highpass: 1.0,
            albedo_std: 0.05,
            albedo_length: 10.0,
            relief_length: 2.0,
            relief_min_slope_deg: 1.0,
            relief_memory: 500.0,
            cross_ping_window: 0.5,
            regional_slope_deg: 3.0,
            regional_slope_no_dvl_deg: 10.0,
            anchor_std: 0.05,
            gain_log_std: 0.22,
            swath_memory_cell: 0.5,
            swath_memory_reach: 5.0,
            noise_growth: 0.01,
            noise_growth_no_dvl: 0.02,
            shadow_std: 0.3,
            sonar_nav_std: 2.0,
            dvl_beam_angle_deg: 20.0,
            dvl_beam_azimuth_deg: [90.0, 270.0, 0.0, 180.0],
            dvl_range_std: 0.05,
            nav: TrackConfig::default(),
        }
    }
}

impl ReconConfig {
    /// These settings delivering points no farther than `swath_max` (the swath a planner
    /// counts on): a reach of 0 (whole swath) or beyond it becomes `swath_max`.
    pub fn within_swath(mut self, swath_max: f64) -> Self {
        if self.max_ground_range <= 0.0 || self.max_ground_range > swath_max {
            self.max_ground_range = swath_max;
        }
        self
    }

    /// Check values that parse but make no sense; the error names the key (`recon.KEY`).
    pub fn validate(&self) -> Result<(), String> {
        let finite_ge0 = |v: f64, k: &str| crate::validate::non_negative(&format!("recon.{k}"), v);
        let positive = |v: f64, k: &str| crate::validate::positive(&format!("recon.{k}"), v);
        if self.lever_arm.iter().any(|v| !v.is_finite()) {
            return Err("recon.lever_arm must be three finite numbers".into());
        }
        if !(1..=64).contains(&self.decimate) {
            return Err(format!(
                "recon.decimate must be 1..=64 (got {})",
                self.decimate
            ));
        }
        if !(1..=100_000).contains(&self.min_decimated_samples) {
            return Err(format!(
                "recon.min_decimated_samples must be 1..=100000 (got {})",
                self.min_decimated_samples
            ));
        }
        if !(1..=255).contains(&self.smooth_samples) {
            return Err(format!(
                "recon.smooth_samples must be 1..=255 (got {})",
                self.smooth_samples
            ));
        }
        finite_ge0(self.max_ground_range, "max_ground_range")?;
        finite_ge0(self.blanking_range, "blanking_range")?;
        if !(self.nadir_cone_deg > 10.0 && self.nadir_cone_deg < 90.0) {
            return Err("recon.nadir_cone_deg must be in (10, 90)".into());
        }
        if !(self.slope_prior_deg > 0.0 && self.slope_prior_deg < 80.0) {
            return Err("recon.slope_prior_deg must be in (0, 80)".into());
        }
        if !(0.0..=0.9).contains(&self.depression_feedback) {
            return Err("recon.depression_feedback must be in [0, 0.9]".into());
        }
        if !(self.max_slope_deg > 0.0 && self.max_slope_deg < 80.0) {
            return Err("recon.max_slope_deg must be in (0, 80)".into());
        }
        if !(0.0..1.0).contains(&self.shadow_ratio) {
            return Err("recon.shadow_ratio must be in [0, 1)".into());
        }
        if !(0.0..1.0).contains(&self.pattern_floor) {
            return Err("recon.pattern_floor must be in [0, 1)".into());
        }
        finite_ge0(self.nadir_tolerance, "nadir_tolerance")?;
        finite_ge0(self.nadir_tolerance_frac, "nadir_tolerance_frac")?;
        if !(9..=900).contains(&self.pattern_bins) {
            return Err("recon.pattern_bins must be 9..=900".into());
        }
        positive(self.pattern_range_bin, "pattern_range_bin")?;
        if !(self.pattern_max_range >= self.pattern_range_bin
            && self.pattern_max_range / self.pattern_range_bin <= 100_000.0)
        {
            return Err(
                "recon.pattern_max_range must be >= pattern_range_bin and at most 100000 bins"
                    .into(),
            );
        }
        if self.warmup_pings == 0 || self.warmup_pings > 10_000 {
            return Err("recon.warmup_pings must be 1..=10000".into());
        }
        if !(self.pattern_memory_pings >= 1.0 && self.pattern_memory_pings.is_finite()) {
            return Err("recon.pattern_memory_pings must be a finite number >= 1".into());
        }
        if !(self.albedo_window_pings == 0.0
            || (self.albedo_window_pings >= 1.0 && self.albedo_window_pings <= 1e6))
        {
            return Err("recon.albedo_window_pings must be 0 or in [1, 1e6]".into());
        }
        if !(0.0..=10.0).contains(&self.albedo_highpass) {
            return Err("recon.albedo_highpass must be in [0, 10]".into());
        }
        if !(0.0..1.0).contains(&self.albedo_std) {
            return Err("recon.albedo_std must be in [0, 1)".into());
        }
        positive(self.albedo_length, "albedo_length")?;
        finite_ge0(self.swath_memory_cell, "swath_memory_cell")?;
        positive(self.gain_log_std, "gain_log_std")?;
        finite_ge0(self.swath_memory_reach, "swath_memory_reach")?;
        positive(self.relief_length, "relief_length")?;
        if !(0.0..=5.0).contains(&self.cross_ping_window) {
            return Err("recon.cross_ping_window must be in [0, 5]".into());
        }
        if !(self.relief_min_slope_deg > 0.0 && self.relief_min_slope_deg < 45.0) {
            return Err("recon.relief_min_slope_deg must be in (0, 45)".into());
        }
        if !(self.relief_memory >= 1.0 && self.relief_memory <= 1e7) {
            return Err("recon.relief_memory must be in [1, 1e7]".into());
        }
        if !(self.regional_slope_deg > 0.0 && self.regional_slope_deg < 45.0) {
            return Err("recon.regional_slope_deg must be in (0, 45)".into());
        }
        if !(self.regional_slope_no_dvl_deg > 0.0 && self.regional_slope_no_dvl_deg < 45.0) {
            return Err("recon.regional_slope_no_dvl_deg must be in (0, 45)".into());
        }
        positive(self.anchor_std, "anchor_std")?;
        finite_ge0(self.noise_growth, "noise_growth")?;
        finite_ge0(self.noise_growth_no_dvl, "noise_growth_no_dvl")?;
        finite_ge0(self.shadow_std, "shadow_std")?;
        finite_ge0(self.sonar_nav_std, "sonar_nav_std")?;
        if !(self.dvl_beam_angle_deg > 0.0 && self.dvl_beam_angle_deg < 60.0) {
            return Err("recon.dvl_beam_angle_deg must be in (0, 60)".into());
        }
        if self.dvl_beam_azimuth_deg.iter().any(|v| !v.is_finite()) {
            return Err("recon.dvl_beam_azimuth_deg must be four finite numbers".into());
        }
        positive(self.dvl_range_std, "dvl_range_std")?;
        self.nav.validate()
    }
}

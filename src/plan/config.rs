//! The `[plan]` section of `config/bathyplan.toml`: dive geometry, sonar swath, drop-off
//! model, budget, candidate lattice, operating area, vehicle timing, refinement and the exact
//! objective's fixed hyperparameters.

use serde::{Deserialize, Serialize};

/// Settings of the `[plan]` section; every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanConfig {
    /// Length of one dive (a straight transect), m.
    pub dive_length: f64,
    /// Nearest ground range the sidescan sees on each side (the nadir gap), m.
    pub swath_min: f64,
    /// Farthest ground range the sidescan sees on each side, m.
    pub swath_max: f64,
    /// Drop-off constant α of `V_n = V_0·exp(−n/α)`.
    pub alpha: f64,
    /// Number of dives to plan (the CLI's `--dives` overrides it).
    pub budget: usize,
    /// Candidate headings every this many degrees in [0, 180).
    pub heading_step_deg: f64,
    /// Candidate centres every this many metres across and along track.
    pub offset_spacing: f64,
    /// Operating area polygon `[[x, y], …]` in local metres; empty means the map's rectangle.
    pub area: Vec<[f64; 2]>,
    /// No-go polygons the track must not enter or cross.
    pub no_go: Vec<Vec<[f64; 2]>>,
    /// Vehicle speed through the water, m/s.
    pub speed: f64,
    /// Time per dive for turning, diving and surfacing, s.
    pub dive_overhead_s: f64,
    /// Start position `[x, y]`; absent means the vehicle starts at the first dive.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<[f64; 2]>,
    /// Refinement shift ε across and along track, m.
    pub refine_shift: f64,
    /// Refinement rotation ε, degrees.
    pub refine_rotate_deg: f64,
    /// Times ε is halved when no move helps, before refinement stops.
    pub refine_halvings: u32,
    /// Upper bound on refinement passes over the dives.
    pub refine_max_passes: usize,
    /// Wall-clock limit for refinement in the CLI, s.
    pub refine_time_limit_s: f64,
    /// Depth of the transects in exported missions, m (positive down).
    pub mission_depth: f64,
    /// Exact objective: GP length scales `[ℓx, ℓy]`, m.
    pub exact_length_scales: [f64; 2],
    /// Exact objective: observation noise standard deviation, m.
    pub exact_noise_std: f64,
    /// Exact objective: spacing of simulated soundings along and across the swath, m.
    pub exact_sample_spacing: f64,
}

impl Default for PlanConfig {
    fn default() -> Self {
        PlanConfig {
            dive_length: 100.0,
            swath_min: 2.0,
            swath_max: 20.0,
            alpha: 1.0,
            budget: 6,
            heading_step_deg: 15.0,
            offset_spacing: 10.0,
            area: Vec::new(),
            no_go: Vec::new(),
            speed: 1.0,
            dive_overhead_s: 120.0,
            start: None,
            refine_shift: 5.0,
            refine_rotate_deg: 5.0,
            refine_halvings: 2,
            refine_max_passes: 200,
            refine_time_limit_s: 5.0,
            mission_depth: 2.0,
            exact_length_scales: [15.0, 15.0],
            exact_noise_std: 0.2,
            exact_sample_spacing: 5.0,
        }
    }
}

fn positive(key: &str, v: f64) -> Result<(), String> {
    crate::validate::positive(&format!("plan.{key}"), v)
}

fn non_negative(key: &str, v: f64) -> Result<(), String> {
    crate::validate::non_negative(&format!("plan.{key}"), v)
}

fn polygon(key: &str, p: &[[f64; 2]]) -> Result<(), String> {
    if p.len() < 3 {
        return Err(format!(
            "plan.{key}: a polygon needs at least 3 vertices, got {}",
            p.len()
        ));
    }
    if !p.iter().flatten().all(|v| v.is_finite()) {
        return Err(format!("plan.{key}: vertices must be finite"));
    }
    if crate::plan::area::signed_area(p).abs() < 1e-9 {
        return Err(format!("plan.{key}: the polygon has no area"));
    }
    Ok(())
}

impl PlanConfig {
    /// Check values that parse but make no sense; the error names the key (`plan.KEY`).
    pub fn validate(&self) -> Result<(), String> {
        positive("dive_length", self.dive_length)?;
        non_negative("swath_min", self.swath_min)?;
        positive("swath_max", self.swath_max)?;
        if self.swath_max <= self.swath_min {
            return Err(format!(
                "plan.swath_max = {} must exceed plan.swath_min = {}",
                self.swath_max, self.swath_min
            ));
        }
        positive("alpha", self.alpha)?;
        positive("heading_step_deg", self.heading_step_deg)?;
        positive("offset_spacing", self.offset_spacing)?;
        if !self.area.is_empty() {
            polygon("area", &self.area)?;
        }
        for (k, p) in self.no_go.iter().enumerate() {
            polygon(&format!("no_go[{k}]"), p)?;
        }
        positive("speed", self.speed)?;
        non_negative("dive_overhead_s", self.dive_overhead_s)?;
        if let Some(s) = self.start {
            if !s.iter().all(|v| v.is_finite()) {
                return Err("plan.start: coordinates must be finite".into());
            }
        }
        positive("refine_shift", self.refine_shift)?;
        positive("refine_rotate_deg", self.refine_rotate_deg)?;
        non_negative("refine_time_limit_s", self.refine_time_limit_s)?;
        non_negative("mission_depth", self.mission_depth)?;
        positive("exact_length_scales[0]", self.exact_length_scales[0])?;
        positive("exact_length_scales[1]", self.exact_length_scales[1])?;
        positive("exact_noise_std", self.exact_noise_std)?;
        positive("exact_sample_spacing", self.exact_sample_spacing)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_bad_values_name_the_key() {
        PlanConfig::default().validate().unwrap();
        let c = PlanConfig {
            swath_min: 40.0,
            ..PlanConfig::default()
        };
        assert!(c.validate().unwrap_err().contains("plan.swath_max"));
        let c = PlanConfig {
            alpha: f64::NAN,
            ..PlanConfig::default()
        };
        assert!(c.validate().unwrap_err().contains("plan.alpha"));
        let c = PlanConfig {
            no_go: vec![vec![[0.0, 0.0], [1.0, 1.0]]],
            ..PlanConfig::default()
        };
        assert!(c.validate().unwrap_err().contains("plan.no_go[0]"));
    }
}

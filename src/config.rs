//! The configuration file (`config/bathyplan.toml`): TOML, unknown keys rejected, validated on
//! load. Every error names the file and the key; a missing file section means its defaults.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::InputError;

/// The whole configuration. Each section belongs to the module that uses it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// `[map]`: the Gaussian-process depth map.
    pub map: crate::gp::MapConfig,
    /// `[plan]`: the dive planner.
    pub plan: crate::plan::PlanConfig,
    /// `[recon]`: sidescan shape-from-shading reconstruction.
    pub recon: crate::sonar::ReconConfig,
    /// `[link]`: the MAVLink link to the autopilot.
    pub link: crate::link::LinkConfig,
    /// `[mission]`: survey area, dive budget and the initial survey.
    pub mission: crate::mission::MissionConfig,
    /// `[policy]`: when the daemon re-plans.
    pub policy: crate::policy::PolicyConfig,
    /// `[ports]`: the sensor and autopilot ports the daemon opens.
    pub ports: crate::mission::PortsConfig,
    /// `[journal]`: the daemon's append-only journal.
    pub journal: crate::journal::JournalConfig,
}

impl Config {
    /// Load and validate a configuration file.
    pub fn load(path: &Path) -> Result<Config, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, e))?;
        Self::parse(&text, path)
    }

    /// Parse and validate configuration text; `path` is used in messages.
    pub fn parse(text: &str, path: &Path) -> Result<Config, InputError> {
        let cfg: Config = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| {
                    text.as_bytes()[..s.start.min(text.len())]
                        .iter()
                        .filter(|&&b| b == b'\n')
                        .count()
                        + 1
                })
                .unwrap_or(0);
            InputError::parse(path, line, e.message().to_string())
        })?;
        cfg.validate().map_err(|m| InputError::invalid(path, m))?;
        Ok(cfg)
    }

    /// Check every section; the message names the offending key as `section.key`.
    pub fn validate(&self) -> Result<(), String> {
        self.map.validate()?;
        self.plan.validate()?;
        self.recon.validate()?;
        self.link.validate()?;
        self.mission.validate()?;
        self.policy.validate()?;
        self.ports.validate()?;
        self.journal.validate()?;
        let reach = self.recon.max_ground_range;
        if reach > 0.0 && reach < self.plan.swath_max {
            return Err(format!(
                "recon.max_ground_range = {reach} m is shorter than plan.swath_max = {} m: the \
                 planner would count on cells the reconstruction yields no points for; set it to \
                 0 (= plan.swath_max) or at least plan.swath_max",
                self.plan.swath_max
            ));
        }
        Ok(())
    }

    /// The reconstruction settings as used: `recon.max_ground_range = 0` means as far as the
    /// planner assumes the sonar sees (`plan.swath_max`), so the planner never counts on
    /// cells the points do not reach and the map is not fed the far range beyond them.
    pub fn recon_resolved(&self) -> crate::sonar::ReconConfig {
        let mut r = self.recon.clone();
        if r.max_ground_range <= 0.0 {
            r.max_ground_range = self.plan.swath_max;
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_config_parses_and_equals_the_defaults() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/bathyplan.toml");
        let cfg = Config::load(&path).unwrap();
        assert_eq!(
            cfg,
            Config::default(),
            "config/bathyplan.toml must document the defaults"
        );
    }

    #[test]
    fn the_reconstruction_reaches_as_far_as_the_planner_assumes() {
        let cfg = Config::default();
        assert_eq!(cfg.recon.max_ground_range, 0.0);
        assert_eq!(cfg.recon_resolved().max_ground_range, cfg.plan.swath_max);
        let text = "[plan]\nswath_max = 25.0\n[recon]\nmax_ground_range = 30.0\n";
        let cfg = Config::parse(text, Path::new("c.toml")).unwrap();
        assert_eq!(cfg.recon_resolved().max_ground_range, 30.0);
        let text = "[plan]\nswath_max = 25.0\n[recon]\nmax_ground_range = 15.0\n";
        let e = Config::parse(text, Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("recon.max_ground_range") && e.contains("plan.swath_max"),
            "{e}"
        );
    }

    #[test]
    fn unknown_keys_are_rejected_with_a_line() {
        let e = Config::parse("[map]\nneighbors_typo = 3\n", Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("c.toml:2") && e.contains("neighbors_typo"),
            "{e}"
        );
        let e = Config::parse("[nosuch]\n", Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("nosuch"), "{e}");
    }
}

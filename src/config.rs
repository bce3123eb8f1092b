//! The configuration file (`config/bathyplan.toml`): TOML, unknown keys rejected, validated on
//! load. Every error names the file and the key; a missing file section means its defaults.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::InputError;

/// The whole configuration. Each section belongs to the module that uses it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    pub map: crate::gp::MapConfig,
    pub plan: crate::plan::PlanConfig,
    pub recon: crate::sonar::ReconConfig,
    pub link: crate::link::LinkConfig,
    pub mission: crate::mission::MissionConfig,
    pub policy: crate::policy::PolicyConfig,
    pub ports: crate::mission::PortsConfig,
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
        Ok(())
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

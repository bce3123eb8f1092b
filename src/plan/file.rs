//! The plan JSON file: dives in flight order plus what the planner predicted and the settings
//! it used. A candidate set (`--candidates`) and `--flown` use the same `dives` list.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::InputError;

/// A dive: a straight transect flown from `start` to `end` (local metres, x east, y north).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Dive {
    /// Start point `[x, y]`, local m.
    pub start: [f64; 2],
    /// End point `[x, y]`, local m.
    pub end: [f64; 2],
    /// `start` as `[lat, lon]` (WGS84 degrees), written when the plan has an origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_wgs84: Option<[f64; 2]>,
    /// `end` as `[lat, lon]`, written when the plan has an origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end_wgs84: Option<[f64; 2]>,
}

impl Dive {
    /// A dive from `start` to `end` with no WGS84 positions.
    pub fn new(start: [f64; 2], end: [f64; 2]) -> Self {
        Dive {
            start,
            end,
            start_wgs84: None,
            end_wgs84: None,
        }
    }

    /// Length, m.
    pub fn length(&self) -> f64 {
        (self.end[0] - self.start[0]).hypot(self.end[1] - self.start[1])
    }
}

/// A plan (or a candidate set, which needs only `dives`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanFile {
    /// The dives, in flight order.
    pub dives: Vec<Dive>,
    /// ∑ variance × cell area over the map before the plan (m⁴), when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub predicted_variance_before: Option<f64>,
    /// ∑ predicted variance × cell area after flying the plan.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub predicted_variance_after: Option<f64>,
    /// Survey origin `[lat, lon]` of the local frame, when the plan has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub origin: Option<[f64; 2]>,
    /// The settings the planner used (free-form, for the record).
    #[serde(default, skip_serializing_if = "serde_json::Value::is_null")]
    pub settings: serde_json::Value,
}

impl PlanFile {
    /// A plan of `dives` with nothing else recorded.
    pub fn new(dives: Vec<Dive>) -> Self {
        PlanFile {
            dives,
            predicted_variance_before: None,
            predicted_variance_after: None,
            origin: None,
            settings: serde_json::Value::Null,
        }
    }

    /// Read and check a plan: every coordinate finite, no zero-length dive.
    pub fn read(path: &Path) -> Result<PlanFile, InputError> {
        let plan: PlanFile = crate::jsonfile::read(path)?;
        for (k, d) in plan.dives.iter().enumerate() {
            if !d.start.iter().chain(d.end.iter()).all(|v| v.is_finite()) {
                return Err(InputError::invalid(
                    path,
                    format!("dives[{k}]: coordinates must be finite"),
                ));
            }
            if d.length() < 1e-6 {
                return Err(InputError::invalid(
                    path,
                    format!("dives[{k}]: start and end coincide"),
                ));
            }
        }
        Ok(plan)
    }

    /// Write the plan JSON; errors name the file.
    pub fn write(&self, path: &Path) -> Result<(), InputError> {
        crate::jsonfile::write(path, self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimal_candidate_set_reads_and_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.json");
        std::fs::write(&p, r#"{"dives":[{"start":[0,0],"end":[30,0]}]}"#).unwrap();
        let plan = PlanFile::read(&p).unwrap();
        assert_eq!(plan.dives, vec![Dive::new([0.0, 0.0], [30.0, 0.0])]);
        plan.write(&p).unwrap();
        assert_eq!(PlanFile::read(&p).unwrap(), plan);
    }

    #[test]
    fn bad_plans_name_the_problem() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.json");
        std::fs::write(&p, "{\"dives\":[{\"start\":[0,0],\n\"end\":[0,0]}]}").unwrap();
        assert!(PlanFile::read(&p)
            .unwrap_err()
            .to_string()
            .contains("coincide"));
        std::fs::write(&p, "{\"dives\":[{\"start\":[0,0]}]}").unwrap();
        assert!(PlanFile::read(&p)
            .unwrap_err()
            .to_string()
            .contains("c.json:1"));
    }
}

//! The `[mission]` and `[ports]` sections: the survey the daemon flies (map rectangle,
//! origin, budget, initial survey, time limits at the surface) and where its sensors are.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::formats::{DvlFormat, SonarFormat};
use crate::plan::Dive;

/// Settings of the `[mission]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MissionConfig {
    /// The map rectangle `[xmin, ymin, xmax, ymax]`, local metres (cells of `map.resolution`).
    pub bounds: [f64; 4],
    /// Survey origin `[lat, lon]` (WGS84 degrees) of the local frame; `--origin` overrides.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub origin: Option<[f64; 2]>,
    /// Dives in all, the initial survey included (`plan.budget` is only the `plan` command's).
    pub budget: usize,
    /// Initial survey: this many evenly spaced lines across the bounds, along their long axis.
    pub initial_dives: usize,
    /// Initial survey from a plan JSON instead (its dives, in order, up to the budget).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_plan: Option<PathBuf>,
    /// Hyperparameters until the first are learned: signal std σf, m.
    pub prior_signal_std: f64,
    /// … observation noise std σn, m.
    pub prior_noise_std: f64,
    /// … length scale ℓ (both axes), m.
    pub prior_length_scale: f64,
    /// Learn hyperparameters only once the map holds at least this many points.
    pub learn_min_points: usize,
    /// Points learning at a surfacing uses (a seeded sample; at most `map.learn_points`):
    /// bounds the time the vehicle waits at the surface.
    pub learn_points: usize,
    /// Wall-clock limit of plan refinement at a surfacing, s.
    pub plan_time_limit_s: f64,
    /// Upload attempts per batch of dives before the mission ends with an error.
    pub upload_attempts: u32,
    /// Wait between upload attempts, s.
    pub upload_retry_s: f64,
    /// A dive not seen ending at the surface within twice its flying time (at `plan.speed`)
    /// plus this many seconds gets the autopilot's mission read back; after a second such
    /// wait the mission ends with the reason. Guards against a surfacing never heard.
    pub dive_slack_s: f64,
    /// The worker counts as stuck (no more systemd watchdog pings, so the service is
    /// restarted) once one job has run this long, s. Unset: 30 s + 4 × `plan_time_limit_s`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub worker_stuck_s: Option<f64>,
}

impl Default for MissionConfig {
    fn default() -> Self {
        MissionConfig {
            bounds: [0.0, 0.0, 100.0, 50.0],
            origin: None,
            budget: 6,
            initial_dives: 3,
            initial_plan: None,
            prior_signal_std: 1.0,
            prior_noise_std: 0.1,
            prior_length_scale: 10.0,
            learn_min_points: 200,
            learn_points: 500,
            plan_time_limit_s: 0.5,
            upload_attempts: 5,
            upload_retry_s: 2.0,
            dive_slack_s: 600.0,
            worker_stuck_s: None,
        }
    }
}

impl MissionConfig {
    /// Check the ranges and the initial survey; the error names the key.
    /// Check the ranges and the initial survey; the error names the key.
    pub fn validate(&self) -> Result<(), String> {
        let [x0, y0, x1, y1] = self.bounds;
        if !self.bounds.iter().all(|v| v.is_finite()) || x1 <= x0 || y1 <= y0 {
            return Err(format!(
                "mission.bounds: expected [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax, got {:?}",
                self.bounds
            ));
        }
        if let Some([lat, lon]) = self.origin {
            if !(lat.is_finite() && lon.is_finite() && lat.abs() <= 90.0 && lon.abs() <= 180.0) {
                return Err(format!(
                    "mission.origin: [{lat}, {lon}] is not a latitude, longitude in degrees"
                ));
            }
        }
        if self.budget == 0 || self.budget > crate::plan::planner::MAX_DIVES {
            return Err(format!(
                "mission.budget: must be 1..={} dives, got {}",
                crate::plan::planner::MAX_DIVES,
                self.budget
            ));
        }
        if self.initial_plan.is_none() && self.initial_dives == 0 {
            return Err(
                "mission.initial_dives: the initial survey needs at least one dive (or set mission.initial_plan)"
                    .into(),
            );
        }
        crate::validate::positive("mission.prior_signal_std", self.prior_signal_std)?;
        crate::validate::positive("mission.prior_noise_std", self.prior_noise_std)?;
        crate::validate::positive("mission.prior_length_scale", self.prior_length_scale)?;
        crate::validate::positive("mission.plan_time_limit_s", self.plan_time_limit_s)?;
        crate::validate::positive("mission.upload_retry_s", self.upload_retry_s)?;
        crate::validate::positive("mission.dive_slack_s", self.dive_slack_s)?;
        if let Some(v) = self.worker_stuck_s {
            crate::validate::positive("mission.worker_stuck_s", v)?;
        }
        if self.learn_points < 3 {
            return Err(format!(
                "mission.learn_points: must be at least 3, got {}",
                self.learn_points
            ));
        }
        if self.upload_attempts == 0 {
            return Err("mission.upload_attempts: must be at least 1".into());
        }
        Ok(())
    }
}

/// `n` evenly spaced lines across `bounds`, along the long axis, of `length` (at most the
/// rectangle's long side), centred, flown alternately (boustrophedon).
pub fn initial_lines(bounds: [f64; 4], n: usize, length: f64) -> Vec<Dive> {
    let [x0, y0, x1, y1] = bounds;
    let (w, h) = (x1 - x0, y1 - y0);
    let along_x = w >= h;
    let (long, across) = if along_x { (w, h) } else { (h, w) };
    let len = length.min(long);
    let (c_long, lo_across) = if along_x {
        ((x0 + x1) / 2.0, y0)
    } else {
        ((y0 + y1) / 2.0, x0)
    };
    (0..n)
        .map(|i| {
            let v = lo_across + (i as f64 + 0.5) * across / n as f64;
            let (a, b) = (c_long - len / 2.0, c_long + len / 2.0);
            let (a, b) = if i % 2 == 0 { (a, b) } else { (b, a) };
            if along_x {
                Dive::new([a, v], [b, v])
            } else {
                Dive::new([v, a], [v, b])
            }
        })
        .collect()
}

/// Sensor ports of the `[ports]` section (the autopilot is `link.address`). `bathyplan sim
/// --ports FILE` writes the same keys (`sonar`, `dvl`, `autopilot`) as bare paths.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PortsConfig {
    /// Sidescan serial device.
    pub sonar: String,
    /// Sidescan wire format: `81s` (Imagenex SportScan records) or `xtf`.
    pub sonar_format: SonarFormat,
    /// Sidescan serial baud rate.
    pub sonar_baud: u32,
    /// DVL serial device.
    pub dvl: String,
    /// DVL wire format: `pd0` (Teledyne RDI) or `wrz` (Water Linked).
    pub dvl_format: DvlFormat,
    /// DVL serial baud rate.
    pub dvl_baud: u32,
}

impl Default for PortsConfig {
    fn default() -> Self {
        PortsConfig {
            sonar: "/dev/bathyplan-sonar".into(),
            sonar_format: SonarFormat::S81,
            sonar_baud: 115_200,
            dvl: "/dev/bathyplan-dvl".into(),
            dvl_format: DvlFormat::Pd0,
            dvl_baud: 115_200,
        }
    }
}

/// Check the paths and baud rates; the error names the key.
impl PortsConfig {
    /// Check the paths and baud rates; the error names the key.
    pub fn validate(&self) -> Result<(), String> {
        for (k, v) in [("ports.sonar", &self.sonar), ("ports.dvl", &self.dvl)] {
            if v.is_empty() {
                return Err(format!("{k}: empty device path"));
            }
        }
        for (k, v) in [
            ("ports.sonar_baud", self.sonar_baud),
            ("ports.dvl_baud", self.dvl_baud),
        ] {
            if v == 0 {
                return Err(format!("{k}: must be a positive baud rate"));
            }
        }
        Ok(())
    }
}

/// The ports file `bathyplan sim --ports` writes: device paths by stream.
/// Sidescan device path.
#[derive(Debug, Clone, PartialEq, Deserialize)]
/// DVL device path.
#[serde(deny_unknown_fields)]
pub struct PortsFile {
    /// Autopilot (MAVLink) device path.
    /// Sidescan device path.
    pub sonar: Option<String>,
    /// DVL device path.
    pub dvl: Option<String>,
    /// Autopilot (MAVLink) device path.
    pub autopilot: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn initial_lines_are_evenly_spaced_inside_the_bounds() {
        for (bounds, n, len) in [
            ([0.0, 0.0, 100.0, 50.0], 3, 100.0),
            ([-20.0, 10.0, 40.0, 200.0], 4, 150.0),
            ([0.0, 0.0, 30.0, 30.0], 1, 80.0),
        ] {
            let d = initial_lines(bounds, n, len);
            assert_eq!(d.len(), n);
            let inside = |p: [f64; 2]| {
                p[0] >= bounds[0] - 1e-9
                    && p[0] <= bounds[2] + 1e-9
                    && p[1] >= bounds[1] - 1e-9
                    && p[1] <= bounds[3] + 1e-9
            };
            for k in &d {
                assert!(inside(k.start) && inside(k.end), "{k:?} in {bounds:?}");
                assert!(k.length() <= len + 1e-9 && k.length() > 0.0);
            }
            // Equal gaps between neighbours, half a gap to the edges.
            let across: Vec<f64> = d
                .iter()
                .map(|k| {
                    if k.start[1] == k.end[1] {
                        k.start[1]
                    } else {
                        k.start[0]
                    }
                })
                .collect();
            let (lo, hi) = if d[0].start[1] == d[0].end[1] {
                (bounds[1], bounds[3])
            } else {
                (bounds[0], bounds[2])
            };
            let gap = (hi - lo) / n as f64;
            for (i, v) in across.iter().enumerate() {
                assert!((v - (lo + (i as f64 + 0.5) * gap)).abs() < 1e-9);
            }
            // Boustrophedon: consecutive lines run opposite ways.
            for w in d.windows(2) {
                let a = [w[0].end[0] - w[0].start[0], w[0].end[1] - w[0].start[1]];
                let b = [w[1].end[0] - w[1].start[0], w[1].end[1] - w[1].start[1]];
                assert!(a[0] * b[0] + a[1] * b[1] < 0.0);
            }
        }
    }

    #[test]
    fn bad_mission_settings_name_their_key() {
        let bad = [
            (
                MissionConfig {
                    bounds: [0.0, 0.0, -1.0, 5.0],
                    ..Default::default()
                },
                "mission.bounds",
            ),
            (
                MissionConfig {
                    budget: 0,
                    ..Default::default()
                },
                "mission.budget",
            ),
            (
                MissionConfig {
                    initial_dives: 0,
                    ..Default::default()
                },
                "mission.initial_dives",
            ),
            (
                MissionConfig {
                    origin: Some([95.0, 0.0]),
                    ..Default::default()
                },
                "mission.origin",
            ),
            (
                MissionConfig {
                    plan_time_limit_s: f64::NAN,
                    ..Default::default()
                },
                "mission.plan_time_limit_s",
            ),
        ];
        for (c, key) in bad {
            let e = c.validate().unwrap_err();
            assert!(e.starts_with(key), "{e}");
        }
        assert!(MissionConfig::default().validate().is_ok());
    }
}

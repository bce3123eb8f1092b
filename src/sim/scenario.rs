//! Scenario files (`config/scenarios/*.toml`): the simulated lake, vehicle, sensors and faults.
//! TOML with unknown keys rejected; every value checked on load with the key named.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::InputError;
use crate::geo::LatLon;
use crate::grid::{AscGrid, Grid};
use crate::lakebed::Lakebed;
use crate::validate::{fraction, non_negative, positive};

/// A whole scenario. Every section and key is optional; the defaults are documented in
/// `config/scenarios/paper-site.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Seed of every random process (noise, reflectivity, faults).
    pub seed: u64,
    /// Simulated time at start, seconds since the Unix epoch (records carry this clock).
    pub start_time: f64,
    /// Survey origin `[lat, lon]`: the local frame's (0, 0).
    pub origin: [f64; 2],
    /// `[lakebed]`.
    pub lakebed: LakebedSettings,
    /// `[vehicle]`.
    pub vehicle: VehicleSettings,
    /// `[sonar]`.
    pub sonar: SonarSettings,
    /// `[dvl]`.
    pub dvl: DvlSettings,
    /// `[autopilot]`.
    pub autopilot: AutopilotSettings,
    /// `[faults]`.
    pub faults: FaultSettings,
    /// `[operator]`.
    pub operator: OperatorSettings,
}

/// An operator at a ground station on the link, answering plan proposals (`[operator]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OperatorSettings {
    /// `none` (no ground station), `approve` every plan, or `reject-first` (turn down the
    /// first plan proposed, approve the rest).
    pub answer: OperatorAnswer,
    /// Seconds from hearing a proposal to answering it (simulated time).
    pub delay_s: f64,
}

impl Default for OperatorSettings {
    fn default() -> Self {
        OperatorSettings {
            answer: OperatorAnswer::None,
            delay_s: 5.0,
        }
    }
}

/// How the simulated operator answers (`operator.answer`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OperatorAnswer {
    /// No operator: proposals go unanswered.
    None,
    /// Approve every plan.
    Approve,
    /// Turn down the first plan asked about, approve every later one.
    RejectFirst,
}

/// `[lakebed]`: the true bed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LakebedSettings {
    /// A built-in bed (`flat`, `slope`, `bump`, `ridge`, `paper-site`) ...
    pub name: Option<String>,
    /// ... or an ESRI ASCII grid of depth (relative paths from the scenario file).
    pub file: Option<PathBuf>,
    /// Extent written to `bed.asc` for a built-in bed: `[xmin, ymin, xmax, ymax]`, metres.
    pub bounds: [f64; 4],
    /// Cell size of `bed.asc` for a built-in bed, metres.
    pub resolution: f64,
}

/// `[vehicle]`: speeds, turn and dive rates, the dive profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleSettings {
    /// Cruise speed through the water, m/s (the EcoMapper does up to 5 knots, 2.6 m/s).
    pub speed: f64,
    /// Maximum turn rate, degrees per second.
    pub turn_rate: f64,
    /// Maximum descent rate, m/s.
    pub dive_rate: f64,
    /// Maximum ascent rate, m/s.
    pub climb_rate: f64,
    /// A waypoint counts as reached within this horizontal distance, metres.
    pub acceptance_radius: f64,
    /// Never closer to the bed than this, whatever the mission says, metres.
    pub min_altitude: f64,
    /// Launch position `[x, y]` in local metres; without it, the first waypoint.
    pub start: Option<[f64; 2]>,
    /// Depth of dives in offline mode (`--record --plan`), metres; ignored when `altitude` is set.
    pub dive_depth: f64,
    /// Offline mode: hold this altitude above the bed instead of a depth, metres.
    pub dive_altitude: Option<f64>,
}

/// `[sonar]`: the simulated sidescan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SonarSettings {
    /// Range per side, metres: one of 15, 30, 60, 90, 120 (SportScan settings).
    pub range: u8,
    /// Pings per second.
    pub ping_rate: f64,
    /// High (true) or low frequency head (recorded in each record; 800 / 330 kHz).
    pub high_frequency: bool,
    /// Depression angle of the beam's axis below horizontal, degrees.
    pub beam_tilt: f64,
    /// Vertical beam width (1σ of the Gaussian pattern), degrees.
    pub beam_width: f64,
    /// Intensity of a normal-incidence echo on the beam axis, counts (the scale is 0–127).
    pub gain: f64,
    /// Relative standard deviation of the seabed's reflectivity (smooth, seeded field).
    pub reflectivity_std: f64,
    /// Length scale of the reflectivity variation, metres.
    pub reflectivity_scale: f64,
    /// Relative standard deviation of speckle, per sample.
    pub speckle_std: f64,
    /// Mean intensity of water column and shadow samples, counts.
    pub noise_floor: f64,
}

/// Which DVL wire format the DVL stream uses (the one definition of the format names).
pub use crate::formats::DvlFormat;

/// `[dvl]`: the simulated DVL.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DvlSettings {
    /// Wire format of the DVL stream.
    pub format: DvlFormat,
    /// Ensembles per second.
    pub rate: f64,
    /// Standard deviation of bottom-track velocity noise per axis, m/s.
    pub velocity_noise: f64,
    /// Constant bottom-track velocity bias `[east, north, up]` (PD0) or body axes (wrz), m/s.
    pub velocity_bias: [f64; 3],
    /// Standard deviation of beam-range noise, metres.
    pub range_noise: f64,
    /// Beams see the bed from `min_range` to `max_range` (vertical), metres.
    pub min_range: f64,
    /// Deepest vertical range at which a beam sees the bed, m.
    pub max_range: f64,
    /// Janus beam angle from vertical, degrees.
    pub beam_angle: f64,
}

/// `[autopilot]`: the simulated autopilot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AutopilotSettings {
    /// MAVLink system id of the simulated autopilot.
    pub system_id: u8,
    /// GLOBAL_POSITION_INT (and GPS_RAW_INT) per second.
    pub position_rate: f64,
    /// Horizontal accuracy of the GPS fix at the surface (1σ), metres.
    pub gps_noise: f64,
    /// ArduPilot style: mission item 0 is home and is not flown; the mission starts at 1.
    pub home_item: bool,
    /// `generic` (lenient: starts disarmed, z taken literally) or `ardusub` (as the real
    /// ArduSub: NO_SPACE while booting, MISSION_START only when armed and after
    /// `position_after`, z = 0 keeps the current altitude, holds depth at mission end).
    pub behaviour: AutopilotBehaviour,
    /// `ardusub`: seconds after boot in MAV_STATE_BOOT (uploads refused NO_SPACE, no arming).
    pub boot_time: f64,
    /// `ardusub`: seconds after boot until AUTO has a position (starts refused before).
    pub position_after: f64,
    /// Ask for items with the legacy MISSION_REQUEST (ArduSub does) instead of _INT.
    pub legacy_requests: bool,
}

/// How the simulated autopilot behaves (`autopilot.behaviour`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AutopilotBehaviour {
    /// Lenient: starts disarmed, z taken literally.
    Generic,
    /// As the real ArduSub (boot time, arming before a start, z = 0 keeps the altitude, depth
    /// hold).
    Ardusub,
}

/// `[faults]`: fault injection (dropped and corrupted frames, reply delay, reboot, silence).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FaultSettings {
    /// Fraction of autopilot frames (both ways) silently dropped.
    pub drop_rate: f64,
    /// Fraction of outgoing records/frames (all streams) with one byte flipped.
    pub corrupt_rate: f64,
    /// Autopilot replies are held back this long, seconds at the link (wall clock: in
    /// simulated time the delay is scaled by `--speedup`).
    pub reply_delay: f64,
    /// Reboot the autopilot this many simulated seconds after the mission starts: it goes
    /// silent for `reboot_downtime` seconds and comes back with an empty mission.
    pub reboot_at: Option<f64>,
    /// Seconds the autopilot stays silent after the reboot.
    pub reboot_downtime: f64,
    /// Never send `MISSION_ITEM_REACHED` (as if the link lost every one): the daemon must
    /// judge the end of each dive from `MISSION_CURRENT` alone.
    pub lose_item_reached: bool,
    /// Go silent this many simulated seconds after the mission starts, for `silence_for`
    /// seconds: the autopilot keeps flying its mission but sends and hears nothing (a cable
    /// or radio outage, not a reboot).
    pub silence_at: Option<f64>,
    /// Length of the silence, seconds.
    pub silence_for: f64,
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            seed: 1,
            start_time: 1_780_000_000.0,
            origin: [45.5, -73.6],
            lakebed: LakebedSettings::default(),
            vehicle: VehicleSettings::default(),
            sonar: SonarSettings::default(),
            dvl: DvlSettings::default(),
            autopilot: AutopilotSettings::default(),
            faults: FaultSettings::default(),
            operator: OperatorSettings::default(),
        }
    }
}

impl Default for LakebedSettings {
    fn default() -> Self {
        LakebedSettings {
            name: None,
            file: None,
            bounds: [0.0, 0.0, 100.0, 50.0],
            resolution: 0.5,
        }
    }
}

impl Default for VehicleSettings {
    fn default() -> Self {
        VehicleSettings {
            speed: 1.5,
            turn_rate: 15.0,
            dive_rate: 0.3,
            climb_rate: 0.5,
            acceptance_radius: 2.0,
            min_altitude: 1.0,
            start: None,
            dive_depth: 2.0,
            dive_altitude: None,
        }
    }
}

impl Default for SonarSettings {
    fn default() -> Self {
        SonarSettings {
            range: 30,
            ping_rate: 10.0,
            high_frequency: true,
            beam_tilt: 30.0,
            beam_width: 30.0,
            gain: 110.0,
            reflectivity_std: 0.05,
            reflectivity_scale: 8.0,
            speckle_std: 0.05,
            noise_floor: 1.0,
        }
    }
}

impl Default for DvlSettings {
    fn default() -> Self {
        DvlSettings {
            format: DvlFormat::Pd0,
            rate: 5.0,
            velocity_noise: 0.005,
            velocity_bias: [0.0; 3],
            range_noise: 0.02,
            min_range: 0.5,
            max_range: 30.0,
            beam_angle: 30.0,
        }
    }
}

impl Default for AutopilotSettings {
    fn default() -> Self {
        AutopilotSettings {
            system_id: 1,
            position_rate: 4.0,
            gps_noise: 0.5,
            home_item: true,
            behaviour: AutopilotBehaviour::Generic,
            boot_time: 5.0,
            position_after: 40.0,
            legacy_requests: false,
        }
    }
}

impl Default for FaultSettings {
    fn default() -> Self {
        FaultSettings {
            drop_rate: 0.0,
            corrupt_rate: 0.0,
            reply_delay: 0.0,
            reboot_at: None,
            reboot_downtime: 5.0,
            lose_item_reached: false,
            silence_at: None,
            silence_for: 30.0,
        }
    }
}

/// The EcoMapper's top speed, 5 knots, m/s.
pub const MAX_SPEED: f64 = 2.6;

fn check(ok: bool, key: &str, msg: &str) -> Result<(), String> {
    if ok {
        Ok(())
    } else {
        Err(format!("`{key}` {msg}"))
    }
}

impl Scenario {
    /// Load and validate a scenario file; a relative `lakebed.file` is taken from the file's
    /// directory.
    pub fn load(path: &Path) -> Result<Scenario, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, e))?;
        let mut s = Self::parse(&text, path)?;
        if let (Some(f), Some(dir)) = (&s.lakebed.file, path.parent()) {
            if f.is_relative() {
                s.lakebed.file = Some(dir.join(f));
            }
        }
        Ok(s)
    }

    /// Parse and validate scenario text; `path` is used in messages.
    pub fn parse(text: &str, path: &Path) -> Result<Scenario, InputError> {
        let s: Scenario = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|sp| text[..sp.start.min(text.len())].matches('\n').count() + 1)
                .unwrap_or(0);
            InputError::parse(path, line, e.message().to_string())
        })?;
        s.validate().map_err(|m| InputError::invalid(path, m))?;
        Ok(s)
    }

    /// Check values that parse but make no sense; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        check(
            self.start_time.is_finite() && self.start_time >= 0.0,
            "start_time",
            "must be seconds since the Unix epoch (≥ 0)",
        )?;
        LatLon::parse(&format!("{},{}", self.origin[0], self.origin[1]))
            .map_err(|m| format!("`origin`: {m}"))?;
        let l = &self.lakebed;
        if let Some(n) = &l.name {
            check(
                Lakebed::built_in(n).is_some(),
                "lakebed.name",
                &format!("`{n}` is not one of {:?}", Lakebed::BUILT_IN),
            )?;
        }
        check(
            !(l.name.is_some() && l.file.is_some()),
            "lakebed.file",
            "and `lakebed.name` are both set: choose one",
        )?;
        positive("lakebed.resolution", l.resolution)?;
        Grid::new(
            l.bounds[0],
            l.bounds[1],
            l.bounds[2],
            l.bounds[3],
            l.resolution,
        )
        .map_err(|m| format!("`lakebed.bounds`: {m}"))?;
        let v = &self.vehicle;
        check(
            v.speed.is_finite() && v.speed > 0.0 && v.speed <= MAX_SPEED,
            "vehicle.speed",
            &format!(
                "must be in (0, {MAX_SPEED}] m/s (the EcoMapper's 5 knots), got {}",
                v.speed
            ),
        )?;
        positive("vehicle.turn_rate", v.turn_rate)?;
        positive("vehicle.dive_rate", v.dive_rate)?;
        positive("vehicle.climb_rate", v.climb_rate)?;
        positive("vehicle.acceptance_radius", v.acceptance_radius)?;
        non_negative("vehicle.min_altitude", v.min_altitude)?;
        non_negative("vehicle.dive_depth", v.dive_depth)?;
        if let Some(a) = v.dive_altitude {
            positive("vehicle.dive_altitude", a)?;
        }
        if let Some(p) = v.start {
            check(
                p.iter().all(|c| c.is_finite()),
                "vehicle.start",
                "must be finite",
            )?;
        }
        let s = &self.sonar;
        check(
            [15, 30, 60, 90, 120].contains(&s.range),
            "sonar.range",
            &format!("must be 15, 30, 60, 90 or 120 m, got {}", s.range),
        )?;
        check(
            s.ping_rate.is_finite() && s.ping_rate > 0.0 && s.ping_rate <= 30.0,
            "sonar.ping_rate",
            &format!("must be in (0, 30] pings/s, got {}", s.ping_rate),
        )?;
        check(
            (0.0..90.0).contains(&s.beam_tilt),
            "sonar.beam_tilt",
            "must be in [0, 90) degrees",
        )?;
        positive("sonar.beam_width", s.beam_width)?;
        check(
            s.gain.is_finite() && s.gain > 0.0 && s.gain <= 127.0,
            "sonar.gain",
            "must be in (0, 127]",
        )?;
        non_negative("sonar.reflectivity_std", s.reflectivity_std)?;
        positive("sonar.reflectivity_scale", s.reflectivity_scale)?;
        non_negative("sonar.speckle_std", s.speckle_std)?;
        non_negative("sonar.noise_floor", s.noise_floor)?;
        let d = &self.dvl;
        check(
            d.rate.is_finite() && d.rate > 0.0 && d.rate <= 30.0,
            "dvl.rate",
            &format!("must be in (0, 30] per second, got {}", d.rate),
        )?;
        non_negative("dvl.velocity_noise", d.velocity_noise)?;
        check(
            d.velocity_bias
                .iter()
                .all(|b| b.is_finite() && b.abs() < 1.0),
            "dvl.velocity_bias",
            "must be finite and under 1 m/s",
        )?;
        non_negative("dvl.range_noise", d.range_noise)?;
        non_negative("dvl.min_range", d.min_range)?;
        check(
            d.max_range.is_finite() && d.max_range > d.min_range && d.max_range < 650.0,
            "dvl.max_range",
            "must exceed `dvl.min_range` and be under 650 m",
        )?;
        check(
            d.beam_angle > 0.0 && d.beam_angle < 60.0,
            "dvl.beam_angle",
            "must be in (0, 60) degrees",
        )?;
        let a = &self.autopilot;
        check(a.system_id > 0, "autopilot.system_id", "must be 1–255")?;
        check(
            a.position_rate.is_finite() && a.position_rate > 0.0 && a.position_rate <= 50.0,
            "autopilot.position_rate",
            "must be in (0, 50] per second",
        )?;
        non_negative("autopilot.gps_noise", a.gps_noise)?;
        non_negative("autopilot.boot_time", a.boot_time)?;
        non_negative("autopilot.position_after", a.position_after)?;
        let f = &self.faults;
        fraction("faults.drop_rate", f.drop_rate)?;
        fraction("faults.corrupt_rate", f.corrupt_rate)?;
        check(
            f.silence_for.is_finite() && f.silence_for >= 0.0,
            "faults.silence_for",
            "must be a duration ≥ 0 s",
        )?;
        non_negative("faults.reply_delay", f.reply_delay)?;
        if let Some(r) = f.reboot_at {
            non_negative("faults.reboot_at", r)?;
        }
        non_negative("faults.reboot_downtime", f.reboot_downtime)?;
        non_negative("operator.delay_s", self.operator.delay_s)?;
        Ok(())
    }

    /// The survey origin.
    pub fn origin(&self) -> LatLon {
        LatLon::new(self.origin[0], self.origin[1])
    }

    /// The lakebed: the grid file, the named built-in bed, or the paper-like site.
    pub fn load_lakebed(&self) -> Result<Lakebed, InputError> {
        match (&self.lakebed.file, &self.lakebed.name) {
            (Some(f), _) => Ok(Lakebed::Grid(AscGrid::read(f)?)),
            (None, Some(n)) => Ok(Lakebed::built_in(n).expect("validated")),
            (None, None) => Ok(Lakebed::PaperSite),
        }
    }

    /// The bed as a grid, for `bed.asc`: a gridded bed as it is, a built-in one sampled over
    /// `lakebed.bounds`.
    pub fn bed_grid(&self, bed: &Lakebed) -> AscGrid {
        match bed {
            Lakebed::Grid(g) => g.clone(),
            _ => {
                let b = self.lakebed.bounds;
                let g = Grid::new(b[0], b[1], b[2], b[3], self.lakebed.resolution)
                    .expect("validated bounds");
                bed.to_asc(g)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(t: &str) -> Result<Scenario, String> {
        Scenario::parse(t, Path::new("s.toml")).map_err(|e| e.to_string())
    }

    #[test]
    fn empty_scenario_is_the_default() {
        assert_eq!(parse("").unwrap(), Scenario::default());
    }

    #[test]
    fn unknown_and_bad_keys_are_named() {
        let e = parse("[sonar]\nrange = 30\nping_rat = 5\n").unwrap_err();
        assert!(e.contains("s.toml:3") && e.contains("ping_rat"), "{e}");
        let e = parse("[sonar]\nrange = 31\n").unwrap_err();
        assert!(e.contains("sonar.range"), "{e}");
        let e = parse("[faults]\ndrop_rate = 1.5\n").unwrap_err();
        assert!(e.contains("faults.drop_rate"), "{e}");
        let e = parse("[lakebed]\nname = \"moon\"\n").unwrap_err();
        assert!(e.contains("lakebed.name") && e.contains("moon"), "{e}");
        let e = parse("[vehicle]\nspeed = nan\n").unwrap_err();
        assert!(e.contains("vehicle.speed"), "{e}");
        let e = parse("origin = [95.0, 0.0]\n").unwrap_err();
        assert!(e.contains("origin"), "{e}");
        let e = parse("[dvl]\nformat = \"pd6\"\n").unwrap_err();
        assert!(e.contains("s.toml:2") && e.contains("pd6"), "{e}");
    }

    #[test]
    fn shipped_scenarios_load() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios");
        let mut n = 0;
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                let s = Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
                s.load_lakebed().unwrap_or_else(|e| panic!("{e}"));
                n += 1;
            }
        }
        assert!(
            n >= 2,
            "expected the shipped scenarios in {}",
            dir.display()
        );
    }

    #[test]
    fn paper_site_scenario_documents_the_defaults() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios/paper-site.toml");
        let mut s = Scenario::load(&p).unwrap();
        s.lakebed.name = None;
        assert_eq!(s, Scenario::default());
    }
}

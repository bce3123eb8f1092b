//! The pure simulation: one simulated clock stepped in fixed increments drives the vehicle and
//! every sensor stream, so all streams are consistent and a seed reproduces them byte for
//! byte. No wall clock, no I/O: bytes come out of `step` for the shell to deliver.

use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::geo::LocalFrame;
use crate::lakebed::Lakebed;
use crate::plan::PlanFile;

use super::dvl_model;
use super::s81;
use super::scenario::{DvlFormat, Scenario};
use super::sonar_model::SonarModel;
use super::vehicle::{LocalWaypoint, Vehicle, VehicleEvent, Vertical};

/// Simulated time step, microseconds (100 Hz): every stream rate is a multiple of it.
pub const STEP_US: u64 = 10_000;

/// Ground-truth trajectory rows per second.
pub const TRUTH_RATE: f64 = 10.0;

/// One row of `trajectory.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthRow {
    /// Seconds since the Unix epoch (the records' clock).
    pub t: f64,
    /// Local x (east), m.
    pub x: f64,
    /// Local y (north), m.
    pub y: f64,
    /// Vehicle depth below the surface, m.
    pub depth: f64,
    /// Height above the bed, NaN off the bed.
    pub altitude: f64,
    /// Degrees clockwise from north.
    pub heading: f64,
}

/// What one step produced.
#[derive(Debug, Default)]
pub struct StepOutput {
    /// Sidescan bytes (`.81S` records) produced in the step.
    pub sonar: Vec<u8>,
    /// DVL bytes (the scenario's DVL format) produced in the step.
    pub dvl: Vec<u8>,
    /// The true vehicle state at each record.
    pub truth: Vec<TruthRow>,
    /// Vehicle events of the step.
    pub events: Vec<VehicleEvent>,
}

/// A periodic schedule on the simulated clock.
#[derive(Debug, Clone, Copy)]
struct Every {
    period_us: u64,
    next_us: u64,
}

impl Every {
    fn new(rate: f64, start_us: u64) -> Self {
        let period_us = ((1e6 / rate).round() as u64).max(1);
        Every {
            period_us,
            next_us: start_us,
        }
    }

    fn due(&mut self, t_us: u64) -> bool {
        if t_us >= self.next_us {
            self.next_us += self.period_us;
            true
        } else {
            false
        }
    }
}

/// Per-process random streams, so changing one setting (say faults) leaves the others' noise
/// as it was.
fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// The simulated world: bed, vehicle and sensors on one clock.
#[derive(Debug)]
pub struct Sim {
    /// The scenario being simulated.
    pub scenario: Scenario,
    /// The true bed.
    pub bed: Lakebed,
    /// The local frame around the scenario's origin.
    pub frame: LocalFrame,
    /// The vehicle's true state.
    pub vehicle: Vehicle,
    sonar: SonarModel,
    rng_sonar: ChaCha8Rng,
    rng_dvl: ChaCha8Rng,
    rng_fault: ChaCha8Rng,
    t_us: u64,
    start_us: u64,
    ping: Every,
    dvl: Every,
    truth: Every,
    ensemble: u32,
    pings: u64,
    /// Sonar records with a byte flipped on purpose (fault injection).
    pub corrupted_sonar: u64,
    /// DVL records with a byte flipped on purpose (fault injection).
    pub corrupted_dvl: u64,
}

impl Sim {
    /// A world with the vehicle floating at `(x, y)`.
    pub fn new(scenario: Scenario, bed: Lakebed, x: f64, y: f64) -> Self {
        let seed = scenario.seed;
        // Start on a whole step so every record time is exact.
        let start_us = ((scenario.start_time * 1e6).round() as u64) / STEP_US * STEP_US;
        Sim {
            frame: LocalFrame::new(scenario.origin()),
            vehicle: Vehicle::new(scenario.vehicle.clone(), x, y),
            sonar: SonarModel::new(scenario.sonar.clone(), seed),
            rng_sonar: rng(seed, 1),
            rng_dvl: rng(seed, 2),
            rng_fault: rng(seed, 3),
            t_us: start_us,
            start_us,
            ping: Every::new(scenario.sonar.ping_rate, start_us),
            dvl: Every::new(scenario.dvl.rate, start_us),
            truth: Every::new(TRUTH_RATE, start_us),
            ensemble: 0,
            pings: 0,
            corrupted_sonar: 0,
            corrupted_dvl: 0,
            bed,
            scenario,
        }
    }

    /// A world whose vehicle has `plan` as its mission, started: it floats at the first
    /// dive's start (or `vehicle.start`), pointing along the first transect.
    pub fn flying(scenario: Scenario, bed: Lakebed, plan: &PlanFile) -> Self {
        let z = match scenario.vehicle.dive_altitude {
            Some(a) => Vertical::Altitude(a),
            None => Vertical::Depth(scenario.vehicle.dive_depth),
        };
        let mission = mission_from_plan(plan, z);
        let start = scenario
            .vehicle
            .start
            .or_else(|| plan.dives.first().map(|d| d.start))
            .unwrap_or([0.0, 0.0]);
        let mut sim = Sim::new(scenario, bed, start[0], start[1]);
        if let Some(d) = plan.dives.first() {
            let (dx, dy) = (d.end[0] - d.start[0], d.end[1] - d.start[1]);
            sim.vehicle.heading = crate::geo::wrap_heading(dx.atan2(dy).to_degrees());
        }
        sim.vehicle.set_mission(mission);
        sim.vehicle.start(0);
        sim
    }

    /// Current simulated time, microseconds since the Unix epoch.
    pub fn t_us(&self) -> u64 {
        self.t_us
    }

    /// Simulated seconds since the start.
    pub fn elapsed(&self) -> f64 {
        (self.t_us - self.start_us) as f64 * 1e-6
    }

    /// Altitude of the vehicle above the bed, if over the bed.
    pub fn altitude(&self) -> Option<f64> {
        self.bed
            .depth(self.vehicle.x, self.vehicle.y)
            .map(|b| b - self.vehicle.depth)
    }

    /// Sample the sensors due now, then advance the vehicle one step.
    pub fn step(&mut self) -> StepOutput {
        let mut out = StepOutput::default();
        let t = self.t_us;
        let pose = self.vehicle.pose();
        if self.truth.due(t) {
            out.truth.push(TruthRow {
                t: t as f64 * 1e-6,
                x: pose.x,
                y: pose.y,
                depth: pose.depth,
                altitude: self.altitude().unwrap_or(f64::NAN),
                heading: pose.heading,
            });
        }
        if self.ping.due(t) {
            let ping = self.sonar.ping(&pose, &self.bed, &mut self.rng_sonar);
            let info = s81::RecordInfo {
                t_us: t,
                position: self.frame.to_wgs84(pose.x, pose.y),
                heading: pose.heading,
                speed: self.vehicle.speed,
                range: self.scenario.sonar.range,
                ping_rate: self.scenario.sonar.ping_rate,
                high_frequency: self.scenario.sonar.high_frequency,
            };
            let prev = if self.pings == 0 {
                0
            } else {
                s81::RECORD_LEN as u16
            };
            let mut rec = s81::encode(&info, &ping, prev).to_vec();
            self.pings += 1;
            if self.corrupt(&mut rec) {
                self.corrupted_sonar += 1;
            }
            out.sonar = rec;
        }
        if self.dvl.due(t) {
            let s = &self.scenario.dvl;
            let m = dvl_model::measure(s, &pose, &self.bed, &mut self.rng_dvl);
            self.ensemble = self.ensemble.wrapping_add(1) & 0xFF_FFFF;
            let mut rec = match s.format {
                DvlFormat::Pd0 => dvl_model::encode_pd0(&m, t, self.ensemble, s),
                DvlFormat::Wrz => dvl_model::encode_wrz(&m, t, s),
            };
            if self.corrupt(&mut rec) {
                self.corrupted_dvl += 1;
            }
            out.dvl = rec;
        }
        let dt = STEP_US as f64 * 1e-6;
        out.events = self.vehicle.step(dt, &self.bed);
        self.t_us += STEP_US;
        out
    }

    /// With probability `faults.corrupt_rate`, flip one byte of `rec`.
    fn corrupt(&mut self, rec: &mut [u8]) -> bool {
        let p = self.scenario.faults.corrupt_rate;
        if p > 0.0 && !rec.is_empty() && self.rng_fault.random_bool(p) {
            let k = self.rng_fault.random_range(0..rec.len());
            rec[k] ^= self.rng_fault.random_range(1..=255u8);
            true
        } else {
            false
        }
    }
}

/// Waypoints per dive in [`mission_from_plan`]: start, end, and the surface at the end.
pub const WAYPOINTS_PER_DIVE: usize = 3;

/// The mission a plan becomes in offline mode (and what the link uploads): per dive, its start
/// and end at the dive depth or altitude, then a surface point at its end.
pub fn mission_from_plan(plan: &PlanFile, z: Vertical) -> Vec<LocalWaypoint> {
    plan.dives
        .iter()
        .flat_map(|d| {
            [
                LocalWaypoint {
                    x: d.start[0],
                    y: d.start[1],
                    z,
                },
                LocalWaypoint {
                    x: d.end[0],
                    y: d.end[1],
                    z,
                },
                LocalWaypoint {
                    x: d.end[0],
                    y: d.end[1],
                    z: Vertical::Depth(0.0),
                },
            ]
        })
        .collect()
}

/// Everything an offline run recorded.
#[derive(Debug, Default)]
pub struct Recording {
    /// Sidescan bytes (`.81S` records).
    pub sonar: Vec<u8>,
    /// DVL bytes in the scenario's DVL format.
    pub dvl: Vec<u8>,
    /// The true vehicle state at each record.
    pub truth: Vec<TruthRow>,
    /// Mission items reached, in order.
    pub reached: Vec<usize>,
    /// When each of them was reached, simulated µs since the Unix epoch.
    pub reached_us: Vec<u64>,
    /// Whether the whole mission was flown.
    pub completed: bool,
    /// Simulated seconds flown.
    pub duration: f64,
}

impl Recording {
    /// When each dive ended (its surface waypoint reached), in dive order; a dive cut off by
    /// the time limit has none.
    pub fn dive_ends_us(&self) -> Vec<u64> {
        self.reached
            .iter()
            .zip(&self.reached_us)
            .filter(|(k, _)| *k % WAYPOINTS_PER_DIVE == WAYPOINTS_PER_DIVE - 1)
            .map(|(_, t)| *t)
            .collect()
    }
}

/// Fly `plan` directly (no link) until the mission ends or `max_duration` simulated seconds.
pub fn record(
    scenario: Scenario,
    bed: Lakebed,
    plan: &PlanFile,
    max_duration: Option<f64>,
) -> Recording {
    let mut sim = Sim::flying(scenario, bed, plan);
    let mut rec = Recording::default();
    let limit_us = max_duration.map(|d| (d * 1e6) as u64);
    loop {
        if limit_us.is_some_and(|l| sim.t_us - sim.start_us >= l) {
            break;
        }
        let out = sim.step();
        rec.sonar.extend_from_slice(&out.sonar);
        rec.dvl.extend_from_slice(&out.dvl);
        rec.truth.extend(out.truth);
        for e in out.events {
            match e {
                VehicleEvent::Reached(k) => {
                    rec.reached.push(k);
                    rec.reached_us.push(sim.t_us);
                }
                VehicleEvent::MissionComplete => rec.completed = true,
            }
        }
        if rec.completed {
            break;
        }
    }
    rec.duration = sim.elapsed();
    rec
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::file::Dive;

    fn plan() -> PlanFile {
        PlanFile::new(vec![Dive::new([10.0, 20.0], [40.0, 20.0])])
    }

    #[test]
    fn streams_run_at_their_rates_and_the_mission_completes() {
        let s = Scenario::default();
        let r = record(s, Lakebed::PaperSite, &plan(), None);
        assert!(r.completed);
        assert_eq!(r.reached, vec![0, 1, 2]);
        let pings = r.sonar.len() / s81::RECORD_LEN;
        assert_eq!(r.sonar.len() % s81::RECORD_LEN, 0);
        // 10 pings/s, 5 ensembles/s, 10 truth rows/s.
        let n = (r.duration * 10.0).round() as usize;
        assert!(pings.abs_diff(n) <= 1, "{pings} pings in {} s", r.duration);
        assert!(r.truth.len().abs_diff(n) <= 1);
        // A 30 m transect at 1.5 m/s, plus diving and surfacing.
        assert!((20.0..60.0).contains(&r.duration), "{}", r.duration);
        let deepest = r.truth.iter().map(|t| t.depth).fold(0.0, f64::max);
        assert!((deepest - 2.0).abs() < 1e-6);
    }

    #[test]
    fn same_seed_same_bytes_other_seed_other_noise() {
        let a = record(Scenario::default(), Lakebed::PaperSite, &plan(), Some(10.0));
        let b = record(Scenario::default(), Lakebed::PaperSite, &plan(), Some(10.0));
        let s2 = Scenario {
            seed: 2,
            ..Scenario::default()
        };
        let c = record(s2, Lakebed::PaperSite, &plan(), Some(10.0));
        assert_eq!(a.sonar, b.sonar);
        assert_eq!(a.dvl, b.dvl);
        assert_ne!(a.sonar, c.sonar);
        assert_ne!(a.dvl, c.dvl);
        // The trajectory does not depend on the noise.
        assert_eq!(a.truth, c.truth);
    }
}

#[cfg(test)]
#[path = "decode_tests.rs"]
mod decode_tests;

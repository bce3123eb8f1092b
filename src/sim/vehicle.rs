//! The simulated vehicle: waypoint following with turn-rate and dive/climb-rate limits, depth
//! or altitude hold per mission item, surfacing at the end. Pure: `step(dt)` moves it.

use crate::geo::wrap_heading;
use crate::lakebed::Lakebed;

use super::scenario::VehicleSettings;

/// What a mission item asks of the vertical axis: the link's own type, one meaning.
pub use crate::link::mission::Vertical;

/// A waypoint in local metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalWaypoint {
    /// Local x (east), m.
    pub x: f64,
    /// Local y (north), m.
    pub y: f64,
    /// Depth or altitude to fly at.
    pub z: Vertical,
}

/// What happened during one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VehicleEvent {
    /// Mission item `seq` (index into the waypoint list) was reached.
    Reached(usize),
    /// The last item was reached: the vehicle idles at the surface.
    MissionComplete,
}

/// The vehicle's true state at an instant, as the sensors see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruePose {
    /// Local x (east), m.
    pub x: f64,
    /// Local y (north), m.
    pub y: f64,
    /// Depth below the surface, metres.
    pub depth: f64,
    /// Degrees clockwise from north.
    pub heading: f64,
    /// Velocity east, north, down, m/s.
    pub velocity: [f64; 3],
}

/// How far ahead (seconds at the current velocity) the minimum altitude is kept.
const LOOKAHEAD_S: f64 = 3.0;

/// Below this depth the vehicle counts as surfaced (antenna out: GPS fix), metres.
pub const SURFACE_DEPTH: f64 = 0.2;

/// Position, attitude and mission progress of the vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct Vehicle {
    /// Speeds and dive profile.
    pub settings: VehicleSettings,
    /// Local x (east), m.
    pub x: f64,
    /// Local y (north), m.
    pub y: f64,
    /// Depth below the surface, metres (≥ 0).
    pub depth: f64,
    /// Degrees clockwise from north.
    pub heading: f64,
    /// Speed over ground, m/s.
    pub speed: f64,
    /// Vertical speed, m/s, positive down.
    pub vz: f64,
    /// The mission and the index of the item being flown (`None`: idle at the surface).
    pub mission: Vec<LocalWaypoint>,
    /// Index into `mission` of the item being flown.
    pub current: Option<usize>,
}

impl Vehicle {
    /// A vehicle floating at `(x, y)` heading north, with no mission.
    pub fn new(settings: VehicleSettings, x: f64, y: f64) -> Self {
        Vehicle {
            settings,
            x,
            y,
            depth: 0.0,
            heading: 0.0,
            speed: 0.0,
            vz: 0.0,
            mission: Vec::new(),
            current: None,
        }
    }

    /// Replace the mission (not yet started).
    pub fn set_mission(&mut self, mission: Vec<LocalWaypoint>) {
        self.mission = mission;
        self.current = None;
    }

    /// Start (or restart) the mission from item `seq`.
    pub fn start(&mut self, seq: usize) {
        self.current = (seq < self.mission.len()).then_some(seq);
    }

    /// Abandon the mission and idle at the surface (after a reboot).
    pub fn stop(&mut self) {
        self.current = None;
    }

    /// Whether the vehicle is at the surface (depth ≤ [`SURFACE_DEPTH`]).
    pub fn surfaced(&self) -> bool {
        self.depth <= SURFACE_DEPTH
    }

    /// The true state the sensors see now.
    pub fn pose(&self) -> TruePose {
        let (ve, vn) = self.velocity();
        TruePose {
            x: self.x,
            y: self.y,
            depth: self.depth,
            heading: self.heading,
            velocity: [ve, vn, self.vz],
        }
    }

    /// Horizontal velocity, east and north, m/s.
    pub fn velocity(&self) -> (f64, f64) {
        let h = self.heading.to_radians();
        (self.speed * h.sin(), self.speed * h.cos())
    }

    /// Advance `dt` seconds over `bed`; returns what was reached.
    pub fn step(&mut self, dt: f64, bed: &Lakebed) -> Vec<VehicleEvent> {
        let mut events = Vec::new();
        let s = &self.settings;
        let bed_depth = bed.depth(self.x, self.y);
        // The depth floor looks a few seconds ahead, so a rising bed is climbed in time.
        let (ve, vn) = self.velocity();
        let ahead = bed.depth(self.x + LOOKAHEAD_S * ve, self.y + LOOKAHEAD_S * vn);
        let floor_depth = match (bed_depth, ahead) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        let Some(k) = self.current else {
            // Idle: float up and drift to a stop.
            self.speed = 0.0;
            self.vertical(dt, 0.0, floor_depth);
            return events;
        };
        let wp = self.mission[k];
        let (dx, dy) = (wp.x - self.x, wp.y - self.y);
        let dist = dx.hypot(dy);
        let target_depth = match wp.z {
            Vertical::Depth(d) => d,
            Vertical::Altitude(a) => bed_depth.map_or(0.0, |b| (b - a).max(0.0)),
        };
        // Reached when within the radius horizontally; a surface item also needs the surface.
        let at_depth = target_depth > SURFACE_DEPTH || self.depth <= SURFACE_DEPTH;
        if dist <= s.acceptance_radius && at_depth {
            events.push(VehicleEvent::Reached(k));
            if k + 1 < self.mission.len() {
                self.current = Some(k + 1);
            } else {
                self.current = None;
                events.push(VehicleEvent::MissionComplete);
            }
            self.vertical(dt, target_depth, floor_depth);
            return events;
        }
        // Turn towards the waypoint at most at the turn rate; slow down in sharp turns so a
        // waypoint inside the turning circle is not orbited forever.
        let bearing = wrap_heading(dx.atan2(dy).to_degrees());
        let err = (bearing - self.heading + 540.0).rem_euclid(360.0) - 180.0;
        let max_turn = s.turn_rate * dt;
        self.heading = wrap_heading(self.heading + err.clamp(-max_turn, max_turn));
        let cruise = s.speed * err.to_radians().cos().clamp(0.15, 1.0);
        // Slow down on the last metres so the vehicle does not overshoot by a whole step.
        self.speed = cruise.min(dist / dt.max(1e-9));
        let h = self.heading.to_radians();
        self.x += self.speed * h.sin() * dt;
        self.y += self.speed * h.cos() * dt;
        self.vertical(dt, target_depth, floor_depth);
        events
    }

    /// Move towards `target` depth within the rate limits and the minimum altitude.
    fn vertical(&mut self, dt: f64, target: f64, bed_depth: Option<f64>) {
        let s = &self.settings;
        let floor = bed_depth.map_or(f64::INFINITY, |b| (b - s.min_altitude).max(0.0));
        let target = target.min(floor).max(0.0);
        let dz = (target - self.depth).clamp(-s.climb_rate * dt, s.dive_rate * dt);
        self.depth = (self.depth + dz).max(0.0);
        self.vz = dz / dt.max(1e-9);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fly(v: &mut Vehicle, bed: &Lakebed, secs: f64) -> Vec<VehicleEvent> {
        let mut ev = Vec::new();
        for _ in 0..(secs / 0.01) as usize {
            ev.extend(v.step(0.01, bed));
        }
        ev
    }

    #[test]
    fn flies_a_dive_within_the_limits_and_surfaces() {
        let bed = Lakebed::Flat { depth: 10.0 };
        let mut v = Vehicle::new(VehicleSettings::default(), 0.0, 0.0);
        v.set_mission(vec![
            LocalWaypoint {
                x: 0.0,
                y: 0.0,
                z: Vertical::Depth(3.0),
            },
            LocalWaypoint {
                x: 60.0,
                y: 0.0,
                z: Vertical::Depth(3.0),
            },
            LocalWaypoint {
                x: 60.0,
                y: 0.0,
                z: Vertical::Depth(0.0),
            },
        ]);
        v.start(0);
        let mut last = v.clone();
        let mut max_depth: f64 = 0.0;
        let mut ev = Vec::new();
        for _ in 0..12_000 {
            ev.extend(v.step(0.01, &bed));
            let turn = (v.heading - last.heading + 540.0).rem_euclid(360.0) - 180.0;
            assert!(turn.abs() <= 15.0 * 0.01 + 1e-9);
            assert!(v.depth - last.depth <= 0.3 * 0.01 + 1e-9);
            assert!(last.depth - v.depth <= 0.5 * 0.01 + 1e-9);
            assert!(v.speed <= 1.5 + 1e-9);
            max_depth = max_depth.max(v.depth);
            last = v.clone();
        }
        assert_eq!(
            ev,
            vec![
                VehicleEvent::Reached(0),
                VehicleEvent::Reached(1),
                VehicleEvent::Reached(2),
                VehicleEvent::MissionComplete
            ]
        );
        assert!((max_depth - 3.0).abs() < 1e-6, "{max_depth}");
        assert!(v.surfaced() && (v.x - 60.0).abs() < 2.5);
    }

    #[test]
    fn altitude_hold_follows_the_bed_and_keeps_off_it() {
        let bed = Lakebed::Slope {
            depth: 8.0,
            gx: 0.05,
            gy: 0.0,
        };
        let mut v = Vehicle::new(VehicleSettings::default(), 0.0, 0.0);
        v.set_mission(vec![LocalWaypoint {
            x: 100.0,
            y: 0.0,
            z: Vertical::Altitude(3.0),
        }]);
        v.start(0);
        fly(&mut v, &bed, 40.0);
        let alt = bed.depth(v.x, v.y).unwrap() - v.depth;
        assert!((alt - 3.0).abs() < 0.2, "altitude {alt}");
        // A depth below the bed is clamped to the minimum altitude.
        v.set_mission(vec![LocalWaypoint {
            x: 200.0,
            y: 0.0,
            z: Vertical::Depth(50.0),
        }]);
        v.start(0);
        fly(&mut v, &bed, 30.0);
        let alt = bed.depth(v.x, v.y).unwrap() - v.depth;
        assert!(alt >= 0.9, "altitude {alt}");
    }

    #[test]
    fn a_waypoint_behind_is_reached_not_orbited() {
        let bed = Lakebed::Flat { depth: 10.0 };
        let mut v = Vehicle::new(VehicleSettings::default(), 0.0, 0.0);
        v.heading = 0.0;
        v.set_mission(vec![LocalWaypoint {
            x: 0.0,
            y: -3.0,
            z: Vertical::Depth(0.0),
        }]);
        v.start(0);
        let ev = fly(&mut v, &bed, 60.0);
        assert!(ev.contains(&VehicleEvent::MissionComplete), "{v:?}");
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
        /// Any mission in the lake is flown to its end within the rate limits, in a time
        /// bounded by its length.
        #[test]
        fn any_mission_is_flown_within_the_limits(
            wps in proptest::collection::vec((0.0..100.0f64, 0.0..50.0f64, 0.0..6.0f64), 1..6),
            heading in 0.0..360.0f64,
        ) {
            let bed = Lakebed::PaperSite;
            let mut v = Vehicle::new(VehicleSettings::default(), 50.0, 25.0);
            v.heading = heading;
            let mission: Vec<LocalWaypoint> = wps
                .iter()
                .map(|&(x, y, d)| LocalWaypoint { x, y, z: Vertical::Depth(d) })
                .collect();
            let mut length = 0.0;
            let (mut px, mut py) = (50.0, 25.0);
            for w in &mission {
                length += (w.x - px).hypot(w.y - py);
                (px, py) = (w.x, w.y);
            }
            v.set_mission(mission.clone());
            v.start(0);
            // Slow in turns, plus diving and surfacing: generous but finite.
            let limit = (length / 1.5 * 1.5 + 60.0 * mission.len() as f64) / 0.01;
            let mut reached = Vec::new();
            let mut last = v.clone();
            let mut steps = 0usize;
            while v.current.is_some() && (steps as f64) < limit {
                for e in v.step(0.01, &bed) {
                    if let VehicleEvent::Reached(k) = e {
                        reached.push(k);
                    }
                }
                let turn = (v.heading - last.heading + 540.0).rem_euclid(360.0) - 180.0;
                proptest::prop_assert!(turn.abs() <= 15.0 * 0.01 + 1e-9);
                proptest::prop_assert!(v.depth - last.depth <= 0.3 * 0.01 + 1e-9);
                proptest::prop_assert!(last.depth - v.depth <= 0.5 * 0.01 + 1e-9);
                let alt = bed.depth(v.x, v.y).unwrap() - v.depth;
                // The floor is kept ahead of the vehicle; a centimetre of lag at most.
                proptest::prop_assert!(alt >= 0.99, "altitude {}", alt);
                last = v.clone();
                steps += 1;
            }
            proptest::prop_assert_eq!(reached, (0..mission.len()).collect::<Vec<_>>());
        }
    }
}

//! Vehicle state from the autopilot's messages (position and depth, armed and mode, mission
//! progress, GPS fixes) and the events the daemon acts on, e.g. "surfaced, dive n finished".
//! Pure: the receive time is an argument ([`Micros`], Unix time).
//!
//! "Surfaced" is judged from depth, not from "surface item reached" (ArduSub reports that
//! item reached metres down): after a dive's last item is reached, the vehicle must stay
//! shallower than a threshold for a hold time; the GPS fix at the surface comes with the
//! event as a second witness. GPS is summarised: one event when the fix is gained or lost.

use crate::geo::LatLon;
use crate::nav::GpsFix;

use super::dialect::*;
use super::machine::{LinkInput, Micros, Output};
use super::mission::Mission;

/// The latest known state; `None` until the message that carries it arrived.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VehicleState {
    /// The autopilot's heartbeat is being heard (set by the link driver from [`Peer`]).
    ///
    /// [`Peer`]: super::peer::Peer
    pub autopilot_alive: bool,
    /// Latitude, degrees (GLOBAL_POSITION_INT).
    pub lat: Option<f64>,
    /// Longitude, degrees (GLOBAL_POSITION_INT).
    pub lon: Option<f64>,
    /// Metres below the surface (−relative altitude).
    pub depth: Option<f64>,
    /// Degrees clockwise from north.
    pub heading: Option<f64>,
    /// Whether the autopilot reports itself armed (HEARTBEAT).
    pub armed: Option<bool>,
    /// Autopilot-specific mode number (ArduSub: 3 auto, 19 manual, …).
    pub custom_mode: Option<u32>,
    /// Autopilot and vehicle type from the heartbeat (for mode names).
    pub autopilot_type: Option<(MavAutopilot, MavType)>,
    /// Show modes by name where known (`link.autopilot = "ardusub"`), else as numbers.
    pub mode_names: bool,
    /// The autopilot's system state (HEARTBEAT `system_status`: STANDBY, ACTIVE, …).
    pub system_status: Option<MavState>,
    /// Seq of the mission item being flown (MISSION_CURRENT).
    pub mission_current: Option<u16>,
    /// Mission items the autopilot holds (MISSION_CURRENT `total`); `None` when unreported.
    pub mission_total: Option<u16>,
    /// Seq of the last item reached (MISSION_ITEM_REACHED) since the mission was set.
    pub last_reached: Option<u16>,
    /// GPS fix type of the last GPS_RAW_INT (none, 2D, 3D, RTK, …).
    pub gps_fix_type: Option<GpsFixType>,
    /// Satellites visible (GPS_RAW_INT); `None` when unknown.
    pub satellites: Option<u8>,
    /// The last usable fix (3D, at the surface).
    pub last_fix: Option<GpsFix>,
    /// Dives finished (surface point reached) since the mission was set.
    pub dives_finished: usize,
    /// Text of the last STATUSTEXT.
    pub last_status_text: Option<String>,
    /// 3D fixes reported while deeper than [`MAX_FIX_DEPTH_M`] (not emitted).
    pub submerged_fixes_ignored: u64,
    /// Usable fixes (3D, at the surface) received.
    pub gps_fixes: u64,
    /// A usable fix is held now (the last GPS report had one).
    pub has_fix: bool,
    /// The dive whose last item was reached, waiting to be seen at the surface.
    pub surfacing_dive: Option<usize>,
}

impl VehicleState {
    /// The mode as the autopilot's manual names it (ArduSub), else its number.
    pub fn mode_text(&self) -> Option<String> {
        let m = self.custom_mode?;
        Some(match self.mode_name_of(m) {
            Some(n) => n.to_string(),
            None => m.to_string(),
        })
    }

    /// The name of custom mode `m` for this autopilot, if names are on and known.
    pub fn mode_name_of(&self, m: u32) -> Option<&'static str> {
        self.autopilot_type
            .filter(|_| self.mode_names)
            .and_then(|(a, t)| mode_name(a, t, m))
    }
}

/// The name of custom mode `mode` for this autopilot and vehicle type, where known: ArduSub
/// (ArduPilot on a submarine) modes as its documentation numbers them.
pub fn mode_name(autopilot: MavAutopilot, vehicle: MavType, mode: u32) -> Option<&'static str> {
    if autopilot != MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA
        || vehicle != MavType::MAV_TYPE_SUBMARINE
    {
        return None;
    }
    Some(match mode {
        0 => "STABILIZE",
        1 => "ACRO",
        2 => "ALT_HOLD",
        3 => "AUTO",
        4 => "GUIDED",
        7 => "CIRCLE",
        9 => "SURFACE",
        16 => "POSHOLD",
        19 => "MANUAL",
        _ => return None,
    })
}

/// When a dive counts as finished: shallower than `depth` m for `hold_us` after its last
/// item was reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceRule {
    /// Shallower than this counts as the surface, m.
    pub depth: f64,
    /// For this long, µs.
    pub hold_us: Micros,
}

impl Default for SurfaceRule {
    fn default() -> Self {
        SurfaceRule {
            depth: 0.3,
            hold_us: 2_000_000,
        }
    }
}

/// GPS fixes count only this close to the surface (m); the antenna is dry only there.
pub const MAX_FIX_DEPTH_M: f64 = 1.0;

/// What the monitor reports.
#[derive(Debug, Clone, PartialEq)]
pub enum MonitorEvent {
    /// Armed or disarmed (a change).
    Armed(bool),
    /// A new autopilot custom mode.
    ModeChanged(u32),
    /// A new MISSION_CURRENT seq.
    MissionCurrent(u16),
    /// MISSION_ITEM_REACHED for this seq.
    ItemReached(u16),
    /// Dive `dive` (0-based) is over: the vehicle is back at the surface after its last
    /// item. `fix`: the GPS fix that witnessed it, if one came in at the surface.
    Surfaced {
        /// 0-based dive index.
        dive: usize,
        /// The fix at the surface, if any.
        fix: Option<GpsFix>,
    },
    /// A position fix from the GPS (3D or better, at the surface): telemetry, every one.
    GpsFix(GpsFix),
    /// The GPS has a usable fix again (after none, or at the start).
    GpsFixGained(GpsFix),
    /// The GPS reports no usable fix any more (dived, or lost the sky).
    GpsFixLost,
    /// A STATUSTEXT from the autopilot.
    StatusText(MavSeverity, String),
}

/// Follows the autopilot's telemetry and mission progress: messages in, the
/// [`VehicleState`] kept and [`MonitorEvent`]s out.
#[derive(Debug, Clone, Default)]
pub struct Monitor {
    state: VehicleState,
    system_id: u8,
    mission: Option<Mission>,
    rule: SurfaceRule,
    /// Since when the vehicle has been shallower than the rule's depth while a dive waits.
    shallow_since: Option<Micros>,
    /// The fix taken at the surface while a dive waits.
    surface_fix: Option<GpsFix>,
    /// The autopilot has reported the mission set here as active (`MISSION_CURRENT`), so its
    /// later `MISSION_CURRENT`s are about this mission, not the one it held before.
    active_seen: bool,
}

impl Monitor {
    /// Watch messages from autopilot `system_id` (0: any).
    pub fn new(system_id: u8) -> Self {
        let mut m = Monitor {
            system_id,
            ..Default::default()
        };
        m.state.mode_names = true;
        m
    }

    /// Watch `[link]`'s autopilot with its surfacing rule.
    pub fn from_config(cfg: &super::LinkConfig) -> Self {
        let mut m = Monitor {
            rule: SurfaceRule {
                depth: cfg.surfaced_depth_m,
                hold_us: super::machine::micros(cfg.surfaced_hold()),
            },
            ..Self::new(cfg.system_id)
        };
        m.state.mode_names = cfg.autopilot == super::config::AutopilotProfile::Ardusub;
        m
    }

    #[cfg(test)]
    fn with_rule(mut self, rule: SurfaceRule) -> Self {
        self.rule = rule;
        self
    }

    /// The vehicle state as last reported.
    pub fn state(&self) -> &VehicleState {
        &self.state
    }

    /// The mission being flown, so reached seqs map to dives.
    pub fn set_mission(&mut self, mission: Mission) {
        self.mission = Some(mission);
        self.state.dives_finished = 0;
        self.state.last_reached = None;
        self.state.surfacing_dive = None;
        self.shallow_since = None;
        self.active_seen = false;
    }

    /// A mission the autopilot is known to hold and fly (read back and matched after a
    /// restart): its `MISSION_CURRENT`s are about it from the first, "complete" included.
    pub fn adopt_mission(&mut self, mission: Mission) {
        self.set_mission(mission);
        self.active_seen = true;
    }

    pub(crate) fn set_system_id(&mut self, system_id: u8) {
        self.system_id = system_id;
    }

    /// Whether the autopilot is heard (shown in the state).
    pub fn set_alive(&mut self, alive: bool) {
        self.state.autopilot_alive = alive;
    }

    /// Feed a message (received at `now`, Unix µs) or a tick.
    pub fn handle(&mut self, now: Micros, input: LinkInput<'_>) -> Output<MonitorEvent> {
        let mut events = match input {
            LinkInput::Message(sys, _, msg) => self.on_message(now, sys, msg),
            LinkInput::Tick | LinkInput::Cancel => vec![],
        };
        events.extend(self.check_surface(now));
        Output {
            send: vec![],
            wake_at: self.shallow_since.map(|t| t + self.rule.hold_us),
            events,
        }
    }

    /// While a dive waits: shallow long enough → surfaced; deeper again → start over.
    fn check_surface(&mut self, now: Micros) -> Option<MonitorEvent> {
        let dive = self.state.surfacing_dive?;
        let shallow = self.state.depth.is_some_and(|d| d < self.rule.depth);
        if !shallow {
            self.shallow_since = None;
            self.surface_fix = None;
            return None;
        }
        let since = *self.shallow_since.get_or_insert(now);
        if now < since + self.rule.hold_us {
            return None;
        }
        let s = &mut self.state;
        s.dives_finished = s.dives_finished.max(dive + 1);
        s.surfacing_dive = None;
        self.shallow_since = None;
        let fix = self.surface_fix.take();
        tracing::info!(
            dive,
            depth = s.depth,
            gps_fix = fix.is_some(),
            "surfaced: dive finished"
        );
        if fix.is_none() {
            tracing::warn!(dive, "surfaced by depth, but no GPS fix yet");
        }
        Some(MonitorEvent::Surfaced { dive, fix })
    }

    /// `MISSION_ITEM_REACHED` is sent once and a lossy link drops it; a dive must not be
    /// lost with it. Once the autopilot has reported this mission active, its current item
    /// moving past a dive's surface point says that dive ended (at the surface: counted at
    /// once, the vehicle has moved on), and "complete" says the last one was reached (then
    /// the depth rule decides as usual).
    fn infer_reached(&mut self, c: &MISSION_CURRENT_DATA) -> Option<MonitorEvent> {
        let m = self.mission.as_ref()?;
        if c.total as usize != m.items.len() {
            return None;
        }
        match c.mission_state {
            MissionState::MISSION_STATE_ACTIVE => self.active_seen = true,
            MissionState::MISSION_STATE_COMPLETE if self.active_seen => {}
            _ => return None,
        }
        let s = &mut self.state;
        let complete = c.mission_state == MissionState::MISSION_STATE_COMPLETE;
        let waiting = s.surfacing_dive.map_or(s.dives_finished, |d| d + 1);
        if complete {
            let last = m.surface_seq.len().checked_sub(1)?;
            if waiting <= last {
                tracing::warn!(
                    dive = last,
                    "mission complete without its last item reached being heard; waiting for the surface"
                );
                s.surfacing_dive = Some(last);
                self.shallow_since = None;
            }
            return None;
        }
        let passed = m.surface_seq.iter().rposition(|&q| q < c.seq)?;
        if passed < waiting {
            return None;
        }
        tracing::warn!(
            dive = passed,
            current = c.seq,
            "dive ended unheard (its last item reached was lost); counted from the current item"
        );
        s.dives_finished = passed + 1;
        s.surfacing_dive = None;
        self.shallow_since = None;
        Some(MonitorEvent::Surfaced {
            dive: passed,
            fix: self.surface_fix.take(),
        })
    }

    fn on_message(&mut self, t_us: Micros, sys: u8, msg: &MavMessage) -> Vec<MonitorEvent> {
        if self.system_id != 0 && sys != self.system_id {
            return vec![];
        }
        let s = &mut self.state;
        let mut ev = vec![];
        match msg {
            MavMessage::HEARTBEAT(hb) => {
                if hb.autopilot == MavAutopilot::MAV_AUTOPILOT_INVALID {
                    return ev;
                }
                let armed = hb
                    .base_mode
                    .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                if s.armed != Some(armed) {
                    s.armed = Some(armed);
                    ev.push(MonitorEvent::Armed(armed));
                }
                if s.custom_mode != Some(hb.custom_mode) {
                    s.custom_mode = Some(hb.custom_mode);
                    ev.push(MonitorEvent::ModeChanged(hb.custom_mode));
                }
                s.system_status = Some(hb.system_status);
                s.autopilot_type = Some((hb.autopilot, hb.mavtype));
            }
            MavMessage::GLOBAL_POSITION_INT(p) => {
                let ll = LatLon::from_deg_e7(p.lat, p.lon);
                s.lat = Some(ll.lat);
                s.lon = Some(ll.lon);
                // (+ 0.0: at the surface say 0, not -0.)
                s.depth = Some(-(p.relative_alt as f64) / 1000.0 + 0.0);
                // 65535 means unknown.
                s.heading = (p.hdg != u16::MAX).then(|| p.hdg as f64 / 100.0);
            }
            MavMessage::MISSION_CURRENT(c) => {
                s.mission_total = (c.total != u16::MAX && c.total != 0).then_some(c.total);
                if s.mission_current != Some(c.seq) {
                    s.mission_current = Some(c.seq);
                    ev.push(MonitorEvent::MissionCurrent(c.seq));
                }
                ev.extend(self.infer_reached(c));
            }
            // Autopilots repeat it; report each seq once in a row.
            MavMessage::MISSION_ITEM_REACHED(r) if s.last_reached != Some(r.seq) => {
                s.last_reached = Some(r.seq);
                ev.push(MonitorEvent::ItemReached(r.seq));
                if let Some(dive) = self.mission.as_ref().and_then(|m| m.dive_ending_at(r.seq)) {
                    // Reached is not surfaced: wait for the depth (check_surface).
                    tracing::info!(
                        dive,
                        seq = r.seq,
                        depth = s.depth,
                        "dive's last item reached"
                    );
                    s.surfacing_dive = Some(dive);
                    self.shallow_since = None;
                    self.surface_fix = None;
                }
            }
            MavMessage::GPS_RAW_INT(g) => {
                s.gps_fix_type = Some(g.fix_type);
                s.satellites = (g.satellites_visible != u8::MAX).then_some(g.satellites_visible);
                // Below the surface a "fix" is the receiver's stale last one: never pass it on
                // to reset dead reckoning.
                let submerged = s.depth.is_some_and(|d| d > MAX_FIX_DEPTH_M);
                let three_d = g.fix_type as u8 >= GpsFixType::GPS_FIX_TYPE_3D_FIX as u8;
                if submerged && three_d {
                    s.submerged_fixes_ignored += 1;
                }
                if (!three_d || submerged) && s.has_fix {
                    s.has_fix = false;
                    tracing::info!("GPS fix lost");
                    ev.push(MonitorEvent::GpsFixLost);
                }
                if three_d && !submerged {
                    // h_acc (mm) when the extension is present, else eph (HDOP × 100) unknown.
                    let h_acc = (g.h_acc > 0).then(|| g.h_acc as f64 / 1000.0);
                    let ll = LatLon::from_deg_e7(g.lat, g.lon);
                    // The fix's own time when the receiver gives Unix time (after 2001), so it
                    // lines up with the sensor records' clocks; else the receive time.
                    let t_us = if g.time_usec > 1_000_000_000_000_000 {
                        g.time_usec
                    } else {
                        t_us
                    };
                    let fix = GpsFix {
                        t_us,
                        lat: ll.lat,
                        lon: ll.lon,
                        h_acc,
                    };
                    s.last_fix = Some(fix);
                    s.gps_fixes += 1;
                    if !s.has_fix {
                        s.has_fix = true;
                        tracing::info!(lat = fix.lat, lon = fix.lon, "GPS fix gained");
                        ev.push(MonitorEvent::GpsFixGained(fix));
                    }
                    if s.surfacing_dive.is_some() {
                        self.surface_fix = Some(fix);
                    }
                    ev.push(MonitorEvent::GpsFix(fix));
                }
            }
            MavMessage::STATUSTEXT(t) => {
                let text = t.text.to_str().unwrap_or("").to_string();
                s.last_status_text = Some(text.clone());
                ev.push(MonitorEvent::StatusText(t.severity, text));
            }
            _ => {}
        }
        ev
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geo::{LatLon, LocalFrame};
    use crate::link::mission::{build, MissionOptions, Vertical};
    use crate::plan::{Dive, PlanFile};

    /// `dives` as a mission at 3 m depth, with a home item, in a frame at 47° N 8° E.
    fn mission_of(dives: Vec<Dive>) -> Mission {
        let opts = MissionOptions {
            vertical: Vertical::Depth(3.0),
            home_item: true,
            acceptance_radius: 2.0,
            surface_depth: 0.1,
        };
        build(
            &PlanFile::new(dives),
            &LocalFrame::new(LatLon::new(47.0, 8.0)),
            &opts,
        )
        .unwrap()
    }

    fn two_dives() -> Mission {
        mission_of(vec![
            Dive::new([0.0, 0.0], [50.0, 0.0]),
            Dive::new([50.0, 10.0], [0.0, 10.0]),
        ])
    }

    #[test]
    fn state_and_events_follow_the_messages() {
        let mut m = Monitor::new(1);
        m.set_mission(two_dives());
        let hb = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 3,
            mavtype: MavType::MAV_TYPE_SUBMARINE,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED,
            ..Default::default()
        });
        assert_eq!(
            m.on_message(0, 1, &hb),
            vec![MonitorEvent::Armed(true), MonitorEvent::ModeChanged(3)]
        );
        assert!(m.on_message(0, 1, &hb).is_empty());
        assert!(m.on_message(0, 2, &hb).is_empty(), "other system");
        let pos = MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
            lat: 470_000_100,
            lon: 80_000_000,
            relative_alt: -2500,
            hdg: 9000,
            ..Default::default()
        });
        m.on_message(0, 1, &pos);
        let s = m.state();
        assert_eq!((s.depth, s.heading), (Some(2.5), Some(90.0)));
        let reached = |seq| MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq });
        assert_eq!(
            m.on_message(0, 1, &reached(2)),
            vec![MonitorEvent::ItemReached(2)]
        );
        // The surface item reached at 2.5 m is not "surfaced" (ArduSub does just that).
        assert_eq!(
            m.on_message(0, 1, &reached(3)),
            vec![MonitorEvent::ItemReached(3)]
        );
        assert!(m.on_message(0, 1, &reached(3)).is_empty(), "repeat");
        assert_eq!(m.state().surfacing_dive, Some(0));
        let at = |depth_mm: i32| {
            MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                relative_alt: -depth_mm,
                ..Default::default()
            })
        };
        let msg = |m: &mut Monitor, t, x: &MavMessage| m.handle(t, LinkInput::Message(1, 1, x));
        assert!(msg(&mut m, 9_000_000, &at(2500)).events.is_empty());
        // Up at 0.1 m from 10 s: surfaced once it has held 2 s, not before.
        let o = msg(&mut m, 10_000_000, &at(100));
        assert!(o.events.is_empty());
        assert_eq!(o.wake_at, Some(12_000_000));
        assert!(m.handle(11_999_999, LinkInput::Tick).events.is_empty());
        assert_eq!(
            m.handle(12_000_000, LinkInput::Tick).events,
            vec![MonitorEvent::Surfaced { dive: 0, fix: None }]
        );
        assert!(
            m.handle(13_000_000, LinkInput::Tick).events.is_empty(),
            "once"
        );
        m.on_message(0, 1, &reached(6));
        msg(&mut m, 20_000_000, &at(50));
        msg(&mut m, 23_000_000, &at(50));
        assert_eq!(m.state().dives_finished, 2);
        assert_eq!(m.state().mode_text().as_deref(), Some("AUTO"));
    }

    #[test]
    fn only_3d_fixes_become_gps_fixes() {
        let mut m = Monitor::new(0);
        let raw = |fix_type| {
            MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
                lat: 470_000_000,
                lon: 80_000_000,
                fix_type,
                satellites_visible: 9,
                h_acc: 1500,
                ..Default::default()
            })
        };
        assert!(m
            .on_message(5, 1, &raw(GpsFixType::GPS_FIX_TYPE_NO_FIX))
            .is_empty());
        let ev = m.on_message(7, 1, &raw(GpsFixType::GPS_FIX_TYPE_3D_FIX));
        let fix = GpsFix {
            t_us: 7,
            lat: 47.0,
            lon: 8.0,
            h_acc: Some(1.5),
        };
        assert_eq!(
            ev,
            vec![MonitorEvent::GpsFixGained(fix), MonitorEvent::GpsFix(fix)]
        );
        // The next fix is telemetry only: gained is said once.
        assert_eq!(
            m.on_message(7, 1, &raw(GpsFixType::GPS_FIX_TYPE_3D_FIX))
                .len(),
            1
        );
        assert_eq!(m.state().gps_fixes, 2);
        assert_eq!(m.state().satellites, Some(9));
        // Diving: the receiver still claims its last fix; it is not passed on.
        let deep = MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
            relative_alt: -3000,
            ..Default::default()
        });
        m.on_message(8, 1, &deep);
        assert_eq!(
            m.on_message(9, 1, &raw(GpsFixType::GPS_FIX_TYPE_3D_FIX)),
            vec![MonitorEvent::GpsFixLost]
        );
        assert!(m
            .on_message(9, 1, &raw(GpsFixType::GPS_FIX_TYPE_3D_FIX))
            .is_empty());
        assert_eq!(m.state().submerged_fixes_ignored, 2);
        assert_eq!(m.state().last_fix.unwrap().t_us, 7);
    }

    /// The surfacing rule over varied traces: a bob above the threshold shorter than the hold
    /// does not count, a dip below restarts the hold, and the surface fix is the witness.
    #[test]
    fn surfaced_needs_the_depth_held_after_the_last_item() {
        let mission = mission_of(vec![Dive::new([0.0, 0.0], [50.0, 0.0])]);
        let rule = SurfaceRule {
            depth: 0.3,
            hold_us: 2_000_000,
        };
        // (trace of (t s, depth m), surfaced at t s or never)
        type Trace<'a> = &'a [(f64, f64)];
        let cases: [(Trace, Option<f64>); 4] = [
            (&[(0.0, 2.85), (30.0, 2.86), (60.0, 2.86)], None),
            (
                &[
                    (0.0, 2.0),
                    (5.0, 0.2),
                    (6.0, 0.5),
                    (7.0, 0.1),
                    (8.0, 0.1),
                    (9.5, 0.1),
                ],
                Some(9.5),
            ),
            (&[(0.0, 0.25), (1.0, 0.28), (2.0, 0.29)], Some(2.0)),
            (&[(0.0, 1.0), (1.0, 0.31), (4.0, 0.31)], None),
        ];
        for (k, (trace, want)) in cases.iter().enumerate() {
            let mut m = Monitor::new(1).with_rule(rule);
            m.set_mission(mission.clone());
            let reached = MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq: 3 });
            m.handle(0, LinkInput::Message(1, 1, &reached));
            let mut got = None;
            for &(t, d) in trace.iter() {
                let us = (t * 1e6) as u64;
                let pos = MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                    relative_alt: -(d * 1000.0) as i32,
                    ..Default::default()
                });
                let mut ev = m.handle(us, LinkInput::Message(1, 1, &pos)).events;
                if d < 0.3 {
                    let gps = MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
                        lat: 470_000_000,
                        lon: 80_000_000,
                        fix_type: GpsFixType::GPS_FIX_TYPE_3D_FIX,
                        ..Default::default()
                    });
                    ev.extend(m.handle(us, LinkInput::Message(1, 1, &gps)).events);
                }
                for e in ev {
                    if let MonitorEvent::Surfaced { dive, fix } = e {
                        assert_eq!(dive, 0);
                        assert!(fix.is_some(), "case {k}: the surface fix is the witness");
                        got = Some(t);
                    }
                }
            }
            assert_eq!(got, *want, "case {k}");
            assert_eq!(
                m.state().dives_finished,
                usize::from(want.is_some()),
                "case {k}"
            );
        }
    }

    /// A lost `MISSION_ITEM_REACHED` does not lose the dive: the current item moving past
    /// its surface point counts it at once, "complete" hands the last dive to the depth rule,
    /// and neither is taken from the mission the autopilot held before ours went active.
    #[test]
    fn a_dive_whose_reached_was_lost_is_counted_from_mission_current() {
        let mission = two_dives();
        let total = mission.items.len() as u16;
        let ends = mission.surface_seq.clone();
        let mut m = Monitor::new(1);
        m.set_mission(mission);
        let cur = |seq, state| {
            MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
                seq,
                total,
                mission_state: state,
                ..Default::default()
            })
        };
        let surfaced = |ev: &[MonitorEvent]| {
            ev.iter()
                .filter_map(|e| match e {
                    MonitorEvent::Surfaced { dive, .. } => Some(*dive),
                    _ => None,
                })
                .collect::<Vec<_>>()
        };
        // The old mission, complete and of the same size, says nothing about ours.
        let ev = m.on_message(0, 1, &cur(ends[1], MissionState::MISSION_STATE_COMPLETE));
        assert!(surfaced(&ev).is_empty());
        assert_eq!(m.state().surfacing_dive, None);
        // Ours active on dive 0, then on dive 1's first item without dive 0's reached heard.
        m.on_message(0, 1, &cur(ends[0], MissionState::MISSION_STATE_ACTIVE));
        assert!(
            surfaced(&m.on_message(0, 1, &cur(ends[0], MissionState::MISSION_STATE_ACTIVE)))
                .is_empty()
        );
        let ev = m.on_message(0, 1, &cur(ends[0] + 1, MissionState::MISSION_STATE_ACTIVE));
        assert_eq!(surfaced(&ev), vec![0]);
        assert_eq!(m.state().dives_finished, 1);
        assert!(
            surfaced(&m.on_message(0, 1, &cur(ends[0] + 1, MissionState::MISSION_STATE_ACTIVE)))
                .is_empty(),
            "once"
        );
        // The last dive's reached lost too: "complete" waits for the depth rule.
        m.on_message(0, 1, &cur(ends[1], MissionState::MISSION_STATE_COMPLETE));
        assert_eq!(m.state().surfacing_dive, Some(1));
        let at = |depth_mm: i32| {
            MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
                relative_alt: -depth_mm,
                ..Default::default()
            })
        };
        assert!(m
            .handle(30_000_000, LinkInput::Message(1, 1, &at(50)))
            .events
            .is_empty());
        assert_eq!(
            m.handle(33_000_000, LinkInput::Tick).events,
            vec![MonitorEvent::Surfaced { dive: 1, fix: None }]
        );
        // Mission wrong size (another mission): no inference.
        let mut m2 = Monitor::new(1);
        m2.set_mission(two_dives());
        let other = |seq, state| {
            MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
                seq,
                total: total + 3,
                mission_state: state,
                ..Default::default()
            })
        };
        m2.on_message(0, 1, &other(1, MissionState::MISSION_STATE_ACTIVE));
        assert!(surfaced(&m2.on_message(
            0,
            1,
            &other(ends[1] + 1, MissionState::MISSION_STATE_ACTIVE)
        ))
        .is_empty());
    }
}

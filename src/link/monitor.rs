//! Vehicle state from the autopilot's messages (position and depth, armed and mode, mission
//! progress, GPS fixes) and the events the daemon acts on, e.g. "surfaced, dive n finished".
//! Pure: the receive time is an argument ([`Micros`], Unix time).

use crate::geo::LatLon;
use crate::nav::GpsFix;

use super::dialect::*;
use super::machine::{Input, Micros, Output};
use super::mission::Mission;

/// The latest known state; `None` until the message that carries it arrived.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VehicleState {
    /// The autopilot's heartbeat is being heard (set by the link driver from [`Peer`]).
    ///
    /// [`Peer`]: super::peer::Peer
    pub autopilot_alive: bool,
    pub lat: Option<f64>,
    pub lon: Option<f64>,
    /// Metres below the surface (−relative altitude).
    pub depth: Option<f64>,
    /// Degrees clockwise from north.
    pub heading: Option<f64>,
    pub armed: Option<bool>,
    /// Autopilot-specific mode number (ArduSub: 3 auto, 19 manual, …).
    pub custom_mode: Option<u32>,
    pub system_status: Option<MavState>,
    pub mission_current: Option<u16>,
    pub mission_total: Option<u16>,
    pub last_reached: Option<u16>,
    pub gps_fix_type: Option<GpsFixType>,
    pub satellites: Option<u8>,
    pub last_fix: Option<GpsFix>,
    /// Dives finished (surface point reached) since the mission was set.
    pub dives_finished: usize,
    pub last_status_text: Option<String>,
    /// 3D fixes reported while deeper than [`MAX_FIX_DEPTH_M`] (not emitted).
    pub submerged_fixes_ignored: u64,
}

/// GPS fixes count only this close to the surface (m); the antenna is dry only there.
pub const MAX_FIX_DEPTH_M: f64 = 1.0;

#[derive(Debug, Clone, PartialEq)]
pub enum MonitorEvent {
    Armed(bool),
    ModeChanged(u32),
    MissionCurrent(u16),
    ItemReached(u16),
    /// Dive `dive` (0-based) is over: the vehicle is back at the surface after its last
    /// item. `fix`: the GPS fix that witnessed it, if one came in at the surface.
    Surfaced {
        dive: usize,
        fix: Option<GpsFix>,
    },
    /// A position fix from the GPS (3D or better).
    GpsFix(GpsFix),
    StatusText(MavSeverity, String),
}

#[derive(Debug, Clone, Default)]
pub struct Monitor {
    state: VehicleState,
    system_id: u8,
    mission: Option<Mission>,
}

impl Monitor {
    /// Watch messages from autopilot `system_id` (0: any).
    pub fn new(system_id: u8) -> Self {
        Monitor {
            system_id,
            ..Default::default()
        }
    }

    pub fn state(&self) -> &VehicleState {
        &self.state
    }

    /// The mission being flown, so reached seqs map to dives.
    pub fn set_mission(&mut self, mission: Mission) {
        self.mission = Some(mission);
        self.state.dives_finished = 0;
        self.state.last_reached = None;
    }

    pub fn set_system_id(&mut self, system_id: u8) {
        self.system_id = system_id;
    }

    /// Whether the autopilot is heard (shown in the state).
    pub fn set_alive(&mut self, alive: bool) {
        self.state.autopilot_alive = alive;
    }

    /// Feed a message (received at `now`, Unix µs) or a tick.
    pub fn handle(&mut self, now: Micros, input: Input<'_>) -> Output<MonitorEvent> {
        match input {
            Input::Message(sys, _, msg) => Output {
                events: self.on_message(now, sys, msg),
                ..Output::default()
            },
            Input::Tick | Input::Cancel => Output::default(),
        }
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
            }
            MavMessage::GLOBAL_POSITION_INT(p) => {
                let ll = LatLon::from_deg_e7(p.lat, p.lon);
                s.lat = Some(ll.lat);
                s.lon = Some(ll.lon);
                s.depth = Some(-(p.relative_alt as f64) / 1000.0);
                // 65535 means unknown.
                s.heading = (p.hdg != u16::MAX).then(|| p.hdg as f64 / 100.0);
            }
            MavMessage::MISSION_CURRENT(c) => {
                s.mission_total = (c.total != u16::MAX && c.total != 0).then_some(c.total);
                if s.mission_current != Some(c.seq) {
                    s.mission_current = Some(c.seq);
                    ev.push(MonitorEvent::MissionCurrent(c.seq));
                }
            }
            // Autopilots repeat it; report each seq once in a row.
            MavMessage::MISSION_ITEM_REACHED(r) if s.last_reached != Some(r.seq) => {
                s.last_reached = Some(r.seq);
                ev.push(MonitorEvent::ItemReached(r.seq));
                if let Some(dive) = self.mission.as_ref().and_then(|m| m.dive_ending_at(r.seq)) {
                    s.dives_finished = s.dives_finished.max(dive + 1);
                    tracing::info!(dive, seq = r.seq, "surfaced: dive finished");
                    ev.push(MonitorEvent::Surfaced { dive, fix: None });
                }
            }
            MavMessage::GPS_RAW_INT(g) => {
                s.gps_fix_type = Some(g.fix_type);
                s.satellites = (g.satellites_visible != u8::MAX).then_some(g.satellites_visible);
                // Below the surface a "fix" is the receiver's stale last one: never pass it on
                // to reset dead reckoning.
                let submerged = s.depth.is_some_and(|d| d > MAX_FIX_DEPTH_M);
                if submerged && g.fix_type as u8 >= GpsFixType::GPS_FIX_TYPE_3D_FIX as u8 {
                    s.submerged_fixes_ignored += 1;
                } else if g.fix_type as u8 >= GpsFixType::GPS_FIX_TYPE_3D_FIX as u8 {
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

    #[test]
    fn state_and_events_follow_the_messages() {
        let plan = PlanFile::new(vec![
            Dive::new([0.0, 0.0], [50.0, 0.0]),
            Dive::new([50.0, 10.0], [0.0, 10.0]),
        ]);
        let f = LocalFrame::new(LatLon::new(47.0, 8.0));
        let opts = MissionOptions {
            vertical: Vertical::Depth(3.0),
            home_item: true,
            acceptance_radius: 2.0,
        };
        let mut m = Monitor::new(1);
        m.set_mission(build(&plan, &f, &opts).unwrap());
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
        assert_eq!(
            m.on_message(0, 1, &reached(3)),
            vec![
                MonitorEvent::ItemReached(3),
                MonitorEvent::Surfaced { dive: 0, fix: None }
            ]
        );
        assert!(m.on_message(0, 1, &reached(3)).is_empty(), "repeat");
        m.on_message(0, 1, &reached(6));
        assert_eq!(m.state().dives_finished, 2);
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
        assert_eq!(
            ev,
            vec![MonitorEvent::GpsFix(GpsFix {
                t_us: 7,
                lat: 47.0,
                lon: 8.0,
                h_acc: Some(1.5)
            })]
        );
        assert_eq!(m.state().satellites, Some(9));
        // Diving: the receiver still claims its last fix; it is not passed on.
        let deep = MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
            relative_alt: -3000,
            ..Default::default()
        });
        m.on_message(8, 1, &deep);
        assert!(m
            .on_message(9, 1, &raw(GpsFixType::GPS_FIX_TYPE_3D_FIX))
            .is_empty());
        assert_eq!(m.state().submerged_fixes_ignored, 1);
        assert_eq!(m.state().last_fix.unwrap().t_us, 7);
    }
}

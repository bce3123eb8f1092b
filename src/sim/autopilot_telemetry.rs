//! The autopilot's periodic reports: heartbeat, mission progress, position and GPS.

// The *_INT frame names are deprecated aliases in the dialect; ArduSub still uses them.
#![allow(deprecated)]

use rand_distr::{Distribution, StandardNormal};

use crate::link::dialect::*;
use crate::sim::engine::Sim;

use super::{Autopilot, MODE_AUTO, MODE_MANUAL};

impl Autopilot {
    pub(super) fn heartbeat(&self, t: u64) -> MavMessage {
        let mut mode = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
            | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED;
        if self.active {
            mode |=
                MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED | MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED;
        }
        if self.armed {
            mode |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
        }
        let auto = self.active || self.holding;
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: if auto { MODE_AUTO } else { MODE_MANUAL },
            mavtype: MavType::MAV_TYPE_SUBMARINE,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            base_mode: mode,
            system_status: if self.ardusub && self.booting(t) {
                MavState::MAV_STATE_BOOT
            } else if self.active || self.armed {
                MavState::MAV_STATE_ACTIVE
            } else {
                MavState::MAV_STATE_STANDBY
            },
            mavlink_version: 3,
        })
    }

    pub(super) fn mission_current(&self, sim: &Sim) -> MavMessage {
        let total = self.items.len() as u16;
        let (seq, state) = if self.complete {
            (
                self.seq_of.last().copied().unwrap_or(0),
                MissionState::MISSION_STATE_COMPLETE,
            )
        } else if self.active {
            let k = sim.vehicle.current.unwrap_or(0);
            (
                self.seq_of.get(k).copied().unwrap_or(0),
                MissionState::MISSION_STATE_ACTIVE,
            )
        } else if self.seq_of.is_empty() {
            (0, MissionState::MISSION_STATE_NO_MISSION)
        } else {
            (self.seq_of[0], MissionState::MISSION_STATE_NOT_STARTED)
        };
        MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
            seq,
            total,
            mission_state: state,
            mission_mode: u8::from(self.active),
        })
    }

    pub(super) fn position(&mut self, t: u64, sim: &Sim) -> Vec<MavMessage> {
        let v = &sim.vehicle;
        let p = sim.frame.to_wgs84(v.x, v.y);
        let (lat, lon) = p.to_deg_e7();
        let (ve, vn) = v.velocity();
        let boot_ms = ((t.saturating_sub(self.boot_us)) / 1000) as u32;
        let gpi = MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
            time_boot_ms: boot_ms,
            lat,
            lon,
            alt: (-v.depth * 1000.0).round() as i32,
            relative_alt: (-v.depth * 1000.0).round() as i32,
            vx: (vn * 100.0).round() as i16,
            vy: (ve * 100.0).round() as i16,
            vz: (v.vz * 100.0).round() as i16,
            hdg: ((v.heading * 100.0).round() as u32 % 36_000) as u16,
        });
        // GPS only with the antenna out of the water.
        let gps = if v.surfaced() {
            let n: f64 = StandardNormal.sample(&mut self.rng);
            let e: f64 = StandardNormal.sample(&mut self.rng);
            let fix = sim
                .frame
                .to_wgs84(v.x + self.gps_noise * e, v.y + self.gps_noise * n);
            let (glat, glon) = fix.to_deg_e7();
            GPS_RAW_INT_DATA {
                time_usec: t,
                lat: glat,
                lon: glon,
                alt: 0,
                eph: 120,
                epv: 200,
                vel: (v.speed * 100.0).round() as u16,
                cog: ((v.heading * 100.0).round() as u32 % 36_000) as u16,
                fix_type: GpsFixType::GPS_FIX_TYPE_3D_FIX,
                satellites_visible: 10,
                h_acc: (self.gps_noise * 1000.0).round() as u32,
                ..Default::default()
            }
        } else {
            GPS_RAW_INT_DATA {
                time_usec: t,
                fix_type: GpsFixType::GPS_FIX_TYPE_NO_FIX,
                eph: u16::MAX,
                epv: u16::MAX,
                ..Default::default()
            }
        };
        vec![gpi, MavMessage::GPS_RAW_INT(gps)]
    }
}

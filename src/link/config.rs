//! The `[link]` section of `config/bathyplan.toml`.

use std::time::Duration;

use serde::{Deserialize, Serialize};

/// What differs between autopilots (`link.autopilot`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AutopilotProfile {
    /// ArduSub (ArduPilot): home at item 0 (`home_item` must be on), depth as negative relative
    /// altitude (`MAV_FRAME_GLOBAL_RELATIVE_ALT_INT`) or altitude in the terrain frame; an
    /// altitude of exactly 0 means "keep the current one", so the surface point is a plain
    /// waypoint at −`surface_depth_m`; custom modes named as ArduSub's (MANUAL 19, AUTO 3, …).
    Ardusub,
    /// Any MAVLink autopilot that takes z literally: the same frames and surface point (a
    /// small depth surfaces there too), modes shown as numbers.
    Generic,
}

/// Settings of the `[link]` section; every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinkConfig {
    /// Where the autopilot is: `serial:PATH:BAUD`, `udpout:HOST:PORT` or `tcpout:HOST:PORT`.
    pub address: String,
    /// The autopilot's system id; 0 takes the first autopilot heartbeat's. We send as it.
    pub system_id: u8,
    /// The autopilot's component id (1 = MAV_COMP_ID_AUTOPILOT1).
    pub autopilot_component_id: u8,
    /// Our component id (191 = MAV_COMP_ID_ONBOARD_COMPUTER).
    pub component_id: u8,
    /// Our heartbeat period, ms.
    pub heartbeat_interval_ms: u64,
    /// Heartbeat periods without an autopilot heartbeat before it counts as lost.
    pub peer_lost_after: u32,
    /// How long `bathyplan upload` waits for the first autopilot heartbeat, s.
    pub heartbeat_wait_s: f64,
    /// Mission protocol: wait for the first request / the final ACK / a read-back count, ms.
    pub mission_timeout_ms: u64,
    /// Mission protocol: wait for the next request after sending an item, ms.
    pub item_timeout_ms: u64,
    /// Resends without progress before the mission transfer fails.
    pub mission_retries: u32,
    /// COMMAND_LONG: wait for COMMAND_ACK, ms.
    pub command_timeout_ms: u64,
    /// COMMAND_LONG resends (with `confirmation` counted up) before giving up.
    pub command_retries: u32,
    /// Which autopilot is on the other end (what differs: see [`AutopilotProfile`]).
    pub autopilot: AutopilotProfile,
    /// Put a home item at seq 0 (ArduPilot expects it; waypoints then start at seq 1).
    pub home_item: bool,
    /// Depth of each dive's surface point, m (> 0: ArduSub reads exactly 0 as "stay").
    pub surface_depth_m: f64,
    /// "Surfaced": shallower than this, m, ...
    pub surfaced_depth_m: f64,
    /// ... for this long after the dive's last item was reached, s.
    pub surfaced_hold_s: f64,
    /// Before MISSION_START: wait for MAV_STATE_STANDBY and arm (MAV_CMD_COMPONENT_ARM_DISARM),
    /// then start, retrying while the autopilot refuses (e.g. no position yet). Off: a person
    /// arms the vehicle.
    pub arm: bool,
    /// How long a booting autopilot may refuse (NO_SPACE uploads, not yet STANDBY, a start
    /// without a position) before the transfer fails, s.
    pub boot_wait_s: f64,
    /// Waypoint acceptance radius sent as param2, m.
    pub acceptance_radius_m: f64,
    /// Transect depth below the surface for missions the daemon uploads, m (used when
    /// `altitude_m` is 0).
    pub depth_m: f64,
    /// Altitude above the bed (terrain frame) for missions instead of a depth, m; 0 = off.
    pub altitude_m: f64,
    /// Ask the operator (BATHYPLAN_PLAN_PROPOSAL → BATHYPLAN_PLAN_DECISION) before flying a plan.
    pub require_approval: bool,
    /// How often a pending proposal is repeated, ms.
    pub approval_repeat_ms: u64,
    /// File with the MAVLink 2 signing key (64 hex digits); empty = no signing.
    pub signing_key_file: String,
    /// Signing link id of our outgoing frames.
    pub signing_link_id: u8,
    /// With a key: drop unsigned incoming frames (MAVLink 1 ones too: they cannot be signed).
    pub require_signed: bool,
    /// Accept MAVLink 1 frames (they are counted either way).
    pub accept_mavlink1: bool,
    /// Reopen the link when no valid frame arrived for this long, s.
    pub reopen_after_silence_s: f64,
    /// First wait between reopen attempts, ms (doubled after each failed attempt).
    pub reopen_backoff_min_ms: u64,
    /// Longest wait between reopen attempts, ms (at least `reopen_backoff_min_ms`).
    pub reopen_backoff_max_ms: u64,
}

impl Default for LinkConfig {
    fn default() -> Self {
        LinkConfig {
            address: "serial:/dev/ttyUSB0:115200".into(),
            system_id: 0,
            autopilot_component_id: 1,
            component_id: 191,
            heartbeat_interval_ms: 1000,
            peer_lost_after: 5,
            heartbeat_wait_s: 10.0,
            mission_timeout_ms: 1500,
            item_timeout_ms: 250,
            mission_retries: 5,
            command_timeout_ms: 1500,
            command_retries: 5,
            autopilot: AutopilotProfile::Ardusub,
            home_item: true,
            surface_depth_m: 0.1,
            surfaced_depth_m: 0.3,
            surfaced_hold_s: 2.0,
            arm: false,
            boot_wait_s: 60.0,
            acceptance_radius_m: 2.0,
            depth_m: 2.0,
            altitude_m: 0.0,
            require_approval: false,
            approval_repeat_ms: 2000,
            signing_key_file: String::new(),
            signing_link_id: 0,
            require_signed: false,
            accept_mavlink1: true,
            reopen_after_silence_s: 10.0,
            reopen_backoff_min_ms: 250,
            reopen_backoff_max_ms: 8000,
        }
    }
}

impl LinkConfig {
    /// Check values that parse but make no sense; the error names the key (`link.KEY`).
    pub fn validate(&self) -> Result<(), String> {
        if !self.address.is_empty() {
            super::transport::Address::parse(&self.address)
                .map_err(|e| format!("link.address: {e}"))?;
        }
        let positive_ms = [
            ("heartbeat_interval_ms", self.heartbeat_interval_ms),
            ("mission_timeout_ms", self.mission_timeout_ms),
            ("item_timeout_ms", self.item_timeout_ms),
            ("command_timeout_ms", self.command_timeout_ms),
            ("approval_repeat_ms", self.approval_repeat_ms),
            ("reopen_backoff_min_ms", self.reopen_backoff_min_ms),
        ];
        for (k, v) in positive_ms {
            if v == 0 {
                return Err(format!("link.{k}: must be > 0"));
            }
        }
        if self.reopen_backoff_max_ms < self.reopen_backoff_min_ms {
            return Err("link.reopen_backoff_max_ms: must be >= reopen_backoff_min_ms".into());
        }
        if self.peer_lost_after == 0 {
            return Err("link.peer_lost_after: must be >= 1".into());
        }
        for (k, v) in [
            ("heartbeat_wait_s", self.heartbeat_wait_s),
            ("reopen_after_silence_s", self.reopen_after_silence_s),
            ("surfaced_hold_s", self.surfaced_hold_s),
            ("boot_wait_s", self.boot_wait_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("link.{k}: must be a positive number of seconds"));
            }
        }
        if !(self.depth_m.is_finite() && self.depth_m > 0.0) {
            return Err("link.depth_m: must be > 0".into());
        }
        if !(self.surface_depth_m.is_finite() && self.surface_depth_m > 0.0) {
            return Err(
                "link.surface_depth_m: must be > 0 (0 means \"keep depth\" on ArduSub)".into(),
            );
        }
        if !(self.surfaced_depth_m.is_finite() && self.surfaced_depth_m > self.surface_depth_m) {
            return Err("link.surfaced_depth_m: must exceed link.surface_depth_m".into());
        }
        if !(self.altitude_m.is_finite() && self.altitude_m >= 0.0) {
            return Err("link.altitude_m: must be >= 0".into());
        }
        if !(self.acceptance_radius_m.is_finite() && self.acceptance_radius_m >= 0.0) {
            return Err("link.acceptance_radius_m: must be >= 0".into());
        }
        if self.autopilot == AutopilotProfile::Ardusub && !self.home_item {
            return Err("link.home_item: must be true with link.autopilot = \"ardusub\" (ArduPilot keeps home in item 0 and flies from item 1)".into());
        }
        if self.component_id == 0 {
            return Err("link.component_id: must be 1..=255".into());
        }
        Ok(())
    }

    pub(crate) fn mission_timeout(&self) -> Duration {
        Duration::from_millis(self.mission_timeout_ms)
    }
    pub(crate) fn item_timeout(&self) -> Duration {
        Duration::from_millis(self.item_timeout_ms)
    }
    pub(crate) fn command_timeout(&self) -> Duration {
        Duration::from_millis(self.command_timeout_ms)
    }
    pub(crate) fn heartbeat_interval(&self) -> Duration {
        Duration::from_millis(self.heartbeat_interval_ms)
    }
    /// `boot_wait_s` as a duration.
    pub fn boot_wait(&self) -> Duration {
        Duration::from_secs_f64(self.boot_wait_s)
    }
    pub(crate) fn surfaced_hold(&self) -> Duration {
        Duration::from_secs_f64(self.surfaced_hold_s)
    }
    pub(crate) fn approval_repeat(&self) -> Duration {
        Duration::from_millis(self.approval_repeat_ms)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_values_name_their_key() {
        let c = LinkConfig {
            item_timeout_ms: 0,
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().contains("link.item_timeout_ms"));
        let c = LinkConfig {
            address: "serial:/dev/x:fast".into(),
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().contains("link.address"));
        let c = LinkConfig {
            depth_m: f64::NAN,
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().contains("link.depth_m"));
        let c = LinkConfig {
            surface_depth_m: 0.0,
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().contains("link.surface_depth_m"));
        let c = LinkConfig {
            surfaced_depth_m: 0.05,
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().contains("link.surfaced_depth_m"));
        let c = LinkConfig {
            home_item: false,
            ..Default::default()
        };
        assert!(c.validate().unwrap_err().contains("link.home_item"));
        let generic = LinkConfig {
            autopilot: AutopilotProfile::Generic,
            ..c
        };
        assert_eq!(generic.validate(), Ok(()));
        assert_eq!(LinkConfig::default().validate(), Ok(()));
    }
}

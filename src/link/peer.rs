//! Our heartbeat (as an onboard computer) and the autopilot peer: found by its heartbeat,
//! lost after N missed periods, found again when it returns. The machine also schedules our
//! own heartbeat, so whoever drives it cannot forget or starve it. Time is an argument
//! ([`Micros`]).

use super::dialect::*;
use super::machine::{micros, LinkInput, Micros, Output};

/// The heartbeat we send at 1 Hz: MAV_TYPE_ONBOARD_CONTROLLER (18), MAV_AUTOPILOT_INVALID
/// (8), active. It goes out with component 191 and the autopilot's system id (the encoder's).
pub fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 0,
        mavtype: MavType::MAV_TYPE_ONBOARD_CONTROLLER,
        autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
        base_mode: MavModeFlag::empty(),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

/// What the tracker reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PeerEvent {
    /// The autopilot's heartbeat was heard (first, or again after a loss).
    Found {
        /// Its system id.
        system_id: u8,
        /// Its component id.
        component_id: u8,
    },
    /// Its heartbeat was missed for `lost_after` periods.
    Lost {
        /// Its system id.
        system_id: u8,
    },
}

/// Tracks the autopilot by its heartbeats and sends ours.
#[derive(Debug, Clone)]
pub struct Peer {
    /// Only this system (0: the first autopilot heard, then stick to it).
    want_system: u8,
    period_us: Micros,
    lost_after: u32,
    system_id: Option<u8>,
    component_id: u8,
    last_us: Option<Micros>,
    alive: bool,
    /// When our next heartbeat is due (`None`: at the first call).
    next_hb_us: Option<Micros>,
    /// Type of the autopilot's last heartbeat (for mode names and profiles).
    autopilot: Option<(MavAutopilot, MavType)>,
}

impl Peer {
    /// A tracker for `system_id` (0: the first autopilot heard), heartbeats every `period`, lost
    /// after `lost_after` missed periods.
    pub fn new(system_id: u8, period: std::time::Duration, lost_after: u32) -> Self {
        Peer {
            want_system: system_id,
            period_us: micros(period).max(1),
            lost_after,
            system_id: None,
            component_id: 0,
            last_us: None,
            alive: false,
            next_hb_us: None,
            autopilot: None,
        }
    }

    /// A tracker with the `[link]` system id, heartbeat interval and loss count.
    pub fn from_config(cfg: &super::LinkConfig) -> Self {
        Self::new(cfg.system_id, cfg.heartbeat_interval(), cfg.peer_lost_after)
    }

    /// The autopilot's (system, component) while it is alive.
    pub fn alive(&self) -> Option<(u8, u8)> {
        self.alive
            .then(|| (self.system_id.unwrap_or(0), self.component_id))
    }

    /// The system id once any autopilot was heard (stays after it is lost).
    pub fn system_id(&self) -> Option<u8> {
        self.system_id
    }

    /// Autopilot and vehicle type of the last heartbeat heard from our autopilot.
    pub fn autopilot(&self) -> Option<(MavAutopilot, MavType)> {
        self.autopilot
    }

    /// Heartbeats from the autopilot, and ticks: our heartbeat goes out once a period as soon
    /// as the autopilot's system id is known (configured or heard; we send as that system),
    /// and a peer silent for `lost_after` periods is reported lost.
    pub fn handle(&mut self, now: Micros, input: LinkInput<'_>) -> Output<PeerEvent> {
        let mut out = Output::default();
        match input {
            LinkInput::Message(sys, comp, MavMessage::HEARTBEAT(hb)) => {
                out.events.extend(self.on_heartbeat(now, sys, comp, hb));
            }
            LinkInput::Tick => {
                out.events.extend(self.on_tick(now));
            }
            _ => {}
        }
        let knows_system = self.want_system != 0 || self.system_id.is_some();
        if knows_system && self.next_hb_us.is_none_or(|t| now >= t) {
            out.send.push(heartbeat());
            // Keep the 1 Hz grid; after a long stall start afresh instead of bursting.
            let next = self.next_hb_us.map_or(now, |t| t + self.period_us);
            self.next_hb_us = Some(if next <= now {
                now + self.period_us
            } else {
                next
            });
        }
        let lost_at = self
            .alive
            .then(|| self.last_us.map(|l| l + self.limit_us() + 1))
            .flatten();
        out.wake_at = match (self.next_hb_us.filter(|_| knows_system), lost_at) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        out
    }

    fn limit_us(&self) -> Micros {
        self.period_us * self.lost_after as u64
    }

    fn on_heartbeat(
        &mut self,
        now: Micros,
        sys: u8,
        comp: u8,
        hb: &HEARTBEAT_DATA,
    ) -> Option<PeerEvent> {
        // Ground stations, companions and other non-autopilots also send heartbeats.
        if hb.autopilot == MavAutopilot::MAV_AUTOPILOT_INVALID
            || matches!(
                hb.mavtype,
                MavType::MAV_TYPE_GCS | MavType::MAV_TYPE_ONBOARD_CONTROLLER
            )
        {
            return None;
        }
        let want = self.system_id.unwrap_or(self.want_system);
        if want != 0 && sys != want {
            return None;
        }
        self.system_id = Some(sys);
        self.component_id = comp;
        self.last_us = Some(now);
        self.autopilot = Some((hb.autopilot, hb.mavtype));
        if self.alive {
            return None;
        }
        self.alive = true;
        tracing::info!(system_id = sys, component_id = comp, "autopilot found");
        Some(PeerEvent::Found {
            system_id: sys,
            component_id: comp,
        })
    }

    fn on_tick(&mut self, now: Micros) -> Option<PeerEvent> {
        let last = self.last_us?;
        if self.alive && now.saturating_sub(last) > self.limit_us() {
            self.alive = false;
            let sys = self.system_id.unwrap_or(0);
            tracing::warn!(system_id = sys, "autopilot lost: no heartbeat");
            return Some(PeerEvent::Lost { system_id: sys });
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn ap() -> MavMessage {
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_SUBMARINE,
            autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
            ..Default::default()
        })
    }

    const MS: u64 = 1000;

    fn hb(p: &mut Peer, t_ms: u64, sys: u8) -> Vec<PeerEvent> {
        p.handle(t_ms * MS, LinkInput::Message(sys, 1, &ap()))
            .events
    }

    fn tick(p: &mut Peer, t_ms: u64) -> Vec<PeerEvent> {
        p.handle(t_ms * MS, LinkInput::Tick).events
    }

    #[test]
    fn found_lost_after_five_missed_and_found_again() {
        let mut p = Peer::new(0, Duration::from_secs(1), 5);
        assert!(tick(&mut p, 0).is_empty());
        assert_eq!(
            hb(&mut p, 0, 3),
            vec![PeerEvent::Found {
                system_id: 3,
                component_id: 1
            }]
        );
        assert!(hb(&mut p, 1000, 3).is_empty());
        assert!(tick(&mut p, 5900).is_empty(), "4.9 periods since the last");
        // The machine asks to be woken just past the limit.
        let o = p.handle(5900 * MS, LinkInput::Tick);
        assert!(o.wake_at.unwrap() <= 6000 * MS + 1);
        assert_eq!(tick(&mut p, 6001), vec![PeerEvent::Lost { system_id: 3 }]);
        assert!(tick(&mut p, 7000).is_empty(), "reported once");
        assert_eq!(p.alive(), None);
        // Another system is not our autopilot once we know ours.
        assert!(hb(&mut p, 7000, 4).is_empty());
        assert!(matches!(
            hb(&mut p, 8000, 3)[..],
            [PeerEvent::Found { system_id: 3, .. }]
        ));
        assert_eq!(p.alive(), Some((3, 1)));
    }

    #[test]
    fn non_autopilot_heartbeats_and_other_systems_are_ignored() {
        let mut p = Peer::new(2, Duration::from_secs(1), 5);
        let gcs = MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            mavtype: MavType::MAV_TYPE_GCS,
            autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
            ..Default::default()
        });
        assert!(p
            .handle(0, LinkInput::Message(2, 190, &gcs))
            .events
            .is_empty());
        assert!(hb(&mut p, 0, 1).is_empty());
        assert_eq!(hb(&mut p, 0, 2).len(), 1);
        let MavMessage::HEARTBEAT(ours) = heartbeat() else {
            unreachable!()
        };
        assert_eq!((ours.mavtype as u8, ours.autopilot as u8), (18, 8));
    }

    /// Our heartbeat: nothing before the autopilot's system id is known, then exactly one per
    /// period on a fixed grid, however often the machine is called.
    #[test]
    fn our_heartbeat_goes_out_once_a_period_once_the_system_is_known() {
        let mut p = Peer::new(0, Duration::from_secs(1), 5);
        let o = p.handle(0, LinkInput::Tick);
        assert!(o.send.is_empty() && o.wake_at.is_none());
        let o = p.handle(100 * MS, LinkInput::Message(1, 1, &ap()));
        assert_eq!(o.send, vec![heartbeat()]);
        assert_eq!(o.wake_at, Some(1100 * MS));
        let mut sent = 1;
        for t_ms in (150..10_100).step_by(50) {
            sent += p.handle(t_ms * MS, LinkInput::Tick).send.len();
            if t_ms % 1000 == 0 {
                hb(&mut p, t_ms, 1);
            }
        }
        // 100 ms, 1100, …, 10 000 ms (with the heartbeats at 10 100 not yet due).
        assert_eq!(sent, 10);
        // A configured system id heartbeats from the first call.
        let mut p = Peer::new(7, Duration::from_secs(1), 5);
        assert_eq!(p.handle(0, LinkInput::Tick).send.len(), 1);
    }
}

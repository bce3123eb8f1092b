//! The simulated autopilot: a MAVLink vehicle on the link's dialect and codec, lenient
//! (`generic`) or as strict as the real ArduSub (`ardusub`: NO_SPACE while booting, start
//! only armed and with a position, z = 0 keeps the altitude, legacy requests if asked).
//! Heartbeat, the mission protocol as a receiver (upload and read-back), MISSION_START,
//! MISSION_CURRENT, MISSION_ITEM_REACHED, GLOBAL_POSITION_INT and GPS at the surface, with
//! fault injection (dropped and corrupted frames, delayed replies, a reboot mid-mission).
//! Pure: bytes and the simulated clock come in, frames go out.

// ArduSub still speaks the legacy MISSION_ITEM/MISSION_REQUEST and the *_INT frame names.
#![allow(deprecated)]

use std::collections::VecDeque;

use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::geo::LatLon;
use crate::link::codec::{Encoder, Frame, FrameDecoder};
use crate::link::dialect::*;

use super::engine::Sim;
use super::scenario::{AutopilotBehaviour, Scenario};
use super::vehicle::{LocalWaypoint, VehicleEvent, Vertical};

/// ArduSub flight modes (custom_mode) we report.
const MODE_MANUAL: u32 = 19;
const MODE_AUTO: u32 = 3;
/// Most items a mission may hold.
const MAX_ITEMS: u16 = 1000;

/// An upload in progress: items received so far, the seq asked for, when, how often.
#[derive(Debug)]
struct Upload {
    peer: (u8, u8),
    items: Vec<Option<MISSION_ITEM_INT_DATA>>,
    asked_us: u64,
    retries: u32,
}

/// Counters of what the autopilot saw and did, for logs and tests.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct AutopilotStats {
    /// Valid frames received (not dropped by fault injection).
    pub frames_in: u64,
    /// Incoming frames dropped by fault injection.
    pub dropped_in: u64,
    /// Outgoing frames dropped by fault injection.
    pub dropped_out: u64,
    /// Outgoing frames corrupted by fault injection.
    pub corrupted_out: u64,
    /// Garbage bytes the frame decoder skipped (between frames, starting none).
    pub decoder_garbage_bytes: u64,
    /// Frames the frame decoder rejected (bad CRC, unknown message, bad length, …).
    pub decoder_dropped_frames: u64,
    /// Uploads completed and accepted (the new mission replaced the old).
    pub missions_accepted: u64,
    /// Simulated reboots (`faults.reboot_at`).
    pub reboots: u64,
    /// Messages not sent during an outage (`faults.silence_at`).
    pub silenced_out: u64,
}

/// A mission as flown: the vehicle's waypoints, the seq of each, and whether its z was 0
/// ("keep the current altitude" on ArduSub).
type Flown = (Vec<LocalWaypoint>, Vec<u16>, Vec<bool>);

/// The autopilot state machine.
#[derive(Debug)]
pub struct Autopilot {
    sysid: u8,
    /// ArduSub's strictness (see `AutopilotBehaviour`).
    ardusub: bool,
    legacy_requests: bool,
    boot_time_us: u64,
    position_after_us: u64,
    armed: bool,
    /// Vehicle waypoint k had z = 0: "keep the altitude it has when it becomes current".
    keep_alt: Vec<bool>,
    /// ArduSub at the end of its mission: holds the depth it has.
    holding: bool,
    encoder: Encoder,
    decoder: FrameDecoder,
    home_item: bool,
    gps_noise: f64,
    /// The accepted mission, exactly as uploaded (for read-back).
    items: Vec<MISSION_ITEM_INT_DATA>,
    /// Vehicle waypoint k flies mission item `seq_of[k]`.
    seq_of: Vec<u16>,
    upload: Option<Upload>,
    active: bool,
    complete: bool,
    started_at_us: Option<u64>,
    boot_us: u64,
    down_until_us: Option<u64>,
    rebooted: bool,
    /// Replies waiting for their (delayed) time.
    outbox: VecDeque<(u64, MavMessage)>,
    /// A ground station on the same link, if the scenario has one.
    operator: Option<super::operator::Operator>,
    hb_period_us: u64,
    pos_period_us: u64,
    next_hb_us: u64,
    next_pos_us: u64,
    next_current_us: u64,
    /// Protocol timers and reply delay in simulated µs (wall-clock figures × speedup).
    timeout_us: u64,
    delay_us: u64,
    drop_rate: f64,
    corrupt_rate: f64,
    reboot_at_us: Option<u64>,
    downtime_us: u64,
    lose_item_reached: bool,
    /// The outage window (simulated µs after the mission start, length).
    silence: Option<(u64, u64)>,
    rng: ChaCha8Rng,
    /// What it saw and did, for the summary.
    pub stats: AutopilotStats,
}

fn rate_period(rate: f64) -> u64 {
    ((1e6 / rate).round() as u64).max(1)
}

impl Autopilot {
    /// `speedup` scales the link's wall-clock figures (timeouts, reply delay) to simulated
    /// time.
    pub fn new(s: &Scenario, speedup: f64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
        rng.set_stream(4);
        let sim_us = |wall_s: f64| (wall_s * speedup * 1e6).round() as u64;
        let a = &s.autopilot;
        Autopilot {
            ardusub: a.behaviour == AutopilotBehaviour::Ardusub,
            legacy_requests: a.legacy_requests,
            boot_time_us: (a.boot_time * 1e6) as u64,
            position_after_us: (a.position_after * 1e6) as u64,
            armed: false,
            keep_alt: Vec::new(),
            holding: false,
            sysid: s.autopilot.system_id,
            encoder: Encoder::new(s.autopilot.system_id, 1),
            decoder: FrameDecoder::new(),
            home_item: s.autopilot.home_item,
            gps_noise: s.autopilot.gps_noise,
            items: Vec::new(),
            seq_of: Vec::new(),
            upload: None,
            active: false,
            complete: false,
            started_at_us: None,
            boot_us: 0,
            down_until_us: None,
            rebooted: false,
            outbox: VecDeque::new(),
            operator: super::operator::Operator::new(&s.operator),
            hb_period_us: 1_000_000,
            pos_period_us: rate_period(s.autopilot.position_rate),
            next_hb_us: 0,
            next_pos_us: 0,
            next_current_us: 0,
            timeout_us: sim_us(1.5),
            delay_us: sim_us(s.faults.reply_delay),
            drop_rate: s.faults.drop_rate,
            corrupt_rate: s.faults.corrupt_rate,
            reboot_at_us: s.faults.reboot_at.map(|r| (r * 1e6) as u64),
            downtime_us: (s.faults.reboot_downtime * 1e6) as u64,
            lose_item_reached: s.faults.lose_item_reached,
            silence: s
                .faults
                .silence_at
                .map(|a| ((a * 1e6) as u64, (s.faults.silence_for * 1e6) as u64)),
            rng,
            stats: AutopilotStats::default(),
        }
    }

    /// The mission as accepted (item 0 is home when `home_item`).
    pub fn mission(&self) -> &[MISSION_ITEM_INT_DATA] {
        &self.items
    }

    /// One line of its counts, for the end-of-run summary.
    pub fn summary(&self) -> String {
        let s = &self.stats;
        format!(
            "autopilot: {} frames in, {} missions accepted, {} reboots; faults: {} in / {} out dropped, {} corrupted; decoder dropped {} frames and {} garbage bytes",
            s.frames_in,
            s.missions_accepted,
            s.reboots,
            s.dropped_in,
            s.dropped_out,
            s.corrupted_out,
            s.decoder_dropped_frames,
            s.decoder_garbage_bytes
        )
    }

    fn down(&self, t: u64) -> bool {
        self.down_until_us.is_some_and(|u| t < u)
    }

    /// In the outage window: flying on, but nothing sent or heard.
    fn silent(&self, t: u64) -> bool {
        match (self.started_at_us, self.silence) {
            (Some(s), Some((at, len))) => t >= s + at && t < s + at + len,
            _ => false,
        }
    }

    /// Bytes from the link.
    pub fn receive(&mut self, bytes: &[u8], sim: &mut Sim) {
        let t = sim.t_us();
        if self.boot_us == 0 {
            self.boot_us = t;
        }
        if self.down(t) || self.silent(t) {
            return; // Rebooting or an outage: the line is dead.
        }
        self.decoder.push(bytes);
        while let Some(f) = self.decoder.next() {
            if self.drop_rate > 0.0 && self.rng.random_bool(self.drop_rate) {
                self.stats.dropped_in += 1;
                continue;
            }
            self.stats.frames_in += 1;
            self.handle(f, sim);
        }
        let d = self.decoder.drops();
        self.stats.decoder_garbage_bytes = d.garbage_bytes;
        self.stats.decoder_dropped_frames = d.frames();
    }

    fn reply(&mut self, t: u64, m: MavMessage) {
        self.outbox.push_back((t + self.delay_us, m));
    }

    fn handle(&mut self, f: Frame, sim: &mut Sim) {
        let t = sim.t_us();
        let peer = (f.system_id(), f.component_id());
        if let Some(op) = &mut self.operator {
            op.hear(t, peer, &f.message);
        }
        let mission = MavMissionType::MAV_MISSION_TYPE_MISSION;
        let ack = |r: MavMissionResult| {
            MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                target_system: peer.0,
                target_component: peer.1,
                mavtype: r,
                mission_type: mission,
            })
        };
        match f.message {
            MavMessage::MISSION_COUNT(c) if c.target_system == self.sysid => {
                if c.mission_type != mission {
                    self.reply(t, ack(MavMissionResult::MAV_MISSION_UNSUPPORTED));
                } else if c.count == 0 {
                    self.set_mission(Vec::new(), sim);
                    self.reply(t, ack(MavMissionResult::MAV_MISSION_ACCEPTED));
                } else if c.count > MAX_ITEMS || (self.ardusub && self.booting(t)) {
                    // ArduSub before it has booted: "Only 0 items are supported".
                    self.reply(t, ack(MavMissionResult::MAV_MISSION_NO_SPACE));
                } else {
                    self.upload = Some(Upload {
                        peer,
                        items: vec![None; c.count as usize],
                        asked_us: t,
                        retries: 0,
                    });
                    self.request_next(t);
                }
            }
            MavMessage::MISSION_ITEM_INT(it) if it.target_system == self.sysid => {
                self.take_item(it, sim);
            }
            MavMessage::MISSION_ITEM(it) if it.target_system == self.sysid => {
                self.take_item(legacy::item_from_legacy(&it), sim);
            }
            MavMessage::MISSION_REQUEST_LIST(r) if r.target_system == self.sysid => {
                let count = if r.mission_type == mission {
                    self.items.len() as u16
                } else {
                    0
                };
                self.reply(
                    t,
                    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
                        count,
                        target_system: peer.0,
                        target_component: peer.1,
                        mission_type: r.mission_type,
                    }),
                );
            }
            MavMessage::MISSION_REQUEST_INT(r) if r.target_system == self.sysid => {
                match self.items.get(r.seq as usize) {
                    Some(it) => {
                        let mut it = it.clone();
                        it.target_system = peer.0;
                        it.target_component = peer.1;
                        self.reply(t, MavMessage::MISSION_ITEM_INT(it));
                    }
                    None => self.reply(t, ack(MavMissionResult::MAV_MISSION_INVALID_SEQUENCE)),
                }
            }
            MavMessage::MISSION_REQUEST(r) if r.target_system == self.sysid => {
                match self.items.get(r.seq as usize) {
                    Some(it) => {
                        let m = MavMessage::MISSION_ITEM(legacy::item_to_legacy(it, peer));
                        self.reply(t, m);
                    }
                    None => self.reply(t, ack(MavMissionResult::MAV_MISSION_INVALID_SEQUENCE)),
                }
            }
            MavMessage::MISSION_CLEAR_ALL(c) if c.target_system == self.sysid => {
                self.set_mission(Vec::new(), sim);
                self.reply(t, ack(MavMissionResult::MAV_MISSION_ACCEPTED));
            }
            MavMessage::MISSION_SET_CURRENT(c) if c.target_system == self.sysid => {
                if let Some(k) = self.seq_of.iter().position(|&s| s >= c.seq) {
                    sim.vehicle.current = Some(k);
                }
            }
            MavMessage::COMMAND_LONG(c) if c.target_system == self.sysid => {
                let result = match c.command {
                    MavCmd::MAV_CMD_MISSION_START => self.start(&c, sim),
                    MavCmd::MAV_CMD_COMPONENT_ARM_DISARM => self.arm(c.param1 > 0.5, t),
                    _ => MavResult::MAV_RESULT_UNSUPPORTED,
                };
                self.reply(
                    t,
                    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                        command: c.command,
                        result,
                        progress: 0,
                        result_param2: 0,
                        target_system: peer.0,
                        target_component: peer.1,
                    }),
                );
            }
            _ => {}
        }
    }

    /// Ask for the lowest item not yet received.
    fn request_next(&mut self, t: u64) {
        let Some(u) = &mut self.upload else { return };
        let Some(seq) = u.items.iter().position(|i| i.is_none()) else {
            return;
        };
        u.asked_us = t;
        let peer = u.peer;
        let m = if self.legacy_requests {
            MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
                seq: seq as u16,
                target_system: peer.0,
                target_component: peer.1,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            })
        } else {
            MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq: seq as u16,
                target_system: peer.0,
                target_component: peer.1,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            })
        };
        self.reply(t, m);
    }

    fn take_item(&mut self, it: MISSION_ITEM_INT_DATA, sim: &mut Sim) {
        let t = sim.t_us();
        let Some(u) = &mut self.upload else {
            return; // A late duplicate after the ACK: ignore, as ArduPilot does.
        };
        let peer = u.peer;
        let Some(slot) = u.items.get_mut(it.seq as usize) else {
            return;
        };
        *slot = Some(it);
        u.retries = 0;
        if u.items.iter().all(|i| i.is_some()) {
            let items: Vec<_> = self
                .upload
                .take()
                .expect("upload in progress")
                .items
                .into_iter()
                .flatten()
                .collect();
            let result = match self.to_waypoints(&items, sim) {
                Ok((wps, seqs, keep)) => {
                    self.items = items;
                    self.set_waypoints(wps, seqs, sim);
                    self.keep_alt = keep;
                    self.stats.missions_accepted += 1;
                    MavMissionResult::MAV_MISSION_ACCEPTED
                }
                // The old mission stays in place.
                Err(r) => r,
            };
            self.reply(
                t,
                MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                    target_system: peer.0,
                    target_component: peer.1,
                    mavtype: result,
                    mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                }),
            );
        } else {
            self.request_next(t);
        }
    }

    /// Mission items → vehicle waypoints (home and non-navigation items are not flown).
    fn to_waypoints(
        &self,
        items: &[MISSION_ITEM_INT_DATA],
        sim: &Sim,
    ) -> Result<Flown, MavMissionResult> {
        let mut wps = Vec::new();
        let mut seqs = Vec::new();
        let mut keep = Vec::new();
        for (k, it) in items.iter().enumerate() {
            if k == 0 && self.home_item {
                continue;
            }
            if !matches!(
                it.command,
                MavCmd::MAV_CMD_NAV_WAYPOINT
                    | MavCmd::MAV_CMD_NAV_LOITER_TIME
                    | MavCmd::MAV_CMD_NAV_LOITER_UNLIM
            ) {
                continue;
            }
            let z = match it.frame {
                MavFrame::MAV_FRAME_GLOBAL_INT | MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => {
                    // ArduSub: altitude relative to the surface, negative below it.
                    Vertical::Depth((-it.z as f64).max(0.0))
                }
                MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT => {
                    Vertical::Altitude((it.z as f64).max(0.0))
                }
                _ => return Err(MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME),
            };
            if !(it.z.is_finite()) || it.x == 0 && it.y == 0 {
                return Err(MavMissionResult::MAV_MISSION_INVALID);
            }
            let (x, y) = sim.frame.to_local(LatLon::from_deg_e7(it.x, it.y));
            wps.push(LocalWaypoint { x, y, z });
            seqs.push(it.seq);
            // ArduSub's do_nav_wp: an altitude of exactly 0 means "use the current one".
            keep.push(self.ardusub && it.z == 0.0);
        }
        Ok((wps, seqs, keep))
    }

    fn set_waypoints(&mut self, wps: Vec<LocalWaypoint>, seqs: Vec<u16>, sim: &mut Sim) {
        sim.vehicle.set_mission(wps);
        self.seq_of = seqs;
        self.keep_alt = Vec::new();
        self.active = false;
        self.complete = false;
        self.holding = false;
    }

    fn set_mission(&mut self, items: Vec<MISSION_ITEM_INT_DATA>, sim: &mut Sim) {
        self.items = items;
        self.upload = None;
        self.set_waypoints(Vec::new(), Vec::new(), sim);
    }

    fn booting(&self, t: u64) -> bool {
        t < self.boot_us + self.boot_time_us
    }

    fn arm(&mut self, arm: bool, t: u64) -> MavResult {
        if self.ardusub && arm && self.booting(t) {
            self.status_text(t, "PreArm: waiting for the autopilot to boot");
            return MavResult::MAV_RESULT_FAILED;
        }
        tracing::info!(arm, "arm/disarm");
        self.armed = arm;
        if !arm {
            self.active = false;
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    fn status_text(&mut self, t: u64, text: &str) {
        let mut b = [0u8; 50];
        let n = text.len().min(50);
        b[..n].copy_from_slice(&text.as_bytes()[..n]);
        self.reply(
            t,
            MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                severity: MavSeverity::MAV_SEVERITY_WARNING,
                text: mavlink_core::types::CharArray::new(b),
                ..Default::default()
            }),
        );
    }

    fn start(&mut self, c: &COMMAND_LONG_DATA, sim: &mut Sim) -> MavResult {
        if self.seq_of.is_empty() {
            return MavResult::MAV_RESULT_DENIED;
        }
        let t = sim.t_us();
        if self.ardusub && !self.armed {
            // ArduSub takes MISSION_START only when armed.
            self.status_text(t, "Arm: vehicle not armed");
            return MavResult::MAV_RESULT_FAILED;
        }
        if self.ardusub && t < self.boot_us + self.position_after_us {
            self.status_text(t, "AUTO requires position");
            return MavResult::MAV_RESULT_FAILED;
        }
        if self.active && self.ardusub {
            // A new mission while flying AUTO: ArduSub flies it from its first item.
        } else if self.active {
            // A resend after a lost ACK: the mission is already running.
            return MavResult::MAV_RESULT_ACCEPTED;
        }
        let first = c.param1.max(0.0) as u16;
        let k = self.seq_of.iter().position(|&s| s >= first).unwrap_or(0);
        sim.vehicle.start(k);
        self.holding = false;
        self.keep_current_altitude(k, sim);
        self.active = true;
        self.complete = false;
        self.started_at_us.get_or_insert(sim.t_us());
        tracing::info!(seq = self.seq_of[k], "mission started");
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// Waypoint k becomes current: with z = 0 it takes the vehicle's depth now (ArduSub).
    fn keep_current_altitude(&mut self, k: usize, sim: &mut Sim) {
        if self.keep_alt.get(k) == Some(&true) {
            if let Some(wp) = sim.vehicle.mission.get_mut(k) {
                wp.z = Vertical::Depth(sim.vehicle.depth);
            }
        }
    }

    fn reboot(&mut self, t: u64, sim: &mut Sim) {
        tracing::warn!("simulated autopilot reboot");
        self.rebooted = true;
        self.stats.reboots += 1;
        self.set_mission(Vec::new(), sim);
        sim.vehicle.stop();
        self.armed = false;
        self.outbox.clear();
        self.decoder.reset();
        self.down_until_us = Some(t + self.downtime_us);
        self.boot_us = t + self.downtime_us;
        self.next_hb_us = t + self.downtime_us;
    }

    /// Advance the protocol and telemetry at the current simulated time: the frames to send.
    pub fn poll(&mut self, sim: &mut Sim, events: &[VehicleEvent]) -> Vec<Vec<u8>> {
        let t = sim.t_us();
        if self.boot_us == 0 {
            self.boot_us = t;
        }
        let mut msgs = Vec::new();
        if let (Some(s), Some(r), false) = (self.started_at_us, self.reboot_at_us, self.rebooted) {
            if t >= s + r {
                self.reboot(t, sim);
            }
        }
        if self.down(t) {
            return Vec::new();
        }
        for e in events {
            match *e {
                // ArduSub holding at the end of its mission: the hold point is not an item.
                _ if self.holding => {}
                VehicleEvent::Reached(k) => {
                    if let (Some(&seq), false) = (self.seq_of.get(k), self.lose_item_reached) {
                        msgs.push(MavMessage::MISSION_ITEM_REACHED(
                            MISSION_ITEM_REACHED_DATA { seq },
                        ));
                    }
                    self.keep_current_altitude(k + 1, sim);
                }
                VehicleEvent::MissionComplete => {
                    self.active = false;
                    self.complete = true;
                    self.next_current_us = t;
                    if self.ardusub {
                        // ArduSub holds position and depth when its mission is done.
                        self.holding = true;
                        let v = &sim.vehicle;
                        let hold = LocalWaypoint {
                            x: v.x,
                            y: v.y,
                            z: Vertical::Depth(v.depth),
                        };
                        sim.vehicle.set_mission(vec![hold]);
                    }
                }
            }
        }
        if self.holding {
            // The vehicle drops a reached last item; keep it on the hold point.
            sim.vehicle.current = Some(0);
        }
        // The receiver's own re-request timer, in case a request or item was lost.
        if let Some(u) = &mut self.upload {
            if t >= u.asked_us + self.timeout_us {
                u.retries += 1;
                if u.retries > 5 {
                    tracing::warn!("mission upload timed out");
                    let peer = u.peer;
                    self.upload = None;
                    msgs.push(MavMessage::MISSION_ACK(MISSION_ACK_DATA {
                        target_system: peer.0,
                        target_component: peer.1,
                        mavtype: MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
                        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
                    }));
                } else {
                    self.request_next(t);
                }
            }
        }
        while self.outbox.front().is_some_and(|(due, _)| *due <= t) {
            msgs.push(self.outbox.pop_front().expect("front exists").1);
        }
        if t >= self.next_hb_us {
            self.next_hb_us = t + self.hb_period_us;
            msgs.push(self.heartbeat(t));
        }
        if t >= self.next_current_us {
            self.next_current_us = t + 1_000_000;
            // Like ArduPilot, also with no mission (total 0): a rebooted autopilot says so.
            msgs.push(self.mission_current(sim));
        }
        if t >= self.next_pos_us {
            self.next_pos_us = t + self.pos_period_us;
            msgs.extend(self.position(t, sim));
        }
        if self.silent(t) {
            self.stats.silenced_out += msgs.len() as u64;
            return Vec::new();
        }
        let mut out = Vec::with_capacity(msgs.len());
        for m in msgs {
            self.encoder.set_time_us(t);
            let mut bytes = self.encoder.encode(&m);
            if self.drop_rate > 0.0 && self.rng.random_bool(self.drop_rate) {
                self.stats.dropped_out += 1;
                continue;
            }
            if self.corrupt_rate > 0.0 && self.rng.random_bool(self.corrupt_rate) {
                let k = self.rng.random_range(0..bytes.len());
                bytes[k] ^= self.rng.random_range(1..=255u8);
                self.stats.corrupted_out += 1;
            }
            out.push(bytes);
        }
        // The ground station's answers, from its own identity (the radio carries both).
        if let Some(op) = &mut self.operator {
            for m in op.poll(t) {
                op.encoder.set_time_us(t);
                out.push(op.encoder.encode(&m));
            }
        }
        out
    }
}

#[path = "autopilot_legacy.rs"]
mod legacy;
#[path = "autopilot_telemetry.rs"]
mod telemetry;

#[cfg(test)]
#[path = "autopilot_tests.rs"]
mod tests;

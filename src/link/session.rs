//! One task owns the autopilot link ([`LinkIo`]) and drives every link machine on it: our
//! heartbeat and the peer ([`Peer`]), the vehicle state ([`Monitor`]), mission transfers
//! ([`Upload`], one at a time, queued) and the operator's approval ([`Approval`]). Owners talk
//! to it by [`SessionCommand`]s, each with its own reply channel where it wants an answer
//! (mini-redis's buffered client); vehicle and peer events come out on a channel and the
//! latest [`VehicleState`] on a `watch`.
//!
//! Nothing the owner does can stall the link: events go out without waiting. Telemetry
//! (single GPS fixes, status texts, mission-current changes) that does not fit the channel is
//! dropped and counted; the events a mission depends on (peer found/lost, armed, mode, item
//! reached, fix gained/lost, dive surfaced) are queued in the task and delivered in order as
//! the channel drains, never dropped. Transfer outcomes and decisions go back on their
//! oneshot replies.

use std::collections::VecDeque;
use std::future::Future;
use std::time::Duration;

use tokio::sync::{mpsc, oneshot, watch};
use tokio::time::{sleep_until, Instant};

use super::approval::{Approval, Verdict};
use super::dialect::{MavMessage, MISSION_ITEM_INT_DATA};
use super::machine::{micros, LinkInput, Micros, Output};
use super::mission::{Mission, MissionItem};
use super::monitor::{Monitor, MonitorEvent, VehicleState};
use super::peer::{Peer, PeerEvent};
use super::transport::LinkIo;
use super::upload::{Outcome, Upload, UploadConfig, UploadError};
use super::LinkConfig;

/// What an owner asks of the link task.
#[derive(Debug)]
pub enum SessionCommand {
    /// Upload `items` (then read back and compare with `verify`, then start with `start`)
    /// once the autopilot is heard; the outcome comes back on `reply`. Transfers run one at
    /// a time in the order asked; dropping the reply's receiver cancels this one.
    Upload {
        /// The mission items.
        items: Vec<MissionItem>,
        /// Read back and compare after the upload.
        verify: bool,
        /// Start the mission once accepted.
        start: bool,
        /// Where the outcome goes.
        reply: oneshot::Sender<Outcome>,
    },
    /// The mission being flown: the monitor maps reached seqs and surfacing to its dives.
    SetMission(Mission),
    /// Follow a mission the autopilot was found flying (read back and matched): like
    /// `SetMission`, but its progress reports are trusted at once.
    AdoptMission(Mission),
    /// Send a message as it is (STATUSTEXT, BATHYPLAN_STATUS, …).
    Send(MavMessage),
    /// Propose plan `plan_id` (`proposal`: BATHYPLAN_PLAN_PROPOSAL) until the operator
    /// decides; a newer `Approve` supersedes a pending one (whose reply is then dropped).
    Approve {
        /// The plan's number.
        plan_id: u32,
        /// The BATHYPLAN_PLAN_PROPOSAL to repeat.
        proposal: MavMessage,
        /// Where the decision goes.
        reply: oneshot::Sender<Verdict>,
    },
    /// Read back the mission the autopilot holds (queued like an upload).
    ReadBack {
        /// Where the items (or the failure) go.
        reply: oneshot::Sender<Result<Vec<MISSION_ITEM_INT_DATA>, UploadError>>,
    },
}

/// What the link task reports.
#[derive(Debug, Clone, PartialEq)]
pub enum SessionEvent {
    /// The autopilot was found or lost.
    Peer(PeerEvent),
    /// Something the monitor saw.
    Vehicle(MonitorEvent),
}

impl SessionEvent {
    /// Whether the event must reach the owner (queued, never dropped) rather than being
    /// telemetry that a slow owner may miss (the latest value is in the `watch` anyway).
    pub fn is_important(&self) -> bool {
        match self {
            SessionEvent::Peer(_) => true,
            SessionEvent::Vehicle(e) => !matches!(
                e,
                MonitorEvent::GpsFix(_)
                    | MonitorEvent::StatusText(..)
                    | MonitorEvent::MissionCurrent(_)
            ),
        }
    }
}

/// Counters of one session, returned when it ends.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SessionStats {
    /// Valid frames received from the link.
    pub frames_in: u64,
    /// Messages sent on the link.
    pub messages_sent: u64,
    /// Sends that failed (link down: the protocols' resend timers cover them).
    pub send_errors: u64,
    /// Events handed to the owner's channel (telemetry and important ones).
    pub events_delivered: u64,
    /// Telemetry events dropped because the owner's channel was full.
    pub telemetry_dropped: u64,
    /// Most important events ever waiting in the task for room in the channel.
    pub important_backlog_max: usize,
    /// Uploads and read-backs begun.
    pub transfers: u64,
    /// Operator approvals begun (each proposal asked about).
    pub approvals: u64,
    /// Important events still queued when the session ended (the owner stopped reading).
    pub important_undelivered: usize,
}

enum Reply {
    Upload(oneshot::Sender<Outcome>),
    ReadBack(oneshot::Sender<Result<Vec<MISSION_ITEM_INT_DATA>, UploadError>>),
}

impl Reply {
    fn is_closed(&self) -> bool {
        match self {
            Reply::Upload(r) => r.is_closed(),
            Reply::ReadBack(r) => r.is_closed(),
        }
    }

    fn send(self, outcome: Outcome) {
        // A receiver that went away does not want the answer.
        match self {
            Reply::Upload(r) => {
                let _ = r.send(outcome);
            }
            Reply::ReadBack(r) => {
                let _ = r.send(match outcome {
                    Outcome::Downloaded(items) => Ok(items),
                    Outcome::Failed(e) => Err(e),
                    Outcome::Accepted { .. } => Err(UploadError::Cancelled),
                });
            }
        }
    }
}

/// A transfer waiting for its turn (or for the autopilot).
struct Queued {
    items: Option<Vec<MissionItem>>,
    verify: bool,
    start: bool,
    reply: Reply,
}

/// The machines and queues of one session (everything but the port and the channels).
struct Core<'a> {
    cfg: &'a LinkConfig,
    peer: Peer,
    monitor: Monitor,
    transfer: Option<(Upload, Reply)>,
    queue: VecDeque<Queued>,
    approval: Option<(Approval, oneshot::Sender<Verdict>)>,
    /// Deadlines of peer, monitor, transfer, approval.
    wake: [Option<Micros>; 4],
    outbox: Vec<MavMessage>,
    important: VecDeque<SessionEvent>,
    stats: SessionStats,
}

impl Core<'_> {
    fn emit(&mut self, events: &mpsc::Sender<SessionEvent>, ev: SessionEvent) {
        if ev.is_important() {
            self.important.push_back(ev);
            self.stats.important_backlog_max =
                self.stats.important_backlog_max.max(self.important.len());
            return;
        }
        // Behind queued important events telemetry would arrive out of order: drop it.
        if !self.important.is_empty() {
            self.stats.telemetry_dropped += 1;
            return;
        }
        match events.try_send(ev) {
            Ok(()) => self.stats.events_delivered += 1,
            Err(mpsc::error::TrySendError::Full(_)) => self.stats.telemetry_dropped += 1,
            Err(mpsc::error::TrySendError::Closed(_)) => {}
        }
    }

    /// Move queued important events into the channel while it has room.
    fn flush(&mut self, events: &mpsc::Sender<SessionEvent>) {
        while let Some(ev) = self.important.pop_front() {
            match events.try_send(ev) {
                Ok(()) => self.stats.events_delivered += 1,
                Err(mpsc::error::TrySendError::Full(ev)) => {
                    self.important.push_front(ev);
                    return;
                }
                // Nobody listens any more: nothing to keep them for.
                Err(mpsc::error::TrySendError::Closed(_)) => {
                    self.important.clear();
                    return;
                }
            }
        }
    }

    fn take<E>(&mut self, slot: usize, out: Output<E>) -> Vec<E> {
        self.outbox.extend(out.send);
        self.wake[slot] = out.wake_at;
        out.events
    }

    /// One input to every machine, in order: peer, monitor, transfer, approval.
    fn feed(
        &mut self,
        now: Micros,
        input: LinkInput<'_>,
        io: &mut LinkIo,
        events: &mpsc::Sender<SessionEvent>,
    ) {
        let tick = matches!(input, LinkInput::Tick);
        let due = |w: Option<Micros>| !tick || w.is_some_and(|w| w <= now);
        if due(self.wake[0]) {
            let out = self.peer.handle(now, input);
            for e in self.take(0, out) {
                match e {
                    PeerEvent::Found { system_id, .. } => {
                        io.set_system_id(system_id);
                        self.monitor.set_system_id(system_id);
                        self.monitor.set_alive(true);
                    }
                    PeerEvent::Lost { .. } => self.monitor.set_alive(false),
                }
                self.emit(events, SessionEvent::Peer(e));
            }
        }
        if due(self.wake[1]) {
            let out = self.monitor.handle(now, input);
            for e in self.take(1, out) {
                self.emit(events, SessionEvent::Vehicle(e));
            }
        }
        if due(self.wake[2]) {
            if let Some((up, _)) = &mut self.transfer {
                let out = up.handle(now, input);
                if let Some(outcome) = self.take(2, out).pop() {
                    self.finish_transfer(outcome);
                }
            }
        }
        if due(self.wake[3]) {
            if let Some((ap, _)) = &mut self.approval {
                let out = ap.handle(now, input);
                if let Some(d) = self.take(3, out).pop() {
                    let (_, reply) = self.approval.take().expect("approval pending");
                    let _ = reply.send(d);
                    self.wake[3] = None;
                }
            }
        }
    }

    fn finish_transfer(&mut self, outcome: Outcome) {
        if let Some((_, reply)) = self.transfer.take() {
            reply.send(outcome);
        }
        self.wake[2] = None;
    }

    /// Start the next queued transfer once the autopilot is heard; cancel one whose owner
    /// stopped waiting.
    fn schedule(&mut self, now: Micros) {
        if self.transfer.as_ref().is_some_and(|(_, r)| r.is_closed()) {
            tracing::info!("mission transfer abandoned by its owner: cancelling");
            let (mut up, reply) = self.transfer.take().expect("checked");
            let out = up.handle(now, LinkInput::Cancel);
            self.outbox.extend(out.send);
            reply.send(Outcome::Failed(UploadError::Cancelled));
            self.wake[2] = None;
        }
        self.queue.retain(|q| !q.reply.is_closed());
        if self.transfer.is_some() {
            return;
        }
        let Some((sys, comp)) = self.peer.alive() else {
            return;
        };
        let Some(q) = self.queue.pop_front() else {
            return;
        };
        let mut ucfg = UploadConfig::from_link(self.cfg, sys);
        // Address the component whose heartbeat we heard (ArduPilot: 1).
        ucfg.target_component = comp;
        ucfg.verify = q.verify;
        ucfg.start = q.start;
        let mut up = match q.items {
            Some(items) => {
                tracing::info!(sys, comp, items = items.len(), "uploading the mission");
                Upload::new(items, ucfg)
            }
            None => {
                tracing::info!(sys, comp, "reading the mission back");
                Upload::download(ucfg)
            }
        };
        self.stats.transfers += 1;
        let out = up.start(now);
        self.transfer = Some((up, q.reply));
        if let Some(outcome) = self.take(2, out).pop() {
            self.finish_transfer(outcome);
        }
    }

    fn command(&mut self, now: Micros, cmd: SessionCommand, io: &LinkIo) {
        match cmd {
            SessionCommand::Upload {
                items,
                verify,
                start,
                reply,
            } => self.queue.push_back(Queued {
                items: Some(items),
                verify,
                start,
                reply: Reply::Upload(reply),
            }),
            SessionCommand::ReadBack { reply } => self.queue.push_back(Queued {
                items: None,
                verify: false,
                start: false,
                reply: Reply::ReadBack(reply),
            }),
            SessionCommand::SetMission(m) => self.monitor.set_mission(m),
            SessionCommand::AdoptMission(m) => self.monitor.adopt_mission(m),
            SessionCommand::Send(m) => self.outbox.push(m),
            SessionCommand::Approve {
                plan_id,
                proposal,
                reply,
            } => {
                if self.approval.is_some() {
                    tracing::info!(plan_id, "a newer proposal supersedes the pending one");
                }
                let us = (io.system_id(), self.cfg.component_id);
                let mut ap = Approval::new(plan_id, proposal, self.cfg.approval_repeat(), us);
                let out = ap.start(now);
                self.take(3, out);
                self.approval = Some((ap, reply));
                self.stats.approvals += 1;
            }
        }
    }

    fn cancel_all(&mut self, now: Micros) {
        if let Some((mut up, reply)) = self.transfer.take() {
            let out = up.handle(now, LinkInput::Cancel);
            self.outbox.extend(out.send);
            reply.send(Outcome::Failed(UploadError::Cancelled));
        }
        for q in self.queue.drain(..) {
            q.reply.send(Outcome::Failed(UploadError::Cancelled));
        }
        self.approval = None;
    }
}

async fn send_all(io: &mut LinkIo, msgs: &mut Vec<MavMessage>, stats: &mut SessionStats) {
    for m in msgs.drain(..) {
        match io.send(&m).await {
            Ok(()) => stats.messages_sent += 1,
            Err(e) => {
                // Lost messages are what the protocols' resend timers are for.
                stats.send_errors += 1;
                tracing::debug!(error = %e, "message not sent");
            }
        }
    }
}

/// Run the link until `shutdown` resolves or the command channel closes; in-flight and
/// queued transfers are then cancelled (the autopilot is told) and answered `Cancelled`.
/// Returns the link (for its drop counts) and the session's counters.
///
/// The machines' clock is Unix µs taken once at the start and advanced by tokio's monotonic
/// clock, so paused-time tests run the real timers in virtual time.
pub async fn run_session(
    mut io: LinkIo,
    cfg: &LinkConfig,
    mut commands: mpsc::Receiver<SessionCommand>,
    events: mpsc::Sender<SessionEvent>,
    state: watch::Sender<VehicleState>,
    shutdown: impl Future<Output = ()>,
) -> (LinkIo, SessionStats) {
    tokio::pin!(shutdown);
    let t0 = Instant::now();
    let anchor = super::machine::unix_now_us();
    let now = || anchor + micros(t0.elapsed());
    let at = |w: Micros| t0 + Duration::from_micros(w.saturating_sub(anchor));
    let mut core = Core {
        cfg,
        peer: Peer::from_config(cfg),
        monitor: Monitor::from_config(cfg),
        transfer: None,
        queue: VecDeque::new(),
        approval: None,
        wake: [None; 4],
        outbox: Vec::new(),
        important: VecDeque::new(),
        stats: SessionStats::default(),
    };
    core.feed(now(), LinkInput::Tick, &mut io, &events);
    loop {
        core.schedule(now());
        send_all(&mut io, &mut core.outbox, &mut core.stats).await;
        core.flush(&events);
        state.send_if_modified(|s| {
            let new = core.monitor.state();
            if s != new {
                *s = new.clone();
                true
            } else {
                false
            }
        });
        let next = core.wake.iter().flatten().min().copied();
        let backlog = !core.important.is_empty();
        tokio::select! {
            f = io.recv() => {
                core.stats.frames_in += 1;
                core.feed(now(), LinkInput::Message(f.system_id(), f.component_id(), &f.message), &mut io, &events);
            }
            _ = sleep_until(next.map_or(t0, at)), if next.is_some() => {
                core.feed(now(), LinkInput::Tick, &mut io, &events);
            }
            cmd = commands.recv() => match cmd {
                Some(c) => core.command(now(), c, &io),
                None => break,
            },
            permit = events.reserve(), if backlog => {
                if let (Ok(p), Some(ev)) = (permit, core.important.pop_front()) {
                    p.send(ev);
                    core.stats.events_delivered += 1;
                } else {
                    core.important.clear();
                }
            }
            _ = &mut shutdown => break,
        }
    }
    core.cancel_all(now());
    send_all(&mut io, &mut core.outbox, &mut core.stats).await;
    core.flush(&events);
    core.stats.important_undelivered = core.important.len();
    if core.stats.important_undelivered > 0 {
        tracing::warn!(
            n = core.stats.important_undelivered,
            "session ended with events its owner did not take"
        );
    }
    (io, core.stats)
}

#[cfg(test)]
#[path = "session_tests.rs"]
mod tests;

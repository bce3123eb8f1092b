//! Mission upload as a pure state machine: events in ([`LinkInput`]), messages to send, a timer
//! to arm and finally an [`Outcome`] out. No clock, no port: the I/O layer arms a real timer
//! and feeds `LinkInput::Tick` when it fires; tests script the peer.
//!
//! Upload (mission microservice): MISSION_COUNT → the vehicle requests any seq
//! (MISSION_REQUEST_INT or legacy MISSION_REQUEST, duplicates and out of order allowed) →
//! MISSION_ITEM_INT for it → MISSION_ACK. Then optionally read-back (MISSION_REQUEST_LIST →
//! MISSION_COUNT → request each item → compare) and MAV_CMD_MISSION_START by COMMAND_LONG,
//! resent with `confirmation` counted up until COMMAND_ACK. [`Upload::download`] runs the
//! read-back alone (what does the autopilot hold?).

// Legacy MISSION_REQUEST is deprecated in common.xml, yet autopilots still send it.
#![allow(deprecated)]

use std::time::Duration;

use super::dialect::*;
use super::machine::{micros, LinkInput, Micros, Output};
use super::mission::MissionItem;

/// Target, timeouts and steps of one transfer.
#[derive(Debug, Clone, PartialEq)]
pub struct UploadConfig {
    /// The autopilot's system id.
    pub target_system: u8,
    /// The autopilot's component id.
    pub target_component: u8,
    /// Wait for the first request, the final ACK, or a read-back count.
    pub mission_timeout: Duration,
    /// Wait for the next request (or read-back item) after one item.
    pub item_timeout: Duration,
    /// Resends without progress before failing.
    pub retries: u32,
    /// Wait for a COMMAND_ACK (arm, start).
    pub command_timeout: Duration,
    /// COMMAND_LONG resends without an answer before failing.
    pub command_retries: u32,
    /// Read the mission back and compare before starting.
    pub verify: bool,
    /// Skip item 0 when comparing (ArduPilot reports its own home there).
    pub verify_skip_home: bool,
    /// Start the mission once accepted (and verified).
    pub start: bool,
    /// Before starting: wait for MAV_STATE_STANDBY, arm, and retry a refused start.
    pub arm: bool,
    /// How long a booting autopilot may refuse (NO_SPACE, not STANDBY, start refused).
    pub boot_wait: Duration,
}

impl UploadConfig {
    pub(crate) fn from_link(cfg: &super::LinkConfig, target_system: u8) -> Self {
        UploadConfig {
            target_system,
            target_component: cfg.autopilot_component_id,
            mission_timeout: cfg.mission_timeout(),
            item_timeout: cfg.item_timeout(),
            retries: cfg.mission_retries,
            command_timeout: cfg.command_timeout(),
            command_retries: cfg.command_retries,
            verify: false,
            verify_skip_home: cfg.home_item,
            start: false,
            arm: cfg.arm,
            boot_wait: cfg.boot_wait(),
        }
    }
}

/// What one step of the machine wants: sends, a relative timer, the outcome. Turned into the
/// shared [`Output`] (absolute deadline) at the public boundary.
#[derive(Debug, Default)]
struct Step {
    send: Vec<MavMessage>,
    timer: Option<Duration>,
    outcome: Option<Outcome>,
}

/// Which step a failure happened in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// Sending the items.
    Upload,
    /// Reading the mission back.
    Verify,
    /// Arming and starting.
    Start,
}

impl std::fmt::Display for Stage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Stage::Upload => "mission upload",
            Stage::Verify => "mission read-back",
            Stage::Start => "mission start",
        })
    }
}

/// Why a transfer failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UploadError {
    /// MISSION_ACK with a result other than accepted.
    #[error("autopilot rejected the mission: {0:?} (its old mission stays in place)")]
    Rejected(MavMissionResult),
    /// No progress after every retry.
    #[error("{stage}: no answer after {retries} retries{detail}")]
    RetriesExhausted {
        /// The step that timed out.
        stage: Stage,
        /// Retries made.
        retries: u32,
        /// Where it stalled, as a suffix of the message (` to MISSION_COUNT`, ` for item 3`).
        detail: String,
    },
    /// The read-back differs from the upload.
    #[error("read-back differs from the upload: {0}")]
    VerifyMismatch(String),
    /// MAV_CMD_MISSION_START refused.
    #[error("autopilot refused MAV_CMD_MISSION_START: {result:?}{}", says(text))]
    StartRejected {
        /// The COMMAND_ACK result.
        result: MavResult,
        /// The autopilot's last STATUSTEXT (ArduSub: "AUTO requires position").
        text: Option<String>,
    },
    #[error(
        "autopilot refused to arm (MAV_CMD_COMPONENT_ARM_DISARM): {result:?}{}",
        says(text)
    )]
    /// Arming refused.
    ArmRejected {
        /// The COMMAND_ACK result.
        result: MavResult,
        /// The autopilot's last STATUSTEXT.
        text: Option<String>,
    },
    /// The autopilot did not become ready within the boot wait.
    #[error("autopilot not ready to start: state {status:?} after {waited_s:.0} s (want MAV_STATE_STANDBY){}", says(text))]
    NotReady {
        /// Its last MAV_STATE, if heard.
        status: Option<MavState>,
        /// Seconds waited.
        waited_s: f64,
        /// The autopilot's last STATUSTEXT.
        text: Option<String>,
    },
    /// The transfer was cancelled.
    #[error("cancelled")]
    Cancelled,
}

fn says(text: &Option<String>) -> String {
    text.as_ref()
        .map(|t| format!(" (autopilot says: {t})"))
        .unwrap_or_default()
}

/// How a transfer ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// The autopilot holds the mission (read back and compared if `verified`; started if
    /// `started`).
    Accepted {
        /// The read-back matched.
        verified: bool,
        /// The mission was started.
        started: bool,
    },
    /// A [`Upload::download`]: the items the autopilot holds, in seq order.
    Downloaded(Vec<MISSION_ITEM_INT_DATA>),
    /// The transfer failed.
    Failed(UploadError),
}

/// Counters for the log and the tests.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct UploadStats {
    /// Item requests received.
    pub requests: u32,
    /// Requests for an item already requested (the autopilot missed our reply).
    pub duplicate_requests: u32,
    /// Requests as MISSION_REQUEST (not MISSION_REQUEST_INT); answered all the same.
    pub legacy_requests: u32,
    /// Items or messages sent again after a timeout.
    pub resends: u32,
    /// Messages ignored (a request beyond the mission, a stale ACK).
    pub ignored: u32,
}

#[derive(Debug, Clone, PartialEq)]
enum State {
    Idle,
    /// Sent MISSION_COUNT or items; waiting for requests and the ACK.
    Sending {
        last_sent: Option<u16>,
    },
    /// Read-back: asked for the list, then for item `next`.
    ReadCount,
    ReadItem {
        count: u16,
        next: u16,
    },
    /// Waiting for the autopilot to report MAV_STATE_STANDBY (or ACTIVE) before arming.
    WaitReady,
    Arming {
        confirmation: u8,
    },
    Starting {
        confirmation: u8,
    },
    /// Arm (`arm`) or start was refused while booting: ask again when the timer fires.
    RetryLater {
        arm: bool,
    },
    Done,
}

/// The mission upload (and read-back, arming, start) state machine for one transfer.
pub struct Upload {
    items: Vec<MissionItem>,
    cfg: UploadConfig,
    state: State,
    requested: Vec<bool>,
    retries_left: u32,
    verified: bool,
    stats: UploadStats,
    /// Read-back only: collect what the autopilot holds instead of comparing.
    download: Option<Vec<MISSION_ITEM_INT_DATA>>,
    /// Time of the latest call, and the armed timer's deadline.
    now: Micros,
    deadline: Option<Micros>,
    /// What the autopilot's heartbeats and texts said last (for boot handling and errors).
    ap_status: Option<MavState>,
    ap_armed: Option<bool>,
    last_text: Option<String>,
    /// Since when the autopilot has been refusing for boot reasons.
    boot_since: Option<Micros>,
}

const MISSION: MavMissionType = MavMissionType::MAV_MISSION_TYPE_MISSION;

impl Upload {
    /// An upload of `items` with `cfg`.
    pub fn new(items: Vec<MissionItem>, cfg: UploadConfig) -> Self {
        let n = items.len();
        let retries_left = cfg.retries;
        Upload {
            items,
            cfg,
            state: State::Idle,
            requested: vec![false; n],
            retries_left,
            verified: false,
            stats: UploadStats::default(),
            download: None,
            now: 0,
            deadline: None,
            ap_status: None,
            ap_armed: None,
            last_text: None,
            boot_since: None,
        }
    }

    /// Read the autopilot's mission back without uploading (`verify`/`start` are ignored);
    /// ends in [`Outcome::Downloaded`].
    pub fn download(cfg: UploadConfig) -> Self {
        let mut u = Self::new(Vec::new(), cfg);
        u.download = Some(Vec::new());
        u
    }

    /// The target system and component the transfer talks to.
    pub fn target(&self) -> (u8, u8) {
        (self.cfg.target_system, self.cfg.target_component)
    }

    /// The armed timer's deadline, if any.
    pub fn deadline(&self) -> Option<Micros> {
        self.deadline
    }

    /// Time of the latest call.
    pub fn now(&self) -> Micros {
        self.now
    }

    fn out(&mut self, step: Step) -> Output<Outcome> {
        if let Some(d) = step.timer {
            self.deadline = Some(self.now + micros(d));
        }
        if step.outcome.is_some() {
            self.deadline = None;
        }
        Output {
            send: step.send,
            wake_at: self.deadline,
            events: step.outcome.into_iter().collect(),
        }
    }

    /// The counts so far.
    pub fn stats(&self) -> UploadStats {
        self.stats
    }

    #[cfg(test)]
    fn is_done(&self) -> bool {
        self.state == State::Done
    }

    /// Begin at `now`: send MISSION_COUNT (or, for a download, MISSION_REQUEST_LIST).
    pub fn start(&mut self, now: Micros) -> Output<Outcome> {
        self.now = now;
        self.retries_left = self.cfg.retries;
        let step = if self.download.is_some() {
            self.state = State::ReadCount;
            Step {
                send: vec![self.request_list_msg()],
                timer: Some(self.cfg.mission_timeout),
                outcome: None,
            }
        } else {
            self.state = State::Sending { last_sent: None };
            Step {
                send: vec![self.count_msg()],
                timer: Some(self.cfg.mission_timeout),
                outcome: None,
            }
        };
        self.out(step)
    }

    /// Feed a message, a tick or a cancel at `now`.
    pub fn handle(&mut self, now: Micros, input: LinkInput<'_>) -> Output<Outcome> {
        self.now = now;
        if matches!(self.state, State::Idle | State::Done) {
            return Output::default();
        }
        if matches!(input, LinkInput::Tick) {
            match self.deadline {
                Some(d) if now >= d => self.deadline = None,
                // Not due yet (or no timer armed): nothing to do.
                _ => return Output::wake(self.deadline),
            }
        }
        let step = self.step(input);
        self.out(step)
    }

    fn step(&mut self, input: LinkInput<'_>) -> Step {
        match input {
            LinkInput::Cancel => {
                // Tell the vehicle so it drops the half-received mission and keeps the old.
                let send = match self.state {
                    State::Sending { .. } | State::ReadCount | State::ReadItem { .. } => {
                        vec![self.ack_msg(MavMissionResult::MAV_MISSION_OPERATION_CANCELLED)]
                    }
                    _ => vec![],
                };
                self.finish(send, Outcome::Failed(UploadError::Cancelled))
            }
            LinkInput::Tick => self.on_timer(),
            LinkInput::Message(sys, comp, msg) => {
                if sys != self.cfg.target_system
                    || (self.cfg.target_component != 0 && comp != self.cfg.target_component)
                {
                    return Step::default();
                }
                self.on_message(msg)
            }
        }
    }

    fn booting(&self) -> bool {
        !matches!(
            self.ap_status,
            Some(MavState::MAV_STATE_STANDBY | MavState::MAV_STATE_ACTIVE)
        )
    }

    /// Whether a boot-time refusal may still be retried (starts the clock on the first).
    fn within_boot_wait(&mut self) -> bool {
        let since = *self.boot_since.get_or_insert(self.now);
        self.now < since + micros(self.cfg.boot_wait)
    }

    fn on_message(&mut self, msg: &MavMessage) -> Step {
        match msg {
            MavMessage::HEARTBEAT(hb) if hb.autopilot != MavAutopilot::MAV_AUTOPILOT_INVALID => {
                self.ap_status = Some(hb.system_status);
                self.ap_armed = Some(
                    hb.base_mode
                        .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED),
                );
                if self.state == State::WaitReady && !self.booting() {
                    tracing::info!(status = ?hb.system_status, "autopilot ready");
                    return self.arm_or_start();
                }
                return Step::default();
            }
            MavMessage::STATUSTEXT(t) => {
                self.last_text = t.text.to_str().ok().map(|s| s.trim().to_string());
                return Step::default();
            }
            _ => {}
        }
        match (&self.state, msg) {
            (State::Sending { .. }, MavMessage::MISSION_REQUEST_INT(r))
                if r.mission_type == MISSION =>
            {
                self.on_request(r.seq)
            }
            (State::Sending { .. }, MavMessage::MISSION_REQUEST(r))
                if r.mission_type == MISSION =>
            {
                self.stats.legacy_requests += 1;
                self.on_request(r.seq)
            }
            (State::Sending { .. }, MavMessage::MISSION_ACK(a)) if a.mission_type == MISSION => {
                if a.mavtype == MavMissionResult::MAV_MISSION_NO_SPACE
                    && self.booting()
                    && self.within_boot_wait()
                {
                    // ArduSub answers NO_SPACE ("Only 0 items are supported") until it has
                    // booted: send MISSION_COUNT again when the timer fires.
                    tracing::info!(status = ?self.ap_status, "upload refused NO_SPACE while the autopilot boots; retrying");
                    self.state = State::Sending { last_sent: None };
                    self.requested.iter_mut().for_each(|r| *r = false);
                    self.retries_left = self.cfg.retries;
                    return Step {
                        timer: Some(self.cfg.mission_timeout),
                        ..Step::default()
                    };
                }
                if a.mavtype != MavMissionResult::MAV_MISSION_ACCEPTED {
                    return self.finish(vec![], Outcome::Failed(UploadError::Rejected(a.mavtype)));
                }
                if self.requested.iter().any(|r| !r) {
                    // An ACK before every item was asked for is not about this upload (a
                    // stale ACK of an earlier transfer): ignore it, the timers carry on.
                    self.stats.ignored += 1;
                    tracing::debug!("MISSION_ACK before all items were requested: ignored");
                    return Step::default();
                }
                tracing::info!(items = self.items.len(), "mission accepted");
                self.after_accept()
            }
            (State::ReadCount | State::ReadItem { .. }, MavMessage::MISSION_ACK(a))
                if a.mission_type == MISSION
                    && a.mavtype != MavMissionResult::MAV_MISSION_ACCEPTED =>
            {
                let e = format!("autopilot refused the read-back: {:?}", a.mavtype);
                self.finish(vec![], Outcome::Failed(UploadError::VerifyMismatch(e)))
            }
            (State::ReadCount, MavMessage::MISSION_COUNT(c)) if c.mission_type == MISSION => {
                if self.download.is_some() {
                    if c.count == 0 {
                        return self.finish(vec![], Outcome::Downloaded(Vec::new()));
                    }
                    self.retries_left = self.cfg.retries;
                    return self.read_next(c.count, 0);
                }
                if c.count as usize != self.items.len() {
                    let e = format!(
                        "autopilot holds {} items, we sent {}",
                        c.count,
                        self.items.len()
                    );
                    return self.finish(vec![], Outcome::Failed(UploadError::VerifyMismatch(e)));
                }
                self.retries_left = self.cfg.retries;
                self.read_next(c.count, 0)
            }
            (&State::ReadItem { count, next }, MavMessage::MISSION_ITEM_INT(it))
                if it.mission_type == MISSION && it.seq == next =>
            {
                if let Some(got) = &mut self.download {
                    got.push(it.clone());
                    self.retries_left = self.cfg.retries;
                    if next + 1 < count {
                        return self.read_next(count, next + 1);
                    }
                    let got = std::mem::take(got);
                    return self.finish(
                        vec![self.ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED)],
                        Outcome::Downloaded(got),
                    );
                }
                let skip = next == 0 && self.cfg.verify_skip_home;
                if !skip {
                    if let Err(e) = self.items[next as usize].matches(it) {
                        return self.finish(
                            vec![self.ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED)],
                            Outcome::Failed(UploadError::VerifyMismatch(e)),
                        );
                    }
                }
                self.retries_left = self.cfg.retries;
                if next + 1 < count {
                    self.read_next(count, next + 1)
                } else {
                    self.verified = true;
                    let mut out = self.after_verify();
                    out.send
                        .insert(0, self.ack_msg(MavMissionResult::MAV_MISSION_ACCEPTED));
                    out
                }
            }
            (&State::Arming { .. }, MavMessage::COMMAND_ACK(a))
                if a.command == MavCmd::MAV_CMD_COMPONENT_ARM_DISARM =>
            {
                match a.result {
                    MavResult::MAV_RESULT_ACCEPTED => {
                        tracing::info!("armed");
                        self.ap_armed = Some(true);
                        self.retries_left = self.cfg.command_retries;
                        self.send_start(0)
                    }
                    MavResult::MAV_RESULT_IN_PROGRESS => Step {
                        timer: Some(self.cfg.command_timeout),
                        ..Step::default()
                    },
                    r if self.within_boot_wait() => {
                        tracing::info!(result = ?r, text = ?self.last_text, "arming refused; retrying");
                        self.retry_later(true)
                    }
                    r => {
                        let text = self.last_text.clone();
                        self.finish(
                            vec![],
                            Outcome::Failed(UploadError::ArmRejected { result: r, text }),
                        )
                    }
                }
            }
            (&State::Starting { .. }, MavMessage::COMMAND_ACK(a))
                if a.command == MavCmd::MAV_CMD_MISSION_START =>
            {
                match a.result {
                    MavResult::MAV_RESULT_ACCEPTED => {
                        tracing::info!("mission started");
                        self.finish(
                            vec![],
                            Outcome::Accepted {
                                verified: self.verified,
                                started: true,
                            },
                        )
                    }
                    MavResult::MAV_RESULT_IN_PROGRESS => Step {
                        timer: Some(self.cfg.command_timeout),
                        ..Step::default()
                    },
                    // With the start sequence on, a refusal while the autopilot lacks a
                    // position (ArduSub: "AUTO requires position") is retried.
                    r if self.cfg.arm
                        && r != MavResult::MAV_RESULT_UNSUPPORTED
                        && self.within_boot_wait() =>
                    {
                        tracing::info!(result = ?r, text = ?self.last_text, "mission start refused; retrying");
                        self.retry_later(false)
                    }
                    r => {
                        let text = self.last_text.clone();
                        self.finish(
                            vec![],
                            Outcome::Failed(UploadError::StartRejected { result: r, text }),
                        )
                    }
                }
            }
            _ => Step::default(),
        }
    }

    fn on_request(&mut self, seq: u16) -> Step {
        self.stats.requests += 1;
        let Some(item) = self.items.get(seq as usize) else {
            self.stats.ignored += 1;
            tracing::warn!(
                seq,
                count = self.items.len(),
                "request for a seq beyond the mission"
            );
            return Step::default();
        };
        if self.requested[seq as usize] {
            self.stats.duplicate_requests += 1;
        } else {
            // Progress: a fresh seq resets the retry budget.
            self.requested[seq as usize] = true;
            self.retries_left = self.cfg.retries;
        }
        self.state = State::Sending {
            last_sent: Some(seq),
        };
        let last = seq as usize + 1 == self.items.len();
        let msg = MavMessage::MISSION_ITEM_INT(
            item.to_message(self.cfg.target_system, self.cfg.target_component),
        );
        Step {
            send: vec![msg],
            timer: Some(if last {
                self.cfg.mission_timeout
            } else {
                self.cfg.item_timeout
            }),
            outcome: None,
        }
    }

    fn on_timer(&mut self) -> Step {
        match self.state {
            State::WaitReady => {
                if self.within_boot_wait() {
                    return Step {
                        timer: Some(self.cfg.command_timeout),
                        ..Step::default()
                    };
                }
                let waited_s = self.cfg.boot_wait.as_secs_f64();
                let e = UploadError::NotReady {
                    status: self.ap_status,
                    waited_s,
                    text: self.last_text.clone(),
                };
                return self.finish(vec![], Outcome::Failed(e));
            }
            State::RetryLater { arm } => {
                self.retries_left = self.cfg.command_retries;
                return if arm {
                    self.send_arm(0)
                } else {
                    self.send_start(0)
                };
            }
            _ => {}
        }
        if self.retries_left == 0 {
            let (stage, detail) = match &self.state {
                State::Sending { last_sent: None } => {
                    (Stage::Upload, " to MISSION_COUNT".to_string())
                }
                State::Sending { last_sent: Some(s) } => {
                    let got = self.requested.iter().filter(|r| **r).count();
                    (
                        Stage::Upload,
                        format!(" after item {s} ({got} of {} requested)", self.items.len()),
                    )
                }
                State::ReadCount => (Stage::Verify, " to MISSION_REQUEST_LIST".into()),
                State::ReadItem { next, .. } => (Stage::Verify, format!(" for item {next}")),
                _ => (Stage::Start, " (no COMMAND_ACK)".into()),
            };
            let send = if stage == Stage::Start {
                vec![]
            } else {
                vec![self.ack_msg(MavMissionResult::MAV_MISSION_OPERATION_CANCELLED)]
            };
            let retries = if stage == Stage::Start {
                self.cfg.command_retries
            } else {
                self.cfg.retries
            };
            return self.finish(
                send,
                Outcome::Failed(UploadError::RetriesExhausted {
                    stage,
                    retries,
                    detail,
                }),
            );
        }
        self.retries_left -= 1;
        self.stats.resends += 1;
        match self.state.clone() {
            State::Sending { last_sent: None } => Step {
                send: vec![self.count_msg()],
                timer: Some(self.cfg.mission_timeout),
                outcome: None,
            },
            State::Sending { last_sent: Some(s) } => {
                // The item or the next request was lost: resending the item makes the vehicle
                // ask again (or re-ACK after the last one).
                let mut out = self.on_request_resend(s);
                out.timer = Some(if s as usize + 1 == self.items.len() {
                    self.cfg.mission_timeout
                } else {
                    self.cfg.item_timeout
                });
                out
            }
            State::ReadCount => Step {
                send: vec![self.request_list_msg()],
                timer: Some(self.cfg.mission_timeout),
                outcome: None,
            },
            State::ReadItem { count, next } => self.read_next(count, next),
            State::Starting { confirmation } => self.send_start(confirmation.wrapping_add(1)),
            State::Arming { confirmation } => self.send_arm(confirmation.wrapping_add(1)),
            State::WaitReady | State::RetryLater { .. } => Step::default(),
            State::Idle | State::Done => Step::default(),
        }
    }

    fn on_request_resend(&self, seq: u16) -> Step {
        Step {
            send: vec![MavMessage::MISSION_ITEM_INT(
                self.items[seq as usize]
                    .to_message(self.cfg.target_system, self.cfg.target_component),
            )],
            ..Step::default()
        }
    }

    fn after_accept(&mut self) -> Step {
        if self.cfg.verify {
            self.state = State::ReadCount;
            self.retries_left = self.cfg.retries;
            return Step {
                send: vec![self.request_list_msg()],
                timer: Some(self.cfg.mission_timeout),
                outcome: None,
            };
        }
        self.after_verify()
    }

    fn after_verify(&mut self) -> Step {
        if self.cfg.start && self.cfg.arm {
            self.boot_since = None;
            if self.booting() {
                tracing::info!(status = ?self.ap_status, "waiting for MAV_STATE_STANDBY before arming");
                self.state = State::WaitReady;
                return Step {
                    timer: Some(self.cfg.command_timeout),
                    ..Step::default()
                };
            }
            return self.arm_or_start();
        }
        if self.cfg.start {
            self.retries_left = self.cfg.command_retries;
            return self.send_start(0);
        }
        let verified = self.verified;
        self.finish(
            vec![],
            Outcome::Accepted {
                verified,
                started: false,
            },
        )
    }

    /// Ready: arm unless armed already, then start.
    fn arm_or_start(&mut self) -> Step {
        self.retries_left = self.cfg.command_retries;
        if self.ap_armed == Some(true) {
            tracing::info!("already armed: starting the mission");
            return self.send_start(0);
        }
        self.send_arm(0)
    }

    fn retry_later(&mut self, arm: bool) -> Step {
        self.state = State::RetryLater { arm };
        Step {
            timer: Some(self.cfg.command_timeout),
            ..Step::default()
        }
    }

    fn send_arm(&mut self, confirmation: u8) -> Step {
        tracing::info!(confirmation, "arming (MAV_CMD_COMPONENT_ARM_DISARM)");
        self.state = State::Arming { confirmation };
        Step {
            send: vec![MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                param1: 1.0,
                command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                target_system: self.cfg.target_system,
                target_component: self.cfg.target_component,
                confirmation,
                ..Default::default()
            })],
            timer: Some(self.cfg.command_timeout),
            outcome: None,
        }
    }

    fn send_start(&mut self, confirmation: u8) -> Step {
        tracing::info!(confirmation, "starting the mission (MAV_CMD_MISSION_START)");
        self.state = State::Starting { confirmation };
        Step {
            send: vec![MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                param1: 0.0,
                param2: 0.0,
                command: MavCmd::MAV_CMD_MISSION_START,
                target_system: self.cfg.target_system,
                target_component: self.cfg.target_component,
                confirmation,
                ..Default::default()
            })],
            timer: Some(self.cfg.command_timeout),
            outcome: None,
        }
    }

    fn read_next(&mut self, count: u16, next: u16) -> Step {
        self.state = State::ReadItem { count, next };
        Step {
            send: vec![MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq: next,
                target_system: self.cfg.target_system,
                target_component: self.cfg.target_component,
                mission_type: MISSION,
            })],
            timer: Some(self.cfg.item_timeout.max(self.cfg.mission_timeout / 2)),
            outcome: None,
        }
    }

    fn finish(&mut self, send: Vec<MavMessage>, outcome: Outcome) -> Step {
        self.state = State::Done;
        match &outcome {
            // The caller reports failures; logging them as warnings too would say it twice.
            Outcome::Failed(e) => tracing::info!(error = %e, "mission transfer failed"),
            Outcome::Accepted { .. } => tracing::info!(?outcome, "mission transfer done"),
            Outcome::Downloaded(items) => {
                tracing::info!(items = items.len(), "mission read back")
            }
        }
        Step {
            send,
            timer: None,
            outcome: Some(outcome),
        }
    }

    fn count_msg(&self) -> MavMessage {
        MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: self.items.len() as u16,
            target_system: self.cfg.target_system,
            target_component: self.cfg.target_component,
            mission_type: MISSION,
        })
    }

    fn request_list_msg(&self) -> MavMessage {
        MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: self.cfg.target_system,
            target_component: self.cfg.target_component,
            mission_type: MISSION,
        })
    }

    fn ack_msg(&self, result: MavMissionResult) -> MavMessage {
        MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            target_system: self.cfg.target_system,
            target_component: self.cfg.target_component,
            mavtype: result,
            mission_type: MISSION,
        })
    }
}

#[cfg(test)]
#[path = "upload_tests.rs"]
mod tests;

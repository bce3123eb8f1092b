//! The event loop's state, with one method per kind of input it selects on (link session
//! events, worker replies, operator answers, upload and read-back outcomes, the vehicle's
//! state, the status tick) and one that carries out what the mission machine wants. Every
//! input method returns the machine events it gives rise to; [`Daemon::carry_out`] feeds them
//! to the machine. [`super::event_loop::run`] sets the daemon up and owns the select.

use std::sync::Arc;
use std::time::{Duration, Instant};

use tokio::sync::{mpsc, oneshot, watch};

use crate::journal::{JournalHandle, Stamp};
use serde::Serialize;

use crate::link::dialect::{BathyplanState, MavMessage, MavSeverity, STATUSTEXT_DATA};
use crate::link::mission::{build, Mission, MissionOptions};
use crate::link::monitor::{MonitorEvent, VehicleState};
use crate::link::peer::PeerEvent;
use crate::link::session::{SessionCommand, SessionEvent};
use crate::link::upload::Outcome;
use crate::mission::machine::{Action, Event, Machine, Phase};
use crate::plan::PlanFile;
use crate::policy::Choice;

use super::event_loop::{cpu_s, unix_s, MissionReport};
use super::intake::{Intake, JobMark};
use super::notify::Notifier;
use super::sensors::PortStats;
use super::setup::Prepared;
use super::state_dir::StateDir;
use super::worker::{Job, Reply, SnapshotReport, WorkerShared};

#[derive(Debug, Clone, Serialize)]
pub(super) struct Status<'a> {
    phase: Phase,
    dives_flown: usize,
    budget: usize,
    upload: u32,
    plans: u32,
    autopilot: &'a str,
    vehicle: VehicleSummary,
    total_variance: Option<f64>,
    last_snapshot: Option<&'a SnapshotReport>,
    sonar: PortStats,
    dvl: PortStats,
    worker_jobs_waiting: usize,
    journal: crate::journal::JournalStats,
    uptime_s: f64,
    unix_time: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    ended: Option<&'a str>,
}

#[derive(Debug, Clone, Default, Serialize)]
pub(super) struct VehicleSummary {
    depth: Option<f64>,
    lat: Option<f64>,
    lon: Option<f64>,
    armed: Option<bool>,
    mode: Option<u32>,
    mission_current: Option<u16>,
}

impl From<&VehicleState> for VehicleSummary {
    fn from(v: &VehicleState) -> Self {
        VehicleSummary {
            depth: v.depth,
            lat: v.lat,
            lon: v.lon,
            armed: v.armed,
            mode: v.custom_mode,
            mission_current: v.mission_current,
        }
    }
}

/// Read back what the autopilot holds; `(upload, whether it holds `expected` item for
/// item)` comes back on `answer` when the transfer ends.
pub(super) async fn check_mission(
    cmd: &mpsc::Sender<SessionCommand>,
    answer: &mpsc::UnboundedSender<(u32, bool)>,
    upload: u32,
    expected: Option<Mission>,
) {
    let (tx, rx) = oneshot::channel();
    let _ = cmd.send(SessionCommand::ReadBack { reply: tx }).await;
    let answer = answer.clone();
    tokio::spawn(async move {
        let holds = match (rx.await, expected) {
            (Ok(Ok(items)), Some(m)) => {
                items.len() == m.items.len()
                    && m.items
                        .iter()
                        .zip(&items)
                        .all(|(a, b)| a.matches(b).is_ok())
            }
            _ => false,
        };
        let _ = answer.send((upload, holds));
    });
}

pub(super) fn status_text(text: &str) -> MavMessage {
    let mut t: String = text.chars().take(50).collect();
    while t.len() > 50 {
        t.pop();
    }
    MavMessage::STATUSTEXT(STATUSTEXT_DATA {
        severity: MavSeverity::MAV_SEVERITY_INFO,
        text: t.as_str().into(),
        ..Default::default()
    })
}

/// What a worker reply means for the loop.
pub(super) enum Flow {
    Go(Vec<Event>),
    /// The mission report is written and the daemon is to exit.
    End,
}

/// The upload, read-back and approval outcomes come back on these.
pub(super) struct Answers {
    pub uploaded: mpsc::UnboundedSender<(u32, Result<(), String>)>,
    pub checked: mpsc::UnboundedSender<(u32, bool)>,
    /// (the decision waiting for the operator, its plan, approved?)
    pub approved: mpsc::UnboundedSender<(Event, u32, bool)>,
}

/// What the status tick reads besides the daemon's own state.
pub(super) struct Gauges<'a> {
    pub notify: &'a Notifier,
    pub sonar: watch::Receiver<PortStats>,
    pub dvl: watch::Receiver<PortStats>,
    pub jobs: crossbeam_channel::Sender<Job>,
    pub shared: Arc<WorkerShared>,
    /// A worker busy with one job longer than this is stuck: no more watchdog pings.
    pub stuck_after: Duration,
}

pub(super) struct Daemon<'a> {
    pub p: &'a Prepared,
    pub opts: MissionOptions,
    pub state: StateDir,
    pub journal: JournalHandle,
    pub intake: Intake,
    pub cmd: mpsc::Sender<SessionCommand>,
    pub answers: Answers,
    pub gauges: Gauges<'a>,
    pub machine: Machine,
    /// The machine state last journaled.
    pub saved_json: String,
    pub policy: String,
    pub t_start: Instant,
    pub cpu0: f64,
    pub recoveries: u64,
    pub awaiting_approval: bool,
    pub decided_at: Option<Instant>,
    pub latencies: Vec<f64>,
    /// A rebooted autopilot may come back faster than the link notices it was gone: once the
    /// vehicle has reported our mission's item count, a different count means it lost it.
    pub total_seen: bool,
    pub check_inflight: bool,
    /// The batch in flight, as uploaded: to compare with what the autopilot holds.
    pub mission_upload: Option<(u32, Mission)>,
    pub wake: Option<tokio::time::Instant>,
    pub last_snapshot: Option<SnapshotReport>,
    pub alive: bool,
    pub finishing: Option<String>,
    pub report: Option<MissionReport>,
    pub signalled: bool,
}

impl Daemon<'_> {
    pub fn session_event(&mut self, ev: SessionEvent) -> Vec<Event> {
        match ev {
            SessionEvent::Peer(PeerEvent::Found { system_id, .. }) => {
                tracing::info!(system_id, "autopilot found");
                self.alive = true;
                vec![Event::AutopilotFound]
            }
            SessionEvent::Peer(PeerEvent::Lost { system_id }) => {
                tracing::warn!(system_id, "autopilot lost");
                self.alive = false;
                vec![Event::AutopilotLost]
            }
            SessionEvent::Vehicle(MonitorEvent::Surfaced { dive, .. }) => {
                match &self.mission_upload {
                    Some((upload, _)) => {
                        tracing::info!(upload, dive, "surfaced: dive finished");
                        vec![Event::Surfaced {
                            upload: *upload,
                            index: dive,
                        }]
                    }
                    None => vec![],
                }
            }
            // (The worker's GPS fixes come through the intake, from the same bytes.)
            SessionEvent::Vehicle(MonitorEvent::StatusText(sev, text)) => {
                tracing::info!(?sev, %text, "autopilot says");
                vec![]
            }
            SessionEvent::Vehicle(other) => {
                tracing::debug!(?other, "vehicle");
                vec![]
            }
        }
    }

    pub async fn worker_reply(&mut self, r: Reply) -> Flow {
        match r {
            Reply::Snapshot(s) => {
                tracing::info!(
                    done = s.done,
                    total_variance = s.total_variance,
                    refresh_ms = s.refresh_ms,
                    points = s.points,
                    "map snapshot written"
                );
                self.last_snapshot = Some(s);
            }
            Reply::Decided {
                gen,
                choice,
                plan_id,
                dives,
                record,
            } => {
                let mut line = super::worker::decision_line(&self.policy, &record);
                line["unix_time"] = serde_json::json!(unix_s());
                self.journal
                    .append_event_json("decision", Stamp::now(), &line);
                if let Err(e) = self.state.append_jsonl("decisions.jsonl", &line) {
                    tracing::error!(error = %e, "decision not recorded");
                }
                let word = if choice == Choice::Replan {
                    "replan"
                } else {
                    "keep"
                };
                tracing::info!(dive = record.dive, decision = word, reason = %record.reason, ms = record.timings_ms.total, "decision");
                self.say(&format!(
                    "bp: dive {} {word}: {}",
                    record.dive, record.reason
                ));
                let ev = Event::Decided {
                    gen,
                    choice,
                    plan_id,
                    dives: dives.clone(),
                };
                let approval = self.p.cfg.link.require_approval && choice == Choice::Replan;
                match plan_id.filter(|_| approval) {
                    Some(id) => self.propose(ev, id, dives).await,
                    None => return Flow::Go(vec![ev]),
                }
            }
            Reply::PlanFailed { gen, error } => {
                tracing::error!(%error, "planning failed");
                return Flow::Go(vec![Event::PlanFailed { gen, error }]);
            }
            Reply::Warning(w) => tracing::warn!(warning = %w, "worker"),
            Reply::Finished(s) => {
                self.finished(s);
                if self.p.exit_when_done || self.signalled {
                    return Flow::End;
                }
            }
        }
        Flow::Go(vec![])
    }

    /// The operator approves a new plan before it is flown.
    async fn propose(&mut self, ev: Event, id: u32, dives: Vec<crate::plan::Dive>) {
        let plan = PlanFile::new(dives);
        let items = build(&plan, &self.p.frame, &self.opts).map_or(0, |m| m.items.len());
        let proposal = crate::link::approval::proposal(id, &plan, items as u16, (0, 0));
        let (tx, rx) = oneshot::channel();
        let _ = self
            .cmd
            .send(SessionCommand::Approve {
                plan_id: id,
                proposal,
                reply: tx,
            })
            .await;
        tracing::info!(plan_id = id, "plan proposed; waiting for the operator");
        self.awaiting_approval = true;
        let answer = self.answers.approved.clone();
        tokio::spawn(async move {
            let ok = matches!(rx.await, Ok(crate::link::approval::Verdict::Approved));
            let _ = answer.send((ev, id, ok));
        });
    }

    /// The worker wrote the final map: the mission report.
    fn finished(&mut self, s: SnapshotReport) {
        self.last_snapshot = Some(s.clone());
        let m = &self.p.cfg.mission;
        let r = MissionReport {
            status: self.finishing.clone().unwrap_or_else(|| "completed".into()),
            policy: self.policy.clone(),
            budget: m.budget,
            dives: self.machine.flown().to_vec(),
            final_total_variance: Some(s.total_variance),
            plans: self.machine.plans(),
            uploads: self.machine.batch().0,
            wall_s: self.t_start.elapsed().as_secs_f64(),
            cpu_s: cpu_s() - self.cpu0,
            surfacing_to_accepted_s: self.latencies.clone(),
            recoveries: self.recoveries,
            stream: Some(s.stream),
        };
        self.journal.append_event_json("mission", Stamp::now(), &r);
        if let Err(e) = self.state.write_json("mission.json", &r) {
            tracing::error!(error = %e, "mission.json not written");
        }
        tracing::info!(status = %r.status, dives = r.dives.len(), total_variance = s.total_variance, "mission over");
        self.say(&format!("bp: mission {}", r.status));
        self.report = Some(r);
    }

    /// The operator's answer to a proposed plan.
    pub fn approval(&mut self, ev: Event, id: u32, approved: bool) -> Vec<Event> {
        self.awaiting_approval = false;
        let Event::Decided { gen, .. } = ev else {
            tracing::error!(
                ?ev,
                "an approval answer for something other than a decision"
            );
            return vec![];
        };
        if approved {
            tracing::info!(plan_id = id, "operator approved the plan");
            vec![ev]
        } else {
            tracing::warn!(plan_id = id, "operator rejected the plan");
            self.say(&format!("bp: plan {id} rejected"));
            vec![Event::PlanFailed {
                gen,
                error: format!("the operator rejected plan {id}"),
            }]
        }
    }

    pub fn uploaded(&mut self, upload: u32, result: Result<(), String>) -> Vec<Event> {
        if result.is_ok() {
            if let Some(t) = self.decided_at.take() {
                self.latencies.push(t.elapsed().as_secs_f64());
            }
        }
        match &result {
            Ok(()) => tracing::info!(upload, "mission accepted and started"),
            Err(e) => tracing::warn!(upload, error = %e, "upload failed"),
        }
        vec![Event::Uploaded { upload, result }]
    }

    pub fn checked(&mut self, upload: u32, holds_mission: bool) -> Vec<Event> {
        self.check_inflight = false;
        if !holds_mission {
            self.total_seen = false;
        }
        vec![Event::MissionCheck {
            upload,
            holds_mission,
        }]
    }

    /// While diving: a mission item count other than ours means the autopilot lost it.
    pub async fn vehicle_changed(&mut self, v: &VehicleState) {
        tracing::trace!(total = ?v.mission_total, phase = ?self.machine.phase(), seen = self.total_seen, "vehicle state");
        if self.machine.phase() != Phase::Diving || self.check_inflight {
            return;
        }
        let Some((upload, mission)) = &self.mission_upload else {
            return;
        };
        let expected = mission.items.len() as u16;
        if v.mission_total == Some(expected) {
            self.total_seen = true;
        } else if self.total_seen {
            tracing::warn!(reported = ?v.mission_total, expected, "the autopilot reports another mission; reading it back");
            self.check_inflight = true;
            let (upload, mission) = (*upload, mission.clone());
            check_mission(&self.cmd, &self.answers.checked, upload, Some(mission)).await;
        }
    }

    /// Once a second: the watchdog, journal alerts, systemd status, `status.json` and the
    /// BATHYPLAN_STATUS message.
    pub fn status_tick(&mut self, v: &VehicleState) {
        let g = &self.gauges;
        let m = &self.p.cfg.mission;
        let busy = g
            .shared
            .busy_since_us
            .load(std::sync::atomic::Ordering::Relaxed);
        if g.notify.watchdog().is_some() {
            if super::notify::worker_alive(busy, Stamp::now().wall_us, g.stuck_after) {
                g.notify.watchdog_ping();
            } else {
                tracing::error!("the worker thread is stuck; withholding the watchdog ping");
            }
        }
        if let Some(alert) = self.journal.take_alert() {
            tracing::error!(%alert, "journal");
            self.say(&format!("bp: journal {alert}"));
        }
        let (phase, flown) = (self.machine.phase(), self.machine.flown().len());
        self.gauges
            .notify
            .status(&format!("{phase:?}: {flown} of {} dives flown", m.budget));
        let st = Status {
            phase,
            dives_flown: flown,
            budget: m.budget,
            upload: self.machine.batch().0,
            plans: self.machine.plans(),
            autopilot: if self.alive { "alive" } else { "lost" },
            vehicle: VehicleSummary::from(v),
            total_variance: self.last_snapshot.as_ref().map(|s| s.total_variance),
            last_snapshot: self.last_snapshot.as_ref(),
            sonar: self.gauges.sonar.borrow().clone(),
            dvl: self.gauges.dvl.borrow().clone(),
            worker_jobs_waiting: self.gauges.jobs.len(),
            journal: self.journal.stats(),
            uptime_s: self.t_start.elapsed().as_secs_f64(),
            unix_time: unix_s(),
            ended: self.report.as_ref().map(|r| r.status.as_str()),
        };
        if let Err(e) = self.state.write_json("status.json", &st) {
            tracing::warn!(error = %e, "status.json not written");
        }
        let bstate = match phase {
            Phase::WaitingAutopilot => BathyplanState::BATHYPLAN_STATE_IDLE,
            Phase::Uploading | Phase::RetryWait => BathyplanState::BATHYPLAN_STATE_UPLOADING,
            Phase::Diving => BathyplanState::BATHYPLAN_STATE_DIVING,
            Phase::Resuming => BathyplanState::BATHYPLAN_STATE_MAPPING,
            Phase::Deciding if self.awaiting_approval => {
                BathyplanState::BATHYPLAN_STATE_AWAITING_APPROVAL
            }
            Phase::Deciding => BathyplanState::BATHYPLAN_STATE_PLANNING,
            Phase::Done => BathyplanState::BATHYPLAN_STATE_DONE,
        };
        let _ = self
            .cmd
            .try_send(SessionCommand::Send(crate::link::approval::status(
                bstate,
                self.machine.plans(),
                flown as u16,
                m.budget as u16,
                self.last_snapshot.as_ref().map(|s| s.total_variance),
            )));
    }

    /// A STATUSTEXT to the autopilot (and the operator's ground station).
    fn say(&self, text: &str) {
        let _ = self.cmd.try_send(SessionCommand::Send(status_text(text)));
    }

    /// Carry out what the machine wants, feeding back what follows at once; then journal the
    /// mission state if it changed.
    pub async fn carry_out(&mut self, mut evs: Vec<Event>) {
        let handled = !evs.is_empty();
        while let Some(ev) = evs.pop() {
            for a in self.machine.handle(ev) {
                if let Some(next) = self.act(a).await {
                    evs.push(next);
                }
            }
        }
        if handled {
            // The mission state after every change, for a restart to carry on from.
            let now = serde_json::to_string(&self.machine.saved()).unwrap_or_default();
            if now != self.saved_json {
                self.journal
                    .append_event(super::recovery::MACHINE_EVENT, Stamp::now(), &now);
                self.saved_json = now;
            }
        }
    }

    /// One action of the machine; an event that follows from it at once, if any.
    async fn act(&mut self, a: Action) -> Option<Event> {
        match a {
            Action::Upload { upload, dives } => return self.upload(upload, dives).await,
            Action::Snapshot { done } => {
                let _ = self.intake.control(JobMark::Snapshot { done });
                // The mission state at this surfacing, made durable with all bytes before it.
                self.journal.append_event_json(
                    "mission_state",
                    Stamp::now(),
                    &serde_json::json!({
                        "done": done,
                        "flown": self.machine.flown(),
                        "pending": self.machine.pending(),
                        "upload": self.machine.batch().0,
                    }),
                );
                let sync = self.journal.request_sync();
                tokio::spawn(async move {
                    if let Ok(Err(e)) = sync.await {
                        tracing::error!(error = %e, "journal sync at the surfacing failed");
                    }
                });
            }
            Action::Decide(req) => {
                self.decided_at = Some(Instant::now());
                tracing::info!(
                    done = req.done,
                    to_plan = req.to_plan,
                    first = req.first,
                    "surfaced at a decision point; deciding"
                );
                let _ = self.intake.control(JobMark::Decide(req));
            }
            Action::CheckMission { upload } => {
                self.check_inflight = true;
                let expected = self.mission_upload.as_ref().map(|(_, m)| m.clone());
                check_mission(&self.cmd, &self.answers.checked, upload, expected).await;
            }
            Action::Adopt { upload } => {
                if let Some((_, mission)) =
                    self.mission_upload.as_ref().filter(|(u, _)| *u == upload)
                {
                    tracing::info!(
                        upload,
                        items = mission.items.len(),
                        "following the mission the autopilot flies"
                    );
                    let _ = self
                        .cmd
                        .send(SessionCommand::AdoptMission(mission.clone()))
                        .await;
                    self.total_seen = false;
                }
            }
            Action::Wake { after_ms } => {
                self.wake = Some(tokio::time::Instant::now() + Duration::from_millis(after_ms));
            }
            Action::Say(text) => {
                tracing::info!(%text, "mission");
                self.say(&format!("bp: {text}"));
            }
            Action::Finish { status } => {
                tracing::info!(%status, "mission finishing");
                self.finishing = Some(status);
                if self.signalled {
                    self.gauges
                        .shared
                        .stop
                        .store(true, std::sync::atomic::Ordering::Relaxed);
                }
                let _ = self.intake.control(JobMark::Finish);
            }
        }
        None
    }

    /// Upload a batch and start it; the outcome comes back on `answers.uploaded`.
    async fn upload(&mut self, upload: u32, dives: Vec<crate::plan::Dive>) -> Option<Event> {
        let plan = PlanFile::new(dives);
        let mission = match build(&plan, &self.p.frame, &self.opts) {
            Ok(m) => m,
            Err(e) => {
                return Some(Event::Uploaded {
                    upload,
                    result: Err(format!("mission: {e}")),
                })
            }
        };
        tracing::info!(
            upload,
            dives = plan.dives.len(),
            items = mission.items.len(),
            "uploading"
        );
        let _ = self
            .cmd
            .send(SessionCommand::SetMission(mission.clone()))
            .await;
        let (tx, rx) = oneshot::channel();
        let _ = self
            .cmd
            .send(SessionCommand::Upload {
                items: mission.items.clone(),
                verify: true,
                start: true,
                reply: tx,
            })
            .await;
        self.mission_upload = Some((upload, mission));
        self.total_seen = false;
        let answer = self.answers.uploaded.clone();
        tokio::spawn(async move {
            let r = match rx.await {
                Ok(Outcome::Accepted { .. }) => Ok(()),
                Ok(Outcome::Failed(e)) => Err(e.to_string()),
                Ok(other) => Err(format!("unexpected outcome {other:?}")),
                Err(_) => Err("the link task ended".into()),
            };
            let _ = answer.send((upload, r));
        });
        None
    }
}

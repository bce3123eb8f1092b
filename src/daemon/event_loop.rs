//! The daemon's one event loop: it opens the ports, starts the tasks and the worker, merges
//! their outputs into mission events, feeds the [`Machine`] and carries out its actions
//! (uploads through the link session, jobs to the worker, files in the state directory).

use std::future::Future;
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde::Serialize;
use tokio::sync::{mpsc, oneshot, watch};

use crate::link::dialect::{BathyplanState, MavMessage, MavSeverity, STATUSTEXT_DATA};
use crate::link::mission::{build, Mission, MissionOptions, Vertical};
use crate::link::monitor::{MonitorEvent, VehicleState};
use crate::link::peer::PeerEvent;
use crate::link::session::{run_session, SessionCommand, SessionEvent};
use crate::link::transport::{LinkIo, LinkOptions};
use crate::link::upload::Outcome;
use crate::mission::machine::{Action, Event, Machine, MissionDive, Phase, Settings};
use crate::plan::PlanFile;
use crate::policy::Choice;

use super::intake::{Intake, JobMark};
use super::recovery::StreamDecoders;
use super::sensors::{read_port, Port, PortStats};
use super::setup::{DaemonError, Prepared};
use super::shutdown;
use super::state_dir::StateDir;
use super::worker::{Job, Reply, SnapshotReport, Worker, WorkerSetup, WorkerShared};
use crate::journal::{Journal, Port as JPort, Stamp};

/// The journal event kind written at every start: `config` (TOML), `origin`, `initial`.
pub const START_EVENT: &str = "start";

/// `mission.json`: how the mission ended.
#[derive(Debug, Clone, Serialize)]
pub struct MissionReport {
    pub status: String,
    pub policy: String,
    pub budget: usize,
    pub dives: Vec<MissionDive>,
    pub final_total_variance: Option<f64>,
    pub plans: u32,
    pub uploads: u32,
    pub wall_s: f64,
    pub cpu_s: f64,
    /// Per decision point: from the surfacing to the next mission accepted (and started) by
    /// the autopilot — refresh, re-learn, plan, approval and upload — in seconds.
    pub surfacing_to_accepted_s: Vec<f64>,
    /// Restarts that carried on from the journal.
    pub recoveries: u64,
    /// What the reconstruction took in over the whole mission (all runs).
    pub stream: Option<super::worker::StreamCounts>,
}

#[derive(Debug, Clone, Serialize)]
struct Status<'a> {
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
struct VehicleSummary {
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

fn unix_s() -> f64 {
    Stamp::now().wall_us as f64 * 1e-6
}

/// Read back what the autopilot holds; `(upload, whether it holds `expected` item for
/// item)` comes back on `answer` when the transfer ends.
async fn check_mission(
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

fn cpu_s() -> f64 {
    // SAFETY: getrusage fills the struct we pass.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut ru) } != 0 {
        return 0.0;
    }
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(ru.ru_utime) + t(ru.ru_stime)
}

fn status_text(text: &str) -> MavMessage {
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

/// Run the mission until it ends (and, without `exit_when_done`, until `shutdown`).
pub async fn run(
    p: Prepared,
    shutdown_signal: impl Future<Output = ()>,
) -> Result<MissionReport, DaemonError> {
    let t_start = Instant::now();
    let cpu0 = cpu_s();
    let cfg = &p.cfg;
    // Open every port before anything is written: a wrong path is one clear line.
    let open = |what: &'static str, (path, baud): &(String, u32)| {
        crate::serial::open(path, *baud).map_err(|e| DaemonError::Port {
            what,
            path: path.clone(),
            error: e.to_string(),
        })
    };
    let sonar_fd = open("sonar", &p.sonar)?;
    let dvl_fd = open("DVL", &p.dvl)?;
    let link_opts = LinkOptions::from_config(&cfg.link)
        .map_err(|e| DaemonError::Config(format!("link.signing_key_file: {e}")))?;
    let mut io = LinkIo::connect(p.link.clone(), link_opts)
        .await
        .map_err(|e| DaemonError::Link(format!("{:?}: {e}", p.link)))?;
    let state = StateDir::create(&p.state)?;
    let (journal, recovered) = Journal::spawn(&state.path("journal"), &cfg.journal)
        .map_err(|e| DaemonError::Config(format!("journal: {e}")))?;
    if recovered.lost_bytes > 0 || recovered.damaged_bytes > 0 {
        tracing::warn!(
            lost_bytes = recovered.lost_bytes,
            damaged_bytes = recovered.damaged_bytes,
            records = recovered.records,
            "journal: a torn or damaged tail was cut on open"
        );
    } else {
        tracing::info!(records = recovered.records, "journal open");
    }
    let notify = super::notify::Notifier::from_env();
    let (trigger, shutdown) = shutdown::channel();

    // The worker thread.
    let shared = Arc::new(WorkerShared::default());
    let m = &cfg.mission;
    let setup = WorkerSetup::from_config(cfg, p.frame, p.grid);
    let worker = Worker::new(setup, state.clone(), shared.clone()).map_err(DaemonError::Config)?;
    let (jobs, jobs_rx) = crossbeam_channel::unbounded::<Job>();
    // Everything after the recovery reaches the worker through the intake, in journal order.
    let intake = Intake::new(
        journal.clone(),
        jobs.clone(),
        StreamDecoders::new(
            cfg.ports.sonar_format,
            cfg.ports.dvl_format,
            cfg.link.system_id,
        ),
    );
    {
        // The autopilot's bytes too go to the journal before they are decoded; the GPS fixes
        // the worker needs are decoded from them there.
        let intake = intake.clone();
        io.set_tap(Box::new(move |b: &[u8]| {
            let _ = intake.bytes(JPort::Autopilot, Stamp::now(), b);
        }));
    }
    let (reply_tx, mut replies) = mpsc::unbounded_channel::<Reply>();
    let worker_thread = std::thread::Builder::new()
        .name("bathyplan-worker".into())
        .spawn(move || worker.run(jobs_rx, reply_tx))
        .map_err(|e| DaemonError::Config(format!("cannot start the worker thread: {e}")))?;

    // Recovery: what the journal holds goes through the worker before any new byte.
    notify.extend_timeout(Duration::from_secs(90));
    notify.status("recovering from the journal");
    let t_rec = Instant::now();
    let rec = super::recovery::rebuild(
        &state.path("journal"),
        cfg.ports.sonar_format,
        cfg.ports.dvl_format,
        cfg.link.system_id,
        |job| {
            let _ = jobs.send(job);
        },
    )
    .map_err(|e| {
        DaemonError::Config(format!("journal {}: {e}", state.path("journal").display()))
    })?;
    let resumed = rec.saved.is_some() || rec.records > 0;
    if resumed {
        tracing::info!(
            records = rec.records,
            pings = rec.sonar_pings,
            dvl = rec.dvl_records,
            fixes = rec.gps_fixes,
            dives_flown = rec.dives_flown,
            earlier_recoveries = rec.earlier_recoveries,
            hyper = rec.hyper.is_some(),
            ms = t_rec.elapsed().as_millis() as u64,
            "recovered from the journal"
        );
        journal.append_event_json(super::recovery::RECOVERED_EVENT, Stamp::now(), &rec);
        let _ = intake.control(JobMark::Snapshot {
            done: rec.dives_flown,
        });
    }
    let recoveries = rec.earlier_recoveries + u64::from(resumed);
    // What `bathyplan replay` needs to run this mission again: the config and the frame.
    journal.append_event_json(
        START_EVENT,
        Stamp::now(),
        &serde_json::json!({
            "config": toml::to_string(cfg).ok(),
            "origin": [p.origin.lat, p.origin.lon],
            "initial": p.initial.len(),
        }),
    );

    // Sensor readers.
    let (sonar_st_tx, sonar_st) = watch::channel(PortStats::default());
    let (dvl_st_tx, dvl_st) = watch::channel(PortStats::default());
    let sonar_task = tokio::spawn(read_port(
        Port {
            path: p.sonar.0.clone(),
            baud: p.sonar.1,
            tag: JPort::Sonar,
        },
        sonar_fd,
        intake.clone(),
        sonar_st_tx,
        shutdown.clone(),
    ));
    let dvl_task = tokio::spawn(read_port(
        Port {
            path: p.dvl.0.clone(),
            baud: p.dvl.1,
            tag: JPort::Dvl,
        },
        dvl_fd,
        intake.clone(),
        dvl_st_tx,
        shutdown.clone(),
    ));

    // The link session.
    let (cmd, cmd_rx) = mpsc::channel::<SessionCommand>(64);
    let (ev_tx, mut events) = mpsc::channel::<SessionEvent>(256);
    let (vs_tx, mut vehicle) = watch::channel(VehicleState::default());
    let link_cfg = cfg.link.clone();
    let mut link_shutdown = shutdown.clone();
    let link_task = tokio::spawn(async move {
        run_session(io, &link_cfg, cmd_rx, ev_tx, vs_tx, async move {
            link_shutdown.wait().await
        })
        .await
    });

    let settings = Settings {
        budget: m.budget,
        initial: p.initial.clone(),
        policy: cfg.policy.clone(),
        upload_attempts: m.upload_attempts,
        upload_retry_ms: (m.upload_retry_s * 1000.0) as u64,
        speed_mps: cfg.plan.speed,
        dive_slack_ms: (m.dive_slack_s * 1000.0) as u64,
    };
    let mut machine = match rec.saved.clone() {
        Some(saved) => Machine::restore(settings, saved),
        None => Machine::new(settings),
    };
    let mut saved_json = serde_json::to_string(&machine.saved()).unwrap_or_default();
    let opts = MissionOptions::from_link(
        &cfg.link,
        if cfg.link.altitude_m > 0.0 {
            Vertical::Altitude(cfg.link.altitude_m)
        } else {
            Vertical::Depth(cfg.link.depth_m)
        },
    );
    let (up_tx, mut up_rx) = mpsc::unbounded_channel::<(u32, Result<(), String>)>();
    let (chk_tx, mut chk_rx) = mpsc::unbounded_channel::<(u32, bool)>();
    // Operator approval answers: (the decision waiting for it, approved?).
    let (appr_tx, mut appr_rx) = mpsc::unbounded_channel::<(Event, u32, bool)>();
    let mut awaiting_approval = false;
    let mut decided_at: Option<Instant> = None;
    let mut latencies: Vec<f64> = Vec::new();
    // A rebooted autopilot may come back faster than the link notices it was gone: once the
    // vehicle has reported our mission's item count, a different count means it lost it.
    let mut total_seen = false;
    let mut check_inflight = false;
    // After a restart with a batch in flight: the mission it was uploaded as, to compare
    // with what the autopilot holds.
    let mut mission_upload: Option<(u32, Mission)> =
        machine.resumed_batch().and_then(|(id, dives)| {
            let plan = PlanFile::new(dives.iter().map(MissionDive::dive).collect());
            build(&plan, &p.frame, &opts).ok().map(|m| (id, m))
        });
    let mut wake: Option<tokio::time::Instant> = None;
    let mut last_snapshot: Option<SnapshotReport> = None;
    let mut alive = false;
    let mut finishing: Option<String> = None;
    if machine.phase() == Phase::Done {
        // The mission had ended before the restart: write its report again and stop there.
        finishing = machine.status().map(str::to_string);
        let _ = intake.control(JobMark::Finish);
    }
    let mut report: Option<MissionReport> = None;
    let mut status_tick = tokio::time::interval(Duration::from_secs(1));
    status_tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    tokio::pin!(shutdown_signal);
    let mut signalled = false;
    let policy = cfg.policy.kind.name().to_string();
    notify.ready();
    notify.status("waiting for the autopilot");
    // A worker busy with one job longer than this is stuck: no more watchdog pings.
    let stuck_after =
        Duration::from_secs_f64(m.worker_stuck_s.unwrap_or(30.0 + 4.0 * m.plan_time_limit_s));
    tracing::info!(
        policy = %policy,
        budget = m.budget,
        initial = p.initial.len(),
        state = %state.root().display(),
        "daemon started; waiting for the autopilot"
    );

    loop {
        let mut evs: Vec<Event> = Vec::new();
        tokio::select! {
            _ = &mut shutdown_signal, if !signalled => {
                signalled = true;
                tracing::info!("stop requested");
                if report.is_some() {
                    break;
                }
                evs.push(Event::Stop);
            }
            Some(ev) = events.recv() => match ev {
                SessionEvent::Peer(PeerEvent::Found { system_id, .. }) => {
                    tracing::info!(system_id, "autopilot found");
                    alive = true;
                    evs.push(Event::AutopilotFound);
                }
                SessionEvent::Peer(PeerEvent::Lost { system_id }) => {
                    tracing::warn!(system_id, "autopilot lost");
                    alive = false;
                    evs.push(Event::AutopilotLost);
                }
                SessionEvent::Vehicle(MonitorEvent::Surfaced { dive, .. }) => {
                    if let Some((upload, _)) = &mission_upload {
                        tracing::info!(upload, dive, "surfaced: dive finished");
                        evs.push(Event::Surfaced { upload: *upload, index: dive });
                    }
                }
                // (The worker's GPS fixes come through the intake, from the same bytes.)
                SessionEvent::Vehicle(MonitorEvent::StatusText(sev, text)) => {
                    tracing::info!(?sev, %text, "autopilot says");
                }
                SessionEvent::Vehicle(other) => tracing::debug!(?other, "vehicle"),
            },
            r = replies.recv() => match r {
                None => {
                    tracing::error!("the worker thread ended unexpectedly");
                    break;
                }
                Some(Reply::Snapshot(s)) => {
                    tracing::info!(done = s.done, total_variance = s.total_variance, refresh_ms = s.refresh_ms, points = s.points, "map snapshot written");
                    last_snapshot = Some(s);
                }
                Some(Reply::Decided { gen, choice, plan_id, dives, record }) => {
                    let mut line = super::worker::decision_line(&policy, &record);
                    line["unix_time"] = serde_json::json!(unix_s());
                    journal.append_event_json("decision", Stamp::now(), &line);
                    if let Err(e) = state.append_jsonl("decisions.jsonl", &line) {
                        tracing::error!(error = %e, "decision not recorded");
                    }
                    let word = if choice == Choice::Replan { "replan" } else { "keep" };
                    tracing::info!(dive = record.dive, decision = word, reason = %record.reason, ms = record.timings_ms.total, "decision");
                    let _ = cmd.try_send(SessionCommand::Send(status_text(&format!(
                        "bp: dive {} {word}: {}", record.dive, record.reason
                    ))));
                    let ev = Event::Decided { gen, choice, plan_id, dives: dives.clone() };
                    match plan_id.filter(|_| cfg.link.require_approval && choice == Choice::Replan) {
                        Some(id) => {
                            // The operator approves the new plan before it is flown.
                            let plan = PlanFile::new(dives);
                            let items = build(&plan, &p.frame, &opts).map_or(0, |m| m.items.len());
                            let proposal = crate::link::approval::proposal(id, &plan, items as u16, (0, 0));
                            let (tx, rx) = oneshot::channel();
                            let _ = cmd.send(SessionCommand::Approve { plan_id: id, proposal, reply: tx }).await;
                            tracing::info!(plan_id = id, "plan proposed; waiting for the operator");
                            awaiting_approval = true;
                            let appr_tx = appr_tx.clone();
                            tokio::spawn(async move {
                                let ok = matches!(rx.await, Ok(crate::link::approval::Decision::Approved));
                                let _ = appr_tx.send((ev, id, ok));
                            });
                        }
                        None => evs.push(ev),
                    }
                }
                Some(Reply::PlanFailed { gen, error }) => {
                    tracing::error!(%error, "planning failed");
                    evs.push(Event::PlanFailed { gen, error });
                }
                Some(Reply::Warning(w)) => tracing::warn!(warning = %w, "worker"),
                Some(Reply::Finished(s)) => {
                    last_snapshot = Some(s.clone());
                    let r = MissionReport {
                        status: finishing.clone().unwrap_or_else(|| "completed".into()),
                        policy: policy.clone(),
                        budget: m.budget,
                        dives: machine.flown().to_vec(),
                        final_total_variance: Some(s.total_variance),
                        plans: machine.plans(),
                        uploads: machine.batch().0,
                        wall_s: t_start.elapsed().as_secs_f64(),
                        cpu_s: cpu_s() - cpu0,
                        surfacing_to_accepted_s: latencies.clone(),
                        recoveries,
                        stream: Some(s.stream),
                    };
                    journal.append_event_json("mission", Stamp::now(), &r);
                    if let Err(e) = state.write_json("mission.json", &r) {
                        tracing::error!(error = %e, "mission.json not written");
                    }
                    tracing::info!(status = %r.status, dives = r.dives.len(), total_variance = s.total_variance, "mission over");
                    let _ = cmd.try_send(SessionCommand::Send(status_text(&format!("bp: mission {}", r.status))));
                    report = Some(r);
                    if p.exit_when_done || signalled {
                        break;
                    }
                }
            },
            Some((ev, id, approved)) = appr_rx.recv() => {
                awaiting_approval = false;
                let Event::Decided { gen, .. } = ev else { unreachable!("only decisions wait for approval") };
                if approved {
                    tracing::info!(plan_id = id, "operator approved the plan");
                    evs.push(ev);
                } else {
                    tracing::warn!(plan_id = id, "operator rejected the plan");
                    let _ = cmd.try_send(SessionCommand::Send(status_text(&format!("bp: plan {id} rejected"))));
                    evs.push(Event::PlanFailed { gen, error: format!("the operator rejected plan {id}") });
                }
            }
            Some((upload, result)) = up_rx.recv() => {
                if result.is_ok() {
                    if let Some(t) = decided_at.take() {
                        latencies.push(t.elapsed().as_secs_f64());
                    }
                }
                match &result {
                    Ok(()) => tracing::info!(upload, "mission accepted and started"),
                    Err(e) => tracing::warn!(upload, error = %e, "upload failed"),
                }
                evs.push(Event::Uploaded { upload, result });
            }
            Some((upload, holds_mission)) = chk_rx.recv() => {
                check_inflight = false;
                if !holds_mission {
                    total_seen = false;
                }
                evs.push(Event::MissionCheck { upload, holds_mission });
            }
            _ = async { tokio::time::sleep_until(wake.expect("guarded")).await }, if wake.is_some() => {
                wake = None;
                evs.push(Event::Tick);
            }
            Ok(()) = vehicle.changed() => {
                let v = vehicle.borrow_and_update().clone();
                tracing::trace!(total = ?v.mission_total, phase = ?machine.phase(), seen = total_seen, "vehicle state");
                if machine.phase() == Phase::Diving && !check_inflight {
                    if let Some((upload, mission)) = &mission_upload {
                        let expected = mission.items.len() as u16;
                        if v.mission_total == Some(expected) {
                            total_seen = true;
                        } else if total_seen {
                            tracing::warn!(reported = ?v.mission_total, expected, "the autopilot reports another mission; reading it back");
                            check_inflight = true;
                            check_mission(&cmd, &chk_tx, *upload, Some(mission.clone())).await;
                        }
                    }
                }
            }
            _ = status_tick.tick() => {
                let busy = shared.busy_since_us.load(std::sync::atomic::Ordering::Relaxed);
                if notify.watchdog().is_some() {
                    if super::notify::worker_alive(busy, Stamp::now().wall_us, stuck_after) {
                        notify.watchdog_ping();
                    } else {
                        tracing::error!("the worker thread is stuck; withholding the watchdog ping");
                    }
                }
                if let Some(alert) = journal.take_alert() {
                    tracing::error!(%alert, "journal");
                    let _ = cmd.try_send(SessionCommand::Send(status_text(&format!("bp: journal {alert}"))));
                }
                notify.status(&format!(
                    "{:?}: {} of {} dives flown",
                    machine.phase(),
                    machine.flown().len(),
                    m.budget
                ));
                let v = vehicle.borrow().clone();
                let st = Status {
                    phase: machine.phase(),
                    dives_flown: machine.flown().len(),
                    budget: m.budget,
                    upload: machine.batch().0,
                    plans: machine.plans(),
                    autopilot: if alive { "alive" } else { "lost" },
                    vehicle: VehicleSummary::from(&v),
                    total_variance: last_snapshot.as_ref().map(|s| s.total_variance),
                    last_snapshot: last_snapshot.as_ref(),
                    sonar: sonar_st.borrow().clone(),
                    dvl: dvl_st.borrow().clone(),
                    worker_jobs_waiting: jobs.len(),
                    journal: journal.stats(),
                    uptime_s: t_start.elapsed().as_secs_f64(),
                    unix_time: unix_s(),
                    ended: report.as_ref().map(|r| r.status.as_str()),
                };
                if let Err(e) = state.write_json("status.json", &st) {
                    tracing::warn!(error = %e, "status.json not written");
                }
                let bstate = match machine.phase() {
                    Phase::WaitingAutopilot => BathyplanState::BATHYPLAN_STATE_IDLE,
                    Phase::Uploading | Phase::RetryWait => BathyplanState::BATHYPLAN_STATE_UPLOADING,
                    Phase::Diving => BathyplanState::BATHYPLAN_STATE_DIVING,
                    Phase::Resuming => BathyplanState::BATHYPLAN_STATE_MAPPING,
                    Phase::Deciding if awaiting_approval => BathyplanState::BATHYPLAN_STATE_AWAITING_APPROVAL,
                    Phase::Deciding => BathyplanState::BATHYPLAN_STATE_PLANNING,
                    Phase::Done => BathyplanState::BATHYPLAN_STATE_DONE,
                };
                let _ = cmd.try_send(SessionCommand::Send(crate::link::approval::status(
                    bstate,
                    machine.plans(),
                    machine.flown().len() as u16,
                    m.budget as u16,
                    last_snapshot.as_ref().map(|s| s.total_variance),
                )));
            }
        }
        // Carry out what the machine wants, feeding back what follows at once.
        let handled = !evs.is_empty();
        while let Some(ev) = evs.pop() {
            for a in machine.handle(ev) {
                match a {
                    Action::Upload { upload, dives } => {
                        let plan = PlanFile::new(dives);
                        match build(&plan, &p.frame, &opts) {
                            Ok(mission) => {
                                tracing::info!(
                                    upload,
                                    dives = plan.dives.len(),
                                    items = mission.items.len(),
                                    "uploading"
                                );
                                let _ = cmd.send(SessionCommand::SetMission(mission.clone())).await;
                                let (tx, rx) = oneshot::channel();
                                let _ = cmd
                                    .send(SessionCommand::Upload {
                                        items: mission.items.clone(),
                                        verify: true,
                                        start: true,
                                        reply: tx,
                                    })
                                    .await;
                                mission_upload = Some((upload, mission));
                                total_seen = false;
                                let up_tx = up_tx.clone();
                                tokio::spawn(async move {
                                    let r = match rx.await {
                                        Ok(Outcome::Accepted { .. }) => Ok(()),
                                        Ok(Outcome::Failed(e)) => Err(e.to_string()),
                                        Ok(other) => Err(format!("unexpected outcome {other:?}")),
                                        Err(_) => Err("the link task ended".into()),
                                    };
                                    let _ = up_tx.send((upload, r));
                                });
                            }
                            Err(e) => evs.push(Event::Uploaded {
                                upload,
                                result: Err(format!("mission: {e}")),
                            }),
                        }
                    }
                    Action::Snapshot { done } => {
                        let _ = intake.control(JobMark::Snapshot { done });
                        // The mission state at this surfacing, made durable with all bytes before it.
                        journal.append_event_json(
                            "mission_state",
                            Stamp::now(),
                            &serde_json::json!({
                                "done": done,
                                "flown": machine.flown(),
                                "pending": machine.pending(),
                                "upload": machine.batch().0,
                            }),
                        );
                        let sync = journal.request_sync();
                        tokio::spawn(async move {
                            if let Ok(Err(e)) = sync.await {
                                tracing::error!(error = %e, "journal sync at the surfacing failed");
                            }
                        });
                    }
                    Action::Decide(req) => {
                        decided_at = Some(Instant::now());
                        tracing::info!(
                            done = req.done,
                            to_plan = req.to_plan,
                            first = req.first,
                            "surfaced at a decision point; deciding"
                        );
                        let _ = intake.control(JobMark::Decide(req));
                    }
                    Action::CheckMission { upload } => {
                        check_inflight = true;
                        let expected = mission_upload.as_ref().map(|(_, m)| m.clone());
                        check_mission(&cmd, &chk_tx, upload, expected).await;
                    }
                    Action::Adopt { upload } => {
                        if let Some((_, mission)) =
                            mission_upload.as_ref().filter(|(u, _)| *u == upload)
                        {
                            tracing::info!(
                                upload,
                                items = mission.items.len(),
                                "following the mission the autopilot flies"
                            );
                            let _ = cmd
                                .send(SessionCommand::AdoptMission(mission.clone()))
                                .await;
                            total_seen = false;
                        }
                    }
                    Action::Wake { after_ms } => {
                        wake = Some(tokio::time::Instant::now() + Duration::from_millis(after_ms));
                    }
                    Action::Say(text) => {
                        tracing::info!(%text, "mission");
                        let _ =
                            cmd.try_send(SessionCommand::Send(status_text(&format!("bp: {text}"))));
                    }
                    Action::Finish { status } => {
                        tracing::info!(%status, "mission finishing");
                        finishing = Some(status);
                        if signalled {
                            shared
                                .stop
                                .store(true, std::sync::atomic::Ordering::Relaxed);
                        }
                        let _ = intake.control(JobMark::Finish);
                    }
                }
            }
        }
        if handled {
            // The mission state after every change, for a restart to carry on from.
            let now = serde_json::to_string(&machine.saved()).unwrap_or_default();
            if now != saved_json {
                journal.append_event(super::recovery::MACHINE_EVENT, Stamp::now(), &now);
                saved_json = now;
            }
        }
    }

    notify.stopping();
    trigger.trigger();
    drop(jobs);
    drop(intake);
    let sonar = sonar_task.await.ok();
    let dvl = dvl_task.await.ok();
    let link = link_task.await.ok();
    let _ = worker_thread.join();
    if let Err(e) = journal.close() {
        tracing::error!(error = %e, "journal close");
    }
    if let Some((io, st)) = &link {
        tracing::info!(frames = st.frames_in, telemetry_dropped = st.telemetry_dropped, link_drops = ?io.drops(), "link closed");
    }
    tracing::info!(sonar = ?sonar, dvl = ?dvl, "ports closed");
    report.ok_or_else(|| {
        DaemonError::Link("the daemon stopped before the mission report was written".into())
    })
}

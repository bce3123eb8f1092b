//! The daemon's one event loop: it opens the ports, starts the tasks and the worker, merges
//! their outputs into mission events, feeds the [`Machine`] and carries out its actions
//! (uploads through the link session, jobs to the worker, files in the state directory).

use std::future::Future;
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde::Serialize;
use tokio::sync::{mpsc, watch};

use crate::link::mission::{build, Mission, MissionOptions, Vertical};
use crate::link::monitor::VehicleState;
use crate::link::session::{run_session, SessionCommand, SessionEvent};
use crate::link::transport::{LinkIo, LinkOptions};
use crate::mission::machine::{Event, Machine, MissionDive, MissionSettings, Phase};
use crate::plan::PlanFile;

use super::intake::{Intake, JobMark};
use super::mission_loop::{Answers, Daemon, Flow, Gauges};
use super::recovery::StreamDecoders;
use super::sensors::{read_port, PortStats, SensorPort};
use super::setup::{DaemonError, Prepared};
use super::shutdown;
use super::state_dir::StateDir;
use super::worker::{Job, Reply, Worker, WorkerSetup, WorkerShared};
use crate::config::Config;
use crate::journal::{Journal, JournalHandle, Port as JPort, Stamp};

/// The journal event kind written at every start: `config` (TOML), `origin`, `initial`.
pub const START_EVENT: &str = "start";

/// `mission.json`: how the mission ended.
#[derive(Debug, Clone, Serialize)]
pub struct MissionReport {
    /// `completed`, or why the mission ended early.
    pub status: String,
    /// The adaptivity policy's name.
    pub policy: String,
    /// Dives in all, initial survey included.
    pub budget: usize,
    /// The dives flown, in order.
    pub dives: Vec<MissionDive>,
    /// ∑ variance × cell area of the final map, m⁴.
    pub final_total_variance: Option<f64>,
    /// Plans made.
    pub plans: u32,
    /// Batches uploaded.
    pub uploads: u32,
    /// Wall seconds of this run.
    pub wall_s: f64,
    /// CPU seconds of this run (the whole process).
    pub cpu_s: f64,
    /// Per decision point: from the surfacing to the next mission accepted (and started) by
    /// the autopilot — refresh, re-learn, plan, approval and upload — in seconds.
    pub surfacing_to_accepted_s: Vec<f64>,
    /// Restarts that carried on from the journal.
    pub recoveries: u64,
    /// What the reconstruction took in over the whole mission (all runs).
    pub stream: Option<super::worker::StreamCounts>,
}

pub(super) fn unix_s() -> f64 {
    Stamp::now().wall_us as f64 * 1e-6
}

pub(super) fn cpu_s() -> f64 {
    // SAFETY: getrusage fills the struct we pass.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut ru) } != 0 {
        return 0.0;
    }
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(ru.ru_utime) + t(ru.ru_stime)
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
    let journal = open_journal(&state, cfg)?;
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
        StreamDecoders::for_config(cfg),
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
    let (rec, recoveries) = recover(&state, cfg, &jobs, &journal, &intake)?;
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
        SensorPort {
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
        SensorPort {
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

    let settings = mission_settings(&p);
    let machine = match rec.saved.clone() {
        Some(saved) => Machine::restore(settings, saved),
        None => Machine::new(settings),
    };
    let saved_json = serde_json::to_string(&machine.saved()).unwrap_or_default();
    let opts = mission_options(cfg);
    let (up_tx, mut up_rx) = mpsc::unbounded_channel::<(u32, Result<(), String>)>();
    let (chk_tx, mut chk_rx) = mpsc::unbounded_channel::<(u32, bool)>();
    // Operator approval answers: (the decision waiting for it, approved?).
    let (appr_tx, mut appr_rx) = mpsc::unbounded_channel::<(Event, u32, bool)>();
    // After a restart with a batch in flight: the mission it was uploaded as, to compare
    // with what the autopilot holds.
    let mission_upload: Option<(u32, Mission)> = machine.resumed_batch().and_then(|(id, dives)| {
        let plan = PlanFile::new(dives.iter().map(MissionDive::dive).collect());
        build(&plan, &p.frame, &opts).ok().map(|m| (id, m))
    });
    let done_before = machine.phase() == Phase::Done;
    let finishing = done_before
        .then(|| machine.status().map(str::to_string))
        .flatten();
    let policy = cfg.policy.kind.name().to_string();
    let stuck_after =
        Duration::from_secs_f64(m.worker_stuck_s.unwrap_or(30.0 + 4.0 * m.plan_time_limit_s));
    let mut d = Daemon {
        p: &p,
        opts,
        state: state.clone(),
        journal: journal.clone(),
        intake: intake.clone(),
        cmd,
        answers: Answers {
            uploaded: up_tx,
            checked: chk_tx,
            approved: appr_tx,
        },
        gauges: Gauges {
            notify: &notify,
            sonar: sonar_st,
            dvl: dvl_st,
            jobs: jobs.clone(),
            shared: shared.clone(),
            stuck_after,
        },
        machine,
        saved_json,
        policy: policy.clone(),
        t_start,
        cpu0,
        recoveries,
        awaiting_approval: false,
        decided_at: None,
        latencies: Vec::new(),
        total_seen: false,
        check_inflight: false,
        mission_upload,
        wake: None,
        last_snapshot: None,
        alive: false,
        finishing,
        report: None,
        signalled: false,
    };
    if done_before {
        // The mission had ended before the restart: write its report again and stop there.
        let _ = intake.control(JobMark::Finish);
    }
    let mut status_tick = tokio::time::interval(Duration::from_secs(1));
    status_tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
    tokio::pin!(shutdown_signal);
    notify.ready();
    notify.status("waiting for the autopilot");
    tracing::info!(
        policy = %policy,
        budget = m.budget,
        initial = p.initial.len(),
        state = %state.root().display(),
        "daemon started; waiting for the autopilot"
    );

    loop {
        let evs = tokio::select! {
            _ = &mut shutdown_signal, if !d.signalled => {
                d.signalled = true;
                tracing::info!("stop requested");
                if d.report.is_some() {
                    break;
                }
                vec![Event::Stop]
            }
            Some(ev) = events.recv() => d.session_event(ev),
            r = replies.recv() => match r {
                None => {
                    tracing::error!("the worker thread ended unexpectedly");
                    break;
                }
                Some(r) => match d.worker_reply(r).await {
                    Flow::Go(evs) => evs,
                    Flow::End => break,
                },
            },
            Some((ev, id, approved)) = appr_rx.recv() => d.approval(ev, id, approved),
            Some((upload, result)) = up_rx.recv() => d.uploaded(upload, result),
            Some((upload, holds)) = chk_rx.recv() => d.checked(upload, holds),
            _ = async { tokio::time::sleep_until(d.wake.expect("guarded")).await }, if d.wake.is_some() => {
                d.wake = None;
                vec![Event::Tick]
            }
            Ok(()) = vehicle.changed() => {
                let v = vehicle.borrow_and_update().clone();
                d.vehicle_changed(&v).await;
                vec![]
            }
            _ = status_tick.tick() => {
                let v = vehicle.borrow().clone();
                d.status_tick(&v);
                vec![]
            }
        };
        d.carry_out(evs).await;
    }
    let report = d.report.take();
    // Its senders (jobs, intake, commands) go now: the worker ends once the channel closes.
    drop(d);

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

/// Open (or create) the journal, cutting a torn tail; says what it found.
fn open_journal(state: &StateDir, cfg: &Config) -> Result<JournalHandle, DaemonError> {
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
    Ok(journal)
}

/// Run what the journal holds through the worker (before any new byte); returns what was
/// rebuilt and how many recoveries this mission has had, this one included.
fn recover(
    state: &StateDir,
    cfg: &Config,
    jobs: &crossbeam_channel::Sender<Job>,
    journal: &JournalHandle,
    intake: &Intake,
) -> Result<(super::recovery::Recovered, u64), DaemonError> {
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
    Ok((rec, recoveries))
}

/// The mission machine's fixed settings, from the config and the initial survey.
fn mission_settings(p: &Prepared) -> MissionSettings {
    let (cfg, m) = (&p.cfg, &p.cfg.mission);
    MissionSettings {
        budget: m.budget,
        initial: p.initial.clone(),
        policy: cfg.policy.clone(),
        upload_attempts: m.upload_attempts,
        upload_retry_ms: (m.upload_retry_s * 1000.0) as u64,
        speed_mps: cfg.plan.speed,
        dive_slack_ms: (m.dive_slack_s * 1000.0) as u64,
    }
}

/// How plans become autopilot missions: the link's options, at the configured altitude
/// (when set) or depth.
fn mission_options(cfg: &Config) -> MissionOptions {
    let z = if cfg.link.altitude_m > 0.0 {
        Vertical::Altitude(cfg.link.altitude_m)
    } else {
        Vertical::Depth(cfg.link.depth_m)
    };
    MissionOptions::from_link(&cfg.link, z)
}

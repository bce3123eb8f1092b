//! `bathyplan replay`: a journaled mission through the same pipeline again — the journal's
//! sonar, DVL and autopilot bytes through the same decoders ([`StreamDecoders`]) and the same
//! [`Worker`] as `bathyplan run`, the clock taken from the journal's receive stamps, and the
//! link replaced by what the journal says happened: the GPS fixes from the autopilot's
//! messages, the surfacings and decision points from the mission states the live daemon
//! journaled. With the journaled config it shows what the daemon decided (and the maps it
//! had); with another config (`--config`: other policy, other map or planner settings) what
//! that config would have decided at the same surfacings, from the same data. The vehicle's
//! track stays the one flown: replay does not fly the other config's plans.
//!
//! One thread, no port, no timer: replaying the same journal twice gives the same files.

use std::path::Path;
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::config::Config;
use crate::geo::{LatLon, LocalFrame};
use crate::grid::Grid;
use crate::journal::{self, Record};
use crate::mission::machine::{DecideRequest, MissionDive};
use crate::mission::{Phase, Saved};
use crate::policy::Choice;

use super::event_loop::START_EVENT;
use super::recovery::{StreamDecoders, MACHINE_EVENT, RECOVERED_EVENT};
use super::setup::DaemonError;
use super::state_dir::StateDir;
use super::worker::{decision_line, Job, Reply, Worker, WorkerSetup, WorkerShared};

/// What a replay did (`replay.json` in the output directory).
#[derive(Debug, Clone, Default, Serialize)]
pub struct ReplayReport {
    pub policy: String,
    pub config_from: String,
    pub records: u64,
    pub pings: u64,
    pub dvl_records: u64,
    pub gps_fixes: u64,
    pub dropped_bytes: u64,
    /// Live decision points replayed, and how many the replayed config decided the same way.
    pub decisions: usize,
    pub same_decision: usize,
    pub dives_flown: usize,
    pub final_total_variance: Option<f64>,
    /// Span of the journal's receive stamps, and the replay's wall time.
    pub mission_s: f64,
    pub wall_s: f64,
    /// The pace asked for, × real time (0: as fast as it goes).
    pub speed_x: f64,
}

fn fail(what: impl std::fmt::Display) -> DaemonError {
    DaemonError::Config(what.to_string())
}

/// Replay the journal in `state` (a `bathyplan run` state directory) into `out`. `cfg`:
/// another config than the journaled one; `speed`: `None` as fast as it goes, else this many
/// times real time (paced by the receive stamps).
pub fn replay(
    state: &Path,
    cfg: Option<Config>,
    out: &Path,
    speed: Option<f64>,
) -> Result<ReplayReport, DaemonError> {
    let t0 = Instant::now();
    let jdir = state.join("journal");
    let reader = journal::read(&jdir).map_err(|e| fail(format!("{}: {e}", jdir.display())))?;
    let start = reader
        .events_of(START_EVENT)
        .next()
        .transpose()
        .map_err(|e| fail(format!("{}: {e}", jdir.display())))?
        .ok_or_else(|| {
            fail(format!(
                "{}: no start record (not a bathyplan run journal, or from before replay existed)",
                jdir.display()
            ))
        })?;
    let start: serde_json::Value = serde_json::from_str(&start.json)
        .map_err(|e| fail(format!("{}: start record: {e}", jdir.display())))?;
    let origin = LatLon::new(
        start["origin"][0].as_f64().unwrap_or(f64::NAN),
        start["origin"][1].as_f64().unwrap_or(f64::NAN),
    );
    let initial = start["initial"].as_u64().unwrap_or(0) as usize;
    let (cfg, config_from) = match cfg {
        Some(c) => (c, "--config".to_string()),
        None => {
            let text = start["config"].as_str().unwrap_or_default();
            let c = Config::parse(text, &jdir.join("start record"))?;
            (c, "journal".to_string())
        }
    };
    // Live decisions by dive, to compare with.
    let mut live = std::collections::BTreeMap::new();
    for e in reader.events_of("decision") {
        let e = e.map_err(|e| fail(format!("{}: {e}", jdir.display())))?;
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(&e.json) {
            if let (Some(d), Some(w)) = (v["dive"].as_u64(), v["decision"].as_str()) {
                live.insert(d as usize, w.to_string());
            }
        }
    }
    let [x0, y0, x1, y1] = cfg.mission.bounds;
    let grid = Grid::new(x0, y0, x1, y1, cfg.map.resolution)
        .map_err(|e| fail(format!("mission.bounds with map.resolution: {e}")))?;
    let frame = LocalFrame::new(origin);
    let out_dir = StateDir::create(out)?;
    let shared = std::sync::Arc::new(WorkerShared::default());
    let mut worker = Worker::new(
        WorkerSetup::from_config(&cfg, frame, grid),
        out_dir.clone(),
        shared,
    )
    .map_err(fail)?;
    let policy = cfg.policy.kind.name().to_string();
    let mut report = ReplayReport {
        policy: policy.clone(),
        config_from,
        speed_x: speed.unwrap_or(0.0),
        ..Default::default()
    };
    let mut dec = StreamDecoders::new(
        cfg.ports.sonar_format,
        cfg.ports.dvl_format,
        cfg.link.system_id,
    );
    let warn = |replies: Vec<Reply>| {
        for r in replies {
            if let Reply::Warning(w) = r {
                tracing::warn!(warning = %w, "replay worker");
            }
        }
    };
    let (mut first_us, mut last_us) = (None::<u64>, 0u64);
    let (mut done, mut phase, mut gen, mut plans) = (0usize, Phase::WaitingAutopilot, 0u64, 0u32);
    for rec in reader.records() {
        let rec = rec.map_err(|e| fail(format!("{}: {e}", jdir.display())))?;
        report.records += 1;
        let at = match &rec {
            Record::Bytes(b) => b.wall_us,
            Record::Event(e) => e.wall_us,
        };
        let t_first = *first_us.get_or_insert(at);
        last_us = last_us.max(at);
        if let Some(x) = speed.filter(|x| *x > 0.0) {
            // Paced replay: the record is due when its receive time, scaled, has passed.
            let due = Duration::from_secs_f64(at.saturating_sub(t_first) as f64 * 1e-6 / x);
            if let Some(wait) = due.checked_sub(t0.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        match rec {
            Record::Bytes(b) => dec.bytes(&b, &mut |job| warn(worker.handle(job))),
            Record::Event(e) if e.kind == RECOVERED_EVENT => {
                dec.restart(e.wall_us, &mut |job| warn(worker.handle(job)))
            }
            Record::Event(e) if e.kind == MACHINE_EVENT => {
                let Ok(s) = serde_json::from_str::<Saved>(&e.json) else {
                    continue;
                };
                let now = s.flown.len();
                for k in done + 1..=now {
                    warn(worker.handle(Job::Snapshot { done: k }));
                }
                done = done.max(now);
                let entered = s.phase == Phase::Deciding && phase != Phase::Deciding;
                phase = s.phase;
                if !entered
                    || !cfg
                        .policy
                        .is_decision_point(done, initial, cfg.mission.budget)
                {
                    continue;
                }
                gen += 1;
                let req = DecideRequest {
                    gen,
                    done,
                    first: plans == 0,
                    kept: s.pending.iter().map(MissionDive::dive).collect(),
                    to_plan: cfg.mission.budget.saturating_sub(done),
                    flown: s.flown.iter().map(MissionDive::dive).collect(),
                };
                for r in worker.handle(Job::Decide(req)) {
                    match r {
                        Reply::Decided { choice, record, .. } => {
                            if choice == Choice::Replan {
                                plans += 1;
                            }
                            let mut line = decision_line(&policy, &record);
                            let word = line["decision"].as_str().unwrap_or("").to_string();
                            let was = live.get(&record.dive).cloned();
                            report.decisions += 1;
                            report.same_decision += usize::from(was.as_deref() == Some(&word));
                            line["live_decision"] = serde_json::json!(was);
                            if let Err(e) = out_dir.append_jsonl("decisions.jsonl", &line) {
                                tracing::error!(error = %e, "decision not recorded");
                            }
                        }
                        Reply::PlanFailed { error, .. } => {
                            tracing::warn!(%error, dive = done, "replayed planning failed")
                        }
                        other => warn(vec![other]),
                    }
                }
            }
            Record::Event(_) => {}
        }
    }
    for r in worker.handle(Job::Finish) {
        match r {
            Reply::Finished(s) => report.final_total_variance = Some(s.total_variance),
            other => warn(vec![other]),
        }
    }
    report.pings = dec.pings;
    report.dvl_records = dec.dvl_records;
    report.gps_fixes = dec.fixes;
    report.dropped_bytes = dec.dropped_bytes();
    report.dives_flown = done;
    report.mission_s = first_us.map_or(0.0, |f| (last_us - f) as f64 * 1e-6);
    report.wall_s = t0.elapsed().as_secs_f64();
    out_dir.write_json("replay.json", &report)?;
    Ok(report)
}

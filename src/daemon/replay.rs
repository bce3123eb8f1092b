//! `bathyplan replay`: a journaled mission through the same pipeline again — the journal's
//! sonar, DVL and autopilot bytes through the same decoders ([`StreamDecoders`]) and the same
//! [`Worker`] as `bathyplan run`, the clock taken from the journal's receive stamps, and the
//! link replaced by what the journal says happened.
//!
//! - **Exact** (the journaled config, a journal with `job` events): the live daemon's
//!   [`super::intake`] journaled every control job at the position the worker took it, so the
//!   replay hands the worker the same jobs in the same order; the planning of each decision
//!   stops at the step the live one did (recorded as `plan_stopped_at`) instead of at the
//!   clock; at a journaled restart the worker is rebuilt from the journal as it was, as the
//!   live recovery did. The maps, plans and decisions come out bit for bit as live.
//! - **What-if** (`--config`: other policy, other map or planner settings): a snapshot at each
//!   journaled surfacing and a decision wherever that config's policy has one, from the same
//!   data. The vehicle's track stays the one flown: replay does not fly the other config's
//!   plans.
//!
//! One thread, no port, no timer: replaying the same journal twice gives the same files.

use std::path::Path;
use std::time::{Duration, Instant};

use serde::Serialize;

use crate::config::Config;
use crate::geo::{LatLon, LocalFrame};
use crate::grid::Grid;
use std::collections::BTreeMap;

use crate::journal::{self, EventRecord, Record};
use crate::mission::machine::{DecideRequest, MissionDive};
use crate::mission::{Phase, Saved};
use crate::policy::Choice;

use super::event_loop::START_EVENT;
use super::intake::{JobMark, JOB_EVENT};
use super::recovery::{feed_records, EventScan, StreamDecoders, MACHINE_EVENT, RECOVERED_EVENT};
use super::setup::DaemonError;
use super::state_dir::StateDir;
use super::worker::{decision_line, Job, Reply, Worker, WorkerSetup, WorkerShared};

/// Resident memory over a replay, MB.
#[derive(Debug, Clone, Default, Serialize)]
pub struct MemoryFigures {
    /// Samples taken.
    pub samples: usize,
    /// Largest sample, MB.
    pub peak_mb: Option<f64>,
    /// Largest sample of the first half, MB.
    pub first_half_max_mb: Option<f64>,
    /// Smallest sample of the second half, MB.
    pub second_half_min_mb: Option<f64>,
    /// Largest sample of the second half, MB.
    pub second_half_max_mb: Option<f64>,
    /// Every sample, in order.
    pub trace_mb: Vec<f64>,
}

/// What a replay did (`replay.json` in the output directory).
#[derive(Debug, Clone, Default, Serialize)]
pub struct ReplayReport {
    /// The policy replayed with.
    pub policy: String,
    /// Which config the replay ran with: `journal` (the one journaled at the start), `--config`,
    /// or `default` (a recording replayed without `--config`: the built-in defaults).
    pub config_from: String,
    /// `exact`: the live worker's jobs in the live order, with the journaled config — the
    /// same maps, plans and decisions bit for bit; `what-if`: another config (or a journal
    /// from before jobs were journaled), deciding where its own policy does at the journaled
    /// surfacings.
    pub mode: String,
    /// Journal records read.
    pub records: u64,
    /// Sonar pings decoded.
    pub pings: u64,
    /// DVL records decoded.
    pub dvl_records: u64,
    /// GPS fixes decoded from the autopilot's messages.
    pub gps_fixes: u64,
    /// Bytes the decoders dropped.
    pub dropped_bytes: u64,
    /// Depth points the reconstruction gave the map.
    pub points: u64,
    /// Live decision points replayed, and how many the replayed config decided the same way.
    pub decisions: usize,
    /// Decisions replayed the same way as live.
    pub same_decision: usize,
    /// Decisions replayed that the live daemon was killed in (and took again after its
    /// restart): in `decisions.jsonl` with `"interrupted": true`, not counted above.
    pub interrupted_decisions: usize,
    /// Dives flown.
    pub dives_flown: usize,
    /// ∑ variance × cell area of the final map, m⁴.
    pub final_total_variance: Option<f64>,
    /// The live run's own finish was replayed (exact mode).
    pub finished: bool,
    /// Resident memory of the replaying process.
    pub memory: MemoryFigures,
    /// Span of the journal's receive stamps, and the replay's wall time.
    pub mission_s: f64,
    /// Wall seconds of the replay.
    pub wall_s: f64,
    /// The pace asked for, × real time (0: as fast as it goes).
    pub speed_x: f64,
}

pub(super) fn fail(what: impl std::fmt::Display) -> DaemonError {
    DaemonError::Config(what.to_string())
}

/// A run's start record: its config and frame.
struct Start {
    cfg: Config,
    origin: LatLon,
    initial: usize,
}

fn parse_start(e: &EventRecord, jdir: &Path) -> Result<Start, DaemonError> {
    let v: serde_json::Value = serde_json::from_str(&e.json)
        .map_err(|err| fail(format!("{}: start record: {err}", jdir.display())))?;
    let origin = LatLon::new(
        v["origin"][0].as_f64().unwrap_or(f64::NAN),
        v["origin"][1].as_f64().unwrap_or(f64::NAN),
    );
    let text = v["config"].as_str().unwrap_or_default();
    Ok(Start {
        cfg: Config::parse(text, &jdir.join("start record"))?,
        origin,
        initial: v["initial"].as_u64().unwrap_or(0) as usize,
    })
}

pub(super) fn new_worker(
    cfg: &Config,
    origin: LatLon,
    out: &StateDir,
) -> Result<Worker, DaemonError> {
    let [x0, y0, x1, y1] = cfg.mission.bounds;
    let grid = Grid::new(x0, y0, x1, y1, cfg.map.resolution)
        .map_err(|e| fail(format!("mission.bounds with map.resolution: {e}")))?;
    let shared = std::sync::Arc::new(WorkerShared::default());
    Worker::new(
        WorkerSetup::from_config(cfg, LocalFrame::new(origin), grid),
        out.clone(),
        shared,
    )
    .map_err(fail)
}

/// What the journal's events lane says beforehand: the runs' start records, the live
/// decision word per dive (to compare with), and for every journaled decision job whether
/// its answer was journaled and the stop check at which its planning ended live.
struct Prescan {
    starts: Vec<Start>,
    live: BTreeMap<usize, String>,
    decide_jobs: Vec<Answer>,
}

/// The live answer to a journaled decision job.
#[derive(Debug, Clone, Copy, Default)]
struct Answer {
    /// No decision followed before a restart: the daemon was killed while deciding (or
    /// within the journal's last group commit after it) and decided again after the restart.
    interrupted: bool,
    plan_stopped_at: Option<u64>,
}

fn prescan(reader: &journal::JournalReader, jdir: &Path) -> Result<Prescan, DaemonError> {
    let mut p = Prescan {
        starts: Vec::new(),
        live: BTreeMap::new(),
        decide_jobs: Vec::new(),
    };
    // The decision job waiting for its answer: (index in decide_jobs, dive).
    let mut open: Option<(usize, usize)> = None;
    for e in reader.events() {
        let e = e.map_err(|e| fail(format!("{}: {e}", jdir.display())))?;
        match e.kind.as_str() {
            START_EVENT => p.starts.push(parse_start(&e, jdir)?),
            "decision" => {
                let Ok(v) = serde_json::from_str::<serde_json::Value>(&e.json) else {
                    continue;
                };
                let Some(d) = v["dive"].as_u64().map(|d| d as usize) else {
                    continue;
                };
                if let Some(w) = v["decision"].as_str() {
                    p.live.insert(d, w.to_string());
                }
                if let Some((k, _)) = open.filter(|&(_, dive)| dive == d) {
                    p.decide_jobs[k] = Answer {
                        interrupted: false,
                        plan_stopped_at: v["plan_stopped_at"].as_u64(),
                    };
                    open = None;
                }
            }
            JOB_EVENT => {
                if let Ok(JobMark::Decide(req)) = serde_json::from_str(&e.json) {
                    open = Some((p.decide_jobs.len(), req.done));
                    p.decide_jobs.push(Answer {
                        interrupted: true,
                        plan_stopped_at: None,
                    });
                }
            }
            RECOVERED_EVENT => open = None,
            _ => {}
        }
    }
    Ok(p)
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
    let jerr = |e: journal::JournalError| fail(format!("{}: {e}", jdir.display()));
    let reader = journal::read(&jdir).map_err(jerr)?;
    let pre = prescan(&reader, &jdir)?;
    let Some(first) = pre.starts.first() else {
        return Err(fail(format!(
            "{}: no start record (not a bathyplan run journal, or from before replay existed)",
            jdir.display()
        )));
    };
    // Exact when the live worker's own jobs are journaled and its config is kept.
    let exact = cfg.is_none() && reader.events_of(JOB_EVENT).next().is_some();
    let (cfg, config_from) = match cfg {
        Some(c) => (c, "--config".to_string()),
        None => (first.cfg.clone(), "journal".to_string()),
    };
    let (origin, initial) = (first.origin, first.initial);
    let out_dir = StateDir::create(out)?;
    let mut worker = new_worker(&cfg, origin, &out_dir)?;
    let policy = cfg.policy.kind.name().to_string();
    let mut report = ReplayReport {
        policy: policy.clone(),
        config_from,
        mode: if exact { "exact" } else { "what-if" }.to_string(),
        speed_x: speed.unwrap_or(0.0),
        ..Default::default()
    };
    let mut dec = StreamDecoders::for_config(&cfg);
    let mut tally = Tally::default();
    let mut memory = MemorySampler::default();
    let mut clock = ReplayClock::new(t0, speed);
    let (mut done, mut phase, mut gen, mut plans) = (0usize, Phase::WaitingAutopilot, 0u64, 0u32);
    let (mut run, mut decide_jobs) = (0usize, 0usize);
    let mut scan = EventScan::default();
    for rec in reader.records() {
        let rec = rec.map_err(jerr)?;
        report.records += 1;
        memory.sample(report.records);
        clock.reach(match &rec {
            Record::Bytes(b) => b.wall_us,
            Record::Event(e) => e.wall_us,
        });
        let e = match rec {
            Record::Bytes(b) => {
                dec.bytes(&b, &mut |job| warn(worker.handle(job)));
                continue;
            }
            Record::Event(e) => e,
        };
        scan.event(&e);
        match e.kind.as_str() {
            RECOVERED_EVENT if exact => {
                // The live daemon restarted here with a fresh worker rebuilt from the journal
                // as it was: do the same, with the config that run was started with.
                run += 1;
                let (run_cfg, run_origin) = pre
                    .starts
                    .get(run)
                    .map_or((&cfg, origin), |s| (&s.cfg, s.origin));
                worker = new_worker(run_cfg, run_origin, &out_dir)?;
                if let Some(job) = scan.restore_job() {
                    warn(worker.handle(job));
                }
                tally.add(&dec);
                let mut again = StreamDecoders::for_config(run_cfg);
                let before = reader.records().take(report.records as usize - 1);
                feed_records(before, &mut again, &mut |job| warn(worker.handle(job)))
                    .map_err(jerr)?;
                dec = StreamDecoders::for_config(run_cfg);
            }
            RECOVERED_EVENT => dec.restart(e.wall_us, &mut |job| warn(worker.handle(job))),
            JOB_EVENT if exact => {
                let Ok(mark) = serde_json::from_str::<JobMark>(&e.json) else {
                    tracing::warn!(json = %e.json, "journal: unreadable job skipped");
                    continue;
                };
                let mut answer = Answer::default();
                if let JobMark::Decide(_) = mark {
                    answer = pre
                        .decide_jobs
                        .get(decide_jobs)
                        .copied()
                        .unwrap_or_default();
                    worker.stop_planning_at(answer.plan_stopped_at);
                    decide_jobs += 1;
                }
                let replies = worker.handle(mark.into_job());
                let live = (!answer.interrupted).then_some(&pre.live);
                take_replies(replies, &policy, live, &out_dir, &mut report);
            }
            MACHINE_EVENT => {
                let Ok(s) = serde_json::from_str::<Saved>(&e.json) else {
                    continue;
                };
                let now = s.flown.len();
                let was_done = done;
                done = done.max(now);
                let entered = s.phase == Phase::Deciding && phase != Phase::Deciding;
                phase = s.phase;
                if exact {
                    continue;
                }
                // What-if: a surfacing snapshot per dive flown, and a decision wherever this
                // config's policy has one.
                for k in was_done + 1..=now {
                    warn(worker.handle(Job::Snapshot { done: k }));
                }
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
                let replies = worker.handle(Job::Decide(req));
                plans += take_replies(replies, &policy, Some(&pre.live), &out_dir, &mut report);
            }
            _ => {}
        }
    }
    if !(exact && report.finished) {
        // A what-if replay (or a journal that ends before the live finish) ends here.
        let replies = worker.handle(Job::Finish);
        take_replies(replies, &policy, Some(&pre.live), &out_dir, &mut report);
    }
    tally.add(&dec);
    report.pings = tally.pings;
    report.dvl_records = tally.dvl_records;
    report.gps_fixes = tally.fixes;
    report.dropped_bytes = tally.dropped_bytes;
    report.dives_flown = done;
    report.mission_s = clock.mission_s();
    report.wall_s = t0.elapsed().as_secs_f64();
    memory.finish(&mut report);
    out_dir.write_json("replay.json", &report)?;
    Ok(report)
}

/// The recording's clock: the span of its stamps, and (paced) the wait until each is due.
pub(super) struct ReplayClock {
    t0: Instant,
    speed: Option<f64>,
    first_us: Option<u64>,
    last_us: u64,
}

impl ReplayClock {
    /// `speed`: `None` as fast as it goes, else this many times real time.
    pub fn new(t0: Instant, speed: Option<f64>) -> Self {
        ReplayClock {
            t0,
            speed: speed.filter(|x| *x > 0.0),
            first_us: None,
            last_us: 0,
        }
    }

    /// A record stamped `at_us` is next: paced, wait until its time, scaled, has passed.
    pub fn reach(&mut self, at_us: u64) {
        let first = *self.first_us.get_or_insert(at_us);
        self.last_us = self.last_us.max(at_us);
        if let Some(x) = self.speed {
            let due = Duration::from_secs_f64(at_us.saturating_sub(first) as f64 * 1e-6 / x);
            if let Some(wait) = due.checked_sub(self.t0.elapsed()) {
                std::thread::sleep(wait);
            }
        }
    }

    /// Seconds from the first stamp to the last.
    pub fn mission_s(&self) -> f64 {
        self.first_us
            .map_or(0.0, |f| (self.last_us - f) as f64 * 1e-6)
    }
}

pub(super) fn warn(replies: Vec<Reply>) {
    for r in replies {
        if let Reply::Warning(w) = r {
            tracing::warn!(warning = %w, "replay worker");
        }
    }
}

/// Record the worker's replies: decisions to `decisions.jsonl` beside the live one (`None`:
/// a decision the live daemon was interrupted in), the final figures in the report. The
/// count of fresh plans chosen.
pub(super) fn take_replies(
    replies: Vec<Reply>,
    policy: &str,
    live: Option<&BTreeMap<usize, String>>,
    out_dir: &StateDir,
    report: &mut ReplayReport,
) -> u32 {
    let mut plans = 0;
    for r in replies {
        match r {
            Reply::Decided { choice, record, .. } => {
                plans += u32::from(choice == Choice::Replan);
                let mut line = decision_line(policy, &record);
                let word = line["decision"].as_str().unwrap_or("").to_string();
                let Some(live) = live else {
                    report.interrupted_decisions += 1;
                    line["interrupted"] = serde_json::json!(true);
                    if let Err(e) = out_dir.append_jsonl("decisions.jsonl", &line) {
                        tracing::error!(error = %e, "decision not recorded");
                    }
                    continue;
                };
                let was = live.get(&record.dive).cloned();
                report.decisions += 1;
                report.same_decision += usize::from(was.as_deref() == Some(&word));
                line["live_decision"] = serde_json::json!(was);
                if let Err(e) = out_dir.append_jsonl("decisions.jsonl", &line) {
                    tracing::error!(error = %e, "decision not recorded");
                }
            }
            Reply::PlanFailed { error, .. } => {
                tracing::warn!(%error, "replayed planning failed")
            }
            Reply::Finished(s) => {
                report.final_total_variance = Some(s.total_variance);
                report.points = s.points;
                report.finished = true;
            }
            other => warn(vec![other]),
        }
    }
    plans
}

/// Stream counts over the decoders of every run.
#[derive(Default)]
pub(super) struct Tally {
    pub pings: u64,
    pub dvl_records: u64,
    pub fixes: u64,
    pub dropped_bytes: u64,
}

impl Tally {
    pub(super) fn add(&mut self, d: &StreamDecoders) {
        self.pings += d.pings;
        self.dvl_records += d.dvl_records;
        self.fixes += d.fixes;
        self.dropped_bytes += d.dropped_bytes();
    }
}

/// Resident memory through the replay (Linux `/proc/self/statm`), sampled every 250
/// records: a soak shows whether it stays flat.
#[derive(Default)]
pub(super) struct MemorySampler {
    samples: Vec<f64>,
}

impl MemorySampler {
    pub(super) fn sample(&mut self, records: u64) {
        if records % 250 == 1 {
            if let Some(mb) = resident_mb() {
                self.samples.push(mb);
            }
        }
    }

    pub(super) fn finish(mut self, report: &mut ReplayReport) {
        if let Some(mb) = resident_mb() {
            self.samples.push(mb);
        }
        let max = |v: &[f64]| {
            v.iter()
                .copied()
                .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
        };
        let min = |v: &[f64]| {
            v.iter()
                .copied()
                .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.min(x))))
        };
        let (early, half) = self.samples.split_at(self.samples.len() / 2);
        report.memory = MemoryFigures {
            samples: self.samples.len(),
            peak_mb: max(&self.samples),
            first_half_max_mb: max(early),
            second_half_min_mb: min(half),
            second_half_max_mb: max(half),
            trace_mb: self
                .samples
                .iter()
                .map(|v| (v * 10.0).round() / 10.0)
                .collect(),
        };
    }
}

fn resident_mb() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: f64 = text.split_whitespace().nth(1)?.parse().ok()?;
    // SAFETY: sysconf has no preconditions.
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    Some(pages * page.max(1) as f64 / 1e6)
}

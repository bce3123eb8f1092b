//! `bathyplan replay --record DIR`: a `bathyplan sim --record` directory through the daemon's
//! pipeline — the recorded sonar and DVL bytes through the same [`StreamDecoders`] and
//! [`Worker`] as `bathyplan run`, merged by their own timestamps (a recording has no receive
//! times), with the link's part taken by the recorded plan: a surfacing where each dive's
//! surface waypoint was reached, a snapshot there, and a decision wherever the config's
//! policy has one (keep the rest of the recorded plan, or plan afresh). The track stays the
//! one recorded. Streams both files in chunks: memory does not grow with the recording.

use std::collections::{BTreeMap, VecDeque};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::formats::{DvlFormat, SonarFormat};
use crate::geo::LatLon;
use crate::journal::Port;
use crate::mission::machine::DecideRequest;
use crate::plan::PlanFile;

use super::recovery::StreamDecoders;
use super::replay::{
    fail, new_worker, take_replies, warn, MemorySampler, ReplayClock, ReplayReport, Tally,
};
use super::setup::DaemonError;
use super::state_dir::StateDir;
use super::worker::{Job, Worker};

/// The file `sim --record` writes beside the bytes.
pub const RECORD_META: &str = "record.json";

/// What a recording holds besides the bytes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordMeta {
    /// The plan flown.
    pub plan: PlanFile,
    /// The local frame's origin `[lat, lon]`.
    pub origin: [f64; 2],
    /// Sonar file name (in the directory).
    pub sonar: String,
    /// Wire format of the sonar file.
    pub sonar_format: SonarFormat,
    /// DVL file name.
    pub dvl: String,
    /// Wire format of the DVL file.
    pub dvl_format: DvlFormat,
    /// When each dive surfaced (simulated µs since the Unix epoch), in dive order.
    pub dive_ends_us: Vec<u64>,
    /// Whether the whole plan was flown.
    pub completed: bool,
    /// Simulated seconds flown.
    pub duration_s: f64,
}

/// One recorded file, decoded a chunk at a time into worker jobs.
struct Source {
    port: Port,
    path: PathBuf,
    file: std::fs::File,
    queue: VecDeque<Job>,
    buf: Vec<u8>,
    eof: bool,
}

impl Source {
    fn open(port: Port, path: PathBuf) -> Result<Self, DaemonError> {
        let file =
            std::fs::File::open(&path).map_err(|e| fail(format!("{}: {e}", path.display())))?;
        Ok(Source {
            port,
            path,
            file,
            queue: VecDeque::new(),
            buf: vec![0u8; 64 * 1024],
            eof: false,
        })
    }

    /// The time of the next job, reading on as needed; `None` at the end of the file.
    fn head(&mut self, dec: &mut StreamDecoders, last_us: u64) -> Result<Option<u64>, DaemonError> {
        while self.queue.is_empty() && !self.eof {
            let n = self
                .file
                .read(&mut self.buf)
                .map_err(|e| fail(format!("{}: {e}", self.path.display())))?;
            if n == 0 {
                self.eof = true;
                break;
            }
            let q = &mut self.queue;
            dec.read(self.port, last_us, &self.buf[..n], &mut |job| {
                q.push_back(job)
            });
        }
        Ok(self.queue.front().map(job_time))
    }
}

fn job_time(j: &Job) -> u64 {
    match j {
        Job::Ping(p) => p.t_us,
        Job::Dvl(d) => d.t_us,
        _ => 0,
    }
}

/// Replay the recording in `dir` with `cfg` into `out`.
pub fn replay_record(
    dir: &Path,
    cfg: Config,
    config_from: &str,
    out: &Path,
    speed: Option<f64>,
) -> Result<ReplayReport, DaemonError> {
    let t0 = Instant::now();
    let meta_path = dir.join(RECORD_META);
    let text = std::fs::read_to_string(&meta_path).map_err(|e| {
        fail(format!(
            "{}: {e} (not a `bathyplan sim --record` directory, or from before replay existed)",
            meta_path.display()
        ))
    })?;
    let meta: RecordMeta =
        serde_json::from_str(&text).map_err(|e| fail(format!("{}: {e}", meta_path.display())))?;
    let origin = LatLon::new(meta.origin[0], meta.origin[1]);
    let out_dir = StateDir::create(out)?;
    let mut worker = new_worker(&cfg, origin, &out_dir)?;
    let policy = cfg.policy.kind.name().to_string();
    let mut report = ReplayReport {
        policy: policy.clone(),
        config_from: config_from.to_string(),
        mode: "record".to_string(),
        speed_x: speed.unwrap_or(0.0),
        ..Default::default()
    };
    let mut dec = StreamDecoders::new(meta.sonar_format, meta.dvl_format, cfg.link.system_id);
    let mut sources = [
        Source::open(Port::Sonar, dir.join(&meta.sonar))?,
        Source::open(Port::Dvl, dir.join(&meta.dvl))?,
    ];
    let mut surfacing = Surfacings {
        meta: &meta,
        cfg: &cfg,
        done: 0,
        gen: 0,
        plans: 0,
    };
    let mut memory = MemorySampler::default();
    let no_live = BTreeMap::new();
    let mut clock = ReplayClock::new(t0, speed);
    // The latest record time: the receive time for a record without a time of its own.
    let mut last_us = 0u64;
    loop {
        // The earlier of the two heads (sonar first on a tie, as it is read first).
        let mut next: Option<(usize, u64)> = None;
        for (k, s) in sources.iter_mut().enumerate() {
            if let Some(t) = s.head(&mut dec, last_us)? {
                if next.is_none_or(|(_, tn)| t < tn) {
                    next = Some((k, t));
                }
            }
        }
        let Some((k, t)) = next else { break };
        // The dives that surfaced before this record.
        while surfacing.next_end().is_some_and(|e| e < t) {
            surfacing.surface(&mut worker, &policy, &no_live, &out_dir, &mut report);
        }
        clock.reach(t);
        last_us = last_us.max(t);
        let job = sources[k].queue.pop_front().expect("a head");
        report.records += 1;
        memory.sample(report.records);
        warn(worker.handle(job));
    }
    // A file cut short ends in an unfinished record: counted as dropped, as at a restart.
    dec.restart(last_us, &mut |job| {
        report.records += 1;
        warn(worker.handle(job))
    });
    while surfacing.next_end().is_some() {
        surfacing.surface(&mut worker, &policy, &no_live, &out_dir, &mut report);
    }
    take_replies(
        worker.handle(Job::Finish),
        &policy,
        Some(&no_live),
        &out_dir,
        &mut report,
    );
    let mut tally = Tally::default();
    tally.add(&dec);
    report.pings = tally.pings;
    report.dvl_records = tally.dvl_records;
    report.dropped_bytes = tally.dropped_bytes;
    report.dives_flown = surfacing.done;
    report.mission_s = clock.mission_s();
    report.wall_s = t0.elapsed().as_secs_f64();
    memory.finish(&mut report);
    out_dir.write_json("replay.json", &report)?;
    Ok(report)
}

/// The recorded surfacings, taken in turn.
struct Surfacings<'a> {
    meta: &'a RecordMeta,
    cfg: &'a Config,
    done: usize,
    gen: u64,
    plans: u32,
}

impl Surfacings<'_> {
    fn next_end(&self) -> Option<u64> {
        self.meta.dive_ends_us.get(self.done).copied()
    }

    /// The next dive surfaced: a snapshot, and a decision where the policy has one.
    fn surface(
        &mut self,
        worker: &mut Worker,
        policy: &str,
        live: &BTreeMap<usize, String>,
        out: &StateDir,
        report: &mut ReplayReport,
    ) {
        self.done += 1;
        let done = self.done;
        warn(worker.handle(Job::Snapshot { done }));
        let m = &self.cfg.mission;
        let dives = &self.meta.plan.dives;
        let initial = m.initial_dives.min(dives.len());
        if !self.cfg.policy.is_decision_point(done, initial, m.budget) {
            return;
        }
        self.gen += 1;
        let req = DecideRequest {
            gen: self.gen,
            done,
            first: self.plans == 0,
            kept: dives[done.min(dives.len())..].to_vec(),
            to_plan: m.budget.saturating_sub(done),
            flown: dives[..done.min(dives.len())].to_vec(),
        };
        let replies = worker.handle(Job::Decide(req));
        self.plans += take_replies(replies, policy, Some(live), out, report);
    }
}

//! The worker thread: everything heavy — reconstruction as the pings stream in, map
//! `insert`/`refresh`, hyperparameter learning, planning and the policy's comparison — runs
//! here, fed by a crossbeam channel, so the async runtime only moves bytes and events. Each
//! surfacing job carries the mission's generation; a stop flag abandons a plan in progress.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::fusion::{DepthStream, NavSource};
use crate::geo::LocalFrame;
use crate::gp::learn::{learn, LearnOptions};
use crate::gp::{DepthMap, Hyper, MapConfig, TrainingSet};
use crate::grid::{Grid, GridMap};
use crate::mission::machine::DecideRequest;
use crate::nav::{DvlRecord, GpsFix};
use crate::plan::{Dive, PlanConfig, PlanFile, PlanRequest};
use crate::points::DepthPoint;
use crate::policy::{Choice, Figures, PolicyConfig};
use crate::sonar::{Ping, ReconConfig};

use super::state_dir::StateDir;

/// A job for the worker.
#[derive(Debug)]
pub enum Job {
    /// A sonar ping to reconstruct.
    Ping(Ping),
    /// A DVL record for the track.
    Dvl(DvlRecord),
    /// A GPS fix for the track.
    Fix(GpsFix),
    /// `done` dives flown: refresh the map and write its snapshot.
    Snapshot {
        /// Dives flown, 1-based count.
        done: usize,
    },
    /// Decide at a surfacing (the mission machine's [`DecideRequest`]).
    Decide(DecideRequest),
    /// Recovery: map with these (journaled) hyperparameters from here on, and number new
    /// plans after the `plans` already made.
    Restore {
        /// Hyperparameters to map with (`None`: keep the current ones).
        hyper: Option<Hyper>,
        /// Plans made before.
        plans: u32,
    },
    /// End of the mission: reconstruct what is held, refresh, write the final map.
    Finish,
}

/// What the worker reports back.
#[derive(Debug, Clone)]
pub enum Reply {
    /// A snapshot was written.
    Snapshot(SnapshotReport),
    /// The decision at a surfacing.
    Decided {
        /// The request's tag.
        gen: u64,
        /// Keep or re-plan.
        choice: Choice,
        /// The plan made (written as `plans/NNN.json`), if any.
        plan_id: Option<u32>,
        /// The dives to fly from here (the fresh plan's on re-plan, else the kept ones).
        dives: Vec<Dive>,
        /// The line for `decisions.jsonl`.
        record: DecisionRecord,
    },
    /// Planning failed.
    PlanFailed {
        /// The request's tag.
        gen: u64,
        /// Why.
        error: String,
    },
    /// The final map was written.
    Finished(SnapshotReport),
    /// A job failed in a way that does not end the mission (a snapshot could not be written).
    Warning(String),
}

/// The map after a refresh.
#[derive(Debug, Clone, Serialize)]
pub struct SnapshotReport {
    /// Dives flown.
    pub done: usize,
    /// ∑ variance × cell area, m⁴.
    pub total_variance: f64,
    /// Depth points taken in.
    pub points: u64,
    /// Occupied bins.
    pub bins: usize,
    /// Wall time of the map refresh before the snapshot, ms.
    pub refresh_ms: f64,
    /// Reconstruction counts.
    pub stream: StreamCounts,
}

/// Reconstruction counts for `status.json`.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct StreamCounts {
    /// Pings received.
    pub pings: u64,
    /// Pings the reconstruction used.
    pub pings_used: u64,
    /// DVL records received.
    pub dvl: u64,
    /// GPS fixes received.
    pub fixes: u64,
    /// Pings with no pose (no navigation yet, or the track had no record near them).
    pub no_navigation: u64,
    /// Depth points emitted.
    pub points: u64,
}

/// One line of `decisions.jsonl`, less the fields the daemon adds (policy, time).
#[derive(Debug, Clone, Serialize)]
pub struct DecisionRecord {
    /// Dives flown at the decision.
    pub dive: usize,
    /// Keep or re-plan.
    pub decision: Choice,
    /// Why, in words.
    pub reason: String,
    /// The figures decided on (flattened into the line).
    #[serde(flatten)]
    pub figures: Figures,
    /// The hyperparameters after the decision.
    pub hyper: Hyper,
    /// Whether the hyperparameters were learned anew at this decision.
    pub relearned: bool,
    /// The plan made, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan_id: Option<u32>,
    /// The planner's stop check at which the time limit (or a shutdown) ended its
    /// refinement; `None` when it ran to the end.
    pub plan_stopped_at: Option<u64>,
    /// Time per step, ms.
    pub timings_ms: Timings,
}

/// Milliseconds per step of a decision.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct Timings {
    /// Map refresh.
    pub refresh: f64,
    /// Hyperparameter learning.
    pub learn: f64,
    /// Planning.
    pub plan: f64,
    /// The whole decision.
    pub total: f64,
}

/// Everything the worker needs.
#[derive(Debug, Clone)]
pub struct WorkerSetup {
    /// The local frame.
    pub frame: LocalFrame,
    /// The map grid.
    pub grid: Grid,
    /// `[map]`.
    pub map: MapConfig,
    /// `[plan]`.
    pub plan: PlanConfig,
    /// `[recon]`, resolved.
    pub recon: ReconConfig,
    /// `[policy]`.
    pub policy: PolicyConfig,
    /// Hyperparameters before any learning (from `[mission]`).
    pub prior: Hyper,
    /// Learn hyperparameters only once the worker's point sample holds at least this many
    /// points (and never on fewer than 3).
    pub learn_min_points: usize,
    /// Most points the learner looks at.
    pub learn_points: usize,
    /// Wall-clock limit of plan refinement at a surfacing (`mission.plan_time_limit_s`).
    pub plan_time_limit: Duration,
    /// Survey origin `[lat, lon]`, degrees.
    pub origin: [f64; 2],
    /// Seed of the map and the learner.
    pub seed: u64,
}

impl WorkerSetup {
    /// The worker of a mission configured by `cfg` over `grid` in `frame`.
    pub fn from_config(cfg: &crate::config::Config, frame: LocalFrame, grid: Grid) -> Self {
        let m = &cfg.mission;
        let o = frame.origin();
        WorkerSetup {
            frame,
            grid,
            map: cfg.map.clone(),
            plan: cfg.plan.clone(),
            recon: cfg.recon_resolved(),
            policy: cfg.policy.clone(),
            prior: Hyper::new(
                m.prior_signal_std,
                m.prior_noise_std,
                vec![m.prior_length_scale; 2],
            ),
            learn_min_points: m.learn_min_points,
            learn_points: m.learn_points,
            plan_time_limit: Duration::from_secs_f64(m.plan_time_limit_s),
            origin: [o.lat, o.lon],
            seed: cfg.map.seed,
        }
    }
}

/// A line of `decisions.jsonl`: the decision, its reason and the figures it was based on.
pub fn decision_line(policy: &str, r: &DecisionRecord) -> serde_json::Value {
    serde_json::json!({
        "dive": r.dive,
        "policy": policy,
        "decision": r.decision,
        "reason": r.reason,
        "total_variance": r.figures.total_variance,
        "kept_reduction": r.figures.kept_reduction,
        "fresh_reduction": r.figures.fresh_reduction,
        "hyper_change": r.figures.hyper_change,
        "hyper": r.hyper,
        "relearned": r.relearned,
        "plan_id": r.plan_id,
        "plan_stopped_at": r.plan_stopped_at,
        "timings_ms": r.timings_ms,
    })
}

/// Shared with the daemon: the stop flag and a progress counter (for the watchdog).
#[derive(Debug, Default)]
pub struct WorkerShared {
    /// Set by the daemon to stop the worker (planning stops at its next check).
    pub stop: AtomicBool,
    /// Jobs done.
    pub progress: AtomicU64,
    /// Unix µs when the job in hand started; 0 while idle.
    pub busy_since_us: AtomicU64,
}

/// The worker's state.
pub struct Worker {
    s: WorkerSetup,
    state: StateDir,
    stream: DepthStream,
    map: DepthMap,
    hyper: Hyper,
    /// Seeded reservoir sample of the points, for learning (bounded memory).
    reservoir: Vec<DepthPoint>,
    seen: u64,
    rng: ChaCha8Rng,
    buf: Vec<DepthPoint>,
    plans: u32,
    shared: Arc<WorkerShared>,
    /// Replay: how the next decision's planning stops (see [`Worker::stop_planning_at`]).
    plan_stop: Option<Option<u64>>,
}

impl Worker {
    /// A worker on a fresh map of `s.grid` with the prior, writing to `state`.
    pub fn new(s: WorkerSetup, state: StateDir, shared: Arc<WorkerShared>) -> Result<Self, String> {
        let map = DepthMap::new(s.grid, s.prior.clone(), &s.map).map_err(|e| e.to_string())?;
        Ok(Worker {
            stream: DepthStream::new(s.recon.clone(), s.frame, NavSource::Dvl),
            map,
            hyper: s.prior.clone(),
            reservoir: Vec::new(),
            seen: 0,
            rng: ChaCha8Rng::seed_from_u64(s.seed),
            buf: Vec::new(),
            plans: 0,
            shared,
            plan_stop: None,
            state,
            s,
        })
    }

    /// Run until the channel closes (or after [`Job::Finish`]).
    pub fn run(
        mut self,
        jobs: crossbeam_channel::Receiver<Job>,
        replies: tokio::sync::mpsc::UnboundedSender<Reply>,
    ) {
        for job in jobs {
            let finish = matches!(job, Job::Finish);
            self.shared.busy_since_us.store(
                crate::journal::Stamp::now().wall_us.max(1),
                Ordering::Relaxed,
            );
            let out = self.handle(job);
            self.shared.busy_since_us.store(0, Ordering::Relaxed);
            self.shared.progress.fetch_add(1, Ordering::Relaxed);
            for r in out {
                if replies.send(r).is_err() {
                    return;
                }
            }
            if finish {
                return;
            }
        }
    }

    /// Replay: let the next decision's planning stop at its `at`-th stop check (`None`: run to
    /// the end) instead of at the wall-clock limit, as the live decision recorded.
    pub fn stop_planning_at(&mut self, at: Option<u64>) {
        self.plan_stop = Some(at);
    }

    /// Handle one job (public for tests and replay).
    pub fn handle(&mut self, job: Job) -> Vec<Reply> {
        match job {
            Job::Ping(p) => {
                self.stream.push_ping(p, &mut self.buf);
                self.take_points();
                vec![]
            }
            Job::Dvl(d) => {
                self.stream.push_dvl(d, &mut self.buf);
                self.take_points();
                vec![]
            }
            Job::Fix(f) => {
                self.stream.push_fix(&f);
                vec![]
            }
            Job::Snapshot { done } => match self.snapshot(done) {
                Ok(r) => vec![Reply::Snapshot(r)],
                Err(e) => vec![Reply::Warning(e)],
            },
            Job::Decide(req) => vec![self.decide(req)],
            Job::Restore { hyper, plans } => {
                self.plans = self.plans.max(plans);
                match hyper.map(|h| (self.map.set_hyper(h.clone(), None), h)) {
                    Some((Ok(()), h)) => {
                        self.hyper = h;
                        vec![]
                    }
                    Some((Err(e), _)) => vec![Reply::Warning(format!(
                        "journaled hyperparameters not usable ({e}); keeping the prior"
                    ))],
                    None => vec![],
                }
            }
            Job::Finish => {
                self.stream.finish(&mut self.buf);
                self.take_points();
                let done = usize::MAX;
                match self.snapshot(done) {
                    Ok(r) => vec![Reply::Finished(r)],
                    Err(e) => vec![Reply::Warning(e)],
                }
            }
        }
    }

    fn take_points(&mut self) {
        if self.buf.is_empty() {
            return;
        }
        self.map.insert(&self.buf);
        let cap = 4 * self.s.map.learn_points.max(1);
        for p in self.buf.drain(..) {
            self.seen += 1;
            if self.reservoir.len() < cap {
                self.reservoir.push(p);
            } else {
                let k = self.rng.random_range(0..self.seen);
                if (k as usize) < cap {
                    self.reservoir[k as usize] = p;
                }
            }
        }
    }

    fn counts(&self) -> StreamCounts {
        let st = self.stream.stats();
        StreamCounts {
            pings: st.pings_in,
            pings_used: self.stream.recon_stats().pings_used,
            dvl: st.dvl_in,
            fixes: st.fixes_in,
            no_navigation: st.no_navigation,
            points: st.points,
        }
    }

    fn refresh(&mut self) -> Result<f64, String> {
        let t = Instant::now();
        self.map
            .refresh()
            .map_err(|e| format!("map refresh: {e}"))?;
        Ok(t.elapsed().as_secs_f64() * 1e3)
    }

    fn snapshot(&mut self, done: usize) -> Result<SnapshotReport, String> {
        let refresh_ms = self.refresh()?;
        self.state
            .write_map(self.map.map())
            .map_err(|e| format!("map snapshot: {e}"))?;
        Ok(SnapshotReport {
            done,
            total_variance: self.map.total_variance(),
            points: self.seen,
            bins: self.map.bins().len(),
            refresh_ms,
            stream: self.counts(),
        })
    }

    /// Learn new hyperparameters on the reservoir; the largest relative change.
    fn relearn(&mut self) -> Result<Option<f64>, String> {
        if self.reservoir.len() < self.s.learn_min_points.max(3) {
            return Ok(None);
        }
        let data = TrainingSet::from_points(&self.reservoir);
        let mut mc = self.s.map.clone();
        mc.learn_points = mc.learn_points.min(self.s.learn_points);
        let h = learn(&data, &LearnOptions::plain(&mc, self.s.seed))
            .map_err(|e| format!("learning hyperparameters: {e}"))?;
        let old = &self.hyper;
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        let change = old
            .length_scales
            .iter()
            .zip(&h.length_scales)
            .map(|(a, b)| rel(*b, *a))
            .fold(
                rel(h.signal_std, old.signal_std).max(rel(h.noise_std, old.noise_std)),
                f64::max,
            );
        self.map
            .set_hyper(h.clone(), None)
            .map_err(|e| format!("new hyperparameters: {e}"))?;
        self.hyper = h;
        Ok(Some(change))
    }

    fn decide(&mut self, req: DecideRequest) -> Reply {
        let DecideRequest {
            gen,
            done,
            first,
            kept,
            to_plan,
            flown,
        } = req;
        let t0 = Instant::now();
        let failed = |error: String| Reply::PlanFailed { gen, error };
        let mut timings = Timings::default();
        match self.refresh() {
            Ok(ms) => timings.refresh = ms,
            Err(e) => return failed(e),
        }
        let mut relearned = false;
        let mut hyper_change = 0.0;
        if first || self.s.policy.relearn {
            let t = Instant::now();
            let learned = self.relearn();
            timings.learn = t.elapsed().as_secs_f64() * 1e3;
            match learned {
                Ok(Some(c)) => {
                    relearned = true;
                    hyper_change = c;
                    match self.refresh() {
                        Ok(ms) => timings.refresh += ms,
                        Err(e) => return failed(e),
                    }
                }
                Ok(None) => {}
                // Keep mapping with the old hyperparameters: a failed fit is not a failed plan.
                Err(e) => {
                    tracing::warn!(error = %e, "re-learning failed; keeping the hyperparameters")
                }
            }
        }
        let grid_map: GridMap = self.map.map().clone();
        let mut cfg = self.s.plan.clone();
        // Order the new dives from where the vehicle is: the end of the last dive.
        if let Some(last) = flown.last() {
            cfg.start = Some(last.end);
        }
        let t = Instant::now();
        let mut req = PlanRequest::new(to_plan);
        req.flown = flown.clone();
        req.origin = Some(crate::geo::LatLon::new(self.s.origin[0], self.s.origin[1]));
        let deadline = t + self.s.plan_time_limit;
        let shared = self.shared.clone();
        // The planner asks `stop` between steps; the first check that stopped it is recorded,
        // so a replay can stop the same planning at the same step without the clock.
        let rule = self.plan_stop.take();
        let (mut checks, mut stopped_at) = (0u64, None);
        let mut stop = || {
            checks += 1;
            let now = match rule {
                Some(at) => at.is_some_and(|n| checks >= n),
                None => Instant::now() >= deadline || shared.stop.load(Ordering::Relaxed),
            };
            if now && stopped_at.is_none() {
                stopped_at = Some(checks);
            }
            now
        };
        let fresh = crate::plan::planner::plan_with_stop(&grid_map, &cfg, &req, &mut stop);
        timings.plan = t.elapsed().as_secs_f64() * 1e3;
        if self.shared.stop.load(Ordering::Relaxed) {
            return failed("stopped".into());
        }
        let reduction = |p: &PlanFile| -> Option<f64> {
            crate::plan::planner::evaluate(&grid_map, &cfg, p)
                .ok()
                .map(|e| e.predicted_variance_before - e.predicted_variance_after)
        };
        let kept_reduction = (!kept.is_empty())
            .then(|| reduction(&PlanFile::new(kept.clone())))
            .flatten();
        let (fresh, fresh_reduction) = match fresh {
            Ok(p) => {
                let r = reduction(&p);
                (Some(p), r)
            }
            Err(e) if kept.is_empty() => return failed(e.to_string()),
            Err(e) => {
                tracing::warn!(error = %e, "no fresh plan; the kept one stays");
                (None, None)
            }
        };
        let figures = Figures {
            total_variance: grid_map.total_variance(),
            kept_reduction,
            fresh_reduction,
            hyper_change,
        };
        let hyper_ok = hyper_change <= self.s.policy.hyper_change;
        let mut decision = self.s.policy.decide(first, &figures, hyper_ok);
        if fresh.is_none() {
            decision.choice = Choice::Keep;
            decision.reason = format!("no fresh plan could be made; {}", decision.reason);
        }
        let mut plan_id = None;
        if let Some(mut p) = fresh.clone() {
            self.plans += 1;
            let id = self.plans;
            p.settings = serde_json::json!({
                "plan_id": id,
                "made_after_dive": done,
                "chosen": decision.choice == Choice::Replan,
                "planner": p.settings,
            });
            if let Err(e) = self.state.write_json(&format!("plans/{id:03}.json"), &p) {
                tracing::warn!(error = %e, "plan file not written");
            }
            plan_id = Some(id);
        }
        timings.total = t0.elapsed().as_secs_f64() * 1e3;
        let dives = match (decision.choice, fresh) {
            (Choice::Replan, Some(p)) => {
                p.dives.iter().map(|d| Dive::new(d.start, d.end)).collect()
            }
            _ => kept,
        };
        let record = DecisionRecord {
            dive: done,
            decision: decision.choice,
            reason: decision.reason,
            figures,
            hyper: self.hyper.clone(),
            relearned,
            plan_id,
            plan_stopped_at: stopped_at,
            timings_ms: timings,
        };
        Reply::Decided {
            gen,
            choice: decision.choice,
            plan_id: if decision.choice == Choice::Replan {
                plan_id
            } else {
                None
            },
            dives,
            record,
        }
    }
}

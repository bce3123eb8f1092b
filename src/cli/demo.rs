//! `bathyplan demo`: a whole adaptive mission — `bathyplan sim` on pseudo-terminals (a child
//! process: this binary again) and the onboard daemon of `bathyplan run` in this process —
//! with a progress bar on stderr, then `DIR/report.html` (figures, and the lawnmower and
//! overlap patterns at the same budget) and a five-line summary on stdout.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::cli::Failed;
use crate::config::Config;
use crate::daemon::{prepare, MissionReport, RunOptions};
use crate::demo::compare::{Arm, Comparer};
use crate::demo::summary::Summary;
use crate::demo::{flat_guess_rmse, page, BedSource, Request, Setup, DEFAULT_BUDGET};
use crate::grid::GridMap;
use crate::plan::Dive;
use crate::policy::PolicyKind;

/// `bathyplan demo`'s arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output directory (created if missing): report.html and its PNGs, the daemon's state
    /// directory (`state/`: map, plans, decisions, mission.json, journal) and the
    /// simulator's scenario, log and ground truth (`sim/`).
    #[arg(long, default_value = "demo-out", value_name = "DIR")]
    pub out: PathBuf,
    /// Lakebed: an ESRI ASCII grid of depth, or a built-in bed's name (flat, slope, bump,
    /// ridge, paper-site); default the paper-like site (100 m × 50 m).
    #[arg(long, value_name = "F.asc")]
    pub lakebed: Option<String>,
    /// Re-planning policy: preplanned, replan, cycles or selective (default `policy.kind`).
    #[arg(long, value_name = "P", value_parser = |s: &str| s.parse::<PolicyKind>())]
    pub policy: Option<PolicyKind>,
    /// Seed of the simulator and of the comparison.
    #[arg(long, default_value_t = 1, value_name = "S")]
    pub seed: u64,
    /// Dives in all: an initial survey of min(3, N/2) evenly spaced lines, then the planner's.
    #[arg(long, default_value_t = DEFAULT_BUDGET, value_name = "N")]
    pub budget: usize,
    /// Simulated seconds per wall-clock second.
    #[arg(long, default_value_t = 40.0, value_name = "X")]
    pub speedup: f64,
}

/// Wall-clock limit of the mission: past it the daemon is stopped and the report written.
const MISSION_LIMIT: Duration = Duration::from_secs(600);

/// Run `bathyplan demo`.
pub fn run(args: Args, cfg: &Config) -> anyhow::Result<()> {
    let t0 = Instant::now();
    if !(args.speedup.is_finite() && args.speedup > 0.0 && args.speedup <= 1000.0) {
        bail!("--speedup {} must be in (0, 1000]", args.speedup);
    }
    let req = Request {
        bed: BedSource::parse(args.lakebed.as_deref().unwrap_or("paper-site")),
        policy: args.policy,
        seed: args.seed,
        budget: args.budget,
    };
    let setup = Setup::new(&req, cfg)?;
    let out = &args.out;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let state = out.join("state");
    let simdir = out.join("sim");
    clear_previous(&state, "status.json")?;
    clear_previous(&simdir, "scenario.toml")?;
    std::fs::create_dir_all(&simdir).with_context(|| format!("creating {}", simdir.display()))?;
    let scenario = simdir.join("scenario.toml");
    std::fs::write(&scenario, setup.scenario_toml())
        .with_context(|| format!("writing {}", scenario.display()))?;

    let pb = progress(setup.budget);
    pb.set_message("starting the simulator");
    let sim = SimChild::start(&simdir, &scenario, args.speedup)?;
    let prepared = prepare(
        setup.cfg.clone(),
        &RunOptions {
            ports: Some(sim.ports.clone()),
            state: state.clone(),
            origin: None,
            exit_when_done: true,
        },
    )
    .map_err(|e| Failed {
        code: e.exit_code(),
        msg: e.to_string(),
    })?;
    let initial = prepared.initial.clone();
    let more = setup.budget.saturating_sub(initial.len());

    std::thread::scope(|scope| -> anyhow::Result<()> {
        // The comparison flies the baselines while the mission runs, at a lower priority so
        // the daemon keeps up with the simulator; it then waits for the mission's dives.
        let (tx, rx) = crossbeam_channel::bounded::<Vec<Dive>>(1);
        let site = &setup.site;
        let (ccfg, settings, seed) = (&setup.cfg, &setup.settings, setup.seed);
        let initial_c = initial.clone();
        let comparison = scope.spawn(move || -> anyhow::Result<(Vec<Arm>, String)> {
            lower_priority();
            let mut c = Comparer::new(site, ccfg, settings, seed, &initial_c)?;
            let mut arms = c.baselines(more)?;
            let Ok(flown) = rx.recv() else {
                bail!("the mission ended without dives");
            };
            arms.insert(0, c.mission("mission", &flown)?);
            Ok((arms, c.model.clone()))
        });

        let t_mission = Instant::now();
        let report = fly(prepared, &pb, &state)?;
        let mission_wall = t_mission.elapsed().as_secs_f64();
        drop(sim);
        let flown: Vec<Dive> = report.dives.iter().map(|d| d.dive()).collect();
        if flown.is_empty() {
            pb.finish_and_clear();
            bail!(
                "the mission ended ({}) before any dive was flown; see {}",
                report.status,
                state.display()
            );
        }
        pb.set_position(flown.len() as u64);
        pb.set_message("comparing with lawnmower and overlap");
        let _ = tx.send(flown.clone());
        let map_path = state.join("map.csv");
        let map = GridMap::read_csv(&map_path)?;
        if map.grid != setup.site.grid {
            bail!("{}: not the survey grid", map_path.display());
        }
        let (arms, model) = comparison
            .join()
            .map_err(|_| anyhow!("the comparison thread panicked"))??;
        pb.set_message("drawing the figures");

        let truth = setup.site.truth();
        let final_fig = crate::experiment::metrics::measure(&map, &truth, flown.len());
        let at = |name: &str| {
            arms.iter()
                .find(|a| a.name == name)
                .and_then(|a| a.at(flown.len()))
        };
        let mut summary = Summary {
            status: report.status.clone(),
            policy: report.policy.clone(),
            budget: report.budget,
            initial: initial.len(),
            flown: flown.len(),
            rmse: final_fig.rmse,
            flat_rmse: flat_guess_rmse(&truth),
            total_variance: report
                .final_total_variance
                .unwrap_or(final_fig.total_variance),
            mission: at("mission"),
            lawnmower: at("lawnmower"),
            overlap: at("overlap"),
            wall_s: 0.0,
            mission_wall_s: mission_wall,
        };
        // The time on the page is the time before drawing; stdout's is the whole run.
        summary.wall_s = t0.elapsed().as_secs_f64();
        let lines = summary.lines();
        let truth_nan = setup.truth_nan();
        let files = page::files(&page::PageInput {
            lakebed: &setup.site.name,
            seed: setup.seed,
            swath: setup.settings.swath,
            dive_length: setup.settings.dive_length,
            truth: &truth_nan,
            map: &map,
            flown: &flown,
            arms: &arms,
            model: &model,
            summary: &lines,
        })?;
        for f in &files {
            let p = out.join(&f.name);
            std::fs::write(&p, &f.bytes).with_context(|| format!("writing {}", p.display()))?;
        }
        pb.finish_and_clear();
        summary.wall_s = t0.elapsed().as_secs_f64();
        for l in summary.lines() {
            println!("{l}");
        }
        eprintln!("wrote {}", out.join("report.html").display());
        if report.status != "completed" {
            return Err(Failed {
                code: 1,
                msg: format!(
                    "the mission ended {} after {} of {} dives (see {})",
                    report.status,
                    flown.len(),
                    report.budget,
                    state.join("mission.json").display()
                ),
            }
            .into());
        }
        Ok(())
    })
}

/// Remove `dir` left by an earlier demo (it holds `marker`); anything else there is refused.
fn clear_previous(dir: &Path, marker: &str) -> anyhow::Result<()> {
    if !dir.exists() {
        return Ok(());
    }
    let empty = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .next()
        .is_none();
    if !empty && !dir.join(marker).exists() {
        bail!(
            "{}: exists and is not from an earlier demo (no {marker}); choose another --out",
            dir.display()
        );
    }
    std::fs::remove_dir_all(dir).with_context(|| format!("removing {}", dir.display()))
}

fn progress(budget: usize) -> ProgressBar {
    let pb = ProgressBar::with_draw_target(Some(budget as u64), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("{spinner} {elapsed:>4} [{bar:12}] {msg}") {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.enable_steady_tick(Duration::from_millis(200));
    pb
}

/// Lower this thread's scheduling priority (Linux: nice applies per thread).
fn lower_priority() {
    // SAFETY: plain syscalls on the calling thread.
    unsafe {
        let tid = libc::syscall(libc::SYS_gettid) as libc::id_t;
        libc::setpriority(libc::PRIO_PROCESS, tid, 10);
    }
}

/// The progress bar's line for the daemon's `status.json`.
fn status_line(st: &serde_json::Value) -> (u64, String) {
    let flown = st["dives_flown"].as_u64().unwrap_or(0);
    let budget = st["budget"].as_u64().unwrap_or(0);
    let k = (flown + 1).min(budget.max(1));
    let what = match st["phase"].as_str().unwrap_or("") {
        "waiting_autopilot" => "waiting for the autopilot".to_string(),
        "uploading" => format!("dive {k} of {budget}: uploading"),
        "diving" => format!("dive {k} of {budget}: diving"),
        "deciding" => format!("dive {flown} of {budget} done: map, learn, plan"),
        "retry_wait" => format!("dive {k} of {budget}: upload failed, retrying"),
        "done" => "mission over".to_string(),
        other => other.to_string(),
    };
    let tv = st["total_variance"]
        .as_f64()
        .map(|v| format!(" · variance {v:.0} m⁴"))
        .unwrap_or_default();
    (flown, format!("{what}{tv}"))
}

/// Run the daemon in this process until the mission is over (or [`MISSION_LIMIT`], or ^C),
/// showing its `status.json` on the progress bar.
fn fly(
    prepared: crate::daemon::Prepared,
    pb: &ProgressBar,
    state: &Path,
) -> anyhow::Result<MissionReport> {
    let done = AtomicBool::new(false);
    std::thread::scope(|scope| {
        scope.spawn(|| {
            let path = state.join("status.json");
            while !done.load(Ordering::Relaxed) {
                if let Some(st) = std::fs::read_to_string(&path)
                    .ok()
                    .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
                {
                    let (pos, msg) = status_line(&st);
                    pb.set_position(pos);
                    pb.set_message(msg);
                }
                std::thread::sleep(Duration::from_millis(250));
            }
        });
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build();
        let result = rt.map_err(anyhow::Error::from).and_then(|rt| {
            rt.block_on(crate::daemon::run(prepared, async {
                tokio::select! {
                    _ = tokio::signal::ctrl_c() => tracing::warn!("interrupted: stopping the mission"),
                    _ = tokio::time::sleep(MISSION_LIMIT) => tracing::error!(limit_s = MISSION_LIMIT.as_secs(), "the mission is taking too long: stopping it"),
                }
            }))
            .map_err(|e| {
                Failed {
                    code: e.exit_code(),
                    msg: e.to_string(),
                }
                .into()
            })
        });
        done.store(true, Ordering::Relaxed);
        result
    })
}

/// `bathyplan sim` as a child process with its ports written; SIGTERM (then wait) on drop.
struct SimChild {
    child: Child,
    ports: PathBuf,
}

impl SimChild {
    fn start(dir: &Path, scenario: &Path, speedup: f64) -> anyhow::Result<SimChild> {
        let exe = std::env::current_exe().context("finding this program to run the simulator")?;
        let ports = dir.join("ports.toml");
        let log_path = dir.join("sim.log");
        let log = std::fs::File::create(&log_path)
            .with_context(|| format!("creating {}", log_path.display()))?;
        let mut child = Command::new(exe)
            .arg("sim")
            .arg("--scenario")
            .arg(scenario)
            .arg("--speedup")
            .arg(speedup.to_string())
            .arg("--ports")
            .arg(&ports)
            .arg("--truth")
            .arg(dir.join("truth"))
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(log)
            .spawn()
            .context("starting the simulator")?;
        let stdout = child.stdout.take().expect("piped");
        let mut sim = SimChild { child, ports };
        // Ready once it printed its three ports (the ports file is written before).
        let mut lines = BufReader::new(stdout).lines();
        for _ in 0..3 {
            if !matches!(lines.next(), Some(Ok(_))) {
                let _ = sim.child.wait();
                let log = std::fs::read_to_string(&log_path).unwrap_or_default();
                bail!(
                    "the simulator did not start: {}",
                    log.lines().last().unwrap_or("no message")
                );
            }
        }
        std::thread::spawn(move || for _ in lines {});
        Ok(sim)
    }
}

impl Drop for SimChild {
    fn drop(&mut self) {
        // SAFETY: plain kill(2) on our own child, by its id.
        unsafe {
            libc::kill(self.child.id() as libc::pid_t, libc::SIGTERM);
        }
        let _ = self.child.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_status_line_says_which_dive_and_what() {
        let st = serde_json::json!({"phase": "diving", "dives_flown": 2, "budget": 6, "total_variance": 12.34});
        assert_eq!(
            status_line(&st),
            (2, "dive 3 of 6: diving · variance 12 m⁴".into())
        );
        let st = serde_json::json!({"phase": "deciding", "dives_flown": 3, "budget": 6});
        assert_eq!(status_line(&st).1, "dive 3 of 6 done: map, learn, plan");
    }

    #[test]
    fn only_an_earlier_demos_directories_are_removed() {
        let d = tempfile::tempdir().unwrap();
        let ours = d.path().join("state");
        std::fs::create_dir(&ours).unwrap();
        std::fs::write(ours.join("status.json"), "{}").unwrap();
        clear_previous(&ours, "status.json").unwrap();
        assert!(!ours.exists());
        let theirs = d.path().join("other");
        std::fs::create_dir(&theirs).unwrap();
        std::fs::write(theirs.join("notes.txt"), "keep").unwrap();
        let e = clear_previous(&theirs, "status.json")
            .unwrap_err()
            .to_string();
        assert!(e.contains("not from an earlier demo"), "{e}");
        assert!(theirs.join("notes.txt").exists());
        clear_previous(&d.path().join("missing"), "x").unwrap();
    }
}

//! `bathyplan sim`: the simulated EcoMapper on pseudo-terminals, or (with `--record`) an
//! offline flight of a plan written to files in the same wire formats.

use std::path::PathBuf;

use anyhow::Context;

use crate::config::Config;
use crate::geo::LatLon;
use crate::grid::AscGrid;
use crate::plan::PlanFile;
use crate::sim::scenario::DvlFormat;
use crate::sim::truth::TruthWriter;
use crate::sim::{self, Scenario};

/// `bathyplan sim`'s arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario file (TOML; see config/scenarios/paper-site.toml for every key).
    #[arg(long, value_name = "FILE")]
    pub scenario: Option<PathBuf>,
    /// Lakebed as an ESRI ASCII grid of depth (overrides the scenario's).
    #[arg(long, value_name = "FILE.asc")]
    pub lakebed: Option<PathBuf>,
    /// Survey origin LAT,LON (overrides the scenario's).
    #[arg(long, value_name = "LAT,LON", value_parser = LatLon::parse)]
    pub origin: Option<LatLon>,
    /// Simulated seconds per wall-clock second (live mode).
    #[arg(long, default_value_t = 1.0, value_name = "X")]
    pub speedup: f64,
    /// Seed of every random process (overrides the scenario's).
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// Write the pseudo-terminal paths here as TOML (keys `sonar`, `dvl`, `autopilot`).
    #[arg(long, value_name = "FILE")]
    pub ports: Option<PathBuf>,
    /// Write ground truth here: bed.asc and trajectory.csv.
    #[arg(long, value_name = "DIR")]
    pub truth: Option<PathBuf>,
    /// Stop after this many simulated seconds (default: live mode runs until stopped, offline
    /// mode until the plan is flown).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Offline mode: fly `--plan` with no link, as fast as possible, and write sonar.81s,
    /// dvl.pd0 (or dvl.wrz), bed.asc and trajectory.csv to DIR.
    #[arg(long, value_name = "DIR", requires = "plan")]
    pub record: Option<PathBuf>,
    /// The plan to fly (plan JSON): required with `--record`; in live mode the vehicle flies
    /// it at once, without waiting for an upload.
    #[arg(long, value_name = "PLAN.json")]
    pub plan: Option<PathBuf>,
}

/// The scenario after the command-line overrides.
fn scenario(args: &Args) -> anyhow::Result<Scenario> {
    let mut s = match &args.scenario {
        Some(p) => Scenario::load(p)?,
        None => Scenario::default(),
    };
    if let Some(f) = &args.lakebed {
        s.lakebed.file = Some(f.clone());
        s.lakebed.name = None;
    }
    if let Some(o) = args.origin {
        s.origin = [o.lat, o.lon];
    }
    if let Some(seed) = args.seed {
        s.seed = seed;
    }
    if !(args.speedup.is_finite() && args.speedup > 0.0 && args.speedup <= 1000.0) {
        anyhow::bail!("--speedup {} must be in (0, 1000]", args.speedup);
    }
    if let Some(d) = args.duration {
        if !(d.is_finite() && d > 0.0) {
            anyhow::bail!("--duration {d} must be a positive number of seconds");
        }
    }
    Ok(s)
}

/// Run `bathyplan sim`.
pub fn run(args: Args, _cfg: &Config) -> anyhow::Result<()> {
    let s = scenario(&args)?;
    let bed = s.load_lakebed()?;
    let bed_grid = s.bed_grid(&bed);
    match (&args.record, &args.plan) {
        (Some(dir), Some(plan)) => record(s, bed, &bed_grid, dir, plan, args.duration),
        _ => {
            let opts = sim::run::LiveOptions {
                speedup: args.speedup,
                duration: args.duration,
                ports_file: args.ports.clone(),
                truth_dir: args.truth.clone(),
                plan: args.plan.as_deref().map(PlanFile::read).transpose()?,
            };
            let summary = sim::run::run_live(s, bed, &bed_grid, opts, |ports| {
                println!("sonar = {}", ports.sonar.display());
                println!("dvl = {}", ports.dvl.display());
                println!("autopilot = {}", ports.autopilot.display());
            })?;
            eprintln!("{summary}");
            Ok(())
        }
    }
}

fn record(
    s: Scenario,
    bed: crate::lakebed::Lakebed,
    bed_grid: &AscGrid,
    dir: &std::path::Path,
    plan_path: &std::path::Path,
    duration: Option<f64>,
) -> anyhow::Result<()> {
    let plan = PlanFile::read(plan_path)?;
    if plan.dives.is_empty() {
        anyhow::bail!("{}: the plan has no dives to fly", plan_path.display());
    }
    let dvl_name = match s.dvl.format {
        DvlFormat::Pd0 => "dvl.pd0",
        DvlFormat::Wrz => "dvl.wrz",
    };
    let mut truth = TruthWriter::create(dir, bed_grid)?;
    let (origin, dvl_format) = (s.origin, s.dvl.format);
    let rec = sim::record(s, bed, &plan, duration);
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.join(name);
        std::fs::write(&p, bytes).with_context(|| format!("writing {}", p.display()))
    };
    write("sonar.81s", &rec.sonar)?;
    write(dvl_name, &rec.dvl)?;
    truth.append(&rec.truth)?;
    truth.flush()?;
    // What `bathyplan replay --record` needs besides the bytes: the plan, the frame, and when
    // each dive surfaced (the link's part in a live run).
    let meta = crate::daemon::replay_record::RecordMeta {
        plan: plan.clone(),
        origin,
        sonar: "sonar.81s".into(),
        sonar_format: crate::formats::SonarFormat::S81,
        dvl: dvl_name.into(),
        dvl_format,
        dive_ends_us: rec.dive_ends_us(),
        completed: rec.completed,
        duration_s: rec.duration,
    };
    let p = dir.join(crate::daemon::replay_record::RECORD_META);
    let text = serde_json::to_string_pretty(&meta)?;
    std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))?;
    println!(
        "flew {:.1} s ({}), {} mission items reached; wrote {} pings to sonar.81s, {} bytes to {dvl_name}, {} trajectory rows",
        rec.duration,
        if rec.completed { "plan complete" } else { "stopped at --duration" },
        rec.reached.len(),
        rec.sonar.len() / sim::s81::RECORD_LEN,
        rec.dvl.len(),
        rec.truth.len()
    );
    Ok(())
}

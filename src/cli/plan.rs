//! `bathyplan plan`: choose the next dives (Algorithm 1 or a baseline pattern) and write the
//! plan JSON, optionally as QGroundControl `.plan`, QGC WPL 110 and GeoJSON too.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;

use crate::config::Config;
use crate::geo::{LatLon, LocalFrame};
use crate::grid::GridMap;
use crate::plan::footprint::Swath;
use crate::plan::{export, plan_with_stop, ObjectiveKind, PlanFile, PlanRequest, Strategy};

/// `bathyplan plan`'s arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Map CSV (`x,y,depth,variance`) from `bathyplan map`.
    #[arg(long, value_name = "MAP.csv")]
    pub map: PathBuf,
    /// Number of dives to plan (the budget).
    #[arg(long, value_name = "N")]
    pub dives: usize,
    /// Length of one dive, m [plan.dive_length].
    #[arg(long, value_name = "L")]
    pub dive_length: Option<f64>,
    /// Sidescan ground ranges seen each side, m [plan.swath_min, plan.swath_max].
    #[arg(long, value_name = "MIN,MAX")]
    pub swath: Option<String>,
    /// Drop-off constant α of V_n = V_0·exp(−n/α) [plan.alpha].
    #[arg(long, value_name = "A")]
    pub alpha: Option<f64>,
    /// variance (Algorithm 1), lawnmower or overlap.
    #[arg(long, default_value = "variance", value_parser = parse_strategy)]
    pub strategy: Strategy,
    /// dropoff (the model) or exact (GP posterior of simulated soundings; slow).
    #[arg(long, default_value = "dropoff", value_parser = parse_objective)]
    pub objective: ObjectiveKind,
    /// Start position in local metres [plan.start].
    #[arg(long, value_name = "X,Y")]
    pub start: Option<String>,
    /// Candidate dives (plan JSON `dives` format) instead of the heading/offset lattice.
    #[arg(long, value_name = "FILE.json")]
    pub candidates: Option<PathBuf>,
    /// Plan whose dives are already flown (and in the map); repeatable.
    #[arg(long, value_name = "PLAN.json")]
    pub flown: Vec<PathBuf>,
    /// Survey origin of the local frame: writes WGS84 positions, needed by the exports.
    #[arg(long, value_name = "LAT,LON")]
    pub origin: Option<String>,
    /// Output plan JSON.
    #[arg(long, value_name = "PLAN.json")]
    pub out: PathBuf,
    /// Also write a QGroundControl plan.
    #[arg(long, value_name = "F.plan")]
    pub qgc: Option<PathBuf>,
    /// Also write a QGC WPL 110 waypoint file.
    #[arg(long, value_name = "F.waypoints")]
    pub wpl: Option<PathBuf>,
    /// Also write the dives and swaths as GeoJSON.
    #[arg(long, value_name = "F.geojson")]
    pub geojson: Option<PathBuf>,
}

fn parse_strategy(s: &str) -> Result<Strategy, String> {
    s.parse()
}

fn parse_objective(s: &str) -> Result<ObjectiveKind, String> {
    s.parse()
}

/// Parse `A,B` as two finite numbers.
pub fn pair(s: &str, what: &str) -> anyhow::Result<[f64; 2]> {
    let v: Vec<&str> = s.split(',').collect();
    let bad = || anyhow::anyhow!("{what} `{s}`: expected two numbers separated by a comma");
    if v.len() != 2 {
        return Err(bad());
    }
    let a: f64 = v[0].trim().parse().map_err(|_| bad())?;
    let b: f64 = v[1].trim().parse().map_err(|_| bad())?;
    if !a.is_finite() || !b.is_finite() {
        return Err(bad());
    }
    Ok([a, b])
}

/// The `[plan]` settings with `--dive-length`, `--swath`, `--alpha` and `--start` applied.
pub fn overrides(
    cfg: &Config,
    dive_length: Option<f64>,
    swath: Option<&str>,
    alpha: Option<f64>,
    start: Option<&str>,
) -> anyhow::Result<crate::plan::PlanConfig> {
    let mut p = cfg.plan.clone();
    if let Some(l) = dive_length {
        p.dive_length = l;
    }
    if let Some(s) = swath {
        let [a, b] = pair(s, "--swath")?;
        p.swath_min = a;
        p.swath_max = b;
    }
    if let Some(a) = alpha {
        p.alpha = a;
    }
    if let Some(s) = start {
        p.start = Some(pair(s, "--start")?);
    }
    p.validate()
        .map_err(|m| anyhow::anyhow!("{m} (from the flags or --config)"))?;
    Ok(p)
}

/// Run `bathyplan plan`.
pub fn run(args: Args, cfg: &Config) -> anyhow::Result<()> {
    let pc = overrides(
        cfg,
        args.dive_length,
        args.swath.as_deref(),
        args.alpha,
        args.start.as_deref(),
    )?;
    let origin = args
        .origin
        .as_deref()
        .map(LatLon::parse)
        .transpose()
        .map_err(|m| anyhow::anyhow!("--origin {m}"))?;
    if origin.is_none() && (args.qgc.is_some() || args.wpl.is_some() || args.geojson.is_some()) {
        anyhow::bail!(
            "--qgc, --wpl and --geojson need --origin LAT,LON to place the plan on the Earth"
        );
    }
    let map = GridMap::read_csv(&args.map)?;
    let mut req = PlanRequest::new(args.dives);
    req.strategy = args.strategy;
    req.objective = args.objective;
    req.origin = origin;
    if let Some(c) = &args.candidates {
        req.candidates = Some(PlanFile::read(c)?.dives);
    }
    for f in &args.flown {
        req.flown.extend(PlanFile::read(f)?.dives);
    }
    let deadline = Instant::now() + Duration::from_secs_f64(pc.refine_time_limit_s);
    let plan = plan_with_stop(&map, &pc, &req, &mut || Instant::now() >= deadline)?;
    plan.write(&args.out)?;
    if let Some(o) = origin {
        let frame = LocalFrame::new(o);
        let write = |p: &PathBuf, text: String| {
            std::fs::write(p, text).with_context(|| format!("{}: cannot write", p.display()))
        };
        if let Some(p) = &args.qgc {
            let v = export::qgc_plan(&plan, &frame, pc.mission_depth, pc.speed);
            write(p, serde_json::to_string_pretty(&v)? + "\n")?;
        }
        if let Some(p) = &args.wpl {
            write(p, export::wpl(&plan, &frame, pc.mission_depth))?;
        }
        if let Some(p) = &args.geojson {
            let sw = Swath {
                min: pc.swath_min,
                max: pc.swath_max,
            };
            write(
                p,
                serde_json::to_string_pretty(&export::geojson(&plan, &frame, sw))? + "\n",
            )?;
        }
    }
    let (b, a) = (
        plan.predicted_variance_before.unwrap_or(0.0),
        plan.predicted_variance_after.unwrap_or(0.0),
    );
    eprintln!(
        "planned {} dives: predicted variance {b:.4} → {a:.4} m⁴ ({:.1} % less), {:.0} s to fly",
        plan.dives.len(),
        if b > 0.0 { 100.0 * (b - a) / b } else { 0.0 },
        plan.settings["execution_time_s"].as_f64().unwrap_or(0.0)
    );
    Ok(())
}

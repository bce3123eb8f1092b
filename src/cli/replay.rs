//! `bathyplan replay`: a `bathyplan run` journal through the same pipeline again, with its own
//! config or another one (see [`crate::daemon::replay`]).

use std::path::PathBuf;

use crate::cli::Failed;
use crate::config::Config;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The state directory of a `bathyplan run` (its `journal/` is replayed).
    #[arg(long, value_name = "DIR")]
    pub state: PathBuf,
    /// Pace: `max` (default) or a factor of real time (e.g. 10).
    #[arg(long, value_name = "max|X", default_value = "max", value_parser = parse_speed)]
    pub speed: Speed,
    /// Where the replay writes its maps, plans, `decisions.jsonl` and `replay.json`.
    #[arg(long, value_name = "DIR2")]
    pub out: PathBuf,
}

#[derive(Debug, Clone, Copy)]
pub struct Speed(Option<f64>);

fn parse_speed(s: &str) -> Result<Speed, String> {
    if s == "max" {
        return Ok(Speed(None));
    }
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(Speed(Some(x))),
        _ => Err(format!("`{s}`: give `max` or a factor > 0")),
    }
}

/// `cfg`: the `--config` given, if one was (else the journaled config is used).
pub fn run(args: Args, cfg: Option<Config>) -> anyhow::Result<()> {
    let r =
        crate::daemon::replay::replay(&args.state, cfg, &args.out, args.speed.0).map_err(|e| {
            Failed {
                code: e.exit_code(),
                msg: e.to_string(),
            }
        })?;
    println!(
        "replayed {} records ({} pings, {} DVL records, {} GPS fixes, {} bytes dropped) with the {} config (policy {}): \
         {} dives, {} decision points, {} decided as live; final total variance {}; {:.1} s of mission in {:.1} s ({:.0}× real time)",
        r.records,
        r.pings,
        r.dvl_records,
        r.gps_fixes,
        r.dropped_bytes,
        r.config_from,
        r.policy,
        r.dives_flown,
        r.decisions,
        r.same_decision,
        r.final_total_variance
            .map_or("-".into(), |v| format!("{v:.1} m⁴")),
        r.mission_s,
        r.wall_s,
        r.mission_s / r.wall_s.max(1e-9),
    );
    Ok(())
}

//! `bathyplan replay`: a `bathyplan run` journal through the same pipeline again, with its own
//! config or another one (see [`crate::daemon::replay`]), or a `bathyplan sim --record`
//! directory (see [`crate::daemon::replay_record`]).

use std::path::PathBuf;

use crate::cli::Failed;
use crate::config::Config;

/// `bathyplan replay`'s arguments.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["state", "record"])))]
pub struct Args {
    /// The state directory of a `bathyplan run` (its `journal/` is replayed).
    #[arg(long, value_name = "DIR")]
    pub state: Option<PathBuf>,
    /// A `bathyplan sim --record` directory (its bytes, with the recorded plan's surfacings).
    #[arg(long, value_name = "DIR")]
    pub record: Option<PathBuf>,
    /// Pace: `max` (default) or a factor of real time (e.g. 10).
    #[arg(long, value_name = "max|X", default_value = "max", value_parser = parse_speed)]
    pub speed: Speed,
    /// Where the replay writes its maps, plans, `decisions.jsonl` and `replay.json`.
    #[arg(long, value_name = "DIR2")]
    pub out: PathBuf,
}

/// `--speed`: a factor of real time, or `None` for `max` (as fast as possible).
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

/// `cfg`: the `--config` given, if one was (else the journaled config is used, or for a
/// recording the defaults).
pub fn run(args: Args, cfg: Option<Config>) -> anyhow::Result<()> {
    let r = match (&args.state, &args.record) {
        (Some(state), _) => crate::daemon::replay::replay(state, cfg, &args.out, args.speed.0),
        (None, Some(rec)) => {
            let from = if cfg.is_some() { "--config" } else { "default" };
            let cfg = cfg.unwrap_or_default();
            crate::daemon::replay_record::replay_record(rec, cfg, from, &args.out, args.speed.0)
        }
        (None, None) => unreachable!("clap requires --state or --record"),
    }
    .map_err(|e| Failed {
        code: e.exit_code(),
        msg: e.to_string(),
    })?;
    let decisions = match r.mode.as_str() {
        "record" => format!("{} decision points", r.decisions),
        _ => format!(
            "{} decision points, {} decided as live{}",
            r.decisions,
            r.same_decision,
            if r.interrupted_decisions > 0 {
                format!(
                    " ({} more the live daemon was killed in)",
                    r.interrupted_decisions
                )
            } else {
                String::new()
            }
        ),
    };
    println!(
        "replayed {} records ({} pings, {} DVL records, {} GPS fixes, {} bytes dropped; {} depth points) \
         with the {} config (policy {}, {} replay): {} dives, {decisions}; final total variance {}; \
         {:.1} s of mission in {:.1} s ({:.0}× real time)",
        r.records,
        r.pings,
        r.dvl_records,
        r.gps_fixes,
        r.dropped_bytes,
        r.points,
        r.config_from,
        r.policy,
        r.mode,
        r.dives_flown,
        r.final_total_variance
            .map_or("-".into(), |v| format!("{v:.1} m⁴")),
        r.mission_s,
        r.wall_s,
        r.mission_s / r.wall_s.max(1e-9),
    );
    Ok(())
}

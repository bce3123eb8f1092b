//! `bathyplan run`: the onboard daemon — reads the sonar and DVL ports, keeps the depth map,
//! decides at every surfacing and sends the dives to the autopilot (see [`crate::daemon`]).

use std::path::PathBuf;

use crate::cli::Failed;
use crate::config::Config;
use crate::daemon::{prepare, RunOptions};
use crate::geo::LatLon;

/// `bathyplan run`'s arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Ports file (keys `sonar`, `dvl`, `autopilot`: device paths), as `bathyplan sim
    /// --ports` writes it; overrides `[ports]` and the autopilot path of `link.address`.
    #[arg(long, value_name = "PORTS.toml")]
    pub ports: Option<PathBuf>,
    /// State directory: map snapshots, plans, decisions, status and the mission report.
    #[arg(long, value_name = "DIR")]
    pub state: PathBuf,
    /// Survey origin `LAT,LON` of the local frame (default: mission.origin).
    #[arg(long, value_name = "LAT,LON", value_parser = LatLon::parse)]
    pub origin: Option<LatLon>,
    /// Exit (0) once the last dive of the budget has surfaced and the final map is written;
    /// without it the daemon stays up, idle and heartbeating, until SIGINT/SIGTERM.
    #[arg(long)]
    pub exit_when_done: bool,
}

/// Run `bathyplan run`: the onboard daemon.
pub fn run(args: Args, cfg: &Config) -> anyhow::Result<()> {
    let opts = RunOptions {
        ports: args.ports,
        state: args.state,
        origin: args.origin,
        exit_when_done: args.exit_when_done,
    };
    let p = prepare(cfg.clone(), &opts).map_err(|e| Failed {
        code: e.exit_code(),
        msg: e.to_string(),
    })?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    let report = rt
        .block_on(crate::daemon::run(p, stop_signal()))
        .map_err(|e| Failed {
            code: e.exit_code(),
            msg: e.to_string(),
        })?;
    println!(
        "mission {}: {} of {} dives flown, {} plans, final total variance {}, {:.1} s wall, {:.1} s CPU",
        report.status,
        report.dives.len(),
        report.budget,
        report.plans,
        report
            .final_total_variance
            .map_or("-".into(), |v| format!("{v:.1}")),
        report.wall_s,
        report.cpu_s
    );
    Ok(())
}

/// SIGINT or SIGTERM.
async fn stop_signal() {
    use tokio::signal::unix::{signal, SignalKind};
    let (Ok(mut int), Ok(mut term)) = (
        signal(SignalKind::interrupt()),
        signal(SignalKind::terminate()),
    ) else {
        return std::future::pending().await;
    };
    tokio::select! {
        _ = int.recv() => {}
        _ = term.recv() => {}
    }
}

//! `bathyplan upload`: a plan's dives as a MAVLink mission to the autopilot, optionally read
//! back and started. Exit 0 when accepted (and started with `--start`); otherwise a one-line
//! cause and a non-zero [`Failed`] code: 3 no heartbeat, 4 rejected (NACK), 5 no answer
//! (retries exhausted), 6 read-back mismatch, 7 start refused, 8 cancelled.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use tokio::sync::{mpsc, oneshot, watch};

use crate::cli::Failed;
use crate::config::Config;
use crate::geo::{LatLon, LocalFrame};
use crate::link::mission::{build, MissionOptions, Vertical};
use crate::link::monitor::VehicleState;
use crate::link::peer::PeerEvent;
use crate::link::session::{run_session, SessionCommand, SessionEvent};
use crate::link::transport::{Address, LinkIo, LinkOptions};
use crate::link::upload::{Outcome, UploadError};
use crate::plan::PlanFile;

/// `bathyplan upload`'s arguments.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("vertical").args(["depth", "altitude"])))]
pub struct Args {
    /// Link address: serial:PATH:BAUD, udpout:HOST:PORT or tcpout:HOST:PORT (default:
    /// link.address).
    #[arg(long, value_name = "ADDR")]
    pub link: Option<String>,
    /// The plan JSON (from `bathyplan plan`).
    #[arg(long, value_name = "PLAN.json")]
    pub plan: PathBuf,
    /// Survey origin of the plan's local frame, decimal degrees (default: the plan's origin).
    #[arg(long, value_name = "LAT,LON", value_parser = LatLon::parse)]
    pub origin: Option<LatLon>,
    /// Fly the transects at this depth below the surface, m (default: link.depth_m, or
    /// link.altitude_m above the bed when that is > 0).
    #[arg(long, value_name = "D")]
    pub depth: Option<f64>,
    /// Fly the transects at this altitude above the bed (terrain frame), m.
    #[arg(long, value_name = "A")]
    pub altitude: Option<f64>,
    /// Put a home item at seq 0 (ArduPilot style; also on when link.home_item is true).
    #[arg(long)]
    pub home_item: bool,
    /// No home item, whatever link.home_item says.
    #[arg(long, conflicts_with = "home_item")]
    pub no_home_item: bool,
    /// Read the mission back and compare it before reporting success.
    #[arg(long)]
    pub verify: bool,
    /// Start the mission (MAV_CMD_MISSION_START) once accepted; with link.arm = true, first
    /// wait for MAV_STATE_STANDBY and arm, and retry a refused start within link.boot_wait_s.
    #[arg(long)]
    pub start: bool,
    /// Give up when no autopilot heartbeat arrives within S seconds (default:
    /// link.heartbeat_wait_s).
    #[arg(long, value_name = "S")]
    pub wait: Option<f64>,
    /// Also write the mission as a QGC WPL 110 file (QGroundControl / Mission Planner).
    #[arg(long, value_name = "FILE")]
    pub save_wpl: Option<PathBuf>,
    /// Build (and with --save-wpl write) the mission without contacting the autopilot.
    #[arg(long)]
    pub dry_run: bool,
}

fn failed(code: u8, msg: impl std::fmt::Display) -> anyhow::Error {
    Failed {
        code,
        msg: msg.to_string(),
    }
    .into()
}

/// Run `bathyplan upload`.
pub fn run(args: Args, cfg: &Config) -> anyhow::Result<()> {
    let link = &cfg.link;
    let addr = link_address(args.link.as_deref(), link)?;
    let plan = PlanFile::read(&args.plan)?;
    let origin = match (args.origin, plan.origin) {
        (Some(o), _) => o,
        (None, Some([lat, lon])) => LatLon::new(lat, lon),
        (None, None) => anyhow::bail!(
            "{}: the plan has no origin; give --origin LAT,LON",
            args.plan.display()
        ),
    };
    let vertical = match (args.depth, args.altitude) {
        (Some(d), _) => Vertical::Depth(d),
        (_, Some(a)) => Vertical::Altitude(a),
        _ if link.altitude_m > 0.0 => Vertical::Altitude(link.altitude_m),
        _ => Vertical::Depth(link.depth_m),
    };
    let home_item = !args.no_home_item && (args.home_item || link.home_item);
    let opts = MissionOptions {
        vertical,
        home_item,
        acceptance_radius: link.acceptance_radius_m,
        surface_depth: link.surface_depth_m,
    };
    let mission = build(&plan, &LocalFrame::new(origin), &opts)
        .with_context(|| format!("{}", args.plan.display()))?;
    if let Some(p) = &args.save_wpl {
        std::fs::write(p, mission.to_qgc_wpl()).map_err(|e| crate::error::InputError::io(p, e))?;
    }
    if args.dry_run {
        println!(
            "mission built: {} items, {} dives (not uploaded)",
            mission.items.len(),
            plan.dives.len()
        );
        return Ok(());
    }
    let wait = args.wait.unwrap_or(link.heartbeat_wait_s);
    if !(wait.is_finite() && wait > 0.0) {
        anyhow::bail!("--wait: must be a positive number of seconds");
    }
    let (link_opts, rt) = link_runtime(link)?;
    // The session compares read-back items from 1 when item 0 is home.
    let session_cfg = crate::link::LinkConfig {
        home_item,
        ..link.clone()
    };
    let n = mission.items.len();
    let outcome = rt.block_on(async {
        let io = LinkIo::connect(addr.clone(), link_opts)
            .await
            .map_err(|e| failed(3, format!("{addr}: {e}")))?;
        let (commands, cmd_rx) = mpsc::channel(4);
        let (ev_tx, mut events) = mpsc::channel(64);
        let (state_tx, _state) = watch::channel(VehicleState::default());
        let (stop, stop_rx) = oneshot::channel::<()>();
        let session = run_session(io, &session_cfg, cmd_rx, ev_tx, state_tx, async {
            let _ = stop_rx.await;
        });
        let client = async {
            let found = tokio::time::timeout(Duration::from_secs_f64(wait), async {
                while let Some(ev) = events.recv().await {
                    if let SessionEvent::Peer(PeerEvent::Found {
                        system_id,
                        component_id,
                    }) = ev
                    {
                        return Some((system_id, component_id));
                    }
                }
                None
            });
            let Ok(Some((sys, comp))) = found.await else {
                return Err(failed(
                    3,
                    format!("{addr}: no heartbeat from the autopilot within {wait:.1} s"),
                ));
            };
            tracing::info!(sys, comp, items = n, "uploading");
            let (reply, outcome) = oneshot::channel();
            commands
                .send(SessionCommand::Upload {
                    items: mission.items.clone(),
                    verify: args.verify,
                    start: args.start,
                    reply,
                })
                .await
                .map_err(|_| failed(8, "link task ended"))?;
            // Ctrl-C drops the reply: the session cancels the transfer and tells the vehicle.
            tokio::select! {
                o = outcome => Ok(o.unwrap_or(Outcome::Failed(UploadError::Cancelled))),
                _ = tokio::signal::ctrl_c() => Ok(Outcome::Failed(UploadError::Cancelled)),
            }
        };
        let (r, (io, stats)) = tokio::join!(
            async {
                let r = client.await;
                let _ = stop.send(());
                r
            },
            session
        );
        let drops = io.drops();
        if drops.frames() > 0 || drops.garbage_bytes > 0 {
            tracing::info!(?drops, "link drops during the upload");
        }
        tracing::debug!(?stats, "link session");
        r
    })?;
    match outcome {
        Outcome::Accepted { verified, started } => {
            println!(
                "mission accepted: {n} items, {} dives{}{}",
                plan.dives.len(),
                if verified { ", verified" } else { "" },
                if started { ", started" } else { "" }
            );
            Ok(())
        }
        // The session answers an upload with an upload's outcome; say so if that ever breaks.
        Outcome::Downloaded(_) => Err(failed(8, "link task answered the upload with a read-back")),
        Outcome::Failed(e) => {
            let code = match e {
                UploadError::Rejected(_) => 4,
                UploadError::RetriesExhausted { .. } => 5,
                UploadError::VerifyMismatch(_) => 6,
                UploadError::StartRejected { .. }
                | UploadError::ArmRejected { .. }
                | UploadError::NotReady { .. } => 7,
                UploadError::Cancelled => 8,
            };
            Err(failed(code, e))
        }
    }
}

/// The link options from `[link]` and a single-threaded runtime to drive the link on: the
/// link commands only move bytes, so one thread is enough.
/// The autopilot's address: `--link` if given, else `link.address`.
pub(crate) fn link_address(
    flag: Option<&str>,
    link: &crate::link::LinkConfig,
) -> anyhow::Result<Address> {
    flag.unwrap_or(&link.address)
        .parse()
        .map_err(|e| anyhow::anyhow!("--link: {e}"))
}

pub(crate) fn link_runtime(
    link: &crate::link::LinkConfig,
) -> anyhow::Result<(LinkOptions, tokio::runtime::Runtime)> {
    let opts = LinkOptions::from_config(link)
        .map_err(|e| anyhow::anyhow!("link.signing_key_file: {e}"))?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    Ok((opts, rt))
}

//! `bathyplan monitor`: the vehicle's state once a second (and events as they happen) from
//! the autopilot link, heartbeating as the onboard computer: a printer on the link session
//! ([`run_session`]).

use std::time::Duration;

use tokio::sync::{mpsc, oneshot, watch};
use tokio::time::{sleep_until, Instant};

use crate::config::Config;
use crate::link::monitor::{MonitorEvent, VehicleState};
use crate::link::peer::PeerEvent;
use crate::link::session::{run_session, SessionCommand, SessionEvent};
use crate::link::transport::LinkIo;

/// `bathyplan monitor`'s arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Link address: serial:PATH:BAUD, udpout:HOST:PORT or tcpout:HOST:PORT (default:
    /// link.address).
    #[arg(long, value_name = "ADDR")]
    pub link: Option<String>,
    /// Stop after S seconds (default: run until interrupted).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Stop after N state lines.
    #[arg(long, value_name = "N")]
    pub count: Option<u64>,
    /// The plan being flown (as uploaded), so a dive is reported finished once the vehicle is
    /// back at the surface after its last item (link.surfaced_depth_m for link.surfaced_hold_s).
    #[arg(long, value_name = "PLAN.json")]
    pub plan: Option<std::path::PathBuf>,
    /// The plan was uploaded without a home item.
    #[arg(long, requires = "plan")]
    pub no_home_item: bool,
}

fn opt<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map(|v| v.to_string()).unwrap_or_else(|| "-".into())
}

/// One line of state.
pub fn state_line(t: f64, s: &VehicleState) -> String {
    format!(
        "t={t:.1}s autopilot={} armed={} mode={} lat={} lon={} depth={} heading={} wp={}/{} reached={} gps={} sats={} fixes={} dives_finished={}",
        if s.autopilot_alive { "alive" } else { "lost" },
        opt(s.armed.map(|a| if a { "yes" } else { "no" })),
        opt(s.mode_text()),
        opt(s.lat.map(|v| format!("{v:.7}"))),
        opt(s.lon.map(|v| format!("{v:.7}"))),
        opt(s.depth.map(|v| format!("{v:.2}"))),
        opt(s.heading.map(|v| format!("{v:.1}"))),
        opt(s.mission_current),
        opt(s.mission_total),
        opt(s.last_reached),
        opt(s.gps_fix_type.map(|f| format!("{f:?}").trim_start_matches("GPS_FIX_TYPE_").to_string())),
        opt(s.satellites),
        s.gps_fixes,
        s.dives_finished,
    )
}

/// Run `bathyplan monitor`.
pub fn run(args: Args, cfg: &Config) -> anyhow::Result<()> {
    let link = &cfg.link;
    let addr = crate::cli::upload::link_address(args.link.as_deref(), link)?;
    if let Some(d) = args.duration {
        if !(d.is_finite() && d >= 0.0) {
            anyhow::bail!("--duration: must be a non-negative number of seconds");
        }
    }
    // Seq layout only (home item, 3 items per dive): position and depth do not matter here.
    let mission = match &args.plan {
        Some(p) => {
            let plan = crate::plan::PlanFile::read(p)?;
            let opts = crate::link::mission::MissionOptions {
                vertical: crate::link::mission::Vertical::Depth(1.0),
                home_item: !args.no_home_item && link.home_item,
                acceptance_radius: link.acceptance_radius_m,
                surface_depth: link.surface_depth_m,
            };
            let frame = crate::geo::LocalFrame::new(crate::geo::LatLon::new(0.0, 0.0));
            Some(
                crate::link::mission::build(&plan, &frame, &opts)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?,
            )
        }
        None => None,
    };
    let (link_opts, rt) = crate::cli::upload::link_runtime(link)?;
    rt.block_on(async {
        let io = LinkIo::connect(addr.clone(), link_opts)
            .await
            .map_err(|e| crate::cli::Failed {
                code: 3,
                msg: format!("{addr}: {e}"),
            })?;
        let (commands, cmd_rx) = mpsc::channel(4);
        let (ev_tx, mut events) = mpsc::channel(256);
        let (state_tx, state) = watch::channel(VehicleState::default());
        let (stop, stop_rx) = oneshot::channel::<()>();
        let session = run_session(io, link, cmd_rx, ev_tx, state_tx, async {
            let _ = stop_rx.await;
        });
        let printer = async {
            if let Some(m) = mission {
                let _ = commands.send(SessionCommand::SetMission(m)).await;
            }
            let t0 = Instant::now();
            let end = args.duration.map(|d| t0 + Duration::from_secs_f64(d));
            let mut next_line = t0 + Duration::from_secs(1);
            let mut lines = 0u64;
            loop {
                tokio::select! {
                    ev = events.recv() => match ev {
                        // Single fixes are summarised (gained/lost events, count in the line).
                        Some(SessionEvent::Vehicle(MonitorEvent::GpsFix(_))) => {}
                        Some(ev) => println!("event: {}", event_text(&ev, &state.borrow())),
                        None => return,
                    },
                    _ = sleep_until(next_line) => {
                        next_line += Duration::from_secs(1);
                        println!("{}", state_line(t0.elapsed().as_secs_f64(), &state.borrow()));
                        lines += 1;
                        if args.count.is_some_and(|n| lines >= n) {
                            return;
                        }
                    }
                    _ = sleep_until(end.unwrap_or(t0)), if end.is_some() => return,
                    _ = tokio::signal::ctrl_c() => return,
                }
            }
        };
        let ((), (_io, stats)) = tokio::join!(
            async {
                printer.await;
                let _ = stop.send(());
            },
            session
        );
        if stats.telemetry_dropped > 0 {
            tracing::info!(
                dropped = stats.telemetry_dropped,
                "telemetry events not printed (output too slow)"
            );
        }
        Ok(())
    })
}

/// An event as the operator reads it.
pub fn event_text(ev: &SessionEvent, s: &VehicleState) -> String {
    match ev {
        SessionEvent::Peer(PeerEvent::Found { system_id, .. }) => {
            format!("autopilot found (system {system_id})")
        }
        SessionEvent::Peer(PeerEvent::Lost { system_id }) => {
            format!("autopilot lost (system {system_id})")
        }
        SessionEvent::Vehicle(MonitorEvent::Surfaced { dive, fix }) => format!(
            "surfaced, dive {} finished (depth {}, {})",
            dive + 1,
            opt(s.depth.map(|d| format!("{d:.2} m"))),
            match fix {
                Some(f) => format!("GPS fix {:.7},{:.7}", f.lat, f.lon),
                None => "no GPS fix yet".into(),
            }
        ),
        SessionEvent::Vehicle(MonitorEvent::ModeChanged(m)) => match s.mode_name_of(*m) {
            Some(n) => format!("mode {n} ({m})"),
            None => format!("mode {m}"),
        },
        SessionEvent::Vehicle(MonitorEvent::GpsFixGained(f)) => {
            format!("GPS fix gained {:.7},{:.7}", f.lat, f.lon)
        }
        SessionEvent::Vehicle(MonitorEvent::GpsFixLost) => "GPS fix lost".into(),
        SessionEvent::Vehicle(MonitorEvent::StatusText(sev, text)) => format!("{sev:?}: {text}"),
        SessionEvent::Vehicle(other) => format!("{other:?}"),
    }
}

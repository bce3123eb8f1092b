//! The live simulator: the pure [`Sim`] stepped on its own clock, paced against the wall clock
//! by `--speedup`, its streams written to pseudo-terminals, the autopilot fed from its port;
//! SIGINT/SIGTERM end it cleanly.

use std::fmt;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::Context;

use crate::grid::AscGrid;
use crate::lakebed::Lakebed;

use super::autopilot::Autopilot;
use super::clock::Pacer;
use super::engine::Sim;
use super::pty::Pty;
use super::truth::TruthWriter;
use super::Scenario;

/// How to run live.
#[derive(Debug, Clone)]
pub struct LiveOptions {
    /// Simulated time per wall time.
    pub speedup: f64,
    /// Stop after this many simulated seconds.
    pub duration: Option<f64>,
    /// Write the three device paths to this file (TOML, keys `sonar`, `dvl`, `autopilot`).
    pub ports_file: Option<PathBuf>,
    /// Write ground truth here: `bed.asc` and `trajectory.csv`.
    pub truth_dir: Option<PathBuf>,
    /// Fly this plan from the start, without waiting for an upload (the autopilot link still
    /// runs; an uploaded mission replaces it).
    pub plan: Option<crate::plan::PlanFile>,
}

/// The device paths of the three streams.
#[derive(Debug, Clone)]
pub struct Ports {
    /// The sidescan stream's device.
    pub sonar: PathBuf,
    /// The DVL stream's device.
    pub dvl: PathBuf,
    /// The autopilot (MAVLink) stream's device.
    pub autopilot: PathBuf,
}

impl Ports {
    /// The ports file: TOML with keys `sonar`, `dvl`, `autopilot`.
    pub fn to_toml(&self) -> String {
        let q = |p: &PathBuf| toml::Value::String(p.display().to_string()).to_string();
        format!(
            "# Pseudo-terminals of a running `bathyplan sim`.\nsonar = {}\ndvl = {}\nautopilot = {}\n",
            q(&self.sonar),
            q(&self.dvl),
            q(&self.autopilot)
        )
    }
}

/// What a run did, for its last line.
#[derive(Debug, Clone, Default)]
pub struct SimSummary {
    /// Simulated seconds of the run.
    pub simulated_s: f64,
    /// Wall seconds of the run.
    pub wall_s: f64,
    /// Per stream (sonar, dvl, autopilot): bytes written.
    pub written: [u64; 3],
    /// Per stream (sonar, dvl, autopilot): records dropped on a full line.
    pub dropped: [u64; 3],
    /// The autopilot's one-line summary.
    pub autopilot: String,
}

impl fmt::Display for SimSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "simulated {:.1} s in {:.1} s; bytes written sonar {} dvl {} autopilot {}; records dropped (port not read) sonar {} dvl {} autopilot {}; {}",
            self.simulated_s,
            self.wall_s,
            self.written[0],
            self.written[1],
            self.written[2],
            self.dropped[0],
            self.dropped[1],
            self.dropped[2],
            self.autopilot
        )
    }
}

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    STOP.store(true, Ordering::SeqCst);
}

fn install_signal_handlers() {
    // SAFETY: the handler only stores to an atomic.
    unsafe {
        let h = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
        libc::signal(libc::SIGINT, h);
        libc::signal(libc::SIGTERM, h);
    }
}

/// Run until stopped (signal) or `duration` simulated seconds. `announce` is told the port
/// paths once they exist.
pub fn run_live(
    scenario: Scenario,
    bed: Lakebed,
    bed_grid: &AscGrid,
    opts: LiveOptions,
    announce: impl FnOnce(&Ports),
) -> anyhow::Result<SimSummary> {
    let mut sonar = Pty::open().context("opening the sonar pseudo-terminal")?;
    let mut dvl = Pty::open().context("opening the DVL pseudo-terminal")?;
    let mut ap_port = Pty::open().context("opening the autopilot pseudo-terminal")?;
    let ports = Ports {
        sonar: sonar.path().to_path_buf(),
        dvl: dvl.path().to_path_buf(),
        autopilot: ap_port.path().to_path_buf(),
    };
    if let Some(f) = &opts.ports_file {
        std::fs::write(f, ports.to_toml()).with_context(|| format!("writing {}", f.display()))?;
    }
    let mut truth = match &opts.truth_dir {
        Some(d) => Some(TruthWriter::create(d, bed_grid)?),
        None => None,
    };
    let mut sim = match &opts.plan {
        Some(p) => Sim::flying(scenario.clone(), bed, p),
        None => {
            let start = scenario.vehicle.start.unwrap_or([0.0, 0.0]);
            Sim::new(scenario.clone(), bed, start[0], start[1])
        }
    };
    let mut ap = Autopilot::new(&scenario, opts.speedup);
    // Handlers first, so a signal right after the ports are announced ends the run cleanly.
    STOP.store(false, Ordering::SeqCst);
    install_signal_handlers();
    announce(&ports);
    tracing::info!(speedup = opts.speedup, "simulator running");

    let pacer = Pacer::new(opts.speedup);
    let wall0 = Instant::now();
    let limit_us = opts.duration.map(|d| (d * 1e6) as u64);
    let mut inbox = Vec::new();
    let mut last_flush = 0.0;
    while !STOP.load(Ordering::SeqCst) {
        let sim_s = sim.elapsed();
        if limit_us.is_some_and(|l| (sim_s * 1e6) as u64 >= l) {
            break;
        }
        if let Some(w) = pacer.wait(sim_s, wall0.elapsed()) {
            std::thread::sleep(w);
            continue;
        }
        inbox.clear();
        ap_port.read_available(&mut inbox)?;
        ap.receive(&inbox, &mut sim);
        let out = sim.step();
        sonar.send(&out.sonar);
        dvl.send(&out.dvl);
        for frame in ap.poll(&mut sim, &out.events) {
            ap_port.send(&frame);
        }
        for p in [&mut sonar, &mut dvl, &mut ap_port] {
            p.flush()?;
        }
        if let Some(t) = &mut truth {
            t.append(&out.truth)?;
            if sim_s - last_flush >= 1.0 {
                t.flush()?;
                last_flush = sim_s;
            }
        }
    }
    // Let the last bytes out while a reader takes them (closing the line would discard what
    // the kernel still holds); give up after a second without progress (nobody reads). The
    // kernel's count lags a write, so "all taken" must hold for a moment.
    let pending = |a: &Pty, b: &Pty, c: &Pty| a.pending() + b.pending() + c.pending();
    let mut last_progress = Instant::now();
    let mut empty_since: Option<Instant> = None;
    let mut before = usize::MAX;
    while last_progress.elapsed() < Duration::from_secs(1) {
        for p in [&mut sonar, &mut dvl, &mut ap_port] {
            p.flush()?;
        }
        let now = pending(&sonar, &dvl, &ap_port);
        if now == 0 {
            let since = *empty_since.get_or_insert_with(Instant::now);
            if since.elapsed() >= Duration::from_millis(50) {
                break;
            }
        } else {
            empty_since = None;
        }
        if now < before {
            last_progress = Instant::now();
        }
        before = now;
        std::thread::sleep(Duration::from_millis(5));
    }
    if let Some(t) = &mut truth {
        t.flush()?;
    }
    let s = SimSummary {
        simulated_s: sim.elapsed(),
        wall_s: wall0.elapsed().as_secs_f64(),
        written: [
            sonar.written_bytes,
            dvl.written_bytes,
            ap_port.written_bytes,
        ],
        dropped: [
            sonar.dropped_records,
            dvl.dropped_records,
            ap_port.dropped_records,
        ],
        autopilot: ap.summary(),
    };
    tracing::info!(%s, "simulator stopped");
    Ok(s)
}

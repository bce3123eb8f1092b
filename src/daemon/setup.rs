//! From the config file and the command line to a checked daemon set-up: every error here
//! names the key or the path, and nothing has been written yet.

use std::path::{Path, PathBuf};

use crate::config::Config;
use crate::error::InputError;
use crate::geo::{LatLon, LocalFrame};
use crate::grid::Grid;
use crate::link::transport::Address;
use crate::mission::{initial_lines, PortsFile};
use crate::plan::{Dive, PlanFile};

/// What `bathyplan run` was asked.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The ports file `bathyplan sim --ports` writes (overrides `[ports]` and the autopilot
    /// path in `link.address`).
    pub ports: Option<PathBuf>,
    /// The state directory.
    pub state: PathBuf,
    /// The survey origin, overriding `[mission]`'s.
    pub origin: Option<LatLon>,
    /// Exit once the mission is over.
    pub exit_when_done: bool,
}

/// Why the daemon could not start (or stopped on an error).
#[derive(Debug, thiserror::Error)]
pub enum DaemonError {
    /// An invalid configuration.
    #[error("{0}")]
    Config(String),
    /// An unreadable or invalid input file.
    #[error(transparent)]
    Input(#[from] InputError),
    /// A port could not be opened.
    #[error("{path}: cannot open the {what} port: {error}")]
    Port {
        /// Which port (`sonar`, `dvl`).
        what: &'static str,
        /// Device path.
        path: String,
        /// The error.
        error: String,
    },
    /// The link could not be opened.
    #[error("{0}")]
    Link(String),
}

impl DaemonError {
    /// The process exit code: 2 for bad input, 3 for an unreachable autopilot link.
    pub fn exit_code(&self) -> u8 {
        match self {
            DaemonError::Link(_) => 3,
            _ => 2,
        }
    }
}

/// A checked set-up.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The configuration, checked.
    pub cfg: Config,
    /// The survey origin.
    pub origin: LatLon,
    /// The local frame around it.
    pub frame: LocalFrame,
    /// The map grid over the mission bounds.
    pub grid: Grid,
    /// The initial survey's dives.
    pub initial: Vec<Dive>,
    /// Sidescan port: device path and baud rate.
    pub sonar: (String, u32),
    /// DVL port: device path and baud rate.
    pub dvl: (String, u32),
    /// The autopilot link's address.
    pub link: Address,
    /// The state directory.
    pub state: PathBuf,
    /// Exit once the mission is over.
    pub exit_when_done: bool,
}

fn read_ports_file(path: &Path) -> Result<PortsFile, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, e))?;
    toml::from_str(&text).map_err(|e| {
        let line = e.span().map_or(0, |s| {
            text.as_bytes()[..s.start.min(text.len())]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
                + 1
        });
        InputError::parse(path, line, e.message().trim().replace('\n', "; "))
    })
}

/// Check everything that can be checked before a port is opened or a file written.
pub fn prepare(cfg: Config, opts: &RunOptions) -> Result<Prepared, DaemonError> {
    let m = &cfg.mission;
    let origin = match (opts.origin, m.origin) {
        (Some(o), _) => o,
        (None, Some([lat, lon])) => LatLon::new(lat, lon),
        (None, None) => {
            return Err(DaemonError::Config(
                "mission.origin: not set; set it in the config or give --origin LAT,LON".into(),
            ))
        }
    };
    let [x0, y0, x1, y1] = m.bounds;
    let grid = Grid::new(x0, y0, x1, y1, cfg.map.resolution)
        .map_err(|e| DaemonError::Config(format!("mission.bounds with map.resolution: {e}")))?;
    let initial = match &m.initial_plan {
        Some(p) => {
            let plan = PlanFile::read(p)?;
            if plan.dives.is_empty() {
                return Err(DaemonError::Config(format!(
                    "mission.initial_plan: {} has no dives",
                    p.display()
                )));
            }
            plan.dives
                .iter()
                .map(|d| Dive::new(d.start, d.end))
                .collect()
        }
        None => initial_lines(m.bounds, m.initial_dives, cfg.plan.dive_length),
    };
    let mut sonar = (cfg.ports.sonar.clone(), cfg.ports.sonar_baud);
    let mut dvl = (cfg.ports.dvl.clone(), cfg.ports.dvl_baud);
    let mut link = Address::parse(&cfg.link.address)
        .map_err(|e| DaemonError::Config(format!("link.address: {e}")))?;
    if let Some(p) = &opts.ports {
        let f = read_ports_file(p)?;
        if let Some(s) = f.sonar {
            sonar.0 = s;
        }
        if let Some(d) = f.dvl {
            dvl.0 = d;
        }
        if let Some(a) = f.autopilot {
            let baud = match &link {
                Address::Serial { baud, .. } => *baud,
                _ => 115_200,
            };
            link = Address::Serial { path: a, baud };
        }
    }
    Ok(Prepared {
        frame: LocalFrame::new(origin),
        origin,
        grid,
        initial,
        sonar,
        dvl,
        link,
        state: opts.state.clone(),
        exit_when_done: opts.exit_when_done,
        cfg,
    })
}

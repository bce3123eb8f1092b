//! # bathyplan — adaptive bathymetric survey planning for a sidescan AUV
//!
//! bathyplan runs on the companion computer of a propeller-driven AUV (a YSI EcoMapper with
//! sidescan sonar and DVL). Between dives it turns what the vehicle saw into a depth map that
//! knows its own uncertainty, and chooses the next dives to shrink that uncertainty fastest.
//!
//! ## Bird's-eye view
//! ```text
//!  sonar port ──► sonar::{xtf,s81} ──► Ping ──────┐
//!                                                ├─► sonar::recon (shape-from-shading) ──► DepthPoint ──► gp::DepthMap
//!  DVL port   ──► nav::{pd0,wrz}   ──► DvlRecord ─┘      (georeferenced by nav::track)                        │
//!                                                                                                             ▼
//!  autopilot ◄── link::upload ◄── link::mission (dives → items) ◄── plan (Algorithm 1) ◄──────────────────────┘
//!    port    ──► link::monitor (heartbeat, mission progress, surfaced?)
//! ```
//! Everything left of the arrows into `gp` streams; everything from `gp` rightwards runs when
//! the vehicle is at the surface between dives, or on demand from the command line. [`sim`]
//! plays the vehicle on pseudo-terminals, so the same path runs against it.
//!
//! ## Code map
//! - [`geo`]: WGS84 ⇄ local ENU metres around a survey origin.
//! - [`error`]: input errors that name file, line and key; [`jsonfile`]: reading and writing
//!   the JSON files (plans, hyperparameters) with such errors.
//! - [`csvtext`]: the numeric CSV reader behind the points and map formats.
//! - [`points`]: the depth point type and the points CSV format.
//! - [`grid`]: regular grids, the map CSV and ESRI ASCII grid formats.
//! - [`lakebed`]: synthetic and gridded lakebeds (ground truth for the example and simulator).
//! - [`terrain`]: seeded procedural beds of varied roughness (the reconstruction test set).
//! - [`gp`]: Gaussian-process depth map (kernel, exact GP, hyperparameter learning, binning,
//!   the inducing grid the map uses by default, the local approximation it falls back to on
//!   very large maps, `DepthMap`, the built-in example).
//! - [`plan`]: dive planner (footprints, candidates, objectives, greedy, refinement,
//!   ordering, baselines, the plan JSON and its QGC / WPL / GeoJSON exports).
//! - [`sonar`]: the [`sonar::Ping`] type, decoders [`sonar::xtf`] and [`sonar::s81`] (with
//!   the one `.81S` encoder), and [`sonar::recon`], shape-from-shading to depth points.
//! - [`nav`]: DVL records, decoders [`nav::pd0`] and [`nav::wrz`], and [`nav::track`]
//!   (dead reckoning, GPS fixes, pose interpolation).
//! - [`fusion`]: sonar + DVL + GPS → depth points as a stream ([`fusion::DepthStream`]), one
//!   path for `recon`, the daemon and replay; [`fusion::logs`] runs it over whole logs.
//! - [`stream`]: the sans-IO decoder framework (push bytes, pull records, drop counts).
//! - [`link`]: the MAVLink side — [`link::dialect`] (generated), [`link::codec`] (framing,
//!   signing), [`link::peer`] (heartbeats), [`link::mission`] (dives → items),
//!   [`link::upload`] (the upload state machine), [`link::monitor`], [`link::approval`]
//!   (operator approval of a plan), [`link::transport`] (serial/UDP/TCP, reopening) and
//!   [`link::session`] (the one task that runs the machines, [`link::machine`]'s shape, on a port).
//! - [`sim`]: the simulator — [`sim::scenario`], [`sim::vehicle`], [`sim::autopilot`],
//!   [`sim::sonar_model`] and [`sim::dvl_model`] (its own forward models), [`sim::s81`],
//!   [`sim::engine`] (one simulated clock), [`sim::truth`], and the live shell
//!   [`sim::run`] / [`sim::pty`] / [`sim::clock`].
//! - [`experiment`]: the paper's §4.2 and §4.3 experiments run through the whole pipeline
//!   (simulated sonar → reconstruction → map → plan, and an oracle arm).
//! - [`report`]: figures (PNG heatmaps, tracks, line charts) and self-contained HTML reports.
//! - [`formats`]: the sensor wire formats by name (`81s`/`xtf`, `pd0`/`wrz`) and their decoders.
//! - [`serial`]: serial ports and ptys opened non-blocking for tokio (link and sensors).
//! - [`policy`]: the adaptivity policy — decision points and keep/re-plan from figures.
//! - [`mission`]: `[mission]`/`[ports]`, the initial survey, and the pure mission state
//!   machine ([`mission::machine`]).
//! - [`daemon`]: `bathyplan run` — sensor readers, link session, worker thread, event loop,
//!   state directory, systemd notify/watchdog; the intake ([`daemon::intake`]) through which
//!   everything reaches the worker in journal order; recovery from the journal on restart
//!   ([`daemon::recovery`]) and `bathyplan replay` of a journal ([`daemon::replay`]) or a
//!   simulator recording ([`daemon::replay_record`]), all through the same decoders and
//!   worker as the live run.
//! - [`demo`]: `bathyplan demo` — a whole mission (simulator + daemon) compared with the
//!   lawnmower and overlap patterns, its report and summary.
//! - [`journal`]: the CRC-framed append-only journal of port bytes and daemon events.
//! - [`experiment`], [`report`]: the paper's experiments through the pipeline, and figures.
//! - [`config`]: the TOML configuration file, validated on load.
//! - [`cli`]: one module per subcommand; `main.rs` only parses and dispatches.
//!
//! ## Invariants
//! - The numerical core (`gp`, `plan`, `sonar::recon`, `fusion`, `nav`, `policy`, the
//!   decoders and the state machines in `link` and `mission`) touches no clock, port or
//!   thread: time and bytes are arguments. Two exceptions, stated: `DepthMap::refresh` may
//!   spread its tile solves over `map.threads` scoped threads (joined before it returns;
//!   `map.threads = 1` turns it off), and the plan/hyperparameter/grid file formats keep
//!   their `read`/`write` helpers beside their types. Only `cli`, `daemon`, `sim`, `journal`
//!   and the transports run tasks and threads of their own.
//! - The daemon's async runtime never computes: reconstruction, map, learning and planning
//!   run on its worker thread; one event loop owns the mission state.
//! - Decoders are sans-IO: push bytes, pull records; they never panic on input and count
//!   every byte they drop, by reason.
//! - Every random process takes an explicit seed: same inputs and seed give the same map and
//!   the same plan, bit for bit.
//! - Conventions: local frame ENU (x east, y north, metres); depth positive down in metres;
//!   heading degrees clockwise from true north in `[0, 360)`; record time `u64` microseconds
//!   since the Unix epoch, `f64` seconds inside maths; variance is of the latent depth (no
//!   observation noise), m².

#![warn(missing_docs)]
pub mod cli;
pub mod config;
pub mod csvtext;
pub mod daemon;
pub mod demo;
pub mod error;
pub mod experiment;
pub mod formats;
pub mod fusion;
pub mod geo;
pub mod gp;
pub mod grid;
pub mod journal;
pub mod jsonfile;
pub mod lakebed;
pub mod link;
pub mod mission;
pub mod nav;
pub mod plan;
pub mod points;
pub mod policy;
pub mod report;
pub mod serial;
pub mod sim;
pub mod sonar;
pub mod stream;
pub mod terrain;
pub(crate) mod validate;

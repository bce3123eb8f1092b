//! Command-line front end: one module per subcommand, each with its clap `Args` and a `run`.
//! Only this module (and `sim`/transports) print or touch files; errors become one line on
//! stderr and exit status 2 (input errors) or a [`Failed`] code.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::config::Config;

pub mod decode;
pub mod demo;
pub mod evaluate;
pub mod experiment;
pub mod map;
pub mod monitor;
pub mod plan;
pub mod recon;
pub mod replay;
pub mod run;
pub mod sim;
pub mod upload;

/// A failure that is not bad input (a link that timed out, a NACK): its own exit code.
#[derive(Debug, thiserror::Error)]
#[error("{msg}")]
pub struct Failed {
    /// Process exit code.
    pub code: u8,
    /// What failed, for stderr.
    pub msg: String,
}

#[derive(Debug, Parser)]
#[command(
    name = "bathyplan",
    version,
    about = "Adaptive bathymetric survey planning for a sidescan AUV"
)]
pub(crate) struct Cli {
    /// Configuration file (TOML); without it the built-in defaults apply
    /// (documented in config/bathyplan.toml).
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// More log output on stderr (-v info, -vv debug); RUST_LOG overrides.
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
#[allow(clippy::large_enum_variant)] // parsed once; boxing buys nothing
/// The subcommands, one module each.
pub enum Command {
    /// Start here: a whole adaptive mission (simulator + onboard daemon) on the paper-like
    /// lakebed, compared with the lawnmower; writes DIR/report.html and a five-line summary.
    Demo(demo::Args),
    /// Build a Gaussian-process depth map (mean and variance on a grid) from depth points.
    Map(map::Args),
    /// Choose the next dives that reduce the map's variance most, within a budget.
    Plan(plan::Args),
    /// Predicted variance before and after a plan, under the planner's model.
    Evaluate(evaluate::Args),
    /// Reconstruct georeferenced depth points from sidescan (and DVL) logs.
    Recon(recon::Args),
    /// Dump a sonar or DVL stream as one CSV row per record, with drop counts.
    Decode(decode::Args),
    /// Upload a plan to the autopilot over MAVLink (optionally verify and start it).
    Upload(upload::Args),
    /// Print the vehicle's state once a second.
    Monitor(monitor::Args),
    /// Simulated EcoMapper on pseudo-terminals (or offline recording of a plan).
    Sim(sim::Args),
    /// Reproduce the paper's experiments (§4.2 dives, §4.3 replan) through the whole pipeline.
    Experiment(experiment::Args),
    /// The onboard daemon: map while diving, decide and re-plan at each surfacing, upload.
    Run(run::Args),
    /// Run a `bathyplan run` journal through the same pipeline again (its config or another).
    Replay(replay::Args),
}

/// Entry point for `main.rs`.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    init_logging(cli.verbose);
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let code = e.downcast_ref::<Failed>().map(|f| f.code).unwrap_or(2);
            ExitCode::from(code)
        }
    }
}

fn init_logging(verbose: u8) {
    use tracing_subscriber::EnvFilter;
    let default = match verbose {
        0 => "warn",
        1 => "info",
        _ => "debug",
    };
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new(default));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .try_init();
}

/// Load `--config` or the defaults.
pub fn load_config(path: Option<&PathBuf>) -> anyhow::Result<Config> {
    Ok(match path {
        Some(p) => Config::load(p)?,
        None => Config::default(),
    })
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let cfg = load_config(cli.config.as_ref())?;
    let config_given = cli.config.is_some();
    match cli.command {
        Command::Demo(a) => demo::run(a, &cfg),
        Command::Map(a) => map::run(a, &cfg),
        Command::Plan(a) => plan::run(a, &cfg),
        Command::Evaluate(a) => evaluate::run(a, &cfg),
        Command::Recon(a) => recon::run(a, &cfg),
        Command::Decode(a) => decode::run(a, &cfg),
        Command::Upload(a) => upload::run(a, &cfg),
        Command::Monitor(a) => monitor::run(a, &cfg),
        Command::Sim(a) => sim::run(a, &cfg),
        Command::Experiment(a) => experiment::run(a, &cfg),
        Command::Run(a) => run::run(a, &cfg),
        Command::Replay(a) => replay::run(a, config_given.then_some(cfg)),
    }
}

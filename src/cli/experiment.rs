//! `bathyplan experiment dives|replan`: the paper's §4.2 and §4.3 on one lakebed, through the
//! simulator, the reconstruction, the map and the planner; writes `metrics.json`, PNG figures,
//! `report.md` and `report.html` to `--out`.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{anyhow, bail, Context};

use crate::config::Config;
use crate::experiment::{self, summary, DepthSource, ExperimentSettings, Kind, Site};
use crate::grid::AscGrid;
use crate::lakebed::Lakebed;

/// Which of the paper's experiments to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// §4.2: three evenly spaced initial dives, then three by each strategy (variance,
    /// overlap, lawnmower) and the exhaustive pattern; with ablations.
    Dives,
    /// §4.3: six of twenty pre-run crisscross dives with 0, 1, 2 re-planning cycles and the
    /// selective policy.
    Replan,
}

/// `bathyplan experiment`'s arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Which experiment.
    #[arg(value_enum)]
    pub which: Which,
    /// Lakebed: an ESRI ASCII grid of depth, or a built-in bed's name (flat, slope, bump,
    /// ridge, paper-site: 100 m × 50 m from the origin).
    #[arg(long, value_name = "F.asc|NAME")]
    pub lakebed: String,
    /// Run seeds 1..=N.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub seeds: u64,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Dive length of `dives`, m (`replan` dives span the square).
    #[arg(long, value_name = "L")]
    pub dive_length: Option<f64>,
    /// Ground range seen on each side, m: the planner's swath, the reconstruction's cut-off
    /// and the oracle's footprint.
    #[arg(long, value_name = "MIN,MAX")]
    pub swath: Option<String>,
    /// Depth sources to run (comma-separated): sonar, oracle.
    #[arg(long, value_name = "LIST", default_value = "sonar,oracle")]
    pub sources: String,
    /// Skip the ablations of `dives` (augmented kernel, exact objective, α).
    #[arg(long)]
    pub no_ablations: bool,
    /// `selective` re-plans when a fresh plan predicts this fraction more reduction (default
    /// `policy.selective_gain`).
    #[arg(long, value_name = "F")]
    pub threshold: Option<f64>,
}

fn site(spec: &str, cfg: &Config) -> anyhow::Result<Site> {
    let res = cfg.map.resolution;
    if let Some(s) = Site::built_in(spec, res) {
        return s.map_err(|m| anyhow!("--lakebed {spec}: {m}"));
    }
    let path = PathBuf::from(spec);
    if !path.exists() {
        bail!(
            "--lakebed {spec}: no such file, and not a built-in bed ({})",
            Lakebed::BUILT_IN.join(", ")
        );
    }
    let asc = AscGrid::read(&path)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| spec.to_string());
    Site::from_asc(&name, asc, res).map_err(|m| anyhow!("{}: {m}", path.display()))
}

fn settings(args: &Args, cfg: &Config) -> anyhow::Result<ExperimentSettings> {
    let mut s = ExperimentSettings {
        seeds: args.seeds,
        ablations: !args.no_ablations,
        ..ExperimentSettings::default()
    };
    if let Some(l) = args.dive_length {
        s.dive_length = l;
    }
    if let Some(w) = &args.swath {
        let v: Vec<f64> = w
            .split(',')
            .map(|t| t.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| anyhow!("--swath {w}: expected MIN,MAX in metres"))?;
        let [a, b] = v[..] else {
            bail!("--swath {w}: expected MIN,MAX in metres");
        };
        s.swath = [a, b];
    }
    s.sources = args
        .sources
        .split(',')
        .map(|t| t.trim().parse::<DepthSource>())
        .collect::<Result<_, _>>()
        .map_err(|m| anyhow!("--sources {}: {m}", args.sources))?;
    s.selective_threshold = args.threshold.unwrap_or(cfg.policy.selective_gain);
    s.validate().map_err(|m| anyhow!("{m}"))?;
    Ok(s)
}

/// Run `bathyplan experiment`.
pub fn run(args: Args, cfg: &Config) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let site = site(&args.lakebed, cfg)?;
    let settings = settings(&args, cfg)?;
    let kind = match args.which {
        Which::Dives => Kind::Dives,
        Which::Replan => Kind::Replan,
    };
    let outcome = experiment::run(kind, &site, cfg, &settings)?;
    let secs = t0.elapsed().as_secs_f64();
    let files = summary::files(kind, &site, &settings, &outcome, secs)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    for f in &files {
        let p = args.out.join(&f.name);
        std::fs::write(&p, &f.bytes).with_context(|| format!("writing {}", p.display()))?;
    }
    println!(
        "experiment {} on {}: {} runs over {} seed(s) in {secs:.1} s; wrote {} files to {}",
        kind.name(),
        site.name,
        outcome.metrics.runs.len() + outcome.metrics.ablations.len(),
        settings.seeds,
        files.len(),
        args.out.display()
    );
    for line in table_lines(&outcome.metrics, &settings.sources) {
        println!("{line}");
    }
    Ok(())
}

/// One line per source and strategy: final total variance and RMSE, mean over seeds.
fn table_lines(m: &experiment::Metrics, sources: &[DepthSource]) -> Vec<String> {
    let mut out = Vec::new();
    for &src in sources {
        for s in m.strategies() {
            let f = m.finals(&s, src);
            if f.is_empty() {
                continue;
            }
            let tv: Vec<f64> = f.iter().map(|d| d.total_variance).collect();
            let rm: Vec<f64> = f.iter().map(|d| d.rmse).collect();
            let (tv, _, _) = experiment::metrics::spread(&tv);
            let (rm, _, _) = experiment::metrics::spread(&rm);
            out.push(format!(
                "  {:<6} {:<10} {:>2} dives: total variance {tv:10.1} m⁴, RMSE {rm:.3} m",
                src.name(),
                s,
                f[0].n
            ));
        }
    }
    out
}

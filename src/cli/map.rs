//! `bathyplan map`: a Gaussian-process depth map (mean and latent variance per cell) from a
//! points CSV, or from the built-in example survey when `--points` is not given.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail};

use crate::config::Config;
use crate::gp::build::{build_map, BuiltMap, MapRequest};
use crate::gp::example::example_points;
use crate::gp::Hyper;
use crate::grid::{AscGrid, Grid, GridMap};
use crate::points::{read_points_csv, DepthPoint};

/// `bathyplan map`'s arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Points CSV (`x,y,depth`, optional `noise_var`); without it, the built-in example: the
    /// paper-like 100 m × 50 m site surveyed by three sonar tracks.
    #[arg(long, value_name = "P.csv")]
    pub points: Option<PathBuf>,
    /// Map bounds in local metres; default: the example's 0,0,100,50, or the points'
    /// bounding box.
    #[arg(long, value_name = "XMIN,YMIN,XMAX,YMAX", allow_hyphen_values = true)]
    pub bounds: Option<String>,
    /// Cell side in metres (default `map.resolution`).
    #[arg(long, value_name = "R", allow_hyphen_values = true)]
    pub resolution: Option<f64>,
    /// Points per local neighbourhood (default `map.neighbours`).
    #[arg(long, value_name = "K", conflicts_with = "exact")]
    pub neighbours: Option<usize>,
    /// Exact GP on all points: no neighbourhoods, no binning (O(n³); at most
    /// `map.exact_max_points` points).
    #[arg(long)]
    pub exact: bool,
    /// Fixed hyperparameters (JSON); without it they are learned from the points.
    #[arg(long, value_name = "H.json")]
    pub hyper: Option<PathBuf>,
    /// Write the hyperparameters used (learned or fixed) as JSON.
    #[arg(long, value_name = "H.json")]
    pub hyper_out: Option<PathBuf>,
    /// Augmented inputs (x, y, z̄): rough terrain gets more variance than flat.
    #[arg(long)]
    pub augmented: bool,
    /// Seed of learning's subsample and restarts, and of the example survey.
    #[arg(long, value_name = "S")]
    pub seed: Option<u64>,
    /// Map CSV to write (`x,y,depth,variance`).
    #[arg(long, value_name = "MAP.csv")]
    pub out: PathBuf,
    /// Also write `PREFIX_depth.asc` and `PREFIX_variance.asc` (ESRI ASCII grids).
    #[arg(long, value_name = "PREFIX")]
    pub asc: Option<String>,
}

/// Run `bathyplan map`.
pub fn run(args: Args, cfg: &Config) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let mut mc = cfg.map.clone();
    if let Some(k) = args.neighbours {
        mc.neighbours = k;
        mc.validate()
            .map_err(|m| anyhow!("--neighbours {k}: {m}"))?;
    }
    let seed = args.seed.unwrap_or(mc.seed);
    let res = args.resolution.unwrap_or(mc.resolution);
    let (points, source) = match &args.points {
        Some(p) => (read_points_csv(p)?, p.display().to_string()),
        None => (example_points(seed), "built-in example".to_string()),
    };
    let grid = match (&args.bounds, &args.points) {
        (Some(b), _) => Grid::parse_bounds(b, res)
            .map_err(|m| anyhow!("--bounds {b} --resolution {res}: {m}"))?,
        (None, None) => {
            Grid::new(0.0, 0.0, 100.0, 50.0, res).map_err(|m| anyhow!("--resolution {res}: {m}"))?
        }
        (None, Some(_)) => bounding_grid(&points, res)?,
    };
    let fixed = match &args.hyper {
        Some(p) => Some(Hyper::read_json(p)?),
        None => None,
    };
    let augmented = args.augmented || mc.augmented || fixed.as_ref().is_some_and(|h| h.dim() == 3);
    if let (Some(h), Some(p)) = (&fixed, &args.hyper) {
        if augmented && h.dim() != 3 {
            bail!(
                "{}: --augmented needs three length scales [lx, ly, lz], the file has {}",
                p.display(),
                h.dim()
            );
        }
    }
    if args.exact && points.len() > mc.exact_max_points {
        bail!(
            "--exact with {} points: more than map.exact_max_points = {} (O(n³)); drop --exact to use the local approximation",
            points.len(),
            mc.exact_max_points
        );
    }

    let req = MapRequest {
        fixed,
        augmented,
        exact: args.exact,
        seed,
    };
    let BuiltMap { map, hyper, bins } = build_map(&points, grid, &req, &mc)?;
    map.write_csv(&args.out)?;
    if let Some(prefix) = &args.asc {
        write_asc(&map, prefix)?;
    }
    if let Some(p) = &args.hyper_out {
        hyper.write_json(p)?;
    }
    let ls: Vec<String> = hyper
        .length_scales
        .iter()
        .map(|l| format!("{l:.2}"))
        .collect();
    println!(
        "map: {} cells ({} × {} at {} m), {} points from {source}{}, σf {:.3} m, σn {:.3} m, ℓ [{}] m, total variance {:.4} m⁴, {:.2} s → {}",
        grid.len(),
        grid.nx,
        grid.ny,
        grid.res,
        points.len(),
        bins.map(|b| format!(" in {b} bins")).unwrap_or_else(|| " (exact)".into()),
        hyper.signal_std,
        hyper.noise_std,
        ls.join(", "),
        map.total_variance(),
        t0.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}

/// The points' bounding box, rounded out to whole cells.
fn bounding_grid(points: &[DepthPoint], res: f64) -> anyhow::Result<Grid> {
    if !(res.is_finite() && res > 0.0) {
        bail!("--resolution {res}: must be a positive number");
    }
    Grid::covering(points.iter().map(|p| (p.x, p.y)), res)
        .map_err(|m| anyhow!("bounds of the points: {m}"))
}

/// Write the map's depth and variance as ESRI ASCII grids `PREFIX_depth.asc`, `PREFIX_variance.asc`.
fn write_asc(map: &GridMap, prefix: &str) -> anyhow::Result<()> {
    for (name, v) in [("depth", &map.depth), ("variance", &map.variance)] {
        let path = format!("{prefix}_{name}.asc");
        AscGrid {
            grid: map.grid,
            values: v.iter().map(|&x| Some(x)).collect(),
        }
        .write(Path::new(&path))?;
    }
    Ok(())
}

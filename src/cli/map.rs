//! `bathyplan map`: a Gaussian-process depth map (mean and latent variance per cell) from a
//! points CSV, or from the built-in example survey when `--points` is not given.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail, Context};

use crate::config::Config;
use crate::gp::example::example_points;
use crate::gp::learn::{learn, LearnOptions};
use crate::gp::{DepthMap, ExactGp, Hyper, MapConfig, TrainingSet};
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

    let (map, hyper, bins) = if args.exact {
        let (m, h) = exact_map(&points, grid, fixed, augmented, &mc, seed)?;
        (m, h, None)
    } else {
        let (m, h) = local_map(&points, grid, fixed, augmented, &mc, seed)?;
        let b = m.bins().len();
        (m.map().clone(), h, Some(b))
    };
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
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in points {
        x0 = x0.min(p.x);
        y0 = y0.min(p.y);
        x1 = x1.max(p.x);
        y1 = y1.max(p.y);
    }
    let lo = |v: f64| (v / res).floor() * res;
    let hi = |v: f64| ((v / res).floor() + 1.0) * res;
    Grid::new(lo(x0), lo(y0), hi(x1), hi(y1), res).map_err(|m| anyhow!("bounds of the points: {m}"))
}

/// Learn plain hyperparameters (and augmented ones when asked, with z̄ from `zbar_model`):
/// the hyperparameters to map with, and the plain ones when those are augmented.
fn learn_hyper(
    points: &[DepthPoint],
    mc: &MapConfig,
    seed: u64,
    augmented: bool,
    zbar_model: impl FnOnce(&Hyper) -> anyhow::Result<Box<dyn Fn(f64, f64) -> f64>>,
) -> anyhow::Result<(Hyper, Option<Hyper>)> {
    let data = TrainingSet::from_points(points);
    let plain = learn(&data, &LearnOptions::plain(mc, seed)).context("learning hyperparameters")?;
    if !augmented {
        return Ok((plain, None));
    }
    let z = zbar_model(&plain)?;
    let mut aug = data;
    for p in aug.inputs.iter_mut() {
        p[2] = z(p[0], p[1]);
    }
    let h = learn(&aug, &LearnOptions::augmented(mc, seed, &plain))
        .context("learning augmented hyperparameters")?;
    Ok((h, Some(plain)))
}

fn local_map(
    points: &[DepthPoint],
    grid: Grid,
    fixed: Option<Hyper>,
    augmented: bool,
    mc: &MapConfig,
    seed: u64,
) -> anyhow::Result<(DepthMap, Hyper)> {
    let build = |h: Hyper, plain: Option<Hyper>| -> anyhow::Result<DepthMap> {
        let mut m = match plain {
            Some(p) => DepthMap::new_augmented(grid, p, h, mc)?,
            None => DepthMap::new(grid, h, mc)?,
        };
        m.insert(points);
        m.refresh()?;
        Ok(m)
    };
    let (hyper, plain) = match fixed {
        Some(h) => (h, None),
        None => learn_hyper(points, mc, seed, augmented, |p| {
            let m = build(p.clone(), None)?;
            Ok(Box::new(move |x, y| m.depth_at(x, y)))
        })?,
    };
    Ok((build(hyper.clone(), plain)?, hyper))
}

fn exact_map(
    points: &[DepthPoint],
    grid: Grid,
    fixed: Option<Hyper>,
    augmented: bool,
    mc: &MapConfig,
    seed: u64,
) -> anyhow::Result<(GridMap, Hyper)> {
    let data = TrainingSet::from_points(points);
    let cells: Vec<[f64; 3]> = (0..grid.len())
        .map(|k| {
            let (x, y) = grid.centre_of(k);
            [x, y, 0.0]
        })
        .collect();
    let plain_at = |h: &Hyper, qs: [&[[f64; 3]]; 2]| -> anyhow::Result<[Vec<f64>; 2]> {
        let gp = ExactGp::fit(h, &data)?;
        Ok(qs.map(|q| gp.predict_mean(q)))
    };
    let (hyper, plain) = match fixed {
        Some(h) if h.dim() == 3 => {
            let p = Hyper::new(h.signal_std, h.noise_std, h.length_scales[..2].to_vec());
            (h, Some(p))
        }
        Some(h) => (h, None),
        None => learn_hyper(points, mc, seed, augmented, |p| {
            let gp = ExactGp::fit(p, &data)?;
            Ok(Box::new(move |x, y| gp.predict_mean(&[[x, y, 0.0]])[0]))
        })?,
    };
    let (depth, variance) = match &plain {
        None => ExactGp::fit(&hyper, &data)?.predict(&cells),
        Some(p) => {
            let [zp, zc] = plain_at(p, [&data.inputs, &cells])?;
            let mut aug = data.clone();
            aug.inputs.iter_mut().zip(&zp).for_each(|(i, z)| i[2] = *z);
            let q: Vec<[f64; 3]> = cells
                .iter()
                .zip(&zc)
                .map(|(c, z)| [c[0], c[1], *z])
                .collect();
            ExactGp::fit(&hyper, &aug)?.predict(&q)
        }
    };
    Ok((
        GridMap {
            grid,
            depth,
            variance,
        },
        hyper,
    ))
}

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

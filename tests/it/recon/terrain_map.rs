//! Issue 12's headline measure: the Gaussian-process map the reconstruction's points make,
//! against the true bed, beside what a user would have without the sidescan. The points are
//! what `bathyplan recon`, the daemon and the experiments deliver by default: out to the
//! planner's swath (`[plan] swath_max`, [`delivered`]). Per bed, the same map pipeline (plain
//! hyperparameters learned from the points, `DepthMap` with the default config, 1 m cells) fed
//! with
//! - the reconstruction's points (each with its own `noise_var`; their errors shared over
//!   `map.point_error_length`, and, for comparison, taken as independent),
//! - the vehicle's nadir track only (the DVL altitude below each ping: no sidescan at all),
//! - the true depths at the reconstruction's points (what a perfect depth source would give),
//!
//! scored on the cells the swath covers (a cell holding at least one point), beside the
//! best flat guess (the true mean depth there).

use super::terrain::{self as t, Flight};
use bathyplan::gp::build::{build_map, MapRequest};
use bathyplan::gp::MapConfig;
use bathyplan::grid::Grid;
use bathyplan::lakebed::Lakebed;
use bathyplan::plan::PlanConfig;
use bathyplan::points::DepthPoint;
use bathyplan::sonar::ReconConfig;

/// The reconstruction settings every command runs by default: points out to the swath the
/// planner counts on.
pub fn delivered() -> ReconConfig {
    ReconConfig::default().within_swath(PlanConfig::default().swath_max)
}

/// RMSE (m) against the bed and the share within 2σ of the map's latent variance, on `cells`.
pub struct MapScore {
    pub rmse: f64,
    pub in2: f64,
}

/// Map `points` on `grid` as `bathyplan map` does ([`build_map`]) with map settings `mc`,
/// score it on `cells` (indices into `grid`).
pub fn map_score(
    points: &[DepthPoint],
    grid: Grid,
    cells: &[usize],
    bed: &Lakebed,
    mc: &MapConfig,
) -> MapScore {
    let req = MapRequest {
        seed: 1,
        ..MapRequest::default()
    };
    let built = build_map(points, grid, &req, mc).expect("the map builds");
    let map = &built.map;
    let (mut ss, mut inside) = (0.0, 0usize);
    for &k in cells {
        let (x, y) = grid.centre_of(k);
        let truth = bed.depth(x, y).expect("covered cells lie on the bed");
        let e = map.depth[k] - truth;
        ss += e * e;
        inside += (e.abs() <= 2.0 * map.variance[k].max(0.0).sqrt()) as usize;
    }
    let n = cells.len().max(1) as f64;
    MapScore {
        rmse: (ss / n).sqrt(),
        in2: inside as f64 / n,
    }
}

/// One bed and seed flown and mapped three ways.
pub struct Row {
    pub recon: MapScore,
    /// The same points with their errors taken as independent (`map.point_error_length = 0`),
    /// when asked for.
    pub recon_independent: Option<MapScore>,
    pub track: MapScore,
    pub truth: MapScore,
    /// RMSE of the best flat guess (the true mean depth over the covered cells), m.
    pub flat: f64,
}

/// `independent`: also map the points with their errors taken as independent.
pub fn compare(bed: &Lakebed, seed: u64, cfg: &ReconConfig, independent: bool) -> Row {
    let f = t::flown(bed, seed, Flight::default(), cfg);
    let pts: Vec<DepthPoint> = f
        .points
        .iter()
        .filter(|p| bed.depth(p.x, p.y).is_some())
        .copied()
        .collect();
    let grid =
        Grid::covering(pts.iter().map(|p| (p.x, p.y)), 1.0).expect("the points' bounding grid");
    let mut covered = vec![false; grid.len()];
    for p in &pts {
        if let Some((i, j)) = grid.cell_of(p.x, p.y) {
            covered[grid.index(i, j)] = true;
        }
    }
    let cells: Vec<usize> = (0..grid.len())
        .filter(|&k| {
            let (x, y) = grid.centre_of(k);
            covered[k] && bed.depth(x, y).is_some()
        })
        .collect();
    let depths: Vec<f64> = cells
        .iter()
        .map(|&k| {
            let (x, y) = grid.centre_of(k);
            bed.depth(x, y).unwrap()
        })
        .collect();
    let mean = depths.iter().sum::<f64>() / depths.len().max(1) as f64;
    let flat = (depths.iter().map(|d| (d - mean).powi(2)).sum::<f64>()
        / depths.len().max(1) as f64)
        .sqrt();
    let truth: Vec<DepthPoint> = pts
        .iter()
        .map(|p| DepthPoint {
            depth: bed.depth(p.x, p.y).unwrap(),
            noise_var: None,
            ..*p
        })
        .collect();
    let mc = MapConfig::default();
    let indep = MapConfig {
        point_error_length: 0.0,
        ..MapConfig::default()
    };
    Row {
        recon: map_score(&pts, grid, &cells, bed, &mc),
        recon_independent: independent.then(|| map_score(&pts, grid, &cells, bed, &indep)),
        track: map_score(&f.track, grid, &cells, bed, &mc),
        truth: map_score(&truth, grid, &cells, bed, &mc),
        flat,
    }
}

/// Map RMSE / flat-guess RMSE and map RMSE / track-only map RMSE the sidescan must beat on
/// the classes where it adds most, from seeds 1-3 with the points delivered to 20 m
/// (recon/flat 0.51-0.57 rugged, 0.13-0.21 terraces, 0.35-0.39 mixed; recon/track 0.56-0.62,
/// 0.18-0.28, 0.38-0.42; to 30 m they were 0.59-0.76 / 0.17-0.30 / 0.40-0.51), with room for
/// another seed (seed 4, which the test flies: 0.47 / 0.24 / 0.28 and 0.61 / 0.34 / 0.42).
const MAP_BOUNDS: [(&str, f64, f64); 3] = [
    ("fractal-rugged", 0.7, 0.75),
    ("terraces", 0.35, 0.45),
    ("mixed", 0.5, 0.55),
];

/// The map's 2σ must cover most of its error (seeds 1-3: 75-95 %; seed 4: 75 / 87 / 85 %;
/// 6-13 % when the points' errors are taken as independent, `terrain_map_report`).
const MIN_IN_2SIGMA: f64 = 0.7;

#[test]
fn the_map_from_sidescan_beats_the_flat_guess_and_the_nadir_track_alone() {
    // A seed the bounds were not read from.
    let seed = 4;
    let cfg = delivered();
    for (name, vs_flat, vs_track) in MAP_BOUNDS {
        let bed = bathyplan::terrain::named(name, seed).unwrap();
        let r = compare(&bed, seed, &cfg, false);
        println!(
            "{name}: map {:.2} m ({:.0} % in 2σ), flat {:.2} m, track only {:.2} m, true depths \
             {:.2} m",
            r.recon.rmse,
            100.0 * r.recon.in2,
            r.flat,
            r.track.rmse,
            r.truth.rmse
        );
        assert!(
            r.recon.rmse <= vs_flat * r.flat,
            "{name}: {:.2} vs flat {:.2}",
            r.recon.rmse,
            r.flat
        );
        assert!(
            r.recon.rmse <= vs_track * r.track.rmse,
            "{name}: {:.2} vs track {:.2}",
            r.recon.rmse,
            r.track.rmse
        );
        assert!(
            r.recon.in2 >= MIN_IN_2SIGMA,
            "{name}: the map's 2σ covers {:.0} % of its error",
            100.0 * r.recon.in2
        );
        // The true depths at the same points map the bed almost exactly: what is left is the
        // depth source's.
        assert!(
            r.truth.rmse < 0.15 * r.flat,
            "{name}: true-depth map {:.2}",
            r.truth.rmse
        );
    }
}

/// The whole table (`--ignored`): every class, seeds 1-3.
#[test]
#[ignore]
fn terrain_map_report() {
    let mut cfg = delivered();
    // MAP_REACH=30: points out to 30 m, the whole range the terrain report scores.
    if let Ok(v) = std::env::var("MAP_REACH") {
        cfg.max_ground_range = v.parse().expect("MAP_REACH: metres");
    }
    println!(
        "bed               map RMSE (m) / in 2σ: recon points | same, errors independent | \
         nadir track only | true depths | flat guess"
    );
    // MAP_BEDS=a,b: only those classes.
    let only = std::env::var("MAP_BEDS").ok();
    let wanted = |n: &str| only.as_ref().is_none_or(|o| o.split(',').any(|b| b == n));
    for name in bathyplan::terrain::NAMES.iter().filter(|n| wanted(n)) {
        for seed in [1u64, 2, 3] {
            let bed = bathyplan::terrain::named(name, seed).unwrap();
            let t0 = std::time::Instant::now();
            let r = compare(&bed, seed, &cfg, true);
            let ind = r.recon_independent.as_ref().expect("asked for");
            println!(
                "{name:<14} s{seed} {:5.2}/{:3.0}% | {:5.2}/{:3.0}% | {:5.2}/{:3.0}% | {:5.2}/{:3.0}% | {:5.2}   ({:.1} s)",
                r.recon.rmse,
                100.0 * r.recon.in2,
                ind.rmse,
                100.0 * ind.in2,
                r.track.rmse,
                100.0 * r.track.in2,
                r.truth.rmse,
                100.0 * r.truth.in2,
                r.flat,
                t0.elapsed().as_secs_f64()
            );
        }
    }
}

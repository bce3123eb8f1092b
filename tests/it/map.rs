//! `gp` and `bathyplan map`: the exact GP against scikit-learn, local vs exact, the CLI.

use bathyplan::gp::{ExactGp, Hyper, TrainingSet};

use crate::common::run_python;

/// scikit-learn's exact GP with the same fixed kernel (σf²·RBF(ℓ) with per-point noise as
/// `alpha`), prior mean subtracted by hand; prints mean, latent variance and LML as JSON.
const SKLEARN_GP: &str = r#"
import json, sys
import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, RBF
d = json.loads(sys.argv[1])
X = np.array(d["x"]); y = np.array(d["y"]); Q = np.array(d["q"])
m = y.mean()
k = ConstantKernel(d["sf"] ** 2, constant_value_bounds="fixed") * RBF(
    length_scale=d["ls"], length_scale_bounds="fixed")
gp = GaussianProcessRegressor(kernel=k, alpha=np.array(d["noise"]), optimizer=None,
                              normalize_y=False).fit(X, y - m)
mu, sd = gp.predict(Q, return_std=True)
print(json.dumps({"mean": (mu + m).tolist(), "var": (sd ** 2).tolist(),
                  "lml": gp.log_marginal_likelihood_value_}))
"#;

fn golden_case(hyper: &Hyper, data: &TrainingSet, queries: &[[f64; 3]]) {
    let dim = hyper.dim();
    let noise: Vec<f64> = (0..data.len())
        .map(|i| data.noise_var(i, hyper.noise_std))
        .collect();
    let x: Vec<Vec<f64>> = data.inputs.iter().map(|p| p[..dim].to_vec()).collect();
    let q: Vec<Vec<f64>> = queries.iter().map(|p| p[..dim].to_vec()).collect();
    let arg = serde_json::json!({
        "x": x, "y": data.depths, "q": q, "noise": noise,
        "sf": hyper.signal_std, "ls": hyper.length_scales,
    });
    let out: serde_json::Value =
        serde_json::from_str(&run_python(SKLEARN_GP, &[&arg.to_string()])).unwrap();
    let gp = ExactGp::fit(hyper, data).unwrap();
    assert_eq!(gp.jitter(), 0.0);
    let (mean, var) = gp.predict(queries);
    for (j, (m, v)) in mean.iter().zip(&var).enumerate() {
        let sm = out["mean"][j].as_f64().unwrap();
        let sv = out["var"][j].as_f64().unwrap();
        assert!((m - sm).abs() < 1e-6, "mean {j}: {m} vs sklearn {sm}");
        assert!((v - sv).abs() < 1e-6, "variance {j}: {v} vs sklearn {sv}");
    }
    let lml = gp.log_marginal_likelihood();
    let slml = out["lml"].as_f64().unwrap();
    assert!(
        (lml - slml).abs() < 1e-6 * (1.0 + slml.abs()),
        "LML {lml} vs sklearn {slml}"
    );
}

fn sample_data(n: usize) -> TrainingSet {
    let mut t = TrainingSet::default();
    for i in 0..n {
        let x = (i as f64 * 7.31) % 40.0;
        let y = (i as f64 * 3.17) % 25.0;
        let z = 9.0 + 0.05 * x - 1.5 * (-((x - 20.0).powi(2) + (y - 12.0).powi(2)) / 60.0).exp();
        let zbar = z + 0.1 * (i as f64).sin();
        match i % 4 {
            0 | 1 => t.push([x, y, zbar], z, 1.0, 0.0),
            2 => t.push([x, y, zbar], z, 0.25, 0.0),
            _ => t.push([x, y, zbar], z, 0.0, 0.01 + 0.001 * i as f64),
        }
    }
    t
}

#[test]
fn exact_gp_equals_scikit_learn_plain_and_augmented() {
    let data = sample_data(60);
    let queries: Vec<[f64; 3]> = (0..30)
        .map(|j| {
            let x = j as f64 * 1.9 - 5.0;
            let y = (j as f64 * 0.7).cos() * 12.0 + 12.0;
            [x, y, 9.0 + 0.03 * x]
        })
        .collect();
    golden_case(&Hyper::new(1.2, 0.15, vec![6.0, 4.0]), &data, &queries);
    golden_case(&Hyper::new(0.9, 0.1, vec![8.0, 5.0, 0.7]), &data, &queries);
}

/// Pearson correlation.
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    sab / (saa * sbb).sqrt()
}

/// Fraction of the top-10 % cells of `b` that are also top-10 % in `a`.
fn top_decile_overlap(a: &[f64], b: &[f64]) -> f64 {
    let top = |v: &[f64]| {
        let mut idx: Vec<usize> = (0..v.len()).collect();
        idx.sort_by(|&i, &j| v[j].total_cmp(&v[i]));
        idx.truncate(v.len() / 10);
        idx.into_iter().collect::<std::collections::HashSet<_>>()
    };
    let (ta, tb) = (top(a), top(b));
    ta.intersection(&tb).count() as f64 / tb.len() as f64
}

#[test]
fn inducing_and_local_maps_match_the_exact_gp_on_sonar_tracks() {
    use bathyplan::gp::example::{sonar_points, Sampling};
    use bathyplan::gp::{DepthMap, MapConfig};
    use bathyplan::grid::Grid;
    use bathyplan::lakebed::Lakebed;

    // Three tracks, 6 m swaths, 4 m gaps between them; length scale 6 m > the gaps.
    let tracks: Vec<_> = [5.0, 15.0, 25.0]
        .iter()
        .map(|&y| ((0.0, y), (40.0, y)))
        .collect();
    let swath = Sampling {
        half_width: 3.0,
        ping_spacing: 1.0,
        sample_spacing: 0.75,
        noise_std: 0.05,
    };
    let points = sonar_points(&Lakebed::PaperSite, &tracks, &swath, 11);
    assert!(
        points.len() > 900 && points.len() < 1300,
        "{}",
        points.len()
    );
    let grid = Grid::new(0.0, 0.0, 40.0, 30.0, 1.0).unwrap();
    let hyper = Hyper::new(1.5, 0.1, vec![6.0, 6.0]);

    // The inducing grid, then the local method's neighbourhoods (the default).
    let ind = MapConfig {
        method: bathyplan::gp::MapMethod::Inducing,
        ..MapConfig::default()
    };
    let mut local = DepthMap::new(grid, hyper.clone(), &ind).unwrap();
    assert!(local.uses_inducing());
    local.insert(&points);
    local.refresh().unwrap();

    let exact = ExactGp::fit(&hyper, &TrainingSet::from_points(&points)).unwrap();
    let cells: Vec<[f64; 3]> = (0..grid.len())
        .map(|k| {
            let (x, y) = grid.centre_of(k);
            [x, y, 0.0]
        })
        .collect();
    let (mean, var) = exact.predict(&cells);

    let lv = &local.map().variance;
    let r = correlation(lv, &var);
    let overlap = top_decile_overlap(lv, &var);
    let rmse = (local
        .map()
        .depth
        .iter()
        .zip(&mean)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / grid.len() as f64)
        .sqrt();
    let ratio = local.total_variance() / (var.iter().sum::<f64>() * grid.cell_area());
    eprintln!("inducing map vs exact: variance r = {r:.4}, top-10% overlap = {overlap:.3}, mean RMSE = {rmse:.4} m, total variance ratio = {ratio:.3}");
    // Measured (seed 11): r 1.0000, overlap 1.000, RMSE 0.0000 m, ratio 1.000.
    assert!(r >= 0.999, "variance correlation {r}");
    assert!(overlap >= 0.98, "top-10% overlap {overlap}");
    assert!(rmse < 0.005, "mean RMSE {rmse}");
    assert!(
        (0.995..=1.005).contains(&ratio),
        "total variance ratio {ratio}"
    );
    // The local method conditions each tile on a subset of the data, so it may only
    // overestimate the objective; the bias is bounded and shrinks as neighbourhoods grow.
    let ratio_k = |k: usize| {
        let cfg = MapConfig {
            neighbours: k,
            method: bathyplan::gp::MapMethod::Local,
            ..MapConfig::default()
        };
        let mut m = DepthMap::new(grid, hyper.clone(), &cfg).unwrap();
        m.insert(&points);
        m.refresh().unwrap();
        m.total_variance() / (var.iter().sum::<f64>() * grid.cell_area())
    };
    let mut prev = ratio_k(100);
    eprintln!("local, k = 100: total variance ratio {prev:.3}");
    assert!((1.0..=1.3).contains(&prev), "total variance ratio {prev}");
    for k in [200, 400] {
        let rk = ratio_k(k);
        eprintln!("k = {k}: total variance ratio {rk:.3}");
        assert!(rk >= 1.0 && rk < prev, "k = {k}: ratio {rk} after {prev}");
        prev = rk;
    }
    // What remains at k = 400 is the binning (bins of ¼ ℓ lose the within-bin slope).
    assert!(prev <= 1.2, "k = 400: total variance ratio {prev}");
}

/// A seeded random bed with correlation length about `l`: random Fourier features of the
/// squared-exponential kernel (σf 1.5 m about 10 m), so roughness follows the length scale.
fn fourier_bed(l: f64, seed: u64) -> impl Fn(f64, f64) -> f64 {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let m = 60;
    let feats: Vec<(f64, f64, f64)> = (0..m)
        .map(|_| {
            let a: f64 = rng.sample(rand_distr::StandardNormal);
            let b: f64 = rng.sample(rand_distr::StandardNormal);
            (a / l, b / l, rng.random::<f64>() * std::f64::consts::TAU)
        })
        .collect();
    let amp = 1.5 * (2.0 / m as f64).sqrt();
    move |x, y| {
        10.0 + amp
            * feats
                .iter()
                .map(|(a, b, c)| (a * x + b * y + c).cos())
                .sum::<f64>()
    }
}

/// One case of the local-vs-exact grid: seeded sonar-like points over a Fourier bed.
struct GridCase {
    label: String,
    points: Vec<bathyplan::points::DepthPoint>,
    grid: bathyplan::grid::Grid,
    hyper: Hyper,
}

/// The 16 cases: ℓ 2–20 m, swaths sparse and dense relative to ℓ, gaps between tracks of
/// ½ ℓ and 1½ ℓ, σn 5 cm.
fn grid_cases() -> Vec<GridCase> {
    use bathyplan::gp::example::{sonar_points, Sampling};
    use bathyplan::grid::Grid;
    use bathyplan::lakebed::Lakebed;

    let sn = 0.05;
    let mut out = Vec::new();
    let mut case = 0u64;
    for l in [2.0, 5.0, 10.0, 20.0f64] {
        // (name, ping spacing, sample spacing): sparse ≈ a quarter length scale, dense ≈ a tenth
        // (at least 0.5 m, a sidescan-like sampling).
        let sparse = ("sparse", (0.3 * l).max(1.0), (0.25 * l).max(0.8));
        let dense = ("dense", (0.1 * l).max(0.5), (0.1 * l).max(0.5));
        for (name, ping, sample) in [sparse, dense] {
            for gap_l in [0.5, 1.5] {
                case += 1;
                let hw = (0.6 * l).clamp(3.0, 8.0);
                let gap = gap_l * l;
                let per_m = 3.0 * (2.0 * hw / sample + 1.0) / ping;
                // At most ~3,300 points, so the exact reference stays quick.
                let len = (3300.0 / per_m).min(10.0 * l).clamp(20.0, 150.0);
                let spacing = 2.0 * hw + gap;
                let tracks: Vec<_> = (0..3)
                    .map(|k| {
                        let y = hw + 1.0 + k as f64 * spacing;
                        ((0.0, y), (len, y))
                    })
                    .collect();
                let swath = Sampling {
                    half_width: hw,
                    ping_spacing: ping,
                    sample_spacing: sample,
                    noise_std: sn,
                };
                let bed = fourier_bed(l, case);
                let mut points =
                    sonar_points(&Lakebed::Flat { depth: 0.0 }, &tracks, &swath, 100 + case);
                points.iter_mut().for_each(|p| p.depth += bed(p.x, p.y));
                let res = if l >= 10.0 { 2.0 } else { 1.0 };
                let grid = Grid::new(0.0, 0.0, len, 2.0 * (hw + 1.0) + 2.0 * spacing, res).unwrap();
                out.push(GridCase {
                    label: format!(
                        "ℓ {l:>4} m | {name:<6} {ping:.1}×{sample:.1} m | gap {gap:>4.1} m | {:>5} pts",
                        points.len()
                    ),
                    points,
                    grid,
                    hyper: Hyper::new(1.5, sn, vec![l, l]),
                });
            }
        }
    }
    out
}

/// The exact GP's mean and variance at the case's cell centres.
fn grid_exact(c: &GridCase) -> (Vec<f64>, Vec<f64>) {
    let cells: Vec<[f64; 3]> = (0..c.grid.len())
        .map(|k| {
            let (x, y) = c.grid.centre_of(k);
            [x, y, 0.0]
        })
        .collect();
    let exact = ExactGp::fit(&c.hyper, &TrainingSet::from_points(&c.points)).unwrap();
    exact.predict(&cells)
}

/// One row of the table: (label, variance r, top-10 % overlap, total variance / exact,
/// mean RMSE / σn) of a map against the exact mean and variance.
type GridRow = (String, f64, f64, f64, f64);

fn grid_row(c: &GridCase, map: &bathyplan::grid::GridMap, exact: &(Vec<f64>, Vec<f64>)) -> GridRow {
    let (mean, var) = exact;
    let lv = &map.variance;
    let rmse = (map
        .depth
        .iter()
        .zip(mean)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / c.grid.len() as f64)
        .sqrt();
    (
        c.label.clone(),
        correlation(lv, var),
        top_decile_overlap(lv, var),
        lv.iter().sum::<f64>() / var.iter().sum::<f64>(),
        rmse / c.hyper.noise_std,
    )
}

/// Prints the table and returns the worst figures: (min r, min overlap, min ratio,
/// max ratio, max RMSE / σn).
fn grid_table(rows: &[GridRow]) -> (f64, f64, f64, f64, f64) {
    eprintln!("case | variance r | top-10 % overlap | total variance / exact | mean RMSE / σn");
    for (c, r, o, t, e) in rows {
        eprintln!("{c} | {r:.4} | {o:.3} | {t:.3} | {e:.3}");
    }
    let col = |k: usize| -> Vec<f64> { rows.iter().map(|x| [x.1, x.2, x.3, x.4][k]).collect() };
    let min = |v: Vec<f64>| v.into_iter().fold(f64::MAX, f64::min);
    let max = |v: Vec<f64>| v.into_iter().fold(f64::MIN, f64::max);
    let (r, o) = (min(col(0)), min(col(1)));
    let (tmin, tmax, e) = (min(col(2)), max(col(2)), max(col(3)));
    eprintln!("worst: r {r:.4}, overlap {o:.3}, total variance ratio {tmin:.3}..{tmax:.3}, RMSE {e:.3} σn");
    (r, o, tmin, tmax, e)
}

fn local_grid_map(c: &GridCase, cfg: &bathyplan::gp::MapConfig) -> bathyplan::gp::DepthMap {
    let mut local = bathyplan::gp::DepthMap::new(c.grid, c.hyper.clone(), cfg).unwrap();
    local.insert(&c.points);
    local.refresh().unwrap();
    local
}

/// The map at default settings (`map.method = "inducing"`: the inducing grid) against the
/// exact GP on the raw points, fixed hyperparameters, over the grid of cases; and the local
/// method (what maps too large for the grid fall back to). Prints both tables; asserts the
/// bounds README states.
#[test]
fn default_map_matches_the_exact_gp_over_a_grid_of_length_scales_and_surveys() {
    let cfg = bathyplan::gp::MapConfig::default();
    assert_eq!(cfg.method, bathyplan::gp::MapMethod::Inducing);
    let local_cfg = bathyplan::gp::MapConfig {
        method: bathyplan::gp::MapMethod::Local,
        ..cfg.clone()
    };
    let (mut rows, mut local_rows) = (Vec::new(), Vec::new());
    for c in grid_cases() {
        let ex = grid_exact(&c);
        let map = local_grid_map(&c, &cfg);
        assert!(map.uses_inducing(), "{}", c.label);
        rows.push(grid_row(&c, map.map(), &ex));
        let local = local_grid_map(&c, &local_cfg);
        let mut row = grid_row(&c, local.map(), &ex);
        row.0 += &format!(" | {:>5} bins", local.bins().len());
        local_rows.push(row);
    }
    eprintln!("default (inducing grid):");
    let (r, o, tmin, tmax, e) = grid_table(&rows);
    // Measured (cases 1–16, spacing 0.55 ℓ, margin 1.75 ℓ): r 0.9992, overlap 0.973, ratio
    // 0.999–1.012, RMSE 0.001 σn: the issue's targets (r ≥ 0.98, overlap ≥ 0.85,
    // ratio ≤ 1.10, RMSE ≤ 0.3 σn) with room. (Margin 2 ℓ: 1.0000, 1.000, 0.998–1.001.)
    assert!(r >= 0.998, "variance correlation {r}");
    assert!(o >= 0.95, "top-10 % overlap {o}");
    assert!(
        tmin >= 0.995 && tmax <= 1.02,
        "total variance ratio {tmin}..{tmax}"
    );
    assert!(e <= 0.01, "mean RMSE {e} σn");
    eprintln!("local method:");
    let (r, o, tmin, tmax, e) = grid_table(&local_rows);
    // Measured: r 0.9804, overlap 0.769, ratio 1.009–1.467, RMSE 0.734 σn (bounds unchanged).
    assert!(r >= 0.97, "local: variance correlation {r}");
    assert!(o >= 0.72, "local: top-10 % overlap {o}");
    assert!(
        tmin >= 0.99,
        "the local map conditions on subsets: it must not undercut exact ({tmin})"
    );
    assert!(tmax <= 1.55, "local: total variance ratio {tmax}");
    assert!(e <= 0.8, "local: mean RMSE {e} σn");
}

/// Why neighbourhoods alone cannot meet the grid's targets, and what can: over the same 16
/// cases, the exact GP on *all* the map's centroid bins (¼ ℓ, no neighbourhoods) already
/// overstates variance and moves the mean in wide gaps, while bin summaries of the same size
/// (smoothed mean + least-squares slopes, sparse bins point by point; `gp::summary`) stay
/// within the issue's targets everywhere.
#[test]
fn bin_summaries_keep_what_centroid_bins_lose_over_the_grid() {
    use bathyplan::gp::summary::{summarise, SummaryGp};
    let cfg = bathyplan::gp::MapConfig::default();
    let (mut cent, mut summ) = (Vec::new(), Vec::new());
    for c in grid_cases() {
        let ex = grid_exact(&c);
        let q: Vec<[f64; 2]> = (0..c.grid.len())
            .map(|k| {
                let (x, y) = c.grid.centre_of(k);
                [x, y]
            })
            .collect();
        // The map's own bins, every one of them in a single exact GP.
        let bins = bathyplan::gp::DepthMap::new(c.grid, c.hyper.clone(), &cfg).map(|mut m| {
            m.insert(&c.points);
            m.bins().clone()
        });
        let bins = bins.unwrap();
        let gp = ExactGp::fit_with_mean(&c.hyper, &bins.to_training(), bins.mean_depth()).unwrap();
        let q3: Vec<[f64; 3]> = q.iter().map(|p| [p[0], p[1], 0.0]).collect();
        let (depth, variance) = gp.predict(&q3);
        let map = bathyplan::grid::GridMap {
            grid: c.grid,
            depth,
            variance,
        };
        let mut row = grid_row(&c, &map, &ex);
        row.0 += &format!(" | centroids of {:>5} bins", bins.len());
        cent.push(row);
        let s = summarise(&c.points, bins.size()).unwrap();
        let (depth, variance) = SummaryGp::fit(&c.hyper, &s).unwrap().predict(&q);
        let map = bathyplan::grid::GridMap {
            grid: c.grid,
            depth,
            variance,
        };
        let mut row = grid_row(&c, &map, &ex);
        row.0 += &format!(" | summaries, {:>5} obs", s.len());
        summ.push(row);
    }
    eprintln!("exact GP on the map's centroid bins:");
    let (_, _, _, ct, ce) = grid_table(&cent);
    eprintln!("exact GP on bin summaries of the same size:");
    let (r, o, tmin, tmax, e) = grid_table(&summ);
    // Measured (seeds 1–16 of the grid): r 0.9999, overlap 0.966, ratio 1.000–1.009,
    // RMSE 0.136 σn; centroid bins 1.198× and 0.762 σn.
    assert!(r >= 0.999, "variance correlation {r}");
    assert!(o >= 0.95, "top-10 % overlap {o}");
    assert!(
        tmin >= 0.995 && tmax <= 1.02,
        "total variance ratio {tmin}..{tmax}"
    );
    assert!(e <= 0.2, "mean RMSE {e} σn");
    assert!(
        ct > 1.15 && ce > 0.5,
        "centroid bins: ratio {ct}, RMSE {ce} σn"
    );
}

/// The lead for the grid's targets: inducing values on a ½ ℓ grid extended 1 ℓ beyond the
/// map (`gp::inducing`, on the raw points) reproduce the exact GP in every case.
#[test]
fn inducing_grid_at_half_a_length_scale_reproduces_the_exact_gp_over_the_grid() {
    use bathyplan::gp::inducing::InducingGp;
    let mut rows = Vec::new();
    for c in grid_cases() {
        let ex = grid_exact(&c);
        let g = c.grid;
        let bounds = (
            g.xmin,
            g.ymin,
            g.xmin + g.nx as f64 * g.res,
            g.ymin + g.ny as f64 * g.res,
        );
        let data = TrainingSet::from_points(&c.points);
        let gp = InducingGp::fit(&c.hyper, &data, bounds, 0.5, 1.0).unwrap();
        let q: Vec<[f64; 2]> = (0..g.len())
            .map(|k| {
                let (x, y) = g.centre_of(k);
                [x, y]
            })
            .collect();
        let (depth, variance) = gp.predict(&q);
        let map = bathyplan::grid::GridMap {
            grid: g,
            depth,
            variance,
        };
        let mut row = grid_row(&c, &map, &ex);
        row.0 += &format!(" | {:>5} inducing", gp.inducing());
        rows.push(row);
    }
    let (r, o, tmin, tmax, e) = grid_table(&rows);
    // Measured (cases 1–16): r 1.0000, overlap 1.000, ratio 1.000–1.002, RMSE 0.001 σn.
    assert!(r >= 0.9999, "variance correlation {r}");
    assert!(o >= 0.98, "top-10 % overlap {o}");
    assert!(
        tmin >= 0.998 && tmax <= 1.005,
        "total variance ratio {tmin}..{tmax}"
    );
    assert!(e <= 0.01, "mean RMSE {e} σn");
}

/// Learned hyperparameters against scikit-learn's multi-restart exact optimiser on the same
/// points (n ≤ `map.learn_points`): the recorded `log_marginal_likelihood` is the true LML
/// at the result, and that LML is within 1 nat of scikit-learn's optimum.
#[test]
fn learned_likelihood_is_true_and_within_a_nat_of_scikit_learn() {
    use bathyplan::gp::learn::{learn, LearnOptions};
    use bathyplan::gp::MapConfig;
    use rand::{Rng, SeedableRng};

    const SKLEARN_FIT: &str = r#"
import json, sys
import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import ConstantKernel, RBF, WhiteKernel
d = json.loads(sys.argv[1])
X = np.array(d["x"]); y = np.array(d["y"])
k = ConstantKernel(1.0, (1e-6, 1e4)) * RBF([5.0, 5.0], (0.5, 500.0)) \
    + WhiteKernel(0.01, (0.005 ** 2, 25.0))
gp = GaussianProcessRegressor(kernel=k, alpha=1e-10, n_restarts_optimizer=3, random_state=0,
                              normalize_y=False).fit(X, y - y.mean())
print(json.dumps({"lml": gp.log_marginal_likelihood_value_, "kernel": str(gp.kernel_)}))
"#;
    let cfg = MapConfig::default();
    for (seed, l, n) in [(1u64, 4.0, 400usize), (2, 9.0, 350)] {
        let bed = fourier_bed(l, 40 + seed);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut data = TrainingSet::default();
        for _ in 0..n {
            // Scattered along three swaths, as a survey would be.
            let x = rng.random::<f64>() * 80.0;
            let y = [10.0, 30.0, 50.0][rng.random_range(0..3)] + rng.random::<f64>() * 12.0 - 6.0;
            let z = bed(x, y) + 0.05 * rng.sample::<f64, _>(rand_distr::StandardNormal);
            data.push([x, y, 0.0], z, 1.0, 0.0);
        }
        let h = learn(&data, &LearnOptions::plain(&cfg, seed)).unwrap();
        let truth = ExactGp::fit(&h, &data).unwrap().log_marginal_likelihood();
        let recorded = h.log_marginal_likelihood.unwrap();
        assert!(
            (recorded - truth).abs() < 1e-6,
            "recorded {recorded} vs true {truth}"
        );
        let x: Vec<[f64; 2]> = data.inputs.iter().map(|p| [p[0], p[1]]).collect();
        let arg = serde_json::json!({"x": x, "y": data.depths});
        let out: serde_json::Value =
            serde_json::from_str(&run_python(SKLEARN_FIT, &[&arg.to_string()])).unwrap();
        let sk = out["lml"].as_f64().unwrap();
        eprintln!("seed {seed}, ℓ {l}, n {n}: bathyplan LML {truth:.2} ({h:?}) vs scikit-learn {sk:.2} ({})", out["kernel"]);
        assert!(
            truth >= sk - 1.0,
            "LML {truth} more than a nat below scikit-learn's {sk}"
        );
    }
}

mod cli {
    use std::path::Path;

    use bathyplan::grid::{AscGrid, GridMap};

    use crate::common::run;

    fn write(dir: &Path, name: &str, text: &str) -> String {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    }

    /// A small points CSV on a slope with a bump.
    fn points_csv() -> String {
        let mut s = String::from("x,y,depth\n");
        for i in 0..15 {
            for j in 0..8 {
                let (x, y) = (i as f64 * 1.3 + 0.2, j as f64 * 1.1 + 0.3);
                let z = 10.0 + 0.1 * x - (-((x - 9.0).powi(2) + (y - 4.0).powi(2)) / 8.0).exp();
                s += &format!("{x},{y},{z}\n");
            }
        }
        s
    }

    const HYPER: &str = r#"{"signal_std": 1.0, "noise_std": 0.05, "length_scales": [3.0, 3.0]}"#;

    fn fails_with(args: &[&str], want: &[&str]) {
        let out = run(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
        for w in want {
            assert!(err.contains(w), "{args:?}: `{err}` should mention `{w}`");
        }
        assert!(!err.contains("panicked"), "{err}");
    }

    #[test]
    fn bad_input_gets_one_line_naming_file_and_line_and_exit_2() {
        let d = tempfile::tempdir().unwrap();
        let dp = d.path();
        let out = dp.join("m.csv");
        let out = out.to_str().unwrap();
        let h = write(dp, "h.json", HYPER);
        let base = |p: &str| {
            vec![
                "map",
                "--points",
                p,
                "--bounds",
                "0,0,10,10",
                "--resolution",
                "1",
                "--hyper",
                &h,
                "--out",
                out,
            ]
            .into_iter()
            .map(String::from)
            .collect::<Vec<_>>()
        };
        let cases = [
            (
                "noheader.csv",
                "1,2,3\n4,5,6\n",
                vec!["noheader.csv:1", "header"],
            ),
            (
                "word.csv",
                "x,y,depth\n1,2,3\n1,2,deep\n",
                vec!["word.csv:3", "not a number"],
            ),
            (
                "nan.csv",
                "x,y,depth\n1,2,3\n4,NaN,6\n",
                vec!["nan.csv:3", "not finite"],
            ),
            ("empty.csv", "", vec!["empty.csv", "empty"]),
            (
                "short.csv",
                "x,y,depth\n1,2\n",
                vec!["short.csv:2", "missing"],
            ),
        ];
        for (name, text, want) in cases {
            let p = write(dp, name, text);
            let a = base(&p);
            fails_with(&a.iter().map(|s| s.as_str()).collect::<Vec<_>>(), &want);
        }
        let good = write(dp, "good.csv", &points_csv());
        let mut a = base(&good);
        a[4] = "10,0,0,10".into();
        fails_with(
            &a.iter().map(|s| s.as_str()).collect::<Vec<_>>(),
            &["--bounds", "inverted"],
        );
        let mut a = base(&good);
        a[6] = "0".into();
        fails_with(
            &a.iter().map(|s| s.as_str()).collect::<Vec<_>>(),
            &["--resolution", "positive"],
        );
        let mut a = base(&good);
        a[4] = "0,0,10".into();
        fails_with(
            &a.iter().map(|s| s.as_str()).collect::<Vec<_>>(),
            &["--bounds", "four numbers"],
        );
        let bad_h = write(
            dp,
            "badh.json",
            "{\"signal_std\": 1,\n\"noise_std\": \"x\"}",
        );
        let mut a = base(&good);
        a[8] = bad_h;
        fails_with(
            &a.iter().map(|s| s.as_str()).collect::<Vec<_>>(),
            &["badh.json:2"],
        );
        let mut a = base(&good);
        a.push("--augmented".into());
        fails_with(
            &a.iter().map(|s| s.as_str()).collect::<Vec<_>>(),
            &["h.json", "three length scales"],
        );
        fails_with(
            &[
                "map",
                "--points",
                dp.join("nosuch.csv").to_str().unwrap(),
                "--out",
                out,
            ],
            &["nosuch.csv"],
        );
        assert!(!Path::new(out).exists(), "no map written on bad input");
    }

    #[test]
    fn writes_cell_centre_rows_asc_grids_and_exact_equals_the_library() {
        let d = tempfile::tempdir().unwrap();
        let dp = d.path();
        let pts = write(dp, "p.csv", &points_csv());
        let h = write(dp, "h.json", HYPER);
        let (m1, m2) = (dp.join("local.csv"), dp.join("exact.csv"));
        let prefix = dp.join("g");
        let o = run(&[
            "map",
            "--points",
            &pts,
            "--bounds",
            "-1,-1,19,9",
            "--resolution",
            "0.5",
            "--hyper",
            &h,
            "--out",
            m1.to_str().unwrap(),
            "--asc",
            prefix.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let summary = String::from_utf8_lossy(&o.stdout);
        assert_eq!(summary.lines().count(), 1, "{summary}");
        assert!(
            summary.contains("800 cells") && summary.contains("120 points"),
            "{summary}"
        );
        let local = GridMap::read_csv(&m1).unwrap();
        assert_eq!((local.grid.nx, local.grid.ny), (40, 20));
        assert!((local.grid.xmin + 1.0).abs() < 1e-9 && (local.grid.res - 0.5).abs() < 1e-9);
        let text = std::fs::read_to_string(&m1).unwrap();
        assert!(
            text.lines().nth(1).unwrap().starts_with("-0.75,-0.75,"),
            "first cell centre"
        );
        let asc = AscGrid::read(&dp.join("g_variance.asc")).unwrap();
        assert_eq!(asc.grid.nx, 40);
        assert!(dp.join("g_depth.asc").exists());

        let o = run(&[
            "map",
            "--points",
            &pts,
            "--bounds",
            "-1,-1,19,9",
            "--resolution",
            "0.5",
            "--hyper",
            &h,
            "--exact",
            "--out",
            m2.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let exact = GridMap::read_csv(&m2).unwrap();
        // 120 points in bins, 100 neighbours: the local map approximates, but on this small
        // dense set it must agree closely with the exact one.
        let md = local
            .depth
            .iter()
            .zip(&exact.depth)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let mv = local
            .variance
            .iter()
            .zip(&exact.variance)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            md < 0.05 && mv < 0.02,
            "local vs exact: depth {md}, variance {mv}"
        );
        // The exact CLI map is the library's exact GP.
        let hyper = bathyplan::gp::Hyper::read_json(Path::new(&h)).unwrap();
        let points = bathyplan::points::read_points_csv(Path::new(&pts)).unwrap();
        let gp =
            bathyplan::gp::ExactGp::fit(&hyper, &bathyplan::gp::TrainingSet::from_points(&points))
                .unwrap();
        let q: Vec<[f64; 3]> = (0..exact.grid.len())
            .map(|k| {
                let (x, y) = exact.grid.centre_of(k);
                [x, y, 0.0]
            })
            .collect();
        let (m, v) = gp.predict(&q);
        for k in 0..q.len() {
            assert!(
                (m[k] - exact.depth[k]).abs() < 1e-5
                    && (v[k] - exact.variance[k]).abs() < 1e-6 * (1.0 + v[k])
            );
        }
    }

    #[test]
    fn augmented_maps_from_fixed_hyperparameters_exact_and_local_agree() {
        let d = tempfile::tempdir().unwrap();
        let dp = d.path();
        let pts = write(dp, "p.csv", &points_csv());
        let h = write(
            dp,
            "h3.json",
            r#"{"signal_std": 1.0, "noise_std": 0.05, "length_scales": [3.0, 3.0, 0.5]}"#,
        );
        let mut maps = Vec::new();
        for exact in [false, true] {
            let m = dp.join(format!("m{exact}.csv"));
            let mut args = vec![
                "map",
                "--points",
                &pts,
                "--bounds",
                "0,0,19,9",
                "--resolution",
                "1",
                "--hyper",
                &h,
                "--out",
                m.to_str().unwrap(),
            ];
            if exact {
                args.push("--exact");
            }
            let o = run(&args);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            maps.push(GridMap::read_csv(&m).unwrap());
        }
        let (l, e) = (&maps[0], &maps[1]);
        assert!(e.variance.iter().all(|v| v.is_finite() && *v >= 0.0));
        let md = l
            .depth
            .iter()
            .zip(&e.depth)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let rt = l.total_variance() / e.total_variance();
        assert!(
            md < 0.1 && (0.8..1.25).contains(&rt),
            "depth {md}, variance ratio {rt}"
        );
    }

    /// A seeded bed, flat in places and rough in others: a gentle slope plus Fourier features
    /// of correlation length 4–8 m, weighted by a ramp along x (`patchy` false) or by smooth
    /// random patches (true).
    fn rough_bed(seed: u64, patchy: bool) -> impl Fn(f64, f64) -> f64 {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let l = 4.0 + 2.0 * (seed % 3) as f64;
        let mut feats = |n: usize, l: f64| -> Vec<(f64, f64, f64)> {
            (0..n)
                .map(|_| {
                    let a: f64 = rng.sample(rand_distr::StandardNormal);
                    let b: f64 = rng.sample(rand_distr::StandardNormal);
                    (a / l, b / l, rng.random::<f64>() * std::f64::consts::TAU)
                })
                .collect()
        };
        let (rough, patches) = (feats(60, l), feats(20, 20.0));
        let sum = |f: &[(f64, f64, f64)], x: f64, y: f64| {
            (2.0 / f.len() as f64).sqrt()
                * f.iter()
                    .map(|(a, b, c)| (a * x + b * y + c).cos())
                    .sum::<f64>()
        };
        move |x, y| {
            let w = if patchy {
                1.0 / (1.0 + (-4.0 * sum(&patches, x, y)).exp())
            } else {
                ((x - 20.0) / 60.0).clamp(0.0, 1.0)
            };
            10.0 + 0.02 * x + 1.5 * w * sum(&rough, x, y)
        }
    }

    /// Median variance over the roughest fifth of the cells (by the bed's true slope) over
    /// the flattest fifth's, and the rank correlation of variance with slope; cells within
    /// 4 m of the edge left out.
    fn contrast(map: &GridMap, bed: &dyn Fn(f64, f64) -> f64) -> (f64, f64) {
        let mut cells: Vec<(f64, f64)> = Vec::new();
        for k in 0..map.grid.len() {
            let (x, y) = map.grid.centre_of(k);
            if x < 4.0 || y < 4.0 || x > 96.0 || y > 56.0 {
                continue;
            }
            let h = 0.5;
            let gx = (bed(x + h, y) - bed(x - h, y)) / (2.0 * h);
            let gy = (bed(x, y + h) - bed(x, y - h)) / (2.0 * h);
            cells.push((gx.hypot(gy), map.variance[k]));
        }
        cells.sort_by(|a, b| a.0.total_cmp(&b.0));
        let n5 = cells.len() / 5;
        let median = |v: &[(f64, f64)]| {
            let mut m: Vec<f64> = v.iter().map(|c| c.1).collect();
            m.sort_by(f64::total_cmp);
            m[m.len() / 2]
        };
        let ratio = median(&cells[cells.len() - n5..]) / median(&cells[..n5]);
        let rank = |v: Vec<f64>| -> Vec<f64> {
            let mut idx: Vec<usize> = (0..v.len()).collect();
            idx.sort_by(|&i, &j| v[i].total_cmp(&v[j]));
            let mut r = vec![0.0; v.len()];
            for (pos, &i) in idx.iter().enumerate() {
                r[i] = pos as f64;
            }
            r
        };
        let rs = rank(cells.iter().map(|c| c.0).collect());
        let rv = rank(cells.iter().map(|c| c.1).collect());
        (ratio, super::correlation(&rs, &rv))
    }

    /// Augmented maps on seeded beds of varying roughness, hyperparameters learned (x/y length
    /// scales capped at `map.augmented_xy_factor` × the plain ones): the local map's
    /// rough/flat variance contrast is at least 80 % of the exact augmented GP's with its own
    /// learned hyperparameters on the same points, and rough ground gets clearly more variance.
    #[test]
    fn augmented_local_map_keeps_the_exact_gps_rough_flat_contrast() {
        use rand::{Rng, SeedableRng};
        let d = tempfile::tempdir().unwrap();
        let dp = d.path();
        let mut rows = Vec::new();
        for (seed, patchy) in [(1u64, false), (2, false), (4, true), (5, true)] {
            let bed = rough_bed(seed, patchy);
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(100 + seed);
            let mut csv = String::from("x,y,depth\n");
            // A 4 m lattice of soundings, 5 cm noise.
            for i in 0..25 {
                for j in 0..15 {
                    let (x, y) = (2.0 + 4.0 * i as f64, 2.0 + 4.0 * j as f64);
                    let z = bed(x, y) + 0.05 * rng.sample::<f64, _>(rand_distr::StandardNormal);
                    csv += &format!("{x},{y},{z}\n");
                }
            }
            let pts = write(dp, &format!("rough{seed}.csv"), &csv);
            let mut got = Vec::new();
            for exact in [false, true] {
                let m = dp.join(format!("aug{seed}{exact}.csv"));
                let mut args = vec![
                    "map",
                    "--points",
                    &pts,
                    "--bounds",
                    "0,0,100,60",
                    "--resolution",
                    "1",
                    "--augmented",
                    "--seed",
                    "1",
                    "--out",
                    m.to_str().unwrap(),
                ];
                if exact {
                    args.push("--exact");
                }
                let o = run(&args);
                assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
                got.push(contrast(&GridMap::read_csv(&m).unwrap(), &bed));
            }
            eprintln!(
                "bed {seed} ({}): local contrast {:.2} (rank corr with slope {:.2}), exact {:.2} ({:.2})",
                if patchy { "patches" } else { "ramp" },
                got[0].0,
                got[0].1,
                got[1].0,
                got[1].1
            );
            rows.push((got[0], got[1]));
        }
        for ((lc, lr), (ec, _)) in rows {
            assert!(lc >= 0.8 * ec, "local contrast {lc} against exact {ec}");
            assert!(
                lc > 1.3 && lr > 0.3,
                "rough ground gets more variance: {lc}, {lr}"
            );
        }
    }

    #[test]
    fn learns_and_writes_hyperparameters_that_read_back() {
        let d = tempfile::tempdir().unwrap();
        let dp = d.path();
        let pts = write(dp, "p.csv", &points_csv());
        let (m, h) = (dp.join("m.csv"), dp.join("learned.json"));
        let args = [
            "map",
            "--points",
            &pts,
            "--resolution",
            "1",
            "--seed",
            "4",
            "--augmented",
            "--out",
            m.to_str().unwrap(),
            "--hyper-out",
            h.to_str().unwrap(),
        ];
        let o = run(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let hy = bathyplan::gp::Hyper::read_json(&h).unwrap();
        assert_eq!(hy.dim(), 3);
        assert!(hy.log_marginal_likelihood.is_some_and(|l| l.is_finite()));
        // Same seed, same map, bit for bit.
        let first = std::fs::read(&m).unwrap();
        assert!(run(&args).status.success());
        assert_eq!(std::fs::read(&m).unwrap(), first);
    }
}

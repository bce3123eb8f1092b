//! GP map benchmarks against the targets: 5,000 cells from 20,000 points (≤ 0.1 s),
//! `refresh()` after one 100 m transect (≤ 20 ms), learning on 2,000 points (≤ 3 s).
//! The 10⁶-cell case is `benches/gp_large.rs` (one run, with peak memory).

mod common;
use common::cpu_seconds;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};

use bathyplan::gp::example::{example_points, sonar_points, Line, Sampling};
use bathyplan::gp::learn::{learn, LearnOptions};
use bathyplan::gp::{DepthMap, Hyper, MapConfig, MapMethod, TrainingSet};
use bathyplan::grid::Grid;
use bathyplan::lakebed::Lakebed;

/// About what learning finds on the example survey.
fn hyper() -> Hyper {
    Hyper::new(1.5, 0.05, vec![12.0, 6.7])
}

/// ~20,000 sonar-like points over the 100 m × 50 m paper site: four tracks.
fn points_20k() -> Vec<bathyplan::points::DepthPoint> {
    let tracks: Vec<Line> = [6.0, 18.5, 31.0, 43.5]
        .iter()
        .map(|&y| ((0.0, y), (100.0, y)))
        .collect();
    let swath = Sampling {
        half_width: 5.0,
        ping_spacing: 0.5,
        sample_spacing: 0.4,
        noise_std: 0.05,
    };
    sonar_points(&Lakebed::PaperSite, &tracks, &swath, 1)
}

/// Median CPU and wall time of `runs` calls of `f` (setup excluded), printed with `name`.
fn cpu_figure<S, T>(
    name: &str,
    runs: usize,
    mut setup: impl FnMut() -> S,
    mut f: impl FnMut(S) -> T,
) {
    let (mut cpu, mut wall) = (Vec::new(), Vec::new());
    for _ in 0..runs {
        let s = setup();
        let (c0, w0) = (cpu_seconds(), std::time::Instant::now());
        std::hint::black_box(f(s));
        cpu.push(cpu_seconds() - c0);
        wall.push(w0.elapsed().as_secs_f64());
    }
    cpu.sort_by(f64::total_cmp);
    wall.sort_by(f64::total_cmp);
    println!(
        "FIGURE {name}: median CPU {:.4} s, median wall {:.4} s over {runs} runs",
        cpu[runs / 2],
        wall[runs / 2]
    );
}

fn benches(c: &mut Criterion) {
    let grid = Grid::new(0.0, 0.0, 100.0, 50.0, 1.0).unwrap();
    let cfg = MapConfig::default();
    let pts = points_20k();
    println!("map_5000_cells: {} points", pts.len());
    // The default method, and the other one for comparison.
    let local = MapConfig {
        method: MapMethod::Local,
        ..cfg.clone()
    };
    let inducing = MapConfig {
        method: MapMethod::Inducing,
        ..cfg.clone()
    };
    for (name, c) in [("", &cfg), ("_local", &local), ("_inducing", &inducing)] {
        let mut m = DepthMap::new(grid, hyper(), c).unwrap();
        m.insert(&pts);
        m.refresh().unwrap();
        println!(
            "map_5000_cells{name}: inducing grid {}, total variance {:.5} m⁴",
            m.uses_inducing(),
            m.total_variance()
        );
        cpu_figure(
            &format!("map_5000_cells_from_20k_points{name}"),
            7,
            || (),
            |_| {
                let mut m = DepthMap::new(grid, hyper(), c).unwrap();
                m.insert(&pts);
                m.refresh().unwrap();
                m.total_variance()
            },
        );
    }
    // The same points as a reconstruction's (each with its own noise variance): errors shared
    // within map.point_error_length (the default) or independent.
    let own: Vec<_> = pts
        .iter()
        .map(|p| bathyplan::points::DepthPoint {
            noise_var: Some(0.0025),
            ..*p
        })
        .collect();
    let independent = MapConfig {
        point_error_length: 0.0,
        ..cfg.clone()
    };
    let shared_local = MapConfig {
        point_error_length: cfg.point_error_length,
        ..local.clone()
    };
    for (name, c) in [
        ("shared", &cfg),
        ("independent", &independent),
        ("shared_local", &shared_local),
    ] {
        cpu_figure(
            &format!("map_5000_cells_from_20k_own_noise_points_{name}"),
            7,
            || (),
            |_| {
                let mut m = DepthMap::new(grid, hyper(), c).unwrap();
                m.insert(&own);
                m.refresh().unwrap();
                m.total_variance()
            },
        );
    }
    c.bench_function("map_5000_cells_from_20k_points", |b| {
        b.iter(|| {
            let mut m = DepthMap::new(grid, hyper(), &cfg).unwrap();
            m.insert(&pts);
            m.refresh().unwrap();
            m.total_variance()
        })
    });

    // One more 100 m transect across the existing survey.
    let mut base = DepthMap::new(grid, hyper(), &cfg).unwrap();
    base.insert(&example_points(1));
    base.refresh().unwrap();
    let swath = Sampling {
        half_width: 6.0,
        ping_spacing: 0.5,
        sample_spacing: 0.5,
        noise_std: 0.05,
    };
    let transect = sonar_points(
        &Lakebed::PaperSite,
        &[((0.0, 16.0), (100.0, 16.0))],
        &swath,
        9,
    );
    {
        let mut m = base.clone();
        m.insert(&transect);
        let s = m.refresh().unwrap();
        println!("refresh_after_transect: {} points, {s:?}", transect.len());
    }
    for (name, c) in [("", &cfg), ("_local", &local), ("_inducing", &inducing)] {
        let mut base = DepthMap::new(grid, hyper(), c).unwrap();
        base.insert(&example_points(1));
        base.refresh().unwrap();
        cpu_figure(
            &format!("refresh_after_one_100m_transect{name}"),
            7,
            || base.clone(),
            |mut m| {
                m.insert(&transect);
                m.refresh().unwrap()
            },
        );
    }
    c.bench_function("refresh_after_one_100m_transect", |b| {
        b.iter_batched(
            || base.clone(),
            |mut m| {
                m.insert(&transect);
                m.refresh().unwrap()
            },
            BatchSize::LargeInput,
        )
    });

    let data = TrainingSet::from_points(&example_points(2));
    let mut opts = LearnOptions::plain(&cfg, 5);
    opts.learn_points = 2000;
    let h = learn(&data, &opts).unwrap();
    println!("learn_2000_points: {h:?}");
    cpu_figure(
        "learn_hyperparameters_2000_points",
        3,
        || (),
        |_| learn(&data, &opts).unwrap(),
    );
    let mut g = c.benchmark_group("learning");
    g.sample_size(10);
    g.bench_function("learn_hyperparameters_2000_points", |b| {
        b.iter(|| learn(&data, &opts).unwrap())
    });
    g.finish();
}

criterion_group!(gp, benches);
criterion_main!(gp);

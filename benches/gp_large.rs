//! The 1 km × 1 km benchmark: 10⁶ cells at 1 m from ~10⁶ sonar-like points (targets ≤ 20 s,
//! peak memory ≤ 2 GiB). One run (criterion's repetitions would take minutes); prints the
//! time of each stage and the process's peak resident memory (VmHWM).

mod common;
use common::cpu_seconds;
use std::time::Instant;

use bathyplan::gp::example::{sonar_points, Line, Sampling};
use bathyplan::gp::{DepthMap, Hyper, MapConfig, MapMethod};
use bathyplan::grid::Grid;
use bathyplan::lakebed::Lakebed;

fn vm_hwm() -> String {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM"))
                .map(|l| l.to_string())
        })
        .unwrap_or_else(|| "VmHWM unknown".into())
}

fn main() {
    // RUST_LOG=bathyplan=debug shows the solver's iterations.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_writer(std::io::stderr)
        .try_init();
    if std::env::args().any(|a| a == "--list") {
        println!("map_1e6_cells_from_1e6_points: bench");
        return;
    }
    // 25 east–west tracks 40 m apart with 30 m swaths (10 m gaps), pings every 0.8 m.
    let tracks: Vec<Line> = (0..25)
        .map(|k| {
            let y = 20.0 + 40.0 * k as f64;
            ((0.0, y), (1000.0, y))
        })
        .collect();
    let swath = Sampling {
        half_width: 15.0,
        ping_spacing: 0.8,
        sample_spacing: 1.0,
        noise_std: 0.05,
    };
    let t = Instant::now();
    let pts = sonar_points(&Lakebed::PaperSite, &tracks, &swath, 3);
    println!(
        "generated {} points in {:.2} s",
        pts.len(),
        t.elapsed().as_secs_f64()
    );
    let grid = Grid::new(0.0, 0.0, 1000.0, 1000.0, 1.0).unwrap();
    let hyper = Hyper::new(1.5, 0.05, vec![12.0, 6.7]);
    // BATHYPLAN_BENCH_METHOD = local | inducing picks the map method (default: the config's,
    // which for this map's 44,000-node grid is the local method); `inducing` is the
    // iterative solve.
    let mut cfg = MapConfig::default();
    match std::env::var("BATHYPLAN_BENCH_METHOD").as_deref() {
        Ok("local") => cfg.method = MapMethod::Local,
        Ok("inducing") => {
            cfg.method = MapMethod::Inducing;
            cfg.inducing_iterative = true;
            cfg.inducing_iterative_max_nodes = bathyplan::gp::gridgp::MAX_NODES;
        }
        Ok(other) => panic!("BATHYPLAN_BENCH_METHOD = {other}: local or inducing"),
        Err(_) => {}
    }
    println!("method {:?}", cfg.method);
    let (t, c0) = (Instant::now(), cpu_seconds());
    let mut m = DepthMap::new(grid, hyper, &cfg).unwrap();
    println!("inducing grid: {}", m.uses_inducing());
    m.insert(&pts);
    let t_insert = t.elapsed().as_secs_f64();
    drop(pts);
    let s = m.refresh().unwrap();
    let total = t.elapsed().as_secs_f64();
    println!(
        "map_1e6_cells_from_1e6_points: {} cells, {} bins, insert {:.2} s, insert+refresh {:.2} s wall (target ≤ 20 s), {:.2} s CPU, total variance {:.1} m⁴, {}",
        s.cells,
        s.bins,
        t_insert,
        total,
        cpu_seconds() - c0,
        m.total_variance(),
        vm_hwm()
    );
    // Incremental: one more 100 m transect (in a gap) into the big map.
    let transect = sonar_points(
        &Lakebed::PaperSite,
        &[((450.0, 40.0), (550.0, 40.0))],
        &Sampling {
            half_width: 6.0,
            ping_spacing: 0.5,
            sample_spacing: 0.5,
            noise_std: 0.05,
        },
        4,
    );
    let (t, c0) = (Instant::now(), cpu_seconds());
    m.insert(&transect);
    let s = m.refresh().unwrap();
    println!(
        "refresh_after_one_100m_transect_in_1km_map: {} points, {} of {} cells recomputed, {:.3} s wall, {:.3} s CPU, {}",
        transect.len(),
        s.cells,
        grid.len(),
        t.elapsed().as_secs_f64(),
        cpu_seconds() - c0,
        vm_hwm()
    );
}

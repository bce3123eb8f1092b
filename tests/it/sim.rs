//! `bathyplan sim`: offline recordings (reproducibility, formats, ground truth) and scenario
//! errors.

use std::path::Path;

use crate::common::run;

fn write_plan(dir: &Path) -> std::path::PathBuf {
    let p = dir.join("plan.json");
    std::fs::write(
        &p,
        r#"{"dives":[{"start":[20,10],"end":[80,40]},{"start":[80,30],"end":[30,30]}]}"#,
    )
    .unwrap();
    p
}

fn record(dir: &Path, plan: &Path, extra: &[&str]) {
    let mut args = vec![
        "sim",
        "--record",
        dir.to_str().unwrap(),
        "--plan",
        plan.to_str().unwrap(),
        "--duration",
        "40",
    ];
    args.extend_from_slice(extra);
    let out = run(&args);
    assert!(
        out.status.success(),
        "sim failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn same_seed_gives_identical_recordings_and_another_seed_other_noise() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = write_plan(tmp.path());
    let (a, b, c) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("c"),
    );
    record(&a, &plan, &["--seed", "5"]);
    record(&b, &plan, &["--seed", "5"]);
    record(&c, &plan, &["--seed", "6"]);
    let read = |d: &Path, f: &str| std::fs::read(d.join(f)).unwrap();
    for f in ["sonar.81s", "dvl.pd0", "trajectory.csv", "bed.asc"] {
        assert_eq!(read(&a, f), read(&b, f), "{f} differs between equal seeds");
    }
    assert_ne!(read(&a, "sonar.81s"), read(&c, "sonar.81s"));
    assert_ne!(read(&a, "dvl.pd0"), read(&c, "dvl.pd0"));
    // The noise differs, the flight does not.
    assert_eq!(read(&a, "trajectory.csv"), read(&c, "trajectory.csv"));
    // 40 s at 10 pings/s of 640-byte records.
    assert_eq!(read(&a, "sonar.81s").len(), 400 * 640);
    let traj = bathyplan::sim::truth::read_trajectory(&a.join("trajectory.csv")).unwrap();
    assert_eq!(traj.len(), 400);
    // Ground truth agrees with the bed file: depth + altitude is the bed under the vehicle.
    let bed = bathyplan::grid::AscGrid::read(&a.join("bed.asc")).unwrap();
    let bed = bathyplan::lakebed::Lakebed::Grid(bed);
    for r in traj.iter().step_by(37) {
        let d = bed.depth(r.x, r.y).unwrap();
        assert!((r.depth + r.altitude - d).abs() < 0.05, "{r:?} vs bed {d}");
    }
}

#[test]
fn bad_scenarios_name_the_key() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = write_plan(tmp.path());
    let sc = tmp.path().join("bad.toml");
    std::fs::write(&sc, "[dvl]\nrate = 5.0\nmax_rnge = 20\n").unwrap();
    let d = tmp.path().join("out");
    let args = |s: &Path| {
        vec![
            "sim".to_string(),
            "--scenario".into(),
            s.display().to_string(),
            "--record".into(),
            d.display().to_string(),
            "--plan".into(),
            plan.display().to_string(),
        ]
    };
    let a = args(&sc);
    let out = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        err.contains("bad.toml:3") && err.contains("max_rnge"),
        "{err}"
    );
    std::fs::write(&sc, "[sonar]\nping_rate = -1\n").unwrap();
    let out = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("sonar.ping_rate"), "{err}");
    std::fs::write(&sc, "[lakebed]\nfile = \"missing.asc\"\n").unwrap();
    let out = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("missing.asc"), "{err}");
    // Regression: an empty plan's error named the record directory, not the plan.
    std::fs::write(&plan, "{\"dives\":[]}").unwrap();
    std::fs::write(&sc, "").unwrap();
    let out = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("{}: the plan has no dives", plan.display())),
        "{err}"
    );
}

#[test]
fn a_gridded_lakebed_is_flown_and_written_back() {
    let tmp = tempfile::tempdir().unwrap();
    let plan = write_plan(tmp.path());
    // A 100 × 50 m bed at 2 m cells, placed 10 m west and 5 m south of the origin.
    let grid = bathyplan::grid::Grid::new(-10.0, -5.0, 110.0, 55.0, 2.0).unwrap();
    let asc = bathyplan::lakebed::Lakebed::Bump {
        depth: 12.0,
        cx: 50.0,
        cy: 25.0,
        height: 4.0,
        sigma: 10.0,
    }
    .to_asc(grid);
    let f = tmp.path().join("lake.asc");
    asc.write(&f).unwrap();
    let d = tmp.path().join("rec");
    record(
        &d,
        &plan,
        &["--lakebed", f.to_str().unwrap(), "--origin", "47.1,8.3"],
    );
    let back = bathyplan::grid::AscGrid::read(&d.join("bed.asc")).unwrap();
    assert_eq!(back.grid, asc.grid);
    let traj = bathyplan::sim::truth::read_trajectory(&d.join("trajectory.csv")).unwrap();
    let alt = traj.last().unwrap().altitude;
    assert!(alt > 5.0 && alt < 14.0, "{alt}");
}

/// Errors of reconstructed points against the true bed, with each point's distance from the
/// nearest submerged track position and what a flat bed at that track position's nadir depth
/// would have predicted (the baseline a reconstruction must beat).
pub struct SwathErrors {
    pub err: Vec<f64>,
    pub baseline: Vec<f64>,
    pub dist: Vec<f64>,
    /// The reconstruction's own 1σ of each point.
    pub sigma: Vec<f64>,
}

impl SwathErrors {
    pub fn compute(points: &Path, bed: &bathyplan::lakebed::Lakebed, traj: &Path) -> Self {
        let pts = bathyplan::points::read_points_csv(points).unwrap();
        let track: Vec<_> = bathyplan::sim::truth::read_trajectory(traj)
            .unwrap()
            .into_iter()
            .filter(|r| r.depth > 0.5)
            .step_by(3)
            .collect();
        assert!(!track.is_empty());
        let mut e = SwathErrors {
            err: Vec::new(),
            baseline: Vec::new(),
            dist: Vec::new(),
            sigma: Vec::new(),
        };
        for p in &pts {
            let Some(truth) = bed.depth(p.x, p.y) else {
                continue;
            };
            let near = track
                .iter()
                .min_by(|a, b| {
                    let da = (a.x - p.x).hypot(a.y - p.y);
                    let db = (b.x - p.x).hypot(b.y - p.y);
                    da.total_cmp(&db)
                })
                .unwrap();
            e.err.push(p.depth - truth);
            e.baseline.push(near.depth + near.altitude - truth);
            e.dist.push((near.x - p.x).hypot(near.y - p.y));
            e.sigma.push(p.noise_var.unwrap_or(f64::NAN).sqrt());
        }
        e
    }

    /// Share of the points within `[lo, hi)` metres of the track whose error is within twice
    /// their reported σ (≈ 0.95 if the noise variance is honest and errors Gaussian).
    pub fn within_2_sigma(&self, lo: f64, hi: f64) -> f64 {
        let (mut k, mut n) = (0usize, 0usize);
        for i in 0..self.err.len() {
            if self.dist[i] >= lo && self.dist[i] < hi {
                n += 1;
                k += (self.err[i].abs() <= 2.0 * self.sigma[i]) as usize;
            }
        }
        k as f64 / n.max(1) as f64
    }

    /// (RMSE, baseline RMSE, count) of points within `[lo, hi)` metres of the track.
    pub fn rmse(&self, lo: f64, hi: f64) -> (f64, f64, usize) {
        let (mut s, mut b, mut n) = (0.0, 0.0, 0usize);
        for k in 0..self.err.len() {
            if self.dist[k] >= lo && self.dist[k] < hi {
                s += self.err[k].powi(2);
                b += self.baseline[k].powi(2);
                n += 1;
            }
        }
        (
            (s / n.max(1) as f64).sqrt(),
            (b / n.max(1) as f64).sqrt(),
            n,
        )
    }
}

/// `bathyplan recon` on `DIR/sonar.81s` and `DIR/dvl.pd0`; nothing may be dropped.
pub fn recon(rec: &Path, out: &Path) {
    recon_with(rec, out, &[]);
}

/// `recon` with extra arguments (such as `--config`).
pub fn recon_with(rec: &Path, out: &Path, extra: &[&str]) {
    let (sonar, dvl) = (rec.join("sonar.81s"), rec.join("dvl.pd0"));
    let mut args = extra.to_vec();
    args.extend([
        "recon",
        "--sonar",
        sonar.to_str().unwrap(),
        "--dvl",
        dvl.to_str().unwrap(),
        "--dvl-format",
        "pd0",
        "--origin",
        "45.5,-73.6",
        "--out",
        out.to_str().unwrap(),
    ]);
    let o = run(&args);
    assert!(
        o.status.success(),
        "recon failed: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("dropped: none"), "{text}");
}

#[test]
fn recon_of_a_recorded_dive_over_a_rough_bed_stays_near_the_truth() {
    let tmp = tempfile::tempdir().unwrap();
    let mut report = String::new();
    // The whole swath is measured, not only the default reach (`plan.swath_max`).
    let whole = tmp.path().join("whole-swath.toml");
    std::fs::write(&whole, "[recon]\nmax_ground_range = 1000.0\n").unwrap();
    // The paper site along its length (across its diagonal ridge, past its valley); the
    // straight ridge from 10 m beside it, so its relief is across track.
    // Bounds: (within 10 m of the track, 10-20 m, whole swath) RMSE, m; and the least share
    // of points within 2σ of the truth.
    for (bed, name, dive, max, min_2s) in [
        (
            bathyplan::lakebed::Lakebed::PaperSite,
            "paper-site",
            "[10,25],\"end\":[90,25]",
            // Measured 0.65 / 1.69 / 1.69 m (recon11b's depression term: 1.68 / 1.68;
            // recon10b's gain fits weighed by the relief they would need: was 0.70 / 1.86 /
            // 1.87).
            [1.0, 2.0, 1.9],
            // 0.92 measured (0.93 before recon10b: its smaller gains leave the far range less
            // spread; 0.94 with the undetermined gain's spread, recon4's tilt variance 0.90;
            // was 0.73).
            0.9,
        ),
        (
            bathyplan::lakebed::Lakebed::built_in("ridge").unwrap(),
            "ridge",
            "[40,5],\"end\":[40,45]",
            // Measured 0.32 / 0.40 / 0.60 m (recon11b: the fusion's depression term with the
            // regional slope held rigid only as far as the DVL's cross-track curvature allows;
            // was 0.43 / 0.43 / 0.55, the far side beyond the delivered 20 m a little worse.
            // recon7b's rigid regional slope where the DVL tilt holds: was 0.28 / 0.49 / 0.73).
            [0.45, 1.15, 1.4],
            // 0.99 measured (recon7b; 1.00 recon4, was 0.96).
            0.97,
        ),
        (
            bathyplan::lakebed::Lakebed::built_in("flat").unwrap(),
            "flat",
            "[10,25],\"end\":[90,25]",
            // The seeded 5 % reflectivity field, mostly normalised away as albedo (before:
            // 0.84 m whole swath, a port-deep / starboard-shallow tilt; noise-free: 0.09 m).
            [0.35, 0.7, 0.75],
            0.9,
        ),
    ] {
        let plan = tmp.path().join(format!("{name}.json"));
        std::fs::write(&plan, format!("{{\"dives\":[{{\"start\":{dive}}}]}}")).unwrap();
        let sc = tmp.path().join(format!("{name}.toml"));
        std::fs::write(&sc, format!("[lakebed]\nname = \"{name}\"\n")).unwrap();
        let rec = tmp.path().join(name);
        let out = tmp.path().join(format!("{name}.csv"));
        let o = run(&[
            "sim",
            "--scenario",
            sc.to_str().unwrap(),
            "--record",
            rec.to_str().unwrap(),
            "--plan",
            plan.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        recon_with(&rec, &out, &["--config", whole.to_str().unwrap()]);
        let e = SwathErrors::compute(&out, &bed, &rec.join("trajectory.csv"));
        if name == "paper-site" {
            // By default the points reach as far as the planner assumes (swath_max 20 m), and
            // they are the whole swath's points within it.
            let near_out = tmp.path().join("default-reach.csv");
            recon(&rec, &near_out);
            let d = SwathErrors::compute(&near_out, &bed, &rec.join("trajectory.csv"));
            let reach = d.dist.iter().cloned().fold(0.0, f64::max);
            let within = e.dist.iter().filter(|&&x| x <= 20.0).count();
            // Distances are to the true track, so a point's navigation error adds up to ~1 m
            // (measured reach 21.0 m).
            let beyond = e.dist.iter().filter(|&&x| x > 22.0).count();
            assert!(
                reach <= 21.5 && beyond > 1000,
                "reach {reach:.2} m, {beyond} beyond"
            );
            assert!(
                d.dist.len().abs_diff(within) * 100 <= within,
                "{} default points against {within} of the whole swath within 20 m",
                d.dist.len()
            );
        }
        let (near, near_base, n_near) = e.rmse(0.0, 10.0);
        let (mid, mid_base, _) = e.rmse(10.0, 20.0);
        let (all, all_base, n_all) = e.rmse(0.0, 30.0);
        let in2s = e.within_2_sigma(0.0, 30.0);
        report += &format!(
            "{name}: RMSE within 10 m of the track {near:.2} m ({n_near} points; flat-at-nadir baseline {near_base:.2}), 10-20 m {mid:.2} (baseline {mid_base:.2}), whole swath {all:.2} m ({n_all}; baseline {all_base:.2}); within 2 sigma {in2s:.2}\n"
        );
        assert!(n_near > 1500 && n_all > 8000, "{report}");
        assert!(
            near < max[0] && mid < max[1] && all < max[2] && in2s > min_2s,
            "{report}"
        );
        if name != "flat" {
            // It sees the relief: better than assuming the bed flat at the nadir depth,
            // near the track and 10-20 m out (and over the whole paper site; beyond 20 m
            // the ridge's far side, in its shadow, is not).
            assert!(near < near_base && mid < mid_base, "{report}");
            assert!(name != "paper-site" || all < all_base, "{report}");
        }
    }
    eprintln!("{report}");
}

//! `bathyplan experiment`: reproducible by seed through the whole pipeline (simulated sonar →
//! reconstruction → map → plan), the oracle arm's variance planning beating the baselines on
//! the built-in beds, and the report, `metrics.json` and PNGs written and decodable.

use std::path::Path;

use bathyplan::config::Config;
use bathyplan::experiment::{self, DepthSource, ExperimentSettings, Kind, Site};
use bathyplan::grid::Grid;
use bathyplan::lakebed::Lakebed;
use serde_json::Value;

use crate::common::run;

/// A small gridded bed (60 m × 30 m, a mound on a slope) so the sonar arm stays cheap.
fn write_bed(dir: &Path) -> String {
    let grid = Grid::new(0.0, 0.0, 60.0, 30.0, 1.0).unwrap();
    let bed = Lakebed::Bump {
        depth: 9.0,
        cx: 40.0,
        cy: 12.0,
        height: 2.5,
        sigma: 6.0,
    };
    let p = dir.join("bed.asc");
    bed.to_asc(grid).write(&p).unwrap();
    p.to_str().unwrap().to_string()
}

fn experiment(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Decode a PNG: (width, height, RGB8 pixels).
fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut r = png::Decoder::new(std::io::BufReader::new(f))
        .read_info()
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn distinct_colours(rgb: &[u8]) -> usize {
    let mut c: Vec<[u8; 3]> = rgb.chunks(3).map(|p| [p[0], p[1], p[2]]).collect();
    c.sort_unstable();
    c.dedup();
    c.len()
}

#[test]
fn the_same_seed_gives_identical_metrics_through_the_sonar_pipeline() {
    let tmp = tempfile::tempdir().unwrap();
    let bed = write_bed(tmp.path());
    let dir = |n: &str| tmp.path().join(n).to_str().unwrap().to_string();
    let common = [
        "experiment",
        "dives",
        "--lakebed",
        bed.as_str(),
        "--dive-length",
        "30",
        "--no-ablations",
    ];
    for (name, seeds) in [("a", "1"), ("b", "1"), ("c", "2")] {
        let mut args: Vec<&str> = common.to_vec();
        let d = dir(name);
        args.extend(["--seeds", seeds, "--out", d.as_str()]);
        experiment(&args);
    }
    let read = |n: &str| std::fs::read_to_string(tmp.path().join(n).join("metrics.json")).unwrap();
    let (a, b, c) = (read("a"), read("b"), read("c"));
    assert_eq!(a, b, "same seed, different metrics");
    let (a, c): (Value, Value) = (
        serde_json::from_str(&a).unwrap(),
        serde_json::from_str(&c).unwrap(),
    );
    assert_eq!(a["experiment"], "dives");
    assert_eq!(a["lakebed"], "bed.asc");
    let runs = a["runs"].as_array().unwrap();
    // Four strategies × two sources, seed 1; with --seeds 2 seed 1's runs come first, equal.
    assert_eq!(runs.len(), 8);
    assert_eq!(&c["runs"].as_array().unwrap()[..8], &runs[..]);
    let seed2: Vec<&Value> = c["runs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["seed"] == 2)
        .collect();
    assert_eq!(seed2.len(), 8);
    // Another seed is other noise: the sonar arm's numbers differ.
    let sonar = |rs: &[&Value]| -> Vec<f64> {
        rs.iter()
            .filter(|r| r["depth_source"] == "sonar")
            .flat_map(|r| r["dives"].as_array().unwrap().iter())
            .map(|d| d["rmse"].as_f64().unwrap())
            .collect()
    };
    let s1: Vec<&Value> = runs.iter().collect();
    assert_ne!(sonar(&s1), sonar(&seed2));
    for r in runs {
        let s = r["strategy"].as_str().unwrap();
        assert!(
            ["variance", "overlap", "lawnmower", "exhaustive"].contains(&s),
            "{s}"
        );
        assert!(["sonar", "oracle"].contains(&r["depth_source"].as_str().unwrap()));
        let dives = r["dives"].as_array().unwrap();
        for (k, d) in dives.iter().enumerate() {
            assert_eq!(d["n"], k + 1);
            assert!(d["total_variance"].as_f64().unwrap() >= 0.0);
            assert!(d["rmse"].as_f64().unwrap().is_finite());
        }
        // Variance never grows as dives are added (fixed hyperparameters, more data).
        let tv: Vec<f64> = dives
            .iter()
            .map(|d| d["total_variance"].as_f64().unwrap())
            .collect();
        assert!(
            tv.windows(2).all(|w| w[1] <= w[0] * (1.0 + 1e-9)),
            "{s}: {tv:?}"
        );
    }
}

#[test]
fn oracle_variance_planning_ends_below_lawnmower_and_overlap_on_built_in_beds() {
    let cfg = Config::default();
    let settings = ExperimentSettings {
        seeds: 2,
        sources: vec![DepthSource::Oracle],
        ablations: false,
        ..ExperimentSettings::default()
    };
    for bed in ["paper-site", "bump"] {
        let site = Site::built_in(bed, cfg.map.resolution).unwrap().unwrap();
        let out = experiment::run(Kind::Dives, &site, &cfg, &settings).unwrap();
        let m = &out.metrics;
        for seed in 1..=2 {
            let last = |s: &str| {
                m.runs
                    .iter()
                    .find(|r| r.strategy == s && r.seed == seed)
                    .unwrap()
                    .dives
                    .last()
                    .copied()
                    .unwrap()
            };
            let (v, o, l) = (last("variance"), last("overlap"), last("lawnmower"));
            assert_eq!((v.n, o.n, l.n), (6, 6, 6));
            assert!(
                v.total_variance < o.total_variance && v.total_variance < l.total_variance,
                "{bed} seed {seed}: variance {} vs overlap {} and lawnmower {}",
                v.total_variance,
                o.total_variance,
                l.total_variance
            );
        }
    }
}

#[test]
fn replan_report_and_figures_are_written_and_decode() {
    let tmp = tempfile::tempdir().unwrap();
    let bed = write_bed(tmp.path());
    let out = tmp.path().join("out");
    let stdout = experiment(&[
        "experiment",
        "replan",
        "--lakebed",
        &bed,
        "--sources",
        "oracle",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(stdout.contains("experiment replan on bed.asc"), "{stdout}");
    let m: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["experiment"], "replan");
    let names: Vec<&str> = m["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["strategy"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["replan-0", "replan-1", "replan-2", "selective"]);
    for r in m["runs"].as_array().unwrap() {
        // Two crossing lines first, then the budget of six.
        assert_eq!(r["dives"].as_array().unwrap().len(), 8);
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("| oracle | selective | 8 |"), "{md}");
    // The square of a 60 × 30 m bed at 1 m is 30 × 30 cells.
    let cell = bathyplan::report::heatmap::cell_px(&Grid::new(0.0, 0.0, 30.0, 30.0, 1.0).unwrap());
    let mut pngs = 0;
    for e in std::fs::read_dir(&out).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "png") {
            let (w, h, rgb) = decode_png(&p);
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if name.starts_with("rmse") || name.starts_with("variance") {
                assert_eq!((w, h), (640, 400), "{name}");
            } else {
                // The map, then a colour bar and its labels to the right.
                assert!(w > 30 * cell + 40 && h >= 30 * cell, "{name}: {w} × {h}");
            }
            assert!(distinct_colours(&rgb) > 8, "{name} looks blank");
            assert!(
                md.contains(&format!("]({name})")),
                "{name} not in report.md"
            );
            pngs += 1;
        }
    }
    // truth, depth, error, 4 × tracks, 2 charts.
    assert_eq!(pngs, 9);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(html.matches("src=\"data:image/png;base64,").count(), pngs);
}

#[test]
fn bad_arguments_are_one_line_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let o = tmp.path().join("o");
    let o = o.to_str().unwrap();
    for (args, needle) in [
        (vec!["--lakebed", "moon"], "not a built-in bed"),
        (vec!["--lakebed", "flat", "--swath", "5,2"], "swath"),
        (vec!["--lakebed", "flat", "--sources", "lidar"], "lidar"),
        (
            vec!["--lakebed", "flat", "--dive-length", "500"],
            "dive length",
        ),
    ] {
        let mut a = vec!["experiment", "dives", "--out", o];
        a.extend(args);
        let out = run(&a);
        assert_eq!(out.status.code(), Some(2), "{a:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(needle) && err.lines().count() == 1,
            "{a:?}: {err}"
        );
    }
}

#[test]
fn replanning_policies_agree_where_they_must() {
    let cfg = Config::default();
    let tmp = tempfile::tempdir().unwrap();
    let asc = bathyplan::grid::AscGrid::read(Path::new(&write_bed(tmp.path()))).unwrap();
    let site = Site::from_asc("bed.asc", asc, 1.0).unwrap();
    for threshold in [1e9, 0.0] {
        let settings = ExperimentSettings {
            sources: vec![DepthSource::Oracle],
            selective_threshold: threshold,
            ..ExperimentSettings::default()
        };
        let out = experiment::run(Kind::Replan, &site, &cfg, &settings).unwrap();
        let run = |s: &str| {
            out.finals
                .iter()
                .find(|f| f.strategy == s)
                .unwrap_or_else(|| panic!("{s}"))
        };
        let (r0, r1, r2, sel) = (
            run("replan-0"),
            run("replan-1"),
            run("replan-2"),
            run("selective"),
        );
        // Two crossing lines, then six distinct candidates.
        for f in [r0, r1, r2, sel] {
            assert_eq!(f.flown.len(), 8, "{}", f.strategy);
            for (i, a) in f.flown.iter().enumerate() {
                assert!(
                    f.flown[..i].iter().all(|b| b != a),
                    "{} flew a dive twice",
                    f.strategy
                );
            }
        }
        // Before their first re-plan every policy flies the same first plan.
        assert_eq!(r1.flown[..5], r0.flown[..5]);
        assert_eq!(r2.flown[..4], r0.flown[..4]);
        if threshold > 1e6 {
            // Never worth re-planning: selective keeps the first plan.
            assert_eq!(sel.flown, r0.flown);
        }
        let m = &out.metrics;
        let series = |s: &str| &m.runs.iter().find(|r| r.strategy == s).unwrap().dives;
        assert_eq!(series("replan-1")[..5], series("replan-0")[..5]);
    }
}

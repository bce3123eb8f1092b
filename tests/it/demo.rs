//! `bathyplan demo` end to end on a short budget: the simulator and the daemon fly a whole
//! mission, the report embeds PNGs that decode at the sizes the page states, and the summary
//! agrees with the files the mission left (the map against the simulator's own bed).

use std::path::Path;

use base64::Engine;
use bathyplan::grid::{AscGrid, GridMap};

use crate::common::bathyplan;
use crate::daemon::rmse_against_truth;

/// Decode a PNG: (width, height, RGB8 pixels).
fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let mut r = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .expect("a PNG");
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The embedded figures of an HTML page: (width, height) attributes and the PNG bytes.
fn embedded(html: &str) -> Vec<(u32, u32, Vec<u8>)> {
    let mut out = Vec::new();
    for part in html.split("<img src=\"data:image/png;base64,").skip(1) {
        let (b64, rest) = part.split_once('"').unwrap();
        let attr = |k: &str| -> u32 {
            let v = rest.split(&format!("{k}=\"")).nth(1).unwrap();
            v.split('"').next().unwrap().parse().unwrap()
        };
        let png = base64::engine::general_purpose::STANDARD
            .decode(b64)
            .unwrap();
        out.push((attr("width"), attr("height"), png));
    }
    out
}

/// The first number after `key` in `line`.
fn number_after(line: &str, key: &str) -> f64 {
    let rest = line
        .split_once(key)
        .unwrap_or_else(|| panic!("`{key}` in `{line}`"))
        .1;
    let num: String = rest
        .trim_start()
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == '.' || *c == '-')
        .collect();
    num.parse()
        .unwrap_or_else(|_| panic!("a number after `{key}` in `{line}`"))
}

#[test]
fn demo_flies_a_short_mission_and_writes_a_report_that_agrees_with_it() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("demo-out");
    let run = bathyplan()
        .args(["demo", "--budget", "4", "--seed", "2", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{stdout}\n{stderr}");
    println!("{stdout}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 5, "{stdout}");

    // The mission the daemon reports: completed, the whole budget, initial then planned.
    let state = out.join("state");
    let mission: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(state.join("mission.json")).unwrap())
            .unwrap();
    assert_eq!(mission["status"], "completed", "{mission}");
    let dives = mission["dives"].as_array().unwrap();
    assert_eq!(dives.len(), 4);
    assert!(dives[..2].iter().all(|d| d["source"] == "initial"));
    assert!(dives[2..].iter().all(|d| d["source"] == "planned"));

    // Line 1: the dives, as mission.json has them.
    assert!(
        lines[0].starts_with("dives flown: 4 of 4 (2 initial, 2 chosen by the planner")
            && lines[0].contains("mission completed"),
        "{}",
        lines[0]
    );
    // Line 2: the RMSE of the daemon's final map against the simulator's bed, recomputed
    // here from the files, and below the flat guess: a constant at the bed's mean depth is
    // the best map that knows nothing of the bed's shape, so beating it means the sonar's
    // depths reached the map. (Cells no dive saw stay near the prior mean, about that guess.)
    let map = GridMap::read_csv(&state.join("map.csv")).unwrap();
    let bed = AscGrid::read(&out.join("sim/truth/bed.asc")).unwrap();
    let (rmse, flat) = rmse_against_truth(&map, &bed);
    let said = number_after(lines[1], "final map RMSE:");
    let said_flat = number_after(lines[1], "mean depth:");
    assert!(said.is_finite() && said > 0.0, "{}", lines[1]);
    // The bed file is sampled at 0.5 m, the summary's truth at the map's cell centres.
    assert!((said - rmse).abs() < 0.05 + 0.1 * rmse, "{said} vs {rmse}");
    assert!(
        (said_flat - flat).abs() < 0.05 + 0.1 * flat,
        "{said_flat} vs {flat}"
    );
    // Measured at this budget (paper site, seeds 1–5): 0.47–0.56 m against a flat guess of
    // 1.73 m. (With one initial line and two planned, `--budget 3`, most of the bed is never
    // seen and the map, following the exact GP, ends near the flat guess: 1.45–1.83 m.)
    assert!(rmse < 0.5 * flat, "map RMSE {rmse} m, flat guess {flat} m");
    // Line 3: the daemon's total variance is the one in mission.json.
    let tv = number_after(lines[2], "total variance:");
    let tv_mission = mission["final_total_variance"].as_f64().unwrap();
    assert!(
        (tv - tv_mission).abs() <= 0.05 + 1e-3 * tv_mission,
        "{tv} vs {tv_mission}"
    );
    let cmp_tv = number_after(lines[2], "comparison model: total variance");
    // Line 4: the lawnmower's figures are positive and finite, like the mission's.
    let lawn_tv = number_after(lines[3], "lawnmower at the same budget: total variance");
    let lawn_rmse = number_after(lines[3], "RMSE");
    for v in [tv, cmp_tv, lawn_tv, lawn_rmse] {
        assert!(v.is_finite() && v > 0.0, "{stdout}");
    }
    // The lawnmower's map comes from the same sonar pipeline: no worse than half again the
    // flat guess (a loose sanity bound; it need not beat the mission).
    assert!(lawn_rmse < flat * 1.5, "{}", lines[3]);
    // Line 5: the time.
    assert!(lines[4].starts_with("time: ") && number_after(lines[4], "time:") > 0.0);

    // The report: self-contained, seven figures that decode at the sizes the page states and
    // equal the PNGs written beside it.
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(!html.contains("src=\"http") && !html.contains("src=\"file"));
    let figs = embedded(&html);
    let names = [
        "truth.png",
        "depth.png",
        "variance.png",
        "error.png",
        "tracks.png",
        "total_variance.png",
        "rmse.png",
    ];
    assert_eq!(figs.len(), names.len());
    let (nx, ny) = (map.grid.nx as u32, map.grid.ny as u32);
    let mut found = vec![];
    for (w, h, png) in &figs {
        let (dw, dh, rgb) = decode_png(png);
        assert_eq!((dw, dh), (*w, *h));
        let mut colours: Vec<&[u8]> = rgb.chunks(3).collect();
        colours.sort_unstable();
        colours.dedup();
        assert!(colours.len() > 10, "a near-blank figure");
        let name = names
            .iter()
            .find(|n| std::fs::read(out.join(n)).unwrap() == *png)
            .expect("each embedded figure is also a file beside the page");
        found.push(*name);
        if matches!(*name, "total_variance.png" | "rmse.png") {
            assert_eq!((dw, dh), (640, 400), "{name}: the charts' size");
        } else {
            // A map panel: 10 px margins around whole pixels per cell, a colour bar beside.
            let cell = (dh - 20) / ny;
            assert!(cell >= 1 && (dh - 20) % ny == 0, "{name}: {dw} × {dh}");
            assert!(
                dw > nx * cell + 40 && dw < nx * cell + 200,
                "{name}: {dw} × {dh}"
            );
        }
    }
    found.sort();
    found.dedup();
    assert_eq!(found.len(), names.len());
    assert!(Path::new(&out.join("sim/scenario.toml")).exists());
}

/// A missing lakebed file, a bad policy or budget: one clear error naming it, exit 2,
/// nothing written.
#[test]
fn demo_refuses_bad_input_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let missing = tmp.path().join("no-such-bed.asc");
    let bad = tmp.path().join("bad.asc");
    std::fs::write(&bad, "ncols 4\nnrows 2\nxllcorner 0\n").unwrap();
    let cases: [(Vec<&str>, &str); 4] = [
        (
            vec!["--lakebed", missing.to_str().unwrap()],
            "no-such-bed.asc",
        ),
        (vec!["--lakebed", bad.to_str().unwrap()], "bad.asc"),
        (vec!["--policy", "sometimes"], "sometimes"),
        (vec!["--budget", "1"], "--budget 1"),
    ];
    for (args, expect) in cases {
        let o = bathyplan()
            .arg("demo")
            .args(&args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(expect), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?}: wrote {}", out.display());
    }
}

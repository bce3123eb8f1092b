//! Reconstruction end to end: a forward Lambertian sonar model over synthetic beds (written
//! here, apart from the inversion), the real Iver2 XTF, and the `bathyplan recon` command.

use bathyplan::geo::{LatLon, LocalFrame};
use bathyplan::lakebed::Lakebed;
use bathyplan::nav::Pose;
use bathyplan::points::{read_points_csv, DepthPoint};
use bathyplan::sonar::recon::{port_stored_far_first, Reconstructor};
use bathyplan::sonar::xtf::XtfDecoder;
use bathyplan::sonar::{Ping, PingNav, ReconConfig};
use bathyplan::stream::Decoder;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use std::path::Path;
use std::process::Output;

use crate::common::{data, need_data, run};

mod fingerprint;
mod terrain;
mod terrain_map;

/// `bathyplan recon --sonar SONAR --out OUT` plus `extra` arguments.
fn recon(sonar: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "recon",
        "--sonar",
        sonar.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

const SAMPLES: usize = 1024;
const RANGE: f64 = 30.0;
const VEHICLE_DEPTH: f64 = 2.0;

/// A sidescan transducer tilted down: strong at 25° depression, ~10 % at nadir.
fn beam_pattern(beta: f64) -> f64 {
    0.1 + (-((beta.to_degrees() - 25.0) / 20.0).powi(2)).exp()
}

/// Forward model of one side: cast the fan's cross-section of the bed outward from nadir,
/// keep what the sonar can see (depression strictly decreasing outward; the rest is
/// shadow), and bin `K·Φ(β)·R·cos θ` by slant range, with 2 % multiplicative noise.
fn render_side(bed: &Lakebed, x: f64, y: f64, dir: (f64, f64), rng: &mut ChaCha8Rng) -> Vec<f32> {
    let (k_gain, refl) = (1000.0, 0.8);
    let dr = RANGE / SAMPLES as f64;
    let (mut sum, mut cnt) = (vec![0.0f64; SAMPLES], vec![0u32; SAMPLES]);
    let mut beta_min = f64::INFINITY;
    let du = 0.005;
    let mut u = 0.0;
    while u < RANGE + 1.0 {
        let (px, py) = (x + dir.0 * u, y + dir.1 * u);
        let d = bed.depth(px, py).unwrap();
        let v = d - VEHICLE_DEPTH;
        let r = u.hypot(v);
        let beta = v.atan2(u);
        if beta < beta_min {
            beta_min = beta;
            // Bed normal from the depth gradient; ray from the sonar to the point.
            let h = 0.01;
            let gx = (bed.depth(px + h, py).unwrap() - bed.depth(px - h, py).unwrap()) / (2.0 * h);
            let gy = (bed.depth(px, py + h).unwrap() - bed.depth(px, py - h).unwrap()) / (2.0 * h);
            let n_len = (gx * gx + gy * gy + 1.0).sqrt();
            let cos_t = ((-(dir.0 * gx + dir.1 * gy)) * u + v) / (r * n_len);
            let k = (r / dr) as usize;
            if k < SAMPLES {
                sum[k] += k_gain * beam_pattern(beta) * refl * cos_t.max(0.0);
                cnt[k] += 1;
            }
        }
        u += du;
    }
    let noise = Normal::new(0.0, 0.02).unwrap();
    (0..SAMPLES)
        .map(|k| {
            let i = if cnt[k] > 0 {
                sum[k] / cnt[k] as f64
            } else {
                0.5
            };
            (i * (1.0 + noise.sample(rng))) as f32
        })
        .collect()
}

/// Pings and poses of a lawnmower over `bed` (seven lines 15 m apart across the 100 m × 50 m
/// site, alternating north and south), the altitude reported 5 cm too high.
fn survey(bed: &Lakebed, seed: u64) -> Vec<(Ping, Pose)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    let mut t = 1_700_000_000_000_000u64;
    for (line, &x) in [5.0, 20.0, 35.0, 50.0, 65.0, 80.0, 95.0].iter().enumerate() {
        let north = line % 2 == 0;
        for j in 0..=100 {
            let y = if north {
                j as f64 * 0.5
            } else {
                50.0 - j as f64 * 0.5
            };
            let heading = if north { 0.0 } else { 180.0 };
            let (sh, ch) = f64::to_radians(heading).sin_cos();
            let stbd = (ch, -sh);
            let ping = Ping {
                t_us: t,
                port: render_side(bed, x, y, (-stbd.0, -stbd.1), &mut rng),
                starboard: render_side(bed, x, y, stbd, &mut rng),
                range_start: 0.0,
                range_end: RANGE,
                frequency_hz: None,
                sound_speed: None,
                nav: PingNav::default(),
            };
            let alt = bed.depth(x, y).unwrap() - VEHICLE_DEPTH + 0.05;
            let pose = Pose {
                t_us: t,
                x,
                y,
                depth: VEHICLE_DEPTH,
                altitude: Some(alt),
                heading,
                pitch: 0.0,
                roll: 0.0,
                pos_std: 0.5,
            };
            out.push((ping, pose));
            t += 200_000;
        }
    }
    out
}

struct Score {
    rmse: f64,
    points: usize,
    within_2_sigma: f64,
}

/// RMSE against the true bed of the points within 15 m of their ping's nadir.
fn reconstruct_and_score(bed: &Lakebed, cfg: &ReconConfig) -> Score {
    let frame = LocalFrame::new(LatLon::new(45.0, 10.0));
    let mut r = Reconstructor::new(cfg.clone(), frame);
    let pings = survey(bed, 7);
    let mut pts: Vec<DepthPoint> = Vec::new();
    let mut nadir_of = std::collections::HashMap::new();
    for (ping, pose) in &pings {
        nadir_of.insert(ping.t_us, (pose.x, pose.y));
        r.push_ping_into(ping, pose, &[], &mut pts);
    }
    r.finish(&mut pts);
    assert_eq!(
        r.stats().pings_used as usize,
        pings.len(),
        "{:?}",
        r.stats()
    );
    let (mut se, mut n, mut inside) = (0.0, 0usize, 0usize);
    for p in &pts {
        let (nx, ny) = nadir_of[&((p.t.unwrap() * 1e6).round() as u64)];
        if (p.x - nx).hypot(p.y - ny) > 15.0 {
            continue;
        }
        let e = p.depth - bed.depth(p.x, p.y).unwrap();
        se += e * e;
        n += 1;
        if e.abs() <= 2.0 * p.noise_var.unwrap().sqrt() {
            inside += 1;
        }
    }
    Score {
        rmse: (se / n as f64).sqrt(),
        points: n,
        within_2_sigma: inside as f64 / n as f64,
    }
}

#[test]
fn synthetic_beds_are_reconstructed_within_bounds() {
    // Bounds on the RMSE within 15 m of nadir (2 % intensity noise, 5 cm altitude error, no
    // DVL, so the points follow the shading-only profile). Measured: flat 0.053, slope 0.110,
    // bump 0.165, ridge 0.567 m, 99–100 % within 2σ (the first fusion, used without DVL too,
    // shrank this clean shading to 0.305 / 0.499 / 1.112). The ridge, parallel to the lines,
    // is partly absorbed into the learned beam pattern (every ping sees it at the same
    // depression angle).
    let cases = [
        ("flat", 0.08),
        ("slope", 0.15),
        ("bump", 0.20),
        ("ridge", 0.60),
    ];
    let mut report = String::new();
    let scores: Vec<_> = cases
        .iter()
        .map(|(name, _)| {
            reconstruct_and_score(&Lakebed::built_in(name).unwrap(), &ReconConfig::default())
        })
        .collect();
    for ((name, _), s) in cases.iter().zip(&scores) {
        report += &format!(
            "{name}: RMSE {:.3} m over {} points, {:.0} % within 2σ\n",
            s.rmse,
            s.points,
            100.0 * s.within_2_sigma
        );
    }
    eprintln!("{report}");
    for ((name, bound), s) in cases.iter().zip(&scores) {
        let bound = *bound;
        assert!(s.points > 30_000, "{report}");
        assert!(
            s.rmse < bound,
            "{name}: RMSE {} ≥ {bound}\n{report}",
            s.rmse
        );
        // The noise variance is honest enough for the map: most errors within 2σ.
        assert!(s.within_2_sigma > 0.9, "{name}\n{report}");
    }
}

fn iver2_pings() -> Option<Vec<Ping>> {
    let bytes = std::fs::read(data("scotsman-iver2.xtf")?).unwrap();
    let pings = XtfDecoder::xtf().decode_all(&bytes);
    // The decoder gives nearest-first samples on both sides (the file stores port
    // far-first); the CLI's safety net must agree that nothing is left to reverse.
    assert!(!port_stored_far_first(&pings));
    Some(pings)
}

#[test]
fn iver2_nadir_matches_depth_plus_altitude_and_depths_are_plausible() {
    let Some(pings) = iver2_pings() else { return };
    let frame = LocalFrame::new(LatLon::new(48.44545, -68.827935));
    let run = iver2_run(&pings, ReconConfig::default(), frame);
    let (pts, st) = (&run.pts, run.stats);
    // Every ping with navigation is used: the sonar's first return agrees with the
    // altimeter on all of them (the cross-check drops none).
    assert_eq!(run.pings_with_pose, 460);
    assert_eq!(st.pings_used, 460, "{st:?}");
    assert_eq!(st.dropped_nadir_mismatch, 0);
    // Points within 4 m of nadir (either side, along the tilted fan) sit at depth +
    // altitude: median difference under 20 cm, 90 % within 70 cm (measured 0.12 / 0.38 m).
    let mut near = Vec::new();
    let mut swath = Vec::new();
    for (p, &(across, dz, _)) in pts.iter().zip(&run.samples) {
        if across < 4.0 {
            near.push(dz.abs());
        }
        if across < 15.0 {
            swath.push(p.depth);
        }
    }
    // Point depth minus nadir depth by across-track band (issue 12): median and the points'
    // own median σ, printed.
    let mut trend = String::new();
    for (b, (med, s, n)) in run.band_medians().into_iter().enumerate() {
        if n == 0 {
            continue;
        }
        trend += &format!("band {b}: median {med:+.2} m, median σ {s:.2} m, {n} points; ");
        // Issue 12: no trend with range beyond the points' own σ, in every band, and the
        // median within 0.5 m of the nadir near the track. Measured (recon9a, the shrink of
        // the shading-only profile weighing the slopes' model error): +0.05 / −0.14 / −0.83 /
        // −1.03 / −1.29 m against σ 0.57 / 0.88 / 1.11 / 1.23 / 1.45 m (was −1.33 / −1.87
        // against 1.27 / 1.51 at 15–30 m; `iver2_far_range_variants` shows which settings
        // move it).
        assert!(med.abs() <= s, "{trend}");
        if b == 0 {
            assert!(med.abs() <= 0.5, "{trend}");
        }
    }
    eprintln!("iver2 depth − nadir by band: {trend}");
    near.sort_by(f64::total_cmp);
    swath.sort_by(f64::total_cmp);
    let q = |v: &[f64], f: f64| v[((v.len() - 1) as f64 * f) as usize];
    let (med, p90) = (q(&near, 0.5), q(&near, 0.9));
    let (p5, p50, p95) = (q(&swath, 0.05), q(&swath, 0.5), q(&swath, 0.95));
    eprintln!(
        "iver2: {} points; near nadir |Δ| median {med:.3} m, p90 {p90:.3} m; within 15 m depth p5 {p5:.2} p50 {p50:.2} p95 {p95:.2} m",
        pts.len()
    );
    assert!(
        near.len() > 2000 && med < 0.20 && p90 < 0.70,
        "{} {med} {p90}",
        near.len()
    );
    // The site: vehicle 15–23 m deep, 2.7–11 m above a bed at ~25–27 m.
    assert!((24.0..27.0).contains(&p50), "{p50}");
    assert!(p5 > 20.0 && p95 < 29.0, "{p5} {p95}");
}

#[test]
fn recon_command_writes_points_and_a_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pts.csv");
    let o = recon(&need_data!("scotsman-iver2.xtf"), &out, &[]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for want in [
        "461 pings decoded",
        "first ping's position",
        "460 used",
        "no navigation 1",
        "depth ",
    ] {
        assert!(stdout.contains(want), "missing `{want}` in:\n{stdout}");
    }
    let pts = read_points_csv(&out).unwrap();
    assert!(pts.len() > 50_000);
    assert!(pts
        .iter()
        .all(|p| p.noise_var.unwrap() > 0.0 && p.t.is_some()));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.starts_with("x,y,depth,noise_var,t\n"));
}

#[test]
fn recon_keeps_what_a_truncated_file_held_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(need_data!("scotsman-iver2.xtf")).unwrap();
    let cut = dir.path().join("cut.xtf");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10 + 777]).unwrap();
    let out = dir.path().join("pts.csv");
    let o = recon(&cut, &out, &[]);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{stdout}\n{stderr}");
    assert!(stderr.contains("truncated"), "{stderr}");
    assert!(read_points_csv(&out).unwrap().len() > 25_000);
}

#[test]
fn recon_rejects_garbage_and_bad_arguments_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("junk.xtf");
    std::fs::write(&junk, vec![0x55u8; 5000]).unwrap();
    let out = dir.path().join("pts.csv");
    let o = recon(&junk, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("junk.xtf") && e.contains("no sonar pings"),
        "{e}"
    );
    assert!(!out.exists());
    let noext = dir.path().join("log.bin");
    std::fs::write(&noext, b"x").unwrap();
    let o = recon(&noext, &out, &[]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--sonar-format"));
    let o = recon(
        &need_data!("scotsman-iver2.xtf"),
        &out,
        &["--origin", "95,0"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("latitude"));
}

#[test]
fn recon_refuses_a_dvl_log_from_another_time() {
    // The RDI example file is from another survey: its clock never meets the sonar's.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pts.csv");
    let o = recon(
        &need_data!("scotsman-iver2.xtf"),
        &out,
        &[
            "--dvl",
            need_data!("RDI_withBT.000").to_str().unwrap(),
            "--dvl-format",
            "pd0",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("does not overlap"), "{e}");
    assert!(!out.exists());
}

#[test]
fn recon_dead_reckons_from_a_water_linked_log() {
    // A Water Linked `wrz` log synthesised on the sonar's clock: 5 Hz, 2 m/s straight ahead
    // (body frame, no compass: heading comes from the sonar records), the altitude the
    // vehicle's altimeter logged (nearest ping).
    use bathyplan::nav::wrz::crc8;
    let Some(pings) = iver2_pings() else { return };
    let (t0, t1) = (pings[1].t_us, pings[pings.len() - 1].t_us);
    let mut log = String::new();
    let mut t = t0;
    while t <= t1 + 1_000_000 {
        let alt = pings
            .iter()
            .filter(|p| p.nav.altitude.is_some())
            .min_by_key(|p| p.t_us.abs_diff(t))
            .and_then(|p| p.nav.altitude)
            .unwrap();
        let body = format!(
            "wrz,2.000,0.000,0.000,y,{alt:.2},0.002,1e-07;0;0;0;1e-07;0;0;0;1e-07,{t},1000,{},0",
            (t - t0) / 1000
        );
        log += &format!("{body}*{:02x}\n", crc8(body.as_bytes()));
        t += 200_000;
    }
    let dir = tempfile::tempdir().unwrap();
    let dvl = dir.path().join("dvl.wrz");
    std::fs::write(&dvl, log).unwrap();
    let out = dir.path().join("pts.csv");
    let o = recon(
        &need_data!("scotsman-iver2.xtf"),
        &out,
        &["--dvl", dvl.to_str().unwrap(), "--dvl-format", "wrz"],
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("dead reckoning from the DVL"), "{stdout}");
    assert!(stdout.contains("unusable frame 0"), "{stdout}");
    // 52 s at 2 m/s on a heading of ~340°: the nadir track spans ~100 m, mostly north.
    let pts = read_points_csv(&out).unwrap();
    let (ymin, ymax) = pts
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.y), b.max(p.y)));
    assert!(
        ymax - ymin > 90.0 && ymax - ymin < 160.0,
        "{ymin} {ymax}\n{stdout}"
    );
    // Nadir anchored by depth + the DVL's altitude, which the sonar's first return confirms.
    let mismatch: u32 = stdout
        .split("nadir mismatch ")
        .nth(1)
        .and_then(|r| r.split(',').next())
        .and_then(|n| n.trim().parse().ok())
        .unwrap();
    assert!(mismatch <= 5, "{stdout}");
    assert!(pts.len() > 50_000, "{stdout}");
}

/// The Iver2 log reconstructed with some settings.
struct Iver2Run {
    pts: Vec<DepthPoint>,
    stats: bathyplan::sonar::recon::ReconStats,
    /// Pings with navigation (each reconstructed).
    pings_with_pose: usize,
    /// Per point: across-track distance from its ping's vehicle position, depth − nadir
    /// (vehicle depth + altitude at that ping), σ.
    samples: Vec<(f64, f64, f64)>,
    /// Seconds the reconstruction took.
    secs: f64,
}

impl Iver2Run {
    /// Per across-track band (0–5 / 5–10 / 10–15 / 15–20 / 20–30 m): the median depth −
    /// nadir, the points' median σ and their number (NaN medians for an empty band).
    fn band_medians(&self) -> [(f64, f64, usize); 5] {
        let mut bands: [Vec<(f64, f64)>; 5] = Default::default();
        for &(across, dz, sigma) in &self.samples {
            if let Some(b) = [5.0, 10.0, 15.0, 20.0, 30.0]
                .iter()
                .position(|&hi| across < hi)
            {
                bands[b].push((dz, sigma));
            }
        }
        bands.map(|v| {
            let median = |mut x: Vec<f64>| {
                x.sort_by(f64::total_cmp);
                x.get(x.len() / 2).copied().unwrap_or(f64::NAN)
            };
            let n = v.len();
            (
                median(v.iter().map(|x| x.0).collect()),
                median(v.iter().map(|x| x.1).collect()),
                n,
            )
        })
    }
}

/// Reconstruct the Iver2 log with `cfg` (no DVL: the XTF's own navigation).
fn iver2_run(pings: &[Ping], cfg: ReconConfig, frame: LocalFrame) -> Iver2Run {
    let mut r = Reconstructor::new(cfg, frame);
    let mut pts = Vec::new();
    let mut nadir = std::collections::HashMap::new();
    let t0 = std::time::Instant::now();
    for ping in pings {
        if let Some(pose) = r.pose_from_ping(ping) {
            nadir.insert(ping.t_us, (pose.depth + pose.altitude.unwrap(), pose));
            r.push_ping_into(ping, &pose, &[], &mut pts);
        }
    }
    r.finish(&mut pts);
    let secs = t0.elapsed().as_secs_f64();
    let samples = pts
        .iter()
        .map(|p| {
            let key = (p.t.unwrap() * 1e6).round() as u64;
            let Some(&(z0, pose)) = nadir
                .get(&key)
                .or_else(|| nadir.get(&(key + 1)))
                .or_else(|| nadir.get(&(key - 1)))
            else {
                panic!("point with no ping at t={:?}", p.t);
            };
            // Across-track distance: perpendicular to the heading.
            let (sh, ch) = pose.heading.to_radians().sin_cos();
            let across = ((p.x - pose.x) * ch - (p.y - pose.y) * sh).abs();
            (across, p.depth - z0, p.noise_var.unwrap().sqrt())
        })
        .collect();
    Iver2Run {
        stats: r.stats(),
        pings_with_pose: nadir.len(),
        pts,
        samples,
        secs,
    }
}

/// Analysis (run by hand: slow, and its assertions state findings, not targets): the Iver2 far
/// range, depth − nadir by band, under config variants that switch off one suspect at a time
/// (issue 12's leads).
#[test]
#[ignore]
fn iver2_far_range_variants() {
    let Some(pings) = iver2_pings() else { return };
    let frame = LocalFrame::new(LatLon::new(48.44545, -68.827935));
    let base = ReconConfig::default();
    let variants: [(&str, ReconConfig); 8] = [
        ("default", base.clone()),
        (
            "feedback 0",
            ReconConfig {
                depression_feedback: 0.0,
                ..base.clone()
            },
        ),
        (
            "albedo_highpass 0",
            ReconConfig {
                albedo_highpass: 0.0,
                ..base.clone()
            },
        ),
        (
            "decimate 1",
            ReconConfig {
                decimate: 1,
                ..base.clone()
            },
        ),
        (
            "per-side pattern",
            ReconConfig {
                pattern_per_side: true,
                ..base.clone()
            },
        ),
        (
            "decimate 2",
            ReconConfig {
                decimate: 2,
                ..base.clone()
            },
        ),
        (
            "smooth 1",
            ReconConfig {
                smooth_samples: 1,
                ..base.clone()
            },
        ),
        (
            "fb 0 + per side",
            ReconConfig {
                depression_feedback: 0.0,
                pattern_per_side: true,
                ..base.clone()
            },
        ),
    ];
    // The 20–30 m median of each variant.
    let mut far = std::collections::BTreeMap::new();
    for (name, cfg) in variants {
        let medians = iver2_run(&pings, cfg, frame).band_medians();
        let med: Vec<String> = medians
            .iter()
            .map(|&(m, _, n)| {
                if n == 0 {
                    "-".into()
                } else {
                    format!("{m:+.2}")
                }
            })
            .collect();
        eprintln!(
            "iver2 {name:<18} median depth − nadir by band: {}",
            med.join(" / ")
        );
        far.insert(name, medians[4].0);
    }
    // The findings it is run for (issue 12's note; measured −1.29 m at 20–30 m by default,
    // −0.57 without the depression feedback, −0.57 with a pattern per side, −0.23 with both,
    // −1.68 without the albedo high-pass; −1.94 / −0.95 / −1.10 / −0.49 / −2.65 before the
    // shrink weighed the slopes' model error): the feedback and the shared pattern each cause
    // part of the far range's shallowness; the high-pass does not.
    let d = far["default"].abs();
    assert!(far["feedback 0"].abs() < 0.7 * d, "{far:?}");
    assert!(far["per-side pattern"].abs() < 0.7 * d, "{far:?}");
    assert!(far["fb 0 + per side"].abs() < 0.5 * d, "{far:?}");
    assert!(far["albedo_highpass 0"].abs() > d, "{far:?}");
}

/// Analysis (run by hand): the Iver2 far range under `DIAG_CFG` (recon keys as TOML, `,` for
/// new lines, as `terrain_diag`): median depth − nadir and the points' median σ by band.
#[test]
#[ignore]
fn iver2_diag() {
    let Some(pings) = iver2_pings() else { return };
    let frame = LocalFrame::new(LatLon::new(48.44545, -68.827935));
    let cfg: ReconConfig = toml::from_str(
        &std::env::var("DIAG_CFG")
            .unwrap_or_default()
            .replace(',', "\n"),
    )
    .expect("DIAG_CFG: recon keys as TOML");
    let run = iver2_run(&pings, cfg, frame);
    let mut row = String::new();
    for (med, sig, _) in run.band_medians() {
        row += &format!(
            " {med:+.2}/{sig:.2}{}",
            if med.abs() > sig { "!" } else { "" }
        );
    }
    eprintln!(
        "iver2 diag median/σ by band:{row}  ({} points, {:.2} s, {:.0} pings/s)",
        run.pts.len(),
        run.secs,
        pings.len() as f64 / run.secs
    );
}

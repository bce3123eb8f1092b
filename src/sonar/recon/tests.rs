//! Unit tests of the reconstructor's bookkeeping: warm-up, drops, anchors, georeferencing.

use super::*;
use crate::geo::LatLon;
use crate::nav::DvlRecord;
use crate::sonar::PingNav;

fn frame() -> LocalFrame {
    LocalFrame::new(LatLon::new(48.0, -68.0))
}

/// A flat bed `h` below the sonar, Lambertian with a smooth beam pattern, gain `k` per side.
fn flat_ping(t: u64, h: f64, k: [f64; 2]) -> Ping {
    let n = 1024;
    let side = |gain: f64| -> Vec<f32> {
        (0..n)
            .map(|j| {
                let r = (j as f64 + 0.5) * 30.0 / n as f64;
                if r < h {
                    return 0.001;
                }
                let b = (h / r).asin();
                let phi = 0.1 + (-((b.to_degrees() - 25.0) / 20.0).powi(2)).exp();
                (gain * phi * b.sin()) as f32
            })
            .collect()
    };
    Ping {
        t_us: t,
        port: side(k[0]),
        starboard: side(k[1]),
        range_start: 0.0,
        range_end: 30.0,
        frequency_hz: None,
        sound_speed: None,
        nav: PingNav::default(),
    }
}

fn pose(t: u64, y: f64, alt: Option<f64>) -> Pose {
    Pose {
        t_us: t,
        x: 0.0,
        y,
        depth: 2.0,
        altitude: alt,
        heading: 0.0,
        pitch: 0.0,
        roll: 0.0,
        pos_std: 1.0,
    }
}

fn cfg() -> ReconConfig {
    ReconConfig {
        warmup_pings: 10,
        ..Default::default()
    }
}

#[test]
fn warm_up_holds_back_then_releases_every_ping() {
    let mut r = Reconstructor::new(cfg(), frame());
    let mut total = 0;
    for k in 0..9 {
        let pts = r.push_ping(
            &flat_ping(k, 8.0, [1.0, 1.0]),
            &pose(k, k as f64, Some(8.0)),
        );
        assert!(pts.is_empty());
    }
    let pts = r.push_ping(&flat_ping(9, 8.0, [1.0, 1.0]), &pose(9, 9.0, Some(8.0)));
    assert!(!pts.is_empty());
    total += pts.len();
    let pts = r.push_ping(&flat_ping(10, 8.0, [1.0, 1.0]), &pose(10, 10.0, Some(8.0)));
    total += pts.len();
    let st = r.stats();
    assert_eq!(st.pings, 11);
    assert_eq!(st.pings_used, 11);
    assert_eq!(st.points as usize, total);
    // Pings 0..9 all came out: one nadir point each at y = ping index.
    let mut nadir: Vec<_> = pts.iter().filter(|p| p.x == 0.0).map(|p| p.y).collect();
    nadir.dedup();
    assert_eq!(nadir, vec![10.0]);
}

#[test]
fn finish_releases_a_short_stream() {
    let mut r = Reconstructor::new(cfg(), frame());
    for k in 0..3 {
        assert!(r
            .push_ping(&flat_ping(k, 8.0, [1.0, 1.0]), &pose(k, 0.0, Some(8.0)))
            .is_empty());
    }
    let mut out = Vec::new();
    r.finish(&mut out);
    assert_eq!(r.stats().pings_used, 3);
    assert!(out.len() > 3 * 100, "{}", out.len());
}

#[test]
fn flat_bed_comes_out_flat_and_to_the_right_sides() {
    let per_side = ReconConfig {
        pattern_per_side: true,
        ..cfg()
    };
    let mut r = Reconstructor::new(per_side, frame());
    let mut out = Vec::new();
    for k in 0..20 {
        // Different gains per side: the per-side pattern absorbs them.
        r.push_ping_into(
            &flat_ping(k, 8.0, [3.0, 0.5]),
            &pose(k, 0.0, Some(8.0)),
            &[],
            &mut out,
        );
    }
    assert!(out.len() > 2000);
    let worst = out
        .iter()
        .map(|p| (p.depth - 10.0).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.04, "worst {worst}");
    // Heading north: starboard is east (x > 0), port west; the swath reaches ~29 m.
    let xmax = out.iter().map(|p| p.x).fold(f64::MIN, f64::max);
    let xmin = out.iter().map(|p| p.x).fold(f64::MAX, f64::min);
    assert!(xmax > 28.0 && xmin < -28.0, "{xmin} {xmax}");
    // Variance grows with distance from nadir.
    let near = out.iter().find(|p| p.x > 2.0 && p.x < 3.0).unwrap();
    let far = out.iter().find(|p| p.x > 20.0).unwrap();
    assert!(far.noise_var.unwrap() > 4.0 * near.noise_var.unwrap());
}

#[test]
fn drops_are_counted_by_reason() {
    let mut r = Reconstructor::new(cfg(), frame());
    // Inverted range.
    let mut p = flat_ping(0, 8.0, [1.0, 1.0]);
    p.range_end = -1.0;
    r.push_ping(&p, &pose(0, 0.0, Some(8.0)));
    // Altitude says 3 m, the sonar sees the bed at 8 m.
    r.push_ping(&flat_ping(1, 8.0, [1.0, 1.0]), &pose(1, 0.0, Some(3.0)));
    // No altitude and only water: nothing to anchor on.
    let mut w = flat_ping(2, 8.0, [1.0, 1.0]);
    w.port
        .iter_mut()
        .chain(w.starboard.iter_mut())
        .for_each(|v| *v = 0.001);
    r.push_ping(&w, &pose(2, 0.0, None));
    // No altitude but a clear first return: used, and counted as such.
    r.push_ping(&flat_ping(3, 8.0, [1.0, 1.0]), &pose(3, 0.0, None));
    // NaN samples and an empty side do not panic.
    let mut q = flat_ping(4, 8.0, [1.0, 1.0]);
    q.port[500] = f32::NAN;
    q.starboard.clear();
    r.push_ping(&q, &pose(4, 0.0, Some(8.0)));
    let mut out = Vec::new();
    r.finish(&mut out);
    let st = r.stats();
    assert_eq!(st.dropped_bad_geometry, 1);
    assert_eq!(st.dropped_nadir_mismatch, 1);
    assert_eq!(st.dropped_no_altitude, 1);
    assert_eq!(st.altitude_from_sonar, 1);
    assert_eq!(st.samples_non_finite, 1);
    assert_eq!(st.pings_used, 2);
    assert!(out
        .iter()
        .all(|p| p.depth.is_finite() && p.noise_var.unwrap() > 0.0));
}

/// A reconstructor that has learned its tables on ten flat pings at gain 1 (8 m altitude),
/// and an empty output buffer.
fn learned_on_gain_one() -> (Reconstructor, Vec<DepthPoint>) {
    let mut r = Reconstructor::new(cfg(), frame());
    let mut out = Vec::new();
    for k in 0..10 {
        r.push_ping_into(
            &flat_ping(k, 8.0, [1.0, 1.0]),
            &pose(k, 0.0, Some(8.0)),
            &[],
            &mut out,
        );
    }
    out.clear();
    (r, out)
}

#[test]
fn a_dvl_anchor_removes_a_gain_drift() {
    // Learn on gain 1, then the starboard gain rises 10 %: the open-loop profile curls up;
    // an anchor at 4 m pulls it back.
    let run = |anchored: bool| {
        let (mut r, mut out) = learned_on_gain_one();
        let a = Anchor {
            side: Side::Starboard,
            ground_range: 4.0,
            depth: 10.0,
            std: 0.05,
        };
        let anchors: &[Anchor] = if anchored { &[a] } else { &[] };
        r.push_ping_into(
            &flat_ping(10, 8.0, [1.0, 1.1]),
            &pose(10, 0.0, Some(8.0)),
            anchors,
            &mut out,
        );
        out.iter()
            .filter(|p| p.x > 1.0 && p.x < 15.0)
            .map(|p| (p.depth - 10.0).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let (open, anchored) = (run(false), run(true));
    assert!(open > 3.0 * anchored, "open {open} anchored {anchored}");
}

#[test]
fn an_anchor_that_does_not_determine_the_gain_widens_that_sides_variance() {
    // As `a_dvl_anchor_removes_a_gain_drift`; the anchor is either one the profile meets
    // (10 m: the gain is calibrated) or one no gain in 0.5–2 reaches (6 m, far above the
    // bed at 4 m out): then the side keeps gain 1, is counted, and its points say so.
    let run = |anchor_depth: f64| {
        let (mut r, mut out) = learned_on_gain_one();
        let a = Anchor {
            side: Side::Starboard,
            ground_range: 4.0,
            depth: anchor_depth,
            std: 0.05,
        };
        r.push_ping_into(
            &flat_ping(10, 8.0, [1.0, 1.1]),
            &pose(10, 0.0, Some(8.0)),
            &[a],
            &mut out,
        );
        // Far starboard points (x > 0 is starboard for heading north) and far port ones.
        let far_var = |side: f64| {
            let v: Vec<f64> = out
                .iter()
                .filter(|p| side * p.x > 10.0)
                .filter_map(|p| p.noise_var)
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        };
        (r.stats(), far_var(1.0), far_var(-1.0))
    };
    let (cal, cal_stbd, cal_port) = run(10.0);
    let (free, free_stbd, free_port) = run(6.0);
    assert_eq!(
        (cal.sides_gain_calibrated, cal.sides_gain_undetermined),
        (1, 0)
    );
    assert_eq!(
        (free.sides_gain_calibrated, free.sides_gain_undetermined),
        (0, 1)
    );
    assert!(free_stbd > 2.0 * cal_stbd, "{free_stbd} vs {cal_stbd}");
    // The other side, without an anchor, is untouched.
    assert!(
        (free_port - cal_port).abs() <= 1e-9 * cal_port,
        "{free_port} vs {cal_port}"
    );
}

#[test]
fn gain_spread_variance_is_the_end_profiles_spread_squared_over_twelve() {
    use super::profile::gain_var;
    let prof = |slope: f64| -> Vec<ProfPt> {
        (0..=10)
            .map(|k| ProfPt {
                u: k as f64,
                v: 5.0 + slope * k as f64,
                tan_a: 0.0,
                lit: true,
                after_shadow: false,
                slope: f64::NAN,
                slope_var: 0.0,
                slope_z: 0.0,
                tilt_var: 0.0,
            })
            .collect()
    };
    let (lo, hi) = (prof(0.1), prof(0.3));
    let close = |a: f64, e: f64| (a - e).abs() < 1e-12;
    // At 5 m the end profiles are 1 m apart (fan-plane), cos 0.8 of it vertical.
    assert!(close(gain_var(&lo, &hi, 5.0, 0.8), 0.64 / 12.0));
    // Beyond both ends their last depths stand: 2 m apart.
    assert!(close(gain_var(&lo, &hi, 14.0, 1.0), 4.0 / 12.0));
    // Identical ends: nothing added; before the first sample: nothing.
    assert_eq!(gain_var(&lo, &lo, 5.0, 1.0), 0.0);
    assert_eq!(gain_var(&lo, &hi, -1.0, 1.0), 0.0);
}

#[test]
fn dvl_beam_footprints_become_side_anchors() {
    let c = ReconConfig::default();
    let rec = DvlRecord {
        beam_range: [Some(8.0), Some(8.0), Some(8.0), None],
        ..Default::default()
    };
    let a = dvl_anchors(&c, &rec, &pose(0, 0.0, Some(8.0)));
    assert_eq!(a.len(), 2, "fore/aft beams are not cross-track: {a:?}");
    assert_eq!(a[0].side, Side::Starboard);
    assert_eq!(a[1].side, Side::Port);
    assert!((a[0].ground_range - 8.0 * 20f64.to_radians().tan()).abs() < 1e-9);
    assert!((a[0].depth - 10.0).abs() < 1e-12);
}

#[test]
fn pose_from_ping_needs_position_depth_and_heading() {
    let f = frame();
    let mut p = flat_ping(0, 8.0, [1.0, 1.0]);
    assert!(pose_from_ping_nav(&f, &p, 2.0).is_none());
    p.nav = PingNav {
        lat: Some(48.0),
        lon: Some(-68.0),
        depth: Some(3.0),
        altitude: Some(0.0),
        heading: Some(370.0),
        ..Default::default()
    };
    let q = pose_from_ping_nav(&f, &p, 2.0).unwrap();
    assert!(q.x.abs() < 1e-6 && q.altitude.is_none() && (q.heading - 10.0).abs() < 1e-9);
    p.nav.lat = Some(0.0);
    p.nav.lon = Some(0.0);
    assert!(
        pose_from_ping_nav(&f, &p, 2.0).is_none(),
        "null island is unfilled nav"
    );
}

mod fuzz {
    use super::*;
    use proptest::prelude::*;

    fn any_f32() -> impl Strategy<Value = f32> {
        prop_oneof![
            0.0f32..1e5,
            Just(f32::NAN),
            Just(f32::INFINITY),
            Just(-1.0f32),
            Just(0.0f32),
            Just(f32::MAX)
        ]
    }

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            -100.0f64..100.0,
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(0.0),
            Just(1e300)
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// No ping, however broken, makes the reconstructor panic or emit a non-finite point.
        #[test]
        fn arbitrary_pings_never_panic_or_emit_non_finite_points(
            pings in proptest::collection::vec(
                (
                    proptest::collection::vec(any_f32(), 0..300),
                    proptest::collection::vec(any_f32(), 0..300),
                    any_f64(),
                    any_f64(),
                    proptest::option::of(any_f64()),
                    any_f64(),
                    any_f64(),
                ),
                1..12,
            )
        ) {
            let c = ReconConfig { warmup_pings: 3, ..Default::default() };
            let mut r = Reconstructor::new(c, frame());
            let mut out = Vec::new();
            for (k, (port, stbd, r0, r1, alt, pitch, roll)) in pings.into_iter().enumerate() {
                let ping = Ping {
                    t_us: k as u64,
                    port,
                    starboard: stbd,
                    range_start: r0,
                    range_end: r1,
                    frequency_hz: None,
                    sound_speed: None,
                    nav: PingNav::default(),
                };
                let mut p = pose(k as u64, 0.0, alt);
                p.pitch = pitch;
                p.roll = roll;
                let a = [Anchor { side: Side::Port, ground_range: 3.0, depth: 9.0, std: 0.1 }];
                r.push_ping_into(&ping, &p, &a, &mut out);
            }
            r.finish(&mut out);
            for p in &out {
                prop_assert!(p.x.is_finite() && p.y.is_finite() && p.depth.is_finite(), "{p:?}");
                prop_assert!(p.noise_var.unwrap().is_finite() && p.noise_var.unwrap() > 0.0);
            }
        }
    }
}

#[test]
fn unvalidated_zero_settings_do_not_panic() {
    let c = ReconConfig {
        decimate: 0,
        pattern_bins: 0,
        warmup_pings: 0,
        smooth_samples: 0,
        pattern_range_bin: 0.0,
        pattern_max_range: f64::NAN,
        pattern_memory_pings: 0.0,
        ..Default::default()
    };
    assert!(c.validate().is_err());
    let mut r = Reconstructor::new(c, frame());
    let mut out = Vec::new();
    for k in 0..3 {
        r.push_ping_into(
            &flat_ping(k, 8.0, [1.0, 1.0]),
            &pose(k, 0.0, Some(8.0)),
            &[],
            &mut out,
        );
    }
    r.finish(&mut out);
    assert!(out.iter().all(|p| p.depth.is_finite()));
}

/// A flat bed whose reflectivity falls off across track on port and rises on starboard
/// (±0.3 % per metre of ground range), the same in every ping: the sim's smooth seeded field
/// seen along a short track. Returns (the larger of the two sides' mean depth error beyond 12 m, share of those points
/// whose error is within 2σ).
fn tilt_from_albedo(cfg: ReconConfig) -> (f64, f64) {
    let (h, depth) = (8.0, 10.0);
    let mut r = Reconstructor::new(cfg, frame());
    let mut out = Vec::new();
    for k in 0..150 {
        let mut p = flat_ping(k, h, [1.0, 1.0]);
        for (side, s) in [(&mut p.port, -1.0), (&mut p.starboard, 1.0)] {
            for (j, v) in side.iter_mut().enumerate() {
                let r = (j as f64 + 0.5) * 30.0 / 1024.0;
                let u = (r * r - h * h).max(0.0).sqrt();
                *v *= (1.0 + s * 0.003 * u) as f32;
            }
        }
        r.push_ping_into(&p, &pose(k, k as f64 * 0.15, Some(h)), &[], &mut out);
    }
    let far: Vec<_> = out.iter().filter(|p| p.x.abs() > 12.0).collect();
    assert!(far.len() > 1000, "{}", far.len());
    // Mean error of each side, far out: the tilt.
    let side_mean = |sign: f64| {
        let e: Vec<f64> = far
            .iter()
            .filter(|p| p.x * sign > 0.0)
            .map(|p| p.depth - depth)
            .collect();
        e.iter().sum::<f64>() / e.len() as f64
    };
    let worst = side_mean(-1.0).abs().max(side_mean(1.0).abs());
    let covered = far
        .iter()
        .filter(|p| (p.depth - depth).abs() <= 2.0 * p.noise_var.unwrap().sqrt())
        .count() as f64
        / far.len() as f64;
    (worst, covered)
}

#[test]
fn slow_albedo_variation_is_taken_as_albedo_not_slope() {
    let off = ReconConfig {
        albedo_highpass: 0.0,
        ..cfg()
    };
    let (worst_off, _) = tilt_from_albedo(off);
    let (worst_on, covered) = tilt_from_albedo(cfg());
    // Read as slope, the gradient tilts each side by decimetres (the fusion, weighing
    // shading against the relief prior, already holds it to ~0.25 m); normalised, far less.
    assert!(worst_off > 0.15, "{worst_off}");
    assert!(worst_on < 0.6 * worst_off, "{worst_on} vs {worst_off}");
    assert!(covered > 0.95, "{covered}");
}

//! Hand-run check that a change meant to be output-neutral (a speed-up) is: every point of the
//! Iver2 log and of terrain runs (with and without DVL anchors) at full precision, written to
//! `RECON_FINGERPRINT_OUT` and, when `RECON_FINGERPRINT_REF` names an earlier such file,
//! compared with it value by value.

use super::terrain::{run, Flight};
use bathyplan::geo::{LatLon, LocalFrame};
use bathyplan::sonar::recon::Reconstructor;
use bathyplan::sonar::ReconConfig;
use bathyplan::terrain;

/// Every output value, in order: Iver2 points (x, y, depth, noise_var), then per terrain run
/// each scored point's (distance, error, σ, departure from the nadir depth).
fn fingerprint() -> Vec<f64> {
    let mut v = Vec::new();
    if let Some(pings) = super::iver2_pings() {
        let frame = LocalFrame::new(LatLon::new(48.44545, -68.827935));
        let mut r = Reconstructor::new(ReconConfig::default(), frame);
        let mut out = Vec::new();
        for p in &pings {
            if let Some(pose) = r.pose_from_ping(p) {
                r.push_ping_into(p, &pose, &[], &mut out);
            }
        }
        r.finish(&mut out);
        for p in &out {
            v.extend([p.x, p.y, p.depth, p.noise_var.unwrap_or(f64::NAN)]);
        }
    }
    let cfg = ReconConfig::default();
    for (name, dvl) in [
        ("channels", true),
        ("plane-15", true),
        ("fractal-rugged", false),
    ] {
        let bed = terrain::named(name, 1).unwrap();
        let flight = Flight {
            dvl,
            ..Flight::default()
        };
        for s in run(&bed, 1, flight, &cfg).samples {
            v.extend_from_slice(&s[..4]);
        }
    }
    v
}

#[test]
#[ignore]
fn recon_output_fingerprint() {
    let v = fingerprint();
    assert!(v.len() > 100_000, "{} values", v.len());
    if let Ok(path) = std::env::var("RECON_FINGERPRINT_OUT") {
        let text: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
        std::fs::write(path, text.join("\n")).unwrap();
    }
    if let Ok(path) = std::env::var("RECON_FINGERPRINT_REF") {
        let old: Vec<f64> = std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .map(|l| l.parse().unwrap())
            .collect();
        assert_eq!(old.len(), v.len(), "number of values");
        let (mut worst, mut differ) = (0.0f64, 0usize);
        for (a, b) in old.iter().zip(&v) {
            if a.to_bits() != b.to_bits() && !(a.is_nan() && b.is_nan()) {
                differ += 1;
                worst = worst.max((a - b).abs() / a.abs().max(1.0));
            }
        }
        eprintln!(
            "{} values, {differ} differ, worst relative {worst:e}",
            v.len()
        );
        assert!(worst <= 1e-12, "worst relative difference {worst:e}");
    }
}

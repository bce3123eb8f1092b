//! The simulated streams through the project's own decoders (written separately, from the
//! format documents): nothing dropped, and what they read agrees with the ground truth.

use crate::lakebed::Lakebed;
use crate::nav::pd0::Pd0Decoder;
use crate::nav::wrz::WrzDecoder;
use crate::nav::Velocity;
use crate::plan::file::Dive;
use crate::plan::PlanFile;
use crate::sim::engine::{record, Recording, TruthRow};
use crate::sim::scenario::{DvlFormat, DvlSettings, Scenario};
use crate::sonar::s81::S81Decoder;
use crate::stream::Decoder;

fn fly(s: Scenario) -> Recording {
    let plan = PlanFile::new(vec![Dive::new([10.0, 10.0], [90.0, 40.0])]);
    record(s, Lakebed::PaperSite, &plan, Some(60.0))
}

/// Records a stream at `rate` per second carries over the flight (the first at t = 0).
fn expected(rec: &Recording, rate: f64) -> usize {
    (rec.duration * rate - 1e-6).ceil() as usize
}

/// The truth row at `t_us` (rows are at 10 Hz on the same clock).
fn truth_at(truth: &[TruthRow], t_us: u64) -> &TruthRow {
    let t = t_us as f64 * 1e-6;
    truth
        .iter()
        .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
        .unwrap()
}

#[test]
fn sonar_records_decode_with_no_drops_and_true_navigation() {
    let s = Scenario::default();
    let frame = crate::geo::LocalFrame::new(s.origin());
    let rec = fly(s);
    let mut d = S81Decoder::s81();
    let pings = d.decode_all(&rec.sonar);
    assert!(d.drops().is_empty(), "{}", d.drops());
    assert_eq!(pings.len(), expected(&rec, 10.0));
    assert!(pings.len() > 550);
    for p in pings.iter().step_by(23) {
        let tr = truth_at(&rec.truth, p.t_us);
        assert!(
            (tr.t - p.t_us as f64 * 1e-6).abs() < 1e-6,
            "ping time on the truth clock"
        );
        assert_eq!((p.port.len(), p.starboard.len()), (200, 200));
        assert_eq!(p.range_end, 30.0);
        let (x, y) = frame.to_local(crate::geo::LatLon::new(
            p.nav.lat.unwrap(),
            p.nav.lon.unwrap(),
        ));
        // Thousandths of a minute: ~1.9 m of latitude, ~1.3 m of longitude here.
        assert!(
            (x - tr.x).abs() < 1.0 && (y - tr.y).abs() < 1.0,
            "{x},{y} vs {tr:?}"
        );
        let dh = (p.nav.heading.unwrap() - tr.heading + 540.0).rem_euclid(360.0) - 180.0;
        assert!(
            dh.abs() < 0.06,
            "heading {:?} vs {}",
            p.nav.heading,
            tr.heading
        );
    }
}

#[test]
fn pd0_ensembles_decode_with_no_drops_and_true_ranges() {
    let s = Scenario {
        dvl: DvlSettings {
            velocity_bias: [0.02, 0.0, 0.0],
            ..Default::default()
        },
        ..Scenario::default()
    };
    let rec = fly(s.clone());
    let mut d = Pd0Decoder::pd0();
    let ens = d.decode_all(&rec.dvl);
    assert!(d.drops().is_empty(), "{}", d.drops());
    assert_eq!(ens.len(), expected(&rec, 5.0));
    let mut ve_err = Vec::new();
    for e in &ens {
        let r = &e.dvl;
        // Each record carries the head's geometry from its fixed leader, for the fusion:
        // the scenario's beam angle, RDI's Janus layout (beam 1 starboard, 2 port, 3 forward).
        let b = r.beams.expect("fixed leader geometry");
        assert_eq!(b.angle_deg, s.dvl.beam_angle.round());
        assert_eq!(b.azimuth_deg, [90.0, 270.0, 0.0, 180.0]);
        let tr = truth_at(&rec.truth, r.t_us);
        assert!((r.depth.unwrap() - tr.depth).abs() <= 0.051);
        // Mean of four beams on a rough bed: within a few decimetres of the truth below.
        let alt = r.altitude.expect("bed within range");
        assert!((alt - tr.altitude).abs() < 0.5, "{alt} vs {}", tr.altitude);
        if let Some(Velocity::Earth(v)) = r.velocity {
            let h = tr.heading.to_radians();
            ve_err.push(v[0] - 1.5 * h.sin());
        } else {
            panic!("expected earth-frame velocity: {:?}", r.velocity);
        }
    }
    // Cruising samples show the configured bias (+2 cm/s east) through the noise.
    ve_err.sort_by(f64::total_cmp);
    let median = ve_err[ve_err.len() / 2];
    assert!((median - 0.02).abs() < 0.005, "median east error {median}");
}

#[test]
fn wrz_sentences_decode_with_no_drops() {
    let mut s = Scenario::default();
    s.dvl.format = DvlFormat::Wrz;
    let rec = fly(s);
    let mut d = WrzDecoder::wrz();
    let reps = d.decode_all(&rec.dvl);
    assert!(d.drops().is_empty(), "{}", d.drops());
    assert_eq!(reps.len(), expected(&rec, 5.0));
    let fwd: Vec<f64> = reps
        .iter()
        .filter_map(|r| match r.dvl()?.velocity? {
            Velocity::Body(v) => Some(v[0]),
            _ => None,
        })
        .collect();
    assert_eq!(fwd.len(), reps.len());
    assert!(fwd.iter().filter(|v| (*v - 1.5).abs() < 0.03).count() > 200);
}

#[test]
fn corrupted_records_are_counted_as_drops_not_crashes() {
    let mut s = Scenario::default();
    s.faults.corrupt_rate = 0.1;
    let rec = fly(s.clone());
    let mut sd = S81Decoder::s81();
    let pings = sd.decode_all(&rec.sonar);
    let mut dd = Pd0Decoder::pd0();
    let ens = dd.decode_all(&rec.dvl);
    // About 10 % of each stream hit; every hit PD0 ensemble fails its checksum. A flipped
    // SportScan sample byte may still be a valid 7-bit intensity, so some pass unseen.
    let lost_pd0 = expected(&rec, 5.0) - ens.len();
    assert!((15..50).contains(&lost_pd0), "{lost_pd0} ensembles lost");
    // Every byte is either in a record or counted as dropped.
    let pd0_len = 12 + 59 + 65 + 85 + 2; // header, leaders, bottom track, checksum
    assert_eq!(
        dd.accepted_bytes() + dd.drops().total_bytes() + dd.buffered() as u64,
        rec.dvl.len() as u64
    );
    assert!(
        dd.drops().total_bytes() >= (lost_pd0 * pd0_len) as u64,
        "{lost_pd0} lost, {}",
        dd.drops()
    );
    let lost_81s = expected(&rec, 10.0) - pings.len();
    assert!(lost_81s > 5 && lost_81s < 90, "{lost_81s} pings lost");
    assert_eq!(
        sd.accepted_bytes() + sd.drops().total_bytes() + sd.buffered() as u64,
        rec.sonar.len() as u64
    );
    assert!(
        sd.drops().total_bytes() >= (lost_81s * 640) as u64,
        "{}",
        sd.drops()
    );
    // Whatever was lost, the rest is intact.
    let clean = fly(Scenario {
        faults: Default::default(),
        ..s
    });
    let mut cd = Pd0Decoder::pd0();
    let all = cd.decode_all(&clean.dvl);
    let intact = ens
        .iter()
        .filter(|e| all.iter().any(|a| a.dvl == e.dvl))
        .count();
    assert!(intact + 2 >= ens.len(), "{intact} of {}", ens.len());
}

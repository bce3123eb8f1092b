//! Reconstruction throughput on the real Iver2 XTF (1024 samples a side): pings per second
//! through a warmed-up `Reconstructor` (pattern learning included, as in the daemon).
//! Target: ≥ 20,000 pings/s on one core.

use bathyplan::geo::{LatLon, LocalFrame};
use bathyplan::nav::Pose;
use bathyplan::sonar::recon::Reconstructor;
use bathyplan::sonar::xtf::XtfDecoder;
use bathyplan::sonar::{Ping, ReconConfig};
use bathyplan::stream::Decoder;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

#[path = "../tests/it/common/recordings.rs"]
mod recordings;

fn load() -> Option<(Reconstructor, Vec<(Ping, Pose)>)> {
    let path = recordings::find("scotsman-iver2.xtf")?;
    let pings = XtfDecoder::xtf().decode_all(&std::fs::read(path).expect("test data"));
    let frame = LocalFrame::new(LatLon::new(48.44545, -68.827935));
    let r = Reconstructor::new(ReconConfig::default(), frame);
    let with_pose: Vec<_> = pings
        .into_iter()
        .filter_map(|p| r.pose_from_ping(&p).map(|pose| (p, pose)))
        .collect();
    Some((r, with_pose))
}

fn bench(c: &mut Criterion) {
    let Some((mut r, pings)) = load() else { return };
    let mut out = Vec::new();
    // Warm up (the first pings are held back while the beam pattern is learned).
    for (p, pose) in &pings {
        r.push_ping_into(p, pose, &[], &mut out);
    }
    assert!(r.stats().pings_used > 400);
    let mut g = c.benchmark_group("recon");
    g.throughput(Throughput::Elements(pings.len() as u64));
    g.bench_function("iver2_pings", |b| {
        b.iter(|| {
            for (p, pose) in &pings {
                out.clear();
                r.push_ping_into(p, pose, &[], &mut out);
            }
            out.len()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Simulator throughput: one sidescan ping of the forward model, one DVL ensemble, and a
//! whole offline minute of flight (every stream at its default rate). The live target is a
//! 10-minute dive at `--speedup 20` in ~30 s: a simulated minute must cost well under 3 s.

use criterion::{criterion_group, criterion_main, Criterion};
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;

use bathyplan::lakebed::Lakebed;
use bathyplan::plan::file::Dive;
use bathyplan::plan::PlanFile;
use bathyplan::sim::dvl_model;
use bathyplan::sim::scenario::Scenario;
use bathyplan::sim::sonar_model::SonarModel;
use bathyplan::sim::vehicle::TruePose;

fn bench(c: &mut Criterion) {
    let s = Scenario::default();
    let bed = Lakebed::PaperSite;
    let pose = TruePose {
        x: 50.0,
        y: 25.0,
        depth: 2.0,
        heading: 63.0,
        velocity: [1.3, 0.7, 0.0],
    };
    let model = SonarModel::new(s.sonar.clone(), 1);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    c.bench_function("sonar ping (2 × 200 samples, paper site)", |b| {
        b.iter(|| model.ping(&pose, &bed, &mut rng))
    });
    c.bench_function("dvl ensemble (4 beams ray-cast + PD0)", |b| {
        b.iter(|| {
            let m = dvl_model::measure(&s.dvl, &pose, &bed, &mut rng);
            dvl_model::encode_pd0(&m, 1_780_000_000_000_000, 1, &s.dvl)
        })
    });
    let plan = PlanFile::new(vec![Dive::new([5.0, 25.0], [95.0, 25.0])]);
    let mut g = c.benchmark_group("offline");
    g.sample_size(10);
    g.bench_function("60 s of flight, all streams", |b| {
        b.iter(|| bathyplan::sim::record(s.clone(), bed.clone(), &plan, Some(60.0)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

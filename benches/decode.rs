//! Decode throughput on the real recordings: XTF (461 pings, 2 × 1024 u16 samples) and PD0
//! (1721 ensembles), pushed in 64 KiB chunks as `bathyplan decode` reads them.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use bathyplan::nav::pd0::Pd0Decoder;
use bathyplan::sonar::xtf::XtfDecoder;
use bathyplan::stream::Decoder;

#[path = "../tests/it/common/recordings.rs"]
mod recordings;

/// A real recording's bytes; `None` (the bench skips) without a data directory.
fn data(name: &str) -> Option<Vec<u8>> {
    recordings::find(name).map(|p| std::fs::read(p).expect("test data"))
}

fn run<D: Decoder>(mut dec: D, bytes: &[u8]) -> usize {
    let mut n = 0;
    for c in bytes.chunks(64 * 1024) {
        dec.push(c);
        while dec.next_record().is_some() {
            n += 1;
        }
    }
    dec.finish();
    while dec.next_record().is_some() {
        n += 1;
    }
    n
}

fn bench(c: &mut Criterion) {
    let (Some(xtf), Some(pd0)) = (data("scotsman-iver2.xtf"), data("RDI_withBT.000")) else {
        return;
    };
    assert_eq!(run(XtfDecoder::xtf(), &xtf), 461);
    assert_eq!(run(Pd0Decoder::pd0(), &pd0), 1721);

    let mut g = c.benchmark_group("decode");
    g.throughput(Throughput::Elements(461));
    g.bench_function("xtf_pings", |b| b.iter(|| run(XtfDecoder::xtf(), &xtf)));
    g.throughput(Throughput::Bytes(xtf.len() as u64));
    g.bench_function("xtf_bytes", |b| b.iter(|| run(XtfDecoder::xtf(), &xtf)));
    g.throughput(Throughput::Elements(1721));
    g.bench_function("pd0_ensembles", |b| b.iter(|| run(Pd0Decoder::pd0(), &pd0)));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

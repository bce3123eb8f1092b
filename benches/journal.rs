//! Journal figures at the simulator's record shapes: one simulated second is 10 sonar
//! records of 640 bytes, 5 PD0 ensembles of 223 bytes and 9 MAVLink frames (4 Hz
//! GLOBAL_POSITION_INT + GPS_RAW_INT, 1 Hz HEARTBEAT): 24 records, ~8.1 kB.
//!
//! - `journal/append_100s_and_sync`: the writer's throughput (records/s, MB/s) for 100
//!   simulated seconds appended then synced (one fdatasync per batch);
//! - `journal/sync_after_one_record`: the latency of a sync at a surfacing;
//! - `journal/open_1h`: recovery (open: every frame checked) of a one-hour journal;
//! - and, printed once, a day-sized journal: write time, size on disk, open time.

use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use bathyplan::journal::{Journal, JournalConfig, JournalHandle, Port, Stamp};

/// One simulated second of port reads, as (port, length).
const SECOND: [(Port, usize); 24] = {
    let mut v = [(Port::Sonar, 640); 24];
    let mut k = 10;
    while k < 15 {
        v[k] = (Port::Dvl, 223);
        k += 1;
    }
    while k < 24 {
        // GLOBAL_POSITION_INT 40, GPS_RAW_INT 64 (MAVLink 2 with extensions), HEARTBEAT 21.
        v[k] = (
            Port::Autopilot,
            if k == 23 {
                21
            } else if k % 2 == 0 {
                40
            } else {
                64
            },
        );
        k += 1;
    }
    v
};

fn second_bytes() -> usize {
    SECOND.iter().map(|p| p.1).sum()
}

fn append_seconds(h: &JournalHandle, secs: u64, t0: u64, payload: &[u8]) {
    for s in 0..secs {
        for (k, (port, len)) in SECOND.iter().enumerate() {
            let t = t0 + s * 1_000_000 + k as u64 * 40_000;
            h.append_bytes(
                *port,
                Stamp {
                    wall_us: t,
                    mono_us: t,
                },
                &payload[..*len],
            );
        }
        if s % 60 == 59 {
            h.append_event(
                "snapshot",
                Stamp::default(),
                "{\"dive\":3,\"points\":12345}",
            );
        }
    }
}

fn cfg() -> JournalConfig {
    JournalConfig {
        max_bytes: 8 << 30,
        ..JournalConfig::default()
    }
}

fn bench(c: &mut Criterion) {
    let payload: Vec<u8> = (0..640u32).map(|k| (k * 37 % 251) as u8).collect();
    let mut g = c.benchmark_group("journal");
    g.sample_size(20);

    let dir = tempfile::tempdir().expect("tempdir");
    let (h, _) = Journal::spawn(dir.path(), &cfg()).expect("journal");
    let mut t = 0u64;
    g.throughput(Throughput::Elements(100 * SECOND.len() as u64));
    g.bench_function("append_100s_and_sync", |b| {
        b.iter(|| {
            append_seconds(&h, 100, t, &payload);
            t += 100_000_000;
            h.sync().expect("sync");
        })
    });
    g.throughput(Throughput::Bytes(100 * second_bytes() as u64));
    g.bench_function("append_100s_and_sync_bytes", |b| {
        b.iter(|| {
            append_seconds(&h, 100, t, &payload);
            t += 100_000_000;
            h.sync().expect("sync");
        })
    });
    g.throughput(Throughput::Elements(1));
    g.bench_function("sync_after_one_record", |b| {
        b.iter(|| {
            h.append_bytes(Port::Sonar, Stamp::now(), &payload);
            h.sync().expect("sync");
        })
    });
    h.close().expect("close");

    let hour = tempfile::tempdir().expect("tempdir");
    let (h, _) = Journal::spawn(hour.path(), &cfg()).expect("journal");
    // A sync every 10 simulated minutes, as at surfacings: an hour appended in one burst
    // (at millions of records/s) can outrun the writer and overflow the queue (counted drops).
    for block in 0..6u64 {
        append_seconds(&h, 600, block * 600_000_000, &payload);
        h.sync().expect("sync");
    }
    h.close().expect("close");
    g.throughput(Throughput::Elements(3600 * SECOND.len() as u64));
    g.bench_function("open_1h", |b| {
        b.iter(|| {
            let (h, rep) = Journal::spawn(hour.path(), &cfg()).expect("open");
            assert_eq!(rep.records, 3600 * SECOND.len() as u64);
            h.close().expect("close");
        })
    });
    g.finish();

    if std::env::var_os("BATHYPLAN_BENCH_NO_DAY").is_none() {
        day();
    }
}

/// A day at the simulator's rates through the real writer, once: figures printed.
fn day() {
    let payload: Vec<u8> = (0..640u32).map(|k| (k * 37 % 251) as u8).collect();
    let dir = tempfile::tempdir().expect("tempdir");
    let t0 = Instant::now();
    let (h, _) = Journal::spawn(dir.path(), &cfg()).expect("journal");
    // Surfacing every 10 minutes: a sync each.
    for block in 0..144u64 {
        append_seconds(&h, 600, block * 600_000_000, &payload);
        h.sync().expect("sync");
    }
    let s = h.stats();
    h.close().expect("close");
    let write_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let (h, rep) = Journal::spawn(dir.path(), &cfg()).expect("open");
    let open_s = t1.elapsed().as_secs_f64();
    h.close().expect("close");
    let t2 = Instant::now();
    let n = bathyplan::journal::read(dir.path())
        .expect("read")
        .records()
        .count();
    let read_s = t2.elapsed().as_secs_f64();
    println!(
        "journal day: {} records + {} events, payload {:.1} MB, on disk {:.1} MB in {} segments \
         ({:.1} % framing); written in {write_s:.1} s ({:.0} records/s, {:.1} MB/s); \
         open (recovery) {open_s:.2} s; full read {read_s:.2} s ({n} records)",
        s.records,
        s.events,
        s.bytes as f64 / 1e6,
        rep.bytes_on_disk as f64 / 1e6,
        rep.segments,
        100.0 * (rep.bytes_on_disk as f64 / s.bytes as f64 - 1.0),
        (s.records + s.events) as f64 / write_s,
        rep.bytes_on_disk as f64 / 1e6 / write_s,
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);

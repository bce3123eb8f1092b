//! MAVLink frame codec throughput: decoding a clean stream and one with garbage between
//! frames, and encoding mission items.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};

use bathyplan::link::codec::{Encoder, FrameDecoder};
use bathyplan::link::dialect::*;

fn item(seq: u16) -> MavMessage {
    MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        seq,
        x: 470_000_000 + seq as i32,
        y: 80_000_000,
        z: -3.0,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT,
        target_system: 1,
        target_component: 1,
        autocontinue: 1,
        ..Default::default()
    })
}

fn stream(garbage_every: Option<usize>) -> Vec<u8> {
    let mut enc = Encoder::new(1, 1);
    let mut s = vec![];
    for k in 0..2000u16 {
        enc.encode_into(&item(k), &mut s);
        if garbage_every.is_some_and(|g| (k as usize).is_multiple_of(g)) {
            // A truncated frame and noise, including start bytes.
            let f = enc.encode(&item(k));
            s.extend_from_slice(&f[..f.len() / 2]);
            s.extend_from_slice(&[0xFD, 0x07, 0x00, 0x55, 0xFE, 0x01]);
        }
    }
    s
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("link_codec");
    for (name, s) in [
        ("decode_clean", stream(None)),
        ("decode_with_garbage", stream(Some(10))),
    ] {
        g.throughput(Throughput::Bytes(s.len() as u64));
        g.bench_function(name, |b| {
            b.iter_batched(
                FrameDecoder::new,
                |mut d| {
                    let mut n = 0;
                    for chunk in s.chunks(64) {
                        d.push(chunk);
                        while d.next().is_some() {
                            n += 1;
                        }
                    }
                    assert_eq!(n, 2000);
                },
                BatchSize::SmallInput,
            )
        });
    }
    let msgs: Vec<MavMessage> = (0..2000).map(item).collect();
    g.throughput(Throughput::Elements(msgs.len() as u64));
    g.bench_function("encode_items", |b| {
        let mut enc = Encoder::new(1, 191);
        let mut out = Vec::with_capacity(2000 * 60);
        b.iter(|| {
            out.clear();
            for m in &msgs {
                enc.encode_into(m, &mut out);
            }
            out.len()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

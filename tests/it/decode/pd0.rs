//! PD0: the real WorkHorse file against an independent reader, chunking, resynchronisation.

use bathyplan::stream::{Decoder, DropReason};

use super::{check_resync, decode_chunked, read};
use crate::common;

/// An independent PD0 reader written from the RDI manual with `struct` (not a port of the
/// Rust decoder): one JSON line per ensemble, then the length of any truncated tail.
const PD0_REFERENCE: &str = r#"
import sys, struct, json, calendar
d = open(sys.argv[1], 'rb').read()
i = 0
while True:
    j = d.find(b'\x7f\x7f', i)
    if j < 0:
        break
    if j + 4 > len(d):
        print(json.dumps({"tail": len(d) - j})); break
    nbytes, = struct.unpack_from('<H', d, j + 2)
    if j + nbytes + 2 > len(d):
        print(json.dumps({"tail": len(d) - j})); break
    checksum, = struct.unpack_from('<H', d, j + nbytes)
    if sum(d[j:j + nbytes]) % 65536 != checksum:
        i = j + 1; continue
    ntypes = d[j + 5]
    blocks = {}
    for off in struct.unpack_from('<%dH' % ntypes, d, j + 6):
        blocks[struct.unpack_from('<H', d, j + off)[0]] = j + off
    fl, vl = blocks[0x0000], blocks[0x0080]
    num, = struct.unpack_from('<H', d, vl + 2)
    century, yy, mo, dd, hh, mi, ss, hs = d[vl + 57:vl + 65]
    us = calendar.timegm((century * 100 + yy, mo, dd, hh, mi, ss)) * 1000000 + hs * 10000
    sos, depth_dm, heading, pitch, roll = struct.unpack_from('<HHHhh', d, vl + 14)
    rec = {"seq": num + (d[vl + 11] << 16), "t_us": us, "depth_dm": depth_dm,
           "heading": heading, "pitch": pitch, "roll": roll, "ex": d[fl + 25]}
    if 0x0600 in blocks:
        bt = blocks[0x0600]
        lo = struct.unpack_from('<4H', d, bt + 16)
        hi = d[bt + 77:bt + 81]
        rec["range_cm"] = [lo[b] + (hi[b] << 16) for b in range(4)]
        rec["vel"] = list(struct.unpack_from('<4h', d, bt + 24))
        rec["corr"] = list(d[bt + 32:bt + 36])
        rec["pg"] = list(d[bt + 40:bt + 44])
    print(json.dumps(rec))
    i = j + nbytes + 2
"#;

#[test]
fn pd0_real_file_matches_independent_reader_and_reports_truncated_tail() {
    use bathyplan::nav::pd0::{CoordFrame, Pd0Decoder};
    use bathyplan::nav::Velocity;

    let path = common::need_data!("RDI_withBT.000");
    let out = common::run_python(PD0_REFERENCE, &[path.to_str().unwrap()]);
    let mut refs: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let tail = refs.pop().unwrap()["tail"]
        .as_u64()
        .expect("reference sees a tail");

    let mut dec = Pd0Decoder::pd0();
    let ens = dec.decode_all(&read!("RDI_withBT.000"));
    assert_eq!(ens.len(), 1721);
    assert_eq!(refs.len(), ens.len());
    let drops = dec.drops();
    assert_eq!(tail, 99);
    assert_eq!(drops.events(DropReason::Truncated), 1);
    assert_eq!(drops.bytes(DropReason::Truncated), tail);
    assert_eq!(drops.total_bytes(), tail, "nothing else dropped: {drops}");

    let (mut three_beam, mut four_beam) = (0, 0);
    for (i, (e, r)) in ens.iter().zip(&refs).enumerate() {
        let d = &e.dvl;
        assert_eq!(
            d.seq,
            Some(r["seq"].as_u64().unwrap() as u32),
            "ensemble {i}"
        );
        assert_eq!(d.t_us, r["t_us"].as_u64().unwrap(), "ensemble {i}");
        assert_eq!(d.depth, Some(r["depth_dm"].as_f64().unwrap() / 10.0));
        assert_eq!(d.heading, Some(r["heading"].as_f64().unwrap() / 100.0));
        assert_eq!(d.pitch, Some(r["pitch"].as_f64().unwrap() / 100.0));
        assert_eq!(d.roll, Some(r["roll"].as_f64().unwrap() / 100.0));
        assert_eq!(
            (r["ex"].as_u64().unwrap() >> 3) & 3,
            3,
            "this file is in earth axes"
        );
        assert_eq!(e.frame, CoordFrame::Earth);
        let bt = e
            .bottom_track
            .expect("every ensemble has a bottom-track block");
        let range: Vec<u64> = r["range_cm"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_u64().unwrap())
            .collect();
        let vel: Vec<i64> = r["vel"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_i64().unwrap())
            .collect();
        for b in 0..4 {
            let expect = (range[b] > 0).then(|| range[b] as f64 / 100.0);
            assert_eq!(d.beam_range[b], expect, "ensemble {i} beam {b} range");
            assert_eq!(bt.correlation[b] as u64, r["corr"][b].as_u64().unwrap());
            assert_eq!(bt.percent_good[b] as u64, r["pg"][b].as_u64().unwrap());
        }
        let bad = |v: i64| v == -32768;
        if vel[..3].iter().any(|&v| bad(v)) {
            assert_eq!(d.velocity, None, "ensemble {i}");
        } else {
            three_beam += 1;
            // PD0 gives the bottom's motion; the record carries the vehicle's.
            let m = |v: i64| -(v as f64) / 1000.0;
            assert_eq!(
                d.velocity,
                Some(Velocity::Earth([m(vel[0]), m(vel[1]), m(vel[2])])),
                "ensemble {i}"
            );
            assert_eq!(e.error_velocity, (!bad(vel[3])).then(|| m(vel[3])));
        }
        if e.error_velocity.is_some() && d.beam_range.iter().all(|r| r.is_some()) {
            four_beam += 1;
            let mean = range.iter().sum::<u64>() as f64 / 400.0;
            assert!((d.altitude.unwrap() - mean).abs() < 1e-12);
        }
    }
    // The recording's description: 898 ensembles with a valid 4-beam solution; 3 more are 3-beam solutions.
    assert_eq!(four_beam, 898);
    assert_eq!(three_beam, 901);
    // Altitude needs three beams; bottom at ~7–10 m where tracked.
    for e in &ens {
        let beams = e.dvl.beam_range.iter().flatten().count();
        assert_eq!(e.dvl.altitude.is_some(), beams >= 3);
    }
    let mut alt: Vec<f64> = ens
        .iter()
        .filter(|e| e.error_velocity.is_some())
        .filter_map(|e| e.dvl.altitude)
        .collect();
    alt.sort_by(f64::total_cmp);
    let median = alt[alt.len() / 2];
    assert!(
        (7.0..=10.0).contains(&median),
        "median 4-beam altitude {median}"
    );
}

#[test]
fn pd0_any_chunk_size_gives_identical_ensembles() {
    use bathyplan::nav::pd0::Pd0Decoder;
    let bytes = read!("RDI_withBT.000");
    let whole = Pd0Decoder::pd0().decode_all(&bytes);
    // Every chunk size 1..=64 over the whole file (truncated tail included), then big ones.
    for chunk in 1..=64 {
        let (ens, dec) = decode_chunked(Pd0Decoder::pd0(), &bytes, chunk);
        assert_eq!(ens, whole, "chunk {chunk}");
        assert_eq!(
            dec.drops().bytes(DropReason::Truncated),
            99,
            "chunk {chunk}"
        );
        assert_eq!(dec.drops().total_bytes(), 99);
    }
    for chunk in [581, 4096, 65536, 1 << 20] {
        let (ens, dec) = decode_chunked(Pd0Decoder::pd0(), &bytes, chunk);
        assert_eq!(ens, whole, "chunk {chunk}");
        assert_eq!(dec.drops().bytes(DropReason::Truncated), 99);
    }
}

#[test]
fn pd0_resynchronises_after_garbage_and_counts_bad_checksums() {
    use bathyplan::nav::pd0::Pd0Decoder;
    let bytes = read!("RDI_withBT.000");
    let records: Vec<Vec<u8>> = bytes[..60 * 581].chunks(581).map(|c| c.to_vec()).collect();
    let expect = Pd0Decoder::pd0().decode_all(&records.concat());
    assert_eq!(expect.len(), 60);
    check_resync(Pd0Decoder::pd0, &records, &expect, 0);

    // One corrupted byte: that ensemble alone is dropped, as a bad checksum of its length.
    let mut bad = records.concat();
    bad[10 * 581 + 300] ^= 0x55;
    let mut dec = Pd0Decoder::pd0();
    let got = dec.decode_all(&bad);
    assert_eq!(got.len(), 59);
    assert_eq!(got[..10], expect[..10]);
    assert_eq!(got[10..], expect[11..]);
    let d = dec.drops();
    assert_eq!(
        (
            d.events(DropReason::BadChecksum),
            d.bytes(DropReason::BadChecksum)
        ),
        (1, 581)
    );
    assert_eq!(d.total_bytes(), 581);
}

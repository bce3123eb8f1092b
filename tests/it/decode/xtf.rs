//! XTF: the real Iver2 file against pyxtf, chunking, resynchronisation.

use bathyplan::sonar::xtf::XtfDecoder;
use bathyplan::sonar::Ping;
use bathyplan::stream::{Decoder, DropReason};

use super::{check_resync, decode_chunked, read};
use crate::common;

const PYXTF_DUMP: &str = r#"
import sys, json, numpy as np, pyxtf
fh, packets = pyxtf.xtf_read(sys.argv[1])
pings = packets[pyxtf.XTFHeaderType.sonar]
samples = []
# Floats as repr() strings: Rust's parse is exact, serde_json's default is not.
f = lambda x: repr(float(x))
for p in pings:
    t = p.get_time()
    us = int((t - np.datetime64('1970-01-01T00:00:00', 'us')) / np.timedelta64(1, 'us'))
    print(json.dumps({
        "t_us": us, "lat": f(p.SensorYcoordinate), "lon": f(p.SensorXcoordinate),
        "depth": f(p.SensorDepth), "altitude": f(p.SensorPrimaryAltitude),
        "heading": f(p.SensorHeading), "pitch": f(p.SensorPitch), "roll": f(p.SensorRoll),
        "speed": f(p.SensorSpeed), "sv": f(p.SoundVelocity),
        "slant": [f(c.SlantRange) for c in p.ping_chan_headers],
        "freq": [f(c.Frequency) for c in p.ping_chan_headers],
        "n": [len(d) for d in p.data],
        "types": [fh.sonar_info[i].TypeOfChannel for i in range(len(p.data))],
    }))
    for d in p.data:
        samples.append(d.astype('<f4'))
np.concatenate(samples).tofile(sys.argv[2])
"#;

fn as_opt(v: &serde_json::Value) -> f64 {
    v.as_str().expect("float as text").parse().expect("float")
}

/// pyxtf reports "no navigation" as zeros; the decoder reports it as absent.
fn check_field(name: &str, i: usize, ours: Option<f64>, theirs: f64, absent_if_zero: bool) {
    match ours {
        Some(v) => assert_eq!(v, theirs, "ping {i} {name}"),
        None => assert!(
            absent_if_zero && theirs == 0.0,
            "ping {i} {name}: decoder has none, pyxtf {theirs}"
        ),
    }
}

#[test]
fn xtf_real_file_matches_pyxtf_field_by_field() {
    let path = common::need_data!("scotsman-iver2.xtf");
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("samples.f32");
    let out = common::run_python(PYXTF_DUMP, &[path.to_str().unwrap(), raw.to_str().unwrap()]);
    let refs: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let raw = std::fs::read(&raw).unwrap();
    let ref_samples: Vec<f32> = raw
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();

    let mut dec = XtfDecoder::xtf();
    let pings = dec.decode_all(&read!("scotsman-iver2.xtf"));
    assert!(dec.drops().is_empty(), "drops: {}", dec.drops());
    assert_eq!(pings.len(), 461);
    assert_eq!(refs.len(), 461);
    let hdr = dec.format().header().expect("file header");
    assert_eq!(hdr.sonar_channels.len(), 2);

    let mut k = 0;
    for (i, (p, r)) in pings.iter().zip(&refs).enumerate() {
        assert_eq!(p.port.len(), 1024, "ping {i}");
        assert_eq!(p.starboard.len(), 1024, "ping {i}");
        assert_eq!(p.t_us, r["t_us"].as_u64().unwrap(), "ping {i} time");
        let n = &p.nav;
        check_field("lat", i, n.lat, as_opt(&r["lat"]), true);
        check_field("lon", i, n.lon, as_opt(&r["lon"]), true);
        // Single-precision fields: the decoder widens the same f32 bits.
        check_field("depth", i, n.depth, as_opt(&r["depth"]), true);
        check_field("altitude", i, n.altitude, as_opt(&r["altitude"]), true);
        check_field("heading", i, n.heading, as_opt(&r["heading"]), true);
        check_field("pitch", i, n.pitch, as_opt(&r["pitch"]), true);
        check_field("roll", i, n.roll, as_opt(&r["roll"]), true);
        // XTF stores SensorSpeed in knots; the Ping carries m/s.
        let knots = as_opt(&r["speed"]);
        match n.speed {
            Some(s) => assert!(
                (s - knots * 1852.0 / 3600.0).abs() < 1e-12,
                "ping {i} speed"
            ),
            None => assert_eq!(knots, 0.0, "ping {i} speed"),
        }
        let slant = as_opt(&r["slant"][0]);
        assert!((p.range_end - slant).abs() < 1e-12, "ping {i} range");
        assert_eq!(p.frequency_hz, Some(as_opt(&r["freq"][0]) * 1000.0));
        // SoundVelocity is stored halved in this file.
        assert_eq!(p.sound_speed, Some(2.0 * as_opt(&r["sv"])));
        for (side, ty) in r["types"].as_array().unwrap().iter().enumerate() {
            let n = r["n"][side].as_u64().unwrap() as usize;
            let theirs = &ref_samples[k..k + n];
            k += n;
            // pyxtf gives the stored order; the decoder turns port nearest-first.
            let ours: Vec<f32> = match ty.as_u64().unwrap() {
                1 => p.port.iter().rev().copied().collect(),
                2 => p.starboard.clone(),
                t => panic!("unexpected channel type {t}"),
            };
            assert_eq!(ours.as_slice(), theirs, "ping {i} channel {side} samples");
        }
    }
    assert_eq!(k, ref_samples.len());
    // Only the first ping lacks navigation; the rest have it all.
    assert!(pings[0].nav.lat.is_none());
    assert!(pings[1..]
        .iter()
        .all(|p| p.nav.lat.is_some() && p.nav.altitude.is_some()));
}

/// Both sides run nearest first: the water column (slant range below the altitude) is dark
/// at the start of each side and the bed bright beyond it, on every ping.
#[test]
fn xtf_both_sides_start_at_nadir() {
    let pings = XtfDecoder::xtf().decode_all(&read!("scotsman-iver2.xtf"));
    let median = |v: &[f32]| {
        let mut v = v.to_vec();
        v.sort_by(f32::total_cmp);
        v[v.len() / 2]
    };
    let mut checked = 0;
    for p in &pings {
        let Some(h) = p.nav.altitude else { continue };
        let dr = (p.range_end - p.range_start) / 1024.0;
        let k = |r: f64| (r / dr) as usize;
        for side in [&p.port, &p.starboard] {
            let water = median(&side[k(0.3 * h)..k(0.8 * h)]);
            let bed = median(&side[k(1.2 * h)..k(2.0 * h)]);
            assert!(water < 0.3 * bed, "t {}: water {water}, bed {bed}", p.t_us);
        }
        checked += 1;
    }
    assert_eq!(checked, 460);
    // Reading the port channel as stored would put the water column at the far end.
    let raw = XtfDecoder::xtf_port_near_first().decode_all(&read!("scotsman-iver2.xtf"));
    let p = &raw[100];
    assert!(median(&p.port[..200]) > 3.0 * median(&p.port[1024 - 200..]));
}

fn same_pings(a: &[Ping], b: &[Ping]) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x, y, "ping {i}");
    }
}

#[test]
fn xtf_any_chunk_size_gives_identical_pings() {
    let bytes = read!("scotsman-iver2.xtf");
    let whole = XtfDecoder::xtf().decode_all(&bytes);
    // Every chunk size 1..=64 over the whole file (its last ping cut short), then big ones.
    let cut = &bytes[..bytes.len() - 1000];
    let cut_whole = XtfDecoder::xtf().decode_all(cut);
    same_pings(&cut_whole, &whole[..460]);
    for chunk in 1..=64 {
        let (pings, dec) = decode_chunked(XtfDecoder::xtf(), cut, chunk);
        same_pings(&pings, &cut_whole);
        assert_eq!(
            dec.drops().bytes(DropReason::Truncated),
            3480,
            "chunk {chunk}"
        );
        assert_eq!(dec.drops().total_bytes(), 3480, "chunk {chunk}");
    }
    for chunk in [1000, 4096, 4480, 65536, 1 << 20] {
        let (pings, dec) = decode_chunked(XtfDecoder::xtf(), &bytes, chunk);
        same_pings(&pings, &whole);
        assert!(dec.drops().is_empty());
    }
}

#[test]
fn xtf_resynchronises_after_garbage() {
    let bytes = read!("scotsman-iver2.xtf");
    let n = 40;
    let mut records = vec![bytes[..1024].to_vec()];
    records.extend((0..n).map(|i| bytes[1024 + 4480 * i..1024 + 4480 * (i + 1)].to_vec()));
    let expect = XtfDecoder::xtf().decode_all(&records.concat());
    assert_eq!(expect.len(), n);
    check_resync(XtfDecoder::xtf, &records, &expect, 0);
}

/// Writes an XTF with pyxtf's own structures: an 8-bit port and an IEEE-float starboard
/// channel of different lengths, a notes packet, 64-byte padding, and a port-only ping; then
/// reads it back with pyxtf and prints what it sees.
const PYXTF_WRITE: &str = r#"
import sys, json, ctypes, numpy as np, pyxtf
from pyxtf import XTFFileHeader, XTFPingHeader, XTFPingChanHeader, XTFNotesHeader, XTFHeaderType
rng = np.random.default_rng(5)
fh = XTFFileHeader()
fh.NavUnits = 3
fh.NumberOfSonarChannels = 2
fh.ChanInfo[0].TypeOfChannel = 1; fh.ChanInfo[0].BytesPerSample = 1; fh.ChanInfo[0].SampleFormat = 8
fh.ChanInfo[1].TypeOfChannel = 2; fh.ChanInfo[1].BytesPerSample = 4; fh.ChanInfo[1].SampleFormat = 5
fh.ChanInfo[1].SubChannelNumber = 1
out = bytearray(bytes(fh))
notes = XTFNotesHeader()
notes.Year, notes.Month, notes.Day = 2024, 6, 1
notes.NotesText = b'start of line 3'
notes.NumBytesThisRecord = ctypes.sizeof(notes)
out += bytes(notes)
for k in range(5):
    chans = [0, 1] if k != 3 else [0]
    data = [rng.integers(0, 256, 200).astype(np.uint8), (rng.random(300) * 1e4).astype('<f4')]
    ph = XTFPingHeader()
    ph.HeaderType = XTFHeaderType.sonar.value
    ph.NumChansToFollow = len(chans)
    ph.Year, ph.Month, ph.Day, ph.Hour, ph.Minute, ph.Second, ph.HSeconds = 2024, 6, 1, 12, 0, k, 50
    ph.SoundVelocity = 1480.0
    ph.SensorYcoordinate, ph.SensorXcoordinate = 44.5 + k * 1e-5, -73.25
    ph.SensorDepth, ph.SensorPrimaryAltitude = 3.0 + k, 6.5
    ph.SensorHeading, ph.SensorPitch, ph.SensorRoll, ph.SensorSpeed = -10.0 + k, 1.5, -0.5, 3.0
    body = bytearray()
    for c in chans:
        ch = XTFPingChanHeader()
        ch.ChannelNumber = c
        ch.SlantRange = 40.0
        ch.TimeDelay = 0.002
        ch.Frequency = 455
        ch.NumSamples = len(data[c])
        body += bytes(ch) + data[c].tobytes()
    n = ctypes.sizeof(ph) + len(body)
    padded = (n + 63) // 64 * 64
    ph.NumBytesThisRecord = padded
    out += bytes(ph) + body + bytes(padded - n)
open(sys.argv[1], 'wb').write(out)
fh2, packets = pyxtf.xtf_read(sys.argv[1])
for p in packets[XTFHeaderType.sonar]:
    print(json.dumps({"t": str(p.get_time()), "lat": repr(p.SensorYcoordinate), "depth": repr(p.SensorDepth),
        "heading": repr(p.SensorHeading), "speed": repr(p.SensorSpeed),
        "data": [[repr(float(v)) for v in d] for d in p.data]}))
"#;

#[test]
fn xtf_written_by_pyxtf_with_8_bit_and_float_channels_decodes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mixed.xtf");
    let out = common::run_python(PYXTF_WRITE, &[path.to_str().unwrap()]);
    let refs: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(refs.len(), 5);
    let mut dec = XtfDecoder::xtf();
    let pings = dec.decode_all(&std::fs::read(&path).unwrap());
    assert_eq!(pings.len(), 5);
    // The notes packet is a well-formed record of a type not decoded; nothing else dropped.
    let d = dec.drops();
    assert_eq!(d.events(DropReason::Unsupported), 1, "{d}");
    assert_eq!(d.total_events(), 1, "{d}");
    let f = |v: &serde_json::Value| -> f64 { v.as_str().unwrap().parse().unwrap() };
    for (k, (p, r)) in pings.iter().zip(&refs).enumerate() {
        let data = r["data"].as_array().unwrap();
        let port: Vec<f32> = data[0]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| f(v) as f32)
            .collect();
        // Port is stored far first: the decoder's nearest-first is the reverse.
        assert_eq!(
            p.port.iter().rev().copied().collect::<Vec<_>>(),
            port,
            "ping {k} port (u8)"
        );
        if k == 3 {
            assert!(p.starboard.is_empty(), "port-only ping");
        } else {
            let stbd: Vec<f32> = data[1]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| f(v) as f32)
                .collect();
            assert_eq!(p.starboard, stbd, "ping {k} starboard (f32)");
        }
        assert_eq!(p.nav.lat, Some(f(&r["lat"])));
        assert_eq!(p.nav.depth, Some(f(&r["depth"])));
        // Heading −10° + k wraps into [0, 360).
        assert_eq!(p.nav.heading, Some((f(&r["heading"])).rem_euclid(360.0)));
        assert!((p.nav.speed.unwrap() - 3.0 * 1852.0 / 3600.0).abs() < 1e-12);
        assert_eq!(
            p.t_us,
            1_717_243_200_000_000 + k as u64 * 1_000_000 + 500_000
        );
        assert_eq!(p.frequency_hz, Some(455e3));
        assert_eq!(p.sound_speed, Some(1480.0));
        // Recording starts 2 ms after transmit: 1.48 m of slant range.
        assert!((p.range_start - 0.002 * 1480.0 / 2.0).abs() < 1e-6);
        assert_eq!(p.range_end, 40.0);
    }
}

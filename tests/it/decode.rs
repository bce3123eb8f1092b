//! Decoders against real recordings and independent readers (pyxtf, a struct-based PD0
//! reader), chunk-size invariance, resynchronisation after garbage, and `bathyplan decode`.
//! Shared fixtures live here; one submodule per format.

use bathyplan::sonar::Ping;
use bathyplan::stream::{Decoder, DropReason};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod cli;
mod fuzz;
mod pd0;
mod sportscan;
mod waterlinked;
mod xtf;

/// The bytes of a real recording; without a data directory, return from the calling test (a
/// skip, see [`crate::common::data`]).
macro_rules! read {
    ($name:expr) => {
        std::fs::read($crate::common::need_data!($name)).expect("test data file")
    };
}
pub(crate) use read;

/// Decode `bytes` pushed in chunks of `chunk` bytes, draining after every push.
pub fn decode_chunked<D: Decoder>(mut dec: D, bytes: &[u8], chunk: usize) -> (Vec<D::Record>, D) {
    let mut out = Vec::new();
    for c in bytes.chunks(chunk) {
        dec.push(c);
        while let Some(r) = dec.next_record() {
            out.push(r);
        }
    }
    dec.finish();
    while let Some(r) = dec.next_record() {
        out.push(r);
    }
    (out, dec)
}

// ---------------------------------------------------------------- resynchronisation

/// `records` joined with random garbage (1–100 bytes) after every `every`-th record; returns
/// the stream and the number of garbage bytes inserted.
pub fn with_garbage(records: &[Vec<u8>], every: usize, seed: u64) -> (Vec<u8>, u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    let mut garbage = 0;
    for (i, r) in records.iter().enumerate() {
        out.extend_from_slice(r);
        if i % every == every - 1 {
            let n = rng.random_range(1..=100);
            out.extend((0..n).map(|_| rng.random::<u8>()));
            garbage += n as u64;
        }
    }
    (out, garbage)
}

/// Records survive garbage between them, in any chunking, and every garbage byte is counted.
pub fn check_resync<D: Decoder>(
    make: impl Fn() -> D,
    records: &[Vec<u8>],
    expect: &[D::Record],
    truncated_tail: u64,
) where
    D::Record: PartialEq + std::fmt::Debug,
{
    for seed in 0..4 {
        let (stream, garbage) = with_garbage(records, 1 + seed as usize, seed);
        for chunk in [1, 3, 64, 1000, usize::MAX] {
            let (got, dec) = decode_chunked(make(), &stream, chunk.min(stream.len()));
            assert_eq!(
                got.len(),
                expect.len(),
                "seed {seed} chunk {chunk}: {}",
                dec.drops()
            );
            assert!(got == expect, "seed {seed} chunk {chunk}: records differ");
            let d = dec.drops();
            assert_eq!(
                d.bytes(DropReason::Truncated),
                truncated_tail,
                "seed {seed}: {d}"
            );
            assert_eq!(
                d.total_bytes() - truncated_tail,
                garbage,
                "seed {seed}: {d}"
            );
            assert!(d.events(DropReason::Garbage) + d.events(DropReason::BadChecksum) >= 1);
            assert_eq!(dec.buffered(), 0);
        }
    }
}

/// Synthetic SportScan pings: 200 samples a side, 7-bit intensities, navigation as `.81S`
/// carries it (position to a thousandth of a minute, heading to 0.1°, speed to 0.1 kn).
pub fn sportscan_pings(n: usize, seed: u64) -> Vec<Ping> {
    use bathyplan::sonar::PingNav;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|i| Ping {
            t_us: 1_700_000_000_000_000 + i as u64 * 130_000,
            port: (0..200).map(|_| rng.random_range(0..128) as f32).collect(),
            starboard: (0..200).map(|_| rng.random_range(0..128) as f32).collect(),
            range_start: 0.0,
            range_end: 30.0,
            frequency_hz: Some(bathyplan::sonar::s81::HIGH_FREQUENCY_HZ),
            sound_speed: None,
            nav: PingNav {
                lat: Some(44.5 + i as f64 * 1e-5),
                lon: Some(-73.2 - i as f64 * 1e-5),
                heading: Some((i as f64 * 7.3) % 360.0),
                speed: Some(1.5),
                ..PingNav::default()
            },
        })
        .collect()
}

pub fn wl_sentences(n: usize, seed: u64) -> Vec<Vec<u8>> {
    use bathyplan::nav::wrz::crc8;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|i| {
            let body = match i % 3 {
                0 => format!(
                    "wrz,{:.3},{:.3},{:.3},{},{:.2},{:.3},1e-07;0;1.4;0;1.2;0;0.2;0;1e+09,{},{},{:.2},0",
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-0.2..0.2),
                    if i % 7 == 0 { "n" } else { "y" },
                    rng.random_range(0.5..20.0),
                    rng.random_range(0.0..0.1),
                    1_700_000_000_000_000u64 + i as u64 * 80_000,
                    1_700_000_000_000_000u64 + i as u64 * 80_000 + 9_000,
                    80.0
                ),
                1 => format!(
                    "wru,{},{:.3},{:.2},-40,-95",
                    i % 4,
                    rng.random_range(-1.0..1.0),
                    rng.random_range(0.5..20.0)
                ),
                _ => format!(
                    "wrp,{:.3},{:.2},{:.2},{:.2},0.4,1.0,2.0,{:.1},0",
                    1_700_000_000.0 + i as f64 * 0.2,
                    i as f64 * 0.1,
                    i as f64 * 0.05,
                    3.0,
                    rng.random_range(0.0..360.0)
                ),
            };
            let eol = if i % 2 == 0 { "\r\n" } else { "\n" };
            format!("{body}*{:02x}{eol}", crc8(body.as_bytes())).into_bytes()
        })
        .collect()
}

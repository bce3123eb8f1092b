//! Property tests: random and mutated bytes never panic any decoder, every byte pushed is
//! accounted for (accepted, dropped by reason, or still buffered), and the buffer never holds
//! more than one maximal frame after draining.

use std::sync::OnceLock;

use proptest::prelude::*;

use bathyplan::nav::pd0::Pd0Decoder;
use bathyplan::nav::wrz::{WaterLinked, WrzDecoder};
use bathyplan::sonar::s81::{encode_record, encode_reply, S81Decoder};
use bathyplan::sonar::xtf::XtfDecoder;
use bathyplan::stream::{Decoder, Format, Framed};

/// Cases per property: small for CI, `PROPTEST_CASES=100000` for a deep local run.
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Push `bytes` in `chunk`-sized pieces, checking the bounds after every drain.
fn exercise<F: Format>(mut dec: Framed<F>, bytes: &[u8], chunk: usize) -> usize {
    let mut records = 0;
    for c in bytes.chunks(chunk.max(1)) {
        dec.push(c);
        while dec.next_record().is_some() {
            records += 1;
        }
        assert!(
            dec.buffered() <= F::MAX_FRAME,
            "buffer {} > {}",
            dec.buffered(),
            F::MAX_FRAME
        );
    }
    dec.finish();
    while dec.next_record().is_some() {
        records += 1;
    }
    assert_eq!(dec.buffered(), 0, "finish leaves nothing behind");
    assert_eq!(
        dec.accepted_bytes() + dec.drops().total_bytes(),
        bytes.len() as u64,
        "every byte accepted or counted as dropped ({})",
        dec.drops()
    );
    records
}

fn all_decoders(bytes: &[u8], chunk: usize) {
    exercise(XtfDecoder::xtf(), bytes, chunk);
    exercise(Pd0Decoder::pd0(), bytes, chunk);
    exercise(S81Decoder::s81(), bytes, chunk);
    exercise(WrzDecoder::wrz(), bytes, chunk);
}

/// Valid streams of every format to mutate; `None` without a data directory for the real
/// recordings (see `common::data`).
fn seeds() -> Option<&'static [Vec<u8>; 4]> {
    static SEEDS: OnceLock<Option<[Vec<u8>; 4]>> = OnceLock::new();
    thread_local!(static SAID: std::cell::Cell<bool> = const { std::cell::Cell::new(false) });
    let seeds = SEEDS.get_or_init(|| {
        SAID.set(true);
        let xtf = std::fs::read(crate::common::data("scotsman-iver2.xtf")?).unwrap();
        let pd0 = std::fs::read(crate::common::data("RDI_withBT.000")?).unwrap();
        let pings = super::sportscan_pings(3, 1);
        let mut s81: Vec<u8> = pings
            .iter()
            .flat_map(|p| encode_record(p, false).unwrap())
            .collect();
        for p in &pings {
            s81.extend(encode_reply(&p.port, &p.starboard, 60));
        }
        Some([
            xtf[..1024 + 3 * 4480].to_vec(),
            pd0[..5 * 581].to_vec(),
            s81,
            super::wl_sentences(12, 5).concat(),
        ])
    });
    // Without them, one skip line per test (a test's cases run on its thread), not per case.
    if seeds.is_none() && !SAID.replace(true) {
        let _ = crate::common::data("scotsman-iver2.xtf");
    }
    seeds.as_ref()
}

/// [`seeds`], or end the proptest case (a skip) without the real recordings.
macro_rules! seeds_or_skip {
    () => {
        match seeds() {
            Some(s) => s,
            None => return Ok(()),
        }
    };
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip(usize, u8),
    Insert(usize, Vec<u8>),
    Delete(usize, usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1..=255u8).prop_map(|(p, b)| Mutation::Flip(p, b)),
        (any::<usize>(), prop::collection::vec(any::<u8>(), 1..40))
            .prop_map(|(p, v)| Mutation::Insert(p, v)),
        (any::<usize>(), 1..600usize).prop_map(|(p, n)| Mutation::Delete(p, n)),
    ]
}

fn mutate(mut s: Vec<u8>, muts: &[Mutation], cut: Option<usize>) -> Vec<u8> {
    for m in muts {
        let len = s.len().max(1);
        match m {
            Mutation::Flip(p, b) if !s.is_empty() => s[p % len] ^= b,
            Mutation::Insert(p, v) => {
                let at = p % (s.len() + 1);
                s.splice(at..at, v.iter().copied());
            }
            Mutation::Delete(p, n) if !s.is_empty() => {
                let at = p % len;
                let end = (at + n).min(s.len());
                s.drain(at..end);
            }
            _ => {}
        }
    }
    if let Some(c) = cut {
        s.truncate(c % (s.len() + 1));
    }
    s
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(96), ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic_or_lose_count(
        bytes in prop::collection::vec(any::<u8>(), 0..3000),
        chunk in 1..400usize,
    ) {
        all_decoders(&bytes, chunk);
    }

    /// Random bytes biased towards every format's sync patterns, so parsers get past them.
    #[test]
    fn sync_laden_bytes_never_panic_or_lose_count(
        parts in prop::collection::vec(
            prop_oneof![
                Just(vec![0xCE, 0xFA, 0x00]),
                Just(vec![0x7B]),
                Just(vec![0x7F, 0x7F]),
                Just(b"81S".to_vec()),
                Just(b"IGX\x10".to_vec()),
                Just(b"wrz,".to_vec()),
                Just(b"*".to_vec()),
                Just(b"\n".to_vec()),
                prop::collection::vec(any::<u8>(), 1..16),
            ],
            0..200,
        ),
        chunk in 1..64usize,
    ) {
        all_decoders(&parts.concat(), chunk);
    }

    #[test]
    fn mutated_streams_never_panic_or_lose_count(
        which in 0..4usize,
        muts in prop::collection::vec(mutation(), 0..6),
        cut in prop::option::of(any::<usize>()),
        chunk in 1..700usize,
    ) {
        let s = mutate(seeds_or_skip!()[which].clone(), &muts, cut);
        match which {
            0 => { exercise(XtfDecoder::xtf(), &s, chunk); }
            1 => { exercise(Pd0Decoder::pd0(), &s, chunk); }
            2 => { exercise(S81Decoder::s81(), &s, chunk); }
            _ => { exercise(WrzDecoder::wrz(), &s, chunk); }
        }
    }

    /// Flipping bytes inside one record loses at most that record (for the formats with a
    /// checksum, none of the others).
    #[test]
    fn one_corrupt_record_costs_at_most_itself(k in 0..5usize, at in 0..579usize, b in 1..=255u8) {
        let mut s = seeds_or_skip!()[1].clone();
        s[k * 581 + at] ^= b;
        let n = exercise(Pd0Decoder::pd0(), &s, 97);
        prop_assert_eq!(n, 4);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(200), ..ProptestConfig::default() })]

    /// Mutate a PD0 ensemble's contents (offset table, leaders, bottom track) and re-seal its
    /// checksum, so the field decoding itself is fuzzed, not just the framing.
    #[test]
    fn resealed_pd0_ensembles_never_panic(
        flips in prop::collection::vec((0..579usize, any::<u8>()), 1..12),
    ) {
        let mut e = seeds_or_skip!()[1][581..2 * 581].to_vec();
        for (at, v) in flips {
            // Keep the sync and length so the checksum decides validity.
            if at >= 4 {
                e[at] = v;
            }
        }
        let sum = e[..579].iter().fold(0u16, |a, &b| a.wrapping_add(b as u16));
        e[579..581].copy_from_slice(&sum.to_le_bytes());
        let n = exercise(Pd0Decoder::pd0(), &e, 61);
        prop_assert!(n <= 1);
    }

    /// Mutate the XTF file header's channel table and a ping's header and channel headers
    /// (where the layout lives; samples are just numbers).
    #[test]
    fn xtf_header_mutations_never_panic(
        flips in prop::collection::vec((0..600usize, any::<u8>(), any::<bool>()), 1..10),
        chunk in 1..5000usize,
    ) {
        let mut s = seeds_or_skip!()[0].clone();
        for (at, v, in_file_header) in flips {
            // File header: the counts and the ChanInfo table; ping: its header and the first
            // channel header.
            let i = if in_file_header { 160 + at % 864 } else { 1024 + 4480 + at % 320 };
            s[i] = v;
        }
        let n = exercise(XtfDecoder::xtf(), &s, chunk);
        prop_assert!(n <= 3);
    }

    /// Mutate Water Linked sentence text and re-seal its CRC: the field parsing is fuzzed.
    #[test]
    fn resealed_wl_sentences_never_panic(
        which in 0..12usize,
        edits in prop::collection::vec((any::<usize>(), prop::sample::select(b",;.-+eyn0123456789 wrzup*".to_vec())), 1..8),
    ) {
        use bathyplan::nav::wrz::crc8;
        let all = super::wl_sentences(12, 5);
        let line = String::from_utf8(all[which].clone()).unwrap();
        let mut body = line.split('*').next().unwrap().as_bytes().to_vec();
        for (at, c) in edits {
            let i = at % body.len();
            body[i] = c;
        }
        let mut s = body.clone();
        s.extend(format!("*{:02x}\n", crc8(&body)).bytes());
        let n = exercise(WrzDecoder::wrz(), &s, 13);
        prop_assert!(n <= 1);
    }
}

#[test]
fn formats_bound_what_they_wait_for() {
    // Largest claims each header can make, followed by a trickle of bytes.
    let xtf_claim = [0xCE, 0xFA, 0, 0, 1, 0, 0, 0, 0, 0, 0xFF, 0xFF, 0xFF, 0x7F];
    let pd0_claim = [0x7F, 0x7F, 0xFF, 0xFF, 0, 4, 0, 0];
    let filler = vec![0u8; 100_000];
    for claim in [&xtf_claim[..], &pd0_claim[..]] {
        let mut s = claim.to_vec();
        s.extend(&filler);
        exercise(XtfDecoder::xtf(), &s, 4096);
        exercise(Pd0Decoder::pd0(), &s, 4096);
    }
    // A `w` with no line end: the Water Linked decoder gives up after one sentence length.
    let mut s = b"wrz,".to_vec();
    s.extend(std::iter::repeat_n(b'1', 10_000));
    let mut d = WrzDecoder::wrz();
    d.push(&s);
    assert!(d.next_record().is_none());
    assert!(d.buffered() <= <WaterLinked as Format>::MAX_FRAME);
}

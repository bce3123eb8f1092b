//! Tests of the frame codec: reference bytes from pymavlink, chunking, resync, signing.

use super::*;
use crate::link::dialect::*;
use proptest::prelude::*;

fn hex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

// Made by pymavlink 2.4.50 with its standard common dialect (see the tests' history):
// HEARTBEAT(type 12, autopilot 3, base_mode 0x81, custom_mode 19, status 4) from 1/1.
const PY_HEARTBEAT: &str = "fd090000000101000000130000000c038104030679";
// MISSION_ITEM_INT(1,191, seq 3, frame 10, cmd 16, current 0, autocontinue 1, p1 0.5,
// p2 2.0, p3 0, p4 NaN, 473977420, 85455940, z -12.5, mission_type 0).
const PY_ITEM: &str = "fd2500000001014900000000003f00000040000000000000c07f4c52401c44f41705000048c10300100001bf0a00012764";
// The heartbeat signed with key 0..31, link id 7, timestamp 0x0123456789.
const PY_SIGNED: &str = "fd090100000101000000130000000c03810403e18107896745230100cb0b775f50a0";
// The heartbeat as MAVLink 1.
const PY_V1: &str = "fe0900010100130000000c038104039cba";

fn heartbeat() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: 19,
        mavtype: MavType::MAV_TYPE_SUBMARINE,
        autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        base_mode: MavModeFlag::from_bits_truncate(0x81),
        system_status: MavState::MAV_STATE_ACTIVE,
        mavlink_version: 3,
    })
}

fn decode_all(bytes: &[u8], chunk: usize, dec: &mut FrameDecoder) -> Vec<Frame> {
    let mut out = vec![];
    for c in bytes.chunks(chunk.max(1)) {
        dec.push(c);
        while let Some(f) = dec.next() {
            out.push(f);
        }
    }
    out
}

#[test]
fn decodes_pymavlink_frames_and_encodes_the_same_bytes() {
    let mut dec = FrameDecoder::new();
    let frames = decode_all(&hex(PY_HEARTBEAT), 1000, &mut dec);
    assert_eq!(frames.len(), 1);
    assert_eq!(frames[0].message, heartbeat());
    assert_eq!((frames[0].system_id(), frames[0].component_id()), (1, 1));
    let mut enc = Encoder::new(1, 1);
    assert_eq!(enc.encode(&heartbeat()), hex(PY_HEARTBEAT));

    let frames = decode_all(&hex(PY_ITEM), 1000, &mut dec);
    let MavMessage::MISSION_ITEM_INT(it) = &frames[0].message else {
        panic!("{:?}", frames[0].message)
    };
    assert_eq!(
        (it.seq, it.frame, it.command, it.x, it.y, it.z),
        (
            3,
            MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT,
            MavCmd::MAV_CMD_NAV_WAYPOINT,
            473977420,
            85455940,
            -12.5
        )
    );
    assert!(it.param4.is_nan() && it.autocontinue == 1 && it.target_component == 191);
    // Our encoder writes the same bytes pymavlink did (sequence aside).
    let mut enc = Encoder::new(1, 1);
    let mut ours = enc.encode(&frames[0].message);
    ours[4] = 0;
    assert_eq!(ours, hex(PY_ITEM));
    assert_eq!(dec.drops(), &LinkDrops::default());
}

#[test]
fn every_chunk_size_gives_the_same_frames() {
    let mut enc = Encoder::new(1, 1);
    let mut stream = vec![];
    for k in 0..5u16 {
        enc.encode_into(&heartbeat(), &mut stream);
        enc.encode_into(
            &MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
                seq: k,
                target_system: 1,
                target_component: 191,
                mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            }),
            &mut stream,
        );
    }
    for chunk in 1..=stream.len() {
        let mut dec = FrameDecoder::new();
        let frames = decode_all(&stream, chunk, &mut dec);
        assert_eq!(frames.len(), 10, "chunk {chunk}");
        assert_eq!(dec.buffered(), 0);
        assert_eq!(dec.drops(), &LinkDrops::default());
        let seqs: Vec<u8> = frames.iter().map(|f| f.header.sequence).collect();
        assert_eq!(seqs, (0..10).collect::<Vec<u8>>());
    }
}

#[test]
fn garbage_and_broken_crc_are_counted_and_skipped() {
    let good = hex(PY_HEARTBEAT);
    let mut bad = good.clone();
    bad[12] ^= 0x40; // payload byte
    let mut s = b"noise".to_vec();
    s.extend_from_slice(&bad);
    s.extend_from_slice(&good);
    let mut dec = FrameDecoder::new();
    let frames = decode_all(&s, 3, &mut dec);
    assert_eq!(frames.len(), 1);
    assert_eq!(dec.drops().bad_crc, 1);
    // "noise" only: the broken frame's bytes are accounted for as one dropped frame.
    assert_eq!(dec.drops().garbage_bytes, 5);
}

#[test]
fn a_corrupted_length_byte_does_not_swallow_the_frames_behind_it() {
    let good = hex(PY_HEARTBEAT);
    // Longer than HEARTBEAT can be: rejected from the header alone, so the next frame
    // decodes at once on a quiet line (no waiting for 200 bytes that never come).
    let mut bad = good.clone();
    bad[1] = 200;
    let mut dec = FrameDecoder::new();
    let mut s = bad.clone();
    s.extend_from_slice(&good);
    assert_eq!(decode_all(&s, 7, &mut dec).len(), 1);
    assert_eq!(dec.drops().bad_length, 1);
    assert_eq!(dec.buffered(), 0);

    // A length that is plausible for its message: the candidate ends inside the frame, fails
    // its CRC, and only its start byte is dropped, so every frame behind it is still found.
    let mut bad = hex(PY_ITEM);
    bad[1] = 30; // MISSION_ITEM_INT may be 38 long
    let mut s = bad.clone();
    for _ in 0..3 {
        s.extend_from_slice(&good);
    }
    let mut dec = FrameDecoder::new();
    let frames = decode_all(&s, 7, &mut dec);
    assert_eq!(frames.len(), 3, "every good frame behind the broken one");
    assert_eq!(dec.drops().bad_crc, 1);
}

#[test]
fn mavlink1_frames_are_decoded_or_rejected_by_option() {
    let mut dec = FrameDecoder::new();
    let frames = decode_all(&hex(PY_V1), 2, &mut dec);
    assert_eq!(frames.len(), 1);
    assert_eq!(frames[0].version, MavlinkVersion::V1);
    assert_eq!(frames[0].message, heartbeat());
    assert_eq!(dec.v1_frames(), 1);
    let mut dec = FrameDecoder::with_options(DecoderOptions {
        reject_v1: true,
        ..Default::default()
    });
    assert!(decode_all(&hex(PY_V1), 2, &mut dec).is_empty());
    assert_eq!(dec.drops().v1_rejected, 1);
}

/// Regression: MAVLink 1 frames took their own path, which skipped the signing checks, so
/// with `require_signed` (and `accept_mavlink1`, the default) an unsigned v1 frame got in.
#[test]
fn required_signing_drops_mavlink1_frames_which_cannot_be_signed() {
    let key = SigningKey([3; 32]);
    let mut dec = FrameDecoder::with_options(DecoderOptions {
        key: Some(key.clone()),
        require_signed: true,
        reject_v1: false,
    });
    assert!(decode_all(&hex(PY_V1), 1, &mut dec).is_empty());
    assert_eq!((dec.drops().unsigned, dec.v1_frames()), (1, 0));
    // With a key but signing not required, v1 is still accepted (counted).
    let mut dec = FrameDecoder::with_options(DecoderOptions {
        key: Some(key),
        require_signed: false,
        reject_v1: false,
    });
    assert_eq!(decode_all(&hex(PY_V1), 1, &mut dec).len(), 1);
    assert_eq!(dec.v1_frames(), 1);
}

#[test]
fn unknown_messages_and_flags_are_counted() {
    let mut s = hex(PY_HEARTBEAT);
    s[7] = 30; // ATTITUDE: not in our dialect
    let mut flags = hex(PY_HEARTBEAT);
    flags[2] = 0x02;
    s.extend_from_slice(&flags);
    s.extend_from_slice(&hex(PY_HEARTBEAT));
    let mut dec = FrameDecoder::new();
    assert_eq!(decode_all(&s, 1, &mut dec).len(), 1);
    assert_eq!(dec.drops().unknown_message, 1);
    assert_eq!(dec.drops().unsupported_flags, 1);
}

#[test]
fn signatures_match_pymavlink_and_are_enforced() {
    let key = SigningKey((0..32).collect::<Vec<u8>>().try_into().unwrap());
    // Our encoder, at pymavlink's timestamp, signs byte for byte as pymavlink does.
    let mut enc = Encoder::new(1, 1).with_signing(key.clone(), 7);
    enc.timestamp = 0x0123456789 - 1;
    assert_eq!(enc.encode(&heartbeat()), hex(PY_SIGNED));

    let opts = DecoderOptions {
        key: Some(key.clone()),
        require_signed: true,
        reject_v1: false,
    };
    let mut dec = FrameDecoder::with_options(opts.clone());
    let f = decode_all(&hex(PY_SIGNED), 5, &mut dec);
    assert!(f.len() == 1 && f[0].signed);
    // Replayed: same timestamp again.
    assert!(decode_all(&hex(PY_SIGNED), 5, &mut dec).is_empty());
    assert_eq!(dec.drops().bad_signature, 1);
    // Unsigned while required.
    assert!(decode_all(&hex(PY_HEARTBEAT), 5, &mut dec).is_empty());
    assert_eq!(dec.drops().unsigned, 1);
    // Wrong key.
    let mut other = FrameDecoder::with_options(DecoderOptions {
        key: Some(SigningKey([9; 32])),
        ..opts
    });
    assert!(decode_all(&hex(PY_SIGNED), 5, &mut other).is_empty());
    assert_eq!(other.drops().bad_signature, 1);
    // Without a key a signed frame is accepted as it is.
    let mut plain = FrameDecoder::new();
    assert_eq!(decode_all(&hex(PY_SIGNED), 5, &mut plain).len(), 1);
}

#[test]
fn signing_key_parses_from_hex() {
    let k = SigningKey::from_hex(&format!("  {}\n", "0f".repeat(32))).unwrap();
    assert_eq!(k.0, [15; 32]);
    assert!(SigningKey::from_hex("abc").is_err());
    assert!(SigningKey::from_hex(&"zz".repeat(32)).is_err());
}

/// What goes between valid frames in the property test.
#[derive(Debug, Clone)]
enum Junk {
    Garbage(Vec<u8>),
    /// A valid frame cut after this many bytes.
    Truncated(usize),
    /// A valid frame with one byte flipped (not the start byte).
    Flipped(usize, u8),
}

fn junk() -> impl Strategy<Value = Junk> {
    prop_oneof![
        proptest::collection::vec(any::<u8>(), 0..40).prop_map(Junk::Garbage),
        (1usize..40).prop_map(Junk::Truncated),
        (1usize..40, 1u8..=255).prop_map(|(i, x)| Junk::Flipped(i, x)),
    ]
}

fn numbered(seq: u16) -> MavMessage {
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

proptest! {
    #[test]
    fn junk_between_valid_frames_loses_none_of_them(
        junks in proptest::collection::vec(junk(), 1..30),
        chunk in 1usize..64,
    ) {
        let mut enc = Encoder::new(1, 1);
        let mut victim = Encoder::new(9, 9);
        let mut stream = vec![];
        for (k, j) in junks.iter().enumerate() {
            match j {
                Junk::Garbage(g) => stream.extend_from_slice(g),
                Junk::Truncated(n) => {
                    let f = victim.encode(&numbered(999));
                    stream.extend_from_slice(&f[..(*n).min(f.len() - 1)]);
                }
                Junk::Flipped(i, x) => {
                    let mut f = victim.encode(&numbered(999));
                    let i = 1 + i % (f.len() - 1);
                    f[i] ^= x;
                    stream.extend_from_slice(&f);
                }
            }
            enc.encode_into(&numbered(k as u16), &mut stream);
        }
        // A quiet line after the last frame: enough bytes to complete any bogus candidate.
        stream.extend_from_slice(&[0u8; 300]);
        let mut dec = FrameDecoder::new();
        let got: Vec<u16> = decode_all(&stream, chunk, &mut dec)
            .into_iter()
            .filter(|f| f.system_id() == 1)
            .map(|f| match f.message { MavMessage::MISSION_ITEM_INT(m) => m.seq, _ => u16::MAX })
            .collect();
        prop_assert_eq!(got, (0..junks.len() as u16).collect::<Vec<_>>());
    }
}

proptest! {
    /// Any bytes at all: no panic, and once a quiet line completes every candidate nothing
    /// stays buffered (the decoder never waits forever on a bogus length).
    #[test]
    fn arbitrary_bytes_never_panic_or_stall(
        bytes in proptest::collection::vec(any::<u8>(), 0..2000),
        chunk in 1usize..300,
    ) {
        let mut s = bytes.clone();
        s.extend_from_slice(&[0u8; 300]);
        let mut dec = FrameDecoder::new();
        decode_all(&s, chunk, &mut dec);
        prop_assert_eq!(dec.buffered(), 0);
        // Bytes inside a rejected candidate count once, as that frame; the rest of the
        // padding (at most 280 bytes can sit inside a candidate) is garbage.
        prop_assert!(dec.drops().garbage_bytes <= s.len() as u64);
        prop_assert!(dec.drops().garbage_bytes >= 300 - 280);
    }
}

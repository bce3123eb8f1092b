//! Sans-IO MAVLink frame codec over the generated dialect: push bytes, pull [`Frame`]s.
//!
//! The [`FrameDecoder`] owns its buffer and never blocks. It resynchronises on the start byte
//! (0xFD for v2, 0xFE for v1), checks the CRC with the message's CRC extra, the incompatible
//! flags and (when a key is set) the MAVLink 2 signature, and counts every drop by reason.
//! When a candidate frame fails, only its start byte is discarded, so a valid frame hidden
//! inside a corrupted one (a broken length byte swallowing the next frame) is still found.
//! The [`Encoder`] numbers and optionally signs outgoing frames; its signing clock is an
//! argument, never read from the system.

use mavlink_core::{calculate_crc, MavHeader, MavlinkVersion, Message};
use sha2::{Digest, Sha256};

use super::dialect::{max_payload_len, MavMessage};

const STX_V1: u8 = 0xFE;
const STX_V2: u8 = 0xFD;
/// Payload length: the byte after the start byte in both versions.
const LEN_AT: usize = 1;
const SIGNATURE_LEN: usize = 13; // link id, 6-byte timestamp, 6-byte signature
const IFLAG_SIGNED: u8 = 0x01;
/// Compact the buffer once this many consumed bytes sit at its front.
const COMPACT_AT: usize = 4096;

/// Where a version's header fields sit, by name, so one decoding path serves both.
struct Layout {
    version: MavlinkVersion,
    name: &'static str,
    /// Header bytes before the payload, start byte included.
    header: usize,
    incompat_flags: Option<usize>,
    sequence: usize,
    system: usize,
    component: usize,
    msgid: usize,
    msgid_len: usize,
}

impl Layout {
    fn msgid(&self, data: &[u8]) -> u32 {
        let mut id = [0u8; 4];
        id[..self.msgid_len].copy_from_slice(&data[self.msgid..self.msgid + self.msgid_len]);
        u32::from_le_bytes(id)
    }
}

/// STX, len, seq, sys, comp, msgid.
const V1: Layout = Layout {
    version: MavlinkVersion::V1,
    name: "MAVLink 1",
    header: 6,
    incompat_flags: None,
    sequence: 2,
    system: 3,
    component: 4,
    msgid: 5,
    msgid_len: 1,
};

/// STX, len, incompat, compat, seq, sys, comp, msgid×3.
const V2: Layout = Layout {
    version: MavlinkVersion::V2,
    name: "MAVLink 2",
    header: 10,
    incompat_flags: Some(2),
    sequence: 4,
    system: 5,
    component: 6,
    msgid: 7,
    msgid_len: 3,
};

/// A decoded frame: who sent it, the message, how it came.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// MAVLink 1 or 2.
    pub version: MavlinkVersion,
    /// Sender, sequence number.
    pub header: MavHeader,
    /// The decoded message.
    pub message: MavMessage,
    /// The frame carried a MAVLink 2 signature (checked when the decoder has a key).
    pub signed: bool,
}

impl Frame {
    /// The sender's system id.
    pub fn system_id(&self) -> u8 {
        self.header.system_id as u8
    }
    /// The sender's component id.
    pub fn component_id(&self) -> u8 {
        self.header.component_id
    }
}

/// What the decoder dropped, by reason.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkDrops {
    /// Bytes between frames that started no frame (noise, partial frames).
    pub garbage_bytes: u64,
    /// Frames whose checksum did not match (corruption or a foreign dialect's CRC extra).
    pub bad_crc: u64,
    /// Frames of a message id this dialect does not know (their CRC cannot be checked).
    pub unknown_message: u64,
    /// Frames claiming a payload longer than their message has (a corrupted length byte).
    pub bad_length: u64,
    /// CRC-valid frames whose payload did not decode (e.g. an enum value we lack).
    pub bad_payload: u64,
    /// MAVLink 2 frames with incompatible flags we do not support.
    pub unsupported_flags: u64,
    /// Signed frames whose signature or timestamp failed (a key is configured).
    pub bad_signature: u64,
    /// Unsigned frames rejected because signing is required.
    pub unsigned: u64,
    /// Valid MAVLink 1 frames rejected because v1 is not accepted.
    pub v1_rejected: u64,
}

impl LinkDrops {
    /// Dropped frames (not bytes) of every reason.
    pub fn frames(&self) -> u64 {
        self.bad_crc
            + self.unknown_message
            + self.bad_length
            + self.bad_payload
            + self.unsupported_flags
            + self.bad_signature
            + self.unsigned
            + self.v1_rejected
    }
}

/// A 32-byte MAVLink 2 signing secret.
#[derive(Clone, PartialEq, Eq)]
pub struct SigningKey(pub [u8; 32]);

impl std::fmt::Debug for SigningKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("SigningKey(..)")
    }
}

impl SigningKey {
    /// Parse a key as 64 hex digits (surrounding whitespace ignored).
    pub fn from_hex(text: &str) -> Result<SigningKey, String> {
        let t = text.trim();
        if t.len() != 64 || !t.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err("a signing key is 64 hex digits (32 bytes)".into());
        }
        let mut k = [0u8; 32];
        for (i, byte) in k.iter_mut().enumerate() {
            *byte = u8::from_str_radix(&t[2 * i..2 * i + 2], 16).expect("checked hex");
        }
        Ok(SigningKey(k))
    }

    fn signature(&self, signed_part: &[u8]) -> [u8; 6] {
        let mut h = Sha256::new();
        h.update(self.0);
        h.update(signed_part);
        let d = h.finalize();
        let mut s = [0u8; 6];
        s.copy_from_slice(&d[..6]);
        s
    }
}

/// MAVLink signing timestamp (10 µs units since 2015-01-01 00:00 UTC) for a Unix time in µs.
pub fn signing_timestamp(unix_us: u64) -> u64 {
    const EPOCH_2015_US: u64 = 1_420_070_400_000_000;
    unix_us.saturating_sub(EPOCH_2015_US) / 10
}

/// Options of a [`FrameDecoder`].
#[derive(Debug, Clone, Default)]
pub struct DecoderOptions {
    /// Verify signatures of signed frames with this key.
    pub key: Option<SigningKey>,
    /// Reject unsigned frames (only meaningful with a key).
    pub require_signed: bool,
    /// Reject MAVLink 1 frames (they are decoded and counted otherwise).
    pub reject_v1: bool,
}

/// The sans-IO frame decoder.
#[derive(Debug, Default)]
pub struct FrameDecoder {
    buf: Vec<u8>,
    start: usize,
    /// Bytes ahead that belong to a rejected candidate frame: not counted again as garbage.
    shadow: usize,
    opts: DecoderOptions,
    drops: LinkDrops,
    frames: u64,
    v1_frames: u64,
    /// Last signature timestamp per (link id, system, component): replays are rejected.
    streams: Vec<((u8, u8, u8), u64)>,
}

enum Step {
    Frame(Frame),
    /// Need more bytes.
    Wait,
    /// Consumed something; look again.
    Again,
}

impl FrameDecoder {
    /// A decoder with the default options (no key; MAVLink 1 accepted).
    pub fn new() -> Self {
        Self::default()
    }

    pub(crate) fn with_options(opts: DecoderOptions) -> Self {
        FrameDecoder {
            opts,
            ..Self::default()
        }
    }

    /// Append received bytes.
    pub fn push(&mut self, bytes: &[u8]) {
        if self.start >= COMPACT_AT || (self.start > 0 && self.start == self.buf.len()) {
            self.buf.drain(..self.start);
            self.start = 0;
        }
        self.buf.extend_from_slice(bytes);
    }

    /// The next complete valid frame, or `None` until more bytes arrive.
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> Option<Frame> {
        loop {
            match self.step() {
                Step::Frame(f) => return Some(f),
                Step::Wait => return None,
                Step::Again => {}
            }
        }
    }

    /// What has been dropped so far.
    pub fn drops(&self) -> &LinkDrops {
        &self.drops
    }

    /// Valid frames returned so far (v1 and v2).
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Valid MAVLink 1 frames among them.
    pub fn v1_frames(&self) -> u64 {
        self.v1_frames
    }

    /// Bytes held waiting for the rest of a frame.
    pub fn buffered(&self) -> usize {
        self.buf.len() - self.start
    }

    /// Drop what is buffered (after a reconnect the old bytes belong to a dead stream).
    pub fn reset(&mut self) {
        let n = self.buffered();
        self.skip_garbage(n);
        self.buf.clear();
        self.start = 0;
        self.shadow = 0;
    }

    fn skip_garbage(&mut self, n: usize) {
        let counted = n.saturating_sub(self.shadow);
        self.shadow = self.shadow.saturating_sub(n);
        self.drops.garbage_bytes += counted as u64;
        self.start += n;
    }

    /// Reject the candidate frame at `start`: drop only its start byte and resync.
    fn reject(&mut self, claimed_len: usize) {
        // The candidate's bytes are not fresh garbage: they are already counted as one
        // dropped frame (a new candidate starting inside it may still be valid).
        self.shadow = self.shadow.max(claimed_len);
        self.skip_garbage(1);
    }

    /// Judge a header before waiting for the body: an unknown id cannot be checked and a
    /// length beyond the message's own is corruption. True when the frame was rejected.
    fn reject_bad_header(&mut self, msgid: u32, len: usize, total: usize) -> bool {
        match max_payload_len(msgid) {
            None => self.drops.unknown_message += 1,
            Some(max) if len > max => self.drops.bad_length += 1,
            Some(_) => return false,
        }
        self.reject(total);
        true
    }

    fn accept(&mut self, len: usize) {
        self.start += len;
        self.shadow = 0;
        self.frames += 1;
    }

    fn step(&mut self) -> Step {
        let data = &self.buf[self.start..];
        let Some(pos) = data.iter().position(|&b| b == STX_V2 || b == STX_V1) else {
            let n = data.len();
            self.skip_garbage(n);
            return Step::Wait;
        };
        if pos > 0 {
            self.skip_garbage(pos);
            return Step::Again;
        }
        self.step_frame(if data[0] == STX_V2 { &V2 } else { &V1 })
    }

    /// The candidate frame at `start`, of either version: its fields are read through the
    /// version's [`Layout`], so both take the same checks in the same order.
    fn step_frame(&mut self, l: &Layout) -> Step {
        let data = &self.buf[self.start..];
        // MAVLink 2's flags are judged as soon as they arrive (an unsupported one means the
        // length cannot be trusted either); MAVLink 1 has none.
        let flags_known = l.incompat_flags.map_or(0, |at| at + 1);
        if data.len() < flags_known.max(LEN_AT + 1) {
            return Step::Wait;
        }
        let len = data[LEN_AT] as usize;
        let iflags = l.incompat_flags.map_or(0, |at| data[at]);
        if iflags & !IFLAG_SIGNED != 0 {
            self.drops.unsupported_flags += 1;
            self.reject(l.header + len + 2);
            return Step::Again;
        }
        let signed = iflags & IFLAG_SIGNED != 0;
        let body = l.header + len + 2;
        let total = body + if signed { SIGNATURE_LEN } else { 0 };
        if data.len() < l.header {
            return Step::Wait;
        }
        let msgid = l.msgid(data);
        if self.reject_bad_header(msgid, len, total) {
            return Step::Again;
        }
        let data = &self.buf[self.start..];
        if data.len() < total {
            return Step::Wait;
        }
        let crc = u16::from_le_bytes([data[body - 2], data[body - 1]]);
        if crc != calculate_crc(&data[1..l.header + len], MavMessage::extra_crc(msgid)) {
            self.drops.bad_crc += 1;
            tracing::debug!(msgid, version = l.name, "frame with bad CRC dropped");
            self.reject(total);
            return Step::Again;
        }
        let header = MavHeader {
            sequence: data[l.sequence],
            system_id: data[l.system] as u32,
            component_id: data[l.component],
        };
        // From here the CRC vouches for the frame's extent: a rejection skips all of it.
        if l.version == MavlinkVersion::V1 && self.opts.reject_v1 {
            self.drops.v1_rejected += 1;
            self.start += total;
            return Step::Again;
        }
        if let Some(key) = &self.opts.key {
            if signed {
                let sig = &data[body..total];
                let ts = u64::from_le_bytes([sig[1], sig[2], sig[3], sig[4], sig[5], sig[6], 0, 0]);
                let stream = (sig[0], data[l.system], data[l.component]);
                let last = self
                    .streams
                    .iter()
                    .find(|(s, _)| *s == stream)
                    .map(|(_, t)| *t);
                let good =
                    key.signature(&data[..body + 7]) == sig[7..13] && last.is_none_or(|l| ts > l);
                if !good {
                    self.drops.bad_signature += 1;
                    tracing::debug!(msgid, "MAVLink 2 frame with bad signature dropped");
                    self.start += total;
                    return Step::Again;
                }
                match self.streams.iter_mut().find(|(s, _)| *s == stream) {
                    Some(entry) => entry.1 = ts,
                    None => self.streams.push((stream, ts)),
                }
            } else if self.opts.require_signed {
                // MAVLink 1 cannot be signed: required signing drops it too.
                self.drops.unsigned += 1;
                self.start += total;
                return Step::Again;
            }
        }
        match MavMessage::parse(l.version, msgid, &data[l.header..l.header + len]) {
            Ok(message) => {
                self.accept(total);
                if l.version == MavlinkVersion::V1 {
                    self.v1_frames += 1;
                }
                Step::Frame(Frame {
                    version: l.version,
                    header,
                    message,
                    signed,
                })
            }
            Err(e) => {
                self.drops.bad_payload += 1;
                tracing::debug!(msgid, version = l.name, error = %e, "payload did not decode");
                self.start += total;
                Step::Again
            }
        }
    }
}

/// Frames outgoing messages as MAVLink 2 from one system/component, numbering them.
#[derive(Debug, Clone)]
pub struct Encoder {
    /// Our system id.
    pub system_id: u8,
    /// Our component id.
    pub component_id: u8,
    sequence: u8,
    signing: Option<(SigningKey, u8)>,
    /// Last signing timestamp used; each frame gets a strictly larger one.
    timestamp: u64,
}

impl Encoder {
    /// An unsigned encoder for `system_id`/`component_id`, sequence from 0.
    pub fn new(system_id: u8, component_id: u8) -> Self {
        Encoder {
            system_id,
            component_id,
            sequence: 0,
            signing: None,
            timestamp: 0,
        }
    }

    /// Sign every outgoing frame with `key` on link `link_id`.
    pub fn with_signing(mut self, key: SigningKey, link_id: u8) -> Self {
        self.signing = Some((key, link_id));
        self
    }

    /// Advance the signing clock to a Unix time in µs (call it from the I/O layer's clock).
    pub fn set_time_us(&mut self, unix_us: u64) {
        self.timestamp = self.timestamp.max(signing_timestamp(unix_us));
    }

    /// Append the frame for `msg` to `out`.
    pub fn encode_into(&mut self, msg: &MavMessage, out: &mut Vec<u8>) {
        let mut payload = [0u8; 255];
        let len = msg.ser(MavlinkVersion::V2, &mut payload);
        let msgid = msg.message_id();
        let id = msgid.to_le_bytes();
        let begin = out.len();
        let iflags = if self.signing.is_some() {
            IFLAG_SIGNED
        } else {
            0
        };
        out.extend_from_slice(&[
            STX_V2,
            len as u8,
            iflags,
            0,
            self.sequence,
            self.system_id,
            self.component_id,
            id[0],
            id[1],
            id[2],
        ]);
        out.extend_from_slice(&payload[..len]);
        let crc = calculate_crc(&out[begin + 1..], MavMessage::extra_crc(msgid));
        out.extend_from_slice(&crc.to_le_bytes());
        if let Some((key, link_id)) = &self.signing {
            self.timestamp += 1;
            out.push(*link_id);
            out.extend_from_slice(&self.timestamp.to_le_bytes()[..6]);
            let sig = key.signature(&out[begin..]);
            out.extend_from_slice(&sig);
        }
        self.sequence = self.sequence.wrapping_add(1);
    }

    /// The frame for `msg`.
    pub fn encode(&mut self, msg: &MavMessage) -> Vec<u8> {
        let mut out = Vec::with_capacity(280);
        self.encode_into(msg, &mut out);
        out
    }
}

#[cfg(test)]
#[path = "codec_tests.rs"]
mod tests;

//! The on-disk frame of one journal record, pure: encode to bytes, decode from a buffer.
//!
//! ```text
//! len u32 LE | crc u32 LE | body (len bytes)
//! body = seq u64 | wall_us u64 | mono_us u64 | tag u8 | rest
//!   bytes lane:  tag = port (0 sonar, 1 DVL, 2 autopilot), rest = the bytes as read
//!   events lane: tag = kind length, rest = kind (UTF-8) then the JSON text (UTF-8)
//! crc = CRC-32 (IEEE) over the four len bytes and the body
//! ```
//! The CRC covers the length too, so a garbled length is caught like a garbled payload
//! rather than sending the reader off to a wrong boundary.

use super::{BytesRecord, EventRecord, Port, Record};

/// Bytes before the body: length and CRC.
pub const HEAD: usize = 8;
/// Fixed part of the body: seq, wall, mono, tag.
pub const BODY_FIXED: usize = 25;
/// A body longer than this is corruption (a port read is at most a few KiB; an event a few
/// hundred KiB): it bounds what a garbled length can make the reader allocate.
pub const MAX_BODY: usize = 16 << 20;

/// Which record stream a frame belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lane {
    /// Port bytes.
    Bytes,
    /// Daemon events.
    Events,
}

fn crc(len: &[u8], body: &[u8]) -> u32 {
    let mut h = crc32fast::Hasher::new();
    h.update(len);
    h.update(body);
    h.finalize()
}

/// Append the frame of record `seq` to `out`; `None` when it cannot be framed (an event kind
/// longer than 255 bytes or a body over [`MAX_BODY`]).
pub fn encode(seq: u64, rec: &Record, out: &mut Vec<u8>) -> Option<usize> {
    let (wall, mono, tag, parts): (u64, u64, u8, [&[u8]; 2]) = match rec {
        Record::Bytes(b) => (b.wall_us, b.mono_us, b.port as u8, [&b.bytes, &[]]),
        Record::Event(e) => {
            let k = u8::try_from(e.kind.len()).ok()?;
            (
                e.wall_us,
                e.mono_us,
                k,
                [e.kind.as_bytes(), e.json.as_bytes()],
            )
        }
    };
    let body_len = BODY_FIXED + parts[0].len() + parts[1].len();
    if body_len > MAX_BODY {
        return None;
    }
    let start = out.len();
    let len = (body_len as u32).to_le_bytes();
    out.extend_from_slice(&len);
    out.extend_from_slice(&[0; 4]);
    out.extend_from_slice(&seq.to_le_bytes());
    out.extend_from_slice(&wall.to_le_bytes());
    out.extend_from_slice(&mono.to_le_bytes());
    out.push(tag);
    out.extend_from_slice(parts[0]);
    out.extend_from_slice(parts[1]);
    let c = crc(&len, &out[start + HEAD..]);
    out[start + 4..start + HEAD].copy_from_slice(&c.to_le_bytes());
    Some(out.len() - start)
}

/// Why a frame could not be read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bad {
    /// The buffer ends inside the frame (a torn write, or more to read).
    Short {
        /// Bytes the buffer must hold: the head, or the whole frame once its length is known.
        need: usize,
    },
    /// Length out of range, CRC mismatch or a body that does not parse.
    Corrupt,
}

/// Length of the frame starting at `buf[0]`, from its head alone (not yet checked).
pub fn frame_len(buf: &[u8]) -> Result<usize, Bad> {
    if buf.len() < HEAD {
        return Err(Bad::Short { need: HEAD });
    }
    let len = u32::from_le_bytes(buf[0..4].try_into().expect("4 bytes")) as usize;
    if !(BODY_FIXED..=MAX_BODY).contains(&len) {
        return Err(Bad::Corrupt);
    }
    Ok(HEAD + len)
}

/// Decode the frame at the start of `buf`: its sequence number, record and length.
pub fn decode(lane: Lane, buf: &[u8]) -> Result<(u64, Record, usize), Bad> {
    let n = frame_len(buf)?;
    if buf.len() < n {
        return Err(Bad::Short { need: n });
    }
    let want = u32::from_le_bytes(buf[4..8].try_into().expect("4 bytes"));
    let body = &buf[HEAD..n];
    if crc(&buf[0..4], body) != want {
        return Err(Bad::Corrupt);
    }
    let u = |k: usize| u64::from_le_bytes(body[k..k + 8].try_into().expect("8 bytes"));
    let (seq, wall_us, mono_us, tag) = (u(0), u(8), u(16), body[24]);
    let rest = &body[BODY_FIXED..];
    let rec = match lane {
        Lane::Bytes => Record::Bytes(BytesRecord {
            port: Port::from_tag(tag).ok_or(Bad::Corrupt)?,
            wall_us,
            mono_us,
            bytes: rest.to_vec(),
        }),
        Lane::Events => {
            let k = tag as usize;
            if rest.len() < k {
                return Err(Bad::Corrupt);
            }
            let kind = std::str::from_utf8(&rest[..k]).map_err(|_| Bad::Corrupt)?;
            let json = std::str::from_utf8(&rest[k..]).map_err(|_| Bad::Corrupt)?;
            Record::Event(EventRecord {
                kind: kind.to_string(),
                wall_us,
                mono_us,
                json: json.to_string(),
            })
        }
    };
    Ok((seq, rec, n))
}

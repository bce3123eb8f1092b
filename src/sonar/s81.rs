//! Imagenex SportScan decoder (and encoder): 640-byte `.81S` file records and the bare `IGX`
//! head reply as it arrives on the serial line → [`Ping`].
//!
//! `.81S` ping record (multi-byte integers big-endian, as in Imagenex's other file formats):
//!
//! | bytes | content |
//! | --- | --- |
//! | 0–2 | `"81S"` |
//! | 3 | nToReadIndex (3 = 400 echo bytes) |
//! | 4–5 | total bytes of this record (640) — the decoder's record length |
//! | 6–7 | bytes read from the head: 12 header + echo + 1 terminator (413) |
//! | 8–19 | date `"DD-MMM-YYYY"` + NUL (e.g. `10-SEP-2013`), UTC |
//! | 20–28 | time `"HH:MM:SS"` + NUL |
//! | 29–32 | hundredths `".hh"` + NUL |
//! | 33–46 | reserved (zero) |
//! | 47–58 | latitude `" dd.mm.xxx N"`: degrees, minutes, thousandths of a minute, `N`/`S` |
//! | 59–70 | longitude `"ddd.mm.xxx E"` (`E`/`W`); blank or zero text = no position |
//! | 71–72 | repetition rate, ms |
//! | 73 | speed, tenths of a knot |
//! | 74–75 | heading, tenths of a degree |
//! | 76 | frequency: 0 low (330 kHz), 1 high (800 kHz) |
//! | 77–99 | reserved (zero) |
//! | 100–111 | the head's 12-byte `IGX` reply header (below) |
//! | 112… | echo bytes, then `0xFC`; zero padding to 637; 638–639 offset to the previous ping |
//!
//! `IGX` reply header (offsets from `I`): `"IGX"` 0–2, head id 0x10 @3, status @4 (bit 6
//! switches accepted, bit 7 overrun), 0 single / 1 dual frequency @5, channel @6 (1 starboard,
//! 2 port, 3 both), range in metres @7 (15/30/60/90/120), reserved @8–9, data byte count N
//! 7-bit packed @10–11: `hi = (b11 & 0x7E) >> 1`, `lo = ((b11 & 1) << 7) | (b10 & 0x7F)`,
//! `N = hi·256 + lo`, echo bytes = N − 12. Echo bytes are intensities 0–127 (so the `0xFC`
//! terminator is unambiguous): one channel's N − 12 samples, or for both channels
//! (N − 12)/2 per side interleaved `stbd[0], port[0], stbd[1], port[1], …`, nearest first.
//! A bare reply carries no time or position: its ping has `t_us = 0` and empty navigation, for
//! the caller to stamp with its arrival time.

use crate::geo::wrap_heading;
use crate::sonar::{Ping, PingNav};
use crate::stream::DropReason::{BadField, Garbage};
use crate::stream::{civil_from_days, civil_to_us, Format, Framed, Step};

/// `.81S` record length this encoder writes.
pub const RECORD_LEN: usize = 640;
const IGX_AT: usize = 100;
const IGX_HEADER: usize = 12;
const TERMINATOR: u8 = 0xFC;
/// Longest echo the head sends (nToReadIndex table tops out well below this).
const MAX_ECHO: usize = 2000;
const KNOT: f64 = 1852.0 / 3600.0;
const MONTHS: [&str; 12] = [
    "JAN", "FEB", "MAR", "APR", "MAY", "JUN", "JUL", "AUG", "SEP", "OCT", "NOV", "DEC",
];
/// The SportScan's low acoustic frequency (the record's frequency flag clear), Hz.
pub const LOW_FREQUENCY_HZ: f64 = 330e3;
/// The SportScan's high acoustic frequency (the record's frequency flag set), Hz.
pub const HIGH_FREQUENCY_HZ: f64 = 800e3;

/// SportScan format state: once a `.81S` record has been seen the input is a file, and a
/// bare `IGX` reply in it (e.g. the inner reply of a damaged record) is not a ping of its own.
#[derive(Debug, Default)]
pub struct SportScan {
    file: bool,
}

/// The SportScan decoder: `.81S` records and bare `IGX` replies, in any mix.
pub type S81Decoder = Framed<SportScan>;

impl S81Decoder {
    /// A decoder that has seen nothing yet.
    pub fn s81() -> Self {
        Framed::new(SportScan::default())
    }
}

fn be16(b: &[u8], at: usize) -> u16 {
    u16::from_be_bytes([b[at], b[at + 1]])
}

/// Data byte count of an `IGX` header (7-bit packed).
pub fn unpack_count(b10: u8, b11: u8) -> usize {
    let hi = ((b11 & 0x7E) >> 1) as usize;
    let lo = (((b11 & 1) << 7) | (b10 & 0x7F)) as usize;
    hi * 256 + lo
}

/// The two bytes that carry `n` in an `IGX` header.
pub fn pack_count(n: usize) -> (u8, u8) {
    let (hi, lo) = ((n >> 8) & 0x3F, n & 0xFF);
    ((lo & 0x7F) as u8, ((hi << 1) | (lo >> 7)) as u8)
}

struct Reply {
    /// Bytes from `I` to the terminator inclusive.
    len: usize,
    ping: Option<Ping>,
}

/// Parse an `IGX` reply at `b[0]`: `None` = need more bytes, `Some(Err)` = not a reply.
fn parse_reply(b: &[u8]) -> Option<Result<Reply, ()>> {
    if b.len() < IGX_HEADER {
        return None;
    }
    let n = unpack_count(b[10], b[11]);
    if b[3] != 0x10 || !(1..=3).contains(&b[6]) || n < IGX_HEADER || n - IGX_HEADER > MAX_ECHO {
        return Some(Err(()));
    }
    let echo = n - IGX_HEADER;
    if b.len() < n + 1 {
        return None;
    }
    if b[n] != TERMINATOR {
        return Some(Err(()));
    }
    let data = &b[IGX_HEADER..n];
    let range = b[7] as f64;
    // Intensities are 7-bit; a set top bit or an odd two-channel count is a corrupt reply.
    let ping =
        (range > 0.0 && data.iter().all(|&v| v < 0x80) && (b[6] != 3 || echo.is_multiple_of(2)))
            .then(|| {
                let s = |v: &u8| *v as f32;
                let (port, starboard) = match b[6] {
                    1 => (Vec::new(), data.iter().map(s).collect()),
                    2 => (data.iter().map(s).collect(), Vec::new()),
                    _ => (
                        data.iter().skip(1).step_by(2).map(s).collect(),
                        data.iter().step_by(2).map(s).collect(),
                    ),
                };
                Ping {
                    t_us: 0,
                    port,
                    starboard,
                    range_start: 0.0,
                    range_end: range,
                    frequency_hz: None,
                    sound_speed: None,
                    nav: PingNav::default(),
                }
            });
    Some(Ok(Reply { len: n + 1, ping }))
}

fn field_text(b: &[u8]) -> &str {
    let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
    std::str::from_utf8(&b[..end]).unwrap_or("").trim()
}

fn parse_time(r: &[u8]) -> Option<u64> {
    let date = field_text(&r[8..20]);
    let time = field_text(&r[20..29]);
    let hund = field_text(&r[29..33]);
    let mut d = date.split('-');
    let day: u32 = d.next()?.parse().ok()?;
    let mon = d.next()?.to_ascii_uppercase();
    let month = MONTHS.iter().position(|&m| m == mon)? as u32 + 1;
    let year: i64 = d.next()?.parse().ok()?;
    let mut t = time.split(':').map(|f| f.parse::<u32>().ok());
    let (h, m, s) = (t.next()??, t.next()??, t.next()??);
    let hs: u64 = hund.trim_start_matches('.').parse().ok()?;
    if hs > 99 {
        return None;
    }
    civil_to_us(year, month, day, h, m, s, hs * 10_000)
}

/// `" dd.mm.xxx N"` / `"ddd.mm.xxx E"` → signed degrees; `None` when blank or malformed.
fn parse_coord(text: &[u8], max_deg: f64) -> Option<f64> {
    let t = field_text(text);
    let (num, hemi) = t.split_at(t.len().checked_sub(1)?);
    let sign = match hemi {
        "N" | "E" => 1.0,
        "S" | "W" => -1.0,
        _ => return None,
    };
    let mut p = num.trim().split('.');
    let deg: f64 = p.next()?.parse().ok()?;
    let min: f64 = p.next()?.parse().ok()?;
    let thou = p.next()?;
    if thou.len() != 3 || p.next().is_some() || min >= 60.0 {
        return None;
    }
    let v = deg + (min + thou.parse::<f64>().ok()? / 1000.0) / 60.0;
    (v <= max_deg && !(deg == 0.0 && min == 0.0 && thou == "000")).then_some(sign * v)
}

fn parse_record(b: &[u8]) -> Step<Ping> {
    if b.len() < 8 {
        return Step::Incomplete;
    }
    let len = be16(b, 4) as usize;
    let read = be16(b, 6) as usize;
    if !(IGX_AT + IGX_HEADER + 1..=4096).contains(&len) || read > len - IGX_AT || read < 13 {
        return Step::Reject(Garbage);
    }
    if b.len() < len {
        return if b.len() >= IGX_AT + 3 && &b[IGX_AT..IGX_AT + 3] != b"IGX" {
            Step::Reject(Garbage)
        } else {
            Step::Incomplete
        };
    }
    let r = &b[..len];
    if &r[IGX_AT..IGX_AT + 3] != b"IGX" {
        return Step::Reject(Garbage);
    }
    // The reply must end inside the record; bytes 6–7 should equal its length, but a writer
    // that counts differently is not a reason to lose the ping.
    let reply = match parse_reply(&r[IGX_AT..]) {
        Some(Ok(reply)) => reply,
        _ => return Step::Reject(Garbage),
    };
    if reply.len != read {
        tracing::debug!(
            header = read,
            reply = reply.len,
            ".81S head byte count differs"
        );
    }
    let (Some(mut ping), Some(t_us)) = (reply.ping, parse_time(r)) else {
        return Step::Skip {
            used: len,
            reason: BadField,
        };
    };
    ping.t_us = t_us;
    let lat = parse_coord(&r[47..59], 90.0);
    let lon = parse_coord(&r[59..71], 180.0);
    let (lat, lon) = match (lat, lon) {
        (Some(a), Some(o)) => (Some(a), Some(o)),
        _ => (None, None),
    };
    ping.nav = PingNav {
        lat,
        lon,
        heading: Some(wrap_heading(be16(r, 74) as f64 / 10.0)),
        speed: Some(r[73] as f64 / 10.0 * KNOT),
        ..PingNav::default()
    };
    ping.frequency_hz = Some(if r[76] == 0 {
        LOW_FREQUENCY_HZ
    } else {
        HIGH_FREQUENCY_HZ
    });
    Step::Record {
        used: len,
        record: ping,
    }
}

impl Format for SportScan {
    type Record = Ping;
    const MAX_FRAME: usize = 4096;

    fn find_start(&self, buf: &[u8]) -> usize {
        for i in 0..buf.len() {
            let rest = &buf[i..];
            let k = rest.len().min(3);
            if b"81S".starts_with(&rest[..k]) || b"IGX".starts_with(&rest[..k]) {
                return i;
            }
        }
        buf.len()
    }

    fn parse(&mut self, buf: &[u8], _eof: bool) -> Step<Ping> {
        let k = buf.len().min(3);
        if b"81S".starts_with(&buf[..k]) {
            if k < 3 {
                return Step::Incomplete;
            }
            let step = parse_record(buf);
            if matches!(step, Step::Record { .. }) {
                self.file = true;
            }
            return step;
        }
        if !b"IGX".starts_with(&buf[..k]) {
            return Step::Reject(Garbage);
        }
        if k < 3 {
            return Step::Incomplete;
        }
        match parse_reply(buf) {
            None => Step::Incomplete,
            Some(Err(())) => Step::Reject(Garbage),
            Some(Ok(Reply { len, ping: Some(p) })) if !self.file => Step::Record {
                used: len,
                record: p,
            },
            Some(Ok(Reply { len, .. })) => Step::Skip {
                used: len,
                reason: BadField,
            },
        }
    }
}

/// Encode the `IGX` head reply for a ping of `range_m` metres. Sides with samples are sent
/// (both → interleaved, which needs equal lengths); intensities are clamped to 0–127.
pub fn encode_reply(port: &[f32], starboard: &[f32], range_m: u8) -> Vec<u8> {
    let q = |v: f32| v.round().clamp(0.0, 127.0) as u8;
    let (channel, data): (u8, Vec<u8>) = match (port.is_empty(), starboard.is_empty()) {
        (true, _) => (1, starboard.iter().map(|&v| q(v)).collect()),
        (false, true) => (2, port.iter().map(|&v| q(v)).collect()),
        (false, false) => (
            3,
            starboard
                .iter()
                .zip(port)
                .flat_map(|(&s, &p)| [q(s), q(p)])
                .collect(),
        ),
    };
    let (b10, b11) = pack_count(data.len() + IGX_HEADER);
    let mut out = vec![
        b'I', b'G', b'X', 0x10, 0,
        0, // single frequency: the SportScan pings 330 or 800 kHz, not both
        channel, range_m, 0, 0, b10, b11,
    ];
    out.extend(data);
    out.push(TERMINATOR);
    out
}

/// What a `.81S` record says besides the ping: fields the decoder does not need but a
/// recording carries (WIN881SS writes them).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RecordExtras {
    /// Frequency byte 76: false 330 kHz, true 800 kHz.
    pub high_frequency: bool,
    /// Milliseconds between pings (bytes 71–72); 0 when not known.
    pub repetition_ms: u16,
    /// Bytes back to the previous record's start (638–639); 0 for the first record.
    pub prev_offset: u16,
}

/// Encode a 640-byte `.81S` record (the layout in the module docs) for a ping with 200
/// samples a side, its time, and the navigation it carries (position, speed, heading).
/// `None` if the echo does not fit the record.
pub fn encode_record(ping: &Ping, high_frequency: bool) -> Option<[u8; RECORD_LEN]> {
    encode_record_with(
        ping,
        &RecordExtras {
            high_frequency,
            ..RecordExtras::default()
        },
    )
}

/// [`encode_record`] with the repetition rate and previous-record offset filled in: the one
/// `.81S` writer (the simulator records and streams with it).
pub fn encode_record_with(ping: &Ping, extras: &RecordExtras) -> Option<[u8; RECORD_LEN]> {
    let reply = encode_reply(&ping.port, &ping.starboard, ping.range_end.round() as u8);
    if IGX_AT + reply.len() > RECORD_LEN - 2 {
        return None;
    }
    let mut r = [0u8; RECORD_LEN];
    r[..3].copy_from_slice(b"81S");
    r[3] = 3;
    r[4..6].copy_from_slice(&(RECORD_LEN as u16).to_be_bytes());
    r[6..8].copy_from_slice(&(reply.len() as u16).to_be_bytes());
    let secs = ping.t_us / 1_000_000;
    let (days, sod) = (secs / 86_400, secs % 86_400);
    let (y, m, d) = civil_from_days(days as i64);
    let date = format!("{d:02}-{}-{y:04}", MONTHS[m as usize - 1]);
    let time = format!("{:02}:{:02}:{:02}", sod / 3600, sod / 60 % 60, sod % 60);
    let hund = format!(".{:02}", ping.t_us % 1_000_000 / 10_000);
    r[8..8 + date.len()].copy_from_slice(date.as_bytes());
    r[20..20 + time.len()].copy_from_slice(time.as_bytes());
    r[29..29 + hund.len()].copy_from_slice(hund.as_bytes());
    let coord = |v: f64, width: usize, pos: u8, neg: u8| {
        let a = v.abs();
        let mut deg = a.trunc() as u32;
        let mut thou = ((a - a.trunc()) * 60_000.0).round() as u32;
        if thou >= 60_000 {
            deg += 1;
            thou -= 60_000;
        }
        let h = if v < 0.0 { neg } else { pos } as char;
        if width == 2 {
            format!(" {deg:02}.{:02}.{:03} {h}", thou / 1000, thou % 1000)
        } else {
            format!("{deg:03}.{:02}.{:03} {h}", thou / 1000, thou % 1000)
        }
    };
    if let (Some(lat), Some(lon)) = (ping.nav.lat, ping.nav.lon) {
        r[47..59].copy_from_slice(coord(lat, 2, b'N', b'S').as_bytes());
        r[59..71].copy_from_slice(coord(lon, 3, b'E', b'W').as_bytes());
    }
    let speed = ping.nav.speed.map_or(0.0, |s| (s / KNOT * 10.0).round());
    r[73] = speed.clamp(0.0, 255.0) as u8;
    let heading = ping
        .nav
        .heading
        .map_or(0, |h| (h.rem_euclid(360.0) * 10.0).round() as u16 % 3600);
    r[71..73].copy_from_slice(&extras.repetition_ms.to_be_bytes());
    r[74..76].copy_from_slice(&heading.to_be_bytes());
    r[76] = u8::from(extras.high_frequency);
    r[IGX_AT..IGX_AT + reply.len()].copy_from_slice(&reply);
    r[RECORD_LEN - 2..].copy_from_slice(&extras.prev_offset.to_be_bytes());
    Some(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stream::Decoder;

    #[test]
    fn count_packing_round_trips() {
        assert_eq!(pack_count(412), (0x1C, 0x03));
        for n in 0..16384 {
            let (a, b) = pack_count(n);
            assert!(a < 0x80 && b < 0x80, "packed bytes stay 7-bit");
            assert_eq!(unpack_count(a, b), n);
        }
    }

    #[test]
    fn coordinates_parse_with_hemisphere() {
        assert_eq!(
            parse_coord(b" 48.26.727 N", 90.0),
            Some(48.0 + 26.727 / 60.0)
        );
        assert_eq!(
            parse_coord(b"068.49.676 W", 180.0),
            Some(-(68.0 + 49.676 / 60.0))
        );
        assert_eq!(parse_coord(b"            ", 90.0), None);
        assert_eq!(parse_coord(b" 00.00.000 N", 90.0), None);
        assert_eq!(parse_coord(b" 48.61.000 N", 90.0), None);
    }

    #[test]
    fn record_round_trips_through_encoder() {
        let ping = Ping {
            t_us: 1_378_847_588_130_000,
            port: (0..200).map(|i| (i % 128) as f32).collect(),
            starboard: (0..200).map(|i| ((i * 7) % 128) as f32).collect(),
            range_start: 0.0,
            range_end: 30.0,
            frequency_hz: Some(HIGH_FREQUENCY_HZ),
            sound_speed: None,
            nav: PingNav {
                lat: Some(48.0 + 26.727 / 60.0),
                lon: Some(-(68.0 + 49.676 / 60.0)),
                heading: Some(354.1),
                speed: Some(1.7 * KNOT),
                ..PingNav::default()
            },
        };
        let rec = encode_record(&ping, true).unwrap();
        assert_eq!(rec[512], TERMINATOR);
        let got = S81Decoder::s81().decode_all(&rec);
        assert_eq!(got.len(), 1);
        let g = &got[0];
        assert_eq!(
            (g.t_us, &g.port, &g.starboard),
            (ping.t_us, &ping.port, &ping.starboard)
        );
        assert!((g.nav.lat.unwrap() - ping.nav.lat.unwrap()).abs() < 1e-9);
        assert!((g.nav.lon.unwrap() - ping.nav.lon.unwrap()).abs() < 1e-9);
        assert!((g.nav.heading.unwrap() - 354.1).abs() < 1e-9);
        assert!((g.nav.speed.unwrap() - 1.7 * KNOT).abs() < 1e-9);
    }
}

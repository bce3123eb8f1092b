//! XTF (eXtended Triton Format) sidescan decoder: file header + channel table, sonar packets
//! (port/starboard, 8/16/32-bit integer, IEEE and IBM float samples) → [`Ping`].
//!
//! Layout (little-endian; offsets from the start of each structure, as in the Triton spec and
//! pyxtf's `xtf_ctypes.py`):
//! - file header, 1024 bytes: `FileFormat` = 0x7B @0, `NavUnits` u16 @164 (3 = lat/lon),
//!   channel counts @166..175, then up to six 128-byte `ChanInfo` from @256 (more channels
//!   continue in further 1024-byte blocks): `TypeOfChannel` u8 @0 (1 port, 2 starboard),
//!   `BytesPerSample` u16 @6, legacy sample count u32 @8, `Frequency` f32 @32 (kHz),
//!   `SampleFormat` u8 @74 (8 u8, 3 u16, 2 u32, 5 IEEE f32, 1 IBM f32, 0 by byte size).
//! - packet: `0xFACE` u16, `HeaderType` u8 @2 (0 = sonar), `NumChansToFollow` u16 @4,
//!   `NumBytesThisRecord` u32 @10 (includes any padding). Sonar ping header 256 bytes: UTC
//!   time @14..22, `PingNumber` @28, `SoundVelocity` f32 @32, `SensorSpeed` f32 @152 (knots),
//!   `SensorY` f64 @160 (lat), `SensorX` f64 @168 (lon), `SensorDepth` @192,
//!   `SensorPrimaryAltitude` @196, pitch @204, roll @208, heading @212; then per channel a
//!   64-byte header (`SlantRange` f32 @4, `TimeDelay` @12, `TimeDuration` @16, `Frequency`
//!   u16 kHz @26, `NumSamples` u32 @42) and its samples.
//!
//! Channel `i` of a sonar packet is the `i`-th port/starboard `ChanInfo` (as pyxtf reads it).
//! Port samples are stored far range first (display order) and are reversed, so both sides
//! of the [`Ping`] run nearest first ([`XtfDecoder::xtf_port_near_first`] for writers that
//! do otherwise).
//! XTF has no checksum, so a packet start is trusted only when its header is self-consistent
//! (plausible time fields, channel headers and samples that fit the record); anything else is
//! garbage to resynchronise past. Packets of other types are skipped (counted `Unsupported`)
//! once the next packet's magic confirms their length.

use crate::geo::wrap_heading;
use crate::sonar::{Ping, PingNav};
use crate::stream::DropReason::{BadField, Garbage, Unsupported};
use crate::stream::{civil_to_us, le, Format, Framed, Step};

const FILE_FORMAT: u8 = 0x7B;
const MAGIC: [u8; 2] = [0xCE, 0xFA];
const FILE_HEADER_LEN: usize = 1024;
const PING_HEADER_LEN: usize = 256;
const CHAN_HEADER_LEN: usize = 64;
/// Channel tables beyond this many entries are not XTF (the spec's extension blocks hold 8).
const MAX_CHANNELS: usize = 6 + 8 * 4;
const KNOT: f64 = 1852.0 / 3600.0;
/// `HeaderType` values the XTF spec (and pyxtf) define.
const KNOWN_TYPES: [u8; 56] = [
    0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23, 24, 25,
    26, 27, 28, 42, 50, 60, 61, 62, 65, 66, 67, 68, 69, 70, 71, 72, 73, 74, 78, 84, 100, 102, 103,
    104, 105, 106, 107, 108, 199, 200,
];

/// One `ChanInfo` entry of the file header.
#[derive(Debug, Clone, PartialEq)]
pub struct ChanInfo {
    /// 0 subbottom, 1 port, 2 starboard, 3 bathymetry.
    pub type_of_channel: u8,
    /// Index among the channels of the same type.
    pub sub_channel: u8,
    /// Bytes per sample (1, 2 or 4).
    pub bytes_per_sample: u16,
    /// Pre-X41 writers put the sample count here.
    pub legacy_samples: u32,
    /// The channel's name (up to its first NUL, trimmed).
    pub name: String,
    /// kHz.
    pub frequency_khz: f32,
    /// XTF sample format code (0 = legacy: `bytes_per_sample` decides).
    pub sample_format: u8,
}

/// What the XTF file header says (kept by the decoder, available via [`XtfDecoder::format`]).
#[derive(Debug, Clone, PartialEq)]
pub struct XtfHeader {
    /// The file header's system type byte, as written.
    pub system_type: u8,
    /// The program that wrote the file.
    pub recording_program: String,
    /// The sonar the file says it came from.
    pub sonar_name: String,
    /// 0 = metres (projected), 3 = degrees lat/lon.
    pub nav_units: u16,
    /// The header's channel table, in file order.
    pub channels: Vec<ChanInfo>,
    /// Indices into `channels` of the sidescan (port/starboard) channels, in order.
    pub sonar_channels: Vec<usize>,
}

/// XTF format state: the file header once it has been seen, and the port sample order.
#[derive(Debug)]
pub struct Xtf {
    header: Option<XtfHeader>,
    port_far_first: bool,
    warned_no_header: bool,
}

impl Default for Xtf {
    fn default() -> Self {
        Xtf {
            header: None,
            port_far_first: true,
            warned_no_header: false,
        }
    }
}

impl Xtf {
    /// The file header, once it has been read.
    pub fn header(&self) -> Option<&XtfHeader> {
        self.header.as_ref()
    }
}

/// The XTF decoder: push file or stream bytes, pull [`Ping`]s.
pub type XtfDecoder = Framed<Xtf>;

impl XtfDecoder {
    /// XTF stores the port channel in display order, far range first (the Iver2 file does:
    /// its water column sits at the end of the port array); the decoder reverses it so both
    /// sides of a [`Ping`] run nearest first.
    pub fn xtf() -> Self {
        Framed::new(Xtf::default())
    }

    /// For a writer that stores port samples nearest first: no reversal.
    pub fn xtf_port_near_first() -> Self {
        Framed::new(Xtf {
            port_far_first: false,
            ..Xtf::default()
        })
    }
}

fn text(b: &[u8]) -> String {
    let end = b.iter().position(|&c| c == 0).unwrap_or(b.len());
    String::from_utf8_lossy(&b[..end]).trim().to_string()
}

fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// IBM System/360 single-precision float.
fn ibm_f32(bits: u32) -> f32 {
    let sign = if bits >> 31 == 1 { -1.0 } else { 1.0 };
    let exp = ((bits >> 24) & 0x7F) as i32 - 64;
    let mant = (bits & 0x00FF_FFFF) as f64 / (1u32 << 24) as f64;
    (sign * mant * 16f64.powi(exp)) as f32
}

/// Reads one sample from its bytes.
type SampleReader = fn(&[u8]) -> f32;

/// One side's channel as read from a sonar packet.
struct Side {
    samples: Vec<f32>,
    slant: f64,
    delay: f64,
    duration: f64,
    freq_hz: f64,
}

/// How a channel's samples are stored: (bytes per sample, reader), `None` if unknown.
fn sample_kind(ci: &ChanInfo) -> Option<(usize, SampleReader)> {
    fn u8s(b: &[u8]) -> f32 {
        b[0] as f32
    }
    fn u16s(b: &[u8]) -> f32 {
        le::u16(b, 0) as f32
    }
    fn u32s(b: &[u8]) -> f32 {
        le::u32(b, 0) as f32
    }
    fn f32s(b: &[u8]) -> f32 {
        le::f32(b, 0)
    }
    fn ibms(b: &[u8]) -> f32 {
        ibm_f32(le::u32(b, 0))
    }
    match (ci.sample_format, ci.bytes_per_sample) {
        (8, _) | (0, 1) => Some((1, u8s)),
        (3, _) | (0, 2) => Some((2, u16s)),
        (2, _) | (0, 4) => Some((4, u32s)),
        (5, _) => Some((4, f32s)),
        (1, _) => Some((4, ibms)),
        _ => None,
    }
}

fn parse_file_header(buf: &[u8]) -> Step<Ping> {
    const COUNTS_END: usize = 176;
    if buf.len() < COUNTS_END {
        return Step::Incomplete;
    }
    let nav_units = le::u16(buf, 164);
    let n_channels = le::u16(buf, 166) as usize
        + le::u16(buf, 168) as usize
        + buf[170] as usize
        + buf[171] as usize
        + le::u16(buf, 172) as usize
        + buf[174] as usize;
    if !matches!(nav_units, 0 | 3) || n_channels > MAX_CHANNELS {
        return Step::Reject(Garbage);
    }
    let len = FILE_HEADER_LEN + n_channels.saturating_sub(6).div_ceil(8) * FILE_HEADER_LEN;
    if buf.len() < len {
        return Step::Incomplete;
    }
    // No checksum: trust a header whose channel table is sane (the byte after it may be
    // garbage, so it is not consulted).
    let sane = (0..n_channels.min(6)).all(|i| {
        let c = &buf[256 + 128 * i..256 + 128 * (i + 1)];
        c[0] <= 3
            && matches!(le::u16(c, 6), 0 | 1 | 2 | 4 | 8)
            && matches!(c[74], 0 | 1 | 2 | 3 | 5 | 8)
    });
    if n_channels == 0 || !sane {
        return Step::Reject(Garbage);
    }
    Step::Consumed { used: len }
}

fn read_file_header(buf: &[u8]) -> XtfHeader {
    let n_sonar = le::u16(buf, 166) as usize;
    let slots = (buf.len() - 256) / 128;
    let mut channels = Vec::new();
    for i in 0..slots.min(MAX_CHANNELS) {
        let at = if i < 6 {
            256 + 128 * i
        } else {
            FILE_HEADER_LEN + 128 * (i - 6)
        };
        if at + 128 > buf.len() {
            break;
        }
        let c = &buf[at..at + 128];
        channels.push(ChanInfo {
            type_of_channel: c[0],
            sub_channel: c[1],
            bytes_per_sample: le::u16(c, 6),
            legacy_samples: le::u32(c, 8),
            name: text(&c[12..28]),
            frequency_khz: le::f32(c, 32),
            sample_format: c[74],
        });
    }
    let sonar_channels = (0..channels.len())
        .filter(|&i| matches!(channels[i].type_of_channel, 1 | 2))
        .take(n_sonar)
        .collect();
    XtfHeader {
        system_type: buf[1],
        recording_program: text(&buf[2..10]),
        sonar_name: text(&buf[18..34]),
        nav_units: le::u16(buf, 164),
        channels,
        sonar_channels,
    }
}

/// Sound speed from the ping: `SoundVelocity` is often stored halved (one-way); fall back on
/// slant range and recording duration.
fn sound_speed(sv: f64, slant_range: f64, duration: f64) -> Option<f64> {
    let plausible = |c: f64| (1300.0..=1800.0).contains(&c);
    if plausible(sv) {
        Some(sv)
    } else if plausible(2.0 * sv) {
        Some(2.0 * sv)
    } else if duration > 0.0 && plausible(2.0 * slant_range / duration) {
        Some(2.0 * slant_range / duration)
    } else {
        None
    }
}

fn ping_nav(h: &[u8], nav_units: u16) -> PingNav {
    let f = |at| le::f32(h, at) as f64;
    let lat = le::f64(h, 160);
    let lon = le::f64(h, 168);
    let (depth, altitude) = (f(192), f(196));
    let (pitch, roll, heading, speed) = (f(204), f(208), f(212), f(152));
    // A writer with no navigation yet fills the block with zeros: report it as absent.
    if [lat, lon, depth, altitude, pitch, roll, heading, speed]
        .iter()
        .all(|&v| v == 0.0)
    {
        return PingNav::default();
    }
    let has_pos =
        nav_units == 3 && !(lat == 0.0 && lon == 0.0) && lat.abs() <= 90.0 && lon.abs() <= 180.0;
    PingNav {
        lat: has_pos.then_some(lat),
        lon: has_pos.then_some(lon),
        depth: finite(depth),
        // Zero altitude is the altimeter's "no bottom lock".
        altitude: finite(altitude).filter(|&a| a > 0.0),
        heading: finite(heading).map(wrap_heading),
        pitch: finite(pitch),
        roll: finite(roll),
        speed: finite(speed).map(|s| s * KNOT),
    }
}

/// Cheap early check that a sonar packet's time fields are possible at all.
fn time_fields_possible(h: &[u8]) -> bool {
    h[16] <= 12 && h[17] <= 31 && h[18] <= 23 && h[19] <= 59 && h[20] <= 60 && h[21] <= 99
}

impl Xtf {
    fn parse_sonar(&mut self, buf: &[u8], n_chans: usize, n_bytes: usize) -> Step<Ping> {
        let Some(hdr) = &self.header else {
            if !std::mem::replace(&mut self.warned_no_header, true) {
                tracing::warn!("XTF sonar packets before any file header: sample format unknown");
            }
            return Step::Skip {
                used: n_bytes,
                reason: BadField,
            };
        };
        let rec = &buf[..n_bytes];
        let mut at = PING_HEADER_LEN;
        let mut side: [Option<Side>; 2] = [None, None];
        let mut bad_field = false;
        for i in 0..n_chans {
            if at + CHAN_HEADER_LEN > n_bytes {
                return Step::Reject(Garbage);
            }
            let ch = &rec[at..at + CHAN_HEADER_LEN];
            at += CHAN_HEADER_LEN;
            let info = hdr.sonar_channels.get(i).map(|&k| &hdr.channels[k]);
            let Some((size, read)) = info.and_then(sample_kind) else {
                // Unknown channel or sample format: the rest of the layout cannot be checked.
                return Step::Skip {
                    used: n_bytes,
                    reason: BadField,
                };
            };
            let info = info.expect("checked above");
            let mut n = le::u32(ch, 42) as usize;
            if n == 0 {
                n = info.legacy_samples as usize;
            }
            let Some(len) = n.checked_mul(size).filter(|&l| l <= n_bytes - at) else {
                return Step::Reject(Garbage);
            };
            let samples = &rec[at..at + len];
            at += len;
            let slant = le::f32(ch, 4) as f64;
            let (delay, duration) = (le::f32(ch, 12) as f64, le::f32(ch, 16) as f64);
            let freq = le::u16(ch, 26) as f64;
            if !slant.is_finite() || slant <= 0.0 {
                bad_field = true;
            }
            let s = match info.type_of_channel {
                1 => 0,
                2 => 1,
                _ => continue,
            };
            if side[s].is_none() {
                let freq = if freq > 0.0 {
                    freq
                } else {
                    info.frequency_khz as f64
                };
                let mut v: Vec<f32> = samples.chunks_exact(size).map(read).collect();
                if s == 0 && self.port_far_first {
                    v.reverse();
                }
                side[s] = Some(Side {
                    samples: v,
                    slant,
                    delay,
                    duration,
                    freq_hz: freq * 1000.0,
                });
            }
        }
        if bad_field {
            return Step::Skip {
                used: n_bytes,
                reason: BadField,
            };
        }
        let us = rec[21] as u64 * 10_000;
        let t = civil_to_us(
            le::u16(rec, 14) as i64,
            rec[16] as u32,
            rec[17] as u32,
            rec[18] as u32,
            rec[19] as u32,
            rec[20] as u32,
            us,
        );
        let (Some(t_us), Some(first)) = (t, side[0].as_ref().or(side[1].as_ref())) else {
            return Step::Skip {
                used: n_bytes,
                reason: BadField,
            };
        };
        let (slant, freq) = (first.slant, first.freq_hz);
        let c = sound_speed(le::f32(rec, 32) as f64, slant, first.duration);
        let range_start = c.map_or(0.0, |c| (first.delay * c / 2.0).max(0.0));
        let [port, stbd] = side;
        let ping = Ping {
            t_us,
            port: port.map(|p| p.samples).unwrap_or_default(),
            starboard: stbd.map(|s| s.samples).unwrap_or_default(),
            range_start,
            range_end: slant.max(range_start),
            frequency_hz: (freq > 0.0).then_some(freq),
            sound_speed: c,
            nav: ping_nav(rec, hdr.nav_units),
        };
        Step::Record {
            used: n_bytes,
            record: ping,
        }
    }
}

impl Format for Xtf {
    type Record = Ping;
    const MAX_FRAME: usize = 8 << 20;

    fn find_start(&self, buf: &[u8]) -> usize {
        let mut i = 0;
        while i < buf.len() {
            match buf[i] {
                FILE_FORMAT => return i,
                0xCE if buf.get(i + 1).is_none_or(|&b| b == 0xFA) => return i,
                _ => i += 1,
            }
        }
        buf.len()
    }

    fn parse(&mut self, buf: &[u8], eof: bool) -> Step<Ping> {
        if buf[0] == FILE_FORMAT {
            let step = parse_file_header(buf);
            if let Step::Consumed { used } = step {
                let h = read_file_header(&buf[..used]);
                tracing::info!(sonar = %h.sonar_name, channels = h.sonar_channels.len(), "XTF file header");
                self.header = Some(h);
            }
            return step;
        }
        if buf.len() < 14 {
            return if buf.len() >= 2 && buf[..2] != MAGIC {
                Step::Reject(Garbage)
            } else {
                Step::Incomplete
            };
        }
        if buf[..2] != MAGIC {
            return Step::Reject(Garbage);
        }
        let header_type = buf[2];
        let n_chans = le::u16(buf, 4) as usize;
        let n_bytes = le::u32(buf, 10) as usize;
        if !(14..=Self::MAX_FRAME).contains(&n_bytes) {
            return Step::Reject(Garbage);
        }
        if header_type == 0 {
            if n_chans == 0
                || n_chans > MAX_CHANNELS
                || n_bytes < PING_HEADER_LEN + CHAN_HEADER_LEN * n_chans
                || (buf.len() >= 22 && !time_fields_possible(buf))
            {
                return Step::Reject(Garbage);
            }
            if buf.len() < n_bytes {
                return Step::Incomplete;
            }
            return self.parse_sonar(buf, n_chans, n_bytes);
        }
        // Other packet types: only those the spec defines, and their length is trusted only
        // if another packet (or the end) follows.
        if !KNOWN_TYPES.contains(&header_type) {
            return Step::Reject(Garbage);
        }
        // Other packet types: trust the length only if another packet (or the end) follows.
        if buf.len() < n_bytes + 2 {
            return if eof && buf.len() >= n_bytes {
                Step::Skip {
                    used: n_bytes,
                    reason: Unsupported,
                }
            } else {
                Step::Incomplete
            };
        }
        if buf[n_bytes..n_bytes + 2] == MAGIC || buf[n_bytes] == FILE_FORMAT {
            Step::Skip {
                used: n_bytes,
                reason: Unsupported,
            }
        } else {
            Step::Reject(Garbage)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ibm_float_decodes_known_values() {
        // 0x42640000 = 100.0, 0xC1100000 = -1.0 in IBM hex float.
        assert_eq!(ibm_f32(0x4264_0000), 100.0);
        assert_eq!(ibm_f32(0xC110_0000), -1.0);
        assert_eq!(ibm_f32(0), 0.0);
    }

    #[test]
    fn sound_speed_undoes_halving() {
        assert_eq!(sound_speed(750.0, 30.0, 0.04), Some(1500.0));
        assert_eq!(sound_speed(1480.0, 30.0, 0.04), Some(1480.0));
        assert_eq!(sound_speed(0.0, 30.0, 0.04), Some(1500.0));
        assert_eq!(sound_speed(0.0, 30.0, 0.0), None);
    }
}

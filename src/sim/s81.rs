//! The simulator's `.81S` records: its ping ([`SimPing`], 0–127 intensities from its own
//! forward model) and navigation put into a [`Ping`] and written by the decoder module's one
//! encoder, [`crate::sonar::s81::encode_record_with`] (layout in the `sonar::s81` module docs).

use crate::geo::LatLon;
use crate::sonar::s81::{encode_record_with, RecordExtras};
use crate::sonar::{Ping, PingNav};

use super::sonar_model::SimPing;

/// Bytes in one `.81S` record.
pub const RECORD_LEN: usize = crate::sonar::s81::RECORD_LEN;

/// What one record says besides its samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordInfo {
    /// Microseconds since the Unix epoch (recorded to the hundredth of a second).
    pub t_us: u64,
    /// Position (WGS84).
    pub position: LatLon,
    /// Degrees clockwise from north.
    pub heading: f64,
    /// Speed over ground, m/s.
    pub speed: f64,
    /// Range per side, metres (15, 30, 60, 90, 120).
    pub range: u8,
    /// Pings per second.
    pub ping_rate: f64,
    /// High (800 kHz, true) or low (330 kHz) frequency head, as recorded.
    pub high_frequency: bool,
}

/// Encode one record. `prev_len` is the byte offset back to the previous record's start
/// (0 for the first).
pub fn encode(info: &RecordInfo, ping: &SimPing, prev_len: u16) -> [u8; RECORD_LEN] {
    let as_f32 = |v: &[u8]| v.iter().map(|&b| f32::from(b)).collect::<Vec<f32>>();
    let p = Ping {
        t_us: info.t_us,
        port: as_f32(&ping.port),
        starboard: as_f32(&ping.starboard),
        range_start: 0.0,
        range_end: f64::from(info.range),
        frequency_hz: None,
        sound_speed: None,
        nav: PingNav {
            lat: Some(info.position.lat),
            lon: Some(info.position.lon),
            heading: Some(info.heading),
            speed: Some(info.speed),
            ..PingNav::default()
        },
    };
    let extras = RecordExtras {
        high_frequency: info.high_frequency,
        repetition_ms: (1000.0 / info.ping_rate).round().clamp(0.0, 65_535.0) as u16,
        prev_offset: prev_len,
    };
    // The sonar model's fixed 200 samples a side always fit the 640-byte record.
    encode_record_with(&p, &extras).expect("a simulated ping fits a .81S record")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sonar::s81::S81Decoder;
    use crate::stream::Decoder;

    #[test]
    fn record_layout_and_what_the_decoder_reads_back() {
        let ping = SimPing {
            port: (0..200).map(|k| (k % 128) as u8).collect(),
            starboard: vec![100; 200],
        };
        let info = RecordInfo {
            t_us: 1_780_000_000_120_000,
            position: LatLon::new(45.5, -73.6),
            heading: 271.25,
            speed: 1.5,
            range: 30,
            ping_rate: 10.0,
            high_frequency: true,
        };
        let b = encode(&info, &ping, 640);
        assert_eq!(&b[0..3], b"81S");
        assert_eq!(&b[8..19], b"28-MAY-2026");
        assert_eq!(&b[20..28], b"20:26:40");
        assert_eq!(&b[29..32], b".12");
        assert_eq!(&b[47..59], b" 45.30.000 N");
        assert_eq!(&b[59..71], b"073.36.000 W");
        assert_eq!(u16::from_be_bytes([b[71], b[72]]), 100);
        assert_eq!(&b[100..103], b"IGX");
        let hi = ((b[111] & 0x7E) >> 1) as u16;
        let lo = (((b[111] & 1) << 7) | (b[110] & 0x7F)) as u16;
        assert_eq!((hi << 8 | lo) - 12, 400);
        assert_eq!(u16::from_be_bytes([b[74], b[75]]), 2713);
        assert_eq!((b[112], b[113], b[115]), (100, 0, 1));
        assert_eq!(b[512], 0xFC);
        assert!(b[513..638].iter().all(|&v| v == 0));
        assert_eq!(u16::from_be_bytes([b[638], b[639]]), 640);
        let mut d = S81Decoder::s81();
        let got = d.decode_all(&b);
        assert_eq!(got.len(), 1, "{}", d.drops());
        assert_eq!(got[0].t_us, 1_780_000_000_120_000);
        assert_eq!(got[0].range_end, 30.0);
        assert_eq!(got[0].port[5], 5.0);
        assert_eq!(got[0].starboard[5], 100.0);
        let nav = got[0].nav;
        assert!((nav.lat.unwrap() - 45.5).abs() < 1e-4 && (nav.lon.unwrap() + 73.6).abs() < 1e-4);
    }
}

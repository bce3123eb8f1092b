//! Water Linked DVL (A50/A125) serial protocol 2.x decoder: `wrz` velocity, `wru`
//! transducer and `wrp` dead-reckoning sentences, checked by their CRC-8 → [`WlReport`].
//!
//! A sentence is ASCII `w…*xx` ending LF or CR LF; `xx` is two hex digits of CRC-8 (poly 0x07,
//! init 0, no reflection, no final xor; check value of `123456789` is 0xF4) over every byte
//! before `*`.
//! - `wrz,vx,vy,vz,valid,altitude,fom,cov,tov,tot,time,status`: velocity of the DVL in its
//!   own frame (x forward, y starboard, z down) in m/s, `valid` `y`/`n`, altitude m (−1 when
//!   none), figure of merit m/s, 9 `;`-separated covariance terms, time of validity and of
//!   transmission (µs since the Unix epoch), ms since the last report, status (0 ok).
//! - `wru,id,velocity,distance,rssi,nsd`: one transducer (beam).
//! - `wrp,time_stamp,x,y,z,pos_std,roll,pitch,yaw,status`: dead-reckoned position (m, in the
//!   NED frame set at the last reset) and attitude (degrees); time stamp in seconds.
//!
//! Other sentences (`wrx`/`wrt` of protocol 1, command replies) are counted as unsupported.

use crate::geo::wrap_heading;
use crate::nav::{DvlRecord, Velocity};
use crate::stream::DropReason::{BadChecksum, BadField, Garbage, Unsupported};
use crate::stream::{Format, Framed, Step};

/// Longest sentence accepted; a real `wrz` is about 120 bytes.
const MAX_SENTENCE: usize = 512;

/// One `wru` transducer report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transducer {
    /// Transducer (beam) number.
    pub id: u8,
    /// Along-beam velocity, m/s.
    pub velocity: f64,
    /// Distance to the bottom along the beam, m; `None` when invalid (reported −1).
    pub distance: Option<f64>,
    /// Received signal strength, dBm.
    pub rssi_dbm: f64,
    /// Noise spectral density (`nsd`), dBm.
    pub noise_dbm: f64,
}

/// One `wrp` dead-reckoning report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WlPosition {
    /// Microseconds (the sentence's seconds × 10⁶).
    pub t_us: u64,
    /// North, east, down from the reset point, m.
    pub ned: [f64; 3],
    /// Position standard deviation as reported, m.
    pub pos_std: f64,
    /// Roll, degrees.
    pub roll: f64,
    /// Pitch, degrees.
    pub pitch: f64,
    /// Degrees, `[0, 360)`.
    pub yaw: f64,
    /// Status word as reported (0 ok).
    pub status: u32,
}

/// What a Water Linked sentence carries.
// Records are moved one at a time; boxing the common variant would cost more than it saves.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
pub enum WlReport {
    /// `wrz`: time of validity, body velocity (`None` unless valid), altitude, figure of merit.
    Velocity {
        /// Time, velocity, altitude and figure of merit as a DVL record.
        dvl: DvlRecord,
        /// 3×3 velocity covariance, row-major, (m/s)².
        covariance: [f64; 9],
        /// Status word as reported (0 ok).
        status: u32,
    },
    /// `wru`: one transducer.
    Transducer(Transducer),
    /// `wrp`: dead-reckoned position and attitude.
    Position(WlPosition),
}

impl WlReport {
    /// The DVL record of a velocity report.
    pub fn dvl(&self) -> Option<&DvlRecord> {
        match self {
            WlReport::Velocity { dvl, .. } => Some(dvl),
            _ => None,
        }
    }
}

/// CRC-8, polynomial 0x07, init 0 (CRC-8/SMBUS).
pub fn crc8(bytes: &[u8]) -> u8 {
    let mut crc = 0u8;
    for &b in bytes {
        crc ^= b;
        for _ in 0..8 {
            crc = if crc & 0x80 != 0 {
                (crc << 1) ^ 0x07
            } else {
                crc << 1
            };
        }
    }
    crc
}

/// Water Linked format state (none).
#[derive(Debug, Default)]
pub struct WaterLinked;

/// The Water Linked decoder: push serial bytes, pull [`WlReport`]s.
pub type WrzDecoder = Framed<WaterLinked>;

impl WrzDecoder {
    /// A Water Linked decoder with an empty buffer.
    pub fn wrz() -> Self {
        Framed::new(WaterLinked)
    }
}

fn num(s: &str) -> Option<f64> {
    s.trim().parse::<f64>().ok().filter(|v| v.is_finite())
}

fn parse_wrz(f: &[&str]) -> Option<WlReport> {
    if f.len() != 12 {
        return None;
    }
    let (vx, vy, vz) = (num(f[1])?, num(f[2])?, num(f[3])?);
    let valid = match f[4] {
        "y" => true,
        "n" => false,
        _ => return None,
    };
    let altitude = num(f[5])?;
    let fom = num(f[6])?;
    let cov: Vec<f64> = f[7].split(';').map(num).collect::<Option<_>>()?;
    let covariance: [f64; 9] = cov.try_into().ok()?;
    let tov: u64 = f[8].trim().parse().ok()?;
    let status: u32 = f[11].trim().parse().ok()?;
    let dvl = DvlRecord {
        t_us: tov,
        seq: None,
        velocity: valid.then_some(Velocity::Body([vx, vy, vz])),
        altitude: (valid && altitude > 0.0).then_some(altitude),
        velocity_std: valid.then_some(fom),
        ..DvlRecord::default()
    };
    Some(WlReport::Velocity {
        dvl,
        covariance,
        status,
    })
}

fn parse_wru(f: &[&str]) -> Option<WlReport> {
    if f.len() != 6 {
        return None;
    }
    let distance = num(f[3])?;
    Some(WlReport::Transducer(Transducer {
        id: f[1].trim().parse().ok()?,
        velocity: num(f[2])?,
        distance: (distance >= 0.0).then_some(distance),
        rssi_dbm: num(f[4])?,
        noise_dbm: num(f[5])?,
    }))
}

fn parse_wrp(f: &[&str]) -> Option<WlReport> {
    if f.len() != 10 {
        return None;
    }
    let ts = num(f[1])?;
    if !(0.0..1e11).contains(&ts) {
        return None;
    }
    Some(WlReport::Position(WlPosition {
        t_us: (ts * 1e6).round() as u64,
        ned: [num(f[2])?, num(f[3])?, num(f[4])?],
        pos_std: num(f[5])?,
        roll: num(f[6])?,
        pitch: num(f[7])?,
        yaw: wrap_heading(num(f[8])?),
        status: f[9].trim().parse().ok()?,
    }))
}

fn hex(b: u8) -> Option<u8> {
    (b as char).to_digit(16).map(|d| d as u8)
}

impl Format for WaterLinked {
    type Record = WlReport;
    const MAX_FRAME: usize = MAX_SENTENCE;

    fn find_start(&self, buf: &[u8]) -> usize {
        buf.iter().position(|&b| b == b'w').unwrap_or(buf.len())
    }

    fn parse(&mut self, buf: &[u8], _eof: bool) -> Step<WlReport> {
        let Some(lf) = buf.iter().take(MAX_SENTENCE).position(|&b| b == b'\n') else {
            return if buf.len() >= MAX_SENTENCE {
                Step::Reject(Garbage)
            } else if buf
                .iter()
                .any(|b| !(b.is_ascii_graphic() || *b == b' ' || *b == b'\r'))
            {
                // A sentence is printable ASCII up to its CR LF.
                Step::Reject(Garbage)
            } else {
                Step::Incomplete
            };
        };
        let used = lf + 1;
        let line = &buf[..lf];
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        // `…*xx`: the checksum is the last three bytes.
        let star = line.len().checked_sub(3).filter(|&s| line[s] == b'*');
        let (Some(star), true) = (
            star,
            line.iter().all(|b| b.is_ascii_graphic() || *b == b' '),
        ) else {
            return Step::Reject(Garbage);
        };
        let (Some(h), Some(l)) = (hex(line[star + 1]), hex(line[star + 2])) else {
            return Step::Reject(Garbage);
        };
        let body = &line[..star];
        if crc8(body) != (h << 4 | l) {
            return Step::Reject(BadChecksum);
        }
        let text = std::str::from_utf8(body).expect("checked ASCII");
        let fields: Vec<&str> = text.split(',').collect();
        let parsed = match fields[0] {
            "wrz" => parse_wrz(&fields),
            "wru" => parse_wru(&fields),
            "wrp" => parse_wrp(&fields),
            _ => {
                return Step::Skip {
                    used,
                    reason: Unsupported,
                }
            }
        };
        match parsed {
            Some(record) => Step::Record { used, record },
            None => Step::Skip {
                used,
                reason: BadField,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stream::{Decoder, DropReason};

    #[test]
    fn crc8_check_value_and_protocol_examples() {
        assert_eq!(crc8(b"123456789"), 0xF4);
        // Examples from the Water Linked protocol document.
        assert_eq!(crc8(b"wrx,1164.94,0.000,0.000,0.000,2.707,-1.00,n,1"), 0x39);
        assert_eq!(crc8(b"wru,0,0.070,1.10,-40,-95"), 0x9c);
        assert_eq!(
            crc8(b"wrp,49056.809,0.41,0.15,1.23,0.4,53.9,13.0,19.3,0"),
            0xde
        );
    }

    #[test]
    fn decodes_the_documented_sentences() {
        let input = b"wrz,0.120,-0.400,2.000,y,1.30,1.855,1e-07;0;1.4;0;1.2;0;0.2;0;1e+09,7,14,123.00,1*50\r\n\
wru,1,-0.500,1.25,-62,-104*f0\n\
wrp,49057.269,0.39,0.18,1.23,0.4,53.9,13.0,19.3,0*e2\n\
wrx,1164.94,0.000,0.000,0.000,2.707,-1.00,n,1*39\n";
        let mut d = WrzDecoder::wrz();
        let recs = d.decode_all(input);
        assert_eq!(recs.len(), 3, "{:?}", d.drops());
        let dvl = recs[0].dvl().unwrap();
        assert_eq!(dvl.t_us, 7);
        assert_eq!(dvl.velocity, Some(Velocity::Body([0.12, -0.4, 2.0])));
        assert_eq!(dvl.altitude, Some(1.3));
        assert_eq!(dvl.velocity_std, Some(1.855));
        match &recs[1] {
            WlReport::Transducer(t) => {
                assert_eq!((t.id, t.distance), (1, Some(1.25)));
            }
            r => panic!("{r:?}"),
        }
        match &recs[2] {
            WlReport::Position(p) => {
                assert_eq!(p.t_us, 49_057_269_000);
                assert_eq!(p.ned, [0.39, 0.18, 1.23]);
                assert_eq!(p.yaw, 19.3);
            }
            r => panic!("{r:?}"),
        }
        assert_eq!(d.drops().events(DropReason::Unsupported), 1);
    }
}

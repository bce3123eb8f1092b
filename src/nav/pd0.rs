//! Teledyne RDI PD0 ensemble decoder (WorkHorse / Explorer / Pathfinder DVLs): header and
//! checksum, fixed and variable leaders, bottom track (ranges, velocities, quality) →
//! [`Pd0Ensemble`] carrying a [`DvlRecord`].
//!
//! Layout (little-endian, offsets from the start of each block):
//! - header: `0x7F 0x7F`, ensemble bytes u16 @2 (excludes the 2-byte checksum), spare @4,
//!   number of data types u8 @5, u16 offset of each data type @6…. Checksum: u16 after the
//!   ensemble = sum of its bytes mod 65536.
//! - fixed leader (id 0x0000): system configuration u16 @4 (LSB bit 7: beams face up; MSB
//!   bits 1–0: beam angle 15°/20°/30°/other), beams @8, cells @9, coordinate transform `EX`
//!   @25 (bits 4–3: 0 beam, 1 instrument, 2 ship, 3 earth), heading alignment `EA` i16 0.01°
//!   @26, beam angle (degrees, newer firmware) @58.
//! - variable leader (id 0x0080): ensemble number u16 @2 (+ MSB u8 @11), RTC
//!   yy-mm-dd hh:mm:ss.hh @4…10, sound speed u16 m/s @14, transducer depth u16 dm @16,
//!   heading u16 / pitch i16 / roll i16 in 0.01° @18/@20/@22, temperature i16 0.01 °C @26,
//!   Y2K RTC (century, year, …, hundredths) @57…64 preferred when present.
//! - bottom track (id 0x0600): four u16 beam ranges (cm, 0 = no bottom) @16 with their high
//!   bytes @77 (range = hi·65536 + lo cm, i.e. hi × 655.36 m), four i16 velocities mm/s @24
//!   (−32768 = bad), correlation @32, evaluation amplitude @36, percent good @40 (4 × u8).
//!
//! PD0 velocities are the *bottom* moving relative to the instrument; the record carries the
//! vehicle's motion (sign flipped). Ship/instrument axes (x starboard, y forward, z up; the
//! instrument assumed mounted beam 3 forward) become body forward/starboard/down. Ranges are
//! RDI's vertical ranges, so `altitude` is their mean over the beams that found the bottom,
//! when at least three did (per-beam ranges are always kept in `beam_range`).

use crate::geo::wrap_heading;
use crate::nav::{DvlRecord, Velocity};
use crate::stream::DropReason::{BadChecksum, BadField, Garbage};
use crate::stream::{civil_to_us, le, Format, Framed, Step};

const SYNC: u8 = 0x7F;
const BAD_VELOCITY: i16 = -32768;
const ID_FIXED: u16 = 0x0000;
const ID_VARIABLE: u16 = 0x0080;
const ID_BOTTOM: u16 = 0x0600;

/// The frame velocities are reported in (fixed leader `EX` bits 4–3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CoordFrame {
    /// Along each beam.
    Beam,
    /// Instrument axes.
    Instrument,
    /// Ship (vehicle) axes.
    Ship,
    /// Earth: east, north, up.
    Earth,
}

impl CoordFrame {
    /// Lower-case name for messages.
    pub fn name(self) -> &'static str {
        match self {
            CoordFrame::Beam => "beam",
            CoordFrame::Instrument => "instrument",
            CoordFrame::Ship => "ship",
            CoordFrame::Earth => "earth",
        }
    }
}

/// The bottom-track block as recorded (raw units), for diagnostics and the decode CSV.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BottomTrack {
    /// Vertical range per beam, cm (0 = no bottom found).
    pub range_cm: [u32; 4],
    /// Velocity per beam or axis as recorded (bottom relative to instrument), mm/s;
    /// `-32768` = bad.
    pub velocity_mm_s: [i16; 4],
    /// Bottom-track correlation magnitude per beam (raw counts).
    pub correlation: [u8; 4],
    /// Bottom-track evaluation amplitude per beam (raw counts).
    pub amplitude: [u8; 4],
    /// Bottom-track percent good per beam.
    pub percent_good: [u8; 4],
}

/// One PD0 ensemble.
#[derive(Debug, Clone, PartialEq)]
pub struct Pd0Ensemble {
    /// What navigation uses: time, vehicle-motion velocity, ranges, attitude, depth.
    pub dvl: DvlRecord,
    /// The frame `velocity_mm_s` is in.
    pub frame: CoordFrame,
    /// Beams of the instrument (fixed leader byte 8; beam azimuths are known for 4).
    pub n_beams: u8,
    /// Water-profile depth cells per beam (fixed leader byte 9).
    pub n_cells: u8,
    /// m/s as the instrument used it.
    pub sound_speed: f64,
    /// °C.
    pub temperature: f64,
    /// Vehicle-motion error velocity (m/s), earth/ship/instrument frames with a 4-beam solution.
    pub error_velocity: Option<f64>,
    /// `None` when the ensemble has no bottom-track block.
    pub bottom_track: Option<BottomTrack>,
    /// Beam angle from the vertical, degrees, as the fixed leader states it (byte 58, else
    /// the system configuration's 15/20/30° code); `None` when it says "other".
    pub beam_angle_deg: Option<f64>,
    /// The beams face up (system configuration LSB bit 7).
    pub beams_up: bool,
    /// Heading alignment `EA`: how far beam 3 is turned clockwise from the bow, degrees.
    pub heading_alignment_deg: f64,
}

impl Pd0Ensemble {
    /// Azimuth of beams 1–4 (degrees clockwise from the bow) for a 4-beam Janus head:
    /// RDI's layout (beam 3 forward, 4 aft, 1 starboard and 2 port when facing down, 1 and
    /// 2 swapped facing up) turned by the heading alignment; `None` for other heads.
    pub fn beam_azimuths_deg(&self) -> Option<[f64; 4]> {
        if self.n_beams != 4 {
            return None;
        }
        let base = if self.beams_up {
            [270.0, 90.0, 0.0, 180.0]
        } else {
            [90.0, 270.0, 0.0, 180.0]
        };
        Some(base.map(|a: f64| (a + self.heading_alignment_deg).rem_euclid(360.0)))
    }
}

/// PD0 format state (none: every ensemble stands alone).
#[derive(Debug, Default)]
pub struct Pd0;

/// The PD0 decoder: push bytes, pull [`Pd0Ensemble`]s.
pub type Pd0Decoder = Framed<Pd0>;

impl Pd0Decoder {
    /// A PD0 decoder with an empty buffer.
    pub fn pd0() -> Self {
        Framed::new(Pd0)
    }
}

fn quad(b: &[u8], at: usize) -> [u8; 4] {
    [b[at], b[at + 1], b[at + 2], b[at + 3]]
}

fn rtc(vl: &[u8]) -> Option<u64> {
    let y2k = vl.len() >= 65 && (19..=21).contains(&vl[57]);
    let (f, year) = if y2k {
        (&vl[59..65], vl[57] as i64 * 100 + vl[58] as i64)
    } else {
        let yy = vl[4] as i64;
        (&vl[5..11], if yy >= 80 { 1900 + yy } else { 2000 + yy })
    };
    civil_to_us(
        year,
        f[0] as u32,
        f[1] as u32,
        f[2] as u32,
        f[3] as u32,
        f[4] as u32,
        f[5] as u64 * 10_000,
    )
}

fn bottom_track(bt: &[u8]) -> BottomTrack {
    let mut range_cm = [0u32; 4];
    let mut velocity_mm_s = [0i16; 4];
    for b in 0..4 {
        let hi = if bt.len() >= 81 { bt[77 + b] as u32 } else { 0 };
        range_cm[b] = (hi << 16) | le::u16(bt, 16 + 2 * b) as u32;
        velocity_mm_s[b] = le::i16(bt, 24 + 2 * b);
    }
    BottomTrack {
        range_cm,
        velocity_mm_s,
        correlation: quad(bt, 32),
        amplitude: quad(bt, 36),
        percent_good: quad(bt, 40),
    }
}

/// Vehicle-motion velocity (m/s) and error velocity from the recorded bottom velocities.
fn vehicle_velocity(frame: CoordFrame, v: [i16; 4]) -> (Option<Velocity>, Option<f64>) {
    let ok = |i: usize| v[i] != BAD_VELOCITY;
    // Flip: the record is the bottom relative to the instrument.
    let m = |i: usize| -(v[i] as f64) / 1000.0;
    match frame {
        CoordFrame::Beam => (
            (0..4)
                .all(ok)
                .then(|| Velocity::Beam([m(0), m(1), m(2), m(3)])),
            None,
        ),
        _ if !(0..3).all(ok) => (None, None),
        CoordFrame::Earth => (
            Some(Velocity::Earth([m(0), m(1), m(2)])),
            ok(3).then(|| m(3)),
        ),
        // x starboard, y forward, z up → forward, starboard, down.
        CoordFrame::Ship | CoordFrame::Instrument => (
            Some(Velocity::Body([m(1), m(0), -m(2)])),
            ok(3).then(|| m(3)),
        ),
    }
}

fn decode(ens: &[u8]) -> Option<Pd0Ensemble> {
    let n_types = ens[5] as usize;
    let mut fixed = None;
    let mut variable = None;
    let mut bottom = None;
    let mut offsets: Vec<usize> = (0..n_types)
        .map(|i| le::u16(ens, 6 + 2 * i) as usize)
        .collect();
    offsets.push(ens.len());
    for i in 0..n_types {
        let at = offsets[i];
        // A block runs to the next offset (or the end); offsets need not be sorted.
        let end = offsets
            .iter()
            .copied()
            .filter(|&o| o > at)
            .min()
            .unwrap_or(ens.len());
        if at < 6 + 2 * n_types || at + 2 > ens.len() {
            return None;
        }
        let block = &ens[at..end];
        if block.len() < 2 {
            return None;
        }
        match le::u16(block, 0) {
            ID_FIXED if block.len() >= 59 => fixed = Some(block),
            ID_VARIABLE if block.len() >= 30 => variable = Some(block),
            ID_BOTTOM if block.len() >= 44 => bottom = Some(block),
            ID_FIXED | ID_VARIABLE | ID_BOTTOM => return None,
            _ => {}
        }
    }
    let (fl, vl) = (fixed?, variable?);
    let frame = match (fl[25] >> 3) & 3 {
        0 => CoordFrame::Beam,
        1 => CoordFrame::Instrument,
        2 => CoordFrame::Ship,
        _ => CoordFrame::Earth,
    };
    let t_us = rtc(vl)?;
    let bt = bottom.map(bottom_track);
    let (velocity, error_velocity) = match &bt {
        Some(bt) => vehicle_velocity(frame, bt.velocity_mm_s),
        None => (None, None),
    };
    let beam_range = match &bt {
        Some(bt) => bt.range_cm.map(|r| (r > 0).then(|| r as f64 / 100.0)),
        None => [None; 4],
    };
    let valid: Vec<f64> = beam_range.iter().flatten().copied().collect();
    // One or two beams alone are often side lobes or a passing object (the real file has
    // ~1 m returns on two beams while 4-beam track says 7–10 m): need three, as RDI does.
    let altitude = (valid.len() >= 3).then(|| valid.iter().sum::<f64>() / valid.len() as f64);
    let dvl = DvlRecord {
        t_us,
        seq: Some(le::u16(vl, 2) as u32 | (vl[11] as u32) << 16),
        velocity,
        beam_range,
        altitude,
        heading: Some(wrap_heading(le::u16(vl, 18) as f64 / 100.0)),
        pitch: Some(le::i16(vl, 20) as f64 / 100.0),
        roll: Some(le::i16(vl, 22) as f64 / 100.0),
        depth: Some(le::u16(vl, 16) as f64 / 10.0),
        velocity_std: None,
        beams: None,
    };
    let mut e = Pd0Ensemble {
        dvl,
        frame,
        n_beams: fl[8],
        n_cells: fl[9],
        beam_angle_deg: match fl[58] {
            1..=60 => Some(fl[58] as f64),
            _ => match fl[5] & 3 {
                0 => Some(15.0),
                1 => Some(20.0),
                2 => Some(30.0),
                _ => None,
            },
        },
        beams_up: fl[4] & 0x80 != 0,
        heading_alignment_deg: le::i16(fl, 26) as f64 / 100.0,
        sound_speed: le::u16(vl, 14) as f64,
        temperature: le::i16(vl, 26) as f64 / 100.0,
        error_velocity,
        bottom_track: bt,
    };
    // The record carries the geometry its fixed leader states, so every path that fuses it
    // (recon, the daemon, recovery, replay) uses the instrument's own, not the config's.
    if let (Some(angle_deg), Some(azimuth_deg)) = (e.beam_angle_deg, e.beam_azimuths_deg()) {
        e.dvl.beams = Some(crate::nav::BeamGeometry {
            angle_deg,
            azimuth_deg,
        });
    }
    Some(e)
}

impl Format for Pd0 {
    type Record = Pd0Ensemble;
    const MAX_FRAME: usize = u16::MAX as usize + 2;

    fn find_start(&self, buf: &[u8]) -> usize {
        let mut i = 0;
        while let Some(k) = buf[i..].iter().position(|&b| b == SYNC) {
            let at = i + k;
            if buf.get(at + 1).is_none_or(|&b| b == SYNC) {
                return at;
            }
            i = at + 1;
        }
        buf.len()
    }

    fn parse(&mut self, buf: &[u8], _eof: bool) -> Step<Pd0Ensemble> {
        if buf.len() >= 2 && buf[1] != SYNC {
            return Step::Reject(Garbage);
        }
        if buf.len() < 6 {
            return Step::Incomplete;
        }
        let n = le::u16(buf, 2) as usize;
        let n_types = buf[5] as usize;
        // Fixed + variable leader at least; a header whose offsets do not fit is not one.
        if !(2..=32).contains(&n_types) || n < 6 + 2 * n_types + 59 + 30 {
            return Step::Reject(Garbage);
        }
        // Check what has arrived of the offset table and the leader ids before waiting for
        // the whole ensemble, so line noise that happens to hold 0x7F 0x7F is passed over at
        // once instead of holding back the records behind it.
        let table_end = 6 + 2 * n_types;
        if buf.len() >= table_end {
            let offsets = (0..n_types).map(|i| le::u16(buf, 6 + 2 * i) as usize);
            // The fixed leader follows the header directly.
            if le::u16(buf, 6) as usize != table_end
                || offsets.clone().any(|o| o < table_end || o + 2 > n)
            {
                return Step::Reject(Garbage);
            }
            let id_at = |k: usize| {
                let o = le::u16(buf, 6 + 2 * k) as usize;
                (buf.len() >= o + 2).then(|| le::u16(buf, o))
            };
            if id_at(0).is_some_and(|id| id != ID_FIXED)
                || id_at(1).is_some_and(|id| id != ID_VARIABLE)
            {
                return Step::Reject(Garbage);
            }
        }
        if buf.len() < n + 2 {
            return Step::Incomplete;
        }
        let ens = &buf[..n];
        let sum = ens.iter().fold(0u16, |a, &b| a.wrapping_add(b as u16));
        if sum != le::u16(buf, n) {
            return Step::Reject(BadChecksum);
        }
        match decode(ens) {
            Some(record) => Step::Record {
                used: n + 2,
                record,
            },
            None => Step::Skip {
                used: n + 2,
                reason: BadField,
            },
        }
    }
}

/// Where the test recordings are (the rule shared with the integration tests).
#[cfg(test)]
#[path = "../../tests/it/common/recordings.rs"]
mod recordings;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stream::{Decoder, DropReason};

    /// Found by the resealed-ensemble property test: an offset one byte before the next
    /// block made a 1-byte block whose id read past its end.
    #[test]
    fn regression_one_byte_block_is_a_bad_field_not_a_panic() {
        let Some(path) = recordings::find("RDI_withBT.000") else {
            return;
        };
        let mut e = std::fs::read(path).unwrap()[581..2 * 581].to_vec();
        e[14] = 165;
        let sum = e[..579].iter().fold(0u16, |a, &b| a.wrapping_add(b as u16));
        e[579..].copy_from_slice(&sum.to_le_bytes());
        let mut d = Pd0Decoder::pd0();
        assert!(d.decode_all(&e).is_empty());
        assert_eq!(d.drops().bytes(DropReason::BadField), 581);
    }

    /// Noise holding a sync pair and a large byte count must not hold back the ensemble
    /// behind it until 60 kB more have arrived.
    #[test]
    fn false_sync_in_line_noise_does_not_delay_the_next_ensemble() {
        let Some(path) = recordings::find("RDI_withBT.000") else {
            return;
        };
        let ens = std::fs::read(path).unwrap()[..581].to_vec();
        let mut d = Pd0Decoder::pd0();
        d.push(&[0x7F, 0x7F, 0x60, 0xEA, 0x00, 0x07, 0x33, 0x01, 0x12, 0x00]);
        d.push(&ens);
        assert!(d.next_record().is_some(), "decoded without waiting");
        assert_eq!(d.drops().bytes(DropReason::Garbage), 10);
    }

    #[test]
    fn velocity_sign_and_axes() {
        // Bottom moving west and south relative to the instrument: vehicle moves east, north.
        let (v, e) = vehicle_velocity(CoordFrame::Earth, [-100, -200, 10, 5]);
        assert_eq!(v, Some(Velocity::Earth([0.1, 0.2, -0.01])));
        assert_eq!(e, Some(-0.005));
        // Ship frame: bottom moving aft (−y) = vehicle forward.
        let (v, _) = vehicle_velocity(CoordFrame::Ship, [0, -1000, 0, BAD_VELOCITY]);
        assert_eq!(v, Some(Velocity::Body([1.0, -0.0, 0.0])));
        let (v, e) = vehicle_velocity(CoordFrame::Earth, [1, BAD_VELOCITY, 1, 1]);
        assert_eq!((v, e), (None, None));
        let (v, _) = vehicle_velocity(CoordFrame::Beam, [1, 2, 3, BAD_VELOCITY]);
        assert_eq!(v, None);
    }
}

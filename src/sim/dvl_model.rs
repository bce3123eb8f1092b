//! The simulated DVL: four Janus beams ray-cast onto the bed, bottom-track velocity with noise
//! and bias, drop-outs out of range; written as Teledyne RDI PD0 ensembles or Water Linked
//! `wrz` sentences.
//!
//! Beam layout (RDI convention, beam 3 forward): beam 1 starboard, 2 port, 3 forward, 4 aft.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::lakebed::Lakebed;
// The sentence checksum is the decoder's: one CRC-8 for writer and reader.
use crate::nav::wrz::crc8;

use super::scenario::DvlSettings;
use super::vehicle::TruePose;

/// One DVL measurement before encoding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DvlMeasurement {
    /// Vertical range to the bed per beam, metres; `None` when the beam has no bottom.
    pub beam_range: [Option<f64>; 4],
    /// Vehicle velocity over the bed, east/north/up, m/s; `None` with fewer than 3 beams.
    pub velocity_enu: Option<[f64; 3]>,
    /// Heading, degrees clockwise from north.
    pub heading: f64,
    /// Transducer depth below the surface, m.
    pub depth: f64,
}

/// Slant distance along a beam from `(x, y, depth)` in unit direction `(de, dn, dd)` (down
/// positive) to the bed, by marching and bisection; `None` beyond `max_slant`.
pub fn cast(bed: &Lakebed, from: [f64; 3], dir: [f64; 3], max_slant: f64) -> Option<f64> {
    let at = |s: f64| {
        [
            from[0] + s * dir[0],
            from[1] + s * dir[1],
            from[2] + s * dir[2],
        ]
    };
    let below = |s: f64| -> Option<bool> {
        let p = at(s);
        Some(p[2] >= bed.depth(p[0], p[1])?)
    };
    let step = 0.05;
    let mut lo = 0.0;
    if below(lo)? {
        return Some(0.0);
    }
    loop {
        let hi = lo + step;
        if hi > max_slant {
            return None;
        }
        if below(hi)? {
            let (mut a, mut b) = (lo, hi);
            for _ in 0..20 {
                let m = 0.5 * (a + b);
                if below(m)? {
                    b = m;
                } else {
                    a = m;
                }
            }
            return Some(0.5 * (a + b));
        }
        lo = hi;
    }
}

/// Measure at `pose`: ranges with noise, velocity with noise and bias.
pub fn measure(
    s: &DvlSettings,
    pose: &TruePose,
    bed: &Lakebed,
    rng: &mut ChaCha8Rng,
) -> DvlMeasurement {
    let a = s.beam_angle.to_radians();
    let h = pose.heading.to_radians();
    let (fwd, stbd) = ([h.sin(), h.cos()], [h.cos(), -h.sin()]);
    let horiz = [stbd, [-stbd[0], -stbd[1]], fwd, [-fwd[0], -fwd[1]]];
    let mut beam_range = [None; 4];
    for (k, d) in horiz.iter().enumerate() {
        let dir = [a.sin() * d[0], a.sin() * d[1], a.cos()];
        let slant = cast(
            bed,
            [pose.x, pose.y, pose.depth],
            dir,
            s.max_range / a.cos(),
        );
        let noise: f64 = StandardNormal.sample(rng);
        beam_range[k] = slant
            .map(|sl| sl * a.cos() + s.range_noise * noise)
            .filter(|r| *r >= s.min_range && *r <= s.max_range);
    }
    let valid = beam_range.iter().filter(|r| r.is_some()).count() >= 3;
    let mut v = [0.0; 3];
    for (k, c) in v.iter_mut().enumerate() {
        let n: f64 = StandardNormal.sample(rng);
        // Velocity in east/north/up: the pose's z is down.
        let truth = if k == 2 {
            -pose.velocity[2]
        } else {
            pose.velocity[k]
        };
        *c = truth + s.velocity_bias[k] + s.velocity_noise * n;
    }
    DvlMeasurement {
        beam_range,
        velocity_enu: valid.then_some(v),
        heading: pose.heading,
        depth: pose.depth,
    }
}

/// PD0 ensemble: header, fixed leader, variable leader, bottom track; earth coordinates.
pub fn encode_pd0(m: &DvlMeasurement, t_us: u64, ensemble: u32, s: &DvlSettings) -> Vec<u8> {
    const FIXED: usize = 59;
    const VARIABLE: usize = 65;
    const BT: usize = 85;
    let header = 6 + 2 * 3;
    let total = header + FIXED + VARIABLE + BT;
    let mut b = vec![0u8; total + 2];
    b[0] = 0x7F;
    b[1] = 0x7F;
    b[2..4].copy_from_slice(&(total as u16).to_le_bytes());
    b[5] = 3;
    let offs = [header, header + FIXED, header + FIXED + VARIABLE];
    for (k, o) in offs.iter().enumerate() {
        b[6 + 2 * k..8 + 2 * k].copy_from_slice(&(*o as u16).to_le_bytes());
    }
    // Fixed leader (id 0x0000).
    let f = &mut b[offs[0]..offs[0] + FIXED];
    f[0..2].copy_from_slice(&0x0000u16.to_le_bytes());
    f[2] = 51; // firmware 51.41, a WorkHorse
    f[3] = 41;
    // System configuration: 600 kHz, convex, beam down; 30° Janus, 4 beams.
    f[4..6].copy_from_slice(&0x4A42u16.to_le_bytes());
    f[8] = 4; // beams
    f[9] = 0; // no water-profile cells: bottom track only
    f[10..12].copy_from_slice(&1u16.to_le_bytes());
    f[12..14].copy_from_slice(&100u16.to_le_bytes());
    f[25] = 0b0001_1111; // earth coordinates, tilts, 3-beam solutions, bin mapping
    f[26..28].copy_from_slice(&0u16.to_le_bytes());
    f[28..30].copy_from_slice(&0u16.to_le_bytes());
    f[58] = s.beam_angle.round() as u8;
    // Variable leader (id 0x0080).
    let v = &mut b[offs[1]..offs[1] + VARIABLE];
    v[0..2].copy_from_slice(&0x0080u16.to_le_bytes());
    v[2..4].copy_from_slice(&((ensemble & 0xFFFF) as u16).to_le_bytes());
    let cs = t_us / 10_000;
    let secs = (cs / 100) as i64;
    let (y, mo, d) = crate::stream::civil_from_days(secs.div_euclid(86_400));
    let sod = secs.rem_euclid(86_400);
    let rtc = [
        (y % 100) as u8,
        mo as u8,
        d as u8,
        (sod / 3600) as u8,
        (sod / 60 % 60) as u8,
        (sod % 60) as u8,
        (cs % 100) as u8,
    ];
    v[4..11].copy_from_slice(&rtc);
    v[11] = ((ensemble >> 16) & 0xFF) as u8;
    v[14..16].copy_from_slice(&1500u16.to_le_bytes());
    v[16..18]
        .copy_from_slice(&((m.depth * 10.0).round().clamp(0.0, 65_535.0) as u16).to_le_bytes());
    v[18..20]
        .copy_from_slice(&(((m.heading * 100.0).round() as u32 % 36_000) as u16).to_le_bytes());
    v[20..22].copy_from_slice(&0i16.to_le_bytes());
    v[22..24].copy_from_slice(&0i16.to_le_bytes());
    v[24..26].copy_from_slice(&0u16.to_le_bytes()); // fresh water
    v[26..28].copy_from_slice(&1500i16.to_le_bytes()); // 15 °C
    v[57] = (y / 100) as u8;
    v[58..65].copy_from_slice(&rtc);
    // Bottom track (id 0x0600).
    let t = &mut b[offs[2]..offs[2] + BT];
    t[0..2].copy_from_slice(&0x0600u16.to_le_bytes());
    t[2..4].copy_from_slice(&1u16.to_le_bytes());
    t[6] = 220;
    t[7] = 30;
    t[8] = 0;
    t[9] = 5;
    t[10..12].copy_from_slice(&1000u16.to_le_bytes());
    for k in 0..4 {
        let cm = m.beam_range[k].map_or(0, |r| (r * 100.0).round() as u32);
        t[16 + 2 * k..18 + 2 * k].copy_from_slice(&((cm & 0xFFFF) as u16).to_le_bytes());
        t[77 + k] = (cm >> 16) as u8;
        let good = m.beam_range[k].is_some();
        t[32 + k] = if good { 250 } else { 0 };
        t[36 + k] = if good { 80 } else { 0 };
        t[72 + k] = if good { 150 } else { 0 };
    }
    // PD0 gives the bottom's motion relative to the instrument: the vehicle's, negated.
    // Beams 1–4 carry east, north, up and error velocity in earth coordinates.
    let vel = match m.velocity_enu {
        Some(v) => [mm(-v[0]), mm(-v[1]), mm(-v[2]), 0],
        None => [-32768i16; 4],
    };
    for k in 0..4 {
        t[24 + 2 * k..26 + 2 * k].copy_from_slice(&vel[k].to_le_bytes());
        t[40 + k] = if m.velocity_enu.is_some() { 100 } else { 0 };
    }
    t[70..72].copy_from_slice(&((s.max_range * 10.0) as u16).to_le_bytes());
    let sum = b[..total]
        .iter()
        .fold(0u16, |a, &x| a.wrapping_add(x as u16));
    b[total..].copy_from_slice(&sum.to_le_bytes());
    b
}

fn mm(v: f64) -> i16 {
    (v * 1000.0).round().clamp(-32767.0, 32767.0) as i16
}

/// A Water Linked `wrz` sentence: body-frame velocity (x forward, y starboard, z down),
/// validity, altitude, figure of merit, covariance, times and status, with its CRC-8.
pub fn encode_wrz(m: &DvlMeasurement, t_us: u64, s: &DvlSettings) -> Vec<u8> {
    let h = m.heading.to_radians();
    let (vx, vy, vz, valid) = match m.velocity_enu {
        Some(v) => (
            v[0] * h.sin() + v[1] * h.cos(),
            v[0] * h.cos() - v[1] * h.sin(),
            -v[2],
            'y',
        ),
        None => (0.0, 0.0, 0.0, 'n'),
    };
    let ranges: Vec<f64> = m.beam_range.iter().flatten().copied().collect();
    let alt = if ranges.is_empty() {
        -1.0
    } else {
        ranges.iter().sum::<f64>() / ranges.len() as f64
    };
    let var = s.velocity_noise.max(1e-4).powi(2);
    let fom = if valid == 'y' {
        s.velocity_noise.max(1e-4)
    } else {
        10.0
    };
    let cov =
        format!("{var:.6};0.000000;0.000000;0.000000;{var:.6};0.000000;0.000000;0.000000;{var:.6}");
    let time_ms = t_us as f64 / 1000.0;
    let body = format!(
        "wrz,{vx:.3},{vy:.3},{vz:.3},{valid},{alt:.2},{fom:.3},{cov},{tov},{tot},{time_ms:.3},0",
        tov = t_us,
        tot = t_us,
    );
    let crc = crc8(body.as_bytes());
    format!("{body}*{crc:02x}\n").into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_chacha::rand_core::SeedableRng;

    fn pose() -> TruePose {
        TruePose {
            x: 20.0,
            y: 20.0,
            depth: 2.0,
            heading: 90.0,
            velocity: [1.5, 0.0, 0.1],
        }
    }

    #[test]
    fn flat_bed_gives_the_altitude_on_every_beam() {
        let s = DvlSettings {
            range_noise: 0.0,
            velocity_noise: 0.0,
            ..DvlSettings::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let m = measure(&s, &pose(), &Lakebed::Flat { depth: 10.0 }, &mut rng);
        for r in m.beam_range {
            assert!((r.unwrap() - 8.0).abs() < 1e-4, "{r:?}");
        }
        assert_eq!(m.velocity_enu, Some([1.5, 0.0, -0.1]));
        // A slope rising to the east: the forward beam (east) sees a shorter range.
        let bed = Lakebed::Slope {
            depth: 10.0,
            gx: -0.1,
            gy: 0.0,
        };
        let m = measure(&s, &pose(), &bed, &mut rng);
        let (f, a) = (m.beam_range[2].unwrap(), m.beam_range[3].unwrap());
        // Exact: forward beam hits where 2 + r = 8 - 0.1·r·tan30 → r = 6 / (1 + 0.1·tan30).
        let want = 6.0 / (1.0 + 0.1 * 30f64.to_radians().tan());
        assert!((f - want).abs() < 1e-4 && a > 6.0, "{f} {a}");
    }

    #[test]
    fn out_of_range_drops_the_bottom() {
        let s = DvlSettings::default();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let m = measure(&s, &pose(), &Lakebed::Flat { depth: 60.0 }, &mut rng);
        assert_eq!(m.beam_range, [None; 4]);
        assert_eq!(m.velocity_enu, None);
    }

    #[test]
    fn pd0_has_a_valid_checksum_and_layout() {
        let s = DvlSettings::default();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let m = measure(&s, &pose(), &Lakebed::Flat { depth: 10.0 }, &mut rng);
        let b = encode_pd0(&m, 1_780_000_000_000_000, 70_000, &s);
        let n = u16::from_le_bytes([b[2], b[3]]) as usize;
        assert_eq!(b.len(), n + 2);
        let sum = b[..n].iter().fold(0u16, |a, &x| a.wrapping_add(x as u16));
        assert_eq!(sum, u16::from_le_bytes([b[n], b[n + 1]]));
        let bt = u16::from_le_bytes([b[10], b[11]]) as usize;
        assert_eq!(&b[bt..bt + 2], &[0x00, 0x06]);
        let r1 = u16::from_le_bytes([b[bt + 16], b[bt + 17]]);
        assert!((r1 as i32 - 800).abs() <= 10, "{r1}");
        let ve = i16::from_le_bytes([b[bt + 24], b[bt + 25]]);
        assert!(
            (ve + 1500).abs() < 30,
            "bottom moves west relative to us: {ve}"
        );
    }

    #[test]
    fn wrz_sentence_carries_its_crc8() {
        let s = DvlSettings::default();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let m = measure(&s, &pose(), &Lakebed::Flat { depth: 10.0 }, &mut rng);
        let w = String::from_utf8(encode_wrz(&m, 1_780_000_000_000_000, &s)).unwrap();
        let (body, tail) = w.trim_end().split_once('*').unwrap();
        assert_eq!(u8::from_str_radix(tail, 16).unwrap(), crc8(body.as_bytes()));
        let f: Vec<&str> = body.split(',').collect();
        assert_eq!((f[0], f[4]), ("wrz", "y"));
        assert!(
            (f[1].parse::<f64>().unwrap() - 1.5).abs() < 0.03,
            "forward speed {}",
            f[1]
        );
    }
}

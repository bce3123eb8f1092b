//! The simulator's own sidescan forward model (independent of the reconstruction code):
//! Lambertian echo with a Gaussian vertical beam pattern, a seeded smooth reflectivity field,
//! speckle, acoustic shadows by ray casting across track, and the water-column nadir gap.

use rand::Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::lakebed::Lakebed;

use super::scenario::SonarSettings;
use super::vehicle::TruePose;

/// Samples per side in a SportScan record with both channels (400 data bytes, interleaved).
pub const SAMPLES_PER_SIDE: usize = 200;

/// Sub-samples of ground per slant-range sample, so a steep slope still fills its bins.
const OVERSAMPLE: usize = 4;

/// Number of plane waves in the reflectivity field.
const WAVES: usize = 16;

/// A smooth random reflectivity field `R(x, y)` with mean 1, fixed by the seed so every pass
/// over the same patch sees the same bed.
#[derive(Debug, Clone)]
pub struct Reflectivity {
    waves: Vec<([f64; 2], f64)>,
    amp: f64,
}

impl Reflectivity {
    /// A field seeded by `seed`, relative standard deviation `std`, length scale `scale` metres.
    pub fn new(seed: u64, std: f64, scale: f64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EF1_EC71_u64);
        let waves = (0..WAVES)
            .map(|_| {
                let dir: f64 = rng.random_range(0.0..std::f64::consts::TAU);
                // Wavelengths spread around 2π·scale.
                let k = rng.random_range(0.5..1.5) / scale;
                (
                    [k * dir.cos(), k * dir.sin()],
                    rng.random_range(0.0..std::f64::consts::TAU),
                )
            })
            .collect();
        Reflectivity {
            waves,
            // A sum of N unit cosines with random phases has variance N/2.
            amp: std * (2.0 / WAVES as f64).sqrt(),
        }
    }

    /// Reflectivity at `(x, y)` (local m; mean 1).
    pub fn at(&self, x: f64, y: f64) -> f64 {
        let s: f64 = self
            .waves
            .iter()
            .map(|(k, ph)| (k[0] * x + k[1] * y + ph).cos())
            .sum();
        (1.0 + self.amp * s).max(0.05)
    }
}

/// The forward model: one call per ping.
#[derive(Debug, Clone)]
pub struct SonarModel {
    /// The sidescan settings.
    pub settings: SonarSettings,
    reflectivity: Reflectivity,
}

/// One simulated ping: intensities 0–127 per side, nearest sample first.
#[derive(Debug, Clone, PartialEq)]
pub struct SimPing {
    /// Port intensities, nearest sample first.
    pub port: Vec<u8>,
    /// Starboard intensities, nearest sample first.
    pub starboard: Vec<u8>,
}

impl SonarModel {
    /// The model for `settings`, its reflectivity field seeded by `seed`.
    pub fn new(settings: SonarSettings, seed: u64) -> Self {
        let reflectivity =
            Reflectivity::new(seed, settings.reflectivity_std, settings.reflectivity_scale);
        SonarModel {
            settings,
            reflectivity,
        }
    }

    /// Beam pattern Φ(β) for depression angle β (radians).
    pub fn beam(&self, beta: f64) -> f64 {
        let s = &self.settings;
        let d = (beta.to_degrees() - s.beam_tilt) / s.beam_width;
        (-0.5 * d * d).exp()
    }

    /// Noise-free mean intensity per slant-range sample of one side (`side` = +1 starboard,
    /// −1 port), `None` for water column and shadow.
    pub fn echo(&self, pose: &TruePose, bed: &Lakebed, side: f64) -> Vec<Option<f64>> {
        let range = self.settings.range as f64;
        let n = SAMPLES_PER_SIDE;
        let dr = range / n as f64;
        let du = dr / OVERSAMPLE as f64;
        let h = pose.heading.to_radians();
        // Starboard is heading + 90°.
        let (ax, ay) = (side * h.cos(), -side * h.sin());
        let mut sum = vec![0.0; n];
        let mut count = vec![0u32; n];
        let mut min_beta = f64::INFINITY;
        let e = 0.25;
        for m in 0..n * OVERSAMPLE {
            let u = (m as f64 + 0.5) * du;
            let (px, py) = (pose.x + u * ax, pose.y + u * ay);
            let Some(z) = bed.depth(px, py) else { break };
            let hgt = (z - pose.depth).max(0.01);
            let r = u.hypot(hgt);
            if r >= range {
                break;
            }
            // Ray casting in the across-track plane: a point is lit only if its depression
            // angle is below every nearer point's (nothing nearer rises above the ray).
            let beta = hgt.atan2(u);
            if beta > min_beta {
                continue;
            }
            min_beta = beta;
            let grad = |dx: f64, dy: f64| {
                let a = bed.depth(px + dx, py + dy)?;
                let b = bed.depth(px - dx, py - dy)?;
                Some((a - b) / (2.0 * e))
            };
            let gx = grad(e, 0.0).unwrap_or(0.0);
            let gy = grad(0.0, e).unwrap_or(0.0);
            // Upward normal (gx, gy, 1); direction to the sonar (−u·a, h)/r.
            let cos_theta =
                (hgt - u * (gx * ax + gy * ay)) / (r * (1.0 + gx * gx + gy * gy).sqrt());
            let i = self.settings.gain
                * self.beam(beta)
                * self.reflectivity.at(px, py)
                * cos_theta.max(0.0);
            let k = (r / dr) as usize;
            if k < n {
                sum[k] += i;
                count[k] += 1;
            }
        }
        sum.iter()
            .zip(&count)
            .map(|(s, &c)| (c > 0).then(|| s / c as f64))
            .collect()
    }

    /// A ping with speckle and noise, quantised to the record's 7-bit intensities.
    pub fn ping(&self, pose: &TruePose, bed: &Lakebed, rng: &mut ChaCha8Rng) -> SimPing {
        let s = &self.settings;
        let mut side = |sign: f64| -> Vec<u8> {
            self.echo(pose, bed, sign)
                .into_iter()
                .map(|v| {
                    let g: f64 = StandardNormal.sample(rng);
                    let i = match v {
                        Some(i) => i * (1.0 + s.speckle_std * g).max(0.0),
                        None => s.noise_floor * (1.0 + 0.5 * g).max(0.0),
                    };
                    i.round().clamp(0.0, 127.0) as u8
                })
                .collect()
        };
        let port = side(-1.0);
        let starboard = side(1.0);
        SimPing { port, starboard }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(depth: f64) -> TruePose {
        TruePose {
            x: 50.0,
            y: 25.0,
            depth,
            heading: 90.0,
            velocity: [1.5, 0.0, 0.0],
        }
    }

    fn quiet() -> SonarModel {
        let s = SonarSettings {
            reflectivity_std: 0.0,
            speckle_std: 0.0,
            ..SonarSettings::default()
        };
        SonarModel::new(s, 7)
    }

    #[test]
    fn flat_bed_is_lambertian_with_a_nadir_gap() {
        let m = quiet();
        let bed = Lakebed::Flat { depth: 10.0 };
        let p = pose(2.0);
        let echo = m.echo(&p, &bed, 1.0);
        let dr = 30.0 / SAMPLES_PER_SIDE as f64;
        let alt = 8.0;
        for (k, v) in echo.iter().enumerate() {
            let r = (k as f64 + 0.5) * dr;
            if r < alt - dr {
                assert!(v.is_none(), "water column at {r} m has an echo");
            } else if r > alt + dr && r < 29.0 {
                let beta = (alt / r).asin();
                let want = m.settings.gain * m.beam(beta) * beta.sin();
                let got = v.expect("bed is lit");
                assert!(
                    (got - want).abs() < 0.03 * want + 0.5,
                    "r {r}: {got} vs {want}"
                );
            }
        }
        // Port and starboard of a flat bed are mirror images.
        assert_eq!(m.echo(&p, &bed, -1.0), echo);
    }

    #[test]
    fn a_ridge_casts_a_shadow_behind_it() {
        let m = quiet();
        // Ridge along y at x = 60, 4 m high; vehicle at x = 50 heading north looks east to
        // starboard.
        let bed = Lakebed::Ridge {
            depth: 10.0,
            cx: 60.0,
            height: 4.0,
            width: 1.5,
        };
        let mut p = pose(2.0);
        p.heading = 0.0;
        let echo = m.echo(&p, &bed, 1.0);
        let dr = 30.0 / SAMPLES_PER_SIDE as f64;
        // Slant range to the ground just behind the ridge crest (x ≈ 63, depth 10): ~14.3 m,
        // hidden behind the crest at (60, 6).
        let k = (14.3 / dr) as usize;
        assert!(echo[k].is_none(), "expected shadow at {} m", k as f64 * dr);
        // The face towards the sonar is brighter than flat bed at the same range would be.
        let face = (((59.0 - 50.0_f64).powi(2)
            + (10.0 - 2.0 - 4.0 * (-0.5_f64 / 2.25).exp()).powi(2))
        .sqrt()
            / dr) as usize;
        let flat = m.echo(&p, &Lakebed::Flat { depth: 10.0 }, 1.0);
        assert!(echo[face].unwrap() > 1.3 * flat[face].unwrap());
        // Far beyond, the bed is lit again.
        assert!(echo[190].is_some());
    }

    #[test]
    fn speckle_is_seeded() {
        let m = SonarModel::new(SonarSettings::default(), 3);
        let bed = Lakebed::PaperSite;
        let p = pose(2.0);
        let a = m.ping(&p, &bed, &mut ChaCha8Rng::seed_from_u64(1));
        let b = m.ping(&p, &bed, &mut ChaCha8Rng::seed_from_u64(1));
        let c = m.ping(&p, &bed, &mut ChaCha8Rng::seed_from_u64(2));
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_eq!(a.port.len(), SAMPLES_PER_SIDE);
        assert!(a.port.iter().chain(&a.starboard).all(|&v| v <= 127));
    }
}

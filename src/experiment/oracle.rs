//! The oracle arm: the true bed sampled where the sidescan would have seen it, with the
//! reconstruction's own noise model, so a map built from it differs from the sonar arm's only
//! by what shape-from-shading gets wrong.
//!
//! Soundings lie along the dive every `spacing` metres and across each side from the swath's
//! `min` to its `max` ground range every `spacing` metres. A sounding at ground range `r`
//! carries `noise_var = anchor_std² + (noise_growth · r)²` (`[recon]`'s anchor and growth
//! terms, the part of its noise model that does not depend on the image) and its depth is the
//! true depth plus that noise, drawn from a stream seeded by the seed and the dive itself, so
//! the same dive gives the same soundings whatever order the runs fly it in.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::lakebed::Lakebed;
use crate::plan::Dive;
use crate::points::DepthPoint;
use crate::sonar::ReconConfig;

/// How the oracle samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OracleModel {
    /// Ground range `[min, max]` sounded on each side, m.
    pub swath: [f64; 2],
    /// Sounding spacing along and across the dive, m.
    pub spacing: f64,
    /// Noise standard deviation at zero range, m (`[recon] anchor_std`).
    pub anchor_std: f64,
    /// Noise standard deviation growth per metre of ground range (`[recon] noise_growth`).
    pub noise_growth: f64,
}

impl OracleModel {
    /// The oracle for `swath` and `spacing`, its noise terms from `rc`.
    pub fn new(swath: [f64; 2], spacing: f64, rc: &ReconConfig) -> Self {
        OracleModel {
            swath,
            spacing,
            anchor_std: rc.anchor_std,
            noise_growth: rc.noise_growth,
        }
    }

    /// Noise variance of a sounding at ground range `r`, m².
    pub fn noise_var(&self, r: f64) -> f64 {
        self.anchor_std.powi(2) + (self.noise_growth * r).powi(2)
    }
}

/// A seed for one dive: the run's seed mixed with the dive's coordinates.
fn dive_seed(seed: u64, d: &Dive) -> u64 {
    let mut h = seed ^ 0x9E37_79B9_7F4A_7C15;
    for v in d.start.iter().chain(d.end.iter()) {
        h = (h ^ v.to_bits())
            .wrapping_mul(0x0100_0000_01B3)
            .rotate_left(17);
    }
    h
}

/// The oracle's soundings of one dive (points off a gridded bed are skipped).
pub fn points(bed: &Lakebed, model: &OracleModel, d: &Dive, seed: u64) -> Vec<DepthPoint> {
    let mut rng = ChaCha8Rng::seed_from_u64(dive_seed(seed, d));
    let (dx, dy) = (d.end[0] - d.start[0], d.end[1] - d.start[1]);
    let len = dx.hypot(dy);
    if len <= 0.0 {
        return Vec::new();
    }
    let (ux, uy) = (dx / len, dy / len);
    let (lx, ly) = (-uy, ux);
    let along = (len / model.spacing).floor() as usize;
    let [rmin, rmax] = model.swath;
    let across = ((rmax - rmin) / model.spacing).floor() as usize;
    let mut out = Vec::with_capacity((along + 1) * (across + 1) * 2);
    for i in 0..=along {
        let s = i as f64 * model.spacing;
        let (cx, cy) = (d.start[0] + ux * s, d.start[1] + uy * s);
        for side in [-1.0, 1.0] {
            for j in 0..=across {
                let r = rmin + j as f64 * model.spacing;
                let (x, y) = (cx + side * lx * r, cy + side * ly * r);
                let z: f64 = StandardNormal.sample(&mut rng);
                let Some(t) = bed.depth(x, y) else { continue };
                let v = model.noise_var(r);
                out.push(DepthPoint {
                    x,
                    y,
                    depth: t + z * v.sqrt(),
                    noise_var: Some(v),
                    t: None,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn soundings_cover_the_swath_with_the_stated_noise() {
        let bed = Lakebed::Flat { depth: 10.0 };
        let m = OracleModel {
            swath: [2.0, 12.0],
            spacing: 0.5,
            anchor_std: 0.05,
            noise_growth: 0.02,
        };
        let d = Dive::new([0.0, 0.0], [0.0, 40.0]);
        let p = points(&bed, &m, &d, 3);
        assert_eq!(p.len(), 81 * 21 * 2);
        // Across-track distance within the swath on both sides; none in the nadir gap.
        assert!(p
            .iter()
            .all(|q| (2.0 - 1e-9..=12.0 + 1e-9).contains(&q.x.abs())));
        assert!(p.iter().any(|q| q.x < 0.0) && p.iter().any(|q| q.x > 0.0));
        // Standardised residuals have unit variance.
        let z2: f64 = p
            .iter()
            .map(|q| (q.depth - 10.0).powi(2) / q.noise_var.unwrap())
            .sum::<f64>()
            / p.len() as f64;
        assert!((z2 - 1.0).abs() < 0.1, "{z2}");
        // Same dive, same seed: same soundings; another seed: other noise.
        assert_eq!(p, points(&bed, &m, &d, 3));
        assert_ne!(p, points(&bed, &m, &d, 4));
    }
}

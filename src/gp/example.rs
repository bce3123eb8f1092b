//! Sonar-like synthetic surveys: straight tracks, each sampled densely across a swath, with
//! unsurveyed gaps between tracks and seeded noise. The built-in example of `bathyplan map`
//! and the data of the tests and benchmarks.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::lakebed::Lakebed;
use crate::points::DepthPoint;

/// One straight survey line from `start` to `end`.
pub type Line = ((f64, f64), (f64, f64));

/// How a sidescan-like sensor samples the bed along a track.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampling {
    /// Swath half-width either side of the track, metres.
    pub half_width: f64,
    /// Distance between pings along the track, metres.
    pub ping_spacing: f64,
    /// Distance between depth samples across the swath, metres.
    pub sample_spacing: f64,
    /// Standard deviation of the depth noise, metres.
    pub noise_std: f64,
}

/// Sample `bed` along `tracks`; each point is jittered by up to a quarter sample spacing so
/// no two coincide. Points off a gridded bed are skipped.
pub fn sonar_points(
    bed: &Lakebed,
    tracks: &[Line],
    swath: &Sampling,
    seed: u64,
) -> Vec<DepthPoint> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, swath.noise_std.max(0.0)).expect("finite noise");
    let mut out = Vec::new();
    let across = (swath.half_width / swath.sample_spacing).floor() as i64;
    for &((x0, y0), (x1, y1)) in tracks {
        let len = ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
        if len == 0.0 {
            continue;
        }
        let (ux, uy) = ((x1 - x0) / len, (y1 - y0) / len);
        let pings = (len / swath.ping_spacing).floor() as i64;
        for p in 0..=pings {
            let s = p as f64 * swath.ping_spacing;
            for c in -across..=across {
                let t = c as f64 * swath.sample_spacing;
                let j = swath.sample_spacing * 0.25;
                let x = x0 + ux * s - uy * t + rng.random_range(-j..=j);
                let y = y0 + uy * s + ux * t + rng.random_range(-j..=j);
                if let Some(d) = bed.depth(x, y) {
                    out.push(DepthPoint::new(x, y, d + noise.sample(&mut rng)));
                }
            }
        }
    }
    out
}

/// The built-in example: the paper-like site (100 m × 50 m), three east–west tracks at
/// y = 8, 25 and 42 m with 12 m swaths (4–5 m unsurveyed gaps between them), pings every
/// 0.5 m, samples every 0.5 m, 5 cm noise: about 15,000 points.
pub fn example_points(seed: u64) -> Vec<DepthPoint> {
    let tracks: Vec<Line> = [8.0, 25.0, 42.0]
        .iter()
        .map(|&y| ((0.0, y), (100.0, y)))
        .collect();
    let swath = Sampling {
        half_width: 6.0,
        ping_spacing: 0.5,
        sample_spacing: 0.5,
        noise_std: 0.05,
    };
    sonar_points(&Lakebed::PaperSite, &tracks, &swath, seed)
}

/// 150 scattered points of a smooth surface over 30 m × 20 m, for tests that compare an
/// approximation with the exact GP; with `mixed_noise` every third point carries its own noise
/// (0.01 m²) instead of the model's.
#[cfg(test)]
pub(crate) fn scattered(mixed_noise: bool) -> super::TrainingSet {
    let mut t = super::TrainingSet::default();
    for i in 0..150 {
        let x = (i as f64 * 7.31) % 30.0;
        let y = (i as f64 * 3.17) % 20.0;
        let own = mixed_noise && i % 3 == 0;
        let (scale, fixed) = if own { (0.0, 0.01) } else { (1.0, 0.0) };
        t.push([x, y, 0.0], 8.0 + (x / 6.0).sin() + 0.1 * y, scale, fixed);
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn example_has_swaths_and_gaps_and_is_seeded() {
        let p = example_points(1);
        assert!((14_000..17_000).contains(&p.len()), "{}", p.len());
        assert!(
            !p.iter().any(|q| (15.0..18.0).contains(&q.y)),
            "a gap between tracks"
        );
        assert!(p
            .iter()
            .all(|q| (q.depth - Lakebed::PaperSite.depth(q.x, q.y).unwrap()).abs() < 0.4));
        assert_eq!(p, example_points(1));
        assert_ne!(p, example_points(2));
    }
}

//! Bin summaries that keep the local shape of dense data, and the GP conditioned on them.
//!
//! Why (issue 13, measured over the 16-case local-vs-exact grid of `tests/it/map.rs`): a bin
//! entered as one point at its centroid with noise `σn²/count` throws away what its points say
//! about the slope, and treats the bin average as a point value. With σn ≪ σf that is not a
//! small loss: the *exact* GP on bins of ¼ ℓ (all of them, no neighbourhoods) is already
//! 1.20× the exact variance and 0.76 σn off in mean where gaps are wider than ℓ, so no choice
//! of neighbours over such bins can meet the 1.10× / 0.3 σn. Each bin here gives
//! instead
//! - its mean depth, observed as the *average of the latent surface over the bin's points*
//!   (the squared-exponential kernel smoothed by the points' spread, a Gaussian
//!   approximation: `ℓ² → ℓ² + s²` per axis with the amplitude factor that keeps it a
//!   covariance), and
//! - when its points span both axes, the least-squares slopes of depth on position, observed
//!   as the gradient of that smoothed surface, noise `σ̄² (Σ δδᵀ)⁻¹`;
//! - a bin of fewer than [`MIN_SUMMARY`] points enters as its points (a summary would save
//!   nothing and lose their layout).
//!
//! On the grid at bins of ¼ ℓ the exact GP on these summaries is within 1.000–1.009× of the
//! exact total variance and 0.14 σn in mean in all 16 cases (centroid bins: 1.20×, 0.76 σn),
//! at three observations per full bin. Slopes *without* the smoothing undercut the exact
//! variance (0.965×); with it every summary is a linear functional of the same GP, so
//! conditioning on them can only lose information against the raw points and the variance
//! stays at or above the exact one (up to the Gaussian approximation of the bin shape).
//! Coarser summaries do not hold up: at ½ ℓ 1.13× and 0.94 σn.
//!
//! Not yet used by [`super::DepthMap`]: per tile, the summaries within the 3 ℓ that the wide
//! gaps need number about 400–1,400 on dense surveys, against the 100 observations the map's
//! per-tile solve affords (measured; see the issue 13 notes).

use std::collections::BTreeMap;

use super::dense;
use super::hyper::Hyper;
use super::GpError;
use crate::points::DepthPoint;

/// Bins with fewer points than this enter the GP point by point.
pub const MIN_SUMMARY: usize = 4;

/// Which linear functional of the latent surface an observation sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Functional {
    /// The surface averaged over the observation's spread.
    Mean,
    /// The derivative of that average along axis 0 (x) or 1 (y).
    Slope(usize),
}

/// One observation: a functional of the surface around `centre`, smoothed by the points'
/// variance `spread` (m², per axis; zero for a point).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SummaryObs {
    /// Centre, m.
    pub centre: [f64; 2],
    /// Spread: variance of the points' positions per axis, m² (zero for a point).
    pub spread: [f64; 2],
    /// Which functional of the surface it sees.
    pub functional: Functional,
}

/// Observations, their values (depths or slopes) and their noise covariance: block-diagonal,
/// one entry `(i, j, scale of σn², fixed)` per non-zero element (both triangles).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Summaries {
    /// The observations.
    pub obs: Vec<SummaryObs>,
    /// Their values: depths (m) or slopes (m per m).
    pub values: Vec<f64>,
    /// Noise covariance entries `(i, j, scale of σn², fixed m²)`, both triangles.
    pub noise: Vec<(usize, usize, f64, f64)>,
    /// Mean of all the points' depths (the constant prior mean).
    pub mean_depth: f64,
    /// Points summarised.
    pub points: usize,
}

impl Summaries {
    /// Number of observations.
    pub fn len(&self) -> usize {
        self.obs.len()
    }

    /// Whether there is no observation.
    pub fn is_empty(&self) -> bool {
        self.obs.is_empty()
    }
}

/// Summarise `points` in square bins of side `bin` metres (see the module doc). Points with
/// a non-finite coordinate, depth or noise variance are an error.
pub fn summarise(points: &[DepthPoint], bin: f64) -> Result<Summaries, GpError> {
    if !(bin.is_finite() && bin > 0.0) {
        return Err(GpError::Invalid(format!(
            "bin size {bin}: must be positive"
        )));
    }
    let mut bins: BTreeMap<(i64, i64), Vec<&DepthPoint>> = BTreeMap::new();
    for p in points {
        if !p.is_usable() {
            return Err(GpError::NonFinite("depth point"));
        }
        let key = ((p.x / bin).floor() as i64, (p.y / bin).floor() as i64);
        bins.entry(key).or_default().push(p);
    }
    let mut s = Summaries {
        points: points.len(),
        mean_depth: points.iter().map(|p| p.depth).sum::<f64>() / points.len().max(1) as f64,
        ..Summaries::default()
    };
    // A point's noise as (scale of σn², fixed variance).
    let noise = |p: &DepthPoint| p.noise_var.map_or((1.0, 0.0), |v| (0.0, v));
    for pts in bins.values() {
        if pts.len() < MIN_SUMMARY {
            for p in pts {
                let (a, f) = noise(p);
                let i = s.obs.len();
                s.obs.push(SummaryObs {
                    centre: [p.x, p.y],
                    spread: [0.0; 2],
                    functional: Functional::Mean,
                });
                s.values.push(p.depth);
                s.noise.push((i, i, a, f));
            }
            continue;
        }
        let n = pts.len() as f64;
        let (cx, cy, cz) = pts.iter().fold((0.0, 0.0, 0.0), |(a, b, c), p| {
            (a + p.x / n, b + p.y / n, c + p.depth / n)
        });
        let (mut sxx, mut syy, mut sxy, mut sxz, mut syz) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let (mut ns, mut nf) = (0.0, 0.0);
        for p in pts {
            let (dx, dy, dz) = (p.x - cx, p.y - cy, p.depth - cz);
            sxx += dx * dx;
            syy += dy * dy;
            sxy += dx * dy;
            sxz += dx * dz;
            syz += dy * dz;
            let (a, f) = noise(p);
            ns += a;
            nf += f;
        }
        let spread = [sxx / n, syy / n];
        let i = s.obs.len();
        s.obs.push(SummaryObs {
            centre: [cx, cy],
            spread,
            functional: Functional::Mean,
        });
        s.values.push(cz);
        // The mean of independent observations: the sum of their variances over n².
        s.noise.push((i, i, ns / (n * n), nf / (n * n)));
        let det = sxx * syy - sxy * sxy;
        if det <= 1e-6 * (sxx + syy).powi(2) {
            continue; // points (nearly) on a line: no two slopes to speak of
        }
        // Least squares z = z̄ + g·δ: g = (Σδδᵀ)⁻¹ Σδz, Cov g = σ̄² (Σδδᵀ)⁻¹ with σ̄² the
        // points' mean noise variance (independent of the mean, as δ is centred).
        let inv = [syy / det, -sxy / det, sxx / det];
        s.obs.push(SummaryObs {
            centre: [cx, cy],
            spread,
            functional: Functional::Slope(0),
        });
        s.values.push(inv[0] * sxz + inv[1] * syz);
        s.obs.push(SummaryObs {
            centre: [cx, cy],
            spread,
            functional: Functional::Slope(1),
        });
        s.values.push(inv[1] * sxz + inv[2] * syz);
        let (a, f) = (ns / n, nf / n);
        for (r, c, v) in [
            (1, 1, inv[0]),
            (1, 2, inv[1]),
            (2, 1, inv[1]),
            (2, 2, inv[2]),
        ] {
            s.noise.push((i + r, i + c, a * v, f * v));
        }
    }
    Ok(s)
}

/// Prior covariance of two observations under the plain SE kernel (`σf²`, `ℓ = [ℓx, ℓy]`):
/// the kernel smoothed by both spreads, and its derivatives for slopes.
pub fn covariance(a: &SummaryObs, b: &SummaryObs, signal_var: f64, ls: [f64; 2]) -> f64 {
    let d = [a.centre[0] - b.centre[0], a.centre[1] - b.centre[1]];
    let mut big = [0.0; 2];
    let (mut amp, mut e) = (signal_var, 0.0);
    for i in 0..2 {
        let l2 = ls[i] * ls[i];
        big[i] = l2 + a.spread[i] + b.spread[i];
        amp *= (l2 / big[i]).sqrt();
        e += d[i] * d[i] / big[i];
    }
    let k = amp * (-0.5 * e).exp();
    match (a.functional, b.functional) {
        (Functional::Mean, Functional::Mean) => k,
        // ∂/∂b_j of k(a − b).
        (Functional::Mean, Functional::Slope(j)) => k * d[j] / big[j],
        (Functional::Slope(i), Functional::Mean) => -k * d[i] / big[i],
        (Functional::Slope(i), Functional::Slope(j)) => {
            let delta = if i == j { 1.0 / big[i] } else { 0.0 };
            k * (delta - d[i] * d[j] / (big[i] * big[j]))
        }
    }
}

/// The GP conditioned on bin summaries (dense Cholesky; a reference and a building block).
pub struct SummaryGp {
    signal_var: f64,
    ls: [f64; 2],
    obs: Vec<SummaryObs>,
    prior_mean: f64,
    l: Vec<f64>,
    alpha: Vec<f64>,
    threads: usize,
}

impl SummaryGp {
    /// Condition on `s` under plain (two length-scale) hyperparameters; prior mean = the
    /// points' mean depth.
    pub fn fit(hyper: &Hyper, s: &Summaries) -> Result<Self, GpError> {
        hyper.validate().map_err(GpError::Invalid)?;
        if hyper.dim() != 2 {
            return Err(GpError::Invalid(
                "bin summaries need two length scales".into(),
            ));
        }
        if s.is_empty() {
            return Err(GpError::NoData);
        }
        let (sf2, sn2) = (hyper.signal_std.powi(2), hyper.noise_std.powi(2));
        let ls = [hyper.length_scales[0], hyper.length_scales[1]];
        let n = s.len();
        let threads = if n < 256 { 1 } else { dense::default_threads() };
        let mut l = vec![0.0; n * n];
        for j in 0..n {
            for i in j..n {
                l[j * n + i] = covariance(&s.obs[i], &s.obs[j], sf2, ls);
            }
        }
        for &(i, j, a, f) in &s.noise {
            if i >= j {
                l[j * n + i] += sn2 * a + f;
            }
        }
        if !dense::cholesky(&mut l, n, threads) {
            return Err(GpError::NotPositiveDefinite(0.0));
        }
        for j in 0..n {
            l[j * n..j * n + j].iter_mut().for_each(|v| *v = 0.0);
        }
        let prior_mean = s.mean_depth;
        let mut alpha: Vec<f64> = s
            .values
            .iter()
            .zip(&s.obs)
            .map(|(v, o)| match o.functional {
                Functional::Mean => v - prior_mean,
                Functional::Slope(_) => *v,
            })
            .collect();
        dense::solve_lower(&l, n, &mut alpha, 1);
        Ok(SummaryGp {
            signal_var: sf2,
            ls,
            obs: s.obs.clone(),
            prior_mean,
            l,
            alpha,
            threads,
        })
    }

    /// Posterior mean depth and latent variance at the points `queries`.
    pub fn predict(&self, queries: &[[f64; 2]]) -> (Vec<f64>, Vec<f64>) {
        let n = self.obs.len();
        let mut ks = vec![0.0; n * queries.len()];
        for (col, q) in ks.chunks_exact_mut(n).zip(queries) {
            let qo = SummaryObs {
                centre: *q,
                spread: [0.0; 2],
                functional: Functional::Mean,
            };
            for (c, o) in col.iter_mut().zip(&self.obs) {
                *c = covariance(o, &qo, self.signal_var, self.ls);
            }
        }
        dense::solve_lower(&self.l, n, &mut ks, self.threads);
        ks.chunks_exact(n)
            .map(|v| {
                let mu: f64 = v.iter().zip(&self.alpha).map(|(a, b)| a * b).sum();
                let red: f64 = v.iter().map(|x| x * x).sum();
                (self.prior_mean + mu, (self.signal_var - red).max(0.0))
            })
            .unzip()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::{ExactGp, TrainingSet};

    #[test]
    fn slope_covariances_are_derivatives_of_the_smoothed_kernel() {
        let (sf2, ls) = (2.0, [3.0, 5.0]);
        let a = SummaryObs {
            centre: [1.0, 2.0],
            spread: [0.3, 0.1],
            functional: Functional::Mean,
        };
        let at = |c: [f64; 2], f| SummaryObs {
            centre: c,
            spread: [0.2, 0.4],
            functional: f,
        };
        let b = [2.5, -1.0];
        let h = 1e-5;
        for j in 0..2 {
            let (mut bp, mut bm) = (b, b);
            bp[j] += h;
            bm[j] -= h;
            let fd = (covariance(&a, &at(bp, Functional::Mean), sf2, ls)
                - covariance(&a, &at(bm, Functional::Mean), sf2, ls))
                / (2.0 * h);
            let got = covariance(&a, &at(b, Functional::Slope(j)), sf2, ls);
            assert!((got - fd).abs() < 1e-8, "{j}: {got} vs {fd}");
            for i in 0..2 {
                let mut ap = at(b, Functional::Slope(i));
                let mut am = ap;
                ap.centre = [a.centre[0], a.centre[1]];
                am.centre = ap.centre;
                ap.centre[i] += h;
                am.centre[i] -= h;
                ap.spread = a.spread;
                am.spread = a.spread;
                ap.functional = Functional::Mean;
                am.functional = Functional::Mean;
                let s = at(b, Functional::Slope(j));
                let fd2 = (covariance(&ap, &s, sf2, ls) - covariance(&am, &s, sf2, ls)) / (2.0 * h);
                let mut ai = a;
                ai.functional = Functional::Slope(i);
                let got2 = covariance(&ai, &s, sf2, ls);
                assert!((got2 - fd2).abs() < 1e-7, "{i}{j}: {got2} vs {fd2}");
            }
        }
        // A point (no spread) against a point: the plain kernel.
        let p = |c| SummaryObs {
            centre: c,
            spread: [0.0; 2],
            functional: Functional::Mean,
        };
        let want = sf2 * (-0.5 * ((1.5f64 / 3.0).powi(2) + (3.0f64 / 5.0).powi(2))).exp();
        assert!((covariance(&p([1.0, 2.0]), &p([2.5, -1.0]), sf2, ls) - want).abs() < 1e-14);
    }

    #[test]
    fn sparse_bins_are_their_points_and_dense_bins_recover_a_plane() {
        // A plane sampled densely in one bin and once in another.
        let mut pts = Vec::new();
        for i in 0..5 {
            for j in 0..5 {
                let (x, y) = (0.1 + 0.2 * i as f64, 0.15 + 0.18 * j as f64);
                pts.push(DepthPoint::new(x, y, 10.0 + 0.5 * x - 0.25 * y));
            }
        }
        pts.push(DepthPoint::new(3.3, 0.5, 7.0));
        let s = summarise(&pts, 1.0).unwrap();
        assert_eq!(s.len(), 4, "mean + two slopes, then the lone point");
        assert!((s.values[1] - 0.5).abs() < 1e-12 && (s.values[2] + 0.25).abs() < 1e-12);
        assert_eq!(s.obs[3].spread, [0.0; 2]);
        assert_eq!(s.values[3], 7.0);
        // Noise of the mean: σn²/25.
        assert_eq!(s.noise[0], (0, 0, 1.0 / 25.0, 0.0));
        let mut bad = pts.clone();
        bad[3].depth = f64::NAN;
        assert!(summarise(&bad, 1.0).is_err());
        assert!(summarise(&pts, 0.0).is_err());
    }

    #[test]
    fn without_merged_bins_it_is_the_exact_gp() {
        // Every bin below MIN_SUMMARY points: the observations are the points.
        let pts: Vec<DepthPoint> = (0..60)
            .map(|i| {
                let (x, y) = ((i as f64 * 7.31) % 30.0, (i as f64 * 3.17) % 20.0);
                DepthPoint::new(x, y, 8.0 + (x / 6.0).sin() + 0.1 * y)
            })
            .collect();
        let h = Hyper::new(1.1, 0.2, vec![5.0, 3.0]);
        let s = summarise(&pts, 0.5).unwrap();
        assert_eq!(s.len(), 60);
        let q: Vec<[f64; 2]> = (0..20).map(|j| [j as f64 * 1.4, 9.0]).collect();
        let (m, v) = SummaryGp::fit(&h, &s).unwrap().predict(&q);
        let q3: Vec<[f64; 3]> = q.iter().map(|p| [p[0], p[1], 0.0]).collect();
        let (me, ve) = ExactGp::fit(&h, &TrainingSet::from_points(&pts))
            .unwrap()
            .predict(&q3);
        for j in 0..q.len() {
            assert!(
                (m[j] - me[j]).abs() < 1e-8 && (v[j] - ve[j]).abs() < 1e-8,
                "{j}"
            );
        }
    }
}

//! A GP through inducing values on a regular grid (the DTC / variational predictive), on raw
//! points: the lead issue 13's local-vs-exact grid points to.
//!
//! Why (measured over the 16 cases of `tests/it/map.rs`, fixed hyperparameters): the map's
//! per-tile solves fall short because the exact GP on dense, low-noise sonar data conditions
//! each cell on ~1,000 observations (`gp::summary` measures it). Inducing values on a grid of
//! ½ ℓ per axis, extended 1 ℓ beyond the map, carry that information at a fixed cost per area:
//! r 1.0000, top-10 % overlap ≥ 0.99, total variance 1.000–1.002× of exact, mean RMSE
//! ≤ 0.001 σn in every case, from 209–720 inducing values (at ⅓ ℓ without the margin the
//! same; at ½ ℓ *without* it, up to 1.94× at the map's edges). The squared-exponential
//! spectrum falls as `exp(-(ωℓ)²/2)`, so a grid at ½ ℓ (Nyquist ωℓ = 2π) loses only
//! components of relative weight ~1e-9.
//!
//! With `w ~ N(0, Kuu⁻¹)` and `f(x) = k(x, u)·w`, the posterior precision of `w` is
//! `A = Kuu + Kuf Λ⁻¹ Kfu`; then `mean = μ + k*ᵀ A⁻¹ Kuf Λ⁻¹ (y − μ)` and
//! `var = k** − k*ᵀ Kuu⁻¹ k* + k*ᵀ A⁻¹ k*`. This module is dense (`O(M³)`, `O(M n)` memory):
//! a reference and a building block. `A` is effectively sparse (each point touches the
//! inducing values within a few ℓ), which is what a map-scale solver would exploit.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use super::data::TrainingSet;
use super::hyper::Hyper;
use super::GpError;

/// Refuse inducing grids larger than this (dense `M × M` factorisations).
pub const MAX_INDUCING: usize = 12_000;

/// The inducing-point GP over a rectangle, plain (two length-scale) kernel.
pub struct InducingGp {
    signal_var: f64,
    inv_ls: [f64; 2],
    u: Vec<[f64; 2]>,
    prior_mean: f64,
    luu: Cholesky<f64, Dyn>,
    la: Cholesky<f64, Dyn>,
    /// `A⁻¹ Kuf Λ⁻¹ (y − μ)`.
    weights: DVector<f64>,
}

impl InducingGp {
    /// Condition on `data` with inducing values every `spacing` length scales per axis over
    /// `bounds = (xmin, ymin, xmax, ymax)` grown by `margin` length scales; prior mean = the
    /// mean of the depths.
    pub fn fit(
        hyper: &Hyper,
        data: &TrainingSet,
        bounds: (f64, f64, f64, f64),
        spacing: f64,
        margin: f64,
    ) -> Result<Self, GpError> {
        hyper.validate().map_err(GpError::Invalid)?;
        data.validate()?;
        if hyper.dim() != 2 {
            return Err(GpError::Invalid(
                "inducing grid needs two length scales".into(),
            ));
        }
        if data.is_empty() {
            return Err(GpError::NoData);
        }
        if !(spacing.is_finite() && spacing > 0.0 && margin.is_finite() && margin >= 0.0) {
            return Err(GpError::Invalid(format!(
                "inducing spacing {spacing} and margin {margin}: need spacing > 0, margin ≥ 0"
            )));
        }
        let (x0, y0, x1, y1) = bounds;
        if !(x0.is_finite() && y0.is_finite() && x1 > x0 && y1 > y0 && x1.is_finite()) {
            return Err(GpError::Invalid(
                "inducing bounds must be finite, min < max".into(),
            ));
        }
        let ls = [hyper.length_scales[0], hyper.length_scales[1]];
        let axis = |lo: f64, hi: f64, l: f64| -> Vec<f64> {
            let (lo, hi, h) = (lo - margin * l, hi + margin * l, spacing * l);
            let n = ((hi - lo) / h).ceil().max(1.0) as usize;
            // Centred on the range, so the grid is symmetric about it.
            let start = 0.5 * (lo + hi) - 0.5 * (n - 1) as f64 * h;
            (0..n).map(|i| start + i as f64 * h).collect()
        };
        let (ax, ay) = (axis(x0, x1, ls[0]), axis(y0, y1, ls[1]));
        if ax.len().saturating_mul(ay.len()) > MAX_INDUCING {
            return Err(GpError::Invalid(format!(
                "{} × {} inducing values: more than {MAX_INDUCING}",
                ax.len(),
                ay.len()
            )));
        }
        let u: Vec<[f64; 2]> = ay
            .iter()
            .flat_map(|&y| ax.iter().map(move |&x| [x, y]))
            .collect();
        let signal_var = hyper.signal_std.powi(2);
        let inv_ls = [1.0 / ls[0], 1.0 / ls[1]];
        let k = |a: [f64; 2], b: &[f64; 3]| {
            let dx = (a[0] - b[0]) * inv_ls[0];
            let dy = (a[1] - b[1]) * inv_ls[1];
            signal_var * (-0.5 * (dx * dx + dy * dy)).exp()
        };
        let (m, n) = (u.len(), data.len());
        // Kuu on a grid finer than ℓ is numerically singular: a jitter far below σn² keeps it
        // factorisable without showing in the result.
        let jitter = 1e-8 * signal_var;
        let kuu = DMatrix::from_fn(m, m, |i, j| {
            k(u[i], &[u[j][0], u[j][1], 0.0]) + if i == j { jitter } else { 0.0 }
        });
        let prior_mean = data.mean_depth();
        // W = Kuf Λ^{-1/2}, so that Kuf Λ⁻¹ Kfu = W Wᵀ.
        let mut w = DMatrix::<f64>::zeros(m, n);
        let mut r = DVector::<f64>::zeros(n);
        for j in 0..n {
            let s = 1.0 / data.noise_var(j, hyper.noise_std).sqrt();
            if !s.is_finite() {
                return Err(GpError::Invalid(format!("observation {j}: zero noise")));
            }
            for (i, ui) in u.iter().enumerate() {
                w[(i, j)] = k(*ui, &data.inputs[j]) * s;
            }
            r[j] = (data.depths[j] - prior_mean) * s;
        }
        let a = &kuu + &w * w.transpose();
        let luu = Cholesky::new(kuu).ok_or(GpError::NotPositiveDefinite(jitter))?;
        let la = Cholesky::new(a).ok_or(GpError::NotPositiveDefinite(jitter))?;
        let weights = la.solve(&(&w * r));
        tracing::debug!(inducing = m, points = n, "inducing GP fitted");
        Ok(InducingGp {
            signal_var,
            inv_ls,
            u,
            prior_mean,
            luu,
            la,
            weights,
        })
    }

    /// Number of inducing values.
    pub fn inducing(&self) -> usize {
        self.u.len()
    }

    /// Posterior mean depth and latent variance at `queries`.
    pub fn predict(&self, queries: &[[f64; 2]]) -> (Vec<f64>, Vec<f64>) {
        let m = self.u.len();
        let (mut mean, mut var) = (Vec::new(), Vec::new());
        for chunk in queries.chunks(256) {
            let ks = DMatrix::from_fn(m, chunk.len(), |i, j| {
                let dx = (self.u[i][0] - chunk[j][0]) * self.inv_ls[0];
                let dy = (self.u[i][1] - chunk[j][1]) * self.inv_ls[1];
                self.signal_var * (-0.5 * (dx * dx + dy * dy)).exp()
            });
            // Unchecked: a successful Cholesky's factor has a positive diagonal.
            let v1 = self.luu.l().solve_lower_triangular_unchecked(&ks);
            let v2 = self.la.l().solve_lower_triangular_unchecked(&ks);
            for j in 0..chunk.len() {
                mean.push(self.prior_mean + ks.column(j).dot(&self.weights));
                let v = self.signal_var - v1.column(j).norm_squared() + v2.column(j).norm_squared();
                var.push(v.max(0.0));
            }
        }
        (mean, var)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::ExactGp;

    fn data() -> TrainingSet {
        let mut t = TrainingSet::default();
        for i in 0..150 {
            let x = (i as f64 * 7.31) % 30.0;
            let y = (i as f64 * 3.17) % 20.0;
            t.push([x, y, 0.0], 8.0 + (x / 6.0).sin() + 0.1 * y, 1.0, 0.0);
        }
        t
    }

    #[test]
    fn a_fine_grid_reproduces_the_exact_gp() {
        let (d, h) = (data(), Hyper::new(1.1, 0.05, vec![5.0, 4.0]));
        let gp = InducingGp::fit(&h, &d, (0.0, 0.0, 30.0, 20.0), 0.5, 1.0).unwrap();
        let q: Vec<[f64; 2]> = (0..40)
            .map(|j| [j as f64 * 0.8 - 1.0, 10.0 + (j as f64).sin() * 9.0])
            .collect();
        let (m, v) = gp.predict(&q);
        let q3: Vec<[f64; 3]> = q.iter().map(|p| [p[0], p[1], 0.0]).collect();
        let (me, ve) = ExactGp::fit(&h, &d).unwrap().predict(&q3);
        for j in 0..q.len() {
            assert!(
                (m[j] - me[j]).abs() < 1e-3,
                "mean {j}: {} vs {}",
                m[j],
                me[j]
            );
            assert!(
                (v[j] - ve[j]).abs() < 1e-4,
                "variance {j}: {} vs {}",
                v[j],
                ve[j]
            );
        }
    }

    #[test]
    fn bad_settings_are_errors() {
        let (d, h) = (data(), Hyper::new(1.1, 0.05, vec![5.0, 4.0]));
        let b = (0.0, 0.0, 30.0, 20.0);
        assert!(InducingGp::fit(&h, &d, b, 0.0, 1.0).is_err());
        assert!(InducingGp::fit(&h, &d, b, 0.5, -1.0).is_err());
        assert!(InducingGp::fit(&h, &d, (5.0, 0.0, 1.0, 2.0), 0.5, 1.0).is_err());
        assert!(InducingGp::fit(&h, &d, b, 1e-3, 1.0).is_err(), "too many");
        let h3 = Hyper::new(1.1, 0.05, vec![5.0, 4.0, 1.0]);
        assert!(InducingGp::fit(&h3, &d, b, 0.5, 1.0).is_err());
        assert!(InducingGp::fit(&h, &TrainingSet::default(), b, 0.5, 1.0).is_err());
    }
}

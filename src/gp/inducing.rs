//! A GP through inducing values on a regular grid (the DTC / variational predictive), on raw
//! points: the dense reference that led to the map's inducing grid (`gp::gridgp`, which
//! writes the kernel as a sum over the nodes instead, so it needs no `Kuu⁻¹`).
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
//! `var = k** − k*ᵀ Kuu⁻¹ k* + k*ᵀ A⁻¹ k*`. `A` mixes σn⁻²-sized and jitter-sized directions,
//! so it is factorised whitened, `A = Luu (I + Luu⁻¹ C Luu⁻ᵀ) Luuᵀ`. The data term
//! `C = Kuf Λ⁻¹ Kfu` is accumulated exactly through the half-spacing grid of midpoints (see
//! `fit`), `O(n · M)` rather than `O(n · M²)`. Dense otherwise (`O(M³)` time, `O(M²)` memory):
//! a reference and a building block. `A` is effectively sparse (each point touches the
//! inducing values within a few ℓ), which is what a map-scale solver would exploit.

use super::data::TrainingSet;
use super::dense;
use super::hyper::Hyper;
use super::GpError;

/// Refuse inducing grids larger than this (dense `M × M` factorisations).
pub const MAX_INDUCING: usize = 6_000;

/// The inducing-point GP over a rectangle, plain (two length-scale) kernel.
pub struct InducingGp {
    signal_var: f64,
    inv_ls: [f64; 2],
    ax: Vec<f64>,
    ay: Vec<f64>,
    prior_mean: f64,
    /// Column-major lower Cholesky factors of `Kuu` and of the whitened
    /// `B = I + Luu⁻¹ Kuf Λ⁻¹ Kfu Luu⁻ᵀ` (`M × M`, index `j·nx + i` for inducing value
    /// `(ax[i], ay[j])`).
    luu: Vec<f64>,
    lb: Vec<f64>,
    /// `B⁻¹ Luu⁻¹ Kuf Λ⁻¹ (y − μ)`.
    weights: Vec<f64>,
    threads: usize,
}

/// `exp(-½ ((v − g_s)/ℓ)² · scale)` for every node `g_s` of `grid`.
fn gauss_row(grid: &[f64], v: f64, inv_l: f64, scale: f64, out: &mut Vec<f64>) {
    out.clear();
    out.extend(grid.iter().map(|&g| {
        let d = (v - g) * inv_l;
        (-0.5 * scale * d * d).exp()
    }));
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
            let n = ((hi - lo) / h).ceil().clamp(1.0, 1e9) as usize;
            // Centred on the range, so the grid is symmetric about it.
            let start = 0.5 * (lo + hi) - 0.5 * (n - 1) as f64 * h;
            (0..n).map(|i| start + i as f64 * h).collect()
        };
        let (ax, ay) = (axis(x0, x1, ls[0]), axis(y0, y1, ls[1]));
        let (nx, ny) = (ax.len(), ay.len());
        if nx.saturating_mul(ny) > MAX_INDUCING {
            return Err(GpError::Invalid(format!(
                "{nx} × {ny} inducing values: more than {MAX_INDUCING}"
            )));
        }
        let m = nx * ny;
        let sf2 = hyper.signal_std.powi(2);
        let inv_ls = [1.0 / ls[0], 1.0 / ls[1]];
        let prior_mean = data.mean_depth();
        // The data enter only through Kuf Λ⁻¹ Kfu and Kuf Λ⁻¹ (y − μ). For one point x,
        // k(u_a, x)·k(u_b, x) = σf⁴ · exp(-|u_a − u_b|²/4ℓ²) · exp(-|x − (u_a + u_b)/2|²/ℓ²):
        // the midpoints lie on the half-spacing grid, so both sums are separable sums over
        // the points, `O(n · (nx + ny) + n · nx · ny)`, exact (no truncation).
        let half = |a: &[f64]| -> Vec<f64> {
            (0..2 * a.len() - 1)
                .map(|s| 0.5 * (a[s / 2] + a[s.div_ceil(2)]))
                .collect()
        };
        let (hx, hy) = (half(&ax), half(&ay));
        let (mut dens, mut rhs) = (vec![0.0; hx.len() * hy.len()], vec![0.0; m]);
        let (mut ex, mut ey, mut fx, mut fy) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for j in 0..data.len() {
            let w = 1.0 / data.noise_var(j, hyper.noise_std);
            if !w.is_finite() {
                return Err(GpError::Invalid(format!("observation {j}: zero noise")));
            }
            let p = &data.inputs[j];
            gauss_row(&hx, p[0], inv_ls[0], 2.0, &mut ex);
            gauss_row(&hy, p[1], inv_ls[1], 2.0, &mut ey);
            for (row, &e) in dens.chunks_exact_mut(hx.len()).zip(&ey) {
                let c = w * e;
                row.iter_mut().zip(&ex).for_each(|(d, &v)| *d += c * v);
            }
            gauss_row(&ax, p[0], inv_ls[0], 1.0, &mut fx);
            gauss_row(&ay, p[1], inv_ls[1], 1.0, &mut fy);
            let r = w * (data.depths[j] - prior_mean) * sf2;
            for (row, &e) in rhs.chunks_exact_mut(nx).zip(&fy) {
                let c = r * e;
                row.iter_mut().zip(&fx).for_each(|(d, &v)| *d += c * v);
            }
        }
        // The data term C = Kuf Λ⁻¹ Kfu, full storage (symmetric).
        let mut c = vec![0.0; m * m];
        for bb in 0..m {
            let (ib, jb) = (bb % nx, bb / nx);
            for a in 0..m {
                let (ia, ja) = (a % nx, a / nx);
                let dx = (ax[ia] - ax[ib]) * inv_ls[0];
                let dy = (ay[ja] - ay[jb]) * inv_ls[1];
                let d = dens[(ja + jb) * hx.len() + ia + ib];
                c[bb * m + a] = sf2 * sf2 * (-0.25 * (dx * dx + dy * dy)).exp() * d;
            }
        }
        let threads = if m < 256 { 1 } else { dense::default_threads() };
        // Kuu on a grid finer than ℓ is numerically singular: a jitter far below σn² keeps it
        // factorisable without showing in the result. Whitened, B = I + Luu⁻¹ C Luu⁻ᵀ has
        // eigenvalues ≥ 1 in exact arithmetic, but Luu⁻¹ amplifies the rounding of C by about
        // 1/jitter: the jitter is raised tenfold until both factorise.
        let mut jitter = 1e-8 * sf2;
        let (luu, lb) = loop {
            if let Some(f) = whitened(&ax, &ay, inv_ls, sf2, jitter, &c, threads) {
                break f;
            }
            if jitter > 1e-4 * sf2 {
                return Err(GpError::NotPositiveDefinite(jitter));
            }
            jitter *= 10.0;
        };
        // weights = B⁻¹ Luu⁻¹ b, so mean = μ + (Luu⁻¹ k*)ᵀ weights.
        dense::solve_lower(&luu, m, &mut rhs, 1);
        dense::solve_lower(&lb, m, &mut rhs, 1);
        super::dense::solve_upper_transposed(&lb, m, &mut rhs);
        tracing::debug!(
            inducing = m,
            points = data.len(),
            jitter,
            "inducing GP fitted"
        );
        Ok(InducingGp {
            signal_var: sf2,
            inv_ls,
            ax,
            ay,
            prior_mean,
            luu,
            lb,
            weights: rhs,
            threads,
        })
    }

    /// Number of inducing values.
    pub fn inducing(&self) -> usize {
        self.ax.len() * self.ay.len()
    }

    /// Posterior mean depth and latent variance at `queries`.
    pub fn predict(&self, queries: &[[f64; 2]]) -> (Vec<f64>, Vec<f64>) {
        let (nx, m) = (self.ax.len(), self.inducing());
        let mut ks = vec![0.0; m * queries.len()];
        let (mut fx, mut fy) = (Vec::new(), Vec::new());
        for (col, q) in ks.chunks_exact_mut(m).zip(queries) {
            gauss_row(&self.ax, q[0], self.inv_ls[0], 1.0, &mut fx);
            gauss_row(&self.ay, q[1], self.inv_ls[1], 1.0, &mut fy);
            for (row, &e) in col.chunks_exact_mut(nx).zip(&fy) {
                let c = self.signal_var * e;
                row.iter_mut().zip(&fx).for_each(|(d, &v)| *d = c * v);
            }
        }
        // v1 = Luu⁻¹ k*, v2 = L_B⁻¹ v1: var = σf² − |v1|² + |v2|².
        dense::solve_lower(&self.luu, m, &mut ks, self.threads);
        let mean: Vec<f64> = ks
            .chunks_exact(m)
            .map(|k| self.prior_mean + k.iter().zip(&self.weights).map(|(a, b)| a * b).sum::<f64>())
            .collect();
        let mut v2 = ks.clone();
        dense::solve_lower(&self.lb, m, &mut v2, self.threads);
        let var = ks
            .chunks_exact(m)
            .zip(v2.chunks_exact(m))
            .map(|(a, b)| {
                let n1: f64 = a.iter().map(|x| x * x).sum();
                let n2: f64 = b.iter().map(|x| x * x).sum();
                (self.signal_var - n1 + n2).max(0.0)
            })
            .collect();
        (mean, var)
    }
}

/// Lower Cholesky factors of `Kuu + jitter·I` and of `I + Luu⁻¹ C Luu⁻ᵀ` (`None` when
/// either is numerically indefinite).
fn whitened(
    ax: &[f64],
    ay: &[f64],
    inv_ls: [f64; 2],
    sf2: f64,
    jitter: f64,
    c: &[f64],
    threads: usize,
) -> Option<(Vec<f64>, Vec<f64>)> {
    let (nx, m) = (ax.len(), ax.len() * ay.len());
    let mut luu = vec![0.0; m * m];
    for b in 0..m {
        let (ib, jb) = (b % nx, b / nx);
        for a in b..m {
            let (ia, ja) = (a % nx, a / nx);
            let dx = (ax[ia] - ax[ib]) * inv_ls[0];
            let dy = (ay[ja] - ay[jb]) * inv_ls[1];
            let diag = if a == b { jitter } else { 0.0 };
            luu[b * m + a] = sf2 * (-0.5 * (dx * dx + dy * dy)).exp() + diag;
        }
    }
    if !dense::cholesky(&mut luu, m, threads) {
        return None;
    }
    zero_upper(&mut luu, m);
    let mut lb = c.to_vec();
    dense::solve_lower(&luu, m, &mut lb, threads); // Y = Luu⁻¹ C
    transpose_in_place(&mut lb, m); // Yᵀ = C Luu⁻ᵀ
    dense::solve_lower(&luu, m, &mut lb, threads); // Luu⁻¹ C Luu⁻ᵀ
    for i in 0..m {
        lb[i * m + i] += 1.0;
    }
    if !dense::cholesky(&mut lb, m, threads) {
        return None;
    }
    zero_upper(&mut lb, m);
    Some((luu, lb))
}

fn zero_upper(l: &mut [f64], n: usize) {
    for c in 0..n {
        l[c * n..c * n + c].iter_mut().for_each(|v| *v = 0.0);
    }
}

fn transpose_in_place(a: &mut [f64], n: usize) {
    for c in 0..n {
        for r in c + 1..n {
            a.swap(c * n + r, r * n + c);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::ExactGp;

    fn data() -> TrainingSet {
        crate::gp::example::scattered(false)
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

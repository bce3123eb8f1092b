//! The exact GP by Cholesky: posterior mean and latent variance, log marginal likelihood and
//! its gradient in log-hyperparameters. `O(n³)`: for learning subsets and as the reference the
//! local approximation is tested against.

use nalgebra::{Cholesky, DMatrix, Dyn};

use super::data::{InputPoint, TrainingSet};
use super::dense;
use super::hyper::Hyper;
use super::kernel::SeArd;
use super::GpError;

/// Cholesky with escalating diagonal jitter when the matrix is numerically indefinite.
/// Returns the factor and the jitter that was added (0 when none was needed).
pub fn cholesky_jittered(m: DMatrix<f64>) -> Result<(Cholesky<f64, Dyn>, f64), GpError> {
    cholesky_jittered_with(m.clone(), || m.clone())
}

/// [`cholesky_jittered`] without a defensive copy: `rebuild` makes the matrix again, only if
/// the first attempt fails.
pub fn cholesky_jittered_with(
    m: DMatrix<f64>,
    rebuild: impl Fn() -> DMatrix<f64>,
) -> Result<(Cholesky<f64, Dyn>, f64), GpError> {
    let n = m.nrows().max(1);
    let trace = m.trace();
    if !trace.is_finite() {
        return Err(GpError::NonFinite("kernel matrix"));
    }
    if let Some(c) = Cholesky::new(m) {
        // A finite input gives a finite factor; NaN anywhere shows on the diagonal.
        if c.l_dirty().diagonal().iter().all(|v| v.is_finite()) {
            return Ok((c, 0.0));
        }
        return Err(GpError::NonFinite("kernel matrix"));
    }
    let scale = (trace / n as f64).abs().max(f64::MIN_POSITIVE);
    let mut jitter = 1e-10 * scale;
    for _ in 0..7 {
        let mut mj = rebuild();
        for i in 0..mj.nrows() {
            mj[(i, i)] += jitter;
        }
        if let Some(c) = Cholesky::new(mj) {
            tracing::debug!(jitter, "Cholesky needed jitter");
            return Ok((c, jitter));
        }
        jitter *= 10.0;
    }
    Err(GpError::NotPositiveDefinite(jitter / 10.0))
}

/// Kernel matrix of the training inputs plus the observation noise on the diagonal.
pub fn noisy_kernel_matrix(kern: &SeArd, data: &TrainingSet, noise_std: f64) -> DMatrix<f64> {
    let n = data.len();
    let mut k = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        for i in j..n {
            let v = kern.k(&data.inputs[i], &data.inputs[j]);
            k[(i, j)] = v;
            k[(j, i)] = v;
        }
        k[(j, j)] += data.noise_var(j, noise_std);
    }
    k
}

/// A GP conditioned on training data (all of it, no approximation). The factorisation,
/// solves and inverse are the blocked ones of [`super::dense`].
#[derive(Debug, Clone)]
pub struct ExactGp {
    hyper: Hyper,
    kern: SeArd,
    data: TrainingSet,
    prior_mean: f64,
    /// Lower Cholesky factor of `K + Σn` (+ jitter), column-major `n × n`.
    l: Vec<f64>,
    /// `(K + Σn)⁻¹ (y − m)`.
    alpha: Vec<f64>,
    jitter: f64,
    threads: usize,
}

/// Factorise the column-major `n × n` matrix `a` in place, with escalating diagonal jitter
/// (rebuilding it with `rebuild`) when it is numerically indefinite. Returns the jitter.
pub(crate) fn factor_jittered(
    a: &mut Vec<f64>,
    n: usize,
    threads: usize,
    rebuild: impl Fn() -> Vec<f64>,
) -> Result<f64, GpError> {
    let trace: f64 = (0..n).map(|i| a[i * n + i]).sum();
    if !trace.is_finite() || a.iter().any(|v| !v.is_finite()) {
        return Err(GpError::NonFinite("kernel matrix"));
    }
    if dense::cholesky(a, n, threads) {
        return Ok(0.0);
    }
    let scale = (trace / n.max(1) as f64).abs().max(f64::MIN_POSITIVE);
    let mut jitter = 1e-10 * scale;
    for _ in 0..7 {
        *a = rebuild();
        for i in 0..n {
            a[i * n + i] += jitter;
        }
        if dense::cholesky(a, n, threads) {
            tracing::debug!(jitter, "Cholesky needed jitter");
            return Ok(jitter);
        }
        jitter *= 10.0;
    }
    Err(GpError::NotPositiveDefinite(jitter / 10.0))
}

/// `K + Σn` as a column-major buffer, filled in column blocks over `threads`.
fn kernel_buffer(kern: &SeArd, data: &TrainingSet, noise_std: f64, threads: usize) -> Vec<f64> {
    let n = data.len();
    let mut k = vec![0.0; n * n];
    let cols = 64;
    let chunks: Vec<(usize, &mut [f64])> = k.chunks_mut(cols * n.max(1)).enumerate().collect();
    let work = |(c, buf): (usize, &mut [f64])| {
        for (jj, col) in buf.chunks_exact_mut(n).enumerate() {
            let j = c * cols + jj;
            // Lower triangle only: the factorisation reads nothing else.
            for (c, p) in col[j..].iter_mut().zip(&data.inputs[j..]) {
                *c = kern.k(p, &data.inputs[j]);
            }
            col[j] += data.noise_var(j, noise_std);
        }
    };
    spread(chunks, threads, work);
    k
}

/// Run `f` on every item, the items dealt round-robin to up to `threads` scoped threads.
fn spread<T: Send>(items: Vec<T>, threads: usize, f: impl Fn(T) + Sync) {
    let t = threads.clamp(1, items.len().max(1));
    if t == 1 {
        items.into_iter().for_each(f);
        return;
    }
    let mut per: Vec<Vec<T>> = (0..t).map(|_| Vec::new()).collect();
    for (i, it) in items.into_iter().enumerate() {
        per[i % t].push(it);
    }
    let f = &f;
    std::thread::scope(|s| {
        for v in per {
            s.spawn(move || v.into_iter().for_each(f));
        }
    });
}

impl ExactGp {
    /// Condition on `data` with prior mean = mean of its depths.
    pub fn fit(hyper: &Hyper, data: &TrainingSet) -> Result<Self, GpError> {
        let m = data.mean_depth();
        Self::fit_with_mean(hyper, data, m)
    }

    /// Condition on `data` with a given constant prior mean.
    pub fn fit_with_mean(
        hyper: &Hyper,
        data: &TrainingSet,
        prior_mean: f64,
    ) -> Result<Self, GpError> {
        Self::fit_threads(hyper, data, prior_mean, dense::default_threads())
    }

    /// [`ExactGp::fit_with_mean`] on `threads` threads (the result does not depend on it).
    pub fn fit_threads(
        hyper: &Hyper,
        data: &TrainingSet,
        prior_mean: f64,
        threads: usize,
    ) -> Result<Self, GpError> {
        hyper.validate().map_err(GpError::Invalid)?;
        data.validate()?;
        if data.is_empty() {
            return Err(GpError::NoData);
        }
        let n = data.len();
        // Small systems finish before threads would start.
        let threads = if n < 256 { 1 } else { threads.max(1) };
        let kern = SeArd::new(hyper);
        let build = || kernel_buffer(&kern, data, hyper.noise_std, threads);
        let mut l = build();
        let jitter = factor_jittered(&mut l, n, threads, build)?;
        let mut alpha: Vec<f64> = data.depths.iter().map(|d| d - prior_mean).collect();
        cholesky_solve_vec(&l, n, &mut alpha);
        Ok(ExactGp {
            hyper: hyper.clone(),
            kern,
            data: data.clone(),
            prior_mean,
            l,
            alpha,
            jitter,
            threads,
        })
    }

    /// The hyperparameters the GP was fitted with.
    pub fn hyper(&self) -> &Hyper {
        &self.hyper
    }

    /// The constant prior mean, m.
    pub fn prior_mean(&self) -> f64 {
        self.prior_mean
    }

    /// Jitter added to the diagonal to factorise (0 normally).
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    /// Posterior mean and latent variance (no noise) at each query input.
    pub fn predict(&self, queries: &[InputPoint]) -> (Vec<f64>, Vec<f64>) {
        let n = self.data.len();
        let mut mean = vec![0.0; queries.len()];
        let mut var = vec![0.0; queries.len()];
        // Blocks of queries keep the cross-covariance matrix small; each block is one
        // multi-right-hand-side solve, blocks spread over the threads.
        const CHUNK: usize = 256;
        let items: Vec<_> = queries
            .chunks(CHUNK)
            .zip(mean.chunks_mut(CHUNK))
            .zip(var.chunks_mut(CHUNK))
            .collect();
        spread(items, self.threads, |((q, m), v)| {
            let mut ks = vec![0.0; n * q.len()];
            for (col, qj) in ks.chunks_exact_mut(n).zip(q) {
                for (c, p) in col.iter_mut().zip(&self.data.inputs) {
                    *c = self.kern.k(p, qj);
                }
            }
            for (j, col) in ks.chunks_exact(n).enumerate() {
                let mu: f64 = col.iter().zip(&self.alpha).map(|(a, b)| a * b).sum();
                m[j] = self.prior_mean + mu;
            }
            dense::solve_lower(&self.l, n, &mut ks, 1);
            for (j, col) in ks.chunks_exact(n).enumerate() {
                let reduction: f64 = col.iter().map(|x| x * x).sum();
                v[j] = (self.kern.signal_var - reduction).max(0.0);
            }
        });
        (mean, var)
    }

    /// Posterior mean only (`O(n)` per query, no triangular solves).
    pub fn predict_mean(&self, queries: &[InputPoint]) -> Vec<f64> {
        queries
            .iter()
            .map(|q| {
                let s: f64 = self
                    .data
                    .inputs
                    .iter()
                    .zip(self.alpha.iter())
                    .map(|(p, a)| self.kern.k(p, q) * a)
                    .sum();
                self.prior_mean + s
            })
            .collect()
    }

    /// `log p(y | X, θ) = −½ (y−m)ᵀα − Σ ln L_ii − n/2 ln 2π`.
    pub fn log_marginal_likelihood(&self) -> f64 {
        let n = self.data.len();
        let fit: f64 = self
            .data
            .depths
            .iter()
            .zip(self.alpha.iter())
            .map(|(d, a)| (d - self.prior_mean) * a)
            .sum();
        let logdet: f64 = (0..n).map(|i| self.l[i * n + i].ln()).sum();
        -0.5 * fit - logdet - 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln()
    }

    /// Gradient of the log marginal likelihood in `[ln σf, ln σn, ln ℓ1, …]` (the prior mean
    /// held fixed): `½ tr((ααᵀ − K⁻¹) ∂K/∂θ)`.
    pub fn lml_gradient(&self) -> Vec<f64> {
        self.lml_gradient_threads(self.threads)
    }

    /// [`ExactGp::lml_gradient`] on `threads` threads (the result does not depend on it).
    pub fn lml_gradient_threads(&self, threads: usize) -> Vec<f64> {
        let threads = threads.max(1);
        let n = self.data.len();
        let d = self.kern.dim();
        // Lower triangle of K⁻¹, column-major.
        let kinv = dense::inverse_from_cholesky(&self.l, n, threads);
        let sn2 = self.hyper.noise_std * self.hyper.noise_std;
        // Per column j, its share of the trace sum; columns spread over the threads.
        let mut parts = vec![vec![0.0; 2 + d]; n];
        let items: Vec<_> = parts.iter_mut().enumerate().collect();
        spread(items, threads, |(j, g)| {
            let mut dls = vec![0.0; d];
            let col = &kinv[j * n..(j + 1) * n];
            for (i, kinv_ij) in col.iter().enumerate().skip(j) {
                let w = self.alpha[i] * self.alpha[j] - kinv_ij;
                let k = self.kern.k_and_log_ls_grad(
                    &self.data.inputs[i],
                    &self.data.inputs[j],
                    &mut dls,
                );
                // Off-diagonal pairs appear twice in the trace.
                let mult = if i == j { 0.5 } else { 1.0 };
                g[0] += mult * w * 2.0 * k;
                for (gi, dl) in g[2..].iter_mut().zip(&dls) {
                    *gi += mult * w * dl;
                }
                if i == j {
                    g[1] += 0.5 * w * 2.0 * sn2 * self.data.noise_scale[i];
                }
            }
        });
        // Summed in column order: the same for any thread count.
        let mut g = vec![0.0; 2 + d];
        for p in &parts {
            for (a, b) in g.iter_mut().zip(p) {
                *a += b;
            }
        }
        g
    }
}

/// `x ← (L Lᵀ)⁻¹ x` for the column-major lower factor `l`.
fn cholesky_solve_vec(l: &[f64], n: usize, x: &mut [f64]) {
    for i in 0..n {
        let col = &l[i * n..(i + 1) * n];
        let v = x[i] / col[i];
        x[i] = v;
        for (xr, lr) in x[i + 1..].iter_mut().zip(&col[i + 1..]) {
            *xr -= lr * v;
        }
    }
    super::dense::solve_upper_transposed(l, n, x);
}

/// Log marginal likelihood and its log-space gradient at `hyper` (prior mean = data mean).
pub fn lml_and_gradient(hyper: &Hyper, data: &TrainingSet) -> Result<(f64, Vec<f64>), GpError> {
    let gp = ExactGp::fit(hyper, data)?;
    Ok((gp.log_marginal_likelihood(), gp.lml_gradient()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data() -> TrainingSet {
        let mut t = TrainingSet::default();
        for i in 0..12 {
            let x = i as f64 * 1.7;
            let y = (i as f64 * 0.9).sin() * 4.0;
            let z = 10.0 + (x / 5.0).sin() + 0.3 * y;
            // Mixed noise: model noise, a bin of 3, and a known variance.
            match i % 3 {
                0 => t.push([x, y, z], z, 1.0, 0.0),
                1 => t.push([x, y, z], z, 1.0 / 3.0, 0.0),
                _ => t.push([x, y, z], z, 0.0, 0.02),
            }
        }
        t
    }

    #[test]
    fn gradient_equals_finite_differences() {
        for h in [
            Hyper::new(1.3, 0.2, vec![4.0, 3.0]),
            Hyper::new(0.8, 0.5, vec![6.0, 2.0, 1.5]),
        ] {
            let d = data();
            let (_, g) = lml_and_gradient(&h, &d).unwrap();
            let th = h.to_log();
            for k in 0..th.len() {
                let eps = 1e-5;
                let mut tp = th.clone();
                tp[k] += eps;
                let mut tm = th.clone();
                tm[k] -= eps;
                let lp = lml_and_gradient(&Hyper::from_log(&tp), &d).unwrap().0;
                let lm = lml_and_gradient(&Hyper::from_log(&tm), &d).unwrap().0;
                let fd = (lp - lm) / (2.0 * eps);
                assert!(
                    (g[k] - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                    "param {k}: {} vs {fd}",
                    g[k]
                );
            }
        }
    }

    #[test]
    fn variance_is_small_at_data_and_prior_far_away() {
        let d = data();
        let h = Hyper::new(1.0, 0.05, vec![3.0, 3.0]);
        let gp = ExactGp::fit(&h, &d).unwrap();
        let (m, v) = gp.predict(&[d.inputs[0], [1e4, 1e4, 0.0]]);
        assert_eq!(gp.predict_mean(&[d.inputs[0]])[0], m[0]);
        assert!(
            v[0] < 0.01 && (m[0] - d.depths[0]).abs() < 0.1,
            "{m:?} {v:?}"
        );
        assert!((v[1] - 1.0).abs() < 1e-12 && (m[1] - d.mean_depth()).abs() < 1e-12);
    }

    #[test]
    fn duplicate_points_without_noise_factorise_with_jitter() {
        let mut t = TrainingSet::default();
        for _ in 0..3 {
            t.push([1.0, 1.0, 0.0], 5.0, 0.0, 0.0);
        }
        let gp = ExactGp::fit(&Hyper::new(1.0, 0.1, vec![1.0, 1.0]), &t).unwrap();
        assert!(gp.jitter() > 0.0);
        let (m, v) = gp.predict(&[[1.0, 1.0, 0.0]]);
        assert!(m[0].is_finite() && v[0].is_finite() && (m[0] - 5.0).abs() < 1e-6);
    }
}

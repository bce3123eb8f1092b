//! The squared-exponential ARD kernel `k(a,b) = σf² · exp(-½ Σ_i ((a_i-b_i)/ℓ_i)²)`.

use super::data::InputPoint;
use super::hyper::Hyper;

/// SE-ARD kernel over the first `dim` coordinates of an [`InputPoint`].
#[derive(Debug, Clone, PartialEq)]
pub struct SeArd {
    /// Signal variance σf², m² (the kernel at zero distance).
    pub signal_var: f64,
    /// `1/ℓ_i` per used dimension.
    pub inv_ls: Vec<f64>,
}

impl SeArd {
    /// The kernel of `h` (σf² and one inverse length scale per length scale).
    pub fn new(h: &Hyper) -> Self {
        SeArd {
            signal_var: h.signal_std * h.signal_std,
            inv_ls: h.length_scales.iter().map(|l| 1.0 / l).collect(),
        }
    }

    /// Input dimensions the kernel uses (2 or 3).
    pub fn dim(&self) -> usize {
        self.inv_ls.len()
    }

    /// Scaled squared distance `Σ ((a_i-b_i)/ℓ_i)²`.
    #[inline]
    pub fn scaled_sq_dist(&self, a: &InputPoint, b: &InputPoint) -> f64 {
        let mut s = 0.0;
        for (i, il) in self.inv_ls.iter().enumerate() {
            let d = (a[i] - b[i]) * il;
            s += d * d;
        }
        s
    }

    /// `k(a, b)`, m².
    #[inline]
    pub fn k(&self, a: &InputPoint, b: &InputPoint) -> f64 {
        self.signal_var * (-0.5 * self.scaled_sq_dist(a, b)).exp()
    }

    /// `∂k/∂ln ℓ_i = k · ((a_i-b_i)/ℓ_i)²`, written into `out[i]`; returns `k`.
    #[inline]
    pub fn k_and_log_ls_grad(&self, a: &InputPoint, b: &InputPoint, out: &mut [f64]) -> f64 {
        let mut s = 0.0;
        for (i, il) in self.inv_ls.iter().enumerate() {
            let d = (a[i] - b[i]) * il;
            out[i] = d * d;
            s += d * d;
        }
        let k = self.signal_var * (-0.5 * s).exp();
        for o in out.iter_mut() {
            *o *= k;
        }
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_formula_and_its_derivative() {
        let h = Hyper::new(2.0, 0.1, vec![3.0, 5.0]);
        let k = SeArd::new(&h);
        let (a, b) = ([1.0, 2.0, 0.0], [2.5, -1.0, 9.0]);
        let want = 4.0 * (-0.5 * ((1.5f64 / 3.0).powi(2) + (3.0f64 / 5.0).powi(2))).exp();
        assert!((k.k(&a, &b) - want).abs() < 1e-14);
        assert_eq!(k.k(&a, &a), 4.0);
        let mut g = [0.0; 2];
        k.k_and_log_ls_grad(&a, &b, &mut g);
        let eps: f64 = 1e-6;
        let mut hp = h.clone();
        hp.length_scales[1] *= f64::exp(eps);
        let fd = (SeArd::new(&hp).k(&a, &b) - want) / eps;
        assert!((g[1] - fd).abs() < 1e-5, "{} vs {fd}", g[1]);
    }
}

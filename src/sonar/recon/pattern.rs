//! The beam pattern Φ(β), learned online from the pings themselves (the idea of MB-System's
//! `mbbackangle`): on average the bed is flat, where `I = K·Φ(β)·R·sin β`, so the mean of
//! `I / sin β` binned by depression angle is `K·R·Φ(β)` — gain, reflectivity and pattern in
//! one table, per side, with no constants guessed.

/// One side's learned `K·R·Φ(β)` over depression angle `β ∈ [0°, 90°]` (relative to the
/// transducer, i.e. corrected for roll), binned uniformly in `sin β` — no trigonometry per
/// sample, fine bins at the grazing angles far out, coarse ones near nadir where shading
/// is not used anyway.
///
/// Each bin keeps weighted moments of (β, I/sin β); the table value at a bin centre is a
/// local linear fit over the bin and its neighbours. A flat bed seen from a steady altitude
/// puts its samples at the same few angles in every ping, unevenly inside the bins; the
/// linear fit makes that placement (and empty bins between) harmless.
#[derive(Debug, Clone)]
pub struct BeamPattern {
    /// Per bin: Σw, Σwx, Σwx², Σwy, Σwxy with x = β − bin centre (radians).
    mom: Vec<[f64; 5]>,
    /// Fitted table at bin centres, NaN where too few samples were near.
    table: Vec<f32>,
    /// Its log-slope `d ln Φ / d ln sin β` at bin centres (0 where unknown).
    dlog: Vec<f32>,
    /// Per bin: `ln(x_j / x_i)` of the bin centres its log-slope differences (fixed by the
    /// binning, so worked out once rather than at every refit).
    ln_span: Vec<f64>,
    peak: f32,
    bin_per_unit: f64,
    /// `1 / bin_per_unit` (a bin's width in sin β).
    unit_per_bin: f64,
    /// Forgetting factor applied per ping.
    keep: f64,
}

/// A fit needs this much (forgetting-weighted) sample mass in its window.
const MIN_WEIGHT: f64 = 8.0;

impl BeamPattern {
    /// An empty pattern of `bins` bins over sin β in [0, 1), forgetting over ~`memory_pings`.
    pub fn new(bins: usize, memory_pings: f64) -> Self {
        let bins = bins.max(2);
        BeamPattern {
            mom: vec![[0.0; 5]; bins],
            table: vec![f32::NAN; bins],
            dlog: vec![0.0; bins],
            ln_span: (0..bins)
                .map(|b| {
                    let (i, j) = Self::dlog_bins(b, bins);
                    ((j as f64 + 0.5) / (i as f64 + 0.5)).ln()
                })
                .collect(),
            peak: 0.0,
            bin_per_unit: bins as f64,
            unit_per_bin: 1.0 / bins as f64,
            keep: 1.0 - 1.0 / memory_pings.max(1.0),
        }
    }

    /// Add one sample: intensity `i` seen at flat-bed depression β given as `beta = sin β`,
    /// where a flat bed has `cos θ = flat_cos` (sin β, times cos pitch).
    #[inline]
    pub fn add(&mut self, beta: f64, flat_cos: f64, i: f64) {
        self.add_ratio(beta, i / flat_cos.max(1e-3));
    }

    /// [`BeamPattern::add`] given the ratio `y = I / cos θ_flat` already.
    #[inline]
    pub fn add_ratio(&mut self, beta: f64, y: f64) {
        let b = beta * self.bin_per_unit;
        if b >= 0.0 && b < self.mom.len() as f64 {
            let x = (b - (b as usize) as f64 - 0.5) * self.unit_per_bin;
            let m = &mut self.mom[b as usize];
            m[0] += 1.0;
            m[1] += x;
            m[2] += x * x;
            m[3] += y;
            m[4] += x * y;
        }
    }

    /// End of one ping's samples: age the moments (exponential memory), refit the table.
    pub fn end_ping(&mut self) {
        for m in self.mom.iter_mut() {
            for v in m.iter_mut() {
                *v *= self.keep;
            }
        }
        self.rebuild();
    }

    /// Forget all samples (the table stays until the next rebuild).
    pub fn clear_moments(&mut self) {
        self.mom.iter_mut().for_each(|m| *m = [0.0; 5]);
    }

    /// Refit the table from the moments.
    pub fn rebuild(&mut self) {
        let n = self.mom.len();
        let w = 1.0 / self.bin_per_unit;
        self.peak = 0.0;
        for b in 0..n {
            // Window of bins b-1..=b+1, moments shifted to the centre of bin b.
            let (mut s0, mut s1, mut s2, mut t0, mut t1) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for j in b.saturating_sub(1)..(b + 2).min(n) {
                let m = &self.mom[j];
                let d = (j as f64 - b as f64) * w;
                s0 += m[0];
                s1 += m[1] + d * m[0];
                s2 += m[2] + 2.0 * d * m[1] + d * d * m[0];
                t0 += m[3];
                t1 += m[4] + d * m[3];
            }
            let v = if s0 < MIN_WEIGHT {
                f64::NAN
            } else {
                let det = s0 * s2 - s1 * s1;
                if det > 1e-9 * s0 * s0 * w * w {
                    (t0 * s2 - s1 * t1) / det
                } else {
                    t0 / s0
                }
            };
            self.table[b] = v as f32;
            if self.table[b] > self.peak {
                self.peak = self.table[b];
            }
        }
        // Centred differences in ln Φ over ln sin β (bin centres at (b + ½)/n).
        for b in 0..n {
            let (i, j) = Self::dlog_bins(b, n);
            let (a, c) = (self.table[i] as f64, self.table[j] as f64);
            self.dlog[b] = if j > i && a > 0.0 && c > 0.0 {
                ((c / a).ln() / self.ln_span[b]) as f32
            } else {
                0.0
            };
        }
    }

    /// The bins whose values the log-slope of bin `b` (of `n`) differences.
    #[inline]
    fn dlog_bins(b: usize, n: usize) -> (usize, usize) {
        (b.saturating_sub(1), (b + 1).min(n - 1))
    }

    /// `K·R·Φ(β)` at `beta = sin β`, linearly interpolated between bin centres; `None` where
    /// nothing was learned.
    #[inline]
    pub fn value(&self, beta: f64) -> Option<f64> {
        let n = self.table.len();
        let f = beta * self.bin_per_unit - 0.5;
        if !(f > -0.5 && f < n as f64 - 0.5) {
            return None;
        }
        let f = f.clamp(0.0, (n - 1) as f64);
        let i = (f as usize).min(n - 1);
        let j = (i + 1).min(n - 1);
        let (a, b) = (self.table[i], self.table[j]);
        let t = (f - i as f64) as f32;
        let v = match (a.is_nan(), b.is_nan()) {
            (false, false) => a + (b - a) * t,
            (false, true) => a,
            (true, false) => b,
            (true, true) => return None,
        };
        Some(v as f64)
    }

    /// `d ln Φ / d ln sin β` at `beta = sin β` (nearest bin; 0 where nothing was learned):
    /// how much a depression error changes the predicted echo.
    #[inline]
    pub fn log_slope(&self, beta: f64) -> f64 {
        let b = beta * self.bin_per_unit;
        if b >= 0.0 && b < self.dlog.len() as f64 {
            self.dlog[b as usize] as f64
        } else {
            0.0
        }
    }

    /// Largest learned value (0 before anything is learned).
    pub fn peak(&self) -> f64 {
        self.peak as f64
    }

    /// Bin centres (depression in degrees) and learned values, for reports and plots.
    pub fn table(&self) -> Vec<(f64, Option<f64>)> {
        let w = 1.0 / self.table.len() as f64;
        self.table
            .iter()
            .enumerate()
            .map(|(b, v)| {
                let deg = ((b as f64 + 0.5) * w).asin().to_degrees();
                (deg, (!v.is_nan()).then_some(*v as f64))
            })
            .collect()
    }
}

/// A gain against slant range `G(r)` (what the sonar's time-varied gain leaves over), learned
/// jointly with the beam pattern: intensity is modelled as `G(r)·K·R·Φ(β)·cos θ`. Flying at
/// varying altitude separates the two (the same β is seen at different ranges); at constant
/// altitude only their product along one curve is needed and learned.
#[derive(Debug, Clone)]
pub struct RangeGain {
    sum: Vec<f64>,
    weight: Vec<f64>,
    table: Vec<f32>,
    bin_per_m: f64,
    keep: f64,
}

impl RangeGain {
    /// An empty gain over slant ranges 0–`max_range` in `bin_m` bins, forgetting over
    /// ~`memory_pings`.
    pub fn new(max_range: f64, bin_m: f64, memory_pings: f64) -> Self {
        let n = ((max_range / bin_m).ceil().clamp(1.0, 1e6) as usize).max(1);
        let bin_m = if bin_m > 0.0 { bin_m } else { 1.0 };
        RangeGain {
            sum: vec![0.0; n],
            weight: vec![0.0; n],
            table: vec![f32::NAN; n],
            bin_per_m: 1.0 / bin_m,
            keep: 1.0 - 1.0 / memory_pings.max(1.0),
        }
    }

    /// Add the ratio of a sample's flat-bed intensity to the pattern's prediction at `r`.
    #[inline]
    pub fn add(&mut self, r: f64, ratio: f64) {
        let b = r * self.bin_per_m;
        if b >= 0.0 && b < self.sum.len() as f64 {
            self.sum[b as usize] += ratio;
            self.weight[b as usize] += 1.0;
        }
    }

    /// End of one ping's samples: age the sums (exponential memory), rebuild the table.
    pub fn end_ping(&mut self) {
        for (s, w) in self.sum.iter_mut().zip(self.weight.iter_mut()) {
            *s *= self.keep;
            *w *= self.keep;
        }
        self.rebuild();
    }

    /// Forget all samples (the table stays until the next rebuild).
    pub fn clear_moments(&mut self) {
        self.sum.iter_mut().for_each(|v| *v = 0.0);
        self.weight.iter_mut().for_each(|v| *v = 0.0);
    }

    /// Rebuild the table from the sums (NaN where a bin has too little weight).
    pub fn rebuild(&mut self) {
        for b in 0..self.sum.len() {
            self.table[b] = if self.weight[b] >= MIN_WEIGHT {
                (self.sum[b] / self.weight[b]) as f32
            } else {
                f32::NAN
            };
        }
    }

    /// `G(r)`, linearly interpolated between bin centres; 1 where nothing was learned yet.
    #[inline]
    pub fn value(&self, r: f64) -> f64 {
        let n = self.table.len();
        let f = (r * self.bin_per_m - 0.5).clamp(0.0, (n - 1) as f64);
        let i = f as usize;
        let j = (i + 1).min(n - 1);
        let (a, b) = (self.table[i], self.table[j]);
        let t = (f - i as f64) as f32;
        match (a.is_nan(), b.is_nan()) {
            (false, false) => (a + (b - a) * t) as f64,
            (false, true) => a as f64,
            (true, false) => b as f64,
            (true, true) => 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn learns_a_known_pattern_from_flat_bed_intensities() {
        let phi = |b: f64| 0.1 + (-((b.to_degrees() - 25.0) / 20.0).powi(2)).exp();
        let mut p = BeamPattern::new(90, 1e9);
        for _ in 0..30 {
            for k in 1..400 {
                let beta = k as f64 / 400.0 * std::f64::consts::FRAC_PI_2;
                p.add(beta.sin(), beta.sin(), 7.0 * phi(beta) * beta.sin());
            }
            p.end_ping();
        }
        for deg in [10.0, 25.0, 40.0, 60.0, 80.0] {
            let b = f64::to_radians(deg);
            let v = p.value(b.sin()).unwrap();
            assert!((v / (7.0 * phi(b)) - 1.0).abs() < 0.02, "{deg}: {v}");
        }
        assert!((p.peak() - 7.0 * 1.1).abs() < 0.2);
    }

    #[test]
    fn unlearned_angles_are_none_and_memory_forgets() {
        let mut p = BeamPattern::new(90, 10.0);
        assert!(p.value(0.5).is_none());
        for _ in 0..50 {
            for _ in 0..100 {
                p.add(0.5, 0.5, 1.0);
            }
            p.end_ping();
        }
        assert!((p.value(0.5).unwrap() - 2.0).abs() < 1e-6);
        assert!(p.value(1.2).is_none());
        // The gain doubles: after a few memory lengths the table follows.
        for _ in 0..100 {
            for _ in 0..100 {
                p.add(0.5, 0.5, 2.0);
            }
            p.end_ping();
        }
        assert!((p.value(0.5).unwrap() - 4.0).abs() < 0.01);
    }
}

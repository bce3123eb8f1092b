//! Training data for the GP: inputs, depths and a per-observation noise model.

use crate::points::DepthPoint;

/// One GP input: `(x, y, z̄)`; plain 2-D kernels ignore the third coordinate.
pub type InputPoint = [f64; 3];

/// Training observations in struct-of-arrays form. Observation `i` has noise variance
/// `σn² · noise_scale[i] + noise_fixed[i]`: a raw point of the model's noise has scale 1, a
/// bin of `c` such points scale `1/c`, a point with known noise variance `v` scale 0 and fixed
/// `v`. Keeping the `σn²` part separate lets learning differentiate through it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TrainingSet {
    /// GP inputs, one per observation.
    pub inputs: Vec<InputPoint>,
    /// Observed depths, m.
    pub depths: Vec<f64>,
    /// Per observation: the multiple of σn² in its noise variance.
    pub noise_scale: Vec<f64>,
    /// Per observation: the fixed part of its noise variance, m².
    pub noise_fixed: Vec<f64>,
}

impl TrainingSet {
    /// Number of observations.
    pub fn len(&self) -> usize {
        self.depths.len()
    }

    /// Whether there is no observation.
    pub fn is_empty(&self) -> bool {
        self.depths.is_empty()
    }

    /// Append one observation (noise variance `σn² · noise_scale + noise_fixed`).
    pub fn push(&mut self, input: InputPoint, depth: f64, noise_scale: f64, noise_fixed: f64) {
        self.inputs.push(input);
        self.depths.push(depth);
        self.noise_scale.push(noise_scale);
        self.noise_fixed.push(noise_fixed);
    }

    /// Raw points, unbinned: `noise_var` when the point carries one, else the model's noise.
    pub fn from_points(points: &[DepthPoint]) -> Self {
        let mut t = TrainingSet::default();
        for p in points {
            match p.noise_var {
                Some(v) => t.push([p.x, p.y, 0.0], p.depth, 0.0, v),
                None => t.push([p.x, p.y, 0.0], p.depth, 1.0, 0.0),
            }
        }
        t
    }

    /// The observations with their own noise variance (scale 0) share their errors with every
    /// such observation within `radius` metres (see `map.point_error_length`): each one's
    /// variance is multiplied by their number (itself included; one less precise counted in
    /// proportion to its precision, as `Bins::share` does), so a dense cluster counts as about
    /// one independent observation. `radius` 0 leaves the set as it is.
    pub fn share_errors(&mut self, radius: f64) {
        if !(radius > 0.0 && radius.is_finite()) {
            return;
        }
        let own: Vec<usize> = (0..self.len())
            .filter(|&i| self.noise_scale[i] == 0.0 && self.noise_fixed[i] > 0.0)
            .collect();
        let cell = |p: &InputPoint| {
            (
                (p[0] / radius).floor() as i64,
                (p[1] / radius).floor() as i64,
            )
        };
        let mut cells: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
        for &i in &own {
            cells.entry(cell(&self.inputs[i])).or_default().push(i);
        }
        let r2 = radius * radius;
        let counts: Vec<f64> = own
            .iter()
            .map(|&i| {
                let (p, (ci, cj)) = (self.inputs[i], cell(&self.inputs[i]));
                let vi = self.noise_fixed[i];
                let mut n = 0.0;
                for di in -1..=1 {
                    for dj in -1..=1 {
                        for &j in cells.get(&(ci + di, cj + dj)).into_iter().flatten() {
                            let q = self.inputs[j];
                            if (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) <= r2 {
                                n += (vi / self.noise_fixed[j]).min(1.0);
                            }
                        }
                    }
                }
                n
            })
            .collect();
        for (&i, n) in own.iter().zip(counts) {
            self.noise_fixed[i] *= n.max(1.0);
        }
    }

    /// Noise variance of observation `i` under noise std `noise_std`.
    #[inline]
    pub fn noise_var(&self, i: usize, noise_std: f64) -> f64 {
        noise_std * noise_std * self.noise_scale[i] + self.noise_fixed[i]
    }

    /// Mean of the depths: the constant prior mean.
    pub fn mean_depth(&self) -> f64 {
        if self.is_empty() {
            0.0
        } else {
            self.depths.iter().sum::<f64>() / self.len() as f64
        }
    }

    /// The observations at `idx`, in that order.
    pub fn subset(&self, idx: &[usize]) -> Self {
        let mut t = TrainingSet::default();
        for &i in idx {
            t.push(
                self.inputs[i],
                self.depths[i],
                self.noise_scale[i],
                self.noise_fixed[i],
            );
        }
        t
    }

    /// Check lengths agree and every value is finite with non-negative noise.
    pub fn validate(&self) -> Result<(), super::GpError> {
        let n = self.depths.len();
        if self.inputs.len() != n || self.noise_scale.len() != n || self.noise_fixed.len() != n {
            return Err(super::GpError::Invalid(
                "training arrays differ in length".into(),
            ));
        }
        if !self.inputs.iter().flatten().all(|v| v.is_finite()) {
            return Err(super::GpError::NonFinite("training inputs"));
        }
        if !self.depths.iter().all(|v| v.is_finite()) {
            return Err(super::GpError::NonFinite("training depths"));
        }
        let ok = |v: &f64| v.is_finite() && *v >= 0.0;
        if !self.noise_scale.iter().all(ok) || !self.noise_fixed.iter().all(ok) {
            return Err(super::GpError::NonFinite("noise variances"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_errors_scale_own_noise_by_the_own_noise_points_within_the_radius() {
        let mut t = TrainingSet::default();
        for i in 0..300 {
            let (x, y) = ((i as f64 * 0.713) % 12.0, (i as f64 * 0.291) % 8.0);
            if i % 4 == 0 {
                t.push([x, y, 0.0], 10.0, 1.0, 0.0); // the model's noise: untouched
            } else {
                t.push([x, y, 0.0], 10.0, 0.0, 0.01 * (1 + i % 3) as f64);
            }
        }
        let before = t.clone();
        t.share_errors(0.0);
        assert_eq!(t, before, "radius 0: independent");
        t.share_errors(1.7);
        for i in 0..t.len() {
            if before.noise_scale[i] != 0.0 {
                assert_eq!((t.noise_scale[i], t.noise_fixed[i]), (1.0, 0.0));
                continue;
            }
            let (p, vi) = (before.inputs[i], before.noise_fixed[i]);
            let n: f64 = (0..before.len())
                .filter(|&j| before.noise_scale[j] == 0.0)
                .filter(|&j| {
                    let q = before.inputs[j];
                    (p[0] - q[0]).hypot(p[1] - q[1]) <= 1.7
                })
                .map(|j| (vi / before.noise_fixed[j]).min(1.0))
                .sum();
            assert!(n >= 1.0);
            let want = vi * n;
            assert!(
                (t.noise_fixed[i] - want).abs() < 1e-12,
                "{i}: {} vs {want}",
                t.noise_fixed[i]
            );
        }
    }
}

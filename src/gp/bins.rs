//! Aggregation of dense depth points into small square bins (count, centroid, mean, spread),
//! so memory grows with the surveyed area rather than the number of pings, and a bin enters
//! the GP as one observation: its points' precision-weighted mean when they carry their own
//! noise, else their mean with noise `σn²/count`.

use std::collections::{BTreeMap, BTreeSet};

use super::data::TrainingSet;
use crate::points::DepthPoint;

/// Running sums of the points in one bin.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Bin {
    /// Points in the bin.
    pub count: u32,
    /// Points without their own noise variance (they use the model's σn²).
    pub model_noise_count: u32,
    /// Sum of the known noise variances of the other points.
    pub known_noise_sum: f64,
    sum_x: f64,
    sum_y: f64,
    sum_depth: f64,
    sum_depth2: f64,
    /// Precision-weighted sums (weight 1/noise) of the points with known noise: x, y, depth,
    /// and the weights. With the model-noise points' own sums they make the bin's
    /// precision-weighted observation (`weighted`), which loses nothing of what points of very
    /// different noise say, unlike the plain mean.
    known_w: f64,
    known_wx: f64,
    known_wy: f64,
    known_wz: f64,
    /// Plain sums of x, y and depth of the model-noise points.
    model_x: f64,
    model_y: f64,
    model_z: f64,
}

impl Bin {
    /// Add a point's position, depth and noise to the sums.
    pub fn add(&mut self, p: &DepthPoint) {
        self.count += 1;
        match p.noise_var {
            Some(v) => {
                self.known_noise_sum += v;
                let w = 1.0 / v;
                self.known_w += w;
                self.known_wx += w * p.x;
                self.known_wy += w * p.y;
                self.known_wz += w * p.depth;
            }
            None => {
                self.model_noise_count += 1;
                self.model_x += p.x;
                self.model_y += p.y;
                self.model_z += p.depth;
            }
        }
        self.sum_x += p.x;
        self.sum_y += p.y;
        self.sum_depth += p.depth;
        self.sum_depth2 += p.depth * p.depth;
    }

    /// Add the points of another bin (the sums are exact, so merging fine bins into a coarse
    /// one gives the coarse bin those points would have made).
    pub fn merge(&mut self, o: &Bin) {
        self.count += o.count;
        self.model_noise_count += o.model_noise_count;
        self.known_noise_sum += o.known_noise_sum;
        self.sum_x += o.sum_x;
        self.sum_y += o.sum_y;
        self.sum_depth += o.sum_depth;
        self.sum_depth2 += o.sum_depth2;
        self.known_w += o.known_w;
        self.known_wx += o.known_wx;
        self.known_wy += o.known_wy;
        self.known_wz += o.known_wz;
        self.model_x += o.model_x;
        self.model_y += o.model_y;
        self.model_z += o.model_z;
    }

    /// The bin as one precision-weighted observation `(x, y, depth, noise variance)`, the
    /// model-noise points weighted by `1/model_var`: what its points say about a surface flat
    /// within the bin (exact for co-located points).
    pub fn weighted(&self, model_var: f64) -> (f64, f64, f64, f64) {
        let wm = self.model_noise_count as f64 / model_var;
        let w = self.known_w + wm;
        let m = 1.0 / model_var;
        (
            (self.known_wx + m * self.model_x) / w,
            (self.known_wy + m * self.model_y) / w,
            (self.known_wz + m * self.model_z) / w,
            1.0 / w,
        )
    }

    /// The points with their own noise variance as one precision-weighted observation
    /// `(x, y, depth, variance)`, the variance multiplied by `share` (≥ 1: the number of
    /// points one independent error is shared among, see [`Bins::set_error_radius`]); `None`
    /// when the bin holds none.
    pub fn own_weighted(&self, share: f64) -> Option<(f64, f64, f64, f64)> {
        (self.known_w > 0.0).then(|| {
            let w = self.known_w;
            (
                self.known_wx / w,
                self.known_wy / w,
                self.known_wz / w,
                share / w,
            )
        })
    }

    /// The points of the model's noise as their mean `(x, y, depth, variance)` under model
    /// variance `model_var`; `None` when the bin holds none.
    pub fn model_mean(&self, model_var: f64) -> Option<(f64, f64, f64, f64)> {
        (self.model_noise_count > 0).then(|| {
            let c = self.model_noise_count as f64;
            (
                self.model_x / c,
                self.model_y / c,
                self.model_z / c,
                model_var / c,
            )
        })
    }

    /// Mean precision (1/variance) of the points with their own noise variance, if any.
    pub fn mean_precision(&self) -> Option<f64> {
        let n = self.own_noise_count();
        (n > 0).then(|| self.known_w / n as f64)
    }

    /// Points that carry their own noise variance.
    pub fn own_noise_count(&self) -> u32 {
        self.count - self.model_noise_count
    }

    /// Mean position of the bin's points, m (NaN when empty).
    pub fn centroid(&self) -> (f64, f64) {
        let c = self.count as f64;
        (self.sum_x / c, self.sum_y / c)
    }

    /// Mean depth of the bin's points, m (NaN when empty).
    pub fn mean_depth(&self) -> f64 {
        self.sum_depth / self.count as f64
    }

    /// Standard deviation of the depths in the bin (noise plus relief within the bin).
    pub fn spread(&self) -> f64 {
        let m = self.mean_depth();
        (self.sum_depth2 / self.count as f64 - m * m)
            .max(0.0)
            .sqrt()
    }

    /// Noise of the bin mean as `(scale of σn², fixed variance)`: the variance of a mean of
    /// independent observations is the sum of their variances over `count²`.
    pub fn noise(&self) -> (f64, f64) {
        let c2 = (self.count as f64).powi(2);
        (
            self.model_noise_count as f64 / c2,
            self.known_noise_sum / c2,
        )
    }
}

/// Sparse square bins of side `size` metres, keyed by integer bin index; ordered, so every
/// traversal (and so every map) is deterministic.
#[derive(Debug, Clone, PartialEq)]
pub struct Bins {
    size: f64,
    /// Radius (m) over which own-noise points' errors are correlated; 0 = independent.
    error_radius: f64,
    bins: BTreeMap<(i64, i64), Bin>,
    /// Bins that received points since the last [`Bins::take_changed`].
    changed: BTreeSet<(i64, i64)>,
    points: u64,
    depth_sum: f64,
}

impl Bins {
    /// Empty bins of side `size` metres; panics unless `size` is positive and finite.
    pub fn new(size: f64) -> Self {
        assert!(size > 0.0 && size.is_finite(), "bin size must be positive");
        Bins {
            size,
            error_radius: 0.0,
            bins: BTreeMap::new(),
            changed: BTreeSet::new(),
            points: 0,
            depth_sum: 0.0,
        }
    }

    /// Bin side, m.
    pub fn size(&self) -> f64 {
        self.size
    }

    /// Take the errors of points with their own noise variance as correlated within `radius`
    /// metres (0: independent, the default): a bin's observation then counts its own-noise
    /// points' errors as shared with every such point in the bins whose centres lie within
    /// `radius` of its own (see [`Bins::share`]), so a dense swath adds about one independent
    /// observation per disc of that radius instead of one per point. Without it the map's
    /// variance over a sidescan swath covered only 3–49 % of its actual error (issue 12).
    pub fn set_error_radius(&mut self, radius: f64) {
        self.error_radius = if radius.is_finite() {
            radius.max(0.0)
        } else {
            0.0
        };
    }

    /// Number of points an own-noise error in bin `key` is shared among: the own-noise
    /// points in the bins whose centres lie within the error radius of its centre (its own
    /// included), each counted in proportion to its bin's mean precision against this bin's,
    /// at most 1 (a precise near-range point is not silenced by the noisy far-range points of
    /// another line around it, while they share its error in full); at least 1.
    pub fn share(&self, key: (i64, i64)) -> f64 {
        if self.error_radius <= 0.0 {
            return 1.0;
        }
        let Some(w0) = self.bins.get(&key).and_then(|b| b.mean_precision()) else {
            return 1.0;
        };
        let n: f64 = self
            .sharing(key)
            .filter_map(|(_, b)| {
                b.mean_precision()
                    .map(|w| b.own_noise_count() as f64 * (w / w0).min(1.0))
            })
            .sum();
        n.max(1.0)
    }

    /// The occupied bins whose centres lie within the error radius of bin `key`'s (its own
    /// included).
    fn sharing(&self, key: (i64, i64)) -> impl Iterator<Item = (&(i64, i64), &Bin)> + '_ {
        let rb = self.error_radius / self.size;
        let r = rb.floor() as i64;
        (-r..=r).flat_map(move |di| {
            // Half-width of the disc's row `di`, in bins.
            let h = (rb * rb - (di * di) as f64).max(0.0).sqrt().floor() as i64;
            let (i, j) = (key.0 + di, key.1);
            self.bins.range((i, j - h)..=(i, j + h))
        })
    }

    /// `changed` grown by every bin whose [`Bins::share`] a change there alters (those within
    /// the error radius); `changed` itself when errors are independent.
    pub fn with_sharing(&self, changed: BTreeSet<(i64, i64)>) -> BTreeSet<(i64, i64)> {
        if self.error_radius <= 0.0 {
            return changed;
        }
        let mut out = changed.clone();
        for k in &changed {
            out.extend(self.sharing(*k).map(|(k, _)| *k));
        }
        out
    }

    /// The radius (m) within which own-noise errors are shared; 0 = independent.
    pub fn error_radius(&self) -> f64 {
        self.error_radius
    }

    /// Whether own-noise errors are taken as correlated (a positive error radius).
    pub fn correlated(&self) -> bool {
        self.error_radius > 0.0
    }

    /// Every bin as its precision-weighted observation ([`Bin::weighted`]), own-noise errors
    /// independent.
    pub fn weighted_observations(&self, model_var: f64) -> Vec<(f64, f64, f64, f64)> {
        self.bins.values().map(|b| b.weighted(model_var)).collect()
    }

    /// Every bin's own-noise points as one observation each ([`Bin::own_weighted`] with the
    /// bin's [`Bins::share`]).
    pub fn own_observations(&self) -> Vec<(f64, f64, f64, f64)> {
        self.bins
            .iter()
            .filter_map(|(k, b)| b.own_weighted(self.share(*k)))
            .collect()
    }

    /// Every bin's model-noise points as one observation each ([`Bin::model_mean`]).
    pub fn model_observations(&self, model_var: f64) -> Vec<(f64, f64, f64, f64)> {
        self.bins
            .values()
            .filter_map(|b| b.model_mean(model_var))
            .collect()
    }

    /// Number of occupied bins.
    pub fn len(&self) -> usize {
        self.bins.len()
    }

    /// Whether no bin holds a point.
    pub fn is_empty(&self) -> bool {
        self.bins.is_empty()
    }

    /// Number of points ever added.
    pub fn points(&self) -> u64 {
        self.points
    }

    /// Mean depth of all points added (the GP's constant prior mean).
    pub fn mean_depth(&self) -> f64 {
        if self.points == 0 {
            0.0
        } else {
            self.depth_sum / self.points as f64
        }
    }

    /// Key of the bin holding `(x, y)`.
    pub fn key(&self, x: f64, y: f64) -> (i64, i64) {
        (
            (x / self.size).floor() as i64,
            (y / self.size).floor() as i64,
        )
    }

    /// Add one point (finite coordinates and depth assumed: callers validate).
    pub fn add(&mut self, p: &DepthPoint) {
        self.add_keyed(self.key(p.x, p.y), p);
    }

    /// Add one point to the bin `key` (the caller's key, e.g. a fine bin's key divided by a
    /// coarsening factor, so fine and coarse bins always nest exactly).
    pub fn add_keyed(&mut self, key: (i64, i64), p: &DepthPoint) {
        self.bins.entry(key).or_default().add(p);
        self.changed.insert(key);
        self.points += 1;
        self.depth_sum += p.depth;
    }

    /// Bins `factor` times larger on a side holding the same points: fine bin `(i, j)` goes
    /// to `(⌊i/factor⌋, ⌊j/factor⌋)`. Every coarse bin is marked changed.
    pub fn coarsened(&self, factor: i64) -> Bins {
        assert!(factor >= 1, "coarsening factor must be at least 1");
        let mut c = Bins::new(self.size * factor as f64);
        c.error_radius = self.error_radius;
        for (&(i, j), b) in &self.bins {
            let key = (i.div_euclid(factor), j.div_euclid(factor));
            c.bins.entry(key).or_default().merge(b);
        }
        c.changed = c.bins.keys().copied().collect();
        c.points = self.points;
        c.depth_sum = self.depth_sum;
        c
    }

    /// The occupied bins, in key order.
    pub fn iter(&self) -> impl Iterator<Item = &Bin> {
        self.bins.values()
    }

    /// One observation per bin (see `push_bin`).
    pub fn to_training(&self) -> TrainingSet {
        let mut t = TrainingSet::default();
        for (k, b) in &self.bins {
            push_bin(&mut t, b, self.share(*k));
        }
        t
    }

    /// Like [`Bins::to_training`] for the bins whose square meets `[x0, x1] × [y0, y1]`, in
    /// the same relative order (so neighbourhood tie-breaks match the full set's).
    pub fn to_training_in(&self, x0: f64, y0: f64, x1: f64, y1: f64) -> TrainingSet {
        self.keyed_training_in(x0, y0, x1, y1).0
    }

    /// [`Bins::to_training_in`] with each observation's bin key.
    pub fn keyed_training_in(
        &self,
        x0: f64,
        y0: f64,
        x1: f64,
        y1: f64,
    ) -> (TrainingSet, Vec<(i64, i64)>) {
        let key = |v: f64| (v / self.size).floor() as i64;
        let (i0, i1, j0, j1) = (key(x0), key(x1), key(y0), key(y1));
        let (mut t, mut keys) = (TrainingSet::default(), Vec::new());
        if i1 < i0 || j1 < j0 {
            return (t, keys);
        }
        for i in i0..=i1 {
            for (k, b) in self.bins.range((i, j0)..=(i, j1)) {
                push_bin(&mut t, b, self.share(*k));
                keys.push(*k);
            }
        }
        (t, keys)
    }

    /// [`Bins::to_training`] with each observation's bin key.
    pub fn keyed_training(&self) -> (TrainingSet, Vec<(i64, i64)>) {
        let mut t = TrainingSet::default();
        for (k, b) in &self.bins {
            push_bin(&mut t, b, self.share(*k));
        }
        (t, self.bins.keys().copied().collect())
    }

    /// The bins changed since the last call, and forget them.
    pub fn take_changed(&mut self) -> BTreeSet<(i64, i64)> {
        std::mem::take(&mut self.changed)
    }
}

/// A bin as one GP observation. Points that all carry their own noise enter as their
/// precision-weighted observation (a precise near-range point is not swamped by a noisy
/// far-range one of another line sharing the bin; centroid and depth share the weights, so
/// it stays exact on a plane); points of the model's noise as their plain mean with `σn²/c`,
/// which learning differentiates through. A bin mixing both (a rare merge of sources) keeps the
/// plain mean and the exact variance of that mean, because the best weights would need σn.
/// `share`: the own-noise errors' sharing ([`Bins::share`]), which scales their variance.
fn push_bin(t: &mut TrainingSet, b: &Bin, share: f64) {
    if b.model_noise_count == 0 {
        // No model-noise points: the model variance does not enter the weights.
        if let Some((x, y, z, v)) = b.own_weighted(share) {
            t.push([x, y, 0.0], z, 0.0, v);
            return;
        }
    }
    let (x, y) = b.centroid();
    let (s, f) = b.noise();
    t.push([x, y, 0.0], b.mean_depth(), s, f * share);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bin_weights_its_points_by_their_precision() {
        let mut b = Bin::default();
        let mut p = DepthPoint::new(1.0, 2.0, 10.0);
        p.noise_var = Some(0.01);
        b.add(&p);
        let mut q = DepthPoint::new(3.0, 2.0, 16.0);
        q.noise_var = Some(0.04);
        b.add(&q);
        b.add(&DepthPoint::new(2.0, 4.0, 12.0)); // model noise
        let (x, y, z, v) = b.weighted(0.04);
        // Weights 100, 25, 25.
        let close = |a: f64, e: f64| (a - e).abs() < 1e-12;
        assert!(close(v, 1.0 / 150.0), "{v}");
        assert!(close(z, (1000.0 + 400.0 + 300.0) / 150.0), "{z}");
        assert!(
            close(x, (100.0 + 75.0 + 50.0) / 150.0) && close(y, (200.0 + 50.0 + 100.0) / 150.0)
        );
        // Merging keeps it: two halves give the whole.
        let (mut h1, mut h2) = (Bin::default(), Bin::default());
        h1.add(&p);
        h2.add(&q);
        h2.add(&DepthPoint::new(2.0, 4.0, 12.0));
        h1.merge(&h2);
        let w = h1.weighted(0.04);
        assert!(close(w.2, z) && close(w.3, v));
    }

    #[test]
    fn bins_average_points_and_divide_the_noise() {
        let mut b = Bins::new(1.0);
        b.add(&DepthPoint::new(0.2, 0.2, 10.0));
        b.add(&DepthPoint::new(0.6, 0.4, 12.0));
        let mut known = DepthPoint::new(0.5, 0.9, 11.0);
        known.noise_var = Some(0.09);
        b.add(&known);
        b.add(&DepthPoint::new(-0.5, 0.5, 7.0));
        assert_eq!((b.len(), b.points()), (2, 4));
        assert_eq!(b.mean_depth(), 10.0);
        let t = b.to_training();
        // BTreeMap order: bin (-1, 0) first.
        assert_eq!(t.depths, vec![7.0, 11.0]);
        let (x, y) = (t.inputs[1][0], t.inputs[1][1]);
        assert!((x - 1.3 / 3.0).abs() < 1e-12 && (y - 0.5).abs() < 1e-12);
        assert!((t.noise_scale[1] - 2.0 / 9.0).abs() < 1e-12);
        assert!((t.noise_fixed[1] - 0.01).abs() < 1e-12);
        let (part, keys) = b.keyed_training_in(0.0, 0.0, 0.5, 0.5);
        assert_eq!((part.depths, keys), (vec![11.0], vec![(0, 0)]));
        assert_eq!(b.take_changed().len(), 2);
        assert!(b.take_changed().is_empty());
        let bin = b.iter().nth(1).unwrap();
        assert!((bin.spread() - (2.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn a_bin_of_points_with_their_own_noise_enters_as_its_weighted_observation() {
        // A precise near-range point and a noisy far-range point of another line in one bin:
        // the observation stays close to the precise one, its variance below the better one's.
        let mut b = Bins::new(1.0);
        let mut near = DepthPoint::new(0.2, 0.5, 10.0);
        near.noise_var = Some(0.01);
        let mut far = DepthPoint::new(0.8, 0.5, 13.0);
        far.noise_var = Some(1.0);
        b.add(&near);
        b.add(&far);
        let t = b.to_training();
        let w = 100.0 + 1.0;
        let close = |a: f64, e: f64| (a - e).abs() < 1e-12;
        assert!(close(t.depths[0], (1000.0 + 13.0) / w), "{}", t.depths[0]);
        assert!(close(t.inputs[0][0], (20.0 + 0.8) / w));
        assert!(close(t.noise_fixed[0], 1.0 / w) && t.noise_scale[0] == 0.0);
        // The plain mean would have said 11.5 m with variance 0.2525.
        assert!((t.depths[0] - 10.0).abs() < 0.05);
    }

    #[test]
    fn coarsened_bins_equal_bins_made_at_the_coarse_size() {
        let mut fine = Bins::new(0.5);
        let mut direct = Bins::new(1.5);
        for i in 0..200 {
            let x = (i as f64 * 0.731) % 7.0 - 3.0;
            let y = (i as f64 * 0.317) % 5.0 - 2.0;
            let mut p = DepthPoint::new(x, y, 10.0 + 0.1 * x - 0.05 * y);
            if i % 7 == 0 {
                p.noise_var = Some(0.01 + 0.001 * i as f64);
            }
            let k = fine.key(x, y);
            fine.add_keyed(k, &p);
            direct.add_keyed((k.0.div_euclid(3), k.1.div_euclid(3)), &p);
        }
        let c = fine.coarsened(3);
        assert!(c.len() < fine.len());
        assert_eq!((c.len(), c.points(), c.size()), (direct.len(), 200, 1.5));
        let (a, b) = (c.to_training(), direct.to_training());
        for k in 0..a.len() {
            assert!((a.inputs[k][0] - b.inputs[k][0]).abs() < 1e-12);
            assert!((a.inputs[k][1] - b.inputs[k][1]).abs() < 1e-12);
            assert!((a.depths[k] - b.depths[k]).abs() < 1e-12);
            assert!((a.noise_scale[k] - b.noise_scale[k]).abs() < 1e-12);
            assert!((a.noise_fixed[k] - b.noise_fixed[k]).abs() < 1e-12);
        }
        assert_eq!(c.clone().take_changed().len(), c.len());
    }

    #[test]
    fn an_error_share_counts_the_own_noise_points_within_the_radius() {
        let mut b = Bins::new(0.5);
        let mut pts = Vec::new();
        for i in 0..400 {
            let x = (i as f64 * 0.7311) % 9.0 - 4.0;
            let y = (i as f64 * 0.3172) % 7.0 - 3.0;
            let mut p = DepthPoint::new(x, y, 10.0);
            if i % 5 != 0 {
                p.noise_var = Some(0.04);
            }
            b.add(&p);
            pts.push(p);
        }
        assert_eq!(b.share((0, 0)), 1.0, "independent by default");
        b.set_error_radius(1.3);
        let centre = |k: (i64, i64)| ((k.0 as f64 + 0.5) * 0.5, (k.1 as f64 + 0.5) * 0.5);
        for k in [(0, 0), (-7, 3), (5, -5), (2, 1)] {
            // Brute force: own-noise points whose bin centre lies within 1.3 m of k's (all of
            // one precision here).
            let (cx, cy) = centre(k);
            let n = pts
                .iter()
                .filter(|p| p.noise_var.is_some())
                .filter(|p| {
                    let (x, y) = centre(b.key(p.x, p.y));
                    (x - cx).hypot(y - cy) <= 1.3 + 1e-9
                })
                .count();
            assert!((b.share(k) - (n as f64).max(1.0)).abs() < 1e-9, "bin {k:?}");
        }
        // Points of other precision count by their precision relative to the bin's, at most 1.
        let mut m = Bins::new(1.0);
        m.set_error_radius(1.0);
        let pt = |x: f64, v: f64| DepthPoint {
            noise_var: Some(v),
            ..DepthPoint::new(x, 0.5, 10.0)
        };
        for _ in 0..4 {
            m.add(&pt(0.5, 0.01)); // precise, bin (0, 0)
            m.add(&pt(1.5, 1.0)); // noisy, bin (1, 0)
        }
        assert!((m.share((0, 0)) - (4.0 + 4.0 * 0.01)).abs() < 1e-9);
        assert!((m.share((1, 0)) - 8.0).abs() < 1e-9);
        // A bin's shared observation: its own points' weighted mean, variance × share.
        let k = b.key(0.1, 0.1);
        let bin = b.bins[&k];
        let (_, _, z, v) = bin.own_weighted(b.share(k)).unwrap();
        assert!((z - 10.0).abs() < 1e-12);
        assert!((v - 0.04 / bin.own_noise_count() as f64 * b.share(k)).abs() < 1e-12);
        // A change touches the shares of the bins around it.
        let grown = b.with_sharing(std::iter::once(k).collect());
        assert!(grown.len() > 1 && grown.contains(&k));
        assert!(grown.iter().all(|g| {
            let ((x, y), (cx, cy)) = (centre(*g), centre(k));
            (x - cx).hypot(y - cy) <= 1.3 + 1e-9
        }));
    }
}

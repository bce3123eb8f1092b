//! Local GP approximation for large maps: each tile of neighbouring cells is predicted from
//! one neighbourhood of about `k` observations, factorised once.
//!
//! A plain k-nearest neighbourhood fails on sonar data (dense swaths, gaps between tracks):
//! all k neighbours come from the nearest swath, the far side of a gap is ignored and the
//! variance there is inflated. Here the candidates are all observations within `radius`
//! length scales of the tile (k-d tree in length-scale units), and when there are more than
//! `k` they are taken round-robin from the four quadrants around the tile centre, nearest
//! first, so every direction is represented.

use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;

use super::data::{InputPoint, TrainingSet};
use super::exact::{cholesky_jittered_with, noisy_kernel_matrix};
use super::hyper::Hyper;
use super::kernel::SeArd;
use super::GpError;

/// When fewer than `k` observations lie within the radius, the search widens to this many
/// times the radius (the map's reach for invalidation follows it).
pub const WIDEN: f64 = 2.0;

/// Per-query result, split so the prior mean can change without recomputation:
/// `mean = prior_mean · w + a`, with `a = k*ᵀ K⁻¹ y` and `w = 1 − k*ᵀ K⁻¹ 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellPrediction {
    /// `k*ᵀ K⁻¹ y`, m.
    pub a: f64,
    /// `1 − k*ᵀ K⁻¹ 1`: the prior mean's weight.
    pub w: f64,
    /// Latent variance, m².
    pub variance: f64,
}

impl CellPrediction {
    /// The predicted mean depth under `prior_mean`, m.
    pub fn mean(&self, prior_mean: f64) -> f64 {
        prior_mean * self.w + self.a
    }
}

/// Observations indexed for neighbourhood queries under fixed hyperparameters.
pub struct LocalGp {
    hyper: Hyper,
    kern: SeArd,
    data: TrainingSet,
    tree: ImmutableKdTree<f64, u32, 2, 32>,
    k: usize,
    radius: f64,
    thin: f64,
    /// Size of the whole data set this one may be a spatial part of.
    total: usize,
}

impl LocalGp {
    /// `k` neighbours per tile, candidates within `radius` length scales.
    pub fn new(hyper: &Hyper, data: TrainingSet, k: usize, radius: f64) -> Result<Self, GpError> {
        hyper.validate().map_err(GpError::Invalid)?;
        data.validate()?;
        if data.len() > u32::MAX as usize {
            return Err(GpError::Invalid("too many observations".into()));
        }
        let (ilx, ily) = (1.0 / hyper.length_scales[0], 1.0 / hyper.length_scales[1]);
        let scaled: Vec<[f64; 2]> = data
            .inputs
            .iter()
            .map(|p| [p[0] * ilx, p[1] * ily])
            .collect();
        Ok(LocalGp {
            hyper: hyper.clone(),
            kern: SeArd::new(hyper),
            tree: ImmutableKdTree::new_from_slice(&scaled),
            total: data.len(),
            data,
            k: k.max(1),
            radius,
            thin: 0.0,
        })
    }

    /// Spread the neighbourhood: skip candidates closer than `thin` × their distance from the
    /// tile centre to a point already taken in the same quadrant (0 = plain nearest).
    pub fn with_thinning(mut self, thin: f64) -> Self {
        self.thin = thin.max(0.0);
        self
    }

    /// This data is the part, near the tiles to be predicted, of a set of `total`
    /// observations: the "all of them when at most k" rule then follows the whole set.
    pub fn part_of(mut self, total: usize) -> Self {
        self.total = total.max(self.data.len());
        self
    }

    /// The observations.
    pub fn data(&self) -> &TrainingSet {
        &self.data
    }

    /// Indices of the neighbourhood of a tile centred at `(cx, cy)` whose cells lie within
    /// `half_diag` metres of the centre. With at most `k` observations in all, all of them.
    pub fn neighbourhood(&self, cx: f64, cy: f64, half_diag: f64) -> Vec<usize> {
        self.neighbourhood_widened(cx, cy, half_diag).0
    }

    /// [`LocalGp::neighbourhood`], and whether the search had to widen beyond the radius
    /// (then observations up to [`WIDEN`] × the radius away can change it).
    pub fn neighbourhood_widened(&self, cx: f64, cy: f64, half_diag: f64) -> (Vec<usize>, bool) {
        let n = self.data.len();
        if self.total <= self.k {
            return ((0..n).collect(), false);
        }
        let (lx, ly) = (self.hyper.length_scales[0], self.hyper.length_scales[1]);
        let q = [cx / lx, cy / ly];
        let r = self.radius + half_diag / lx.min(ly);
        let mut found = self.tree.within_unsorted::<SquaredEuclidean>(&q, r * r);
        let widened = found.len() < self.k;
        if widened {
            // Sparse data: widen the search (to [`WIDEN`] × the radius) so the neighbourhood
            // fills up with the nearest observations instead of stopping at the radius.
            let wide = self
                .tree
                .within_unsorted::<SquaredEuclidean>(&q, (WIDEN * r).powi(2));
            if wide.len() > found.len() {
                found = wide;
            }
        }
        if found.len() <= self.k {
            let mut idx: Vec<usize> = found.iter().map(|f| f.item as usize).collect();
            idx.sort_unstable();
            return (idx, widened);
        }
        let mut quads: [Vec<(f64, usize)>; 4] = Default::default();
        if self.thin > 0.0 {
            self.polar_representatives(&found, cx, cy, half_diag / lx.min(ly), &mut quads);
        }
        if quads.iter().map(Vec::len).sum::<usize>() < self.k {
            // Sparse: every candidate competes.
            quads.iter_mut().for_each(Vec::clear);
            for f in &found {
                let i = f.item as usize;
                let p = &self.data.inputs[i];
                let qd = usize::from(p[0] >= cx) + 2 * usize::from(p[1] >= cy);
                quads[qd].push((f.distance, i));
            }
        }
        for qv in quads.iter_mut() {
            // Ties broken by index, so selection is deterministic.
            qv.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        }
        // Round-robin over quadrants, nearest first; within a quadrant a candidate is skipped
        // while it lies closer than `thin · d` to one already taken (d = its distance from
        // the centre), so the k points spread along a swath instead of clumping at its edge.
        let mut out = Vec::with_capacity(self.k);
        let mut taken: [Vec<[f64; 2]>; 4] = Default::default();
        let mut skipped: Vec<(f64, usize)> = Vec::new();
        let mut pos = [0usize; 4];
        let (ilx, ily) = (1.0 / lx, 1.0 / ly);
        let t2 = self.thin * self.thin;
        'fill: while out.len() < self.k {
            let mut progressed = false;
            for q in 0..4 {
                while pos[q] < quads[q].len() {
                    let (d2, i) = quads[q][pos[q]];
                    pos[q] += 1;
                    let p = &self.data.inputs[i];
                    let sp = [p[0] * ilx, p[1] * ily];
                    let close = taken[q]
                        .iter()
                        .any(|a| (a[0] - sp[0]).powi(2) + (a[1] - sp[1]).powi(2) < t2 * d2);
                    if close {
                        skipped.push((d2, i));
                        continue;
                    }
                    taken[q].push(sp);
                    out.push(i);
                    progressed = true;
                    if out.len() == self.k {
                        break 'fill;
                    }
                    break;
                }
            }
            if !progressed {
                break;
            }
        }
        if out.len() < self.k {
            skipped.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            out.extend(skipped.iter().take(self.k - out.len()).map(|s| s.1));
        }
        out.sort_unstable();
        (out, widened)
    }

    /// Dense data: keep every candidate within the tile's reach (`inner`, length-scale units)
    /// and beyond it only the nearest of each polar cell (rings growing by `1 + thin`, about
    /// `thin`-radian sectors): an `O(n)` pre-filter so the thinned round-robin sorts a few
    /// hundred candidates instead of thousands.
    fn polar_representatives(
        &self,
        found: &[kiddo::NearestNeighbour<f64, u32>],
        cx: f64,
        cy: f64,
        inner: f64,
        quads: &mut [Vec<(f64, usize)>; 4],
    ) {
        let inner = inner.max(0.25);
        let inner2 = inner * inner;
        let sectors = ((std::f64::consts::FRAC_PI_2 / self.thin).ceil() as usize).max(1);
        let growth = (1.0 + self.thin).ln();
        let rings = (((self.radius + inner) / inner).ln() / growth).ceil() as usize + 1;
        let g2 = (1.0 + self.thin).powi(2);
        let edges2: Vec<f64> = (0..rings)
            .scan(inner2, |e, _| {
                *e *= g2;
                Some(*e)
            })
            .collect();
        let mut best: Vec<(f64, usize)> = vec![(f64::INFINITY, usize::MAX); 4 * rings * sectors];
        for f in found {
            let i = f.item as usize;
            let p = &self.data.inputs[i];
            let (dx, dy) = (p[0] - cx, p[1] - cy);
            let qd = usize::from(dx >= 0.0) + 2 * usize::from(dy >= 0.0);
            if f.distance <= inner2 {
                quads[qd].push((f.distance, i));
                continue;
            }
            // Ring r holds distances below inner·(1 + thin)^(r+1): a short scan, no logarithm.
            let ring = edges2
                .iter()
                .position(|&e| f.distance < e)
                .unwrap_or(rings - 1);
            let t = dy.abs() / (dx.abs() + dy.abs()).max(f64::MIN_POSITIVE);
            let sector = ((t * sectors as f64) as usize).min(sectors - 1);
            let slot = &mut best[(qd * rings + ring) * sectors + sector];
            if (f.distance, i) < *slot {
                *slot = (f.distance, i);
            }
        }
        for (c, &(d2, i)) in best.iter().enumerate() {
            if i != usize::MAX {
                quads[c / (rings * sectors)].push((d2, i));
            }
        }
    }

    /// Predict `queries` from the neighbourhood `nb` with one factorisation.
    pub fn predict_with(
        &self,
        nb: &[usize],
        queries: &[InputPoint],
    ) -> Result<Vec<CellPrediction>, GpError> {
        if nb.is_empty() {
            return Ok(queries
                .iter()
                .map(|_| CellPrediction {
                    a: 0.0,
                    w: 1.0,
                    variance: self.kern.signal_var,
                })
                .collect());
        }
        let sub = self.data.subset(nb);
        let noise = self.hyper.noise_std;
        let kmat = noisy_kernel_matrix(&self.kern, &sub, noise);
        let (m, nq) = (sub.len(), queries.len());
        // Fast path: our own in-place factorisation; the jittered retry only when it fails.
        let mut ls = kmat.as_slice().to_vec();
        if !cholesky_in_place(&mut ls, m) {
            let (chol, _) =
                cholesky_jittered_with(kmat, || noisy_kernel_matrix(&self.kern, &sub, noise))?;
            ls.copy_from_slice(chol.l_dirty().as_slice());
        }
        // One forward substitution for [K*, y, 1]: with v = L⁻¹k*, a = vᵀL⁻¹y, 1 − w = vᵀL⁻¹1
        // and the variance reduction is ‖v‖². Right-hand sides are stored row-major (row i =
        // observation i) so each step updates whole contiguous rows: the inner loop runs over
        // all right-hand sides at once and vectorises.
        let r = nq + 2;
        let mut x = vec![0.0f64; m * r];
        // A tile's queries form a small grid: with a plain kernel k* factors into an x part
        // and a y part, so per observation one exp per distinct x and per distinct y suffices.
        let grid = (self.kern.dim() == 2)
            .then(|| query_grid(queries))
            .flatten();
        let (ilx, ily) = (
            self.kern.inv_ls[0],
            *self.kern.inv_ls.get(1).unwrap_or(&0.0),
        );
        let (mut ex, mut ey) = (Vec::new(), Vec::new());
        for (i, row) in x.chunks_exact_mut(r).enumerate() {
            let p = &sub.inputs[i];
            match &grid {
                Some((xs, ys, at)) => {
                    ex.clear();
                    ex.extend(xs.iter().map(|&qx| {
                        let d = (p[0] - qx) * ilx;
                        self.kern.signal_var * (-0.5 * d * d).exp()
                    }));
                    ey.clear();
                    ey.extend(ys.iter().map(|&qy| {
                        let d = (p[1] - qy) * ily;
                        (-0.5 * d * d).exp()
                    }));
                    for (v, &(a, b)) in row.iter_mut().zip(at) {
                        *v = ex[a as usize] * ey[b as usize];
                    }
                }
                None => {
                    for (v, q) in row.iter_mut().zip(queries) {
                        *v = self.kern.k(p, q);
                    }
                }
            }
            row[nq] = sub.depths[i];
            row[nq + 1] = 1.0;
        }
        let Some(red) = forward_and_reduce(&ls, m, &mut x, r) else {
            return Err(GpError::NotPositiveDefinite(0.0));
        };
        let (a, rest) = red.split_at(nq);
        let (w1, vv) = rest.split_at(nq);
        Ok((0..nq)
            .map(|j| CellPrediction {
                a: a[j],
                w: 1.0 - w1[j],
                variance: (self.kern.signal_var - vv[j]).max(0.0),
            })
            .collect())
    }

    /// Predict a tile of `queries` centred at `(cx, cy)`: neighbourhood, then one solve.
    pub fn predict_tile(
        &self,
        cx: f64,
        cy: f64,
        half_diag: f64,
        queries: &[InputPoint],
    ) -> Result<Vec<CellPrediction>, GpError> {
        let nb = self.neighbourhood(cx, cy, half_diag);
        self.predict_with(&nb, queries)
    }
}

/// Distinct x and y values of `queries` and each query's pair of indices into them, when
/// that saves kernel evaluations (a grid-like tile), else `None`.
#[allow(clippy::type_complexity)]
fn query_grid(queries: &[InputPoint]) -> Option<(Vec<f64>, Vec<f64>, Vec<(u16, u16)>)> {
    let (mut xs, mut ys, mut at) = (Vec::<f64>::new(), Vec::<f64>::new(), Vec::new());
    let limit = (queries.len() / 2).clamp(1, u16::MAX as usize);
    for q in queries {
        let find = |v: &mut Vec<f64>, c: f64| match v.iter().position(|&u| u == c) {
            Some(i) => Some(i),
            None if v.len() < limit => {
                v.push(c);
                Some(v.len() - 1)
            }
            None => None,
        };
        let a = find(&mut xs, q[0])?;
        let b = find(&mut ys, q[1])?;
        at.push((a as u16, b as u16));
    }
    (xs.len() + ys.len() < queries.len()).then_some((xs, ys, at))
}

/// Lower Cholesky factor of the column-major `m × m` matrix `a`, in place (only the lower
/// triangle is read and written). Right-looking, so every inner loop runs down a contiguous
/// column. `false` when a pivot is not positive and finite.
fn cholesky_in_place(a: &mut [f64], m: usize) -> bool {
    #[cfg(target_arch = "x86_64")]
    if simd::avx2_fma() {
        // SAFETY: the CPU has AVX2 and FMA (checked just above).
        return unsafe { cholesky_avx2(a, m) };
    }
    cholesky_body::<false>(a, m)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn cholesky_avx2(a: &mut [f64], m: usize) -> bool {
    cholesky_body::<true>(a, m)
}

/// `x ← x − c·y` elementwise (fused when `FMA`: only inside AVX2+FMA code).
#[inline(always)]
fn axpy_neg<const FMA: bool>(x: &mut [f64], c: f64, y: &[f64]) {
    if FMA {
        for (a, b) in x.iter_mut().zip(y) {
            *a = (-c).mul_add(*b, *a);
        }
    } else {
        for (a, b) in x.iter_mut().zip(y) {
            *a -= c * b;
        }
    }
}

#[inline(always)]
fn cholesky_body<const FMA: bool>(a: &mut [f64], m: usize) -> bool {
    for k in 0..m {
        let d = a[k * m + k];
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        a[k * m + k] = d;
        let inv = 1.0 / d;
        a[k * m + k + 1..(k + 1) * m]
            .iter_mut()
            .for_each(|v| *v *= inv);
        let (head, tail) = a.split_at_mut((k + 1) * m);
        let colk = &head[k * m..];
        for (jj, colj) in tail.chunks_exact_mut(m).enumerate() {
            let j = k + 1 + jj;
            let c = colk[j];
            if c != 0.0 {
                axpy_neg::<FMA>(&mut colj[j..], c, &colk[j..]);
            }
        }
    }
    true
}

/// Forward substitution `X ← L⁻¹X` for the column-major factor `ls` (`m × m`) and the
/// row-major right-hand sides `x` (`m` rows of `r` = nq + 2: the queries' k*, then y, then
/// 1), then the per-query reductions `vᵀL⁻¹y` (nq values), `vᵀL⁻¹1` (nq), `‖v‖²` (nq).
/// `None` on a zero pivot.
fn forward_and_reduce(ls: &[f64], m: usize, x: &mut [f64], r: usize) -> Option<Vec<f64>> {
    #[cfg(target_arch = "x86_64")]
    if simd::avx2_fma() {
        // SAFETY: the CPU has AVX2 and FMA (checked just above).
        return unsafe { forward_avx2(ls, m, x, r) };
    }
    forward_body::<false>(ls, m, x, r)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn forward_avx2(ls: &[f64], m: usize, x: &mut [f64], r: usize) -> Option<Vec<f64>> {
    forward_body::<true>(ls, m, x, r)
}

#[inline(always)]
fn forward_body<const FMA: bool>(
    ls: &[f64],
    m: usize,
    x: &mut [f64],
    r: usize,
) -> Option<Vec<f64>> {
    // Each step updates whole contiguous rows: the inner loop runs over all right-hand
    // sides at once and vectorises.
    for i in 0..m {
        let d = ls[i * m + i];
        if d == 0.0 {
            return None;
        }
        let (done, rest) = x.split_at_mut((i + 1) * r);
        let xi = &mut done[i * r..];
        let inv = 1.0 / d;
        xi.iter_mut().for_each(|v| *v *= inv);
        let col = &ls[i * m + i + 1..(i + 1) * m];
        for (lji, xj) in col.iter().zip(rest.chunks_exact_mut(r)) {
            axpy_neg::<FMA>(xj, *lji, xi);
        }
    }
    let nq = r - 2;
    let (mut a, mut w1, mut vv) = (vec![0.0; nq], vec![0.0; nq], vec![0.0; nq]);
    for row in x.chunks_exact(r) {
        let (yt, ot) = (row[nq], row[nq + 1]);
        for j in 0..nq {
            let v = row[j];
            if FMA {
                a[j] = v.mul_add(yt, a[j]);
                w1[j] = v.mul_add(ot, w1[j]);
                vv[j] = v.mul_add(v, vv[j]);
            } else {
                a[j] += v * yt;
                w1[j] += v * ot;
                vv[j] += v * v;
            }
        }
    }
    a.extend(w1);
    a.extend(vv);
    Some(a)
}

/// Run-time CPU feature checks for the vectorised kernels.
#[cfg(target_arch = "x86_64")]
mod simd {
    /// AVX2 and FMA available (the kernels then use 256-bit fused arithmetic).
    pub fn avx2_fma() -> bool {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::ExactGp;

    fn data(n: usize) -> TrainingSet {
        let mut t = TrainingSet::default();
        for i in 0..n {
            let x = (i as f64 * 7.31) % 30.0;
            let y = (i as f64 * 3.17) % 20.0;
            t.push([x, y, 0.0], 8.0 + (x / 6.0).sin() + 0.1 * y, 1.0, 0.0);
        }
        t
    }

    #[test]
    fn with_k_at_least_n_it_equals_the_exact_gp() {
        let d = data(80);
        let h = Hyper::new(1.1, 0.2, vec![5.0, 3.0]);
        let local = LocalGp::new(&h, d.clone(), 80, 0.1).unwrap();
        let q: Vec<InputPoint> = (0..25)
            .map(|j| [j as f64 * 1.3, 10.0 + (j as f64).sin() * 8.0, 0.0])
            .collect();
        let got = local.predict_tile(15.0, 10.0, 30.0, &q).unwrap();
        let exact = ExactGp::fit(&h, &d).unwrap();
        let (mean, var) = exact.predict(&q);
        for (j, c) in got.iter().enumerate() {
            assert!((c.mean(d.mean_depth()) - mean[j]).abs() < 1e-9, "{j}");
            assert!((c.variance - var[j]).abs() < 1e-9, "{j}");
        }
    }

    #[test]
    fn own_cholesky_matches_nalgebra_and_refuses_indefinite_matrices() {
        let d = data(40);
        let h = Hyper::new(1.1, 0.2, vec![5.0, 3.0]);
        let k = noisy_kernel_matrix(&SeArd::new(&h), &d, 0.2);
        let mut a = k.as_slice().to_vec();
        assert!(cholesky_in_place(&mut a, 40));
        let want = nalgebra::Cholesky::new(k).unwrap().l();
        for j in 0..40 {
            for i in j..40 {
                assert!((a[j * 40 + i] - want[(i, j)]).abs() < 1e-12, "{i} {j}");
            }
        }
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_in_place(&mut bad, 2));
    }

    #[test]
    fn neighbourhood_sees_all_four_quadrants() {
        // Dense data to the west of the tile, sparse to the east: a plain kNN takes only the
        // west; the balanced neighbourhood takes the east too.
        let mut t = TrainingSet::default();
        for i in 0..400 {
            t.push(
                [
                    -1.0 - (i % 20) as f64 * 0.2,
                    (i / 20) as f64 * 0.5 - 5.0,
                    0.0,
                ],
                0.0,
                1.0,
                0.0,
            );
        }
        for i in 0..8 {
            t.push([6.0, i as f64 * 2.0 - 7.0, 0.0], 0.0, 1.0, 0.0);
        }
        let h = Hyper::new(1.0, 0.1, vec![4.0, 4.0]);
        let l = LocalGp::new(&h, t.clone(), 40, 3.0).unwrap();
        let nb = l.neighbourhood(0.0, 0.0, 1.0);
        assert_eq!(nb.len(), 40);
        let east = nb.iter().filter(|&&i| t.inputs[i][0] > 0.0).count();
        assert_eq!(east, 8, "all eastern points are taken");
    }
}

//! Hyperparameter learning: maximise the log marginal likelihood in log space with L-BFGS,
//! inside box bounds (via a smooth sigmoid map), from a data-driven start plus seeded random
//! restarts, on a seeded subsample of at most `learn_points` observations.
//!
//! Above [`BLOCK`] observations the objective is the block-composite likelihood: the subsample
//! is split into compact spatial blocks and their exact LMLs are summed. It keeps each
//! evaluation `O(n·BLOCK²)` instead of `O(n³)` while every block still sees points at all
//! lags up to a few length scales.

use rand::seq::index::sample;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::config::MapConfig;
use super::data::TrainingSet;
use super::dense;
use super::exact::ExactGp;
use super::hyper::Hyper;
use super::GpError;

/// Largest block the composite likelihood factorises exactly.
pub const BLOCK: usize = 200;

/// Bounds and budget of one learning run.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnOptions {
    /// Most points looked at (a seeded subsample).
    pub learn_points: usize,
    /// Random restarts of the optimiser besides the data-driven start.
    pub restarts: usize,
    /// Seed of the subsample and the restarts.
    pub seed: u64,
    /// Bounds on σf, m.
    pub signal_std: (f64, f64),
    /// Bounds on σn, m.
    pub noise_std: (f64, f64),
    /// Bounds per length scale (2 or 3 entries: the model's input dimension).
    pub length_scales: Vec<(f64, f64)>,
}

impl LearnOptions {
    /// Plain 2-D learning with the `[map]` bounds.
    pub fn plain(cfg: &MapConfig, seed: u64) -> Self {
        let ls = (cfg.length_scale_min, cfg.length_scale_max);
        LearnOptions {
            learn_points: cfg.learn_points,
            restarts: cfg.restarts,
            seed,
            signal_std: (1e-3, 100.0),
            noise_std: (cfg.noise_std_min, cfg.noise_std_max),
            length_scales: vec![ls, ls],
        }
    }

    /// Augmented `(x, y, z̄)` learning: x/y length scales capped at
    /// `augmented_xy_factor` × the plain model's, so depth cannot explain everything.
    pub fn augmented(cfg: &MapConfig, seed: u64, plain: &Hyper) -> Self {
        let mut o = Self::plain(cfg, seed);
        o.length_scales = plain.length_scales[..2]
            .iter()
            .map(|&l| {
                let hi = (l * cfg.augmented_xy_factor).min(cfg.length_scale_max);
                (cfg.length_scale_min.min(hi * 0.5), hi)
            })
            .collect();
        o.length_scales.push((0.01, 1000.0));
        o
    }
}

/// Learn hyperparameters for `data` (inputs of dimension `opts.length_scales.len()`).
/// Above [`BLOCK`] points the block-composite optimum is polished on the exact likelihood.
/// The result carries the exact log marginal likelihood of the subsample it was learned on
/// as `log_marginal_likelihood` (the composite objective is only logged).
pub fn learn(data: &TrainingSet, opts: &LearnOptions) -> Result<Hyper, GpError> {
    data.validate()?;
    if data.len() < 3 {
        return Err(GpError::Invalid(format!(
            "{} observations: need at least 3 to learn hyperparameters",
            data.len()
        )));
    }
    let dim = opts.length_scales.len();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let sub = if data.len() > opts.learn_points {
        let mut idx = sample(&mut rng, data.len(), opts.learn_points).into_vec();
        idx.sort_unstable();
        data.subset(&idx)
    } else {
        data.clone()
    };
    let blocks = spatial_blocks(&sub, BLOCK);
    let mean = sub.mean_depth();
    let objective = Objective { blocks, mean, dim };

    let mut bounds = vec![opts.signal_std, opts.noise_std];
    bounds.extend(opts.length_scales.iter().copied());
    let bounds: Vec<(f64, f64)> = bounds.iter().map(|(a, b)| (a.ln(), b.ln())).collect();
    let start = data_driven_start(&sub, dim);
    let mut starts = vec![start.clone()];
    for _ in 0..opts.restarts {
        starts.push(
            start
                .iter()
                .map(|&t| t + rng.sample::<f64, _>(StandardNormal))
                .collect(),
        );
    }

    // Every start gets a short screening run on the composite objective; the best one runs
    // on to convergence. Restarts guard against a poor basin, not against a few nats, so
    // they need not all be converged.
    let mut best: Option<Run> = None;
    for (s, th0) in starts.iter().enumerate() {
        let Some(run) = maximise(
            &objective,
            th0,
            &bounds,
            SCREEN_ITERATIONS,
            Vec::new(),
            TOLERANCE,
        ) else {
            tracing::debug!(start = s, "start failed to evaluate");
            continue;
        };
        tracing::debug!(
            start = s,
            objective = run.value,
            evals = run.evals,
            "learning start screened"
        );
        if best.as_ref().is_none_or(|b| run.value > b.value) {
            best = Some(run);
        }
    }
    let best = best.ok_or_else(|| {
        GpError::Invalid("the likelihood could not be evaluated at any optimiser start".into())
    })?;
    let best = if best.converged {
        best
    } else {
        let th = best.theta.clone();
        maximise(
            &objective,
            &th,
            &bounds,
            COMPOSITE_ITERATIONS,
            best.history.clone(),
            TOLERANCE,
        )
        .filter(|r| r.value >= best.value)
        .unwrap_or(best)
    };
    tracing::debug!(
        objective = best.value,
        evals = best.evals,
        "composite optimum"
    );
    let composite = best.value;
    let mut th = best.theta.clone();
    let mut lml = None;
    // The composite optimum is near, not at, the exact one: polish on the exact LML of the
    // whole subsample (one factorisation of at most `learn_points` per trial point). The
    // composite run's curvature pairs seed the quasi-Newton model, so the first exact step
    // is already a Newton-like one and few steps are needed.
    if objective.blocks.len() > 1 {
        let exact = Objective {
            blocks: vec![sub.clone()],
            mean,
            dim,
        };
        if let Some(r) = maximise(
            &exact,
            &th,
            &bounds,
            POLISH_ITERATIONS,
            best.history,
            POLISH_TOLERANCE,
        ) {
            tracing::debug!(
                composite,
                exact = r.value,
                evals = r.evals,
                "polished on the exact likelihood"
            );
            th = r.theta;
            lml = Some(r.value);
        }
    } else {
        lml = Some(composite);
    }
    let lml = match lml {
        Some(l) => l,
        None => Objective {
            blocks: vec![sub.clone()],
            mean,
            dim,
        }
        .value(&th)
        .ok_or(GpError::NonFinite("log marginal likelihood"))?,
    };
    let mut h = Hyper::from_log(&th);
    h.log_marginal_likelihood = Some(lml);
    tracing::info!(?h, points = sub.len(), composite, "learned hyperparameters");
    Ok(h)
}

/// L-BFGS steps of each start's screening run on the composite objective.
pub const SCREEN_ITERATIONS: usize = 12;
/// Further steps of the best start on the composite objective.
pub const COMPOSITE_ITERATIONS: usize = 60;
/// Steps of the exact-likelihood polish after the composite optimisation.
pub const POLISH_ITERATIONS: usize = 8;
/// The composite runs stop when a step gains (or the quasi-Newton model predicts) less than
/// this, nats.
pub const TOLERANCE: f64 = 0.01;
/// The exact polish stops when a step gains, or the quasi-Newton model predicts, less than
/// this, nats: the learner must be within a nat of the exact optimum, each step costs a
/// factorisation and an inverse of `learn_points`, and near the optimum the gains shrink
/// geometrically (ratio about ⅓ measured), so what is left is about this much.
pub const POLISH_TOLERANCE: f64 = 0.2;

/// One optimiser run, in log coordinates.
struct Run {
    value: f64,
    theta: Vec<f64>,
    /// The final L-BFGS curvature pairs (unbounded coordinates), to warm-start another run.
    history: History,
    converged: bool,
    evals: usize,
}

/// Maximise `obj` from `th0` (log coordinates) inside `bounds` by L-BFGS through a sigmoid
/// map, the quasi-Newton model seeded with `history`.
fn maximise(
    obj: &Objective,
    th0: &[f64],
    bounds: &[(f64, f64)],
    iterations: usize,
    history: History,
    tol: f64,
) -> Option<Run> {
    let u0: Vec<f64> = th0
        .iter()
        .zip(bounds)
        .map(|(&t, &(lo, hi))| to_unbounded(t, lo, hi))
        .collect();
    let p = Bounded { obj, bounds };
    let r = lbfgs(&p, u0, iterations, history, tol)?;
    Some(Run {
        value: -r.value,
        theta: p.theta(&r.x),
        history: r.history,
        converged: r.converged,
        evals: r.evals,
    })
}

/// `−obj` in unbounded coordinates `u` (θ = lo + (hi − lo)·sigmoid(u)), for the minimiser.
struct Bounded<'a> {
    obj: &'a Objective,
    bounds: &'a [(f64, f64)],
}

impl Bounded<'_> {
    fn theta(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(self.bounds)
            .map(|(&v, &(lo, hi))| lo + (hi - lo) * sigmoid(v))
            .collect()
    }
}

impl Problem for Bounded<'_> {
    type Fit = Vec<ExactGp>;

    fn value(&self, u: &[f64]) -> Option<(f64, Self::Fit)> {
        let (l, fits) = self.obj.fit(&self.theta(u))?;
        Some((-l, fits))
    }

    fn gradient(&self, u: &[f64], fits: Self::Fit) -> Option<Vec<f64>> {
        let g = self.obj.gradient(&fits)?;
        // Chain rule through the sigmoid; minimise −LML.
        Some(
            u.iter()
                .zip(self.bounds)
                .zip(&g)
                .map(|((&v, &(lo, hi)), &gt)| {
                    let s = sigmoid(v);
                    -gt * (hi - lo) * s * (1.0 - s)
                })
                .collect(),
        )
    }
}

struct Objective {
    blocks: Vec<TrainingSet>,
    mean: f64,
    dim: usize,
}

impl Objective {
    /// Run `f` on every block (on threads when there are several: small blocks gain
    /// nothing from threads inside; one large block is threaded inside), in block order.
    fn per_block<T: Send>(&self, f: impl Fn(usize, usize) -> Option<T> + Sync) -> Option<Vec<T>> {
        let threads = dense::default_threads();
        let n = self.blocks.len();
        if n == 1 {
            return Some(vec![f(0, threads)?]);
        }
        let t = threads.min(n).max(1);
        let mut out: Vec<Option<T>> = (0..n).map(|_| None).collect();
        let f = &f;
        std::thread::scope(|s| {
            // Interleaved, so blocks of unequal size balance.
            let mut slots: Vec<Vec<(usize, &mut Option<T>)>> = (0..t).map(|_| Vec::new()).collect();
            for (b, o) in out.iter_mut().enumerate() {
                slots[b % t].push((b, o));
            }
            for v in slots {
                s.spawn(move || {
                    for (b, o) in v {
                        *o = f(b, 1);
                    }
                });
            }
        });
        out.into_iter().collect()
    }

    /// Every block conditioned at `theta`, and the summed exact LML; `None` if a block cannot
    /// be factorised or the value is not finite.
    fn fit(&self, theta: &[f64]) -> Option<(f64, Vec<ExactGp>)> {
        let h = Hyper::from_log(theta);
        let fits =
            self.per_block(|b, t| ExactGp::fit_threads(&h, &self.blocks[b], self.mean, t).ok())?;
        let l: f64 = fits.iter().map(ExactGp::log_marginal_likelihood).sum();
        l.is_finite().then_some((l, fits))
    }

    /// The objective's value only.
    fn value(&self, theta: &[f64]) -> Option<f64> {
        self.fit(theta).map(|(l, _)| l)
    }

    /// Log-space gradient of the summed LML at the fitted blocks.
    fn gradient(&self, fits: &[ExactGp]) -> Option<Vec<f64>> {
        let parts = self.per_block(|b, t| Some(fits[b].lml_gradient_threads(t)))?;
        let mut g = vec![0.0; 2 + self.dim];
        for gb in parts {
            for (a, v) in g.iter_mut().zip(gb) {
                *a += v;
            }
        }
        g.iter().all(|v| v.is_finite()).then_some(g)
    }
}

/// Split into compact blocks of at most `max` points by recursive median cuts across the
/// wider side.
pub fn spatial_blocks(data: &TrainingSet, max: usize) -> Vec<TrainingSet> {
    let mut out = Vec::new();
    let mut stack = vec![(0..data.len()).collect::<Vec<usize>>()];
    while let Some(mut idx) = stack.pop() {
        if idx.len() <= max {
            out.push(data.subset(&idx));
            continue;
        }
        let span = |d: usize| {
            let (lo, hi) = idx.iter().fold((f64::MAX, f64::MIN), |(lo, hi), &i| {
                let v = data.inputs[i][d];
                (lo.min(v), hi.max(v))
            });
            hi - lo
        };
        let d = if span(0) >= span(1) { 0 } else { 1 };
        let mid = idx.len() / 2;
        idx.select_nth_unstable_by(mid, |&a, &b| {
            data.inputs[a][d].total_cmp(&data.inputs[b][d])
        });
        let right = idx.split_off(mid);
        stack.push(right);
        stack.push(idx);
    }
    out
}

/// Start from the data: σf = depth spread, σn = a tenth of it, ℓ = a tenth of the extent
/// (and the spread of z̄ for the depth coordinate).
fn data_driven_start(d: &TrainingSet, dim: usize) -> Vec<f64> {
    let n = d.len() as f64;
    let m = d.mean_depth();
    let sd = (d.depths.iter().map(|z| (z - m).powi(2)).sum::<f64>() / n)
        .sqrt()
        .max(1e-2);
    let mut th = vec![sd.ln(), (0.1 * sd).ln()];
    for k in 0..dim {
        let (lo, hi) = d.inputs.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
            (lo.min(p[k]), hi.max(p[k]))
        });
        let ext = (hi - lo).max(1e-2);
        th.push(if k < 2 { 0.1 * ext } else { 0.5 * ext }.ln());
    }
    th
}

fn sigmoid(v: f64) -> f64 {
    1.0 / (1.0 + (-v).exp())
}

fn to_unbounded(t: f64, lo: f64, hi: f64) -> f64 {
    let s = ((t - lo) / (hi - lo)).clamp(1e-6, 1.0 - 1e-6);
    (s / (1.0 - s)).ln()
}

/// L-BFGS curvature pairs `(s, y, 1/sᵀy)`, oldest first.
pub type History = Vec<(Vec<f64>, Vec<f64>, f64)>;

/// A function to minimise, evaluated in two stages so that line-search trials that are
/// rejected cost only the value: `value` keeps what `gradient` needs.
pub trait Problem {
    /// What an evaluation keeps for the gradient.
    type Fit;
    /// Value at `x` (`None`: cannot evaluate there).
    fn value(&self, x: &[f64]) -> Option<(f64, Self::Fit)>;
    /// Gradient at `x` from the value's by-products.
    fn gradient(&self, x: &[f64], fit: Self::Fit) -> Option<Vec<f64>>;
}

/// Result of [`lbfgs`].
pub struct Minimum {
    /// Value at the best point.
    pub value: f64,
    /// The best point.
    pub x: Vec<f64>,
    /// Curvature pairs at the end (to warm-start a related problem).
    pub history: History,
    /// Stopped on the tolerance (not on the iteration budget or a failed line search).
    pub converged: bool,
    /// Value evaluations made.
    pub evals: usize,
}

/// Minimise `p` by L-BFGS with a backtracking Armijo line search, from `x0` with the
/// quasi-Newton model seeded by `history`; stops when a step gains, or the model predicts
/// a gain, below `tol`. Returns the best point found.
pub fn lbfgs<P: Problem>(
    p: &P,
    x0: Vec<f64>,
    max_iter: usize,
    mut hist: History,
    tol: f64,
) -> Option<Minimum> {
    const M: usize = 6;
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let (mut fx, fit) = p.value(&x0)?;
    let mut evals = 1;
    let mut g = p.gradient(&x0, fit)?;
    let mut x = x0;
    let mut converged = false;
    hist.retain(|h| h.0.len() == x.len());
    for _ in 0..max_iter {
        // Two-loop recursion for the quasi-Newton direction.
        let mut q = g.clone();
        let mut alphas = Vec::with_capacity(hist.len());
        for (s, y, rho) in hist.iter().rev() {
            let a = rho * dot(s, &q);
            q.iter_mut().zip(y).for_each(|(qi, yi)| *qi -= a * yi);
            alphas.push(a);
        }
        let gamma = hist
            .last()
            .map(|(s, y, _)| dot(s, y) / dot(y, y))
            .unwrap_or_else(|| 1.0 / dot(&g, &g).sqrt().max(1.0));
        q.iter_mut().for_each(|v| *v *= gamma);
        for ((s, y, rho), a) in hist.iter().zip(alphas.iter().rev()) {
            let b = rho * dot(y, &q);
            q.iter_mut().zip(s).for_each(|(qi, si)| *qi += (a - b) * si);
        }
        let mut dir: Vec<f64> = q.iter().map(|v| -v).collect();
        let mut slope = dot(&g, &dir);
        if slope >= 0.0 {
            // Not a descent direction: fall back to steepest descent.
            hist.clear();
            dir = g.iter().map(|v| -v / dot(&g, &g).sqrt().max(1.0)).collect();
            slope = dot(&g, &dir);
        } else if !hist.is_empty() && -0.5 * slope < tol {
            // The quadratic model's whole predicted gain is below the tolerance.
            converged = true;
            break;
        }
        let mut step = 1.0;
        let mut accepted = None;
        for _ in 0..20 {
            let xn: Vec<f64> = x.iter().zip(&dir).map(|(a, d)| a + step * d).collect();
            evals += 1;
            if let Some((fnew, fit)) = p.value(&xn) {
                if fnew <= fx + 1e-4 * step * slope {
                    accepted = Some((xn, fnew, fit));
                    break;
                }
            }
            step *= 0.5;
        }
        let Some((xn, fnew, fit)) = accepted else {
            break;
        };
        tracing::trace!(
            evals,
            gain = fx - fnew,
            predicted = -0.5 * slope,
            step,
            "L-BFGS step"
        );
        if fx - fnew <= tol {
            // Converged: the gradient here would not be used.
            x = xn;
            fx = fnew;
            converged = true;
            break;
        }
        let Some(gnew) = p.gradient(&xn, fit) else {
            x = xn;
            fx = fnew;
            break;
        };
        let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = gnew.iter().zip(&g).map(|(a, b)| a - b).collect();
        let sy = dot(&s, &y);
        let done = gnew.iter().all(|v| v.abs() < 1e-6);
        x = xn;
        fx = fnew;
        g = gnew;
        if sy > 1e-12 {
            hist.push((s, y, 1.0 / sy));
            if hist.len() > M {
                hist.remove(0);
            }
        }
        if done {
            converged = true;
            break;
        }
    }
    Some(Minimum {
        value: fx,
        x,
        history: hist,
        converged,
        evals,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Rosenbrock;

    impl Problem for Rosenbrock {
        type Fit = ();
        fn value(&self, x: &[f64]) -> Option<(f64, ())> {
            let (a, b) = (x[0], x[1]);
            Some(((1.0 - a).powi(2) + 100.0 * (b - a * a).powi(2), ()))
        }
        fn gradient(&self, x: &[f64], _: ()) -> Option<Vec<f64>> {
            let (a, b) = (x[0], x[1]);
            Some(vec![
                -2.0 * (1.0 - a) - 400.0 * a * (b - a * a),
                200.0 * (b - a * a),
            ])
        }
    }

    #[test]
    fn lbfgs_finds_the_minimum_of_rosenbrock() {
        let m = lbfgs(&Rosenbrock, vec![-1.2, 1.0], 500, Vec::new(), 1e-14).unwrap();
        assert!(m.converged);
        let (v, x) = (m.value, m.x);
        assert!(v < 1e-8 && (x[0] - 1.0).abs() < 1e-3, "{v} {x:?}");
        // Warm-started with its own curvature pairs from near the minimum, it converges in
        // few evaluations.
        let warm = lbfgs(&Rosenbrock, vec![0.9, 0.8], 500, m.history, 1e-14).unwrap();
        assert!(warm.value < 1e-8, "{}", warm.value);
    }

    #[test]
    fn blocks_partition_the_data() {
        let mut t = TrainingSet::default();
        for i in 0..1000 {
            t.push(
                [(i * 37 % 101) as f64, (i * 11 % 53) as f64, 0.0],
                i as f64,
                1.0,
                0.0,
            );
        }
        let b = spatial_blocks(&t, 200);
        assert!(b.iter().all(|b| b.len() <= 200 && b.len() >= 100));
        let mut all: Vec<f64> = b.iter().flat_map(|b| b.depths.clone()).collect();
        all.sort_by(f64::total_cmp);
        assert_eq!(all, t.depths);
    }

    /// Draw `n` observations at seeded random inputs from the GP with hyperparameters `h`.
    pub(crate) fn draw_from_gp(h: &Hyper, n: usize, extent: f64, seed: u64) -> TrainingSet {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut t = TrainingSet::default();
        for _ in 0..n {
            let p = [
                rng.random::<f64>() * extent,
                rng.random::<f64>() * extent,
                0.0,
            ];
            t.push(p, 0.0, 1.0, 0.0);
        }
        let k = crate::gp::exact::noisy_kernel_matrix(&crate::gp::SeArd::new(h), &t, h.noise_std);
        let l = nalgebra::Cholesky::new(k).unwrap().unpack();
        let z = nalgebra::DVector::from_fn(n, |_, _| rng.sample::<f64, _>(StandardNormal));
        let y = l * z;
        t.depths = y.iter().map(|v| 10.0 + v).collect();
        t
    }

    #[test]
    fn learning_recovers_the_hyperparameters_of_a_known_gp() {
        let truth = Hyper::new(1.5, 0.1, vec![8.0, 4.0]);
        let data = draw_from_gp(&truth, 500, 60.0, 7);
        let cfg = MapConfig::default();
        let h = learn(&data, &LearnOptions::plain(&cfg, 3)).unwrap();
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        assert!(rel(h.length_scales[0], 8.0) < 0.25, "{h:?}");
        assert!(rel(h.length_scales[1], 4.0) < 0.25, "{h:?}");
        assert!(rel(h.signal_std, 1.5) < 0.3, "{h:?}");
        assert!(rel(h.noise_std, 0.1) < 0.3, "{h:?}");
        // The recorded figure is the exact LML at the result, and the polished optimum beats
        // the truth on it.
        let exact_at = |h: &Hyper| ExactGp::fit(h, &data).unwrap().log_marginal_likelihood();
        let truth_lml = exact_at(&truth);
        assert!((h.log_marginal_likelihood.unwrap() - exact_at(&h)).abs() < 1e-9);
        assert!(h.log_marginal_likelihood.unwrap() >= truth_lml - 1e-6);
    }
}

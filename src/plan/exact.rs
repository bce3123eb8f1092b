//! The exact objective: the GP's own posterior variance after a dive's simulated soundings,
//! with fixed hyperparameters (`plan.exact_*`), instead of the drop-off model.
//!
//! The planner does not see the soundings behind the map, only its variance `V_0`. So the
//! prior is taken to be the map itself: cell covariance `C(x, x') = s(x)·s(x')·ρ(x, x')` with
//! `s = √V_0` and `ρ` the SE correlation with the configured length scales — a valid
//! covariance whose diagonal is exactly `V_0`. A sounding at `p` observes `f(p) + ε`,
//! `ε ~ N(0, σn²)`. Dividing by `s(p)` gives a unit-variance GP `g = f/s` observed with noise
//! `σn²/V_0(p)`, which is [`ExactGp`] with signal 1 and per-point noise; the posterior
//! variance of `f(x)` is `V_0(x)·Var[g(x) | soundings]`. Soundings are simulated on a square
//! lattice (`exact_sample_spacing`) over both swath rectangles; their `s(p)` is that of the
//! cell containing `p` (the nearest edge cell outside the map). Dives are chosen by plain
//! greedy (the exact objective need not be submodular) and refined like the drop-off plan,
//! each evaluation a GP fit (so the refinement time limit matters more here).

use crate::gp::{ExactGp, Hyper, TrainingSet};
use crate::grid::GridMap;

use super::footprint::Swath;
use super::greedy::{plain, Gains};
use super::planner::PlanError;
use super::refine::TransectModel;
use super::transect::Transect;
use super::PlanConfig;

/// Refuse problems whose chosen dives carry more soundings than this (a fit is O(n³)).
pub const MAX_SOUNDINGS: usize = 4000;
/// Refuse maps with more cells than this (every evaluation predicts every cell).
pub const MAX_CELLS: usize = 40_000;

/// Simulated sounding positions of one transect: every `h` metres along track and across each
/// swath side, from `min` to `max`.
pub fn soundings(t: &Transect, swath: Swath, h: f64) -> Vec<[f64; 2]> {
    let (u, v) = (t.along(), t.left());
    let len = t.length();
    let na = (len / h + 1e-9).floor() as usize;
    let nr = ((swath.max - swath.min) / h + 1e-9).floor() as usize;
    let mut out = Vec::with_capacity((na + 1) * (nr + 1) * 2);
    for a in 0..=na {
        let s = a as f64 * h;
        for r in 0..=nr {
            let c = swath.min + r as f64 * h;
            for side in [1.0, -1.0] {
                out.push([
                    t.start[0] + u[0] * s + side * c * v[0],
                    t.start[1] + u[1] * s + side * c * v[1],
                ]);
            }
        }
    }
    out
}

/// The exact model of one map: unit-variance GP over whitened cells.
pub struct ExactModel<'a> {
    map: &'a GridMap,
    hyper: Hyper,
    swath: Swath,
    spacing: f64,
    cells: Vec<[f64; 3]>,
}

impl<'a> ExactModel<'a> {
    /// The exact objective on `map` with `cfg`'s swath and model settings.
    pub fn new(map: &'a GridMap, cfg: &PlanConfig) -> Self {
        ExactModel {
            map,
            hyper: Hyper::new(1.0, cfg.exact_noise_std, cfg.exact_length_scales.to_vec()),
            swath: Swath {
                min: cfg.swath_min,
                max: cfg.swath_max,
            },
            spacing: cfg.exact_sample_spacing,
            cells: (0..map.grid.len())
                .map(|k| {
                    let (x, y) = map.grid.centre_of(k);
                    [x, y, 0.0]
                })
                .collect(),
        }
    }

    fn v0_at(&self, p: [f64; 2]) -> f64 {
        let g = &self.map.grid;
        let i = (((p[0] - g.xmin) / g.res).floor().max(0.0) as usize).min(g.nx - 1);
        let j = (((p[1] - g.ymin) / g.res).floor().max(0.0) as usize).min(g.ny - 1);
        self.map.variance[g.index(i, j)]
    }

    /// Whitened training set of the soundings of `dives`.
    pub fn training(&self, dives: &[Transect]) -> TrainingSet {
        let mut ts = TrainingSet::default();
        for t in dives {
            for p in soundings(t, self.swath, self.spacing) {
                let v = self.v0_at(p);
                // A cell with zero prior variance is known: its soundings tell nothing.
                if v > 1e-12 {
                    ts.push([p[0], p[1], 0.0], 0.0, 1.0 / v, 0.0);
                }
            }
        }
        ts
    }

    /// ∑ posterior variance × cell area after the soundings of `dives`.
    pub fn variance_after(&self, dives: &[Transect]) -> Result<f64, PlanError> {
        let ts = self.training(dives);
        let area = self.map.grid.cell_area();
        if ts.is_empty() {
            return Ok(self.map.variance.iter().sum::<f64>() * area);
        }
        if ts.len() > MAX_SOUNDINGS {
            return Err(PlanError::Exact(format!(
                "{} simulated soundings is more than {MAX_SOUNDINGS}: use fewer or shorter dives, a larger plan.exact_sample_spacing, or --objective dropoff",
                ts.len()
            )));
        }
        let gp = ExactGp::fit_with_mean(&self.hyper, &ts, 0.0)
            .map_err(|e| PlanError::Exact(e.to_string()))?;
        let (_, var) = gp.predict(&self.cells);
        Ok(var
            .iter()
            .zip(&self.map.variance)
            .map(|(g, v0)| g * v0)
            .sum::<f64>()
            * area)
    }
}

struct ExactGains<'m, 'a> {
    model: &'m ExactModel<'a>,
    cands: &'m [Transect],
    chosen: Vec<Transect>,
    after: f64,
    error: Option<PlanError>,
}

impl Gains for ExactGains<'_, '_> {
    fn gain(&mut self, k: usize) -> f64 {
        if self.error.is_some() {
            return f64::NEG_INFINITY;
        }
        self.chosen.push(self.cands[k]);
        let r = self.model.variance_after(&self.chosen);
        self.chosen.pop();
        match r {
            Ok(v) => self.after - v,
            Err(e) => {
                self.error = Some(e);
                f64::NEG_INFINITY
            }
        }
    }
    fn commit(&mut self, k: usize) {
        self.chosen.push(self.cands[k]);
        match self.model.variance_after(&self.chosen) {
            Ok(v) => self.after = v,
            Err(e) => self.error = Some(e),
        }
    }
}

/// The exact objective as a [`TransectModel`], for refinement: the chosen dives and the
/// posterior variance they leave. A GP failure makes every move look useless (never taken)
/// and is kept in `error`.
pub struct ExactState<'m, 'a> {
    /// The model the variances come from.
    pub model: &'m ExactModel<'a>,
    /// The chosen dives.
    pub dives: Vec<Transect>,
    /// ∑ posterior variance × cell area after `dives`, m⁴.
    pub after: f64,
    /// The last GP failure, if any.
    pub error: Option<PlanError>,
}

impl<'m, 'a> ExactState<'m, 'a> {
    /// The state after `dives`.
    pub fn new(model: &'m ExactModel<'a>, dives: Vec<Transect>) -> Result<Self, PlanError> {
        let after = model.variance_after(&dives)?;
        Ok(ExactState {
            model,
            dives,
            after,
            error: None,
        })
    }

    fn eval(&mut self) -> Option<f64> {
        match self.model.variance_after(&self.dives) {
            Ok(v) => Some(v),
            Err(e) => {
                self.error.get_or_insert(e);
                None
            }
        }
    }
}

impl TransectModel for ExactState<'_, '_> {
    fn gain_of(&mut self, t: &Transect) -> f64 {
        if self.error.is_some() {
            return f64::NEG_INFINITY;
        }
        self.dives.push(*t);
        let v = self.eval();
        self.dives.pop();
        v.map_or(f64::NEG_INFINITY, |v| self.after - v)
    }
    fn add(&mut self, t: &Transect) {
        self.dives.push(*t);
        if let Some(v) = self.eval() {
            self.after = v;
        }
    }
    fn remove(&mut self, t: &Transect) {
        if let Some(k) = self.dives.iter().position(|d| d == t) {
            self.dives.remove(k);
            if let Some(v) = self.eval() {
                self.after = v;
            }
        }
    }
}

/// Greedy choice under the exact objective; returns the dives and ∑ posterior variance × area.
pub fn choose(
    map: &GridMap,
    cfg: &PlanConfig,
    cands: &[Transect],
    budget: usize,
) -> Result<(Vec<Transect>, f64), PlanError> {
    if map.grid.len() > MAX_CELLS {
        return Err(PlanError::Exact(format!(
            "the map has {} cells, more than the {MAX_CELLS} the exact objective handles: use a coarser map or --objective dropoff",
            map.grid.len()
        )));
    }
    let model = ExactModel::new(map, cfg);
    let mut g = ExactGains {
        model: &model,
        cands,
        chosen: Vec::new(),
        after: model.variance_after(&[])?,
        error: None,
    };
    let picked = plain(&mut g, cands.len(), budget);
    if let Some(e) = g.error {
        return Err(e);
    }
    Ok((picked.iter().map(|&k| cands[k]).collect(), g.after))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;

    fn map(v: impl Fn(f64, f64) -> f64) -> GridMap {
        let grid = Grid::new(0.0, 0.0, 60.0, 40.0, 2.0).unwrap();
        GridMap {
            grid,
            depth: vec![0.0; grid.len()],
            variance: (0..grid.len())
                .map(|k| {
                    let (x, y) = grid.centre_of(k);
                    v(x, y)
                })
                .collect(),
        }
    }

    fn cfg() -> PlanConfig {
        PlanConfig {
            swath_min: 2.0,
            swath_max: 10.0,
            exact_sample_spacing: 4.0,
            exact_length_scales: [6.0, 6.0],
            exact_noise_std: 0.3,
            ..PlanConfig::default()
        }
    }

    #[test]
    fn soundings_lie_in_the_swath_not_the_nadir_gap() {
        let t = Transect::new([10.0, 20.0], [40.0, 20.0]);
        let sw = Swath {
            min: 2.0,
            max: 10.0,
        };
        let s = soundings(&t, sw, 4.0);
        // 8 along (0..=28) × 3 ranges (2, 6, 10) × 2 sides.
        assert_eq!(s.len(), 8 * 3 * 2);
        assert!(s
            .iter()
            .all(|p| (2.0..=10.0 + 1e-9).contains(&(p[1] - 20.0).abs())));
    }

    /// Against a direct dense computation of the non-stationary prior's posterior covariance.
    #[test]
    fn whitened_gp_equals_the_scaled_prior_posterior() {
        use nalgebra::{DMatrix, DVector};
        let m = map(|x, y| 0.2 + 0.02 * x + 0.01 * y);
        let c = cfg();
        let model = ExactModel::new(&m, &c);
        let dives = [Transect::new([10.0, 20.0], [40.0, 20.0])];
        let got = model.variance_after(&dives).unwrap();
        let pts: Vec<[f64; 2]> = soundings(&dives[0], model.swath, 4.0);
        let (l, sn2) = (6.0, 0.09);
        let rho = |a: [f64; 2], b: [f64; 2]| {
            (-0.5 * ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)) / (l * l)).exp()
        };
        let s = |p: [f64; 2]| model.v0_at(p).sqrt();
        let n = pts.len();
        let kpp = DMatrix::from_fn(n, n, |i, j| {
            s(pts[i]) * s(pts[j]) * rho(pts[i], pts[j]) + if i == j { sn2 } else { 0.0 }
        });
        let chol = kpp.cholesky().unwrap();
        let mut want = 0.0;
        for k in 0..m.grid.len() {
            let (x, y) = m.grid.centre_of(k);
            let sx = m.variance[k].sqrt();
            let kx = DVector::from_fn(n, |i, _| sx * s(pts[i]) * rho([x, y], pts[i]));
            want += m.variance[k] - kx.dot(&chol.solve(&kx));
        }
        want *= m.grid.cell_area();
        assert!((got - want).abs() < 1e-6 * want, "{got} vs {want}");
    }

    #[test]
    fn exact_refinement_never_raises_the_posterior_variance() {
        use crate::plan::area::Area;
        use crate::plan::refine::{refine, RefineParams};
        let m = map(|x, y| 0.05 + (-((x - 45.0).powi(2) + (y - 28.0).powi(2)) / 60.0).exp());
        let c = cfg();
        let model = ExactModel::new(&m, &c);
        let area = Area::new(&[], &[], &m.grid);
        let mut dives = vec![Transect::new([5.0, 10.0], [25.0, 10.0])];
        let mut st = ExactState::new(&model, dives.clone()).unwrap();
        let before = st.after;
        let p = RefineParams {
            shift: 4.0,
            rotate_deg: 10.0,
            halvings: 1,
            max_passes: 30,
        };
        let s = refine(&mut st, &area, &mut dives, &p, &mut || false);
        assert!(st.error.is_none());
        let after = model.variance_after(&dives).unwrap();
        assert!((after - st.after).abs() < 1e-9 * before);
        assert!(
            s.moves_accepted > 0 && after < before,
            "{after} vs {before}"
        );
        assert!(area.allows(&dives[0]));
    }

    #[test]
    fn exact_greedy_prefers_the_uncertain_half() {
        let m = map(|x, _| if x > 30.0 { 1.0 } else { 0.05 });
        let c = cfg();
        let cands = [
            Transect::new([5.0, 20.0], [25.0, 20.0]),
            Transect::new([35.0, 20.0], [55.0, 20.0]),
        ];
        let (d, after) = choose(&m, &c, &cands, 1).unwrap();
        assert_eq!(d, vec![cands[1]]);
        assert!(after < m.total_variance());
    }
}

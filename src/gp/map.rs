//! The incremental [`DepthMap`]: depth points are binned as they arrive and, with
//! `map.method = "inducing"` (the default), added to an inducing grid (`gp::gridgp`) whose sums
//! take each point in `O(1)`; [`DepthMap::refresh`] then re-solves that grid only when points
//! arrived (one dense solve up to `map.inducing_max_nodes` nodes; beyond that, with
//! `map.inducing_iterative`, a conjugate-gradient mean warm-started from the last one and
//! windowed variances, up to `map.inducing_iterative_max_nodes`). With the local method (and
//! for maps beyond those caps) grid tiles near new data are marked dirty and only those are
//! recomputed with the local GP. Pure computation (no I/O, no clock); tiles are spread over
//! `threads` scoped threads, each writing only its own cells, so the result is bit-identical
//! to a serial run. `Send`, so the daemon can own one on its worker thread.

use super::bins::Bins;
use super::config::{MapConfig, MapMethod};
use super::gridgp::{GridGp, IterativeSettings, IterativeState, Window};
use super::hyper::Hyper;
use super::local::{CellPrediction, LocalGp};
use super::GpError;
use crate::grid::{Grid, GridMap};
use crate::points::DepthPoint;

/// What one [`DepthMap::refresh`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RefreshStats {
    /// Tiles recomputed (of the final pass).
    pub tiles: usize,
    /// Cells recomputed (of the final pass).
    pub cells: usize,
    /// Dirty tiles whose neighbourhood had not changed, so kept their prediction.
    pub reused: usize,
    /// Occupied bins the map was computed from.
    pub bins: usize,
    /// Points inserted so far.
    pub points: u64,
}

/// Mean depth and latent variance over a grid, updated incrementally from depth points.
///
/// The prior mean is the mean of all inserted depths; cells store their prediction split as
/// `mean = prior · w + a` (see [`CellPrediction`]), so a new prior mean updates every cell's
/// depth exactly without recomputing clean tiles. With three length scales the map uses
/// augmented inputs `(x, y, z̄)`, where `z̄` is the plain-kernel map (first pass).
#[derive(Debug, Clone)]
pub struct DepthMap {
    grid: Grid,
    hyper: Hyper,
    /// Hyperparameters of the plain first pass that gives z̄ (augmented maps only).
    plain: Option<Hyper>,
    neighbours: usize,
    radius: f64,
    thin: f64,
    /// Worker threads for the per-tile solves (resolved: at least 1).
    threads: usize,
    /// The settings the map was built with, for [`DepthMap::set_hyper`].
    cfg: MapConfig,
    tile: usize,
    ntx: usize,
    nty: usize,
    /// Every point, in bins of `bin_size`: re-binned when the length scales change.
    fine: Bins,
    /// The bins the GP sees: `factor` fine bins on a side, merged.
    bins: Bins,
    factor: i64,
    /// Tiles that received points since the last refresh.
    touched: Vec<bool>,
    all_dirty: bool,
    bins_at_refresh: usize,
    first: Vec<CellPrediction>,
    second: Vec<CellPrediction>,
    /// Per tile, the bins its last plain prediction used: a tile whose neighbourhood is the
    /// same bins, none of them changed, keeps its prediction (it would be recomputed equal).
    tile_bins: Vec<Vec<(i64, i64)>>,
    /// Per tile, whether its last plain neighbourhood widened beyond the radius (so points
    /// up to the wide reach can change it).
    tile_wide: Vec<bool>,
    map: GridMap,
    dropped: u64,
    /// The plain pass's inducing grid (`map.method = "inducing"`), holding every accepted
    /// point.
    inducing: Option<GridGp>,
    /// Noise variance of points without their own, for the inducing grid (first pass's σn²).
    inducing_noise: f64,
    /// Points entered the inducing grid since the last refresh.
    inducing_dirty: bool,
    /// The last iterative solve's weights (grids beyond `map.inducing_max_nodes`): the next
    /// solve starts from them.
    inducing_state: IterativeState,
}

impl DepthMap {
    /// An empty map (variance σf², depth 0 everywhere until the first refresh with data).
    /// With `hyper` of three length scales, z̄ comes from the plain kernel with the same
    /// σf, σn, ℓx, ℓy unless [`DepthMap::new_augmented`] gives its own.
    pub fn new(grid: Grid, hyper: Hyper, cfg: &MapConfig) -> Result<Self, GpError> {
        let plain = (hyper.dim() == 3).then(|| {
            Hyper::new(
                hyper.signal_std,
                hyper.noise_std,
                hyper.length_scales[..2].to_vec(),
            )
        });
        Self::build(grid, hyper, plain, cfg)
    }

    /// An augmented map whose z̄ comes from a plain model with hyperparameters `plain`.
    pub fn new_augmented(
        grid: Grid,
        plain: Hyper,
        hyper: Hyper,
        cfg: &MapConfig,
    ) -> Result<Self, GpError> {
        if plain.dim() != 2 || hyper.dim() != 3 {
            return Err(GpError::Invalid(
                "augmented map needs 2 plain and 3 augmented length scales".into(),
            ));
        }
        Self::build(grid, hyper, Some(plain), cfg)
    }

    fn build(
        grid: Grid,
        hyper: Hyper,
        plain: Option<Hyper>,
        cfg: &MapConfig,
    ) -> Result<Self, GpError> {
        hyper.validate().map_err(GpError::Invalid)?;
        if let Some(p) = &plain {
            p.validate().map_err(GpError::Invalid)?;
        }
        cfg.validate().map_err(GpError::Invalid)?;
        if grid.is_empty() {
            return Err(GpError::Invalid("empty grid".into()));
        }
        let lmin = Hyper::shortest_xy_length(std::iter::once(&hyper).chain(&plain));
        let side = cfg.tile_size.min(cfg.tile_length_scales * lmin);
        let factor = ((cfg.bin_length_scales * lmin / cfg.bin_size).floor() as i64).max(1);
        let tile = ((side / grid.res).round() as usize).max(1);
        let (ntx, nty) = (grid.nx.div_ceil(tile), grid.ny.div_ceil(tile));
        let first = plain.as_ref().unwrap_or(&hyper);
        let inducing = match cfg.method {
            MapMethod::Local => None,
            MapMethod::Inducing => {
                let bounds = (grid.xmin, grid.ymin, grid.xmax(), grid.ymax());
                let ls = [first.length_scales[0], first.length_scales[1]];
                let (s, m) = (cfg.inducing_spacing, cfg.inducing_margin);
                let nodes = super::gridgp::node_count(ls, bounds, s, m);
                let iterative = cfg.inducing_iterative && nodes <= cfg.inducing_iterative_max_nodes;
                if nodes <= cfg.inducing_max_nodes || iterative {
                    if nodes > cfg.inducing_max_nodes {
                        tracing::debug!(
                            nodes,
                            max = cfg.inducing_max_nodes,
                            "inducing grid beyond a dense solve: iterative mean, windowed variance"
                        );
                    }
                    Some(GridGp::new(first, bounds, s, m)?)
                } else {
                    tracing::info!(
                        nodes,
                        max = cfg.inducing_max_nodes,
                        iterative = cfg.inducing_iterative,
                        max_iterative = cfg.inducing_iterative_max_nodes,
                        "inducing grid too large for a dense solve (map.inducing_max_nodes) and \
                         for the iterative one (map.inducing_iterative[_max_nodes]): the map \
                         uses local GPs"
                    );
                    None
                }
            }
        };
        let inducing_noise = first.noise_std.powi(2);
        let error_radius = cfg.error_radius(lmin);
        let mut fine = Bins::new(cfg.bin_size);
        fine.set_error_radius(error_radius);
        let mut bins = Bins::new(cfg.bin_size * factor as f64);
        bins.set_error_radius(error_radius);
        let prior = CellPrediction {
            a: 0.0,
            w: 1.0,
            variance: hyper.signal_std.powi(2),
        };
        Ok(DepthMap {
            map: GridMap {
                grid,
                depth: vec![0.0; grid.len()],
                variance: vec![prior.variance; grid.len()],
            },
            grid,
            neighbours: cfg.neighbours,
            radius: cfg.radius,
            thin: cfg.thinning,
            threads: cfg.resolved_threads(),
            cfg: cfg.clone(),
            tile,
            ntx,
            nty,
            fine,
            bins,
            factor,
            touched: vec![false; ntx * nty],
            all_dirty: true,
            bins_at_refresh: 0,
            dropped: 0,
            first: vec![prior; grid.len()],
            tile_bins: vec![Vec::new(); ntx * nty],
            tile_wide: vec![true; ntx * nty],
            second: if plain.is_some() {
                vec![prior; grid.len()]
            } else {
                Vec::new()
            },
            hyper,
            plain,
            inducing,
            inducing_noise,
            inducing_dirty: false,
            inducing_state: IterativeState::default(),
        })
    }

    /// Whether the plain pass uses the inducing grid (`map.method = "inducing"` and the grid
    /// within `gridgp::MAX_NODES`).
    pub fn uses_inducing(&self) -> bool {
        self.inducing.is_some()
    }

    /// The map's grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// The hyperparameters the map uses.
    pub fn hyper(&self) -> &Hyper {
        &self.hyper
    }

    /// The map as of the last refresh.
    pub fn map(&self) -> &GridMap {
        &self.map
    }

    /// ∑ variance × cell area (m⁴) as of the last refresh: the planner's objective.
    pub fn total_variance(&self) -> f64 {
        self.map.total_variance()
    }

    /// Mean depth at any point, bilinear between cell centres (clamped at the edge).
    pub fn depth_at(&self, x: f64, y: f64) -> f64 {
        bilinear(&self.grid, &self.map.depth, x, y)
    }

    /// The bins the GP is computed from (sized by the length scale, see
    /// `map.bin_length_scales`).
    pub fn bins(&self) -> &Bins {
        &self.bins
    }

    /// The finest bins (`map.bin_size`), which hold every point inserted.
    pub fn fine_bins(&self) -> &Bins {
        &self.fine
    }

    /// Points rejected so far because a coordinate, depth or noise variance was not finite
    /// (or the noise variance not positive).
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// New hyperparameters (after re-learning): the whole map becomes dirty.
    pub fn set_hyper(&mut self, hyper: Hyper, plain: Option<Hyper>) -> Result<(), GpError> {
        let mut m = Self::build(self.grid, hyper, plain, &self.cfg)?;
        let radius = m.fine.error_radius();
        m.fine = std::mem::replace(&mut self.fine, Bins::new(1.0));
        m.fine.set_error_radius(radius);
        m.bins = m.fine.coarsened(m.factor);
        m.dropped = self.dropped;
        // The raw points are gone: the inducing grid is rebuilt from the finest bins, each as
        // its precision-weighted observation, close to the raw points while `map.bin_size` is
        // small against the length scale. (The plain bin mean lost most of what a precise
        // near-range point says when a noisy far-range point of another line shared its bin:
        // a daemon's map after relearning was 0.4 m RMS off the same map built from the raw
        // points.)
        // With correlated own-noise errors the grid holds the model-noise points only; the
        // others join at each refresh (see `refresh_inducing`).
        if let Some(g) = &mut m.inducing {
            let obs = if m.fine.correlated() {
                m.fine.model_observations(m.inducing_noise)
            } else {
                m.fine.weighted_observations(m.inducing_noise)
            };
            for (x, y, z, var) in obs {
                g.add(x, y, z, var);
            }
            m.inducing_dirty = true;
        }
        *self = m;
        Ok(())
    }

    /// Bin `points` and mark the tiles they can influence. Returns how many were accepted;
    /// non-finite points are dropped, counted and logged.
    pub fn insert(&mut self, points: &[DepthPoint]) -> usize {
        let tile_m = self.tile as f64 * self.grid.res;
        let (mx, my) = self.influence_m(true);
        let margin = mx.max(my);
        let mut accepted = 0;
        for p in points {
            if !p.is_usable() {
                self.dropped += 1;
                continue;
            }
            let (i, j) = self.fine.key(p.x, p.y);
            self.fine.add_keyed((i, j), p);
            let own_correlated = p.noise_var.is_some() && self.fine.correlated();
            if let (Some(g), false) = (&mut self.inducing, own_correlated) {
                g.add(
                    p.x,
                    p.y,
                    p.depth,
                    p.noise_var.unwrap_or(self.inducing_noise),
                );
            }
            // Points with correlated errors join the grid from the fine bins at refresh (a
            // new point changes its neighbours' shares).
            self.inducing_dirty |= self.inducing.is_some();
            let f = self.factor;
            self.bins.add_keyed((i.div_euclid(f), j.div_euclid(f)), p);
            accepted += 1;
            let fx = (p.x - self.grid.xmin) / tile_m;
            let fy = (p.y - self.grid.ymin) / tile_m;
            let m = margin / tile_m;
            if fx < -m || fy < -m || fx > self.ntx as f64 + m || fy > self.nty as f64 + m {
                continue; // too far outside the grid to influence any cell
            }
            let ti = (fx.floor().max(0.0) as usize).min(self.ntx - 1);
            let tj = (fy.floor().max(0.0) as usize).min(self.nty - 1);
            self.touched[tj * self.ntx + ti] = true;
        }
        if accepted < points.len() {
            tracing::warn!(
                dropped = points.len() - accepted,
                total_dropped = self.dropped,
                "dropped non-finite depth points"
            );
        }
        accepted
    }

    /// Neighbourhood reach in metres along x and y: a tile's candidates lie within `radius`
    /// length scales (plus its half-diagonal) of its centre, in length-scale units, or
    /// [`WIDEN`](super::local::WIDEN) times that when its neighbourhood had to widen; plus
    /// the error radius, over which a new point changes other bins' error shares.
    fn influence_m(&self, wide: bool) -> (f64, f64) {
        let widen = if wide { super::local::WIDEN } else { 1.0 };
        let half_diag = self.tile as f64 * self.grid.res * std::f64::consts::FRAC_1_SQRT_2;
        let reach = |h: &Hyper| {
            let (lx, ly) = (h.length_scales[0], h.length_scales[1]);
            let r = widen * (self.radius + half_diag / lx.min(ly));
            // A new point also changes the error shares of bins up to the error radius away.
            let e = self.fine.error_radius();
            (r * lx + half_diag + e, r * ly + half_diag + e)
        };
        let (mut rx, mut ry) = reach(&self.hyper);
        if let Some(p) = &self.plain {
            let (px, py) = reach(p);
            rx = rx.max(px);
            ry = ry.max(py);
        }
        (rx, ry)
    }

    /// Tiles within `(rx, ry)` tiles of a touched one (or all of them).
    fn dirty_tiles(&self, (rx, ry): (usize, usize), all: bool) -> Vec<bool> {
        if all {
            return vec![true; self.touched.len()];
        }
        // Separable dilation: along x, then along y.
        let (nx, ny) = (self.ntx, self.nty);
        let mut row = vec![false; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                if self.touched[j * nx + i] {
                    for ii in i.saturating_sub(rx)..=(i + rx).min(nx - 1) {
                        row[j * nx + ii] = true;
                    }
                }
            }
        }
        let mut out = vec![false; nx * ny];
        for j in 0..ny {
            for i in 0..nx {
                if row[j * nx + i] {
                    for jj in j.saturating_sub(ry)..=(j + ry).min(ny - 1) {
                        out[jj * nx + i] = true;
                    }
                }
            }
        }
        out
    }

    /// Bounding box in metres of the dirty tiles, grown by the reach `(rx, ry)`.
    fn dirty_box(&self, dirty: &[bool], rx: f64, ry: f64) -> Option<(f64, f64, f64, f64)> {
        let tile_m = self.tile as f64 * self.grid.res;
        let mut b: Option<(usize, usize, usize, usize)> = None;
        for (k, _) in dirty.iter().enumerate().filter(|(_, d)| **d) {
            let (i, j) = (k % self.ntx, k / self.ntx);
            b = Some(match b {
                None => (i, j, i, j),
                Some((a, c, e, f)) => (a.min(i), c.min(j), e.max(i), f.max(j)),
            });
        }
        let (i0, j0, i1, j1) = b?;
        Some((
            self.grid.xmin + i0 as f64 * tile_m - rx,
            self.grid.ymin + j0 as f64 * tile_m - ry,
            self.grid.xmin + (i1 + 1) as f64 * tile_m + rx,
            self.grid.ymin + (j1 + 1) as f64 * tile_m + ry,
        ))
    }

    /// Recompute the dirty tiles and the map's depth and variance.
    pub fn refresh(&mut self) -> Result<RefreshStats, GpError> {
        let mut stats = RefreshStats {
            bins: self.bins.len(),
            points: self.bins.points(),
            ..RefreshStats::default()
        };
        if self.bins.is_empty() {
            return Ok(stats);
        }
        // While everything fits one neighbourhood every cell sees every bin.
        let all = self.all_dirty
            || self.bins.len() <= self.neighbours
            || self.bins_at_refresh <= self.neighbours;
        let prior_mean = self.bins.mean_depth();
        let training = if self.inducing.is_some() {
            self.refresh_inducing(&mut stats)?;
            self.bins.take_changed();
            // The augmented pass takes every bin.
            self.plain.as_ref().map(|_| self.bins.keyed_training().0)
        } else {
            self.refresh_local(all, &mut stats)?
        };

        if let Some(mut aug) = training {
            // z̄: the first-pass mean, at bins by bilinear interpolation and at cell centres.
            let zc: Vec<f64> = self.first.iter().map(|c| c.mean(prior_mean)).collect();
            for p in aug.inputs.iter_mut() {
                p[2] = bilinear(&self.grid, &zc, p[0], p[1]);
            }
            // The inducing first pass is global, so z̄ may change anywhere.
            let dirty2 = if self.inducing.is_some() {
                vec![true; self.touched.len()]
            } else {
                let tile_m = self.tile as f64 * self.grid.res;
                let (rx, ry) = self.influence_m(true);
                let w = ((rx / tile_m).ceil() as usize, (ry / tile_m).ceil() as usize);
                self.dirty_tiles((2 * w.0 + 1, 2 * w.1 + 1), all)
            };
            let local2 = LocalGp::new(&self.hyper, aug, self.neighbours, self.radius)?
                .with_thinning(self.thin)
                .part_of(self.bins.len());
            let (t, c, _) = self.run_pass(&local2, &dirty2, |k| zc[k], None)?;
            stats.tiles = t;
            stats.cells = c;
        }
        let fin = if self.plain.is_some() {
            &self.second
        } else {
            &self.first
        };
        for (k, c) in fin.iter().enumerate() {
            self.map.depth[k] = c.mean(prior_mean);
            self.map.variance[k] = c.variance;
        }
        self.touched.iter_mut().for_each(|t| *t = false);
        self.all_dirty = false;
        self.bins_at_refresh = self.bins.len();
        tracing::debug!(?stats, "depth map refreshed");
        Ok(stats)
    }

    /// The plain pass on the inducing grid when points arrived since the last refresh: one
    /// dense solve, or the iterative one beyond `map.inducing_max_nodes` (the prediction is
    /// global, so every cell is recomputed).
    fn refresh_inducing(&mut self, stats: &mut RefreshStats) -> Result<(), GpError> {
        let Some(base) = &self.inducing else {
            return Ok(());
        };
        if !(self.inducing_dirty || self.all_dirty) {
            stats.reused = 1;
            return Ok(());
        }
        // The grid holds the raw points of independent error; points whose errors are
        // correlated join it here, one observation per fine bin with its share.
        let with_own;
        let gp = if self.fine.correlated() {
            let mut g = base.clone();
            for (x, y, z, var) in self.fine.own_observations() {
                g.add(x, y, z, var);
            }
            with_own = g;
            &with_own
        } else {
            base
        };
        let g = self.grid;
        let xs: Vec<f64> = (0..g.nx).map(|i| g.centre(i, 0).0).collect();
        let ys: Vec<f64> = (0..g.ny).map(|j| g.centre(0, j).1).collect();
        let n = *gp.nodes();
        let pred = if n.len() > self.cfg.inducing_max_nodes {
            let settings = IterativeSettings::default();
            let (pred, rep) =
                gp.predict_iterative(&settings, &mut self.inducing_state, &xs, &ys, self.threads)?;
            tracing::debug!(?rep, nodes = n.len(), "inducing grid refreshed iteratively");
            pred
        } else {
            let win = Window {
                i0: 0,
                i1: n.nx,
                j0: 0,
                j1: n.ny,
            };
            // Below ~1,000 nodes a second thread costs more CPU than it saves (measured on
            // the 5,000-cell benchmark map: 21 ms against 14 ms CPU per refresh at 528 nodes).
            let threads = if win.len() < 1000 { 1 } else { self.threads };
            let sol = gp.solve(win, threads)?;
            gp.predict(&sol, &xs, &ys)
        };
        if pred
            .iter()
            .any(|p| !(p.a.is_finite() && p.w.is_finite() && p.variance.is_finite()))
        {
            return Err(GpError::NonFinite("map prediction"));
        }
        // predict's order (q·nx + p) is the grid's.
        self.first = pred;
        self.inducing_dirty = false;
        stats.tiles = 1;
        stats.cells = g.len();
        Ok(())
    }

    /// The plain pass with local GPs over the dirty tiles; returns the training set the
    /// augmented pass needs (augmented maps only).
    fn refresh_local(
        &mut self,
        all: bool,
        stats: &mut RefreshStats,
    ) -> Result<Option<super::data::TrainingSet>, GpError> {
        let tile_m = self.tile as f64 * self.grid.res;
        let tiles_of =
            |(rx, ry): (f64, f64)| ((rx / tile_m).ceil() as usize, (ry / tile_m).ceil() as usize);
        let (rx, ry) = self.influence_m(true);
        let reach = tiles_of(self.influence_m(false));
        let wide_reach = tiles_of((rx, ry));
        let first_hyper = self.plain.clone().unwrap_or_else(|| self.hyper.clone());
        // A tile is dirty when new points lie within its reach: the plain one, or the wide
        // one for tiles whose neighbourhood widened (and for augmented maps throughout).
        let dirty = if self.plain.is_some() {
            self.dirty_tiles(wide_reach, all)
        } else {
            let near = self.dirty_tiles(reach, all);
            let far = self.dirty_tiles(wide_reach, all);
            near.iter()
                .zip(&far)
                .zip(&self.tile_wide)
                .map(|((&n, &f), &w)| n || (w && f))
                .collect()
        };
        // Plain maps need only the bins within reach of the dirty tiles (refresh cost follows
        // the dirty area, not the whole survey); the augmented second pass takes them all.
        let (training, keys) = match (&self.plain, self.dirty_box(&dirty, rx, ry)) {
            (None, Some((x0, y0, x1, y1))) if !all => self.bins.keyed_training_in(x0, y0, x1, y1),
            _ => self.bins.keyed_training(),
        };
        // A bin whose error share changed needs its tiles recomputed as much as one with new
        // points.
        let changed = self.bins.take_changed();
        let changed = self.bins.with_sharing(changed);
        let reuse = Reuse {
            keys: &keys,
            changed: &changed,
        };
        let aug = self.plain.as_ref().map(|_| training.clone());
        let local = LocalGp::new(&first_hyper, training, self.neighbours, self.radius)?
            .with_thinning(self.thin)
            .part_of(self.bins.len());
        let queries = |_: usize| 0.0;
        let (t, c, r) = self.run_pass(&local, &dirty, queries, Some(&reuse))?;
        stats.tiles = t;
        stats.cells = c;
        stats.reused = r;
        Ok(aug)
    }

    /// Predict every dirty tile: into the first pass's cells when `reuse` is given (and keep
    /// tiles whose neighbourhood is unchanged), else into the second pass's.
    /// Returns (tiles recomputed, cells recomputed, tiles reused).
    fn run_pass(
        &mut self,
        local: &LocalGp,
        dirty: &[bool],
        zbar: impl Fn(usize) -> f64 + Sync,
        reuse: Option<&Reuse>,
    ) -> Result<(usize, usize, usize), GpError> {
        let first = reuse.is_some();
        // Reuse is only sound when the plain pass is the final one and depends on nothing
        // but the selected bins (the augmented pass also depends on z̄).
        let reuse = reuse.filter(|_| self.plain.is_none());
        let g = self.grid;
        let (tile, ntx) = (self.tile, self.ntx);
        let half_diag = tile as f64 * g.res * std::f64::consts::FRAC_1_SQRT_2;
        let todo: Vec<usize> = (0..dirty.len()).filter(|&t| dirty[t]).collect();
        let tile_bins = &self.tile_bins;
        // One tile: its neighbourhood and, unless unchanged since last time, its prediction.
        let solve = |t: usize| -> Result<TileResult, GpError> {
            let (ti, tj) = (t % ntx, t / ntx);
            let (i0, j0) = (ti * tile, tj * tile);
            let (i1, j1) = ((i0 + tile).min(g.nx), (j0 + tile).min(g.ny));
            let cx = g.xmin + (i0 + i1) as f64 * 0.5 * g.res;
            let cy = g.ymin + (j0 + j1) as f64 * 0.5 * g.res;
            let (nb, wide) = local.neighbourhood_widened(cx, cy, half_diag);
            let sel = match reuse {
                Some(r) => {
                    let sel: Vec<(i64, i64)> = nb.iter().map(|&i| r.keys[i]).collect();
                    if sel == tile_bins[t] && !sel.iter().any(|k| r.changed.contains(k)) {
                        return Ok(TileResult::Reused);
                    }
                    Some(sel)
                }
                None => None,
            };
            let mut q = Vec::with_capacity((i1 - i0) * (j1 - j0));
            let mut idx = Vec::with_capacity(q.capacity());
            for j in j0..j1 {
                for i in i0..i1 {
                    let k = g.index(i, j);
                    let (x, y) = g.centre(i, j);
                    q.push([x, y, zbar(k)]);
                    idx.push(k);
                }
            }
            let pred = local.predict_with(&nb, &q)?;
            if pred
                .iter()
                .any(|p| !(p.a.is_finite() && p.w.is_finite() && p.variance.is_finite()))
            {
                return Err(GpError::NonFinite("map prediction"));
            }
            Ok(TileResult::Solved {
                sel,
                wide,
                idx,
                pred,
            })
        };
        let threads = self.threads.min(todo.len()).max(1);
        let results: Vec<Result<TileResult, GpError>> = if threads == 1 {
            todo.iter().map(|&t| solve(t)).collect()
        } else {
            // Contiguous chunks, joined in order: the same tiles, the same arithmetic.
            let chunk = todo.len().div_ceil(threads);
            let solve = &solve;
            std::thread::scope(|s| {
                let handles: Vec<_> = todo
                    .chunks(chunk)
                    .map(|c| s.spawn(move || c.iter().map(|&t| solve(t)).collect::<Vec<_>>()))
                    .collect();
                handles
                    .into_iter()
                    .flat_map(|h| h.join().expect("map tile worker panicked"))
                    .collect()
            })
        };
        let (mut tiles, mut cells, mut reused) = (0, 0, 0);
        for (&t, res) in todo.iter().zip(results) {
            match res? {
                TileResult::Reused => reused += 1,
                TileResult::Solved {
                    sel,
                    wide,
                    idx,
                    pred,
                } => {
                    if let Some(sel) = sel {
                        self.tile_bins[t] = sel;
                    }
                    if first {
                        self.tile_wide[t] = wide;
                    }
                    let out = if first {
                        &mut self.first
                    } else {
                        &mut self.second
                    };
                    for (&k, p) in idx.iter().zip(pred) {
                        out[k] = p;
                    }
                    tiles += 1;
                    cells += idx.len();
                }
            }
        }
        Ok((tiles, cells, reused))
    }
}

/// One dirty tile's outcome.
enum TileResult {
    /// Neighbourhood unchanged: keep the stored prediction.
    Reused,
    /// New prediction of cells `idx`; `sel` is the neighbourhood's bin keys (plain pass).
    Solved {
        sel: Option<Vec<(i64, i64)>>,
        /// The neighbourhood widened beyond the radius.
        wide: bool,
        idx: Vec<usize>,
        pred: Vec<CellPrediction>,
    },
}

/// What the plain pass needs to recognise an unchanged neighbourhood.
struct Reuse<'a> {
    /// Bin key of each observation of the pass's training set.
    keys: &'a [(i64, i64)],
    changed: &'a std::collections::BTreeSet<(i64, i64)>,
}

/// Bilinear interpolation of cell-centre values, clamped at the grid's edge.
fn bilinear(g: &Grid, v: &[f64], x: f64, y: f64) -> f64 {
    let fx = ((x - g.xmin) / g.res - 0.5).clamp(0.0, (g.nx - 1) as f64);
    let fy = ((y - g.ymin) / g.res - 0.5).clamp(0.0, (g.ny - 1) as f64);
    let (i0, j0) = (fx.floor() as usize, fy.floor() as usize);
    let (i1, j1) = ((i0 + 1).min(g.nx - 1), (j0 + 1).min(g.ny - 1));
    let (tx, ty) = (fx - i0 as f64, fy - j0 as f64);
    let at = |i, j| v[g.index(i, j)];
    (at(i0, j0) * (1.0 - tx) + at(i1, j0) * tx) * (1.0 - ty)
        + (at(i0, j1) * (1.0 - tx) + at(i1, j1) * tx) * ty
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::example::{sonar_points, Sampling};
    use crate::lakebed::Lakebed;

    /// The inducing grid (opt-in: `map.method = "inducing"`).
    fn inducing_cfg() -> MapConfig {
        MapConfig {
            method: MapMethod::Inducing,
            ..MapConfig::default()
        }
    }

    /// The local method with small neighbourhoods (its tiling is what these tests exercise).
    fn cfg() -> MapConfig {
        MapConfig {
            neighbours: 40,
            method: MapMethod::Local,
            ..MapConfig::default()
        }
    }

    fn swath() -> Sampling {
        Sampling {
            half_width: 4.0,
            ping_spacing: 1.0,
            sample_spacing: 1.0,
            noise_std: 0.05,
        }
    }

    #[test]
    fn incremental_refresh_equals_a_full_recompute_and_touches_only_nearby_tiles() {
        let grid = Grid::new(0.0, 0.0, 80.0, 40.0, 1.0).unwrap();
        let h = Hyper::new(1.0, 0.1, vec![3.0, 3.0]);
        let bed = Lakebed::PaperSite;
        let a = sonar_points(
            &bed,
            &[((0.0, 8.0), (80.0, 8.0)), ((0.0, 30.0), (80.0, 30.0))],
            &swath(),
            1,
        );
        let b = sonar_points(&bed, &[((60.0, 20.0), (75.0, 20.0))], &swath(), 2);
        let mut inc = DepthMap::new(grid, h.clone(), &cfg()).unwrap();
        inc.insert(&a);
        let s1 = inc.refresh().unwrap();
        assert_eq!(s1.cells, grid.len());
        inc.insert(&b);
        let s2 = inc.refresh().unwrap();
        assert!(s2.cells > 0 && s2.cells <= grid.len() / 2, "{s2:?}");
        assert!(
            s2.reused > 0,
            "tiles with unchanged neighbourhoods are kept: {s2:?}"
        );
        let mut full = DepthMap::new(grid, h, &cfg()).unwrap();
        full.insert(&a);
        full.insert(&b);
        full.refresh().unwrap();
        for k in 0..grid.len() {
            assert!(
                (inc.map().depth[k] - full.map().depth[k]).abs() < 1e-9,
                "depth {k}"
            );
            assert!(
                (inc.map().variance[k] - full.map().variance[k]).abs() < 1e-12,
                "var {k}"
            );
        }
        // New data lowered the objective.
        assert!(
            inc.total_variance() < {
                let mut m = DepthMap::new(grid, inc.hyper().clone(), &cfg()).unwrap();
                m.insert(&a);
                m.refresh().unwrap();
                m.total_variance()
            }
        );
    }

    #[test]
    fn threaded_refresh_is_bit_identical_to_serial() {
        let grid = Grid::new(0.0, 0.0, 60.0, 30.0, 1.0).unwrap();
        let tracks = [((0.0, 6.0), (60.0, 6.0)), ((0.0, 22.0), (60.0, 22.0))];
        let a = sonar_points(&Lakebed::PaperSite, &tracks, &swath(), 3);
        let b = sonar_points(
            &Lakebed::PaperSite,
            &[((10.0, 14.0), (50.0, 14.0))],
            &swath(),
            4,
        );
        let run = |threads: usize, h: Hyper, method: MapMethod| {
            let c = MapConfig {
                threads,
                method,
                ..cfg()
            };
            let mut m = DepthMap::new(grid, h, &c).unwrap();
            m.insert(&a);
            m.refresh().unwrap();
            m.insert(&b);
            let s = m.refresh().unwrap();
            (m.map().clone(), s)
        };
        for (h, method) in [
            (Hyper::new(1.0, 0.1, vec![3.0, 3.0]), MapMethod::Local),
            (Hyper::new(1.0, 0.1, vec![3.0, 3.0, 1.0]), MapMethod::Local),
            (Hyper::new(1.0, 0.1, vec![6.0, 6.0]), MapMethod::Inducing),
            (
                Hyper::new(1.0, 0.1, vec![6.0, 6.0, 1.0]),
                MapMethod::Inducing,
            ),
        ] {
            let (serial, s1) = run(1, h.clone(), method);
            for t in [2, 3] {
                let (par, s2) = run(t, h.clone(), method);
                assert_eq!(s1, s2);
                assert!(serial
                    .depth
                    .iter()
                    .zip(&par.depth)
                    .all(|(x, y)| x.to_bits() == y.to_bits()));
                assert!(serial
                    .variance
                    .iter()
                    .zip(&par.variance)
                    .all(|(x, y)| x.to_bits() == y.to_bits()));
            }
        }
    }

    #[test]
    fn inducing_map_refreshes_only_after_new_points_and_equals_a_full_recompute() {
        let grid = Grid::new(0.0, 0.0, 80.0, 40.0, 1.0).unwrap();
        let h = Hyper::new(1.0, 0.05, vec![6.0, 6.0]);
        let bed = Lakebed::PaperSite;
        let a = sonar_points(&bed, &[((0.0, 8.0), (80.0, 8.0))], &swath(), 1);
        let b = sonar_points(&bed, &[((10.0, 30.0), (75.0, 30.0))], &swath(), 2);
        let c = inducing_cfg();
        let mut inc = DepthMap::new(grid, h.clone(), &c).unwrap();
        assert!(inc.uses_inducing());
        inc.insert(&a);
        assert_eq!(inc.refresh().unwrap().cells, grid.len());
        let before = inc.total_variance();
        let again = inc.refresh().unwrap();
        assert_eq!(
            (again.cells, again.reused),
            (0, 1),
            "no new points: {again:?}"
        );
        inc.insert(&b);
        inc.refresh().unwrap();
        assert!(inc.total_variance() < 0.9 * before);
        let mut full = DepthMap::new(grid, h, &c).unwrap();
        full.insert(&a);
        full.insert(&b);
        full.refresh().unwrap();
        assert_eq!(inc.map(), full.map());
        // Beyond one dense solve the map solves the grid iteratively (the default), up to
        // its own cap, and beyond that (or without it) uses the local method.
        let small = MapConfig {
            inducing_max_nodes: 10,
            ..c
        };
        let m = DepthMap::new(grid, inc.hyper().clone(), &small).unwrap();
        assert!(m.uses_inducing());
        for off in [
            MapConfig {
                inducing_iterative: false,
                ..small.clone()
            },
            MapConfig {
                inducing_iterative_max_nodes: 10,
                ..small
            },
        ] {
            let m = DepthMap::new(grid, inc.hyper().clone(), &off).unwrap();
            assert!(!m.uses_inducing());
        }
    }

    /// The iterative path (global conjugate-gradient mean, windowed variances) against the
    /// dense solve of the same grid, on medium grids of many windows: several beds, seeds,
    /// length scales and a gap wider than ℓ.
    #[test]
    fn iterative_inducing_map_matches_the_dense_solve() {
        let grid = Grid::new(0.0, 0.0, 90.0, 60.0, 1.0).unwrap();
        let beds = [
            Lakebed::PaperSite,
            Lakebed::Ridge {
                depth: 12.0,
                cx: 40.0,
                height: 2.0,
                width: 4.0,
            },
        ];
        let (mut worst_m, mut worst_v, mut worst_t) = (0.0f64, 0.0f64, 0.0f64);
        for (k, (bed, ls)) in beds
            .iter()
            .flat_map(|b| [(b, [4.0, 3.0]), (b, [7.0, 5.0])])
            .enumerate()
        {
            let h = Hyper::new(1.2, 0.05, ls.to_vec());
            // Three lines, the middle one short: a gap wider than ℓ beside it.
            let tracks = [
                ((0.0, 8.0), (90.0, 8.0)),
                ((0.0, 30.0), (40.0, 30.0)),
                ((0.0, 52.0), (90.0, 52.0)),
            ];
            let pts = sonar_points(bed, &tracks, &swath(), 10 + k as u64);
            let run = |c: &MapConfig| {
                let mut m = DepthMap::new(grid, h.clone(), c).unwrap();
                m.insert(&pts);
                m.refresh().unwrap();
                m.map().clone()
            };
            let dense = run(&MapConfig {
                inducing_max_nodes: 20_000,
                ..inducing_cfg()
            });
            let iter = run(&MapConfig {
                inducing_max_nodes: 1,
                inducing_iterative: true,
                ..inducing_cfg()
            });
            let dm = dense
                .depth
                .iter()
                .zip(&iter.depth)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            let dv = dense
                .variance
                .iter()
                .zip(&iter.variance)
                .map(|(a, b)| (a - b).abs() / a)
                .fold(0.0, f64::max);
            let tr = iter.total_variance() / dense.total_variance();
            eprintln!(
                "case {k}: ℓ {ls:?}: max |Δmean| {:.2e} σn, max |Δvar|/var {dv:.2e}, total variance ratio {tr:.6}",
                dm / h.noise_std
            );
            worst_m = worst_m.max(dm / h.noise_std);
            worst_v = worst_v.max(dv);
            worst_t = worst_t.max((tr - 1.0).abs());
        }
        assert!(worst_m <= 0.01, "mean {worst_m} σn");
        assert!(worst_v <= 0.01, "variance {worst_v}");
        assert!(worst_t <= 0.001, "total variance {worst_t}");
    }

    #[test]
    fn re_learned_hyperparameters_rebuild_the_inducing_grid_from_the_bins() {
        let grid = Grid::new(0.0, 0.0, 60.0, 30.0, 1.0).unwrap();
        let mut pts = sonar_points(
            &Lakebed::PaperSite,
            &[((0.0, 8.0), (60.0, 8.0)), ((0.0, 22.0), (60.0, 22.0))],
            &swath(),
            5,
        );
        // Regression: precise points sharing bins with noisy ones (a near-range point and a
        // far-range point of another line). The plain bin mean handed the rebuilt grid mostly
        // the noisy depths (a daemon's map was 0.4 m RMS off its raw-point map).
        let noisy: Vec<DepthPoint> = pts
            .iter()
            .map(|p| DepthPoint {
                depth: p.depth + 3.0,
                noise_var: Some(9.0),
                ..*p
            })
            .collect();
        pts.iter_mut().for_each(|p| p.noise_var = Some(0.0025));
        pts.extend(noisy);
        let (h1, h2) = (
            Hyper::new(1.0, 0.05, vec![4.0, 4.0]),
            Hyper::new(1.2, 0.05, vec![8.0, 6.0]),
        );
        let c = inducing_cfg();
        let mut m = DepthMap::new(grid, h1, &c).unwrap();
        m.insert(&pts);
        m.refresh().unwrap();
        m.set_hyper(h2.clone(), None).unwrap();
        assert!(m.uses_inducing());
        m.refresh().unwrap();
        let mut fresh = DepthMap::new(grid, h2, &c).unwrap();
        fresh.insert(&pts);
        fresh.refresh().unwrap();
        // 0.5 m bins against ℓ ≥ 6 m: the rebuilt map is the raw-point map to a few mm.
        let d = m
            .map()
            .depth
            .iter()
            .zip(&fresh.map().depth)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        let r = m.total_variance() / fresh.total_variance();
        assert!(
            d < 0.01 && (r - 1.0).abs() < 0.01,
            "depth {d}, variance ratio {r}"
        );
    }

    #[test]
    fn depth_map_can_move_to_a_worker_thread() {
        fn assert_send<T: Send + 'static>() {}
        assert_send::<DepthMap>();
    }

    #[test]
    fn non_finite_points_are_dropped_and_counted() {
        let grid = Grid::new(0.0, 0.0, 10.0, 10.0, 1.0).unwrap();
        let c = inducing_cfg();
        let mut m = DepthMap::new(grid, Hyper::new(1.0, 0.1, vec![3.0, 3.0]), &c).unwrap();
        assert!(m.uses_inducing());
        let mut bad = DepthPoint::new(1.0, 1.0, 5.0);
        bad.noise_var = Some(f64::NAN);
        let pts = [
            DepthPoint::new(5.5, 5.5, 9.0),
            DepthPoint::new(f64::NAN, 1.0, 2.0),
            bad,
        ];
        assert_eq!(m.insert(&pts), 1);
        assert_eq!(m.dropped(), 2);
        m.refresh().unwrap();
        assert!(m.map().depth.iter().all(|d| d.is_finite()));
        let k = grid.index(5, 5);
        let (d, v) = (m.map().depth[k], m.map().variance[k]);
        assert!((d - 9.0).abs() < 0.05 && v < 0.05, "{d} {v}");
    }

    #[test]
    fn augmented_kernel_gives_more_variance_over_a_ridge_than_a_flat() {
        let grid = Grid::new(0.0, 0.0, 60.0, 30.0, 1.0).unwrap();
        let bed = Lakebed::Ridge {
            depth: 10.0,
            cx: 30.0,
            height: 3.0,
            width: 3.0,
        };
        // Equal density everywhere: a regular 3 m lattice.
        let mut pts = Vec::new();
        for i in 0..20 {
            for j in 0..10 {
                let (x, y) = (1.5 + 3.0 * i as f64, 1.5 + 3.0 * j as f64);
                pts.push(DepthPoint::new(x, y, bed.depth(x, y).unwrap()));
            }
        }
        let plain = Hyper::new(1.5, 0.05, vec![4.0, 4.0]);
        let aug = Hyper::new(1.5, 0.05, vec![4.0, 4.0, 0.8]);
        // Local first pass, and the inducing grid's (the second pass is local either way).
        for c in [cfg(), inducing_cfg()] {
            let mut m = DepthMap::new_augmented(grid, plain.clone(), aug.clone(), &c).unwrap();
            m.insert(&pts);
            m.refresh().unwrap();
            let mean_var = |m: &DepthMap, f: &dyn Fn(f64) -> bool| {
                let v: Vec<f64> = (0..grid.len())
                    .filter(|&k| f(grid.centre_of(k).0))
                    .map(|k| m.map().variance[k])
                    .collect();
                v.iter().sum::<f64>() / v.len() as f64
            };
            let ridge = |x: f64| (x - 30.0).abs() < 4.0;
            let flat = |x: f64| (x - 30.0).abs() > 12.0 && (6.0..54.0).contains(&x);
            let (vr, vf) = (mean_var(&m, &ridge), mean_var(&m, &flat));
            assert!(vr > 1.5 * vf, "ridge {vr} vs flat {vf}");
            // The plain kernel cannot tell them apart.
            let mut p = DepthMap::new(grid, plain.clone(), &c).unwrap();
            p.insert(&pts);
            p.refresh().unwrap();
            let (pr, pf) = (mean_var(&p, &ridge), mean_var(&p, &flat));
            assert!((pr / pf - 1.0).abs() < 0.1, "plain ridge {pr} vs flat {pf}");
        }
    }

    #[test]
    fn a_nadir_track_over_a_plane_with_tiny_noise_still_maps() {
        // Learned from a DVL nadir track alone over a 25° plane (two lines 25 m apart): σn
        // 1 cm against σf 16 m and ℓ 435 m along the lines. The inducing grid's posterior
        // is then PSD only up to its truncated node sums and the plain factorisation failed
        // (`NotPositiveDefinite`); the map must still come out, close to the bed on the lines.
        let grid = Grid::new(0.0, 0.0, 110.0, 90.0, 1.0).unwrap();
        let h = Hyper::new(15.67, 0.0104, vec![435.4, 3.15]);
        let depth = |_x: f64, y: f64| 3.0 + (y - 20.0) * 25f64.to_radians().tan();
        let pts: Vec<DepthPoint> = [32.5, 57.5]
            .iter()
            .flat_map(|&y| {
                (0..466).map(move |k| {
                    let x = 20.0 + 0.15 * k as f64;
                    DepthPoint::new(x, y, depth(x, y))
                })
            })
            .collect();
        let mut m = DepthMap::new(grid, h, &MapConfig::default()).unwrap();
        m.insert(&pts);
        m.refresh().expect("the map refreshes");
        for p in pts.iter().step_by(50) {
            let z = m.depth_at(p.x, p.y);
            assert!(
                (z - p.depth).abs() < 0.2,
                "({}, {}): {z} vs {}",
                p.x,
                p.y,
                p.depth
            );
        }
    }

    /// Sonar-like points on a flat bed at 10 m whose errors are one smooth random field of
    /// standard deviation 0.3 m and correlation exp(−r²/2·5²) (random Fourier features), each
    /// point carrying the field's variance as its own: what a reconstruction's points look like
    /// to the map, with errors correlated along and across track.
    fn correlated_points(seed: u64, tracks: &[Line]) -> Vec<DepthPoint> {
        use rand::{Rng, SeedableRng};
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let (lc, sd, k) = (5.0, 0.3, 64);
        let waves: Vec<(f64, f64, f64)> = (0..k)
            .map(|_| {
                let kx: f64 = StandardNormal.sample(&mut rng);
                let ky: f64 = StandardNormal.sample(&mut rng);
                (
                    kx / lc,
                    ky / lc,
                    rng.random_range(0.0..std::f64::consts::TAU),
                )
            })
            .collect();
        let amp = sd * (2.0 / k as f64).sqrt();
        let field = |x: f64, y: f64| -> f64 {
            waves
                .iter()
                .map(|&(kx, ky, ph)| amp * (kx * x + ky * y + ph).cos())
                .sum()
        };
        let swath = Sampling {
            half_width: 10.0,
            ping_spacing: 0.3,
            sample_spacing: 0.3,
            noise_std: 0.0,
        };
        sonar_points(&Lakebed::Flat { depth: 10.0 }, tracks, &swath, seed)
            .into_iter()
            .map(|p| DepthPoint {
                depth: p.depth + field(p.x, p.y),
                noise_var: Some(sd * sd),
                ..p
            })
            .collect()
    }

    type Line = ((f64, f64), (f64, f64));

    /// Share of the swath's cells whose map error lies within 2σ, and the map's RMSE there.
    fn coverage(m: &DepthMap, grid: &Grid, ylo: f64, yhi: f64) -> (f64, f64) {
        let (mut inside, mut n, mut ss) = (0usize, 0usize, 0.0);
        for k in 0..grid.len() {
            let (_, y) = grid.centre_of(k);
            if y < ylo || y > yhi {
                continue;
            }
            let e = m.map().depth[k] - 10.0;
            ss += e * e;
            inside += (e.abs() <= 2.0 * m.map().variance[k].sqrt()) as usize;
            n += 1;
        }
        (inside as f64 / n as f64, (ss / n as f64).sqrt())
    }

    #[test]
    fn correlated_point_errors_keep_the_map_variance_honest() {
        // Independent errors would let ~20 points per m² average a 0.3 m error away: the
        // map's σ over the swath would be centimetres against decimetres of actual error.
        let grid = Grid::new(0.0, 0.0, 80.0, 40.0, 1.0).unwrap();
        let h = Hyper::new(1.0, 0.05, vec![8.0, 8.0]);
        let tracks = [((0.0, 20.0), (80.0, 20.0))];
        for method in [MapMethod::Inducing, MapMethod::Local] {
            let run = |len: f64| {
                let c = MapConfig {
                    method,
                    point_error_length: len,
                    ..MapConfig::default()
                };
                let (mut inside, mut rmse) = (0.0, 0.0);
                let seeds = 6;
                for seed in 0..seeds {
                    let mut m = DepthMap::new(grid, h.clone(), &c).unwrap();
                    m.insert(&correlated_points(seed, &tracks));
                    m.refresh().unwrap();
                    let (i, r) = coverage(&m, &grid, 12.0, 28.0);
                    inside += i / seeds as f64;
                    rmse += r / seeds as f64;
                }
                (inside, rmse)
            };
            let (honest, rmse) = run(5.0);
            let (independent, rmse_independent) = run(0.0);
            assert!(
                honest >= 0.85 && independent <= 0.5,
                "{method:?}: in 2σ {honest:.2} with the error length, {independent:.2} without"
            );
            // The mean is no worse for it.
            assert!(
                rmse <= 1.05 * rmse_independent,
                "{method:?}: RMSE {rmse:.3} vs {rmse_independent:.3}"
            );
        }
    }

    #[test]
    fn with_correlated_errors_an_incremental_refresh_equals_a_full_recompute() {
        // A new line changes the error shares of bins it did not touch: the tiles that see
        // them are recomputed (local), the grid re-conditioned (inducing).
        // (ℓ 6 m keeps the inducing grid to one dense solve: the iterative one warm-starts.)
        let grid = Grid::new(0.0, 0.0, 80.0, 40.0, 1.0).unwrap();
        let a = correlated_points(1, &[((0.0, 10.0), (80.0, 10.0))]);
        let b = correlated_points(2, &[((40.0, 14.0), (70.0, 14.0))]);
        for (c, l) in [(cfg(), 3.0), (inducing_cfg(), 6.0)] {
            let h = Hyper::new(1.0, 0.05, vec![l, l]);
            let mut inc = DepthMap::new(grid, h.clone(), &c).unwrap();
            inc.insert(&a);
            inc.refresh().unwrap();
            inc.insert(&b);
            inc.refresh().unwrap();
            let mut full = DepthMap::new(grid, h.clone(), &c).unwrap();
            full.insert(&a);
            full.insert(&b);
            full.refresh().unwrap();
            for k in 0..grid.len() {
                let (d, v) = (inc.map().depth[k], inc.map().variance[k]);
                assert!(
                    (d - full.map().depth[k]).abs() < 1e-9,
                    "{:?} depth {k}",
                    c.method
                );
                assert!(
                    (v - full.map().variance[k]).abs() < 1e-12,
                    "{:?} var {k}",
                    c.method
                );
            }
        }
    }
}

//! The inducing grid beyond one dense factorisation: the mean weights `P⁻¹·c·(Σσ⁻²φy, Σσ⁻²φ)`
//! by preconditioned conjugate gradients over the whole grid, the variance from dense solves
//! of overlapping windows.
//!
//! Why this split: `P = I + c²·ΦᵀWΦ` couples nodes only within ~6 ℓ (its entries fall as
//! `exp(-|u_a − u_b|²/2ℓ²)`), so products with it are cheap matrix-free stencils; but the mean
//! is a deconvolution of the data, sensitive to data far away, and windowed means were
//! 1.9–17 σn off, so it is solved globally. The variance at a cell depends on `P⁻¹` only
//! among the nodes within a few ℓ of it; a window that reaches `halo` length scales past a
//! tile of cells gives it, and the block of its inverse on the tile's own nodes is a
//! preconditioner for the global solve (a block Jacobi on `P⁻¹` rather than on `P`).
//! `P` is a mass-matrix-like operator (identity plus a positive smoothing), whose hard
//! directions are local, so local blocks precondition it without a coarse space.

use super::{axis_range, GridGp, Window};
use crate::gp::dense;
use crate::gp::local::CellPrediction;
use crate::gp::GpError;

/// Couplings whose kernel factor `exp(-|u_a − u_b|²/2ℓ²)` is below `e^-STENCIL_CUT` are left
/// out of the products. Measured against the dense solve (medium grids, 4 cases): a cut at
/// `e^-18` left the mean up to 6e-3 σn off whatever the tolerance (the solve amplifies the
/// dropped terms), `e^-22` ≤ 1e-3 σn at tolerance 1e-8, `e^-30` ≤ 1e-5 σn at 1e-10.
const STENCIL_CUT: f64 = 22.0;

/// How the iterative path tiles and stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterativeSettings {
    /// Nodes per side of a tile's core (its cells are those nearest to these nodes).
    pub core: usize,
    /// How far each window reaches past its core, length scales: measured against the
    /// dense solve, the largest variance error was 1.7–2.0 % at 3 ℓ, 0.7–0.8 % at 4 ℓ,
    /// 0.1–0.3 % at 5 ℓ (the window conditions its edge nodes on zero outside).
    pub halo: f64,
    /// Nodes by which each preconditioner block reaches past its core (blocks overlap).
    pub ring: usize,
    /// Stop when `|r| ≤ tol·|b|` for both right-hand sides.
    pub tol: f64,
    /// Most conjugate-gradient iterations.
    pub max_iter: usize,
}

impl Default for IterativeSettings {
    fn default() -> Self {
        IterativeSettings {
            core: 8,
            halo: 4.0,
            ring: 0,
            tol: 1e-8,
            max_iter: 500,
        }
    }
}

/// The global mean weights of the last solve (a warm start for the next).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IterativeState {
    alpha_y: Vec<f64>,
    alpha_1: Vec<f64>,
}

/// How a solve went.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct IterativeReport {
    /// Iterations run.
    pub iterations: usize,
    /// Whether the final true residual is within 10 × [`IterativeSettings::tol`] (if not, the
    /// last iterate is used, with a warning).
    pub converged: bool,
    /// `|r|/|b|` at the end, worse of the two right-hand sides.
    pub residual: f64,
    /// Windows factorised (the others held no data: `P = I` there).
    pub windows: usize,
}

/// `y = P·x` without storing `P`: the data term `c²·k(u_a − u_b)·D(m_ab)` read from `D`'s
/// four parity planes (so each offset's row is contiguous).
struct Operator {
    nx: usize,
    ny: usize,
    /// `D` at half-grid `(2i + p, 2j + q)` in plane `p + 2q`, row-major `nx × ny` (padded).
    planes: [Vec<f64>; 4],
    /// `(di, dj, c²·kx·ky)` for the offsets whose kernel factor is above `e^-CUT`.
    offsets: Vec<(isize, isize, f64)>,
}

impl Operator {
    fn new(gp: &GridGp) -> Self {
        let g = gp.nodes;
        let (nx, ny, hw) = (g.nx, g.ny, 2 * g.nx - 1);
        let mut planes: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; nx * ny]);
        for hj in 0..2 * ny - 1 {
            for hi in 0..hw {
                planes[(hi & 1) + 2 * (hj & 1)][(hj >> 1) * nx + (hi >> 1)] = gp.dens[hj * hw + hi];
            }
        }
        let (sx, sy) = (g.hx * gp.inv_ls[0], g.hy * gp.inv_ls[1]);
        let mut offsets = Vec::new();
        let (rx, ry) = (
            ((2.0 * STENCIL_CUT).sqrt() / sx) as isize,
            ((2.0 * STENCIL_CUT).sqrt() / sy) as isize,
        );
        for dj in -ry..=ry {
            for di in -rx..=rx {
                let e = 0.5 * ((di as f64 * sx).powi(2) + (dj as f64 * sy).powi(2));
                if e <= STENCIL_CUT {
                    offsets.push((di, dj, gp.c2 * (-e).exp()));
                }
            }
        }
        Operator {
            nx,
            ny,
            planes,
            offsets,
        }
    }

    /// `y_k = P·x_k` for both right-hand sides, rows spread over `threads` (each row is
    /// computed by one thread in a fixed order: the result does not depend on `threads`).
    fn apply(&self, x: [&[f64]; 2], y: [&mut [f64]; 2], threads: usize) {
        let (nx, ny) = (self.nx, self.ny);
        let rows = |j0: usize, y0: &mut [f64], y1: &mut [f64]| {
            for (r, (o0, o1)) in y0.chunks_mut(nx).zip(y1.chunks_mut(nx)).enumerate() {
                let j = j0 + r;
                o0.copy_from_slice(&x[0][j * nx..(j + 1) * nx]);
                o1.copy_from_slice(&x[1][j * nx..(j + 1) * nx]);
                for &(di, dj, w) in &self.offsets {
                    let jj = j as isize + dj;
                    if jj < 0 || jj >= ny as isize {
                        continue;
                    }
                    let plane = &self.planes[(di.rem_euclid(2) + 2 * dj.rem_euclid(2)) as usize];
                    let prow = (j as isize + dj.div_euclid(2)) as usize * nx;
                    let (i0, i1) = ((-di).max(0) as usize, (nx as isize - di.max(0)) as usize);
                    let pc = (prow as isize + di.div_euclid(2)) as usize;
                    let xc = (jj as usize * nx) as isize + di;
                    let d = &plane[pc + i0..pc + i1];
                    let xa = &x[0][(xc + i0 as isize) as usize..(xc + i1 as isize) as usize];
                    let xb = &x[1][(xc + i0 as isize) as usize..(xc + i1 as isize) as usize];
                    for (k, ((o0, o1), dv)) in o0[i0..i1]
                        .iter_mut()
                        .zip(&mut o1[i0..i1])
                        .zip(d)
                        .enumerate()
                    {
                        let c = w * dv;
                        *o0 += c * xa[k];
                        *o1 += c * xb[k];
                    }
                }
            }
        };
        let [y0, y1] = y;
        let t = threads.clamp(1, ny);
        if t == 1 {
            rows(0, y0, y1);
            return;
        }
        let per = ny.div_ceil(t);
        std::thread::scope(|s| {
            for (k, (a, b)) in y0
                .chunks_mut(per * nx)
                .zip(y1.chunks_mut(per * nx))
                .enumerate()
            {
                let rows = &rows;
                s.spawn(move || rows(k * per, a, b));
            }
        });
    }
}

/// One tile: its core nodes, its window, and the cells nearest its core.
struct Tile {
    core: Window,
    /// The core grown by the preconditioner's overlap.
    ext: Window,
    win: Window,
    /// Cell columns `p0..p1` and rows `q0..q1` of the map.
    cells: (usize, usize, usize, usize),
}

/// What a tile's window solve leaves: the core block of `P_W⁻¹` (`None` where `P = I`) and
/// the variance of its cells (row-major over its cells).
struct TileSolve {
    block: Option<Vec<f64>>,
    variance: Vec<f64>,
}

/// Indices `0..n` grouped by `key(v)/core` (`key` nondecreasing over `vs`): per group `[lo, hi)`.
fn groups(
    vs: &[f64],
    key: impl Fn(f64) -> usize,
    core: usize,
    ngroups: usize,
) -> Vec<(usize, usize)> {
    let mut out = vec![(0, 0); ngroups];
    let mut start = 0;
    while start < vs.len() {
        let g = key(vs[start]) / core;
        let mut end = start + 1;
        while end < vs.len() && key(vs[end]) / core == g {
            end += 1;
        }
        out[g.min(ngroups - 1)] = (start, end);
        start = end;
    }
    out
}

/// Run `f` on every item, spread over `threads` scoped threads in contiguous chunks, results
/// in order (each item's arithmetic does not depend on `threads`).
fn par_map<T: Sync, R: Send>(items: &[T], threads: usize, f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let t = threads.clamp(1, items.len().max(1));
    if t == 1 {
        return items.iter().map(f).collect();
    }
    let chunk = items.len().div_ceil(t);
    let f = &f;
    std::thread::scope(|s| {
        let hs: Vec<_> = items
            .chunks(chunk)
            .map(|c| s.spawn(move || c.iter().map(f).collect::<Vec<_>>()))
            .collect();
        hs.into_iter()
            .flat_map(|h| h.join().expect("inducing grid worker panicked"))
            .collect()
    })
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl GridGp {
    /// Predictions at the cell centres `xs × ys` (ascending; index `q·xs.len() + p`) from the
    /// global iterative mean and windowed variances; `state` holds the previous solve's
    /// weights (a warm start) and is updated. A solve that does not converge within
    /// `settings.max_iter` is logged and its last iterate used.
    pub fn predict_iterative(
        &self,
        settings: &IterativeSettings,
        state: &mut IterativeState,
        xs: &[f64],
        ys: &[f64],
        threads: usize,
    ) -> Result<(Vec<CellPrediction>, IterativeReport), GpError> {
        let bad = |v: f64, min: f64| v.is_nan() || v < min;
        if settings.core == 0 || bad(settings.halo, 0.0) || bad(settings.tol, f64::MIN_POSITIVE) {
            return Err(GpError::Invalid(format!(
                "bad iterative settings {settings:?}"
            )));
        }
        let n = self.nodes.len();
        let tiles = self.tiles(settings, xs, ys);
        // Windows: the preconditioner's blocks and the cells' variances.
        let solves: Vec<Result<TileSolve, GpError>> =
            par_map(&tiles, threads, |t| self.solve_tile(t, xs, ys));
        let solves: Vec<TileSolve> = solves.into_iter().collect::<Result<_, _>>()?;
        let windows = solves.iter().filter(|s| s.block.is_some()).count();
        // Right-hand sides c·Σσ⁻²φy and c·Σσ⁻²φ.
        let cc = self.c2.sqrt();
        let b: [Vec<f64>; 2] = [
            self.sy.iter().map(|v| cc * v).collect(),
            self.s1.iter().map(|v| cc * v).collect(),
        ];
        let op = Operator::new(self);
        let nx = self.nodes.nx;
        let precond = |r: [&[f64]; 2], z: [&mut [f64]; 2]| precondition(&tiles, &solves, nx, r, z);
        // Preconditioned CG on both right-hand sides, warm-started.
        let x0: [Vec<f64>; 2] = if state.alpha_y.len() == n && state.alpha_1.len() == n {
            [state.alpha_y.clone(), state.alpha_1.clone()]
        } else {
            [vec![0.0; n], vec![0.0; n]]
        };
        let apply = |x: [&[f64]; 2], y: [&mut [f64]; 2]| op.apply(x, y, threads);
        let (x, it, residual) = conjugate_gradients(apply, precond, &b, x0, settings);
        let converged = residual <= 10.0 * settings.tol;
        if !x.iter().flatten().all(|v| v.is_finite()) {
            return Err(GpError::NonFinite("inducing grid mean"));
        }
        if converged {
            tracing::debug!(iterations = it, residual, windows, "inducing grid solved");
        } else {
            tracing::warn!(
                iterations = it,
                residual,
                tol = settings.tol,
                "inducing grid mean did not converge: using the last iterate"
            );
        }
        // Means per tile from the global weights, over the nodes within reach of its cells.
        let means: Vec<Vec<CellPrediction>> =
            par_map(&tiles, threads, |t| self.tile_means(t, &x, xs, ys));
        let px = xs.len();
        let mut out = vec![
            CellPrediction {
                a: 0.0,
                w: 1.0,
                variance: self.sf2
            };
            px * ys.len()
        ];
        for ((t, s), m) in tiles.iter().zip(&solves).zip(&means) {
            let (p0, p1, q0, q1) = t.cells;
            let w = p1 - p0;
            for q in q0..q1 {
                for p in p0..p1 {
                    let k = (q - q0) * w + p - p0;
                    out[q * px + p] = CellPrediction {
                        a: m[k].a,
                        w: m[k].w,
                        variance: s.variance[k],
                    };
                }
            }
        }
        let [ay, a1] = x;
        *state = IterativeState {
            alpha_y: ay,
            alpha_1: a1,
        };
        Ok((
            out,
            IterativeReport {
                iterations: it,
                converged,
                residual,
                windows,
            },
        ))
    }

    /// The grid cut into `settings.core`-node tiles, each with its window (core + halo) and
    /// the cells whose nearest node lies in its core.
    fn tiles(&self, settings: &IterativeSettings, xs: &[f64], ys: &[f64]) -> Vec<Tile> {
        let g = self.nodes;
        let (nx, ny) = (g.nx, g.ny);
        let c = settings.core;
        let (tx, ty) = (nx.div_ceil(c), ny.div_ceil(c));
        let halo_x = (settings.halo / (g.hx * self.inv_ls[0])).ceil() as usize;
        let halo_y = (settings.halo / (g.hy * self.inv_ls[1])).ceil() as usize;
        let node_x = |x: f64| (((x - g.x0) / g.hx).round().max(0.0) as usize).min(nx - 1);
        let node_y = |y: f64| (((y - g.y0) / g.hy).round().max(0.0) as usize).min(ny - 1);
        let cols = groups(xs, node_x, c, tx);
        let rows = groups(ys, node_y, c, ty);
        let mut tiles = Vec::with_capacity(tx * ty);
        let ring = settings.ring;
        for (b, &(q0, q1)) in rows.iter().enumerate() {
            for (a, &(p0, p1)) in cols.iter().enumerate() {
                let core = Window {
                    i0: a * c,
                    i1: ((a + 1) * c).min(nx),
                    j0: b * c,
                    j1: ((b + 1) * c).min(ny),
                };
                let win = Window {
                    i0: core.i0.saturating_sub(halo_x),
                    i1: (core.i1 + halo_x).min(nx),
                    j0: core.j0.saturating_sub(halo_y),
                    j1: (core.j1 + halo_y).min(ny),
                };
                let ext = Window {
                    i0: core.i0.saturating_sub(ring).max(win.i0),
                    i1: (core.i1 + ring).min(win.i1),
                    j0: core.j0.saturating_sub(ring).max(win.j0),
                    j1: (core.j1 + ring).min(win.j1),
                };
                tiles.push(Tile {
                    core,
                    ext,
                    win,
                    cells: (p0, p1, q0, q1),
                });
            }
        }
        tiles
    }

    /// One tile's window solved densely: the preconditioner block over its extended core
    /// and its cells' variances (`None` block where the window holds no data).
    fn solve_tile(&self, t: &Tile, xs: &[f64], ys: &[f64]) -> Result<TileSolve, GpError> {
        let (p0, p1, q0, q1) = t.cells;
        let ncell = (p1 - p0) * (q1 - q0);
        if !self.has_data(t.win) {
            return Ok(TileSolve {
                block: None,
                variance: vec![self.sf2; ncell],
            });
        }
        let m = t.win.len();
        let p = self.factor(t.win, 1)?;
        let mut sigma = dense::inverse_from_cholesky(&p, m, 1);
        drop(p);
        for k in 0..m {
            for r in k + 1..m {
                sigma[r * m + k] = sigma[k * m + r];
            }
        }
        let wx = t.win.i1 - t.win.i0;
        let e = t.ext;
        let core_idx: Vec<usize> = (e.j0..e.j1)
            .flat_map(|j| (e.i0..e.i1).map(move |i| (j - t.win.j0) * wx + i - t.win.i0))
            .collect();
        let block: Vec<f64> = core_idx
            .iter()
            .flat_map(|&b| core_idx.iter().map(move |&a| (a, b)))
            .map(|(a, b)| sigma[b * m + a])
            .collect();
        let variance = if ncell > 0 {
            self.predict_in(t.win, None, Some(&sigma), &xs[p0..p1], &ys[q0..q1])
                .into_iter()
                .map(|c| c.variance)
                .collect()
        } else {
            Vec::new()
        };
        if !block.iter().chain(&variance).all(|v| v.is_finite()) {
            return Err(GpError::NonFinite("inducing grid window"));
        }
        Ok(TileSolve {
            block: Some(block),
            variance,
        })
    }

    /// The posterior means of one tile's cells from the global weights `x`, over the nodes
    /// within the kernel's reach of them.
    fn tile_means(
        &self,
        t: &Tile,
        x: &[Vec<f64>; 2],
        xs: &[f64],
        ys: &[f64],
    ) -> Vec<CellPrediction> {
        let g = self.nodes;
        let (nx, ny) = (g.nx, g.ny);
        let (mx, my) = self.reach();
        let (p0, p1, q0, q1) = t.cells;
        if p1 == p0 || q1 == q0 {
            return Vec::new();
        }
        let (i0, i1) = axis_range(
            g.x0,
            g.hx,
            nx,
            0.5 * (xs[p0] + xs[p1 - 1]),
            0.5 * (xs[p1 - 1] - xs[p0]) + mx,
        );
        let (j0, j1) = axis_range(
            g.y0,
            g.hy,
            ny,
            0.5 * (ys[q0] + ys[q1 - 1]),
            0.5 * (ys[q1 - 1] - ys[q0]) + my,
        );
        let win = Window { i0, i1, j0, j1 };
        if win.is_empty() {
            return vec![
                CellPrediction {
                    a: 0.0,
                    w: 1.0,
                    variance: 0.0
                };
                (p1 - p0) * (q1 - q0)
            ];
        }
        let gather = |s: &[f64]| -> Vec<f64> {
            (j0..j1)
                .flat_map(|j| s[j * nx + i0..j * nx + i1].iter().copied())
                .collect()
        };
        let (ay, a1) = (gather(&x[0]), gather(&x[1]));
        self.predict_in(win, Some((&ay, &a1)), None, &xs[p0..p1], &ys[q0..q1])
    }
}

/// The block-Jacobi preconditioner: each tile's dense block on its extended core (the
/// identity on tiles without data), summed.
fn precondition(
    tiles: &[Tile],
    solves: &[TileSolve],
    nx: usize,
    r: [&[f64]; 2],
    z: [&mut [f64]; 2],
) {
    let [z0, z1] = z;
    z0.iter_mut().for_each(|v| *v = 0.0);
    z1.iter_mut().for_each(|v| *v = 0.0);
    for (t, s) in tiles.iter().zip(solves) {
        let k = match s.block {
            Some(_) => &t.ext,
            None => &t.core,
        };
        let nc = k.len();
        let idx = |u: usize| (k.j0 + u / (k.i1 - k.i0)) * nx + k.i0 + u % (k.i1 - k.i0);
        match &s.block {
            None => {
                for u in 0..nc {
                    z0[idx(u)] += r[0][idx(u)];
                    z1[idx(u)] += r[1][idx(u)];
                }
            }
            Some(bl) => {
                let ra: Vec<f64> = (0..nc).map(|u| r[0][idx(u)]).collect();
                let rb: Vec<f64> = (0..nc).map(|u| r[1][idx(u)]).collect();
                for u in 0..nc {
                    let col = &bl[u * nc..(u + 1) * nc];
                    z0[idx(u)] += dot(col, &ra);
                    z1[idx(u)] += dot(col, &rb);
                }
            }
        }
    }
}

/// Preconditioned conjugate gradients on two right-hand sides at once (one operator
/// application serves both), from `x`; returns the solution, the iterations and the true
/// relative residual (the recurrence drifts from it over many iterations).
fn conjugate_gradients(
    apply: impl Fn([&[f64]; 2], [&mut [f64]; 2]),
    precond: impl Fn([&[f64]; 2], [&mut [f64]; 2]),
    b: &[Vec<f64>; 2],
    mut x: [Vec<f64>; 2],
    settings: &IterativeSettings,
) -> ([Vec<f64>; 2], usize, f64) {
    let n = b[0].len();
    let mut r = [vec![0.0; n], vec![0.0; n]];
    {
        let [r0, r1] = &mut r;
        apply([&x[0], &x[1]], [r0, r1]);
    }
    for k in 0..2 {
        r[k].iter_mut().zip(&b[k]).for_each(|(r, b)| *r = b - *r);
    }
    let bnorm = [dot(&b[0], &b[0]).sqrt(), dot(&b[1], &b[1]).sqrt()];
    let rel = |r: &[Vec<f64>; 2], k: usize| {
        if bnorm[k] > 0.0 {
            dot(&r[k], &r[k]).sqrt() / bnorm[k]
        } else {
            0.0
        }
    };
    let mut z = [vec![0.0; n], vec![0.0; n]];
    {
        let [z0, z1] = &mut z;
        precond([&r[0], &r[1]], [z0, z1]);
    }
    let mut d = z.clone();
    let mut rz = [dot(&r[0], &z[0]), dot(&r[1], &z[1])];
    let mut q = [vec![0.0; n], vec![0.0; n]];
    let mut done = [rel(&r, 0) <= settings.tol, rel(&r, 1) <= settings.tol];
    let mut it = 0;
    while !(done[0] && done[1]) && it < settings.max_iter {
        it += 1;
        {
            let [q0, q1] = &mut q;
            apply([&d[0], &d[1]], [q0, q1]);
        }
        for k in 0..2 {
            if done[k] {
                continue;
            }
            let dq = dot(&d[k], &q[k]);
            if dq.is_nan() || dq <= 0.0 {
                done[k] = true;
                continue;
            }
            let a = rz[k] / dq;
            x[k].iter_mut().zip(&d[k]).for_each(|(x, d)| *x += a * d);
            r[k].iter_mut().zip(&q[k]).for_each(|(r, q)| *r -= a * q);
        }
        {
            let [z0, z1] = &mut z;
            precond([&r[0], &r[1]], [z0, z1]);
        }
        for k in 0..2 {
            if done[k] {
                continue;
            }
            if rel(&r, k) <= settings.tol {
                done[k] = true;
                continue;
            }
            let rz_new = dot(&r[k], &z[k]);
            let beta = rz_new / rz[k];
            rz[k] = rz_new;
            d[k].iter_mut()
                .zip(&z[k])
                .for_each(|(d, z)| *d = z + beta * *d);
        }
    }
    // The true residual (the recurrence drifts from it over many iterations).
    {
        let [q0, q1] = &mut q;
        apply([&x[0], &x[1]], [q0, q1]);
    }
    for k in 0..2 {
        r[k].iter_mut()
            .zip(&b[k])
            .zip(&q[k])
            .for_each(|((r, b), q)| *r = b - q);
    }
    let residual = rel(&r, 0).max(rel(&r, 1));
    (x, it, residual)
}

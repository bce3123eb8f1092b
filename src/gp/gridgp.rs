//! The map's inducing grid: the SE kernel as a sum over a regular grid of nodes,
//! `f(x) = Σ_a c·φ_a(x)·v_a` with `v ~ N(0, I)` and `φ_a(x) = exp(-|x − u_a|²/ℓ²)` (per axis),
//! accumulated point by point and solved on windows of nodes.
//!
//! Why this form (rather than `gp::inducing`'s `Kuu`-based DTC): the SE kernel is the
//! self-convolution of a Gaussian of half its width, so `c²·Σ_a φ_a(x) φ_a(x')` is a Riemann
//! sum of that convolution; at a node spacing `h` its relative error is `≈ 2·exp(-2π²(ℓ/2h)²)`
//! per axis (5e-9 at `h = ½ ℓ`, 1e-4 at `0.7 ℓ`). The prior of `v` is the identity, so the
//! posterior precision `P = I + c²·Σ_i σ_i⁻² φ(x_i) φ(x_i)ᵀ` is well conditioned without
//! jitter, and nothing needs `Kuu⁻¹`. The variance adds back the prior the grid misses at a
//! query, `σf² − c²|φ*|²`, so cells near the node grid's edge keep the exact prior variance.
//!
//! The data enter only through `Σ_i σ_i⁻² φ_a(x_i) φ_b(x_i) =
//! exp(-|u_a − u_b|²/2ℓ²) · D(m_ab)`, `D(m) = Σ_i σ_i⁻² exp(-2|x_i − m|²/ℓ²)`, whose midpoints
//! `m_ab` lie on the half-spacing grid, and through `Σ_i σ_i⁻² φ(x_i) y_i` and
//! `Σ_i σ_i⁻² φ(x_i)` (kept apart so the prior mean can change): each point adds to the
//! nodes within ~4 ℓ of it, `O(1)` per point, so insertion is incremental and exact up to
//! terms below `e^-18` of the point's weight.
//!
//! A solve takes a rectangular window of nodes, factorises `P` restricted to it (dense), and
//! predicts cells on a rectangle of the map grid using the grid's tensor structure
//! (`φ* = gx ⊗ gy`), so the variance of a whole tile costs a few small matrix products
//! instead of a triangular solve per cell.

mod iterative;

pub use iterative::{IterativeReport, IterativeSettings, IterativeState};

use super::dense;
use super::hyper::Hyper;
use super::local::CellPrediction;
use super::GpError;

/// Terms below `e^-CUT` of a point's peak weight are not accumulated.
const CUT: f64 = 18.0;

/// Refuse node grids larger than this (the accumulators are dense over the grid).
pub const MAX_NODES: usize = 4_000_000;

/// A regular grid of nodes: node `(i, j)` at `(x0 + i·hx, y0 + j·hy)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeGrid {
    /// x of node column 0, m.
    pub x0: f64,
    /// y of node row 0, m.
    pub y0: f64,
    /// Node spacing along x, m.
    pub hx: f64,
    /// Node spacing along y, m.
    pub hy: f64,
    /// Node columns.
    pub nx: usize,
    /// Node rows.
    pub ny: usize,
}

impl NodeGrid {
    /// Number of nodes, `nx × ny`.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether there is no node.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// x of node column `i`, m.
    pub fn x(&self, i: usize) -> f64 {
        self.x0 + i as f64 * self.hx
    }

    /// y of node row `j`, m.
    pub fn y(&self, j: usize) -> f64 {
        self.y0 + j as f64 * self.hy
    }

    /// Nodes along x within `r` of `v`, as `[lo, hi)`.
    pub fn range_x(&self, v: f64, r: f64) -> (usize, usize) {
        axis_range(self.x0, self.hx, self.nx, v, r)
    }

    /// Nodes along y within `r` of `v`, as `[lo, hi)`.
    pub fn range_y(&self, v: f64, r: f64) -> (usize, usize) {
        axis_range(self.y0, self.hy, self.ny, v, r)
    }
}

/// Nodes of the grid [`GridGp::new`] would build (no checks, no allocation).
pub fn node_count(
    length_scales: [f64; 2],
    bounds: (f64, f64, f64, f64),
    spacing: f64,
    margin: f64,
) -> usize {
    let nx = axis(bounds.0, bounds.2, length_scales[0], spacing, margin).2;
    let ny = axis(bounds.1, bounds.3, length_scales[1], spacing, margin).2;
    nx.saturating_mul(ny)
}

/// One axis of the node grid over `[lo, hi]` grown by `margin·ℓ`: (origin, spacing, count),
/// centred on the range so the grid is symmetric about it.
fn axis(lo: f64, hi: f64, l: f64, spacing: f64, margin: f64) -> (f64, f64, usize) {
    let (lo, hi, h) = (lo - margin * l, hi + margin * l, spacing * l);
    let n = ((hi - lo) / h).ceil().clamp(1.0, 1e9) as usize + 1;
    (0.5 * (lo + hi) - 0.5 * (n - 1) as f64 * h, h, n)
}

/// Indices `k` in `0..n` with `|origin + k·h − v| ≤ r`, as `[lo, hi)` (empty as `(0, 0)`).
fn axis_range(origin: f64, h: f64, n: usize, v: f64, r: f64) -> (usize, usize) {
    let lo = ((v - r - origin) / h).ceil().max(0.0);
    let hi = (((v + r - origin) / h).floor() + 1.0).min(n as f64);
    if hi.is_nan() || lo.is_nan() || hi <= lo {
        return (0, 0);
    }
    (lo as usize, hi as usize)
}

/// A rectangle of nodes `[i0, i1) × [j0, j1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// First node column.
    pub i0: usize,
    /// One past the last node column.
    pub i1: usize,
    /// First node row.
    pub j0: usize,
    /// One past the last node row.
    pub j1: usize,
}

impl Window {
    /// Number of nodes in the window.
    pub fn len(&self) -> usize {
        (self.i1 - self.i0) * (self.j1 - self.j0)
    }

    /// Whether the window holds no node.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The accumulated data of an inducing grid (plain, two-length-scale kernel).
#[derive(Debug, Clone)]
pub struct GridGp {
    sf2: f64,
    inv_ls: [f64; 2],
    /// `c²`: the weight that makes `c²·Σ_a φ_a φ_a` the kernel.
    c2: f64,
    nodes: NodeGrid,
    /// `D` on the half-spacing grid, `(2nx − 1) × (2ny − 1)`, x fastest.
    dens: Vec<f64>,
    /// `Σ_i σ_i⁻² φ_a(x_i) y_i` and `Σ_i σ_i⁻² φ_a(x_i)` per node, x fastest.
    sy: Vec<f64>,
    s1: Vec<f64>,
    points: u64,
    /// Scratch rows for `add` (kept to spare two allocations per point).
    ex: Vec<f64>,
    ey: Vec<f64>,
}

/// One window's factorised posterior: enough to predict any cell whose support lies in it.
pub struct WindowSolve {
    win: Window,
    /// `P⁻¹ c·Σ σ⁻² φ y` and `P⁻¹ c·Σ σ⁻² φ`.
    alpha_y: Vec<f64>,
    alpha_1: Vec<f64>,
    /// `P⁻¹`, full symmetric, column-major (`m × m`, node `(ia, ja)` at `ja·wx + ia`).
    sigma: Vec<f64>,
}

impl GridGp {
    /// An empty grid of nodes every `spacing` length scales per axis over
    /// `bounds = (xmin, ymin, xmax, ymax)` grown by `margin` length scales.
    pub fn new(
        hyper: &Hyper,
        bounds: (f64, f64, f64, f64),
        spacing: f64,
        margin: f64,
    ) -> Result<Self, GpError> {
        hyper.validate().map_err(GpError::Invalid)?;
        if hyper.dim() != 2 {
            return Err(GpError::Invalid(
                "inducing grid needs two length scales".into(),
            ));
        }
        if !(spacing.is_finite() && spacing > 0.0 && spacing <= 1.0) {
            return Err(GpError::Invalid(format!(
                "inducing spacing {spacing}: must be in (0, 1] length scales"
            )));
        }
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(GpError::Invalid(format!(
                "inducing margin {margin}: must be ≥ 0"
            )));
        }
        let (x0, y0, x1, y1) = bounds;
        if !(x0.is_finite() && y0.is_finite() && x1.is_finite() && y1.is_finite())
            || x1 <= x0
            || y1 <= y0
        {
            return Err(GpError::Invalid(
                "inducing bounds must be finite, min < max".into(),
            ));
        }
        let ls = [hyper.length_scales[0], hyper.length_scales[1]];
        let (ox, hx, nx) = axis(x0, x1, ls[0], spacing, margin);
        let (oy, hy, ny) = axis(y0, y1, ls[1], spacing, margin);
        if nx.saturating_mul(ny) > MAX_NODES {
            return Err(GpError::Invalid(format!(
                "{nx} × {ny} inducing values: more than {MAX_NODES}"
            )));
        }
        let sf2 = hyper.signal_std.powi(2);
        let nodes = NodeGrid {
            x0: ox,
            y0: oy,
            hx,
            hy,
            nx,
            ny,
        };
        Ok(GridGp {
            sf2,
            inv_ls: [1.0 / ls[0], 1.0 / ls[1]],
            // Σ_a over a grid of cell area hx·hy approximates ∫ du / (hx·hy), and
            // ∫ exp(-(x−u)²/ℓ² − (x'−u)²/ℓ²) du = ℓ·√(π/2)·exp(-(x−x')²/2ℓ²) per axis.
            c2: sf2 * hx * hy / (ls[0] * ls[1] * std::f64::consts::FRAC_PI_2),
            nodes,
            dens: vec![0.0; (2 * nx - 1) * (2 * ny - 1)],
            sy: vec![0.0; nx * ny],
            s1: vec![0.0; nx * ny],
            points: 0,
            ex: Vec::new(),
            ey: Vec::new(),
        })
    }

    /// The inducing nodes.
    pub fn nodes(&self) -> &NodeGrid {
        &self.nodes
    }

    /// Points added so far.
    pub fn points(&self) -> u64 {
        self.points
    }

    /// Reach of one point's basis functions, metres per axis: nodes farther than this from a
    /// point get none of its weight.
    pub fn reach(&self) -> (f64, f64) {
        let r = CUT.sqrt();
        (r / self.inv_ls[0], r / self.inv_ls[1])
    }

    /// Add one observation of depth `z` at `(x, y)` with noise variance `var` (finite and
    /// positive: callers check).
    pub fn add(&mut self, x: f64, y: f64, z: f64, var: f64) {
        debug_assert!(var > 0.0 && var.is_finite());
        let w = 1.0 / var;
        let g = self.nodes;
        self.points += 1;
        // D on the half grid: exp(-2 d²/ℓ²), kept while 2 d²/ℓ² ≤ CUT.
        let hw = 2 * g.nx - 1;
        let r = (0.5 * CUT).sqrt();
        let (i0, i1) = axis_range(g.x0, 0.5 * g.hx, hw, x, r / self.inv_ls[0]);
        let (j0, j1) = axis_range(g.y0, 0.5 * g.hy, 2 * g.ny - 1, y, r / self.inv_ls[1]);
        let (mut ex, mut ey) = (std::mem::take(&mut self.ex), std::mem::take(&mut self.ey));
        gauss_into(g.x0, 0.5 * g.hx, i0, i1, x, self.inv_ls[0], 2.0, &mut ex);
        gauss_into(g.y0, 0.5 * g.hy, j0, j1, y, self.inv_ls[1], 2.0, &mut ey);
        for (j, &e) in (j0..j1).zip(&ey) {
            let c = w * e;
            let row = &mut self.dens[j * hw + i0..j * hw + i1];
            row.iter_mut().zip(&ex).for_each(|(v, &e)| *v += c * e);
        }
        // Node sums: exp(-d²/ℓ²), kept while d²/ℓ² ≤ CUT.
        let (rx, ry) = self.reach();
        let (i0, i1) = g.range_x(x, rx);
        let (j0, j1) = g.range_y(y, ry);
        gauss_into(g.x0, g.hx, i0, i1, x, self.inv_ls[0], 1.0, &mut ex);
        gauss_into(g.y0, g.hy, j0, j1, y, self.inv_ls[1], 1.0, &mut ey);
        let wz = w * z;
        for (j, &e) in (j0..j1).zip(&ey) {
            let k = j * g.nx;
            let (c1, cy) = (w * e, wz * e);
            let s1 = &mut self.s1[k + i0..k + i1];
            s1.iter_mut().zip(&ex).for_each(|(v, &e)| *v += c1 * e);
            let sy = &mut self.sy[k + i0..k + i1];
            sy.iter_mut().zip(&ex).for_each(|(v, &e)| *v += cy * e);
        }
        (self.ex, self.ey) = (ex, ey);
    }

    /// The posterior precision `P` restricted to the nodes of `win`, column-major `m × m`
    /// (`m = win.len()`), lower triangle only (the strict upper triangle is zero).
    fn assemble(&self, win: Window) -> Vec<f64> {
        let (wx, wy) = (win.i1 - win.i0, win.j1 - win.j0);
        let m = wx * wy;
        let g = self.nodes;
        let kx: Vec<f64> = (0..wx)
            .map(|d| (-0.5 * (d as f64 * g.hx * self.inv_ls[0]).powi(2)).exp())
            .collect();
        let ky: Vec<f64> = (0..wy)
            .map(|d| (-0.5 * (d as f64 * g.hy * self.inv_ls[1]).powi(2)).exp())
            .collect();
        let hw = 2 * g.nx - 1;
        let mut p = vec![0.0; m * m];
        for b in 0..m {
            let (ib, jb) = (b % wx, b / wx);
            for a in b..m {
                let (ia, ja) = (a % wx, a / wx);
                let k = kx[ia.abs_diff(ib)] * ky[ja.abs_diff(jb)];
                let d = self.dens[(2 * win.j0 + ja + jb) * hw + 2 * win.i0 + ia + ib];
                p[b * m + a] = self.c2 * k * d;
            }
            p[b * m + b] += 1.0;
        }
        p
    }

    /// [`Self::assemble`] Cholesky-factorised: the lower factor, its strict upper triangle
    /// zeroed. With escalating diagonal jitter where the plain factorisation fails (the shared
    /// [`super::exact::factor_jittered`]). Why: the node sums keep each Gaussian only out to
    /// `CUT`, so `P = I + c²·…` is PSD only up to that truncation; with a tiny learned noise
    /// (c² ~ 10⁶, e.g. a nadir track alone over a plane) the truncation error outgrows the `I`.
    /// The jitter is a slightly stronger prior at the nodes, logged.
    fn factor(&self, win: Window, threads: usize) -> Result<Vec<f64>, GpError> {
        let m = win.len();
        let mut p = self.assemble(win);
        let jitter = super::exact::factor_jittered(&mut p, m, threads, || self.assemble(win))?;
        if jitter > 0.0 {
            tracing::warn!(
                jitter,
                "inducing-grid posterior needed diagonal jitter (a very small noise_std)"
            );
        }
        for c in 0..m {
            p[c * m..c * m + c].iter_mut().for_each(|v| *v = 0.0);
        }
        Ok(p)
    }

    /// Whether any point's weight reaches the nodes of `win` (else `P` there is `I`).
    fn has_data(&self, win: Window) -> bool {
        let hw = 2 * self.nodes.nx - 1;
        (2 * win.j0..2 * win.j1 - 1).any(|j| {
            self.dens[j * hw + 2 * win.i0..j * hw + 2 * win.i1 - 1]
                .iter()
                .any(|&d| d != 0.0)
        })
    }

    /// Factorise the posterior restricted to the nodes of `win` (the nodes outside are
    /// held at their prior mean, zero).
    pub fn solve(&self, win: Window, threads: usize) -> Result<WindowSolve, GpError> {
        if win.is_empty() || win.i1 > self.nodes.nx || win.j1 > self.nodes.ny {
            return Err(GpError::Invalid(format!("bad node window {win:?}")));
        }
        let m = win.len();
        let g = self.nodes;
        let p = self.factor(win, threads)?;
        let c = self.c2.sqrt();
        let gather = |s: &[f64]| -> Vec<f64> {
            let mut v = Vec::with_capacity(m);
            for j in win.j0..win.j1 {
                v.extend(
                    s[j * g.nx + win.i0..j * g.nx + win.i1]
                        .iter()
                        .map(|x| c * x),
                );
            }
            v
        };
        let mut ab = gather(&self.sy);
        ab.extend(gather(&self.s1));
        dense::solve_lower(&p, m, &mut ab, 1);
        let (alpha_y, alpha_1) = ab.split_at_mut(m);
        dense::solve_upper_transposed(&p, m, alpha_y);
        dense::solve_upper_transposed(&p, m, alpha_1);
        let mut sigma = dense::inverse_from_cholesky(&p, m, threads);
        for c in 0..m {
            for r in c + 1..m {
                sigma[r * m + c] = sigma[c * m + r];
            }
        }
        if !sigma.iter().chain(ab.iter()).all(|v| v.is_finite()) {
            return Err(GpError::NonFinite("inducing grid solve"));
        }
        let alpha_1 = ab.split_off(m);
        Ok(WindowSolve {
            win,
            alpha_y: ab,
            alpha_1,
            sigma,
        })
    }

    /// Predictions at the cell centres `xs × ys` (index `q·xs.len() + p` for `(xs[p],
    /// ys[q])`) from a window's solve: `mean = prior·w + a`, latent variance.
    pub fn predict(&self, sol: &WindowSolve, xs: &[f64], ys: &[f64]) -> Vec<CellPrediction> {
        let mean = Some((&sol.alpha_y[..], &sol.alpha_1[..]));
        self.predict_in(sol.win, mean, Some(&sol.sigma), xs, ys)
    }

    /// [`GridGp::predict`] from the nodes of `win` only: the mean from `alpha = (α_y, α_1)`
    /// over `win` (without it `a = 0, w = 1`), the variance from `sigma = P⁻¹` of `win`
    /// (without it 0). Nodes outside `win` count as unconditioned (their prior stays).
    fn predict_in(
        &self,
        win: Window,
        alpha: Option<(&[f64], &[f64])>,
        sigma: Option<&[f64]>,
        xs: &[f64],
        ys: &[f64],
    ) -> Vec<CellPrediction> {
        let (wx, wy) = (win.i1 - win.i0, win.j1 - win.j0);
        let (px, py) = (xs.len(), ys.len());
        let g = self.nodes;
        let gx: Vec<f64> = xs
            .iter()
            .flat_map(|&x| gauss(g.x0, g.hx, win.i0, win.i1, x, self.inv_ls[0], 1.0))
            .collect();
        let gy: Vec<f64> = ys
            .iter()
            .flat_map(|&y| gauss(g.y0, g.hy, win.j0, win.j1, y, self.inv_ls[1], 1.0))
            .collect();
        let c = self.c2.sqrt();
        // Mean coefficients: c·gxᵀ α gy, first along x (B[p, ja]), then along y.
        let along_x = |alpha: &[f64]| -> Vec<f64> {
            let mut b = vec![0.0; px * wy];
            for p in 0..px {
                let gp = &gx[p * wx..(p + 1) * wx];
                for ja in 0..wy {
                    let col = &alpha[ja * wx..(ja + 1) * wx];
                    b[p * wy + ja] = gp.iter().zip(col).map(|(u, v)| u * v).sum();
                }
            }
            b
        };
        let (by, b1) = match alpha {
            Some((ay, a1)) => (along_x(ay), along_x(a1)),
            None => (Vec::new(), Vec::new()),
        };
        let dot = |b: &[f64], p: usize, gq: &[f64]| -> f64 {
            b[p * wy..(p + 1) * wy]
                .iter()
                .zip(gq)
                .map(|(a, b)| a * b)
                .sum()
        };
        let Some(sigma) = sigma else {
            let mut out = Vec::with_capacity(px * py);
            for q in 0..py {
                let gq = &gy[q * wy..(q + 1) * wy];
                out.extend((0..px).map(|p| CellPrediction {
                    a: c * dot(&by, p, gq),
                    w: 1.0 - c * dot(&b1, p, gq),
                    variance: 0.0,
                }));
            }
            return out;
        };
        // Variance: U[p, (ja, b)] = Σ_ia gx[p, ia] Σ[(ia, ja), b], one product over all b for
        // a chunk of cell columns (the chunk bounds U's memory).
        const CHUNK: usize = 16;
        // Only nodes within `SUPPORT` length scales (φ ≤ e^-16) of a chunk's cells along x
        // enter its variance; the rest would add below 1e-7 of σf².
        const SUPPORT: f64 = 4.0;
        let mut u = Vec::new();
        let mut out = vec![
            CellPrediction {
                a: 0.0,
                w: 1.0,
                variance: 0.0
            };
            px * py
        ];
        let mut t = vec![0.0; wy * wy];
        let reach = SUPPORT / self.inv_ls[0];
        for p0 in (0..px).step_by(CHUNK) {
            let pc = CHUNK.min(px - p0);
            let (lo, hi) = (xs[p0].min(xs[p0 + pc - 1]), xs[p0].max(xs[p0 + pc - 1]));
            let (s0, s1) = axis_range(g.x0, g.hx, g.nx, 0.5 * (lo + hi), 0.5 * (hi - lo) + reach);
            let (s0, s1) = (
                s0.max(win.i0) - win.i0,
                s1.min(win.i1).saturating_sub(win.i0),
            );
            let ns = s1.saturating_sub(s0);
            // U[p, (ja, ib, jb)] = Σ_ia gx[p, ia] Σ[(ia, ja), (ib, jb)] for ia, ib in s0..s1:
            // one product per jb (Σ viewed as wx × (wy·m) column-major, its columns
            // (ja, ib) for one jb contiguous).
            let row = wy * ns * wy;
            u.clear();
            u.resize(pc * row, 0.0);
            for jb in 0..wy {
                // SAFETY: rows p0..p0+pc, columns s0..s1 of gx (row-major, wx columns); rows
                // s0..s1 and columns wy·(s0 + wx·jb).. of the wx × (wy·m) view of sigma, ns·wy
                // of them; columns jb·ns·wy.. of u (pc × row, row-major): all in bounds.
                unsafe {
                    matrixmultiply::dgemm(
                        pc,
                        ns,
                        ns * wy,
                        1.0,
                        gx.as_ptr().add(p0 * wx + s0),
                        wx as isize,
                        1,
                        sigma.as_ptr().add(wx * wy * (s0 + wx * jb) + s0),
                        1,
                        wx as isize,
                        0.0,
                        u.as_mut_ptr().add(jb * ns * wy),
                        row as isize,
                        1,
                    );
                }
            }
            for p in p0..p0 + pc {
                // T[ja, jb] = Σ_ib gx[p, ib] U[p, (ja, ib, jb)].
                t.iter_mut().for_each(|v| *v = 0.0);
                let up = &u[(p - p0) * row..(p - p0 + 1) * row];
                let gp = &gx[p * wx..(p + 1) * wx];
                let gx2: f64 = gp.iter().map(|v| v * v).sum();
                for jb in 0..wy {
                    let tcol = &mut t[jb * wy..(jb + 1) * wy];
                    for (k, &gv) in gp[s0..s1].iter().enumerate() {
                        let base = wy * (k + ns * jb);
                        tcol.iter_mut()
                            .zip(&up[base..base + wy])
                            .for_each(|(tv, &uv)| *tv += gv * uv);
                    }
                }
                for q in 0..py {
                    let gq = &gy[q * wy..(q + 1) * wy];
                    let mut v = 0.0;
                    for jb in 0..wy {
                        let s: f64 = t[jb * wy..(jb + 1) * wy]
                            .iter()
                            .zip(gq)
                            .map(|(a, b)| a * b)
                            .sum();
                        v += gq[jb] * s;
                    }
                    let gy2: f64 = gq.iter().map(|v| v * v).sum();
                    let (a, w) = if alpha.is_some() {
                        (c * dot(&by, p, gq), 1.0 - c * dot(&b1, p, gq))
                    } else {
                        (0.0, 1.0)
                    };
                    out[q * px + p] = CellPrediction {
                        a,
                        w,
                        variance: (self.sf2 - self.c2 * gx2 * gy2 + self.c2 * v).max(0.0),
                    };
                }
            }
        }
        out
    }
}

/// [`gauss`] into `out` by the recurrence `e_{k+1} = e_k·r_k`, `r_{k+1} = r_k·q` (three
/// exponentials per row instead of one per node: insertion is dominated by these rows).
#[allow(clippy::too_many_arguments)]
fn gauss_into(
    origin: f64,
    h: f64,
    k0: usize,
    k1: usize,
    v: f64,
    inv_l: f64,
    scale: f64,
    out: &mut Vec<f64>,
) {
    out.clear();
    if k1 <= k0 {
        return;
    }
    let d = (v - origin - k0 as f64 * h) * inv_l;
    let step = h * inv_l;
    let mut e = (-scale * d * d).exp();
    let mut r = (scale * step * (2.0 * d - step)).exp();
    let q = (-2.0 * scale * step * step).exp();
    for _ in k0..k1 {
        out.push(e);
        e *= r;
        r *= q;
    }
}

/// `exp(-scale·((v − (origin + k·h))/ℓ)²)` for `k` in `k0..k1`.
fn gauss(origin: f64, h: f64, k0: usize, k1: usize, v: f64, inv_l: f64, scale: f64) -> Vec<f64> {
    (k0..k1)
        .map(|k| {
            let d = (v - origin - k as f64 * h) * inv_l;
            (-scale * d * d).exp()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::{ExactGp, TrainingSet};

    fn data() -> TrainingSet {
        crate::gp::example::scattered(true)
    }

    #[test]
    fn a_half_length_scale_grid_reproduces_the_exact_gp() {
        let (d, h) = (data(), Hyper::new(1.1, 0.05, vec![5.0, 4.0]));
        let mut gp = GridGp::new(&h, (0.0, 0.0, 30.0, 20.0), 0.5, 3.0).unwrap();
        for j in 0..d.len() {
            let p = d.inputs[j];
            gp.add(p[0], p[1], d.depths[j], d.noise_var(j, h.noise_std));
        }
        let n = gp.nodes();
        let win = Window {
            i0: 0,
            i1: n.nx,
            j0: 0,
            j1: n.ny,
        };
        let sol = gp.solve(win, 1).unwrap();
        let xs: Vec<f64> = (0..16).map(|i| -2.0 + 2.1 * i as f64).collect();
        let ys: Vec<f64> = (0..9).map(|j| -1.0 + 2.6 * j as f64).collect();
        let pred = gp.predict(&sol, &xs, &ys);
        let mu = d.mean_depth();
        let q: Vec<[f64; 3]> = ys
            .iter()
            .flat_map(|&y| xs.iter().map(move |&x| [x, y, 0.0]))
            .collect();
        let (me, ve) = ExactGp::fit(&h, &d).unwrap().predict(&q);
        let (mut em, mut ev) = (0.0f64, 0.0f64);
        for k in 0..q.len() {
            em = em.max((pred[k].mean(mu) - me[k]).abs());
            ev = ev.max((pred[k].variance - ve[k]).abs());
        }
        eprintln!("max errors: mean {em:e}, variance {ev:e}");
        // Measured: 1.6e-6 and 1.7e-7 (margin 3 ℓ).
        for k in 0..q.len() {
            let m = pred[k].mean(mu);
            assert!((m - me[k]).abs() < 1e-4, "mean {k}: {m} vs {}", me[k]);
            assert!(
                (pred[k].variance - ve[k]).abs() < 1e-5,
                "variance {k}: {} vs {}",
                pred[k].variance,
                ve[k]
            );
        }
    }

    #[test]
    fn bad_settings_are_errors() {
        let h = Hyper::new(1.1, 0.05, vec![5.0, 4.0]);
        let b = (0.0, 0.0, 30.0, 20.0);
        assert!(GridGp::new(&h, b, 0.0, 1.0).is_err());
        assert!(GridGp::new(&h, b, 1.5, 1.0).is_err());
        assert!(GridGp::new(&h, b, 0.5, -1.0).is_err());
        assert!(GridGp::new(&h, (5.0, 0.0, 1.0, 2.0), 0.5, 1.0).is_err());
        assert!(GridGp::new(&h, (0.0, 0.0, 1e7, 1e7), 0.5, 1.0).is_err());
        let h3 = Hyper::new(1.1, 0.05, vec![5.0, 4.0, 1.0]);
        assert!(GridGp::new(&h3, b, 0.5, 1.0).is_err());
        let gp = GridGp::new(&h, b, 0.5, 1.0).unwrap();
        let w = Window {
            i0: 0,
            i1: gp.nodes().nx + 1,
            j0: 0,
            j1: 1,
        };
        assert!(gp.solve(w, 1).is_err());
    }
}

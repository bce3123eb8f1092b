//! Fusion of one side's profile: the shading slopes, the absolute anchors (nadir, DVL beam
//! footprints) and a prior of how beds vary, by a Kalman filter and Rauch–Tung–Striebel
//! smoother along ground range.
//!
//! Why: integrating shading slopes open loop carries every slope error (reflectivity, beam
//! pattern, speckle) outward, and far from the track those errors outgrow the relief itself.
//! The smoother weighs each slope by its noise (`σq·tan β`, large near nadir, small far out)
//! against a relief prior learned from the vehicle's own nadir track ([`super::relief`]), so
//! where shading says little the profile falls back to what is determined — the anchors and
//! the regional slope — and the posterior variance says how much is left unknown.
//!
//! State (depth relative to the nadir anchor, positive down): `z`, a local relief slope `s`
//! (dz/du, an Ornstein–Uhlenbeck process of spread `σ_s` and correlation length `L`: `z` is
//! then an integrated OU process) and a regional slope `g` (also OU, spread `σ_g`, but
//! correlated over [`REGIONAL_LENGTH`]: a slope seen at the anchors is carried a few tens of
//! metres, not to infinity — a ridge's flank is not a plane).

// Small dense 3×3 algebra: index loops read like the formulas.
#![allow(clippy::needless_range_loop)]

/// Correlation length of the regional slope along a profile, m.
pub const REGIONAL_LENGTH: f64 = 15.0;

/// Prior of bed relief, from [`super::relief::ReliefStats`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReliefPrior {
    /// Variance of the local relief slope, (dz/du)².
    pub slope_var: f64,
    /// Correlation length of the local slope, m.
    pub length: f64,
    /// Variance of the regional slope (over tens of metres).
    pub regional_var: f64,
}

/// One sample of the profile as the smoother sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obs {
    /// Ground range, m (non-decreasing along the profile).
    pub u: f64,
    /// Measured dz/du (NaN: none), and its variance.
    pub slope: f64,
    pub slope_var: f64,
    /// Measured depth relative to the nadir anchor (NaN: none), and its variance.
    pub z: f64,
    pub z_var: f64,
}

type V3 = [f64; 3];
type M3 = [[f64; 3]; 3];

fn mul(a: &M3, b: &M3) -> M3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    c
}

fn mul_t(a: &M3, b: &M3) -> M3 {
    // a · bᵀ
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = a[i][0] * b[j][0] + a[i][1] * b[j][1] + a[i][2] * b[j][2];
        }
    }
    c
}

fn mv(a: &M3, x: &V3) -> V3 {
    [
        a[0][0] * x[0] + a[0][1] * x[1] + a[0][2] * x[2],
        a[1][0] * x[0] + a[1][1] * x[1] + a[1][2] * x[2],
        a[2][0] * x[0] + a[2][1] * x[1] + a[2][2] * x[2],
    ]
}

fn inv(a: &M3) -> Option<M3> {
    let c = |i: usize, j: usize| {
        let (i1, i2) = ((i + 1) % 3, (i + 2) % 3);
        let (j1, j2) = ((j + 1) % 3, (j + 2) % 3);
        a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1]
    };
    let det = a[0][0] * c(0, 0) + a[0][1] * c(0, 1) + a[0][2] * c(0, 2);
    if det.abs() <= 1e-300 || !det.is_finite() {
        return None;
    }
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = c(j, i) / det;
        }
    }
    Some(r)
}

/// Scalar update of `(x, p)` with the measurement `h·x = y` of variance `r`.
fn update(x: &mut V3, p: &mut M3, h: V3, y: f64, r: f64) {
    let ph = mv(p, &h);
    let s = h[0] * ph[0] + h[1] * ph[1] + h[2] * ph[2] + r;
    if s <= 0.0 || !s.is_finite() || !y.is_finite() {
        return;
    }
    let innov = y - (h[0] * x[0] + h[1] * x[1] + h[2] * x[2]);
    for i in 0..3 {
        x[i] += ph[i] / s * innov;
        for j in 0..3 {
            p[i][j] -= ph[i] * ph[j] / s;
        }
    }
    // Keep it symmetric against rounding.
    for i in 0..3 {
        for j in 0..i {
            let m = 0.5 * (p[i][j] + p[j][i]);
            p[i][j] = m;
            p[j][i] = m;
        }
    }
}

/// Working buffers, reused across pings.
#[derive(Debug, Default, Clone)]
pub struct Smoother {
    xf: Vec<V3>,
    pf: Vec<M3>,
    xp: Vec<V3>,
    pp: Vec<M3>,
    f: Vec<M3>,
}

impl Smoother {
    /// Smooth `obs`; `out[k]` = (depth relative to the nadir anchor, its variance) at
    /// `obs[k].u`. `z0_var`: variance of the nadir anchor itself.
    pub fn run(&mut self, obs: &[Obs], prior: ReliefPrior, z0_var: f64, out: &mut Vec<(f64, f64)>) {
        out.clear();
        let n = obs.len();
        if n == 0 {
            return;
        }
        for b in [&mut self.xf, &mut self.xp] {
            b.clear();
        }
        for b in [&mut self.pf, &mut self.pp, &mut self.f] {
            b.clear();
        }
        let sv = prior.slope_var.max(1e-8);
        let l = prior.length.max(0.05);
        let gv = prior.regional_var.max(0.0);
        let mut x: V3 = [0.0; 3];
        let mut p: M3 = [[z0_var, 0.0, 0.0], [0.0, sv, 0.0], [0.0, 0.0, gv]];
        let mut u_prev = 0.0f64;
        for o in obs {
            let d = (o.u - u_prev).max(0.0);
            u_prev = o.u.max(u_prev);
            let phi = (-d / l).exp();
            let lg = REGIONAL_LENGTH;
            let phg = (-d / lg).exp();
            let f: M3 = [
                [1.0, l * (1.0 - phi), lg * (1.0 - phg)],
                [0.0, phi, 0.0],
                [0.0, 0.0, phg],
            ];
            // Integrated-OU process noise of each slope and its integral.
            let iou = |var: f64, l: f64, phi: f64| {
                (
                    var * (1.0 - phi * phi),
                    var * l * (1.0 - phi) * (1.0 - phi),
                    (var * l * l * (2.0 * d / l - 3.0 + 4.0 * phi - phi * phi)).max(0.0),
                )
            };
            let (q_ss, q_zs, q_zz) = iou(sv, l, phi);
            let (q_gg, q_zg, q_zz_g) = iou(gv, lg, phg);
            x = mv(&f, &x);
            p = mul_t(&mul(&f, &p), &f);
            p[0][0] += q_zz + q_zz_g;
            p[0][1] += q_zs;
            p[1][0] += q_zs;
            p[1][1] += q_ss;
            p[0][2] += q_zg;
            p[2][0] += q_zg;
            p[2][2] += q_gg;
            self.f.push(f);
            self.xp.push(x);
            self.pp.push(p);
            if o.slope.is_finite() && o.slope_var.is_finite() && o.slope_var > 0.0 {
                update(&mut x, &mut p, [0.0, 1.0, 1.0], o.slope, o.slope_var);
            }
            if o.z.is_finite() && o.z_var.is_finite() && o.z_var > 0.0 {
                update(&mut x, &mut p, [1.0, 0.0, 0.0], o.z, o.z_var);
            }
            self.xf.push(x);
            self.pf.push(p);
        }
        // Rauch–Tung–Striebel, backward.
        out.resize(n, (0.0, 0.0));
        let (mut xs, mut ps) = (self.xf[n - 1], self.pf[n - 1]);
        out[n - 1] = (xs[0], ps[0][0].max(0.0));
        for k in (0..n - 1).rev() {
            let (xf, pf) = (self.xf[k], self.pf[k]);
            let (xp1, pp1, f1) = (self.xp[k + 1], self.pp[k + 1], self.f[k + 1]);
            if let Some(ppi) = inv(&pp1) {
                let c = mul(&mul_t(&pf, &f1), &ppi);
                let dx = [xs[0] - xp1[0], xs[1] - xp1[1], xs[2] - xp1[2]];
                let cdx = mv(&c, &dx);
                let mut dp = ps;
                for i in 0..3 {
                    for j in 0..3 {
                        dp[i][j] -= pp1[i][j];
                    }
                }
                let cdp = mul_t(&mul(&c, &dp), &c);
                for i in 0..3 {
                    xs[i] = xf[i] + cdx[i];
                    for j in 0..3 {
                        ps[i][j] = pf[i][j] + cdp[i][j];
                    }
                }
            } else {
                (xs, ps) = (xf, pf);
            }
            out[k] = (xs[0], ps[0][0].max(0.0));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prior() -> ReliefPrior {
        ReliefPrior {
            slope_var: 0.01,
            length: 2.0,
            regional_var: 0.0025,
        }
    }

    #[test]
    fn exact_slopes_are_integrated_and_anchors_pass_through() {
        // A plane dipping 0.1: slopes measured precisely everywhere.
        let obs: Vec<Obs> = (1..=100)
            .map(|k| Obs {
                u: k as f64 * 0.25,
                slope: 0.1,
                slope_var: 1e-6,
                z: f64::NAN,
                z_var: f64::NAN,
            })
            .collect();
        let mut s = Smoother::default();
        let mut out = Vec::new();
        s.run(&obs, prior(), 1e-4, &mut out);
        for (o, (z, v)) in obs.iter().zip(&out) {
            assert!((z - 0.1 * o.u).abs() < 0.02, "{} {z}", o.u);
            assert!(*v > 0.0 && *v < 0.05);
        }
        // An anchor at 5 m 0.3 m off the slopes' line pulls the profile there.
        let mut obs2 = obs.clone();
        obs2.iter_mut().for_each(|o| o.slope_var = 1e-2);
        obs2[19].z = 0.8;
        obs2[19].z_var = 1e-4;
        s.run(&obs2, prior(), 1e-4, &mut out);
        assert!((out[19].0 - 0.8).abs() < 0.02, "{:?}", out[19]);
    }

    #[test]
    fn without_slopes_the_variance_grows_and_the_mean_stays_on_the_anchors() {
        let obs: Vec<Obs> = (1..=100)
            .map(|k| Obs {
                u: k as f64 * 0.25,
                slope: f64::NAN,
                slope_var: f64::NAN,
                z: if k == 20 { 0.5 } else { f64::NAN },
                z_var: 1e-4,
            })
            .collect();
        let mut s = Smoother::default();
        let mut out = Vec::new();
        s.run(&obs, prior(), 1e-4, &mut out);
        assert!((out[19].0 - 0.5).abs() < 0.01);
        // Beyond the anchor the mean follows the regional slope it implies, the variance grows.
        assert!(out[99].0 > 0.5 && out[99].0 < 2.6, "{:?}", out[99]);
        assert!(out[99].1 > out[60].1 && out[60].1 > out[25].1);
        // Prior variance of z over 20 m from the anchor: bounded by a constant regional slope
        // plus the integrated OU of the local one.
        let (d, p) = (20.0, prior());
        let want = p.regional_var * d * d + 2.0 * p.slope_var * p.length * d;
        assert!(out[99].1 < 1.5 * want, "{} vs {want}", out[99].1);
    }

    #[test]
    fn noisy_slopes_are_weighed_against_the_prior() {
        // Slopes with huge noise carry nothing: the profile stays at the anchor.
        let obs: Vec<Obs> = (1..=50)
            .map(|k| Obs {
                u: k as f64 * 0.5,
                slope: if k % 2 == 0 { 3.0 } else { -2.0 },
                slope_var: 1e6,
                z: f64::NAN,
                z_var: f64::NAN,
            })
            .collect();
        let mut s = Smoother::default();
        let mut out = Vec::new();
        s.run(&obs, prior(), 1e-4, &mut out);
        assert!(out.iter().all(|(z, _)| z.abs() < 0.05), "{:?}", out[49]);
    }
}

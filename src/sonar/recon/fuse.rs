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
//! metres, not to infinity — a ridge's flank is not a plane; up to [`MAX_REGIONAL_LENGTH`]
//! where the DVL's cross-track tilt has held along the track, see [`regional_length`]).

/// Correlation length of the regional slope along a profile, m.
pub const REGIONAL_LENGTH: f64 = 15.0;

/// Longest correlation length of the regional slope, m (a plane seen for a long time). Not
/// longer: at 1000 m the simulator's ridge (its flank holds its tilt along the track but is
/// no plane across it) went from 0.43 to 0.46 m RMSE within 10 m of the track, over its bound.
pub const MAX_REGIONAL_LENGTH: f64 = 300.0;

/// Correlation length of the regional slope along a profile given how far the cross-track
/// tilt is determined (`determined` in 0–1, [`super::relief::ReliefStats::tilt_determined`]):
/// [`REGIONAL_LENGTH`] / (1 − determined), at most [`MAX_REGIONAL_LENGTH`].
///
/// Why: a plane tilted across the track is seen with the same `cos θ = d⊥/r` on both sides
/// (the same perpendicular distance), so the learned pattern takes the tilt's shading as
/// flat and the shading slopes read the bed flatter than it is; a regional slope correlated
/// over 15 m then lets them pull the slope the DVL footprints measured back toward flat
/// (plane-25: the down-slope side 2–7 m too shallow at 10–30 m, the up-slope side 2–5 m too
/// deep). Where the tilt has held along the track the regional slope stays rigid across the
/// swath and the shading slopes are explained as local relief about it.
pub fn regional_length(determined: f64) -> f64 {
    if !determined.is_finite() {
        return REGIONAL_LENGTH;
    }
    REGIONAL_LENGTH / (1.0 - determined).max(REGIONAL_LENGTH / MAX_REGIONAL_LENGTH)
}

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
/// A symmetric 3×3 matrix as its upper triangle: `[p00, p01, p02, p11, p12, p22]`.
type S3 = [f64; 6];

/// The transition over one step: `z += a·s + b·g`, `s *= φ`, `g *= ψ` (stored as
/// `[a, b, φ, ψ]`; the rest of the matrix is 0 or 1).
type Step = [f64; 4];

/// `P·hᵀ` for the two measurement rows used: the slope (`[0, 1, 1]`) or the depth
/// (`[1, 0, 0]`).
#[inline]
fn p_h(p: &S3, slope: bool) -> V3 {
    if slope {
        [p[1] + p[2], p[3] + p[4], p[4] + p[5]]
    } else {
        [p[0], p[1], p[2]]
    }
}

/// Scalar update of `(x, p)` with a slope (`h = [0, 1, 1]`) or depth (`h = [1, 0, 0]`)
/// measurement `y` of variance `r`.
#[inline]
fn update(x: &mut V3, p: &mut S3, slope: bool, y: f64, r: f64) {
    let ph = p_h(p, slope);
    let (hx, hph) = if slope {
        (x[1] + x[2], ph[1] + ph[2])
    } else {
        (x[0], ph[0])
    };
    let s = hph + r;
    if s <= 0.0 || !s.is_finite() || !y.is_finite() {
        return;
    }
    let k = [ph[0] / s, ph[1] / s, ph[2] / s];
    let innov = y - hx;
    x[0] += k[0] * innov;
    x[1] += k[1] * innov;
    x[2] += k[2] * innov;
    p[0] -= k[0] * ph[0];
    p[1] -= k[0] * ph[1];
    p[2] -= k[0] * ph[2];
    p[3] -= k[1] * ph[1];
    p[4] -= k[1] * ph[2];
    p[5] -= k[2] * ph[2];
}

/// `F·P·Fᵀ` for the sparse transition `f`.
#[inline]
fn predict(p: &S3, f: &Step) -> S3 {
    let [a, b, phi, psi] = *f;
    let r0 = p[0] + a * p[1] + b * p[2];
    let r1 = p[1] + a * p[3] + b * p[4];
    let r2 = p[2] + a * p[4] + b * p[5];
    [
        r0 + a * r1 + b * r2,
        phi * r1,
        psi * r2,
        phi * phi * p[3],
        phi * psi * p[4],
        psi * psi * p[5],
    ]
}

/// Inverse of a symmetric 3×3 matrix (`None` when singular).
#[inline]
fn inv_sym(p: &S3) -> Option<S3> {
    let [a, b, c, d, e, f] = *p;
    // Cofactors of [[a b c] [b d e] [c e f]].
    let c00 = d * f - e * e;
    let c01 = c * e - b * f;
    let c02 = b * e - c * d;
    let det = a * c00 + b * c01 + c * c02;
    if det.abs() <= 1e-300 || !det.is_finite() {
        return None;
    }
    let id = 1.0 / det;
    Some([
        c00 * id,
        c01 * id,
        c02 * id,
        (a * f - c * c) * id,
        (b * c - a * e) * id,
        (a * d - b * b) * id,
    ])
}

/// Row `i`, column `j` of a symmetric matrix.
#[inline]
fn at(p: &S3, i: usize, j: usize) -> f64 {
    const IDX: [[usize; 3]; 3] = [[0, 1, 2], [1, 3, 4], [2, 4, 5]];
    p[IDX[i][j]]
}

/// Working buffers, reused across pings (no allocation per step once grown).
#[derive(Debug, Default, Clone)]
pub struct Smoother {
    xf: Vec<V3>,
    pf: Vec<S3>,
    xp: Vec<V3>,
    pp: Vec<S3>,
    f: Vec<Step>,
}

impl Smoother {
    /// Smooth `obs`; `out[k]` = (depth relative to the nadir anchor, its variance) at
    /// `obs[k].u`. `z0_var`: variance of the nadir anchor itself; `regional_length`: how far
    /// the regional slope is correlated along the profile, m ([`REGIONAL_LENGTH`], longer
    /// where the track has shown a plane, see [`regional_length`]).
    pub fn run(
        &mut self,
        obs: &[Obs],
        prior: ReliefPrior,
        z0_var: f64,
        regional_length: f64,
        out: &mut Vec<(f64, f64)>,
    ) {
        out.clear();
        let n = obs.len();
        if n == 0 {
            return;
        }
        self.xf.clear();
        self.xp.clear();
        self.pf.clear();
        self.pp.clear();
        self.f.clear();
        let sv = prior.slope_var.max(1e-8);
        let l = prior.length.max(0.05);
        let gv = prior.regional_var.max(0.0);
        let lg = regional_length.max(0.05);
        let mut x: V3 = [0.0; 3];
        let mut p: S3 = [z0_var, 0.0, 0.0, sv, 0.0, gv];
        let mut u_prev = 0.0f64;
        for o in obs {
            let d = (o.u - u_prev).max(0.0);
            u_prev = o.u.max(u_prev);
            let phi = (-d / l).exp();
            let psi = (-d / lg).exp();
            let f: Step = [l * (1.0 - phi), lg * (1.0 - psi), phi, psi];
            // Integrated-OU process noise of each slope and its integral.
            let iou = |var: f64, l: f64, phi: f64| {
                (
                    var * (1.0 - phi * phi),
                    var * l * (1.0 - phi) * (1.0 - phi),
                    (var * l * l * (2.0 * d / l - 3.0 + 4.0 * phi - phi * phi)).max(0.0),
                )
            };
            let (q_ss, q_zs, q_zz) = iou(sv, l, phi);
            let (q_gg, q_zg, q_zz_g) = iou(gv, lg, psi);
            x = [x[0] + f[0] * x[1] + f[1] * x[2], phi * x[1], psi * x[2]];
            p = predict(&p, &f);
            p[0] += q_zz + q_zz_g;
            p[1] += q_zs;
            p[2] += q_zg;
            p[3] += q_ss;
            p[5] += q_gg;
            self.f.push(f);
            self.xp.push(x);
            self.pp.push(p);
            if o.slope.is_finite() && o.slope_var.is_finite() && o.slope_var > 0.0 {
                update(&mut x, &mut p, true, o.slope, o.slope_var);
            }
            if o.z.is_finite() && o.z_var.is_finite() && o.z_var > 0.0 {
                update(&mut x, &mut p, false, o.z, o.z_var);
            }
            self.xf.push(x);
            self.pf.push(p);
        }
        // Rauch–Tung–Striebel, backward: C = Pf·Fᵀ·Pp⁻¹, xs = xf + C·(xs' − xp'),
        // Ps = Pf + C·(Ps' − Pp')·Cᵀ.
        out.resize(n, (0.0, 0.0));
        let (mut xs, mut ps) = (self.xf[n - 1], self.pf[n - 1]);
        out[n - 1] = (xs[0], ps[0].max(0.0));
        for k in (0..n - 1).rev() {
            let (xf, pf) = (self.xf[k], self.pf[k]);
            let (xp1, pp1, f1) = (self.xp[k + 1], self.pp[k + 1], self.f[k + 1]);
            if let Some(pi) = inv_sym(&pp1) {
                let [a, b, phi, psi] = f1;
                let mut c = [[0.0f64; 3]; 3];
                for (i, ci) in c.iter_mut().enumerate() {
                    // Row i of Pf·Fᵀ.
                    let m = [
                        at(&pf, i, 0) + a * at(&pf, i, 1) + b * at(&pf, i, 2),
                        phi * at(&pf, i, 1),
                        psi * at(&pf, i, 2),
                    ];
                    for (j, cij) in ci.iter_mut().enumerate() {
                        *cij = m[0] * at(&pi, 0, j) + m[1] * at(&pi, 1, j) + m[2] * at(&pi, 2, j);
                    }
                }
                let dx = [xs[0] - xp1[0], xs[1] - xp1[1], xs[2] - xp1[2]];
                let dp: S3 = std::array::from_fn(|i| ps[i] - pp1[i]);
                // C·D, then (C·D)·Cᵀ (symmetric).
                let mut cd = [[0.0f64; 3]; 3];
                for (cdi, ci) in cd.iter_mut().zip(&c) {
                    for (j, v) in cdi.iter_mut().enumerate() {
                        *v = ci[0] * at(&dp, 0, j) + ci[1] * at(&dp, 1, j) + ci[2] * at(&dp, 2, j);
                    }
                }
                let cdc = |i: usize, j: usize| {
                    cd[i][0] * c[j][0] + cd[i][1] * c[j][1] + cd[i][2] * c[j][2]
                };
                for ((x, &f), ci) in xs.iter_mut().zip(&xf).zip(&c) {
                    *x = f + ci[0] * dx[0] + ci[1] * dx[1] + ci[2] * dx[2];
                }
                ps = [
                    pf[0] + cdc(0, 0),
                    pf[1] + cdc(0, 1),
                    pf[2] + cdc(0, 2),
                    pf[3] + cdc(1, 1),
                    pf[4] + cdc(1, 2),
                    pf[5] + cdc(2, 2),
                ];
            } else {
                (xs, ps) = (xf, pf);
            }
            out[k] = (xs[0], ps[0].max(0.0));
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
        s.run(&obs, prior(), 1e-4, REGIONAL_LENGTH, &mut out);
        for (o, (z, v)) in obs.iter().zip(&out) {
            assert!((z - 0.1 * o.u).abs() < 0.02, "{} {z}", o.u);
            assert!(*v > 0.0 && *v < 0.05);
        }
        // An anchor at 5 m 0.3 m off the slopes' line pulls the profile there.
        let mut obs2 = obs.clone();
        obs2.iter_mut().for_each(|o| o.slope_var = 1e-2);
        obs2[19].z = 0.8;
        obs2[19].z_var = 1e-4;
        s.run(&obs2, prior(), 1e-4, REGIONAL_LENGTH, &mut out);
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
        s.run(&obs, prior(), 1e-4, REGIONAL_LENGTH, &mut out);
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
        s.run(&obs, prior(), 1e-4, REGIONAL_LENGTH, &mut out);
        assert!(out.iter().all(|(z, _)| z.abs() < 0.05), "{:?}", out[49]);
    }
}

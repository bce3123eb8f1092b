//! Fusion of one side's profile: the shading slopes, the absolute anchors (nadir, DVL beam
//! footprints) and a prior of how beds vary, by a Kalman filter and fixed-interval smoother
//! along ground range (the backward pass in the modified Bryson–Frazier form, see
//! [`Smoother::run`]).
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
//! where the DVL's cross-track tilt has held along the track, see [`regional_length`], and
//! no farther than the DVL's cross-track curvature allows, see [`curved_length`]).
//! A shading slope measures `s + g`, less `a·z` where it was read at an assumed depression
//! the bed may lie off ([`Obs::slope_z`]); an anchor measures `z`.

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

/// [`regional_length`] `length` held to what the bed's cross-track curvature `curvature`
/// (1/m, the DVL footprints', [`super::relief::ReliefStats::curvature`]) leaves of a rigid
/// regional slope of spread `regional_var`: the distance over which the curvature changes the
/// slope by that spread, `σ_g/|κ|` (never below [`REGIONAL_LENGTH`]).
///
/// Why: the DVL's tilt holding along the track does not tell a plane from a ridge's flank
/// (the simulator's ridge: `tilt_determined` 0.99 all dive), but its four beams do: on a
/// plane the fore and aft beams' depth lies on the port–starboard chord, on a flank it does
/// not. With the slopes' depression term (`integrate`) the shading no longer pulls a rigid
/// tilt back toward flat, and on the ridge the flank's tilt carried 300 m across the swath
/// made the near track 0.43 → 0.47 m; held to its curvature (~15 m there, 100–300 m on the
/// planes) 0.32 m.
pub fn curved_length(length: f64, regional_var: f64, curvature: f64) -> f64 {
    let k = curvature.abs();
    if !(k > 0.0 && regional_var.is_finite() && regional_var > 0.0) {
        return length;
    }
    length.min((regional_var.sqrt() / k).max(REGIONAL_LENGTH))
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
    /// How the measured slope depends on the depth itself (the row `h = [slope_z, 1, 1]`; 0:
    /// not at all): a shading slope read at an assumed depression is off in proportion to
    /// the bed's departure from it (see `integrate`).
    pub slope_z: f64,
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

/// `P·hᵀ` for the two measurement rows used: the slope (`[hz, 1, 1]`) or the depth
/// (`[1, 0, 0]`).
#[inline]
fn p_h(p: &S3, slope: bool, hz: f64) -> V3 {
    if slope {
        [
            hz * p[0] + p[1] + p[2],
            hz * p[1] + p[3] + p[4],
            hz * p[2] + p[4] + p[5],
        ]
    } else {
        [p[0], p[1], p[2]]
    }
}

/// One scalar measurement update as the backward pass needs it: the gain `K`, `1/S` and the
/// innovation (all 0 where there was none: the adjoint update is then the identity).
#[derive(Debug, Default, Clone, Copy)]
struct Upd {
    k: V3,
    inv_s: f64,
    innov: f64,
}

/// The depth measurement row `h = [1, 0, 0]` (a slope row is `[slope_z, 1, 1]`).
const H_DEPTH: V3 = [1.0, 0.0, 0.0];

/// Scalar update of `(x, p)` with a slope (`h = [hz, 1, 1]`) or depth (`h = [1, 0, 0]`)
/// measurement `y` of variance `r`; returns what the backward pass needs of it.
#[inline]
fn update(x: &mut V3, p: &mut S3, slope: bool, hz: f64, y: f64, r: f64) -> Upd {
    let ph = p_h(p, slope, hz);
    let (hx, hph) = if slope {
        (hz * x[0] + x[1] + x[2], hz * ph[0] + ph[1] + ph[2])
    } else {
        (x[0], ph[0])
    };
    let s = hph + r;
    if s <= 0.0 || !s.is_finite() || !y.is_finite() {
        return Upd::default();
    }
    let inv_s = 1.0 / s;
    let k = [ph[0] * inv_s, ph[1] * inv_s, ph[2] * inv_s];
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
    Upd { k, inv_s, innov }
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

/// The backward pass through one measurement update (`C = I − K·h`): the adjoints before it
/// from those after, `λ ← Cᵀλ − hᵀ·e/S`, `Λ ← CᵀΛC + hᵀh/S`. `C` is a rank-one change of the
/// identity, so `CᵀΛC = Λ − h·wᵀ − w·hᵀ + (Kᵀw)·hᵀh` with `w = ΛK`.
#[inline(always)]
fn adjoint_update(lam: &mut V3, big: &mut S3, h: V3, u: &Upd) {
    let k = u.k;
    let w = [
        big[0] * k[0] + big[1] * k[1] + big[2] * k[2],
        big[1] * k[0] + big[3] * k[1] + big[4] * k[2],
        big[2] * k[0] + big[4] * k[1] + big[5] * k[2],
    ];
    let d = k[0] * w[0] + k[1] * w[1] + k[2] * w[2] + u.inv_s;
    const IJ: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
    for (m, &(i, j)) in big.iter_mut().zip(&IJ) {
        *m += -h[i] * w[j] - w[i] * h[j] + d * h[i] * h[j];
    }
    let c = k[0] * lam[0] + k[1] * lam[1] + k[2] * lam[2] + u.innov * u.inv_s;
    for (l, &hi) in lam.iter_mut().zip(&h) {
        *l -= hi * c;
    }
}

/// The backward pass through one transition: `λ ← Fᵀλ`, `Λ ← FᵀΛF` for the sparse `f`.
#[inline(always)]
fn adjoint_transition(lam: &mut V3, big: &mut S3, f: &Step) {
    let [a, b, phi, psi] = *f;
    let [l00, l01, l02, l11, l12, l22] = *big;
    *big = [
        l00,
        a * l00 + phi * l01,
        b * l00 + psi * l02,
        a * a * l00 + 2.0 * a * phi * l01 + phi * phi * l11,
        a * b * l00 + a * psi * l02 + phi * b * l01 + phi * psi * l12,
        b * b * l00 + 2.0 * b * psi * l02 + psi * psi * l22,
    ];
    *lam = [lam[0], a * lam[0] + phi * lam[1], b * lam[0] + psi * lam[2]];
}

/// `e^(−x)` for `x ≥ 0`: the Taylor series to x¹¹ up to ln 2 / 2 (within 7e-15; a ground
/// step is mostly a small fraction of the correlation lengths), `f64::exp` beyond. Inlined in
/// the transitions' loop it costs a fraction of the library call.
#[inline(always)]
fn exp_neg(x: f64) -> f64 {
    if x > std::f64::consts::LN_2 / 2.0 || x.is_nan() {
        return (-x).exp();
    }
    // Horner's scheme in x² on pairs of terms (half the dependent steps of plain Horner).
    const INV_FACT: [f64; 12] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40320.0,
        1.0 / 362880.0,
        1.0 / 3628800.0,
        1.0 / 39916800.0,
    ];
    let (r, r2) = (-x, x * x);
    let pair = |k: usize| INV_FACT[k] + INV_FACT[k + 1] * r;
    let mut e = pair(10);
    for k in [8, 6, 4, 2, 0] {
        e = pair(k) + e * r2;
    }
    e
}

/// Working buffers, reused across pings (no allocation per step once grown).
#[derive(Debug, Default, Clone)]
pub struct Smoother {
    /// Per step: the transition into it and its process noise (`[q_zz, q_zs, q_zg, q_ss,
    /// q_gg]`), the filtered depth and the first row of the filtered covariance (all the
    /// output needs), and its slope and depth updates.
    f: Vec<Step>,
    q: Vec<[f64; 5]>,
    zf: Vec<f64>,
    pf0: Vec<V3>,
    upd: Vec<[Upd; 2]>,
}

impl Smoother {
    /// Smooth `obs`; `out[k]` = (depth relative to the nadir anchor, its variance) at
    /// `obs[k].u`. `z0_var`: variance of the nadir anchor itself; `regional_length`: how far
    /// the regional slope is correlated along the profile, m ([`REGIONAL_LENGTH`], longer
    /// where the track has shown a plane, see [`regional_length`]).
    ///
    /// The backward pass is the modified Bryson–Frazier form of the fixed-interval smoother
    /// (the same smoothed estimates as Rauch–Tung–Striebel): adjoints `λ`, `Λ` carried back
    /// through the updates and transitions, `x_s = x_f − P_f·λ`, `P_s = P_f − P_f·Λ·P_f`.
    /// Unlike Rauch–Tung–Striebel it inverts no predicted covariance, and only the depth
    /// row of `x_s` and `P_s` is wanted, so each step back is a few dozen multiplications.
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
        self.f.clear();
        self.q.clear();
        self.zf.clear();
        self.pf0.clear();
        self.upd.clear();
        let sv = prior.slope_var.max(1e-8);
        let l = prior.length.max(0.05);
        let gv = prior.regional_var.max(0.0);
        let lg = regional_length.max(0.05);
        // The transitions and process noises depend on the ground steps alone: worked out
        // in a loop of their own (independent iterations, which the core overlaps), they
        // leave the filter's chain of dependent steps to itself.
        let mut u_prev = 0.0f64;
        for o in obs {
            let d = (o.u - u_prev).max(0.0);
            u_prev = o.u.max(u_prev);
            let phi = exp_neg(d / l);
            let psi = exp_neg(d / lg);
            self.f.push([l * (1.0 - phi), lg * (1.0 - psi), phi, psi]);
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
            self.q.push([q_zz + q_zz_g, q_zs, q_zg, q_ss, q_gg]);
        }
        let mut x: V3 = [0.0; 3];
        let mut p: S3 = [z0_var, 0.0, 0.0, sv, 0.0, gv];
        for ((o, f), q) in obs.iter().zip(&self.f).zip(&self.q) {
            let [a, b, phi, psi] = *f;
            x = [x[0] + a * x[1] + b * x[2], phi * x[1], psi * x[2]];
            p = predict(&p, f);
            p[0] += q[0];
            p[1] += q[1];
            p[2] += q[2];
            p[3] += q[3];
            p[5] += q[4];
            let mut upd = [Upd::default(); 2];
            if o.slope.is_finite() && o.slope_var.is_finite() && o.slope_var > 0.0 {
                upd[0] = update(&mut x, &mut p, true, o.slope_z, o.slope, o.slope_var);
            }
            if o.z.is_finite() && o.z_var.is_finite() && o.z_var > 0.0 {
                upd[1] = update(&mut x, &mut p, false, 0.0, o.z, o.z_var);
            }
            self.zf.push(x[0]);
            self.pf0.push([p[0], p[1], p[2]]);
            self.upd.push(upd);
        }
        // Backward, from λ = 0, Λ = 0 after the last step: the output at each step, then
        // the adjoints carried back through its updates (the depth was applied last) and
        // its transition.
        out.resize(n, (0.0, 0.0));
        let mut lam: V3 = [0.0; 3];
        let mut big: S3 = [0.0; 6];
        for k in (0..n).rev() {
            let r = self.pf0[k];
            let z = self.zf[k] - (r[0] * lam[0] + r[1] * lam[1] + r[2] * lam[2]);
            let rlr = big[0] * r[0] * r[0]
                + big[3] * r[1] * r[1]
                + big[5] * r[2] * r[2]
                + 2.0 * (big[1] * r[0] * r[1] + big[2] * r[0] * r[2] + big[4] * r[1] * r[2]);
            out[k] = (z, (r[0] - rlr).max(0.0));
            let [us, ud] = self.upd[k];
            if ud.inv_s != 0.0 {
                adjoint_update(&mut lam, &mut big, H_DEPTH, &ud);
            }
            if us.inv_s != 0.0 {
                let h = [obs[k].slope_z, 1.0, 1.0];
                adjoint_update(&mut lam, &mut big, h, &us);
            }
            adjoint_transition(&mut lam, &mut big, &self.f[k]);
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
    fn the_smoother_is_the_exact_gaussian_posterior_of_its_model() {
        // Reference: the whole profile's states as one Gaussian (the smoother's own
        // transitions and process noises), conditioned on every measurement at once by dense
        // linear algebra, against the smoother's forward/backward recursions.
        use nalgebra::{DMatrix, DVector};
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for case in 0..6 {
            let n = 30;
            let mut u = 0.0;
            let obs: Vec<Obs> = (0..n)
                .map(|k| {
                    // Uneven steps (some zero: two samples at one range), slopes mostly
                    // present, a few depth anchors.
                    u += [0.0, 0.1, 0.3, 1.2][rng.random_range(0..4)];
                    let slope = rng.random_bool(0.8);
                    let anchor = k == 3 || rng.random_bool(0.1);
                    Obs {
                        u,
                        slope: if slope {
                            rng.random_range(-0.3..0.3)
                        } else {
                            f64::NAN
                        },
                        slope_var: rng.random_range(1e-4..0.05),
                        // Half the cases with slopes read off a depth (see `Obs::slope_z`).
                        slope_z: if case % 2 == 1 {
                            -rng.random_range(0.0..0.5)
                        } else {
                            0.0
                        },
                        z: if anchor {
                            rng.random_range(-1.0..1.0)
                        } else {
                            f64::NAN
                        },
                        z_var: rng.random_range(1e-4..0.01),
                    }
                })
                .collect();
            let prior = ReliefPrior {
                slope_var: 0.01 * (1 + case) as f64,
                length: 2.0,
                regional_var: 0.002,
            };
            let (z0_var, lg) = (1e-3, 30.0);
            let mut s = Smoother::default();
            let mut out = Vec::new();
            s.run(&obs, prior, z0_var, lg, &mut out);
            // Prior covariance of the stacked states x_1..x_n (3 each): x_k = F_k x_{k-1} + w_k
            // from x_0 ~ N(0, diag(z0_var, slope_var, regional_var)).
            let full = |p: &S3| {
                DMatrix::from_row_slice(
                    3,
                    3,
                    &[p[0], p[1], p[2], p[1], p[3], p[4], p[2], p[4], p[5]],
                )
            };
            let trans = |f: &Step| {
                DMatrix::from_row_slice(3, 3, &[1.0, f[0], f[1], 0.0, f[2], 0.0, 0.0, 0.0, f[3]])
            };
            let mut cov = DMatrix::<f64>::zeros(3 * n, 3 * n);
            let mut pk = full(&[z0_var, 0.0, 0.0, prior.slope_var, 0.0, prior.regional_var]);
            // Products F_k···F_{j+1} for every earlier j, carried forward.
            let mut chain: Vec<DMatrix<f64>> = Vec::new();
            for k in 0..n {
                let f = trans(&s.f[k]);
                let q = s.q[k];
                pk = &f * &pk * f.transpose() + full(&[q[0], q[1], q[2], q[3], 0.0, q[4]]);
                for c in chain.iter_mut() {
                    *c = &f * &*c;
                }
                chain.push(DMatrix::identity(3, 3));
                cov.view_mut((3 * k, 3 * k), (3, 3)).copy_from(&pk);
                for (j, c) in chain.iter().enumerate().take(k) {
                    let pj = cov.view((3 * j, 3 * j), (3, 3)).into_owned();
                    let kj = c * pj;
                    cov.view_mut((3 * k, 3 * j), (3, 3)).copy_from(&kj);
                    cov.view_mut((3 * j, 3 * k), (3, 3))
                        .copy_from(&kj.transpose());
                }
            }
            // Measurements: slope rows [slope_z, 1, 1], depth rows [1, 0, 0].
            let mut rows: Vec<(usize, bool, f64, f64)> = Vec::new();
            for (k, o) in obs.iter().enumerate() {
                if o.slope.is_finite() {
                    rows.push((k, true, o.slope, o.slope_var));
                }
                if o.z.is_finite() {
                    rows.push((k, false, o.z, o.z_var));
                }
            }
            let m = rows.len();
            let mut h = DMatrix::<f64>::zeros(m, 3 * n);
            let (mut y, mut r) = (DVector::<f64>::zeros(m), DMatrix::<f64>::zeros(m, m));
            for (i, &(k, slope, v, var)) in rows.iter().enumerate() {
                if slope {
                    h[(i, 3 * k)] = obs[k].slope_z;
                    h[(i, 3 * k + 1)] = 1.0;
                    h[(i, 3 * k + 2)] = 1.0;
                } else {
                    h[(i, 3 * k)] = 1.0;
                }
                y[i] = v;
                r[(i, i)] = var;
            }
            let sh = &cov * h.transpose();
            let innov = (&h * &sh + r).cholesky().expect("positive definite");
            let mean = &sh * innov.solve(&y);
            let post = &cov - &sh * innov.solve(&sh.transpose());
            for (k, (z, v)) in out.iter().enumerate() {
                let (zr, vr) = (mean[3 * k], post[(3 * k, 3 * k)]);
                assert!((z - zr).abs() < 1e-9, "case {case} step {k}: {z} vs {zr}");
                assert!(
                    (v - vr).abs() < 1e-9 * (1.0 + vr),
                    "case {case} step {k}: {v} vs {vr}"
                );
            }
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
                slope_z: 0.0,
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
                slope_z: 0.0,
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
    fn the_inlined_exponential_is_the_library_one() {
        for k in 0..2000 {
            let x = k as f64 * 0.0011;
            let (got, want) = (exp_neg(x), (-x).exp());
            assert!((got / want - 1.0).abs() < 1e-14, "{x}: {got} {want}");
        }
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(f64::INFINITY), 0.0);
    }

    #[test]
    fn noisy_slopes_are_weighed_against_the_prior() {
        // Slopes with huge noise carry nothing: the profile stays at the anchor.
        let obs: Vec<Obs> = (1..=50)
            .map(|k| Obs {
                u: k as f64 * 0.5,
                slope: if k % 2 == 0 { 3.0 } else { -2.0 },
                slope_var: 1e6,
                slope_z: 0.0,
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

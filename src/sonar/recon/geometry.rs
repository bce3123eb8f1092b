//! Per-ping geometry: decimation, the first bottom return (end of the nadir gap), and the
//! Lambertian inversion of one sample's intensity for the bed slope.
//!
//! Geometry is worked in the sonar's fan plane (perpendicular to the hull): `u` horizontal
//! across-track from the transducer, `v` along the fan's "down", which is tilted fore/aft by
//! the pitch `p`; a bed point at fan coordinates `(u, v)` is `v·cos p` below the transducer
//! and `v·sin p` ahead of it. Slant range `r = √(u² + v²)`, depression `β = atan2(v, u)`.

/// Average `decimate` consecutive samples; non-finite samples are left out of the mean (a
/// bucket of only non-finite samples is NaN). Returns how many were non-finite.
pub fn decimate_into(src: &[f32], decimate: usize, out: &mut Vec<f32>) -> usize {
    out.clear();
    match decimate.max(1) {
        8 => decimate_fixed::<8>(src, out),
        4 => decimate_fixed::<4>(src, out),
        d => decimate_buckets(src, d, out),
    }
}

/// [`decimate_into`] for a power of two `N` known at compile time: the buckets as arrays, so
/// the masking and (pairwise) sums vectorise; the remainder as any bucket.
fn decimate_fixed<const N: usize>(src: &[f32], out: &mut Vec<f32>) -> usize {
    let chunks = src.chunks_exact(N);
    let rest = chunks.remainder();
    let mut bad = 0;
    for chunk in chunks {
        let mut v = [0.0f32; N];
        let mut c = 0u32;
        for (m, &x) in v.iter_mut().zip(chunk) {
            let ok = x.is_finite();
            *m = if ok { x } else { 0.0 };
            c += u32::from(ok);
        }
        let mut w = N;
        while w > 1 {
            w /= 2;
            for i in 0..w {
                v[i] += v[i + w];
            }
        }
        bad += N - c as usize;
        out.push(if c > 0 { v[0] / c as f32 } else { f32::NAN });
    }
    bad + decimate_buckets(rest, N, out)
}

/// Buckets of `decimate` samples onto `out`, summed in order.
fn decimate_buckets(src: &[f32], decimate: usize, out: &mut Vec<f32>) -> usize {
    let mut bad = 0;
    for chunk in src.chunks(decimate) {
        let (mut s, mut c) = (0.0f32, 0u32);
        // Branch-free: adding 0.0 leaves the sum (never −0.0, it starts at +0.0) as it is.
        for &v in chunk {
            let ok = v.is_finite();
            s += if ok { v } else { 0.0 };
            c += u32::from(ok);
        }
        bad += chunk.len() - c as usize;
        out.push(if c > 0 { s / c as f32 } else { f32::NAN });
    }
    bad
}

/// Slant range (m) of the first bottom return of one side, or `None` when the side shows no
/// clear step from water column to bed.
///
/// `r0`, `dr`: range at the start of decimated sample 0 and the decimated sample width;
/// `expect`: the slant range the nav altitude predicts, if known. The threshold is the
/// geometric mean of the water-column level (median before the expected return) and the bed
/// level (median after it): robust to speckle and to the sonar's gain.
pub fn first_return(
    s: &[f32],
    r0: f64,
    dr: f64,
    blanking: f64,
    expect: Option<f64>,
    scratch: &mut Vec<i32>,
) -> Option<f64> {
    let n = s.len();
    let idx = |r: f64| (((r - r0) / dr).max(0.0) as usize).min(n);
    let k0 = idx(blanking);
    let (wc_end, bed_start, bed_end) = match expect {
        Some(e) => (
            idx(0.7 * e),
            idx(e * 1.05),
            idx(e * 3.0).max(idx(e * 1.05) + 8),
        ),
        None => (k0 + (n - k0) / 20, k0 + (n - k0) / 4, n),
    };
    let median = |a: &[f32], scratch: &mut Vec<i32>| -> Option<f32> {
        // Selected on `f32::total_cmp`'s integer keys (the same order, compared cheaply).
        scratch.clear();
        scratch.extend(
            a.iter()
                .filter(|v| v.is_finite())
                .map(|v| total_order_key(v.to_bits())),
        );
        if scratch.len() < 3 {
            return None;
        }
        let m = scratch.len() / 2;
        let key = *scratch.select_nth_unstable(m).1;
        Some(f32::from_bits(total_order_key(key as u32) as u32))
    };
    let wc = if wc_end > k0 + 2 {
        median(&s[k0..wc_end], scratch)?
    } else {
        0.0
    };
    let bed = median(&s[bed_start.min(n)..bed_end.min(n)], scratch)?;
    if bed.is_nan() || bed <= 2.0 * wc.max(0.0) || bed <= 0.0 {
        return None;
    }
    let thr = if wc > 0.0 {
        (wc * bed).sqrt()
    } else {
        0.3 * bed
    };
    // Two consecutive samples above the threshold: a lone spike (a fish) is not the bed.
    (k0..n.saturating_sub(1))
        .find(|&k| s[k] >= thr && s[k + 1] >= thr)
        .map(|k| r0 + k as f64 * dr)
}

/// The integer whose order is `f32::total_cmp`'s for the float of bits `bits` (its own
/// inverse: `total_order_key(k as u32)` gives the bits back).
#[inline]
fn total_order_key(bits: u32) -> i32 {
    (bits ^ (((bits as i32) >> 31) as u32 >> 1)) as i32
}

/// The bed slope `tan α` in the fan plane (α > 0 rising away from the sonar) from the
/// shading ratio `q = cos θ / cos θ_flat` at a point seen at depression β (`tan β`), with
/// pitch `p` (`cos p`).
///
/// With no along-track slope, `cos θ = cos p · sin(β + α) / √(cos²α + sin²α·cos²p)`, which
/// rearranges exactly to `tan α = (q·√(1 + tan²α·cos²p) − 1) · tan β`. The square root is the
/// only non-linearity and it is even in α, so it is evaluated at `t_smooth`, the slope
/// averaged over a few metres: large-scale slopes get the exact inversion, while texture
/// and speckle (zero-mean in `q`) stay zero-mean in `tan α` instead of biasing every
/// profile upward as the convex `asin` inversion does. `tan_hi`, `tan_lo`: clamps.
#[inline]
pub fn slope_from_shading(
    q: f64,
    tan_b: f64,
    cos_p: f64,
    t_smooth: f64,
    tan_lo: f64,
    tan_hi: f64,
) -> f64 {
    let k = (1.0 + t_smooth * t_smooth * cos_p * cos_p).sqrt();
    // max/min, not clamp: degenerate settings may cross the bounds, and must not panic.
    ((q * k - 1.0) * tan_b).max(tan_lo).min(tan_hi)
}

/// From the bed point `(u, v)` step along a bed of slope `tan α = t` (rising for t > 0, i.e.
/// `v` shrinking) to the circle of slant range `r_next`. Exact circle–line intersection.
///
/// Taken in the horizontal step `w` (`u += w`, `v −= w·t`): `(1 + t²)·w² + 2·b·w − δ = 0`
/// with `b = u − v·t` and `δ = r_next² − u² − v²`, the larger root. In the slope rather than
/// its sine and cosine, the step costs one square root and one division: it is on the
/// chain that makes the profile serial (each sample's depression needs the last depth).
#[inline]
pub fn step_to_range(u: f64, v: f64, t: f64, r_next: f64) -> (f64, f64) {
    let b = u - v * t;
    let a = 1.0 + t * t;
    let delta = (r_next * r_next - (u * u + v * v)).max(0.0);
    let root = (b * b + a * delta).sqrt();
    // (root − b) / a, written without the cancellation of root − b for b > 0.
    let w = if b > 0.0 {
        delta / (b + root)
    } else {
        (root - b) / a
    };
    (u + w, v - w * t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimation_averages_and_skips_non_finite() {
        let mut out = Vec::new();
        let bad = decimate_into(&[1.0, 3.0, f32::NAN, 5.0, f32::NAN], 2, &mut out);
        assert_eq!(bad, 2);
        assert_eq!(out[..2], [2.0, 5.0]);
        assert!(out[2].is_nan());
        // Whole buckets of 4 and the remainder.
        let src = [
            1.0,
            2.0,
            3.0,
            f32::INFINITY,
            4.0,
            4.0,
            4.0,
            8.0,
            6.0,
            f32::NAN,
        ];
        let bad = decimate_into(&src, 4, &mut out);
        assert_eq!(bad, 2);
        assert_eq!(out, [2.0, 5.0, 6.0]);
    }

    #[test]
    fn first_return_is_found_at_the_step() {
        let mut s = vec![0.01f32; 200];
        for (k, v) in s.iter_mut().enumerate().skip(80) {
            *v = 1.0 + 0.5 * ((k * 7919) % 13) as f32 / 13.0;
        }
        s[40] = 5.0; // a fish in the water column
        let mut scr = Vec::new();
        let r = first_return(&s, 0.0, 0.1, 0.5, Some(7.5), &mut scr).unwrap();
        assert!((r - 8.0).abs() < 1e-9, "{r}");
        let r = first_return(&s, 0.0, 0.1, 0.5, None, &mut scr).unwrap();
        assert!((r - 8.0).abs() < 1e-9, "{r}");
        // All water: nothing.
        assert!(first_return(&[0.01; 200], 0.0, 0.1, 0.5, Some(7.5), &mut scr).is_none());
    }

    #[test]
    fn shading_inverts_the_forward_lambertian_model() {
        for &beta_deg in &[20.0f64, 35.0, 50.0, 70.0] {
            for &alpha_deg in &[-15.0f64, -5.0, 0.0, 8.0, 20.0] {
                for &p_deg in &[0.0f64, 15.0] {
                    let (b, a, p) = (
                        beta_deg.to_radians(),
                        alpha_deg.to_radians(),
                        p_deg.to_radians(),
                    );
                    let cos_t = p.cos() * (b + a).sin()
                        / (a.cos().powi(2) + (a.sin() * p.cos()).powi(2)).sqrt();
                    let q = cos_t / (b.sin() * p.cos());
                    // Exact given the large-scale slope; first order without it.
                    let t = slope_from_shading(q, b.tan(), p.cos(), a.tan(), -10.0, 10.0);
                    let err = (t.atan() - a).to_degrees().abs();
                    assert!(err < 1e-6, "β {beta_deg} α {alpha_deg} p {p_deg}: {err}°");
                    if beta_deg + alpha_deg > 80.0 {
                        continue;
                    }
                    let t0 = slope_from_shading(q, b.tan(), p.cos(), 0.0, -10.0, 10.0);
                    let err0 = (t0.atan() - a).to_degrees().abs();
                    assert!(err0 < 0.3 * alpha_deg.abs() + 1e-9, "first order {err0}°");
                }
            }
        }
    }

    #[test]
    fn shading_noise_stays_zero_mean_in_slope() {
        // ±40 % texture on a flat bed: the mean slope stays ~0 (an asin inversion gives ~+3°).
        let (b, n) = (30f64.to_radians(), 1000);
        let mean: f64 = (0..n)
            .map(|k| {
                let q = 1.0 + 0.4 * if k % 2 == 0 { 1.0 } else { -1.0 };
                slope_from_shading(q, b.tan(), 1.0, 0.0, -10.0, 10.0)
            })
            .sum::<f64>()
            / n as f64;
        assert!(mean.abs() < 1e-12, "{mean}");
    }

    #[test]
    fn step_lands_on_the_next_circle_along_the_slope() {
        let (u, v) = (3.0, 8.0);
        for t in [0.2f64, -0.7, 3.0] {
            let (u2, v2) = step_to_range(u, v, t, 9.0);
            assert!((u2.hypot(v2) - 9.0).abs() < 1e-12, "{t}");
            assert!(((v - v2) / (u2 - u) - t).abs() < 1e-12, "{t}");
        }
        // From nadir on a flat bed: u = √(r² − h²); rising from nadir (b < 0) too.
        let (u3, v3) = step_to_range(0.0, 8.0, 0.0, 10.0);
        assert!((u3 - 6.0).abs() < 1e-12 && (v3 - 8.0).abs() < 1e-12);
        let (u4, v4) = step_to_range(0.0, 8.0, 0.5, 10.0);
        assert!((u4.hypot(v4) - 10.0).abs() < 1e-12 && u4 > 6.0 && v4 < 8.0);
    }
}

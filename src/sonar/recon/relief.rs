//! How much the bed varies, learned from what is measured absolutely: the nadir depths along
//! the track and the DVL's cross-track slope. Gives the relief prior of [`super::fuse`].
//!
//! Depth increments over lag ℓ of a bed with a regional slope (spread `σ_g`) and local relief
//! slopes (spread `σ_s`, correlation length `L`) have `E[(Δz/ℓ)²] ≈ σ_g² + 2σ_s²L/ℓ` for
//! ℓ ≫ L and `σ_g² + σ_s²` for ℓ ≪ L: slopes over a short and a long lag separate the two.

use super::fuse::ReliefPrior;
use std::collections::VecDeque;

/// Short and long lag of the along-track slopes, m.
const SHORT: f64 = 1.0;
const LONG: f64 = 20.0;

/// Running estimate of the relief prior.
#[derive(Debug, Clone)]
pub struct ReliefStats {
    /// Recent nadir points (x, y, depth), oldest first, spanning a little over `LONG`.
    track: VecDeque<(f64, f64, f64)>,
    /// Forgetting sums: (Σw, Σw·slope²) at the short lag, long lag, and of the cross-track
    /// slope (with its baseline).
    short: (f64, f64),
    long: (f64, f64),
    cross: (f64, f64, f64),
    /// Forgetting sums of the cross-track tilt as a map vector (slope × the starboard unit
    /// vector, the same on lines flown either way): (Σw, Σw·east, Σw·north, Σw·residual²), the
    /// residual being a ping's tilt less the mean before it.
    tilt: (f64, f64, f64, f64),
    /// Forgetting sums of the bed's curvature across the track at the DVL footprints: (Σw,
    /// Σw·κ).
    curv: (f64, f64),
    keep: f64,
    length: f64,
    min_slope_var: f64,
}

impl ReliefStats {
    /// `length`: correlation length `L` of local relief slopes, m; `min_slope_deg`: the
    /// least spread of local slopes ever assumed (the nadir track does not see relief that
    /// runs along it); `memory`: samples of exponential memory.
    pub fn new(length: f64, min_slope_deg: f64, memory: f64) -> Self {
        ReliefStats {
            track: VecDeque::new(),
            short: (0.0, 0.0),
            long: (0.0, 0.0),
            cross: (0.0, 0.0, 0.0),
            tilt: (0.0, 0.0, 0.0, 0.0),
            curv: (0.0, 0.0),
            keep: 1.0 - 1.0 / memory.max(1.0),
            length: length.max(0.05),
            min_slope_var: min_slope_deg.to_radians().tan().powi(2),
        }
    }

    /// One ping's nadir `(x, y, depth)` and, when the DVL saw both sides, the cross-track
    /// slope between its footprints and their baseline (m); `stbd`: the starboard unit
    /// vector (east, north).
    pub fn push(
        &mut self,
        x: f64,
        y: f64,
        depth: f64,
        cross: Option<(f64, f64)>,
        stbd: (f64, f64),
    ) {
        if !(x.is_finite() && y.is_finite() && depth.is_finite()) {
            return;
        }
        // A jump (a new line, a gap): start the track afresh.
        // Squared distances: the walk back along the track is per ping (no hypot per step).
        let d2 = |px: f64, py: f64| (x - px) * (x - px) + (y - py) * (y - py);
        if let Some(&(px, py, _)) = self.track.back() {
            if d2(px, py) > 25.0 {
                self.track.clear();
            }
        }
        let mut found = [false, false];
        for &(px, py, pz) in self.track.iter().rev() {
            let dd = d2(px, py);
            for (k, (lag, acc)) in [(SHORT, &mut self.short), (LONG, &mut self.long)]
                .into_iter()
                .enumerate()
            {
                if !found[k] && dd >= lag * lag {
                    found[k] = true;
                    let s = (depth - pz) / dd.sqrt();
                    acc.0 = acc.0 * self.keep + 1.0;
                    acc.1 = acc.1 * self.keep + s * s;
                }
            }
            if found[1] {
                break;
            }
        }
        if let Some((s, base)) = cross.filter(|(s, b)| s.is_finite() && *b > 0.5) {
            let c = &mut self.cross;
            c.0 = c.0 * self.keep + 1.0;
            c.1 = c.1 * self.keep + s * s;
            c.2 = c.2 * self.keep + base;
            let t = &mut self.tilt;
            if t.0 > 0.0 {
                let mean = (t.1 * stbd.0 + t.2 * stbd.1) / t.0;
                t.3 = t.3 * self.keep + (s - mean).powi(2);
            }
            t.0 = t.0 * self.keep + 1.0;
            t.1 = t.1 * self.keep + s * stbd.0;
            t.2 = t.2 * self.keep + s * stbd.1;
        }
        self.track.push_back((x, y, depth));
        while let Some(&(px, py, _)) = self.track.front() {
            if d2(px, py) > (LONG + 2.0) * (LONG + 2.0) && self.track.len() > 2 {
                self.track.pop_front();
            } else {
                break;
            }
        }
    }

    /// One ping's cross-track curvature at the DVL footprints (1/m).
    pub fn push_curvature(&mut self, k: f64) {
        if k.is_finite() {
            self.curv.0 = self.curv.0 * self.keep + 1.0;
            self.curv.1 = self.curv.1 * self.keep + k;
        }
    }

    /// The recent pings' mean cross-track curvature (1/m); `None` until 10 are seen.
    pub fn curvature(&self) -> Option<f64> {
        (self.curv.0 >= 10.0).then(|| self.curv.1 / self.curv.0)
    }

    /// Spread (variance) of the regional slope across the track, from the DVL's port and
    /// starboard footprints less what local relief contributes over their baseline; 0
    /// until enough pings with both have been seen.
    pub fn cross_regional_var(&self) -> f64 {
        if self.cross.0 < 10.0 || self.short.0 < 10.0 {
            return 0.0;
        }
        // The local relief's spread as in `prior` (short lag less the along-track regional
        // slope): it is what the footprints' baseline adds, f·σ_s², where f = 2L/baseline.
        let short = self.short.1 / self.short.0;
        let l = self.length;
        let along = if self.long.0 >= 10.0 {
            let f = (2.0 * l / LONG).min(0.9);
            ((self.long.1 / self.long.0 - f * short) / (1.0 - f)).max(0.0)
        } else {
            0.0
        };
        let local = (short - along).max(self.min_slope_var);
        let (ms, base) = (self.cross.1 / self.cross.0, self.cross.2 / self.cross.0);
        (ms - (2.0 * l / base).min(0.9) * local).max(0.0)
    }

    /// How far the cross-track tilt at a ping heading with starboard unit vector `stbd` is
    /// determined, 0–1: `(t² / (t² + spread²))^16`, `t` the mean tilt of recent pings there
    /// and `spread` their tilts' about it. Near 1 on a plane (plane-5 already: the DVL
    /// noise is small against its tilt); the power takes it to ~0 where the DVL's cross slope is
    /// partly local relief even if it leans one way (channels: at the plain ratio the
    /// fusion's rigid regional slope made them 0.85 → 0.90× the flat guess, at 16 0.86, at 64
    /// plane-10 begins to lose). 0 until enough pings with both footprints have been seen.
    pub fn tilt_determined(&self, stbd: (f64, f64)) -> f64 {
        let t = &self.tilt;
        if t.0 < 10.0 {
            return 0.0;
        }
        let mean = (t.1 * stbd.0 + t.2 * stbd.1) / t.0;
        let m2 = mean * mean;
        if m2 > 0.0 {
            (m2 / (m2 + t.3 / t.0)).powi(16)
        } else {
            0.0
        }
    }

    /// The prior now; `fallback` until enough of the track has been seen.
    pub fn prior(&self, fallback: ReliefPrior) -> ReliefPrior {
        let l = self.length;
        let mean = |a: (f64, f64)| (a.0 >= 10.0).then(|| a.1 / a.0);
        let Some(short) = mean(self.short) else {
            return fallback;
        };
        // Regional slope from a long baseline, less what local relief contributes there.
        let regional = |ms: f64, lag: f64| {
            let f = (2.0 * l / lag).min(0.9);
            ((ms - f * short) / (1.0 - f)).max(0.0)
        };
        let mut g = mean(self.long).map_or(0.0, |m| regional(m, LONG));
        let local = (short - g).max(self.min_slope_var);
        if self.cross.0 >= 10.0 {
            let (ms, base) = (self.cross.1 / self.cross.0, self.cross.2 / self.cross.0);
            g = g.max(regional(ms, base)).max(0.1 * fallback.regional_var);
        } else {
            // The track alone does not see a slope across it: keep the assumed spread.
            g = g.max(fallback.regional_var);
        }
        ReliefPrior {
            slope_var: local,
            length: l,
            regional_var: g,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fallback() -> ReliefPrior {
        ReliefPrior {
            slope_var: 0.01,
            length: 2.0,
            regional_var: 0.001,
        }
    }

    #[test]
    fn a_plane_is_regional_slope_and_a_rough_bed_local() {
        // Along a plane dipping 0.2 along track: all regional.
        let mut s = ReliefStats::new(2.0, 1.0, 500.0);
        assert_eq!(s.prior(fallback()), fallback());
        for k in 0..400 {
            let y = k as f64 * 0.15;
            s.push(0.0, y, 10.0 + 0.2 * y, None, (1.0, 0.0));
        }
        let p = s.prior(fallback());
        assert!((p.regional_var - 0.04).abs() < 0.004, "{p:?}");
        assert!(p.slope_var < 0.002, "{p:?}");
        // A bed rippled with 3 m waves, 0.5 m high, no trend: local, little regional.
        let mut s = ReliefStats::new(2.0, 1.0, 500.0);
        for k in 0..800 {
            let y = k as f64 * 0.15;
            s.push(
                0.0,
                y,
                10.0 + 0.5 * (y * std::f64::consts::TAU / 3.0).sin(),
                None,
                (1.0, 0.0),
            );
        }
        let p = s.prior(fallback());
        assert!(p.slope_var > 0.2, "{p:?}");
        assert!(p.regional_var < 0.05 * p.slope_var, "{p:?}");
    }

    #[test]
    fn the_curvature_is_the_recent_pings_mean() {
        let mut s = ReliefStats::new(2.0, 1.0, 50.0);
        for k in 0..9 {
            s.push_curvature(0.02 + 0.01 * (k % 3) as f64 - 0.01);
        }
        assert_eq!(s.curvature(), None, "not before 10 pings");
        s.push_curvature(f64::NAN);
        assert_eq!(s.curvature(), None, "a NaN is not a ping");
        for _ in 0..300 {
            s.push_curvature(0.03);
        }
        assert!((s.curvature().unwrap() - 0.03).abs() < 1e-3);
    }

    #[test]
    fn the_cross_track_tilt_comes_from_the_dvl_footprints_only() {
        // Flat along the track, tilted 0.2 across it (as the DVL's footprints see it).
        let (mut s, mut t) = (
            ReliefStats::new(2.0, 1.0, 500.0),
            ReliefStats::new(2.0, 1.0, 500.0),
        );
        for k in 0..400 {
            let y = k as f64 * 0.15;
            s.push(0.0, y, 10.0, Some((0.2, 9.2)), (1.0, 0.0));
            t.push(0.0, y, 10.0, None, (1.0, 0.0));
        }
        assert!(
            (s.cross_regional_var() - 0.04).abs() < 0.004,
            "{}",
            s.cross_regional_var()
        );
        assert_eq!(t.cross_regional_var(), 0.0);
        // A slope along the track is not a tilt across it.
        let mut a = ReliefStats::new(2.0, 1.0, 500.0);
        for k in 0..400 {
            let y = k as f64 * 0.15;
            a.push(0.0, y, 10.0 + 0.2 * y, Some((0.0, 9.2)), (1.0, 0.0));
        }
        assert!(a.cross_regional_var() < 1e-6, "{}", a.cross_regional_var());
    }

    #[test]
    fn a_tilt_held_on_lines_flown_either_way_is_determined_and_relief_is_not() {
        let mut plane = ReliefStats::new(2.0, 1.0, 500.0);
        let mut rough = ReliefStats::new(2.0, 1.0, 500.0);
        for k in 0..400 {
            let y = k as f64 * 0.15;
            // Line 2 flown back: starboard and the tilt seen toward it both flip.
            let dir = if k < 200 { 1.0 } else { -1.0 };
            let tilt = 0.18 + 0.005 * (k as f64 * 0.7).sin();
            plane.push(0.0, y, 10.0, Some((dir * tilt, 5.8)), (dir, 0.0));
            let local = 0.25 * (k as f64 * 1.3).sin();
            rough.push(0.0, y, 10.0, Some((0.05 + local, 5.8)), (1.0, 0.0));
        }
        assert!(plane.tilt_determined((1.0, 0.0)) > 0.9);
        assert!(plane.tilt_determined((-1.0, 0.0)) > 0.9);
        assert!(rough.tilt_determined((1.0, 0.0)) < 0.01);
        assert_eq!(
            ReliefStats::new(2.0, 1.0, 500.0).tilt_determined((1.0, 0.0)),
            0.0
        );
        assert_eq!(
            super::super::fuse::regional_length(0.0),
            super::super::fuse::REGIONAL_LENGTH
        );
        assert_eq!(
            super::super::fuse::regional_length(1.0),
            super::super::fuse::MAX_REGIONAL_LENGTH
        );
        // A curved bed keeps its slope rigid only as far as the curvature leaves it: a 0.2
        // spread bending 0.02 per m, 10 m; never shorter than the default, never longer
        // than asked; no curvature, no change.
        use super::super::fuse::{curved_length, MAX_REGIONAL_LENGTH, REGIONAL_LENGTH};
        assert_eq!(
            curved_length(MAX_REGIONAL_LENGTH, 0.04, 0.02),
            REGIONAL_LENGTH
        );
        assert!((curved_length(MAX_REGIONAL_LENGTH, 0.04, -0.004) - 50.0).abs() < 1e-9);
        assert_eq!(curved_length(40.0, 0.04, 1e-5), 40.0);
        assert_eq!(curved_length(40.0, 0.04, 0.0), 40.0);
        assert_eq!(curved_length(40.0, 0.04, f64::NAN), 40.0);
    }
}

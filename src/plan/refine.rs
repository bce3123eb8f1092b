//! Refinement (Algorithm 1, lines 11–21): perturb each chosen dive by ε — shift across and
//! along track, rotate about its centre — and keep a move only if it raises `J` and the dive
//! stays in the operating area. When a whole pass finds nothing, ε is halved a few times;
//! then it stops. A pass budget and a `stop` callback bound the time (no clock in here).

use super::area::Area;
use super::footprint::Footprint;
use super::objective::DropOff;
use super::transect::Transect;

/// A model refinement can query for arbitrary transects.
pub trait TransectModel {
    /// Increase in `J` from adding `t` to the current state.
    fn gain_of(&mut self, t: &Transect) -> f64;
    /// Add `t` to the current state.
    fn add(&mut self, t: &Transect);
    /// Remove `t` from the current state.
    fn remove(&mut self, t: &Transect);
}

impl TransectModel for DropOff {
    fn gain_of(&mut self, t: &Transect) -> f64 {
        let fp: Footprint = self.footprint(t);
        self.gain(&fp)
    }
    fn add(&mut self, t: &Transect) {
        let fp = self.footprint(t);
        DropOff::add(self, &fp);
    }
    fn remove(&mut self, t: &Transect) {
        let fp = self.footprint(t);
        DropOff::remove(self, &fp);
    }
}

/// Step sizes and limits of refinement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineParams {
    /// Shift ε, metres.
    pub shift: f64,
    /// Rotation ε, degrees.
    pub rotate_deg: f64,
    /// How many times ε is halved once no move helps.
    pub halvings: u32,
    /// Upper bound on passes over all dives.
    pub max_passes: usize,
}

/// What refinement did.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct RefineStats {
    /// Passes over all dives made.
    pub passes: usize,
    /// Shifts and rotations kept.
    pub moves_accepted: usize,
    /// Increase in `J` from refinement.
    pub gain: f64,
    /// Stopped by the `stop` callback (time limit) rather than convergence.
    pub stopped_early: bool,
}

/// Refine `dives` in place. They must already be added to `model`, and are left added.
pub fn refine(
    model: &mut impl TransectModel,
    area: &Area,
    dives: &mut [Transect],
    p: &RefineParams,
    stop: &mut dyn FnMut() -> bool,
) -> RefineStats {
    let mut st = RefineStats::default();
    let mut scale = 1.0;
    let mut halvings = p.halvings;
    'passes: while st.passes < p.max_passes {
        st.passes += 1;
        let mut improved = false;
        for dive in dives.iter_mut() {
            if stop() {
                st.stopped_early = true;
                break 'passes;
            }
            model.remove(dive);
            let mut g = model.gain_of(dive);
            let (s, r) = (p.shift * scale, p.rotate_deg * scale);
            let moves: [&dyn Fn(&Transect) -> Transect; 6] = [
                &|t| t.shifted(s, 0.0),
                &|t| t.shifted(-s, 0.0),
                &|t| t.shifted(0.0, s),
                &|t| t.shifted(0.0, -s),
                &|t| t.rotated(r),
                &|t| t.rotated(-r),
            ];
            for mv in moves {
                let t2 = mv(dive);
                if !area.allows(&t2) {
                    continue;
                }
                let g2 = model.gain_of(&t2);
                // A relative margin keeps rounding noise from counting as progress.
                if g2 > g + 1e-9 * g.abs().max(1e-300) {
                    st.gain += g2 - g;
                    st.moves_accepted += 1;
                    *dive = t2;
                    g = g2;
                    improved = true;
                }
            }
            model.add(dive);
        }
        if !improved {
            if halvings == 0 {
                break;
            }
            halvings -= 1;
            scale /= 2.0;
        }
    }
    tracing::debug!(
        passes = st.passes,
        moves = st.moves_accepted,
        gain = st.gain,
        "refined"
    );
    st
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::{Grid, GridMap};
    use crate::plan::footprint::Swath;
    use crate::plan::objective::value_of;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        #[test]
        fn refinement_never_lowers_j_and_stays_in_the_area(seed in any::<u64>(), n in 1usize..=5) {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let grid = Grid::new(0.0, 0.0, 80.0, 60.0, 2.0).unwrap();
            // A variance bump off-centre gives refinement something to move towards.
            let variance = (0..grid.len()).map(|k| {
                let (x, y) = grid.centre_of(k);
                0.05 + (-((x - 60.0).powi(2) + (y - 40.0).powi(2)) / 300.0).exp() + rng.random_range(0.0..0.1)
            }).collect();
            let map = GridMap { grid, depth: vec![0.0; grid.len()], variance };
            let area = Area {
                outer: vec![[0.0, 0.0], [80.0, 0.0], [80.0, 60.0], [30.0, 60.0], [0.0, 30.0]],
                no_go: vec![vec![[50.0, 30.0], [58.0, 30.0], [58.0, 38.0], [50.0, 38.0]]],
            };
            let sw = Swath { min: 1.0, max: 8.0 };
            let mut dives = Vec::new();
            while dives.len() < n {
                let c = [rng.random_range(0.0..80.0), rng.random_range(0.0..60.0)];
                let t = Transect::from_centre(c, rng.random_range(0.0..180.0), 20.0);
                if area.allows(&t) { dives.push(t); }
            }
            let before = value_of(&map, sw, 1.0, &dives);
            let mut m = DropOff::new(&map, sw, 1.0);
            for t in &dives { TransectModel::add(&mut m, t); }
            let p = RefineParams { shift: 4.0, rotate_deg: 10.0, halvings: 2, max_passes: 50 };
            let st = refine(&mut m, &area, &mut dives, &p, &mut || false);
            let after = value_of(&map, sw, 1.0, &dives);
            prop_assert!(after >= before - 1e-9 * before, "{after} < {before}");
            prop_assert!((after - before - st.gain).abs() <= 1e-6 * before.max(1.0));
            prop_assert!((m.value() - after).abs() <= 1e-9 * after.max(1.0));
            for t in &dives {
                prop_assert!(area.allows(t), "{t:?} left the area");
                prop_assert!((t.length() - 20.0).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn stop_callback_ends_refinement() {
        let grid = Grid::new(0.0, 0.0, 40.0, 40.0, 1.0).unwrap();
        let map = GridMap {
            grid,
            depth: vec![0.0; grid.len()],
            variance: vec![1.0; grid.len()],
        };
        let area = Area::new(&[], &[], &grid);
        let mut m = DropOff::new(&map, Swath { min: 0.0, max: 5.0 }, 1.0);
        let mut dives = vec![Transect::new([0.0, 0.0], [10.0, 0.0])];
        TransectModel::add(&mut m, &dives[0]);
        let p = RefineParams {
            shift: 1.0,
            rotate_deg: 1.0,
            halvings: 5,
            max_passes: 1000,
        };
        let mut calls = 0;
        let st = refine(&mut m, &area, &mut dives, &p, &mut || {
            calls += 1;
            calls > 3
        });
        assert!(st.stopped_early && st.passes == 4, "{st:?}");
    }
}

//! The drop-off model: after `n(x)` views a cell's variance is `V_n = V_0·exp(−n/α)`, and the
//! objective is `J = ∑ (V_0 − V_n)·cell area`. The state keeps view counts and the current
//! variance, so the marginal gain of a dive is one pass over its footprint.

use crate::grid::GridMap;

use super::footprint::{Footprint, Swath};
use super::transect::Transect;

/// Objective state under the drop-off model.
#[derive(Debug, Clone)]
pub struct DropOff {
    v0: Vec<f64>,
    grid: crate::grid::Grid,
    swath: Swath,
    counts: Vec<u16>,
    cur: Vec<f64>,
    /// `exp(−n/α)` for n = 0, 1, …
    decay: Vec<f64>,
    alpha: f64,
}

impl DropOff {
    /// The state before any dive: `map`'s variance, no view yet; `alpha` is α of `exp(−n/α)`.
    pub fn new(map: &GridMap, swath: Swath, alpha: f64) -> Self {
        DropOff {
            v0: map.variance.clone(),
            grid: map.grid,
            swath,
            counts: vec![0; map.grid.len()],
            cur: map.variance.clone(),
            decay: (0..64).map(|n| (-(n as f64) / alpha).exp()).collect(),
            alpha,
        }
    }

    /// The map's grid.
    pub fn grid(&self) -> &crate::grid::Grid {
        &self.grid
    }

    /// The swath footprints are taken with.
    pub fn swath(&self) -> Swath {
        self.swath
    }

    /// The footprint of `t` on the grid.
    pub fn footprint(&self, t: &Transect) -> Footprint {
        Footprint::new(&self.grid, t, self.swath)
    }

    fn decay(&mut self, n: u16) -> f64 {
        while self.decay.len() <= n as usize {
            let k = self.decay.len() as f64;
            self.decay.push((-k / self.alpha).exp());
        }
        self.decay[n as usize]
    }

    /// Increase in `J` from one more view of every footprint cell (`decay[1]` = `exp(−1/α)`,
    /// precomputed: this is the greedy search's inner loop).
    pub fn gain(&self, fp: &Footprint) -> f64 {
        fp.sum(&self.cur) * (1.0 - self.decay[1]) * self.grid.cell_area()
    }

    /// Count one more view of each cell of `fp`.
    pub fn add(&mut self, fp: &Footprint) {
        for k in fp.cells() {
            let n = self.counts[k].saturating_add(1);
            self.counts[k] = n;
            self.cur[k] = self.v0[k] * self.decay(n);
        }
    }

    /// Take back one view of each cell of `fp`.
    pub fn remove(&mut self, fp: &Footprint) {
        for k in fp.cells() {
            let n = self.counts[k].saturating_sub(1);
            self.counts[k] = n;
            self.cur[k] = self.v0[k] * self.decay(n);
        }
    }

    /// Views of each cell so far.
    pub fn counts(&self) -> &[u16] {
        &self.counts
    }

    /// ∑ V_0 × cell area.
    pub fn variance_before(&self) -> f64 {
        self.v0.iter().sum::<f64>() * self.grid.cell_area()
    }

    /// ∑ V_n × cell area under the dives added so far.
    pub fn variance_after(&self) -> f64 {
        self.cur.iter().sum::<f64>() * self.grid.cell_area()
    }

    /// `J` of the dives added so far, from scratch (not as before − after, which cancels).
    pub fn value(&self) -> f64 {
        self.v0
            .iter()
            .zip(&self.cur)
            .map(|(a, b)| a - b)
            .sum::<f64>()
            * self.grid.cell_area()
    }
}

/// `J` of a set of transects from scratch.
pub fn value_of(map: &GridMap, swath: Swath, alpha: f64, dives: &[Transect]) -> f64 {
    let mut m = DropOff::new(map, swath, alpha);
    for t in dives {
        let fp = m.footprint(t);
        m.add(&fp);
    }
    m.value()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;

    #[test]
    fn gains_are_exact_differences_of_j_and_remove_undoes_add() {
        let grid = Grid::new(0.0, 0.0, 60.0, 40.0, 2.0).unwrap();
        let map = GridMap {
            grid,
            depth: vec![0.0; grid.len()],
            variance: (0..grid.len())
                .map(|k| 0.5 + (k % 7) as f64 * 0.1)
                .collect(),
        };
        let sw = Swath {
            min: 2.0,
            max: 10.0,
        };
        let mut m = DropOff::new(&map, sw, 1.5);
        let a = m.footprint(&Transect::new([10.0, 20.0], [50.0, 20.0]));
        let b = m.footprint(&Transect::new([30.0, 5.0], [30.0, 35.0]));
        let j0 = m.value();
        assert_eq!(j0, 0.0);
        for fp in [&a, &b, &a] {
            let g = m.gain(fp);
            let before = m.value();
            m.add(fp);
            assert!((m.value() - before - g).abs() < 1e-9 * m.variance_before());
        }
        // Three views of a cell in a's swath but not b's: V0·exp(−2/α) after two views of a.
        let k = grid.index(7, 12); // centre (15, 25): 5 m from a, 15 m from b
        assert!((m.cur[k] - map.variance[k] * (-2.0f64 / 1.5).exp()).abs() < 1e-12);
        m.remove(&a);
        m.remove(&a);
        m.remove(&b);
        assert!(m.counts().iter().all(|&c| c == 0));
        assert_eq!(m.value(), 0.0);
    }
}

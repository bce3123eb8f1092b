//! What the survey has already mapped well: the nadir and near-track points (inside the
//! reach where the DVL footprints anchor the profile) averaged on a coarse grid, so a later
//! pass whose far range crosses an earlier track is anchored there.
//!
//! Why: far from the track the shading does not determine the relief (a depression error δv
//! reads as a slope error of about (1 + γ)·δv/u, see `integrate`), and nothing absolute is
//! measured out there — except where an earlier line's nadir and DVL beams already were.
//! Those depths enter the fusion as anchors, like a DVL footprint, with the variance they
//! carried plus the relief inside a cell and both passes' position error.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A cell is used only once its newest point is this old, s: a pass never anchors on what it
/// wrote itself a moment ago (on a straight line its far range never crosses its own near
/// range; in a turn, after this long, it is another look at the bed).
const MIN_AGE_S: f64 = 3.0;

/// One grid cell: Σ1/var, Σz/var, the number of points and the newest point's time.
#[derive(Debug, Clone, Copy)]
struct Cell {
    w: f64,
    wz: f64,
    n: u32,
    t_last: f64,
}

/// Multiply–shift hash of a packed cell index (the keys are already well spread integers;
/// SipHash per sample would cost more than the rest of the lookup).
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x100_0000_01B3);
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (v ^ (v >> 29)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

/// The grid of well-mapped depths.
#[derive(Debug, Clone, Default)]
pub struct SwathMemory {
    /// Cell size, m (0: off).
    cell: f64,
    cells: HashMap<u64, Cell, BuildHasherDefault<CellHasher>>,
}

impl SwathMemory {
    pub fn new(cell: f64) -> Self {
        SwathMemory {
            cell: if cell.is_finite() && cell > 0.0 {
                cell
            } else {
                0.0
            },
            cells: HashMap::default(),
        }
    }

    pub fn is_on(&self) -> bool {
        self.cell > 0.0
    }

    pub fn cell(&self) -> f64 {
        self.cell
    }

    /// Any cell at all (nothing to look up before).
    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    /// The key of the cell holding `(x, y)` (`None` off the representable grid).
    #[inline]
    pub fn key(&self, x: f64, y: f64) -> Option<u64> {
        let (i, j) = ((x / self.cell).floor(), (y / self.cell).floor());
        let lim = i32::MAX as f64;
        let inside = |v: f64| v.is_finite() && v.abs() < lim;
        if !inside(i) || !inside(j) {
            return None;
        }
        Some(((i as i32 as u32 as u64) << 32) | (j as i32 as u32 as u64))
    }

    /// Remember a point of depth `z` and variance `var` seen at time `t` (s).
    pub fn add(&mut self, x: f64, y: f64, z: f64, var: f64, t: f64) {
        if !(self.is_on() && z.is_finite() && var.is_finite() && var > 0.0) {
            return;
        }
        let Some(k) = self.key(x, y) else {
            return;
        };
        let c = self.cells.entry(k).or_insert(Cell {
            w: 0.0,
            wz: 0.0,
            n: 0,
            t_last: t,
        });
        c.w += 1.0 / var;
        c.wz += z / var;
        c.n += 1;
        c.t_last = c.t_last.max(t);
    }

    /// The mapped depth of cell `key` and its variance, if it was written at least
    /// [`MIN_AGE_S`] before `t`. The variance is the points' mean (their errors along one
    /// pass are correlated: averaging them does not shrink it).
    #[inline]
    pub fn get(&self, key: u64, t: f64) -> Option<(f64, f64)> {
        let c = self.cells.get(&key)?;
        (t - c.t_last >= MIN_AGE_S && c.w > 0.0).then(|| (c.wz / c.w, c.n as f64 / c.w))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cell_averages_its_points_and_waits_before_it_is_used() {
        let mut m = SwathMemory::new(0.5);
        m.add(1.1, 2.2, 10.0, 0.01, 0.0);
        m.add(1.2, 2.4, 10.2, 0.01, 1.0);
        let k = m.key(1.05, 2.3).unwrap();
        assert_eq!(Some(k), m.key(1.45, 2.01));
        assert_ne!(Some(k), m.key(1.55, 2.3));
        assert!(m.get(k, 2.0).is_none(), "too recent");
        let (z, v) = m.get(k, 10.0).unwrap();
        assert!((z - 10.1).abs() < 1e-9 && (v - 0.01).abs() < 1e-12);
        // Negative coordinates are cells too; absurd ones are not.
        m.add(-0.2, -0.2, 5.0, 0.04, 0.0);
        assert!(m.get(m.key(-0.01, -0.49).unwrap(), 5.0).is_some());
        assert!(m.key(1e300, 0.0).is_none());
        assert!(m.key(f64::NAN, 0.0).is_none());
        // Off: nothing is kept.
        let mut off = SwathMemory::new(0.0);
        off.add(0.0, 0.0, 1.0, 1.0, 0.0);
        assert!(off.is_empty() && !off.is_on());
    }
}

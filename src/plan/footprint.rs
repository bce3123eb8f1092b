//! Sidescan footprint of a transect on a grid: the cells whose centres lie in the two swath
//! rectangles (ground range `[min, max]` each side, along the whole transect). Cells in the
//! nadir gap (`|range| < min`) are not viewed.
//!
//! A footprint is stored as runs of consecutive cells in a row: each rectangle meets a row of
//! cell centres in one interval, so a footprint is at most two runs per row — compact enough
//! to precompute for tens of thousands of candidates on a 10⁶-cell map.

use crate::grid::Grid;

use super::transect::Transect;

/// Ground ranges the sidescan sees on each side of the track, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Swath {
    /// Nearest ground range seen, m (0 = from under the track).
    pub min: f64,
    /// Farthest ground range seen, m.
    pub max: f64,
}

/// Cells viewed once by one transect, as `(first flat index, count)` runs within rows.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Footprint {
    runs: Vec<(u32, u32)>,
}

/// Tolerance in cell widths for centres lying on a swath edge: they count as viewed.
const EPS: f64 = 1e-9;

/// Integer `i` range (inclusive, may be empty) where `lo ≤ a·x_i + b ≤ hi`, `x_i` the centre
/// of column `i`; `open` makes the bounds strict.
fn column_range(grid: &Grid, a: f64, b: f64, lo: f64, hi: f64, open: bool) -> (i64, i64) {
    let (nx, res) = (grid.nx as i64, grid.res);
    if a.abs() < 1e-12 {
        let inside = if open {
            b > lo && b < hi
        } else {
            b >= lo - EPS * res && b <= hi + EPS * res
        };
        return if inside { (0, nx - 1) } else { (0, -1) };
    }
    let (mut xa, mut xb) = ((lo - b) / a, (hi - b) / a);
    if xa > xb {
        std::mem::swap(&mut xa, &mut xb);
    }
    // Column coordinate of x: centre of column i is at f = i.
    let f = |x: f64| (x - grid.xmin) / res - 0.5;
    let (fa, fb) = (f(xa), f(xb));
    let (ia, ib) = if open {
        ((fa + EPS).floor() + 1.0, (fb - EPS).ceil() - 1.0)
    } else {
        ((fa - EPS).ceil(), (fb + EPS).floor())
    };
    let clamp = |v: f64| v.clamp(-1.0, nx as f64) as i64;
    (clamp(ia).max(0), clamp(ib).min(nx - 1))
}

fn intersect(a: (i64, i64), b: (i64, i64)) -> (i64, i64) {
    (a.0.max(b.0), a.1.min(b.1))
}

impl Footprint {
    /// The cells of `grid` that transect `t` views with `swath`.
    pub fn new(grid: &Grid, t: &Transect, swath: Swath) -> Self {
        let mut runs = Vec::new();
        let len = t.length();
        if len <= 0.0 || !len.is_finite() || grid.is_empty() {
            return Footprint { runs };
        }
        let [ux, uy] = t.along();
        let [sx, sy] = t.start;
        // Rows the outer rectangle can reach.
        let ys = [
            sy - swath.max * ux.abs(),
            sy + swath.max * ux.abs(),
            t.end[1] - swath.max * ux.abs(),
            t.end[1] + swath.max * ux.abs(),
        ];
        let ylo = ys.iter().cloned().fold(f64::INFINITY, f64::min);
        let yhi = ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let row = |y: f64| (y - grid.ymin) / grid.res - 0.5;
        let j0 = (row(ylo) - 1.0).floor().max(0.0) as usize;
        let j1 = ((row(yhi) + 1.0).ceil().max(-1.0) as i64).min(grid.ny as i64 - 1);
        for j in j0 as i64..=j1 {
            let y = grid.ymin + (j as f64 + 0.5) * grid.res;
            let dy = y - sy;
            // along = (x − sx)·ux + dy·uy ; range (left +) = −(x − sx)·uy + dy·ux
            let (at, bt) = (ux, dy * uy - sx * ux);
            let (ac, bc) = (-uy, dy * ux + sx * uy);
            let along = column_range(grid, at, bt, 0.0, len, false);
            let outer = intersect(
                along,
                column_range(grid, ac, bc, -swath.max, swath.max, false),
            );
            if outer.0 > outer.1 {
                continue;
            }
            let inner = if swath.min > 0.0 {
                intersect(
                    along,
                    column_range(grid, ac, bc, -swath.min, swath.min, true),
                )
            } else {
                (0, -1)
            };
            let base = j as usize * grid.nx;
            let mut push = |a: i64, b: i64| {
                if a <= b {
                    runs.push(((base + a as usize) as u32, (b - a + 1) as u32));
                }
            };
            if inner.0 > inner.1 || inner.1 < outer.0 || inner.0 > outer.1 {
                push(outer.0, outer.1);
            } else {
                push(outer.0, inner.0 - 1);
                push(inner.1 + 1, outer.1);
            }
        }
        Footprint { runs }
    }

    /// Number of cells viewed.
    pub fn len(&self) -> usize {
        self.runs.iter().map(|r| r.1 as usize).sum()
    }

    /// Whether no cell is viewed.
    pub fn is_empty(&self) -> bool {
        self.runs.is_empty()
    }

    /// The viewed cells as runs `(first row-major index, count)`.
    pub fn runs(&self) -> &[(u32, u32)] {
        &self.runs
    }

    /// Flat indices of the viewed cells, in increasing order.
    pub fn cells(&self) -> impl Iterator<Item = usize> + '_ {
        self.runs
            .iter()
            .flat_map(|&(s, n)| s as usize..(s + n) as usize)
    }

    /// ∑ of `values` over the footprint, summed in a fixed order (so the result is monotone
    /// in the values, which lazy greedy relies on).
    pub fn sum(&self, values: &[f64]) -> f64 {
        let mut s = 0.0;
        for &(a, n) in &self.runs {
            for v in &values[a as usize..(a + n) as usize] {
                s += v;
            }
        }
        s
    }
}

/// Whether one transect's swath covers the point (reference test, used by tests and docs).
pub fn covers(t: &Transect, swath: Swath, p: (f64, f64)) -> bool {
    let [ux, uy] = t.along();
    let (dx, dy) = (p.0 - t.start[0], p.1 - t.start[1]);
    let along = dx * ux + dy * uy;
    let range = (-dx * uy + dy * ux).abs();
    along >= 0.0 && along <= t.length() && range >= swath.min && range <= swath.max
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn grid() -> Grid {
        Grid::new(-3.3, 1.7, 96.7, 81.7, 1.3).unwrap()
    }

    #[test]
    fn nadir_gap_cells_are_not_viewed() {
        let g = Grid::new(0.0, 0.0, 100.0, 100.0, 1.0).unwrap();
        // Track north along x = 50: the nadir gap is |x − 50| < 4.
        let t = Transect::new([50.0, 10.0], [50.0, 90.0]);
        let fp = Footprint::new(
            &g,
            &t,
            Swath {
                min: 4.0,
                max: 20.0,
            },
        );
        let cells: std::collections::HashSet<usize> = fp.cells().collect();
        for j in 0..g.ny {
            for i in 0..g.nx {
                let (x, y) = g.centre(i, j);
                let want = (10.0..=90.0).contains(&y) && (4.0..=20.0).contains(&(x - 50.0).abs());
                assert_eq!(cells.contains(&g.index(i, j)), want, "cell {i},{j}");
            }
        }
        // 80 rows × (16 + 16) columns (46.5..=30.5 etc.): x ∈ [30.5, 45.5] ∪ [54.5, 69.5].
        assert_eq!(fp.len(), 80 * 32);
    }

    proptest! {
        #[test]
        fn runs_match_the_per_cell_definition(
            sx in -20.0f64..120.0, sy in -10.0f64..90.0,
            heading in 0.0f64..360.0, len in 1.0f64..80.0,
            min in 0.0f64..8.0, width in 0.5f64..30.0,
        ) {
            let g = grid();
            let (ux, uy) = super::super::transect::unit(heading);
            let t = Transect::new([sx, sy], [sx + ux * len, sy + uy * len]);
            let sw = Swath { min, max: min + width };
            let fp = Footprint::new(&g, &t, sw);
            let got: Vec<usize> = fp.cells().collect();
            let want: Vec<usize> = (0..g.len()).filter(|&k| covers(&t, sw, g.centre_of(k))).collect();
            prop_assert_eq!(got, want);
        }
    }
}

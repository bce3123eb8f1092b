//! Lakebeds as ground truth: analytic synthetic beds and gridded beds (ESRI ASCII), sampled
//! with bilinear interpolation. Used by the built-in example, the simulator and the tests.

use crate::grid::{AscGrid, Grid};

/// A lakebed: depth in metres (positive down) at any point of the local frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Lakebed {
    /// Constant depth.
    Flat {
        /// Depth, m.
        depth: f64,
    },
    /// A plane: `depth + gx·x + gy·y`.
    Slope {
        /// Depth at the origin, m.
        depth: f64,
        /// Depth gradient along x, m per m.
        gx: f64,
        /// Depth gradient along y, m per m.
        gy: f64,
    },
    /// A flat bed with a Gaussian mound rising `height` metres at `(cx, cy)`.
    Bump {
        /// Depth of the flat bed, m.
        depth: f64,
        /// Mound centre x, m.
        cx: f64,
        /// Mound centre y, m.
        cy: f64,
        /// Mound height above the bed, m.
        height: f64,
        /// Standard deviation of the Gaussian mound, m.
        sigma: f64,
    },
    /// A flat bed with a straight ridge along y at `x = cx`, `height` metres high.
    Ridge {
        /// Depth of the flat bed, m.
        depth: f64,
        /// Ridge line x, m.
        cx: f64,
        /// Ridge height above the bed, m.
        height: f64,
        /// Standard deviation of the ridge's Gaussian cross-section, m.
        width: f64,
    },
    /// Like the paper's site: 100 m × 50 m from the origin, about 10 m deep, a ridge rising
    /// ~4 m diagonally across and a valley ~3 m deep, on a gentle slope with small swell.
    PaperSite,
    /// A gridded bed (NODATA cells are off the map).
    Grid(AscGrid),
}

impl Lakebed {
    /// Names of the built-in beds, for command lines and scenario files.
    pub const BUILT_IN: [&'static str; 5] = ["flat", "slope", "bump", "ridge", "paper-site"];

    /// A built-in bed by name.
    pub fn built_in(name: &str) -> Option<Lakebed> {
        Some(match name {
            "flat" => Lakebed::Flat { depth: 10.0 },
            "slope" => Lakebed::Slope {
                depth: 8.0,
                gx: 0.04,
                gy: 0.02,
            },
            "bump" => Lakebed::Bump {
                depth: 10.0,
                cx: 50.0,
                cy: 25.0,
                height: 3.0,
                sigma: 8.0,
            },
            "ridge" => Lakebed::Ridge {
                depth: 10.0,
                cx: 50.0,
                height: 3.0,
                width: 6.0,
            },
            "paper-site" => Lakebed::PaperSite,
            _ => return None,
        })
    }

    /// Depth at `(x, y)`, or `None` off a gridded bed.
    pub fn depth(&self, x: f64, y: f64) -> Option<f64> {
        Some(match self {
            Lakebed::Flat { depth } => *depth,
            Lakebed::Slope { depth, gx, gy } => depth + gx * x + gy * y,
            Lakebed::Bump {
                depth,
                cx,
                cy,
                height,
                sigma,
            } => {
                let r2 = (x - cx).powi(2) + (y - cy).powi(2);
                depth - height * (-0.5 * r2 / sigma.powi(2)).exp()
            }
            Lakebed::Ridge {
                depth,
                cx,
                height,
                width,
            } => depth - height * (-0.5 * ((x - cx) / width).powi(2)).exp(),
            Lakebed::PaperSite => paper_site(x, y),
            Lakebed::Grid(g) => return bilinear(g, x, y),
        })
    }

    /// The bed sampled at the cell centres of `grid`.
    pub fn to_asc(&self, grid: Grid) -> AscGrid {
        let values = (0..grid.len())
            .map(|k| {
                let (x, y) = grid.centre_of(k);
                self.depth(x, y)
            })
            .collect();
        AscGrid { grid, values }
    }
}

fn paper_site(x: f64, y: f64) -> f64 {
    // Ridge running from (10, 5) towards (90, 45): distance from that line.
    let (dx, dy) = (80.0_f64, 40.0_f64);
    let len = (dx * dx + dy * dy).sqrt();
    let d_ridge = ((x - 10.0) * dy - (y - 5.0) * dx) / len;
    let ridge = 4.0 * (-0.5 * (d_ridge / 5.0).powi(2)).exp();
    let valley = 3.0 * (-0.5 * (((x - 70.0) / 9.0).powi(2) + ((y - 12.0) / 6.0).powi(2))).exp();
    let swell = 0.3 * (x / 7.0).sin() * (y / 5.0).cos();
    9.0 + 0.02 * x + 0.01 * y - ridge + valley + swell
}

fn bilinear(g: &AscGrid, x: f64, y: f64) -> Option<f64> {
    let gr = &g.grid;
    // Continuous index relative to cell centres, clamped to the outer half cell.
    let fx = ((x - gr.xmin) / gr.res - 0.5).clamp(0.0, (gr.nx - 1) as f64);
    let fy = ((y - gr.ymin) / gr.res - 0.5).clamp(0.0, (gr.ny - 1) as f64);
    if x < gr.xmin || y < gr.ymin || x > gr.xmax() || y > gr.ymax() {
        return None;
    }
    let (i0, j0) = (fx.floor() as usize, fy.floor() as usize);
    let (i1, j1) = ((i0 + 1).min(gr.nx - 1), (j0 + 1).min(gr.ny - 1));
    let (tx, ty) = (fx - i0 as f64, fy - j0 as f64);
    let v = |i, j| g.values[gr.index(i, j)];
    let (a, b, c, d) = (v(i0, j0)?, v(i1, j0)?, v(i0, j1)?, v(i1, j1)?);
    Some((a * (1.0 - tx) + b * tx) * (1.0 - ty) + (c * (1.0 - tx) + d * tx) * ty)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_ins_exist_and_paper_site_is_about_10_m() {
        for n in Lakebed::BUILT_IN {
            assert!(Lakebed::built_in(n).is_some(), "{n}");
        }
        let bed = Lakebed::PaperSite;
        let g = Grid::new(0.0, 0.0, 100.0, 50.0, 1.0).unwrap();
        let a = bed.to_asc(g);
        let v: Vec<f64> = a.values.iter().map(|v| v.unwrap()).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let (lo, hi) = v
            .iter()
            .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
        assert!((8.0..12.0).contains(&mean), "{mean}");
        assert!(hi - lo > 4.0, "relief {lo}..{hi}");
    }

    #[test]
    fn gridded_bed_interpolates_between_centres() {
        let g = Grid::new(0.0, 0.0, 2.0, 1.0, 1.0).unwrap();
        let asc = AscGrid {
            grid: g,
            values: vec![Some(10.0), Some(12.0)],
        };
        let bed = Lakebed::Grid(asc);
        assert_eq!(bed.depth(0.5, 0.5), Some(10.0));
        assert_eq!(bed.depth(1.0, 0.5), Some(11.0));
        assert_eq!(bed.depth(1.9, 0.9), Some(12.0));
        assert_eq!(bed.depth(3.0, 0.5), None);
    }
}

//! Regular grids in the local frame, the map CSV format and ESRI ASCII grids.
//!
//! Cells are indexed `(i, j)` with `i` along x (east) and `j` along y (north); values are
//! stored row-major by `j * nx + i`. Cell `(i, j)` has its centre at
//! `(xmin + (i + ½)·res, ymin + (j + ½)·res)`.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::csvtext::NumericCsv;
use crate::error::InputError;

/// The geometry of a regular grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// West edge of the grid (local x, m).
    pub xmin: f64,
    /// South edge of the grid (local y, m).
    pub ymin: f64,
    /// Side of a square cell, m.
    pub res: f64,
    /// Columns (cells along x).
    pub nx: usize,
    /// Rows (cells along y).
    pub ny: usize,
}

impl Grid {
    /// A grid covering `[xmin, xmax] × [ymin, ymax]` with square cells of `res` metres. A
    /// partial last column/row is kept, so the grid covers the whole box.
    pub fn new(xmin: f64, ymin: f64, xmax: f64, ymax: f64, res: f64) -> Result<Self, String> {
        if ![xmin, ymin, xmax, ymax, res].iter().all(|v| v.is_finite()) {
            return Err("bounds and resolution must be finite numbers".into());
        }
        if xmax <= xmin || ymax <= ymin {
            return Err(format!(
                "bounds {xmin},{ymin},{xmax},{ymax} are empty or inverted: need XMIN < XMAX and YMIN < YMAX"
            ));
        }
        if res <= 0.0 {
            return Err(format!("resolution {res} must be positive"));
        }
        let n = |span: f64| ((span / res) - 1e-9).ceil().max(1.0);
        let (nx, ny) = (n(xmax - xmin), n(ymax - ymin));
        if nx * ny > 2.0e8 {
            return Err(format!(
                "{nx} × {ny} cells is more than this tool handles (2·10⁸): use a coarser resolution"
            ));
        }
        Ok(Grid {
            xmin,
            ymin,
            res,
            nx: nx as usize,
            ny: ny as usize,
        })
    }

    /// The bounding box of `xy`, rounded out to whole cells of `res` metres (so every point
    /// lies inside a cell).
    pub fn covering(xy: impl IntoIterator<Item = (f64, f64)>, res: f64) -> Result<Self, String> {
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for (x, y) in xy {
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
        }
        let lo = |v: f64| (v / res).floor() * res;
        let hi = |v: f64| ((v / res).floor() + 1.0) * res;
        Grid::new(lo(x0), lo(y0), hi(x1), hi(y1), res)
    }

    /// Parse `XMIN,YMIN,XMAX,YMAX` bounds with a resolution.
    pub fn parse_bounds(bounds: &str, res: f64) -> Result<Self, String> {
        let v: Vec<f64> = bounds
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("bounds `{bounds}`: expected four numbers XMIN,YMIN,XMAX,YMAX"))?;
        if v.len() != 4 {
            return Err(format!(
                "bounds `{bounds}`: expected four numbers XMIN,YMIN,XMAX,YMAX"
            ));
        }
        Grid::new(v[0], v[1], v[2], v[3], res)
    }

    /// Number of cells, `nx × ny`.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether the grid has no cell.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// East edge (m): `xmin + nx·res`.
    pub fn xmax(&self) -> f64 {
        self.xmin + self.nx as f64 * self.res
    }

    /// North edge (m): `ymin + ny·res`.
    pub fn ymax(&self) -> f64 {
        self.ymin + self.ny as f64 * self.res
    }

    /// Area of one cell, m².
    pub fn cell_area(&self) -> f64 {
        self.res * self.res
    }

    /// Row-major index of cell `(i, j)` (column `i` from the west, row `j` from the south).
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.nx + i
    }

    /// Centre of cell `(i, j)`.
    pub fn centre(&self, i: usize, j: usize) -> (f64, f64) {
        (
            self.xmin + (i as f64 + 0.5) * self.res,
            self.ymin + (j as f64 + 0.5) * self.res,
        )
    }

    /// Centre of the cell with flat index `k`.
    pub fn centre_of(&self, k: usize) -> (f64, f64) {
        self.centre(k % self.nx, k / self.nx)
    }

    /// The cell containing `(x, y)`, if inside the grid.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let fi = ((x - self.xmin) / self.res).floor();
        let fj = ((y - self.ymin) / self.res).floor();
        if fi < 0.0 || fj < 0.0 || !fi.is_finite() || !fj.is_finite() {
            return None;
        }
        let (i, j) = (fi as usize, fj as usize);
        (i < self.nx && j < self.ny).then_some((i, j))
    }
}

/// Mean depth and latent variance on a grid: what `bathyplan map` writes and `plan` reads.
#[derive(Debug, Clone, PartialEq)]
pub struct GridMap {
    /// The cells.
    pub grid: Grid,
    /// Mean depth per cell, m positive down, row-major like [`Grid::index`].
    pub depth: Vec<f64>,
    /// Latent depth variance per cell, m², row-major like `depth`.
    pub variance: Vec<f64>,
}

impl GridMap {
    /// Total variance: ∑ variance × cell area (m⁴), the planner's objective.
    pub fn total_variance(&self) -> f64 {
        self.variance.iter().sum::<f64>() * self.grid.cell_area()
    }

    /// Write the map CSV: `x,y,depth,variance`, one row per cell centre, row-major.
    pub fn write_csv(&self, path: &Path) -> Result<(), InputError> {
        let f = std::fs::File::create(path).map_err(|e| InputError::io(path, e))?;
        let mut w = std::io::BufWriter::new(f);
        let io = |e| InputError::io(path, e);
        writeln!(w, "x,y,depth,variance").map_err(io)?;
        for k in 0..self.grid.len() {
            let (x, y) = self.grid.centre_of(k);
            writeln!(w, "{x},{y},{:.6},{:.6e}", self.depth[k], self.variance[k]).map_err(io)?;
        }
        w.flush().map_err(io)
    }

    /// Read a map CSV, recovering the grid from the cell centres. Every cell of the bounding
    /// grid must be present exactly once.
    pub fn read_csv(path: &Path) -> Result<Self, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, e))?;
        Self::parse_csv(&text, path)
    }

    pub(crate) fn parse_csv(text: &str, path: &Path) -> Result<Self, InputError> {
        let csv = NumericCsv::parse(text, path, "x,y,depth,variance")?;
        let [ix, iy, id, iv] = csv.require(["x", "y", "depth", "variance"])?;
        let mut rows = Vec::new();
        for row in csv.rows() {
            let v = row.get(iv, "variance")?;
            if v < 0.0 {
                return Err(row.error(format!("variance {v} is negative")));
            }
            let (x, y, d) = (row.get(ix, "x")?, row.get(iy, "y")?, row.get(id, "depth")?);
            rows.push((row.line, x, y, d, v));
        }
        if rows.is_empty() {
            return Err(InputError::invalid(path, "no cells after the header"));
        }
        let spacing = |vals: &mut Vec<f64>| -> Option<f64> {
            vals.sort_by(f64::total_cmp);
            vals.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
            vals.windows(2).map(|w| w[1] - w[0]).reduce(f64::min)
        };
        let mut xs: Vec<f64> = rows.iter().map(|r| r.1).collect();
        let mut ys: Vec<f64> = rows.iter().map(|r| r.2).collect();
        let res = match (spacing(&mut xs), spacing(&mut ys)) {
            (Some(a), Some(b)) => a.min(b),
            (Some(a), None) | (None, Some(a)) => a,
            (None, None) => {
                return Err(InputError::invalid(
                    path,
                    "a single cell: cannot infer the resolution",
                ))
            }
        };
        let (x0, y0) = (xs[0] - res / 2.0, ys[0] - res / 2.0);
        let nx = ((xs[xs.len() - 1] - xs[0]) / res).round() as usize + 1;
        let ny = ((ys[ys.len() - 1] - ys[0]) / res).round() as usize + 1;
        let grid = Grid {
            xmin: x0,
            ymin: y0,
            res,
            nx,
            ny,
        };
        let mut depth = vec![f64::NAN; grid.len()];
        let mut variance = vec![f64::NAN; grid.len()];
        for &(ln, x, y, d, v) in &rows {
            let fi = (x - x0) / res - 0.5;
            let fj = (y - y0) / res - 0.5;
            if (fi - fi.round()).abs() > 1e-3 || (fj - fj.round()).abs() > 1e-3 {
                return Err(InputError::parse(
                    path,
                    ln,
                    format!("({x}, {y}) is not on the {res} m grid of the other cells"),
                ));
            }
            let k = grid.index(fi.round() as usize, fj.round() as usize);
            if !variance[k].is_nan() {
                return Err(InputError::parse(
                    path,
                    ln,
                    format!("cell ({x}, {y}) appears twice"),
                ));
            }
            depth[k] = d;
            variance[k] = v;
        }
        if let Some(k) = variance.iter().position(|v| v.is_nan()) {
            let (x, y) = grid.centre_of(k);
            return Err(InputError::invalid(
                path,
                format!(
                    "the map is missing cells (first at x={x}, y={y}; {} of {} present): it must cover a full rectangle",
                    rows.len(),
                    grid.len()
                ),
            ));
        }
        Ok(GridMap {
            grid,
            depth,
            variance,
        })
    }
}

/// An ESRI ASCII grid (`.asc`): values in the local frame, `None` for NODATA.
#[derive(Debug, Clone, PartialEq)]
pub struct AscGrid {
    /// The cells.
    pub grid: Grid,
    /// Row-major from the south (`j = 0`), like [`Grid`], whatever the file's row order.
    pub values: Vec<Option<f64>>,
}

const NODATA: f64 = -9999.0;

impl AscGrid {
    /// Write the grid as ESRI ASCII (rows north to south, NODATA −9999).
    pub fn write(&self, path: &Path) -> Result<(), InputError> {
        let f = std::fs::File::create(path).map_err(|e| InputError::io(path, e))?;
        let mut w = std::io::BufWriter::new(f);
        let io = |e| InputError::io(path, e);
        let g = &self.grid;
        write!(
            w,
            "ncols {}\nnrows {}\nxllcorner {}\nyllcorner {}\ncellsize {}\nNODATA_value {}\n",
            g.nx, g.ny, g.xmin, g.ymin, g.res, NODATA
        )
        .map_err(io)?;
        // ESRI rows run from north to south.
        for j in (0..g.ny).rev() {
            let row: Vec<String> = (0..g.nx)
                .map(|i| match self.values[g.index(i, j)] {
                    Some(v) if v.is_finite() => format!("{v:.6}"),
                    _ => format!("{NODATA}"),
                })
                .collect();
            writeln!(w, "{}", row.join(" ")).map_err(io)?;
        }
        w.flush().map_err(io)
    }

    /// Read and parse an ESRI ASCII grid file.
    pub fn read(path: &Path) -> Result<Self, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, e))?;
        Self::parse(&text, path)
    }

    /// Parse ESRI ASCII grid text; `path` is used in messages.
    pub fn parse(text: &str, path: &Path) -> Result<Self, InputError> {
        let mut header = std::collections::HashMap::new();
        let mut lines = text.lines().enumerate().peekable();
        while let Some(&(ln, line)) = lines.peek() {
            let mut it = line.split_whitespace();
            let Some(key) = it.next() else {
                lines.next();
                continue;
            };
            if key.parse::<f64>().is_ok() || key.starts_with('-') {
                break;
            }
            let val = it.next().ok_or_else(|| {
                InputError::parse(path, ln + 1, format!("header `{key}` has no value"))
            })?;
            let v: f64 = val.parse().map_err(|_| {
                InputError::parse(
                    path,
                    ln + 1,
                    format!("header `{key}`: `{val}` is not a number"),
                )
            })?;
            header.insert(key.to_ascii_lowercase(), (ln + 1, v));
            lines.next();
        }
        let need = |k: &str| {
            header
                .get(k)
                .map(|h| h.1)
                .ok_or_else(|| InputError::invalid(path, format!("header is missing `{k}`")))
        };
        let ncols = need("ncols")?;
        let nrows = need("nrows")?;
        let cell = need("cellsize")?;
        if ncols < 1.0 || nrows < 1.0 || ncols.fract() != 0.0 || nrows.fract() != 0.0 || cell <= 0.0
        {
            return Err(InputError::invalid(
                path,
                "ncols/nrows must be positive integers and cellsize positive",
            ));
        }
        let (nx, ny) = (ncols as usize, nrows as usize);
        let (xll, yll) = match (header.get("xllcorner"), header.get("xllcenter")) {
            (Some(x), _) => (x.1, need("yllcorner")?),
            (None, Some(x)) => (x.1 - cell / 2.0, need("yllcenter")? - cell / 2.0),
            _ => return Err(InputError::invalid(path, "header is missing `xllcorner`")),
        };
        let nodata = header.get("nodata_value").map(|h| h.1);
        let grid = Grid {
            xmin: xll,
            ymin: yll,
            res: cell,
            nx,
            ny,
        };
        let mut values = vec![None; grid.len()];
        let mut n = 0usize;
        for (ln, line) in lines {
            for tok in line.split_whitespace() {
                let v: f64 = tok.parse().map_err(|_| {
                    InputError::parse(path, ln + 1, format!("`{tok}` is not a number"))
                })?;
                if n >= nx * ny {
                    return Err(InputError::parse(
                        path,
                        ln + 1,
                        format!("more than {} values", nx * ny),
                    ));
                }
                let (i, row) = (n % nx, n / nx);
                let j = ny - 1 - row;
                values[grid.index(i, j)] = (Some(v) != nodata && v.is_finite()).then_some(v);
                n += 1;
            }
        }
        if n != nx * ny {
            return Err(InputError::invalid(
                path,
                format!("expected {} values, found {n}", nx * ny),
            ));
        }
        Ok(AscGrid { grid, values })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_covers_bounds_with_centres() {
        let g = Grid::new(0.0, 0.0, 100.0, 50.0, 1.0).unwrap();
        assert_eq!((g.nx, g.ny, g.len()), (100, 50, 5000));
        assert_eq!(g.centre(0, 0), (0.5, 0.5));
        assert_eq!(g.cell_of(99.9, 49.9), Some((99, 49)));
        assert_eq!(g.cell_of(100.1, 1.0), None);
        assert!(Grid::new(0.0, 0.0, -1.0, 1.0, 1.0).is_err());
        assert!(Grid::new(0.0, 0.0, 1.0, 1.0, 0.0).is_err());
        assert!(Grid::parse_bounds("0,0,10", 1.0).is_err());
    }

    #[test]
    fn map_csv_round_trips_and_rejects_holes() {
        let grid = Grid::new(-5.0, 10.0, 5.0, 14.0, 2.0).unwrap();
        let m = GridMap {
            grid,
            depth: (0..grid.len()).map(|k| k as f64).collect(),
            variance: (0..grid.len()).map(|k| 0.1 * k as f64).collect(),
        };
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.csv");
        m.write_csv(&p).unwrap();
        let back = GridMap::read_csv(&p).unwrap();
        assert_eq!(back.grid, m.grid);
        for k in 0..grid.len() {
            assert!((back.variance[k] - m.variance[k]).abs() < 1e-9);
        }
        let text = std::fs::read_to_string(&p).unwrap();
        let holed: Vec<&str> = text
            .lines()
            .enumerate()
            .filter(|(i, _)| *i != 3)
            .map(|(_, l)| l)
            .collect();
        let e = GridMap::parse_csv(&holed.join("\n"), &p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing cells"), "{e}");
    }

    #[test]
    fn asc_round_trips_with_nodata_and_row_order() {
        let grid = Grid::new(100.0, 200.0, 103.0, 202.0, 1.0).unwrap();
        let mut values: Vec<Option<f64>> = (0..grid.len()).map(|k| Some(k as f64)).collect();
        values[4] = None;
        let a = AscGrid { grid, values };
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.asc");
        a.write(&p).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        // First data row is the northern one (j = 1): values 3, 4 (NODATA), 5.
        assert!(text
            .lines()
            .nth(6)
            .unwrap()
            .starts_with("3.000000 -9999 5.000000"));
        assert_eq!(AscGrid::read(&p).unwrap(), a);
        let e = AscGrid::parse(
            "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3\n",
            &p,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("expected 4 values"), "{e}");
    }
}

//! Depth points and the points CSV format (`x,y,depth` with optional `noise_var`, `t`).

use std::io::Write;
use std::path::Path;

use crate::csvtext::NumericCsv;
use crate::error::InputError;

/// One georeferenced depth observation in the local frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DepthPoint {
    /// East, metres from the survey origin.
    pub x: f64,
    /// North, metres from the survey origin.
    pub y: f64,
    /// Metres below the water surface, positive down.
    pub depth: f64,
    /// Observation noise variance in m², when the source knows it (reconstructed sonar points,
    /// bins); `None` means "use the model's learned noise".
    pub noise_var: Option<f64>,
    /// Time of the observation in seconds since the Unix epoch, when known.
    pub t: Option<f64>,
}

impl DepthPoint {
    /// Finite position and depth, and a noise variance (if any) finite and positive: a point
    /// the map can take in.
    pub fn is_usable(&self) -> bool {
        self.x.is_finite()
            && self.y.is_finite()
            && self.depth.is_finite()
            && self.noise_var.is_none_or(|v| v.is_finite() && v > 0.0)
    }

    /// A point with no per-point noise variance (the map's noise applies).
    pub fn new(x: f64, y: f64, depth: f64) -> Self {
        DepthPoint {
            x,
            y,
            depth,
            noise_var: None,
            t: None,
        }
    }
}

/// Read a points CSV. The header must name `x`, `y` and `depth` (any order); `noise_var` and
/// `t` are used when present, other columns are ignored. Every error names file and line.
pub fn read_points_csv(path: &Path) -> Result<Vec<DepthPoint>, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, e))?;
    parse_points_csv(&text, path)
}

/// Parse points CSV text; `path` is only used in error messages.
pub fn parse_points_csv(text: &str, path: &Path) -> Result<Vec<DepthPoint>, InputError> {
    let csv = NumericCsv::parse(text, path, "x,y,depth")?;
    let [ix, iy, id] = csv.require(["x", "y", "depth"])?;
    let inoise = csv.column("noise_var");
    let it = csv.column("t");
    let mut out = Vec::new();
    for row in csv.rows() {
        let mut p = DepthPoint::new(row.get(ix, "x")?, row.get(iy, "y")?, row.get(id, "depth")?);
        if let Some(i) = inoise {
            let v = row.get(i, "noise_var")?;
            if v <= 0.0 {
                return Err(row.error(format!("column `noise_var`: {v} must be positive")));
            }
            p.noise_var = Some(v);
        }
        if let Some(i) = it {
            p.t = Some(row.get(i, "t")?);
        }
        out.push(p);
    }
    if out.is_empty() {
        return Err(InputError::invalid(path, "no data rows after the header"));
    }
    Ok(out)
}

/// Write points as `x,y,depth,noise_var,t` (empty fields where unknown).
pub fn write_points_csv(path: &Path, points: &[DepthPoint]) -> Result<(), InputError> {
    let f = std::fs::File::create(path).map_err(|e| InputError::io(path, e))?;
    let mut w = std::io::BufWriter::new(f);
    let io = |e| InputError::io(path, e);
    writeln!(w, "x,y,depth,noise_var,t").map_err(io)?;
    for p in points {
        let nv = p.noise_var.map(|v| format!("{v:.6e}")).unwrap_or_default();
        let t = p.t.map(|v| format!("{v:.6}")).unwrap_or_default();
        writeln!(w, "{:.4},{:.4},{:.4},{},{}", p.x, p.y, p.depth, nv, t).map_err(io)?;
    }
    w.flush().map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<Vec<DepthPoint>, InputError> {
        parse_points_csv(s, Path::new("p.csv"))
    }

    #[test]
    fn reads_columns_in_any_order_and_optional_noise() {
        let p = parse("depth,x,y,noise_var,extra\n5,1,2,0.01,zz\n6,3,4,0.02,\n").unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!((p[1].x, p[1].y, p[1].depth), (3.0, 4.0, 6.0));
        assert_eq!(p[0].noise_var, Some(0.01));
    }

    #[test]
    fn errors_name_line_and_column() {
        let e = parse("x,y,depth\n1,2,3\n1,oops,3\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("p.csv:3") && e.contains("`y`"), "{e}");
        let e = parse("x,y,depth\n1,2,NaN\n").unwrap_err().to_string();
        assert!(e.contains("p.csv:2") && e.contains("not finite"), "{e}");
        assert!(parse("").unwrap_err().to_string().contains("empty"));
        assert!(parse("a,b\n1,2\n")
            .unwrap_err()
            .to_string()
            .contains("header"));
        assert!(parse("x,y,depth\n")
            .unwrap_err()
            .to_string()
            .contains("no data"));
        assert!(parse("x,y,depth\n1,2\n")
            .unwrap_err()
            .to_string()
            .contains("missing"));
    }

    #[test]
    fn write_then_read_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.csv");
        let pts = vec![DepthPoint {
            x: 1.5,
            y: -2.25,
            depth: 9.125,
            noise_var: Some(0.04),
            t: Some(1.7e9),
        }];
        write_points_csv(&path, &pts).unwrap();
        assert_eq!(read_points_csv(&path).unwrap(), pts);
    }
}

//! The operating area: a polygon the track must stay inside, minus no-go polygons the track
//! must not enter. Points on an edge count as inside the area and outside a no-go zone.

use crate::grid::Grid;

use super::transect::Transect;

/// A polygon: its vertices in the local frame (x east, y north, m).
pub type Polygon = Vec<[f64; 2]>;

/// Shoelace area, positive for counter-clockwise vertex order.
pub fn signed_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|i| {
            let (a, b) = (p[i], p[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        / 2.0
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Where {
    Inside,
    Boundary,
    Outside,
}

const TOL: f64 = 1e-7;

fn seg_dist(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let s = if l2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - s * dx).hypot(p[1] - a[1] - s * dy)
}

fn locate(p: [f64; 2], poly: &[[f64; 2]]) -> Where {
    let n = poly.len();
    let mut inside = false;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if seg_dist(p, a, b) <= TOL {
            return Where::Boundary;
        }
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x {
                inside = !inside;
            }
        }
    }
    if inside {
        Where::Inside
    } else {
        Where::Outside
    }
}

/// Parameters `s ∈ [0, 1]` along `t` where it meets an edge of `poly`, plus the ends, sorted.
/// Between consecutive ones the segment is entirely inside or entirely outside.
fn breakpoints(t: &Transect, poly: &[[f64; 2]]) -> Vec<f64> {
    let (p, q) = (t.start, t.end);
    let r = [q[0] - p[0], q[1] - p[1]];
    let mut out = vec![0.0, 1.0];
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let den = r[0] * e[1] - r[1] * e[0];
        let w = [a[0] - p[0], a[1] - p[1]];
        if den.abs() > 1e-15 {
            let s = (w[0] * e[1] - w[1] * e[0]) / den;
            let u = (w[0] * r[1] - w[1] * r[0]) / den;
            if (-1e-12..=1.0 + 1e-12).contains(&u) && (0.0..=1.0).contains(&s) {
                out.push(s);
            }
        }
        // Vertices on (or collinear edges along) the segment split it too.
        let l2 = r[0] * r[0] + r[1] * r[1];
        let s = (w[0] * r[0] + w[1] * r[1]) / l2;
        if (0.0..=1.0).contains(&s) && seg_dist(a, p, q) <= TOL {
            out.push(s);
        }
    }
    out.sort_by(f64::total_cmp);
    out.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    out
}

/// Classification of the segment's ends, breakpoints and piece midpoints against `poly`.
fn pieces(t: &Transect, poly: &[[f64; 2]]) -> Vec<Where> {
    let bp = breakpoints(t, poly);
    let at = |s: f64| {
        [
            t.start[0] + s * (t.end[0] - t.start[0]),
            t.start[1] + s * (t.end[1] - t.start[1]),
        ]
    };
    let mids: Vec<f64> = bp.windows(2).map(|w| (w[0] + w[1]) / 2.0).collect();
    bp.iter()
        .chain(&mids)
        .map(|&s| locate(at(s), poly))
        .collect()
}

/// Where dives may be flown.
#[derive(Debug, Clone, PartialEq)]
pub struct Area {
    /// The operating polygon the whole track must stay inside.
    pub outer: Polygon,
    /// No-go polygons the track must not enter or cross.
    pub no_go: Vec<Polygon>,
}

impl Area {
    /// The area from the config, or the map's rectangle when the config gives none.
    pub fn new(outer: &[[f64; 2]], no_go: &[Polygon], grid: &Grid) -> Self {
        let outer = if outer.is_empty() {
            vec![
                [grid.xmin, grid.ymin],
                [grid.xmax(), grid.ymin],
                [grid.xmax(), grid.ymax()],
                [grid.xmin, grid.ymax()],
            ]
        } else {
            outer.to_vec()
        };
        Area {
            outer,
            no_go: no_go.to_vec(),
        }
    }

    /// The whole track lies inside the operating area and outside every no-go zone.
    pub fn allows(&self, t: &Transect) -> bool {
        pieces(t, &self.outer)
            .into_iter()
            .all(|w| w != Where::Outside)
            && self
                .no_go
                .iter()
                .all(|z| pieces(t, z).into_iter().all(|w| w != Where::Inside))
    }

    /// Bounding box `(xmin, ymin, xmax, ymax)` of the operating polygon.
    pub fn bbox(&self) -> (f64, f64, f64, f64) {
        self.outer.iter().fold(
            (
                f64::INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::NEG_INFINITY,
            ),
            |b, p| (b.0.min(p[0]), b.1.min(p[1]), b.2.max(p[0]), b.3.max(p[1])),
        )
    }

    /// Centroid of the operating polygon.
    pub fn centroid(&self) -> [f64; 2] {
        let p = &self.outer;
        let a = signed_area(p);
        let n = p.len();
        let (mut cx, mut cy) = (0.0, 0.0);
        for i in 0..n {
            let (u, v) = (p[i], p[(i + 1) % n]);
            let c = u[0] * v[1] - v[0] * u[1];
            cx += (u[0] + v[0]) * c;
            cy += (u[1] + v[1]) * c;
        }
        [cx / (6.0 * a), cy / (6.0 * a)]
    }

    /// Extent `(lo, hi)` of the operating polygon projected on the unit vector `d`.
    pub fn extent(&self, d: [f64; 2]) -> (f64, f64) {
        self.outer
            .iter()
            .map(|p| p[0] * d[0] + p[1] * d[1])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l_shape() -> Area {
        // An L: the square [0,100]² minus [50,100]×[50,100], with a no-go box in the corner.
        Area {
            outer: vec![
                [0.0, 0.0],
                [100.0, 0.0],
                [100.0, 50.0],
                [50.0, 50.0],
                [50.0, 100.0],
                [0.0, 100.0],
            ],
            no_go: vec![vec![[10.0, 10.0], [20.0, 10.0], [20.0, 20.0], [10.0, 20.0]]],
        }
    }

    #[test]
    fn segments_are_classified_against_area_and_no_go() {
        let a = l_shape();
        let t = |x0, y0, x1, y1| Transect::new([x0, y0], [x1, y1]);
        assert!(a.allows(&t(30.0, 30.0, 40.0, 90.0)));
        // Both ends inside, the middle cuts across the missing quadrant.
        assert!(!a.allows(&t(90.0, 30.0, 30.0, 90.0)));
        // Along the outer boundary is allowed; starting outside is not.
        assert!(a.allows(&t(0.0, 0.0, 100.0, 0.0)));
        assert!(!a.allows(&t(-1.0, 5.0, 30.0, 5.0)));
        // Through the no-go box, ends outside it.
        assert!(!a.allows(&t(5.0, 15.0, 30.0, 15.0)));
        // Touching the no-go edge is fine.
        assert!(a.allows(&t(5.0, 20.0, 30.0, 20.0)));
        // Through a reflex vertex exactly: stays on the boundary, allowed.
        assert!(a.allows(&t(50.0, 60.0, 50.0, 40.0)));
        assert!((signed_area(&a.outer) - 7500.0).abs() < 1e-9);
    }
}

//! A straight transect in the local frame and the moves refinement applies to it.

use super::file::Dive;

/// A straight transect from `start` to `end` (local metres, x east, y north).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transect {
    /// Start point `[x, y]`, local m.
    pub start: [f64; 2],
    /// End point `[x, y]`, local m.
    pub end: [f64; 2],
}

impl Transect {
    /// A transect from `start` to `end`.
    pub fn new(start: [f64; 2], end: [f64; 2]) -> Self {
        Transect { start, end }
    }

    /// A transect of `length` centred on `centre` with `heading` in degrees clockwise from
    /// north.
    pub fn from_centre(centre: [f64; 2], heading_deg: f64, length: f64) -> Self {
        let (ux, uy) = unit(heading_deg);
        let h = length / 2.0;
        Transect {
            start: [centre[0] - ux * h, centre[1] - uy * h],
            end: [centre[0] + ux * h, centre[1] + uy * h],
        }
    }

    /// Length, m.
    pub fn length(&self) -> f64 {
        (self.end[0] - self.start[0]).hypot(self.end[1] - self.start[1])
    }

    /// Midpoint `[x, y]`, m.
    pub fn centre(&self) -> [f64; 2] {
        [
            (self.start[0] + self.end[0]) / 2.0,
            (self.start[1] + self.end[1]) / 2.0,
        ]
    }

    /// Heading from `start` to `end`, degrees clockwise from north in [0, 360).
    pub fn heading_deg(&self) -> f64 {
        let dx = self.end[0] - self.start[0];
        let dy = self.end[1] - self.start[1];
        crate::geo::wrap_heading(dx.atan2(dy).to_degrees())
    }

    /// Unit vector along track.
    pub fn along(&self) -> [f64; 2] {
        let l = self.length();
        [
            (self.end[0] - self.start[0]) / l,
            (self.end[1] - self.start[1]) / l,
        ]
    }

    /// Unit vector to the left of the track (port side).
    pub fn left(&self) -> [f64; 2] {
        let u = self.along();
        [-u[1], u[0]]
    }

    /// The same line flown the other way.
    pub fn reversed(&self) -> Self {
        Transect {
            start: self.end,
            end: self.start,
        }
    }

    /// Shift by `across` metres to the left and `along` metres forward.
    pub fn shifted(&self, across: f64, along: f64) -> Self {
        let (u, v) = (self.along(), self.left());
        let d = [u[0] * along + v[0] * across, u[1] * along + v[1] * across];
        Transect {
            start: [self.start[0] + d[0], self.start[1] + d[1]],
            end: [self.end[0] + d[0], self.end[1] + d[1]],
        }
    }

    /// Rotate about the centre by `deg` degrees clockwise.
    pub fn rotated(&self, deg: f64) -> Self {
        Transect::from_centre(self.centre(), self.heading_deg() + deg, self.length())
    }

    /// Same transect flown either way, within `tol` metres.
    pub fn same_line(&self, other: &Transect, tol: f64) -> bool {
        let d = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
        (d(self.start, other.start) <= tol && d(self.end, other.end) <= tol)
            || (d(self.start, other.end) <= tol && d(self.end, other.start) <= tol)
    }

    pub(crate) fn to_dive(self) -> Dive {
        Dive::new(self.start, self.end)
    }

    /// The transect a dive flies.
    pub fn from_dive(d: &Dive) -> Self {
        Transect::new(d.start, d.end)
    }
}

/// Unit vector (east, north) of a heading in degrees clockwise from north.
pub fn unit(heading_deg: f64) -> (f64, f64) {
    let r = heading_deg.to_radians();
    (r.sin(), r.cos())
}

/// Euclidean distance between two points, m.
pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moves_keep_length_and_do_what_they_say() {
        let t = Transect::new([0.0, 0.0], [0.0, 10.0]); // heading north
        assert!((t.heading_deg() - 0.0).abs() < 1e-12);
        let s = t.shifted(2.0, 1.0); // left of north is west
        assert!(dist(s.start, [-2.0, 1.0]) < 1e-12 && dist(s.end, [-2.0, 11.0]) < 1e-12);
        let r = t.rotated(90.0);
        assert!((r.heading_deg() - 90.0).abs() < 1e-9);
        assert!(dist(r.centre(), t.centre()) < 1e-12 && (r.length() - 10.0).abs() < 1e-12);
        assert!(t.same_line(&t.reversed(), 1e-9) && !t.same_line(&s, 1e-9));
    }
}

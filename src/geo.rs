//! WGS84 latitude/longitude ⇄ local ENU metres on the tangent plane at a survey origin.
//!
//! Forward is exact (geodetic → ECEF → ENU, points on the ellipsoid surface); the inverse
//! solves the forward map by Newton's method, so a round trip is exact to well under a
//! millimetre over tens of kilometres.

use serde::{Deserialize, Serialize};

const A: f64 = 6_378_137.0;
const F: f64 = 1.0 / 298.257_223_563;
const E2: f64 = F * (2.0 - F);

/// A WGS84 position in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LatLon {
    /// Latitude, degrees north.
    pub lat: f64,
    /// Longitude, degrees east.
    pub lon: f64,
}

impl LatLon {
    /// A position from latitude and longitude in degrees (unchecked).
    pub fn new(lat: f64, lon: f64) -> Self {
        LatLon { lat, lon }
    }

    /// Parse `LAT,LON` in decimal degrees, checking the ranges.
    pub fn parse(s: &str) -> Result<Self, String> {
        let (a, b) = s
            .split_once(',')
            .ok_or_else(|| format!("`{s}`: expected LAT,LON in decimal degrees"))?;
        let lat: f64 = a
            .trim()
            .parse()
            .map_err(|_| format!("`{s}`: latitude `{}` is not a number", a.trim()))?;
        let lon: f64 = b
            .trim()
            .parse()
            .map_err(|_| format!("`{s}`: longitude `{}` is not a number", b.trim()))?;
        if !(-90.0..=90.0).contains(&lat) || !(-180.0..=180.0).contains(&lon) {
            return Err(format!(
                "`{s}`: latitude must be in [-90, 90] and longitude in [-180, 180]"
            ));
        }
        Ok(LatLon { lat, lon })
    }

    /// Degrees ×1e7, as MAVLink's `*_INT` fields carry them.
    pub fn to_deg_e7(self) -> (i32, i32) {
        (
            (self.lat * 1e7).round() as i32,
            (self.lon * 1e7).round() as i32,
        )
    }

    pub(crate) fn from_deg_e7(lat: i32, lon: i32) -> Self {
        LatLon {
            lat: lat as f64 * 1e-7,
            lon: lon as f64 * 1e-7,
        }
    }
}

fn ecef(p: LatLon) -> [f64; 3] {
    let (lat, lon) = (p.lat.to_radians(), p.lon.to_radians());
    let n = A / (1.0 - E2 * lat.sin().powi(2)).sqrt();
    [
        n * lat.cos() * lon.cos(),
        n * lat.cos() * lon.sin(),
        n * (1.0 - E2) * lat.sin(),
    ]
}

/// The local East-North-Up frame at a survey origin (x east, y north, metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalFrame {
    origin: LatLon,
    origin_ecef: [f64; 3],
    /// Meridian radius of curvature at the origin, for the Newton step of the inverse.
    m: f64,
    /// Prime-vertical radius times cos(lat0).
    n_cos: f64,
}

impl LocalFrame {
    /// The local frame whose (0, 0) is `origin`.
    pub fn new(origin: LatLon) -> Self {
        let lat = origin.lat.to_radians();
        let s2 = 1.0 - E2 * lat.sin().powi(2);
        LocalFrame {
            origin,
            origin_ecef: ecef(origin),
            m: A * (1.0 - E2) / s2.powf(1.5),
            n_cos: A / s2.sqrt() * lat.cos(),
        }
    }

    /// The origin, (0, 0) of the frame.
    pub fn origin(&self) -> LatLon {
        self.origin
    }

    /// WGS84 → local (east, north) metres.
    pub fn to_local(&self, p: LatLon) -> (f64, f64) {
        let q = ecef(p);
        let d = [
            q[0] - self.origin_ecef[0],
            q[1] - self.origin_ecef[1],
            q[2] - self.origin_ecef[2],
        ];
        let (lat0, lon0) = (self.origin.lat.to_radians(), self.origin.lon.to_radians());
        let e = -lon0.sin() * d[0] + lon0.cos() * d[1];
        let n =
            -lat0.sin() * lon0.cos() * d[0] - lat0.sin() * lon0.sin() * d[1] + lat0.cos() * d[2];
        (e, n)
    }

    /// Local (east, north) metres → WGS84 (on the ellipsoid surface).
    pub fn to_wgs84(&self, x: f64, y: f64) -> LatLon {
        let mut p = LatLon {
            lat: self.origin.lat + (y / self.m).to_degrees(),
            lon: self.origin.lon + (x / self.n_cos.max(1e-9)).to_degrees(),
        };
        for _ in 0..6 {
            let (e, n) = self.to_local(p);
            let (de, dn) = (x - e, y - n);
            p.lat += (dn / self.m).to_degrees();
            p.lon += (de / (A * p.lat.to_radians().cos()).max(1e-9)).to_degrees();
            if de.abs() < 1e-7 && dn.abs() < 1e-7 {
                break;
            }
        }
        p
    }
}

/// Normalise a heading in degrees to `[0, 360)`.
pub fn wrap_heading(deg: f64) -> f64 {
    let h = deg.rem_euclid(360.0);
    if h >= 360.0 {
        0.0
    } else {
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn origin_maps_to_zero_and_back() {
        let f = LocalFrame::new(LatLon::new(45.5, -73.6));
        let (x, y) = f.to_local(LatLon::new(45.5, -73.6));
        assert!(x.abs() < 1e-9 && y.abs() < 1e-9);
    }

    #[test]
    fn one_arc_minute_of_latitude_is_about_1852_m() {
        let f = LocalFrame::new(LatLon::new(45.0, 10.0));
        let (x, y) = f.to_local(LatLon::new(45.0 + 1.0 / 60.0, 10.0));
        assert!(x.abs() < 1e-6);
        // Meridian arc for 1' at 45°: 1852.2 m (WGS84).
        assert!((y - 1852.25).abs() < 0.5, "{y}");
    }

    #[test]
    fn round_trip_is_submillimetre_over_20_km() {
        let f = LocalFrame::new(LatLon::new(-33.9, 151.2));
        for &(x, y) in &[
            (0.0, 0.0),
            (1000.0, -250.0),
            (-20_000.0, 15_000.0),
            (5.5, 20_000.0),
        ] {
            let p = f.to_wgs84(x, y);
            let (x2, y2) = f.to_local(p);
            assert!(
                (x - x2).abs() < 1e-3 && (y - y2).abs() < 1e-3,
                "{x},{y} -> {x2},{y2}"
            );
        }
    }

    #[test]
    fn parse_rejects_bad_input() {
        assert!(LatLon::parse("45.1,-73.2").is_ok());
        assert!(LatLon::parse("45.1").is_err());
        assert!(LatLon::parse("north,-73.2").is_err());
        assert!(LatLon::parse("95,0").is_err());
    }

    #[test]
    fn heading_wraps() {
        assert_eq!(wrap_heading(-10.0), 350.0);
        assert_eq!(wrap_heading(720.0), 0.0);
    }
}

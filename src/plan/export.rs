//! Plans an operator can open before the vehicle flies them: a QGroundControl `.plan`
//! (JSON), a QGC WPL 110 waypoint file and GeoJSON of the dives and their swaths.
//!
//! Each dive becomes a waypoint at its start and one at its end, both at `-depth` metres in
//! `MAV_FRAME_GLOBAL_RELATIVE_ALT` (3), which is how ArduSub takes depth (z ≤ 0); a
//! waypoint at the surface (z = 0) above the end marks the surfacing between dives. The
//! home position is the first dive's start at the surface. All need the survey origin.

use serde_json::{json, Value};

use crate::geo::LocalFrame;

use super::footprint::Swath;
use super::transect::Transect;
use super::PlanFile;

/// MAV_CMD_NAV_WAYPOINT.
const NAV_WAYPOINT: u16 = 16;
/// MAV_FRAME_GLOBAL_RELATIVE_ALT.
const FRAME_REL_ALT: u8 = 3;

/// One mission waypoint: latitude, longitude (degrees), altitude (m, negative = depth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// Latitude, degrees.
    pub lat: f64,
    /// Longitude, degrees.
    pub lon: f64,
    /// Altitude, m (negative = depth).
    pub alt: f64,
}

/// The waypoints of a plan in flight order (home not included).
pub fn waypoints(plan: &PlanFile, frame: &LocalFrame, depth: f64) -> Vec<Waypoint> {
    let mut out = Vec::new();
    for d in &plan.dives {
        let s = frame.to_wgs84(d.start[0], d.start[1]);
        let e = frame.to_wgs84(d.end[0], d.end[1]);
        out.push(Waypoint {
            lat: s.lat,
            lon: s.lon,
            alt: -depth,
        });
        out.push(Waypoint {
            lat: e.lat,
            lon: e.lon,
            alt: -depth,
        });
        out.push(Waypoint {
            lat: e.lat,
            lon: e.lon,
            alt: 0.0,
        });
    }
    out
}

fn home(plan: &PlanFile, frame: &LocalFrame) -> (f64, f64) {
    let p = plan.dives.first().map_or([0.0, 0.0], |d| d.start);
    let h = frame.to_wgs84(p[0], p[1]);
    (h.lat, h.lon)
}

/// QGroundControl `.plan` JSON (ArduPilot firmware, submarine vehicle).
pub fn qgc_plan(plan: &PlanFile, frame: &LocalFrame, depth: f64, speed: f64) -> Value {
    let items: Vec<Value> = waypoints(plan, frame, depth)
        .iter()
        .enumerate()
        .map(|(k, w)| {
            json!({
                "type": "SimpleItem",
                "autoContinue": true,
                "command": NAV_WAYPOINT,
                "doJumpId": k + 1,
                "frame": FRAME_REL_ALT,
                "params": [0, 0, 0, null, w.lat, w.lon, w.alt],
                "Altitude": w.alt,
                "AMSLAltAboveTerrain": null,
                "AltitudeMode": 1,
            })
        })
        .collect();
    let (hl, ho) = home(plan, frame);
    json!({
        "fileType": "Plan",
        "version": 1,
        "groundStation": "bathyplan",
        "geoFence": { "circles": [], "polygons": [], "version": 2 },
        "rallyPoints": { "points": [], "version": 2 },
        "mission": {
            "version": 2,
            "firmwareType": 3,
            "vehicleType": 12,
            "cruiseSpeed": speed,
            "hoverSpeed": speed,
            "globalPlanAltitudeMode": 1,
            "plannedHomePosition": [hl, ho, 0],
            "items": items,
        }
    })
}

/// One row of a QGC WPL 110 file (frame and command as MAVLink numbers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WplRow {
    /// Sequence number, from 0.
    pub seq: u32,
    /// The current item (the first row).
    pub current: bool,
    /// MAVLink frame number.
    pub frame: u32,
    /// MAVLink command number.
    pub command: u32,
    /// Command parameters 1–4.
    pub params: [f32; 4],
    /// Degrees.
    pub lat: f64,
    /// Degrees.
    pub lon: f64,
    /// Metres in the row's frame (negative = depth in the relative-altitude frame).
    pub alt: f32,
}

/// QGC WPL 110 text: `QGC WPL 110`, then per row tab-separated
/// `seq current frame command p1 p2 p3 p4 lat lon alt autocontinue`. The one WPL writer:
/// the plan's `--wpl` export and `upload --save-wpl` both write with it.
pub fn qgc_wpl(rows: &[WplRow]) -> String {
    let mut s = String::from("QGC WPL 110\n");
    for r in rows {
        let [p1, p2, p3, p4] = r.params;
        s += &format!(
            "{}\t{}\t{}\t{}\t{p1}\t{p2}\t{p3}\t{p4}\t{:.8}\t{:.8}\t{}\t1\n",
            r.seq,
            u8::from(r.current),
            r.frame,
            r.command,
            r.lat,
            r.lon,
            r.alt
        );
    }
    s
}

/// The plan's waypoints as QGC WPL 110 text: home (the first dive's start, at the surface)
/// at row 0, then [`waypoints`].
pub fn wpl(plan: &PlanFile, frame: &LocalFrame, depth: f64) -> String {
    let (hl, ho) = home(plan, frame);
    let row = |seq: usize, frame: u8, lat: f64, lon: f64, alt: f64| WplRow {
        seq: seq as u32,
        current: seq == 0,
        frame: u32::from(frame),
        command: u32::from(NAV_WAYPOINT),
        params: [0.0; 4],
        lat,
        lon,
        alt: alt as f32,
    };
    let mut rows = vec![row(0, 0, hl, ho, 0.0)];
    for (k, w) in waypoints(plan, frame, depth).iter().enumerate() {
        rows.push(row(k + 1, FRAME_REL_ALT, w.lat, w.lon, w.alt));
    }
    qgc_wpl(&rows)
}

/// GeoJSON (RFC 7946, `[lon, lat]`): one LineString per dive and one Polygon per swath side,
/// with properties `kind`, `dive` (flight order from 0), `side`, and local coordinates.
pub fn geojson(plan: &PlanFile, frame: &LocalFrame, swath: Swath) -> Value {
    let ll = |p: [f64; 2]| {
        let g = frame.to_wgs84(p[0], p[1]);
        json!([g.lon, g.lat])
    };
    let mut features = Vec::new();
    for (k, d) in plan.dives.iter().enumerate() {
        let t = Transect::from_dive(d);
        features.push(json!({
            "type": "Feature",
            "properties": {
                "kind": "dive",
                "dive": k,
                "heading_deg": t.heading_deg(),
                "length_m": t.length(),
                "start_local": d.start,
                "end_local": d.end,
            },
            "geometry": { "type": "LineString", "coordinates": [ll(d.start), ll(d.end)] },
        }));
        let v = t.left();
        for (side, sign) in [("port", 1.0), ("starboard", -1.0)] {
            let off = |p: [f64; 2], r: f64| [p[0] + sign * r * v[0], p[1] + sign * r * v[1]];
            let mut ring = vec![
                off(d.start, swath.min),
                off(d.end, swath.min),
                off(d.end, swath.max),
                off(d.start, swath.max),
            ];
            // RFC 7946: exterior rings counter-clockwise.
            if super::area::signed_area(&ring) < 0.0 {
                ring.reverse();
            }
            ring.push(ring[0]);
            let coords: Vec<Value> = ring.into_iter().map(ll).collect();
            features.push(json!({
                "type": "Feature",
                "properties": { "kind": "swath", "dive": k, "side": side },
                "geometry": { "type": "Polygon", "coordinates": [coords] },
            }));
        }
    }
    json!({ "type": "FeatureCollection", "features": features })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geo::LatLon;
    use crate::plan::Dive;

    fn plan() -> (PlanFile, LocalFrame) {
        let p = PlanFile::new(vec![
            Dive::new([0.0, 0.0], [100.0, 0.0]),
            Dive::new([100.0, 40.0], [0.0, 40.0]),
        ]);
        (p, LocalFrame::new(LatLon::new(45.0, -73.0)))
    }

    #[test]
    fn qgc_plan_has_the_documented_shape() {
        let (p, f) = plan();
        let v = qgc_plan(&p, &f, 3.0, 1.5);
        assert_eq!(v["fileType"], "Plan");
        let items = v["mission"]["items"].as_array().unwrap();
        assert_eq!(items.len(), 6);
        for (k, it) in items.iter().enumerate() {
            assert_eq!(it["type"], "SimpleItem");
            assert_eq!(it["command"], 16);
            assert_eq!(it["doJumpId"], k + 1);
            assert_eq!(it["params"].as_array().unwrap().len(), 7);
        }
        // The second item is the first dive's end, 100 m east at 3 m depth.
        let (lat, lon) = (
            items[1]["params"][4].as_f64().unwrap(),
            items[1]["params"][5].as_f64().unwrap(),
        );
        let (x, y) = f.to_local(LatLon::new(lat, lon));
        assert!((x - 100.0).abs() < 1e-3 && y.abs() < 1e-3);
        assert_eq!(items[1]["params"][6], -3.0);
        assert_eq!(items[2]["params"][6], 0.0);
    }

    #[test]
    fn wpl_lines_have_twelve_tab_fields() {
        let (p, f) = plan();
        let text = wpl(&p, &f, 2.0);
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("QGC WPL 110"));
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split('\t').collect()).collect();
        assert_eq!(rows.len(), 7);
        for (k, r) in rows.iter().enumerate() {
            assert_eq!(r.len(), 12);
            assert_eq!(r[0], k.to_string());
            assert_eq!(r[1], if k == 0 { "1" } else { "0" });
            assert!(r[8].parse::<f64>().is_ok() && r[9].parse::<f64>().is_ok());
        }
    }

    #[test]
    fn geojson_rings_are_closed_and_counter_clockwise() {
        let (p, f) = plan();
        let v = geojson(
            &p,
            &f,
            Swath {
                min: 3.0,
                max: 20.0,
            },
        );
        let feats = v["features"].as_array().unwrap();
        assert_eq!(feats.len(), 6);
        for ft in feats.iter().filter(|f| f["properties"]["kind"] == "swath") {
            let ring: Vec<[f64; 2]> = ft["geometry"]["coordinates"][0]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| [c[0].as_f64().unwrap(), c[1].as_f64().unwrap()])
                .collect();
            assert_eq!(ring.len(), 5);
            assert_eq!(ring[0], ring[4]);
            assert!(crate::plan::area::signed_area(&ring[..4]) > 0.0);
        }
    }
}

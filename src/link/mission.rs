//! Dives → MAVLink mission items: optional home at seq 0 (ArduPilot style), then per dive
//! its start and end waypoints at depth (or altitude above the bed) and a surface point at
//! its end, at a small depth (never z = 0, which ArduSub reads as "keep the altitude"), where
//! the vehicle takes a GPS fix and the planner re-plans.

use crate::geo::{LatLon, LocalFrame};
use crate::plan::export::{qgc_wpl, WplRow};
use crate::plan::PlanFile;

use super::dialect::{float_frame, MavCmd, MavFrame, MavMissionType, MISSION_ITEM_INT_DATA};

/// How transects are flown vertically.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Vertical {
    /// Metres below the surface: `MAV_FRAME_GLOBAL_RELATIVE_ALT_INT`, z = −depth.
    Depth(f64),
    /// Metres above the bed: `MAV_FRAME_GLOBAL_TERRAIN_ALT_INT`, z = altitude.
    Altitude(f64),
}

/// How a plan becomes mission items.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionOptions {
    /// Fly at a depth or an altitude above the bed.
    pub vertical: Vertical,
    /// Item 0 is home (the survey origin at the surface); waypoints start at seq 1.
    pub home_item: bool,
    /// Waypoint acceptance radius (param2), m.
    pub acceptance_radius: f64,
    /// Depth of the surface point after each dive, m (> 0: ArduSub reads z = 0 as "keep the
    /// current altitude" and would never come up).
    pub surface_depth: f64,
}

impl MissionOptions {
    /// The `[link]` settings (home item, acceptance radius, surface depth) with `vertical`.
    pub fn from_link(cfg: &super::LinkConfig, vertical: Vertical) -> Self {
        MissionOptions {
            vertical,
            home_item: cfg.home_item,
            acceptance_radius: cfg.acceptance_radius_m,
            surface_depth: cfg.surface_depth_m,
        }
    }
}

/// One mission item as we upload it (the fields the vehicle must keep).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionItem {
    /// Sequence number in the mission.
    pub seq: u16,
    /// MAVLink frame of `x`, `y`, `z`.
    pub frame: MavFrame,
    /// MAVLink command.
    pub command: MavCmd,
    /// Command parameters 1–4.
    pub params: [f32; 4],
    /// Latitude, longitude in degE7.
    pub x: i32,
    /// Longitude in degE7.
    pub y: i32,
    /// Vertical coordinate in `frame`'s sense (−depth or altitude), m.
    pub z: f32,
}

impl MissionItem {
    pub(crate) fn to_message(
        self,
        target_system: u8,
        target_component: u8,
    ) -> MISSION_ITEM_INT_DATA {
        MISSION_ITEM_INT_DATA {
            param1: self.params[0],
            param2: self.params[1],
            param3: self.params[2],
            param4: self.params[3],
            x: self.x,
            y: self.y,
            z: self.z,
            seq: self.seq,
            command: self.command,
            target_system,
            target_component,
            frame: self.frame,
            current: 0,
            autocontinue: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        }
    }

    /// Whether a read-back item is what we uploaded. Autopilots may re-express a frame
    /// without its `_INT` suffix and store altitude in centimetres, so frames compare by
    /// meaning and z to 1 cm; params are not compared (ArduPilot rewrites unused ones).
    pub fn matches(&self, got: &MISSION_ITEM_INT_DATA) -> Result<(), String> {
        let what = if got.command != self.command {
            format!("command {:?}, expected {:?}", got.command, self.command)
        } else if frame_class(got.frame) != frame_class(self.frame) {
            format!("frame {:?}, expected {:?}", got.frame, self.frame)
        } else if (got.x, got.y) != (self.x, self.y) {
            format!(
                "position {},{} degE7, expected {},{}",
                got.x, got.y, self.x, self.y
            )
        } else if (got.z - self.z).abs() > 0.011 {
            format!("z {}, expected {}", got.z, self.z)
        } else {
            return Ok(());
        };
        Err(format!("item {}: {what}", self.seq))
    }
}

#[allow(deprecated)]
fn frame_class(f: MavFrame) -> u8 {
    use MavFrame::*;
    match f {
        MAV_FRAME_GLOBAL | MAV_FRAME_GLOBAL_INT => 0,
        MAV_FRAME_GLOBAL_RELATIVE_ALT | MAV_FRAME_GLOBAL_RELATIVE_ALT_INT => 3,
        MAV_FRAME_GLOBAL_TERRAIN_ALT | MAV_FRAME_GLOBAL_TERRAIN_ALT_INT => 10,
        other => 100 + other as u8,
    }
}

/// A plan as mission items, with where each dive ends.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    /// The items, in seq order.
    pub items: Vec<MissionItem>,
    /// Seq of each dive's surface point, in dive order.
    pub surface_seq: Vec<u16>,
}

impl Mission {
    /// Which dive (0-based) ends at `seq`, if any.
    pub fn dive_ending_at(&self, seq: u16) -> Option<usize> {
        self.surface_seq.iter().position(|&s| s == seq)
    }

    /// The mission as a QGC WPL 110 file (QGroundControl, Mission Planner, MAVProxy open it):
    /// tab-separated `seq current frame command p1 p2 p3 p4 lat lon alt autocontinue`, with
    /// the float-coordinate frames those tools expect.
    pub fn to_qgc_wpl(&self) -> String {
        let rows: Vec<WplRow> = self
            .items
            .iter()
            .map(|it| {
                let p = LatLon::from_deg_e7(it.x, it.y);
                WplRow {
                    seq: u32::from(it.seq),
                    current: it.seq == 0,
                    frame: float_frame(it.frame).unwrap_or(it.frame) as u32,
                    command: it.command as u32,
                    params: it.params,
                    lat: p.lat,
                    lon: p.lon,
                    alt: it.z,
                }
            })
            .collect();
        qgc_wpl(&rows)
    }
}

/// Why a plan cannot become a mission.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MissionError {
    /// The plan has no dive.
    #[error("the plan has no dives")]
    Empty,
    /// The dive depth is not a positive number of metres.
    #[error("depth must be a positive number of metres, got {0}")]
    BadDepth(f64),
    /// The altitude is not a positive number of metres.
    #[error("altitude above the bed must be a positive number of metres, got {0}")]
    BadAltitude(f64),
    /// The surface point depth is not a positive number of metres.
    #[error("surface point depth must be a positive number of metres, got {0}")]
    BadSurfaceDepth(f64),
    /// Dive `k` has non-finite coordinates.
    #[error("dives[{0}]: coordinates must be finite")]
    BadCoordinates(usize),
    /// More items than a MAVLink mission can hold.
    #[error("{0} mission items exceed the protocol's 65535")]
    TooMany(usize),
}

/// Build the mission for `plan` in the local frame `frame`.
#[allow(deprecated)] // the `_INT` frames are what ArduSub documents for mission items
pub fn build(
    plan: &PlanFile,
    frame: &LocalFrame,
    opts: &MissionOptions,
) -> Result<Mission, MissionError> {
    if plan.dives.is_empty() {
        return Err(MissionError::Empty);
    }
    let (wp_frame, wp_z) = match opts.vertical {
        Vertical::Depth(d) if d.is_finite() && d > 0.0 => {
            (MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, -d as f32)
        }
        Vertical::Depth(d) => return Err(MissionError::BadDepth(d)),
        Vertical::Altitude(a) if a.is_finite() && a > 0.0 => {
            (MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT, a as f32)
        }
        Vertical::Altitude(a) => return Err(MissionError::BadAltitude(a)),
    };
    if !(opts.surface_depth.is_finite() && opts.surface_depth > 0.0) {
        return Err(MissionError::BadSurfaceDepth(opts.surface_depth));
    }
    let surface_z = -opts.surface_depth as f32;
    let n = plan.dives.len() * 3 + usize::from(opts.home_item);
    if n > u16::MAX as usize {
        return Err(MissionError::TooMany(n));
    }
    let mut items = Vec::with_capacity(n);
    let mut surface_seq = Vec::with_capacity(plan.dives.len());
    let radius = opts.acceptance_radius as f32;
    let push = |frame: MavFrame, (x, y): (i32, i32), z: f32, items: &mut Vec<MissionItem>| {
        let seq = items.len() as u16;
        items.push(MissionItem {
            seq,
            frame,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            params: [0.0, radius, 0.0, 0.0],
            x,
            y,
            z,
        });
        seq
    };
    if opts.home_item {
        push(
            MavFrame::MAV_FRAME_GLOBAL_INT,
            frame.origin().to_deg_e7(),
            0.0,
            &mut items,
        );
    }
    for (k, d) in plan.dives.iter().enumerate() {
        if !d.start.iter().chain(&d.end).all(|v| v.is_finite()) {
            return Err(MissionError::BadCoordinates(k));
        }
        let start = frame.to_wgs84(d.start[0], d.start[1]).to_deg_e7();
        let end = frame.to_wgs84(d.end[0], d.end[1]).to_deg_e7();
        push(wp_frame, start, wp_z, &mut items);
        push(wp_frame, end, wp_z, &mut items);
        let s = push(
            MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            end,
            surface_z,
            &mut items,
        );
        surface_seq.push(s);
    }
    Ok(Mission { items, surface_seq })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geo::LatLon;
    use crate::plan::file::Dive;

    fn plan() -> PlanFile {
        PlanFile::new(vec![
            Dive::new([0.0, 0.0], [100.0, 0.0]),
            Dive::new([100.0, 20.0], [0.0, 20.0]),
        ])
    }

    #[test]
    #[allow(deprecated)]
    fn dives_become_waypoints_at_depth_and_a_surface_point() {
        let f = LocalFrame::new(LatLon::new(47.0, 8.0));
        let opts = MissionOptions {
            vertical: Vertical::Depth(3.5),
            home_item: true,
            acceptance_radius: 2.0,
            surface_depth: 0.1,
        };
        let m = build(&plan(), &f, &opts).unwrap();
        assert_eq!(m.items.len(), 7);
        assert_eq!(m.surface_seq, vec![3, 6]);
        assert_eq!(m.items[0].frame, MavFrame::MAV_FRAME_GLOBAL_INT);
        assert_eq!((m.items[0].x, m.items[0].y), (470_000_000, 80_000_000));
        for (i, it) in m.items.iter().enumerate() {
            assert_eq!(it.seq as usize, i);
        }
        let wp = &m.items[2];
        assert_eq!(wp.frame, MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT);
        assert_eq!(wp.z, -3.5);
        // 100 m east at 47° N is 100 / (cos 47° · 111.3 km/deg) ≈ 0.001316°.
        let (x, y) = f.to_local(LatLon::from_deg_e7(wp.x, wp.y));
        assert!((x - 100.0).abs() < 0.02 && y.abs() < 0.02, "{x} {y}");
        // The surface point: at the dive's end, 10 cm down, never exactly 0.
        assert_eq!(
            (m.items[3].x, m.items[3].y, m.items[3].z),
            (wp.x, wp.y, -0.1)
        );
        let zero = MissionOptions {
            surface_depth: 0.0,
            ..opts
        };
        assert_eq!(
            build(&plan(), &f, &zero),
            Err(MissionError::BadSurfaceDepth(0.0))
        );
        assert_eq!(m.dive_ending_at(6), Some(1));
        assert_eq!(m.dive_ending_at(5), None);
    }

    #[test]
    #[allow(deprecated)]
    fn altitude_uses_the_terrain_frame_and_home_is_optional() {
        let f = LocalFrame::new(LatLon::new(47.0, 8.0));
        let opts = MissionOptions {
            vertical: Vertical::Altitude(4.0),
            home_item: false,
            acceptance_radius: 2.0,
            surface_depth: 0.1,
        };
        let m = build(&plan(), &f, &opts).unwrap();
        assert_eq!(m.items.len(), 6);
        assert_eq!(m.items[0].frame, MavFrame::MAV_FRAME_GLOBAL_TERRAIN_ALT_INT);
        assert_eq!(m.items[0].z, 4.0);
        assert_eq!(m.surface_seq, vec![2, 5]);
        let bad = MissionOptions {
            vertical: Vertical::Depth(-1.0),
            ..opts
        };
        assert_eq!(build(&plan(), &f, &bad), Err(MissionError::BadDepth(-1.0)));
        assert_eq!(
            build(&PlanFile::new(vec![]), &f, &opts),
            Err(MissionError::Empty)
        );
    }

    #[test]
    fn qgc_wpl_rows_carry_float_frames_and_degrees() {
        let f = LocalFrame::new(LatLon::new(-33.5, 151.25));
        let opts = MissionOptions {
            vertical: Vertical::Depth(2.5),
            home_item: true,
            acceptance_radius: 2.0,
            surface_depth: 0.1,
        };
        let wpl = build(&plan(), &f, &opts).unwrap().to_qgc_wpl();
        let rows: Vec<&str> = wpl.lines().collect();
        assert_eq!(rows[0], "QGC WPL 110");
        assert_eq!(rows.len(), 8);
        assert_eq!(
            rows[1],
            "0\t1\t0\t16\t0\t2\t0\t0\t-33.50000000\t151.25000000\t0\t1"
        );
        let r: Vec<&str> = rows[2].split('\t').collect();
        assert_eq!(
            (r[0], r[1], r[2], r[3], r[10]),
            ("1", "0", "3", "16", "-2.5")
        );
    }

    #[test]
    fn read_back_comparison_tolerates_centimetres_and_int_frames() {
        let f = LocalFrame::new(LatLon::new(47.0, 8.0));
        let opts = MissionOptions {
            vertical: Vertical::Depth(3.333),
            home_item: true,
            acceptance_radius: 2.0,
            surface_depth: 0.1,
        };
        let m = build(&plan(), &f, &opts).unwrap();
        let it = m.items[1];
        let mut got = it.to_message(1, 1);
        got.frame = MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT;
        got.z = -3.33;
        got.param2 = 0.0;
        assert_eq!(it.matches(&got), Ok(()));
        got.x += 1;
        assert!(it.matches(&got).unwrap_err().contains("item 1: position"));
    }
}

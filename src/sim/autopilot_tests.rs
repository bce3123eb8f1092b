//! Scripted ground-station peers against the simulated autopilot.

use super::*;
use crate::lakebed::Lakebed;

/// A scripted ground station: its own encoder and decoder on the other end of the link.
struct Gcs {
    enc: Encoder,
    dec: FrameDecoder,
    got: Vec<MavMessage>,
}

impl Gcs {
    fn new() -> Self {
        Gcs {
            enc: Encoder::new(255, 190),
            dec: FrameDecoder::new(),
            got: Vec::new(),
        }
    }
    fn send(&mut self, m: MavMessage) -> Vec<u8> {
        self.enc.encode(&m)
    }
    fn take(&mut self, frames: Vec<Vec<u8>>) {
        for f in frames {
            self.dec.push(&f);
        }
        while let Some(f) = self.dec.next() {
            self.got.push(f.message);
        }
    }
}

fn world(s: &Scenario) -> (Sim, Autopilot) {
    let sim = Sim::new(s.clone(), Lakebed::Flat { depth: 10.0 }, 0.0, 0.0);
    (sim, Autopilot::new(s, 1.0))
}

fn item(sim: &Sim, seq: u16, x: f64, y: f64, depth: f64) -> MISSION_ITEM_INT_DATA {
    let (lat, lon) = sim.frame.to_wgs84(x, y).to_deg_e7();
    MISSION_ITEM_INT_DATA {
        seq,
        x: lat,
        y: lon,
        z: -depth as f32,
        command: MavCmd::MAV_CMD_NAV_WAYPOINT,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        target_system: 1,
        target_component: 1,
        autocontinue: 1,
        ..Default::default()
    }
}

/// Run the world `steps` steps, answering item requests from `items`; returns what the
/// ground station received.
fn exchange(
    sim: &mut Sim,
    ap: &mut Autopilot,
    gcs: &mut Gcs,
    items: &[MISSION_ITEM_INT_DATA],
    steps: usize,
) {
    for _ in 0..steps {
        let before = gcs.got.len();
        let out = sim.step();
        let frames = ap.poll(sim, &out.events);
        gcs.take(frames);
        let new: Vec<MavMessage> = gcs.got[before..].to_vec();
        for m in new {
            // Legacy requests are answered with _INT items too, as our uploader does.
            let seq = match m {
                MavMessage::MISSION_REQUEST_INT(r) => r.seq,
                MavMessage::MISSION_REQUEST(r) => r.seq,
                _ => continue,
            };
            let b = gcs.send(MavMessage::MISSION_ITEM_INT(items[seq as usize].clone()));
            ap.receive(&b, sim);
        }
    }
}

fn count(sim: &Sim, n: usize) -> MavMessage {
    let _ = sim;
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: n as u16,
        target_system: 1,
        target_component: 1,
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
    })
}

fn start_cmd() -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_MISSION_START,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    })
}

fn acks(gcs: &Gcs) -> Vec<MavMissionResult> {
    gcs.got
        .iter()
        .filter_map(|m| match m {
            MavMessage::MISSION_ACK(a) => Some(a.mavtype),
            _ => None,
        })
        .collect()
}

fn reached(gcs: &Gcs) -> Vec<u16> {
    gcs.got
        .iter()
        .filter_map(|m| match m {
            MavMessage::MISSION_ITEM_REACHED(r) => Some(r.seq),
            _ => None,
        })
        .collect()
}

#[test]
fn upload_start_fly_and_report_progress() {
    let s = Scenario::default();
    let (mut sim, mut ap) = world(&s);
    let mut gcs = Gcs::new();
    let items = vec![
        item(&sim, 0, 0.0, 0.0, 0.0), // home
        item(&sim, 1, 0.0, 0.0, 2.0),
        item(&sim, 2, 20.0, 0.0, 2.0),
        item(&sim, 3, 20.0, 0.0, 0.0),
    ];
    let b = gcs.send(count(&sim, items.len()));
    ap.receive(&b, &mut sim);
    exchange(&mut sim, &mut ap, &mut gcs, &items, 10);
    assert_eq!(acks(&gcs), vec![MavMissionResult::MAV_MISSION_ACCEPTED]);
    assert_eq!(ap.mission(), &items[..]);
    // Home is not flown.
    assert_eq!(sim.vehicle.mission.len(), 3);
    let b = gcs.send(start_cmd());
    ap.receive(&b, &mut sim);
    exchange(&mut sim, &mut ap, &mut gcs, &items, 6000);
    let cmd_acks: Vec<_> = gcs
        .got
        .iter()
        .filter_map(|m| match m {
            MavMessage::COMMAND_ACK(a) => Some(a.result),
            _ => None,
        })
        .collect();
    assert_eq!(cmd_acks, vec![MavResult::MAV_RESULT_ACCEPTED]);
    assert_eq!(reached(&gcs), vec![1, 2, 3]);
    // Heartbeats at 1 Hz of simulated time, as a submarine, armed while flying.
    let hbs: Vec<&HEARTBEAT_DATA> = gcs
        .got
        .iter()
        .filter_map(|m| match m {
            MavMessage::HEARTBEAT(h) => Some(h),
            _ => None,
        })
        .collect();
    assert!((59..=62).contains(&hbs.len()), "{}", hbs.len());
    assert!(hbs.iter().all(|h| h.mavtype == MavType::MAV_TYPE_SUBMARINE));
    assert!(hbs.iter().any(|h| h
        .base_mode
        .contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED)));
    // GPS fixes only at the surface; the last MISSION_CURRENT says complete.
    let mut fixes_deep = 0;
    let mut last_depth = 0;
    for m in &gcs.got {
        match m {
            MavMessage::GLOBAL_POSITION_INT(p) => last_depth = -p.relative_alt,
            MavMessage::GPS_RAW_INT(g)
                if g.fix_type == GpsFixType::GPS_FIX_TYPE_3D_FIX && last_depth > 500 =>
            {
                fixes_deep += 1;
            }
            _ => {}
        }
    }
    assert_eq!(fixes_deep, 0);
    let last_current = gcs.got.iter().rev().find_map(|m| match m {
        MavMessage::MISSION_CURRENT(c) => Some(c.mission_state),
        _ => None,
    });
    assert_eq!(last_current, Some(MissionState::MISSION_STATE_COMPLETE));
}

#[test]
fn read_back_returns_what_was_uploaded() {
    let s = Scenario::default();
    let (mut sim, mut ap) = world(&s);
    let mut gcs = Gcs::new();
    let items: Vec<_> = (0..5)
        .map(|k| item(&sim, k, k as f64 * 10.0, 5.0, 1.5))
        .collect();
    let b = gcs.send(count(&sim, items.len()));
    ap.receive(&b, &mut sim);
    exchange(&mut sim, &mut ap, &mut gcs, &items, 10);
    let b = gcs.send(MavMessage::MISSION_REQUEST_LIST(
        MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        },
    ));
    ap.receive(&b, &mut sim);
    gcs.got.clear();
    let out = sim.step();
    gcs.take(ap.poll(&mut sim, &out.events));
    assert!(gcs
        .got
        .iter()
        .any(|m| matches!(m, MavMessage::MISSION_COUNT(c) if c.count == 5)));
    let mut back = Vec::new();
    for seq in 0..5 {
        let b = gcs.send(MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        }));
        ap.receive(&b, &mut sim);
        gcs.got.clear();
        let out = sim.step();
        gcs.take(ap.poll(&mut sim, &out.events));
        back.extend(gcs.got.iter().filter_map(|m| match m {
            MavMessage::MISSION_ITEM_INT(i) => Some(i.clone()),
            _ => None,
        }));
    }
    let strip = |mut i: MISSION_ITEM_INT_DATA| {
        i.target_system = 0;
        i.target_component = 0;
        i
    };
    assert_eq!(
        back.into_iter().map(strip).collect::<Vec<_>>(),
        items.into_iter().map(strip).collect::<Vec<_>>()
    );
}

#[test]
fn a_bad_frame_is_refused_and_the_old_mission_stays() {
    let s = Scenario::default();
    let (mut sim, mut ap) = world(&s);
    let mut gcs = Gcs::new();
    let good: Vec<_> = (0..3)
        .map(|k| item(&sim, k, k as f64 * 10.0, 0.0, 1.0))
        .collect();
    let b = gcs.send(count(&sim, 3));
    ap.receive(&b, &mut sim);
    exchange(&mut sim, &mut ap, &mut gcs, &good, 5);
    let mut bad = good.clone();
    bad[2].frame = MavFrame::MAV_FRAME_LOCAL_NED;
    let b = gcs.send(count(&sim, 3));
    ap.receive(&b, &mut sim);
    exchange(&mut sim, &mut ap, &mut gcs, &bad, 5);
    assert_eq!(
        acks(&gcs),
        vec![
            MavMissionResult::MAV_MISSION_ACCEPTED,
            MavMissionResult::MAV_MISSION_UNSUPPORTED_FRAME
        ]
    );
    assert_eq!(ap.mission(), &good[..]);
    // Starting with no mission is denied.
    let (mut sim2, mut ap2) = world(&s);
    let b = gcs.send(start_cmd());
    ap2.receive(&b, &mut sim2);
    gcs.got.clear();
    let out = sim2.step();
    gcs.take(ap2.poll(&mut sim2, &out.events));
    assert!(gcs.got.iter().any(|m| matches!(m,
        MavMessage::COMMAND_ACK(a) if a.result == MavResult::MAV_RESULT_DENIED)));
}

#[test]
fn lost_items_are_asked_for_again_and_faults_are_counted() {
    let mut s = Scenario::default();
    s.faults.drop_rate = 0.3;
    s.faults.corrupt_rate = 0.1;
    let (mut sim, mut ap) = world(&s);
    let mut gcs = Gcs::new();
    let items: Vec<_> = (0..8)
        .map(|k| item(&sim, k, k as f64 * 5.0, 0.0, 1.0))
        .collect();
    // The ground station resends the count until it hears a request.
    for _ in 0..20 {
        let b = gcs.send(count(&sim, items.len()));
        ap.receive(&b, &mut sim);
        exchange(&mut sim, &mut ap, &mut gcs, &items, 200);
        if !acks(&gcs).is_empty() {
            break;
        }
    }
    exchange(&mut sim, &mut ap, &mut gcs, &items, 2000);
    assert!(acks(&gcs).contains(&MavMissionResult::MAV_MISSION_ACCEPTED));
    assert_eq!(ap.mission(), &items[..]);
    let st = ap.stats;
    assert!(
        st.dropped_in > 0 && st.dropped_out > 0 && st.corrupted_out > 0,
        "{st:?}"
    );
    // Corrupted frames reach the peer's decoder and are counted there, not lost silently.
    assert!(gcs.dec.drops().bad_crc + gcs.dec.drops().garbage_bytes > 0);
}

#[test]
fn a_reboot_mid_mission_goes_silent_and_forgets_the_mission() {
    let mut s = Scenario::default();
    s.faults.reboot_at = Some(5.0);
    s.faults.reboot_downtime = 3.0;
    let (mut sim, mut ap) = world(&s);
    let mut gcs = Gcs::new();
    let items = vec![item(&sim, 0, 0.0, 0.0, 0.0), item(&sim, 1, 100.0, 0.0, 2.0)];
    let b = gcs.send(count(&sim, 2));
    ap.receive(&b, &mut sim);
    exchange(&mut sim, &mut ap, &mut gcs, &items, 5);
    let b = gcs.send(start_cmd());
    ap.receive(&b, &mut sim);
    let t0 = sim.elapsed();
    // Record when heartbeats arrive.
    let mut hb_times = Vec::new();
    for _ in 0..1200 {
        let out = sim.step();
        let before = gcs.got.len();
        gcs.take(ap.poll(&mut sim, &out.events));
        if gcs.got[before..]
            .iter()
            .any(|m| matches!(m, MavMessage::HEARTBEAT(_)))
        {
            hb_times.push(sim.elapsed() - t0);
        }
    }
    let gap = hb_times.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    assert!(
        (2.9..4.1).contains(&gap),
        "heartbeat gap {gap} s, {hb_times:?}"
    );
    assert_eq!(ap.stats.reboots, 1);
    assert!(ap.mission().is_empty());
    assert_eq!(sim.vehicle.current, None);
}

fn command(c: MavCmd, p1: f32) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: c,
        param1: p1,
        target_system: 1,
        target_component: 1,
        ..Default::default()
    })
}

fn results(gcs: &Gcs, c: MavCmd) -> Vec<MavResult> {
    gcs.got
        .iter()
        .filter_map(|m| match m {
            MavMessage::COMMAND_ACK(a) if a.command == c => Some(a.result),
            _ => None,
        })
        .collect()
}

fn texts(gcs: &Gcs) -> Vec<String> {
    gcs.got
        .iter()
        .filter_map(|m| match m {
            MavMessage::STATUSTEXT(t) => t.text.to_str().ok().map(str::to_string),
            _ => None,
        })
        .collect()
}

/// `behaviour = "ardusub"`, as the real ArduSub was found to act: NO_SPACE while booting
/// (MAV_STATE_BOOT), legacy requests, MISSION_START refused unarmed and before it has a
/// position (with its STATUSTEXT), and a surface item at z = 0 keeps the depth (and the
/// vehicle holds it at the end), while a small negative z surfaces.
#[test]
fn ardusub_behaviour_refuses_while_booting_needs_arming_and_a_position() {
    use crate::sim::scenario::AutopilotBehaviour;
    for (surface_z, want_surface) in [(0.0, false), (0.1, true)] {
        let mut s = Scenario::default();
        s.autopilot.behaviour = AutopilotBehaviour::Ardusub;
        s.autopilot.boot_time = 2.0;
        s.autopilot.position_after = 5.0;
        s.autopilot.legacy_requests = true;
        let (mut sim, mut ap) = world(&s);
        let mut gcs = Gcs::new();
        let items = vec![
            item(&sim, 0, 0.0, 0.0, 0.0),
            item(&sim, 1, 0.0, 0.0, 2.0),
            item(&sim, 2, 20.0, 0.0, 2.0),
            item(&sim, 3, 20.0, 0.0, surface_z),
        ];
        exchange(&mut sim, &mut ap, &mut gcs, &items, 10);
        let b = gcs.send(count(&sim, items.len()));
        ap.receive(&b, &mut sim);
        exchange(&mut sim, &mut ap, &mut gcs, &items, 10);
        assert_eq!(acks(&gcs), vec![MavMissionResult::MAV_MISSION_NO_SPACE]);
        assert!(gcs.got.iter().any(|m| matches!(
            m,
            MavMessage::HEARTBEAT(h) if h.system_status == MavState::MAV_STATE_BOOT
        )));
        exchange(&mut sim, &mut ap, &mut gcs, &items, 200);
        let b = gcs.send(count(&sim, items.len()));
        ap.receive(&b, &mut sim);
        exchange(&mut sim, &mut ap, &mut gcs, &items, 10);
        assert_eq!(acks(&gcs)[1..], [MavMissionResult::MAV_MISSION_ACCEPTED]);
        let legacy = gcs
            .got
            .iter()
            .filter(|m| matches!(m, MavMessage::MISSION_REQUEST(_)))
            .count();
        assert!(
            legacy == items.len()
                && !gcs
                    .got
                    .iter()
                    .any(|m| matches!(m, MavMessage::MISSION_REQUEST_INT(_)))
        );
        let start = MavCmd::MAV_CMD_MISSION_START;
        let arm = MavCmd::MAV_CMD_COMPONENT_ARM_DISARM;
        for m in [command(start, 0.0), command(arm, 1.0), command(start, 0.0)] {
            let b = gcs.send(m);
            ap.receive(&b, &mut sim);
            exchange(&mut sim, &mut ap, &mut gcs, &items, 5);
        }
        assert_eq!(results(&gcs, arm), vec![MavResult::MAV_RESULT_ACCEPTED]);
        assert_eq!(
            results(&gcs, start),
            vec![MavResult::MAV_RESULT_FAILED, MavResult::MAV_RESULT_FAILED]
        );
        assert_eq!(
            texts(&gcs),
            vec!["Arm: vehicle not armed", "AUTO requires position"]
        );
        // Past position_after (5 s after boot) the start is taken.
        exchange(&mut sim, &mut ap, &mut gcs, &items, 300);
        let b = gcs.send(command(start, 0.0));
        ap.receive(&b, &mut sim);
        exchange(&mut sim, &mut ap, &mut gcs, &items, 6000);
        assert_eq!(results(&gcs, start)[2], MavResult::MAV_RESULT_ACCEPTED);
        assert_eq!(reached(&gcs), vec![1, 2, 3]);
        let depth = sim.vehicle.depth;
        if want_surface {
            assert!(depth <= 0.2, "z = -{surface_z}: surfaced, at {depth} m");
        } else {
            // ArduSub's z = 0: "keep the current altitude", and hold it after the mission.
            assert!(
                (depth - 2.0).abs() < 0.05,
                "z = 0 kept the depth, at {depth} m"
            );
        }
    }
}

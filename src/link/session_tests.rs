//! The link session over loopback sockets, mostly on tokio's paused clock: the fake autopilot
//! writes its frames up front (or answers what it read), so the only waits are timers.

use super::*;
use crate::link::codec::{Encoder, Frame, FrameDecoder};
use crate::link::dialect::*;
use crate::link::mission::MissionItem;
use crate::link::transport::{Address, LinkOptions};
use crate::link::upload::Stage;
use tokio::net::{TcpListener, TcpStream, UdpSocket};

fn ardusub() -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_SUBMARINE,
        autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        system_status: MavState::MAV_STATE_STANDBY,
        ..Default::default()
    })
}

/// A session config whose link never reopens on silence within a test.
fn quiet_cfg() -> LinkConfig {
    LinkConfig {
        reopen_after_silence_s: 3600.0,
        ..LinkConfig::default()
    }
}

async fn tcp_pair(cfg: &LinkConfig) -> (LinkIo, TcpStream) {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = Address::TcpOut {
        host: "127.0.0.1".into(),
        port: listener.local_addr().unwrap().port(),
    };
    let io = LinkIo::connect(addr, LinkOptions::from_config(cfg).unwrap())
        .await
        .unwrap();
    let (s, _) = listener.accept().await.unwrap();
    (io, s)
}

/// Everything the session wrote that is already in the socket.
fn drain(s: &TcpStream) -> Vec<Frame> {
    let mut buf = vec![0u8; 65536];
    let mut dec = FrameDecoder::new();
    loop {
        match s.try_read(&mut buf) {
            Ok(0) => break,
            Ok(n) => dec.push(&buf[..n]),
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break,
            Err(e) => panic!("{e}"),
        }
    }
    std::iter::from_fn(|| dec.next()).collect()
}

struct Handles {
    commands: mpsc::Sender<SessionCommand>,
    events: mpsc::Receiver<SessionEvent>,
    state: watch::Receiver<VehicleState>,
    stop: oneshot::Sender<()>,
    task: tokio::task::JoinHandle<(LinkIo, SessionStats)>,
}

fn spawn(io: LinkIo, cfg: LinkConfig, event_capacity: usize) -> Handles {
    let (commands, cmd_rx) = mpsc::channel(8);
    let (ev_tx, events) = mpsc::channel(event_capacity);
    let (state_tx, state) = watch::channel(VehicleState::default());
    let (stop, stop_rx) = oneshot::channel::<()>();
    let task = tokio::spawn(async move {
        run_session(io, &cfg, cmd_rx, ev_tx, state_tx, async {
            let _ = stop_rx.await;
        })
        .await
    });
    Handles {
        commands,
        events,
        state,
        stop,
        task,
    }
}

/// Over loopback UDP (real time): the autopilot is found, our heartbeat then goes out with
/// its system id and component 191, a `Send` goes out as it is, and the state follows.
#[tokio::test]
async fn finds_the_autopilot_heartbeats_as_its_system_and_sends_on_command() {
    let ap = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let addr = Address::UdpOut {
        host: "127.0.0.1".into(),
        port: ap.local_addr().unwrap().port(),
    };
    let cfg = LinkConfig {
        heartbeat_interval_ms: 20,
        ..LinkConfig::default()
    };
    let io = LinkIo::connect(addr, LinkOptions::from_config(&cfg).unwrap())
        .await
        .unwrap();
    let mut h = spawn(io, cfg, 16);
    // The link speaks first so the autopilot side learns its address.
    let text = crate::link::approval::status(BathyplanState::BATHYPLAN_STATE_IDLE, 0, 0, 4, None);
    h.commands
        .send(SessionCommand::Send(text.clone()))
        .await
        .unwrap();
    let mut buf = [0u8; 512];
    let (n, from) = ap.recv_from(&mut buf).await.unwrap();
    let mut dec = FrameDecoder::new();
    dec.push(&buf[..n]);
    assert_eq!(
        format!("{:?}", dec.next().unwrap().message),
        format!("{text:?}")
    );
    ap.send_to(&Encoder::new(42, 1).encode(&ardusub()), from)
        .await
        .unwrap();
    let first = h.events.recv().await.unwrap();
    assert_eq!(
        first,
        SessionEvent::Peer(PeerEvent::Found {
            system_id: 42,
            component_id: 1
        })
    );
    // Our periodic heartbeat now carries system 42.
    let f = loop {
        let (n, _) = ap.recv_from(&mut buf).await.unwrap();
        dec.push(&buf[..n]);
        if let Some(f) = dec.next() {
            if f.system_id() == 42 {
                break f;
            }
        }
    };
    assert!(matches!(f.message, MavMessage::HEARTBEAT(_)));
    assert_eq!(f.component_id(), 191);
    h.state
        .wait_for(|s| s.autopilot_alive && s.system_status == Some(MavState::MAV_STATE_STANDBY))
        .await
        .unwrap();
    h.stop.send(()).unwrap();
    let (io, stats) = h.task.await.unwrap();
    assert_eq!(io.drops().frames(), 0);
    assert!(
        stats.frames_in >= 1 && stats.messages_sent >= 2,
        "{stats:?}"
    );
}

/// An upload on the paused clock against an autopilot that heartbeats once and then says
/// nothing: MISSION_COUNT goes out 1 + 5 times, 1500 ms apart, our heartbeat at 1 Hz
/// throughout, and the upload gives up after exactly 6 × 1500 ms of (virtual) time.
#[tokio::test(start_paused = true)]
async fn upload_resends_on_the_clock_and_gives_up() {
    let cfg = quiet_cfg();
    let (io, mut s) = tcp_pair(&cfg).await;
    use tokio::io::AsyncWriteExt;
    s.write_all(&Encoder::new(1, 1).encode(&ardusub()))
        .await
        .unwrap();
    let mut h = spawn(io, cfg, 16);
    assert!(matches!(
        h.events.recv().await,
        Some(SessionEvent::Peer(PeerEvent::Found { .. }))
    ));
    let items: Vec<MissionItem> = (0..3)
        .map(|seq| MissionItem {
            seq,
            frame: MavFrame::MAV_FRAME_GLOBAL,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            params: [0.0; 4],
            x: 0,
            y: 0,
            z: 0.0,
        })
        .collect();
    let (reply, outcome) = oneshot::channel();
    let t0 = Instant::now();
    h.commands
        .send(SessionCommand::Upload {
            items,
            verify: false,
            start: false,
            reply,
        })
        .await
        .unwrap();
    let outcome = outcome.await.unwrap();
    let elapsed = t0.elapsed();
    assert!(
        matches!(
            outcome,
            Outcome::Failed(UploadError::RetriesExhausted {
                stage: Stage::Upload,
                retries: 5,
                ..
            })
        ),
        "{outcome:?}"
    );
    assert!(
        elapsed >= Duration::from_millis(9000) && elapsed < Duration::from_millis(9100),
        "{elapsed:?}"
    );
    // The autopilot fell silent after one heartbeat: lost after 5 periods, reported.
    let next_peer_event = loop {
        match h.events.recv().await {
            Some(SessionEvent::Vehicle(_)) => continue,
            other => break other,
        }
    };
    assert_eq!(
        next_peer_event,
        Some(SessionEvent::Peer(PeerEvent::Lost { system_id: 1 }))
    );
    h.stop.send(()).unwrap();
    h.task.await.unwrap();
    let (mut counts, mut heartbeats, mut acks) = (0, 0, 0);
    for f in drain(&s) {
        match f.message {
            MavMessage::MISSION_COUNT(c) => {
                assert_eq!(c.count, 3);
                counts += 1
            }
            MavMessage::HEARTBEAT(_) => heartbeats += 1,
            MavMessage::MISSION_ACK(_) => acks += 1,
            other => panic!("{other:?}"),
        }
    }
    assert_eq!(counts, 6);
    assert_eq!(acks, 1, "the vehicle is told the transfer is off");
    assert!((9..=11).contains(&heartbeats), "{heartbeats}");
}

/// A consumer that reads one event per virtual second while the autopilot floods GPS fixes:
/// our heartbeat still goes out once a second, every important event arrives in order, and
/// the telemetry that did not fit is counted, not lost silently.
#[tokio::test(start_paused = true)]
async fn a_slow_consumer_loses_telemetry_only_and_never_stalls_the_heartbeat() {
    let cfg = quiet_cfg();
    let (io, mut s) = tcp_pair(&cfg).await;
    let mut enc = Encoder::new(1, 1);
    let mut bytes = enc.encode(&ardusub());
    let fix = MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
        lat: 470_000_000,
        lon: 80_000_000,
        fix_type: GpsFixType::GPS_FIX_TYPE_3D_FIX,
        satellites_visible: 9,
        ..Default::default()
    });
    let reached = |seq| MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq });
    for k in 0..400u16 {
        bytes.extend(enc.encode(&fix));
        if k % 80 == 40 {
            bytes.extend(enc.encode(&reached(k / 80 + 1)));
        }
    }
    use tokio::io::AsyncWriteExt;
    s.write_all(&bytes).await.unwrap();
    let mut h = spawn(io, cfg, 2);
    let mut got = vec![];
    let t0 = Instant::now();
    for _ in 0..20 {
        tokio::time::sleep(Duration::from_secs(1)).await;
        while let Ok(ev) = h.events.try_recv() {
            got.push(ev);
        }
    }
    let elapsed = t0.elapsed();
    h.stop.send(()).unwrap();
    let (_, stats) = h.task.await.unwrap();
    eprintln!("slow consumer, 400 fixes + 9 important events in 20 s: {stats:?}");
    assert_eq!(stats.important_undelivered, 0, "{stats:?}");
    assert!(
        stats.important_backlog_max > 2,
        "the backlog was used: {stats:?}"
    );
    let important: Vec<&SessionEvent> = got.iter().filter(|e| e.is_important()).collect();
    let reached_seqs: Vec<u16> = important
        .iter()
        .filter_map(|e| match e {
            SessionEvent::Vehicle(MonitorEvent::ItemReached(s)) => Some(*s),
            _ => None,
        })
        .collect();
    assert!(matches!(
        important[0],
        SessionEvent::Peer(PeerEvent::Found { system_id: 1, .. })
    ));
    assert_eq!(reached_seqs, vec![1, 2, 3, 4, 5], "{important:?}");
    assert!(
        important.contains(&&SessionEvent::Peer(PeerEvent::Lost { system_id: 1 })),
        "{important:?}"
    );
    let fixes = got
        .iter()
        .filter(|e| matches!(e, SessionEvent::Vehicle(MonitorEvent::GpsFix(_))))
        .count() as u64;
    assert!(stats.telemetry_dropped > 300, "{stats:?}");
    assert_eq!(
        fixes + stats.telemetry_dropped,
        400,
        "every fix delivered or counted"
    );
    let heartbeats = drain(&s)
        .iter()
        .filter(|f| matches!(f.message, MavMessage::HEARTBEAT(_)))
        .count();
    let secs = elapsed.as_secs() as usize;
    assert!(
        heartbeats.abs_diff(secs) <= 1,
        "{heartbeats} heartbeats in {secs} s"
    );
}

/// Approval through the session: the proposal repeats on the clock; a decision from the
/// wrong station is ignored; the operator's decision comes back on the reply.
#[tokio::test(start_paused = true)]
async fn approval_repeats_until_the_operator_decides() {
    let cfg = LinkConfig {
        approval_repeat_ms: 500,
        ..quiet_cfg()
    };
    let (io, mut s) = tcp_pair(&cfg).await;
    use tokio::io::{AsyncReadExt, AsyncWriteExt};
    s.write_all(&Encoder::new(1, 1).encode(&ardusub()))
        .await
        .unwrap();
    let mut h = spawn(io, cfg, 16);
    assert!(matches!(
        h.events.recv().await,
        Some(SessionEvent::Peer(PeerEvent::Found { .. }))
    ));
    let plan = crate::plan::PlanFile::new(vec![crate::plan::Dive::new([0.0, 0.0], [30.0, 40.0])]);
    let proposal = crate::link::approval::proposal(5, &plan, 4, (255, 190));
    let (reply, decision) = oneshot::channel();
    h.commands
        .send(SessionCommand::Approve {
            plan_id: 5,
            proposal,
            reply,
        })
        .await
        .unwrap();
    // Wait for the proposal on the wire, then answer from a stranger and from the operator.
    let mut dec = FrameDecoder::new();
    let mut buf = [0u8; 4096];
    'wait: loop {
        let n = s.read(&mut buf).await.unwrap();
        dec.push(&buf[..n]);
        while let Some(f) = dec.next() {
            if matches!(f.message, MavMessage::BATHYPLAN_PLAN_PROPOSAL(_)) {
                break 'wait;
            }
        }
    }
    let answer = |d| {
        MavMessage::BATHYPLAN_PLAN_DECISION(BATHYPLAN_PLAN_DECISION_DATA {
            target_system: 1,
            target_component: 191,
            plan_id: 5,
            decision: d,
        })
    };
    let mut bytes =
        Encoder::new(9, 190).encode(&answer(BathyplanPlanDecision::BATHYPLAN_PLAN_APPROVE));
    bytes.extend(
        Encoder::new(255, 190).encode(&answer(BathyplanPlanDecision::BATHYPLAN_PLAN_REJECT)),
    );
    tokio::time::sleep(Duration::from_millis(1200)).await;
    s.write_all(&bytes).await.unwrap();
    assert_eq!(decision.await.unwrap(), Verdict::Rejected);
    h.stop.send(()).unwrap();
    let (_, stats) = h.task.await.unwrap();
    assert_eq!(stats.approvals, 1);
    let proposals = drain(&s)
        .iter()
        .filter(|f| matches!(f.message, MavMessage::BATHYPLAN_PLAN_PROPOSAL(_)))
        .count();
    // Sent at 0, then repeated at 500 and 1000 ms before the answer at ~1200 ms.
    assert!(proposals >= 2, "{proposals} more proposals after the first");
}

/// Shutdown mid-transfer: the vehicle is told (MISSION_ACK cancelled) and the owner gets
/// `Cancelled`; a transfer asked before the autopilot is heard waits for it.
#[tokio::test(start_paused = true)]
async fn shutdown_cancels_the_transfer_and_tells_the_vehicle() {
    let cfg = quiet_cfg();
    let (io, mut s) = tcp_pair(&cfg).await;
    let h = spawn(io, cfg, 16);
    let (reply, outcome) = oneshot::channel();
    h.commands
        .send(SessionCommand::ReadBack { reply })
        .await
        .unwrap();
    tokio::time::sleep(Duration::from_secs(3)).await;
    assert!(
        drain(&s).is_empty(),
        "nothing sent before the autopilot is heard"
    );
    use tokio::io::AsyncWriteExt;
    s.write_all(&Encoder::new(1, 1).encode(&ardusub()))
        .await
        .unwrap();
    tokio::time::sleep(Duration::from_millis(100)).await;
    h.stop.send(()).unwrap();
    assert_eq!(outcome.await.unwrap(), Err(UploadError::Cancelled));
    h.task.await.unwrap();
    let sent: Vec<MavMessage> = drain(&s).into_iter().map(|f| f.message).collect();
    assert!(
        matches!(
            sent.iter().find(|m| !matches!(m, MavMessage::HEARTBEAT(_))),
            Some(MavMessage::MISSION_REQUEST_LIST(_))
        ),
        "{sent:?}"
    );
    assert!(matches!(
        sent.last(),
        Some(MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            mavtype: MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
            ..
        }))
    ));
}

//! Scripted-peer tests of the upload state machine (no real time: timers are events).

// Legacy MISSION_REQUEST is deprecated in common.xml, yet autopilots still send it.
#![allow(deprecated)]

use super::*;
use crate::link::mission::MissionItem;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const AP: (u8, u8) = (1, 1);

fn items(n: u16) -> Vec<MissionItem> {
    (0..n)
        .map(|seq| MissionItem {
            seq,
            #[allow(deprecated)]
            frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
            command: MavCmd::MAV_CMD_NAV_WAYPOINT,
            params: [0.0, 2.0, 0.0, 0.0],
            x: 470_000_000 + seq as i32 * 100,
            y: 80_000_000,
            z: -3.0,
        })
        .collect()
}

fn cfg() -> UploadConfig {
    UploadConfig {
        target_system: 1,
        target_component: 1,
        mission_timeout: Duration::from_millis(1500),
        item_timeout: Duration::from_millis(250),
        retries: 5,
        command_timeout: Duration::from_millis(1500),
        command_retries: 5,
        verify: false,
        verify_skip_home: false,
        start: false,
        arm: false,
        boot_wait: Duration::from_secs(60),
    }
}

fn req(seq: u16) -> MavMessage {
    MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq,
        target_system: 1,
        target_component: 191,
        mission_type: MISSION,
    })
}

fn legacy(seq: u16) -> MavMessage {
    MavMessage::MISSION_REQUEST(MISSION_REQUEST_DATA {
        seq,
        target_system: 1,
        target_component: 191,
        mission_type: MISSION,
    })
}

fn ack(r: MavMissionResult) -> MavMessage {
    MavMessage::MISSION_ACK(MISSION_ACK_DATA {
        target_system: 1,
        target_component: 191,
        mavtype: r,
        mission_type: MISSION,
    })
}

type Out = Output<Outcome>;

/// A message from the autopilot, at the machine's current time.
fn from_ap(u: &mut Upload, m: &MavMessage) -> Out {
    let now = u.now();
    u.handle(now, LinkInput::Message(AP.0, AP.1, m))
}

/// Time passes until the armed timer is due, then the tick.
fn timer(u: &mut Upload) -> Out {
    let at = u.deadline().unwrap_or(u.now());
    u.handle(at, LinkInput::Tick)
}

/// The timer an output armed, relative to the machine's time.
fn delay(u: &Upload, o: &Out) -> Option<Duration> {
    o.wake_at.map(|w| Duration::from_micros(w - u.now()))
}

fn outcome(o: &Out) -> Option<Outcome> {
    o.events.first().cloned()
}

fn sent_item(o: &Out) -> u16 {
    match o.send.as_slice() {
        [MavMessage::MISSION_ITEM_INT(it)] => it.seq,
        other => panic!("expected one item, got {other:?}"),
    }
}

#[test]
fn clean_upload_sends_count_then_each_requested_item() {
    let mut u = Upload::new(items(3), cfg());
    let o = u.start(0);
    assert!(matches!(
        o.send[..],
        [MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: 3,
            ..
        })]
    ));
    assert_eq!(delay(&u, &o), Some(Duration::from_millis(1500)));
    for s in 0..3 {
        let o = from_ap(&mut u, &req(s));
        assert_eq!(sent_item(&o), s);
        let want = if s == 2 { 1500 } else { 250 };
        assert_eq!(delay(&u, &o), Some(Duration::from_millis(want)));
    }
    let o = from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_ACCEPTED));
    assert_eq!(
        outcome(&o),
        Some(Outcome::Accepted {
            verified: false,
            started: false
        })
    );
    assert!(u.is_done());
    assert_eq!(u.stats().resends, 0);
}

#[test]
fn lost_request_is_recovered_by_resending_the_item() {
    let mut u = Upload::new(items(3), cfg());
    u.start(0);
    assert_eq!(sent_item(&from_ap(&mut u, &req(0))), 0);
    // The request for 1 is lost: our item timer fires, we resend item 0, the vehicle asks again.
    let o = timer(&mut u);
    assert_eq!(sent_item(&o), 0);
    assert_eq!(delay(&u, &o), Some(Duration::from_millis(250)));
    assert_eq!(sent_item(&from_ap(&mut u, &req(1))), 1);
    assert_eq!(sent_item(&from_ap(&mut u, &req(2))), 2);
    let o = from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_ACCEPTED));
    assert!(matches!(outcome(&o), Some(Outcome::Accepted { .. })));
    assert_eq!(u.stats().resends, 1);
}

#[test]
fn lost_count_and_lost_last_item_are_resent() {
    let mut u = Upload::new(items(2), cfg());
    u.start(0);
    let o = timer(&mut u); // the COUNT was lost
    assert!(matches!(o.send[..], [MavMessage::MISSION_COUNT(_)]));
    from_ap(&mut u, &req(0));
    from_ap(&mut u, &req(1));
    // Item 1 lost: no ACK; the 1500 ms timer resends it, then the ACK comes.
    let o = timer(&mut u);
    assert_eq!(sent_item(&o), 1);
    assert_eq!(delay(&u, &o), Some(Duration::from_millis(1500)));
    let o = from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_ACCEPTED));
    assert!(matches!(outcome(&o), Some(Outcome::Accepted { .. })));
}

#[test]
fn duplicate_out_of_order_and_legacy_requests_are_all_answered() {
    let mut u = Upload::new(items(4), cfg());
    u.start(0);
    for s in [0, 2, 1, 1, 3, 0] {
        assert_eq!(sent_item(&from_ap(&mut u, &req(s))), s);
    }
    // Legacy MISSION_REQUEST is answered with MISSION_ITEM_INT as well.
    assert_eq!(sent_item(&from_ap(&mut u, &legacy(3))), 3);
    // Beyond the mission: ignored, nothing sent.
    assert!(from_ap(&mut u, &req(9)).send.is_empty());
    let st = u.stats();
    assert_eq!(
        (st.duplicate_requests, st.legacy_requests, st.ignored),
        (3, 1, 1)
    );
    let o = from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_ACCEPTED));
    assert!(matches!(outcome(&o), Some(Outcome::Accepted { .. })));
}

#[test]
fn a_premature_accepted_ack_is_not_success() {
    let mut u = Upload::new(items(3), cfg());
    u.start(0);
    from_ap(&mut u, &req(0));
    let o = from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_ACCEPTED));
    assert_eq!(outcome(&o), None);
    assert!(!u.is_done());
}

#[test]
fn error_ack_is_reported_by_name() {
    let mut u = Upload::new(items(3), cfg());
    u.start(0);
    // A booted autopilot (STANDBY): NO_SPACE is final.
    from_ap(&mut u, &hb(MavState::MAV_STATE_STANDBY, false));
    from_ap(&mut u, &req(0));
    let o = from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_NO_SPACE));
    let Some(Outcome::Failed(e)) = outcome(&o) else {
        panic!("{o:?}")
    };
    assert_eq!(
        e,
        UploadError::Rejected(MavMissionResult::MAV_MISSION_NO_SPACE)
    );
    let text = e.to_string();
    assert!(
        text.contains("MAV_MISSION_NO_SPACE") && text.contains("old mission"),
        "{text}"
    );
}

#[test]
fn messages_from_other_systems_or_mission_types_are_ignored() {
    let mut u = Upload::new(items(1), cfg());
    u.start(0);
    assert!(u
        .handle(0, LinkInput::Message(7, 1, &req(0)))
        .send
        .is_empty());
    let fence = MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
        seq: 0,
        target_system: 1,
        target_component: 191,
        mission_type: MavMissionType::MAV_MISSION_TYPE_FENCE,
    });
    assert!(from_ap(&mut u, &fence).send.is_empty());
}

#[test]
fn silence_fails_after_the_retries_with_a_clear_cause() {
    let mut u = Upload::new(items(3), cfg());
    let o = u.start(0);
    assert_eq!(o.send.len(), 1);
    for k in 0..5 {
        let o = timer(&mut u);
        assert!(
            matches!(o.send[..], [MavMessage::MISSION_COUNT(_)]),
            "resend {k}"
        );
        assert!(outcome(&o).is_none());
    }
    let o = timer(&mut u);
    let Some(Outcome::Failed(e)) = outcome(&o) else {
        panic!("{o:?}")
    };
    assert!(matches!(
        e,
        UploadError::RetriesExhausted {
            stage: Stage::Upload,
            retries: 5,
            ..
        }
    ));
    assert_eq!(
        e.to_string(),
        "mission upload: no answer after 5 retries to MISSION_COUNT"
    );
    assert!(timer(&mut u).send.is_empty(), "done means done");
}

#[test]
fn progress_resets_the_retry_budget() {
    let mut u = Upload::new(items(3), cfg());
    u.start(0);
    for _ in 0..4 {
        timer(&mut u);
    }
    from_ap(&mut u, &req(0));
    for _ in 0..5 {
        assert!(outcome(&timer(&mut u)).is_none());
    }
    let o = timer(&mut u);
    let Some(Outcome::Failed(e)) = outcome(&o) else {
        panic!()
    };
    assert!(
        e.to_string().contains("after item 0 (1 of 3 requested)"),
        "{e}"
    );
}

#[test]
fn cancel_tells_the_vehicle_and_ends() {
    let mut u = Upload::new(items(3), cfg());
    u.start(0);
    from_ap(&mut u, &req(0));
    let o = u.handle(0, LinkInput::Cancel);
    assert!(matches!(
        o.send[..],
        [MavMessage::MISSION_ACK(MISSION_ACK_DATA {
            mavtype: MavMissionResult::MAV_MISSION_OPERATION_CANCELLED,
            ..
        })]
    ));
    assert_eq!(outcome(&o), Some(Outcome::Failed(UploadError::Cancelled)));
    assert!(from_ap(&mut u, &req(1)).send.is_empty());
}

fn item_msg(it: &MissionItem) -> MavMessage {
    MavMessage::MISSION_ITEM_INT(it.to_message(1, 191))
}

fn count(n: u16) -> MavMessage {
    MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
        count: n,
        target_system: 1,
        target_component: 191,
        mission_type: MISSION,
    })
}

fn start_ack(r: MavResult) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command: MavCmd::MAV_CMD_MISSION_START,
        result: r,
        ..Default::default()
    })
}

#[test]
fn verify_reads_back_and_start_counts_confirmations() {
    let its = items(2);
    let mut u = Upload::new(
        its.clone(),
        UploadConfig {
            verify: true,
            start: true,
            ..cfg()
        },
    );
    u.start(0);
    from_ap(&mut u, &req(0));
    from_ap(&mut u, &req(1));
    let o = from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_ACCEPTED));
    assert!(matches!(o.send[..], [MavMessage::MISSION_REQUEST_LIST(_)]));
    let o = from_ap(&mut u, &count(2));
    assert!(matches!(
        o.send[..],
        [MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq: 0,
            ..
        })]
    ));
    // Read-back item lost once: the request is repeated.
    let o = timer(&mut u);
    assert!(matches!(
        o.send[..],
        [MavMessage::MISSION_REQUEST_INT(MISSION_REQUEST_INT_DATA {
            seq: 0,
            ..
        })]
    ));
    from_ap(&mut u, &item_msg(&its[0]));
    let o = from_ap(&mut u, &item_msg(&its[1]));
    let confirmation = |o: &Out| match o.send.last() {
        Some(MavMessage::COMMAND_LONG(c)) => {
            assert_eq!(c.command, MavCmd::MAV_CMD_MISSION_START);
            c.confirmation
        }
        other => panic!("{other:?}"),
    };
    assert!(matches!(o.send[0], MavMessage::MISSION_ACK(_)));
    assert_eq!(confirmation(&o), 0);
    assert_eq!(confirmation(&timer(&mut u)), 1);
    assert_eq!(confirmation(&timer(&mut u)), 2);
    let o = from_ap(&mut u, &start_ack(MavResult::MAV_RESULT_IN_PROGRESS));
    assert!(outcome(&o).is_none() && delay(&u, &o).is_some());
    let o = from_ap(&mut u, &start_ack(MavResult::MAV_RESULT_ACCEPTED));
    assert_eq!(
        outcome(&o),
        Some(Outcome::Accepted {
            verified: true,
            started: true
        })
    );
}

#[test]
fn verify_mismatch_and_start_refusal_are_failures() {
    let its = items(2);
    let c = UploadConfig {
        verify: true,
        ..cfg()
    };
    let mut u = Upload::new(its.clone(), c.clone());
    u.start(0);
    from_ap(&mut u, &req(0));
    from_ap(&mut u, &req(1));
    from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_ACCEPTED));
    from_ap(&mut u, &count(2));
    let mut wrong = its[0];
    wrong.z = -9.0;
    let o = from_ap(&mut u, &item_msg(&wrong));
    let Some(Outcome::Failed(UploadError::VerifyMismatch(m))) = outcome(&o) else {
        panic!("{o:?}")
    };
    assert!(m.contains("item 0: z -9"), "{m}");

    let mut u = Upload::new(its.clone(), c);
    u.start(0);
    from_ap(&mut u, &req(0));
    from_ap(&mut u, &req(1));
    from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_ACCEPTED));
    let o = from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_DENIED));
    let Some(Outcome::Failed(UploadError::VerifyMismatch(m))) = outcome(&o) else {
        panic!("{o:?}")
    };
    assert!(m.contains("MAV_MISSION_DENIED"), "{m}");

    let mut u = Upload::new(
        its,
        UploadConfig {
            start: true,
            ..cfg()
        },
    );
    u.start(0);
    from_ap(&mut u, &req(0));
    from_ap(&mut u, &req(1));
    from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_ACCEPTED));
    let o = from_ap(&mut u, &start_ack(MavResult::MAV_RESULT_DENIED));
    let Some(Outcome::Failed(e)) = outcome(&o) else {
        panic!()
    };
    assert!(e.to_string().contains("MAV_RESULT_DENIED"));
}

/// A well-behaved vehicle over a link that loses messages both ways (seeded), on a virtual
/// clock: the upload ends accepted with exactly the items sent, in every seed.
#[test]
fn lossy_link_upload_delivers_exactly_the_items() {
    for seed in 0..40u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let its = items(12);
        let mut u = Upload::new(
            its.clone(),
            UploadConfig {
                retries: 10,
                ..cfg()
            },
        );
        let mut got: Vec<Option<MissionItem>> = vec![None; 12];
        let mut vehicle_next: Option<u16> = None; // what the vehicle asks for next
        let mut out = u.start(0);
        let mut outcome = None;
        for _round in 0..2000 {
            if let Some(o) = out.events.pop() {
                outcome = Some(o);
                break;
            }
            // Deliver our messages to the vehicle, 20 % lost.
            let mut replies = vec![];
            for m in out.send.drain(..) {
                if rng.random_bool(0.2) {
                    continue;
                }
                match m {
                    MavMessage::MISSION_COUNT(c) => {
                        vehicle_next = Some(0);
                        got = vec![None; c.count as usize];
                        replies.push(req(0));
                    }
                    MavMessage::MISSION_ITEM_INT(it) if Some(it.seq) == vehicle_next => {
                        got[it.seq as usize] = Some(MissionItem {
                            seq: it.seq,
                            frame: it.frame,
                            command: it.command,
                            params: [it.param1, it.param2, it.param3, it.param4],
                            x: it.x,
                            y: it.y,
                            z: it.z,
                        });
                        if (it.seq as usize) + 1 == got.len() {
                            replies.push(ack(MavMissionResult::MAV_MISSION_ACCEPTED));
                        } else {
                            vehicle_next = Some(it.seq + 1);
                            replies.push(req(it.seq + 1));
                        }
                    }
                    MavMessage::MISSION_ITEM_INT(_) => {
                        // Out of sequence: ask again for the one we need (as ArduPilot does).
                        match vehicle_next {
                            Some(n) if (n as usize) < got.len() => replies.push(req(n)),
                            _ => replies.push(ack(MavMissionResult::MAV_MISSION_ACCEPTED)),
                        }
                    }
                    _ => {}
                }
            }
            let delivered: Vec<_> = replies
                .into_iter()
                .filter(|_| !rng.random_bool(0.2))
                .collect();
            if delivered.is_empty() {
                out = timer(&mut u);
            } else {
                out = Output::default();
                for r in &delivered {
                    let o = from_ap(&mut u, r);
                    out.merge(o);
                }
            }
        }
        assert_eq!(
            outcome,
            Some(Outcome::Accepted {
                verified: false,
                started: false
            }),
            "seed {seed}"
        );
        let got: Vec<MissionItem> = got.into_iter().map(|g| g.expect("every item")).collect();
        assert_eq!(got, its, "seed {seed}");
    }
}

/// A download reads what the autopilot holds, whatever it is, and ACKs the transfer; an
/// empty mission is an empty list.
#[test]
fn download_collects_the_autopilots_items() {
    let its = items(3);
    let mut u = Upload::download(cfg());
    let o = u.start(5_000_000);
    assert!(matches!(o.send[..], [MavMessage::MISSION_REQUEST_LIST(_)]));
    assert_eq!(o.wake_at, Some(6_500_000));
    // An early tick does nothing; the due one asks again.
    assert!(u.handle(6_000_000, LinkInput::Tick).send.is_empty());
    assert!(matches!(
        timer(&mut u).send[..],
        [MavMessage::MISSION_REQUEST_LIST(_)]
    ));
    from_ap(&mut u, &count(3));
    from_ap(&mut u, &item_msg(&its[0]));
    // Out of order: not the one asked for, ignored.
    assert!(from_ap(&mut u, &item_msg(&its[2])).send.is_empty());
    from_ap(&mut u, &item_msg(&its[1]));
    let o = from_ap(&mut u, &item_msg(&its[2]));
    assert!(matches!(o.send[..], [MavMessage::MISSION_ACK(_)]));
    let Some(Outcome::Downloaded(got)) = outcome(&o) else {
        panic!("{o:?}")
    };
    let seqs: Vec<u16> = got.iter().map(|i| i.seq).collect();
    assert_eq!(seqs, vec![0, 1, 2]);
    assert_eq!(got[1].x, its[1].x);

    let mut u = Upload::download(cfg());
    u.start(0);
    let o = from_ap(&mut u, &count(0));
    assert_eq!(outcome(&o), Some(Outcome::Downloaded(vec![])));
}

fn hb(status: MavState, armed: bool) -> MavMessage {
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        mavtype: MavType::MAV_TYPE_SUBMARINE,
        autopilot: MavAutopilot::MAV_AUTOPILOT_ARDUPILOTMEGA,
        system_status: status,
        base_mode: if armed {
            MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
        } else {
            MavModeFlag::empty()
        },
        ..Default::default()
    })
}

fn text(t: &str) -> MavMessage {
    let mut b = [0u8; 50];
    b[..t.len()].copy_from_slice(t.as_bytes());
    MavMessage::STATUSTEXT(STATUSTEXT_DATA {
        severity: MavSeverity::MAV_SEVERITY_WARNING,
        text: mavlink_core::types::CharArray::new(b),
        ..Default::default()
    })
}

fn cmd_ack(command: MavCmd, r: MavResult) -> MavMessage {
    MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
        command,
        result: r,
        ..Default::default()
    })
}

fn sent_command(o: &Out) -> (MavCmd, u8) {
    match o.send.as_slice() {
        [MavMessage::COMMAND_LONG(c)] => (c.command, c.confirmation),
        other => panic!("expected one command, got {other:?}"),
    }
}

/// ArduSub right after boot: NO_SPACE while booting is retried (MISSION_COUNT again) until
/// it is up, then the upload goes through; past `boot_wait` the refusal is final.
#[test]
fn no_space_while_booting_is_retried_within_the_boot_wait() {
    let mut u = Upload::new(items(2), cfg());
    u.start(0);
    from_ap(&mut u, &hb(MavState::MAV_STATE_BOOT, false));
    for k in 0..3 {
        let o = from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_NO_SPACE));
        assert!(o.send.is_empty() && outcome(&o).is_none(), "refusal {k}");
        assert!(matches!(
            timer(&mut u).send[..],
            [MavMessage::MISSION_COUNT(_)]
        ));
    }
    from_ap(&mut u, &hb(MavState::MAV_STATE_STANDBY, false));
    from_ap(&mut u, &req(0));
    from_ap(&mut u, &req(1));
    let o = from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_ACCEPTED));
    assert!(matches!(outcome(&o), Some(Outcome::Accepted { .. })));

    // Still booting after the wait: the refusal stands.
    let mut u = Upload::new(
        items(2),
        UploadConfig {
            boot_wait: Duration::from_secs(5),
            ..cfg()
        },
    );
    u.start(0);
    from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_NO_SPACE));
    let mut refusals = 1;
    let end = loop {
        timer(&mut u);
        let o = from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_NO_SPACE));
        refusals += 1;
        if let Some(e) = outcome(&o) {
            break e;
        }
        assert!(refusals < 100);
    };
    assert_eq!(
        end,
        Outcome::Failed(UploadError::Rejected(
            MavMissionResult::MAV_MISSION_NO_SPACE
        ))
    );
    // 1.5 s between attempts: the refusals at 0, 1.5, 3, 4.5 s are retried, the one at 6 s not.
    assert_eq!(refusals, 5);
}

fn accepted_upload(c: UploadConfig) -> (Upload, Out) {
    let mut u = Upload::new(items(1), c);
    u.start(0);
    from_ap(&mut u, &req(0));
    let o = from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_ACCEPTED));
    (u, o)
}

/// The start sequence: wait for STANDBY, arm, then start; a start refused for lack of a
/// position is retried until accepted, each refusal's STATUSTEXT kept for the error.
#[test]
fn arm_sequence_waits_for_standby_arms_and_retries_the_start() {
    let c = UploadConfig {
        start: true,
        arm: true,
        ..cfg()
    };
    let mut u = Upload::new(items(1), c.clone());
    u.start(0);
    from_ap(&mut u, &hb(MavState::MAV_STATE_BOOT, false));
    from_ap(&mut u, &req(0));
    let o = from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_ACCEPTED));
    assert!(o.send.is_empty(), "waits for STANDBY: {o:?}");
    assert!(timer(&mut u).send.is_empty());
    let o = from_ap(&mut u, &hb(MavState::MAV_STATE_STANDBY, false));
    assert_eq!(sent_command(&o), (MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 0));
    let MavMessage::COMMAND_LONG(arm) = &o.send[0] else {
        unreachable!()
    };
    assert_eq!(arm.param1, 1.0);
    // Lost ACK: resent with the confirmation counted up.
    assert_eq!(
        sent_command(&timer(&mut u)),
        (MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1)
    );
    let o = from_ap(
        &mut u,
        &cmd_ack(
            MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
            MavResult::MAV_RESULT_ACCEPTED,
        ),
    );
    assert_eq!(sent_command(&o), (MavCmd::MAV_CMD_MISSION_START, 0));
    for _ in 0..3 {
        from_ap(&mut u, &text("AUTO requires position"));
        let o = from_ap(
            &mut u,
            &cmd_ack(MavCmd::MAV_CMD_MISSION_START, MavResult::MAV_RESULT_FAILED),
        );
        assert!(o.send.is_empty() && outcome(&o).is_none());
        assert_eq!(
            sent_command(&timer(&mut u)),
            (MavCmd::MAV_CMD_MISSION_START, 0)
        );
    }
    let o = from_ap(
        &mut u,
        &cmd_ack(
            MavCmd::MAV_CMD_MISSION_START,
            MavResult::MAV_RESULT_ACCEPTED,
        ),
    );
    assert_eq!(
        outcome(&o),
        Some(Outcome::Accepted {
            verified: false,
            started: true
        })
    );

    // Armed already: straight to the start.
    let mut u = Upload::new(items(1), c.clone());
    u.start(0);
    from_ap(&mut u, &hb(MavState::MAV_STATE_ACTIVE, true));
    from_ap(&mut u, &req(0));
    let o = from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_ACCEPTED));
    assert_eq!(sent_command(&o), (MavCmd::MAV_CMD_MISSION_START, 0));

    // Without the sequence a refused start is final and carries the autopilot's text.
    let (mut u, _) = accepted_upload(UploadConfig {
        start: true,
        ..cfg()
    });
    from_ap(&mut u, &text("AUTO requires position"));
    let o = from_ap(
        &mut u,
        &cmd_ack(MavCmd::MAV_CMD_MISSION_START, MavResult::MAV_RESULT_FAILED),
    );
    let Some(Outcome::Failed(e)) = outcome(&o) else {
        panic!("{o:?}")
    };
    assert_eq!(
        e.to_string(),
        "autopilot refused MAV_CMD_MISSION_START: MAV_RESULT_FAILED (autopilot says: AUTO requires position)"
    );

    // Never STANDBY within the wait: NotReady, naming the state.
    let mut u = Upload::new(
        items(1),
        UploadConfig {
            boot_wait: Duration::from_secs(3),
            ..c
        },
    );
    u.start(0);
    from_ap(&mut u, &hb(MavState::MAV_STATE_BOOT, false));
    from_ap(&mut u, &req(0));
    from_ap(&mut u, &ack(MavMissionResult::MAV_MISSION_ACCEPTED));
    let e = loop {
        if let Some(Outcome::Failed(e)) = outcome(&timer(&mut u)) {
            break e;
        }
    };
    assert!(
        matches!(
            e,
            UploadError::NotReady {
                status: Some(MavState::MAV_STATE_BOOT),
                ..
            }
        ),
        "{e}"
    );
}

//! Scripted event sequences through the mission machine.

use super::*;
use crate::policy::PolicyKind;

fn settings(kind: PolicyKind, cycles: usize, initial: usize, budget: usize) -> MissionSettings {
    MissionSettings {
        budget,
        initial: (0..initial)
            .map(|i| Dive::new([0.0, i as f64], [10.0, i as f64]))
            .collect(),
        policy: PolicyConfig {
            kind,
            cycles,
            ..Default::default()
        },
        upload_attempts: 3,
        upload_retry_ms: 2000,
        speed_mps: 1.0,
        dive_slack_ms: 600_000,
    }
}

/// The vehicle's side of the script.
trait Script {
    /// The autopilot accepted and started upload `upload`.
    fn accepted(&mut self, upload: u32) -> Vec<Action>;
    /// Dive `index` of upload `upload` ended at the surface.
    fn dive_ended(&mut self, upload: u32, index: usize) -> Vec<Action>;
}

impl Script for Machine {
    fn accepted(&mut self, upload: u32) -> Vec<Action> {
        self.handle(Event::Uploaded {
            upload,
            result: Ok(()),
        })
    }

    fn dive_ended(&mut self, upload: u32, index: usize) -> Vec<Action> {
        self.handle(Event::Surfaced { upload, index })
    }
}

fn planned(n: usize, tag: f64) -> Vec<Dive> {
    (0..n)
        .map(|i| Dive::new([tag, i as f64], [tag + 5.0, i as f64]))
        .collect()
}

/// Fly a whole mission, answering every action like a well-behaved vehicle and worker (the
/// worker always re-plans with fresh dives tagged by the plan count). Returns the uploads'
/// sizes, the decision points (dives done) and the final status.
fn fly(m: &mut Machine) -> (Vec<usize>, Vec<usize>, String) {
    let mut queue = m.handle(Event::AutopilotFound);
    let (mut uploads, mut decides) = (vec![], vec![]);
    let mut plan_id = 0;
    for _ in 0..1000 {
        let Some(a) = queue.first().cloned() else {
            break;
        };
        queue.remove(0);
        match a {
            Action::Upload { upload, dives } => {
                uploads.push(dives.len());
                queue.extend(m.accepted(upload));
                for index in 0..dives.len() {
                    queue.extend(m.dive_ended(upload, index));
                }
            }
            Action::Decide(DecideRequest {
                gen, done, to_plan, ..
            }) => {
                decides.push(done);
                plan_id += 1;
                queue.extend(m.handle(Event::Decided {
                    gen,
                    choice: Choice::Replan,
                    plan_id: Some(plan_id),
                    dives: planned(to_plan, plan_id as f64 * 100.0),
                }));
            }
            Action::Finish { status } => return (uploads, decides, status),
            _ => {}
        }
    }
    panic!("mission did not finish: {:?}", m.phase());
}

#[test]
fn each_policy_flies_its_budget_in_batches_that_end_at_decision_points() {
    for (kind, cycles, uploads, decides) in [
        (PolicyKind::Preplanned, 0, vec![3, 6], vec![3]),
        (
            PolicyKind::Replan,
            0,
            vec![3, 1, 1, 1, 1, 1, 1],
            vec![3, 4, 5, 6, 7, 8],
        ),
        (
            PolicyKind::Selective,
            0,
            vec![3, 1, 1, 1, 1, 1, 1],
            vec![3, 4, 5, 6, 7, 8],
        ),
        (PolicyKind::Cycles, 1, vec![3, 3, 3], vec![3, 6]),
        (PolicyKind::Cycles, 2, vec![3, 2, 2, 2], vec![3, 5, 7]),
    ] {
        let mut m = Machine::new(settings(kind, cycles, 3, 9));
        let (u, d, status) = fly(&mut m);
        assert_eq!(status, "completed", "{kind:?}");
        assert_eq!(u, uploads, "{kind:?} uploads");
        assert_eq!(d, decides, "{kind:?} decision points");
        assert_eq!(m.flown().len(), 9);
        assert!(m.flown()[..3].iter().all(|d| d.source == Source::Initial));
        assert!(m.flown()[3..].iter().all(|d| d.source == Source::Planned));
        // Planned dives come from the plan made at the last decision before them.
        let ids: Vec<u32> = m.flown()[3..].iter().map(|d| d.plan_id.unwrap()).collect();
        assert!(ids.windows(2).all(|w| w[0] <= w[1]), "{ids:?}");
        assert_eq!(m.plans() as usize, decides.len());
    }
}

#[test]
fn initial_survey_alone_spends_a_small_budget() {
    let mut m = Machine::new(settings(PolicyKind::Replan, 0, 3, 2));
    let (u, d, status) = fly(&mut m);
    assert_eq!((u, d, status.as_str()), (vec![2], vec![], "completed"));
}

#[test]
fn selective_keep_flies_the_kept_remainder() {
    let mut m = Machine::new(settings(PolicyKind::Selective, 0, 1, 4));
    let a = m.handle(Event::AutopilotFound);
    assert!(matches!(&a[..], [Action::Upload { upload: 1, dives }] if dives.len() == 1));
    m.accepted(1);
    let a = m.dive_ended(1, 0);
    let Some(Action::Decide(DecideRequest { gen, first, .. })) = a.last().cloned() else {
        panic!("{a:?}")
    };
    assert!(first);
    let plan = planned(3, 50.0);
    let a = m.handle(Event::Decided {
        gen,
        choice: Choice::Replan,
        plan_id: Some(1),
        dives: plan.clone(),
    });
    assert_eq!(
        a,
        vec![Action::Upload {
            upload: 2,
            dives: vec![plan[0]]
        }]
    );
    m.accepted(2);
    let a = m.dive_ended(2, 0);
    let Some(Action::Decide(DecideRequest {
        gen, first, kept, ..
    })) = a.last().cloned()
    else {
        panic!("{a:?}")
    };
    assert!(!first);
    assert_eq!(kept, plan[1..].to_vec());
    let a = m.handle(Event::Decided {
        gen,
        choice: Choice::Keep,
        plan_id: None,
        dives: vec![],
    });
    assert_eq!(
        a,
        vec![Action::Upload {
            upload: 3,
            dives: vec![plan[1]]
        }]
    );
}

#[test]
fn stale_answers_and_duplicate_surfacings_are_ignored() {
    let mut m = Machine::new(settings(PolicyKind::Replan, 0, 2, 4));
    m.handle(Event::AutopilotFound);
    m.accepted(1);
    assert_eq!(m.dive_ended(1, 0), vec![Action::Snapshot { done: 1 }]);
    assert!(m
        .handle(Event::Surfaced {
            upload: 1,
            index: 0
        })
        .is_empty());
    // Another upload's surfacing does not count.
    assert!(m
        .handle(Event::Surfaced {
            upload: 7,
            index: 1
        })
        .is_empty());
    let a = m.dive_ended(1, 1);
    let Some(Action::Decide(DecideRequest { gen, .. })) = a.last().cloned() else {
        panic!("{a:?}")
    };
    assert!(m
        .handle(Event::Decided {
            gen: gen + 1,
            choice: Choice::Replan,
            plan_id: Some(9),
            dives: planned(2, 0.0),
        })
        .is_empty());
    assert_eq!(m.phase(), Phase::Deciding);
}

#[test]
fn a_missed_surfacing_is_counted_when_the_next_one_arrives() {
    let mut m = Machine::new(settings(PolicyKind::Preplanned, 0, 3, 5));
    m.handle(Event::AutopilotFound);
    m.accepted(1);
    let a = m.dive_ended(1, 1);
    assert_eq!(
        a,
        vec![Action::Snapshot { done: 1 }, Action::Snapshot { done: 2 }]
    );
}

#[test]
fn failed_uploads_are_retried_then_end_the_mission_with_the_reason() {
    let mut m = Machine::new(settings(PolicyKind::Replan, 0, 2, 4));
    m.handle(Event::AutopilotFound);
    for attempt in 1..=3 {
        let a = m.handle(Event::Uploaded {
            upload: 1,
            result: Err("no answer".into()),
        });
        if attempt < 3 {
            assert!(a.contains(&Action::Wake { after_ms: 2000 }), "{a:?}");
            assert_eq!(m.phase(), Phase::RetryWait);
            let a = m.handle(Event::Tick);
            assert!(matches!(&a[..], [Action::Upload { upload: 1, dives }] if dives.len() == 2));
        } else {
            assert_eq!(
                a,
                vec![Action::Finish {
                    status: "upload failed after 3 attempts: no answer".into()
                }]
            );
        }
    }
    assert_eq!(m.phase(), Phase::Done);
    assert!(m.handle(Event::AutopilotFound).is_empty());
}

#[test]
fn a_rebooted_autopilot_gets_the_rest_of_the_batch_again() {
    let mut m = Machine::new(settings(PolicyKind::Preplanned, 0, 3, 3));
    m.handle(Event::AutopilotFound);
    m.accepted(1);
    m.dive_ended(1, 0);
    assert!(!m.handle(Event::AutopilotLost).is_empty());
    assert_eq!(
        m.handle(Event::AutopilotFound),
        vec![Action::CheckMission { upload: 1 }]
    );
    // Still holds it (a silent link, not a reboot): carry on.
    assert!(m
        .handle(Event::MissionCheck {
            upload: 1,
            holds_mission: true
        })
        .is_empty());
    m.handle(Event::AutopilotLost);
    m.handle(Event::AutopilotFound);
    let a = m.handle(Event::MissionCheck {
        upload: 1,
        holds_mission: false,
    });
    let Some(Action::Upload { upload: 2, dives }) = a.last().cloned() else {
        panic!("{a:?}")
    };
    assert_eq!(dives.len(), 2, "dives 2 and 3 again, dive 1 is flown");
    m.accepted(2);
    m.dive_ended(2, 0);
    let a = m.dive_ended(2, 1);
    assert_eq!(
        a.last(),
        Some(&Action::Finish {
            status: "completed".into()
        })
    );
    assert_eq!(m.flown().len(), 3);
}

#[test]
fn planning_failure_falls_back_to_the_kept_plan_or_ends() {
    let mut m = Machine::new(settings(PolicyKind::Replan, 0, 1, 3));
    m.handle(Event::AutopilotFound);
    m.accepted(1);
    let a = m.dive_ended(1, 0);
    let Some(Action::Decide(DecideRequest { gen, .. })) = a.last().cloned() else {
        panic!()
    };
    let a = m.handle(Event::PlanFailed {
        gen,
        error: "no candidates".into(),
    });
    assert_eq!(
        a,
        vec![Action::Finish {
            status: "planning failed: no candidates".into()
        }]
    );
}

#[test]
fn stop_ends_at_any_point() {
    let mut m = Machine::new(settings(PolicyKind::Replan, 0, 2, 4));
    assert_eq!(
        m.handle(Event::Stop),
        vec![Action::Finish {
            status: "interrupted".into()
        }]
    );
    assert_eq!(m.status(), Some("interrupted"));
}

/// A surfacing never reported does not hang the mission: after twice the batch's flying
/// time plus the slack the mission is read back, and after a second wait it ends, saying so.
/// A dive that does end meanwhile re-arms the deadline for the rest.
#[test]
fn a_surfacing_never_heard_gets_a_read_back_then_ends_the_mission() {
    // Two initial dives of 10 m, 1 m apart, flown the same way: 2 × (10 + √101 + 10) s + 600 s.
    let mut m = Machine::new(settings(PolicyKind::Preplanned, 0, 2, 4));
    m.handle(Event::AutopilotFound);
    let a = m.accepted(1);
    assert_eq!(a, vec![Action::Wake { after_ms: 660_099 }]);
    // Dive 1 ends in time: the next deadline covers dive 2 only (transit √101 m + 10 m).
    m.dive_ended(1, 0);
    assert_eq!(
        m.handle(Event::Tick),
        vec![Action::Wake { after_ms: 640_099 }]
    );
    let a = m.handle(Event::Tick);
    assert!(a.contains(&Action::CheckMission { upload: 1 }), "{a:?}");
    assert!(a.contains(&Action::Wake { after_ms: 640_099 }), "{a:?}");
    // The autopilot still holds the mission: nothing changes until the second deadline.
    assert!(m
        .handle(Event::MissionCheck {
            upload: 1,
            holds_mission: true
        })
        .is_empty());
    let a = m.handle(Event::Tick);
    match &a[..] {
        [Action::Finish { status }] => {
            assert!(status.starts_with("dive 2 was not seen ending"), "{status}")
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(m.phase(), Phase::Done);
    assert_eq!(m.flown().len(), 1);
}

/// A restart carries on from the journaled state: a batch in flight is read back and followed
/// (no upload) or uploaded again (lost), a pending decision is taken again, flown dives stay
/// flown and the budget counts them.
#[test]
fn a_restored_machine_follows_or_reuploads_its_batch_and_redecides() {
    let mut m = Machine::new(settings(PolicyKind::Preplanned, 0, 3, 5));
    m.handle(Event::AutopilotFound);
    m.accepted(1);
    m.dive_ended(1, 0);
    let saved = m.saved();
    let json = serde_json::to_string(&saved).unwrap();
    let back: Saved = serde_json::from_str(&json).unwrap();
    assert_eq!(back, saved);
    for holds in [true, false] {
        let mut r = Machine::restore(settings(PolicyKind::Preplanned, 0, 3, 5), back.clone());
        assert_eq!(r.flown().len(), 1);
        assert_eq!(r.resumed_batch().map(|(u, d)| (u, d.len())), Some((1, 2)));
        let a = r.handle(Event::AutopilotFound);
        assert!(a.contains(&Action::CheckMission { upload: 1 }), "{a:?}");
        assert_eq!(r.phase(), Phase::Resuming);
        let a = r.handle(Event::MissionCheck {
            upload: 1,
            holds_mission: holds,
        });
        if holds {
            assert!(a.contains(&Action::Adopt { upload: 1 }), "{a:?}");
            assert_eq!(r.phase(), Phase::Diving);
            // The autopilot's own progress: dive 2 of the restored batch (index 0) ends.
            let a = r.dive_ended(1, 0);
            assert_eq!(a, vec![Action::Snapshot { done: 2 }]);
        } else {
            // Uploaded again as upload 2: the two dives left, nothing flown twice.
            assert!(
                a.iter()
                    .any(|x| matches!(x, Action::Upload { upload: 2, dives } if dives.len() == 2)),
                "{a:?}"
            );
            assert_eq!(r.flown().len(), 1);
        }
    }
    // Restored at a decision point: the decision is asked for again once the autopilot is found.
    let mut d = Machine::new(settings(PolicyKind::Replan, 0, 1, 3));
    d.handle(Event::AutopilotFound);
    d.accepted(1);
    d.dive_ended(1, 0);
    assert_eq!(d.phase(), Phase::Deciding);
    let mut r = Machine::restore(settings(PolicyKind::Replan, 0, 1, 3), d.saved());
    let a = r.handle(Event::AutopilotFound);
    assert!(
        matches!(
            &a[..],
            [Action::Decide(DecideRequest {
                done: 1,
                to_plan: 2,
                ..
            })]
        ),
        "{a:?}"
    );
    // A finished mission stays finished.
    let mut f = Machine::new(settings(PolicyKind::Preplanned, 0, 1, 1));
    f.handle(Event::AutopilotFound);
    f.accepted(1);
    f.dive_ended(1, 0);
    let r = Machine::restore(settings(PolicyKind::Preplanned, 0, 1, 1), f.saved());
    assert_eq!((r.phase(), r.status()), (Phase::Done, Some("completed")));
}

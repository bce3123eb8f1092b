//! The mission state machine: waiting for the autopilot → initial survey → diving → surfaced
//! (dive k done, judged from depth by the link's monitor) → policy decision → planning →
//! upload → … → budget spent → done. Pure: [`Event`]s in, [`Action`]s out, time passed in.
//!
//! The vehicle never flies a stale plan: each upload holds the dives up to the next decision
//! point only, so at a decision point the vehicle waits at the surface for the decision.

use serde::{Deserialize, Serialize};

use crate::plan::Dive;
use crate::policy::{Choice, PolicyConfig};

/// Where a flown dive came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    /// The initial survey.
    Initial,
    /// Chosen by the planner.
    Planned,
}

/// A dive in flight order, flown or to fly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionDive {
    /// Start point `[x, y]`, local m.
    pub start: [f64; 2],
    /// End point `[x, y]`, local m.
    pub end: [f64; 2],
    /// Initial survey or planned.
    pub source: Source,
    /// The plan it came from (`plans/NNN.json`), for planned dives.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plan_id: Option<u32>,
}

impl MissionDive {
    /// The dive as a plan dive (start and end).
    pub fn dive(&self) -> Dive {
        Dive::new(self.start, self.end)
    }
}

/// What the machine is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// No autopilot heard yet (or it was lost).
    WaitingAutopilot,
    /// Uploading a batch.
    Uploading,
    /// Uploaded and started; waiting for the dives of the batch to end at the surface.
    Diving,
    /// Restarted with a batch in flight: reading back whether the autopilot still flies it.
    Resuming,
    /// At a decision point: waiting for the worker's decision (and plan).
    Deciding,
    /// An upload failed; waiting to try again.
    RetryWait,
    /// The budget is spent, or the mission stopped.
    Done,
}

/// Inputs.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The autopilot's heartbeat was heard.
    AutopilotFound,
    /// The autopilot's heartbeat was lost.
    AutopilotLost,
    /// The outcome of upload `upload` (and its start).
    Uploaded {
        /// The upload id.
        upload: u32,
        /// `Err` with the reason when it failed.
        result: Result<(), String>,
    },
    /// Dive `index` of upload `upload` ended at the surface.
    Surfaced {
        /// The upload id.
        upload: u32,
        /// 0-based index of the dive in the upload.
        index: usize,
    },
    /// After the autopilot came back: whether it still holds our mission.
    MissionCheck {
        /// The upload id asked about.
        upload: u32,
        /// Whether the autopilot holds that mission.
        holds_mission: bool,
    },
    /// The worker's answer to [`Action::Decide`] `gen`: the dives to fly from here.
    Decided {
        /// The request's tag.
        gen: u64,
        /// Keep the remainder or fly the fresh plan.
        choice: Choice,
        /// The plan file's number (`plans/NNN.json`) when a plan was written.
        plan_id: Option<u32>,
        /// The dives to fly from here.
        dives: Vec<Dive>,
    },
    /// The worker could not plan at `gen`.
    PlanFailed {
        /// The request's tag.
        gen: u64,
        /// Why planning failed.
        error: String,
    },
    /// Time passes (for retries).
    Tick,
    /// Stop now (signal).
    Stop,
}

/// Outputs, for the daemon shell to carry out.
#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    /// Upload (and start) these dives as upload `upload`.
    Upload {
        /// The upload id.
        upload: u32,
        /// The dives, in flight order.
        dives: Vec<Dive>,
    },
    /// Dive `done` (1-based count of dives flown) ended: refresh the map and snapshot it.
    Snapshot {
        /// Dives flown, 1-based count.
        done: usize,
    },
    /// Decide at the surfacing after `done` dives (the worker's job as it is).
    Decide(DecideRequest),
    /// The autopilot came back after a loss: ask whether it still holds upload `upload`.
    CheckMission {
        /// The upload id.
        upload: u32,
    },
    /// After a restart the autopilot was found flying upload `upload`: follow it (its
    /// progress reports refer to our mission, so "complete" can be trusted at once).
    Adopt {
        /// The upload id.
        upload: u32,
    },
    /// Arm a wake-up (a [`Event::Tick`]) after this many ms.
    Wake {
        /// Delay, ms.
        after_ms: u64,
    },
    /// Tell the operator (STATUSTEXT) and the log.
    Say(String),
    /// The mission is over; `status` is `"completed"` or the reason.
    Finish {
        /// `completed` or the reason.
        status: String,
    },
}

/// A decision to take at a surfacing: keep `kept` or plan `to_plan` dives fresh, after
/// `done` dives (`flown`); `first` when no plan was made yet; `gen` tags the answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecideRequest {
    /// Tags the answer ([`Event::Decided`] carries it back).
    pub gen: u64,
    /// Dives flown so far.
    pub done: usize,
    /// No plan was made yet.
    pub first: bool,
    /// The dives chosen but not flown yet (the kept remainder).
    pub kept: Vec<Dive>,
    /// Dives a fresh plan must hold (the budget left).
    pub to_plan: usize,
    /// The dives flown, in order.
    pub flown: Vec<Dive>,
}

/// Fixed settings of a mission.
#[derive(Debug, Clone)]
pub struct MissionSettings {
    /// Dives in all, initial survey included.
    pub budget: usize,
    /// The initial survey's dives (cut to the budget).
    pub initial: Vec<Dive>,
    /// When to re-plan.
    pub policy: PolicyConfig,
    /// Upload attempts per batch of dives before the mission ends with an error.
    pub upload_attempts: u32,
    /// Wait between upload attempts, ms.
    pub upload_retry_ms: u64,
    /// Vehicle speed, m/s: a batch's dives must end within twice their flying time at this
    /// speed plus `dive_slack_ms`, else the mission is read back.
    pub speed_mps: f64,
    /// Slack of that surfacing deadline, ms.
    pub dive_slack_ms: u64,
}

/// What a restart needs to carry on: journaled after every change, restored by
/// [`Machine::restore`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Saved {
    /// The phase.
    pub phase: Phase,
    /// Dives flown, in order.
    pub flown: Vec<MissionDive>,
    /// Dives chosen but not flown yet, in flight order.
    pub pending: Vec<MissionDive>,
    /// Id of the batch uploaded (or being uploaded).
    pub upload: u32,
    /// That batch's dives.
    pub batch: Vec<MissionDive>,
    /// Dives of that batch flown so far (the rest are still to fly).
    pub batch_done: usize,
    /// Plans made.
    pub plans: u32,
    /// How the mission ended, once it has.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub status: Option<String>,
}

/// The mission state machine.
#[derive(Debug, Clone)]
pub struct Machine {
    s: MissionSettings,
    phase: Phase,
    flown: Vec<MissionDive>,
    /// Dives chosen but not flown yet, in flight order.
    pending: Vec<MissionDive>,
    /// The batch uploaded (or being uploaded): its id and dives.
    upload: u32,
    batch: Vec<MissionDive>,
    /// Dives of the batch finished.
    batch_done: usize,
    attempts: u32,
    gen: u64,
    lost: bool,
    plans: u32,
    status: Option<String>,
    /// The surfacing deadline armed while diving: (upload, dives of it done, deadlines missed).
    watch: Option<(u32, usize, u32)>,
    /// Restored at a decision point whose decision was not taken: decide once the autopilot
    /// is found.
    decide_on_found: bool,
}

impl Machine {
    /// A machine waiting for the autopilot, the initial survey pending.
    pub fn new(mut s: MissionSettings) -> Self {
        s.initial.truncate(s.budget);
        let pending = s
            .initial
            .iter()
            .map(|d| MissionDive {
                start: d.start,
                end: d.end,
                source: Source::Initial,
                plan_id: None,
            })
            .collect();
        Machine {
            s,
            phase: Phase::WaitingAutopilot,
            flown: Vec::new(),
            pending,
            upload: 0,
            batch: Vec::new(),
            batch_done: 0,
            attempts: 0,
            gen: 0,
            lost: false,
            plans: 0,
            status: None,
            watch: None,
            decide_on_found: false,
        }
    }

    /// The state to journal (see [`Saved`]).
    pub fn saved(&self) -> Saved {
        Saved {
            phase: self.phase,
            flown: self.flown.clone(),
            pending: self.pending.clone(),
            upload: self.upload,
            batch: self.batch.clone(),
            batch_done: self.batch_done,
            plans: self.plans,
            status: self.status.clone(),
        }
    }

    /// Carry on after a restart from the last journaled state. Dives flown stay flown (the
    /// budget counts them); a batch that was uploading or in flight is checked against what
    /// the autopilot holds once it is found — followed if it still flies it, uploaded again
    /// otherwise; a decision that was pending is taken again; a finished mission stays
    /// finished.
    pub fn restore(s: MissionSettings, saved: Saved) -> Self {
        let mut m = Machine::new(s);
        m.flown = saved.flown;
        m.pending = saved.pending;
        m.upload = saved.upload;
        m.plans = saved.plans;
        match saved.phase {
            Phase::Done => {
                m.phase = Phase::Done;
                m.status = saved.status.or_else(|| Some("completed".into()));
            }
            Phase::Uploading | Phase::RetryWait | Phase::Diving | Phase::Resuming => {
                m.batch = saved.batch[saved.batch_done.min(saved.batch.len())..].to_vec();
            }
            Phase::Deciding => m.decide_on_found = true,
            Phase::WaitingAutopilot => {}
        }
        m
    }

    /// Whether a restored batch waits to be checked against the autopilot (its id and dives).
    pub fn resumed_batch(&self) -> Option<(u32, &[MissionDive])> {
        (self.phase == Phase::WaitingAutopilot && !self.batch.is_empty())
            .then_some((self.upload, &self.batch[..]))
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Dives flown, in order.
    pub fn flown(&self) -> &[MissionDive] {
        &self.flown
    }

    /// Dives chosen but not flown yet, in flight order.
    pub fn pending(&self) -> &[MissionDive] {
        &self.pending
    }

    /// Dives in all.
    pub fn budget(&self) -> usize {
        self.s.budget
    }

    /// The current upload id and its dives.
    pub fn batch(&self) -> (u32, &[MissionDive]) {
        (self.upload, &self.batch)
    }

    /// Plans made so far (the last plan id).
    pub fn plans(&self) -> u32 {
        self.plans
    }

    /// How the mission ended (`completed` or the reason), once it has.
    pub fn status(&self) -> Option<&str> {
        self.status.as_deref()
    }

    /// Take one event; the actions to carry out, in order.
    pub fn handle(&mut self, ev: Event) -> Vec<Action> {
        if self.phase == Phase::Done {
            return vec![];
        }
        match ev {
            Event::Stop => self.finish("interrupted"),
            Event::AutopilotLost => {
                self.lost = true;
                vec![Action::Say("autopilot lost; waiting for it".into())]
            }
            Event::AutopilotFound => {
                let was_lost = std::mem::replace(&mut self.lost, false);
                match self.phase {
                    Phase::WaitingAutopilot if !self.batch.is_empty() => {
                        self.phase = Phase::Resuming;
                        vec![
                            Action::Say(format!(
                                "resuming: does the autopilot still fly upload {}?",
                                self.upload
                            )),
                            Action::CheckMission {
                                upload: self.upload,
                            },
                        ]
                    }
                    Phase::WaitingAutopilot if self.decide_on_found => {
                        self.decide_on_found = false;
                        self.decide()
                    }
                    Phase::WaitingAutopilot => self.next_batch(),
                    Phase::Diving if was_lost => vec![Action::CheckMission {
                        upload: self.upload,
                    }],
                    _ => vec![],
                }
            }
            Event::MissionCheck {
                upload,
                holds_mission,
            } => {
                if upload != self.upload {
                    return vec![];
                }
                if self.phase == Phase::Resuming {
                    if holds_mission {
                        self.phase = Phase::Diving;
                        self.batch_done = 0;
                        return vec![
                            Action::Say(format!(
                                "resumed: the autopilot flies upload {upload}; following it"
                            )),
                            Action::Adopt { upload },
                            self.arm_watch(0),
                        ];
                    }
                    let mut p = std::mem::take(&mut self.batch);
                    p.append(&mut self.pending);
                    self.pending = p;
                    let mut a = vec![Action::Say(format!(
                        "resuming: the autopilot does not hold upload {upload}; uploading the {} dive(s) again",
                        self.pending.len().min(self.s.budget - self.flown.len())
                    ))];
                    a.extend(self.next_batch());
                    return a;
                }
                if self.phase != Phase::Diving || holds_mission {
                    return vec![];
                }
                // The autopilot came back without our mission (a reboot): fly what is left
                // of the batch again; the interrupted dive is flown again from its start.
                let rest: Vec<MissionDive> = self.batch[self.batch_done..].to_vec();
                let mut a = vec![Action::Say(format!(
                    "autopilot lost the mission; uploading the {} dive(s) left again",
                    rest.len()
                ))];
                let mut p = rest;
                p.append(&mut self.pending);
                self.pending = p;
                a.extend(self.next_batch());
                a
            }
            Event::Uploaded { upload, result } => {
                if upload != self.upload || self.phase != Phase::Uploading {
                    return vec![];
                }
                match result {
                    Ok(()) => {
                        self.phase = Phase::Diving;
                        self.attempts = 0;
                        vec![self.arm_watch(0)]
                    }
                    Err(e) if self.attempts < self.s.upload_attempts => {
                        self.phase = Phase::RetryWait;
                        vec![
                            Action::Say(format!(
                                "upload {upload} failed ({e}); attempt {} of {} in {:.1} s",
                                self.attempts + 1,
                                self.s.upload_attempts,
                                self.s.upload_retry_ms as f64 / 1000.0
                            )),
                            Action::Wake {
                                after_ms: self.s.upload_retry_ms,
                            },
                        ]
                    }
                    Err(e) => self.finish(&format!(
                        "upload failed after {} attempts: {e}",
                        self.attempts
                    )),
                }
            }
            Event::Tick => match self.phase {
                Phase::RetryWait => {
                    self.phase = Phase::Uploading;
                    self.attempts += 1;
                    vec![Action::Upload {
                        upload: self.upload,
                        dives: self.batch.iter().map(MissionDive::dive).collect(),
                    }]
                }
                Phase::Diving => self.check_watch(),
                _ => vec![],
            },
            Event::Surfaced { upload, index } => self.surfaced(upload, index),
            Event::Decided {
                gen,
                choice,
                plan_id,
                dives,
            } => {
                if gen != self.gen || self.phase != Phase::Deciding {
                    return vec![];
                }
                if choice == Choice::Replan {
                    if let Some(id) = plan_id {
                        self.plans = self.plans.max(id);
                    }
                    self.pending = dives
                        .iter()
                        .map(|d| MissionDive {
                            start: d.start,
                            end: d.end,
                            source: Source::Planned,
                            plan_id,
                        })
                        .collect();
                }
                let left = self.s.budget - self.flown.len();
                self.pending.truncate(left);
                if self.pending.is_empty() {
                    return self.finish("no dive left to fly: the planner found none");
                }
                self.next_batch()
            }
            Event::PlanFailed { gen, error } => {
                if gen != self.gen || self.phase != Phase::Deciding {
                    return vec![];
                }
                if self.pending.is_empty() {
                    self.finish(&format!("planning failed: {error}"))
                } else {
                    let mut a = vec![Action::Say(format!(
                        "planning failed ({error}); flying the kept plan"
                    ))];
                    a.extend(self.next_batch());
                    a
                }
            }
        }
    }

    fn surfaced(&mut self, upload: u32, index: usize) -> Vec<Action> {
        if upload != self.upload || self.phase != Phase::Diving || index < self.batch_done {
            return vec![];
        }
        let mut out = vec![];
        // A missed surfacing (the link was down) counts once the next one is seen.
        while self.batch_done <= index && self.batch_done < self.batch.len() {
            self.flown.push(self.batch[self.batch_done].clone());
            self.batch_done += 1;
            out.push(Action::Snapshot {
                done: self.flown.len(),
            });
        }
        let done = self.flown.len();
        if done >= self.s.budget {
            out.extend(self.finish("completed"));
            return out;
        }
        if self.batch_done < self.batch.len() {
            return out;
        }
        let initial = self.s.initial.len();
        if self
            .s
            .policy
            .is_decision_point(done, initial, self.s.budget)
        {
            out.extend(self.decide());
        } else {
            out.extend(self.next_batch());
        }
        out
    }

    /// At a decision point: ask the worker.
    fn decide(&mut self) -> Vec<Action> {
        let done = self.flown.len();
        if done >= self.s.budget {
            return self.finish("completed");
        }
        self.gen += 1;
        self.phase = Phase::Deciding;
        vec![Action::Decide(DecideRequest {
            gen: self.gen,
            done,
            first: self.plans == 0,
            kept: self.pending.iter().map(MissionDive::dive).collect(),
            to_plan: self.s.budget - done,
            flown: self.flown.iter().map(MissionDive::dive).collect(),
        })]
    }

    /// How long the rest of the batch may take: twice its flying time (transits included,
    /// from the last dive flown) plus the slack.
    fn batch_allowance_ms(&self) -> u64 {
        let mut at = self.flown.last().map(|d| d.end);
        let mut metres = 0.0;
        for d in &self.batch[self.batch_done..] {
            let from = at.unwrap_or(d.start);
            metres += (d.start[0] - from[0]).hypot(d.start[1] - from[1]);
            metres += (d.end[0] - d.start[0]).hypot(d.end[1] - d.start[1]);
            at = Some(d.end);
        }
        let flying_s = if self.s.speed_mps > 0.0 {
            metres / self.s.speed_mps
        } else {
            0.0
        };
        (2000.0 * flying_s) as u64 + self.s.dive_slack_ms
    }

    fn arm_watch(&mut self, missed: u32) -> Action {
        self.watch = Some((self.upload, self.batch_done, missed));
        Action::Wake {
            after_ms: self.batch_allowance_ms(),
        }
    }

    /// The surfacing deadline passed: fine if a dive ended meanwhile; else read the mission
    /// back once (a lost mission is uploaded again), and end the mission the second time.
    fn check_watch(&mut self) -> Vec<Action> {
        let Some((upload, done, missed)) = self.watch else {
            return vec![];
        };
        if upload != self.upload || done < self.batch_done {
            return vec![self.arm_watch(0)];
        }
        let dive = self.flown.len() + 1;
        let waited_s = self.batch_allowance_ms() as f64 / 1000.0;
        if missed == 0 {
            vec![
                Action::Say(format!(
                    "dive {dive} not seen at the surface after {waited_s:.0} s; reading the mission back"
                )),
                Action::CheckMission { upload },
                self.arm_watch(1),
            ]
        } else {
            self.finish(&format!(
                "dive {dive} was not seen ending at the surface within 2 × {waited_s:.0} s (the autopilot holds the mission; its surfacing was never reported)"
            ))
        }
    }

    /// Upload the pending dives up to the next decision point.
    fn next_batch(&mut self) -> Vec<Action> {
        if self.pending.is_empty() {
            return self.finish("no dive left to fly");
        }
        let initial = self.s.initial.len();
        let done = self.flown.len();
        let mut n = 0;
        while n < self.pending.len() {
            n += 1;
            if self
                .s
                .policy
                .is_decision_point(done + n, initial, self.s.budget)
            {
                break;
            }
        }
        self.batch = self.pending.drain(..n).collect();
        self.batch_done = 0;
        self.upload += 1;
        self.attempts = 1;
        self.phase = Phase::Uploading;
        vec![Action::Upload {
            upload: self.upload,
            dives: self.batch.iter().map(MissionDive::dive).collect(),
        }]
    }

    fn finish(&mut self, status: &str) -> Vec<Action> {
        self.phase = Phase::Done;
        self.status = Some(status.to_string());
        vec![Action::Finish {
            status: status.to_string(),
        }]
    }
}

#[cfg(test)]
#[path = "machine_tests.rs"]
mod tests;

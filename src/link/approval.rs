//! Our own messages: the planner status report, and the plan-approval handshake as a pure
//! machine — BATHYPLAN_PLAN_PROPOSAL repeated until the operator answers with a matching
//! BATHYPLAN_PLAN_DECISION (approve or reject). `link.require_approval` turns it on.

use std::time::Duration;

use mavlink_core::types::CharArray;

use super::dialect::*;
use super::machine::{micros, LinkInput, Micros, Output};
use crate::plan::PlanFile;

/// BATHYPLAN_STATUS for the planner's state.
pub fn status(
    state: BathyplanState,
    plan_id: u32,
    dives_flown: u16,
    dive_budget: u16,
    total_variance: Option<f64>,
) -> MavMessage {
    MavMessage::BATHYPLAN_STATUS(BATHYPLAN_STATUS_DATA {
        state,
        plan_id,
        dives_flown,
        dive_budget,
        total_variance: total_variance.map_or(f32::NAN, |v| v as f32),
    })
}

/// The proposal for `plan` (operator station `target`, 0/0 = broadcast).
pub fn proposal(plan_id: u32, plan: &PlanFile, mission_items: u16, target: (u8, u8)) -> MavMessage {
    let length: f64 = plan.dives.iter().map(|d| d.length()).sum();
    let f = |v: Option<f64>| v.map_or(f32::NAN, |v| v as f32);
    let mut summary = format!("plan {plan_id}: {} dives, {length:.0} m", plan.dives.len());
    summary.truncate(50);
    let mut text = [0u8; 50];
    text[..summary.len()].copy_from_slice(summary.as_bytes());
    MavMessage::BATHYPLAN_PLAN_PROPOSAL(BATHYPLAN_PLAN_PROPOSAL_DATA {
        target_system: target.0,
        target_component: target.1,
        plan_id,
        dives: plan.dives.len().min(u16::MAX as usize) as u16,
        mission_items,
        length: length as f32,
        variance_before: f(plan.predicted_variance_before),
        variance_after: f(plan.predicted_variance_after),
        summary: CharArray::new(text),
    })
}

/// The operator's answer to a plan proposal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The plan may be flown.
    Approved,
    /// The plan is turned down.
    Rejected,
}

/// Waits for the operator's decision on one plan: repeats the proposal every `repeat` until
/// a BATHYPLAN_PLAN_DECISION for this plan arrives from the right sender (the station the
/// proposal is addressed to, any station for a broadcast proposal) addressed to us (or to
/// everyone).
#[derive(Debug, Clone)]
pub struct Approval {
    plan_id: u32,
    proposal: MavMessage,
    repeat_us: Micros,
    /// Our (system, component): decisions addressed elsewhere are not for us.
    us: (u8, u8),
    decided: Option<Verdict>,
    cancelled: bool,
    next_us: Micros,
}

impl Approval {
    /// Wait for a decision on `plan_id`, sending `proposal` every `repeat`; `us` is our (system,
    /// component).
    pub fn new(plan_id: u32, proposal: MavMessage, repeat: Duration, us: (u8, u8)) -> Self {
        Approval {
            plan_id,
            proposal,
            repeat_us: micros(repeat).max(1),
            us,
            decided: None,
            cancelled: false,
            next_us: 0,
        }
    }

    /// The decision, once made.
    pub fn decided(&self) -> Option<Verdict> {
        self.decided
    }

    fn pending(&self) -> bool {
        self.decided.is_none() && !self.cancelled
    }

    /// Send the proposal now; the next repeat is due `repeat` later.
    pub fn start(&mut self, now: Micros) -> Output<Verdict> {
        self.next_us = now + self.repeat_us;
        Output {
            send: vec![self.proposal.clone()],
            wake_at: Some(self.next_us),
            events: vec![],
        }
    }

    /// A decision, a tick (repeat the proposal when due: messages get lost, an operator may
    /// connect late) or a cancel (stop asking). Reports the decision once; it is final.
    pub fn handle(&mut self, now: Micros, input: LinkInput<'_>) -> Output<Verdict> {
        if !self.pending() {
            return Output::default();
        }
        let mut out = Output::default();
        match input {
            LinkInput::Message(sys, comp, msg) => {
                if let Some(d) = self.on_message(sys, comp, msg) {
                    out.events.push(d);
                    return out;
                }
            }
            LinkInput::Tick if now >= self.next_us => {
                out.send.push(self.proposal.clone());
                self.next_us = now + self.repeat_us;
            }
            LinkInput::Tick => {}
            LinkInput::Cancel => {
                self.cancelled = true;
                return out;
            }
        }
        out.wake_at = Some(self.next_us);
        out
    }

    fn on_message(&mut self, sys: u8, comp: u8, msg: &MavMessage) -> Option<Verdict> {
        let MavMessage::BATHYPLAN_PLAN_DECISION(d) = msg else {
            return None;
        };
        let (want_sys, want_comp) = match &self.proposal {
            MavMessage::BATHYPLAN_PLAN_PROPOSAL(p) => (p.target_system, p.target_component),
            _ => (0, 0),
        };
        let from_operator =
            (want_sys == 0 || sys == want_sys) && (want_comp == 0 || comp == want_comp);
        // Before the autopilot is heard our system id is 0: any system then.
        let to_us = (d.target_system == 0 || self.us.0 == 0 || d.target_system == self.us.0)
            && (d.target_component == 0 || d.target_component == self.us.1);
        if !from_operator || !to_us {
            tracing::debug!(
                sys,
                comp,
                to = ?(d.target_system, d.target_component),
                "decision from or to another station ignored"
            );
            return None;
        }
        if d.plan_id != self.plan_id {
            tracing::debug!(
                got = d.plan_id,
                want = self.plan_id,
                "decision for another plan ignored"
            );
            return None;
        }
        let decision = match d.decision {
            BathyplanPlanDecision::BATHYPLAN_PLAN_APPROVE => Verdict::Approved,
            BathyplanPlanDecision::BATHYPLAN_PLAN_REJECT => Verdict::Rejected,
        };
        tracing::info!(plan_id = self.plan_id, ?decision, "operator decided");
        self.decided = Some(decision);
        self.decided
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::codec::{Encoder, FrameDecoder};
    use crate::plan::Dive;

    fn decision(plan_id: u32, d: BathyplanPlanDecision) -> MavMessage {
        MavMessage::BATHYPLAN_PLAN_DECISION(BATHYPLAN_PLAN_DECISION_DATA {
            target_system: 1,
            target_component: 191,
            plan_id,
            decision: d,
        })
    }

    #[test]
    fn proposal_repeats_until_the_matching_decision() {
        let mut plan = PlanFile::new(vec![Dive::new([0.0, 0.0], [30.0, 40.0])]);
        plan.predicted_variance_after = Some(12.5);
        let p = proposal(7, &plan, 4, (0, 0));
        let MavMessage::BATHYPLAN_PLAN_PROPOSAL(d) = &p else {
            unreachable!()
        };
        assert_eq!((d.dives, d.length, d.variance_after), (1, 50.0, 12.5));
        assert!(d.variance_before.is_nan());
        assert_eq!(d.summary.to_str().unwrap(), "plan 7: 1 dives, 50 m");
        // Our messages survive the wire (ids ≥ 256 need MAVLink 2).
        let mut dec = FrameDecoder::new();
        dec.push(&Encoder::new(1, 191).encode(&p));
        // (Debug text: the NaN field makes `==` false by design.)
        assert_eq!(
            format!("{:?}", dec.next().unwrap().message),
            format!("{p:?}")
        );

        // Addressed to the station 255/190; we are 1/191.
        let p = proposal(7, &plan, 4, (255, 190));
        let mut a = Approval::new(7, p.clone(), Duration::from_secs(2), (1, 191));
        let o = a.start(0);
        assert_eq!((o.send.len(), o.wake_at), (1, Some(2_000_000)));
        assert!(
            a.handle(1_000_000, LinkInput::Tick).send.is_empty(),
            "not due"
        );
        let o = a.handle(2_000_000, LinkInput::Tick);
        assert!(matches!(
            o.send[..],
            [MavMessage::BATHYPLAN_PLAN_PROPOSAL(_)]
        ));
        assert_eq!(o.wake_at, Some(4_000_000));
        let approve = decision(7, BathyplanPlanDecision::BATHYPLAN_PLAN_APPROVE);
        // From another station, for another plan, or to another system: ignored.
        assert!(a.handle(0, a_msg(9, 190, &approve)).events.is_empty());
        let other_plan = decision(6, BathyplanPlanDecision::BATHYPLAN_PLAN_APPROVE);
        assert!(a.handle(0, a_msg(255, 190, &other_plan)).events.is_empty());
        let MavMessage::BATHYPLAN_PLAN_DECISION(mut d) = approve.clone() else {
            unreachable!()
        };
        d.target_system = 2;
        let elsewhere = MavMessage::BATHYPLAN_PLAN_DECISION(d);
        assert!(a.handle(0, a_msg(255, 190, &elsewhere)).events.is_empty());
        let reject = decision(7, BathyplanPlanDecision::BATHYPLAN_PLAN_REJECT);
        assert_eq!(
            a.handle(0, a_msg(255, 190, &reject)).events,
            vec![Verdict::Rejected]
        );
        assert!(a.handle(0, a_msg(255, 190, &approve)).events.is_empty());
        let o = a.handle(10_000_000, LinkInput::Tick);
        assert!(o.send.is_empty() && o.wake_at.is_none(), "decided: quiet");

        // A broadcast proposal takes the decision from any station.
        let p = proposal(8, &plan, 4, (0, 0));
        let mut a = Approval::new(8, p, Duration::from_secs(2), (1, 191));
        a.start(0);
        let approve = decision(8, BathyplanPlanDecision::BATHYPLAN_PLAN_APPROVE);
        assert_eq!(
            a.handle(0, a_msg(42, 7, &approve)).events,
            vec![Verdict::Approved]
        );
    }

    fn a_msg(sys: u8, comp: u8, m: &MavMessage) -> LinkInput<'_> {
        LinkInput::Message(sys, comp, m)
    }

    #[test]
    fn status_carries_the_planner_state() {
        let MavMessage::BATHYPLAN_STATUS(s) = status(
            BathyplanState::BATHYPLAN_STATE_SURFACED,
            3,
            2,
            6,
            Some(101.0),
        ) else {
            unreachable!()
        };
        assert_eq!(
            (s.plan_id, s.dives_flown, s.dive_budget, s.total_variance),
            (3, 2, 6, 101.0)
        );
    }
}

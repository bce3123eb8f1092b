//! The operator at a ground station on the same radio link (`[operator]`): answers each
//! BATHYPLAN_PLAN_PROPOSAL it hears with a BATHYPLAN_PLAN_DECISION after `delay_s`, from its
//! own MAVLink identity (system 255, component 190, as a ground station), so the daemon's
//! plan approval can be flown in HIL. Pure: frames in, messages out.

use std::collections::VecDeque;

use crate::link::codec::Encoder;
use crate::link::dialect::{BathyplanPlanDecision, MavMessage, BATHYPLAN_PLAN_DECISION_DATA};

use super::scenario::{OperatorAnswer, OperatorSettings};

/// The ground station's MAVLink identity.
pub const OPERATOR_ID: (u8, u8) = (255, 190);

/// The simulated ground-station operator: answers plan proposals after the configured delay.
#[derive(Debug)]
pub struct Operator {
    answer: OperatorAnswer,
    delay_us: u64,
    /// Answers due: (when, the proposer's system and component, plan, approve?).
    due: VecDeque<(u64, (u8, u8), u32, bool)>,
    /// Plans answered already (a proposal is repeated until answered).
    answered: Vec<u32>,
    /// Encodes its replies (its own MAVLink identity).
    pub encoder: Encoder,
}

impl Operator {
    /// `None` when the scenario has no operator.
    pub fn new(s: &OperatorSettings) -> Option<Self> {
        (s.answer != OperatorAnswer::None).then(|| Operator {
            answer: s.answer,
            delay_us: (s.delay_s * 1e6) as u64,
            due: VecDeque::new(),
            answered: Vec::new(),
            encoder: Encoder::new(OPERATOR_ID.0, OPERATOR_ID.1),
        })
    }

    /// A message heard on the link from `from` at `t_us`.
    pub fn hear(&mut self, t_us: u64, from: (u8, u8), msg: &MavMessage) {
        let MavMessage::BATHYPLAN_PLAN_PROPOSAL(p) = msg else {
            return;
        };
        if self.answered.contains(&p.plan_id) {
            return;
        }
        let approve = match self.answer {
            OperatorAnswer::Approve => true,
            // The first plan it is asked about is turned down, every later one approved.
            OperatorAnswer::RejectFirst => !self.answered.is_empty(),
            OperatorAnswer::None => return,
        };
        self.answered.push(p.plan_id);
        self.due
            .push_back((t_us + self.delay_us, from, p.plan_id, approve));
    }

    /// The answers due by `t_us`.
    pub fn poll(&mut self, t_us: u64) -> Vec<MavMessage> {
        let mut out = Vec::new();
        while self.due.front().is_some_and(|d| d.0 <= t_us) {
            let (_, to, plan_id, approve) = self.due.pop_front().expect("front exists");
            out.push(MavMessage::BATHYPLAN_PLAN_DECISION(
                BATHYPLAN_PLAN_DECISION_DATA {
                    target_system: to.0,
                    target_component: to.1,
                    plan_id,
                    decision: if approve {
                        BathyplanPlanDecision::BATHYPLAN_PLAN_APPROVE
                    } else {
                        BathyplanPlanDecision::BATHYPLAN_PLAN_REJECT
                    },
                },
            ));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{Dive, PlanFile};

    fn proposal(id: u32) -> MavMessage {
        let plan = PlanFile::new(vec![Dive::new([0.0, 0.0], [10.0, 0.0])]);
        crate::link::approval::proposal(id, &plan, 4, (0, 0))
    }

    #[test]
    fn rejects_the_first_plan_once_approves_the_rest_after_the_delay() {
        let mut op = Operator::new(&OperatorSettings {
            answer: OperatorAnswer::RejectFirst,
            delay_s: 2.0,
        })
        .unwrap();
        op.hear(0, (1, 191), &proposal(1));
        op.hear(500_000, (1, 191), &proposal(1)); // repeated: answered once
        assert!(op.poll(1_999_999).is_empty());
        let a = op.poll(2_000_000);
        assert_eq!(a.len(), 1);
        let MavMessage::BATHYPLAN_PLAN_DECISION(d) = &a[0] else {
            panic!("{a:?}")
        };
        assert_eq!(
            (d.target_system, d.target_component, d.plan_id),
            (1, 191, 1)
        );
        assert_eq!(d.decision, BathyplanPlanDecision::BATHYPLAN_PLAN_REJECT);
        op.hear(3_000_000, (1, 191), &proposal(2));
        let MavMessage::BATHYPLAN_PLAN_DECISION(d) = &op.poll(5_000_000)[0] else {
            panic!()
        };
        assert_eq!(d.decision, BathyplanPlanDecision::BATHYPLAN_PLAN_APPROVE);
        assert!(Operator::new(&OperatorSettings::default()).is_none());
    }
}

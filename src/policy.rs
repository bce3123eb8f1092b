//! The adaptivity policy (`[policy]`): at which surfacings the daemon may re-plan, and — where
//! it may — whether it does, decided from figures. Pure.
//!
//! - `preplanned`: plan the whole remaining budget once, after the initial survey.
//! - `replan`: re-plan the remaining budget at every surfacing (the paper's adaptive planner).
//! - `cycles`: re-plan at most `cycles` times after the first plan, evenly spread.
//! - `selective`: at every surfacing evaluate the kept remainder and a fresh plan on the new
//!   map; re-plan only when the fresh plan's predicted reduction beats the kept one's by more
//!   than `selective_gain` (relative). With fixed hyperparameters the GP variance does not
//!   depend on the measured depths, so this pays only when the model or the coverage changed.

use serde::{Deserialize, Serialize};

/// Which policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PolicyKind {
    /// Plan the remaining budget once, after the initial survey.
    Preplanned,
    /// Re-plan the remaining budget at every surfacing.
    Replan,
    /// Re-plan at most `cycles` times after the first plan, evenly spread.
    Cycles,
    /// Re-plan only when a fresh plan beats the kept remainder by more than `selective_gain`.
    Selective,
}

impl PolicyKind {
    /// The policy's name as written in `[policy] kind`.
    pub fn name(self) -> &'static str {
        match self {
            PolicyKind::Preplanned => "preplanned",
            PolicyKind::Replan => "replan",
            PolicyKind::Cycles => "cycles",
            PolicyKind::Selective => "selective",
        }
    }
}

impl std::str::FromStr for PolicyKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "preplanned" => Ok(PolicyKind::Preplanned),
            "replan" => Ok(PolicyKind::Replan),
            "cycles" => Ok(PolicyKind::Cycles),
            "selective" => Ok(PolicyKind::Selective),
            _ => Err(format!(
                "policy `{s}`: expected preplanned, replan, cycles or selective"
            )),
        }
    }
}

/// Settings of the `[policy]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PolicyConfig {
    /// Which policy decides.
    pub kind: PolicyKind,
    /// `cycles`: re-plans after the first plan.
    pub cycles: usize,
    /// `selective`: re-plan when the fresh plan's predicted reduction exceeds the kept
    /// remainder's by more than this fraction.
    pub selective_gain: f64,
    /// Re-learn the hyperparameters at each decision point (bounded by `map.learn_points`).
    pub relearn: bool,
    /// `selective`: a relative change of any hyperparameter beyond this counts as "the model
    /// changed" in the decision record.
    pub hyper_change: f64,
}

impl Default for PolicyConfig {
    fn default() -> Self {
        PolicyConfig {
            kind: PolicyKind::Replan,
            cycles: 1,
            selective_gain: 0.05,
            relearn: true,
            hyper_change: 0.1,
        }
    }
}

impl PolicyConfig {
    /// Check the ranges; the error names the key.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.selective_gain.is_finite() && self.selective_gain >= 0.0) {
            return Err(format!(
                "policy.selective_gain: must be a non-negative fraction, got {}",
                self.selective_gain
            ));
        }
        if !(self.hyper_change.is_finite() && self.hyper_change >= 0.0) {
            return Err(format!(
                "policy.hyper_change: must be a non-negative fraction, got {}",
                self.hyper_change
            ));
        }
        if self.cycles > 1000 {
            return Err(format!(
                "policy.cycles: {} is more re-plans than any budget allows",
                self.cycles
            ));
        }
        Ok(())
    }

    /// Whether the surfacing after `done` dives (of `budget`, the first `initial` of them the
    /// initial survey) is a decision point: the vehicle waits there for a plan.
    pub fn is_decision_point(&self, done: usize, initial: usize, budget: usize) -> bool {
        if done < initial || done >= budget {
            return false;
        }
        if done == initial {
            // The first plan after the initial survey: every policy needs it.
            return true;
        }
        match self.kind {
            PolicyKind::Preplanned => false,
            PolicyKind::Replan | PolicyKind::Selective => true,
            PolicyKind::Cycles => self.cycle_points(initial, budget).contains(&done),
        }
    }

    /// `cycles`: the surfacings (dives done) of the re-plans after the first plan, spread
    /// evenly over the planned dives.
    pub fn cycle_points(&self, initial: usize, budget: usize) -> Vec<usize> {
        let planned = budget.saturating_sub(initial);
        let c = self.cycles.min(planned.saturating_sub(1));
        let mut v: Vec<usize> = (1..=c)
            .map(|i| initial + (i * planned).div_ceil(c + 1))
            .filter(|&d| d > initial && d < budget)
            .collect();
        v.dedup();
        v
    }
}

/// What the decision was based on (the figures written to `decisions.jsonl`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Figures {
    /// ∑ variance × cell area of the map now, m⁴ (m² variance × m² area).
    pub total_variance: f64,
    /// Predicted reduction of the kept remainder on the new map (`None` when there is none).
    pub kept_reduction: Option<f64>,
    /// Predicted reduction of a fresh plan on the new map (`None` when none was made).
    pub fresh_reduction: Option<f64>,
    /// Largest relative change of a hyperparameter at this surfacing (0 when not re-learned).
    pub hyper_change: f64,
}

/// Keep the remainder or fly the fresh plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Choice {
    /// Fly the kept remainder of the plan.
    Keep,
    /// Fly the fresh plan.
    Replan,
}

/// A decision and its reason in words.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// Keep or re-plan.
    pub choice: Choice,
    /// Why, in words (for the decision record).
    pub reason: String,
}

impl PolicyConfig {
    /// Whether a decision point needs a fresh plan computed (all but `selective` re-plan
    /// unconditionally at their decision points; `selective` compares).
    pub fn decide(&self, first: bool, fig: &Figures, hyper_ok: bool) -> Decision {
        let fresh = fig.fresh_reduction.unwrap_or(0.0);
        if first {
            return Decision {
                choice: Choice::Replan,
                reason: "first plan after the initial survey".into(),
            };
        }
        let Some(kept) = fig.kept_reduction else {
            return Decision {
                choice: Choice::Replan,
                reason: "nothing left of the kept plan".into(),
            };
        };
        match self.kind {
            PolicyKind::Preplanned => Decision {
                choice: Choice::Keep,
                reason: "preplanned: the plan is flown as made".into(),
            },
            PolicyKind::Replan | PolicyKind::Cycles => Decision {
                choice: Choice::Replan,
                reason: format!(
                    "{}: re-plan point (fresh plan predicts {fresh:.1}, kept {kept:.1})",
                    self.kind.name()
                ),
            },
            PolicyKind::Selective => {
                let gain = if kept > 0.0 {
                    (fresh - kept) / kept
                } else if fresh > 0.0 {
                    f64::INFINITY
                } else {
                    0.0
                };
                let model = if !hyper_ok {
                    format!(
                        "; hyperparameters changed by {:.0} %",
                        100.0 * fig.hyper_change
                    )
                } else {
                    String::new()
                };
                if gain > self.selective_gain {
                    Decision {
                        choice: Choice::Replan,
                        reason: format!(
                            "fresh plan predicts {fresh:.1} against the kept {kept:.1} ({:+.1} % > {:.1} %){model}",
                            100.0 * gain,
                            100.0 * self.selective_gain
                        ),
                    }
                } else {
                    Decision {
                        choice: Choice::Keep,
                        reason: format!(
                            "kept plan predicts {kept:.1}, a fresh one {fresh:.1} ({:+.1} % ≤ {:.1} %){model}",
                            100.0 * gain,
                            100.0 * self.selective_gain
                        ),
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(kind: PolicyKind, cycles: usize) -> PolicyConfig {
        PolicyConfig {
            kind,
            cycles,
            ..Default::default()
        }
    }

    fn points(c: &PolicyConfig, initial: usize, budget: usize) -> Vec<usize> {
        (0..=budget)
            .filter(|&d| c.is_decision_point(d, initial, budget))
            .collect()
    }

    #[test]
    fn decision_points_per_policy() {
        assert_eq!(points(&cfg(PolicyKind::Preplanned, 0), 3, 9), vec![3]);
        assert_eq!(
            points(&cfg(PolicyKind::Replan, 0), 3, 9),
            vec![3, 4, 5, 6, 7, 8]
        );
        assert_eq!(points(&cfg(PolicyKind::Selective, 0), 3, 6), vec![3, 4, 5]);
        // Cycles: 0 is preplanned; 1 splits 6 planned dives in half; 2 in thirds.
        assert_eq!(points(&cfg(PolicyKind::Cycles, 0), 3, 9), vec![3]);
        assert_eq!(points(&cfg(PolicyKind::Cycles, 1), 3, 9), vec![3, 6]);
        assert_eq!(points(&cfg(PolicyKind::Cycles, 2), 3, 9), vec![3, 5, 7]);
        // More cycles than surfacings: one per surfacing, never past the budget.
        assert_eq!(points(&cfg(PolicyKind::Cycles, 50), 1, 4), vec![1, 2, 3]);
        // Initial survey spends the budget: nothing to decide.
        assert!(points(&cfg(PolicyKind::Replan, 0), 4, 4).is_empty());
    }

    #[test]
    fn cycles_match_replan_when_there_are_enough() {
        for budget in 2..15 {
            for initial in 1..budget {
                let r = points(&cfg(PolicyKind::Replan, 0), initial, budget);
                let c = points(&cfg(PolicyKind::Cycles, budget), initial, budget);
                assert_eq!(r, c, "initial {initial} budget {budget}");
                for k in 0..budget {
                    let n = points(&cfg(PolicyKind::Cycles, k), initial, budget).len();
                    assert_eq!(n, 1 + k.min(budget - initial - 1), "k {k}");
                }
            }
        }
    }

    #[test]
    fn selective_compares_the_figures() {
        let c = cfg(PolicyKind::Selective, 0);
        let fig = |kept, fresh| Figures {
            total_variance: 100.0,
            kept_reduction: Some(kept),
            fresh_reduction: Some(fresh),
            hyper_change: 0.0,
        };
        assert_eq!(c.decide(false, &fig(10.0, 10.4), true).choice, Choice::Keep);
        assert_eq!(
            c.decide(false, &fig(10.0, 10.6), true).choice,
            Choice::Replan
        );
        assert_eq!(c.decide(false, &fig(0.0, 0.0), true).choice, Choice::Keep);
        assert_eq!(c.decide(false, &fig(0.0, 1.0), true).choice, Choice::Replan);
        assert_eq!(c.decide(true, &fig(10.0, 1.0), true).choice, Choice::Replan);
        let r = cfg(PolicyKind::Replan, 0).decide(false, &fig(10.0, 1.0), true);
        assert_eq!(r.choice, Choice::Replan);
        let p = cfg(PolicyKind::Preplanned, 0).decide(false, &fig(1.0, 10.0), true);
        assert_eq!(p.choice, Choice::Keep);
        assert!(c
            .decide(false, &fig(10.0, 20.0), false)
            .reason
            .contains("hyperparameters changed"));
    }
}

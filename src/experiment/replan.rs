//! §4.3 (`experiment replan`): a square area, `2·lines` pre-run crisscross dives (`lines`
//! N–S, `lines` E–W, evenly spaced, each the square's side long) as the candidate set. Two of
//! them — the N–S and E–W lines nearest the centre — are flown first (the map needs data to
//! learn its hyperparameters from); then the budget is chosen from the other candidates:
//!
//! - `replan-k`: plan the budget, then re-plan the remaining budget `k` times, evenly spread
//!   (the daemon's `cycles` policy; `replan-0` is `preplanned`);
//! - `selective`: plan the budget, then at every surfacing plan the remaining budget afresh and
//!   adopt the fresh plan only when its predicted reduction (drop-off model, current map)
//!   beats the kept plan's by more than `selective_threshold` (the daemon's `selective`).
//!
//! The decisions are [`crate::policy`]'s, the daemon's own; unlike the daemon (`relearn`),
//! hyperparameters stay fixed, so the policies are compared under one model.

use crate::config::Config;
use crate::grid::Grid;
use crate::plan::{evaluate, plan, Dive, PlanConfig, PlanFile, PlanRequest};
use crate::policy::{Choice as PolicyChoice, Figures, PolicyConfig, PolicyKind};

use super::flight::{plan_config, step_err, Flight};
use super::metrics::Metrics;
use super::model::{describe, Model};
use super::world::World;
use super::{DepthSource, ExperimentError, ExperimentOutput, ExperimentSettings, Site};

/// The largest square centred in the site's grid, on whole cells.
pub fn square(grid: &Grid) -> Grid {
    let n = grid.nx.min(grid.ny);
    let i0 = (grid.nx - n) / 2;
    let j0 = (grid.ny - n) / 2;
    let x0 = grid.xmin + i0 as f64 * grid.res;
    let y0 = grid.ymin + j0 as f64 * grid.res;
    let side = n as f64 * grid.res;
    Grid::new(x0, y0, x0 + side, y0 + side, grid.res).expect("a sub-square of a valid grid")
}

/// `lines` N–S then `lines` E–W dives across the square, line `k` at `(k + ½)/lines` of the
/// side, flown northward and eastward.
pub fn crisscross(sq: &Grid, lines: usize) -> Vec<Dive> {
    let (x0, y0, x1, y1) = (sq.xmin, sq.ymin, sq.xmax(), sq.ymax());
    let at = |lo: f64, hi: f64, k: usize| lo + (k as f64 + 0.5) * (hi - lo) / lines as f64;
    let ns = (0..lines).map(|k| Dive::new([at(x0, x1, k), y0], [at(x0, x1, k), y1]));
    let ew = (0..lines).map(|k| Dive::new([x0, at(y0, y1, k)], [x1, at(y0, y1, k)]));
    ns.chain(ew).collect()
}

/// Re-planning policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Policy {
    /// Re-plan this many times during the budget.
    Cycles(usize),
    /// Re-plan when a fresh plan predicts more than `threshold` more reduction.
    Selective(f64),
}

impl Policy {
    /// The `[policy]` settings that make the daemon's policy behave like this one.
    pub fn config(self) -> PolicyConfig {
        let base = PolicyConfig {
            relearn: false,
            ..PolicyConfig::default()
        };
        match self {
            Policy::Cycles(0) => PolicyConfig {
                kind: PolicyKind::Preplanned,
                ..base
            },
            Policy::Cycles(k) => PolicyConfig {
                kind: PolicyKind::Cycles,
                cycles: k,
                ..base
            },
            Policy::Selective(g) => PolicyConfig {
                kind: PolicyKind::Selective,
                selective_gain: g,
                ..base
            },
        }
    }

    /// Name of the policy's runs (`replan-K`, `selective`).
    pub fn name(self) -> String {
        match self {
            Policy::Cycles(k) => format!("replan-{k}"),
            Policy::Selective(_) => "selective".into(),
        }
    }
}

fn plan_from(
    f: &Flight,
    pc: &PlanConfig,
    cands: &[Dive],
    dives: usize,
) -> Result<PlanFile, String> {
    let mut req = PlanRequest::new(dives);
    req.candidates = Some(cands.to_vec());
    req.flown = f.flown.clone();
    plan(f.map.map(), pc, &req).map_err(|e| e.to_string())
}

/// What the policies choose from: the plan settings, the candidates and the budget.
struct Choice<'a> {
    pc: &'a PlanConfig,
    cands: &'a [Dive],
    budget: usize,
}

/// Fly one policy from the base flight, its decisions taken by the daemon's
/// [`crate::policy`] (decision points, keep or re-plan), with hyperparameters held fixed.
/// Returns the flight and how many re-plans it made after the first plan.
fn fly_policy(
    policy: Policy,
    base: &Flight,
    world: &mut World<'_>,
    source: DepthSource,
    truth: &[Option<f64>],
    choice: &Choice<'_>,
) -> Result<(Flight, usize), ExperimentError> {
    let Choice { pc, cands, budget } = *choice;
    let seed = world.seed;
    let err = |what: String| step_err(seed, source, what);
    let pcfg = policy.config();
    let mut f = base.clone();
    let initial = f.flown.len();
    let total = initial + budget;
    let mut kept: Vec<Dive> = Vec::new();
    let mut first = true;
    let mut replans = 0;
    while f.flown.len() < total {
        let done = f.flown.len();
        if pcfg.is_decision_point(done, initial, total) {
            let left = total - done;
            let fresh = plan_from(&f, pc, cands, left).map_err(err(format!(
                "{}: plan with {left} dives left",
                policy.name()
            )))?;
            let kept_reduction = if kept.is_empty() {
                None
            } else {
                let e = evaluate(f.map.map(), pc, &PlanFile::new(kept.clone()))
                    .map_err(|e| err(format!("{}: kept plan", policy.name()))(e.to_string()))?;
                Some(e.predicted_variance_before - e.predicted_variance_after)
            };
            let fig = Figures {
                total_variance: f.map.total_variance(),
                kept_reduction,
                fresh_reduction: Some(
                    fresh.predicted_variance_before.unwrap_or(0.0)
                        - fresh.predicted_variance_after.unwrap_or(0.0),
                ),
                hyper_change: 0.0,
            };
            let d = pcfg.decide(first, &fig, true);
            tracing::debug!(policy = %policy.name(), done, reason = %d.reason, "decision");
            if d.choice == PolicyChoice::Replan {
                replans += usize::from(!first);
                kept = fresh.dives;
            }
            first = false;
        }
        if kept.is_empty() {
            break; // fewer candidates than the budget
        }
        let d = kept.remove(0);
        f.fly(world, source, truth, &[d])?;
    }
    Ok((f, replans))
}

/// Run the §4.3 re-planning experiment on `site`, per seed and policy.
pub fn run(
    site: &Site,
    cfg: &Config,
    settings: &ExperimentSettings,
) -> Result<ExperimentOutput, ExperimentError> {
    let sq = square(&site.grid);
    let sq_site = Site {
        name: site.name.clone(),
        bed: site.bed.clone(),
        grid: sq,
    };
    let truth = sq_site.truth();
    let side = sq.xmax() - sq.xmin;
    let pc = plan_config(cfg, settings, side);
    let all = crisscross(&sq, settings.replan_lines);
    let mid = (settings.replan_lines - 1) / 2;
    let initial = vec![all[mid], all[settings.replan_lines + mid]];
    let cands: Vec<Dive> = all
        .iter()
        .enumerate()
        .filter(|(k, _)| *k != mid && *k != settings.replan_lines + mid)
        .map(|(_, d)| *d)
        .collect();
    let budget = settings.replan_budget.min(cands.len());
    let policies = [
        Policy::Cycles(0),
        Policy::Cycles(1),
        Policy::Cycles(2),
        Policy::Selective(settings.selective_threshold),
    ];
    let mut out = ExperimentOutput {
        metrics: Metrics {
            experiment: "replan",
            lakebed: site.name.clone(),
            runs: Vec::new(),
            ablations: Vec::new(),
        },
        finals: Vec::new(),
        notes: vec![format!(
            "square {:.0}–{:.0} × {:.0}–{:.0} m; {} candidates of {side:.0} m; 2 flown first (the crossing lines nearest the centre), then {budget} chosen from the other {}",
            sq.xmin,
            sq.xmax(),
            sq.ymin,
            sq.ymax(),
            all.len(),
            cands.len()
        )],
    };
    for seed in 1..=settings.seeds {
        let mut world = World::new(&sq_site, cfg, settings, seed);
        for &source in &settings.sources {
            let init_pts: Vec<_> = initial
                .iter()
                .flat_map(|d| world.points(source, d).as_ref().clone())
                .collect();
            let mc = source.map_config(&cfg.map);
            let model = Model::learn(&init_pts, sq, &mc, seed, false)
                .map_err(|e| step_err(seed, source, "learning hyperparameters")(e.to_string()))?;
            let mut base = Flight::new(
                model
                    .map(sq, &mc, false)
                    .map_err(|e| step_err(seed, source, "map")(e.to_string()))?,
            );
            base.fly(&mut world, source, &truth, &initial)?;
            let mut replans = Vec::new();
            for policy in policies {
                let choice = Choice {
                    pc: &pc,
                    cands: &cands,
                    budget,
                };
                let (f, r) = fly_policy(policy, &base, &mut world, source, &truth, &choice)?;
                replans.push(format!("{} {r}", policy.name()));
                out.push_run(seed, policy.name(), source, f);
            }
            out.notes.push(format!(
                "seed {seed}, {}: {}; re-plans made: {}",
                source.name(),
                describe(&model.plain),
                replans.join(", ")
            ));
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn budgets_split_and_candidates_crisscross_the_square() {
        // Two lines first, then six: the daemon's policy re-plans after 3 (one cycle) or after
        // 2 and 4 (two cycles) of the chosen dives, and never when preplanned.
        assert_eq!(Policy::Cycles(1).config().cycle_points(2, 8), vec![5]);
        assert_eq!(Policy::Cycles(2).config().cycle_points(2, 8), vec![4, 6]);
        let pre = Policy::Cycles(0).config();
        assert!((3..8).all(|d| !pre.is_decision_point(d, 2, 8)) && pre.is_decision_point(2, 2, 8));
        let g = Grid::new(0.0, 0.0, 100.0, 50.0, 1.0).unwrap();
        let sq = square(&g);
        assert_eq!((sq.xmin, sq.ymin, sq.nx, sq.ny), (25.0, 0.0, 50, 50));
        let c = crisscross(&sq, 10);
        assert_eq!(c.len(), 20);
        assert!(c[..10]
            .iter()
            .all(|d| d.start[0] == d.end[0] && d.length() == 50.0));
        assert!(c[10..]
            .iter()
            .all(|d| d.start[1] == d.end[1] && d.length() == 50.0));
        assert_eq!(c[0].start[0], 27.5);
        assert_eq!(c[19].start[1], 47.5);
    }
}

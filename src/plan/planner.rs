//! The planner's entry point: a map, the `[plan]` settings and a request in; a [`PlanFile`]
//! out, with dives in flight order and what the model predicts. Pure: the caller passes a
//! `stop` callback to bound refinement by wall-clock time if it wants to.

use serde::Serialize;

use crate::geo::{LatLon, LocalFrame};
use crate::grid::GridMap;

use super::area::Area;
use super::footprint::{Footprint, Swath};
use super::greedy::{lazy, DropOffGains};
use super::objective::DropOff;
use super::refine::{refine, RefineParams, RefineStats, TransectModel};
use super::transect::Transect;
use super::{baselines, candidates, order, Dive, PlanConfig, PlanFile};

/// Refuse candidate lattices larger than this (footprints are kept in memory).
pub const MAX_LATTICE: usize = 400_000;

/// Refuse budgets larger than this (a plan is flown between surfacings, not a season).
pub const MAX_DIVES: usize = 1000;

/// Which dives to fly.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// Algorithm 1: greedy variance reduction, refined and ordered.
    Variance,
    /// Parallel lines tiling the area (what a QGroundControl survey flies).
    Lawnmower,
    /// The paper's "coverage" pattern: maximal overlap of the sidescan images.
    Overlap,
}

/// How the variance reduction of a dive is predicted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ObjectiveKind {
    /// `V_n = V_0·exp(−n/α)`.
    Dropoff,
    /// Exact GP posterior variance after simulated soundings (fixed hyperparameters).
    Exact,
}

impl std::str::FromStr for Strategy {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "variance" => Ok(Strategy::Variance),
            "lawnmower" => Ok(Strategy::Lawnmower),
            "overlap" => Ok(Strategy::Overlap),
            _ => Err(format!(
                "strategy `{s}`: expected variance, lawnmower or overlap"
            )),
        }
    }
}

impl std::str::FromStr for ObjectiveKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "dropoff" => Ok(ObjectiveKind::Dropoff),
            "exact" => Ok(ObjectiveKind::Exact),
            _ => Err(format!("objective `{s}`: expected dropoff or exact")),
        }
    }
}

/// What to plan, beyond the `[plan]` settings.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRequest {
    /// Number of dives (the budget).
    pub dives: usize,
    /// How the dives are chosen.
    pub strategy: Strategy,
    /// The objective they are chosen for.
    pub objective: ObjectiveKind,
    /// A given candidate set (e.g. pre-run dives) instead of the lattice. Dives chosen from it
    /// are not refined, so they stay members of the set.
    pub candidates: Option<Vec<Dive>>,
    /// Dives already flown: already in the map, so dropped from the candidates.
    pub flown: Vec<Dive>,
    /// Survey origin, to write WGS84 positions.
    pub origin: Option<LatLon>,
}

impl PlanRequest {
    /// A request for `dives` dives: the variance strategy, the drop-off objective, lattice
    /// candidates, nothing flown yet.
    pub fn new(dives: usize) -> Self {
        PlanRequest {
            dives,
            strategy: Strategy::Variance,
            objective: ObjectiveKind::Dropoff,
            candidates: None,
            flown: Vec::new(),
            origin: None,
        }
    }
}

/// Why a plan could not be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlanError {
    /// A budget of zero dives.
    #[error("the budget is 0 dives: plan at least one")]
    ZeroBudget,
    /// A budget above [`MAX_DIVES`].
    #[error("the budget is {0} dives: more than the {MAX_DIVES} one plan may hold")]
    BudgetTooLarge(usize),
    /// Invalid `[plan]` settings.
    #[error("{0}")]
    Config(String),
    /// No candidate dive fits the area.
    #[error("{0}")]
    NoCandidates(String),
    /// The map cannot be planned on (no cells, a variance not finite and ≥ 0).
    #[error("map: {0}")]
    Map(String),
    /// The exact objective's GP failed.
    #[error("exact objective: {0}")]
    Exact(String),
}

/// ∑ variance × cell area before and after a plan, under the drop-off model.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Evaluation {
    /// ∑ variance × cell area before the plan, m⁴.
    pub predicted_variance_before: f64,
    /// ∑ predicted variance × cell area after it, m⁴.
    pub predicted_variance_after: f64,
}

fn swath(cfg: &PlanConfig) -> Swath {
    Swath {
        min: cfg.swath_min,
        max: cfg.swath_max,
    }
}

fn refine_params(cfg: &PlanConfig) -> RefineParams {
    RefineParams {
        shift: cfg.refine_shift,
        rotate_deg: cfg.refine_rotate_deg,
        halvings: cfg.refine_halvings,
        max_passes: cfg.refine_max_passes,
    }
}

fn check_map(map: &GridMap) -> Result<(), PlanError> {
    if map.grid.is_empty() || map.variance.len() != map.grid.len() {
        return Err(PlanError::Map("the map has no cells".into()));
    }
    if let Some(k) = map.variance.iter().position(|v| !v.is_finite() || *v < 0.0) {
        let (x, y) = map.grid.centre_of(k);
        return Err(PlanError::Map(format!(
            "variance at x={x}, y={y} is {}: must be finite and ≥ 0",
            map.variance[k]
        )));
    }
    Ok(())
}

/// What any plan leaves under the drop-off model with these settings.
pub fn evaluate(map: &GridMap, cfg: &PlanConfig, plan: &PlanFile) -> Result<Evaluation, PlanError> {
    cfg.validate().map_err(PlanError::Config)?;
    check_map(map)?;
    let mut m = DropOff::new(map, swath(cfg), cfg.alpha);
    for d in &plan.dives {
        TransectModel::add(&mut m, &Transect::from_dive(d));
    }
    Ok(Evaluation {
        predicted_variance_before: m.variance_before(),
        predicted_variance_after: m.variance_after(),
    })
}

/// Plan with refinement bounded only by `cfg.refine_max_passes`.
pub fn plan(map: &GridMap, cfg: &PlanConfig, req: &PlanRequest) -> Result<PlanFile, PlanError> {
    plan_with_stop(map, cfg, req, &mut || false)
}

#[derive(Serialize)]
struct Settings<'a> {
    strategy: Strategy,
    objective: ObjectiveKind,
    dives_requested: usize,
    candidates: usize,
    candidate_source: &'static str,
    flown: usize,
    execution_time_s: f64,
    transit_m: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    refine: Option<RefineStats>,
    /// Drop-off model's prediction, also written when the exact objective chose the dives.
    dropoff_variance_after: f64,
    plan: &'a PlanConfig,
}

/// Plan; `stop` is polled during refinement and ends it early when it returns true.
pub fn plan_with_stop(
    map: &GridMap,
    cfg: &PlanConfig,
    req: &PlanRequest,
    stop: &mut dyn FnMut() -> bool,
) -> Result<PlanFile, PlanError> {
    cfg.validate().map_err(PlanError::Config)?;
    check_map(map)?;
    if req.dives == 0 {
        return Err(PlanError::ZeroBudget);
    }
    if req.dives > MAX_DIVES {
        return Err(PlanError::BudgetTooLarge(req.dives));
    }
    let area = Area::new(&cfg.area, &cfg.no_go, &map.grid);
    let flown: Vec<Transect> = req.flown.iter().map(Transect::from_dive).collect();
    let chosen = match req.strategy {
        Strategy::Lawnmower | Strategy::Overlap => {
            let f = if req.strategy == Strategy::Lawnmower {
                baselines::lawnmower
            } else {
                baselines::overlap
            };
            let dives = f(
                &area,
                cfg.dive_length,
                cfg.swath_min,
                cfg.swath_max,
                req.dives,
            );
            if dives.is_empty() {
                return Err(too_small(cfg, &area));
            }
            Chosen {
                dives,
                candidates: 0,
                source: "pattern",
                refine: None,
                exact_after: None,
            }
        }
        Strategy::Variance => {
            let cands = candidate_set(cfg, req, &area, &flown)?;
            choose_by_variance(map, cfg, req, &area, cands, stop)?
        }
    };
    Ok(plan_file(map, cfg, req, flown.len(), chosen))
}

/// The dives a strategy chose, before ordering, and how.
struct Chosen {
    dives: Vec<Transect>,
    candidates: usize,
    source: &'static str,
    refine: Option<RefineStats>,
    /// The exact objective's predicted total variance after the dives.
    exact_after: Option<f64>,
}

/// Candidates for the variance strategy.
struct Candidates {
    list: Vec<Transect>,
    /// Given by the caller (then not refined: the caller's lines are the choice).
    given: bool,
}

fn too_small(cfg: &PlanConfig, area: &Area) -> PlanError {
    let (x0, y0, x1, y1) = area.bbox();
    PlanError::NoCandidates(format!(
        "no dive of length {} m fits in the operating area ({x0:.1},{y0:.1})–({x1:.1},{y1:.1}){}: shorten --dive-length or enlarge the area",
        cfg.dive_length,
        if area.no_go.is_empty() { "" } else { " outside its no-go zones" }
    ))
}

/// The caller's candidates inside the area, or the lattice; less what was already flown.
fn candidate_set(
    cfg: &PlanConfig,
    req: &PlanRequest,
    area: &Area,
    flown: &[Transect],
) -> Result<Candidates, PlanError> {
    let (cands, given) = match &req.candidates {
        Some(c) => {
            let all: Vec<Transect> = c.iter().map(Transect::from_dive).collect();
            let inside: Vec<Transect> = all.iter().copied().filter(|t| area.allows(t)).collect();
            if inside.len() < all.len() {
                tracing::warn!(
                    dropped = all.len() - inside.len(),
                    "given candidates outside the operating area dropped"
                );
            }
            (inside, true)
        }
        None => {
            let bound = candidates::lattice_bound(
                area,
                cfg.dive_length,
                cfg.heading_step_deg,
                cfg.offset_spacing,
            );
            if bound > MAX_LATTICE as f64 {
                return Err(PlanError::Config(format!(
                    "plan.offset_spacing = {} and plan.heading_step_deg = {} would give up to {bound:.0} candidates on this area (limit {MAX_LATTICE}): use a coarser lattice",
                    cfg.offset_spacing, cfg.heading_step_deg
                )));
            }
            let c = candidates::lattice(
                area,
                cfg.dive_length,
                cfg.heading_step_deg,
                cfg.offset_spacing,
            );
            (c, false)
        }
    };
    let had_any = !cands.is_empty();
    let list = candidates::without_flown(cands, flown);
    if list.is_empty() {
        return Err(if had_any {
            PlanError::NoCandidates("every candidate has already been flown".into())
        } else if given {
            PlanError::NoCandidates("no given candidate lies inside the operating area".into())
        } else {
            too_small(cfg, area)
        });
    }
    if req.dives > list.len() {
        tracing::warn!(
            budget = req.dives,
            candidates = list.len(),
            "fewer candidates than the budget: planning all of them"
        );
    }
    Ok(Candidates { list, given })
}

/// Greedy choice by the objective's variance reduction, then refinement (lattice candidates
/// only) until `stop`.
fn choose_by_variance(
    map: &GridMap,
    cfg: &PlanConfig,
    req: &PlanRequest,
    area: &Area,
    cands: Candidates,
    stop: &mut dyn FnMut() -> bool,
) -> Result<Chosen, PlanError> {
    let Candidates { list, given } = cands;
    let (mut refine_stats, mut exact_after) = (None, None);
    let dives = match req.objective {
        ObjectiveKind::Dropoff => {
            let mut model = DropOff::new(map, swath(cfg), cfg.alpha);
            let fps: Vec<Footprint> = list.iter().map(|t| model.footprint(t)).collect();
            let picked = lazy(
                &mut DropOffGains {
                    model: &mut model,
                    footprints: &fps,
                },
                list.len(),
                req.dives,
            );
            let mut dives: Vec<Transect> = picked.iter().map(|&k| list[k]).collect();
            if !given {
                refine_stats = Some(refine(
                    &mut model,
                    area,
                    &mut dives,
                    &refine_params(cfg),
                    stop,
                ));
            }
            dives
        }
        ObjectiveKind::Exact => {
            let (mut dives, after) = super::exact::choose(map, cfg, &list, req.dives)?;
            exact_after = Some(after);
            if !given {
                let model = super::exact::ExactModel::new(map, cfg);
                let mut st = super::exact::ExactState::new(&model, dives.clone())?;
                refine_stats = Some(refine(&mut st, area, &mut dives, &refine_params(cfg), stop));
                if let Some(e) = st.error {
                    return Err(e);
                }
                exact_after = Some(st.after);
            }
            dives
        }
    };
    Ok(Chosen {
        dives,
        candidates: list.len(),
        source: if given { "given" } else { "lattice" },
        refine: refine_stats,
        exact_after,
    })
}

/// Order the chosen dives for least travel and write them with what the models predict.
fn plan_file(
    map: &GridMap,
    cfg: &PlanConfig,
    req: &PlanRequest,
    flown: usize,
    chosen: Chosen,
) -> PlanFile {
    let ordered = order::order(&chosen.dives, cfg.start);
    let mut model = DropOff::new(map, swath(cfg), cfg.alpha);
    for t in &ordered {
        TransectModel::add(&mut model, t);
    }
    let frame = req.origin.map(LocalFrame::new);
    let dives: Vec<Dive> = ordered
        .iter()
        .map(|t| {
            let mut d = t.to_dive();
            if let Some(f) = &frame {
                let (a, b) = (
                    f.to_wgs84(t.start[0], t.start[1]),
                    f.to_wgs84(t.end[0], t.end[1]),
                );
                d.start_wgs84 = Some([a.lat, a.lon]);
                d.end_wgs84 = Some([b.lat, b.lon]);
            }
            d
        })
        .collect();
    let settings = Settings {
        strategy: req.strategy,
        objective: req.objective,
        dives_requested: req.dives,
        candidates: chosen.candidates,
        candidate_source: chosen.source,
        flown,
        execution_time_s: order::execution_time(
            &ordered,
            cfg.start,
            cfg.speed,
            cfg.dive_overhead_s,
        ),
        transit_m: order::transit(&ordered, cfg.start),
        refine: chosen.refine,
        dropoff_variance_after: model.variance_after(),
        plan: cfg,
    };
    let mut out = PlanFile::new(dives);
    out.predicted_variance_before = Some(model.variance_before());
    out.predicted_variance_after = Some(chosen.exact_after.unwrap_or(model.variance_after()));
    out.origin = req.origin.map(|o| [o.lat, o.lon]);
    out.settings = serde_json::to_value(&settings).expect("settings serialise");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;

    fn map() -> GridMap {
        let grid = Grid::new(0.0, 0.0, 160.0, 100.0, 2.0).unwrap();
        let variance = (0..grid.len())
            .map(|k| {
                let (x, y) = grid.centre_of(k);
                0.05 + (-((x - 100.0).powi(2) + (y - 50.0).powi(2)) / 500.0).exp()
            })
            .collect();
        GridMap {
            grid,
            depth: vec![0.0; grid.len()],
            variance,
        }
    }

    fn cfg() -> PlanConfig {
        PlanConfig {
            dive_length: 40.0,
            swath_min: 3.0,
            swath_max: 15.0,
            start: Some([0.0, 0.0]),
            // A no-go box right over the variance peak.
            no_go: vec![vec![
                [90.0, 40.0],
                [110.0, 40.0],
                [110.0, 60.0],
                [90.0, 60.0],
            ]],
            ..PlanConfig::default()
        }
    }

    #[test]
    fn plans_are_deterministic_avoid_no_go_and_match_evaluate() {
        let (m, c) = (map(), cfg());
        let req = PlanRequest::new(5);
        let a = plan(&m, &c, &req).unwrap();
        let b = plan(&m, &c, &req).unwrap();
        assert_eq!(a, b);
        let area = Area::new(&c.area, &c.no_go, &m.grid);
        assert_eq!(a.dives.len(), 5);
        for d in &a.dives {
            assert!(area.allows(&Transect::from_dive(d)), "{d:?}");
        }
        let e = evaluate(&m, &c, &a).unwrap();
        assert_eq!(Some(e.predicted_variance_after), a.predicted_variance_after);
        assert_eq!(
            Some(e.predicted_variance_before),
            a.predicted_variance_before
        );
        // Ordered: the plan's transit equals the exact optimum for its dives.
        let t: Vec<Transect> = a.dives.iter().map(Transect::from_dive).collect();
        let best = order::transit(&order::order(&t, c.start), c.start);
        assert!((order::transit(&t, c.start) - best).abs() < 1e-9);
        let s = &a.settings;
        assert_eq!(s["candidate_source"], "lattice");
        assert!(s["execution_time_s"].as_f64().unwrap() > 5.0 * (40.0 + c.dive_overhead_s));
    }

    #[test]
    fn library_errors_are_typed() {
        let (m, c) = (map(), cfg());
        assert_eq!(
            plan(&m, &c, &PlanRequest::new(0)),
            Err(PlanError::ZeroBudget)
        );
        let long = PlanConfig {
            dive_length: 1000.0,
            ..cfg()
        };
        assert!(matches!(
            plan(&m, &long, &PlanRequest::new(2)),
            Err(PlanError::NoCandidates(_))
        ));
        let mut nan = map();
        nan.variance[3] = f64::NAN;
        assert!(matches!(
            plan(&nan, &c, &PlanRequest::new(2)),
            Err(PlanError::Map(_))
        ));
    }
}

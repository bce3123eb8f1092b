//! §4.2 (`experiment dives`): three evenly spaced initial dives along the area's long axis,
//! then three more chosen by each strategy — variance planning (Algorithm 1), the overlap
//! ("coverage") pattern and the lawnmower — plus the exhaustive pattern (the whole lawnmower
//! that leaves no cell unviewed) flown from nothing. After every dive: total variance and RMSE.
//!
//! Ablations (oracle arm): the variance strategy with the augmented kernel, with the exact
//! objective, and with other drop-off constants α.

use crate::config::Config;
use crate::plan::area::Area;
use crate::plan::baselines::{lawnmower_pattern, long_axis};
use crate::plan::transect::{unit, Transect};
use crate::plan::{plan, Dive, ObjectiveKind, PlanRequest, Strategy};

use super::flight::{plan_config, step_err, to_dives, Flight};
use super::metrics::{AblationRun, Metrics, Run};
use super::model::{describe, Model};
use super::world::World;
use super::{DepthSource, ExperimentError, ExperimentOutput, ExperimentSettings, Site};

/// `n` dives of `length` along the area's long axis, centred along it, evenly spaced
/// across it (line `k` at `(k + ½)/n` of the width), alternating direction.
pub fn initial_dives(area: &Area, length: f64, n: usize) -> Vec<Dive> {
    let heading = long_axis(area);
    let (ux, uy) = unit(heading);
    let (ulo, uhi) = area.extent([ux, uy]);
    let (vlo, vhi) = area.extent([-uy, ux]);
    let a = (ulo + uhi) / 2.0;
    (0..n)
        .map(|k| {
            let p = vlo + (k as f64 + 0.5) * (vhi - vlo) / n as f64;
            let c = [a * ux - p * uy, a * uy + p * ux];
            let t = Transect::from_centre(c, heading, length);
            if k % 2 == 1 {
                t.reversed().to_dive()
            } else {
                t.to_dive()
            }
        })
        .collect()
}

/// The strategies of `dives`, as named in `metrics.json`.
pub const STRATEGIES: [&str; 4] = ["variance", "overlap", "lawnmower", "exhaustive"];

/// Run the §4.2 experiment on `site`: the initial dives, then each of [`STRATEGIES`] dive by dive.
pub fn run(
    site: &Site,
    cfg: &Config,
    settings: &ExperimentSettings,
) -> Result<ExperimentOutput, ExperimentError> {
    let grid = site.grid;
    let truth = site.truth();
    let pc = plan_config(cfg, settings, settings.dive_length);
    let area = Area::new(&pc.area, &pc.no_go, &grid);
    let initial = initial_dives(&area, settings.dive_length, settings.initial_dives);
    if let Some(d) = initial
        .iter()
        .find(|d| !area.allows(&Transect::from_dive(d)))
    {
        return Err(ExperimentError::Settings(format!(
            "an initial dive ({:.1},{:.1})→({:.1},{:.1}) of length {} m does not fit in the area: shorten the dive length",
            d.start[0], d.start[1], d.end[0], d.end[1], settings.dive_length
        )));
    }
    let exhaustive = to_dives(&lawnmower_pattern(
        &area,
        settings.dive_length,
        settings.swath[0],
        settings.swath[1],
    ));
    let mut out = ExperimentOutput {
        metrics: Metrics {
            experiment: "dives",
            lakebed: site.name.clone(),
            runs: Vec::new(),
            ablations: Vec::new(),
        },
        finals: Vec::new(),
        notes: vec![format!(
            "{} initial dives of {} m, {} per strategy, swath {}–{} m; the exhaustive pattern is {} dives",
            settings.initial_dives,
            settings.dive_length,
            settings.strategy_dives,
            settings.swath[0],
            settings.swath[1],
            exhaustive.len()
        )],
    };
    for seed in 1..=settings.seeds {
        let mut world = World::new(site, cfg, settings, seed);
        for &source in &settings.sources {
            let err = |what: &str| step_err(seed, source, what.to_string());
            let ablate = settings.ablations && source == DepthSource::Oracle;
            let init_pts: Vec<_> = initial
                .iter()
                .flat_map(|d| world.points(source, d).as_ref().clone())
                .collect();
            let mc = source.map_config(&cfg.map);
            let model = Model::learn(&init_pts, grid, &mc, seed, ablate)
                .map_err(|e| err("learning hyperparameters")(e.to_string()))?;
            out.notes.push(format!(
                "seed {seed}, {}: {} points from the initial dives; {}{}",
                source.name(),
                init_pts.len(),
                describe(&model.plain),
                model
                    .augmented
                    .as_ref()
                    .map(|a| format!("; augmented {}", describe(a)))
                    .unwrap_or_default()
            ));
            let empty = model
                .map(grid, &mc, false)
                .map_err(|e| err("map")(e.to_string()))?;
            let mut base = Flight::new(empty.clone());
            base.fly(&mut world, source, &truth, &initial)?;

            let push =
                |out: &mut ExperimentOutput, name: &str, f: Flight, variant: Option<String>| {
                    match variant {
                        Some(v) => out.metrics.ablations.push(AblationRun {
                            variant: v,
                            run: Run {
                                seed,
                                strategy: name.to_string(),
                                depth_source: source,
                                dives: f.series,
                            },
                        }),
                        None => out.push_run(seed, name.to_string(), source, f),
                    }
                };

            for (name, strategy) in [
                ("variance", Strategy::Variance),
                ("overlap", Strategy::Overlap),
                ("lawnmower", Strategy::Lawnmower),
            ] {
                let mut f = base.clone();
                let mut req = PlanRequest::new(settings.strategy_dives);
                req.strategy = strategy;
                req.flown = initial.clone();
                let p = plan(f.map.map(), &pc, &req)
                    .map_err(|e| err(&format!("planning {name}"))(e.to_string()))?;
                f.fly(&mut world, source, &truth, &p.dives)?;
                push(&mut out, name, f, None);
            }
            let mut f = Flight::new(empty);
            f.fly(&mut world, source, &truth, &exhaustive)?;
            push(&mut out, "exhaustive", f, None);

            if ablate {
                let variants = ablation_variants(settings, &pc);
                for (variant, vpc, objective, augmented) in variants {
                    let mut f = if augmented {
                        let m = model
                            .map(grid, &mc, true)
                            .map_err(|e| err("augmented map")(e.to_string()))?;
                        let mut f = Flight::new(m);
                        f.fly(&mut world, source, &truth, &initial)?;
                        f
                    } else {
                        base.clone()
                    };
                    let mut req = PlanRequest::new(settings.strategy_dives);
                    req.objective = objective;
                    req.flown = initial.clone();
                    let p = plan(f.map.map(), &vpc, &req)
                        .map_err(|e| err(&format!("planning {variant}"))(e.to_string()))?;
                    f.fly(&mut world, source, &truth, &p.dives)?;
                    push(&mut out, "variance", f, Some(variant));
                }
            }
        }
        if !world.sonar_dives.is_empty() {
            let n = world.sonar_dives.len();
            let pts: usize = world.sonar_dives.iter().map(|s| s.points).sum();
            let incomplete = world.sonar_dives.iter().filter(|s| !s.completed).count();
            out.notes.push(format!(
                "seed {seed}: {n} dives flown by the simulator (sonar range {} m), {} points reconstructed per dive on average{}",
                world.sonar_range(),
                pts / n,
                if incomplete > 0 {
                    format!(", {incomplete} stopped before the end of the mission")
                } else {
                    String::new()
                }
            ));
        }
    }
    Ok(out)
}

/// `(variant, plan settings, objective, augmented kernel)` of each ablation.
fn ablation_variants(
    settings: &ExperimentSettings,
    pc: &crate::plan::PlanConfig,
) -> Vec<(String, crate::plan::PlanConfig, ObjectiveKind, bool)> {
    let mut v = vec![
        (
            "augmented".to_string(),
            pc.clone(),
            ObjectiveKind::Dropoff,
            true,
        ),
        (
            "objective=exact".to_string(),
            pc.clone(),
            ObjectiveKind::Exact,
            false,
        ),
    ];
    for &a in &settings.alphas {
        let mut p = pc.clone();
        p.alpha = a;
        v.push((format!("alpha={a}"), p, ObjectiveKind::Dropoff, false));
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;

    #[test]
    fn initial_dives_are_evenly_spaced_inside_the_area() {
        for (w, h, len) in [(100.0, 50.0, 50.0), (60.0, 200.0, 120.0)] {
            let grid = Grid::new(0.0, 0.0, w, h, 1.0).unwrap();
            let area = Area::new(&[], &[], &grid);
            let d = initial_dives(&area, len, 3);
            assert_eq!(d.len(), 3);
            let short = w.min(h);
            let mut across: Vec<f64> = d
                .iter()
                .map(|d| {
                    assert!(area.allows(&Transect::from_dive(d)));
                    assert!((d.length() - len).abs() < 1e-9);
                    let c = Transect::from_dive(d).centre();
                    if w > h {
                        c[1]
                    } else {
                        c[0]
                    }
                })
                .collect();
            across.sort_by(f64::total_cmp);
            for (k, a) in across.iter().enumerate() {
                assert!((a - (k as f64 + 0.5) * short / 3.0).abs() < 1e-6, "{a}");
            }
        }
    }
}

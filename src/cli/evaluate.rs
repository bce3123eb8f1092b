//! `bathyplan evaluate`: what any plan leaves under the planner's model, as one JSON object,
//! so strategies compare on equal terms.

use std::path::PathBuf;

use crate::config::Config;
use crate::grid::GridMap;
use crate::plan::exact::ExactModel;
use crate::plan::transect::Transect;
use crate::plan::{evaluate, ObjectiveKind, PlanFile};

/// `bathyplan evaluate`'s arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Map CSV (`x,y,depth,variance`).
    #[arg(long, value_name = "MAP.csv")]
    pub map: PathBuf,
    /// Plan JSON (any strategy, or hand-written).
    #[arg(long, value_name = "PLAN.json")]
    pub plan: PathBuf,
    /// Sidescan ground ranges seen each side, m [the plan's own settings, else
    /// plan.swath_min, plan.swath_max].
    #[arg(long, value_name = "MIN,MAX")]
    pub swath: Option<String>,
    /// Drop-off constant α [the plan's own settings, else plan.alpha].
    #[arg(long, value_name = "A")]
    pub alpha: Option<f64>,
    /// dropoff (the model), or exact (GP posterior of simulated soundings, also printing the
    /// drop-off figure as `dropoff_variance_after`).
    #[arg(long, default_value = "dropoff", value_parser = |s: &str| s.parse::<ObjectiveKind>())]
    pub objective: ObjectiveKind,
}

/// Run `bathyplan evaluate`.
pub fn run(args: Args, cfg: &Config) -> anyhow::Result<()> {
    let plan = PlanFile::read(&args.plan)?;
    // The swath and α the plan was made with, unless the flags say otherwise.
    let recorded = &plan.settings["plan"];
    let mut base = cfg.clone();
    if let (Some(a), Some(b)) = (
        recorded["swath_min"].as_f64(),
        recorded["swath_max"].as_f64(),
    ) {
        base.plan.swath_min = a;
        base.plan.swath_max = b;
    }
    if let Some(a) = recorded["alpha"].as_f64() {
        base.plan.alpha = a;
    }
    let pc = super::plan::overrides(&base, None, args.swath.as_deref(), args.alpha, None)?;
    let map = GridMap::read_csv(&args.map)?;
    let e = evaluate(&map, &pc, &plan)?;
    let out = match args.objective {
        ObjectiveKind::Dropoff => serde_json::to_value(e)?,
        ObjectiveKind::Exact => {
            let dives: Vec<Transect> = plan.dives.iter().map(Transect::from_dive).collect();
            let after = ExactModel::new(&map, &pc).variance_after(&dives)?;
            serde_json::json!({
                "predicted_variance_before": e.predicted_variance_before,
                "predicted_variance_after": after,
                "dropoff_variance_after": e.predicted_variance_after,
            })
        }
    };
    println!("{}", serde_json::to_string(&out)?);
    Ok(())
}

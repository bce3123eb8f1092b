//! The map model of an experiment: hyperparameters learned once per seed and source from the
//! first dives, then held fixed, so every strategy's total variance is measured under the same
//! model (with re-learned hyperparameters a strategy could "reduce" variance by changing σf).

use crate::gp::learn::{learn, LearnOptions};
use crate::gp::{DepthMap, GpError, Hyper, MapConfig, TrainingSet};
use crate::grid::Grid;
use crate::points::DepthPoint;

/// Hyperparameters of the plain map and, when asked, of the augmented one.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Hyperparameters of the plain map.
    pub plain: Hyper,
    /// Hyperparameters of the augmented map, when asked for.
    pub augmented: Option<Hyper>,
}

impl Model {
    /// Learn from `points` (the plain model; with `augmented`, also `(x, y, z̄)` with z̄ the
    /// plain map over `grid`).
    pub fn learn(
        points: &[DepthPoint],
        grid: Grid,
        mc: &MapConfig,
        seed: u64,
        augmented: bool,
    ) -> Result<Model, GpError> {
        let data = TrainingSet::from_points(points);
        let plain = learn(&data, &LearnOptions::plain(mc, seed))?;
        let augmented = if augmented {
            let mut zmap = DepthMap::new(grid, plain.clone(), mc)?;
            zmap.insert(points);
            zmap.refresh()?;
            let mut aug = data;
            for p in aug.inputs.iter_mut() {
                p[2] = zmap.depth_at(p[0], p[1]);
            }
            Some(learn(&aug, &LearnOptions::augmented(mc, seed, &plain))?)
        } else {
            None
        };
        Ok(Model { plain, augmented })
    }

    /// An empty map: plain, or augmented when `augmented` and the model has it.
    pub fn map(&self, grid: Grid, mc: &MapConfig, augmented: bool) -> Result<DepthMap, GpError> {
        match (&self.augmented, augmented) {
            (Some(a), true) => DepthMap::new_augmented(grid, self.plain.clone(), a.clone(), mc),
            _ => DepthMap::new(grid, self.plain.clone(), mc),
        }
    }
}

/// One-line description of hyperparameters for the report.
pub fn describe(h: &Hyper) -> String {
    let ls: Vec<String> = h.length_scales.iter().map(|l| format!("{l:.1}")).collect();
    format!(
        "σf {:.2} m, σn {:.3} m, ℓ [{}] m",
        h.signal_std,
        h.noise_std,
        ls.join(", ")
    )
}

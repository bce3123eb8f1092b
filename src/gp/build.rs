//! A whole map from one set of points, as `bathyplan map` makes it: hyperparameters learned
//! from the points (or given), then the streaming [`DepthMap`] (local GPs or the inducing
//! grid, binned) or, on request, the exact GP on every point. One pipeline for the CLI and for
//! tests that score maps against a known bed.

use super::learn::{learn, LearnOptions};
use super::{DepthMap, ExactGp, GpError, Hyper, MapConfig, TrainingSet};
use crate::grid::{Grid, GridMap};
use crate::points::DepthPoint;

/// How to build the map.
#[derive(Debug, Clone, Default)]
pub struct MapRequest {
    /// Fixed hyperparameters (two length scales, or three for augmented inputs); `None`:
    /// learned from the points.
    pub fixed: Option<Hyper>,
    /// Augmented inputs `(x, y, z̄)` (implied by fixed hyperparameters with three length
    /// scales).
    pub augmented: bool,
    /// The exact GP on all points instead of the binned local approximation.
    pub exact: bool,
    /// Seed of learning's subsample and restarts.
    pub seed: u64,
}

/// The map and what it was made with.
#[derive(Debug, Clone)]
pub struct BuiltMap {
    /// Mean depth and latent variance per cell.
    pub map: GridMap,
    /// The hyperparameters used (learned or fixed).
    pub hyper: Hyper,
    /// Bins the points went into (`None` for the exact GP).
    pub bins: Option<usize>,
}

/// Why a map could not be built, with the step that failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BuildError {
    /// Learning the plain hyperparameters failed.
    #[error("learning hyperparameters: {0}")]
    Learn(GpError),
    /// Learning the augmented hyperparameters failed.
    #[error("learning augmented hyperparameters: {0}")]
    LearnAugmented(GpError),
    /// Building or refreshing the map failed.
    #[error("{0}")]
    Map(GpError),
}

impl From<GpError> for BuildError {
    fn from(e: GpError) -> Self {
        BuildError::Map(e)
    }
}

/// Build the map of `points` on `grid`.
pub fn build_map(
    points: &[DepthPoint],
    grid: Grid,
    req: &MapRequest,
    mc: &MapConfig,
) -> Result<BuiltMap, BuildError> {
    let augmented = req.augmented || req.fixed.as_ref().is_some_and(|h| h.dim() == 3);
    if req.exact {
        let (map, hyper) = exact_map(points, grid, req, augmented, mc)?;
        return Ok(BuiltMap {
            map,
            hyper,
            bins: None,
        });
    }
    let (m, hyper) = local_map(points, grid, req, augmented, mc)?;
    Ok(BuiltMap {
        map: m.map().clone(),
        hyper,
        bins: Some(m.bins().len()),
    })
}

/// Learn plain hyperparameters (and augmented ones when asked, with z̄ from `zbar_model`):
/// the hyperparameters to map with, and the plain ones when those are augmented.
fn learn_hyper(
    points: &[DepthPoint],
    mc: &MapConfig,
    seed: u64,
    augmented: bool,
    zbar_model: impl FnOnce(&Hyper) -> Result<Box<dyn Fn(f64, f64) -> f64>, GpError>,
) -> Result<(Hyper, Option<Hyper>), BuildError> {
    let data = TrainingSet::from_points(points);
    let plain = learn(&data, &LearnOptions::plain(mc, seed)).map_err(BuildError::Learn)?;
    if !augmented {
        return Ok((plain, None));
    }
    let z = zbar_model(&plain)?;
    let mut aug = data;
    for p in aug.inputs.iter_mut() {
        p[2] = z(p[0], p[1]);
    }
    let h = learn(&aug, &LearnOptions::augmented(mc, seed, &plain))
        .map_err(BuildError::LearnAugmented)?;
    Ok((h, Some(plain)))
}

fn local_map(
    points: &[DepthPoint],
    grid: Grid,
    req: &MapRequest,
    augmented: bool,
    mc: &MapConfig,
) -> Result<(DepthMap, Hyper), BuildError> {
    let (fixed, seed) = (req.fixed.clone(), req.seed);
    let build = |h: Hyper, plain: Option<Hyper>| -> Result<DepthMap, GpError> {
        let mut m = match plain {
            Some(p) => DepthMap::new_augmented(grid, p, h, mc)?,
            None => DepthMap::new(grid, h, mc)?,
        };
        m.insert(points);
        m.refresh()?;
        Ok(m)
    };
    let (hyper, plain) = match fixed {
        Some(h) => (h, None),
        None => learn_hyper(points, mc, seed, augmented, |p| {
            let m = build(p.clone(), None)?;
            Ok(Box::new(move |x, y| m.depth_at(x, y)))
        })?,
    };
    Ok((build(hyper.clone(), plain)?, hyper))
}

fn exact_map(
    points: &[DepthPoint],
    grid: Grid,
    req: &MapRequest,
    augmented: bool,
    mc: &MapConfig,
) -> Result<(GridMap, Hyper), BuildError> {
    let (fixed, seed) = (req.fixed.clone(), req.seed);
    let raw = TrainingSet::from_points(points);
    // Errors shared within the same radius as the binned map's (`MapConfig::error_radius`).
    let shared = |hs: &[&Hyper]| {
        let mut d = raw.clone();
        d.share_errors(mc.error_radius(Hyper::shortest_xy_length(hs.iter().copied())));
        d
    };
    let cells: Vec<[f64; 3]> = (0..grid.len())
        .map(|k| {
            let (x, y) = grid.centre_of(k);
            [x, y, 0.0]
        })
        .collect();
    let (hyper, plain) = match fixed {
        Some(h) if h.dim() == 3 => {
            let p = Hyper::new(h.signal_std, h.noise_std, h.length_scales[..2].to_vec());
            (h, Some(p))
        }
        Some(h) => (h, None),
        None => learn_hyper(points, mc, seed, augmented, |p| {
            let gp = ExactGp::fit(p, &shared(&[p]))?;
            Ok(Box::new(move |x, y| gp.predict_mean(&[[x, y, 0.0]])[0]))
        })?,
    };
    let data = match &plain {
        Some(p) => shared(&[p, &hyper]),
        None => shared(&[&hyper]),
    };
    let (depth, variance) = match &plain {
        None => ExactGp::fit(&hyper, &data)?.predict(&cells),
        Some(p) => {
            let gp = ExactGp::fit(p, &data)?;
            let (zp, zc) = (gp.predict_mean(&data.inputs), gp.predict_mean(&cells));
            let mut aug = data.clone();
            aug.inputs.iter_mut().zip(&zp).for_each(|(i, z)| i[2] = *z);
            let q: Vec<[f64; 3]> = cells
                .iter()
                .zip(&zc)
                .map(|(c, z)| [c[0], c[1], *z])
                .collect();
            ExactGp::fit(&hyper, &aug)?.predict(&q)
        }
    };
    Ok((
        GridMap {
            grid,
            depth,
            variance,
        },
        hyper,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_exact_gp_shares_correlated_errors_as_the_binned_map_does() {
        // One swath of own-noise points on a plane: the exact GP on the raw points and the
        // binned map must agree on the variance the shared errors leave, which is far above
        // what independent errors would leave.
        let grid = Grid::new(0.0, 0.0, 40.0, 20.0, 1.0).unwrap();
        let pts: Vec<DepthPoint> = (0..60)
            .flat_map(|i| {
                (0..40).map(move |j| {
                    let (x, y) = (5.0 + 0.5 * i as f64, 5.0 + 0.25 * j as f64);
                    let e = 0.1 * ((i * 7 + j * 3) % 5) as f64 - 0.2;
                    DepthPoint {
                        noise_var: Some(0.04),
                        ..DepthPoint::new(x, y, 10.0 + 0.05 * x + e)
                    }
                })
            })
            .collect();
        let req = |exact| MapRequest {
            fixed: Some(Hyper::new(1.0, 0.05, vec![6.0, 6.0])),
            exact,
            ..MapRequest::default()
        };
        let mc = MapConfig::default();
        let independent = MapConfig {
            point_error_length: 0.0,
            ..MapConfig::default()
        };
        let exact = build_map(&pts, grid, &req(true), &mc).unwrap().map;
        let binned = build_map(&pts, grid, &req(false), &mc).unwrap().map;
        let exact_ind = build_map(&pts, grid, &req(true), &independent).unwrap().map;
        let k = grid.index(20, 10); // inside the swath
        let (ve, vb, vi) = (exact.variance[k], binned.variance[k], exact_ind.variance[k]);
        assert!((vb / ve - 1.0).abs() < 0.3, "binned {vb} vs exact {ve}");
        assert!(ve > 10.0 * vi, "shared {ve} vs independent {vi}");
        assert!((exact.depth[k] - binned.depth[k]).abs() < 0.05);
    }
}

//! The `[map]` section of `config/bathyplan.toml`: GP map and learning settings.

use serde::{Deserialize, Serialize};

/// How the map computes its plain (first) pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MapMethod {
    /// Inducing values on a grid of `inducing_spacing` length scales over the map, on the raw
    /// points (`gp::gridgp`), the default: one dense solve up to `inducing_max_nodes` nodes,
    /// an iterative mean and windowed variances up to `inducing_iterative_max_nodes`, the
    /// local method beyond.
    Inducing,
    /// Local GPs on the `neighbours` nearest bins of each tile.
    Local,
}

/// Settings of the `[map]` section; every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MapConfig {
    /// How the plain pass is computed (an augmented second pass is always local).
    pub method: MapMethod,
    /// Inducing-grid node spacing, length scales per axis.
    pub inducing_spacing: f64,
    /// How far the inducing grid reaches beyond the map, length scales.
    pub inducing_margin: f64,
    /// Largest inducing grid (nodes) the map solves densely; larger maps use the local
    /// method, unless `inducing_iterative`.
    pub inducing_max_nodes: usize,
    /// Solve inducing grids beyond `inducing_max_nodes`, up to `inducing_iterative_max_nodes`,
    /// iteratively (conjugate-gradient mean over the whole grid, variances from windows 4 ℓ
    /// past each tile) instead of falling back to the local method: as accurate as the dense
    /// solve (tested), at seconds per refresh on a 100 m map at ℓ 1–3 m.
    pub inducing_iterative: bool,
    /// Largest inducing grid (nodes) solved iteratively; larger maps use the local method
    /// (a refresh re-solves the whole grid: the 10⁶-cell benchmark's 44,000 nodes take
    /// 14–37 s CPU iteratively, 4–9 s with the local method).
    pub inducing_iterative_max_nodes: usize,
    /// Points per local neighbourhood (the `--neighbours` default).
    pub neighbours: usize,
    /// Side of the finest square bins points are kept in, metres: the map's memory of the
    /// data (re-binning for new hyperparameters starts from these).
    pub bin_size: f64,
    /// Distance (m) over which the errors of points carrying their own noise variance (the
    /// sidescan reconstruction's) are correlated: the map takes them as at most one
    /// independent observation per disc of this radius (or of the shorter length scale, when
    /// that is smaller), by scaling each bin's noise variance with the number of such points
    /// around it (those less precise counted in proportion). 0: their errors are independent.
    pub point_error_length: f64,
    /// Side of the bins the GP sees, in length scales (the smaller of ℓx, ℓy), rounded down
    /// to a whole multiple of `bin_size` (at least one): binning error grows as (bin/ℓ)², and
    /// larger bins let `neighbours` bins cover the whole neighbourhood.
    pub bin_length_scales: f64,
    /// Largest side of the square tile of cells sharing one neighbourhood and factorisation,
    /// metres.
    pub tile_size: f64,
    /// Tile side in length scales (the smaller of ℓx, ℓy), when that is below `tile_size`:
    /// tiles stay small against the correlation length.
    pub tile_length_scales: f64,
    /// Neighbourhood search radius, in length scales, around a tile.
    pub radius: f64,
    /// Spread of a neighbourhood: within a quadrant, skip candidates closer than this many
    /// times their distance from the tile centre to a point already taken (0 = nearest).
    pub thinning: f64,
    /// Worker threads for the per-tile solves of a map refresh; 0 = the available
    /// parallelism, at most 2. Results do not depend on it.
    pub threads: usize,
    /// Map resolution (cell side, metres) when `--resolution` is not given.
    pub resolution: f64,
    /// Use augmented inputs `(x, y, z̄)` by default.
    pub augmented: bool,
    /// Most points the hyperparameter learner looks at (a seeded subsample).
    pub learn_points: usize,
    /// Random restarts of the optimiser besides the data-driven start.
    pub restarts: usize,
    /// Seed for subsampling and restarts when `--seed` is not given.
    pub seed: u64,
    /// Bounds on length scales, metres.
    pub length_scale_min: f64,
    /// Upper bound on length scales, metres.
    pub length_scale_max: f64,
    /// Bounds on the noise standard deviation, metres.
    pub noise_std_min: f64,
    /// Upper bound on the noise standard deviation, metres.
    pub noise_std_max: f64,
    /// With augmented inputs, the x/y length scales may grow to at most this many times the
    /// plain model's, so the map stays a spatial model.
    pub augmented_xy_factor: f64,
    /// `--exact` refuses more points than this (`O(n³)` time, `O(n²)` memory).
    pub exact_max_points: usize,
}

impl Default for MapConfig {
    fn default() -> Self {
        MapConfig {
            method: MapMethod::Inducing,
            inducing_spacing: 0.55,
            inducing_margin: 1.75,
            inducing_max_nodes: 1500,
            inducing_iterative: true,
            inducing_iterative_max_nodes: 20_000,
            neighbours: 100,
            bin_size: 0.5,
            point_error_length: 5.0,
            bin_length_scales: 0.25,
            tile_size: 8.0,
            tile_length_scales: 1.0,
            radius: 2.5,
            thinning: 0.15,
            threads: 0,
            resolution: 1.0,
            augmented: false,
            learn_points: 2000,
            restarts: 2,
            seed: 0,
            length_scale_min: 0.5,
            length_scale_max: 500.0,
            noise_std_min: 0.005,
            noise_std_max: 5.0,
            augmented_xy_factor: 2.0,
            exact_max_points: 6000,
        }
    }
}

impl MapConfig {
    /// The radius (m) within which the errors of points with their own noise variance are
    /// shared, for a map whose shortest horizontal length scale is `shortest_length`:
    /// `point_error_length`, never wider than that length scale (an error correlated over more
    /// than ℓ is already one error per ℓ to the GP, and a wider disc would smooth away relief
    /// it can resolve).
    pub fn error_radius(&self, shortest_length: f64) -> f64 {
        self.point_error_length.min(shortest_length)
    }

    /// Check values that parse but make no sense; the error names the key (`map.KEY`).
    pub fn validate(&self) -> Result<(), String> {
        let pos = |v: f64, k: &str| crate::validate::positive(&format!("map.{k}"), v);
        if self.neighbours < 4 {
            return Err(format!(
                "map.neighbours = {}: need at least 4",
                self.neighbours
            ));
        }
        if !(self.inducing_spacing > 0.0 && self.inducing_spacing <= 1.0) {
            return Err(format!(
                "map.inducing_spacing = {}: must be in (0, 1] length scales",
                self.inducing_spacing
            ));
        }
        crate::validate::non_negative("map.inducing_margin", self.inducing_margin)?;
        if !(1..=20_000).contains(&self.inducing_max_nodes) {
            return Err(format!(
                "map.inducing_max_nodes = {}: must be in 1..=20000 (a dense solve)",
                self.inducing_max_nodes
            ));
        }
        let most = super::gridgp::MAX_NODES;
        if !(1..=most).contains(&self.inducing_iterative_max_nodes) {
            return Err(format!(
                "map.inducing_iterative_max_nodes = {}: must be in 1..={most}",
                self.inducing_iterative_max_nodes
            ));
        }
        pos(self.bin_size, "bin_size")?;
        crate::validate::non_negative("map.point_error_length", self.point_error_length)?;
        pos(self.bin_length_scales, "bin_length_scales")?;
        pos(self.tile_size, "tile_size")?;
        pos(self.tile_length_scales, "tile_length_scales")?;
        pos(self.radius, "radius")?;
        pos(self.resolution, "resolution")?;
        crate::validate::fraction("map.thinning", self.thinning)?;
        if self.threads > 256 {
            return Err(format!(
                "map.threads = {}: at most 256 (0 = automatic)",
                self.threads
            ));
        }
        pos(self.length_scale_min, "length_scale_min")?;
        pos(self.length_scale_max, "length_scale_max")?;
        pos(self.noise_std_min, "noise_std_min")?;
        pos(self.noise_std_max, "noise_std_max")?;
        pos(self.augmented_xy_factor, "augmented_xy_factor")?;
        if self.learn_points < 10 {
            return Err(format!(
                "map.learn_points = {}: need at least 10",
                self.learn_points
            ));
        }
        if self.length_scale_max <= self.length_scale_min {
            return Err("map.length_scale_max must exceed map.length_scale_min".into());
        }
        if self.noise_std_max <= self.noise_std_min {
            return Err("map.noise_std_max must exceed map.noise_std_min".into());
        }
        Ok(())
    }

    /// Threads a refresh uses: `threads`, or for 0 the available parallelism capped at 2.
    pub fn resolved_threads(&self) -> usize {
        match self.threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get().min(2)),
            n => n,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn method_parses_and_bad_inducing_settings_name_their_key() {
        let c: MapConfig = toml::from_str("method = \"local\"").unwrap();
        assert_eq!(c.method, MapMethod::Local);
        assert!(toml::from_str::<MapConfig>("method = \"exact\"").is_err());
        for (c, key) in [
            (
                MapConfig {
                    inducing_spacing: 0.0,
                    ..MapConfig::default()
                },
                "map.inducing_spacing",
            ),
            (
                MapConfig {
                    inducing_spacing: 1.5,
                    ..MapConfig::default()
                },
                "map.inducing_spacing",
            ),
            (
                MapConfig {
                    inducing_margin: f64::NAN,
                    ..MapConfig::default()
                },
                "map.inducing_margin",
            ),
            (
                MapConfig {
                    inducing_max_nodes: 0,
                    ..MapConfig::default()
                },
                "map.inducing_max_nodes",
            ),
            (
                MapConfig {
                    inducing_iterative_max_nodes: 0,
                    ..MapConfig::default()
                },
                "map.inducing_iterative_max_nodes",
            ),
            (
                MapConfig {
                    point_error_length: -1.0,
                    ..MapConfig::default()
                },
                "map.point_error_length",
            ),
            (
                MapConfig {
                    point_error_length: f64::NAN,
                    ..MapConfig::default()
                },
                "map.point_error_length",
            ),
        ] {
            let e = c.validate().unwrap_err();
            assert!(e.contains(key), "{e}");
        }
        assert!(MapConfig::default().validate().is_ok());
    }
}

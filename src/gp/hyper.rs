//! Hyperparameters of the SE-ARD GP and their JSON file
//! (`{"signal_std", "noise_std", "length_scales", "log_marginal_likelihood"}`).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::InputError;

/// Kernel and noise hyperparameters. `length_scales` has 2 entries (`ℓx, ℓy`) or 3 with
/// augmented inputs (`ℓx, ℓy, ℓz`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hyper {
    /// σf, metres: prior standard deviation of depth about the prior mean.
    pub signal_std: f64,
    /// σn, metres: standard deviation of one raw observation's noise.
    pub noise_std: f64,
    /// ℓ per input dimension, metres.
    pub length_scales: Vec<f64>,
    /// The exact log marginal likelihood of the points these were learned on (the learning
    /// subsample), when known.
    #[serde(default)]
    pub log_marginal_likelihood: Option<f64>,
}

impl Hyper {
    /// Hyperparameters with no known log marginal likelihood.
    pub fn new(signal_std: f64, noise_std: f64, length_scales: Vec<f64>) -> Self {
        Hyper {
            signal_std,
            noise_std,
            length_scales,
            log_marginal_likelihood: None,
        }
    }

    /// The shortest horizontal length scale (ℓx, ℓy) of any of `hs`, m (∞ for none): what
    /// sizes a map's bins, tiles and error discs.
    pub fn shortest_xy_length<'a>(hs: impl IntoIterator<Item = &'a Hyper>) -> f64 {
        hs.into_iter()
            .flat_map(|h| h.length_scales.iter().take(2))
            .fold(f64::INFINITY, |a, &b| a.min(b))
    }

    /// Number of input dimensions (2 plain, 3 augmented).
    pub fn dim(&self) -> usize {
        self.length_scales.len()
    }

    /// Every value finite and positive, 2 or 3 length scales; the message names the field.
    pub fn validate(&self) -> Result<(), String> {
        let pos = |v: f64, n: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("`{n}` = {v} must be a positive finite number"))
            }
        };
        pos(self.signal_std, "signal_std")?;
        pos(self.noise_std, "noise_std")?;
        if !(2..=3).contains(&self.length_scales.len()) {
            return Err(format!(
                "`length_scales` has {} entries: expected [lx, ly] or [lx, ly, lz]",
                self.length_scales.len()
            ));
        }
        for &l in &self.length_scales {
            pos(l, "length_scales")?;
        }
        Ok(())
    }

    /// Log-space parameter vector `[ln σf, ln σn, ln ℓ1, …]` (the optimiser's coordinates and
    /// the order of [`crate::gp::exact::ExactGp::lml_gradient`]).
    pub fn to_log(&self) -> Vec<f64> {
        let mut v = vec![self.signal_std.ln(), self.noise_std.ln()];
        v.extend(self.length_scales.iter().map(|l| l.ln()));
        v
    }

    /// Inverse of [`Hyper::to_log`].
    pub fn from_log(theta: &[f64]) -> Self {
        Hyper::new(
            theta[0].exp(),
            theta[1].exp(),
            theta[2..].iter().map(|t| t.exp()).collect(),
        )
    }

    /// Read and validate a hyperparameters JSON file; errors name the file (and line).
    pub fn read_json(path: &Path) -> Result<Self, InputError> {
        Self::checked(crate::jsonfile::read(path)?, path)
    }

    #[cfg(test)]
    fn parse_json(text: &str, path: &Path) -> Result<Self, InputError> {
        Self::checked(crate::jsonfile::parse(text, path)?, path)
    }

    fn checked(h: Hyper, path: &Path) -> Result<Self, InputError> {
        h.validate().map_err(|m| InputError::invalid(path, m))?;
        Ok(h)
    }

    pub(crate) fn write_json(&self, path: &Path) -> Result<(), InputError> {
        crate::jsonfile::write(path, self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_round_trip_and_errors_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("h.json");
        let mut h = Hyper::new(1.5, 0.1, vec![8.0, 6.0]);
        h.log_marginal_likelihood = Some(-12.5);
        h.write_json(&p).unwrap();
        assert_eq!(Hyper::read_json(&p).unwrap(), h);
        let e = Hyper::parse_json("{\"signal_std\": 1,\n \"noise_std\": x}", &p)
            .unwrap_err()
            .to_string();
        assert!(e.contains("h.json:2"), "{e}");
        let e = Hyper::parse_json(
            r#"{"signal_std": 1, "noise_std": -1, "length_scales": [1, 2]}"#,
            &p,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("h.json") && e.contains("noise_std"), "{e}");
        let e = Hyper::parse_json(
            r#"{"signal_std": 1, "noise_std": 1, "length_scales": [1]}"#,
            &p,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("length_scales"), "{e}");
    }

    #[test]
    fn log_coordinates_round_trip() {
        let h = Hyper::new(2.0, 0.3, vec![5.0, 7.0, 0.5]);
        let back = Hyper::from_log(&h.to_log());
        for (a, b) in back.to_log().iter().zip(h.to_log()) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}

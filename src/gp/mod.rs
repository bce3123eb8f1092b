//! Gaussian-process depth map: kernel, exact GP, hyperparameter learning, local approximation
//! and the incremental [`DepthMap`] over a grid.
//!
//! Conventions: squared-exponential kernel with one length scale per input
//! dimension, inputs `(x, y)` or `(x, y, z̄)`; constant prior mean = mean of the training
//! depths; variances are of the latent depth (no observation noise added), m². Points with
//! their own noise variance (the sidescan reconstruction's) have errors correlated over metres:
//! the map takes them as shared within `map.point_error_length` ([`bins::Bins::share`],
//! [`TrainingSet::share_errors`]), not as independent soundings.

pub mod bins;
pub mod build;
pub mod config;
pub mod data;
pub mod dense;
pub mod exact;
pub mod example;
pub mod gridgp;
pub mod hyper;
pub mod inducing;
pub mod kernel;
pub mod learn;
pub mod local;
pub mod map;
pub mod summary;

pub use config::{MapConfig, MapMethod};
pub use data::{InputPoint, TrainingSet};
pub use exact::ExactGp;
pub use hyper::Hyper;
pub use kernel::SeArd;
pub use map::{DepthMap, RefreshStats};

/// Failures of the numerical core (never bad file input: that is [`crate::error::InputError`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GpError {
    /// No observation to fit.
    #[error("no training data")]
    NoData,
    /// Invalid hyperparameters or inputs.
    #[error("{0}")]
    Invalid(String),
    /// Cholesky failed even with this much jitter.
    #[error("kernel matrix is not positive definite even with jitter {0:e}")]
    NotPositiveDefinite(f64),
    /// A non-finite value appeared in the named quantity.
    #[error("non-finite value in {0}")]
    NonFinite(&'static str),
}

//! The one integration-test binary: CLI, reference comparisons, HIL over ptys, replay.

mod common;
mod decode;
mod experiment;
mod hil;
mod link;
mod map;
mod plan;
mod recon;
mod sim;

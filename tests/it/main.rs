//! The one integration-test binary: CLI, reference comparisons, HIL over ptys, replay.

mod common;
mod daemon;
mod decode;
mod demo;
mod experiment;
mod hil;
mod link;
mod map;
mod plan;
mod proto;
mod recon;
mod recovery;
mod sim;

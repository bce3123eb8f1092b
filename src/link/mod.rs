//! The autopilot link: MAVLink dialect glue, frame codec, mission building and upload state
//! machine, heartbeat and peer tracking, vehicle monitor, and transports.
//!
//! Everything but [`transport`] and [`session`] is pure: bytes, messages and ticks in,
//! messages, deadlines and events out, all machines in the one shape of [`machine`].
//! [`session::run_session`] is the one task that drives them over the port.

pub mod approval;
pub mod codec;
pub mod config;
pub mod dialect;
pub mod machine;
pub mod mission;
pub mod monitor;
pub mod peer;
pub mod session;
pub mod transport;
pub mod upload;
pub use config::LinkConfig;

//! The mission: what the daemon flies (`[mission]`, `[ports]`), the initial survey, and the
//! mission state machine ([`machine`]) — pure: events in, actions out, no clock or I/O.

pub mod config;
pub mod machine;

pub use config::{initial_lines, MissionConfig, PortsConfig, PortsFile};
pub use machine::{Action, Event, Machine, Phase, Saved, Source};

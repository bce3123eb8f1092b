//! The onboard daemon (`bathyplan run`): tokio tasks that only move bytes and events — one
//! reader per sensor port, the link session — a worker thread for everything heavy, and one
//! event loop ([`run`]) that owns the mission state machine and carries out its actions.
//!
//! ```text
//!  sonar port ─► sensors::read_port ─┐            ┌─► state dir (map, plans, decisions, status)
//!  DVL port   ─► sensors::read_port ─┤  intake ─► worker thread ┤
//!  autopilot bytes (link's tap) ─────┤ (journal, │  (fusion, map, │
//!  control jobs (event loop) ────────┘  decode)  │  learn, plan)  └─► replies ─┐
//!                                      journal ◄─┘                           │
//!  autopilot ◄─► link::session ◄─ commands ─┐                                 │
//!                   └─ events ─────────────► event loop (mission::Machine) ◄──┘
//! ```
//! Nothing but the event loop mutates mission state; shutdown is one trigger fanned out to
//! every task. Everything the worker takes passes the [`intake`] in journal order, so
//! [`replay`] feeds the worker exactly what it took live.

pub mod intake;
pub mod notify;
pub mod recovery;
pub mod replay;
pub mod replay_record;
pub mod sensors;
pub mod shutdown;
pub mod state_dir;
pub mod worker;

mod event_loop;
mod mission_loop;
mod setup;

pub use event_loop::{run, MissionReport};
pub use setup::{prepare, DaemonError, Prepared, RunOptions};

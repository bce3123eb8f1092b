//! Hardware-in-the-loop simulator: lakebed, vehicle, sidescan, DVL and autopilot emulators
//! speaking the real wire formats.
//!
//! The pure part ([`engine`], [`vehicle`], [`sonar_model`], [`dvl_model`], the writers) runs
//! on a simulated clock in fixed steps and never touches a clock, port or file; the shell
//! ([`pty`], [`run`], [`truth`]) delivers its bytes and paces it against the wall clock
//! ([`clock`]).

pub mod autopilot;
pub mod clock;
pub mod dvl_model;
pub mod engine;
pub mod operator;
pub mod pty;
pub mod run;
pub mod s81;
pub mod scenario;
pub mod sonar_model;
pub mod truth;
pub mod vehicle;

pub use engine::{mission_from_plan, record, Recording, Sim, StepOutput, TruthRow};
pub use scenario::Scenario;

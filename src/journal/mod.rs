//! The journal: every byte read from the sonar, DVL and autopilot ports, before it is
//! decoded, and the daemon's events (decisions, plans, uploads, the mission state at each
//! surfacing), in append order, durable within a stated window — what recovery after a crash
//! and `bathyplan replay` are built on.
//!
//! ```text
//!  port readers ─ append_bytes ─┐  bounded channel   ┌──────────── writer thread ───────────┐
//!  event loop ── append_event ──┼───────────────────►│ frame + CRC ─► bytes-NNNNNNNN.bpj     │
//!  surfacing ─── sync ──────────┘ (+ sync requests)  │            └─► events-NNNNNNNN.bpj    │
//!                                                    │ group commit: write + fdatasync       │
//!                                                    └───────────────────────────────────────┘
//!  journal::read(dir) ─► records in append order (the two lanes merged by sequence number)
//! ```
//!
//! ## The store: a CRC-framed append-only segment log
//! The issue's default was SQLite in WAL mode; this is the alternative, chosen because:
//! - **The torn tail is ours to see and count.** A record is `len | crc | body` and the CRC
//!   covers the length; on open the last segment is read frame by frame, cut at the first
//!   frame that is short or does not check, and the bytes cut are reported exactly
//!   ([`RecoveryReport::lost_bytes`]). SQLite discards a torn WAL tail inside its own recovery
//!   and says nothing of how much, and a damaged page in the main file makes the database
//!   "malformed" as a whole rather than losing only what came after the damage.
//! - **Size and speed are a draw, so they do not decide.** A day at the simulator's mix
//!   (2.07 million records, 687 MB of payload; the issue-10 note has the figures): this log
//!   takes 756 MB (10.0 % framing, 33 bytes a record), SQLite 3.40 in WAL mode 769 MB
//!   (11.9 %) after a checkpoint; the log wrote the day in 12 s through its writer thread,
//!   SQLite (driven from Python) in 23 s, both against ~24 records/s from a vehicle; opening
//!   the day took 0.8 s for the log (every frame checked) and 0.9 s for SQLite (a count).
//! - **No C library in the flight binary** (a bundled SQLite adds its whole amalgamation
//!   to every clean build on the 2-core machines CI runs on) and no schema to migrate; the
//!   format is the ~40 lines of [`frame`], readable by anything that reads a length and a
//!   CRC.
//!
//! What SQLite would have given for free — queries — the journal needs only two of: all
//! records in order, and events of one kind. So events go to their own lane (files
//! `events-*.bpj`, kilobytes per dive) and port bytes to theirs (`bytes-*.bpj`, the bulk);
//! every record carries one sequence number, and the reader merges the lanes by it. Reading
//! the mission state at the last surfacing reads the events lane alone.
//!
//! ## Durability and the loss window
//! Appends never block: they go into a bounded channel (`queue_records`) drained by a
//! dedicated writer thread, off the async runtime. The writer writes and `fdatasync`s both
//! lanes at most `commit_interval_ms` after the oldest record not yet committed arrived
//! (group commit), and at once on [`JournalHandle::sync`], which returns when everything
//! appended before it is durable. **Worst-case loss on a power cut: the records of the last
//! `commit_interval_ms` (200 ms by default) plus the time of one fdatasync; nothing appended
//! before a `sync()` that returned `Ok`.** A `kill -9` of the daemon alone loses at most what
//! is still in the channel and the writer's buffer (the same window), since what was
//! written is in the page cache.
//!
//! ## Size and the full policy
//! A day at the simulator's rates (10 pings/s × 640 bytes, 5 Hz PD0 ensembles of 223 bytes,
//! MAVLink telemetry ~0.4 kB/s) is 0.76 GB with framing; `max_bytes` (default 2 GiB) caps
//! all segments of both lanes. Nothing is ever deleted to make room: recovery and replay
//! need the whole mission. When a port-bytes record would pass `max_bytes −
//! event_reserve_bytes`, port bytes stop for good (state [`JournalState::Full`]) while
//! events still go in up to `max_bytes`; a full disk (`ENOSPC`, `EDQUOT`) is the same state
//! and stops everything. Any other write error is [`JournalState::Error`]. Every such change
//! is a `tracing::error!`, shows in [`JournalHandle::stats`] (for `status.json`) and once in
//! [`JournalHandle::take_alert`] (for a STATUSTEXT); dropped records are counted. The caller
//! never sees a panic or an error from an append; [`JournalHandle::sync`] answers
//! [`JournalError::Incomplete`] once anything was dropped.
//!
//! ## Damage
//! On open ([`Journal::spawn`]) every segment is read and every frame checked: the last
//! segment of each lane is truncated after its last good frame (a torn or garbled tail);
//! damage inside an older segment (bit rot, not a power cut) is skipped by readers from the
//! damaged frame to the end of that segment, reported as
//! [`RecoveryReport::damaged_bytes`] and left on disk for inspection.

pub mod config;
pub mod frame;
pub mod reader;
pub mod segment;
pub mod writer;

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

pub use config::JournalConfig;
pub use reader::{read, Events, JournalReader, Records};
pub use writer::{Journal, JournalHandle};

/// The port a byte record was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[repr(u8)]
pub enum Port {
    /// The sidescan port.
    Sonar = 0,
    /// The DVL port.
    Dvl = 1,
    /// The autopilot (MAVLink) port.
    Autopilot = 2,
}

impl Port {
    fn from_tag(tag: u8) -> Option<Port> {
        match tag {
            0 => Some(Port::Sonar),
            1 => Some(Port::Dvl),
            2 => Some(Port::Autopilot),
            _ => None,
        }
    }
}

/// When a record was received: wall clock (µs since the Unix epoch) and monotonic clock (µs
/// of `CLOCK_MONOTONIC`, which does not jump when GPS or NTP sets the wall clock).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Stamp {
    /// Wall clock, µs since the Unix epoch.
    pub wall_us: u64,
    /// Monotonic clock, µs of `CLOCK_MONOTONIC`.
    pub mono_us: u64,
}

impl Stamp {
    /// Both clocks now (the shell's clock; replay passes its own stamps).
    pub fn now() -> Stamp {
        let wall_us = crate::link::machine::unix_now_us();
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes one timespec through a valid pointer.
        let ok = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) } == 0;
        let mono_us = if ok {
            ts.tv_sec as u64 * 1_000_000 + ts.tv_nsec as u64 / 1000
        } else {
            0
        };
        Stamp { wall_us, mono_us }
    }
}

/// Bytes as read from a port, before decoding.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BytesRecord {
    /// The port read.
    pub port: Port,
    /// Wall clock at the read, µs since the Unix epoch.
    pub wall_us: u64,
    /// Monotonic clock at the read, µs.
    pub mono_us: u64,
    /// The bytes read.
    pub bytes: Vec<u8>,
}

/// A daemon event: `kind` names it ("decision", "plan", "upload", "mission_state",
/// "snapshot", …), `json` is its payload as the daemon serialised it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EventRecord {
    /// Event kind (`start`, `snapshot`, …).
    pub kind: String,
    /// Wall clock, µs since the Unix epoch.
    pub wall_us: u64,
    /// Monotonic clock, µs.
    pub mono_us: u64,
    /// Payload JSON.
    pub json: String,
}

/// One journal record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Record {
    /// Port bytes.
    Bytes(BytesRecord),
    /// A daemon event.
    Event(EventRecord),
}

impl Record {
    /// Payload bytes (port bytes, or kind + JSON).
    pub fn payload_len(&self) -> usize {
        match self {
            Record::Bytes(b) => b.bytes.len(),
            Record::Event(e) => e.kind.len() + e.json.len(),
        }
    }
}

/// The journal's health, for `status.json` and STATUSTEXT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JournalState {
    /// Journaling everything.
    #[default]
    Ok,
    /// Out of room (`max_bytes` reached, or the disk is full): port bytes are no longer
    /// journaled (events still are while the reserve lasts, unless the disk itself is full).
    Full,
    /// A write failed for another reason: nothing more is journaled this run.
    Error,
    /// `journal.enabled = false`.
    Disabled,
}

/// The journal's figures, for `status.json`.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct JournalStats {
    /// Journaling, full, failed or disabled.
    pub state: JournalState,
    /// Records written this run (port bytes, events).
    pub records: u64,
    /// Event records written this run.
    pub events: u64,
    /// Payload bytes written this run.
    pub bytes: u64,
    /// Size of all segment files (both lanes), bytes.
    pub bytes_on_disk: u64,
    /// Segment files, both lanes.
    pub segments: u64,
    /// Group commits done.
    pub commits: u64,
    /// Wall time of the last group commit, µs since the Unix epoch; `None` before the first.
    pub last_commit_wall_us: Option<u64>,
    /// Records not journaled (queue full, cap, disk full, write error) and their payload bytes.
    pub dropped_records: u64,
    /// Payload bytes of the records not journaled.
    pub dropped_bytes: u64,
    /// Why the state is not `ok`.
    pub last_error: Option<String>,
}

/// What opening the journal found.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RecoveryReport {
    /// Records kept, port bytes and events.
    pub records: u64,
    /// Event records kept.
    pub events: u64,
    /// Bytes cut from the torn or corrupt tails of the last segments.
    pub lost_bytes: u64,
    /// Bytes of damage inside older segments, skipped by readers (left on disk).
    pub damaged_bytes: u64,
    /// Segment files and their total size.
    pub segments: u64,
    /// Total size of the segment files, bytes.
    pub bytes_on_disk: u64,
    /// The sequence number the next record gets.
    pub next_seq: u64,
    /// Time the open took, µs.
    pub open_us: u64,
}

/// Errors of the journal; each names the path where there is one.
#[derive(Debug, thiserror::Error)]
pub enum JournalError {
    /// A journal file could not be opened, read or written.
    #[error("journal {path}: {cause}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        // The message says the cause; not also a `source()`, or `{:#}` prints it twice.
        /// The I/O error.
        cause: std::io::Error,
    },
    /// Another process holds the journal's lock.
    #[error("journal {path}: in use by another process (lock held)")]
    Locked {
        /// The lock file (`LOCK` in the journal directory).
        path: PathBuf,
    },
    #[error(
        "journal incomplete (state {state:?}, {dropped_records} records not journaled): {detail}"
    )]
    /// Records were dropped since the journal was opened.
    Incomplete {
        /// The journal's state.
        state: JournalState,
        /// Records not journaled.
        dropped_records: u64,
        /// The last error, or `records dropped`.
        detail: String,
    },
    /// The writer thread has stopped.
    #[error("journal writer thread is gone")]
    WriterGone,
}

impl JournalError {
    fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        JournalError::Io {
            path: path.into(),
            cause: source,
        }
    }
}

#[cfg(test)]
mod tests;

//! The `[journal]` section: where the limits of the journal are set.

use serde::{Deserialize, Serialize};

/// Settings of the `[journal]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JournalConfig {
    /// Journal port bytes and daemon events at all.
    pub enabled: bool,
    /// Group commit: appended records are written and fdatasync'ed at most this long after
    /// they were appended (ms). This is the worst-case loss window of a power cut.
    pub commit_interval_ms: u64,
    /// Cap on the journal's size on disk, all segments of both lanes (bytes). Past it the
    /// journal stops (state `full`); nothing old is deleted, recovery needs all of it.
    pub max_bytes: u64,
    /// Of `max_bytes`, this much is kept for daemon events once port bytes no longer fit, so
    /// decisions, plans and the mission state still reach the journal after it is `full`.
    pub event_reserve_bytes: u64,
    /// A new segment file is started when the current one would pass this size (bytes);
    /// it bounds the file a torn tail is cut from and the unit of copying a journal off.
    pub segment_bytes: u64,
    /// Records queued for the writer thread at most; past it appends are dropped, counted
    /// and logged (a stalled disk must not grow the daemon's memory without bound).
    pub queue_records: usize,
}

impl Default for JournalConfig {
    fn default() -> Self {
        JournalConfig {
            enabled: true,
            commit_interval_ms: 200,
            max_bytes: 2 << 30,
            event_reserve_bytes: 16 << 20,
            segment_bytes: 64 << 20,
            queue_records: 65_536,
        }
    }
}

impl JournalConfig {
    /// Check the values; the message names the key.
    pub fn validate(&self) -> Result<(), String> {
        if !(1..=60_000).contains(&self.commit_interval_ms) {
            return Err(format!(
                "journal.commit_interval_ms: must be in 1..=60000 ms, got {}",
                self.commit_interval_ms
            ));
        }
        if self.segment_bytes < 4096 {
            return Err(format!(
                "journal.segment_bytes: must be at least 4096, got {}",
                self.segment_bytes
            ));
        }
        if self.event_reserve_bytes >= self.max_bytes {
            return Err(format!(
                "journal.event_reserve_bytes: must be less than journal.max_bytes ({}), got {}",
                self.max_bytes, self.event_reserve_bytes
            ));
        }
        if self.queue_records == 0 {
            return Err("journal.queue_records: must be at least 1".into());
        }
        Ok(())
    }
}

//! The one door into the worker. Every byte read from a port is journaled, decoded and its
//! records handed to the worker in one step under one lock, and so is every control job of
//! the event loop (snapshot, decision, finish), journaled as a `job` event. So the worker
//! takes everything in exactly the journal's order, and `bathyplan replay` — which walks the
//! journal and feeds the same decoders and worker — sees the jobs in the order the live worker
//! did. (Without it the sonar reader, the DVL reader and the event loop would each race to
//! the worker's channel, and a decision would see a few pings more or fewer than its
//! journal position says.) The lock is held for a decode of one read: microseconds.
//!
//! The decoders are the [`StreamDecoders`] recovery and replay use, so the GPS fixes too come
//! from the journaled autopilot bytes, not from the link session's own monitor.

use std::sync::{Arc, Mutex};

use serde::{Deserialize, Serialize};

use crate::journal::{JournalHandle, Port, Stamp};
use crate::mission::machine::DecideRequest;
use crate::stream::DropCounts;

use super::recovery::StreamDecoders;
use super::worker::Job;

/// The journal event kind of a control job handed to the worker.
pub const JOB_EVENT: &str = "job";

/// A control job as journaled (the data jobs are the journaled bytes themselves).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JobMark {
    /// Refresh the map and write its snapshot after `done` dives.
    Snapshot {
        /// Dives flown, 1-based count.
        done: usize,
    },
    /// Decide at a surfacing.
    Decide(DecideRequest),
    /// End of the mission: write the final map.
    Finish,
}

impl JobMark {
    pub(crate) fn into_job(self) -> Job {
        match self {
            JobMark::Snapshot { done } => Job::Snapshot { done },
            JobMark::Decide(req) => Job::Decide(req),
            JobMark::Finish => Job::Finish,
        }
    }
}

/// The worker's channel has closed: the daemon is ending.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WorkerGone;

struct Inner {
    journal: JournalHandle,
    jobs: crossbeam_channel::Sender<Job>,
    dec: StreamDecoders,
}

/// Shared by the sensor readers, the link's byte tap and the event loop.
#[derive(Clone)]
pub struct Intake {
    inner: Arc<Mutex<Inner>>,
}

impl Intake {
    /// An intake journaling to `journal`, decoding with `dec`, handing jobs to `jobs`.
    pub fn new(
        journal: JournalHandle,
        jobs: crossbeam_channel::Sender<Job>,
        dec: StreamDecoders,
    ) -> Self {
        Intake {
            inner: Arc::new(Mutex::new(Inner { journal, jobs, dec })),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        // A panic elsewhere must not stop the data: the state under the lock stays usable.
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Bytes read from `port` at `at`: journaled, decoded, their records to the worker. The
    /// count of records they completed.
    pub fn bytes(&self, port: Port, at: Stamp, bytes: &[u8]) -> Result<u64, WorkerGone> {
        self.bytes_counted(port, at, bytes).map(|(n, _)| n)
    }

    /// [`Self::bytes`], with what the port's decoder has dropped so far (one lock for both:
    /// the sensor readers publish it after every read).
    pub fn bytes_counted(
        &self,
        port: Port,
        at: Stamp,
        bytes: &[u8],
    ) -> Result<(u64, DropCounts), WorkerGone> {
        let mut g = self.lock();
        let Inner { journal, jobs, dec } = &mut *g;
        // Journaled before it is decoded, and even when the worker is gone: nothing read is
        // lost.
        journal.append_bytes(port, at, bytes);
        let mut n = 0u64;
        let mut gone = false;
        dec.read(port, at.wall_us, bytes, &mut |job| {
            n += 1;
            gone |= jobs.send(job).is_err();
        });
        if gone {
            Err(WorkerGone)
        } else {
            Ok((n, dec.drops(port)))
        }
    }

    /// A control job: journaled, then handed to the worker.
    pub fn control(&self, mark: JobMark) -> Result<(), WorkerGone> {
        let g = self.lock();
        g.journal.append_event_json(JOB_EVENT, Stamp::now(), &mark);
        g.jobs.send(mark.into_job()).map_err(|_| WorkerGone)
    }

    /// What the decoder of a sensor port dropped so far.
    pub fn drops(&self, port: Port) -> DropCounts {
        self.lock().dec.drops(port)
    }
}

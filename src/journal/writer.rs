//! The writer thread and the handle the daemon appends through (see the module doc of
//! [`super`] for the policy: group commit, caps, full/error states).

use std::fs::File;
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crossbeam_channel::{select, Receiver, Sender, TrySendError};

use super::frame::{self, Lane};
use super::segment::{self, LaneWriter};
use super::{
    BytesRecord, EventRecord, JournalConfig, JournalError, JournalState, JournalStats, Port,
    Record, RecoveryReport, Stamp,
};

/// How a sync request is answered.
enum Reply {
    Blocking(Sender<Result<(), JournalError>>),
    Async(tokio::sync::oneshot::Sender<Result<(), JournalError>>),
}

impl Reply {
    fn send(self, r: Result<(), JournalError>) {
        match self {
            Reply::Blocking(tx) => {
                let _ = tx.send(r);
            }
            Reply::Async(tx) => {
                let _ = tx.send(r);
            }
        }
    }
}

/// A request to the writer besides records.
enum Ctl {
    Sync(Reply),
    /// Commit, answer, release the lock and end: appends after it are counted drops.
    Close(Reply),
}

/// What the handles and the writer share.
#[derive(Default)]
struct Shared {
    stats: Mutex<JournalStats>,
    /// Appends refused because the queue was full (or the writer gone), and their bytes.
    queue_dropped: AtomicU64,
    queue_dropped_bytes: AtomicU64,
    alert: Mutex<Option<String>>,
}

impl Shared {
    fn stats(&self) -> JournalStats {
        let mut s = self.stats.lock().unwrap_or_else(|p| p.into_inner()).clone();
        s.dropped_records += self.queue_dropped.load(Ordering::Relaxed);
        s.dropped_bytes += self.queue_dropped_bytes.load(Ordering::Relaxed);
        s
    }
}

/// Where appends go: `Clone + Send`, never blocks the caller.
#[derive(Clone)]
pub struct JournalHandle {
    tx: Option<Sender<Record>>,
    ctl: Option<Sender<Ctl>>,
    shared: Arc<Shared>,
}

impl std::fmt::Debug for JournalHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JournalHandle")
            .field("stats", &self.stats())
            .finish()
    }
}

/// Opens a journal directory and starts its writer.
pub struct Journal;

impl Journal {
    /// Open (creating if needed) the journal in `dir`: check every segment, cut torn tails,
    /// lock the directory, and start the writer thread. With `enabled = false` nothing is
    /// opened and the handle drops every append (state `disabled`).
    pub fn spawn(
        dir: &Path,
        cfg: &JournalConfig,
    ) -> Result<(JournalHandle, RecoveryReport), JournalError> {
        if !cfg.enabled {
            return Ok((JournalHandle::disabled(), RecoveryReport::default()));
        }
        let t0 = Instant::now();
        std::fs::create_dir_all(dir).map_err(|e| JournalError::io(dir, e))?;
        let lock = lock_dir(dir)?;
        let mut report = RecoveryReport::default();
        let bytes = open_lane(dir, Lane::Bytes, &mut report)?;
        let events = open_lane(dir, Lane::Events, &mut report)?;
        report.segments = bytes.segments() + events.segments();
        report.bytes_on_disk = bytes.total() + events.total();
        report.open_us = t0.elapsed().as_micros() as u64;
        if report.lost_bytes > 0 || report.damaged_bytes > 0 {
            tracing::warn!(
                dir = %dir.display(),
                lost_bytes = report.lost_bytes,
                damaged_bytes = report.damaged_bytes,
                records = report.records,
                events = report.events,
                "journal recovered: torn or damaged data cut"
            );
        } else {
            tracing::info!(dir = %dir.display(), records = report.records, events = report.events, open_ms = report.open_us / 1000, "journal opened");
        }
        let shared = Arc::new(Shared::default());
        let (tx, rx) = crossbeam_channel::bounded(cfg.queue_records);
        let (ctl, ctl_rx) = crossbeam_channel::unbounded();
        let mut w = Writer {
            cfg: cfg.clone(),
            bytes,
            events,
            seq: report.next_seq,
            shared: shared.clone(),
            stats: JournalStats::default(),
            buf: Vec::with_capacity(4096),
            events_ok: true,
            dead: false,
            dropped_here: (0, 0),
            _lock: lock,
            dir: dir.into(),
        };
        w.publish();
        std::thread::Builder::new()
            .name("journal".into())
            .spawn(move || w.run(rx, ctl_rx))
            .map_err(|e| JournalError::io(dir, e))?;
        Ok((
            JournalHandle {
                tx: Some(tx),
                ctl: Some(ctl),
                shared,
            },
            report,
        ))
    }
}

impl JournalHandle {
    /// A handle that journals nothing (`journal.enabled = false`).
    pub fn disabled() -> JournalHandle {
        let shared = Arc::new(Shared::default());
        shared.stats.lock().expect("fresh mutex").state = JournalState::Disabled;
        JournalHandle {
            tx: None,
            ctl: None,
            shared,
        }
    }

    /// Journal bytes as read from `port`. Never blocks; a refused append is counted.
    pub fn append_bytes(&self, port: Port, at: Stamp, bytes: &[u8]) {
        self.push(Record::Bytes(BytesRecord {
            port,
            wall_us: at.wall_us,
            mono_us: at.mono_us,
            bytes: bytes.to_vec(),
        }));
    }

    /// Journal a daemon event (`json` as serialised by the caller). Never blocks.
    pub fn append_event(&self, kind: &str, at: Stamp, json: &str) {
        self.push(Record::Event(EventRecord {
            kind: kind.into(),
            wall_us: at.wall_us,
            mono_us: at.mono_us,
            json: json.into(),
        }));
    }

    /// Journal a daemon event serialised here; a value that does not serialise is counted
    /// as a drop and logged.
    pub fn append_event_json<T: serde::Serialize>(&self, kind: &str, at: Stamp, value: &T) {
        match serde_json::to_string(value) {
            Ok(json) => self.append_event(kind, at, &json),
            Err(e) => {
                tracing::error!(kind, error = %e, "journal event does not serialise; dropped");
                self.count_drop(0);
            }
        }
    }

    fn push(&self, rec: Record) {
        let Some(tx) = &self.tx else { return };
        let n = rec.payload_len() as u64;
        match tx.try_send(rec) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                let k = self.count_drop(n);
                if k.is_power_of_two() {
                    tracing::error!(
                        dropped = k,
                        "journal queue full (disk stalled?): records dropped"
                    );
                    self.raise(format!("journal queue full: {k} records dropped"));
                }
            }
            Err(TrySendError::Disconnected(_)) => {
                let k = self.count_drop(n);
                if k.is_power_of_two() {
                    tracing::error!(dropped = k, "journal writer gone: records dropped");
                    self.raise("journal writer gone".into());
                }
            }
        }
    }

    fn count_drop(&self, bytes: u64) -> u64 {
        self.shared
            .queue_dropped_bytes
            .fetch_add(bytes, Ordering::Relaxed);
        self.shared.queue_dropped.fetch_add(1, Ordering::Relaxed) + 1
    }

    fn raise(&self, msg: String) {
        *self.shared.alert.lock().unwrap_or_else(|p| p.into_inner()) = Some(msg);
    }

    /// Block until everything appended before this call is durable (written and fdatasync'ed).
    /// `Err(Incomplete)` when anything was dropped since the journal was opened (the durable
    /// part is durable all the same). Not for async code: use [`Self::request_sync`].
    pub fn sync(&self) -> Result<(), JournalError> {
        let Some(ctl) = &self.ctl else { return Ok(()) };
        let (tx, rx) = crossbeam_channel::bounded(1);
        ctl.send(Ctl::Sync(Reply::Blocking(tx)))
            .map_err(|_| JournalError::WriterGone)?;
        rx.recv().map_err(|_| JournalError::WriterGone)?
    }

    /// Make everything durable, end the writer thread and release the directory's lock
    /// (the daemon's last word; a new [`Journal::spawn`] on the directory may follow). Other
    /// clones' appends after it are counted drops.
    pub fn close(self) -> Result<(), JournalError> {
        let Some(ctl) = &self.ctl else { return Ok(()) };
        let (tx, rx) = crossbeam_channel::bounded(1);
        ctl.send(Ctl::Close(Reply::Blocking(tx)))
            .map_err(|_| JournalError::WriterGone)?;
        rx.recv().map_err(|_| JournalError::WriterGone)?
    }

    /// [`Self::sync`] for async code: await the receiver.
    pub fn request_sync(&self) -> tokio::sync::oneshot::Receiver<Result<(), JournalError>> {
        let (tx, rx) = tokio::sync::oneshot::channel();
        match &self.ctl {
            None => {
                let _ = tx.send(Ok(()));
            }
            Some(ctl) => {
                if let Err(e) = ctl.send(Ctl::Sync(Reply::Async(tx))) {
                    if let Ctl::Sync(Reply::Async(tx)) = e.0 {
                        let _ = tx.send(Err(JournalError::WriterGone));
                    }
                }
            }
        }
        rx
    }

    /// The journal's figures as of the last commit (drops counted at once).
    pub fn stats(&self) -> JournalStats {
        self.shared.stats()
    }

    /// The message of the latest change for the worse (full, error, queue drops), once:
    /// what the daemon sends as STATUSTEXT.
    pub fn take_alert(&self) -> Option<String> {
        self.shared
            .alert
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .take()
    }
}

/// Scan a lane's segments, cut the last one's torn tail, and open it for appending.
fn open_lane(
    dir: &Path,
    lane: Lane,
    report: &mut RecoveryReport,
) -> Result<LaneWriter, JournalError> {
    let segs = segment::list(dir, lane).map_err(|e| JournalError::io(dir, e))?;
    let mut sealed = 0;
    let mut last = None;
    for (k, (index, path)) in segs.iter().enumerate() {
        let s = segment::scan(path, lane).map_err(|e| JournalError::io(path, e))?;
        match lane {
            Lane::Bytes => report.records += s.records,
            Lane::Events => report.events += s.records,
        }
        if let Some(q) = s.last_seq {
            report.next_seq = report.next_seq.max(q + 1);
        }
        let bad = s.file_len - s.good_len;
        if k + 1 == segs.len() {
            report.lost_bytes += bad;
            if bad > 0 {
                tracing::warn!(segment = %path.display(), lost_bytes = bad, kept = s.good_len, "journal: torn tail cut");
            }
            last = Some((*index, s.good_len));
        } else {
            sealed += s.file_len;
            if bad > 0 {
                report.damaged_bytes += bad;
                tracing::error!(segment = %path.display(), damaged_bytes = bad, at = s.good_len, "journal: damaged segment, the rest of it is skipped");
            }
        }
    }
    LaneWriter::open(dir, lane, last, sealed, segs.len() as u64)
        .map_err(|e| JournalError::io(segment::segment_path(dir, lane, last.map_or(1, |l| l.0)), e))
}

/// Hold an exclusive lock on `dir/LOCK` while the writer lives (two daemons on one state
/// directory would interleave frames).
fn lock_dir(dir: &Path) -> Result<File, JournalError> {
    let path = dir.join("LOCK");
    let f = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| JournalError::io(&path, e))?;
    // SAFETY: flock on a file descriptor we own.
    let r = unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if r != 0 {
        return Err(JournalError::Locked { path });
    }
    Ok(f)
}

/// The state an I/O error puts the journal in: out of room, or broken.
pub fn state_for(e: &std::io::Error) -> JournalState {
    match e.raw_os_error() {
        Some(libc::ENOSPC) | Some(libc::EDQUOT) | Some(libc::EFBIG) => JournalState::Full,
        _ => JournalState::Error,
    }
}

struct Writer {
    cfg: JournalConfig,
    bytes: LaneWriter,
    events: LaneWriter,
    seq: u64,
    shared: Arc<Shared>,
    stats: JournalStats,
    buf: Vec<u8>,
    /// Events may still be written (false once the disk itself is full or broken).
    events_ok: bool,
    /// A write failed: the files are left alone from then on.
    dead: bool,
    /// Records and bytes dropped by the writer's own checks (cap, state, unframeable).
    dropped_here: (u64, u64),
    _lock: File,
    dir: PathBuf,
}

impl Writer {
    fn run(mut self, rx: Receiver<Record>, ctl: Receiver<Ctl>) {
        let tick = Duration::from_millis(self.cfg.commit_interval_ms);
        let mut due: Option<Instant> = None;
        let mut closing = None;
        loop {
            let wait = due.map_or(Duration::from_secs(3600), |d| {
                d.saturating_duration_since(Instant::now())
            });
            select! {
                recv(rx) -> m => match m {
                    Ok(rec) => {
                        self.write(rec);
                        due.get_or_insert_with(|| Instant::now() + tick);
                    }
                    Err(_) => break,
                },
                recv(ctl) -> c => {
                    let Ok(c) = c else { break };
                    // Everything appended before the request is in `rx` already.
                    while let Ok(rec) = rx.try_recv() {
                        self.write(rec);
                    }
                    self.commit();
                    due = None;
                    match c {
                        Ctl::Sync(reply) => reply.send(self.sync_result()),
                        Ctl::Close(reply) => {
                            closing = Some(reply);
                            break;
                        }
                    }
                }
                default(wait) => {}
            }
            if due.is_some_and(|d| Instant::now() >= d) {
                self.commit();
                due = None;
            }
        }
        // Closed, or every handle is gone: write what is left.
        while let Ok(rec) = rx.try_recv() {
            self.write(rec);
        }
        self.commit();
        tracing::debug!(dir = %self.dir.display(), "journal writer ends");
        if let Some(reply) = closing {
            let r = self.sync_result();
            // Release the receivers and the lock (with `self`) before answering, so the
            // caller may reopen the directory at once.
            drop((rx, ctl, self));
            reply.send(r);
        }
    }

    fn drop_rec(&mut self, n: u64) {
        self.dropped_here.0 += 1;
        self.dropped_here.1 += n;
    }

    fn write(&mut self, rec: Record) {
        let n = rec.payload_len() as u64;
        let lane = match rec {
            Record::Bytes(_) => Lane::Bytes,
            Record::Event(_) => Lane::Events,
        };
        let open = !self.dead
            && match lane {
                Lane::Bytes => self.stats.state == JournalState::Ok,
                Lane::Events => self.events_ok,
            };
        if !open {
            return self.drop_rec(n);
        }
        self.buf.clear();
        let Some(len) = frame::encode(self.seq, &rec, &mut self.buf) else {
            tracing::error!(
                payload = n,
                "journal record cannot be framed (event kind > 255 bytes or record > 16 MiB); dropped"
            );
            return self.drop_rec(n);
        };
        let total = self.bytes.total() + self.events.total() + len as u64;
        let limit = match lane {
            Lane::Bytes => self.cfg.max_bytes - self.cfg.event_reserve_bytes,
            Lane::Events => self.cfg.max_bytes,
        };
        if total > limit {
            let msg = format!(
                "journal full: {} of max_bytes {} used; {} no longer journaled",
                total - len as u64,
                self.cfg.max_bytes,
                if lane == Lane::Bytes {
                    "port bytes"
                } else {
                    "anything"
                }
            );
            if lane == Lane::Events {
                // Once only: no event is tried after this.
                self.events_ok = false;
                self.stats.last_error = None;
            }
            // Counted before the state is published, so whoever sees "full" sees the drop.
            self.drop_rec(n);
            self.set_state(JournalState::Full, msg);
            return;
        }
        self.seq += 1;
        let w = match lane {
            Lane::Bytes => &mut self.bytes,
            Lane::Events => &mut self.events,
        };
        match w.append(&self.buf, self.cfg.segment_bytes) {
            Ok(()) => match lane {
                Lane::Bytes => {
                    self.stats.records += 1;
                    self.stats.bytes += n;
                }
                Lane::Events => {
                    self.stats.events += 1;
                    self.stats.bytes += n;
                }
            },
            Err(e) => self.io_failed(e),
        }
    }

    fn io_failed(&mut self, e: std::io::Error) {
        let st = state_for(&e);
        self.events_ok = false;
        self.dead = true;
        let what = if st == JournalState::Full {
            "disk full"
        } else {
            "write failed"
        };
        self.set_state(st, format!("journal {what} in {}: {e}", self.dir.display()));
    }

    fn commit(&mut self) {
        if self.dead {
            return self.publish();
        }
        let r = self.bytes.commit().and_then(|_| self.events.commit());
        match r {
            Ok(()) => {
                self.stats.commits += 1;
                self.stats.last_commit_wall_us = Some(Stamp::now().wall_us);
            }
            Err(e) => self.io_failed(e),
        }
        self.publish();
    }

    fn set_state(&mut self, st: JournalState, msg: String) {
        // Error outranks full: never go back from error to full.
        if self.stats.state == JournalState::Error
            || (self.stats.state == st && self.stats.last_error.is_some())
        {
            return;
        }
        tracing::error!(state = ?st, "{msg}");
        self.stats.state = st;
        self.stats.last_error = Some(msg.clone());
        *self.shared.alert.lock().unwrap_or_else(|p| p.into_inner()) = Some(msg);
        self.publish();
    }

    fn publish(&mut self) {
        let lost = (
            self.bytes.lost_records + self.events.lost_records,
            self.bytes.lost_bytes + self.events.lost_bytes,
        );
        let mut s = self.stats.clone();
        s.dropped_records = self.dropped_here.0 + lost.0;
        s.dropped_bytes = self.dropped_here.1 + lost.1;
        s.bytes_on_disk = self.bytes.total() + self.events.total();
        s.segments = self.bytes.segments() + self.events.segments();
        *self.shared.stats.lock().unwrap_or_else(|p| p.into_inner()) = s;
    }

    fn sync_result(&self) -> Result<(), JournalError> {
        let s = self.shared.stats();
        if s.state == JournalState::Ok && s.dropped_records == 0 {
            Ok(())
        } else {
            Err(JournalError::Incomplete {
                state: s.state,
                dropped_records: s.dropped_records,
                detail: s.last_error.unwrap_or_else(|| "records dropped".into()),
            })
        }
    }
}

#[cfg(test)]
pub(super) fn state_after_write_to(file: File, dir: &Path) -> (JournalState, u64) {
    // A writer whose bytes lane is `file` (tests give `/dev/full`): one record, one commit.
    let (tx, rx) = crossbeam_channel::bounded(4);
    let (ctl, ctl_rx) = crossbeam_channel::unbounded();
    let shared = Arc::new(Shared::default());
    let w = Writer {
        cfg: JournalConfig::default(),
        bytes: LaneWriter::on_file(dir, Lane::Bytes, file),
        events: LaneWriter::on_file(dir, Lane::Events, tempfile::tempfile().expect("tempfile")),
        seq: 0,
        shared: shared.clone(),
        stats: JournalStats::default(),
        buf: Vec::new(),
        events_ok: true,
        dead: false,
        dropped_here: (0, 0),
        _lock: tempfile::tempfile().expect("tempfile"),
        dir: dir.into(),
    };
    let h = JournalHandle {
        tx: Some(tx),
        ctl: Some(ctl),
        shared,
    };
    let t = std::thread::spawn(move || w.run(rx, ctl_rx));
    h.append_bytes(Port::Sonar, Stamp::default(), &[7; 640]);
    let _ = h.sync();
    h.append_event("after", Stamp::default(), "{}");
    let _ = h.sync();
    let s = h.stats();
    drop(h);
    t.join().expect("writer thread");
    (s.state, s.dropped_records)
}

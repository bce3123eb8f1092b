//! Reading a journal back: all records in append order (for recovery and `bathyplan
//! replay`), or the events lane alone (cheap: kilobytes per dive). Read-only: a damaged
//! tail is skipped and counted, never cut (that is [`super::Journal::spawn`]'s job).

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use super::frame::Lane;
use super::segment::{self, SegmentReader, Stop};
use super::{EventRecord, JournalError, Record};

/// Open a journal directory for reading.
pub fn read(dir: &Path) -> Result<JournalReader, JournalError> {
    let list = |lane| -> Result<Vec<PathBuf>, JournalError> {
        Ok(segment::list(dir, lane)
            .map_err(|e| JournalError::io(dir, e))?
            .into_iter()
            .map(|(_, p)| p)
            .collect())
    };
    Ok(JournalReader {
        bytes: list(Lane::Bytes)?,
        events: list(Lane::Events)?,
    })
}

/// A journal directory's segments, as listed when opened.
#[derive(Debug, Clone)]
pub struct JournalReader {
    bytes: Vec<PathBuf>,
    events: Vec<PathBuf>,
}

impl JournalReader {
    /// Every record, port bytes and events, in append order.
    pub fn records(&self) -> Records {
        Records {
            bytes: LaneIter::new(Lane::Bytes, &self.bytes),
            events: LaneIter::new(Lane::Events, &self.events),
            next_b: None,
            next_e: None,
        }
    }

    /// The events alone, in order (reads only the events lane).
    pub fn events(&self) -> Events {
        Events {
            lane: LaneIter::new(Lane::Events, &self.events),
            kind: None,
        }
    }

    /// The events of one kind, in order.
    pub fn events_of(&self, kind: &str) -> Events {
        Events {
            lane: LaneIter::new(Lane::Events, &self.events),
            kind: Some(kind.into()),
        }
    }

    /// The last event of `kind` (e.g. the mission state at the last surfacing).
    pub fn last_event(&self, kind: &str) -> Result<Option<EventRecord>, JournalError> {
        let mut last = None;
        for e in self.events_of(kind) {
            last = Some(e?);
        }
        Ok(last)
    }
}

/// One lane's frames across its segments; damage skips to the next segment, counted.
struct LaneIter {
    lane: Lane,
    paths: VecDeque<PathBuf>,
    cur: Option<(PathBuf, SegmentReader)>,
    damaged: u64,
}

impl LaneIter {
    fn new(lane: Lane, paths: &[PathBuf]) -> LaneIter {
        LaneIter {
            lane,
            paths: paths.iter().cloned().collect(),
            cur: None,
            damaged: 0,
        }
    }

    fn next_frame(&mut self) -> Option<Result<(u64, Record), JournalError>> {
        loop {
            if self.cur.is_none() {
                let p = self.paths.pop_front()?;
                match SegmentReader::open(&p, self.lane) {
                    Ok(r) => self.cur = Some((p, r)),
                    Err(e) => return Some(Err(JournalError::io(p, e))),
                }
            }
            let (path, r) = self.cur.as_mut().expect("just set");
            match r.next_frame() {
                Ok(Some(f)) => return Some(Ok(f)),
                Ok(None) => self.cur = None,
                Err(Stop::Damage { at }) => {
                    let bad = r.file_len() - at;
                    tracing::warn!(segment = %path.display(), at, bad_bytes = bad, "journal: damaged frame; rest of segment skipped");
                    self.damaged += bad;
                    self.cur = None;
                }
                Err(Stop::Io(e)) => {
                    let p = path.clone();
                    self.cur = None;
                    return Some(Err(JournalError::io(p, e)));
                }
            }
        }
    }
}

/// All records in append order: the two lanes merged by sequence number.
pub struct Records {
    bytes: LaneIter,
    events: LaneIter,
    next_b: Option<(u64, Record)>,
    next_e: Option<(u64, Record)>,
}

impl Records {
    /// Bytes skipped as damaged so far (torn tails included).
    pub fn damaged_bytes(&self) -> u64 {
        self.bytes.damaged + self.events.damaged
    }
}

impl Iterator for Records {
    type Item = Result<Record, JournalError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.next_b.is_none() {
            match self.bytes.next_frame() {
                Some(Ok(f)) => self.next_b = Some(f),
                Some(Err(e)) => return Some(Err(e)),
                None => {}
            }
        }
        if self.next_e.is_none() {
            match self.events.next_frame() {
                Some(Ok(f)) => self.next_e = Some(f),
                Some(Err(e)) => return Some(Err(e)),
                None => {}
            }
        }
        let take_b = match (&self.next_b, &self.next_e) {
            (None, None) => return None,
            (Some(_), None) => true,
            (None, Some(_)) => false,
            (Some((b, _)), Some((e, _))) => b < e,
        };
        let slot = if take_b {
            &mut self.next_b
        } else {
            &mut self.next_e
        };
        slot.take().map(|(_, r)| Ok(r))
    }
}

/// Events in order, optionally of one kind.
pub struct Events {
    lane: LaneIter,
    kind: Option<String>,
}

impl Events {
    /// Bytes skipped as damaged so far.
    pub fn damaged_bytes(&self) -> u64 {
        self.lane.damaged
    }
}

impl Iterator for Events {
    type Item = Result<EventRecord, JournalError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            match self.lane.next_frame()? {
                Err(e) => return Some(Err(e)),
                Ok((_, Record::Event(e))) => {
                    if self.kind.as_deref().is_none_or(|k| k == e.kind) {
                        return Some(Ok(e));
                    }
                }
                Ok((_, Record::Bytes(_))) => {}
            }
        }
    }
}

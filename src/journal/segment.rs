//! Segment files of one lane: naming, scanning (the torn-tail check) and the appending writer.
//!
//! A lane is a sequence of files `bytes-00000001.bpj`, `bytes-00000002.bpj`, … (or `events-…`),
//! each an 8-byte magic followed by frames ([`super::frame`]). Only the last segment is ever
//! appended to; an older one was synced before the next was created.

use std::fs::{File, OpenOptions};
use std::io::{BufReader, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use super::frame::{self, Bad, Lane};
use super::Record;

/// Bytes of the segment header (the magic).
pub const SEG_HEAD: u64 = 8;

/// Flush the pending buffer to the file (no sync) once it holds this much.
const FLUSH_AT: usize = 1 << 20;

fn magic(lane: Lane) -> &'static [u8; 8] {
    match lane {
        Lane::Bytes => b"BPJBYT01",
        Lane::Events => b"BPJEVT01",
    }
}

fn prefix(lane: Lane) -> &'static str {
    match lane {
        Lane::Bytes => "bytes",
        Lane::Events => "events",
    }
}

/// Path of segment `index` of `lane` in `dir`.
pub fn segment_path(dir: &Path, lane: Lane, index: u64) -> PathBuf {
    dir.join(format!("{}-{index:08}.bpj", prefix(lane)))
}

/// The lane's segments in `dir`, by index.
pub fn list(dir: &Path, lane: Lane) -> std::io::Result<Vec<(u64, PathBuf)>> {
    let pre = format!("{}-", prefix(lane));
    let mut v = Vec::new();
    for e in std::fs::read_dir(dir)? {
        let e = e?;
        let name = e.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(num) = name.strip_prefix(&pre).and_then(|r| r.strip_suffix(".bpj")) else {
            continue;
        };
        if let Ok(k) = num.parse::<u64>() {
            v.push((k, e.path()));
        }
    }
    v.sort();
    Ok(v)
}

/// Why reading a segment stopped early.
#[derive(Debug)]
pub enum Stop {
    /// Damage from this offset to the end of the file (torn or corrupt frame, bad magic).
    Damage {
        /// Byte offset in the file where the damage starts.
        at: u64,
    },
    /// The file could not be read.
    Io(std::io::Error),
}

/// Reads the frames of one segment in order, up to its length when opened.
pub struct SegmentReader {
    lane: Lane,
    file: BufReader<File>,
    pos: u64,
    /// Where reading stops: the file length when opened, cut to the damage once found.
    len: u64,
    file_len: u64,
    buf: Vec<u8>,
    checked_magic: bool,
}

impl SegmentReader {
    /// Open a segment of `lane` for reading from its start.
    pub fn open(path: &Path, lane: Lane) -> std::io::Result<SegmentReader> {
        let file = File::open(path)?;
        let len = file.metadata()?.len();
        Ok(SegmentReader {
            lane,
            file: BufReader::with_capacity(256 << 10, file),
            pos: 0,
            len,
            file_len: len,
            buf: Vec::new(),
            checked_magic: false,
        })
    }

    /// File length when opened.
    pub fn file_len(&self) -> u64 {
        self.file_len
    }

    /// Offset just past the last good frame read.
    pub fn pos(&self) -> u64 {
        self.pos
    }

    fn read_exact_at_pos(&mut self, n: usize) -> std::io::Result<()> {
        self.buf.resize(n, 0);
        self.file.read_exact(&mut self.buf[..n])
    }

    /// The next frame: `Ok(None)` at a clean end; `Err(Stop::Damage)` once, then `Ok(None)`.
    pub fn next_frame(&mut self) -> Result<Option<(u64, Record)>, Stop> {
        if !self.checked_magic {
            self.checked_magic = true;
            if self.len < SEG_HEAD {
                let at = 0;
                self.len = 0;
                return Err(Stop::Damage { at });
            }
            self.read_exact_at_pos(SEG_HEAD as usize)
                .map_err(Stop::Io)?;
            if self.buf[..] != magic(self.lane)[..] {
                self.len = 0;
                return Err(Stop::Damage { at: 0 });
            }
            self.pos = SEG_HEAD;
        }
        if self.pos >= self.len {
            return Ok(None);
        }
        let left = self.len - self.pos;
        let damage = |me: &mut Self| {
            let at = me.pos;
            me.len = me.pos; // nothing more from this segment
            Err(Stop::Damage { at })
        };
        if left < frame::HEAD as u64 {
            return damage(self);
        }
        self.read_exact_at_pos(frame::HEAD).map_err(Stop::Io)?;
        let n = match frame::frame_len(&self.buf) {
            Ok(n) if n as u64 <= left => n,
            _ => return damage(self),
        };
        self.buf.resize(n, 0);
        self.file
            .read_exact(&mut self.buf[frame::HEAD..n])
            .map_err(Stop::Io)?;
        match frame::decode(self.lane, &self.buf) {
            Ok((seq, rec, _)) => {
                self.pos += n as u64;
                Ok(Some((seq, rec)))
            }
            Err(Bad::Short { .. } | Bad::Corrupt) => damage(self),
        }
    }
}

/// What a scan of one segment found.
#[derive(Debug, Clone, Copy, Default)]
pub struct Scan {
    /// Good records read.
    pub records: u64,
    /// Sequence number of the last good record; `None` when there is none.
    pub last_seq: Option<u64>,
    /// End of the last good frame (0 when even the magic is bad).
    pub good_len: u64,
    /// Size of the segment file, bytes (beyond `good_len`: damage or a torn tail).
    pub file_len: u64,
}

/// Read a whole segment, checking every frame.
pub fn scan(path: &Path, lane: Lane) -> std::io::Result<Scan> {
    let mut r = SegmentReader::open(path, lane)?;
    let file_len = r.file_len();
    let mut s = Scan {
        file_len,
        ..Default::default()
    };
    loop {
        match r.next_frame() {
            Ok(Some((seq, _))) => {
                s.records += 1;
                s.last_seq = Some(seq);
            }
            Ok(None) => {
                s.good_len = r.pos();
                break;
            }
            Err(Stop::Damage { at }) => {
                s.good_len = at;
                break;
            }
            Err(Stop::Io(e)) => return Err(e),
        }
    }
    Ok(s)
}

/// Appends frames to the lane's last segment, rotating at `segment_bytes`.
pub struct LaneWriter {
    dir: PathBuf,
    lane: Lane,
    index: u64,
    file: File,
    /// Bytes of the current segment in the file (complete frames only).
    written: u64,
    /// Frames not yet written to the file.
    pending: Vec<u8>,
    /// Bytes of the older segments.
    sealed: u64,
    segments: u64,
    dirty: bool,
    pending_records: u64,
    /// Records and bytes that were queued but could not be written (I/O error, disk full).
    pub lost_records: u64,
    /// Payload bytes of `lost_records`.
    pub lost_bytes: u64,
}

impl LaneWriter {
    /// Continue segment `index` at `good_len` (truncating anything after it; rewriting the
    /// magic when even that is damaged), or start segment 1 when `index` is `None`.
    pub fn open(
        dir: &Path,
        lane: Lane,
        last: Option<(u64, u64)>,
        sealed: u64,
        segments: u64,
    ) -> std::io::Result<LaneWriter> {
        let (index, good_len) = last.unwrap_or((1, 0));
        let path = segment_path(dir, lane, index);
        let mut file = OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(&path)?;
        let written = if good_len < SEG_HEAD {
            file.set_len(0)?;
            file.write_all(magic(lane))?;
            file.sync_all()?;
            sync_dir(dir);
            SEG_HEAD
        } else {
            if file.metadata()?.len() != good_len {
                file.set_len(good_len)?;
                file.sync_all()?;
            }
            good_len
        };
        file.seek(SeekFrom::Start(written))?;
        Ok(LaneWriter {
            dir: dir.into(),
            lane,
            index,
            file,
            written,
            pending: Vec::new(),
            sealed,
            segments: segments.max(1),
            dirty: false,
            pending_records: 0,
            lost_records: 0,
            lost_bytes: 0,
        })
    }

    /// Bytes on disk once everything pending is written.
    pub fn total(&self) -> u64 {
        self.sealed + self.written + self.pending.len() as u64
    }

    /// Segment files of this lane.
    pub fn segments(&self) -> u64 {
        self.segments
    }

    /// Queue one frame; rotates first when it would take the segment past `segment_bytes`.
    pub fn append(&mut self, frame: &[u8], segment_bytes: u64) -> std::io::Result<()> {
        let cur = self.written + self.pending.len() as u64;
        if cur > SEG_HEAD && cur + frame.len() as u64 > segment_bytes {
            if let Err(e) = self.rotate() {
                self.lost_records += 1;
                self.lost_bytes += frame.len() as u64;
                return Err(e);
            }
        }
        self.pending.extend_from_slice(frame);
        self.pending_records += 1;
        self.dirty = true;
        if self.pending.len() >= FLUSH_AT {
            self.flush()?;
        }
        Ok(())
    }

    /// Write the pending frames to the file (no sync). On failure the file is cut back to
    /// the last complete frame, so a later open finds no torn tail of ours.
    pub fn flush(&mut self) -> std::io::Result<()> {
        if self.pending.is_empty() {
            return Ok(());
        }
        match self.file.write_all(&self.pending) {
            Ok(()) => {
                self.written += self.pending.len() as u64;
                self.pending.clear();
                self.pending_records = 0;
                Ok(())
            }
            Err(e) => {
                let _ = self.file.set_len(self.written);
                let _ = self.file.seek(SeekFrom::Start(self.written));
                self.lost_records += self.pending_records;
                self.lost_bytes += self.pending.len() as u64;
                self.pending.clear();
                self.pending_records = 0;
                Err(e)
            }
        }
    }

    /// Make everything appended durable (write, then fdatasync).
    pub fn commit(&mut self) -> std::io::Result<()> {
        if !self.dirty {
            return Ok(());
        }
        self.flush()?;
        self.file.sync_data()?;
        self.dirty = false;
        Ok(())
    }

    fn rotate(&mut self) -> std::io::Result<()> {
        self.commit()?;
        let next = self.index + 1;
        let path = segment_path(&self.dir, self.lane, next);
        let mut f = OpenOptions::new()
            .create_new(true)
            .read(true)
            .write(true)
            .open(&path)?;
        if let Err(e) = f.write_all(magic(self.lane)).and_then(|_| f.sync_all()) {
            let _ = std::fs::remove_file(&path);
            return Err(e);
        }
        sync_dir(&self.dir);
        tracing::debug!(segment = %path.display(), "journal segment started");
        self.sealed += self.written;
        self.written = SEG_HEAD;
        self.index = next;
        self.file = f;
        self.segments += 1;
        Ok(())
    }

    /// A writer on an arbitrary file (tests: `/dev/full`).
    #[cfg(test)]
    pub fn on_file(dir: &Path, lane: Lane, file: File) -> LaneWriter {
        LaneWriter {
            dir: dir.into(),
            lane,
            index: 1,
            file,
            written: SEG_HEAD,
            pending: Vec::new(),
            sealed: 0,
            segments: 1,
            dirty: false,
            pending_records: 0,
            lost_records: 0,
            lost_bytes: 0,
        }
    }
}

/// fsync a directory so a new file's name is durable; best effort (not every filesystem
/// allows it, and the data itself is synced on its own).
fn sync_dir(dir: &Path) {
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

//! Sans-IO stream decoding shared by every wire format: push bytes, pull records, with
//! resynchronisation after garbage and drop counts by reason.
//!
//! A format implements [`Format`] — "where could a frame start?" and "parse the frame that
//! starts here" over a byte slice — and [`Framed`] does the rest: buffering, skipping garbage,
//! counting every dropped byte by [`DropReason`], and telling an *incomplete* frame (wait for
//! more bytes) from an *invalid* one (drop it and resynchronise at the next candidate start).
//!
//! Memory: after `next_record` returns `None` the decoder holds at most the format's
//! `MAX_FRAME` bytes (a partial frame); lengths read from the input are checked against that
//! bound before any wait, so no input makes the decoder buffer without bound. (A caller that
//! pushes without pulling holds what it pushed — that is its own memory.)

use std::fmt;

/// Why bytes were dropped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DropReason {
    /// A frame whose checksum or CRC did not match (the bytes up to the next candidate start).
    BadChecksum,
    /// The stream ended inside a frame.
    Truncated,
    /// Bytes that do not start any frame this format knows.
    Garbage,
    /// A well-framed record of a type this decoder does not decode (e.g. an XTF notes packet).
    Unsupported,
    /// A well-framed record whose contents make no sense (e.g. an impossible date).
    BadField,
}

impl DropReason {
    pub(crate) const ALL: [DropReason; 5] = [
        DropReason::BadChecksum,
        DropReason::Truncated,
        DropReason::Garbage,
        DropReason::Unsupported,
        DropReason::BadField,
    ];

    fn index(self) -> usize {
        self as usize
    }

    /// Short name used in summaries and CSV/JSON output.
    pub fn name(self) -> &'static str {
        match self {
            DropReason::BadChecksum => "bad checksum",
            DropReason::Truncated => "truncated",
            DropReason::Garbage => "garbage",
            DropReason::Unsupported => "unsupported",
            DropReason::BadField => "bad field",
        }
    }
}

/// Dropped events and bytes per reason. Contiguous drops of one reason with no record between
/// them count as one event (a run of 500 garbage bytes is one event of 500 bytes).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct DropCounts {
    events: [u64; 5],
    bytes: [u64; 5],
}

impl DropCounts {
    /// Dropped events for `reason`.
    pub fn events(&self, reason: DropReason) -> u64 {
        self.events[reason.index()]
    }
    /// Dropped bytes for `reason`.
    pub fn bytes(&self, reason: DropReason) -> u64 {
        self.bytes[reason.index()]
    }
    /// Dropped events of every reason.
    pub fn total_events(&self) -> u64 {
        self.events.iter().sum()
    }
    /// Dropped bytes of every reason.
    pub fn total_bytes(&self) -> u64 {
        self.bytes.iter().sum()
    }
    /// Whether nothing was dropped.
    pub fn is_empty(&self) -> bool {
        self.total_bytes() == 0
    }
    fn add(&mut self, reason: DropReason, bytes: usize, new_event: bool) {
        if new_event {
            self.events[reason.index()] += 1;
        }
        self.bytes[reason.index()] += bytes as u64;
    }
}

impl fmt::Display for DropCounts {
    /// `none`, or e.g. `bad checksum 2 (1340 B), truncated 1 (212 B)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_empty() {
            return f.write_str("none");
        }
        let mut first = true;
        for r in DropReason::ALL {
            if self.events(r) == 0 {
                continue;
            }
            if !first {
                f.write_str(", ")?;
            }
            first = false;
            write!(f, "{} {} ({} B)", r.name(), self.events(r), self.bytes(r))?;
        }
        Ok(())
    }
}

/// What a format's parser says about the bytes at a candidate frame start.
#[derive(Debug)]
pub enum Step<R> {
    /// A record occupying the first `used` bytes.
    Record {
        /// Bytes the frame occupies.
        used: usize,
        /// The parsed record.
        record: R,
    },
    /// A sound frame of `used` bytes that is dropped for `reason` (unsupported type, bad field).
    Skip {
        /// Bytes the frame occupies.
        used: usize,
        /// Why it is dropped.
        reason: DropReason,
    },
    /// A sound frame of `used` bytes that only updates the format's state (a file header).
    Consumed {
        /// Bytes the frame occupies.
        used: usize,
    },
    /// Not a valid frame here (bad checksum, implausible header): drop this start byte and
    /// resynchronise; the bytes up to the next record are counted as one run under `reason`
    /// (or under the reason of the run already in progress).
    Reject(DropReason),
    /// A plausible prefix of a frame: wait for more bytes.
    Incomplete,
}

/// One wire format: how to find and parse frames in a byte slice. Pure; may keep state that
/// earlier frames establish (the XTF file header's channel table).
pub trait Format {
    /// What a parsed frame yields.
    type Record;
    /// Largest frame `parse` will wait for; it must `Reject` any frame that claims more.
    const MAX_FRAME: usize;
    /// Index of the first byte of `buf` that may start a frame, or `buf.len()` if none. A
    /// trailing partial sync pattern counts as a candidate start.
    fn find_start(&self, buf: &[u8]) -> usize;
    /// Parse the frame that may start at `buf[0]`. `eof`: no more bytes will come.
    fn parse(&mut self, buf: &[u8], eof: bool) -> Step<Self::Record>;
}

/// The push/pull interface every decoder offers.
pub trait Decoder {
    /// What the decoder yields.
    type Record;
    /// Append bytes from the wire or a file.
    fn push(&mut self, bytes: &[u8]);
    /// The next complete record, or `None` until more bytes are pushed (or, after
    /// [`finish`](Decoder::finish), when the stream is exhausted).
    fn next_record(&mut self) -> Option<Self::Record>;
    /// End of input: records that are still complete come out of `next_record`, and the
    /// unfinished tail is then counted as [`DropReason::Truncated`].
    fn finish(&mut self);
    /// What has been dropped so far.
    fn drops(&self) -> &DropCounts;
    /// Bytes currently held.
    fn buffered(&self) -> usize;

    /// Decode a whole input at once (push, finish, drain).
    fn decode_all(&mut self, bytes: &[u8]) -> Vec<Self::Record>
    where
        Self: Sized,
    {
        self.push(bytes);
        self.finish();
        std::iter::from_fn(|| self.next_record()).collect()
    }
}

/// Stream `src` through `dec` in 64 KiB chunks, handing every record to `sink`, then finish
/// the decoder, also when reading stopped at an error, so every record before it is kept.
/// Returns the read error that stopped it, if one did; a sink error returns at once.
pub fn decode_stream<D: Decoder>(
    mut src: impl std::io::Read,
    dec: &mut D,
    mut sink: impl FnMut(D::Record) -> std::io::Result<()>,
) -> std::io::Result<Option<std::io::Error>> {
    let mut buf = vec![0u8; 1 << 16];
    let read_error = loop {
        match src.read(&mut buf) {
            Ok(0) => break None,
            Ok(n) => {
                dec.push(&buf[..n]);
                while let Some(r) = dec.next_record() {
                    sink(r)?;
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => break Some(e),
        }
    };
    dec.finish();
    while let Some(r) = dec.next_record() {
        sink(r)?;
    }
    Ok(read_error)
}

/// A boxed decoder decodes like the one inside (format chosen at run time).
impl<D: Decoder + ?Sized> Decoder for Box<D> {
    type Record = D::Record;
    fn push(&mut self, bytes: &[u8]) {
        (**self).push(bytes)
    }
    fn next_record(&mut self) -> Option<D::Record> {
        (**self).next_record()
    }
    fn finish(&mut self) {
        (**self).finish()
    }
    fn drops(&self) -> &DropCounts {
        (**self).drops()
    }
    fn buffered(&self) -> usize {
        (**self).buffered()
    }
}

/// A [`Decoder`] for any [`Format`]: the buffer, resynchronisation and drop accounting.
#[derive(Debug, Default)]
pub struct Framed<F: Format> {
    format: F,
    buf: Vec<u8>,
    pos: usize,
    eof: bool,
    drops: DropCounts,
    /// Reason of the drop run in progress (merged into one event until a record comes).
    run: Option<DropReason>,
    /// Bytes of records and headers taken in (with `drops` and `buffered`, every byte pushed).
    accepted: u64,
}

impl<F: Format> Framed<F> {
    /// A decoder of `format` with an empty buffer and no drops.
    pub fn new(format: F) -> Self {
        Framed {
            format,
            buf: Vec::new(),
            pos: 0,
            eof: false,
            drops: DropCounts::default(),
            run: None,
            accepted: 0,
        }
    }

    /// Bytes consumed as records or headers; `accepted + drops + buffered` = bytes pushed.
    pub fn accepted_bytes(&self) -> u64 {
        self.accepted
    }

    /// The format's state (e.g. the XTF file header once seen).
    pub fn format(&self) -> &F {
        &self.format
    }

    fn drop_bytes(&mut self, n: usize, reason: DropReason, merge: bool) {
        let new_event = !(merge && self.run == Some(reason));
        self.drops.add(reason, n, new_event);
        if new_event {
            tracing::debug!(reason = reason.name(), offset = self.pos, "dropping bytes");
        }
        self.run = if merge { Some(reason) } else { None };
        self.pos += n;
    }

    fn compact(&mut self) {
        if self.pos > 0 {
            self.buf.drain(..self.pos);
            self.pos = 0;
        }
    }
}

impl<F: Format> Decoder for Framed<F> {
    type Record = F::Record;

    fn push(&mut self, bytes: &[u8]) {
        // Reclaim consumed space before growing (keeps the buffer near one frame).
        if self.pos > 0 && self.pos >= self.buf.len() / 2 {
            self.compact();
        }
        self.buf.extend_from_slice(bytes);
        self.eof = false;
    }

    fn next_record(&mut self) -> Option<F::Record> {
        loop {
            let avail = &self.buf[self.pos..];
            if avail.is_empty() {
                self.compact();
                return None;
            }
            let start = self.format.find_start(avail).min(avail.len());
            if start > 0 {
                let reason = self.run.unwrap_or(DropReason::Garbage);
                self.drop_bytes(start, reason, true);
                continue;
            }
            let eof = self.eof;
            match self.format.parse(avail, eof) {
                Step::Record { used, record } => {
                    debug_assert!(used > 0 && used <= avail.len());
                    let used = used.clamp(1, avail.len());
                    self.pos += used;
                    self.accepted += used as u64;
                    self.run = None;
                    return Some(record);
                }
                Step::Skip { used, reason } => {
                    let used = used.clamp(1, avail.len());
                    self.drop_bytes(used, reason, false);
                }
                Step::Consumed { used } => {
                    let used = used.clamp(1, avail.len());
                    self.pos += used;
                    self.accepted += used as u64;
                    self.run = None;
                }
                // A failed start inside a drop run belongs to that run (one event, one reason).
                Step::Reject(reason) => self.drop_bytes(1, self.run.unwrap_or(reason), true),
                Step::Incomplete if eof => self.drop_bytes(1, DropReason::Truncated, true),
                Step::Incomplete if avail.len() >= F::MAX_FRAME => {
                    // A parser that waits past its own bound: treat the start as garbage.
                    self.drop_bytes(1, DropReason::Garbage, true)
                }
                Step::Incomplete => {
                    self.compact();
                    return None;
                }
            }
        }
    }

    fn finish(&mut self) {
        self.eof = true;
    }

    fn drops(&self) -> &DropCounts {
        &self.drops
    }

    fn buffered(&self) -> usize {
        self.buf.len() - self.pos
    }
}

/// Little-endian field readers over a slice the caller has length-checked.
#[allow(dead_code)] // not every format needs every width
pub(crate) mod le {
    pub fn u16(b: &[u8], at: usize) -> u16 {
        u16::from_le_bytes([b[at], b[at + 1]])
    }
    pub fn i16(b: &[u8], at: usize) -> i16 {
        i16::from_le_bytes([b[at], b[at + 1]])
    }
    pub fn u32(b: &[u8], at: usize) -> u32 {
        u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
    }
    pub fn f32(b: &[u8], at: usize) -> f32 {
        f32::from_bits(u32(b, at))
    }
    pub fn f64(b: &[u8], at: usize) -> f64 {
        let mut a = [0u8; 8];
        a.copy_from_slice(&b[at..at + 8]);
        f64::from_le_bytes(a)
    }
}

/// Microseconds since the Unix epoch of a UTC civil time, `None` if a field is out of range.
pub fn civil_to_us(
    year: i64,
    month: u32,
    day: u32,
    hour: u32,
    minute: u32,
    second: u32,
    micros: u64,
) -> Option<u64> {
    if !(1970..=9999).contains(&year)
        || !(1..=12).contains(&month)
        || !(1..=31).contains(&day)
        || hour > 23
        || minute > 59
        || second > 60
        || micros >= 1_000_000
    {
        return None;
    }
    // Howard Hinnant's days_from_civil.
    let y = if month <= 2 { year - 1 } else { year };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let m = month as i64;
    let doy = (153 * (if m > 2 { m - 3 } else { m + 9 }) + 2) / 5 + day as i64 - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146_097 + doe - 719_468;
    let secs = days * 86_400 + hour as i64 * 3600 + minute as i64 * 60 + second as i64;
    u64::try_from(secs).ok().map(|s| s * 1_000_000 + micros)
}

/// (year, month, day) of a day number since 1970-01-01 (inverse of the above).
pub fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// `YYYY-MM-DDTHH:MM:SS.ffffffZ` of a record time.
pub fn iso_utc(t_us: u64) -> String {
    let secs = t_us / 1_000_000;
    let (y, m, d) = civil_from_days((secs / 86_400) as i64);
    let sod = secs % 86_400;
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}.{:06}Z",
        sod / 3600,
        sod / 60 % 60,
        sod % 60,
        t_us % 1_000_000
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A toy format: frames are `[0xAA, len, payload…, sum]`, sum = wrapping sum of payload.
    #[derive(Default)]
    struct Toy;
    impl Format for Toy {
        type Record = Vec<u8>;
        const MAX_FRAME: usize = 258;
        fn find_start(&self, buf: &[u8]) -> usize {
            buf.iter().position(|&b| b == 0xAA).unwrap_or(buf.len())
        }
        fn parse(&mut self, buf: &[u8], _eof: bool) -> Step<Vec<u8>> {
            if buf.len() < 2 {
                return Step::Incomplete;
            }
            let n = buf[1] as usize;
            if buf.len() < n + 3 {
                return Step::Incomplete;
            }
            let payload = &buf[2..2 + n];
            let sum = payload.iter().fold(0u8, |a, &b| a.wrapping_add(b));
            if sum != buf[2 + n] {
                return Step::Reject(DropReason::BadChecksum);
            }
            Step::Record {
                used: n + 3,
                record: payload.to_vec(),
            }
        }
    }

    #[test]
    fn garbage_and_truncation_are_counted_and_records_kept() {
        let mut d = Framed::new(Toy);
        let mut input = vec![1, 2, 3]; // garbage
        input.extend([0xAA, 2, 5, 6, 11]);
        input.extend([0xAA, 1, 7, 9]); // bad checksum
        input.extend([0xAA, 1, 7, 7]);
        input.extend([0xAA, 5, 1]); // truncated
        let recs = d.decode_all(&input);
        assert_eq!(recs, vec![vec![5, 6], vec![7]]);
        let c = d.drops();
        assert_eq!(
            (c.events(DropReason::Garbage), c.bytes(DropReason::Garbage)),
            (1, 3)
        );
        assert_eq!(
            (
                c.events(DropReason::BadChecksum),
                c.bytes(DropReason::BadChecksum)
            ),
            (1, 4)
        );
        assert_eq!(
            (
                c.events(DropReason::Truncated),
                c.bytes(DropReason::Truncated)
            ),
            (1, 3)
        );
        assert_eq!(c.total_bytes() as usize + 5 + 4, input.len());
        assert_eq!(d.buffered(), 0);
    }

    /// Reads its bytes in 3-byte pieces, then fails.
    struct FailingReader(Vec<u8>, usize);
    impl std::io::Read for FailingReader {
        fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
            if self.1 >= self.0.len() {
                return Err(std::io::Error::other("disk gone"));
            }
            let n = 3.min(self.0.len() - self.1).min(out.len());
            out[..n].copy_from_slice(&self.0[self.1..self.1 + n]);
            self.1 += n;
            Ok(n)
        }
    }

    #[test]
    fn a_stream_that_fails_keeps_its_records_and_counts_the_cut_tail() {
        let mut input = vec![0xAA, 2, 5, 6, 11, 0xAA, 1, 7, 7];
        input.extend([0xAA, 5, 1]); // cut by the failure
        let mut d = Framed::new(Toy);
        let mut got = Vec::new();
        let err = decode_stream(FailingReader(input, 0), &mut d, |r| {
            got.push(r);
            Ok(())
        })
        .unwrap();
        assert_eq!(err.map(|e| e.to_string()).as_deref(), Some("disk gone"));
        assert_eq!(got, vec![vec![5, 6], vec![7]]);
        assert_eq!(d.drops().bytes(DropReason::Truncated), 3);
        // A sink error stops at once.
        let mut d = Framed::new(Toy);
        let r = decode_stream(&[0xAA, 1, 7, 7, 0xAA, 1, 7, 7][..], &mut d, |_| {
            Err(std::io::Error::other("full"))
        });
        assert_eq!(r.unwrap_err().to_string(), "full");
    }

    #[test]
    fn civil_time_matches_known_epochs() {
        assert_eq!(civil_to_us(1970, 1, 1, 0, 0, 0, 0), Some(0));
        // 2013-09-10T21:13:08Z = 1378847588 s.
        assert_eq!(
            civil_to_us(2013, 9, 10, 21, 13, 8, 130_000),
            Some(1_378_847_588_130_000)
        );
        assert_eq!(
            civil_to_us(2000, 3, 1, 0, 0, 0, 0),
            Some(951_868_800_000_000)
        );
        assert_eq!(civil_to_us(2013, 13, 1, 0, 0, 0, 0), None);
        assert_eq!(
            iso_utc(1_378_847_588_130_000),
            "2013-09-10T21:13:08.130000Z"
        );
        for days in [0i64, 10_957, 11_016, 15_958, 20_000, 2_932_896] {
            let (y, m, d) = civil_from_days(days);
            let us = civil_to_us(y, m, d, 0, 0, 0, 0).unwrap();
            assert_eq!(us / 86_400_000_000, days as u64);
        }
    }
}

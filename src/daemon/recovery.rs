//! Recovery after a crash or a power cut: everything the daemon knew is rebuilt from the
//! journal before it carries on — the sensor bytes go through the same decoders (and, as
//! jobs, the same worker) as live ones, the autopilot bytes through a fresh link monitor for
//! the GPS fixes, and the last journaled mission state and hyperparameters are taken back.
//! Pure apart from reading the journal: the jobs go to a callback.

use std::path::Path;

use serde::Serialize;

use crate::formats::{DvlFormat, SonarFormat};
use crate::gp::Hyper;
use crate::journal::{self, BytesRecord, EventRecord, JournalError, Port, Record};
use crate::link::codec::FrameDecoder;
use crate::link::machine::LinkInput;
use crate::link::monitor::{Monitor, MonitorEvent};
use crate::mission::Saved;
use crate::stream::{Decoder, DropCounts};

use super::sensors::{dvl_job, ping_job};
use super::worker::Job;

/// The journal event kind holding [`Saved`] after every change of the mission state.
pub const MACHINE_EVENT: &str = "machine";
/// The journal event kind written once per recovery, with its [`Recovered`] counts.
pub const RECOVERED_EVENT: &str = "recovered";

/// What a recovery found and fed back.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Recovered {
    /// Records read from the journal (bytes and events).
    pub records: u64,
    /// Sonar pings decoded.
    pub sonar_pings: u64,
    /// DVL records decoded.
    pub dvl_records: u64,
    /// GPS fixes decoded from the journaled autopilot messages.
    pub gps_fixes: u64,
    /// Bytes the decoders dropped on the way (as they would have live).
    pub dropped_bytes: u64,
    /// Damaged journal bytes skipped (not a torn tail: that was cut on open).
    pub damaged_bytes: u64,
    /// Recoveries before this one.
    pub earlier_recoveries: u64,
    /// Dives flown before the restart.
    pub dives_flown: usize,
    /// Plans made before (new ones are numbered after them).
    pub plans_made: u32,
    /// The last mission state journaled.
    #[serde(skip)]
    pub saved: Option<Saved>,
    /// The hyperparameters of the last decision.
    #[serde(skip)]
    pub hyper: Option<Hyper>,
}

/// Read the journal in `dir` and feed every sensor record and GPS fix to `feed` as the
/// worker's job, in the order they arrived; the last mission state and hyperparameters come
/// back in the report. An empty or missing journal recovers nothing.
pub fn rebuild(
    dir: &Path,
    sonar: SonarFormat,
    dvl: DvlFormat,
    autopilot_system_id: u8,
    mut feed: impl FnMut(Job),
) -> Result<Recovered, JournalError> {
    let mut out = Recovered::default();
    if !dir.exists() {
        return Ok(out);
    }
    let reader = journal::read(dir)?;
    // The events lane first (small): the state to carry on from, and the hyperparameters the
    // map must have before the points go in.
    let mut scan = EventScan::default();
    for e in reader.events() {
        scan.event(&e?);
    }
    if let Some(job) = scan.restore_job() {
        feed(job);
    }
    out.earlier_recoveries = scan.recoveries;
    out.plans_made = scan.plans_made;
    out.hyper = scan.hyper;
    out.saved = scan.saved;
    let mut dec = StreamDecoders::new(sonar, dvl, autopilot_system_id);
    let mut records = reader.records();
    out.records = feed_records(records.by_ref(), &mut dec, &mut feed)?;
    out.sonar_pings = dec.pings;
    out.dvl_records = dec.dvl_records;
    out.gps_fixes = dec.fixes;
    // (The records walk covers both lanes: the events pass's damage is counted there.)
    out.damaged_bytes = records.damaged_bytes();
    out.dropped_bytes = dec.dropped_bytes();
    out.dives_flown = out.saved.as_ref().map_or(0, |s| s.flown.len());
    Ok(out)
}

/// What the journal's events say a restart must take back: the last mission state, the
/// hyperparameters of the last decision, the plans made and the recoveries before.
#[derive(Debug, Clone, Default)]
pub struct EventScan {
    /// The last mission state journaled.
    pub saved: Option<Saved>,
    /// The hyperparameters of the last decision.
    pub hyper: Option<Hyper>,
    /// Highest plan id in the journaled decisions: the plans made before.
    pub plans_made: u32,
    /// Recoveries before this one.
    pub recoveries: u64,
}

impl EventScan {
    /// Take in one journaled event (in journal order).
    pub fn event(&mut self, e: &EventRecord) {
        match e.kind.as_str() {
            MACHINE_EVENT => match serde_json::from_str::<Saved>(&e.json) {
                Ok(s) => self.saved = Some(s),
                Err(err) => {
                    tracing::warn!(error = %err, "journal: unreadable mission state skipped")
                }
            },
            "decision" => {
                let v = serde_json::from_str::<serde_json::Value>(&e.json).unwrap_or_default();
                if let Ok(h) = serde_json::from_value::<Hyper>(v["hyper"].clone()) {
                    self.hyper = Some(h);
                }
                if let Some(id) = v["plan_id"].as_u64() {
                    self.plans_made = self.plans_made.max(id as u32);
                }
            }
            RECOVERED_EVENT => self.recoveries += 1,
            _ => {}
        }
    }

    /// The job that gives a fresh worker the hyperparameters and plan count, if any.
    pub fn restore_job(&self) -> Option<Job> {
        (self.hyper.is_some() || self.plans_made > 0).then(|| Job::Restore {
            hyper: self.hyper.clone(),
            plans: self.plans_made,
        })
    }
}

/// Feed journaled records through `dec` as a recovery does (each run's bytes a stream of its
/// own); the count of records read.
pub fn feed_records(
    records: impl Iterator<Item = Result<Record, JournalError>>,
    dec: &mut StreamDecoders,
    feed: &mut impl FnMut(Job),
) -> Result<u64, JournalError> {
    let mut n = 0;
    for rec in records {
        n += 1;
        match rec? {
            Record::Bytes(b) => dec.bytes(&b, feed),
            Record::Event(e) if e.kind == RECOVERED_EVENT => dec.restart(e.wall_us, feed),
            Record::Event(_) => {}
        }
    }
    Ok(n)
}

/// The journal's port bytes back into records, as the live readers decode them: sonar and DVL
/// records become worker jobs, the autopilot's messages go through a link monitor for the GPS
/// fixes. Shared by recovery and replay.
pub struct StreamDecoders {
    sonar_format: SonarFormat,
    dvl_format: DvlFormat,
    sonar: Box<dyn Decoder<Record = crate::sonar::Ping> + Send>,
    dvl: crate::formats::DvlDecoder,
    frames: FrameDecoder,
    monitor: Monitor,
    dropped_earlier: u64,
    /// Sonar pings decoded.
    pub pings: u64,
    /// DVL records decoded.
    pub dvl_records: u64,
    /// GPS fixes from the autopilot's messages.
    pub fixes: u64,
}

impl StreamDecoders {
    /// Fresh decoders of these formats; autopilot messages are taken from `autopilot_system_id`.
    pub fn new(sonar: SonarFormat, dvl: DvlFormat, autopilot_system_id: u8) -> Self {
        StreamDecoders {
            sonar_format: sonar,
            dvl_format: dvl,
            sonar: sonar.decoder(),
            dvl: dvl.decoder(),
            frames: FrameDecoder::new(),
            monitor: Monitor::new(autopilot_system_id),
            dropped_earlier: 0,
            pings: 0,
            dvl_records: 0,
            fixes: 0,
        }
    }

    /// The decoders of the ports `cfg` configures.
    pub fn for_config(cfg: &crate::config::Config) -> Self {
        Self::new(
            cfg.ports.sonar_format,
            cfg.ports.dvl_format,
            cfg.link.system_id,
        )
    }

    /// One journaled read.
    pub fn bytes(&mut self, b: &BytesRecord, feed: &mut impl FnMut(Job)) {
        self.read(b.port, b.wall_us, &b.bytes, feed)
    }

    /// One read of `port`, received at `wall_us` (records without a time of their own get it).
    pub fn read(&mut self, port: Port, wall_us: u64, bytes: &[u8], feed: &mut impl FnMut(Job)) {
        match port {
            Port::Sonar => {
                self.sonar.push(bytes);
                self.drain_sonar(wall_us, feed);
            }
            Port::Dvl => {
                self.dvl.push(bytes);
                self.drain_dvl(wall_us, feed);
            }
            Port::Autopilot => {
                self.frames.push(bytes);
                while let Some(f) = self.frames.next() {
                    let input = LinkInput::Message(f.system_id(), f.component_id(), &f.message);
                    for ev in self.monitor.handle(wall_us, input).events {
                        if let MonitorEvent::GpsFix(fix) = ev {
                            self.fixes += 1;
                            feed(Job::Fix(fix));
                        }
                    }
                }
            }
        }
    }

    /// A restart: the bytes after it are new streams, not the continuation of the cut-off
    /// ones (whose unfinished tails are counted as dropped).
    pub fn restart(&mut self, at_us: u64, feed: &mut impl FnMut(Job)) {
        self.sonar.finish();
        self.dvl.finish();
        self.drain_sonar(at_us, feed);
        self.drain_dvl(at_us, feed);
        self.dropped_earlier = self.dropped_bytes();
        self.sonar = self.sonar_format.decoder();
        self.dvl = self.dvl_format.decoder();
        self.frames = FrameDecoder::new();
    }

    /// What the decoder of `port` dropped in this run (the autopilot's framing drops are the
    /// link's to count).
    pub fn drops(&self, port: Port) -> DropCounts {
        match port {
            Port::Sonar => self.sonar.drops().clone(),
            Port::Dvl => self.dvl.drops().clone(),
            Port::Autopilot => DropCounts::default(),
        }
    }

    /// Bytes the decoders dropped so far (all runs).
    pub fn dropped_bytes(&self) -> u64 {
        self.dropped_earlier + self.sonar.drops().total_bytes() + self.dvl.drops().total_bytes()
    }

    fn drain_sonar(&mut self, at_us: u64, feed: &mut impl FnMut(Job)) {
        while let Some(p) = self.sonar.next_record() {
            self.pings += 1;
            feed(ping_job(p, at_us));
        }
    }

    fn drain_dvl(&mut self, at_us: u64, feed: &mut impl FnMut(Job)) {
        while let Some(d) = self.dvl.next_record() {
            self.dvl_records += 1;
            feed(dvl_job(d, at_us));
        }
    }
}

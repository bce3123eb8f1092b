//! Recovery after a crash or a power cut: everything the daemon knew is rebuilt from the
//! journal before it carries on — the sensor bytes go through the same decoders (and, as
//! jobs, the same worker) as live ones, the autopilot bytes through a fresh link monitor for
//! the GPS fixes, and the last journaled mission state and hyperparameters are taken back.
//! Pure apart from reading the journal: the jobs go to a callback.

use std::path::Path;

use serde::Serialize;

use crate::formats::{DvlFormat, SonarFormat};
use crate::gp::Hyper;
use crate::journal::{self, JournalError, Port, Record};
use crate::link::codec::Decoder as FrameDecoder;
use crate::link::machine::Input;
use crate::link::monitor::{Monitor, MonitorEvent};
use crate::mission::Saved;
use crate::stream::Decoder;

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
    pub sonar_pings: u64,
    pub dvl_records: u64,
    pub gps_fixes: u64,
    /// Bytes the decoders dropped on the way (as they would have live).
    pub dropped_bytes: u64,
    /// Damaged journal bytes skipped (not a torn tail: that was cut on open).
    pub damaged_bytes: u64,
    /// Recoveries before this one.
    pub earlier_recoveries: u64,
    pub dives_flown: usize,
    /// Plans made before (new ones are numbered after them).
    pub plans_made: u32,
    #[serde(skip)]
    pub saved: Option<Saved>,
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
    let mut events = reader.events();
    for e in events.by_ref() {
        let e = e?;
        match e.kind.as_str() {
            MACHINE_EVENT => match serde_json::from_str::<Saved>(&e.json) {
                Ok(s) => out.saved = Some(s),
                Err(err) => {
                    tracing::warn!(error = %err, "journal: unreadable mission state skipped")
                }
            },
            "decision" => {
                let v = serde_json::from_str::<serde_json::Value>(&e.json).unwrap_or_default();
                if let Ok(h) = serde_json::from_value::<Hyper>(v["hyper"].clone()) {
                    out.hyper = Some(h);
                }
                if let Some(id) = v["plan_id"].as_u64() {
                    out.plans_made = out.plans_made.max(id as u32);
                }
            }
            RECOVERED_EVENT => out.earlier_recoveries += 1,
            _ => {}
        }
    }
    if out.hyper.is_some() || out.plans_made > 0 {
        feed(Job::Restore {
            hyper: out.hyper.clone(),
            plans: out.plans_made,
        });
    }
    let mut sonar_dec = sonar.decoder();
    let mut dvl_dec = dvl.decoder();
    let mut frames = FrameDecoder::new();
    let mut monitor = Monitor::new(autopilot_system_id);
    let mut records = reader.records();
    for rec in records.by_ref() {
        let rec = rec?;
        out.records += 1;
        let b = match rec {
            Record::Bytes(b) => b,
            // A restart: the bytes after it are new streams, not the continuation of the
            // cut-off ones (whose unfinished tails are counted as dropped).
            Record::Event(e) if e.kind == RECOVERED_EVENT => {
                sonar_dec.finish();
                while let Some(p) = sonar_dec.next_record() {
                    out.sonar_pings += 1;
                    feed(ping_job(p, e.wall_us));
                }
                dvl_dec.finish();
                while let Some(d) = dvl_dec.next_record() {
                    out.dvl_records += 1;
                    feed(dvl_job(d, e.wall_us));
                }
                out.dropped_bytes +=
                    sonar_dec.drops().total_bytes() + dvl_dec.drops().total_bytes();
                sonar_dec = sonar.decoder();
                dvl_dec = dvl.decoder();
                frames = FrameDecoder::new();
                continue;
            }
            Record::Event(_) => continue,
        };
        match b.port {
            Port::Sonar => {
                sonar_dec.push(&b.bytes);
                while let Some(p) = sonar_dec.next_record() {
                    out.sonar_pings += 1;
                    feed(ping_job(p, b.wall_us));
                }
            }
            Port::Dvl => {
                dvl_dec.push(&b.bytes);
                while let Some(d) = dvl_dec.next_record() {
                    out.dvl_records += 1;
                    feed(dvl_job(d, b.wall_us));
                }
            }
            Port::Autopilot => {
                frames.push(&b.bytes);
                while let Some(f) = frames.next() {
                    let input = Input::Message(f.system_id(), f.component_id(), &f.message);
                    for ev in monitor.handle(b.wall_us, input).events {
                        if let MonitorEvent::GpsFix(fix) = ev {
                            out.gps_fixes += 1;
                            feed(Job::Fix(fix));
                        }
                    }
                }
            }
        }
    }
    out.damaged_bytes = records.damaged_bytes() + events.damaged_bytes();
    out.dropped_bytes += sonar_dec.drops().total_bytes() + dvl_dec.drops().total_bytes();
    out.dives_flown = out.saved.as_ref().map_or(0, |s| s.flown.len());
    Ok(out)
}

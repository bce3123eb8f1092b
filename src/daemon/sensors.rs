//! One task per sensor port: read bytes and hand them to the [`Intake`], which journals them,
//! decodes them with the format's sans-IO decoder and gives the records to the worker. The
//! port is reopened with back-off when it disappears (USB adapter unplugged, pty closed);
//! every dropped byte is counted by the decoder.

use std::time::Duration;

use serde::Serialize;
use tokio::sync::watch;

use crate::journal::Stamp;
use crate::serial;
use crate::stream::DropCounts;

use super::intake::Intake;
use super::shutdown::Shutdown;
use super::worker::Job;

/// What a port reader has seen, published on a `watch` for `status.json`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct PortStats {
    /// Device path.
    pub path: String,
    /// Whether the port is open now.
    pub connected: bool,
    /// Bytes read.
    pub bytes: u64,
    /// Records decoded.
    pub records: u64,
    /// Successful reopens after a loss.
    pub reopens: u64,
    /// Decoder drops by reason (bytes and events).
    pub dropped_bytes: u64,
    /// The drops by reason, in words.
    pub dropped: String,
}

/// A sensor port to read.
pub struct SensorPort {
    /// Device path.
    pub path: String,
    /// Baud rate.
    pub baud: u32,
    /// Every byte read goes to the intake under this tag (journaled before it is decoded).
    pub tag: crate::journal::Port,
}

/// A sonar ping as a worker job; a bare head reply carries no time: it gets its receive time.
pub fn ping_job(mut ping: crate::sonar::Ping, received_us: u64) -> Job {
    if ping.t_us == 0 {
        ping.t_us = received_us;
    }
    Job::Ping(ping)
}

/// A DVL record as a worker job (receive time when it has none).
pub fn dvl_job(mut rec: crate::nav::DvlRecord, received_us: u64) -> Job {
    if rec.t_us == 0 {
        rec.t_us = received_us;
    }
    Job::Dvl(rec)
}

const BACKOFF_MIN: Duration = Duration::from_millis(250);
const BACKOFF_MAX: Duration = Duration::from_secs(8);

/// Read `port` until shutdown, handing every read to `intake`.
pub async fn read_port(
    port: SensorPort,
    first: serial::AsyncSerial,
    intake: Intake,
    stats: watch::Sender<PortStats>,
    mut shutdown: Shutdown,
) -> PortStats {
    let SensorPort { path, baud, tag } = port;
    let mut st = PortStats {
        path: path.clone(),
        connected: true,
        ..Default::default()
    };
    let mut buf = vec![0u8; 8192];
    let mut fd = Some(first);
    let mut backoff = BACKOFF_MIN;
    loop {
        let Some(port) = fd.as_ref() else {
            tokio::select! {
                _ = tokio::time::sleep(backoff) => {}
                _ = shutdown.wait() => break,
            }
            match serial::open(&path, baud) {
                Ok(p) => {
                    tracing::info!(port = %path, "sensor port reopened");
                    st.reopens += 1;
                    st.connected = true;
                    backoff = BACKOFF_MIN;
                    fd = Some(p);
                }
                Err(e) => {
                    tracing::debug!(port = %path, error = %e, "reopen failed");
                    backoff = (backoff * 2).min(BACKOFF_MAX);
                }
            }
            stats.send_replace(st.clone());
            continue;
        };
        tokio::select! {
            r = serial::read_some(port, &mut buf) => match r {
                Ok(n) => {
                    st.bytes += n as u64;
                    // One stamp for the journal and the records: recovery and replay give
                    // them the same times.
                    match intake.bytes_counted(tag, Stamp::now(), &buf[..n]) {
                        Ok((k, drops)) => {
                            st.records += k;
                            note_drops(&mut st, &drops);
                        }
                        // The worker is gone: the daemon is ending.
                        Err(_) => break,
                    }
                    stats.send_replace(st.clone());
                }
                Err(e) => {
                    if serial::is_disconnect(&e) {
                        tracing::warn!(port = %path, error = %e, "sensor port lost; reopening");
                    } else {
                        tracing::warn!(port = %path, error = %e, "sensor port read error; reopening");
                    }
                    fd = None;
                    st.connected = false;
                    stats.send_replace(st.clone());
                }
            },
            _ = shutdown.wait() => break,
        }
    }
    note_drops(&mut st, &intake.drops(tag));
    st
}

fn note_drops(st: &mut PortStats, d: &DropCounts) {
    st.dropped_bytes = d.total_bytes();
    st.dropped = d.to_string();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::daemon::recovery::StreamDecoders;
    use crate::formats::{DvlFormat, SonarFormat};
    use crate::sim::pty::Pty;
    use crate::sonar::{Ping, PingNav};

    fn record(t_us: u64) -> Vec<u8> {
        let ping = Ping {
            t_us,
            port: vec![20.0; 200],
            starboard: vec![30.0; 200],
            range_start: 0.0,
            range_end: 30.0,
            frequency_hz: None,
            sound_speed: None,
            nav: PingNav {
                lat: Some(45.5),
                lon: Some(-73.6),
                heading: Some(90.0),
                ..Default::default()
            },
        };
        crate::sonar::s81::encode_record(&ping, true)
            .expect("encodes")
            .to_vec()
    }

    /// Write records to `pty` until the reader hands one on (or give up after a while).
    fn until_a_ping(pty: &mut Pty, jobs: &crossbeam_channel::Receiver<Job>, t_us: u64) -> bool {
        for _ in 0..100 {
            pty.send(&record(t_us));
            pty.flush().unwrap();
            if let Ok(Job::Ping(p)) = jobs.recv_timeout(Duration::from_millis(200)) {
                return p.t_us > 0;
            }
        }
        false
    }

    /// The adapter disappears mid-dive (the pty's master closes: reads fail with EIO) and a
    /// new one appears under the same name: the reader reopens it and carries on.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_port_that_disappears_is_reopened_and_reading_goes_on() {
        let dir = tempfile::tempdir().unwrap();
        let name = dir.path().join("bathyplan-sonar");
        let mut a = Pty::open().unwrap();
        std::os::unix::fs::symlink(a.path(), &name).unwrap();
        let path = name.to_str().unwrap().to_string();
        let first = serial::open(&path, 115_200).unwrap();
        let (jobs_tx, jobs) = crossbeam_channel::unbounded();
        let (st_tx, st) = watch::channel(PortStats::default());
        let (trigger, shut) = super::super::shutdown::channel();
        let intake = Intake::new(
            crate::journal::JournalHandle::disabled(),
            jobs_tx,
            StreamDecoders::new(SonarFormat::S81, DvlFormat::Pd0, 1),
        );
        let task = tokio::spawn(read_port(
            SensorPort {
                path: path.clone(),
                baud: 115_200,
                tag: crate::journal::Port::Sonar,
            },
            first,
            intake,
            st_tx,
            shut,
        ));
        let jobs2 = jobs.clone();
        let t0 = 1_780_000_000_000_000;
        let (a, ok) = tokio::task::spawn_blocking(move || {
            let ok = until_a_ping(&mut a, &jobs2, t0);
            (a, ok)
        })
        .await
        .unwrap();
        assert!(ok, "first ping read");
        drop(a);
        let mut b = Pty::open().unwrap();
        std::fs::remove_file(&name).unwrap();
        std::os::unix::fs::symlink(b.path(), &name).unwrap();
        // `b` stays open until the stats are read: closing it would be another loss.
        // The receiver stays alive here: a reader whose worker is gone stops reading.
        let jobs3 = jobs.clone();
        let (_b, ok) = tokio::task::spawn_blocking(move || {
            let ok = until_a_ping(&mut b, &jobs3, t0 + 1);
            (b, ok)
        })
        .await
        .unwrap();
        assert!(ok, "a ping read after the port came back");
        // The stats are published just after the records are handed on: wait for them.
        let mut st = st;
        let s = tokio::time::timeout(
            Duration::from_secs(20),
            st.wait_for(|s| s.records >= 2 && s.reopens >= 1),
        )
        .await
        .expect("stats published")
        .unwrap()
        .clone();
        assert!(s.reopens >= 1 && s.connected, "{s:?}");
        assert!(s.records >= 2);
        trigger.trigger();
        let end = task.await.unwrap();
        assert_eq!(end.path, path);
    }
}

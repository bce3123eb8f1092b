//! One task per sensor port: read bytes, push them through the format's sans-IO decoder and
//! hand the records to the worker. The port is reopened with back-off when it disappears
//! (USB adapter unplugged, pty closed); every dropped byte is counted by the decoder.

use std::time::Duration;

use serde::Serialize;
use tokio::sync::watch;

use crate::serial;
use crate::stream::{Decoder, DropCounts};

use super::shutdown::Shutdown;
use super::worker::Job;

/// What a port reader has seen, published on a `watch` for `status.json`.
#[derive(Debug, Clone, Default, Serialize)]
pub struct PortStats {
    pub path: String,
    pub connected: bool,
    pub bytes: u64,
    pub records: u64,
    /// Successful reopens after a loss.
    pub reopens: u64,
    /// Decoder drops by reason (bytes and events).
    pub dropped_bytes: u64,
    pub dropped: String,
}

/// A sensor port to read.
pub struct Port<D> {
    pub path: String,
    pub baud: u32,
    pub decoder: D,
}

const BACKOFF_MIN: Duration = Duration::from_millis(250);
const BACKOFF_MAX: Duration = Duration::from_secs(8);

fn unix_us() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_micros() as u64)
        .unwrap_or(0)
}

/// Read `port` until shutdown; `wrap` turns a record into a worker job (`stamp` gives records
/// without a time of their own the receive time).
pub async fn read_port<D, F>(
    port: Port<D>,
    first: serial::AsyncSerial,
    jobs: crossbeam_channel::Sender<Job>,
    wrap: F,
    stats: watch::Sender<PortStats>,
    mut shutdown: Shutdown,
) -> PortStats
where
    D: Decoder,
    F: Fn(D::Record, u64) -> Job,
{
    let Port {
        path,
        baud,
        decoder: mut dec,
    } = port;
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
                    dec.push(&buf[..n]);
                    let now = unix_us();
                    while let Some(rec) = dec.next_record() {
                        st.records += 1;
                        if jobs.send(wrap(rec, now)).is_err() {
                            // The worker is gone: the daemon is ending.
                            return finish(st, dec.drops());
                        }
                    }
                    note_drops(&mut st, dec.drops());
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
    finish(st, dec.drops())
}

fn note_drops(st: &mut PortStats, d: &DropCounts) {
    st.dropped_bytes = d.total_bytes();
    st.dropped = d.to_string();
}

fn finish(mut st: PortStats, d: &DropCounts) -> PortStats {
    note_drops(&mut st, d);
    st
}

//! systemd's notify protocol (`Type=notify`): `READY=1` once the ports are open, `STATUS=…`
//! lines, `EXTEND_TIMEOUT_USEC` during a long start, and `WATCHDOG=1` — sent by the event
//! loop only while the worker thread makes progress too, so a stuck worker gets the service
//! restarted. Without `NOTIFY_SOCKET` (not under systemd) every call is a no-op.

use std::io;
use std::os::unix::net::UnixDatagram;
use std::time::Duration;

/// A connection to the service manager's notify socket (or nothing).
#[derive(Debug)]
pub struct Notifier {
    sock: Option<(UnixDatagram, String)>,
    watchdog: Option<Duration>,
}

impl Notifier {
    /// From the process environment (`NOTIFY_SOCKET`, `WATCHDOG_USEC`, `WATCHDOG_PID`).
    pub fn from_env() -> Notifier {
        let pid_ok = std::env::var("WATCHDOG_PID")
            .ok()
            .and_then(|p| p.parse::<u32>().ok())
            .is_none_or(|p| p == std::process::id());
        Notifier::new(
            std::env::var("NOTIFY_SOCKET").ok().as_deref(),
            std::env::var("WATCHDOG_USEC")
                .ok()
                .filter(|_| pid_ok)
                .as_deref(),
        )
    }

    /// From the values of `NOTIFY_SOCKET` and `WATCHDOG_USEC` (absent: off).
    pub fn new(socket: Option<&str>, watchdog_usec: Option<&str>) -> Notifier {
        let sock =
            socket
                .filter(|s| !s.is_empty())
                .and_then(|path| match UnixDatagram::unbound() {
                    Ok(s) => Some((s, path.to_string())),
                    Err(e) => {
                        tracing::warn!(error = %e, "no notify socket");
                        None
                    }
                });
        let watchdog = watchdog_usec
            .and_then(|v| v.trim().parse::<u64>().ok())
            .filter(|&us| us > 0)
            .map(Duration::from_micros);
        Notifier { sock, watchdog }
    }

    /// The service's watchdog period, if it has one; ping at half of it.
    pub fn watchdog(&self) -> Option<Duration> {
        self.watchdog.filter(|_| self.sock.is_some())
    }

    /// Tell systemd the daemon is ready (`READY=1`).
    pub fn ready(&self) {
        self.send("READY=1");
    }

    /// Set the service's status line (`STATUS=`, newlines folded to spaces).
    pub fn status(&self, text: &str) {
        self.send(&format!("STATUS={}", text.replace('\n', " ")));
    }

    pub(crate) fn extend_timeout(&self, by: Duration) {
        self.send(&format!("EXTEND_TIMEOUT_USEC={}", by.as_micros()));
    }

    pub(crate) fn watchdog_ping(&self) {
        self.send("WATCHDOG=1");
    }

    pub(crate) fn stopping(&self) {
        self.send("STOPPING=1");
    }

    fn send(&self, msg: &str) {
        let Some((sock, path)) = &self.sock else {
            return;
        };
        if let Err(e) = send_to(sock, path, msg.as_bytes()) {
            tracing::debug!(error = %e, "notify message not sent");
        }
    }
}

fn send_to(sock: &UnixDatagram, path: &str, msg: &[u8]) -> io::Result<usize> {
    if let Some(name) = path.strip_prefix('@') {
        use std::os::linux::net::SocketAddrExt;
        let addr = std::os::unix::net::SocketAddr::from_abstract_name(name.as_bytes())?;
        sock.send_to_addr(msg, &addr)
    } else {
        sock.send_to(msg, path)
    }
}

/// Whether the worker counts as alive: idle, or busy with one job for less than `limit`.
pub fn worker_alive(busy_since_us: u64, now_us: u64, limit: Duration) -> bool {
    busy_since_us == 0 || now_us.saturating_sub(busy_since_us) < limit.as_micros() as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_reach_a_fake_notify_socket() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("notify");
        let server = UnixDatagram::bind(&path).unwrap();
        server
            .set_read_timeout(Some(Duration::from_secs(5)))
            .unwrap();
        let n = Notifier::new(Some(path.to_str().unwrap()), Some("4000000"));
        assert_eq!(n.watchdog(), Some(Duration::from_secs(4)));
        n.ready();
        n.watchdog_ping();
        n.status("diving\n2 of 6");
        let mut buf = [0u8; 256];
        let mut got = vec![];
        for _ in 0..3 {
            let k = server.recv(&mut buf).unwrap();
            got.push(String::from_utf8_lossy(&buf[..k]).into_owned());
        }
        assert_eq!(got, ["READY=1", "WATCHDOG=1", "STATUS=diving 2 of 6"]);
    }

    #[test]
    fn without_a_socket_nothing_is_sent_and_no_watchdog() {
        let n = Notifier::new(None, Some("1000000"));
        assert_eq!(n.watchdog(), None);
        n.ready(); // no-op, no panic
        assert_eq!(
            Notifier::new(Some("/nonexistent/x"), Some("0")).watchdog(),
            None
        );
    }

    #[test]
    fn a_stuck_worker_is_not_alive() {
        let l = Duration::from_secs(30);
        assert!(worker_alive(0, 100_000_000, l));
        assert!(worker_alive(90_000_000, 100_000_000, l));
        assert!(!worker_alive(60_000_000, 100_000_000, l));
    }
}

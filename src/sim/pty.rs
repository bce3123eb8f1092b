//! Pseudo-terminals for the simulated serial ports (libc `openpty`, raw mode, non-blocking
//! master), with a bounded output queue: like a real serial line, a port nobody reads never
//! stalls the simulation; records that do not fit are dropped whole and counted.

use std::collections::VecDeque;
use std::ffi::CStr;
use std::io;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::path::PathBuf;

/// Bytes queued per port before whole records are dropped (a few seconds of sonar at 20×).
pub const QUEUE_LIMIT: usize = 256 * 1024;

/// One pseudo-terminal: we hold the master (and keep the slave open so the line stays up
/// while clients come and go); clients open [`Pty::path`].
#[derive(Debug)]
pub struct Pty {
    master: OwnedFd,
    _slave: OwnedFd,
    path: PathBuf,
    queue: VecDeque<u8>,
    /// Records dropped because the queue was full, and their bytes.
    pub dropped_records: u64,
    /// Payload bytes of `dropped_records`.
    pub dropped_bytes: u64,
    /// Bytes handed to the kernel.
    pub written_bytes: u64,
}

fn last_error<T>() -> io::Result<T> {
    Err(io::Error::last_os_error())
}

impl Pty {
    /// Open a pseudo-terminal pair in raw mode with a non-blocking master.
    pub fn open() -> io::Result<Pty> {
        let (mut m, mut s) = (-1, -1);
        // SAFETY: openpty writes two fds; null name/termios/winsize are allowed.
        let rc = unsafe {
            libc::openpty(
                &mut m,
                &mut s,
                std::ptr::null_mut(),
                std::ptr::null(),
                std::ptr::null(),
            )
        };
        if rc != 0 {
            return last_error();
        }
        // SAFETY: both fds were just returned by openpty and are owned by nobody else.
        let (master, slave) = unsafe { (OwnedFd::from_raw_fd(m), OwnedFd::from_raw_fd(s)) };
        // Raw mode on the line discipline: no echo, no CR/NL translation, 8 bits.
        // SAFETY: termios is plain data; the fd is valid.
        unsafe {
            let mut t: libc::termios = std::mem::zeroed();
            if libc::tcgetattr(slave.as_raw_fd(), &mut t) != 0 {
                return last_error();
            }
            libc::cfmakeraw(&mut t);
            if libc::tcsetattr(slave.as_raw_fd(), libc::TCSANOW, &t) != 0 {
                return last_error();
            }
            for fd in [master.as_raw_fd(), slave.as_raw_fd()] {
                let fl = libc::fcntl(fd, libc::F_GETFL);
                if fl < 0 || libc::fcntl(fd, libc::F_SETFL, fl | libc::O_NONBLOCK) != 0 {
                    return last_error();
                }
            }
        }
        let mut buf = [0 as libc::c_char; 256];
        // SAFETY: buffer and length match; ttyname_r NUL-terminates on success.
        let rc = unsafe { libc::ttyname_r(slave.as_raw_fd(), buf.as_mut_ptr(), buf.len()) };
        if rc != 0 {
            return Err(io::Error::from_raw_os_error(rc));
        }
        // SAFETY: NUL-terminated by ttyname_r.
        let path = unsafe { CStr::from_ptr(buf.as_ptr()) };
        Ok(Pty {
            master,
            _slave: slave,
            path: PathBuf::from(path.to_string_lossy().into_owned()),
            queue: VecDeque::new(),
            dropped_records: 0,
            dropped_bytes: 0,
            written_bytes: 0,
        })
    }

    /// The device a client opens (`/dev/pts/N`).
    pub fn path(&self) -> &std::path::Path {
        &self.path
    }

    /// Queue one record; if it does not fit, drop it whole and count it.
    pub fn send(&mut self, record: &[u8]) {
        if record.is_empty() {
            return;
        }
        if self.queue.len() + record.len() > QUEUE_LIMIT {
            self.dropped_records += 1;
            self.dropped_bytes += record.len() as u64;
            return;
        }
        self.queue.extend(record);
    }

    /// Write as much of the queue as the line takes now, without blocking.
    pub fn flush(&mut self) -> io::Result<()> {
        while !self.queue.is_empty() {
            let (a, _) = self.queue.as_slices();
            // SAFETY: pointer and length come from a live slice.
            let n = unsafe { libc::write(self.master.as_raw_fd(), a.as_ptr().cast(), a.len()) };
            if n < 0 {
                let e = io::Error::last_os_error();
                return match e.kind() {
                    io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted => Ok(()),
                    _ => Err(e),
                };
            }
            if n == 0 {
                return Ok(());
            }
            self.queue.drain(..n as usize);
            self.written_bytes += n as u64;
        }
        Ok(())
    }

    /// Bytes waiting in the queue.
    pub fn queued(&self) -> usize {
        self.queue.len()
    }

    /// Bytes written to the line that the client has not read yet (held by the kernel; the
    /// kernel hands written bytes to the client's side asynchronously, so this may lag a
    /// write by a moment).
    pub fn unread(&self) -> usize {
        let mut n: libc::c_int = 0;
        // SAFETY: FIONREAD writes one int; the fd is valid.
        let rc = unsafe { libc::ioctl(self._slave.as_raw_fd(), libc::FIONREAD, &mut n) };
        if rc == 0 {
            n.max(0) as usize
        } else {
            0
        }
    }

    /// Bytes not yet taken by the client: queued here or held by the kernel.
    pub fn pending(&self) -> usize {
        self.queued() + self.unread()
    }

    /// Read what a client wrote, without blocking (empty when nothing is there).
    pub fn read_available(&mut self, out: &mut Vec<u8>) -> io::Result<()> {
        let mut buf = [0u8; 4096];
        loop {
            // SAFETY: buffer pointer and length match.
            let n =
                unsafe { libc::read(self.master.as_raw_fd(), buf.as_mut_ptr().cast(), buf.len()) };
            if n < 0 {
                let e = io::Error::last_os_error();
                return match e.kind() {
                    io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted => Ok(()),
                    // EIO: no client has the slave open; nothing to read.
                    _ if e.raw_os_error() == Some(libc::EIO) => Ok(()),
                    _ => Err(e),
                };
            }
            if n == 0 {
                return Ok(());
            }
            out.extend_from_slice(&buf[..n as usize]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Read, Write};

    #[test]
    fn bytes_cross_the_pty_both_ways_unchanged() {
        let mut p = Pty::open().unwrap();
        let mut client = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .open(p.path())
            .unwrap();
        // Every byte value, including CR, LF and the terminal's control characters.
        let all: Vec<u8> = (0..=255u8).collect();
        p.send(&all);
        p.flush().unwrap();
        // The kernel moves the bytes to the client's side asynchronously.
        for _ in 0..1000 {
            if p.unread() == 256 {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        assert_eq!((p.queued(), p.unread(), p.pending()), (0, 256, 256));
        let mut got = vec![0u8; 256];
        client.read_exact(&mut got).unwrap();
        assert_eq!(p.pending(), 0);
        assert_eq!(got, all);
        client.write_all(&all).unwrap();
        let mut back = Vec::new();
        for _ in 0..1000 {
            p.read_available(&mut back).unwrap();
            if back.len() >= 256 {
                break;
            }
            std::thread::yield_now();
        }
        assert_eq!(back, all);
    }

    #[test]
    fn an_unread_port_drops_whole_records_and_never_blocks() {
        let mut p = Pty::open().unwrap();
        let rec = [0x55u8; 640];
        for _ in 0..2000 {
            p.send(&rec);
            p.flush().unwrap();
        }
        assert!(p.dropped_records > 0);
        assert_eq!(p.dropped_bytes, p.dropped_records * 640);
        assert_eq!(
            p.written_bytes + p.queued() as u64 + p.dropped_bytes,
            2000 * 640
        );
    }
}

//! Serial ports (and pseudo-terminals) opened by us as non-blocking descriptors for tokio:
//! what the autopilot link and the daemon's sensor readers share. We open the port ourselves
//! so a vanished adapter surfaces as an error we handle (see [`is_disconnect`]).

use std::io;
use std::os::fd::AsRawFd;
use std::time::Duration;

use serialport::TTYPort;
use tokio::io::unix::AsyncFd;

/// An open serial port registered with tokio.
pub type AsyncSerial = AsyncFd<TTYPort>;

/// Open `path` at `baud` (8N1), non-blocking, for use with tokio.
pub fn open(path: &str, baud: u32) -> io::Result<AsyncSerial> {
    let port = serialport::new(path, baud)
        .timeout(Duration::from_millis(0))
        .open_native()
        .map_err(|e| io::Error::other(format!("{path}: {e}")))?;
    let fd = port.as_raw_fd();
    // SAFETY: fcntl on a descriptor we own; makes it usable with AsyncFd.
    let flags = unsafe { libc::fcntl(fd, libc::F_GETFL) };
    if flags < 0 || unsafe { libc::fcntl(fd, libc::F_SETFL, flags | libc::O_NONBLOCK) } < 0 {
        return Err(io::Error::last_os_error());
    }
    // SAFETY: the AsyncFd owns the port, so the descriptor stays open (and is not reused)
    // for as long as it is registered.
    Ok(unsafe { AsyncFd::register(port)? })
}

/// Read what is there (waiting until something is); `Ok(0)` is turned into `UnexpectedEof`.
pub async fn read_some(fd: &AsyncSerial, buf: &mut [u8]) -> io::Result<usize> {
    loop {
        let mut guard = fd.readable().await?;
        let r = guard.try_io(|inner| {
            // SAFETY: reading into a buffer we own, from a descriptor we own.
            let n = unsafe { libc::read(inner.as_raw_fd(), buf.as_mut_ptr().cast(), buf.len()) };
            if n < 0 {
                Err(io::Error::last_os_error())
            } else {
                Ok(n as usize)
            }
        });
        match r {
            Ok(Ok(0)) => {
                return Err(io::Error::new(
                    io::ErrorKind::UnexpectedEof,
                    "end of stream",
                ))
            }
            Ok(r) => return r,
            Err(_would_block) => continue,
        }
    }
}

/// Whether a read/write error means the device or peer went away (USB adapter unplugged,
/// pty closed, TCP reset) rather than a passing condition.
pub fn is_disconnect(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::BrokenPipe
            | io::ErrorKind::UnexpectedEof
            | io::ErrorKind::ConnectionReset
            | io::ErrorKind::ConnectionAborted
            | io::ErrorKind::NotConnected
    ) || matches!(
        e.raw_os_error(),
        Some(libc::EIO) | Some(libc::ENXIO) | Some(libc::ENODEV)
    )
}

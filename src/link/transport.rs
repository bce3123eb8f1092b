//! Transports by address string (`serial:PATH:BAUD`, `udpout:HOST:PORT`, `tcpout:HOST:PORT`)
//! and [`LinkIo`], the async link that owns its port, feeds the frame decoder and reopens
//! with back-off. We open the serial port ourselves (not rust-mavlink's connection, whose
//! `recv()` spins forever once the port disappears): `Ok(0)`, `BrokenPipe`, `EIO` and `ENXIO`
//! mean disconnect, and a link without a valid frame for N seconds is reopened.

use std::io;
use std::os::fd::AsRawFd;
use std::time::Duration;

use serialport::TTYPort;
use tokio::io::unix::AsyncFd;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::{TcpStream, UdpSocket};
use tokio::time::Instant;

use super::codec::{DecoderOptions, Encoder, Frame, FrameDecoder, LinkDrops, SigningKey};
use super::dialect::MavMessage;
use super::LinkConfig;

/// Where the autopilot is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Address {
    /// `serial:PATH:BAUD`
    Serial {
        /// Device path.
        path: String,
        /// Baud rate.
        baud: u32,
    },
    /// `udpout:HOST:PORT`: we send to HOST:PORT and take replies from it.
    UdpOut {
        /// Host name or address.
        host: String,
        /// UDP port.
        port: u16,
    },
    /// `tcpout:HOST:PORT`: we connect to HOST:PORT.
    TcpOut {
        /// Host name or address.
        host: String,
        /// TCP port.
        port: u16,
    },
}

impl Address {
    /// Parse `serial:PATH:BAUD`, `udpout:HOST:PORT` or `tcpout:HOST:PORT`.
    pub fn parse(s: &str) -> Result<Address, String> {
        let (kind, rest) = s.split_once(':').ok_or_else(|| {
            format!("`{s}`: expected serial:PATH:BAUD, udpout:HOST:PORT or tcpout:HOST:PORT")
        })?;
        let (a, b) = rest
            .rsplit_once(':')
            .ok_or_else(|| format!("`{s}`: missing `:BAUD` or `:PORT`"))?;
        if a.is_empty() {
            return Err(format!("`{s}`: empty path or host"));
        }
        match kind {
            "serial" => {
                Ok(Address::Serial {
                    path: a.into(),
                    baud: b.parse().ok().filter(|&v| v > 0).ok_or_else(|| {
                        format!("`{s}`: baud rate `{b}` is not a positive integer")
                    })?,
                })
            }
            "udpout" | "tcpout" => {
                let port: u16 = b
                    .parse()
                    .ok()
                    .filter(|&p| p > 0)
                    .ok_or_else(|| format!("`{s}`: port `{b}` is not 1..=65535"))?;
                Ok(if kind == "udpout" {
                    Address::UdpOut {
                        host: a.into(),
                        port,
                    }
                } else {
                    Address::TcpOut {
                        host: a.into(),
                        port,
                    }
                })
            }
            _ => Err(format!(
                "`{s}`: unknown link kind `{kind}` (serial, udpout, tcpout)"
            )),
        }
    }
}

impl std::str::FromStr for Address {
    type Err = String;

    fn from_str(s: &str) -> Result<Address, String> {
        Address::parse(s)
    }
}

/// The address as it is written (`serial:PATH:BAUD`, …), so messages name it the way the
/// user typed it and `to_string()` parses back to the same address.
impl std::fmt::Display for Address {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Address::Serial { path, baud } => write!(f, "serial:{path}:{baud}"),
            Address::UdpOut { host, port } => write!(f, "udpout:{host}:{port}"),
            Address::TcpOut { host, port } => write!(f, "tcpout:{host}:{port}"),
        }
    }
}

/// How the link behaves; see [`LinkOptions::from_config`].
#[derive(Debug, Clone)]
pub struct LinkOptions {
    /// Reopen the link when no valid frame arrived for this long.
    pub reopen_after_silence: Duration,
    /// First wait between reopen attempts (doubled after each failed attempt).
    pub backoff_min: Duration,
    /// Longest wait between reopen attempts.
    pub backoff_max: Duration,
    /// Frame decoder options (signature key, signed only, MAVLink 1).
    pub decoder: DecoderOptions,
    /// Our system id.
    pub system_id: u8,
    /// Our component id.
    pub component_id: u8,
    /// Sign outgoing frames with this key on this link id.
    pub signing: Option<(SigningKey, u8)>,
}

impl LinkOptions {
    /// From `[link]`; reads the signing key file when one is set.
    pub fn from_config(cfg: &LinkConfig) -> Result<LinkOptions, String> {
        let key = if cfg.signing_key_file.is_empty() {
            None
        } else {
            let text = std::fs::read_to_string(&cfg.signing_key_file)
                .map_err(|e| format!("{}: {e}", cfg.signing_key_file))?;
            Some(
                SigningKey::from_hex(&text)
                    .map_err(|e| format!("{}: {e}", cfg.signing_key_file))?,
            )
        };
        Ok(LinkOptions {
            reopen_after_silence: Duration::from_secs_f64(cfg.reopen_after_silence_s),
            backoff_min: Duration::from_millis(cfg.reopen_backoff_min_ms),
            backoff_max: Duration::from_millis(cfg.reopen_backoff_max_ms),
            decoder: DecoderOptions {
                key: key.clone(),
                require_signed: cfg.require_signed,
                reject_v1: !cfg.accept_mavlink1,
            },
            system_id: cfg.system_id,
            component_id: cfg.component_id,
            signing: key.map(|k| (k, cfg.signing_link_id)),
        })
    }
}

enum Conn {
    Serial(AsyncFd<TTYPort>),
    Udp(UdpSocket),
    Tcp(TcpStream),
}

pub use crate::serial::is_disconnect;

/// An open link: yields decoded frames and accepts outgoing messages. Owns its port and
/// reopens it with back-off when it disappears or stays silent; `recv` is cancel-safe, so it
/// can sit in a `tokio::select!` next to the caller's timers.
pub struct LinkIo {
    addr: Address,
    conn: Option<Conn>,
    dec: FrameDecoder,
    enc: Encoder,
    opts: LinkOptions,
    last_valid: Instant,
    backoff: Duration,
    reconnects: u64,
    reopen_attempts: u64,
    buf: Box<[u8; 4096]>,
    /// Sees every byte read, before it is decoded (the daemon's journal).
    tap: Option<Tap>,
}

/// A reader of the raw bytes (see [`LinkIo::set_tap`]).
pub type Tap = Box<dyn FnMut(&[u8]) + Send>;

impl LinkIo {
    /// Open `addr`; the first open must succeed (later losses are handled inside).
    pub async fn connect(addr: Address, opts: LinkOptions) -> io::Result<LinkIo> {
        let conn = open(&addr).await?;
        let mut enc = Encoder::new(opts.system_id, opts.component_id);
        if let Some((k, link)) = &opts.signing {
            enc = enc.with_signing(k.clone(), *link);
        }
        Ok(LinkIo {
            addr,
            conn: Some(conn),
            dec: FrameDecoder::with_options(opts.decoder.clone()),
            enc,
            backoff: opts.backoff_min,
            opts,
            last_valid: Instant::now(),
            reconnects: 0,
            reopen_attempts: 0,
            buf: Box::new([0; 4096]),
            tap: None,
        })
    }

    /// Hand every byte read to `tap` before decoding it.
    pub fn set_tap(&mut self, tap: Tap) {
        self.tap = Some(tap);
    }

    /// The address the link opens.
    pub fn address(&self) -> &Address {
        &self.addr
    }

    /// Outgoing frames' system id (set it to the autopilot's once found).
    pub fn set_system_id(&mut self, id: u8) {
        self.enc.system_id = id;
    }

    /// Outgoing frames' system id.
    pub fn system_id(&self) -> u8 {
        self.enc.system_id
    }

    /// What the frame decoder has dropped so far.
    pub fn drops(&self) -> LinkDrops {
        *self.dec.drops()
    }

    /// Successful reopens since `connect`.
    pub fn reconnects(&self) -> u64 {
        self.reconnects
    }

    /// Reopen attempts, failed or not (back-off keeps this small on a dead port).
    pub fn reopen_attempts(&self) -> u64 {
        self.reopen_attempts
    }

    /// The next valid frame (waits as long as it takes, reopening the port as needed).
    pub async fn recv(&mut self) -> Frame {
        loop {
            if let Some(f) = self.dec.next() {
                self.last_valid = Instant::now();
                return f;
            }
            let Some(conn) = self.conn.as_mut() else {
                self.reopen().await;
                continue;
            };
            let deadline = self.last_valid + self.opts.reopen_after_silence;
            let read = tokio::time::timeout_at(deadline, read_some(conn, &mut self.buf[..])).await;
            match read {
                Ok(Ok(n)) => {
                    if let Some(tap) = &mut self.tap {
                        tap(&self.buf[..n]);
                    }
                    self.dec.push(&self.buf[..n]);
                }
                Ok(Err(e)) if is_disconnect(&e) => {
                    tracing::warn!(address = ?self.addr, error = %e, "link lost");
                    self.drop_conn();
                }
                Ok(Err(e)) => {
                    tracing::warn!(address = ?self.addr, error = %e, "read error; reopening");
                    self.drop_conn();
                }
                Err(_) => {
                    tracing::warn!(address = ?self.addr, "no valid frame for {:?}; reopening", self.opts.reopen_after_silence);
                    self.drop_conn();
                }
            }
        }
    }

    /// Frame and send `msg`; without a connection the message is dropped (the protocol's
    /// resend timers carry on) and `NotConnected` returned.
    pub async fn send(&mut self, msg: &MavMessage) -> io::Result<()> {
        let Some(conn) = self.conn.as_mut() else {
            return Err(io::ErrorKind::NotConnected.into());
        };
        self.enc.set_time_us(super::machine::unix_now_us());
        let bytes = self.enc.encode(msg);
        let r = write_all(conn, &bytes).await;
        if let Err(e) = &r {
            if is_disconnect(e) {
                tracing::warn!(address = ?self.addr, error = %e, "link lost on write");
                self.drop_conn();
            }
        }
        r
    }

    fn drop_conn(&mut self) {
        self.conn = None;
        self.dec.reset();
    }

    async fn reopen(&mut self) {
        tokio::time::sleep(self.backoff).await;
        self.reopen_attempts += 1;
        match open(&self.addr).await {
            Ok(c) => {
                tracing::info!(address = ?self.addr, "link reopened");
                self.conn = Some(c);
                self.reconnects += 1;
                self.backoff = self.opts.backoff_min;
                self.last_valid = Instant::now();
            }
            Err(e) => {
                tracing::debug!(address = ?self.addr, error = %e, "reopen failed");
                self.backoff = (self.backoff * 2).min(self.opts.backoff_max);
            }
        }
    }
}

async fn open(addr: &Address) -> io::Result<Conn> {
    match addr {
        Address::Serial { path, baud } => Ok(Conn::Serial(crate::serial::open(path, *baud)?)),
        Address::UdpOut { host, port } => {
            let target = tokio::net::lookup_host((host.as_str(), *port))
                .await?
                .next()
                .ok_or_else(|| io::Error::other(format!("{host}: no address")))?;
            let local = if target.is_ipv4() {
                "0.0.0.0:0"
            } else {
                "[::]:0"
            };
            let sock = UdpSocket::bind(local).await?;
            sock.connect(target).await?;
            Ok(Conn::Udp(sock))
        }
        Address::TcpOut { host, port } => {
            let s = TcpStream::connect((host.as_str(), *port)).await?;
            s.set_nodelay(true)?;
            Ok(Conn::Tcp(s))
        }
    }
}

async fn read_some(conn: &mut Conn, buf: &mut [u8]) -> io::Result<usize> {
    let n = match conn {
        Conn::Serial(fd) => crate::serial::read_some(fd, buf).await?,
        Conn::Udp(s) => loop {
            match s.recv(buf).await {
                // Nobody listening yet on the other end: keep waiting.
                Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => continue,
                r => break r?,
            }
        },
        Conn::Tcp(s) => s.read(buf).await?,
    };
    if n == 0 && !matches!(conn, Conn::Udp(_)) {
        return Err(io::Error::new(
            io::ErrorKind::UnexpectedEof,
            "end of stream",
        ));
    }
    Ok(n)
}

async fn write_all(conn: &mut Conn, mut bytes: &[u8]) -> io::Result<()> {
    match conn {
        Conn::Serial(fd) => {
            while !bytes.is_empty() {
                let mut guard = fd.writable().await?;
                let r = guard.try_io(|inner| {
                    // SAFETY: writing from a slice we own to a descriptor we own.
                    let n = unsafe {
                        libc::write(inner.as_raw_fd(), bytes.as_ptr().cast(), bytes.len())
                    };
                    if n < 0 {
                        Err(io::Error::last_os_error())
                    } else {
                        Ok(n as usize)
                    }
                });
                match r {
                    Ok(Ok(0)) => return Err(io::ErrorKind::WriteZero.into()),
                    Ok(Ok(n)) => bytes = &bytes[n..],
                    Ok(Err(e)) => return Err(e),
                    Err(_would_block) => {}
                }
            }
            Ok(())
        }
        Conn::Udp(s) => match s.send(bytes).await {
            Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => Ok(()),
            r => r.map(|_| ()),
        },
        Conn::Tcp(s) => s.write_all(bytes).await,
    }
}

#[cfg(test)]
#[path = "transport_tests.rs"]
mod tests;

//! Transport tests over ptys and loopback sockets (generous real timeouts for liveness, the
//! paused clock where only timers run, no sleeps).

use super::*;

#[test]
fn addresses_parse_and_bad_ones_say_why() {
    assert_eq!(
        Address::parse("serial:/dev/ttyUSB0:115200"),
        Ok(Address::Serial {
            path: "/dev/ttyUSB0".into(),
            baud: 115200
        })
    );
    assert_eq!(
        Address::parse("udpout:127.0.0.1:14550"),
        Ok(Address::UdpOut {
            host: "127.0.0.1".into(),
            port: 14550
        })
    );
    assert!(matches!(
        Address::parse("tcpout:localhost:5760"),
        Ok(Address::TcpOut { port: 5760, .. })
    ));
    assert!(Address::parse("serial:/dev/x")
        .unwrap_err()
        .contains("BAUD"));
    assert!(Address::parse("udpout:h:0").unwrap_err().contains("port"));
    assert!(Address::parse("bogus:h:1")
        .unwrap_err()
        .contains("unknown link kind"));
    assert!(Address::parse("nothing").is_err());
}

#[test]
fn an_address_prints_as_written_and_parses_back() {
    for text in [
        "serial:/dev/ttyUSB0:115200",
        "serial:/dev/serial/by-id/usb-FTDI:if00:57600",
        "udpout:127.0.0.1:14550",
        "tcpout:localhost:5760",
    ] {
        let a: Address = text.parse().unwrap();
        assert_eq!(a.to_string(), text);
        assert_eq!(a.to_string().parse::<Address>(), Ok(a));
    }
}

#[test]
fn disconnect_errors_are_recognised() {
    for code in [libc::EIO, libc::ENXIO] {
        assert!(is_disconnect(&io::Error::from_raw_os_error(code)));
    }
    assert!(is_disconnect(&io::ErrorKind::BrokenPipe.into()));
    assert!(!is_disconnect(&io::ErrorKind::Interrupted.into()));
}

/// A pty whose other side closes: the link notices and does not spin; frames before the
/// loss arrive intact.
// Real time while bytes cross the pty (the kernel hands them over from a work queue, so a
// paused clock could jump past a deadline before they arrive); then the paused clock for the
// back-off, where only timers run, so the attempt count is exact. The pty is reached through a
// symlink that goes with it: /dev/pts numbers are reused by other tests' ptys.
#[tokio::test]
async fn serial_link_over_a_pty_receives_frames_and_survives_hangup() {
    use serialport::SerialPort;
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("ttyGONE");
    let (mut master, slave) = TTYPort::pair().expect("pty pair");
    std::os::unix::fs::symlink(slave.name().expect("pty name"), &link).unwrap();
    let mut opts = LinkOptions::from_config(&LinkConfig::default()).unwrap();
    opts.backoff_min = Duration::from_millis(5);
    opts.backoff_max = Duration::from_millis(20);
    opts.reopen_after_silence = LIVENESS;
    let addr = Address::Serial {
        path: link.display().to_string(),
        baud: 115200,
    };
    let mut io = LinkIo::connect(addr, opts).await.unwrap();
    let mut enc = Encoder::new(1, 1);
    master
        .write_all(&enc.encode(&super::super::peer::heartbeat()))
        .unwrap();
    let f = tokio::time::timeout(LIVENESS, io.recv())
        .await
        .expect("frame");
    assert!(matches!(f.message, MavMessage::HEARTBEAT(_)));
    std::fs::remove_file(&link).unwrap();
    drop(master);
    drop(slave);
    // The link notices the loss (EIO) and starts reopening; by its third failed attempt the
    // back-off has reached its 20 ms ceiling. Nothing comes in the meantime.
    let noticed = tokio::time::timeout(LIVENESS, async {
        while io.reopen_attempts() < 3 {
            let r = tokio::time::timeout(Duration::from_millis(100), io.recv()).await;
            assert!(r.is_err(), "a frame from a closed pty");
        }
    })
    .await;
    assert!(noticed.is_ok(), "the hangup went unnoticed");
    // Now only timers run: 190 ms of waiting is exactly 9 attempts (at 20, 40, … 180 ms) —
    // recv keeps waiting with back-off, it neither spins nor returns junk.
    tokio::time::pause();
    let before = io.reopen_attempts();
    let r = tokio::time::timeout(Duration::from_millis(190), io.recv()).await;
    assert!(r.is_err());
    assert_eq!(io.reconnects(), 0, "the pty is gone for good");
    assert_eq!(io.reopen_attempts() - before, 9);
}

/// How long a liveness wait may take on a loaded machine before the test calls it a failure.
const LIVENESS: Duration = Duration::from_secs(60);

fn fast_opts() -> LinkOptions {
    let mut o = LinkOptions::from_config(&LinkConfig::default()).unwrap();
    o.backoff_min = Duration::from_millis(5);
    o.backoff_max = Duration::from_millis(20);
    // Only the silence test wants the silence timer; elsewhere a stalled test machine must
    // not make the link drop a healthy connection.
    o.reopen_after_silence = LIVENESS;
    o
}

/// A TCP peer that goes away and comes back: the link reconnects and frames flow again;
/// a peer that stays connected but silent is dropped and reconnected after the silence.
#[tokio::test]
async fn tcp_link_reconnects_after_loss_and_after_silence() {
    use tokio::net::TcpListener;
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let port = listener.local_addr().unwrap().port();
    let addr = Address::TcpOut {
        host: "127.0.0.1".into(),
        port,
    };
    let hb = Encoder::new(1, 1).encode(&super::super::peer::heartbeat());
    let mut opts = fast_opts();
    // Long enough that a stall between reconnecting and reading the peer's heartbeat does not
    // count as silence, short enough to keep the test quick.
    opts.reopen_after_silence = Duration::from_secs(1);
    let mut io = LinkIo::connect(addr, opts).await.unwrap();
    let (mut s1, _) = listener.accept().await.unwrap();
    s1.write_all(&hb).await.unwrap();
    let wait = LIVENESS;
    tokio::time::timeout(wait, io.recv())
        .await
        .expect("first frame");
    drop(s1); // peer gone: EOF
    let serve = async {
        let (mut s2, _) = listener.accept().await.unwrap();
        s2.write_all(&hb).await.unwrap();
        // Now stay silent: the link must give up on this connection and come back.
        let (mut s3, _) = listener.accept().await.unwrap();
        s3.write_all(&hb).await.unwrap();
        (s2, s3)
    };
    let (f2, _conns) = tokio::join!(
        async {
            let a = tokio::time::timeout(wait, io.recv())
                .await
                .expect("after reconnect");
            let b = tokio::time::timeout(wait, io.recv())
                .await
                .expect("after silence");
            (a, b)
        },
        serve
    );
    assert!(matches!(f2.0.message, MavMessage::HEARTBEAT(_)));
    assert!(matches!(f2.1.message, MavMessage::HEARTBEAT(_)));
    assert_eq!(io.reconnects(), 2);
}

/// `recv` dropped in the middle of a frame (a `select!` timer won) loses nothing: the
/// decoder keeps the half frame and the next call completes it.
#[tokio::test]
async fn recv_is_cancel_safe_mid_frame() {
    use tokio::net::TcpListener;
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = Address::TcpOut {
        host: "127.0.0.1".into(),
        port: listener.local_addr().unwrap().port(),
    };
    let mut io = LinkIo::connect(addr, fast_opts()).await.unwrap();
    let (mut s, _) = listener.accept().await.unwrap();
    let frame = Encoder::new(1, 1).encode(&super::super::peer::heartbeat());
    s.write_all(&frame[..9]).await.unwrap();
    let r = tokio::time::timeout(Duration::from_millis(30), io.recv()).await;
    assert!(r.is_err(), "half a frame is no frame");
    s.write_all(&frame[9..]).await.unwrap();
    let f = tokio::time::timeout(LIVENESS, io.recv()).await.unwrap();
    assert!(matches!(f.message, MavMessage::HEARTBEAT(_)));
    assert_eq!(io.drops(), LinkDrops::default());
}

#[tokio::test]
async fn udp_link_sends_and_receives() {
    let peer = UdpSocket::bind("127.0.0.1:0").await.unwrap();
    let addr = Address::UdpOut {
        host: "127.0.0.1".into(),
        port: peer.local_addr().unwrap().port(),
    };
    let mut io = LinkIo::connect(addr, fast_opts()).await.unwrap();
    io.set_system_id(1);
    io.send(&super::super::peer::heartbeat()).await.unwrap();
    let mut buf = [0u8; 300];
    let (n, from) = peer.recv_from(&mut buf).await.unwrap();
    let mut dec = FrameDecoder::new();
    dec.push(&buf[..n]);
    let f = dec.next().expect("our heartbeat");
    assert_eq!((f.system_id(), f.component_id()), (1, 191));
    peer.send_to(
        &Encoder::new(1, 1).encode(&super::super::peer::heartbeat()),
        from,
    )
    .await
    .unwrap();
    let f = tokio::time::timeout(LIVENESS, io.recv()).await.unwrap();
    assert_eq!(f.component_id(), 1);
}

/// A USB adapter unplugged and plugged back in, played by two ptys behind one symlink
/// (the stable udev name): the link sees EIO, reopens with back-off and reads again.
#[tokio::test]
async fn serial_link_reopens_when_the_device_returns() {
    use serialport::SerialPort;
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("ttyAUTOPILOT");
    let (mut m1, s1) = TTYPort::pair().unwrap();
    std::os::unix::fs::symlink(s1.name().unwrap(), &link).unwrap();
    let addr = Address::Serial {
        path: link.display().to_string(),
        baud: 115200,
    };
    let mut io = LinkIo::connect(addr, fast_opts()).await.unwrap();
    let mut enc = Encoder::new(1, 1);
    let hb = super::super::peer::heartbeat();
    m1.write_all(&enc.encode(&hb)).unwrap();
    let wait = LIVENESS;
    tokio::time::timeout(wait, io.recv())
        .await
        .expect("first device");
    // Unplug.
    drop(m1);
    drop(s1);
    // Plugged back in under the same name; it talks before the link has noticed the loss
    // (the bytes wait in the new pty until the link reopens and reads them).
    let (mut m2, s2) = TTYPort::pair().unwrap();
    std::fs::remove_file(&link).unwrap();
    std::os::unix::fs::symlink(s2.name().unwrap(), &link).unwrap();
    m2.write_all(&enc.encode(&hb)).unwrap();
    let got = tokio::time::timeout(wait, io.recv()).await;
    let f = got.expect("frame from the returned device");
    assert!(matches!(f.message, MavMessage::HEARTBEAT(_)));
    assert_eq!(io.reconnects(), 1);
    drop(s2);
}

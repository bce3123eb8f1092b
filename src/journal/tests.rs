//! The journal's tests: round trip, order across lanes and segments, torn and garbled tails
//! at every offset, damage in older segments, the cap, a full disk, the lock.

use std::path::Path;

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::frame::{self, Lane};
use super::*;

/// Test config: commits only on sync (a long interval), small segments where asked.
fn cfg() -> JournalConfig {
    JournalConfig {
        commit_interval_ms: 60_000,
        ..JournalConfig::default()
    }
}

/// A seeded mix at the simulator's shapes: sonar records of 640 bytes, PD0 ensembles of 223,
/// MAVLink frames of 21–52, odd-sized partial reads, and events now and then.
fn mix(seed: u64, n: usize) -> Vec<Record> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|k| {
            let at = (1_700_000_000_000_000 + k as u64 * 37_000, k as u64 * 37_000);
            let r: f64 = rng.random();
            if r < 0.1 {
                let kinds = ["decision", "plan", "upload", "mission_state", "snapshot"];
                let kind = kinds[rng.random_range(0..kinds.len())];
                Record::Event(EventRecord {
                    kind: kind.into(),
                    wall_us: at.0,
                    mono_us: at.1,
                    json: format!("{{\"k\":{k},\"v\":{}}}", rng.random::<u32>()),
                })
            } else {
                let (port, len) = match rng.random_range(0..4) {
                    0 => (Port::Sonar, 640),
                    1 => (Port::Dvl, 223),
                    2 => (Port::Autopilot, rng.random_range(21..=52)),
                    _ => (Port::Sonar, rng.random_range(1..2000)),
                };
                Record::Bytes(BytesRecord {
                    port,
                    wall_us: at.0,
                    mono_us: at.1,
                    bytes: (0..len).map(|_| rng.random()).collect(),
                })
            }
        })
        .collect()
}

fn append(h: &JournalHandle, r: &Record) {
    match r {
        Record::Bytes(b) => h.append_bytes(
            b.port,
            Stamp {
                wall_us: b.wall_us,
                mono_us: b.mono_us,
            },
            &b.bytes,
        ),
        Record::Event(e) => h.append_event(
            &e.kind,
            Stamp {
                wall_us: e.wall_us,
                mono_us: e.mono_us,
            },
            &e.json,
        ),
    }
}

fn write_all(dir: &Path, cfg: &JournalConfig, recs: &[Record]) -> RecoveryReport {
    let (h, rep) = Journal::spawn(dir, cfg).unwrap();
    for r in recs {
        append(&h, r);
    }
    h.close().unwrap();
    rep
}

fn read_all(dir: &Path) -> (Vec<Record>, u64) {
    let mut it = read(dir).unwrap().records();
    let v = it.by_ref().map(|r| r.unwrap()).collect();
    (v, it.damaged_bytes())
}

/// Frame length of a record, from the documented layout (independent of `frame::encode`).
fn framed(r: &Record) -> u64 {
    8 + 25 + r.payload_len() as u64
}

#[test]
fn crc_is_the_standard_crc32() {
    // The check value of CRC-32/ISO-HDLC for "123456789" (the catalogue's figure).
    let mut h = crc32fast::Hasher::new();
    h.update(b"123456789");
    assert_eq!(h.finalize(), 0xCBF4_3926);
}

#[test]
fn frames_round_trip_and_reject_every_single_byte_change() {
    for (k, r) in mix(1, 60).iter().enumerate() {
        let mut buf = Vec::new();
        let n = frame::encode(k as u64, r, &mut buf).unwrap();
        assert_eq!(n as u64, framed(r));
        let lane = match r {
            Record::Bytes(_) => Lane::Bytes,
            Record::Event(_) => Lane::Events,
        };
        let (seq, back, m) = frame::decode(lane, &buf).unwrap();
        assert_eq!((seq, &back, m), (k as u64, r, n));
        for cut in 0..n {
            assert!(frame::decode(lane, &buf[..cut]).is_err(), "cut {cut}");
        }
        if k < 8 {
            for i in 0..n {
                let mut b = buf.clone();
                b[i] ^= 0x5A;
                assert!(frame::decode(lane, &b).is_err(), "byte {i} garbled");
            }
        }
    }
    let long = Record::Event(EventRecord {
        kind: "k".repeat(256),
        wall_us: 0,
        mono_us: 0,
        json: "{}".into(),
    });
    assert!(frame::encode(0, &long, &mut Vec::new()).is_none());
}

#[test]
fn records_read_back_in_append_order_across_reopens_and_segments() {
    for (seed, seg) in [(2, 64 << 20), (3, 4096), (4, 10_000)] {
        let dir = tempfile::tempdir().unwrap();
        let cfg = JournalConfig {
            segment_bytes: seg,
            ..cfg()
        };
        let a = mix(seed, 700);
        let b = mix(seed + 100, 300);
        let r0 = write_all(dir.path(), &cfg, &a);
        assert_eq!((r0.records, r0.events, r0.lost_bytes), (0, 0, 0));
        let r1 = write_all(dir.path(), &cfg, &b);
        let (na, ea) = count(&a);
        assert_eq!((r1.records, r1.events), (na, ea), "seed {seed}");
        assert_eq!(r1.next_seq, a.len() as u64);
        assert_eq!(r1.lost_bytes + r1.damaged_bytes, 0);
        let (got, damaged) = read_all(dir.path());
        let want: Vec<Record> = a.iter().chain(&b).cloned().collect();
        assert_eq!(damaged, 0);
        assert_eq!(got.len(), want.len());
        assert!(got == want, "seed {seed}: order or content differs");
        let expect_disk: u64 = want.iter().map(framed).sum();
        let r2 = Journal::spawn(dir.path(), &cfg).unwrap();
        assert_eq!(
            r2.1.bytes_on_disk,
            expect_disk + 8 * r2.1.segments,
            "size = frames + one magic per segment"
        );
        if seg == 4096 {
            assert!(r2.1.segments > 10, "{} segments", r2.1.segments);
            for (_, p) in segment::list(dir.path(), Lane::Bytes).unwrap() {
                assert!(std::fs::metadata(p).unwrap().len() <= 4096);
            }
        }
        r2.0.close().unwrap();
    }
}

fn count(v: &[Record]) -> (u64, u64) {
    let e = v.iter().filter(|r| matches!(r, Record::Event(_))).count() as u64;
    (v.len() as u64 - e, e)
}

#[test]
fn events_of_a_kind_and_the_last_one() {
    let dir = tempfile::tempdir().unwrap();
    let recs = mix(5, 800);
    write_all(dir.path(), &cfg(), &recs);
    let r = read(dir.path()).unwrap();
    let want: Vec<&EventRecord> = recs
        .iter()
        .filter_map(|r| match r {
            Record::Event(e) if e.kind == "mission_state" => Some(e),
            _ => None,
        })
        .collect();
    assert!(want.len() > 3);
    let got: Vec<EventRecord> = r.events_of("mission_state").map(|e| e.unwrap()).collect();
    assert_eq!(got.iter().collect::<Vec<_>>(), want);
    assert_eq!(
        r.last_event("mission_state").unwrap().as_ref(),
        want.last().copied()
    );
    assert_eq!(r.last_event("no such kind").unwrap(), None);
    let all = r.events().count() as u64;
    assert_eq!(all, count(&recs).1);
}

/// Copy a journal directory's segment files.
fn copy_dir(from: &Path, to: &Path) {
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
    }
}

/// Damage the last segment of `lane` with `f`, open, and check what was kept and counted.
fn damaged_open(
    src: &Path,
    lane: Lane,
    f: impl FnOnce(&mut Vec<u8>),
) -> (RecoveryReport, Vec<Record>, u64) {
    let dir = tempfile::tempdir().unwrap();
    copy_dir(src, dir.path());
    let (_, path) = segment::list(dir.path(), lane).unwrap().pop().unwrap();
    let mut bytes = std::fs::read(&path).unwrap();
    f(&mut bytes);
    let damaged_len = bytes.len() as u64;
    std::fs::write(&path, &bytes).unwrap();
    let (h, rep) = Journal::spawn(dir.path(), &cfg()).unwrap();
    h.close().unwrap();
    let (got, skipped) = read_all(dir.path());
    assert_eq!(skipped, 0, "the tail was cut on open, nothing left to skip");
    let after = std::fs::metadata(&path).unwrap().len();
    assert_eq!(after, (damaged_len - rep.lost_bytes).max(8));
    (rep, got, damaged_len)
}

#[test]
fn a_torn_tail_is_cut_at_every_offset_of_the_last_record_and_counted_exactly() {
    for (seed, lane) in [(6, Lane::Bytes), (7, Lane::Events)] {
        let src = tempfile::tempdir().unwrap();
        let mut recs = mix(seed, 40);
        // The last record of the lane under test is the journal's last record.
        let last = match lane {
            Lane::Bytes => Record::Bytes(BytesRecord {
                port: Port::Dvl,
                wall_us: 9,
                mono_us: 9,
                bytes: vec![0xAB; 223],
            }),
            Lane::Events => Record::Event(EventRecord {
                kind: "mission_state".into(),
                wall_us: 9,
                mono_us: 9,
                json: "{\"dives\":[1,2,3],\"budget\":6}".into(),
            }),
        };
        recs.push(last.clone());
        write_all(src.path(), &cfg(), &recs);
        let n = framed(&last) as usize;
        let kept = &recs[..recs.len() - 1];
        for cut in 0..n {
            let (rep, got, _) = damaged_open(src.path(), lane, |b| {
                let len = b.len();
                b.truncate(len - n + cut);
            });
            assert_eq!(rep.lost_bytes, cut as u64, "cut {cut}");
            assert!(
                got == kept,
                "cut {cut}: records before the tear must all be kept"
            );
        }
        for i in 0..n {
            let (rep, got, _) = damaged_open(src.path(), lane, |b| {
                let len = b.len();
                b[len - n + i] ^= 0xFF;
            });
            assert_eq!(rep.lost_bytes, n as u64, "garbled byte {i}");
            assert!(got == kept, "garbled byte {i}");
        }
        // Writing after the repair continues cleanly.
        let dir = tempfile::tempdir().unwrap();
        copy_dir(src.path(), dir.path());
        let (_, p) = segment::list(dir.path(), lane).unwrap().pop().unwrap();
        let len = std::fs::metadata(&p).unwrap().len();
        std::fs::OpenOptions::new()
            .write(true)
            .open(&p)
            .unwrap()
            .set_len(len - 5)
            .unwrap();
        let more = mix(seed + 50, 30);
        let rep = write_all(dir.path(), &cfg(), &more);
        assert_eq!(rep.lost_bytes, n as u64 - 5);
        let (got, _) = read_all(dir.path());
        let want: Vec<Record> = kept.iter().chain(&more).cloned().collect();
        assert!(got == want);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    /// Garbage anywhere in the last segment: every record before the damaged frame is kept,
    /// the bytes from that frame on are counted lost, exactly.
    #[test]
    fn garbage_anywhere_in_the_last_segment(seed in 0u64..1000, pos in 0.0f64..1.0, x in 1u8..=255, trunc in any::<bool>()) {
        let src = tempfile::tempdir().unwrap();
        let recs = mix(seed, 30);
        write_all(src.path(), &cfg(), &recs);
        let bytes_recs: Vec<&Record> = recs.iter().filter(|r| matches!(r, Record::Bytes(_))).collect();
        let file_len = 8 + bytes_recs.iter().map(|r| framed(r)).sum::<u64>();
        let off = ((file_len as f64 * pos) as u64).min(file_len - 1);
        let (rep, got, _) = damaged_open(src.path(), Lane::Bytes, |b| {
            if trunc { b.truncate(off as usize) } else { b[off as usize] ^= x }
        });
        // The frame holding `off`, from the layout.
        let (mut start, mut k) = (8u64, 0usize);
        if off < 8 {
            start = 0;
        } else {
            while start + framed(bytes_recs[k]) <= off {
                start += framed(bytes_recs[k]);
                k += 1;
            }
        }
        let end = if trunc { off } else { file_len };
        prop_assert_eq!(rep.lost_bytes, end - start);
        prop_assert_eq!(rep.records, k as u64);
        let got_bytes: Vec<&Record> = got.iter().filter(|r| matches!(r, Record::Bytes(_))).collect();
        prop_assert_eq!(got_bytes, bytes_recs[..k].to_vec());
        prop_assert_eq!(rep.events, count(&recs).1);
    }
}

#[test]
fn damage_in_an_older_segment_is_skipped_to_the_next_and_left_on_disk() {
    let src = tempfile::tempdir().unwrap();
    let cfg = JournalConfig {
        segment_bytes: 4096,
        ..cfg()
    };
    let recs: Vec<Record> = mix(8, 400)
        .into_iter()
        .filter(|r| matches!(r, Record::Bytes(_)))
        .collect();
    write_all(src.path(), &cfg, &recs);
    let segs = segment::list(src.path(), Lane::Bytes).unwrap();
    assert!(segs.len() > 5);
    // Records per segment, from the files.
    let per: Vec<u64> = segs
        .iter()
        .map(|(_, p)| segment::scan(p, Lane::Bytes).unwrap().records)
        .collect();
    let target = &segs[2].1;
    let mut b = std::fs::read(target).unwrap();
    let len = b.len() as u64;
    // Garble the first byte of the second frame of segment 3.
    let first = {
        let (_, r, n) = frame::decode(Lane::Bytes, &b[8..]).unwrap();
        assert_eq!(n as u64, framed(&r));
        8 + n
    };
    b[first] ^= 1;
    std::fs::write(target, &b).unwrap();
    let (h, rep) = Journal::spawn(src.path(), &cfg).unwrap();
    h.close().unwrap();
    assert_eq!(rep.lost_bytes, 0);
    assert_eq!(rep.damaged_bytes, len - first as u64);
    assert_eq!(
        std::fs::metadata(target).unwrap().len(),
        len,
        "left on disk"
    );
    let mut it = read(src.path()).unwrap().records();
    let got: Vec<Record> = it.by_ref().map(|r| r.unwrap()).collect();
    assert_eq!(it.damaged_bytes(), len - first as u64);
    let before: usize = (per[0] + per[1] + 1) as usize;
    let skipped = (per[2] - 1) as usize;
    let want: Vec<Record> = recs[..before]
        .iter()
        .chain(&recs[before + skipped..])
        .cloned()
        .collect();
    assert!(got == want);
}

#[test]
fn the_cap_stops_port_bytes_loudly_then_events_then_everything_and_never_panics() {
    for (max, reserve) in [(20_000u64, 4_000u64), (9_000, 1_000), (50_000, 20_000)] {
        let dir = tempfile::tempdir().unwrap();
        let cfg = JournalConfig {
            max_bytes: max,
            event_reserve_bytes: reserve,
            segment_bytes: 4096,
            ..cfg()
        };
        let (h, _) = Journal::spawn(dir.path(), &cfg).unwrap();
        let sonar = vec![1u8; 640];
        let mut appended = 0u64;
        while h.stats().state == JournalState::Ok {
            h.append_bytes(Port::Sonar, Stamp::default(), &sonar);
            appended += 1;
            if appended.is_multiple_of(4) {
                let _ = h.sync();
            }
            assert!(appended < 1000);
        }
        let s = h.stats();
        assert_eq!(s.state, JournalState::Full);
        assert!(s.bytes_on_disk <= max - reserve, "{s:?}");
        assert!(s.dropped_records >= 1);
        assert!(h.take_alert().unwrap().contains("journal full"));
        assert_eq!(h.take_alert(), None, "the alert is given once");
        assert!(matches!(
            h.sync(),
            Err(JournalError::Incomplete {
                state: JournalState::Full,
                ..
            })
        ));
        // Port bytes stay off; events go on within the reserve, then stop too.
        h.append_bytes(Port::Dvl, Stamp::default(), &[2; 10]);
        let mut events = 0;
        loop {
            let before = h.stats().events;
            h.append_event("mission_state", Stamp::default(), &"x".repeat(300));
            let _ = h.sync();
            if h.stats().events == before {
                break;
            }
            events += 1;
            assert!(events < 1000);
        }
        assert!(
            events >= reserve / (33 + 313) - 1,
            "{events} events in the reserve"
        );
        let s = h.stats();
        assert!(s.bytes_on_disk <= max, "{s:?}");
        // Bytes appended: the sonar ones and one DVL; dropped: all but those written, plus the
        // one event refused at the end.
        assert_eq!(s.records, (appended + 1) - (s.dropped_records - 1));
        assert!(
            h.take_alert().unwrap().contains("anything"),
            "the events' end is loud too"
        );
        assert!(h.close().is_err(), "close reports the journal incomplete");
        let r = read(dir.path()).unwrap();
        let n_bytes = r
            .records()
            .filter(|r| matches!(r, Ok(Record::Bytes(_))))
            .count() as u64;
        assert_eq!(n_bytes, s.records);
        assert_eq!(r.events().count() as u64, events);
    }
}

#[test]
fn a_full_disk_is_state_full_and_other_errors_state_error() {
    use std::io::Error;
    assert_eq!(
        writer::state_for(&Error::from_raw_os_error(libc::ENOSPC)),
        JournalState::Full
    );
    assert_eq!(
        writer::state_for(&Error::from_raw_os_error(libc::EIO)),
        JournalState::Error
    );
    let full = Path::new("/dev/full");
    if full.exists() {
        let f = std::fs::OpenOptions::new().write(true).open(full).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let (state, dropped) = writer::state_after_write_to(f, dir.path());
        assert_eq!(state, JournalState::Full);
        // The sonar record failed to write, the event after it is refused.
        assert_eq!(dropped, 2);
    }
}

#[test]
fn appends_after_close_are_counted_drops_and_a_second_writer_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (h, _) = Journal::spawn(dir.path(), &cfg()).unwrap();
    assert!(matches!(
        Journal::spawn(dir.path(), &cfg()),
        Err(JournalError::Locked { .. })
    ));
    let other = h.clone();
    h.append_event("plan", Stamp::now(), "{}");
    h.close().unwrap();
    other.append_bytes(Port::Autopilot, Stamp::now(), &[0xFD; 30]);
    let s = other.stats();
    assert_eq!((s.events, s.dropped_records, s.dropped_bytes), (1, 1, 30));
    assert!(other.take_alert().unwrap().contains("writer gone"));
    assert!(matches!(other.sync(), Err(JournalError::WriterGone)));
    // The lock went with the writer.
    let (h2, rep) = Journal::spawn(dir.path(), &cfg()).unwrap();
    assert_eq!(rep.events, 1);
    h2.close().unwrap();
}

#[test]
fn disabled_journals_nothing_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = JournalConfig {
        enabled: false,
        ..cfg()
    };
    let (h, rep) = Journal::spawn(&dir.path().join("j"), &cfg).unwrap();
    h.append_bytes(Port::Sonar, Stamp::now(), &[1; 640]);
    assert_eq!(rep, RecoveryReport::default());
    assert_eq!(h.stats().state, JournalState::Disabled);
    assert!(h.sync().is_ok());
    assert!(!dir.path().join("j").exists());
}

#[test]
fn sync_from_async_code_and_group_commit_without_sync() {
    let dir = tempfile::tempdir().unwrap();
    let rt = tokio::runtime::Builder::new_current_thread()
        .build()
        .unwrap();
    let (h, _) = Journal::spawn(dir.path(), &cfg()).unwrap();
    let recs = mix(9, 50);
    for r in &recs {
        append(&h, r);
    }
    rt.block_on(async { h.request_sync().await.unwrap().unwrap() });
    let s = h.stats();
    assert_eq!(s.records + s.events, 50);
    assert!(s.commits >= 1 && s.last_commit_wall_us.is_some());
    // Durable already: a reader sees everything while the writer is still open.
    let (got, _) = read_all(dir.path());
    assert!(got == recs);
    h.close().unwrap();

    // With a 1 ms group commit the records become visible without any sync.
    let dir = tempfile::tempdir().unwrap();
    let fast = JournalConfig {
        commit_interval_ms: 1,
        ..cfg()
    };
    let (h, _) = Journal::spawn(dir.path(), &fast).unwrap();
    h.append_event("decision", Stamp::now(), "{\"replan\":true}");
    let rx = {
        // Wait on the writer's own commit, not a timer: poll the stats' commit count
        // through a bounded loop of yields.
        let mut spins = 0u64;
        while h.stats().commits < 1 {
            std::thread::yield_now();
            spins += 1;
            assert!(spins < 50_000_000, "no group commit happened");
        }
        read(dir.path()).unwrap()
    };
    assert_eq!(rx.events().count(), 1);
    h.close().unwrap();
}

#[test]
fn config_validation_names_the_key() {
    assert!(JournalConfig::default().validate().is_ok());
    let bad = [
        (
            JournalConfig {
                commit_interval_ms: 0,
                ..Default::default()
            },
            "journal.commit_interval_ms",
        ),
        (
            JournalConfig {
                max_bytes: 1000,
                ..Default::default()
            },
            "journal.event_reserve_bytes",
        ),
        (
            JournalConfig {
                segment_bytes: 10,
                ..Default::default()
            },
            "journal.segment_bytes",
        ),
        (
            JournalConfig {
                queue_records: 0,
                ..Default::default()
            },
            "journal.queue_records",
        ),
    ];
    for (c, key) in bad {
        let e = c.validate().unwrap_err();
        assert!(e.contains(key), "{e}");
    }
    let e = crate::config::Config::parse("[journal]\nmax_bytez = 3\n", Path::new("c.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("max_bytez"), "{e}");
}

#[test]
fn the_handle_can_go_to_every_task_and_thread() {
    fn clone_send_sync<T: Clone + Send + Sync + 'static>() {}
    clone_send_sync::<JournalHandle>();
    let dir = tempfile::tempdir().unwrap();
    let (h, _) = Journal::spawn(dir.path(), &cfg()).unwrap();
    let threads: Vec<_> = [Port::Sonar, Port::Dvl, Port::Autopilot]
        .into_iter()
        .map(|port| {
            let h = h.clone();
            std::thread::spawn(move || {
                for k in 0..500u32 {
                    h.append_bytes(port, Stamp::default(), &k.to_le_bytes());
                }
            })
        })
        .collect();
    for t in threads {
        t.join().unwrap();
    }
    h.close().unwrap();
    // Each port's records in its own order, none lost.
    let recs: Vec<Record> = read(dir.path())
        .unwrap()
        .records()
        .map(|r| r.unwrap())
        .collect();
    for port in [Port::Sonar, Port::Dvl, Port::Autopilot] {
        let seq: Vec<u32> = recs
            .iter()
            .filter_map(|r| match r {
                Record::Bytes(b) if b.port == port => {
                    Some(u32::from_le_bytes(b.bytes[..4].try_into().unwrap()))
                }
                _ => None,
            })
            .collect();
        assert_eq!(seq, (0..500).collect::<Vec<_>>(), "{port:?}");
    }
}

#[test]
fn an_io_error_names_its_cause_once() {
    let e = JournalError::io(
        "/state/journal.db",
        std::io::Error::new(std::io::ErrorKind::PermissionDenied, "Permission denied"),
    );
    let line = format!("{:#}", anyhow::Error::from(e));
    assert_eq!(line, "journal /state/journal.db: Permission denied");
}

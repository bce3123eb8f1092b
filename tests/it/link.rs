//! The autopilot link against an implementation that is not ours: pymavlink (its own
//! standard common dialect) as the vehicle on a pseudo-terminal, `bathyplan upload` and
//! `bathyplan monitor` as the onboard computer.

use std::io::{BufRead, BufReader, Read};
use std::process::{Child, Command, Stdio};
use std::time::Instant;

use bathyplan::geo::{LatLon, LocalFrame};
use bathyplan::link::dialect::MavMessage;
use bathyplan::link::mission::{build, MissionItem, MissionOptions, Vertical};
use bathyplan::plan::{Dive, PlanFile};
use mavlink_core::Message;

use crate::common::{bathyplan, python, run_python};

const VEHICLE: &str = include_str!("link_vehicle.py");

struct Vehicle {
    child: Child,
    out: BufReader<std::process::ChildStdout>,
    path: String,
}

impl Vehicle {
    fn start(mode: &str, seed: u64, drop: f64, corrupt: f64) -> Vehicle {
        Self::start_with(mode, seed, drop, corrupt, &[])
    }

    /// `extra`: a signing key (hex) makes the vehicle sign and require signatures.
    fn start_with(mode: &str, seed: u64, drop: f64, corrupt: f64, extra: &[&str]) -> Vehicle {
        let mut child = Command::new(python())
            .arg("-c")
            .arg(VEHICLE)
            .args([
                mode,
                &seed.to_string(),
                &drop.to_string(),
                &corrupt.to_string(),
            ])
            .args(extra)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("spawn the pymavlink vehicle");
        let mut out = BufReader::new(child.stdout.take().unwrap());
        let mut path = String::new();
        out.read_line(&mut path).unwrap();
        assert!(path.starts_with("/dev/"), "vehicle said {path:?}");
        Vehicle {
            child,
            out,
            path: path.trim().to_string(),
        }
    }

    fn link(&self) -> String {
        format!("serial:{}:115200", self.path)
    }

    /// Stop the vehicle and read what it received.
    fn finish(mut self) -> serde_json::Value {
        drop(self.child.stdin.take());
        let mut rest = String::new();
        self.out.read_to_string(&mut rest).unwrap();
        assert!(self.child.wait().unwrap().success());
        serde_json::from_str(rest.trim()).unwrap_or_else(|e| panic!("{e}: {rest}"))
    }
}

fn plan_file(dir: &std::path::Path) -> (std::path::PathBuf, PlanFile) {
    let plan = PlanFile::new(vec![
        Dive::new([0.0, 0.0], [80.0, 0.0]),
        Dive::new([80.0, 15.0], [0.0, 15.0]),
        Dive::new([0.0, 30.0], [80.0, 45.0]),
    ]);
    let p = dir.join("plan.json");
    plan.write(&p).unwrap();
    (p, plan)
}

/// Short protocol timeouts so the lossy run stays quick (still several times what pymavlink
/// needs to answer on a loaded machine; retries restart on progress).
fn fast_config(dir: &std::path::Path, retries: u32) -> std::path::PathBuf {
    let p = dir.join("fast.toml");
    std::fs::write(
        &p,
        format!(
            "[link]\nmission_timeout_ms = 800\nitem_timeout_ms = 250\nmission_retries = {retries}\n\
             command_timeout_ms = 600\nheartbeat_wait_s = 60.0\n"
        ),
    )
    .unwrap();
    p
}

fn assert_items(got: &serde_json::Value, want: &[MissionItem]) {
    let got = got["items"].as_array().expect("items");
    assert_eq!(got.len(), want.len(), "{got:?}");
    for (g, w) in got.iter().zip(want) {
        let ctx = format!("{g} vs {w:?}");
        assert_eq!(g["seq"].as_u64(), Some(w.seq as u64), "{ctx}");
        assert_eq!(g["frame"].as_u64(), Some(w.frame as u64), "{ctx}");
        assert_eq!(g["command"].as_u64(), Some(w.command as u64), "{ctx}");
        assert_eq!(g["x"].as_i64(), Some(w.x as i64), "{ctx}");
        assert_eq!(g["y"].as_i64(), Some(w.y as i64), "{ctx}");
        assert_eq!(g["z"].as_f64(), Some(w.z as f64), "{ctx}");
        assert_eq!(g["params"][1].as_f64(), Some(w.params[1] as f64), "{ctx}");
        assert_eq!(g["autocontinue"].as_u64(), Some(1), "{ctx}");
    }
}

const ORIGIN: &str = "46.5,6.6";

fn expected(plan: &PlanFile, vertical: Vertical, home_item: bool) -> Vec<MissionItem> {
    let f = LocalFrame::new(LatLon::new(46.5, 6.6));
    let opts = MissionOptions {
        vertical,
        home_item,
        acceptance_radius: 2.0,
        surface_depth: 0.1,
    };
    build(plan, &f, &opts).unwrap().items
}

#[test]
fn pymavlink_vehicle_gets_the_plan_verified_and_started_with_legacy_requests() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, plan) = plan_file(dir.path());
    let v = Vehicle::start("legacy", 1, 0.0, 0.0);
    let out = bathyplan()
        .args(["upload", "--link", &v.link(), "--plan"])
        .arg(&plan_path)
        .args([
            "--origin",
            ORIGIN,
            "--depth",
            "3.5",
            "--home-item",
            "--verify",
            "--start",
        ])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let got = v.finish();
    assert!(out.status.success(), "{stderr}");
    assert_eq!(
        stdout.trim(),
        "mission accepted: 10 items, 3 dives, verified, started"
    );
    assert_items(&got, &expected(&plan, Vertical::Depth(3.5), true));
    assert_eq!(
        got["stats"]["starts"][0].as_u64(),
        Some(0),
        "first confirmation is 0"
    );
}

#[test]
fn upload_survives_a_peer_that_drops_and_corrupts_frames() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, plan) = plan_file(dir.path());
    let cfg = fast_config(dir.path(), 12);
    for seed in [3, 11] {
        let v = Vehicle::start("normal", seed, 0.12, 0.12);
        let t0 = Instant::now();
        let out = bathyplan()
            .arg("--config")
            .arg(&cfg)
            .args(["upload", "--link", &v.link(), "--plan"])
            .arg(&plan_path)
            .args(["--origin", ORIGIN, "--altitude", "4", "--no-home-item"])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        let got = v.finish();
        assert!(out.status.success(), "seed {seed}: {stderr} {got}");
        assert_items(&got, &expected(&plan, Vertical::Altitude(4.0), false));
        let s = &got["stats"];
        assert!(
            s["dropped_out"].as_u64().unwrap() + s["corrupted_out"].as_u64().unwrap() > 0,
            "the run must actually lose frames: {s}"
        );
        eprintln!("seed {seed}: {s} in {:?}", t0.elapsed());
    }
}

/// MAVLink 2 signing both ways with pymavlink's implementation: it accepts only our validly
/// signed frames, and we (require_signed) accept only its.
#[test]
fn signed_upload_interoperates_with_pymavlink_signing() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, plan) = plan_file(dir.path());
    let key = "a1b2c3d4e5f60718293a4b5c6d7e8f90".repeat(2);
    let key_file = dir.path().join("key.hex");
    std::fs::write(&key_file, format!("{key}\n")).unwrap();
    let cfg = dir.path().join("signed.toml");
    std::fs::write(
        &cfg,
        format!(
            "[link]\nsigning_key_file = {:?}\nrequire_signed = true\nsigning_link_id = 5\n",
            key_file.display().to_string()
        ),
    )
    .unwrap();
    let v = Vehicle::start_with("normal", 1, 0.0, 0.0, &[&key]);
    let out = bathyplan()
        .arg("--config")
        .arg(&cfg)
        .args(["upload", "--link", &v.link(), "--plan"])
        .arg(&plan_path)
        .args(["--origin", ORIGIN, "--depth", "2", "--wait", "60"])
        .output()
        .unwrap();
    let got = v.finish();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_items(&got, &expected(&plan, Vertical::Depth(2.0), true));
    let s = &got["stats"];
    assert!(s["good_signatures"].as_u64().unwrap() >= 11, "{s}");
    assert_eq!(s["bad_signatures"].as_u64(), Some(0), "{s}");

    // With the wrong key neither side accepts the other: no heartbeat gets through.
    std::fs::write(&key_file, "00".repeat(32)).unwrap();
    let v = Vehicle::start_with("normal", 1, 0.0, 0.0, &[&key]);
    let out = bathyplan()
        .arg("--config")
        .arg(&cfg)
        .args(["upload", "--link", &v.link(), "--plan"])
        .arg(&plan_path)
        .args(["--origin", ORIGIN, "--depth", "2", "--wait", "0.7"])
        .output()
        .unwrap();
    v.finish();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
}

#[test]
fn a_nack_is_reported_by_its_mav_mission_result_name() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, _) = plan_file(dir.path());
    let v = Vehicle::start("nack", 1, 0.0, 0.0);
    let out = bathyplan()
        .args(["upload", "--link", &v.link(), "--plan"])
        .arg(&plan_path)
        .args(["--origin", ORIGIN, "--depth", "2"])
        .output()
        .unwrap();
    v.finish();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(4), "{stderr}");
    assert!(stderr.contains("MAV_MISSION_NO_SPACE"), "{stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "one line: {stderr}");
}

#[test]
fn a_vehicle_that_never_answers_exhausts_the_retries() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, _) = plan_file(dir.path());
    let cfg = fast_config(dir.path(), 2);
    let v = Vehicle::start("mute", 1, 0.0, 0.0);
    let out = bathyplan()
        .arg("--config")
        .arg(&cfg)
        .args(["upload", "--link", &v.link(), "--plan"])
        .arg(&plan_path)
        .args(["--origin", ORIGIN, "--depth", "2"])
        .output()
        .unwrap();
    v.finish();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(5), "{stderr}");
    assert_eq!(
        stderr.trim(),
        "error: mission upload: no answer after 2 retries to MISSION_COUNT"
    );
}

#[test]
fn upload_to_a_silent_port_fails_within_a_bounded_time() {
    let (_master, slave) = serialport::TTYPort::pair().expect("pty pair");
    let path = serialport::SerialPort::name(&slave).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, _) = plan_file(dir.path());
    let t0 = Instant::now();
    let out = bathyplan()
        .args([
            "upload",
            "--link",
            &format!("serial:{path}:57600"),
            "--plan",
        ])
        .arg(&plan_path)
        .args(["--origin", ORIGIN, "--depth", "2", "--wait", "0.5"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("no heartbeat from the autopilot within 0.5 s"),
        "{stderr}"
    );
    // Bounded, not prompt: a wide margin over the 0.5 s asked for.
    assert!(t0.elapsed().as_secs_f64() < 30.0, "{:?}", t0.elapsed());
    // A port that does not exist is named in the message.
    let out = bathyplan()
        .args([
            "upload",
            "--link",
            "serial:/dev/nonexistent-tty:57600",
            "--plan",
        ])
        .arg(&plan_path)
        .args(["--origin", ORIGIN, "--depth", "2", "--wait", "0.5"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    assert!(stderr.contains("/dev/nonexistent-tty"), "{stderr}");
}

#[test]
fn monitor_prints_the_vehicle_state() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, _) = plan_file(dir.path());
    let v = Vehicle::start("telemetry", 1, 0.0, 0.0);
    let out = bathyplan()
        .args(["monitor", "--link", &v.link(), "--count", "3", "--plan"])
        .arg(&plan_path)
        .output()
        .unwrap();
    v.finish();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The vehicle sends its telemetry 4 times a second; by the third line (3 s) it has all
    // arrived even on a loaded machine.
    let lines: Vec<&str> = stdout.lines().filter(|l| l.starts_with("t=")).collect();
    assert_eq!(lines.len(), 3, "{stdout}");
    let line = lines[2];
    for want in [
        "autopilot=alive",
        "armed=yes",
        "mode=AUTO",
        "lat=47.0001000",
        "lon=8.0002000",
        "depth=2.50",
        "heading=90.0",
        "wp=4/7",
        "gps=3D_FIX",
        "sats=9",
    ] {
        assert!(line.contains(want), "{want} missing in {line}");
    }
    assert!(
        stdout.contains("event: autopilot found (system 1)"),
        "{stdout}"
    );
    // Item 3 is the surface point of the first dive (home at 0), reported reached while the
    // vehicle is at 2.5 m (as ArduSub does): that is not surfaced.
    assert!(stdout.contains("event: ItemReached(3)"), "{stdout}");
    assert!(!stdout.contains("surfaced"), "{stdout}");
    assert!(line.contains("dives_finished=0"), "{line}");
    // The vehicle's fixes come at 2.5 m: not usable, so no fix event and none counted.
    assert!(line.contains("fixes=0"), "{line}");
    assert!(!stdout.contains("GpsFix("), "{stdout}");
}

/// Our dialect is wire-compatible with pymavlink's common: same CRC extra for every shared id.
#[test]
fn crc_extras_match_pymavlink_common() {
    let text = run_python(
        "import os; os.environ['MAVLINK20']='1'\n\
         from pymavlink.dialects.v20 import common as m\n\
         print(' '.join(f'{i}:{c.crc_extra}' for i, c in sorted(m.mavlink_map.items())))",
        &[],
    );
    let theirs: std::collections::HashMap<u32, u8> = text
        .split_whitespace()
        .map(|kv| {
            let (k, v) = kv.split_once(':').unwrap();
            (k.parse().unwrap(), v.parse().unwrap())
        })
        .collect();
    let mut shared = 0;
    for id in 0..=u16::MAX as u32 {
        if MavMessage::default_message_from_id(id).is_none() || id >= 45100 {
            continue;
        }
        assert_eq!(
            theirs.get(&id),
            Some(&MavMessage::extra_crc(id)),
            "message id {id}"
        );
        shared += 1;
    }
    assert_eq!(shared, 18, "the standard messages we carry");
}

/// Field layout, not just CRC extras: pymavlink packs random valid instances of every
/// standard message we carry; we decode each and re-encode it to the same payload bytes.
#[test]
fn pymavlink_frames_of_every_shared_message_round_trip_through_our_codec() {
    let ids: Vec<String> = (0..45100u32)
        .filter(|&id| MavMessage::default_message_from_id(id).is_some())
        .map(|id| id.to_string())
        .collect();
    let mut args: Vec<&str> = ids.iter().map(String::as_str).collect();
    args.insert(0, "17");
    let text = run_python(PY_RANDOM_FRAMES, &args);
    let mut n = 0;
    for line in text.lines() {
        let (id, hex) = line.split_once(' ').unwrap();
        let bytes: Vec<u8> = (0..hex.len())
            .step_by(2)
            .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap())
            .collect();
        let mut dec = bathyplan::link::codec::FrameDecoder::new();
        dec.push(&bytes);
        let f = dec
            .next()
            .unwrap_or_else(|| panic!("id {id}: {:?} for {hex}", dec.drops()));
        assert_eq!(f.message.message_id().to_string(), id);
        let mut enc = bathyplan::link::codec::Encoder::new(f.system_id(), f.component_id());
        let ours = enc.encode(&f.message);
        // Same length byte, message id and payload (sequence and CRC aside).
        assert_eq!(ours[1], bytes[1], "id {id}: payload length");
        let end = 10 + bytes[1] as usize;
        assert_eq!(ours[7..end], bytes[7..end], "id {id}: {:?}", f.message);
        n += 1;
    }
    assert_eq!(n, 18 * 20);
}

const PY_RANDOM_FRAMES: &str = r#"
import os, random, sys
os.environ["MAVLINK20"] = "1"
from pymavlink.dialects.v20 import common as m
rng = random.Random(int(sys.argv[1]))
ids = [int(a) for a in sys.argv[2:]]
# The MAV_CMD subset of proto/bathyplan.xml.
ours_cmd = [16, 17, 19, 20, 21, 22, 82, 93, 112, 176, 177, 178, 179, 181, 183, 224, 246, 300, 400, 511, 512]
mav = m.MAVLink(None, srcSystem=1, srcComponent=1)
lim = {"int8_t": (-128, 127), "uint8_t": (0, 255), "int16_t": (-2**15, 2**15 - 1), "uint16_t": (0, 2**16 - 1),
       "int32_t": (-2**31, 2**31 - 1), "uint32_t": (0, 2**32 - 1), "int64_t": (-2**63, 2**63 - 1), "uint64_t": (0, 2**64 - 1)}
def value(cls, name, ftype, alen):
    enum = cls.fieldenums_by_name.get(name)
    if enum == "MAV_CMD":
        return rng.choice(ours_cmd)
    if enum:
        entries = [v for v, e in m.enums[enum].items() if not e.name.endswith("_ENUM_END")]
        if cls.fielddisplays_by_name.get(name) == "bitmask":
            x = 0
            for v in entries:
                if rng.random() < 0.5:
                    x |= v
            return x
        return rng.choice(entries)
    if ftype == "char":
        return "".join(rng.choice("abcXYZ019 _") for _ in range(rng.randrange(0, alen + 1))).encode()
    def one():
        if ftype in ("float", "double"):
            return rng.uniform(-1e6, 1e6)
        lo, hi = lim[ftype]
        return rng.randint(lo, hi)
    return [one() for _ in range(alen)] if alen else one()
for mid in ids:
    cls = m.mavlink_map[mid]
    for _ in range(20):
        args = []
        for n in cls.fieldnames:
            i = cls.ordered_fieldnames.index(n)
            t = cls.fieldtypes[cls.fieldnames.index(n)]
            alen = cls.array_lengths[i]
            args.append(value(cls, n, t, alen))
        print(mid, cls(*args).pack(mav).hex())
"#;

/// Our own messages with pymavlink's generator on proto/bathyplan.xml (what an operator
/// station would use): its BATHYPLAN_PLAN_DECISION decodes here, our PROPOSAL decodes there.
#[test]
fn our_messages_interoperate_with_pymavlink_generated_from_our_xml() {
    use bathyplan::link::approval::{proposal, Approval, Verdict};
    let dir = tempfile::tempdir().unwrap();
    let module = dir.path().join("bathyplan_dialect.py");
    let xml = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("proto/bathyplan.xml");
    let out = Command::new(python())
        .args([
            "-m",
            "pymavlink.tools.mavgen",
            "--lang=Python3",
            "--wire-protocol=2.0",
        ])
        .arg(format!("--output={}", module.display()))
        .arg(&xml)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let mut plan = PlanFile::new(vec![Dive::new([0.0, 0.0], [60.0, 80.0])]);
    plan.predicted_variance_before = Some(250.0);
    plan.predicted_variance_after = Some(90.5);
    let p = proposal(4242, &plan, 4, (255, 190));
    let frame = bathyplan::link::codec::Encoder::new(1, 191).encode(&p);
    let hex: String = frame.iter().map(|b| format!("{b:02x}")).collect();
    let script = r#"
import sys
sys.path.insert(0, sys.argv[1])
import bathyplan_dialect as d
mav = d.MAVLink(None, srcSystem=255, srcComponent=190)
(msg,) = mav.parse_buffer(bytes.fromhex(sys.argv[2]))
print(msg.get_type(), msg.plan_id, msg.dives, msg.mission_items, msg.length, msg.variance_before, msg.variance_after, msg.summary)
print(d.MAVLink_bathyplan_plan_decision_message(1, 191, msg.plan_id, d.BATHYPLAN_PLAN_APPROVE).pack(mav).hex())
"#;
    let text = run_python(script, &[&dir.path().display().to_string(), &hex]);
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "BATHYPLAN_PLAN_PROPOSAL 4242 1 4 100.0 250.0 90.5 plan 4242: 1 dives, 100 m"
    );
    let hex = lines.next().unwrap();
    let bytes: Vec<u8> = (0..hex.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&hex[i..i + 2], 16).unwrap())
        .collect();
    let mut dec = bathyplan::link::codec::FrameDecoder::new();
    dec.push(&bytes);
    let f = dec.next().expect("decision frame");
    let mut a = Approval::new(4242, p, std::time::Duration::from_secs(2), (1, 191));
    a.start(0);
    let input =
        bathyplan::link::machine::LinkInput::Message(f.system_id(), f.component_id(), &f.message);
    assert_eq!(a.handle(0, input).events, vec![Verdict::Approved]);
}

/// Without --depth or --altitude, `upload` flies the configured `link.depth_m` (or
/// `link.altitude_m` above the bed when set), as the saved mission shows.
#[test]
fn upload_takes_the_vertical_mode_from_the_config() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, _) = plan_file(dir.path());
    let wpl_rows = |config: Option<&str>| -> Vec<Vec<String>> {
        let wpl = dir.path().join("m.waypoints");
        let mut cmd = bathyplan();
        if let Some(text) = config {
            let cfg = dir.path().join("c.toml");
            std::fs::write(&cfg, text).unwrap();
            cmd.arg("--config").arg(cfg);
        }
        let out = cmd
            .args(["upload", "--dry-run", "--plan"])
            .arg(&plan_path)
            .args(["--origin", ORIGIN, "--save-wpl"])
            .arg(&wpl)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = std::fs::read_to_string(&wpl).unwrap();
        // Rows after the header and home; columns: seq current frame command … alt …
        text.lines()
            .skip(2)
            .map(|l| l.split('\t').map(str::to_string).collect())
            .collect()
    };
    let first_waypoint =
        |rows: &[Vec<String>]| (rows[0][2].clone(), rows[0][10].parse::<f64>().unwrap());
    assert_eq!(
        first_waypoint(&wpl_rows(Some("[link]\ndepth_m = 4.5\n"))),
        ("3".to_string(), -4.5)
    );
    // Terrain frame (10) with the altitude above the bed.
    assert_eq!(
        first_waypoint(&wpl_rows(Some("[link]\naltitude_m = 2.5\n"))),
        ("10".to_string(), 2.5)
    );
    assert_eq!(first_waypoint(&wpl_rows(None)).1, -2.0);
}

/// `--save-wpl` writes a file pymavlink's own waypoint loader (mavwp) reads back as the
/// planned items.
#[test]
fn saved_qgc_wpl_loads_in_pymavlink_mavwp() {
    let dir = tempfile::tempdir().unwrap();
    let (plan_path, plan) = plan_file(dir.path());
    let wpl = dir.path().join("mission.waypoints");
    let out = bathyplan()
        .args(["upload", "--dry-run", "--plan"])
        .arg(&plan_path)
        .args(["--origin", ORIGIN, "--depth", "3.5", "--save-wpl"])
        .arg(&wpl)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "mission built: 10 items, 3 dives (not uploaded)"
    );
    let text = run_python(
        "import sys\nfrom pymavlink import mavwp\nw = mavwp.MAVWPLoader()\nn = w.load(sys.argv[1])\n\
         for i in range(n):\n    p = w.wp(i)\n    print(p.seq, p.frame, p.command, round(p.x * 1e7), round(p.y * 1e7), p.z)",
        &[&wpl.display().to_string()],
    );
    let want = expected(&plan, Vertical::Depth(3.5), true);
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), want.len());
    let float_frame = |f: u64| match f {
        5 => 0,
        6 => 3,
        11 => 10,
        other => other,
    };
    for (r, w) in rows.iter().zip(&want) {
        let v: Vec<&str> = r.split(' ').collect();
        assert_eq!(v[0], w.seq.to_string(), "{r}");
        assert_eq!(v[1], float_frame(w.frame as u64).to_string(), "{r}");
        assert_eq!(v[2], (w.command as u32).to_string(), "{r}");
        assert_eq!(
            (v[3], v[4]),
            (w.x.to_string().as_str(), w.y.to_string().as_str()),
            "{r}"
        );
        assert_eq!(v[5].parse::<f32>().unwrap(), w.z, "{r}");
    }
}

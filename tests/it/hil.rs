//! Hardware in the loop over pseudo-terminals: `bathyplan sim` plays the vehicle, `bathyplan
//! upload` sends it a plan and starts it, `bathyplan monitor` sees the waypoints reached, and
//! the sonar and DVL bytes read off the ports decode cleanly.

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::thread::JoinHandle;

use bathyplan::stream::Decoder;

use crate::common::{bathyplan, run};

/// A running simulator, stopped (SIGTERM) when dropped.
struct SimProcess {
    child: Child,
    ports: [PathBuf; 3],
}

impl SimProcess {
    fn start(args: &[&str]) -> SimProcess {
        let mut child = bathyplan()
            .arg("sim")
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn bathyplan sim");
        // The simulator prints `sonar = PATH`, `dvl = PATH`, `autopilot = PATH` once the
        // ports exist.
        let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
        let mut get = |key: &str| -> PathBuf {
            let l = lines.next().expect("simulator printed its ports").unwrap();
            let (k, v) = l
                .split_once(" = ")
                .unwrap_or_else(|| panic!("odd line {l:?}"));
            assert_eq!(k, key);
            PathBuf::from(v)
        };
        let ports = [get("sonar"), get("dvl"), get("autopilot")];
        SimProcess { child, ports }
    }

    /// Send `signal` (if any), wait for the exit, then whether it succeeded and its stderr.
    fn end(mut self, signal: Option<i32>) -> (bool, String) {
        if let Some(sig) = signal {
            // SAFETY: plain kill(2) on our own child.
            unsafe {
                libc::kill(self.child.id() as i32, sig);
            }
        }
        let status = self.child.wait().unwrap();
        let mut err = String::new();
        self.child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        (status.success(), err)
    }

    /// SIGTERM, then the exit status and stderr.
    fn stop(self) -> (bool, String) {
        self.end(Some(libc::SIGTERM))
    }

    /// Wait for it to end by itself (`--duration`), then its status and stderr.
    fn stop_after_exit(self) -> (bool, String) {
        self.end(None)
    }
}

impl Drop for SimProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Read a port until the simulator goes away (the pty then reports EIO).
fn drain(path: &Path) -> JoinHandle<Vec<u8>> {
    let mut f = std::fs::File::open(path).expect("open pty");
    std::thread::spawn(move || {
        let mut all = Vec::new();
        let mut buf = [0u8; 8192];
        while let Ok(n) = f.read(&mut buf) {
            if n == 0 {
                break;
            }
            all.extend_from_slice(&buf[..n]);
        }
        all
    })
}

/// `bathyplan upload` of `plan` at 2 m depth with a home item, verified and started.
fn upload_verify_start(link: &str, plan: &Path) -> std::process::Output {
    let plan = plan.to_str().unwrap();
    run(&[
        "upload",
        "--link",
        link,
        "--plan",
        plan,
        "--origin",
        "45.5,-73.6",
        "--depth",
        "2",
        "--home-item",
        "--verify",
        "--start",
    ])
}

#[test]
fn upload_start_monitor_and_record_over_ptys() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let plan = dir.join("plan.json");
    // Along the paper site: across its ridge, past its valley.
    std::fs::write(&plan, r#"{"dives":[{"start":[10,25],"end":[90,25]}]}"#).unwrap();
    let scenario = dir.join("s.toml");
    std::fs::write(&scenario, "seed = 4\n[vehicle]\nstart = [0.0, 25.0]\n").unwrap();
    let ports_file = dir.join("ports.toml");
    let truth = dir.join("truth");
    let sim = SimProcess::start(&[
        "--scenario",
        scenario.to_str().unwrap(),
        "--speedup",
        "15",
        "--ports",
        ports_file.to_str().unwrap(),
        "--truth",
        truth.to_str().unwrap(),
        "--duration",
        "600",
    ]);
    let ports: toml::Table =
        toml::from_str(&std::fs::read_to_string(&ports_file).unwrap()).unwrap();
    assert_eq!(
        ports["autopilot"].as_str().unwrap(),
        sim.ports[2].to_str().unwrap()
    );
    let sonar = drain(&sim.ports[0]);
    let dvl = drain(&sim.ports[1]);
    let link = format!("serial:{}:115200", sim.ports[2].display());

    let up = upload_verify_start(&link, &plan);
    assert!(
        up.status.success(),
        "upload failed: {}{}",
        String::from_utf8_lossy(&up.stdout),
        String::from_utf8_lossy(&up.stderr)
    );
    // 10 m to the first waypoint (~0.4 s at 15×, time for monitor to connect), then 80 m at
    // 1.5 m/s plus diving and surfacing: ~70 s simulated, ~5 s at 15×. The monitor runs until
    // it has seen the last item reached and then the vehicle back at the surface (however
    // slow the machine), then gets SIGINT.
    let surfaced_after_the_mission = |t: &str| {
        t.split_once("ItemReached(3)").is_some_and(|(_, after)| {
            after.lines().any(|l| {
                l.split_whitespace()
                    .find_map(|f| f.strip_prefix("depth="))
                    .and_then(|d| d.parse::<f64>().ok())
                    .is_some_and(|d| d < 0.1)
            })
        })
    };
    let (text, seen, ok) = crate::common::run_until(
        bathyplan().args(["monitor", "--link", &link]),
        surfaced_after_the_mission,
    );
    assert!(ok && seen, "monitor saw: {text}");
    for seq in 1..=3 {
        assert!(
            text.contains(&format!("ItemReached({seq})")),
            "monitor saw: {text}"
        );
    }
    let (ok, err) = sim.stop();
    assert!(ok, "simulator did not stop cleanly: {err}");
    assert!(err.contains("missions accepted"), "{err}");

    let sonar = sonar.join().unwrap();
    let dvl = dvl.join().unwrap();
    let mut sd = bathyplan::sonar::s81::S81Decoder::s81();
    let pings = sd.decode_all(&sonar);
    let mut dd = bathyplan::nav::pd0::Pd0Decoder::pd0();
    let ens = dd.decode_all(&dvl);
    assert!(
        sd.drops().is_empty() && dd.drops().is_empty(),
        "{} / {}",
        sd.drops(),
        dd.drops()
    );
    // Every record from start to stop arrived: 10 pings and 5 ensembles per simulated second.
    let span = (pings.last().unwrap().t_us - pings[0].t_us) as f64 * 1e-6;
    assert_eq!(pings.len(), (span * 10.0).round() as usize + 1);
    assert!(
        ens.len().abs_diff(pings.len() / 2) <= 1,
        "{} vs {}",
        ens.len(),
        pings.len()
    );
    assert!(span > 60.0, "{span} s of sonar");
    // The vehicle dove to 2 m along the transect and came back up at its end.
    let traj = bathyplan::sim::truth::read_trajectory(&truth.join("trajectory.csv")).unwrap();
    let deep: Vec<_> = traj.iter().filter(|r| r.depth > 1.9).collect();
    assert!(deep.len() > 100, "{} rows at depth", deep.len());
    let off = deep
        .iter()
        .find(|r| (r.y - 25.0).abs() > 4.0 || r.x < 0.0 || r.x > 92.0);
    assert!(off.is_none(), "off the transect at depth: {off:?}");
    let last = traj.last().unwrap();
    assert!(last.depth < 0.2 && (last.x - 90.0).abs() < 3.0, "{last:?}");
    // What came off the ports reconstructs close to the true bed.
    std::fs::write(dir.join("sonar.81s"), &sonar).unwrap();
    std::fs::write(dir.join("dvl.pd0"), &dvl).unwrap();
    let points = dir.join("points.csv");
    let keep = std::env::var_os("BATHYPLAN_KEEP_HIL").map(std::path::PathBuf::from);
    if let Some(k) = &keep {
        let _ = std::fs::create_dir_all(k);
        for f in ["sonar.81s", "dvl.pd0"] {
            std::fs::copy(dir.join(f), k.join(f)).unwrap();
        }
        std::fs::copy(truth.join("trajectory.csv"), k.join("trajectory.csv")).unwrap();
        std::fs::copy(truth.join("bed.asc"), k.join("bed.asc")).unwrap();
    }
    crate::sim::recon(dir, &points);
    let e = crate::sim::SwathErrors::compute(
        &points,
        &bathyplan::lakebed::Lakebed::PaperSite,
        &truth.join("trajectory.csv"),
    );
    let (near, near_base, n_near) = e.rmse(0.0, 10.0);
    let (all, _, n_all) = e.rmse(0.0, 30.0);
    eprintln!(
        "HIL recon: RMSE within 10 m of the track {near:.2} m ({n_near} points; flat-at-nadir {near_base:.2}), whole swath {all:.2} m ({n_all})"
    );
    // Measured 0.68 m within 10 m and 2.02 m whole swath (after the albedo normalisation).
    assert!(n_near > 1500 && near < 0.9 && all < 2.4, "{near} {all}");
    assert!(
        near < near_base,
        "no better than a flat bed at the nadir depth"
    );
}

#[test]
fn a_bad_line_still_takes_the_mission_and_counts_what_it_broke() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let plan = dir.join("plan.json");
    std::fs::write(
        &plan,
        r#"{"dives":[{"start":[20,15],"end":[60,15]},{"start":[60,25],"end":[20,25]},{"start":[20,35],"end":[60,35]}]}"#,
    )
    .unwrap();
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios/faulty-link.toml");
    let sim = SimProcess::start(&[
        "--scenario",
        scenario.to_str().unwrap(),
        "--speedup",
        "5",
        "--duration",
        "600",
    ]);
    let link = format!("serial:{}:115200", sim.ports[2].display());
    let up = upload_verify_start(&link, &plan);
    let (ok, err) = sim.stop();
    assert!(
        up.status.success(),
        "upload over the bad line failed: {}{}\nsim: {err}",
        String::from_utf8_lossy(&up.stdout),
        String::from_utf8_lossy(&up.stderr)
    );
    assert!(ok, "{err}");
    // "... missions accepted ..., faults: A in / B out dropped, C corrupted; ..."
    let num_before = |tag: &str| -> u64 {
        let i = err
            .find(tag)
            .unwrap_or_else(|| panic!("no `{tag}` in {err}"));
        err[..i].split_whitespace().last().unwrap().parse().unwrap()
    };
    assert_eq!(num_before(" missions accepted"), 1, "{err}");
    let faults = num_before(" in /") + num_before(" out dropped") + num_before(" corrupted");
    assert!(faults > 0, "{err}");
}

#[test]
fn the_ports_carry_exactly_the_bytes_of_an_offline_recording() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let plan = dir.join("plan.json");
    std::fs::write(&plan, r#"{"dives":[{"start":[10,25],"end":[90,25]}]}"#).unwrap();
    let p = plan.to_str().unwrap();
    let sim = SimProcess::start(&[
        "--plan",
        p,
        "--speedup",
        "20",
        "--duration",
        "20",
        "--seed",
        "9",
    ]);
    let sonar = drain(&sim.ports[0]);
    let dvl = drain(&sim.ports[1]);
    let (ok, err) = sim.stop_after_exit();
    assert!(ok, "simulator failed: {err}");
    let (sonar, dvl) = (sonar.join().unwrap(), dvl.join().unwrap());
    let rec = dir.join("rec");
    let out = run(&[
        "sim",
        "--record",
        rec.to_str().unwrap(),
        "--plan",
        p,
        "--duration",
        "20",
        "--seed",
        "9",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(sonar.len(), 200 * 640);
    assert!(
        sonar == std::fs::read(rec.join("sonar.81s")).unwrap(),
        "sonar bytes differ"
    );
    assert!(
        dvl == std::fs::read(rec.join("dvl.pd0")).unwrap(),
        "DVL bytes differ"
    );
}

#[test]
fn ports_nobody_reads_drop_whole_records_and_never_stall_the_run() {
    // 60 s of sonar at 10 pings/s is 384 kB: more than a port's queue and the pty hold.
    let sim = SimProcess::start(&["--speedup", "30", "--duration", "60"]);
    let t0 = std::time::Instant::now();
    let (ok, err) = sim.stop_after_exit();
    assert!(ok, "{err}");
    // Paced at 30×: about 2 s, whoever reads; a blocked write would hang it for good, so a
    // wide bound proves it.
    assert!(t0.elapsed().as_secs_f64() < 60.0, "{:?}", t0.elapsed());
    let dropped: u64 = err
        .split("records dropped (port not read) sonar ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no drop count in {err}"));
    assert!(dropped > 100, "{err}");
    assert!(err.contains("simulated 60.0 s"), "{err}");
}

#[test]
fn pymavlink_as_the_ground_station_uploads_reads_back_and_sees_progress() {
    let sim = SimProcess::start(&["--speedup", "10", "--duration", "900"]);
    let script = include_str!("sim_pymavlink.py");
    let out = crate::common::run_python(script, &[sim.ports[2].to_str().unwrap(), "45.5", "-73.6"]);
    let (ok, err) = sim.stop();
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    // MAV_TYPE_SUBMARINE, MAV_AUTOPILOT_ARDUPILOTMEGA; MAV_MISSION_ACCEPTED; MAV_RESULT_ACCEPTED.
    assert_eq!(
        (v["type"].as_u64(), v["autopilot"].as_u64()),
        (Some(12), Some(3)),
        "{v}"
    );
    assert_eq!(v["ack"].as_u64(), Some(0), "{v}");
    assert_eq!(v["readback_ok"], true, "{v}");
    assert_eq!(v["start_result"].as_u64(), Some(0), "{v}");
    assert_eq!(v["reached"], serde_json::json!([1, 2, 3]), "{v}");
    assert!((v["max_depth"].as_f64().unwrap() - 2.0).abs() < 0.05, "{v}");
    assert_eq!(v["fixes_submerged"].as_u64(), Some(0), "{v}");
}

#[test]
fn sigint_ends_a_run_cleanly_with_its_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let truth = tmp.path().join("truth");
    let sim = SimProcess::start(&["--speedup", "5", "--truth", truth.to_str().unwrap()]);
    let (ok, err) = sim.end(Some(libc::SIGINT));
    assert!(ok, "{err}");
    assert!(err.contains("simulated "), "{err}");
    // The truth files are complete CSV up to the stop.
    bathyplan::sim::truth::read_trajectory(&truth.join("trajectory.csv")).unwrap();
    bathyplan::grid::AscGrid::read(&truth.join("bed.asc")).unwrap();
}

/// The simulator's ArduSub behaviour (`autopilot.behaviour = "ardusub"`), as the real one
/// was found to act (issue 14): while it boots an upload is refused NO_SPACE (retried), a
/// start without arming is refused with its STATUSTEXT (exit 7); with `link.arm` the upload
/// waits for STANDBY, arms and retries the start until the autopilot has a position. The
/// surface point (at -link.surface_depth_m, never z = 0, which ArduSub would read as "keep
/// the depth") brings the vehicle up, and `monitor` reports the dive finished only at the
/// surface, with the GPS fix as witness.
#[test]
fn both_autopilot_behaviours_are_armed_started_and_seen_surfacing() {
    for behaviour in ["generic", "ardusub"] {
        fly_and_surface(behaviour);
    }
}

fn fly_and_surface(behaviour: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let plan = dir.join("plan.json");
    std::fs::write(&plan, r#"{"dives":[{"start":[10,25],"end":[50,25]}]}"#).unwrap();
    let scenario = dir.join("s.toml");
    std::fs::write(
        &scenario,
        format!(
            "seed = 5\n[vehicle]\nstart = [0.0, 25.0]\n[autopilot]\nbehaviour = \"{behaviour}\"\n\
             boot_time = 5.0\nposition_after = 40.0\nlegacy_requests = {}\n",
            behaviour == "ardusub"
        ),
    )
    .unwrap();
    let sim = SimProcess::start(&[
        "--scenario",
        scenario.to_str().unwrap(),
        "--speedup",
        "15",
        "--duration",
        "900",
    ]);
    let _sonar = drain(&sim.ports[0]);
    let _dvl = drain(&sim.ports[1]);
    let link = format!("serial:{}:115200", sim.ports[2].display());
    let plan_s = plan.to_str().unwrap();
    let upload = |config: &Path| {
        run(&[
            "--config",
            config.to_str().unwrap(),
            "upload",
            "--link",
            &link,
            "--plan",
            plan_s,
            "--origin",
            "45.5,-73.6",
            "--depth",
            "2",
            "--home-item",
            "--verify",
            "--start",
        ])
    };
    let plain = dir.join("plain.toml");
    std::fs::write(&plain, "[link]\nboot_wait_s = 30.0\n").unwrap();
    let t0 = std::time::Instant::now();
    let up = upload(&plain);
    let err = String::from_utf8_lossy(&up.stderr);
    if behaviour == "ardusub" {
        // Started by hand it stays disarmed: refused, with the autopilot's reason.
        assert_eq!(up.status.code(), Some(7), "{err}");
        assert!(err.contains("not armed"), "{err}");
    } else {
        assert!(up.status.success(), "{err}");
    }
    let plain_s = t0.elapsed().as_secs_f64();
    let arm = dir.join("arm.toml");
    std::fs::write(&arm, "[link]\narm = true\nboot_wait_s = 60.0\n").unwrap();
    let t0 = std::time::Instant::now();
    let up = upload(&arm);
    let arm_s = t0.elapsed().as_secs_f64();
    let out = String::from_utf8_lossy(&up.stdout);
    assert!(
        up.status.success(),
        "{out}{}",
        String::from_utf8_lossy(&up.stderr)
    );
    assert!(out.contains("verified, started"), "{out}");
    let (text, seen, ok) = crate::common::run_until(
        bathyplan().args(["monitor", "--link", &link, "--plan", plan_s]),
        |t| t.contains("event: surfaced, dive 1 finished"),
    );
    assert!(ok && seen, "monitor saw: {text}");
    let (before, after) = text.split_once("event: surfaced, dive 1 finished").unwrap();
    assert!(before.contains("ItemReached(3)"), "{text}");
    assert!(before.contains("mode AUTO"), "{text}");
    // Reported with the depth at the surface and the fix that witnessed it.
    let line = after.lines().next().unwrap();
    let depth: f64 = line
        .split("depth ")
        .nth(1)
        .and_then(|r| r.split(' ').next())
        .and_then(|d| d.parse().ok())
        .unwrap_or_else(|| panic!("{line}"));
    assert!(depth < 0.3, "{line}");
    assert!(line.contains("GPS fix"), "{line}");
    eprintln!(
        "HIL {behaviour}: upload without arming {plain_s:.1} s, with link.arm {arm_s:.1} s; {line}"
    );
    let (ok, err) = sim.stop();
    assert!(ok, "simulator did not stop cleanly: {err}");
}

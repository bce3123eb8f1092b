//! The onboard daemon end to end, hardware in the loop: `bathyplan sim` plays the vehicle on
//! pseudo-terminals and `bathyplan run --exit-when-done` flies an adaptive survey against it.

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Instant;

use bathyplan::grid::{AscGrid, GridMap};

use crate::common::{bathyplan, LIVENESS};

/// A simulator with its ports file written; SIGTERM (then kill) when dropped.
pub(crate) struct Sim {
    child: Child,
    pub(crate) ports: PathBuf,
    pub(crate) truth: PathBuf,
}

impl Sim {
    pub(crate) fn start(dir: &Path, scenario: &str, extra: &[&str]) -> Sim {
        let ports = dir.join("ports.toml");
        let truth = dir.join("truth");
        let scenario = if Path::new(scenario).is_absolute() {
            PathBuf::from(scenario)
        } else {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("config/scenarios")
                .join(scenario)
        };
        let mut child = bathyplan()
            .args(["sim", "--scenario"])
            .arg(&scenario)
            .args(["--speedup", "40", "--ports"])
            .arg(&ports)
            .arg("--truth")
            .arg(&truth)
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("spawn bathyplan sim");
        // The ports file exists once the simulator printed its three ports.
        let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
        for _ in 0..3 {
            lines.next().expect("simulator printed its ports").unwrap();
        }
        std::thread::spawn(move || for _ in lines {});
        assert!(ports.exists());
        Sim {
            child,
            ports,
            truth,
        }
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        // SAFETY: plain kill(2) on our own child.
        unsafe {
            libc::kill(self.child.id() as i32, libc::SIGTERM);
        }
        let _ = self.child.wait();
    }
}

/// Run `cmd` to its end within [`LIVENESS`] (killed after): exit success, stdout, stderr.
pub(crate) fn run_bounded(cmd: &mut Command) -> (bool, String, String) {
    let mut child = cmd
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let o = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = out.read_to_string(&mut s);
        s
    });
    let e = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    });
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if t0.elapsed() > LIVENESS {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let (o, mut e) = (o.join().unwrap(), e.join().unwrap());
    // Say why it failed when the process itself said nothing.
    match status {
        None => e.push_str(&format!(
            "\n(killed: still running after {} s)",
            LIVENESS.as_secs()
        )),
        Some(s) if !s.success() => e.push_str(&format!("\n(exit status: {s})")),
        Some(_) => {}
    }
    (status.is_some_and(|s| s.success()), o, e)
}

pub(crate) fn config(
    dir: &Path,
    policy: &str,
    budget: usize,
    initial: usize,
    extra: &str,
) -> PathBuf {
    let p = dir.join("bathyplan.toml");
    std::fs::write(
        &p,
        format!(
            "[mission]\nbounds = [0.0, 0.0, 100.0, 50.0]\nbudget = {budget}\ninitial_dives = {initial}\n\
             [policy]\nkind = \"{policy}\"\ncycles = 1\n\
             [plan]\ndive_length = 80.0\n\
             [link]\nheartbeat_wait_s = 30.0\n{extra}"
        ),
    )
    .unwrap();
    p
}

/// RMSE of the map against the simulator's bed, and of the flat guess (the mean depth).
pub(crate) fn rmse_against_truth(map: &GridMap, bed: &AscGrid) -> (f64, f64) {
    let mut pairs = vec![];
    for k in 0..map.grid.len() {
        let (x, y) = map.grid.centre_of(k);
        if let Some((i, j)) = bed.grid.cell_of(x, y) {
            if let Some(z) = bed.values[bed.grid.index(i, j)] {
                pairs.push((map.depth[k], z));
            }
        }
    }
    let n = pairs.len() as f64;
    let mean = pairs.iter().map(|p| p.1).sum::<f64>() / n;
    let rmse = (pairs.iter().map(|(m, z)| (m - z).powi(2)).sum::<f64>() / n).sqrt();
    let flat = (pairs.iter().map(|(_, z)| (mean - z).powi(2)).sum::<f64>() / n).sqrt();
    (rmse, flat)
}

pub(crate) struct Flown {
    pub(crate) mission: serde_json::Value,
    decisions: Vec<serde_json::Value>,
    pub(crate) rmse: f64,
    pub(crate) flat: f64,
    pub(crate) stderr: String,
}

fn fly(scenario: &str, policy: &str, budget: usize, initial: usize, sim_extra: &[&str]) -> Flown {
    let tmp = tempfile::tempdir().unwrap();
    fly_in(tmp.path(), scenario, policy, budget, initial, sim_extra, "")
}

pub(crate) fn fly_in(
    dir: &Path,
    scenario: &str,
    policy: &str,
    budget: usize,
    initial: usize,
    sim_extra: &[&str],
    cfg_extra: &str,
) -> Flown {
    let sim = Sim::start(dir, scenario, sim_extra);
    let cfg = config(dir, policy, budget, initial, cfg_extra);
    let state = dir.join("state");
    let (ok, out, err) = run_bounded(
        bathyplan()
            .arg("--config")
            .arg(&cfg)
            .args(["-v", "run", "--ports"])
            .arg(&sim.ports)
            .arg("--state")
            .arg(&state)
            .args(["--origin", "45.5,-73.6", "--exit-when-done"]),
    );
    assert!(ok, "run failed:\n{out}\n{err}");
    let mission: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(state.join("mission.json")).unwrap())
            .unwrap();
    let decisions: Vec<serde_json::Value> = std::fs::read_to_string(state.join("decisions.jsonl"))
        .unwrap_or_default()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let map = GridMap::read_csv(&state.join("map.csv")).unwrap();
    assert!(state.join("map_depth.asc").exists() && state.join("map_variance.asc").exists());
    let status: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(state.join("status.json")).unwrap()).unwrap();
    assert!(status["phase"].is_string(), "{status}");
    // Every byte read from the sensor ports was journaled before decoding; so were the
    // decisions and the mission report.
    let journal = bathyplan::journal::read(&state.join("journal")).unwrap();
    let (mut sonar_bytes, mut dvl_bytes) = (0usize, 0usize);
    let mut kinds = std::collections::BTreeMap::<String, usize>::new();
    for r in journal.records() {
        match r.unwrap() {
            bathyplan::journal::Record::Bytes(b) => match b.port {
                bathyplan::journal::Port::Sonar => sonar_bytes += b.bytes.len(),
                bathyplan::journal::Port::Dvl => dvl_bytes += b.bytes.len(),
                bathyplan::journal::Port::Autopilot => {}
            },
            bathyplan::journal::Record::Event(e) => *kinds.entry(e.kind).or_default() += 1,
        }
    }
    assert!(
        sonar_bytes > 100_000 && dvl_bytes > 10_000,
        "{sonar_bytes} {dvl_bytes}"
    );
    assert_eq!(kinds.get("decision").copied().unwrap_or(0), decisions.len());
    assert_eq!(kinds.get("mission"), Some(&1), "{kinds:?}");
    let bed = AscGrid::read(&sim.truth.join("bed.asc")).unwrap();
    let (rmse, flat) = rmse_against_truth(&map, &bed);
    drop(sim);
    Flown {
        mission,
        decisions,
        rmse,
        flat,
        stderr: err,
    }
}

pub(crate) fn dives(m: &serde_json::Value) -> Vec<(String, [f64; 4])> {
    m["dives"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| {
            let c = |k: &str, i: usize| d[k][i].as_f64().unwrap();
            (
                d["source"].as_str().unwrap().to_string(),
                [c("start", 0), c("start", 1), c("end", 0), c("end", 1)],
            )
        })
        .collect()
}

#[test]
fn daemon_flies_each_policy_to_the_budget_against_the_simulator() {
    for (policy, decisions) in [
        ("replan", 2),
        ("preplanned", 1),
        ("selective", 2),
        ("cycles", 2),
    ] {
        let f = fly("paper-site.toml", policy, 4, 2, &[]);
        let m = &f.mission;
        assert_eq!(m["status"], "completed", "{policy}: {m}\n{}", f.stderr);
        let d = dives(m);
        assert_eq!(d.len(), 4, "{policy}: budget flown");
        assert!(d[..2].iter().all(|x| x.0 == "initial"));
        assert!(d[2..].iter().all(|x| x.0 == "planned"), "{policy}: {d:?}");
        // The planned dives are not the initial survey's lines.
        for p in &d[2..] {
            for i in &d[..2] {
                assert!(p.1 != i.1, "{policy}: planned dive repeats an initial one");
            }
        }
        assert_eq!(f.decisions.len(), decisions, "{policy}: {:?}", f.decisions);
        for line in &f.decisions {
            assert_eq!(line["policy"], policy);
            assert!(line["decision"] == "keep" || line["decision"] == "replan");
            assert!(!line["reason"].as_str().unwrap().is_empty());
            assert!(line["total_variance"].as_f64().unwrap() > 0.0);
        }
        let tv = m["final_total_variance"].as_f64().unwrap();
        println!(
            "policy {policy}: final total variance {tv:.1}, map RMSE {:.2} m against the true bed (flat guess {:.2} m), {:.1} s wall, {:.1} s CPU",
            f.rmse,
            f.flat,
            m["wall_s"].as_f64().unwrap(),
            m["cpu_s"].as_f64().unwrap()
        );
        assert!(
            f.rmse.is_finite() && f.rmse < 3.0,
            "{policy}: RMSE {}",
            f.rmse
        );
    }
}

/// Bad configuration or an unreachable port at start: one line naming the key or path,
/// exit 2, and nothing written to the state directory.
#[test]
fn run_refuses_bad_setups_with_one_line_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let ports = dir.join("ports.toml");
    std::fs::write(
        &ports,
        "sonar = \"/nonexistent/sonar\"\ndvl = \"/nonexistent/dvl\"\nautopilot = \"/nonexistent/ap\"\n",
    )
    .unwrap();
    let bad_ports = dir.join("bad-ports.toml");
    std::fs::write(&bad_ports, "sonar = [1,\n").unwrap();
    let cases: [(&str, &[&str], &str); 6] = [
        ("[mission]\nbudget = 0\n", &[], "mission.budget"),
        ("[policy]\nkindd = \"replan\"\n", &[], "kindd"),
        ("[policy]\nkind = \"sometimes\"\n", &[], "sometimes"),
        ("", &["--no-origin"], "mission.origin"),
        ("", &["--ports-file"], "/nonexistent/sonar"),
        ("", &["--bad-ports"], "bad-ports.toml"),
    ];
    for (k, (toml, flags, expect)) in cases.iter().enumerate() {
        let cfg = dir.join(format!("c{k}.toml"));
        std::fs::write(&cfg, toml).unwrap();
        let state = dir.join(format!("state{k}"));
        let mut cmd = bathyplan();
        cmd.arg("--config")
            .arg(&cfg)
            .arg("run")
            .arg("--state")
            .arg(&state);
        if !flags.contains(&"--no-origin") {
            cmd.args(["--origin", "45.5,-73.6"]);
        }
        if flags.contains(&"--ports-file") {
            cmd.arg("--ports").arg(&ports);
        }
        if flags.contains(&"--bad-ports") {
            cmd.arg("--ports").arg(&bad_ports);
        }
        let out = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "case {k}: {err}");
        assert!(err.contains(expect), "case {k}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "case {k}: one line: {err}");
        assert!(!state.exists(), "case {k}: the state directory was created");
    }
}

/// Faults: dropped and corrupted MAVLink frames both ways, corrupted sonar and DVL records,
/// delayed replies, and the autopilot rebooting mid-dive (silent, then back without a
/// mission): the daemon counts the drops, uploads what is left again and completes.
#[test]
fn daemon_completes_through_a_faulty_link_and_an_autopilot_reboot() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("config/scenarios/faulty-link.toml");
    let mut text = std::fs::read_to_string(base).unwrap();
    text = text.replace(
        "[faults]",
        "[faults]\nreboot_at = 120.0\nreboot_downtime = 30.0",
    );
    let scenario = dir.join("faulty-reboot.toml");
    std::fs::write(&scenario, text).unwrap();
    let f = fly_in(dir, scenario.to_str().unwrap(), "replan", 3, 1, &[], "");
    assert_eq!(
        f.mission["status"], "completed",
        "{}\n{}",
        f.mission, f.stderr
    );
    assert_eq!(dives(&f.mission).len(), 3);
    // Where the reboot lands depends on the pacing: mid-dive, the rest of the batch is
    // uploaded again; at the surface, the next upload simply goes to the rebooted autopilot.
    let reupload = f.stderr.contains("autopilot lost the mission");
    println!(
        "faulty link + reboot: {} uploads (re-upload after the reboot: {reupload}), map RMSE {:.2} m (flat {:.2} m)",
        f.mission["uploads"], f.rmse, f.flat
    );
}

/// systemd's notify protocol against a fake `NOTIFY_SOCKET`: `EXTEND_TIMEOUT_USEC` while the
/// journal is recovered, then `READY=1`, `STATUS=` lines and `WATCHDOG=1` every second — and
/// no `WATCHDOG=1` while the worker is busy with one job longer than `mission.worker_stuck_s`
/// (here learning on 3,000 points against a 1 s limit), so a stuck worker would get the service
/// restarted.
#[test]
fn watchdog_pings_stop_while_the_worker_is_stuck() {
    use std::os::unix::net::UnixDatagram;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let sock_path = dir.join("notify.sock");
    let sock = UnixDatagram::bind(&sock_path).unwrap();
    let sim = Sim::start(dir, "paper-site.toml", &[]);
    let cfg = dir.join("notify.toml");
    std::fs::write(
        &cfg,
        "[mission]\nbounds = [0.0, 0.0, 100.0, 50.0]\nbudget = 3\ninitial_dives = 2\n\
         learn_points = 3000\nworker_stuck_s = 1.0\n\
         [policy]\nkind = \"replan\"\n[plan]\ndive_length = 80.0\n[map]\nlearn_points = 3000\n\
         [link]\nheartbeat_wait_s = 30.0\n",
    )
    .unwrap();
    let reader = std::thread::spawn(move || {
        let mut got = vec![];
        let mut buf = [0u8; 512];
        sock.set_read_timeout(Some(std::time::Duration::from_secs(60)))
            .unwrap();
        while let Ok(n) = sock.recv(&mut buf) {
            let msg = String::from_utf8_lossy(&buf[..n]).to_string();
            let end = msg == "STOPPING=1";
            got.push((Instant::now(), msg));
            if end {
                break;
            }
        }
        got
    });
    let (ok, _, err) = run_bounded(
        bathyplan()
            .env("NOTIFY_SOCKET", &sock_path)
            .env("WATCHDOG_USEC", "3000000")
            .arg("--config")
            .arg(&cfg)
            .args(["-v", "run", "--ports"])
            .arg(&sim.ports)
            .arg("--state")
            .arg(dir.join("state"))
            .args(["--origin", "45.5,-73.6", "--exit-when-done"]),
    );
    assert!(ok, "{err}");
    drop(sim);
    let got = reader.join().unwrap();
    let pos = |p: &str| got.iter().position(|(_, m)| m.starts_with(p));
    let ready = pos("READY=1").expect("READY=1 sent");
    let extend = pos("EXTEND_TIMEOUT_USEC=").expect("EXTEND_TIMEOUT_USEC sent");
    assert!(extend < ready, "extend the start timeout before READY");
    assert!(pos("WATCHDOG=1").is_some_and(|w| w > ready), "{got:?}");
    assert!(pos("STATUS=").is_some());
    let pings: Vec<Instant> = got
        .iter()
        .filter(|(_, m)| m == "WATCHDOG=1")
        .map(|(t, _)| *t)
        .collect();
    let gaps: Vec<f64> = pings
        .windows(2)
        .map(|w| (w[1] - w[0]).as_secs_f64())
        .collect();
    let longest = gaps.iter().cloned().fold(0.0, f64::max);
    let typical = {
        let mut g = gaps.clone();
        g.sort_by(f64::total_cmp);
        g[g.len() / 2]
    };
    println!(
        "watchdog: {} pings, typical gap {typical:.2} s, longest {longest:.2} s (learning on 3,000 points)",
        pings.len()
    );
    assert!(err.contains("the worker thread is stuck"), "{err}");
    assert!((0.8..1.3).contains(&typical), "{gaps:?}");
    assert!(
        longest >= 2.5,
        "pings went on while the worker was stuck: {gaps:?}"
    );
}

/// The autopilot goes silent for 30 s (wall clock: 1,200 s simulated at the sim's 40×) early
/// in the first batch and comes back still holding our mission, its dives flown meanwhile
/// unheard: the daemon notices the loss, reads the mission back when it returns, keeps it
/// (no re-upload), counts the dives and completes.
#[test]
fn daemon_rides_out_a_30_s_silent_autopilot() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let scenario = dir.join("silent.toml");
    std::fs::write(
        &scenario,
        "seed = 5\n[lakebed]\nname = \"paper-site\"\n[faults]\nsilence_at = 40.0\nsilence_for = 1200.0\n",
    )
    .unwrap();
    let f = fly_in(dir, scenario.to_str().unwrap(), "replan", 3, 2, &[], "");
    assert_eq!(
        f.mission["status"], "completed",
        "{}\n{}",
        f.mission, f.stderr
    );
    assert_eq!(dives(&f.mission).len(), 3);
    assert!(f.stderr.contains("autopilot lost"), "{}", f.stderr);
    assert!(
        !f.stderr.contains("autopilot lost the mission"),
        "{}",
        f.stderr
    );
    // Two batches (the initial survey, then one planned dive): nothing uploaded twice.
    assert_eq!(f.mission["uploads"], 2, "{}", f.mission);
    println!(
        "30 s silent autopilot: completed, {} uploads, map RMSE {:.2} m (flat {:.2} m)",
        f.mission["uploads"], f.rmse, f.flat
    );
}

/// An autopilot whose `MISSION_ITEM_REACHED` never arrives (the lossy link's worst case):
/// the end of every dive is told from `MISSION_CURRENT` — mid-batch by the current item
/// moving on, the batch's last by "complete" plus the depth rule — and the mission completes
/// with every dive counted once.
#[test]
fn daemon_counts_dives_whose_item_reached_was_lost() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let scenario = dir.join("no-reached.toml");
    std::fs::write(
        &scenario,
        "seed = 3\n[lakebed]\nname = \"paper-site\"\n[faults]\nlose_item_reached = true\n",
    )
    .unwrap();
    let f = fly_in(dir, scenario.to_str().unwrap(), "preplanned", 3, 2, &[], "");
    assert_eq!(
        f.mission["status"], "completed",
        "{}\n{}",
        f.mission, f.stderr
    );
    let flown = dives(&f.mission);
    assert_eq!(flown.len(), 3);
    assert_eq!(flown[0].0, "initial");
    assert_eq!(flown[2].0, "planned");
    let counted = f.stderr.matches("counted from the current item").count();
    let complete = f
        .stderr
        .matches("mission complete without its last item reached")
        .count();
    println!("no ITEM_REACHED: {counted} dive(s) counted from the current item, {complete} from \"complete\"");
    assert!(
        counted >= 1 && complete >= 2,
        "{counted} {complete}\n{}",
        f.stderr
    );
}

/// The ArduSub-like autopilot (NO_SPACE while booting, start only when armed and after a
/// position, z = 0 keeps the altitude) with `link.arm`, over a gridded `.asc` bed.
#[test]
fn daemon_flies_an_ardusub_like_autopilot_over_a_gridded_bed() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // A gridded bed of our own: a tilted plane with a seeded bumpy relief, 6–12 m deep.
    let grid = bathyplan::grid::Grid::new(0.0, 0.0, 100.0, 50.0, 1.0).unwrap();
    let values = (0..grid.len())
        .map(|k| {
            let (x, y) = grid.centre_of(k);
            Some(
                8.0 + 0.03 * x
                    + 0.8 * (x / 13.0).sin() * (y / 9.0).cos()
                    + 0.5 * ((x + 2.0 * y) / 21.0).sin(),
            )
        })
        .collect();
    let bed = dir.join("bed.asc");
    AscGrid { grid, values }.write(&bed).unwrap();
    let f = fly_in(
        dir,
        "ardusub.toml",
        "selective",
        3,
        2,
        &["--lakebed", bed.to_str().unwrap()],
        "arm = true\nautopilot = \"ardusub\"\n",
    );
    assert_eq!(
        f.mission["status"], "completed",
        "{}\n{}",
        f.mission, f.stderr
    );
    assert_eq!(dives(&f.mission).len(), 3);
    println!(
        "ardusub over a gridded bed: map RMSE {:.2} m against the true bed (flat guess {:.2} m), latency {:?} s",
        f.rmse, f.flat, f.mission["surfacing_to_accepted_s"]
    );
    assert!(f.rmse.is_finite() && f.rmse < 3.0, "RMSE {}", f.rmse);
}

/// The systemd unit passes `systemd-analyze verify` and rates ≤ 1.0 ("SAFE") offline.
#[test]
fn the_systemd_unit_verifies_and_is_rated_safe() {
    if Command::new("systemd-analyze")
        .arg("--version")
        .output()
        .is_err()
    {
        println!("skipped: systemd-analyze is not installed");
        return;
    }
    let out = Command::new(Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/check_systemd.sh"))
        .arg(env!("CARGO_BIN_EXE_bathyplan"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    println!("{text}");
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(text.contains("Overall exposure level"));
}

/// Operator approval end to end: with `link.require_approval` every fresh plan is proposed
/// over the link (BATHYPLAN_PLAN_PROPOSAL) and flown only once a ground station approves it
/// (the simulator's `[operator]`, system 255, answering after 5 simulated seconds). A station
/// that approves: the mission completes, one approval per plan flown. One that turns the first
/// plan down: with nothing kept to fly instead, the mission ends there and says why.
#[test]
fn daemon_flies_only_plans_the_operator_approves() {
    let tmp = tempfile::tempdir().unwrap();
    let scenario = |dir: &Path, answer: &str| {
        let p = dir.join("operator.toml");
        std::fs::write(
            &p,
            format!("seed = 4\n[lakebed]\nname = \"paper-site\"\n[operator]\nanswer = \"{answer}\"\ndelay_s = 5.0\n"),
        )
        .unwrap();
        p
    };
    let approve = tmp.path().join("approve");
    std::fs::create_dir(&approve).unwrap();
    let s = scenario(&approve, "approve");
    let f = fly_in(
        &approve,
        s.to_str().unwrap(),
        "replan",
        4,
        2,
        &[],
        "require_approval = true\n",
    );
    assert_eq!(
        f.mission["status"], "completed",
        "{}\n{}",
        f.mission, f.stderr
    );
    assert_eq!(dives(&f.mission).len(), 4);
    let proposed = f
        .stderr
        .matches("plan proposed; waiting for the operator")
        .count();
    let approved = f.stderr.matches("operator approved the plan").count();
    let replans = f
        .decisions
        .iter()
        .filter(|d| d["decision"] == "replan")
        .count();
    assert!(
        proposed >= 1 && proposed == replans,
        "{proposed} proposals, {replans} re-plans\n{}",
        f.stderr
    );
    assert_eq!(approved, proposed, "{}", f.stderr);
    let reject = tmp.path().join("reject");
    std::fs::create_dir(&reject).unwrap();
    let s = scenario(&reject, "reject-first");
    let g = fly_in(
        &reject,
        s.to_str().unwrap(),
        "replan",
        4,
        2,
        &[],
        "require_approval = true\n",
    );
    let status = g.mission["status"].as_str().unwrap();
    assert!(
        status.contains("the operator rejected plan 1"),
        "{}\n{}",
        g.mission,
        g.stderr
    );
    assert_eq!(dives(&g.mission).len(), 2, "{}", g.mission);
    assert_eq!(g.mission["uploads"], 1, "{}", g.mission);
    println!(
        "approval: {proposed} plans proposed and approved, mission completed (RMSE {:.2} m, flat {:.2} m); \
         first plan rejected: mission ended after {} dives: {status}",
        f.rmse, f.flat, dives(&g.mission).len()
    );
}

//! Crash recovery, hardware in the loop: `kill -9` of `bathyplan run` at seeded moments of a
//! mission against `bathyplan sim` (mid-upload, diving, at the surfacing, while planning,
//! while writing a snapshot), then a restart on the same state directory, which must carry
//! the mission to completion from its journal.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::Stdio;

use bathyplan::formats::{DvlFormat, SonarFormat};
use bathyplan::grid::{AscGrid, GridMap};
use bathyplan::journal::{self, Port, Record};
use bathyplan::stream::Decoder;
use rand::{Rng, SeedableRng};

use crate::common::bathyplan;
use crate::daemon::{config, dives, fly_in, rmse_against_truth, run_bounded, Sim};

/// Pings and DVL records in the journal before its last restart, decoded as recovery must:
/// each run's bytes a stream of their own.
fn records_before_last_restart(dir: &Path) -> (u64, u64, usize) {
    let j = journal::read(dir).unwrap();
    let all: Vec<Record> = j.records().map(|r| r.unwrap()).collect();
    let Some(last) = all
        .iter()
        .rposition(|r| matches!(r, Record::Event(e) if e.kind == "recovered"))
    else {
        return (0, 0, 0);
    };
    let (mut pings, mut dvl, mut runs) = (0, 0, 1);
    let mut s = SonarFormat::S81.decoder();
    let mut d = DvlFormat::Pd0.decoder();
    for r in &all[..last] {
        match r {
            Record::Bytes(b) if b.port == Port::Sonar => s.push(&b.bytes),
            Record::Bytes(b) if b.port == Port::Dvl => d.push(&b.bytes),
            Record::Event(e) if e.kind == "recovered" => {
                s.finish();
                d.finish();
                while s.next_record().is_some() {
                    pings += 1;
                }
                while d.next_record().is_some() {
                    dvl += 1;
                }
                s = SonarFormat::S81.decoder();
                d = DvlFormat::Pd0.decoder();
                runs += 1;
            }
            _ => {}
        }
        while s.next_record().is_some() {
            pings += 1;
        }
        while d.next_record().is_some() {
            dvl += 1;
        }
    }
    s.finish();
    d.finish();
    pings += std::iter::from_fn(|| s.next_record()).count() as u64;
    dvl += std::iter::from_fn(|| d.next_record()).count() as u64;
    (pings, dvl, runs)
}

/// The outputs of a run and of its replay are the same: `map.csv` and every plan byte for
/// byte, the decisions one for one but for the timings (wall clock) and the fields only one
/// side writes.
fn assert_same_outputs(a: &Path, b: &Path) {
    let read = |p: &Path| std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    assert!(
        read(&a.join("map.csv")) == read(&b.join("map.csv")),
        "map.csv of {} and {}",
        a.display(),
        b.display()
    );
    let plans = |d: &Path| {
        let mut v: Vec<_> = std::fs::read_dir(d.join("plans"))
            .map(|r| r.map(|e| e.unwrap().file_name()).collect())
            .unwrap_or_default();
        v.sort();
        v
    };
    assert_eq!(
        plans(a),
        plans(b),
        "plans of {} and {}",
        a.display(),
        b.display()
    );
    for f in plans(a) {
        let (x, y) = (
            read(&a.join("plans").join(&f)),
            read(&b.join("plans").join(&f)),
        );
        assert!(x == y, "plans/{f:?} of {} and {}", a.display(), b.display());
    }
    // A live run's decisions as its journal holds them: a decision taken within the last group
    // commit before a kill is in `decisions.jsonl` but not in the journal (README's loss
    // window), and is taken again after the restart.
    let lines = |d: &Path| -> Vec<serde_json::Value> {
        let texts: Vec<String> = if d.join("journal").exists() {
            journal::read(&d.join("journal"))
                .unwrap()
                .events_of("decision")
                .map(|e| e.unwrap().json)
                .collect()
        } else {
            std::fs::read_to_string(d.join("decisions.jsonl"))
                .unwrap_or_default()
                .lines()
                .map(str::to_string)
                .collect()
        };
        texts
            .iter()
            // A replayed decision the live daemon was killed in: it has no live answer.
            .filter(|l| !l.contains("\"interrupted\":true"))
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
                for k in ["timings_ms", "unix_time", "live_decision"] {
                    v.as_object_mut().unwrap().remove(k);
                }
                v
            })
            .collect()
    };
    assert_eq!(
        lines(a),
        lines(b),
        "decisions of {} and {}",
        a.display(),
        b.display()
    );
}

/// The phase of the last mission state journaled (where the kill landed).
fn last_phase(dir: &Path) -> String {
    let j = journal::read(dir).unwrap();
    j.last_event("machine")
        .unwrap()
        .and_then(|e| serde_json::from_str::<serde_json::Value>(&e.json).ok())
        .map_or("none".into(), |v| {
            v["phase"].as_str().unwrap_or("?").to_string()
        })
}

#[test]
fn daemon_survives_kill_9_at_seeded_moments_and_completes_from_its_journal() {
    const BUDGET: usize = 3;
    let base_dir = tempfile::tempdir().unwrap();
    let base = fly_in(
        base_dir.path(),
        "paper-site.toml",
        "replan",
        BUDGET,
        2,
        &[],
        "",
    );
    assert_eq!(base.mission["status"], "completed", "{}", base.stderr);
    println!(
        "uninterrupted: map RMSE {:.2} m (flat guess {:.2} m)",
        base.rmse, base.flat
    );
    // Where to kill: the n-th line of a kind, then k more log lines (seeded).
    let triggers = [
        ("uploading", 1),
        ("mission accepted and started", 1),
        ("GPS fix lost", 1),
        ("surfaced: dive finished", 1),
        ("surfaced at a decision point", 1),
        ("map snapshot written", 1),
        ("decision", 1),
        ("uploading", 2),
        ("mission accepted and started", 2),
        ("map snapshot written", 2),
    ];
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(10);
    let mut worst = 0.0f64;
    for (trial, (pattern, nth)) in triggers.iter().enumerate() {
        let skip: usize = rng.random_range(0..12);
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let sim = Sim::start(dir, "paper-site.toml", &[]);
        let cfg = config(dir, "replan", BUDGET, 2, "");
        let state = dir.join("state");
        let run = |exit_when_done: bool| {
            let mut c = bathyplan();
            c.arg("--config")
                .arg(&cfg)
                .args(["-v", "run", "--ports"])
                .arg(&sim.ports)
                .arg("--state")
                .arg(&state)
                .args(["--origin", "45.5,-73.6"]);
            if exit_when_done {
                c.arg("--exit-when-done");
            }
            c
        };
        let mut child = run(true)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (mut seen, mut after, mut killed) = (0, None::<usize>, false);
        for line in BufReader::new(child.stderr.take().unwrap()).lines() {
            let Ok(line) = line else { break };
            match after.as_mut() {
                None if line.contains(pattern) => {
                    seen += 1;
                    if seen == *nth {
                        after = Some(skip);
                    }
                }
                Some(0) => {
                    child.kill().unwrap();
                    killed = true;
                    break;
                }
                Some(k) => *k -= 1,
                None => {}
            }
        }
        let _ = child.wait();
        assert!(
            killed,
            "trial {trial}: the mission ended before `{pattern}` #{nth} + {skip}"
        );
        let phase = last_phase(&state.join("journal"));
        // A kill within the first group commit leaves nothing: then the restart is a start.
        let journaled = journal::read(&state.join("journal")).map_or(0, |j| j.records().count());
        let (ok, _, err) = run_bounded(&mut run(true));
        assert!(ok, "trial {trial}: the restarted daemon failed:\n{err}");
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(state.join("mission.json")).unwrap())
                .unwrap();
        assert_eq!(m["status"], "completed", "trial {trial}: {m}\n{err}");
        let flown = dives(&m);
        assert_eq!(flown.len(), BUDGET, "trial {trial}: budget honoured: {m}");
        assert_eq!(m["recoveries"], u64::from(journaled > 0), "{m}");
        // Every record journaled before the kill went into the map: the restart's recovery
        // fed exactly the records an independent decode of the journal finds.
        let (pings, dvl, runs) = records_before_last_restart(&state.join("journal"));
        assert_eq!(runs, usize::from(journaled > 0));
        let none = serde_json::json!({"sonar_pings": 0, "dvl_records": 0, "dives_flown": 0});
        let rec: serde_json::Value = journal::read(&state.join("journal"))
            .unwrap()
            .last_event("recovered")
            .unwrap()
            .map_or(none, |e| serde_json::from_str(&e.json).unwrap());
        assert_eq!(
            rec["sonar_pings"].as_u64(),
            Some(pings),
            "trial {trial}: {rec}"
        );
        assert_eq!(
            rec["dvl_records"].as_u64(),
            Some(dvl),
            "trial {trial}: {rec}"
        );
        let in_map = m["stream"]["pings"].as_u64().unwrap();
        assert!(
            in_map >= pings,
            "trial {trial}: {in_map} pings in the map < {pings} journaled"
        );
        let map = GridMap::read_csv(&state.join("map.csv")).unwrap();
        let bed = AscGrid::read(&sim.truth.join("bed.asc")).unwrap();
        let (rmse, flat) = rmse_against_truth(&map, &bed);
        drop(sim);
        println!(
            "trial {trial}: killed after `{pattern}` #{nth} + {skip} lines (journaled phase {phase}): \
             {pings} pings / {dvl} DVL records recovered, {} dives before the kill, {} uploads in all, \
             final RMSE {rmse:.2} m (uninterrupted {:.2}, flat {flat:.2})",
            rec["dives_flown"], m["uploads"], base.rmse
        );
        // Replay goes through the kill and the recovery as the daemon did: bit for bit.
        let out = dir.join("replayed");
        let o = bathyplan()
            .args(["replay", "--state"])
            .arg(&state)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "trial {trial}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_same_outputs(&state, &out);
        let r: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("replay.json")).unwrap())
                .unwrap();
        println!(
            "trial {trial}: replay through the kill identical to live ({} decisions, {} interrupted by the kill)",
            r["decisions"], r["interrupted_decisions"]
        );
        worst = worst.max(rmse - base.rmse);
        // The stated tolerance: within 0.5 m of the uninterrupted run's RMSE and better than
        // the flat guess (pings lost while the daemon was down and re-planned dives differ).
        assert!(
            rmse <= base.rmse + 0.5 && rmse < flat,
            "trial {trial}: RMSE {rmse:.2} m vs uninterrupted {:.2} m",
            base.rmse
        );
    }
    println!("worst RMSE increase over the uninterrupted run: {worst:+.2} m");
}

/// `bathyplan replay` of a live HIL mission: with the journaled config the same map, plans and
/// decisions as live, bit for bit, in bounded memory; the same again when replayed twice; and
/// another policy's decisions with `--config`.
#[test]
fn replay_of_a_live_mission_decides_as_live_and_answers_for_another_config() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let live = fly_in(dir, "paper-site.toml", "replan", 4, 2, &[], "");
    assert_eq!(live.mission["status"], "completed", "{}", live.stderr);
    let state = dir.join("state");
    let replay = |out: &str, cfg: Option<&Path>| {
        let mut c = bathyplan();
        if let Some(p) = cfg {
            c.arg("--config").arg(p);
        }
        let o = c
            .args(["replay", "--state"])
            .arg(&state)
            .arg("--out")
            .arg(dir.join(out))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        println!("{}", String::from_utf8_lossy(&o.stdout).trim());
        let r: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(out).join("replay.json")).unwrap(),
        )
        .unwrap();
        r
    };
    let r1 = replay("r1", None);
    let live_decisions = std::fs::read_to_string(state.join("decisions.jsonl"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(
        r1["decisions"].as_u64(),
        Some(live_decisions as u64),
        "{r1}"
    );
    assert_eq!(r1["same_decision"], r1["decisions"], "{r1}");
    assert_eq!(r1["dives_flown"], 4);
    assert_eq!(r1["mode"], "exact", "{r1}");
    assert_eq!(r1["finished"], true, "{r1}");
    let in_live = live.mission["stream"]["pings"].as_u64().unwrap();
    let replayed = r1["pings"].as_u64().unwrap();
    assert!(replayed >= in_live, "{replayed} < {in_live}");
    // Bit for bit: the final map, every plan, every decision but its timings.
    assert_same_outputs(&state, &dir.join("r1"));
    println!("replay vs live: map.csv, plans/ and decisions.jsonl identical ({replayed} pings)");
    // Nothing dropped, and resident memory bounded (the soaks: the recording test below and
    // scripts/bench_daemon.sh).
    let peak = r1["memory"]["peak_mb"].as_f64().unwrap();
    println!(
        "replay: {} records, {:.1} s of mission in {:.2} s, peak resident memory {peak:.0} MB",
        r1["records"],
        r1["mission_s"].as_f64().unwrap(),
        r1["wall_s"].as_f64().unwrap()
    );
    assert_eq!(r1["dropped_bytes"], 0, "{r1}");
    assert!(peak <= 200.0, "{r1}");
    // Replaying is deterministic: twice, the same files.
    replay("r2", None);
    assert_same_outputs(&dir.join("r1"), &dir.join("r2"));
    // Another policy on the same data: preplanned decides once, after the initial survey.
    let other = dir.join("preplanned.toml");
    std::fs::write(
        &other,
        std::fs::read_to_string(dir.join("bathyplan.toml"))
            .unwrap()
            .replace("kind = \"replan\"", "kind = \"preplanned\""),
    )
    .unwrap();
    let r3 = replay("r3", Some(&other));
    assert_eq!(r3["policy"], "preplanned");
    assert_eq!(r3["decisions"], 1, "{r3}");
    // A directory without a journal: one line, exit 2.
    let o = bathyplan()
        .args(["replay", "--state"])
        .arg(dir.join("nothing"))
        .arg("--out")
        .arg(dir.join("r4"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&o.stderr).trim().lines().count(), 1);
}

/// `bathyplan replay --record` of a `bathyplan sim --record` directory: the recorded bytes
/// through the daemon's decoders and worker, surfacing where the recorded plan's dives did.
/// Checked against an independent decode of the files (every ping and DVL record taken in),
/// against `bathyplan recon` on the same files (the same fusion: as many depth points), and
/// against the true bed; the plans the config would fly after each surfacing are written;
/// replaying twice gives the same files. Also the soak CI runs: ten dives (11 simulated
/// minutes) at full speed, nothing dropped, resident memory within the 200 MB bound.
#[test]
fn replay_of_a_sim_recording_runs_the_daemon_pipeline_on_the_recorded_dives() {
    use crate::common::run;
    const DIVES: usize = 10;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let plan = dir.join("plan.json");
    let dives: Vec<serde_json::Value> = (0..DIVES)
        .map(|k| {
            let y = 4.0 + 4.6 * k as f64;
            let (a, b) = if k % 2 == 0 { (8.0, 92.0) } else { (92.0, 8.0) };
            serde_json::json!({"start": [a, y], "end": [b, y]})
        })
        .collect();
    std::fs::write(&plan, serde_json::json!({ "dives": dives }).to_string()).unwrap();
    let cfg = dir.join("bathyplan.toml");
    std::fs::write(&cfg, "[mission]\nbudget = 12\n").unwrap();
    let rec = dir.join("rec");
    let o = run(&[
        "sim",
        "--record",
        rec.to_str().unwrap(),
        "--plan",
        plan.to_str().unwrap(),
        "--seed",
        "5",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let replay = |out: &str| {
        let o = run(&[
            "--config",
            cfg.to_str().unwrap(),
            "replay",
            "--record",
            rec.to_str().unwrap(),
            "--out",
            dir.join(out).to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        println!("{}", String::from_utf8_lossy(&o.stdout).trim());
        let r: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(out).join("replay.json")).unwrap(),
        )
        .unwrap();
        r
    };
    let r = replay("r1");
    assert_eq!(r["mode"], "record", "{r}");
    assert_eq!(r["dives_flown"], DIVES, "{r}");
    assert_eq!(r["dropped_bytes"], 0, "{r}");
    // Every ping and DVL record in the files, as an independent decode counts them.
    let sonar = std::fs::read(rec.join("sonar.81s")).unwrap();
    assert_eq!(
        r["pings"].as_u64(),
        Some((sonar.len() / bathyplan::sim::s81::RECORD_LEN) as u64),
        "{r}"
    );
    let mut d = DvlFormat::Pd0.decoder();
    d.push(&std::fs::read(rec.join("dvl.pd0")).unwrap());
    d.finish();
    let ensembles = std::iter::from_fn(|| d.next_record()).count() as u64;
    assert_eq!(r["dvl_records"].as_u64(), Some(ensembles), "{r}");
    // The same fusion as `bathyplan recon` (DVL dead reckoning from the same origin).
    let pts = dir.join("points.csv");
    crate::sim::recon(&rec, &pts);
    let rows = std::fs::read_to_string(&pts).unwrap().lines().count() as u64 - 1;
    assert_eq!(r["points"].as_u64(), Some(rows), "{r}");
    // `replan` decides at every surfacing from the 3 initial dives on while the budget of 12
    // lasts (dives 3..=10), first planning the 9 left.
    assert_eq!(r["decisions"], 8, "{r}");
    let p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("r1/plans/001.json")).unwrap())
            .unwrap();
    assert_eq!(p["dives"].as_array().map(Vec::len), Some(9), "{p}");
    // Memory: bounded.
    let mem = &r["memory"];
    let trace: Vec<f64> = mem["trace_mb"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let (first, peak) = (trace[0], mem["peak_mb"].as_f64().unwrap());
    let early = mem["first_half_max_mb"].as_f64().unwrap();
    let (lo, hi) = (
        mem["second_half_min_mb"].as_f64().unwrap(),
        mem["second_half_max_mb"].as_f64().unwrap(),
    );
    println!(
        "soak: {} records, {:.0} s of mission in {:.1} s ({:.0}× real time); resident memory {first:.0} → {early:.0} MB over the first half, {lo:.0}–{hi:.0} MB over the second, peak {peak:.0} MB ({} samples)",
        r["records"],
        r["mission_s"].as_f64().unwrap(),
        r["wall_s"].as_f64().unwrap(),
        r["mission_s"].as_f64().unwrap() / r["wall_s"].as_f64().unwrap(),
        trace.len()
    );
    assert!(trace.len() >= 20, "{mem}");
    assert!(peak <= 200.0, "{mem}");
    // (Flat over the second half is the 20-dive soak's figure, scripts/bench_daemon.sh: ten
    // dives still cover new ground, and each decision's learning and planning leave the
    // allocator's arenas a little larger; it levels off near 50 MB.)
    let map = GridMap::read_csv(&dir.join("r1/map.csv")).unwrap();
    let bed = AscGrid::read(&rec.join("bed.asc")).unwrap();
    let (rmse, flat) = rmse_against_truth(&map, &bed);
    println!("replayed recording: map RMSE {rmse:.2} m (flat guess {flat:.2} m), {rows} points");
    assert!(rmse < flat, "{rmse} vs {flat}");
    replay("r2");
    assert_same_outputs(&dir.join("r1"), &dir.join("r2"));
    // A recording cut off mid-record: the whole records are taken, the tail counted as dropped.
    let cut = dir.join("cut");
    std::fs::create_dir(&cut).unwrap();
    let rl = bathyplan::sim::s81::RECORD_LEN;
    for f in ["record.json", "dvl.pd0"] {
        std::fs::copy(rec.join(f), cut.join(f)).unwrap();
    }
    std::fs::write(cut.join("sonar.81s"), &sonar[..100 * rl + rl / 2]).unwrap();
    let o = run(&[
        "--config",
        cfg.to_str().unwrap(),
        "replay",
        "--record",
        cut.to_str().unwrap(),
        "--out",
        dir.join("r-cut").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("r-cut/replay.json")).unwrap())
            .unwrap();
    assert_eq!(rc["pings"], 100, "{rc}");
    assert_eq!(rc["dropped_bytes"].as_u64(), Some((rl / 2) as u64), "{rc}");
    // Not a recording: one line, exit 2.
    let o = run(&[
        "--config",
        cfg.to_str().unwrap(),
        "replay",
        "--record",
        dir.to_str().unwrap(),
        "--out",
        dir.join("r3").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&o.stderr).trim().lines().count(), 1);
}

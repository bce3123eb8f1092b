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

/// `bathyplan replay` of a live HIL mission: the same decisions at the same surfacings with
/// the journaled config, the same map within a stated tolerance, byte-identical output when
/// replayed twice, and another policy's decisions with `--config`.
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
    let in_live = live.mission["stream"]["pings"].as_u64().unwrap();
    let replayed = r1["pings"].as_u64().unwrap();
    assert!(replayed >= in_live, "{replayed} < {in_live}");
    // The maps: the same records, decisions taken at the journaled surfacings (live, the
    // worker saw them a few pings earlier or later), so close, not equal.
    let a = GridMap::read_csv(&state.join("map.csv")).unwrap();
    let b = GridMap::read_csv(&dir.join("r1/map.csv")).unwrap();
    let n = a.depth.len() as f64;
    let mad = a
        .depth
        .iter()
        .zip(&b.depth)
        .map(|(x, y)| (x - y).abs())
        .sum::<f64>()
        / n;
    let tv = |m: &GridMap| m.variance.iter().sum::<f64>();
    let ratio = tv(&b) / tv(&a);
    println!("replay vs live map: mean |Δdepth| {mad:.3} m, total variance ratio {ratio:.3}, pings {replayed} vs {in_live}");
    assert!(mad < 0.05 && (0.95..1.05).contains(&ratio), "{mad} {ratio}");
    // Replaying is deterministic: twice, the same files.
    replay("r2", None);
    for f in ["map.csv", "decisions.jsonl"] {
        let strip = |p: &Path| {
            std::fs::read_to_string(p)
                .unwrap()
                .lines()
                .map(|l| {
                    // Timings differ run to run; everything else must not.
                    let mut v: serde_json::Value = match serde_json::from_str(l) {
                        Ok(v) => v,
                        Err(_) => return l.to_string(),
                    };
                    v["timings_ms"] = serde_json::Value::Null;
                    v.to_string()
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(
            strip(&dir.join("r1").join(f)),
            strip(&dir.join("r2").join(f)),
            "{f}"
        );
    }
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

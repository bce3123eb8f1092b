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

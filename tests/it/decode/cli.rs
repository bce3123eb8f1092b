//! `bathyplan decode` end to end.

use super::{sportscan_pings, wl_sentences};
use std::path::Path;

use crate::common;

/// `bathyplan decode --input INPUT --format FORMAT --out OUT`.
fn decode(input: &Path, format: &str, out: &Path) -> std::process::Output {
    common::bathyplan()
        .args(["decode", "--input"])
        .arg(input)
        .args(["--format", format, "--out"])
        .arg(out)
        .output()
        .expect("spawn bathyplan")
}

fn csv_rows(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len(), "row {i} of {}", path.display());
    }
    (header, rows)
}

#[test]
fn cli_decode_xtf_writes_one_row_per_ping() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pings.csv");
    let input = common::need_data!("scotsman-iver2.xtf");
    let o = decode(&input, "xtf", &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("461 xtf records"), "{stdout}");
    assert!(stdout.contains("dropped: nothing"), "{stdout}");
    assert!(stdout.contains("pings with a position: 460"), "{stdout}");
    assert!(stdout.contains("(52.2 s)"), "{stdout}");
    let (h, rows) = csv_rows(&out);
    assert_eq!(rows.len(), 461);
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    assert_eq!(rows[0][col("time_utc")], "2013-09-10T21:13:08.000000Z");
    assert_eq!(rows[0][col("lat")], "", "first ping has no navigation");
    assert_eq!(rows[1][col("lat")], "48.44545");
    assert!(rows
        .iter()
        .all(|r| r[col("port_samples")] == "1024" && r[col("starboard_samples")] == "1024"));
    let depth: f64 = rows[460][col("depth")].parse().unwrap();
    assert!((depth - 22.96).abs() < 1e-5);
}

#[test]
fn cli_decode_truncated_pd0_keeps_records_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("dvl.csv");
    let input = common::need_data!("RDI_withBT.000");
    let o = decode(&input, "pd0", &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("1721 pd0 records"), "{stdout}");
    assert!(stdout.contains("truncated     1 run, 99 bytes"), "{stdout}");
    assert!(stdout.contains("ends inside a record"), "{stdout}");
    assert!(
        stdout.contains("in 901 ensembles (898 with all four beams)"),
        "{stdout}"
    );
    let (h, rows) = csv_rows(&out);
    assert_eq!(rows.len(), 1721);
    let col = |name: &str| h.iter().position(|c| c == name).unwrap();
    let with_velocity = rows.iter().filter(|r| r[col("frame")] == "earth").count();
    assert_eq!(with_velocity, 901);
    let four_beam = rows
        .iter()
        .filter(|r| !r[col("error_velocity")].is_empty())
        .count();
    assert_eq!(four_beam, 898);
}

#[test]
fn cli_decode_wrong_format_or_missing_file_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let input = common::need_data!("RDI_withBT.000");
    let o = decode(&input, "xtf", &out);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("RDI_withBT.000") && err.contains("no xtf records"),
        "{err}"
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("garbage"));

    let missing = dir.path().join("nope.000");
    let o = decode(&missing, "pd0", &out);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope.000"));
}

#[test]
fn cli_decode_wrz_and_81s_logs() {
    use bathyplan::sonar::s81::encode_record;
    let dir = tempfile::tempdir().unwrap();
    let wl = dir.path().join("dvl.log");
    let mut log = wl_sentences(30, 2).concat();
    log.extend_from_slice(b"\x00\x01garbage\n");
    std::fs::write(&wl, &log).unwrap();
    let out = dir.path().join("wl.csv");
    let o = decode(&wl, "wrz", &out);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}");
    assert!(
        stdout.contains("30 wrz records") && stdout.contains("garbage       1 run, 10 bytes"),
        "{stdout}"
    );
    let (h, rows) = csv_rows(&out);
    let kind = h.iter().position(|c| c == "sentence").unwrap();
    assert_eq!(rows.iter().filter(|r| r[kind] == "wrz").count(), 10);
    assert_eq!(rows.iter().filter(|r| r[kind] == "wrp").count(), 10);

    let s81 = dir.path().join("scan.81S");
    let recs: Vec<u8> = sportscan_pings(5, 9)
        .iter()
        .flat_map(|p| encode_record(p, true).unwrap())
        .collect();
    std::fs::write(&s81, &recs).unwrap();
    let out = dir.path().join("s81.csv");
    let o = decode(&s81, "81s", &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (h, rows) = csv_rows(&out);
    assert_eq!(rows.len(), 5);
    let port = h.iter().position(|c| c == "port_samples").unwrap();
    assert!(rows.iter().all(|r| r[port] == "200"));
}

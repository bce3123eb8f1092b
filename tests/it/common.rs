//! Small helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `bathyplan` binary built for this test run.
pub fn bathyplan() -> Command {
    Command::new(env!("CARGO_BIN_EXE_bathyplan"))
}

/// Run `bathyplan` with arguments and return its output.
pub fn run(args: &[&str]) -> Output {
    bathyplan().args(args).output().expect("spawn bathyplan")
}

mod recordings;

/// A real recording (see `tests/data/README.md`) from `$BATHYPLAN_TEST_DATA` or
/// `../shared/data/`; `None`, after one line on stderr, when neither directory exists — the
/// caller then skips. Panics when a data directory exists without the file.
pub fn data(name: &str) -> Option<PathBuf> {
    recordings::find(name)
}

/// [`data`] or, when there is no data directory, return from the calling test (a skip).
macro_rules! need_data {
    ($name:expr) => {
        match $crate::common::data($name) {
            Some(path) => path,
            None => return,
        }
    };
}
pub(crate) use need_data;

/// The Python interpreter with the reference packages (scikit-learn, pymavlink, pyxtf),
/// set up by `scripts/test.sh`. Tests that compare against them fail, loudly, without it.
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("BATHYPLAN_PYTHON") {
        return PathBuf::from(p);
    }
    let venv = Path::new(env!("CARGO_MANIFEST_DIR")).join(".venv/bin/python");
    assert!(
        venv.exists(),
        "reference tests need the Python peers: run scripts/test.sh (it makes .venv), or set BATHYPLAN_PYTHON"
    );
    venv
}

/// Run a Python script (text) with arguments under [`python()`]; panics with its stderr on failure.
pub fn run_python(script: &str, args: &[&str]) -> String {
    let out = Command::new(python())
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .expect("spawn python");
    assert!(
        out.status.success(),
        "python failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("python output is UTF-8")
}

/// How long a test waits for something that should happen in a second or two before calling
/// it a failure: generous, because CI runs on a loaded 2-core machine.
pub const LIVENESS: std::time::Duration = std::time::Duration::from_secs(120);

/// Spawn `cmd` and read its stdout until `done(stdout so far)` holds, then end it with SIGINT
/// (a clean stop for our long-running subcommands). Gives up after [`LIVENESS`]. Returns the
/// stdout, whether `done` held, and whether the process then exited successfully.
pub fn run_until(cmd: &mut Command, done: impl Fn(&str) -> bool) -> (String, bool, bool) {
    use std::io::BufRead;
    let mut child = cmd
        .stdout(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    let out = child.stdout.take().unwrap();
    let (tx, rx) = crossbeam_channel::unbounded();
    let reader = std::thread::spawn(move || {
        for line in std::io::BufReader::new(out).lines() {
            let Ok(line) = line else { break };
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let deadline = std::time::Instant::now() + LIVENESS;
    let mut text = String::new();
    let mut met = false;
    while !met {
        match rx.recv_deadline(deadline) {
            Ok(line) => {
                text.push_str(&line);
                text.push('\n');
                met = done(&text);
            }
            Err(_) => break, // deadline, or the process ended
        }
    }
    // SAFETY: plain kill(2) on our own child.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGINT);
    }
    let ok = child.wait().expect("wait").success();
    reader.join().unwrap();
    for line in rx.try_iter() {
        text.push_str(&line);
        text.push('\n');
    }
    (text, met, ok)
}

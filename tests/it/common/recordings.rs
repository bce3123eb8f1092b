//! Where the real test recordings are: the one lookup rule for tests and benches.
//!
//! The recordings (listed in `tests/data/README.md`) are third-party files and stay out of the
//! repository. They are read from the directory in `BATHYPLAN_TEST_DATA` if that is set, else
//! from `../shared/data/` next to the project root (CI has it). With neither directory present
//! a test skips, saying so in one line; a directory that exists but lacks the file is a failure,
//! so a run that has the data can never silently stop using it.
//!
//! Included by `#[path]` from `tests/it/common.rs`, `src/nav/pd0.rs` (unit tests) and the
//! benches, so there is one rule.
#![allow(dead_code)] // each includer uses part of it

use std::ffi::OsStr;
use std::path::{Path, PathBuf};

/// The variable naming the directory that holds the recordings.
pub const VAR: &str = "BATHYPLAN_TEST_DATA";

/// The outcome of looking for a recording.
#[derive(Debug, PartialEq, Eq)]
pub enum Lookup {
    /// The file.
    Found(PathBuf),
    /// No data directory anywhere: the caller skips; the text says which variable to set.
    Skip(String),
    /// A data directory is configured or present but the file is not usable: a failure.
    Fail(String),
}

/// The rule, pure: `env` is the value of [`VAR`] (empty counts as unset), `fallback` the
/// default directory, `is_dir`/`is_file` ask the file system.
pub fn lookup(
    name: &str,
    env: Option<&OsStr>,
    fallback: &Path,
    is_dir: impl Fn(&Path) -> bool,
    is_file: impl Fn(&Path) -> bool,
) -> Lookup {
    let (dir, from) = match env.filter(|v| !v.is_empty()) {
        Some(v) => (PathBuf::from(v), VAR.to_string()),
        None => (
            fallback.to_path_buf(),
            "the default data directory".to_string(),
        ),
    };
    if !is_dir(&dir) {
        if env.is_some_and(|v| !v.is_empty()) {
            // Set on purpose, so the tests are meant to run: a wrong value must not skip them.
            return Lookup::Fail(format!(
                "{VAR}={} is not a directory (it should hold {name}; see tests/data/README.md)",
                dir.display()
            ));
        }
        return Lookup::Skip(format!(
            "skipped: needs the recording {name}, but {VAR} is unset and {} does not exist; \
             set {VAR} to the directory holding it (see tests/data/README.md)",
            dir.display()
        ));
    }
    let file = dir.join(name);
    if is_file(&file) {
        Lookup::Found(file)
    } else {
        Lookup::Fail(format!(
            "{name} is missing from {} ({from}); put it there (see tests/data/README.md)",
            dir.display()
        ))
    }
}

/// `../shared/data` next to the project root.
pub fn default_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data")
}

/// The path of recording `name`; `None` after one line on stderr when there is no data
/// directory (the caller skips). Panics when a data directory lacks the file.
pub fn find(name: &str) -> Option<PathBuf> {
    let env = std::env::var_os(VAR);
    match lookup(
        name,
        env.as_deref(),
        &default_dir(),
        Path::is_dir,
        Path::is_file,
    ) {
        Lookup::Found(path) => Some(path),
        Lookup::Skip(why) => {
            // Straight to stderr, past the test harness's capture, so a skip is seen.
            use std::io::Write;
            let who = std::thread::current()
                .name()
                .filter(|n| *n != "main")
                .map(|n| format!("{n}: "))
                .unwrap_or_default();
            let _ = writeln!(std::io::stderr(), "{who}{why}");
            None
        }
        Lookup::Fail(why) => panic!("{why}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DATA: &str = "/srv/data";
    const SHARED: &str = "/proj/../shared/data";

    /// The rule over a made-up file system holding `dirs` and `files`.
    fn rule(env: Option<&str>, dirs: &[&str], files: &[&str]) -> Lookup {
        lookup(
            "x.xtf",
            env.map(OsStr::new),
            Path::new(SHARED),
            |p| dirs.iter().any(|d| Path::new(d) == p),
            |p| files.iter().any(|f| Path::new(f) == p),
        )
    }

    #[test]
    fn the_variable_wins_over_the_default_directory() {
        let both = [DATA, SHARED];
        let files = ["/srv/data/x.xtf", "/proj/../shared/data/x.xtf"];
        assert_eq!(
            rule(Some(DATA), &both, &files),
            Lookup::Found(PathBuf::from("/srv/data/x.xtf"))
        );
        // Set but without the file: a failure, even though the default has it.
        match rule(Some(DATA), &both, &files[1..]) {
            Lookup::Fail(why) => assert!(why.contains("x.xtf") && why.contains(DATA), "{why}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn unset_or_empty_falls_back_to_the_shared_directory() {
        for env in [None, Some("")] {
            assert_eq!(
                rule(env, &[SHARED], &["/proj/../shared/data/x.xtf"]),
                Lookup::Found(PathBuf::from("/proj/../shared/data/x.xtf")),
                "{env:?}"
            );
        }
    }

    #[test]
    fn no_directory_at_all_skips_and_names_the_variable() {
        for env in [None, Some("")] {
            match rule(env, &[], &[]) {
                Lookup::Skip(why) => {
                    assert!(why.contains(VAR) && why.contains(SHARED) && !why.contains('\n'))
                }
                other => panic!("{env:?}: {other:?}"),
            }
        }
    }

    #[test]
    fn a_directory_without_the_file_fails() {
        match rule(None, &[SHARED], &["/proj/../shared/data/other.000"]) {
            Lookup::Fail(why) => assert!(why.contains("x.xtf is missing from"), "{why}"),
            other => panic!("{other:?}"),
        }
        // The variable pointing nowhere is a mistake, not a reason to skip.
        match rule(Some("/nowhere"), &[SHARED], &["/proj/../shared/data/x.xtf"]) {
            Lookup::Fail(why) => assert!(why.contains("/nowhere"), "{why}"),
            other => panic!("{other:?}"),
        }
    }
}

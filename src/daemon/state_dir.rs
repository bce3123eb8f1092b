//! The state directory (`--state DIR`): every file written atomically (a temporary file in
//! the same directory, synced, then renamed over the old one), so a reader or a crash never
//! sees half a file. `decisions.jsonl` is appended line by line and synced.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::InputError;
use crate::grid::{AscGrid, GridMap};

/// The state directory's paths and writers.
#[derive(Debug, Clone)]
pub struct StateDir {
    root: PathBuf,
}

impl StateDir {
    /// Create the directory (and `plans/`) if needed.
    pub fn create(root: &Path) -> Result<StateDir, InputError> {
        std::fs::create_dir_all(root.join("plans")).map_err(|e| InputError::io(root, e))?;
        Ok(StateDir { root: root.into() })
    }

    /// The directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// `name` under the directory.
    pub fn path(&self, name: &str) -> PathBuf {
        self.root.join(name)
    }

    /// Write `name` atomically with `write` (which gets the temporary path).
    pub fn write_with(
        &self,
        name: &str,
        write: impl FnOnce(&Path) -> Result<(), InputError>,
    ) -> Result<(), InputError> {
        let dst = self.path(name);
        let tmp = tmp_of(&dst);
        write(&tmp)?;
        File::open(&tmp)
            .and_then(|f| f.sync_all())
            .map_err(|e| InputError::io(&tmp, e))?;
        std::fs::rename(&tmp, &dst).map_err(|e| InputError::io(&dst, e))
    }

    /// Write bytes atomically.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), InputError> {
        self.write_with(name, |p| {
            std::fs::write(p, bytes).map_err(|e| InputError::io(p, e))
        })
    }

    /// Write a value as pretty JSON atomically.
    pub fn write_json<T: serde::Serialize>(&self, name: &str, v: &T) -> Result<(), InputError> {
        let mut text = serde_json::to_string_pretty(v).expect("state serialises");
        text.push('\n');
        self.write(name, text.as_bytes())
    }

    /// Append one JSON line to `name` and sync it.
    pub fn append_jsonl<T: serde::Serialize>(&self, name: &str, v: &T) -> Result<(), InputError> {
        let path = self.path(name);
        let mut line = serde_json::to_string(v).expect("record serialises");
        line.push('\n');
        let mut f = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|e| InputError::io(&path, e))?;
        f.write_all(line.as_bytes())
            .and_then(|_| f.sync_data())
            .map_err(|e| InputError::io(&path, e))
    }

    /// `map.csv`, `map_depth.asc` and `map_variance.asc`.
    pub fn write_map(&self, map: &GridMap) -> Result<(), InputError> {
        self.write_with("map.csv", |p| map.write_csv(p))?;
        for (name, v) in [
            ("map_depth.asc", &map.depth),
            ("map_variance.asc", &map.variance),
        ] {
            let g = AscGrid {
                grid: map.grid,
                values: v.iter().map(|&x| Some(x)).collect(),
            };
            self.write_with(name, |p| g.write(p))?;
        }
        Ok(())
    }
}

fn tmp_of(dst: &Path) -> PathBuf {
    let mut name = dst.file_name().unwrap_or_default().to_os_string();
    name.push(".tmp");
    dst.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;

    #[test]
    fn files_replace_atomically_and_lines_append() {
        let dir = tempfile::tempdir().unwrap();
        let s = StateDir::create(&dir.path().join("state")).unwrap();
        s.write_json("status.json", &serde_json::json!({"a": 1}))
            .unwrap();
        s.write_json("status.json", &serde_json::json!({"a": 2}))
            .unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(s.path("status.json")).unwrap()).unwrap();
        assert_eq!(v["a"], 2);
        for k in 0..3 {
            s.append_jsonl("d.jsonl", &serde_json::json!({ "k": k }))
                .unwrap();
        }
        let text = std::fs::read_to_string(s.path("d.jsonl")).unwrap();
        assert_eq!(text.lines().count(), 3);
        let grid = Grid::new(0.0, 0.0, 4.0, 2.0, 1.0).unwrap();
        let map = GridMap {
            grid,
            depth: vec![1.0; 8],
            variance: vec![0.5; 8],
        };
        s.write_map(&map).unwrap();
        assert_eq!(
            GridMap::read_csv(&s.path("map.csv")).unwrap().depth,
            map.depth
        );
        // No temporary files are left behind.
        let names: Vec<String> = std::fs::read_dir(s.root())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
        assert!(s.path("plans").is_dir());
    }
}

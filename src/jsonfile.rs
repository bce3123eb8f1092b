//! JSON files the tools read and write (hyperparameters, plans): one way to read them, with
//! errors that name the file and line, and one way to write them (pretty, trailing newline).

use std::path::Path;

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::InputError;

/// Read and parse `path`; a parse error names the file and line.
pub fn read<T: DeserializeOwned>(path: &Path) -> Result<T, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, e))?;
    parse(&text, path)
}

/// Parse `text` that came from `path` (named in the error).
pub fn parse<T: DeserializeOwned>(text: &str, path: &Path) -> Result<T, InputError> {
    // serde_json says line 0 for errors without a position (e.g. an empty file): line 1.
    serde_json::from_str(text).map_err(|e| InputError::parse(path, e.line().max(1), e.to_string()))
}

/// Write `v` as pretty JSON with a trailing newline.
pub fn write<T: Serialize>(path: &Path, v: &T) -> Result<(), InputError> {
    // Our own types always serialise (no maps with non-string keys, no failing Serialize).
    let text = serde_json::to_string_pretty(v).expect("value serialises to JSON");
    std::fs::write(path, text + "\n").map_err(|e| InputError::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct Thing {
        name: String,
        values: Vec<f64>,
    }

    #[test]
    fn round_trips_and_errors_name_the_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("thing.json");
        let t = Thing {
            name: "a".into(),
            values: vec![1.5, -2.0],
        };
        write(&p, &t).unwrap();
        assert!(std::fs::read_to_string(&p).unwrap().ends_with("}\n"));
        assert_eq!(read::<Thing>(&p).unwrap(), t);

        std::fs::write(&p, "{\n  \"name\": \"a\",\n  \"values\": [1, oops]\n}\n").unwrap();
        let e = read::<Thing>(&p).unwrap_err().to_string();
        assert!(e.contains("thing.json") && e.contains('3'), "{e}");
        std::fs::write(&p, "").unwrap();
        let e = read::<Thing>(&p).unwrap_err().to_string();
        assert!(e.contains("thing.json"), "{e}");
        let e = read::<Thing>(&dir.path().join("missing.json")).unwrap_err();
        assert!(e.to_string().contains("missing.json"), "{e}");
    }
}

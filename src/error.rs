//! Error types shared by the file formats: every input error names the file and line.

use std::path::{Path, PathBuf};

/// An error reading or writing one of the project's text formats (CSV, ASC, JSON, TOML).
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    #[error("{path}: {cause}")]
    Io {
        path: PathBuf,
        // The message says the cause; not also a `source()`, or `{:#}` prints it twice.
        cause: std::io::Error,
    },
    #[error("{path}:{line}: {msg}")]
    Parse {
        path: PathBuf,
        line: usize,
        msg: String,
    },
    #[error("{path}: {msg}")]
    Invalid { path: PathBuf, msg: String },
}

impl InputError {
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        InputError::Io {
            path: path.to_path_buf(),
            cause: source,
        }
    }
    pub fn parse(path: &Path, line: usize, msg: impl Into<String>) -> Self {
        InputError::Parse {
            path: path.to_path_buf(),
            line,
            msg: msg.into(),
        }
    }
    pub fn invalid(path: &Path, msg: impl Into<String>) -> Self {
        InputError::Invalid {
            path: path.to_path_buf(),
            msg: msg.into(),
        }
    }
}

/// Parse one finite `f64` field, naming the column on failure.
pub fn parse_finite(field: &str, column: &str) -> Result<f64, String> {
    let v: f64 = field
        .trim()
        .parse()
        .map_err(|_| format!("column `{column}`: `{}` is not a number", field.trim()))?;
    if !v.is_finite() {
        return Err(format!(
            "column `{column}`: `{}` is not finite",
            field.trim()
        ));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Regression: the CLI prints `{:#}` (the error and its sources), and an I/O error used to
    /// be both in the message and the source: "x: No such file…: No such file…".
    #[test]
    fn an_io_error_names_its_cause_once() {
        let e = InputError::io(
            Path::new("/no/such.csv"),
            std::io::Error::new(std::io::ErrorKind::NotFound, "No such file"),
        );
        let line = format!("{:#}", anyhow::Error::from(e));
        assert_eq!(line, "/no/such.csv: No such file");
    }
}

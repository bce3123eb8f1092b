//! Error types shared by the file formats: every input error names the file and line.

use std::path::{Path, PathBuf};

/// An error reading or writing one of the project's text formats (CSV, ASC, JSON, TOML).
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The file could not be opened, read or written.
    #[error("{path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        // The message says the cause; not also a `source()`, or `{:#}` prints it twice.
        /// The I/O error.
        cause: std::io::Error,
    },
    /// A syntax or value error at a line of the file.
    #[error("{path}:{line}: {msg}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong there.
        msg: String,
    },
    /// The file parsed but its content is invalid.
    #[error("{path}: {msg}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong with its content.
        msg: String,
    },
}

impl InputError {
    /// The file at `path` could not be opened, read or written.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        InputError::Io {
            path: path.to_path_buf(),
            cause: source,
        }
    }
    /// An error at `line` (1-based) of the file at `path`.
    pub fn parse(path: &Path, line: usize, msg: impl Into<String>) -> Self {
        InputError::Parse {
            path: path.to_path_buf(),
            line,
            msg: msg.into(),
        }
    }
    /// The file at `path` parsed but its content is invalid (no line to name).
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

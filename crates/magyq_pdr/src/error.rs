//! Typed errors of the PDR crate.

use std::path::PathBuf;

/// Everything that can go wrong reading PDR configs and data, or fitting step lengths.
#[derive(Debug, thiserror::Error)]
pub enum PdrError {
    /// A file could not be read.
    #[error("{path}: cannot read: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A PDR config did not parse (unknown key, wrong type, …).
    #[error("{path}: {message}")]
    Config {
        /// The file (or `<string>`).
        path: PathBuf,
        /// The TOML error, with its key path.
        message: String,
    },
    /// A config value is outside its valid range.
    #[error("{key}: {reason}")]
    Value {
        /// The TOML key path.
        key: String,
        /// Why it is refused.
        reason: String,
    },
    /// A data file line is malformed.
    #[error("{path}:{line}: {reason}")]
    Data {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A dataset folder has no usable traces.
    #[error("{path}: {reason}")]
    Dataset {
        /// The folder.
        path: PathBuf,
        /// What is missing.
        reason: String,
    },
    /// The step-length calibration cannot be solved.
    #[error("step-length calibration: {0}")]
    Calibration(String),
}

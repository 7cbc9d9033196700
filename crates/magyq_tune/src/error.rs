//! Errors of a tuning run.

use crate::folds::FoldError;
use crate::keypath::KeyError;

/// A tuning run could not be set up or was stopped.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// A file could not be read or written.
    #[error("{file}: {reason}")]
    File {
        /// The file.
        file: String,
        /// What went wrong.
        reason: String,
    },
    /// The search spec is malformed or names a bad value; `line` is 1-based.
    #[error("{file}:{line}: {reason}")]
    Spec {
        /// The spec file.
        file: String,
        /// Line of the offending entry.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// A key of the spec is not a tunable value of the base config.
    #[error("{file}:{line}: {source} (in base config {base})")]
    Key {
        /// The spec file.
        file: String,
        /// Line of the parameter.
        line: usize,
        /// The base config.
        base: String,
        /// The path and reason.
        source: KeyError,
    },
    /// The base config does not parse or build.
    #[error(transparent)]
    Config(#[from] magyq_filters::ConfigError),
    /// Folds cannot be formed.
    #[error(transparent)]
    Folds(#[from] FoldError),
    /// The datasets given do not fit the spec, or a recording cannot be read.
    #[error("{0}")]
    Data(String),
    /// The state file belongs to another run or is malformed.
    #[error("state file {file}: {reason}")]
    State {
        /// The state file.
        file: String,
        /// What is wrong.
        reason: String,
    },
    /// The optimiser failed (bad settings).
    #[error("{0}")]
    Optimiser(String),
    /// The objective stopped the run (an injected objective's own error).
    #[error("{0}")]
    Stopped(String),
}

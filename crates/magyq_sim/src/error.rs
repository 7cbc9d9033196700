//! Errors of the simulator: reading, parsing and validating scenario and profile files.

use magyq_spec::SpecError;
use magyq_spec::line_col;

/// A scenario or sensor profile could not be read, parsed or validated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The file could not be read.
    #[error("{file}: {reason}")]
    Read {
        /// The file.
        file: String,
        /// The OS error.
        reason: String,
    },
    /// The TOML is malformed, a key is unknown or a value has the wrong type.
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong (names the key).
        message: String,
    },
    /// A value is out of range or the parts do not fit together (key path and reason).
    #[error("{file}: {source}")]
    Spec {
        /// The file.
        file: String,
        /// Key path and reason.
        source: SpecError,
    },
}

/// Parses TOML text into `T`, mapping errors to [`SimError::Parse`] with line and column.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(
    text: &str,
    file: &str,
) -> Result<T, SimError> {
    toml::from_str(text).map_err(|e| {
        let (line, column) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
        SimError::Parse {
            file: file.to_owned(),
            line,
            column,
            message: e.message().trim().to_owned(),
        }
    })
}

/// Reads a whole text file, mapping errors to [`SimError::Read`].
pub(crate) fn read_text(path: &std::path::Path) -> Result<String, SimError> {
    std::fs::read_to_string(path)
        .map_err(|e| SimError::Read { file: path.display().to_string(), reason: e.to_string() })
}

//! Filter configs: the TOML file format and the `FilterSpec` trait that filters register.

use std::fmt::Debug;
use std::path::Path;

use magyq_geometry::Frame;
use magyq_spec::{KeyPath, SpecError};
use serde::{Deserialize, Serialize};

use crate::Filter;
use crate::time_gaps::TimeGapSpec;

/// What every filter spec is built with, from the top of the config.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildContext {
    /// The config's `name`.
    pub name: String,
    /// The config's navigation frame.
    pub frame: Frame,
}

/// TOML form of a filter (`[filter] kind = "..."`).
#[typetag::serde(tag = "kind")]
pub trait FilterSpec: Debug + Send + Sync {
    /// Validates the spec and builds the filter; errors name the key under `path`.
    fn build(&self, ctx: &BuildContext, path: &KeyPath) -> Result<Box<dyn Filter>, SpecError>;
}

/// A whole filter config file.
///
/// ```toml
/// name = "gyint"        # shown in outputs and tables
/// frame = "ned"         # navigation frame of the estimates: "ned" (default) or "enu"
/// [filter]
/// kind = "gyint"
/// ```
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterConfig {
    /// Name of the configured filter.
    pub name: String,
    /// One-line description (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Navigation frame of the estimates.
    #[serde(default)]
    pub frame: Frame,
    /// The filter and its parts.
    pub filter: Box<dyn FilterSpec>,
    /// What a step between time stamps longer than `max_s` does (`[time_gaps]`).
    #[serde(default)]
    pub time_gaps: TimeGapSpec,
    /// How the input recording maps to sensors (`[input]`: MCAP topics, time stamps, CSV
    /// columns and units); optional, see [`magyq_io::InputSpec`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input: Option<magyq_io::InputSpec>,
}

/// A config could not be read, parsed or built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("{file}: {reason}")]
    Read {
        /// The file.
        file: String,
        /// The OS error.
        reason: String,
    },
    /// The TOML is malformed, a key is unknown or misspelled, or a value has the wrong type.
    #[error("{file}:{line}:{column}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// 1-based line of the error (for errors inside a `kind` table: its header line).
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong (names the key).
        message: String,
    },
    /// A value is out of range or the parts do not fit together.
    #[error("{file}: {source}")]
    Spec {
        /// The file.
        file: String,
        /// Key path and reason.
        source: SpecError,
    },
}

impl FilterConfig {
    /// Parses a config from TOML text; `file` names the source in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
            ConfigError::Parse {
                file: file.to_owned(),
                line,
                column,
                // one line: toml's messages may end in "\n\nin `table`"
                message: e
                    .message()
                    .lines()
                    .map(str::trim)
                    .filter(|l| !l.is_empty())
                    .collect::<Vec<_>>()
                    .join(" "),
            }
        })
    }

    /// Reads and parses a config file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ConfigError::Read { file: file.clone(), reason: e.to_string() })?;
        Self::from_toml_str(&text, &file)
    }

    /// The config as TOML (the effective config, defaults filled in).
    pub fn to_toml(&self) -> Result<String, toml::ser::Error> {
        toml::to_string(self)
    }

    /// Validates every part and builds the running filter.
    pub fn build(&self) -> Result<Box<dyn Filter>, SpecError> {
        if self.name.trim().is_empty() {
            return Err(SpecError::new(KeyPath::new("name"), "must not be empty"));
        }
        let ctx = BuildContext { name: self.name.clone(), frame: self.frame };
        let filter = self.filter.build(&ctx, &KeyPath::new("filter"))?;
        self.time_gaps.guard(filter, self.filter.as_ref(), &ctx)
    }

    /// Parses and builds, naming `file` in errors.
    pub fn load_and_build(path: &Path) -> Result<(Self, Box<dyn Filter>), ConfigError> {
        let cfg = Self::from_file(path)?;
        let filter = cfg
            .build()
            .map_err(|source| ConfigError::Spec { file: path.display().to_string(), source })?;
        Ok((cfg, filter))
    }
}

fn line_col(text: &str, byte: usize) -> (usize, usize) {
    let mut byte = byte.min(text.len());
    while !text.is_char_boundary(byte) {
        byte -= 1;
    }
    let before = text.get(..byte).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_of_a_byte() {
        let t = "a = 1\nbb = 2\n";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 6), (2, 1));
        assert_eq!(line_col(t, 9), (2, 4));
    }
}

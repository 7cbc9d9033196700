//! Filter configs: the TOML file format and the `FilterSpec` trait that filters register.

use std::fmt::Debug;
use std::path::Path;

use magyq_geometry::Frame;
use magyq_spec::{KeyPath, SpecError};
use serde::{Deserialize, Serialize};

use crate::Filter;
use crate::config_locate::{kind_first, line_col, locate};
use crate::overlay;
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

/// A whole filter config file, with its `[input]` table as `I`.
///
/// ```toml
/// name = "gyint"        # shown in outputs and tables
/// frame = "ned"         # navigation frame of the estimates: "ned" (default) or "enu"
/// [filter]
/// kind = "gyint"
/// ```
///
/// This crate does not know the recording formats: [`FilterConfig`] keeps `[input]` as a raw
/// TOML table; `magyq_eval::FilterConfig` reads it as `magyq_io::InputSpec` (validated, with
/// errors at its keys).
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilterFile<I> {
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
    /// columns and units); optional.
    #[serde(default = "none", skip_serializing_if = "Option::is_none")]
    pub input: Option<I>,
}

/// Where a parse error stands: (key path, byte offset in the parsed text) → (file, (line,
/// column)).
type Placer<'a> = dyn Fn(Option<&str>, Option<usize>) -> (String, (usize, usize)) + 'a;

/// A config file whose `[input]` table is kept as TOML (for users of the filters alone).
pub type FilterConfig = FilterFile<toml::Table>;

/// `#[serde(default)]` would bound `I: Default`; `[input]` absent is simply `None`.
fn none<I>() -> Option<I> {
    None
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
    #[error("{file}{}: {source}", .line.map(|l| format!(":{l}")).unwrap_or_default())]
    Spec {
        /// The file.
        file: String,
        /// 1-based line of the key (or of the table that would hold it), when known.
        line: Option<usize>,
        /// Key path and reason.
        source: SpecError,
    },
}

impl ConfigError {
    /// A build error of the config `text` read from `file`, at the line of its key (in the
    /// file of its `extends` chain that writes it, bases read from disk).
    pub fn spec(file: &str, text: &str, source: SpecError) -> Self {
        Self::spec_with(file, text, source, &overlay::disk_loader)
    }

    /// [`Self::spec`] with the bases of `extends` read by `load`.
    pub fn spec_with(
        file: &str,
        text: &str,
        source: SpecError,
        load: &overlay::Loader<'_>,
    ) -> Self {
        if let Ok(Some(r)) = overlay::resolve(text, file, load) {
            return match r.place(source.path.as_str()) {
                Some((file, (line, _))) => Self::Spec { file, line: Some(line), source },
                None => Self::Spec { file: file.to_owned(), line: None, source },
            };
        }
        let line = locate(text, source.path.as_str()).map(|b| line_col(text, b).0);
        Self::Spec { file: file.to_owned(), line, source }
    }
}

impl<I: Serialize + serde::de::DeserializeOwned> FilterFile<I> {
    /// Parses a config from TOML text; `file` names the source in errors. An error names the
    /// key path and stands at the key's line (inside a `kind` table too: the path is tracked
    /// through the typetag parts, whose errors toml alone reports at the table). A config
    /// with `extends = "base.toml"` is merged onto its base, read relative to `file`
    /// (`overlay.rs`).
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, ConfigError> {
        Self::from_toml_str_with(text, file, &overlay::disk_loader)
    }

    /// [`Self::from_toml_str`] with the bases of `extends` read by `load` (e.g. from embedded
    /// files). Errors in a merged config stand at the key in the file of the chain that writes it.
    pub fn from_toml_str_with(
        text: &str,
        file: &str,
        load: &overlay::Loader<'_>,
    ) -> Result<Self, ConfigError> {
        match overlay::resolve(text, file, load)? {
            None => Self::parse_placed(text, &|path, byte| {
                let at = path.and_then(|p| locate(text, p)).or(byte);
                (file.to_owned(), at.map_or((1, 1), |b| line_col(text, b)))
            }),
            Some(r) => Self::parse_placed(&r.text, &|path, _| {
                path.and_then(|p| r.place(p)).unwrap_or_else(|| (file.to_owned(), (1, 1)))
            }),
        }
    }

    /// Parses `text`; `place(key path, byte offset in text)` gives the file, line and column
    /// an error stands at.
    fn parse_placed(text: &str, place: &Placer<'_>) -> Result<Self, ConfigError> {
        let parse_error = |path: Option<&str>, byte: Option<usize>, message: &str| {
            let (file, (line, column)) = place(path, byte);
            ConfigError::Parse { file, line, column, message: one_line(message) }
        };
        let mut doc = toml::de::DeTable::parse(text)
            .map_err(|e| parse_error(None, e.span().map(|s| s.start), e.message()))?;
        kind_first(doc.get_mut());
        let de = toml::de::Deserializer::from(doc);
        serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let key = (!path.is_empty() && path != ".").then_some(path.as_str());
            let byte = inner.span().map(|s| s.start);
            let mut message = one_line(inner.message());
            if !path.is_empty() {
                message = without_table_context(&message).to_owned();
            }
            if key.is_none() || message.starts_with(&format!("{path}:")) {
                parse_error(key, byte, &message)
            } else {
                parse_error(key, byte, &format!("{path}: {message}"))
            }
        })
    }

    /// Reads and parses a config file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let (file, text) = read_config_text(path)?;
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

    /// Parses and builds, naming `file` and the key's line in errors.
    pub fn load_and_build(path: &Path) -> Result<(Self, Box<dyn Filter>), ConfigError> {
        let (file, text) = read_config_text(path)?;
        let cfg = Self::from_toml_str(&text, &file)?;
        let filter = cfg.build().map_err(|source| ConfigError::spec(&file, &text, source))?;
        Ok((cfg, filter))
    }
}

/// The file name as errors show it, and the file's text.
fn read_config_text(path: &Path) -> Result<(String, String), ConfigError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| ConfigError::Read { file: file.clone(), reason: e.to_string() })?;
    Ok((file, text))
}

/// `message` without toml's trailing " in `table`" contexts (the key path names them).
fn without_table_context(message: &str) -> &str {
    let mut m = message;
    while let Some(rest) = m.strip_suffix('`')
        && let Some(i) = rest.rfind(" in `")
        && !rest[i + 5..].contains(['`', ' ', ','])
    {
        m = &m[..i];
    }
    m
}

/// toml's messages may end in "\n\nin `table`" on lines of their own: one line.
fn one_line(message: &str) -> String {
    message.lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join(" ")
}

//! [`ConfigEntry`]: a parsed and validated filter config taking part in a comparison.

use std::path::Path;

use magyq_filters::ConfigError;

use crate::FilterConfig;

use crate::EvalError;

/// A filter config: its name, where it came from, its text and the parsed form.
///
/// Made only through [`Self::from_toml`] / [`Self::from_file`], which build the filter once, so
/// a comparison never starts with a config that would fail at build time.
#[derive(Debug)]
pub struct ConfigEntry {
    /// The config's `name` (row/column key in tables, colour key in plots).
    pub name: String,
    /// Where it came from (a path, or `embedded:configs/x.toml`).
    pub source: String,
    /// The TOML text.
    pub toml: String,
    /// The parsed config; [`FilterConfig::build`] gives a fresh filter per run.
    pub config: FilterConfig,
}

impl ConfigEntry {
    /// Parses and builds `toml`; `source` names it in errors.
    pub fn from_toml(toml: &str, source: &str) -> Result<Self, ConfigError> {
        let config = FilterConfig::from_toml_str(toml, source)?;
        config.build().map_err(|e| ConfigError::spec(source, toml, e))?;
        Ok(Self {
            name: config.name.clone(),
            source: source.to_owned(),
            toml: toml.to_owned(),
            config,
        })
    }

    /// Reads, parses and builds a config file.
    pub fn from_file(path: &Path) -> Result<Self, ConfigError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| ConfigError::Read { file: file.clone(), reason: e.to_string() })?;
        Self::from_toml(&text, &file)
    }
}

/// Fails when two configs share a name.
pub fn check_unique_names(configs: &[ConfigEntry]) -> Result<(), EvalError> {
    for (i, a) in configs.iter().enumerate() {
        if let Some(b) = configs[..i].iter().find(|b| b.name == a.name) {
            return Err(EvalError::DuplicateName {
                name: a.name.clone(),
                first: b.source.clone(),
                second: a.source.clone(),
            });
        }
    }
    Ok(())
}

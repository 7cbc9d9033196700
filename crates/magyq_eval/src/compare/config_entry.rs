//! [`ConfigEntry`]: a parsed and validated filter config taking part in a comparison.

use std::path::Path;

use magyq_filters::{ConfigError, overlay};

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
    /// The TOML text (with an `extends` chain: the merged config).
    pub toml: String,
    /// The parsed config; [`FilterConfig::build`] gives a fresh filter per run.
    pub config: FilterConfig,
}

impl ConfigEntry {
    /// Parses and builds `toml`; `source` names it in errors. The bases of `extends` are read
    /// from disk relative to `source`.
    pub fn from_toml(toml: &str, source: &str) -> Result<Self, ConfigError> {
        Self::from_toml_with(toml, source, &overlay::disk_loader)
    }

    /// [`Self::from_toml`] with the bases of `extends` read by `load`; [`Self::toml`] is then
    /// the merged config, complete without its bases.
    pub fn from_toml_with(
        toml: &str,
        source: &str,
        load: &overlay::Loader<'_>,
    ) -> Result<Self, ConfigError> {
        let merged = overlay::resolve(toml, source, load)?.map(|r| r.text);
        let config = FilterConfig::from_toml_str_with(toml, source, load)?;
        config.build().map_err(|e| ConfigError::spec_with(source, toml, e, load))?;
        Ok(Self {
            name: config.name.clone(),
            source: source.to_owned(),
            toml: merged.unwrap_or_else(|| toml.to_owned()),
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

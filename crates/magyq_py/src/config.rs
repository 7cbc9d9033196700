//! Configs from a TOML path, a TOML string or the name of a shipped preset.

use std::path::PathBuf;

use magyq_eval::FilterConfig;
use magyq_filters::{ConfigError, Filter, overlay};
use pyo3::prelude::*;

use crate::errors::config_error;

use magyq_eval::shipped::{EMBEDDED, embedded_loader, presets as embedded};

/// A parsed config with the text and the name errors show for it.
pub(crate) struct LoadedConfig {
    pub(crate) cfg: FilterConfig,
    pub(crate) text: String,
    pub(crate) source: String,
}

impl LoadedConfig {
    /// Parses `text` (named `source` in errors) and builds it once, so that a bad value fails
    /// here and never in a run.
    pub(crate) fn parse(
        text: String,
        source: String,
    ) -> Result<(Self, Box<dyn Filter>), ConfigError> {
        // an embedded preset extends embedded configs only; a file or a text reads from disk
        let load: &overlay::Loader<'_> =
            if source.starts_with(EMBEDDED) { &embedded_loader } else { &overlay::disk_loader };
        let cfg = FilterConfig::from_toml_str_with(&text, &source, load)?;
        let filter = cfg.build().map_err(|e| ConfigError::spec_with(&source, &text, e, load))?;
        if let Some(input) = &cfg.input {
            input.validate().map_err(|e| ConfigError::spec_with(&source, &text, e, load))?;
        }
        Ok((Self { cfg, text, source }, filter))
    }
}

/// What a `config` argument names: a path, a TOML text or a preset.
pub(crate) enum ConfigArg {
    Path(PathBuf),
    Text(String),
    Preset(&'static str, &'static str),
}

/// Reads a `config` argument: an `os.PathLike` is a file; a `str` is a preset name, a TOML text
/// when it holds a line break or an `=`, and a file path otherwise.
pub(crate) fn config_arg(obj: &Bound<'_, PyAny>) -> PyResult<ConfigArg> {
    if let Ok(s) = obj.extract::<String>() {
        if let Some((_, path, text)) = embedded().find(|(n, _, _)| *n == s) {
            return Ok(ConfigArg::Preset(path, text));
        }
        if s.contains('\n') || s.contains('=') {
            return Ok(ConfigArg::Text(s));
        }
        return Ok(ConfigArg::Path(PathBuf::from(s)));
    }
    obj.extract::<PathBuf>().map(ConfigArg::Path).map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(format!(
            "config must be a preset name, a TOML string or a path, not {}",
            obj.get_type().name().map_or_else(|_| "?".to_owned(), |n| n.to_string())
        ))
    })
}

/// Loads and builds a config argument; errors are `magyq.ConfigError` with the CLI's message.
pub(crate) fn load(py: Python<'_>, arg: ConfigArg) -> PyResult<(LoadedConfig, Box<dyn Filter>)> {
    let (text, source) = match arg {
        ConfigArg::Preset(path, text) => (text.to_owned(), format!("{EMBEDDED}{path}")),
        ConfigArg::Text(text) => (text, "<string>".to_owned()),
        ConfigArg::Path(path) => {
            let file = path.display().to_string();
            match std::fs::read_to_string(&path) {
                Ok(text) => (text, file),
                Err(e) => {
                    let mut reason = e.to_string();
                    if e.kind() == std::io::ErrorKind::NotFound && !file.contains(['/', '\\', '.'])
                    {
                        reason.push_str(" (not a preset either: magyq.presets() lists them)");
                    }
                    return Err(config_error(py, &ConfigError::Read { file, reason }));
                }
            }
        }
    };
    LoadedConfig::parse(text, source).map_err(|e| config_error(py, &e))
}

/// The names of the shipped presets, for `magyq.Filter(name)`: every config of the repository's
/// `configs/` (embedded in the module) and `"tyrex/magyq"`, MAGYQ's phone preset, in the order
/// of `magyq_eval::shipped`.
#[pyfunction]
pub(crate) fn presets() -> Vec<&'static str> {
    embedded().map(|(n, _, _)| n).collect()
}

/// The TOML text of the shipped preset `name`.
#[pyfunction]
pub(crate) fn preset_toml(name: &str) -> PyResult<&'static str> {
    embedded().find(|(n, _, _)| *n == name).map(|(_, _, t)| t).ok_or_else(|| {
        pyo3::exceptions::PyKeyError::new_err(format!(
            "{name}: no such preset (magyq.presets(): {})",
            presets().join(", ")
        ))
    })
}

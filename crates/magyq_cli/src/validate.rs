//! `magyq validate`: parse and build configs.

use std::path::PathBuf;

use magyq_eval::FilterConfig;

use crate::CliError;

pub(crate) fn validate(configs: &[PathBuf]) -> Result<(), CliError> {
    for path in configs {
        let (cfg, filter) = FilterConfig::load_and_build(path).map_err(CliError::config)?;
        println!(
            "{}: ok (name={}, frame={}, {} diagnostic columns)",
            path.display(),
            cfg.name,
            cfg.frame,
            filter.diagnostic_names().len()
        );
    }
    Ok(())
}

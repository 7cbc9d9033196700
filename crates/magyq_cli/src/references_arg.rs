//! `--reference-dir`: folders of a peer's estimate CSVs, scored beside the configs.

use std::path::PathBuf;

use magyq_eval::compare::{ConfigEntry, ReferenceDir, check_reference_names};

use crate::CliError;

/// Opens every `--reference-dir` folder (a usage error, exit 2, when one is not a folder of
/// estimate CSVs or its name clashes with a config's or another reference's).
pub(crate) fn load_references(
    dirs: &[PathBuf],
    configs: &[ConfigEntry],
) -> Result<Vec<ReferenceDir>, CliError> {
    let refs = dirs
        .iter()
        .map(|d| {
            ReferenceDir::open(d)
                .map_err(|e| CliError::config(anyhow::anyhow!("--reference-dir: {e}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    check_reference_names(configs, &refs)
        .map_err(|e| CliError::config(anyhow::anyhow!("--reference-dir: {e}")))?;
    Ok(refs)
}

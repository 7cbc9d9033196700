//! The outputs of one command, checked before the run and published together at its end
//! ([`magyq_io::publish::OutputSet`]).
//!
//! Every command that writes files goes through [`Outputs`]: [`Outputs::declare`] each file,
//! [`Outputs::prepare`] with the inputs (refuses an output that is an input, removes stale
//! temporaries and says so on stderr), [`Outputs::add`] each staged file, [`Outputs::commit`].
//! A usage problem with an output (no such folder, a folder in its place, an input) is exit
//! code 2 and happens before anything is read; a failed write is exit code 1 and leaves every
//! existing output untouched.

use std::path::{Path, PathBuf};

use magyq_eval::compare::ConfigEntry;
use magyq_eval::{Recording, RecordingSource};
use magyq_io::IoError;
use magyq_io::publish::{OutputSet, Staged};

use crate::CliError;

/// The output files of one command.
pub(crate) struct Outputs {
    set: OutputSet,
    quiet: bool,
    stale_removed: usize,
    /// Outputs of one format: flag, path, format name and its extensions, checked at prepare.
    named: Vec<(&'static str, PathBuf, &'static str, &'static [&'static str])>,
}

/// True when `path`'s file name ends in one of `extensions` (`"json"`, any case).
pub(crate) fn has_extension(path: &Path, extensions: &[&str]) -> bool {
    let name = path.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase());
    name.is_some_and(|n| extensions.iter().any(|e| n.ends_with(&format!(".{e}"))))
}

/// An error about an output path: exit code 2 (what to fix is an argument).
fn usage(flag: Option<&str>, e: IoError) -> CliError {
    match flag {
        Some(f) => CliError::config(anyhow::anyhow!("{f} {e}")),
        None => CliError::config(e),
    }
}

impl Outputs {
    /// No outputs yet; with `quiet`, removed stale temporaries are not reported on stderr.
    pub(crate) fn new(quiet: bool) -> Self {
        Self { set: OutputSet::new(), quiet, stale_removed: 0, named: Vec::new() }
    }

    /// Declares an output file; `flag` names the option it came from in errors.
    pub(crate) fn declare(&mut self, flag: Option<&str>, path: &Path) -> Result<(), CliError> {
        self.set.declare(path).map_err(|e| usage(flag, e))
    }

    /// Declares an output written in one format: at [`Self::prepare`] (after the input check)
    /// a name without one of `extensions` is refused, so `--json out.csv` writes nothing.
    pub(crate) fn declare_format(
        &mut self,
        flag: &'static str,
        path: &Path,
        format: &'static str,
        extensions: &'static [&'static str],
    ) -> Result<(), CliError> {
        self.declare(Some(flag), path)?;
        self.named.push((flag, path.to_path_buf(), format, extensions));
        Ok(())
    }

    /// Creates `dir` (and its parents) for outputs declared in it.
    pub(crate) fn create_dir(dir: &Path) -> Result<(), CliError> {
        std::fs::create_dir_all(dir).map_err(|e| {
            CliError::config(anyhow::anyhow!("{}: cannot create folder: {e}", dir.display()))
        })
    }

    /// Refuses outputs that are one of `inputs`, then removes the stale temporaries beside the
    /// outputs (one line on stderr for each, unless quiet). Call before reading any input.
    pub(crate) fn prepare<P: AsRef<Path>>(
        &mut self,
        inputs: impl IntoIterator<Item = P>,
    ) -> Result<(), CliError> {
        self.set.refuse_inputs(inputs).map_err(CliError::config)?;
        for (flag, path, format, extensions) in &self.named {
            if !has_extension(path, extensions) {
                let names: Vec<String> = extensions.iter().map(|e| format!("*.{e}")).collect();
                let stdout = if *flag == "--json" { " (or - for stdout)" } else { "" };
                return Err(CliError::config(anyhow::anyhow!(
                    "{flag} {}: the output is {format}, name it {}{stdout}",
                    path.display(),
                    names.join(" or ")
                )));
            }
        }
        for t in self.set.remove_stale_temporaries() {
            if t.error.is_none() {
                self.stale_removed += 1;
            }
            if !self.quiet {
                eprintln!("{}{t}", if t.error.is_some() { "warning: " } else { "" });
            }
        }
        Ok(())
    }

    /// How many stale temporaries [`Self::prepare`] removed.
    pub(crate) fn stale_removed(&self) -> usize {
        self.stale_removed
    }

    /// Adds a finished output (published at [`Self::commit`]).
    pub(crate) fn add(&mut self, staged: Staged) -> Result<(), CliError> {
        self.set.add(staged).map_err(CliError::run)
    }

    /// Writes `bytes` as the finished output `target` (published at [`Self::commit`]).
    pub(crate) fn add_bytes(&mut self, target: &Path, bytes: &[u8]) -> Result<(), CliError> {
        let staged = magyq_io::publish::stage_bytes(target, bytes).map_err(CliError::run)?;
        self.add(staged)
    }

    /// Puts every finished output in place; returns them.
    pub(crate) fn commit(self) -> Result<Vec<PathBuf>, CliError> {
        self.set.commit().map_err(CliError::run)
    }
}

/// The files `recordings` are read from (in-memory recordings have none).
pub(crate) fn recording_files(recordings: &[Recording]) -> impl Iterator<Item = &Path> {
    recordings.iter().filter_map(|r| match &r.source {
        RecordingSource::File(p) => Some(p.as_path()),
        RecordingSource::Memory { .. } => None,
    })
}

/// The files `configs` were read from (a config embedded in the binary names no file, and
/// its `embedded:` source is no path that exists).
pub(crate) fn config_files(configs: &[ConfigEntry]) -> impl Iterator<Item = PathBuf> {
    configs.iter().filter(|c| !c.source.starts_with("embedded:")).map(|c| PathBuf::from(&c.source))
}

//! Finding a dataset's recordings and groups in its folder.

use std::path::{Path, PathBuf};

use magyq_eval::groups::{Groups, broad_groups, tyrex_groups, tyrex_gyro_biases, tyrex_trials};
use magyq_eval::report::Metric;
use magyq_eval::{Recording, collect_recordings};

use super::EvalArgs;
use crate::CliError;

/// The benchmark datasets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Dataset {
    /// BROAD (Laidig et al. 2021): RMSE over movement samples, truth in magnetic-north ENU.
    Broad,
    /// tyrex smartphones (Michel et al. 2017): mean error angle over 5–120 s.
    Tyrex,
    /// Oxford step counter (Salvi et al. 2018): detected vs ground-truth steps per walk
    /// (`magyq_pdr`; `--configs` takes one PDR config).
    Oxford,
    /// tyrex as a PDR benchmark: per trial and carrying mode, detected steps vs the steps
    /// visible in the Qualisys positions, and the track error (`--configs` takes one PDR config).
    TyrexPdr,
}

impl Dataset {
    /// Display name.
    pub(crate) fn title(self) -> &'static str {
        match self {
            Dataset::Broad => "BROAD",
            Dataset::Tyrex => "tyrex smartphones",
            Dataset::Oxford => "Oxford step counter",
            Dataset::TyrexPdr => "tyrex smartphones (PDR)",
        }
    }

    /// The metric of its tables (Oxford has its own step-count report and never gets here).
    pub(crate) fn metric(self) -> Metric {
        match self {
            Dataset::Broad | Dataset::Oxford => Metric::Broad,
            Dataset::Tyrex | Dataset::TyrexPdr => Metric::Tyrex,
        }
    }

    fn data_folder(self) -> &'static str {
        match self {
            Dataset::Broad => "csv",
            Dataset::Tyrex | Dataset::TyrexPdr => "merged_100hz",
            Dataset::Oxford => "validation",
        }
    }
}

/// Recordings, groups and notes of a dataset folder.
pub(crate) struct Prepared {
    pub recordings: Vec<Recording>,
    pub groups: Groups,
    /// What the report states about the protocol.
    pub notes: Vec<String>,
    /// Problems worth a warning (trials without metadata, …).
    pub warnings: Vec<String>,
}

fn eval_err(e: magyq_eval::EvalError) -> CliError {
    CliError::run(e)
}

/// The folder with the recordings: `<path>/csv` (BROAD) or `<path>/merged_100hz` (tyrex)
/// when it exists, else `<path>` itself.
pub(crate) fn recordings_folder(path: &Path, dataset: Dataset) -> PathBuf {
    let sub = path.join(dataset.data_folder());
    if sub.is_dir() { sub } else { path.to_path_buf() }
}

pub(crate) fn prepare(args: &EvalArgs) -> Result<Prepared, CliError> {
    if !args.path.is_dir() {
        return Err(CliError::config(anyhow::anyhow!(
            "--path {}: not a folder (give the {} dataset folder)",
            args.path.display(),
            args.dataset.title()
        )));
    }
    let folder = recordings_folder(&args.path, args.dataset);
    let mut recordings = collect_recordings(&[folder]).map_err(eval_err)?;
    if !args.trials.is_empty() {
        recordings.retain(|r| args.trials.iter().any(|t| r.name.contains(t.as_str())));
        if recordings.is_empty() {
            return Err(CliError::config(anyhow::anyhow!(
                "--trials {:?}: no trial matches",
                args.trials
            )));
        }
    }
    let names: Vec<String> = recordings.iter().map(|r| r.name.clone()).collect();
    let meta = args.path.join("trials.json");
    let mut notes = Vec::new();
    let mut warnings = Vec::new();
    let groups = if !meta.is_file() {
        warnings.push(format!("{}: missing, no group means", meta.display()));
        Groups { groups: Vec::new(), unknown: Vec::new() }
    } else {
        match args.dataset {
            Dataset::Broad => {
                notes.push("metric: BROAD RMSE (total / heading / inclination, degrees) over movement samples, NaN references skipped; group = mean of trial RMSEs".into());
                broad_groups(&meta, &names).map_err(eval_err)?
            }
            Dataset::Tyrex => {
                notes.push("metric: tyrex mean error angle (degrees) over rows with ref_valid = 1 and 5 s ≤ t ≤ 120 s, reference rotated to magnetic north by the declination (+1.47°); group = mean of trial means".into());
                let trials = tyrex_trials(&meta).map_err(eval_err)?;
                if !args.raw_gyro {
                    let cal = args.path.join("calibration_gyro_bias.json");
                    if cal.is_file() {
                        let biases = tyrex_gyro_biases(&trials, &cal).map_err(eval_err)?;
                        for r in &mut recordings {
                            r.gyro_bias_rad_s = biases.get(&r.name).copied();
                        }
                        notes.push("iOS trials: the static-calibration gyro bias of calibration_gyro_bias.json is subtracted (dataset README; --raw-gyro to skip)".into());
                    } else {
                        warnings.push(format!(
                            "{}: missing, iOS gyro bias not corrected",
                            cal.display()
                        ));
                    }
                }
                tyrex_groups(&trials, &names)
            }
            Dataset::Oxford | Dataset::TyrexPdr => {
                return Err(CliError::config(anyhow::anyhow!(
                    "{} is scored by its own step and track report, not an attitude metric",
                    args.dataset.title()
                )));
            }
        }
    };
    if !groups.unknown.is_empty() {
        warnings.push(format!(
            "trials not in trials.json (in no group): {}",
            groups.unknown.join(", ")
        ));
    }
    Ok(Prepared { recordings, groups, notes, warnings })
}

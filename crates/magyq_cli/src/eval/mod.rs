//! `magyq eval`: the full benchmark on a dataset folder (BROAD or tyrex), with group means,
//! markdown, JSON and bar charts written to an output folder.

pub(crate) mod dataset;
mod outputs;

use std::path::PathBuf;

use magyq_eval::compare::{CompareOptions, compare};

use crate::CliError;
use crate::compare::fail_on_errors;
use crate::configs_arg::load_configs;
use crate::outputs::{Outputs, config_files, recording_files};
use crate::progress::RunBar;
use crate::references_arg::load_references;
use crate::shipped::{TYREX_PRESETS, tyrex_configs};

pub use dataset::Dataset;

/// Arguments of `magyq eval`.
#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// Which benchmark: `broad` (BROAD RMSE, trials.json groups) or `tyrex` (mean error angle
    /// over 5–120 s, declination applied, `ref_valid` rows).
    #[arg(long, value_enum)]
    pub dataset: Dataset,
    /// The dataset folder (laid out as in shared/data: BROAD `csv/` + `trials.json`; tyrex
    /// `merged_100hz/` + `trials.json` + `calibration_gyro_bias.json`).
    #[arg(long)]
    pub path: PathBuf,
    /// Filter configs (files or folders); default: the shipped configs, for tyrex with the
    /// presets of configs/tyrex/ in place of the filters that wait for a static start.
    #[arg(long, num_args = 1..)]
    pub configs: Vec<PathBuf>,
    /// Output folder for report.md, report.json and the SVG charts (all published together
    /// after the runs).
    #[arg(long, default_value = "magyq-eval")]
    pub out: PathBuf,
    /// Also write the JSON report here (`-` = stdout, then no table is printed).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// tyrex: do not subtract the iOS gyro calibration (calibration_gyro_bias.json).
    #[arg(long)]
    pub raw_gyro: bool,
    /// Only trials whose name contains this text (repeatable).
    #[arg(long)]
    pub trials: Vec<String>,
    /// A folder of another estimator's estimate CSVs, `<trial>.csv` each (e.g. from
    /// tools/peers/vqf_estimates.py), scored with the same metric as one more column named by
    /// their `filter=` (repeatable); a missing or mismatched file is a failed run of that column.
    #[arg(long = "reference-dir", value_name = "DIR")]
    pub reference_dir: Vec<PathBuf>,
    /// `--input-map`, `--topics`: the recordings' mapping over each config's `[input]`.
    #[command(flatten)]
    pub input_map: crate::InputMapArgs,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
    /// Also list K seeded folds by recording with per-fold means (cv.md, cv.json in --out).
    #[arg(long)]
    pub cv: Option<usize>,
    /// Seed of the `--cv` fold assignment.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Tune instead: run `magyq tune` with this search spec on the dataset (with `--cv K`,
    /// the tuning CV protocol; files as `magyq tune` writes them into `--out`).
    #[arg(long, conflicts_with = "configs")]
    pub search: Option<PathBuf>,
}

pub(crate) fn run(args: &EvalArgs) -> Result<(), CliError> {
    if matches!(args.dataset, Dataset::Oxford | Dataset::TyrexPdr) {
        if args.search.is_some() || args.cv.is_some() || !args.reference_dir.is_empty() {
            return Err(CliError::config(anyhow::anyhow!(
                "--dataset {}: --search, --cv and --reference-dir are for attitude datasets (the step-count report has its own held-out columns)",
                if args.dataset == Dataset::Oxford { "oxford" } else { "tyrex-pdr" }
            )));
        }
        return if args.dataset == Dataset::Oxford {
            crate::pdr::oxford_eval::run(args)
        } else {
            crate::pdr::tyrex_eval::run(args)
        };
    }
    if let Some(spec) = &args.search {
        return crate::tune::run_from_eval(args, spec);
    }
    let tyrex_defaults = args.configs.is_empty() && args.dataset == Dataset::Tyrex;
    let mapping = args.input_map.load()?;
    let mut configs = if tyrex_defaults {
        tyrex_configs().map_err(CliError::config)?
    } else {
        load_configs(&args.configs)?
    };
    for c in &mut configs {
        c.config.input = mapping.apply(c.config.input.take());
    }
    let references = load_references(&args.reference_dir, &configs)?;
    let mut prepared = dataset::prepare(args)?;
    crate::fixed_cv::check(args.cv, prepared.recordings.len())?;
    let mut files = Outputs::new(args.quiet);
    outputs::declare(args, &prepared, &mut files)?;
    let metadata = ["trials.json", "calibration_gyro_bias.json"].map(|f| args.path.join(f));
    let inputs: Vec<PathBuf> = recording_files(&prepared.recordings)
        .map(PathBuf::from)
        .chain(config_files(&configs))
        .chain(metadata)
        .chain(mapping.file.clone())
        .collect();
    files.prepare(&inputs)?;
    if tyrex_defaults {
        let presets: Vec<&str> = TYREX_PRESETS.iter().map(|(p, _)| *p).collect();
        prepared.notes.push(format!(
            "configs: the shipped ones, with the tyrex presets {} in place of their base (no static start in 41 of 42 trials: they start from the current sample after 1 s)",
            presets.join(", ")
        ));
    }
    for note in &prepared.warnings {
        if !args.quiet {
            eprintln!("warning: {note}");
        }
    }
    for r in &references {
        prepared.notes.push(format!(
            "reference column {}: estimates read from {}/<trial>.csv, scored like the configs",
            r.name,
            r.dir.display()
        ));
    }
    let columns = configs.len() + references.len();
    let bar = RunBar::new((columns * prepared.recordings.len()) as u64, args.quiet);
    let opts = CompareOptions {
        tyrex_metric: args.dataset == Dataset::Tyrex,
        progress: Some(&bar),
        references: &references,
        ..Default::default()
    };
    let report = compare(&configs, &prepared.recordings, &opts);
    bar.finish();
    outputs::write(args, &prepared, &report, files)?;
    if let Some(k) = args.cv {
        crate::fixed_cv::write_eval(args, k, &report)?;
    }
    fail_on_errors(&report)
}

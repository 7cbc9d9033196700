//! `magyq compare`: every config on every recording, one table.

use std::path::PathBuf;

use magyq_eval::collect_recordings;
use magyq_eval::compare::{CompareOptions, CompareReport, compare};
use magyq_eval::report::{Metric, compare_markdown};

use crate::CliError;
use crate::configs_arg::load_configs;
use crate::fixed_cv::fixed_cv;
use crate::json_out::{self, is_stdout};
use crate::outputs::{Outputs, config_files, recording_files};
use crate::progress::RunBar;
use crate::references_arg::load_references;

/// Arguments of `magyq compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// Filter configs (TOML files, or folders of them); default: the shipped configs.
    #[arg(long, num_args = 1..)]
    pub configs: Vec<PathBuf>,
    /// Recordings: files, or folders whose `*.csv`, `*.csv.gz`, `*.mcap` are all taken.
    #[arg(long, num_args = 1.., required = true)]
    pub input: Vec<PathBuf>,
    /// Also write the results as JSON to this file (`-` = stdout, then no table is printed);
    /// refused when it is one of the inputs or configs.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Also score with the tyrex metric (mean error angle over the scored samples).
    #[arg(long)]
    pub tyrex_metric: bool,
    /// A folder of another estimator's estimate CSVs, `<recording>.csv` each (e.g. from
    /// tools/peers/vqf_estimates.py), scored as one more column named by their `filter=`
    /// (repeatable); a missing or mismatched file is a failed run of that column.
    #[arg(long = "reference-dir", value_name = "DIR")]
    pub reference_dir: Vec<PathBuf>,
    /// `--input-map`, `--topics`: the recordings' mapping over each config's `[input]`.
    #[command(flatten)]
    pub input_map: crate::InputMapArgs,
    /// Print nothing but errors (and the JSON if `--json -`).
    #[arg(long)]
    pub quiet: bool,
    /// Also list K seeded folds by recording with per-fold means (nothing is fitted).
    #[arg(long)]
    pub cv: Option<usize>,
    /// Seed of the `--cv` fold assignment.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Fails (exit 1) when any run failed, after everything was printed and written.
pub(crate) fn fail_on_errors(report: &CompareReport) -> Result<(), CliError> {
    let failures = report.failures();
    match failures.first() {
        None => Ok(()),
        Some((rec, cfg, e)) => Err(CliError::run(anyhow::anyhow!(
            "{} of {} runs failed (the tables list them); first: {cfg} on {rec}: {e}",
            failures.len(),
            report.recordings.len() * report.configs.len()
        ))),
    }
}

pub(crate) fn run(args: &CompareArgs) -> Result<(), CliError> {
    let mapping = args.input_map.load()?;
    let mut configs = load_configs(&args.configs)?;
    for c in &mut configs {
        c.config.input = mapping.apply(c.config.input.take());
    }
    let references = load_references(&args.reference_dir, &configs)?;
    let recordings = collect_recordings(&args.input).map_err(CliError::run)?;
    crate::fixed_cv::check(args.cv, recordings.len())?;
    let mut outputs = Outputs::new(args.quiet);
    json_out::declare(&mut outputs, args.json.as_deref())?;
    let inputs: Vec<PathBuf> = recording_files(&recordings)
        .map(PathBuf::from)
        .chain(config_files(&configs))
        .chain(mapping.file.clone())
        .collect();
    outputs.prepare(&inputs)?;
    let columns = configs.len() + references.len();
    let bar = RunBar::new((columns * recordings.len()) as u64, args.quiet);
    let opts = CompareOptions {
        tyrex_metric: args.tyrex_metric,
        progress: Some(&bar),
        references: &references,
        ..Default::default()
    };
    let report = compare(&configs, &recordings, &opts);
    bar.finish();
    let metric = if args.tyrex_metric { Metric::Tyrex } else { Metric::Broad };
    let cv = args.cv.map(|k| fixed_cv(&report, k, args.seed, metric)).transpose()?;
    let json = match &args.json {
        Some(target) => {
            #[derive(serde::Serialize)]
            struct Json<'a> {
                #[serde(flatten)]
                report: &'a CompareReport,
                means: Vec<magyq_eval::compare::ConfigMeans>,
                #[serde(skip_serializing_if = "Option::is_none")]
                cv: Option<&'a crate::fixed_cv::FixedCv>,
                /// Stale temporaries of killed runs removed beside the outputs.
                stale_temporaries_removed: usize,
            }
            let value = Json {
                report: &report,
                means: report.means(),
                cv: cv.as_ref(),
                stale_temporaries_removed: outputs.stale_removed(),
            };
            let text = json_out::to_text(&value)?;
            json_out::stage_or_hold(&mut outputs, Some(target), &text)?;
            Some(text)
        }
        None => None,
    };
    outputs.commit()?;
    if !args.quiet && !is_stdout(args.json.as_deref()) {
        print!("{}", compare_markdown(&report));
        if let Some(cv) = &cv {
            print!("\n{}", crate::fixed_cv::markdown(cv));
        }
    }
    if let Some(text) = &json {
        json_out::print_if_stdout(args.json.as_deref(), text)?;
    }
    fail_on_errors(&report)
}

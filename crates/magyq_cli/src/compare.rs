//! `magyq compare`: every config on every recording, one table.

use std::path::{Path, PathBuf};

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
    /// Run only shard I of N (0 ≤ I < N) of the (recording, config) pairs and write them as a
    /// JSON part to `--json`; `magyq merge` builds the unsharded table and JSON from the N parts.
    #[arg(long, value_name = "I/N", requires = "json", conflicts_with_all = ["cv", "reference_dir"])]
    pub shard: Option<crate::shard::Shard>,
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
    if let Some(shard) = args.shard {
        return run_shard(args, shard, &configs, &recordings, mapping.file.clone());
    }
    crate::fixed_cv::check(args.cv, recordings.len())?;
    let outputs = prepare_outputs(args, &recordings, &configs, mapping.file.clone())?;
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
    emit(outputs, &report, cv.as_ref(), args.json.as_deref(), args.quiet)
}

/// The end of `compare` and `merge`: the JSON staged and committed with the other outputs, the
/// table (and CV) printed unless the JSON goes to stdout, and the runs' failures as the error.
fn emit(
    mut outputs: Outputs,
    report: &CompareReport,
    cv: Option<&crate::fixed_cv::FixedCv>,
    json: Option<&Path>,
    quiet: bool,
) -> Result<(), CliError> {
    let text = match json {
        Some(target) => {
            let text = report_json(report, cv, outputs.stale_removed())?;
            json_out::stage_or_hold(&mut outputs, Some(target), &text)?;
            Some(text)
        }
        None => None,
    };
    outputs.commit()?;
    if !quiet && !is_stdout(json) {
        print!("{}", compare_markdown(report));
        if let Some(cv) = cv {
            print!("\n{}", crate::fixed_cv::markdown(cv));
        }
    }
    if let Some(text) = &text {
        json_out::print_if_stdout(json, text)?;
    }
    fail_on_errors(report)
}

/// The outputs of `compare` (its `--json`), checked against every input it reads.
fn prepare_outputs(
    args: &CompareArgs,
    recordings: &[magyq_eval::Recording],
    configs: &[magyq_eval::compare::ConfigEntry],
    map_file: Option<PathBuf>,
) -> Result<Outputs, CliError> {
    let mut outputs = Outputs::new(args.quiet);
    json_out::declare(&mut outputs, args.json.as_deref())?;
    let inputs: Vec<PathBuf> = recording_files(recordings)
        .map(PathBuf::from)
        .chain(config_files(configs))
        .chain(map_file)
        .collect();
    outputs.prepare(&inputs)?;
    Ok(outputs)
}

/// The JSON of a comparison (`compare --json`, and `merge --json` of its shards).
pub(crate) fn report_json(
    report: &CompareReport,
    cv: Option<&crate::fixed_cv::FixedCv>,
    stale_temporaries_removed: usize,
) -> Result<String, CliError> {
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
    let value = Json { report, means: report.means(), cv, stale_temporaries_removed };
    json_out::to_text(&value)
}

/// `compare --shard I/N`: the shard's pairs, grouped by recordings that run the same configs,
/// written as a part to `--json`.
fn run_shard(
    args: &CompareArgs,
    shard: crate::shard::Shard,
    configs: &[magyq_eval::compare::ConfigEntry],
    recordings: &[magyq_eval::Recording],
    map_file: Option<PathBuf>,
) -> Result<(), CliError> {
    use magyq_eval::compare::{ConfigEntry, ConfigInfo};
    let mut outputs = prepare_outputs(args, recordings, configs, map_file)?;
    let columns = configs.len();
    let mut groups: Vec<(Vec<usize>, Vec<usize>)> = Vec::new();
    for r in 0..recordings.len() {
        let cols = shard.columns_of(r, columns);
        if cols.is_empty() {
            continue;
        }
        match groups.iter_mut().find(|(c, _)| *c == cols) {
            Some((_, recs)) => recs.push(r),
            None => groups.push((cols, vec![r])),
        }
    }
    let pairs: usize = groups.iter().map(|(c, r)| c.len() * r.len()).sum();
    let bar = RunBar::new(pairs as u64, args.quiet);
    let opts = CompareOptions {
        tyrex_metric: args.tyrex_metric,
        progress: Some(&bar),
        ..Default::default()
    };
    let mut reports = Vec::new();
    let mut failed = Vec::new();
    for (cols, recs) in &groups {
        let subset = cols
            .iter()
            .map(|&c| {
                let e = &configs[c];
                let mut copy =
                    ConfigEntry::from_toml(&e.toml, &e.source).map_err(CliError::config)?;
                copy.config.input = e.config.input.clone();
                Ok(copy)
            })
            .collect::<Result<Vec<_>, CliError>>()?;
        let recs_subset: Vec<magyq_eval::Recording> =
            recs.iter().map(|&r| recordings[r].clone()).collect();
        let part = compare(&subset, &recs_subset, &opts);
        for (rec, e) in part.failures().iter().map(|(r, c, e)| (format!("{c} on {r}"), *e)) {
            failed.push(format!("{rec}: {e}"));
        }
        reports.extend(recs.iter().copied().zip(part.recordings));
    }
    bar.finish();
    reports.sort_by_key(|(i, _)| *i);
    let infos: Vec<ConfigInfo> = configs
        .iter()
        .map(|c| ConfigInfo { name: c.name.clone(), source: c.source.clone(), reference: false })
        .collect();
    let names = recordings.iter().map(|r| r.name.clone()).collect();
    let text = crate::shard::part_json(shard, args.tyrex_metric, &infos, names, reports)?;
    json_out::stage_or_hold(&mut outputs, args.json.as_deref(), &text)?;
    outputs.commit()?;
    json_out::print_if_stdout(args.json.as_deref(), &text)?;
    if !args.quiet && !is_stdout(args.json.as_deref()) {
        println!(
            "shard {shard}: {pairs} of {} runs{}",
            columns * recordings.len(),
            args.json.as_ref().map_or_else(String::new, |p| format!(" -> {}", p.display()))
        );
    }
    match failed.first() {
        None => Ok(()),
        Some(first) => Err(CliError::run(anyhow::anyhow!(
            "{} of {pairs} runs of shard {shard} failed (the part lists them); first: {first}",
            failed.len()
        ))),
    }
}

/// `magyq merge PARTS…`: the table and JSON of the unsharded comparison.
pub(crate) fn run_merge(args: &crate::shard::MergeArgs) -> Result<(), CliError> {
    let (report, _tyrex) = crate::shard::merge_parts(&args.parts)?;
    let mut outputs = Outputs::new(args.quiet);
    json_out::declare(&mut outputs, args.json.as_deref())?;
    outputs.prepare(&args.parts)?;
    emit(outputs, &report, None, args.json.as_deref(), args.quiet)
}

//! `magyq run`: one config on one recording.
//!
//! The input layout is recognised from the file (MCAP by its magic bytes or `.mcap`, CSV by its
//! header, or the config's `[input.csv]` mapping); the output format follows the output's
//! extension (`.csv`: the estimate CSV contract, `.mcap`: Foxglove-viewable MCAP).

use std::path::PathBuf;

use magyq_eval::FilterConfig;
use magyq_eval::{RunError, RunReport, run_filter};
use magyq_filters::{Filter, FilterError, unmet_needs};
use magyq_io::{
    InputSpec, OutputFormat, OutputHeader, ReaderStats, RecordSource, create_output,
    open_input_with,
};

use crate::CliError;
use crate::outputs::Outputs;

/// Arguments of `magyq run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Filter config (TOML); its optional `[input]` table maps the recording to sensors.
    #[arg(long)]
    pub config: PathBuf,
    /// Input recording: MCAP (ROS 2 Imu / MagneticField) or a ROS 2 bag folder of MCAP files,
    /// or CSV / CSV.gz (BROAD, tyrex, x-io Fusion, or any layout through `[input.csv]`).
    #[arg(long)]
    pub input: PathBuf,
    /// Output: `.csv` (estimate CSV) or `.mcap` (Foxglove); written to a temporary file and
    /// renamed together with the plot at the end, so a failed run leaves no partial file and
    /// keeps an existing one. Refused when it is the input or the config.
    #[arg(long)]
    pub output: PathBuf,
    /// Also draw the run as SVG: attitude vs truth, heading error, bias estimates, detector
    /// flags and gated updates on one time axis.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// `--input-map`, `--topics`: the recording's mapping over the config's `[input]`.
    #[command(flatten)]
    pub input_map: crate::InputMapArgs,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
}

pub(crate) fn run(args: &RunArgs) -> Result<(), CliError> {
    let (mut cfg, mut filter) =
        FilterConfig::load_and_build(&args.config).map_err(CliError::config)?;
    let mapping = args.input_map.load()?;
    cfg.input = mapping.apply(cfg.input.take());
    let spec = cfg.input.clone().unwrap_or_default();
    let config_name = args.config.display();
    spec.validate().map_err(|e| CliError::config(anyhow::anyhow!("{config_name}: {e}")))?;
    let format = OutputFormat::from_path(&args.output).map_err(CliError::config)?;
    crate::run_plot::check(args.plot.as_deref())?;
    // every output checked, none of them an input, before the recording is opened
    let mut outputs = Outputs::new(args.quiet);
    outputs.declare(Some("--output"), &args.output)?;
    if let Some(p) = &args.plot {
        outputs.declare(Some("--plot"), p)?;
    }
    let inputs = [&args.config, &args.input].into_iter().chain(mapping.file.as_ref());
    outputs.prepare(inputs)?;
    let mut source = open_input_with(&args.input, &spec).map_err(CliError::run)?;
    check_sensors(filter.as_ref(), source.as_ref(), &args.input.display().to_string())?;
    let names = filter.diagnostic_names().to_vec();
    let config_toml = cfg.to_toml().ok();
    let input_name = args.input.display().to_string();
    let header = OutputHeader {
        version: env!("CARGO_PKG_VERSION"),
        filter: &cfg.name,
        frame: cfg.frame,
        diagnostic_names: &names,
        config_toml: config_toml.as_deref(),
        input: &input_name,
    };
    let mut plot = crate::run_plot::start(args.plot.as_deref(), &names, cfg.frame);
    let mut sink = create_output(&args.output, &header).map_err(CliError::run)?;
    let result = run_filter(filter.as_mut(), source.by_ref(), |record, est, diag| {
        if let Some(p) = plot.as_mut() {
            p.push(record, est, diag);
        }
        sink.write(record, est.q_nav_from_body.as_ref(), diag)
    });
    let report = result.map_err(|e| run_error(e, &input_name, &source.stats(), &spec))?;
    let stats = source.stats();
    // a run that never initialised has no estimate to publish: its staged output is dropped
    if let Some(why) = filter.why_not_initialised() {
        let note = sensor_note(&stats, &spec).map_or_else(String::new, |n| format!("; {n}"));
        return Err(CliError::run(anyhow::anyhow!(
            "{input_name}: filter {} never initialised over {} samples: {why}{note}",
            cfg.name,
            report.rows
        )));
    }
    let staged = sink.finish(&summary_pairs(&report, &stats, &source.describe()));
    outputs.add(staged.map_err(CliError::run)?)?;
    if let (Some(path), Some(recorder)) = (args.plot.as_deref(), plot) {
        let title = format!("{} on {}", cfg.name, input_name);
        outputs.add(crate::run_plot::finish(path, recorder, &title)?)?;
    }
    // the estimates and the plot appear together, or neither does
    outputs.commit()?;
    if !args.quiet {
        print_summary(args, &cfg.name, format, &report, source.as_ref());
        if let Some(path) = &args.plot {
            println!("plot: {}", path.display());
        }
    }
    Ok(())
}

/// Refuses an input whose mapping lacks a sensor the filter needs (before the run).
fn check_sensors(
    filter: &dyn Filter,
    source: &dyn RecordSource,
    input: &str,
) -> Result<(), CliError> {
    let Some(provided) = source.sensors() else { return Ok(()) };
    let unmet = unmet_needs(filter, provided);
    if unmet.is_empty() {
        return Ok(());
    }
    let needs: Vec<String> =
        unmet.iter().map(|n| format!("the {} {}", n.sensor, n.reason)).collect();
    Err(CliError::run(anyhow::anyhow!(
        "{input}: filter {} needs {}, but the input provides {} ({}); map the missing sensor in \
         the config's [input] table (csv columns or MCAP topics) or choose another filter",
        filter.name(),
        needs.join(" and "),
        provided,
        source.describe()
    )))
}

/// The error of a failed run; a filter error gets a note on sensors the input never delivered.
fn run_error(e: RunError, input: &str, stats: &ReaderStats, spec: &InputSpec) -> CliError {
    match e {
        RunError::Filter { ref source, .. } => {
            let note = match source {
                FilterError::Init(_) | FilterError::MissingSensor { .. } => {
                    sensor_note(stats, spec)
                }
                _ => None,
            };
            let note = note.map_or_else(String::new, |n| format!("; {n}"));
            CliError::run(anyhow::anyhow!("{input}: {e}{note}"))
        }
        other => CliError::run(other),
    }
}

/// Which sensors never arrived (or arrive alone), for an initialisation that failed.
fn sensor_note(s: &ReaderStats, spec: &InputSpec) -> Option<String> {
    if s.rows == 0 {
        return Some("the input delivered no samples".to_owned());
    }
    let never: Vec<&str> = [
        ("gyroscope", s.missing_gyro),
        ("accelerometer", s.missing_acc),
        ("magnetometer", s.missing_mag),
    ]
    .into_iter()
    .filter(|(_, missing)| *missing == s.rows)
    .map(|(name, _)| name)
    .collect();
    if !never.is_empty() {
        return Some(format!(
            "the input never delivered a {} reading (0 of {} samples); check the [input] mapping",
            never.join(" or "),
            s.rows
        ));
    }
    let exact = matches!(spec.sync, magyq_io::SyncPolicy::Exact | magyq_io::SyncPolicy::Auto);
    if s.missing_gyro > 0 && exact {
        return Some(format!(
            "{} of {} samples have no gyroscope reading (sensors at different times): the \
             static-period initialisation needs one at every sample; try [input] sync = \"imu\" or \"nearest\"",
            s.missing_gyro, s.rows
        ));
    }
    None
}

/// The run's counters as text pairs (the MCAP output stores them as metadata).
fn summary_pairs(report: &RunReport, stats: &ReaderStats, input: &str) -> Vec<(String, String)> {
    let mut v = vec![
        ("input".to_owned(), input.to_owned()),
        ("rows".to_owned(), report.rows.to_string()),
        (
            "initialised_at".to_owned(),
            report.summary.initialised_at.map_or_else(|| "never".to_owned(), |i| i.to_string()),
        ),
        ("filter_ns_per_sample".to_owned(), format!("{:.0}", report.ns_per_sample())),
    ];
    v.extend(report.summary.counters.iter().map(|(n, c)| (format!("filter.{n}"), c.to_string())));
    let reader = [
        ("missing_gyro", stats.missing_gyro),
        ("missing_acc", stats.missing_acc),
        ("missing_mag", stats.missing_mag),
        ("missing_truth", stats.missing_truth),
    ];
    let reader = reader.into_iter().chain(stats.policy_counters());
    v.extend(reader.map(|(n, c)| (format!("input.{n}"), c.to_string())));
    if let Some(s) = &report.score {
        v.push(("broad_total_rmse_deg".to_owned(), s.total_rmse_deg.to_string()));
        v.push(("broad_heading_rmse_deg".to_owned(), s.heading_rmse_deg.to_string()));
        v.push(("broad_inclination_rmse_deg".to_owned(), s.inclination_rmse_deg.to_string()));
        v.push(("broad_scored_samples".to_owned(), s.n_scored.to_string()));
    }
    v
}

fn print_summary(
    args: &RunArgs,
    filter: &str,
    format: OutputFormat,
    report: &RunReport,
    source: &dyn RecordSource,
) {
    let kind = match format {
        OutputFormat::Csv => "estimate CSV",
        OutputFormat::Mcap => "MCAP",
    };
    println!(
        "{} -> {} ({kind}, {} rows, filter {filter})",
        args.input.display(),
        args.output.display(),
        report.rows
    );
    println!("input: {}", source.describe());
    if let Some(i) = report.summary.initialised_at {
        println!("initialised at sample {i}");
    }
    println!("filter time: {:.0} ns/sample", report.ns_per_sample());
    for (name, count) in report.summary.counters.iter().filter(|(_, c)| *c > 0) {
        println!("  {name}: {count}");
    }
    let stats = source.stats();
    println!(
        "input: {} rows; missing gyro {}, acc {}, mag {}, truth {}",
        stats.rows, stats.missing_gyro, stats.missing_acc, stats.missing_mag, stats.missing_truth
    );
    for (name, count) in stats.policy_counters() {
        println!("  input {name}: {count}");
    }
    if let Some(s) = &report.score {
        println!(
            "{}: total {:.2}°, heading {:.2}°, inclination {:.2}° ({} without truth, {} before \
             initialisation)",
            source.score_mask().describe(s.n_scored),
            s.total_rmse_deg,
            s.heading_rmse_deg,
            s.inclination_rmse_deg,
            s.n_missing_truth,
            s.n_missing_estimate
        );
    }
}

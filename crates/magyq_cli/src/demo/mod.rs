//! `magyq demo`: every shipped config on the bundled real recordings (BROAD fixtures) and a
//! simulated walk, the comparison table, a heading-error plot per recording and one MCAP per
//! recording with every filter's estimates, in `./magyq-demo/`. Needs no files and no flags
//! when started from the repository root.

mod data;
mod extra;
mod pdr;
mod plots;
mod sinks;

use std::path::PathBuf;

use magyq_eval::Recording;
use magyq_eval::compare::{CompareOptions, compare};
use magyq_eval::report::compare_markdown;

use crate::CliError;
use crate::compare::fail_on_errors;
use crate::json_out::{self, is_stdout};
use crate::outputs::{Outputs, recording_files};
use crate::progress::RunBar;
use crate::shipped::shipped_configs;

pub use extra::{WALK_SCENARIO, extra_recordings, simulated_walk};
pub use sinks::EstimateFormat;

/// Why two shipped configs are far off on the simulated walk.
const REFERENCE_CODE_NOTE: &str = "The `*_reference_code` configs reproduce BROAD's published \
runs, including the example code's start quaternion, which is the inverse rotation: right only \
near BROAD's starting pose, up to 180° off elsewhere (the simulated walk). `madgwick` and \
`mahony` are the same filters started from the TRIAD of the first sample.";

/// Arguments of `magyq demo` (all optional).
#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// Output folder.
    #[arg(long, default_value = "magyq-demo")]
    pub out: PathBuf,
    /// Folder of BROAD recordings; default `$MAGYQ_DATA`, else `tests/data/broad` under the
    /// current directory.
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Run only the shipped configs with these names (repeatable).
    #[arg(long)]
    pub only: Vec<String>,
    /// Format of the estimate files (MCAP: one per recording with every filter; CSV: one per
    /// run).
    #[arg(long, value_enum, default_value_t = EstimateFormat::Mcap)]
    pub estimates: EstimateFormat,
    /// Estimate files hold at most this many samples per second (0 = every sample).
    #[arg(long, default_value_t = 50.0)]
    pub estimate_rate_hz: f64,
    /// Also write the comparison as JSON here (`-` = stdout).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Leave out the simulated walk (only the recordings of the data folder).
    #[arg(long)]
    pub no_sim: bool,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
}

/// `magyq demo`: the bundled recordings plus [`extra_recordings`] (unless `--no-sim`).
pub(crate) fn run(args: &DemoArgs) -> Result<(), CliError> {
    let extra = if args.no_sim {
        Vec::new()
    } else {
        extra_recordings().map_err(|e| CliError::run(anyhow::anyhow!("simulated walk: {e}")))?
    };
    run_with(args, extra)
}

/// The demo on the bundled recordings followed by `extra` (e.g. simulated walks with truth).
pub fn run_with(args: &DemoArgs, extra: Vec<Recording>) -> Result<(), CliError> {
    let mut configs = shipped_configs().map_err(CliError::config)?;
    if !args.only.is_empty() {
        let known: Vec<String> = configs.iter().map(|c| c.name.clone()).collect();
        if let Some(bad) = args.only.iter().find(|n| !known.contains(n)) {
            return Err(CliError::config(anyhow::anyhow!(
                "--only {bad}: no shipped config has this name (shipped: {})",
                known.join(", ")
            )));
        }
        configs.retain(|c| args.only.contains(&c.name));
    }
    let folder = data::data_folder(args.data.as_deref())?;
    let mut recordings = data::bundled_recordings(&folder)?;
    recordings.extend(extra);
    if !(args.estimate_rate_hz >= 0.0 && args.estimate_rate_hz.is_finite()) {
        return Err(CliError::config(anyhow::anyhow!(
            "--estimate-rate-hz must be ≥ 0 (0 = every sample)"
        )));
    }
    let out = &args.out;
    let truth_frame = configs.first().map(|c| c.config.frame).unwrap_or_default();
    let factory = sinks::EstimateFiles::new(
        out.join("estimates"),
        args.estimates,
        args.estimate_rate_hz,
        truth_frame,
    );
    // every file the demo may write, checked against the recordings before any is read
    let mut outputs = Outputs::new(args.quiet);
    Outputs::create_dir(out)?;
    let md = out.join("comparison.md");
    let json = out.join("comparison.json");
    outputs.declare(None, &md)?;
    outputs.declare(None, &json)?;
    for rec in &recordings {
        outputs.declare(None, &plots::heading_plot_path(out, &rec.name))?;
    }
    if let Some(f) = &factory {
        f.declare(&mut outputs, &recordings, &configs)?;
    }
    json_out::declare(&mut outputs, args.json.as_deref())?;
    let pdr_svg = out.join("pdr_sim_walk.svg");
    if !args.no_sim {
        outputs.declare(None, &pdr_svg)?;
    }
    outputs.prepare(recording_files(&recordings))?;

    let bar = RunBar::new((configs.len() * recordings.len()) as u64, args.quiet);
    let opts = CompareOptions {
        trace_points: Some(1500),
        sinks: factory.as_ref().map(|f| f as &dyn magyq_eval::compare::SinkFactory),
        progress: Some(&bar),
        ..Default::default()
    };
    let report = compare(&configs, &recordings, &opts);
    bar.finish();
    let estimates = factory.as_ref().map(|f| f.describe(out));
    if let Some(f) = factory {
        for staged in f.finish()? {
            outputs.add(staged)?;
        }
    }
    let table = compare_markdown(&report);
    let pdr = if args.no_sim { None } else { pdr::pdr_demo(&configs)? };
    let pdr_text = pdr.as_ref().map_or(String::new(), |p| {
        format!(
            "\n## PDR on the simulated walk (paper §8.3, Figs 11–13)\n\nThe same detected steps and Eq 47 lengths ({{a, b}} fitted to the walk's known speed), heading from GyInt and from MAGYQ; track in `pdr_sim_walk.svg`.\n\n{}",
            p.table
        )
    });
    let text = format!(
        "# magyq demo\n\nEvery shipped config on {}.\n\n{table}\n{REFERENCE_CODE_NOTE}\n{pdr_text}",
        what_ran(&recordings, &folder)
    );
    if let Some(p) = &pdr {
        outputs.add_bytes(&pdr_svg, p.svg.as_bytes())?;
    }
    outputs.add_bytes(&md, text.as_bytes())?;
    #[derive(serde::Serialize)]
    struct Json<'a> {
        #[serde(flatten)]
        report: &'a magyq_eval::compare::CompareReport,
        /// Stale temporaries of killed runs removed beside the outputs.
        stale_temporaries_removed: usize,
    }
    let value = Json { report: &report, stale_temporaries_removed: outputs.stale_removed() };
    let json_text = json_out::to_text(&value)?;
    outputs.add_bytes(&json, json_text.as_bytes())?;
    json_out::stage_or_hold(&mut outputs, args.json.as_deref(), &json_text)?;
    let svgs = plots::heading_plots(out, &report, &mut outputs)?;
    // the table, the plots and the estimates appear together, or none of them does
    outputs.commit()?;
    json_out::print_if_stdout(args.json.as_deref(), &json_text)?;
    if !args.quiet && !is_stdout(args.json.as_deref()) {
        println!("magyq demo: {} configs on {}\n", configs.len(), what_ran(&recordings, &folder));
        print!("{table}");
        println!("\n{REFERENCE_CODE_NOTE}");
        println!("\nwrote to {}/:", out.display());
        println!("  comparison.md, comparison.json   the table above, and as JSON");
        for s in &svgs {
            println!(
                "  {}   heading error over time, one line per filter",
                s.strip_prefix(out).unwrap_or(s).display()
            );
        }
        if let Some(e) = &estimates {
            println!("  {e}");
        }
        if let Some(p) = &pdr {
            println!(
                "  pdr_sim_walk.svg   PDR track, same steps, GyInt vs MAGYQ heading (Figs 11–13)"
            );
            print!("\nPDR on the simulated walk:\n{}", p.table);
        }
    }
    fail_on_errors(&report)
}

/// "5 recordings: 4 from `tests/data/broad`, 1 simulated".
fn what_ran(recordings: &[Recording], folder: &std::path::Path) -> String {
    let simulated = recordings
        .iter()
        .filter(|r| matches!(r.source, magyq_eval::RecordingSource::Memory { .. }))
        .count();
    let files = recordings.len() - simulated;
    let plural = if recordings.len() == 1 { "" } else { "s" };
    let mut s =
        format!("{} recording{plural}: {files} from `{}`", recordings.len(), folder.display());
    if simulated > 0 {
        s.push_str(&format!(", {simulated} simulated"));
    }
    s
}

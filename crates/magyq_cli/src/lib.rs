//! The `magyq` command-line tool: run filters from TOML configs on recordings.
//!
//! Exit codes: 0 success, 1 run error (bad input data, numerical failure), 2 usage or config
//! error. Every error is one line naming what to fix.
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod allan;
mod calibrate;
mod calibrate_acc;
mod calibrate_input;
mod calibrate_mag;
mod compare;
mod configs_arg;
pub mod demo;
mod eval;
mod fixed_cv;
mod input_map_arg;
mod json_out;
mod outputs;
pub mod pdr;
pub mod print_default;
mod progress;
mod references_arg;
mod run;
mod run_plot;
mod shard;
pub mod shipped;
mod simulate;
mod tune;
mod validate;

pub use allan::AllanArgs;
pub use calibrate::{CalibrateArgs, CalibrateWhat};
pub use calibrate_acc::CalibrateAccArgs;
pub use calibrate_mag::CalibrateMagArgs;
pub use compare::CompareArgs;
pub use demo::DemoArgs;
pub use eval::EvalArgs;
pub use input_map_arg::InputMapArgs;
pub use pdr::PdrArgs;
pub use print_default::PrintDefaultArgs;
pub use run::RunArgs;
pub use shard::{MergeArgs, Shard};
pub use simulate::SimulateArgs;
pub use tune::TuneArgs;

/// Attitude and heading estimation with pluggable filters (MAGYQ and baselines).
#[derive(Debug, Parser)]
#[command(name = "magyq", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one filter config on one recording and write the estimates.
    Run(RunArgs),
    /// Check a config: parse it and build every part; prints the error with its key path.
    Validate {
        /// The TOML config files.
        #[arg(required = true)]
        configs: Vec<std::path::PathBuf>,
    },
    /// Run every shipped config on the bundled recordings: table, plots and estimates in
    /// ./magyq-demo/ (no files or flags needed from the repository root).
    Demo(DemoArgs),
    /// Run configs on recordings in parallel and print a table of BROAD errors and ns/sample.
    Compare(CompareArgs),
    /// Merge the JSON parts of `compare --shard I/N` into the unsharded table and JSON.
    Merge(MergeArgs),
    /// The full benchmark on a dataset folder (BROAD or tyrex): group means, markdown, JSON, charts.
    Eval(EvalArgs),
    /// Tune keys of a config on datasets: base, in-sample, K-fold CV and sensitivity scores.
    Tune(TuneArgs),
    /// Print the documented default TOML of a filter, process model, measurement model or detector.
    PrintDefault(PrintDefaultArgs),
    /// Simulate a scenario (configs/scenarios/*.toml) into a magyq-sim CSV or a ROS 2 bag (MCAP)
    /// that `run` reads.
    Simulate(SimulateArgs),
    /// Overlapping Allan deviation of a static recording: noise parameters (N, K, B) per axis and the TOML the configs take
    Allan(AllanArgs),
    /// Sensor corrections from a recording, printed as the `[input.calibration]` TOML every reader applies
    Calibrate(CalibrateArgs),
    /// Pedestrian dead reckoning: steps (accelerometer), Eq 47 lengths, heading from a filter
    /// config, the track; `pdr calibrate` fits {a, b, c}
    Pdr(PdrArgs),
}

/// An error with its exit code.
#[derive(Debug)]
pub struct CliError {
    /// 1 run error, 2 usage/config error.
    pub code: u8,
    /// One-line message.
    pub error: anyhow::Error,
}

impl CliError {
    pub(crate) fn config(error: impl Into<anyhow::Error>) -> Self {
        Self { code: 2, error: error.into() }
    }

    pub(crate) fn run(error: impl Into<anyhow::Error>) -> Self {
        Self { code: 1, error: error.into() }
    }
}

/// Parses the arguments, runs, prints errors and returns the exit code.
pub fn main_with_args<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) if !e.use_stderr() => {
            let _ = e.print(); // --help, --version
            return ExitCode::SUCCESS;
        }
        Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let _ = e.print(); // bare `magyq`: the command list
            return ExitCode::from(2);
        }
        Err(e) => {
            eprintln!("{}", one_line_usage_error(&e));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Run(args) => run::run(&args),
        Command::Validate { configs } => validate::validate(&configs),
        Command::Allan(args) => allan::run(&args),
        Command::Calibrate(args) => calibrate::run(&args),
        Command::Demo(args) => demo::run(&args),
        Command::Compare(args) => compare::run(&args),
        Command::Merge(args) => compare::run_merge(&args),
        Command::Eval(args) => eval::run(&args),
        Command::Tune(args) => tune::run(&args),
        Command::PrintDefault(args) => print_default::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Pdr(args) => pdr::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&e.error));
            ExitCode::from(e.code)
        }
    }
}

/// An error and its causes on one line, `outer: cause: …`, leaving out a cause whose text
/// the line already holds (typed errors that print their source would otherwise repeat it:
/// "cannot open: No such file (os error 2): No such file (os error 2)").
fn one_line(e: &anyhow::Error) -> String {
    let mut line = e.to_string();
    for cause in e.chain().skip(1) {
        let text = cause.to_string();
        if !line.contains(&text) {
            line.push_str(": ");
            line.push_str(&text);
        }
    }
    line
}

/// A clap usage error as one line: its message and the usage of the command.
fn one_line_usage_error(e: &clap::Error) -> String {
    let text = e.render().to_string();
    let first = text.lines().next().unwrap_or("error: bad arguments").trim();
    let usage = text.lines().find_map(|l| l.trim().strip_prefix("Usage: ")).map(str::trim);
    match usage {
        Some(u) => format!("{first} (usage: {u}; see --help)"),
        None => format!("{first} (see --help)"),
    }
}

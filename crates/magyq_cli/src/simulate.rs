//! `magyq simulate`: one scenario file → one magyq-sim CSV with readings and truth.

use std::path::{Path, PathBuf};

use magyq_io::{SimCsvHeader, SimCsvRow, SimCsvWriter};
use magyq_sim::Scenario;
use magyq_sim::scenario::North;

use crate::CliError;
use crate::outputs::Outputs;

/// Arguments of `magyq simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// Scenario file (TOML, see configs/scenarios/).
    #[arg(long)]
    pub scenario: PathBuf,
    /// Output CSV (`.csv`, or `.csv.gz` compressed); written to a temporary file renamed at
    /// the end; refused when it is the scenario or its sensor profile.
    #[arg(long)]
    pub output: PathBuf,
    /// Replace the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Print nothing but errors.
    #[arg(long)]
    pub quiet: bool,
}

pub(crate) fn run(args: &SimulateArgs) -> Result<(), CliError> {
    let mut spec = magyq_sim::ScenarioSpec::from_file(&args.scenario).map_err(CliError::config)?;
    if let Some(seed) = args.seed {
        spec.seed = seed;
    }
    let base = args.scenario.parent().map_or_else(|| PathBuf::from("."), PathBuf::from);
    check_output_name(&args.output)?;
    let mut outputs = Outputs::new(args.quiet);
    outputs.declare(Some("--output"), &args.output)?;
    let profile = spec.sensors.profile.as_ref().map(|p| base.join(p));
    outputs.prepare(std::iter::once(args.scenario.clone()).chain(profile))?;
    let scenario = Scenario::build(spec, &base, &args.scenario.display().to_string())
        .map_err(CliError::config)?;
    let s = &scenario.spec;
    let north = match s.truth_north {
        North::Magnetic => "magnetic",
        North::Geographic => "geographic",
    };
    let header = SimCsvHeader {
        version: env!("CARGO_PKG_VERSION"),
        scenario: &s.name,
        rate_hz: s.rate_hz,
        seed: s.seed,
        north,
    };
    let mut writer = SimCsvWriter::create(&args.output, &header).map_err(CliError::run)?;
    let mut steps = 0u64;
    for x in scenario.samples() {
        steps += u64::from(x.truth.step);
        let row = SimCsvRow {
            sample: x.sample,
            q_nav_from_body: x.truth.q_nav_from_body,
            position_m: x.truth.position_m,
            field_nav_ut: x.truth.field_nav_ut,
            step: x.truth.step,
            phase: u32::try_from(x.truth.phase).unwrap_or(u32::MAX),
        };
        writer.write_row(&row).map_err(CliError::run)?;
    }
    let rows = writer.rows_written();
    outputs.add(writer.finish_staged().map_err(CliError::run)?)?;
    outputs.commit()?;
    if !args.quiet {
        println!(
            "{} -> {} ({rows} samples at {} Hz, {:.1} s, {:.0} m walked, {steps} steps, sensors {}, seed {})",
            args.scenario.display(),
            args.output.display(),
            s.rate_hz,
            scenario.trajectory.duration_s(),
            scenario.trajectory.timeline().walked_m(),
            scenario.sensors.profile_name,
            s.seed
        );
    }
    Ok(())
}

/// The output must be named `*.csv` or `*.csv.gz` (any case).
fn check_output_name(path: &Path) -> Result<(), CliError> {
    let name = path.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase());
    if name.is_some_and(|n| n.ends_with(".csv") || n.ends_with(".csv.gz")) {
        return Ok(());
    }
    Err(CliError::config(anyhow::anyhow!(
        "--output {}: the simulation is a CSV, name it *.csv or *.csv.gz (compressed)",
        path.display()
    )))
}

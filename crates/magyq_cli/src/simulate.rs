//! `magyq simulate`: one scenario file → one recording with readings and truth: a magyq-sim
//! CSV (`.csv`, `.csv.gz`) or a ROS 2 bag (`.mcap`), by the output's extension.

use std::path::{Path, PathBuf};

use magyq_io::publish::Staged;
use magyq_io::{IoError, SimCsvHeader, SimCsvRow, SimCsvWriter, SimMcapWriter};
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
    /// Output: `.csv` (magyq-sim CSV), `.csv.gz` (compressed) or `.mcap` (ROS 2 Imu and
    /// MagneticField in CDR, truth as foxglove.PoseInFrame); written to a temporary file
    /// renamed at the end; refused when it is the scenario or its sensor profile.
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
    let format = SimFormat::from_path(&args.output)?;
    let mut spec = magyq_sim::ScenarioSpec::from_file(&args.scenario).map_err(CliError::config)?;
    if let Some(seed) = args.seed {
        spec.seed = seed;
    }
    let base = args.scenario.parent().map_or_else(|| PathBuf::from("."), PathBuf::from);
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
    let mut writer = format.create(&args.output, &header).map_err(CliError::run)?;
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

/// The output formats, by extension (any case).
#[derive(Debug, Clone, Copy)]
enum SimFormat {
    Csv,
    Mcap,
}

impl SimFormat {
    fn from_path(path: &Path) -> Result<Self, CliError> {
        let name = path.file_name().map(|n| n.to_string_lossy().to_ascii_lowercase());
        match name {
            Some(n) if n.ends_with(".csv") || n.ends_with(".csv.gz") => Ok(Self::Csv),
            Some(n) if n.ends_with(".mcap") => Ok(Self::Mcap),
            _ => Err(CliError::config(anyhow::anyhow!(
                "--output {}: name it *.csv, *.csv.gz (compressed magyq-sim CSV) or *.mcap \
                 (ROS 2 bag)",
                path.display()
            ))),
        }
    }

    fn create(self, path: &Path, header: &SimCsvHeader<'_>) -> Result<SimWriter, IoError> {
        Ok(match self {
            Self::Csv => SimWriter::Csv(Box::new(SimCsvWriter::create(path, header)?)),
            Self::Mcap => SimWriter::Mcap(Box::new(SimMcapWriter::create(path, header)?)),
        })
    }
}

/// The writer of the chosen format.
enum SimWriter {
    Csv(Box<SimCsvWriter>),
    Mcap(Box<SimMcapWriter>),
}

impl SimWriter {
    fn write_row(&mut self, row: &SimCsvRow) -> Result<(), IoError> {
        match self {
            Self::Csv(w) => w.write_row(row),
            Self::Mcap(w) => w.write_row(row),
        }
    }

    fn rows_written(&self) -> u64 {
        match self {
            Self::Csv(w) => w.rows_written(),
            Self::Mcap(w) => w.rows_written(),
        }
    }

    fn finish_staged(self) -> Result<Staged, IoError> {
        match self {
            Self::Csv(w) => w.finish_staged(),
            Self::Mcap(w) => w.finish_staged(),
        }
    }
}

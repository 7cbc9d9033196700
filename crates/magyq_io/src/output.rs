//! [`create_output`]: the estimate writer chosen by the output file's extension.

use std::path::Path;

use magyq_geometry::{Frame, Quat};

use crate::error::IoError;
use crate::estimate_csv::{EstimateCsvHeader, EstimateCsvWriter};
#[cfg(feature = "mcap")]
use crate::mcap_out::EstimateMcapWriter;
use crate::publish::Staged;
use crate::record::Record;

/// What every output states about the run.
#[derive(Debug, Clone, Copy)]
pub struct OutputHeader<'a> {
    /// magyq version (no `;`, no spaces).
    pub version: &'a str,
    /// Filter name.
    pub filter: &'a str,
    /// Navigation frame of the estimates.
    pub frame: Frame,
    /// `Filter::diagnostic_names`.
    pub diagnostic_names: &'a [String],
    /// The effective config as TOML (MCAP metadata; the CSV contract has no place for it).
    pub config_toml: Option<&'a str>,
    /// Description of the input.
    pub input: &'a str,
}

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    /// The estimate CSV contract.
    Csv,
    /// MCAP for Foxglove.
    Mcap,
}

impl OutputFormat {
    /// The format of `path` by its extension (`.csv` or `.mcap`, any case).
    pub fn from_path(path: &Path) -> Result<Self, IoError> {
        match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
            Some("csv") => Ok(Self::Csv),
            Some("mcap") => Ok(Self::Mcap),
            _ => Err(IoError::InvalidOutput {
                path: path.to_path_buf(),
                reason: "the output name must end in .csv (estimate CSV) or .mcap (Foxglove)"
                    .into(),
            }),
        }
    }
}

/// A writer of per-sample estimates, through a temporary file beside the target; `finish`
/// completes it as a [`Staged`] output, which appears under the target's name when published
/// (alone with [`Staged::publish`], or with the other outputs of a run through a
/// [`crate::publish::OutputSet`]).
pub trait EstimateSink: Send {
    /// Writes one sample's estimate and diagnostics.
    fn write(
        &mut self,
        record: &Record,
        q: Option<&Quat>,
        diagnostics: &[f64],
    ) -> Result<(), IoError>;
    /// Completes the output, recording `summary` where the format can hold it.
    fn finish(self: Box<Self>, summary: &[(String, String)]) -> Result<Staged, IoError>;
}

impl EstimateSink for EstimateCsvWriter {
    fn write(
        &mut self,
        record: &Record,
        q: Option<&Quat>,
        diagnostics: &[f64],
    ) -> Result<(), IoError> {
        self.write_row(record.sample.t_ns, q, diagnostics)
    }

    fn finish(self: Box<Self>, _summary: &[(String, String)]) -> Result<Staged, IoError> {
        EstimateCsvWriter::finish_staged(*self)
    }
}

#[cfg(feature = "mcap")]
impl EstimateSink for EstimateMcapWriter {
    fn write(
        &mut self,
        record: &Record,
        q: Option<&Quat>,
        diagnostics: &[f64],
    ) -> Result<(), IoError> {
        EstimateMcapWriter::write(self, record, q, diagnostics)
    }

    fn finish(self: Box<Self>, summary: &[(String, String)]) -> Result<Staged, IoError> {
        EstimateMcapWriter::finish_staged(*self, summary)
    }
}

/// Creates the writer for `path`: `.csv` → [`EstimateCsvWriter`], `.mcap` → [`EstimateMcapWriter`].
pub fn create_output(path: &Path, h: &OutputHeader<'_>) -> Result<Box<dyn EstimateSink>, IoError> {
    Ok(match OutputFormat::from_path(path)? {
        OutputFormat::Csv => {
            let header = EstimateCsvHeader {
                version: h.version,
                filter: h.filter,
                frame: h.frame,
                extra_columns: h.diagnostic_names,
            };
            Box::new(EstimateCsvWriter::create(path, &header)?)
        }
        #[cfg(not(feature = "mcap"))]
        OutputFormat::Mcap => {
            return Err(IoError::FeatureOff {
                path: path.to_path_buf(),
                what: "an MCAP output",
                feature: "mcap",
            });
        }
        #[cfg(feature = "mcap")]
        OutputFormat::Mcap => Box::new(EstimateMcapWriter::create(path, h)?),
    })
}

//! [`SimCsvWriter`]: writes the magyq-sim CSV through a temporary file, staged or renamed at
//! finish.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use flate2::Compression;
use flate2::write::GzEncoder;
use magyq_geometry::Quat;
use magyq_sensors::ImuSample;
use nalgebra::Vector3;
use tempfile::NamedTempFile;

use super::{SIM_CSV_COLUMNS, SIM_CSV_MARKER};
use crate::error::IoError;
use crate::lines::is_gzip_name;
use crate::publish::{Staged, temp_file_for};

/// What the comment line states.
#[derive(Debug, Clone, PartialEq)]
pub struct SimCsvHeader<'a> {
    /// Writer version.
    pub version: &'a str,
    /// Scenario name (no `;` or line breaks).
    pub scenario: &'a str,
    /// Sampling rate, Hz.
    pub rate_hz: f64,
    /// Seed of the run.
    pub seed: u64,
    /// "magnetic" or "geographic".
    pub north: &'a str,
}

/// One row: the readings and the truth of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimCsvRow {
    /// The readings (a missing triad is written as NaN).
    pub sample: ImuSample,
    /// True q_nav_from_body.
    pub q_nav_from_body: Quat,
    /// Device position, m.
    pub position_m: Vector3<f64>,
    /// Field at the device, nav frame, µT.
    pub field_nav_ut: Vector3<f64>,
    /// A heel strike since the previous sample.
    pub step: bool,
    /// Scenario phase index.
    pub phase: u32,
}

enum Sink {
    Plain(BufWriter<NamedTempFile>),
    Gzip(GzEncoder<BufWriter<NamedTempFile>>),
}

impl Sink {
    fn out(&mut self) -> &mut dyn Write {
        match self {
            Sink::Plain(w) => w,
            Sink::Gzip(w) => w,
        }
    }
}

/// Writer of the magyq-sim CSV (see [`crate::sim_csv`]).
///
/// Dropping it without [`Self::finish`] or [`Self::finish_staged`] removes the temporary file and
/// leaves any existing target untouched.
pub struct SimCsvWriter {
    path: PathBuf,
    sink: Sink,
    rows: u64,
    last_t_ns: Option<i64>,
}

impl SimCsvWriter {
    /// Creates the temporary file and writes the comment and header lines.
    pub fn create(path: impl AsRef<Path>, header: &SimCsvHeader<'_>) -> Result<Self, IoError> {
        let path = path.as_ref().to_path_buf();
        let bad =
            |reason: &str| IoError::InvalidOutput { path: path.clone(), reason: reason.into() };
        if header.scenario.contains([';', '\n', '\r']) {
            return Err(bad("scenario name must not contain ';' or line breaks"));
        }
        if !(header.rate_hz.is_finite() && header.rate_hz > 0.0) {
            return Err(bad("rate_hz must be finite and > 0"));
        }
        let tmp = temp_file_for(&path)?;
        let buf = BufWriter::new(tmp);
        let sink = if is_gzip_name(&path) {
            Sink::Gzip(GzEncoder::new(buf, Compression::fast()))
        } else {
            Sink::Plain(buf)
        };
        let mut w = Self { path, sink, rows: 0, last_t_ns: None };
        let text = format!(
            "# {SIM_CSV_MARKER} {}; scenario={}; rate_hz={}; seed={}; frame=ned; north={}\n{}\n",
            header.version,
            header.scenario,
            header.rate_hz,
            header.seed,
            header.north,
            SIM_CSV_COLUMNS.join(",")
        );
        w.sink.out().write_all(text.as_bytes()).map_err(|e| w.write_error(e))?;
        Ok(w)
    }

    /// Appends one row; time stamps must increase strictly.
    pub fn write_row(&mut self, row: &SimCsvRow) -> Result<(), IoError> {
        if self.last_t_ns.is_some_and(|t| row.sample.t_ns <= t) {
            return Err(IoError::InvalidOutput {
                path: self.path.clone(),
                reason: format!("row {}: time {} ns does not increase", self.rows, row.sample.t_ns),
            });
        }
        self.write_fields(row).map_err(|e| self.write_error(e))?;
        self.last_t_ns = Some(row.sample.t_ns);
        self.rows += 1;
        Ok(())
    }

    /// Rows written so far.
    pub fn rows_written(&self) -> u64 {
        self.rows
    }

    /// Flushes, syncs and renames the temporary file onto the target.
    pub fn finish(self) -> Result<(), IoError> {
        self.finish_staged()?.publish()
    }

    /// Flushes and syncs the temporary file; the returned [`Staged`] output is renamed onto the
    /// target when published (see [`crate::publish`]).
    pub fn finish_staged(self) -> Result<Staged, IoError> {
        let Self { path, sink, .. } = self;
        let err = |source| IoError::Write { path: path.clone(), source };
        let buf = match sink {
            Sink::Plain(b) => b,
            Sink::Gzip(g) => g.finish().map_err(err)?,
        };
        let tmp = buf.into_inner().map_err(|e| err(e.into_error()))?;
        Staged::from_temp(tmp, &path)
    }

    fn write_fields(&mut self, r: &SimCsvRow) -> std::io::Result<()> {
        let out = self.sink.out();
        let t_s = r.sample.t_ns as f64 * 1e-9;
        write!(out, "{t_s}")?;
        for v in [r.sample.gyro_b, r.sample.acc_b, r.sample.mag_b_ut] {
            match v {
                Some(v) => write!(out, ",{},{},{}", v[0], v[1], v[2])?,
                None => out.write_all(b",NaN,NaN,NaN")?,
            }
        }
        let q = &r.q_nav_from_body;
        write!(out, ",{},{},{},{}", q[0], q[1], q[2], q[3])?;
        for v in [&r.position_m, &r.field_nav_ut] {
            write!(out, ",{},{},{}", v[0], v[1], v[2])?;
        }
        writeln!(out, ",{},{}", u8::from(r.step), r.phase)
    }

    fn write_error(&self, source: std::io::Error) -> IoError {
        IoError::Write { path: self.path.clone(), source }
    }
}

//! [`EstimateCsvWriter`]: writes the estimate CSV through a temporary file, staged or persisted at
//! finish.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use magyq_geometry::Quat;
use tempfile::NamedTempFile;

use super::header::EstimateCsvHeader;
use crate::error::IoError;
use crate::publish::{Staged, temp_file_for};

/// Writer of the estimate CSV contract (see [`crate::estimate_csv`]).
///
/// Rows go to a temporary file in the target's directory; [`Self::finish`] renames it onto the
/// target, [`Self::finish_staged`] hands it over to be published with other outputs. Dropping the
/// writer without either removes the temporary file and leaves any existing target untouched.
pub struct EstimateCsvWriter {
    path: PathBuf,
    out: BufWriter<NamedTempFile>,
    n_extra: usize,
    rows: u64,
}

impl EstimateCsvWriter {
    /// Validates the header, creates the temporary file and writes the two header lines.
    pub fn create(path: impl AsRef<Path>, header: &EstimateCsvHeader<'_>) -> Result<Self, IoError> {
        let path = path.as_ref().to_path_buf();
        header.validate(&path)?;
        let tmp = temp_file_for(&path)?;
        let mut w =
            Self { path, out: BufWriter::new(tmp), n_extra: header.extra_columns.len(), rows: 0 };
        let lines = format!("{}\n{}\n", header.comment_line(), header.column_line());
        w.out.write_all(lines.as_bytes()).map_err(|e| w.write_error(e))?;
        Ok(w)
    }

    /// Appends one row; `q == None` writes `NaN` for the four components.
    ///
    /// `extras` must have one value per extra column.
    pub fn write_row(&mut self, t_s: f64, q: Option<&Quat>, extras: &[f64]) -> Result<(), IoError> {
        if extras.len() != self.n_extra {
            return Err(IoError::InvalidOutput {
                path: self.path.clone(),
                reason: format!(
                    "row {} has {} extra values, the header has {} extra columns",
                    self.rows,
                    extras.len(),
                    self.n_extra
                ),
            });
        }
        self.write_fields(t_s, q, extras).map_err(|e| self.write_error(e))?;
        self.rows += 1;
        Ok(())
    }

    /// Number of rows written so far.
    pub fn rows_written(&self) -> u64 {
        self.rows
    }

    /// Flushes, syncs and renames the temporary file onto the target path.
    pub fn finish(self) -> Result<(), IoError> {
        self.finish_staged()?.publish()
    }

    /// Flushes and syncs the temporary file; the returned [`Staged`] output is renamed onto the
    /// target when published (see [`crate::publish`]).
    pub fn finish_staged(self) -> Result<Staged, IoError> {
        let Self { path, out, .. } = self;
        let tmp = out
            .into_inner()
            .map_err(|e| IoError::Write { path: path.clone(), source: e.into_error() })?;
        Staged::from_temp(tmp, &path)
    }

    /// Writes the fields of one row and its line break.
    fn write_fields(&mut self, t_s: f64, q: Option<&Quat>, extras: &[f64]) -> std::io::Result<()> {
        let out = &mut self.out;
        write!(out, "{t_s}")?;
        match q {
            Some(q) => write!(out, ",{},{},{},{}", q[0], q[1], q[2], q[3])?,
            None => out.write_all(b",NaN,NaN,NaN,NaN")?,
        }
        for v in extras {
            write!(out, ",{v}")?;
        }
        out.write_all(b"\n")
    }

    fn write_error(&self, source: std::io::Error) -> IoError {
        IoError::Write { path: self.path.clone(), source }
    }
}

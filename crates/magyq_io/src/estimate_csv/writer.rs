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
    /// The two header lines without `t0_ns`, written with the first row.
    comment: String,
    columns: String,
    /// The first row's stamp, ns (`t_s` is relative to it).
    t0_ns: Option<i64>,
}

impl EstimateCsvWriter {
    /// Validates the header and creates the temporary file; the two header lines are written
    /// with the first row (the comment line states its stamp as `t0_ns`).
    pub fn create(path: impl AsRef<Path>, header: &EstimateCsvHeader<'_>) -> Result<Self, IoError> {
        let path = path.as_ref().to_path_buf();
        header.validate(&path)?;
        let tmp = temp_file_for(&path)?;
        Ok(Self {
            path,
            out: BufWriter::new(tmp),
            n_extra: header.extra_columns.len(),
            rows: 0,
            comment: header.comment_line(),
            columns: header.column_line(),
            t0_ns: None,
        })
    }

    /// Appends the row of the sample at `t_ns` (written as `t_s`, seconds after the first
    /// row's stamp, exact to the ns); `q == None` writes `NaN` for the four components.
    ///
    /// `extras` must have one value per extra column.
    pub fn write_row(
        &mut self,
        t_ns: i64,
        q: Option<&Quat>,
        extras: &[f64],
    ) -> Result<(), IoError> {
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
        if self.t0_ns.is_none() {
            self.write_header(t_ns).map_err(|e| self.write_error(e))?;
        }
        let t0 = self.t0_ns.unwrap_or(t_ns);
        let Some(rel_ns) = t_ns.checked_sub(t0) else {
            return Err(IoError::InvalidOutput {
                path: self.path.clone(),
                reason: format!("row {}: stamp {t_ns} ns is too far from t0 = {t0} ns", self.rows),
            });
        };
        self.write_fields(rel_ns, q, extras).map_err(|e| self.write_error(e))?;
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
    pub fn finish_staged(mut self) -> Result<Staged, IoError> {
        if self.t0_ns.is_none() {
            self.write_header(0).map_err(|e| self.write_error(e))?;
        }
        let Self { path, out, .. } = self;
        let tmp = out
            .into_inner()
            .map_err(|e| IoError::Write { path: path.clone(), source: e.into_error() })?;
        Staged::from_temp(tmp, &path)
    }

    /// Writes the two header lines with `t0_ns`.
    fn write_header(&mut self, t0_ns: i64) -> std::io::Result<()> {
        self.t0_ns = Some(t0_ns);
        writeln!(self.out, "{}; t0_ns={t0_ns}\n{}", self.comment, self.columns)
    }

    /// Writes the fields of one row and its line break; `t_s` as an exact decimal.
    fn write_fields(
        &mut self,
        rel_ns: i64,
        q: Option<&Quat>,
        extras: &[f64],
    ) -> std::io::Result<()> {
        let out = &mut self.out;
        let sign = if rel_ns < 0 { "-" } else { "" };
        let abs = rel_ns.unsigned_abs();
        let (s, ns) = (abs / 1_000_000_000, abs % 1_000_000_000);
        if ns == 0 {
            write!(out, "{sign}{s}")?;
        } else {
            let frac = format!("{ns:09}");
            write!(out, "{sign}{s}.{}", frac.trim_end_matches('0'))?;
        }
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

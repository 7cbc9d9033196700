//! [`BroadReader`]: streams the records of one BROAD trial file.

use std::path::Path;

use super::columns::{Col, ColumnMap, N_COLUMNS};
use super::comment::{CommentInfo, parse_comments};
use super::row::{RowValues, movement, parse_error, parse_fields, time_ns, to_record};
use crate::error::IoError;
use crate::lines::{Line, LineSource};
use crate::preamble::{Preamble, read_preamble};
use crate::record::{Record, RecordRows};
use crate::stats::ReaderStats;

/// Streaming reader of a BROAD `*.csv` / `*.csv.gz` file, one [`Record`] per data row.
///
/// Policy for missing data (counted in [`ReaderStats`]): a gyro, acc or mag triad with a
/// non-finite component becomes `None` for that sample; a non-finite reference quaternion
/// becomes `Truth::q_nav_from_body == None`. Everything else that is wrong (malformed number,
/// wrong field count, time not strictly increasing, movement not 0/1, corrupt gzip) is an
/// error naming file and line; after an error the iterator ends.
pub struct BroadReader {
    src: LineSource,
    columns: ColumnMap,
    info: CommentInfo,
    values: RowValues,
    prev_t: Option<(i64, f64)>,
    stats: ReaderStats,
    done: bool,
}

impl BroadReader {
    /// Opens a BROAD file and validates its comment line and header.
    pub fn open(path: impl AsRef<Path>) -> Result<Self, IoError> {
        let mut src = LineSource::open(path.as_ref())?;
        let preamble = read_preamble(&mut src)?;
        Self::from_preamble(src, &preamble)
    }

    /// Continues from an already read preamble (used by layout sniffing).
    pub(crate) fn from_preamble(src: LineSource, pre: &Preamble) -> Result<Self, IoError> {
        let columns = ColumnMap::from_header(src.path(), pre.header_line, &pre.header)?;
        let info = parse_comments(src.path(), &pre.comments, pre.header_line)?;
        Ok(Self {
            src,
            columns,
            info,
            values: [f64::NAN; N_COLUMNS],
            prev_t: None,
            stats: ReaderStats::default(),
            done: false,
        })
    }

    /// Sampling rate stated in the comment line, Hz.
    pub fn sampling_rate_hz(&self) -> f64 {
        self.info.sampling_rate_hz
    }

    /// Trial name stated in the comment line, if any.
    pub fn trial_name(&self) -> Option<&str> {
        self.info.trial.as_deref()
    }

    /// The file being read.
    pub fn path(&self) -> &Path {
        self.src.path()
    }

    /// Counts of rows delivered so far and of missing readings.
    pub fn stats(&self) -> ReaderStats {
        self.stats
    }
}

impl RecordRows for BroadReader {
    fn ended(&mut self) -> &mut bool {
        &mut self.done
    }

    fn read_record(&mut self) -> Result<Option<Record>, IoError> {
        let Some(Line { path, number: line, text, .. }) = self.src.next_located()? else {
            return Ok(None);
        };
        parse_fields(path, line, text, &self.columns, &mut self.values)?;
        let v = &self.values;
        let t_s = v[Col::T];
        let t_ns =
            time_ns(t_s).map_err(|r| parse_error(path, line, Col::T, &t_s.to_string(), r))?;
        if let Some((prev_ns, prev_s)) = self.prev_t
            && t_ns <= prev_ns
        {
            return Err(IoError::NonMonotonicTime {
                path: path.to_path_buf(),
                line,
                t_prev: prev_s,
                t: t_s,
            });
        }
        let m = v[Col::MOVEMENT];
        let scored =
            movement(m).map_err(|r| parse_error(path, line, Col::MOVEMENT, &m.to_string(), r))?;
        let record = to_record(self.stats.rows, t_ns, scored, v);
        self.prev_t = Some((t_ns, t_s));
        self.stats.count(&record);
        Ok(Some(record))
    }
}

impl Iterator for BroadReader {
    type Item = Result<Record, IoError>;

    /// The next record; the stream ends at the end of the file or at its first error.
    fn next(&mut self) -> Option<Self::Item> {
        self.next_record()
    }
}

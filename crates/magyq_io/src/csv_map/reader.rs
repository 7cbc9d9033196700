//! [`MappedCsvReader`]: streams any CSV layout described by a [`CsvMapping`].

use std::borrow::Cow;
use std::io::BufRead;
use std::path::{Path, PathBuf};

use magyq_sensors::{Sensor, SensorSet};

use super::columns::{Columns, N_SLOTS, Slot};
use super::row::{Conversion, Values, parse_time_ns, parse_value};
use super::spec::CsvMapping;
use crate::error::IoError;
use crate::lines::{LineSource, is_gzip_name};
use crate::record::{Record, RecordRows};
use crate::score_mask::ScoreMask;
use crate::spreadsheet::parse_reason;
use crate::stats::ReaderStats;

/// Longest field text quoted in an error message.
const MAX_QUOTED: usize = 64;

/// Streaming reader of a CSV file through a [`CsvMapping`], one [`Record`] per data row.
///
/// Comment lines and blank lines are skipped anywhere. Policy (counted in [`ReaderStats`]): a
/// sensor triad with an empty or non-finite component is `None` for that row; a reference that
/// is invalid, non-finite or of zero norm is `Truth::q_nav_from_body == None`. A malformed
/// number, a wrong field count, time that does not strictly increase or a flag that is not 0/1
/// is an error naming file, line and column; after an error the iterator ends.
pub struct MappedCsvReader {
    src: LineSource,
    delimiter: char,
    comment: String,
    time_unit: crate::units::TimeUnit,
    columns: Columns,
    conversion: Conversion,
    values: Values,
    prev_t: Option<(i64, f64)>,
    stats: ReaderStats,
    layout: String,
    sensors: SensorSet,
    score_mask: ScoreMask,
    done: bool,
}

impl MappedCsvReader {
    /// Opens `path` (gzip if it ends in `.gz`) and reads its header if the mapping has one.
    pub fn open(path: impl AsRef<Path>, mapping: &CsvMapping) -> Result<Self, IoError> {
        let src = LineSource::open(path.as_ref())?;
        Self::start(src, mapping, "mapped CSV")
    }

    /// Reads from any buffered source (e.g. a generated stream); `name` names it in errors.
    pub fn from_reader(
        name: impl Into<PathBuf>,
        reader: impl BufRead + Send + 'static,
        mapping: &CsvMapping,
    ) -> Result<Self, IoError> {
        let name = name.into();
        let gzip = is_gzip_name(&name);
        Self::start(LineSource::from_reader(name, Box::new(reader), gzip), mapping, "mapped CSV")
    }

    /// Continues after a sniffed header line (built-in layouts).
    pub(crate) fn after_header(
        src: LineSource,
        mapping: &CsvMapping,
        header: (u64, &str),
        layout: &str,
    ) -> Result<Self, IoError> {
        let mapping = &with_declared_separator(mapping, src.declared_separator());
        let columns = Columns::resolve(src.path(), mapping, Some(header))?;
        Ok(Self::with_columns(src, mapping, columns, layout))
    }

    fn start(mut src: LineSource, mapping: &CsvMapping, layout: &str) -> Result<Self, IoError> {
        if mapping.header {
            let (line, header) = loop {
                let Some(l) = src.next_located()? else {
                    return Err(IoError::Header {
                        path: src.path().to_path_buf(),
                        line: src.line().max(1),
                        reason: "file ends before the header line".into(),
                    });
                };
                if !is_skipped(l.text, &mapping.comment) {
                    break (l.number, l.text.to_owned());
                }
            };
            let mapping = &with_declared_separator(mapping, src.declared_separator());
            let columns = Columns::resolve(src.path(), mapping, Some((line, &header)))?;
            return Ok(Self::with_columns(src, mapping, columns, layout));
        }
        let columns = Columns::resolve(src.path(), mapping, None)?;
        Ok(Self::with_columns(src, mapping, columns, layout))
    }

    fn with_columns(src: LineSource, m: &CsvMapping, columns: Columns, layout: &str) -> Self {
        Self {
            src,
            delimiter: m.delimiter,
            comment: m.comment.clone(),
            time_unit: m.time.unit,
            columns,
            conversion: Conversion::new(m),
            values: [f64::NAN; N_SLOTS],
            prev_t: None,
            stats: ReaderStats::default(),
            layout: layout.to_owned(),
            sensors: SensorSet::NONE
                .with(Sensor::Gyroscope, m.gyro.is_some())
                .with(Sensor::Accelerometer, m.acc.is_some())
                .with(Sensor::Magnetometer, m.mag.is_some()),
            score_mask: ScoreMask::of_mapping(m),
            done: false,
        }
    }

    /// The sensors the mapping has columns for.
    pub fn sensors(&self) -> SensorSet {
        self.sensors
    }

    /// Which samples with truth the metrics count (from the truth columns' `scored` keys).
    pub fn score_mask(&self) -> &ScoreMask {
        &self.score_mask
    }

    /// The file being read.
    pub fn path(&self) -> &Path {
        self.src.path()
    }

    /// Counts of rows delivered so far and of missing readings.
    pub fn stats(&self) -> ReaderStats {
        self.stats
    }

    /// Name of the layout (`"mapped CSV"`, or a built-in layout's name).
    pub fn layout(&self) -> &str {
        &self.layout
    }
}

impl RecordRows for MappedCsvReader {
    fn ended(&mut self) -> &mut bool {
        &mut self.done
    }

    fn read_record(&mut self) -> Result<Option<Record>, IoError> {
        let (line, t_ns) = loop {
            let Some(l) = self.src.next_located()? else { return Ok(None) };
            if is_skipped(l.text, &self.comment) {
                continue;
            }
            // without a header, a `sep=` first line is only known after the first read
            let delimiter = l.separator.unwrap_or(self.delimiter);
            let row = RowCtx { columns: &self.columns, delimiter, unit: self.time_unit };
            let t = row.parse(l.path, l.number, l.text, &mut self.values)?;
            break (l.number, t);
        };
        let path = self.src.path();
        let t_s = t_ns as f64 * 1e-9;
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
        let record = self.conversion.record(self.stats.rows, t_ns, &self.values).map_err(
            |(slot, reason)| IoError::Parse {
                path: path.to_path_buf(),
                line,
                column: self.columns.names[slot].clone(),
                text: self.values[slot].to_string(),
                reason: reason.to_owned(),
            },
        )?;
        self.prev_t = Some((t_ns, t_s));
        self.stats.count(&record);
        Ok(Some(record))
    }
}

/// The mapping with the separator a `sep=X` first line declared: the file's own statement
/// wins over `delimiter`.
fn with_declared_separator(m: &CsvMapping, declared: Option<char>) -> Cow<'_, CsvMapping> {
    match declared {
        Some(d) if d != m.delimiter => Cow::Owned(CsvMapping { delimiter: d, ..m.clone() }),
        _ => Cow::Borrowed(m),
    }
}

/// Blank lines and comment lines carry no data.
fn is_skipped(text: &str, comment: &str) -> bool {
    let t = text.trim_start();
    t.is_empty() || (!comment.is_empty() && t.starts_with(comment))
}

/// What splitting a row needs from the reader.
struct RowCtx<'a> {
    columns: &'a Columns,
    delimiter: char,
    unit: crate::units::TimeUnit,
}

impl RowCtx<'_> {
    /// Splits a data row into value slots and returns its time stamp, ns.
    fn parse(
        &self,
        path: &Path,
        line: u64,
        text: &str,
        values: &mut Values,
    ) -> Result<i64, IoError> {
        let cols = self.columns;
        let parse_err = |slot: usize, field: &str, reason: &str| IoError::Parse {
            path: path.to_path_buf(),
            line,
            column: cols.names[slot].clone(),
            text: field.chars().take(MAX_QUOTED).collect(),
            reason: reason.to_owned(),
        };
        values.fill(f64::NAN);
        let mut t_ns = 0;
        let mut k = 0;
        let mut n_fields = 0;
        for (pos, field) in text.split(self.delimiter).enumerate() {
            n_fields = pos + 1;
            while let Some(&(p, slot)) = cols.targets.get(k)
                && p == pos
            {
                if slot == Slot::TIME {
                    t_ns = parse_time_ns(field, self.unit)
                        .map_err(|e| parse_err(slot, field, &parse_reason(field, e)))?;
                } else {
                    values[slot] = parse_value(field)
                        .map_err(|()| parse_err(slot, field, &parse_reason(field, "")))?;
                }
                k += 1;
            }
        }
        let bad_count = match cols.header_fields {
            Some(n) => n_fields != n,
            None => n_fields < cols.min_fields,
        };
        if bad_count {
            return Err(IoError::FieldCount {
                path: path.to_path_buf(),
                line,
                expected: cols.header_fields.unwrap_or(cols.min_fields),
                got: n_fields,
            });
        }
        Ok(t_ns)
    }
}

impl Iterator for MappedCsvReader {
    type Item = Result<Record, IoError>;

    /// The next record; the stream ends at the end of the file or at its first error.
    fn next(&mut self) -> Option<Self::Item> {
        self.next_record()
    }
}

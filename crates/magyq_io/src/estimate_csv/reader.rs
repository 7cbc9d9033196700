//! [`read_estimate_csv`]: loads an estimate CSV written by [`super::EstimateCsvWriter`].

use std::path::Path;

use magyq_geometry::{Frame, Quat, quat};

use super::header::{BASE_COLUMNS, parse_comment_line};
use crate::error::IoError;
use crate::lines::LineSource;

/// Contents of an estimate CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimateTable {
    /// magyq version stated in the comment line.
    pub version: String,
    /// Filter name stated in the comment line.
    pub filter: String,
    /// Navigation frame of the quaternions.
    pub frame: Frame,
    /// All column names, starting with `t_s,qw,qx,qy,qz`.
    pub columns: Vec<String>,
    /// The stamp `t_s` counts from (the comment line's `t0_ns`; 0 without one), ns.
    pub t0_ns: i64,
    /// One row per sample, `columns.len()` values each (`t_s` relative to `t0_ns`).
    pub rows: Vec<Vec<f64>>,
}

impl EstimateTable {
    /// The stamp of row `i`, `t0_ns + t_s`, ns (`None` if absent, not finite or out of range).
    pub fn t_ns(&self, i: usize) -> Option<i64> {
        let rel_ns = (self.rows.get(i)?[0] * 1e9).round();
        // `as` saturates; the bounds keep i64::MIN/MAX out
        let rel_ns = (rel_ns.is_finite() && rel_ns.abs() < 9.2e18).then_some(rel_ns as i64)?;
        self.t0_ns.checked_add(rel_ns)
    }

    /// Index of the column called `name`.
    pub fn column_index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The quaternion of row `i`, `None` if the row is absent or any component is not finite.
    pub fn quat(&self, i: usize) -> Option<Quat> {
        let r = self.rows.get(i)?;
        let q = quat(r[1], r[2], r[3], r[4]);
        q.iter().all(|c| c.is_finite()).then_some(q)
    }
}

/// What the two header lines of an estimate CSV state.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimateCsvInfo {
    /// magyq version stated in the comment line.
    pub version: String,
    /// Filter name stated in the comment line.
    pub filter: String,
    /// Navigation frame of the quaternions.
    pub frame: Frame,
    /// All column names, starting with `t_s,qw,qx,qy,qz`.
    pub columns: Vec<String>,
    /// The stamp `t_s` counts from, ns (0 without `t0_ns`).
    pub t0_ns: i64,
}

/// Reads and validates the two header lines.
fn read_header(src: &mut LineSource, path: &Path) -> Result<EstimateCsvInfo, IoError> {
    let header_err =
        |line: u64, reason: String| IoError::Header { path: path.to_path_buf(), line, reason };
    let comment = src.next_line()?.ok_or_else(|| header_err(1, "file is empty".into()))?;
    let meta = parse_comment_line(comment).map_err(|r| header_err(1, r))?;
    let header = src
        .next_line()?
        .ok_or_else(|| header_err(2, "file ends before the column header".into()))?;
    let columns: Vec<String> = header.split(',').map(str::to_string).collect();
    if columns.len() < BASE_COLUMNS.len() || columns[..BASE_COLUMNS.len()] != BASE_COLUMNS {
        return Err(header_err(
            2,
            format!("header must start with t_s,qw,qx,qy,qz, got {header:?}"),
        ));
    }
    Ok(EstimateCsvInfo {
        version: meta.version,
        filter: meta.filter,
        frame: meta.frame,
        columns,
        t0_ns: meta.t0_ns,
    })
}

/// Reads only the two header lines of an estimate CSV (version, filter, frame, columns);
/// errors name the file and line.
pub fn read_estimate_header(path: impl AsRef<Path>) -> Result<EstimateCsvInfo, IoError> {
    let path = path.as_ref();
    read_header(&mut LineSource::open(path)?, path)
}

/// Reads an estimate CSV (plain, or gzip if the name ends in `.gz`), validating both header lines
/// and every row; errors name the file and line.
pub fn read_estimate_csv(path: impl AsRef<Path>) -> Result<EstimateTable, IoError> {
    let path = path.as_ref();
    let mut src = LineSource::open(path)?;
    let EstimateCsvInfo { version, filter, frame, columns, t0_ns } = read_header(&mut src, path)?;
    let mut rows = Vec::new();
    while let Some(line) = src.next_located()? {
        rows.push(parse_row(line.path, line.number, line.text, &columns)?);
    }
    Ok(EstimateTable { version, filter, frame, columns, t0_ns, rows })
}

/// Parses one data row; the field count must match the header.
fn parse_row(path: &Path, line: u64, text: &str, columns: &[String]) -> Result<Vec<f64>, IoError> {
    let got = text.bytes().filter(|b| *b == b',').count() + 1;
    if got != columns.len() {
        return Err(IoError::FieldCount {
            path: path.to_path_buf(),
            line,
            expected: columns.len(),
            got,
        });
    }
    text.split(',')
        .zip(columns)
        .map(|(field, column)| {
            field.parse::<f64>().map_err(|_| IoError::Parse {
                path: path.to_path_buf(),
                line,
                column: column.clone(),
                text: field.chars().take(64).collect(),
                reason: String::new(),
            })
        })
        .collect()
}

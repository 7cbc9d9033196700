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
    /// One row per sample, `columns.len()` values each.
    pub rows: Vec<Vec<f64>>,
}

impl EstimateTable {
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
    Ok(EstimateCsvInfo { version: meta.version, filter: meta.filter, frame: meta.frame, columns })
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
    let EstimateCsvInfo { version, filter, frame, columns } = read_header(&mut src, path)?;
    let mut rows = Vec::new();
    while let Some(line) = src.next_located()? {
        rows.push(parse_row(line.path, line.number, line.text, &columns)?);
    }
    Ok(EstimateTable { version, filter, frame, columns, rows })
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

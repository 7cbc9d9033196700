//! [`CsvMapping`]: which columns of a CSV hold time, sensors and truth, and in which units.

use magyq_geometry::Frame;
use magyq_spec::{KeyPath, SpecError, finite};
use serde::{Deserialize, Serialize};

use crate::units::{AccUnit, GyroUnit, MagUnit, TimeUnit};

/// A column by header name or by 0-based position.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ColumnRef {
    /// 0-based field position.
    Index(usize),
    /// Name in the header line (surrounding spaces and quotes ignored).
    Name(String),
}

impl std::fmt::Display for ColumnRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Index(i) => write!(f, "#{i}"),
            Self::Name(n) => f.write_str(n),
        }
    }
}

/// The column layout of a CSV file (`[input.csv]`).
///
/// ```toml
/// [input.csv]
/// delimiter = ","                       # one character; default ","
/// comment = "#"                         # lines starting with it are skipped; "" disables
/// header = true                         # first non-comment line names the columns
/// time = { column = "Time (s)", unit = "s" }                 # s | ms | us | ns
/// gyro = { columns = ["gx", "gy", "gz"], unit = "deg/s" }    # rad/s | deg/s
/// acc  = { columns = [4, 5, 6], unit = "g", scale = -1.0 }   # m/s2 | g; scale multiplies
/// mag  = { columns = ["mx", "my", "mz"], unit = "gauss" }    # T | mT | uT | nT | gauss
/// ```
///
/// An empty or `NaN` field makes that sensor's reading absent for the row (multi-rate logs).
/// Fields are split on the delimiter; quoting is not interpreted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CsvMapping {
    /// Field separator. Default `,`; a `sep=X` first line in the file (spreadsheets) wins.
    #[serde(default = "default_delimiter")]
    pub delimiter: char,
    /// Prefix of comment lines (skipped anywhere in the file). Default `#`; `""` disables.
    #[serde(default = "default_comment")]
    pub comment: String,
    /// The first non-comment line is a header naming the columns. Default true.
    #[serde(default = "default_true")]
    pub header: bool,
    /// Time column.
    pub time: TimeColumn,
    /// Gyroscope columns (x, y, z).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gyro: Option<TriadColumns<GyroUnit>>,
    /// Accelerometer columns (x, y, z), specific force: +1 g on the up axis at rest (a logger
    /// that records gravity instead needs `scale = -1.0`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acc: Option<TriadColumns<AccUnit>>,
    /// Magnetometer columns (x, y, z).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mag: Option<TriadColumns<MagUnit>>,
    /// Reference attitude columns.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub truth: Option<TruthColumns>,
}

fn default_delimiter() -> char {
    ','
}

fn default_comment() -> String {
    "#".to_owned()
}

fn default_true() -> bool {
    true
}

fn default_scale() -> f64 {
    1.0
}

/// The time column and its unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeColumn {
    /// The column.
    pub column: ColumnRef,
    /// Its unit. Default `"s"`.
    #[serde(default)]
    pub unit: TimeUnit,
}

/// Three columns (x, y, z) of one sensor, their unit and an optional factor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[serde(bound(deserialize = "U: Deserialize<'de> + Default", serialize = "U: Serialize"))]
pub struct TriadColumns<U> {
    /// Columns of the x, y and z components, body frame.
    pub columns: [ColumnRef; 3],
    /// Unit of the values. Default: rad/s, m/s², µT.
    #[serde(default)]
    pub unit: U,
    /// Extra factor applied after the unit conversion (e.g. −1 for a logger that reports
    /// acceleration instead of specific force). Default 1.
    #[serde(default = "default_scale")]
    pub scale: f64,
}

impl<U> TriadColumns<U> {
    /// Three named columns, scale 1.
    pub fn named(names: [&str; 3], unit: U) -> Self {
        Self { columns: names.map(|n| ColumnRef::Name(n.to_owned())), unit, scale: 1.0 }
    }
}

/// Reference attitude columns: q_nav_from_body, scalar first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TruthColumns {
    /// Columns of qw, qx, qy, qz.
    pub columns: [ColumnRef; 4],
    /// Navigation frame of the quaternion. Default `"enu"`.
    #[serde(default = "default_enu")]
    pub frame: Frame,
    /// The reference is aligned with true north and the magnetic declination is this (east
    /// positive), degrees: it is rotated to magnetic north, the frame magnetometer-based
    /// estimates live in. Default 0 (already magnetic north).
    #[serde(default)]
    pub declination_deg: f64,
    /// 0/1 column: 0 marks rows whose reference is invalid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub valid: Option<ColumnRef>,
    /// 0/1 column: 1 marks rows that count for the error metrics. Default: every row.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scored: Option<ColumnRef>,
    /// Only rows with time ≥ this count for the metrics, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scored_from_s: Option<f64>,
    /// Only rows with time ≤ this count for the metrics, s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scored_until_s: Option<f64>,
}

fn default_enu() -> Frame {
    Frame::Enu
}

impl CsvMapping {
    /// Checks the values; errors name the key under `path`.
    pub fn validate(&self, path: &KeyPath) -> Result<(), SpecError> {
        if self.delimiter == '\n' || self.delimiter == '\r' || self.delimiter == '"' {
            return Err(SpecError::new(path.key("delimiter"), "must not be a line break or '\"'"));
        }
        if self.comment.contains(self.delimiter) {
            return Err(SpecError::new(path.key("comment"), "must not contain the delimiter"));
        }
        for (key, scale) in [
            ("gyro", self.gyro.as_ref().map(|t| t.scale)),
            ("acc", self.acc.as_ref().map(|t| t.scale)),
            ("mag", self.mag.as_ref().map(|t| t.scale)),
        ] {
            if let Some(s) = scale {
                finite(&path.key(key), "scale", s)?;
                if s == 0.0 {
                    return Err(SpecError::new(path.key(key).key("scale"), "must not be 0"));
                }
            }
        }
        if let Some(t) = &self.truth {
            let p = path.key("truth");
            finite(&p, "declination_deg", t.declination_deg)?;
            if let Some(v) = t.scored_from_s {
                finite(&p, "scored_from_s", v)?;
            }
            if let Some(v) = t.scored_until_s {
                finite(&p, "scored_until_s", v)?;
            }
        }
        if !self.header {
            for (key, c) in self.column_refs() {
                if matches!(c, ColumnRef::Name(_)) {
                    return Err(SpecError::new(
                        path.key(key),
                        format!("column {c:?} is a name, but header = false: use 0-based indices"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Every mapped column with the key it is configured under.
    pub(crate) fn column_refs(&self) -> Vec<(&'static str, &ColumnRef)> {
        let mut v = vec![("time.column", &self.time.column)];
        let triads = [
            ("gyro.columns", self.gyro.as_ref().map(|t| &t.columns)),
            ("acc.columns", self.acc.as_ref().map(|t| &t.columns)),
            ("mag.columns", self.mag.as_ref().map(|t| &t.columns)),
        ];
        for (key, cols) in triads {
            v.extend(cols.into_iter().flatten().map(|c| (key, c)));
        }
        if let Some(t) = &self.truth {
            v.extend(t.columns.iter().map(|c| ("truth.columns", c)));
            v.extend(t.valid.iter().map(|c| ("truth.valid", c)));
            v.extend(t.scored.iter().map(|c| ("truth.scored", c)));
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XIO: &str = r#"
        time = { column = "Time (s)" }
        gyro = { columns = ["Gyroscope X (deg/s)", "Gyroscope Y (deg/s)", "Gyroscope Z (deg/s)"], unit = "deg/s" }
        acc = { columns = [4, 5, 6], unit = "g" }
        mag = { columns = [7, 8, 9], unit = "uT" }
    "#;

    #[test]
    fn names_and_indices_parse() {
        let m: CsvMapping = toml::from_str(XIO).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(m.time.unit, TimeUnit::Seconds);
        assert_eq!(m.delimiter, ',');
        assert!(m.header);
        let acc = m.acc.as_ref().map(|a| a.columns.clone());
        assert_eq!(acc, Some([ColumnRef::Index(4), ColumnRef::Index(5), ColumnRef::Index(6)]));
        assert_eq!(m.gyro.as_ref().map(|g| g.unit), Some(GyroUnit::DegPerSecond));
        assert!(m.validate(&KeyPath::new("input.csv")).is_ok());
        let text = toml::to_string(&m).unwrap_or_default();
        assert_eq!(toml::from_str::<CsvMapping>(&text).ok(), Some(m));
    }

    #[test]
    fn misspelled_keys_and_names_without_header_are_rejected() {
        assert!(toml::from_str::<CsvMapping>("time = { colum = 0 }").is_err());
        assert!(
            toml::from_str::<CsvMapping>(
                "time = { column = 0 }\ngyro = { columns = [1, 2, 3], unit = \"rpm\" }"
            )
            .is_err()
        );
        let m: CsvMapping = toml::from_str("header = false\ntime = { column = \"t\" }")
            .unwrap_or_else(|e| panic!("{e}"));
        let e = m.validate(&KeyPath::new("input.csv")).err();
        assert!(e.is_some_and(|e| e.path.as_str() == "input.csv.time.column"));
    }
}

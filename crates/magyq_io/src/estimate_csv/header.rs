//! The two header lines of an estimate CSV: comment line and column names.

use std::path::Path;

use magyq_geometry::Frame;

use crate::error::IoError;

/// Columns every estimate CSV starts with.
pub const BASE_COLUMNS: [&str; 5] = ["t_s", "qw", "qx", "qy", "qz"];

/// Prefix of the comment line.
pub(crate) const COMMENT_PREFIX: &str = "# magyq ";

/// What the writer states in the two header lines.
#[derive(Debug, Clone, Copy)]
pub struct EstimateCsvHeader<'a> {
    /// magyq version that produced the file (no `;`, no whitespace).
    pub version: &'a str,
    /// Name of the filter (no `;`, no line breaks).
    pub filter: &'a str,
    /// Navigation frame of the quaternions.
    pub frame: Frame,
    /// Names of the columns after `qz` (no `,`, unique, not a base column).
    pub extra_columns: &'a [String],
}

impl EstimateCsvHeader<'_> {
    /// Checks that every name can be written and read back unambiguously.
    pub(crate) fn validate(&self, path: &Path) -> Result<(), IoError> {
        let bad = |reason: String| IoError::InvalidOutput { path: path.to_path_buf(), reason };
        if self.version.is_empty() || self.version.contains(|c: char| c == ';' || c.is_whitespace())
        {
            return Err(bad(format!(
                "version {:?} must be non-empty, no ';' or spaces",
                self.version
            )));
        }
        if !is_clean(self.filter, ";") {
            return Err(bad(format!("filter name {:?} must be non-empty, no ';'", self.filter)));
        }
        for (i, name) in self.extra_columns.iter().enumerate() {
            if !is_clean(name, ",") {
                return Err(bad(format!("extra column {name:?} must be non-empty, no ','")));
            }
            let dup = BASE_COLUMNS.contains(&name.as_str())
                || self.extra_columns[..i].iter().any(|n| n == name);
            if dup {
                return Err(bad(format!("column {name} appears twice")));
            }
        }
        Ok(())
    }

    /// The comment line, without line terminator.
    pub(crate) fn comment_line(&self) -> String {
        format!("{COMMENT_PREFIX}{}; filter={}; frame={}", self.version, self.filter, self.frame)
    }

    /// The column header line, without line terminator.
    pub(crate) fn column_line(&self) -> String {
        let mut line = BASE_COLUMNS.join(",");
        for name in self.extra_columns {
            line.push(',');
            line.push_str(name);
        }
        line
    }
}

/// Non-empty, no surrounding whitespace, no line breaks, none of `forbidden`.
fn is_clean(s: &str, forbidden: &str) -> bool {
    !s.is_empty()
        && s.trim() == s
        && !s.contains(|c: char| c == '\n' || c == '\r' || forbidden.contains(c))
}

/// Version, filter and frame parsed back from a comment line.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ParsedComment {
    pub(crate) version: String,
    pub(crate) filter: String,
    pub(crate) frame: Frame,
    /// `t0_ns=`: the stamp `t_s` counts from, ns (0 when absent: `t_s` is absolute).
    pub(crate) t0_ns: i64,
}

/// Parses `# magyq <version>; filter=<name>; frame=<ned|enu>[; t0_ns=<ns>][; …]`.
pub(crate) fn parse_comment_line(line: &str) -> Result<ParsedComment, String> {
    let Some(rest) = line.strip_prefix(COMMENT_PREFIX) else {
        return Err(format!("expected a line starting with {COMMENT_PREFIX:?}, got {line:?}"));
    };
    let mut items = rest.split(';').map(str::trim);
    let version = items.next().unwrap_or_default();
    if version.is_empty() {
        return Err("no version after '# magyq'".into());
    }
    let filter = items.next().and_then(|s| s.strip_prefix("filter=")).unwrap_or_default();
    if filter.is_empty() {
        return Err("expected '; filter=<name>' after the version".into());
    }
    let Some(frame) = items.next().and_then(|s| s.strip_prefix("frame=")) else {
        return Err("expected '; frame=<ned|enu>' after the filter".into());
    };
    let frame =
        frame.parse::<Frame>().map_err(|_| format!("frame {frame:?} is not 'ned' or 'enu'"))?;
    let mut t0_ns = 0;
    for item in items {
        if let Some(v) = item.strip_prefix("t0_ns=") {
            t0_ns = v.parse().map_err(|_| format!("t0_ns={v:?} is not an integer (ns)"))?;
        }
    }
    Ok(ParsedComment { version: version.to_string(), filter: filter.to_string(), frame, t0_ns })
}

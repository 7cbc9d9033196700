//! Named numeric columns of a comma-separated text file (plain or `.gz`): `#` comment lines
//! skipped, the first other line is the header. For evaluation extras a layout reader does not
//! carry (e.g. the tyrex reference positions `ref_px, ref_py, ref_pz`).

use std::path::Path;

use crate::error::IoError;
use crate::lines::LineSource;

/// Reads the columns `names` (in that order) of every data row. An empty field or `NaN` is NaN;
/// any other text that is not a number is an error naming the file, line and column.
pub fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>, IoError> {
    read(path, names, false).map(|c| c.unwrap_or_default())
}

/// [`read_columns`], or `None` when the header lacks one of `names`.
pub fn read_columns_if_present(
    path: &Path,
    names: &[&str],
) -> Result<Option<Vec<Vec<f64>>>, IoError> {
    read(path, names, true)
}

fn read(path: &Path, names: &[&str], optional: bool) -> Result<Option<Vec<Vec<f64>>>, IoError> {
    let mut src = LineSource::open(path)?;
    let header: Vec<String> = loop {
        let line = src.line();
        match src.next_line()? {
            Some(l) if l.starts_with('#') => {}
            Some(l) => break l.split(',').map(|h| h.trim().to_owned()).collect(),
            None => {
                return Err(IoError::Header {
                    path: path.to_path_buf(),
                    line,
                    reason: "no header line".into(),
                });
            }
        }
    };
    let header_line = src.line();
    let mut idx = Vec::with_capacity(names.len());
    if optional && !names.iter().all(|n| header.iter().any(|h| h == n)) {
        return Ok(None);
    }
    for n in names {
        let i = header.iter().position(|h| h == n).ok_or_else(|| IoError::Header {
            path: path.to_path_buf(),
            line: header_line,
            reason: format!("no column {n:?}"),
        })?;
        idx.push(i);
    }
    let mut out = vec![Vec::new(); names.len()];
    loop {
        let line = src.line() + 1;
        let Some(text) = src.next_line()? else { break };
        if text.is_empty() || text.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = text.split(',').collect();
        if fields.len() != header.len() {
            return Err(IoError::FieldCount {
                path: path.to_path_buf(),
                line,
                expected: header.len(),
                got: fields.len(),
            });
        }
        for (k, &i) in idx.iter().enumerate() {
            let f = fields[i].trim();
            let v = if f.is_empty() || f.eq_ignore_ascii_case("nan") {
                f64::NAN
            } else {
                f.parse().map_err(|_| IoError::Parse {
                    path: path.to_path_buf(),
                    line,
                    column: names[k].to_string(),
                    text: f.chars().take(40).collect(),
                    reason: String::new(),
                })?
            };
            out[k].push(v);
        }
    }
    Ok(Some(out))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn reads_named_columns_and_names_bad_fields() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.csv");
        std::fs::write(&p, "# c\nt_s,x,y\n0.0,1,NaN\n0.1,2,\n").unwrap();
        let c = read_columns(&p, &["y", "t_s"]).unwrap();
        assert!(c[0][0].is_nan() && c[0][1].is_nan());
        assert_eq!(c[1], vec![0.0, 0.1]);
        assert!(read_columns_if_present(&p, &["x", "z"]).unwrap().is_none());
        let e = read_columns(&p, &["z"]).unwrap_err().to_string();
        assert!(e.contains(":2:") && e.contains("\"z\""), "{e}");
        std::fs::write(&p, "t_s,x\n0.0,1\n0.1,abc\n").unwrap();
        let e = read_columns(&p, &["x"]).unwrap_err().to_string();
        assert!(e.contains(":3:") && e.contains("column x"), "{e}");
    }
}

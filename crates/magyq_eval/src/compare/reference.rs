//! [`ReferenceDir`]: another estimator's output (a peer such as VQF), read from a folder of
//! estimate CSVs and scored beside the configs.
//!
//! The folder holds one estimate CSV per recording, `<recording name>.csv` (the contract of
//! [`magyq_io::estimate_csv`], as `magyq run --output x.csv` writes it), and optionally
//! `peer.json` with the producer's time per sample:
//!
//! ```json
//! { "filter": "vqf_2.1.2_defaults",
//!   "recordings": { "<recording name>": { "ns_per_sample": 480.0 } } }
//! ```
//!
//! The column is named after the `filter=` item of the folder's first CSV (by file name); every
//! CSV scored must state the same name. A CSV must have exactly one row per sample of the
//! recording, each at the sample's time (within [`TIME_TOLERANCE_S`]); its quaternions are
//! scored with the same metric accumulators, frame conversion and masks as a filter's
//! estimates, so a CSV written by `magyq run` scores exactly as the run itself.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use magyq_filters::Estimate;
use magyq_io::{EstimateTable, IoError, Record, read_estimate_csv};
use serde::Deserialize;

use super::{ConfigEntry, RunStats, TraceRecorder};
use crate::{BroadMetric, EvalError, TyrexMetric};

/// Name of the optional timing file in a reference folder.
pub const PEER_JSON: &str = "peer.json";

/// Largest accepted difference between a CSV row's `t_s` and its sample's time, s.
pub const TIME_TOLERANCE_S: f64 = 1e-6;

/// A folder of estimate CSVs taking part in a comparison as one column.
#[derive(Debug, Clone)]
pub struct ReferenceDir {
    /// Column name: the `filter=` of the folder's first CSV.
    pub name: String,
    /// The folder.
    pub dir: PathBuf,
    /// Time per sample by recording name, from `peer.json` (empty without it).
    pub ns_per_sample: BTreeMap<String, f64>,
}

/// Why a reference column has no score for one recording.
#[derive(Debug, thiserror::Error)]
pub enum ReferenceError {
    /// The folder has no CSV for this recording.
    #[error("{}: missing: reference {name} has no estimate for recording {recording}", path.display())]
    Missing {
        /// The file looked for.
        path: PathBuf,
        /// The reference column.
        name: String,
        /// The recording.
        recording: String,
    },
    /// The CSV does not parse (names file and line).
    #[error(transparent)]
    Read(#[from] IoError),
    /// The CSV states another filter than the column's.
    #[error("{}: filter={got}, but the reference column is {expected} (one filter per folder)", path.display())]
    OtherFilter {
        /// The file.
        path: PathBuf,
        /// Its `filter=`.
        got: String,
        /// The column's name.
        expected: String,
    },
    /// The CSV has another number of rows than the recording has samples.
    #[error("{}: {got} rows, but recording {recording} has {expected} samples (one row per sample)", path.display())]
    RowCount {
        /// The file.
        path: PathBuf,
        /// The recording.
        recording: String,
        /// Samples of the recording.
        expected: usize,
        /// Rows of the file.
        got: usize,
    },
    /// A row's time is not its sample's.
    #[error("{}:{line}: t_s = {got} s, but sample {index} of recording {recording} is at {expected} s", path.display())]
    Time {
        /// The file.
        path: PathBuf,
        /// Line of the row (1-based; rows start on line 3).
        line: u64,
        /// The recording.
        recording: String,
        /// Sample index.
        index: usize,
        /// The sample's time, s after the file's `t0_ns`.
        expected: f64,
        /// The row's `t_s`.
        got: f64,
    },
}

#[derive(Deserialize)]
struct PeerJson {
    #[serde(default)]
    filter: Option<String>,
    #[serde(default)]
    recordings: BTreeMap<String, PeerRecording>,
}

#[derive(Deserialize)]
struct PeerRecording {
    #[serde(default)]
    ns_per_sample: Option<f64>,
}

/// `*.csv` files of a folder (not `*.csv.gz`: the estimate contract is plain text), sorted.
fn csv_files(dir: &Path) -> Result<Vec<PathBuf>, EvalError> {
    let read =
        |e: std::io::Error| EvalError::Read { path: dir.to_path_buf(), reason: e.to_string() };
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(read)? {
        let path = entry.map_err(read)?.path();
        if path.is_file() && path.extension().is_some_and(|e| e == "csv") {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}

impl ReferenceDir {
    /// Opens a reference folder: its name from the first CSV's header, timings from
    /// `peer.json` if present. Fails when the folder is unreadable, holds no `*.csv`, the first
    /// CSV's header is malformed, or `peer.json` is malformed or names another filter.
    pub fn open(dir: &Path) -> Result<Self, EvalError> {
        if !dir.is_dir() {
            return Err(EvalError::Read {
                path: dir.to_path_buf(),
                reason: "not a folder (give a folder of <recording>.csv estimate files)".into(),
            });
        }
        let files = csv_files(dir)?;
        let Some(first) = files.first() else {
            return Err(EvalError::Empty(format!(
                "{}: no estimate CSVs (<recording>.csv) in this reference folder",
                dir.display()
            )));
        };
        let name = magyq_io::estimate_csv::read_estimate_header(first)
            .map_err(|e| EvalError::Read { path: first.clone(), reason: e.to_string() })?
            .filter;
        let mut ns_per_sample = BTreeMap::new();
        let peer = dir.join(PEER_JSON);
        if peer.is_file() {
            let meta = |reason: String| EvalError::Metadata { path: peer.clone(), reason };
            let text = std::fs::read_to_string(&peer)
                .map_err(|e| EvalError::Read { path: peer.clone(), reason: e.to_string() })?;
            let json: PeerJson = serde_json::from_str(&text)
                .map_err(|e| meta(format!("not a reference timing file: {e}")))?;
            if let Some(f) = json.filter.filter(|f| *f != name) {
                return Err(meta(format!(
                    "filter {f:?}, but {} says filter={name}",
                    first.display()
                )));
            }
            for (rec, r) in json.recordings {
                if let Some(ns) = r.ns_per_sample {
                    if !(ns.is_finite() && ns >= 0.0) {
                        return Err(meta(format!("{rec}: ns_per_sample {ns} is not a time")));
                    }
                    ns_per_sample.insert(rec, ns);
                }
            }
        }
        Ok(Self { name, dir: dir.to_path_buf(), ns_per_sample })
    }

    /// The CSV of `recording`: `<dir>/<recording>.csv`.
    pub fn csv_path(&self, recording: &str) -> PathBuf {
        self.dir.join(format!("{recording}.csv"))
    }

    /// What the column's source is, for tables and JSON.
    pub fn source(&self) -> String {
        format!("reference folder {}", self.dir.display())
    }

    /// Scores the CSV of `recording` against its records, as [`super::compare`] scores a
    /// filter: the BROAD metric where there is truth, the tyrex metric if asked for, a trace of
    /// about `trace_points` points if asked for.
    pub fn score(
        &self,
        recording: &str,
        records: &[Record],
        tyrex_metric: bool,
        trace_points: Option<usize>,
    ) -> Result<RunStats, ReferenceError> {
        let path = self.csv_path(recording);
        if !path.is_file() {
            return Err(ReferenceError::Missing {
                path,
                name: self.name.clone(),
                recording: recording.to_owned(),
            });
        }
        let table = read_estimate_csv(&path)?;
        self.check(&path, recording, &table, records)?;
        let mut broad = BroadMetric::new();
        let mut tyrex = tyrex_metric.then(TyrexMetric::new);
        let mut trace = trace_points.map(TraceRecorder::new);
        let mut has_truth = false;
        let mut initialised_at = None;
        for (i, r) in records.iter().enumerate() {
            let est = Estimate { t_ns: r.sample.t_ns, q_nav_from_body: table.quat(i) };
            if initialised_at.is_none() && est.q_nav_from_body.is_some() {
                initialised_at = Some(i as u64);
            }
            if let Some(t) = &r.truth {
                has_truth = true;
                broad.push(est.q_nav_from_body.as_ref(), table.frame, t);
                if let Some(m) = tyrex.as_mut() {
                    m.push(est.q_nav_from_body.as_ref(), table.frame, t);
                }
            }
            if let Some(t) = trace.as_mut() {
                t.push(r, &est, table.frame);
            }
        }
        Ok(RunStats {
            rows: records.len() as u64,
            ns_per_sample: self.ns_per_sample.get(recording).copied().unwrap_or(f64::NAN),
            broad: has_truth.then(|| broad.finish()),
            tyrex: tyrex.filter(|_| has_truth).map(|m| m.finish()),
            initialised_at,
            counters: Vec::new(),
            trace: trace.map(TraceRecorder::finish),
        })
    }

    /// Filter name, row count and time stamps of `table` against the recording.
    fn check(
        &self,
        path: &Path,
        recording: &str,
        table: &EstimateTable,
        records: &[Record],
    ) -> Result<(), ReferenceError> {
        if table.filter != self.name {
            return Err(ReferenceError::OtherFilter {
                path: path.to_path_buf(),
                got: table.filter.clone(),
                expected: self.name.clone(),
            });
        }
        if table.rows.len() != records.len() {
            return Err(ReferenceError::RowCount {
                path: path.to_path_buf(),
                recording: recording.to_owned(),
                expected: records.len(),
                got: table.rows.len(),
            });
        }
        for (index, r) in records.iter().enumerate() {
            // t0_ns + t_s is the sample's stamp (within rounding for absolute t_s; NaN fails)
            let got_ns = table.t_ns(index);
            let close = got_ns.is_some_and(|t| {
                (i128::from(t) - i128::from(r.sample.t_ns)).abs() as f64 <= TIME_TOLERANCE_S * 1e9
            });
            if !close {
                // both as the file counts: seconds after its t0_ns
                let expected = (i128::from(r.sample.t_ns) - i128::from(table.t0_ns)) as f64 * 1e-9;
                let got = table.rows.get(index).map_or(f64::NAN, |row| row[0]);
                return Err(ReferenceError::Time {
                    path: path.to_path_buf(),
                    line: index as u64 + 3,
                    recording: recording.to_owned(),
                    index,
                    expected,
                    got,
                });
            }
        }
        Ok(())
    }
}

/// Fails when a reference column's name is a config's or another reference's (tables, JSON
/// and plot colours are keyed by name).
pub fn check_reference_names(
    configs: &[ConfigEntry],
    references: &[ReferenceDir],
) -> Result<(), EvalError> {
    for (i, r) in references.iter().enumerate() {
        let first = configs
            .iter()
            .find(|c| c.name == r.name)
            .map(|c| c.source.clone())
            .or_else(|| references[..i].iter().find(|o| o.name == r.name).map(|o| o.source()));
        if let Some(first) = first {
            return Err(EvalError::DuplicateName {
                name: r.name.clone(),
                first,
                second: r.source(),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use magyq_geometry::{Frame, convert_q_nav_from_body, quat};
    use magyq_io::{EstimateCsvHeader, EstimateCsvWriter, Truth};
    use magyq_sensors::ImuSample;

    fn records(n: usize) -> Vec<Record> {
        (0..n)
            .map(|i| Record {
                index: i as u64,
                sample: ImuSample {
                    t_ns: i as i64 * 10_000_000,
                    gyro_b: None,
                    acc_b: None,
                    mag_b_ut: None,
                },
                truth: Some(Truth {
                    q_nav_from_body: Some(quat(1.0, 0.0, 0.0, 0.0)),
                    frame: Frame::Enu,
                    scored: i > 0,
                }),
            })
            .collect()
    }

    /// `n` rows at 100 Hz, 2° about the vertical from the ENU truth, written in NED; row 0 NaN.
    fn write(dir: &Path, stem: &str, filter: &str, n: usize) {
        let h = (1f64.to_radians()).sin_cos();
        let q_enu = quat(h.1, 0.0, 0.0, h.0);
        let q = convert_q_nav_from_body(&q_enu, Frame::Enu, Frame::Ned);
        let header =
            EstimateCsvHeader { version: "0.1.0", filter, frame: Frame::Ned, extra_columns: &[] };
        let mut w = EstimateCsvWriter::create(dir.join(format!("{stem}.csv")), &header).unwrap();
        for i in 0..n {
            w.write_row(i as i64 * 10_000_000, (i > 0).then_some(&q), &[]).unwrap();
        }
        w.finish().unwrap();
    }

    #[test]
    fn scores_like_a_filter_and_checks_rows_and_times() {
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), "a", "peer", 5);
        std::fs::write(
            dir.path().join(PEER_JSON),
            r#"{"recordings": {"a": {"ns_per_sample": 42}}, "other": 1}"#,
        )
        .unwrap();
        let r = ReferenceDir::open(dir.path()).unwrap();
        assert_eq!(r.name, "peer");
        let s = r.score("a", &records(5), true, Some(10)).unwrap();
        let b = s.broad.unwrap();
        assert_eq!((b.n_scored, b.n_missing_estimate), (4, 0), "row 0 is not scored");
        assert!((b.heading_rmse_deg - 2.0).abs() < 1e-9 && b.inclination_rmse_deg < 1e-9);
        assert!((s.tyrex.unwrap().mean_angle_deg - 2.0).abs() < 1e-9);
        assert_eq!((s.initialised_at, s.ns_per_sample, s.rows), (Some(1), 42.0, 5));
        assert_eq!(s.trace.unwrap().t_s.len(), 5);

        let err = r.score("a", &records(6), false, None).unwrap_err();
        assert!(matches!(err, ReferenceError::RowCount { expected: 6, got: 5, .. }), "{err}");
        let mut late = records(5);
        late[3].sample.t_ns += 2_000; // 2 µs
        let err = r.score("a", &late, false, None).unwrap_err();
        assert!(matches!(err, ReferenceError::Time { line: 6, index: 3, .. }), "{err}");
        late[3].sample.t_ns -= 1_500; // 0.5 µs: within rounding
        assert!(r.score("a", &late, false, None).is_ok());
        let err = r.score("b", &records(5), false, None).unwrap_err();
        assert!(err.to_string().contains("b.csv: missing: reference peer"), "{err}");
        write(dir.path(), "c", "someone", 5);
        let err = r.score("c", &records(5), false, None).unwrap_err();
        assert!(matches!(err, ReferenceError::OtherFilter { .. }), "{err}");
    }

    #[test]
    fn open_rejects_empty_folders_bad_timings_and_clashing_names() {
        let dir = tempfile::tempdir().unwrap();
        assert!(matches!(ReferenceDir::open(dir.path()), Err(EvalError::Empty(_))));
        assert!(matches!(
            ReferenceDir::open(&dir.path().join("nope")),
            Err(EvalError::Read { .. })
        ));
        write(dir.path(), "a", "peer", 2);
        let peer = dir.path().join(PEER_JSON);
        for bad in
            [r#"[1]"#, r#"{"filter": "x"}"#, r#"{"recordings": {"a": {"ns_per_sample": -1}}}"#]
        {
            std::fs::write(&peer, bad).unwrap();
            assert!(
                matches!(ReferenceDir::open(dir.path()), Err(EvalError::Metadata { .. })),
                "{bad}"
            );
        }
        std::fs::remove_file(&peer).unwrap();
        let r = ReferenceDir::open(dir.path()).unwrap();
        assert!(r.ns_per_sample.is_empty());
        let twice = [r.clone(), r];
        assert!(matches!(check_reference_names(&[], &twice), Err(EvalError::DuplicateName { .. })));
        assert!(check_reference_names(&[], &twice[..1]).is_ok());
    }
}

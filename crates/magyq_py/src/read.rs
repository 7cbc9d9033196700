//! `magyq.read`: the arrays of any recording the CLI reads.

use std::panic::AssertUnwindSafe;
use std::path::PathBuf;

use magyq_geometry::Frame;
use magyq_io::{InputSpec, IoError, open_input_with};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays;
use crate::config;
use crate::errors::{input_error, panic_message, run_error};
use crate::filter::PyFilter;

/// A recording read into arrays (`magyq.read`). Readings are NaN rows where a sensor has no
/// reading at that sample; `truth` is None when the recording has no reference.
#[pyclass(module = "magyq", name = "Recording", frozen)]
pub(crate) struct PyRecording {
    /// The file read.
    #[pyo3(get)]
    path: String,
    /// What was read (layout, file, rate), as `magyq run` prints it.
    #[pyo3(get)]
    describe: String,
    /// (N,) time stamps, s (`t_ns · 1e-9`).
    #[pyo3(get)]
    t_s: Py<PyAny>,
    /// (N,) time stamps, ns (int64).
    #[pyo3(get)]
    t_ns: Py<PyAny>,
    /// (N, 3) gyroscope, rad/s, body frame.
    #[pyo3(get)]
    gyr: Py<PyAny>,
    /// (N, 3) accelerometer, m/s², body frame.
    #[pyo3(get)]
    acc: Py<PyAny>,
    /// (N, 3) magnetometer, µT, body frame.
    #[pyo3(get)]
    mag: Py<PyAny>,
    /// (N, 4) reference q_nav_from_body in `truth_frame` (NaN rows where missing), or None.
    #[pyo3(get)]
    truth: Option<Py<PyAny>>,
    /// Frame of `truth` (`"enu"` for BROAD and tyrex), or None.
    #[pyo3(get)]
    truth_frame: Option<String>,
    /// (N,) bool: the samples the recording's metric scores (BROAD: movement), or None.
    #[pyo3(get)]
    scored: Option<Py<PyAny>>,
    /// Which samples the metric counts, in words (as the CLI's tables name them).
    #[pyo3(get)]
    score_mask: String,
    /// The reader's counters (rows, missing readings, policies applied): name → count.
    #[pyo3(get)]
    stats: Py<PyAny>,
    samples: usize,
}

#[pymethods]
impl PyRecording {
    fn __len__(&self) -> usize {
        self.samples
    }

    fn __repr__(&self) -> String {
        format!("magyq.Recording({:?}, samples={})", self.path, self.samples)
    }
}

/// The recording in Rust memory.
struct Read {
    describe: String,
    t_ns: Vec<i64>,
    gyr: Vec<[f64; 3]>,
    acc: Vec<[f64; 3]>,
    mag: Vec<[f64; 3]>,
    truth: Vec<[f64; 4]>,
    scored: Vec<bool>,
    truth_frame: Option<Frame>,
    score_mask: String,
    stats: Vec<(String, u64)>,
}

fn row(v: Option<nalgebra::Vector3<f64>>) -> [f64; 3] {
    v.map_or([f64::NAN; 3], |v| [v[0], v[1], v[2]])
}

fn read_all(path: &std::path::Path, spec: &InputSpec) -> Result<Read, IoError> {
    let mut source = open_input_with(path, spec)?;
    let mut r = Read {
        describe: source.describe(),
        t_ns: Vec::new(),
        gyr: Vec::new(),
        acc: Vec::new(),
        mag: Vec::new(),
        truth: Vec::new(),
        scored: Vec::new(),
        truth_frame: None,
        score_mask: String::new(),
        stats: Vec::new(),
    };
    for record in source.by_ref() {
        let record = record?;
        let s = &record.sample;
        r.t_ns.push(s.t_ns);
        r.gyr.push(row(s.gyro_b));
        r.acc.push(row(s.acc_b));
        r.mag.push(row(s.mag_b_ut));
        match &record.truth {
            Some(t) => {
                r.truth_frame.get_or_insert(t.frame);
                let q = t.q_nav_from_body.map_or([f64::NAN; 4], |q| [q[0], q[1], q[2], q[3]]);
                r.truth.push(q);
                r.scored.push(t.scored);
            }
            None => {
                r.truth.push([f64::NAN; 4]);
                r.scored.push(false);
            }
        }
    }
    let st = source.stats();
    r.score_mask = source.score_mask().samples();
    r.stats = vec![
        ("rows".to_owned(), st.rows),
        ("missing_gyro".to_owned(), st.missing_gyro),
        ("missing_acc".to_owned(), st.missing_acc),
        ("missing_mag".to_owned(), st.missing_mag),
        ("missing_truth".to_owned(), st.missing_truth),
    ];
    r.stats.extend(st.policy_counters().into_iter().map(|(n, c)| (n.to_string(), c)));
    Ok(r)
}

/// Reads a recording the CLI reads (BROAD CSV, tyrex merged CSV, magyq-sim CSV, a CSV mapped
/// by a config's `[input.csv]`, ROS 2 MCAP or bag folder) into arrays. `config` (a
/// `magyq.Filter`, a preset name, a TOML string or path) supplies the `[input]` table: the
/// mapping, sync policy and calibration the CLI would apply. The GIL is released while reading.
#[pyfunction]
#[pyo3(signature = (path, config=None))]
pub(crate) fn read(
    py: Python<'_>,
    path: PathBuf,
    config: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyRecording> {
    let spec = match config {
        Some(c) if !c.is_none() => {
            if let Ok(f) = c.cast::<PyFilter>() {
                f.get().input_spec()
            } else {
                let (loaded, _) = config::load(py, config::config_arg(c)?)?;
                loaded.cfg.input.clone().unwrap_or_default()
            }
        }
        _ => InputSpec::default(),
    };
    let outcome =
        py.detach(|| std::panic::catch_unwind(AssertUnwindSafe(|| read_all(&path, &spec))));
    let r = match outcome {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => return Err(input_error(&e)),
        Err(payload) => {
            return Err(run_error(
                py,
                format!("internal error (please report): {}", panic_message(payload.as_ref())),
                None,
            ));
        }
    };
    let n = r.t_ns.len();
    let stats = PyDict::new(py);
    for (name, count) in &r.stats {
        stats.set_item(name, count)?;
    }
    let has_truth = r.truth_frame.is_some();
    let t_s: Vec<f64> = r.t_ns.iter().map(|&t| t as f64 * 1e-9).collect();
    Ok(PyRecording {
        path: path.display().to_string(),
        describe: r.describe,
        t_s: arrays::out1(py, t_s),
        t_ns: arrays::out1_i64(py, r.t_ns),
        gyr: arrays::out2(py, r.gyr)?,
        acc: arrays::out2(py, r.acc)?,
        mag: arrays::out2(py, r.mag)?,
        truth: if has_truth { Some(arrays::out2(py, r.truth)?) } else { None },
        truth_frame: r.truth_frame.map(|f| f.to_string()),
        scored: has_truth.then(|| arrays::out1_bool(py, r.scored)),
        score_mask: r.score_mask,
        stats: stats.into_any().unbind(),
        samples: n,
    })
}

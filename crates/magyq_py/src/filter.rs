//! `magyq.Filter`: a config built once, run on numpy arrays with the GIL released, or stepped
//! one sample at a time; `magyq.Result`: what a run returns.

use std::panic::AssertUnwindSafe;
use std::sync::Mutex;

use magyq_eval::{RunError, RunReport, StepTiming, run_filter_timed};
use magyq_filters::{Filter, FilterState, StateError, unmet_needs};
use magyq_geometry::{Frame, Quat};
use magyq_io::{Record, Truth};
use magyq_sensors::{ImuSample, Sensor, SensorSet};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays;
use crate::config::{self, LoadedConfig};
use crate::errors::{config_error, panic_message, run_error};

/// A filter built from a config: a path to a TOML file, a TOML string, or the name of a shipped
/// preset (`magyq.presets()`). A bad config raises `magyq.ConfigError` naming the key path.
///
/// `run()` starts from the config each time (the object can be shared by threads: the GIL is
/// released while a run goes on); `step()` feeds the object's own streaming filter, which
/// `reset()` starts again.
#[pyclass(module = "magyq", name = "Filter", frozen)]
pub(crate) struct PyFilter {
    loaded: LoadedConfig,
    diagnostic_names: Vec<String>,
    stream: Mutex<Stream>,
}

/// The streaming filter of `step()` and the index of its next sample.
struct Stream {
    filter: Box<dyn Filter>,
    index: u64,
}

/// The arrays of one run, in Rust memory.
struct Inputs {
    t_ns: Vec<i64>,
    gyr: Vec<[f64; 3]>,
    acc: Vec<[f64; 3]>,
    mag: Option<Vec<[f64; 3]>>,
    truth: Option<(Vec<[f64; 4]>, Frame, Vec<bool>)>,
    /// What to collect and measure.
    options: RunOptions,
}

/// The choices of one `run()` call beyond its arrays.
struct RunOptions {
    timing: StepTiming,
    /// Indices into the filter's diagnostic names of the columns to return, in order.
    diagnostics: Vec<usize>,
}

/// What a run produced, before it becomes Python objects.
struct Output {
    t_ns: Vec<i64>,
    quat: Vec<[f64; 4]>,
    initialised: Vec<bool>,
    /// The chosen diagnostics, column after column (d × N, row-major: one contiguous row of N
    /// values per name), written in place as the samples come.
    diagnostics: Vec<f64>,
    report: RunReport,
    why_not_initialised: Option<String>,
}

/// Why a run stopped.
enum Stop {
    Build(magyq_spec::SpecError),
    Run(String, Option<u64>),
}

impl PyFilter {
    /// The needs of the filter that arrays without `mag` do not meet, as the CLI words them.
    fn check_sensors(&self, filter: &dyn Filter, has_mag: bool) -> Option<String> {
        let provided = SensorSet::of(&[Sensor::Gyroscope, Sensor::Accelerometer])
            .with(Sensor::Magnetometer, has_mag);
        let unmet = unmet_needs(filter, provided);
        if unmet.is_empty() {
            return None;
        }
        let needs: Vec<String> =
            unmet.iter().map(|n| format!("the {} {}", n.sensor, n.reason)).collect();
        Some(format!(
            "filter {} needs {}, but the arrays provide {}; pass mag= or choose another filter",
            filter.name(),
            needs.join(" and "),
            provided
        ))
    }

    fn run_core(&self, inputs: Inputs) -> Result<Output, Stop> {
        let mut filter = self.loaded.cfg.build().map_err(Stop::Build)?;
        if let Some(msg) = self.check_sensors(filter.as_ref(), inputs.mag.is_some()) {
            return Err(Stop::Run(msg, None));
        }
        let n = inputs.t_ns.len();
        let chosen = &inputs.options.diagnostics;
        let records = (0..n).map(|i| {
            let sample = ImuSample {
                t_ns: inputs.t_ns[i],
                gyro_b: arrays::reading(&inputs.gyr[i]),
                acc_b: arrays::reading(&inputs.acc[i]),
                mag_b_ut: inputs.mag.as_ref().and_then(|m| arrays::reading(&m[i])),
            };
            let truth = inputs.truth.as_ref().map(|(q, frame, scored)| {
                let q = q[i];
                Truth {
                    q_nav_from_body: q
                        .iter()
                        .all(|c| c.is_finite())
                        .then(|| Quat::new(q[0], q[1], q[2], q[3])),
                    frame: *frame,
                    scored: scored[i],
                }
            });
            Ok(Record { index: i as u64, sample, truth })
        });
        let mut quat = Vec::with_capacity(n);
        let mut initialised = Vec::with_capacity(n);
        // one row of N per chosen name, written in place: no transposition afterwards
        // zeroed lazily by the allocator; every slot is written once a run succeeds
        let mut diagnostics = vec![0.0; chosen.len() * n];
        let mut row = 0usize;
        let sink = |_: &Record, est: &magyq_filters::Estimate, diag: &[f64]| {
            match est.q_nav_from_body {
                Some(q) => {
                    quat.push([q[0], q[1], q[2], q[3]]);
                    initialised.push(true);
                }
                None => {
                    quat.push([f64::NAN; 4]);
                    initialised.push(false);
                }
            }
            for (k, &j) in chosen.iter().enumerate() {
                if let (Some(v), Some(slot)) = (diag.get(j), diagnostics.get_mut(k * n + row)) {
                    *slot = *v;
                }
            }
            row += 1;
            Ok(())
        };
        let report = run_filter_timed(filter.as_mut(), records, sink, inputs.options.timing)
            .map_err(|e| {
                let index = match &e {
                    RunError::Filter { index, .. } => Some(*index),
                    _ => None,
                };
                Stop::Run(e.to_string(), index)
            })?;
        Ok(Output {
            t_ns: inputs.t_ns,
            quat,
            initialised,
            diagnostics,
            report,
            why_not_initialised: filter.why_not_initialised(),
        })
    }

    fn result(&self, py: Python<'_>, out: Output, chosen: &[usize]) -> PyResult<RunResult> {
        let n = out.t_ns.len();
        let diagnostics = PyDict::new(py);
        let d = chosen.len();
        let block = arrays::out2_rows(py, d, n, out.diagnostics)?;
        for (k, &j) in chosen.iter().enumerate() {
            // row k of the (d, N) block: a contiguous view, no copy
            diagnostics.set_item(&self.diagnostic_names[j], block.get_item(k)?)?;
        }
        let counters = PyDict::new(py);
        for (name, count) in &out.report.summary.counters {
            counters.set_item(name, count)?;
        }
        let score = match &out.report.score {
            Some(s) => {
                let dict = PyDict::new(py);
                dict.set_item("total_rmse_deg", s.total_rmse_deg)?;
                dict.set_item("heading_rmse_deg", s.heading_rmse_deg)?;
                dict.set_item("inclination_rmse_deg", s.inclination_rmse_deg)?;
                dict.set_item("n_scored", s.n_scored)?;
                dict.set_item("n_missing_truth", s.n_missing_truth)?;
                dict.set_item("n_missing_estimate", s.n_missing_estimate)?;
                Some(dict.into_any().unbind())
            }
            None => None,
        };
        let t_s: Vec<f64> = out.t_ns.iter().map(|&t| t as f64 * 1e-9).collect();
        Ok(RunResult {
            name: self.loaded.cfg.name.clone(),
            frame: self.loaded.cfg.frame.to_string(),
            t_s: arrays::out1(py, t_s),
            t_ns: arrays::out1_i64(py, out.t_ns),
            quat: arrays::out2(py, out.quat)?,
            initialised: arrays::out1_bool(py, out.initialised),
            initialised_at: out.report.summary.initialised_at,
            why_not_initialised: out.why_not_initialised,
            diagnostics: diagnostics.into_any().unbind(),
            counters: counters.into_any().unbind(),
            score,
            filter_ns: out.report.timed.then_some(out.report.filter_ns as u64),
            samples: n,
        })
    }
}

/// The readings of `step()`: a (3,) row, or None for a sensor absent at this sample.
fn one_reading(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<[f64; 3]> {
    match obj {
        Some(o) if !o.is_none() => {
            let (shape, v) = arrays::f64_values(o, name)?;
            if shape != [3] {
                return Err(PyValueError::new_err(format!(
                    "{name}: shape {shape:?}, expected (3,)"
                )));
            }
            Ok([v[0], v[1], v[2]])
        }
        _ => Ok([f64::NAN; 3]),
    }
}

#[pymethods]
impl PyFilter {
    #[new]
    fn new(py: Python<'_>, config: &Bound<'_, PyAny>) -> PyResult<Self> {
        let (loaded, filter) = config::load(py, config::config_arg(config)?)?;
        let diagnostic_names = filter.diagnostic_names().to_vec();
        Ok(Self { loaded, diagnostic_names, stream: Mutex::new(Stream { filter, index: 0 }) })
    }

    /// The config's `name`.
    #[getter]
    fn name(&self) -> &str {
        &self.loaded.cfg.name
    }

    /// The navigation frame of the estimates: `"ned"` or `"enu"`.
    #[getter]
    fn frame(&self) -> String {
        self.loaded.cfg.frame.to_string()
    }

    /// Where the config came from, as errors name it (a path, `<string>` or
    /// `embedded:configs/x.toml`).
    #[getter]
    fn source(&self) -> &str {
        &self.loaded.source
    }

    /// The config's TOML text as given.
    #[getter]
    fn toml(&self) -> &str {
        &self.loaded.text
    }

    /// Names of the per-sample diagnostics (the keys of `Result.diagnostics`).
    #[getter]
    fn diagnostic_names(&self) -> Vec<String> {
        self.diagnostic_names.clone()
    }

    /// Runs the filter, from its config, over whole arrays and returns a `Result`.
    ///
    /// `t_s` (N,) seconds (or `t_ns=` (N,) int64 nanoseconds), `gyr` (N, 3) rad/s, `acc` (N, 3)
    /// m/s², `mag` (N, 3) µT or None. Any strides and any real dtype are accepted (converted
    /// to float64 once). A row with a non-finite value means "sensor absent at this sample".
    /// `truth` (N, 4) q_nav_from_body in `truth_frame` ("ned"/"enu", required with truth), with
    /// `scored` (N,) the samples the BROAD metric counts (default: all), gives `Result.score`.
    /// The GIL is released while the filter runs.
    ///
    /// `timing=False` skips the two clock reads per sample that measure `Result.filter_ns`
    /// (then None). `diagnostics` chooses the columns of `Result.diagnostics`: True (all),
    /// False (none: the fastest call), or a list of names from `diagnostic_names`.
    #[pyo3(signature = (t_s, gyr, acc, mag=None, *, truth=None, truth_frame=None, scored=None, t_ns=None, timing=true, diagnostics=None))]
    #[allow(clippy::too_many_arguments)]
    fn run(
        &self,
        py: Python<'_>,
        t_s: Option<&Bound<'_, PyAny>>,
        gyr: &Bound<'_, PyAny>,
        acc: &Bound<'_, PyAny>,
        mag: Option<&Bound<'_, PyAny>>,
        truth: Option<&Bound<'_, PyAny>>,
        truth_frame: Option<&str>,
        scored: Option<&Bound<'_, PyAny>>,
        t_ns: Option<&Bound<'_, PyAny>>,
        timing: bool,
        diagnostics: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<RunResult> {
        let chosen = self.chosen_diagnostics(diagnostics)?;
        let t_ns = arrays::stamps(t_s, t_ns)?;
        let n = t_ns.len();
        let gyr = arrays::rows::<3>(gyr, "gyr", n)?;
        let acc = arrays::rows::<3>(acc, "acc", n)?;
        let mag = match mag {
            Some(m) if !m.is_none() => Some(arrays::rows::<3>(m, "mag", n)?),
            _ => None,
        };
        let truth = match truth {
            Some(t) if !t.is_none() => {
                let frame = truth_frame.ok_or_else(|| {
                    PyValueError::new_err("truth_frame (\"ned\" or \"enu\") is required with truth")
                })?;
                let frame = arrays::frame(frame, "truth_frame")?;
                let q = arrays::rows::<4>(t, "truth", n)?;
                let scored = match scored {
                    Some(s) if !s.is_none() => arrays::mask(s, "scored", n)?,
                    _ => vec![true; n],
                };
                Some((q, frame, scored))
            }
            _ => None,
        };
        let timing = if timing { StepTiming::PerStep } else { StepTiming::Off };
        let options = RunOptions { timing, diagnostics: chosen.clone() };
        let inputs = Inputs { t_ns, gyr, acc, mag, truth, options };
        let outcome =
            py.detach(|| std::panic::catch_unwind(AssertUnwindSafe(|| self.run_core(inputs))));
        match outcome {
            Ok(Ok(out)) => self.result(py, out, &chosen),
            Ok(Err(Stop::Build(e))) => Err(config_error(
                py,
                &magyq_filters::ConfigError::spec(&self.loaded.source, &self.loaded.text, e),
            )),
            Ok(Err(Stop::Run(msg, index))) => Err(run_error(py, msg, index)),
            Err(payload) => Err(run_error(
                py,
                format!("internal error (please report): {}", panic_message(payload.as_ref())),
                None,
            )),
        }
    }

    /// Feeds one sample to the streaming filter; returns its q_nav_from_body (4,) after the
    /// sample, or None until it has initialised. `gyr`, `acc`, `mag` are (3,) or None (sensor
    /// absent at this sample); `t_s` seconds or `t_ns=` nanoseconds, strictly increasing.
    #[pyo3(signature = (t_s, gyr, acc, mag=None, *, t_ns=None))]
    fn step(
        &self,
        py: Python<'_>,
        t_s: Option<f64>,
        gyr: Option<&Bound<'_, PyAny>>,
        acc: Option<&Bound<'_, PyAny>>,
        mag: Option<&Bound<'_, PyAny>>,
        t_ns: Option<i64>,
    ) -> PyResult<Option<Py<PyAny>>> {
        let t_ns = match (t_ns, t_s) {
            (Some(t), _) => t,
            (None, Some(t)) if t.is_finite() && t.abs() <= 9.2e9 => (t * 1e9).round() as i64,
            (None, Some(t)) => {
                return Err(PyValueError::new_err(format!("t_s = {t}: time must be finite")));
            }
            (None, None) => {
                return Err(PyValueError::new_err(
                    "t_s (seconds) or t_ns (nanoseconds) is required",
                ));
            }
        };
        let sample = ImuSample {
            t_ns,
            gyro_b: arrays::reading(&one_reading(gyr, "gyr")?),
            acc_b: arrays::reading(&one_reading(acc, "acc")?),
            mag_b_ut: arrays::reading(&one_reading(mag, "mag")?),
        };
        let mut stream = self
            .stream
            .lock()
            .map_err(|_| run_error(py, "the streaming filter failed earlier".to_owned(), None))?;
        let index = stream.index;
        let est = std::panic::catch_unwind(AssertUnwindSafe(|| stream.filter.step(&sample)));
        let est = match est {
            Ok(Ok(est)) => est,
            Ok(Err(e)) => {
                return Err(run_error(py, format!("sample {index}: {e}"), Some(index)));
            }
            Err(payload) => {
                return Err(run_error(
                    py,
                    format!("internal error (please report): {}", panic_message(payload.as_ref())),
                    Some(index),
                ));
            }
        };
        stream.index += 1;
        Ok(est.q_nav_from_body.map(|q| arrays::out1(py, vec![q[0], q[1], q[2], q[3]])))
    }

    /// The diagnostics after the last `step()`, name → value (NaN where not defined).
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let stream = self
            .stream
            .lock()
            .map_err(|_| run_error(py, "the streaming filter failed earlier".to_owned(), None))?;
        let dict = PyDict::new(py);
        for (name, v) in stream.filter.diagnostic_names().iter().zip(stream.filter.diagnostics()) {
            dict.set_item(name, *v)?;
        }
        Ok(dict)
    }

    /// Why the streaming filter has not initialised yet, or None once it has.
    fn why_not_initialised(&self, py: Python<'_>) -> PyResult<Option<String>> {
        let stream = self
            .stream
            .lock()
            .map_err(|_| run_error(py, "the streaming filter failed earlier".to_owned(), None))?;
        Ok(stream.filter.why_not_initialised())
    }

    /// The streaming filter's state after the last `step()`, as JSON text (a `str`, so it
    /// pickles): `set_state()` on a filter of the same config resumes from it bit for bit.
    fn state(&self, py: Python<'_>) -> PyResult<String> {
        let stream = self
            .stream
            .lock()
            .map_err(|_| run_error(py, "the streaming filter failed earlier".to_owned(), None))?;
        stream.filter.state().and_then(|s| s.to_json()).map_err(|e| self.state_error(py, &e))
    }

    /// Puts the streaming filter in a state `state()` returned (`str` or `bytes` of its JSON).
    /// A state of another config, or a corrupted one, raises `magyq.ConfigError` and leaves
    /// the streaming filter as it was.
    fn set_state(&self, py: Python<'_>, state: &Bound<'_, PyAny>) -> PyResult<()> {
        let text: String = match state.cast::<pyo3::types::PyBytes>() {
            Ok(b) => String::from_utf8(b.as_bytes().to_vec())
                .map_err(|e| PyValueError::new_err(format!("state: not UTF-8 ({e})")))?,
            Err(_) => state.extract::<String>().map_err(|_| {
                pyo3::exceptions::PyTypeError::new_err("state must be str or bytes (from state())")
            })?,
        };
        let parsed = FilterState::from_json(&text).map_err(|e| self.state_error(py, &e))?;
        let mut stream = self
            .stream
            .lock()
            .map_err(|_| run_error(py, "the streaming filter failed earlier".to_owned(), None))?;
        stream.filter.restore(&parsed).map_err(|e| self.state_error(py, &e))?;
        stream.index = stream.filter.summary().samples;
        Ok(())
    }

    /// Starts the streaming filter of `step()` again from the config.
    fn reset(&self, py: Python<'_>) -> PyResult<()> {
        let filter = self.loaded.cfg.build().map_err(|e| {
            config_error(
                py,
                &magyq_filters::ConfigError::spec(&self.loaded.source, &self.loaded.text, e),
            )
        })?;
        let mut stream = match self.stream.lock() {
            Ok(s) => s,
            Err(poisoned) => poisoned.into_inner(),
        };
        *stream = Stream { filter, index: 0 };
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!("magyq.Filter({:?}, frame={:?})", self.loaded.source, self.frame())
    }
}

/// What `Filter.run()` returns: per-sample estimates and diagnostics, and the run's counters.
#[pyclass(module = "magyq", name = "Result", frozen)]
pub(crate) struct RunResult {
    /// The config's name.
    #[pyo3(get)]
    name: String,
    /// Navigation frame of `quat`: `"ned"` or `"enu"`.
    #[pyo3(get)]
    frame: String,
    /// (N,) time stamps, s.
    #[pyo3(get)]
    t_s: Py<PyAny>,
    /// (N,) time stamps, ns (int64).
    #[pyo3(get)]
    t_ns: Py<PyAny>,
    /// (N, 4) q_nav_from_body, Hamilton, scalar first, in `frame`; NaN before initialisation.
    #[pyo3(get)]
    quat: Py<PyAny>,
    /// (N,) bool: the filter had initialised at this sample.
    #[pyo3(get)]
    initialised: Py<PyAny>,
    /// Index of the sample at which the filter initialised, or None.
    #[pyo3(get)]
    initialised_at: Option<u64>,
    /// Why the filter never initialised, or None.
    #[pyo3(get)]
    why_not_initialised: Option<String>,
    /// Per-sample diagnostics: name → (N,) float64 (detector flags, update status, NIS,
    /// biases, covariance diagonal; NaN where not defined).
    #[pyo3(get)]
    diagnostics: Py<PyAny>,
    /// The run's counters (policies applied, updates gated, ...): name → count.
    #[pyo3(get)]
    counters: Py<PyAny>,
    /// BROAD metric against `truth` (total/heading/inclination RMSE, counts), or None.
    #[pyo3(get)]
    score: Option<Py<PyAny>>,
    /// Wall time inside the filter's steps, ns (None for a run with `timing=False`).
    #[pyo3(get)]
    filter_ns: Option<u64>,
    /// Samples processed.
    #[pyo3(get)]
    samples: usize,
}

#[pymethods]
impl RunResult {
    /// Mean time per sample inside the filter, ns (NaN when not timed or empty).
    #[getter]
    fn ns_per_sample(&self) -> f64 {
        match self.filter_ns {
            Some(ns) if self.samples > 0 => ns as f64 / self.samples as f64,
            _ => f64::NAN,
        }
    }

    fn __len__(&self) -> usize {
        self.samples
    }

    fn __repr__(&self) -> String {
        format!(
            "magyq.Result(name={:?}, frame={:?}, samples={}, initialised_at={})",
            self.name,
            self.frame,
            self.samples,
            self.initialised_at.map_or_else(|| "None".to_owned(), |i| i.to_string())
        )
    }
}

impl PyFilter {
    /// The indices of the diagnostics `run(diagnostics=…)` asks for: None or True → all,
    /// False → none, a sequence of names → those, in that order (an unknown name is a
    /// ValueError listing the known ones).
    fn chosen_diagnostics(&self, arg: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<usize>> {
        let all = || (0..self.diagnostic_names.len()).collect();
        let Some(arg) = arg.filter(|a| !a.is_none()) else { return Ok(all()) };
        if let Ok(flag) = arg.cast::<pyo3::types::PyBool>() {
            return Ok(if flag.is_true() { all() } else { Vec::new() });
        }
        if arg.is_instance_of::<pyo3::types::PyString>() {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "diagnostics: True, False or a list of names, not one string",
            ));
        }
        let mut out = Vec::new();
        for item in arg.try_iter()? {
            let name: String = item?.extract()?;
            let j = self.diagnostic_names.iter().position(|n| *n == name).ok_or_else(|| {
                PyValueError::new_err(format!(
                    "diagnostics: no column {name:?}; this filter has {}",
                    self.diagnostic_names.join(", ")
                ))
            })?;
            out.push(j);
        }
        Ok(out)
    }

    /// A `magyq.ConfigError` for a state that does not fit this filter's config.
    fn state_error(&self, py: Python<'_>, e: &StateError) -> PyErr {
        let err = crate::errors::ConfigError::new_err(format!("{}: {e}", self.loaded.source));
        let v = err.value(py);
        let _ = v.setattr("file", self.loaded.source.clone());
        let _ = v.setattr("line", None::<usize>);
        let _ = v.setattr("key_path", None::<String>);
        err
    }

    /// The config's `[input]` table (the default mapping when it has none).
    pub(crate) fn input_spec(&self) -> magyq_io::InputSpec {
        self.loaded.cfg.input.clone().unwrap_or_default()
    }
}

//! The `Filter` trait every estimator implements, and what it returns.

use magyq_geometry::{Frame, Quat};
use magyq_sensors::{ImuSample, SensorNeed, SensorSet};
use magyq_state::StateError;

use crate::diagnostics::Diagnostics;
use crate::state::FilterState;

/// The estimate after one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// Time stamp of the sample, ns.
    pub t_ns: i64,
    /// q_nav_from_body in the filter's frame; `None` until the filter is initialised.
    pub q_nav_from_body: Option<Quat>,
}

/// Counts of what happened in a run, including every recorded bad-input policy.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunSummary {
    /// Samples processed.
    pub samples: u64,
    /// Index of the sample at which the filter initialised.
    pub initialised_at: Option<u64>,
    /// Named counters (`"gyro_held"`, `"update.maru.gated"`, …) in a stable order.
    pub counters: Vec<(String, u64)>,
}

/// A run could not go on.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FilterError {
    /// Time stamps must increase strictly.
    #[error("sample {index}: time {t_ns} ns does not increase (previous {t_prev_ns} ns)")]
    TimeNotIncreasing {
        /// Sample index.
        index: u64,
        /// Previous time stamp, ns.
        t_prev_ns: i64,
        /// This time stamp, ns.
        t_ns: i64,
    },
    /// A step between time stamps longer than `[time_gaps] max_s`, with `on_gap = "fail"`.
    #[error(
        "sample {index}: time jumps by {:.3} s, from t = {:.6} s to t = {:.6} s, more than \
         time_gaps.max_s = {max_s} s (on_gap = \"fail\"; \"reinitialise\" restarts the filter)",
        (*t_ns - *t_prev_ns) as f64 * 1e-9, *t_prev_ns as f64 * 1e-9, *t_ns as f64 * 1e-9
    )]
    TimeGap {
        /// Sample index (the first after the gap).
        index: u64,
        /// Previous time stamp, ns.
        t_prev_ns: i64,
        /// This time stamp, ns.
        t_ns: i64,
        /// The limit, s.
        max_s: f64,
    },
    /// A sensor the filter needs never delivered, or not when needed.
    #[error("sample {index}: {reason}")]
    MissingSensor {
        /// Sample index.
        index: u64,
        /// Which sensor and what for.
        reason: String,
    },
    /// Initialisation failed.
    #[error("initialisation: {0}")]
    Init(String),
    /// The estimator failed numerically.
    #[error("sample {index}: {reason}")]
    Numerical {
        /// Sample index.
        index: u64,
        /// What failed.
        reason: String,
    },
}

impl FilterError {
    /// The error with its sample index moved by `offset` (a filter restarted after a gap
    /// counts its samples from 0).
    pub fn with_index_offset(self, offset: u64) -> Self {
        match self {
            Self::TimeNotIncreasing { index, t_prev_ns, t_ns } => {
                Self::TimeNotIncreasing { index: index + offset, t_prev_ns, t_ns }
            }
            Self::TimeGap { index, t_prev_ns, t_ns, max_s } => {
                Self::TimeGap { index: index + offset, t_prev_ns, t_ns, max_s }
            }
            Self::MissingSensor { index, reason } => {
                Self::MissingSensor { index: index + offset, reason }
            }
            Self::Numerical { index, reason } => Self::Numerical { index: index + offset, reason },
            Self::Init(reason) => Self::Init(reason),
        }
    }
}

/// An attitude estimator fed one sample at a time. Object safe and `Send`.
pub trait Filter: Send {
    /// The configured name (`name` in the TOML).
    fn name(&self) -> &str;
    /// The navigation frame of the estimates.
    fn frame(&self) -> Frame;
    /// Processes the next sample (strictly increasing time) and returns the estimate after it.
    fn step(&mut self, sample: &ImuSample) -> Result<Estimate, FilterError>;
    /// The per-sample diagnostics: the schema of names fixed at build time and the values
    /// after the last step.
    fn named_diagnostics(&self) -> &Diagnostics;
    /// Names of the per-sample diagnostics, fixed at build time.
    fn diagnostic_names(&self) -> &[String] {
        self.named_diagnostics().names()
    }
    /// Diagnostics after the last step, one value per name (NaN where not defined).
    fn diagnostics(&self) -> &[f64] {
        self.named_diagnostics().values()
    }
    /// Counters of the run so far.
    fn summary(&self) -> RunSummary;
    /// The sensors this filter cannot run without, each with what it is used for.
    fn required_sensors(&self) -> Vec<SensorNeed>;
    /// Why the filter has not initialised yet (which condition is still unmet); `None` once
    /// it has.
    fn why_not_initialised(&self) -> Option<String>;
    /// The EKF engine (nominal state x, covariance P, layout) of an EKF-based filter, read
    /// only; `None` for filters without one. For checks and inspection: the state and P after
    /// the last step.
    fn ekf(&self) -> Option<&magyq_ekf::Ekf> {
        None
    }
    /// Everything the filter keeps from one sample to the next (EKF state, detector windows,
    /// clocks, the parts' memory, counters), to resume the run exactly with [`Self::restore`]
    /// on a filter built from the same config. Scratch is not part of it. The default: the
    /// filter cannot save its state ([`StateError::Unsupported`]).
    fn state(&self) -> Result<FilterState, StateError> {
        Err(StateError::Unsupported { filter: self.name().to_owned() })
    }
    /// Takes back a state [`Self::state`] saved; a state of another filter kind, config or
    /// layout is an error, and on any error the filter is left as it was.
    fn restore(&mut self, state: &FilterState) -> Result<(), StateError> {
        let _ = state;
        Err(StateError::Unsupported { filter: self.name().to_owned() })
    }
}

/// The needs of `filter` that an input providing `provided` does not meet.
pub fn unmet_needs(filter: &dyn Filter, provided: SensorSet) -> Vec<SensorNeed> {
    filter.required_sensors().into_iter().filter(|n| !provided.contains(n.sensor)).collect()
}

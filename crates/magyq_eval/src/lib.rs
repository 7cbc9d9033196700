//! Accuracy metrics, comparison runs, benchmark reports and plots of magyq.
//!
//! - [`broad_metric`]: the BROAD benchmark's total, heading and inclination RMSE (Laidig et al.,
//!   *Data* 6(7):72, 2021), accumulated sample by sample without allocation.
//! - [`tyrex_metric`]: the tyrex smartphone benchmark's mean error angle (Michel et al., 2017).
//! - [`run_filter`]: one filter over one recording.
//! - [`compare`]: every config on every recording, in parallel, with per-run sinks and traces.
//! - [`groups`]: the trial groups of the datasets' `trials.json`; [`report`]: markdown tables.
//! - [`plot`]: SVG plots (bars, error over time, the run timeline).
//! - [`shipped`]: the shipped configs and presets, embedded.
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod broad_metric;
pub mod compare;
pub mod decimate;
mod error;
pub mod groups;
pub mod plot;
pub mod recording;
pub mod report;
pub mod run;
mod scored;
pub mod shipped;
pub mod tyrex_metric;

pub use broad_metric::{BroadMeans, BroadMetric, BroadScore, ErrorAngles, error_angles};
pub use error::EvalError;
/// One file written atomically (the helper of [`magyq_io::publish`]).
pub use magyq_io::publish::write_atomic;
pub use recording::{Recording, RecordingSource, collect_recordings};
pub use run::{RunError, RunReport, StepTiming, run_filter, run_filter_timed};
pub use tyrex_metric::{TyrexMeans, TyrexMetric, TyrexScore};

/// A filter config file whose `[input]` table is read as [`magyq_io::InputSpec`] (validated at
/// its keys): the config `magyq run`, `compare` and `eval` take.
pub type FilterConfig = magyq_filters::FilterFile<magyq_io::InputSpec>;

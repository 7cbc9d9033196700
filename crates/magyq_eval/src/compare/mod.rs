//! Comparison runs: every config on every recording, in parallel over recordings (rayon),
//! scored with the BROAD metric (and optionally the tyrex metric) where truth exists; beside
//! them, [`ReferenceDir`] columns: a peer's estimates read from CSVs and scored the same way.
//!
//! ```no_run
//! # fn main() -> Result<(), magyq_eval::EvalError> {
//! use magyq_eval::compare::{CompareOptions, ConfigEntry, compare};
//! use magyq_eval::collect_recordings;
//! let configs = vec![ConfigEntry::from_file("configs/magyq.toml".as_ref())?];
//! let recordings = collect_recordings(&["tests/data/broad".into()])?;
//! let report = compare(&configs, &recordings, &CompareOptions::default());
//! println!("{}", magyq_eval::report::compare_markdown(&report));
//! # Ok(()) }
//! ```

mod config_entry;
mod means;
mod outcome;
mod reference;
mod runner;
mod sink;
mod trace;

pub use config_entry::{ConfigEntry, check_unique_names};
pub use means::ConfigMeans;
pub use outcome::{CompareReport, ConfigInfo, RecordingReport, RunOutcome, RunStats};
pub use reference::{
    PEER_JSON, ReferenceDir, ReferenceError, TIME_TOLERANCE_S, check_reference_names,
};
pub use runner::{CompareOptions, Progress, compare};
pub use sink::{RunSink, SinkFactory};
pub use trace::{Trace, TraceRecorder, signed_heading_error_rad};

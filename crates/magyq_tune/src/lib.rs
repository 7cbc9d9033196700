//! `magyq tune`: parameter tuning of filter configs under a protocol that cannot flatter:
//! the base score, in-sample tuning, K-fold cross-validation by recording (re-tuned per fold)
//! and the sensitivity of the tuned values. The protocol is in `docs/tuning.md`.
//!
//! - [`spec`]: the search spec (base config, keys, bounds, datasets, optimiser settings).
//! - [`keypath`]: config keys by TOML path, set in a format-preserving document.
//! - [`optimise`]: Nelder–Mead (argmin) in the unit box, deterministic.
//! - [`folds`]: seeded fold assignment by recording.
//! - [`objective`]: what a point scores; [`FilterObjective`] runs filters on recordings in memory.
//! - [`protocol`]: the whole run; [`state`]: the resumable state file; [`report`]: markdown.
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

mod error;
pub mod folds;
pub mod keypath;
pub mod objective;
pub mod optimise;
pub mod protocol;
pub mod report;
mod rng;
pub mod space;
pub mod spec;
pub mod state;

pub use error::TuneError;
pub use objective::{DatasetRecordings, FilterObjective, Objective, RecordingInfo, RunScore};
pub use protocol::{
    DatasetWeight, NoProgress, ProtocolShard, Search, ShardSummary, TuneProgress, TuneReport,
    run_protocol, run_protocol_shard,
};
pub use spec::SearchSpec;
pub use state::Store;

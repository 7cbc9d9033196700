//! The `Filter` trait, the EKF pipeline, non-EKF baselines and the TOML filter specs.
#![cfg_attr(test, allow(clippy::unwrap_used, clippy::expect_used))]

pub mod clock;
pub mod complementary;
pub mod config;
mod config_locate;
pub mod diagnostics;
pub mod filter;
pub mod gyint;
mod gyro_integration;
pub mod init;
pub mod madgwick;
pub mod mahony;
pub mod overlay;
mod part;
pub mod pipeline;
pub mod quest;
pub mod quest_solver;
pub mod state;
pub mod time_gaps;

pub use config::{BuildContext, ConfigError, FilterConfig, FilterFile, FilterSpec};
pub use diagnostics::{Diagnostics, DiagnosticsBuilder, DiagnosticsSchema, Slot, Slots};
pub use filter::{Estimate, Filter, FilterError, RunSummary, unmet_needs};
pub use gyint::{GyInt, GyIntSpec};
pub use madgwick::{Madgwick, MadgwickSpec};
pub use magyq_state::StateError;
pub use mahony::{Mahony, MahonySpec};
pub use part::{filter_part, filter_part_with, filter_toml};
pub use pipeline::{DetectorsSpec, EkfFilter, EkfSpec};
pub use quest::{QuestDetectorsSpec, QuestFilter, QuestSpec};
pub use quest_solver::{Observation, QuestError, QuestSolution, quest};
pub use state::{FilterState, STATE_FORMAT, config_fingerprint};
pub use time_gaps::{GapPolicy, TimeGapSpec};

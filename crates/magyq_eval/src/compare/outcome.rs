//! What a comparison produced: per recording, per config.

use serde::Serialize;

use super::Trace;
use crate::{BroadScore, TyrexScore};

/// Results of one filter on one recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunStats {
    /// Samples processed.
    pub rows: u64,
    /// Mean time inside `Filter::step`, ns per sample.
    pub ns_per_sample: f64,
    /// BROAD metric, when the recording has truth.
    pub broad: Option<BroadScore>,
    /// tyrex metric, when asked for and the recording has truth.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tyrex: Option<TyrexScore>,
    /// Sample index at which the filter initialised.
    pub initialised_at: Option<u64>,
    /// The filter's non-zero counters (`update.0.maru.gated`, …).
    pub counters: Vec<(String, u64)>,
    /// Error over time, when asked for.
    #[serde(skip)]
    pub trace: Option<Trace>,
}

/// One run: its config and either its results or why it failed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunOutcome {
    /// The config's name.
    pub config: String,
    /// The results, when the run completed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stats: Option<RunStats>,
    /// Why the run failed (one line).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// Every run on one recording.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RecordingReport {
    /// The recording's name.
    pub name: String,
    /// What was read (layout, file, rate), or the in-memory description.
    pub description: String,
    /// Samples read.
    pub samples: u64,
    /// Which samples the scores cover, in words (`movement samples`, …; empty if unreadable).
    pub scored_samples: String,
    /// The same as a value (`None` if unreadable), for tables to name the metric.
    #[serde(skip)]
    pub score_mask: Option<magyq_io::ScoreMask>,
    /// One outcome per config, in config order.
    pub runs: Vec<RunOutcome>,
}

/// A config of the comparison.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct ConfigInfo {
    /// Its name.
    pub name: String,
    /// Where it came from.
    pub source: String,
    /// True for a reference column: a peer's estimates read from a folder of estimate CSVs
    /// ([`super::ReferenceDir`]), not a filter run.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub reference: bool,
}

/// The whole comparison, in input order.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompareReport {
    /// The configs, in the order given (the colour order of plots).
    pub configs: Vec<ConfigInfo>,
    /// One report per recording, in the order given.
    pub recordings: Vec<RecordingReport>,
}

impl RunOutcome {
    /// The stats of a successful run.
    pub fn ok(&self) -> Option<&RunStats> {
        self.stats.as_ref()
    }
}

impl CompareReport {
    /// The failed runs as `(recording, config, error)`.
    pub fn failures(&self) -> Vec<(&str, &str, &str)> {
        self.recordings
            .iter()
            .flat_map(|r| {
                r.runs.iter().filter_map(move |o| {
                    o.error.as_deref().map(|e| (r.name.as_str(), o.config.as_str(), e))
                })
            })
            .collect()
    }

    /// The outcome of `config` on `recording`.
    pub fn outcome(&self, recording: &str, config: &str) -> Option<&RunOutcome> {
        self.recordings
            .iter()
            .find(|r| r.name == recording)
            .and_then(|r| r.runs.iter().find(|o| o.config == config))
    }
}

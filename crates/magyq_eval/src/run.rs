//! Running one filter over one recording, scoring it where truth exists.

use std::time::Instant;

use magyq_filters::{Estimate, Filter, FilterError, RunSummary};
use magyq_io::{IoError, Record};

use crate::{BroadMetric, BroadScore};

/// What a run produced besides the per-sample rows.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// Samples processed (= rows handed to the sink).
    pub rows: u64,
    /// BROAD score, when the input has truth.
    pub score: Option<BroadScore>,
    /// Wall time spent inside `Filter::step`, ns (0 when the run was not timed).
    pub filter_ns: u128,
    /// Whether `filter_ns` was measured ([`StepTiming::PerStep`]).
    pub timed: bool,
    /// The filter's counters.
    pub summary: RunSummary,
}

impl RunReport {
    /// Mean time per sample inside the filter, ns (NaN when not timed or empty).
    pub fn ns_per_sample(&self) -> f64 {
        if self.rows == 0 || !self.timed {
            f64::NAN
        } else {
            self.filter_ns as f64 / self.rows as f64
        }
    }
}

/// Whether a run reads the clock around every `Filter::step`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StepTiming {
    /// Two clock reads per sample: [`RunReport::filter_ns`] is the time inside the steps.
    #[default]
    PerStep,
    /// No clock reads (≈ 40 ns/sample less for a caller that times the whole run itself).
    Off,
}

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// Reading the input failed (names file and line).
    #[error(transparent)]
    Input(IoError),
    /// The filter refused a sample.
    #[error("sample {index}: {source}")]
    Filter {
        /// Index of the record in the input.
        index: u64,
        /// The filter's error.
        source: FilterError,
    },
    /// The sink (output writer) failed.
    #[error(transparent)]
    Sink(IoError),
}

/// Steps `filter` through `records`, hands every estimate with the filter's diagnostics to
/// `sink`, and scores against the truth with the BROAD metric; times every step.
pub fn run_filter<I, S>(filter: &mut dyn Filter, records: I, sink: S) -> Result<RunReport, RunError>
where
    I: IntoIterator<Item = Result<Record, IoError>>,
    S: FnMut(&Record, &Estimate, &[f64]) -> Result<(), IoError>,
{
    run_filter_timed(filter, records, sink, StepTiming::PerStep)
}

/// [`run_filter`] with a choice of [`StepTiming`].
pub fn run_filter_timed<I, S>(
    filter: &mut dyn Filter,
    records: I,
    mut sink: S,
    timing: StepTiming,
) -> Result<RunReport, RunError>
where
    I: IntoIterator<Item = Result<Record, IoError>>,
    S: FnMut(&Record, &Estimate, &[f64]) -> Result<(), IoError>,
{
    let timed = timing == StepTiming::PerStep;
    let mut metric = BroadMetric::new();
    let mut has_truth = false;
    let mut rows = 0u64;
    let mut filter_ns = 0u128;
    for record in records {
        let record = record.map_err(RunError::Input)?;
        let t0 = timed.then(Instant::now);
        let est = filter
            .step(&record.sample)
            .map_err(|source| RunError::Filter { index: record.index, source })?;
        if let Some(t0) = t0 {
            filter_ns += t0.elapsed().as_nanos();
        }
        sink(&record, &est, filter.diagnostics()).map_err(RunError::Sink)?;
        if let Some(truth) = &record.truth {
            has_truth = true;
            metric.push(est.q_nav_from_body.as_ref(), filter.frame(), truth);
        }
        rows += 1;
    }
    Ok(RunReport {
        rows,
        score: has_truth.then(|| metric.finish()),
        filter_ns,
        timed,
        summary: filter.summary(),
    })
}

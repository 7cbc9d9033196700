//! [`compare`]: the parallel run of every config on every recording.

use rayon::prelude::*;

use magyq_filters::{Filter, unmet_needs};
use magyq_io::{InputSpec, IoError, Record, ScoreMask};

use super::{
    CompareReport, ConfigEntry, ConfigInfo, RecordingReport, ReferenceDir, RunOutcome, RunSink,
    RunStats, SinkFactory, TraceRecorder,
};
use crate::recording::Loaded;
use crate::{Recording, RunError, TyrexMetric, run_filter};

/// Told about progress from worker threads.
pub trait Progress: Sync {
    /// A recording was read (or failed to read).
    fn loaded(&self, recording: &str, samples: u64) {
        let _ = (recording, samples);
    }
    /// One run (one config on one recording) ended.
    fn run_done(&self, recording: &str, config: &str) {
        let _ = (recording, config);
    }
}

/// What to collect besides the BROAD metric.
#[derive(Default, Clone, Copy)]
pub struct CompareOptions<'a> {
    /// Also score with the tyrex metric.
    pub tyrex_metric: bool,
    /// Keep an error trace of about this many points per run (for plots).
    pub trace_points: Option<usize>,
    /// Makes an output sink per run.
    pub sinks: Option<&'a dyn SinkFactory>,
    /// Progress reports.
    pub progress: Option<&'a dyn Progress>,
    /// Reference columns after the configs: estimate CSVs scored against the recordings as
    /// read with the default `[input]` (see [`ReferenceDir`]).
    pub references: &'a [ReferenceDir],
}

/// Runs every config on every recording: recordings in parallel, and the configs of a
/// recording in parallel too (rayon work stealing keeps about one recording per core in
/// memory). Each recording is read once. A failing run or an unreadable recording is recorded
/// in the report, never a panic or an early stop. The [`CompareOptions::references`] follow
/// the configs as further columns; a reference CSV that is missing or does not match its
/// recording is a failed run of that column.
pub fn compare(
    configs: &[ConfigEntry],
    recordings: &[Recording],
    opts: &CompareOptions<'_>,
) -> CompareReport {
    let reports = recordings.par_iter().map(|rec| compare_one(configs, rec, opts)).collect();
    let columns = configs.iter().map(|c| ConfigInfo {
        name: c.name.clone(),
        source: c.source.clone(),
        reference: false,
    });
    let references = opts.references.iter().map(|r| ConfigInfo {
        name: r.name.clone(),
        source: r.source(),
        reference: true,
    });
    CompareReport { configs: columns.chain(references).collect(), recordings: reports }
}

fn compare_one(
    configs: &[ConfigEntry],
    rec: &Recording,
    opts: &CompareOptions<'_>,
) -> RecordingReport {
    // one read per distinct `[input]` table among the configs (usually one)
    let mut specs: Vec<InputSpec> = Vec::new();
    let spec_of: Vec<usize> = configs
        .iter()
        .map(|c| {
            let s = c.config.input.clone().unwrap_or_default();
            specs.iter().position(|x| *x == s).unwrap_or_else(|| {
                specs.push(s);
                specs.len() - 1
            })
        })
        .collect();
    // the references are scored against the recording as the default `[input]` reads it
    let reference_spec = (!opts.references.is_empty()).then(|| {
        let s = InputSpec::default();
        specs.iter().position(|x| *x == s).unwrap_or_else(|| {
            specs.push(s);
            specs.len() - 1
        })
    });
    let loaded: Vec<Result<Loaded, String>> =
        specs.iter().map(|s| rec.load(s).map_err(|e| e.to_string())).collect();
    let samples = loaded.iter().find_map(|l| l.as_ref().ok()).map_or(0, |l| l.records.len() as u64);
    if let Some(p) = opts.progress {
        p.loaded(&rec.name, samples);
    }
    let mut runs: Vec<RunOutcome> = configs
        .par_iter()
        .zip(spec_of.par_iter())
        .map(|(c, &k)| {
            let r = match &loaded[k] {
                Ok(l) => run_one(c, rec, l, opts),
                Err(e) => Err(e.clone()),
            };
            if let Some(p) = opts.progress {
                p.run_done(&rec.name, &c.name);
            }
            match r {
                Ok(stats) => RunOutcome { config: c.name.clone(), stats: Some(stats), error: None },
                Err(e) => RunOutcome { config: c.name.clone(), stats: None, error: Some(e) },
            }
        })
        .collect();
    if let Some(k) = reference_spec {
        runs.par_extend(opts.references.par_iter().map(|r| {
            let stats = match &loaded[k] {
                Ok(l) => r
                    .score(&rec.name, &l.records, opts.tyrex_metric, opts.trace_points)
                    .map_err(|e| e.to_string()),
                Err(e) => Err(e.clone()),
            };
            if let Some(p) = opts.progress {
                p.run_done(&rec.name, &r.name);
            }
            match stats {
                Ok(stats) => RunOutcome { config: r.name.clone(), stats: Some(stats), error: None },
                Err(e) => RunOutcome { config: r.name.clone(), stats: None, error: Some(e) },
            }
        }));
    }
    let (description, score_mask) = match loaded.into_iter().next() {
        Some(Ok(l)) => (l.description, Some(l.score_mask)),
        Some(Err(e)) => (format!("unreadable: {e}"), None),
        None => (String::new(), None),
    };
    let scored_samples = score_mask.as_ref().map(ScoreMask::samples).unwrap_or_default();
    RecordingReport {
        name: rec.name.clone(),
        description,
        samples,
        scored_samples,
        score_mask,
        runs,
    }
}

fn run_one(
    entry: &ConfigEntry,
    rec: &Recording,
    loaded: &Loaded,
    opts: &CompareOptions<'_>,
) -> Result<RunStats, String> {
    let mut filter = entry.config.build().map_err(|e| format!("{}: {e}", entry.source))?;
    let unmet = loaded.sensors.map(|s| unmet_needs(filter.as_ref(), s)).unwrap_or_default();
    if let Some(provided) = loaded.sensors.filter(|_| !unmet.is_empty()) {
        let needs: Vec<String> = unmet.iter().map(|n| format!("the {}", n.sensor)).collect();
        return Err(format!(
            "filter {} needs {}, but the input provides {} ({})",
            entry.name,
            needs.join(" and "),
            provided,
            loaded.description
        ));
    }
    let frame = filter.frame();
    let mut sink: Option<Box<dyn RunSink>> = match opts.sinks {
        Some(f) => Some(
            f.sink(rec, &loaded.description, entry, filter.as_ref() as &dyn Filter)
                .map_err(|e| e.to_string())?,
        ),
        None => None,
    };
    let mut tyrex = opts.tyrex_metric.then(TyrexMetric::new);
    let mut trace = opts.trace_points.map(TraceRecorder::new);
    let records = loaded.records.iter().map(|r| Ok::<Record, IoError>(*r));
    let report = run_filter(filter.as_mut(), records, |r, est, diag| {
        if let (Some(m), Some(t)) = (tyrex.as_mut(), &r.truth) {
            m.push(est.q_nav_from_body.as_ref(), frame, t);
        }
        if let Some(t) = trace.as_mut() {
            t.push(r, est, frame);
        }
        match sink.as_mut() {
            Some(s) => s.push(r, est, diag),
            None => Ok(()),
        }
    })
    .map_err(|e: RunError| e.to_string())?;
    // a run without any estimate is a failed run, not a row of NaN scores (its sink is dropped
    // unfinished, so no estimate file is published)
    if let Some(why) = filter.why_not_initialised() {
        return Err(format!(
            "filter {} never initialised over {} samples: {why}",
            entry.name, report.rows
        ));
    }
    if let Some(s) = sink {
        s.finish().map_err(|e| e.to_string())?;
    }
    let has_truth = report.score.is_some();
    Ok(RunStats {
        rows: report.rows,
        ns_per_sample: report.ns_per_sample(),
        broad: report.score,
        tyrex: tyrex.filter(|_| has_truth).map(|m| m.finish()),
        initialised_at: report.summary.initialised_at,
        counters: report.summary.counters.into_iter().filter(|(_, c)| *c > 0).collect(),
        trace: trace.map(TraceRecorder::finish),
    })
}

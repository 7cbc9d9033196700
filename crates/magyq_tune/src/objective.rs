//! What a point of the search scores: the [`Objective`] trait, and [`FilterObjective`], which
//! runs the base config with the point's values on recordings held in memory.

use magyq_eval::Recording;
use magyq_eval::compare::{CompareOptions, ConfigEntry, compare};
use magyq_eval::recording::RecordingSource;
use magyq_eval::report::Metric;
use rayon::prelude::*;
use serde::Serialize;

use crate::TuneError;
use crate::spec::SearchSpec;

/// A recording taking part in a tuning run.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct RecordingInfo {
    /// Its name (unique over all datasets).
    pub name: String,
    /// Its dataset (`broad`, `tyrex`, or a test's name).
    pub dataset: String,
}

/// The score of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunScore {
    /// Degrees (BROAD: total RMSE; tyrex: mean error angle); the penalty when the run failed.
    pub score: f64,
    /// Why the run failed, when it did.
    pub error: Option<String>,
}

/// Scores a point of the search on a subset of the recordings.
pub trait Objective: Sync {
    /// The recordings, indexed by `subset` entries.
    fn recordings(&self) -> &[RecordingInfo];

    /// One score per recording of `subset` (indices into [`Self::recordings`]), in order.
    /// A failed run is a penalised score, not an error; an error stops the run.
    fn evaluate(&self, values: &[f64], subset: &[usize]) -> Result<Vec<RunScore>, TuneError>;
}

/// A dataset of a tuning run: its name, metric and recordings (still on disk).
#[derive(Debug, Clone)]
pub struct DatasetRecordings {
    /// `broad` or `tyrex`.
    pub name: String,
    /// How its runs are scored.
    pub metric: Metric,
    /// Its recordings (with any gyro correction set).
    pub recordings: Vec<Recording>,
}

/// The real objective: the base config with the point's values, run on recordings read once
/// into memory, in parallel (the comparison runner), scored by each dataset's metric.
pub struct FilterObjective<'s> {
    spec: &'s SearchSpec,
    recordings: Vec<Recording>,
    metrics: Vec<Metric>,
    info: Vec<RecordingInfo>,
    samples: u64,
}

impl<'s> FilterObjective<'s> {
    /// Reads every recording of `datasets` with the base config's `[input]` (in parallel).
    pub fn load(spec: &'s SearchSpec, datasets: &[DatasetRecordings]) -> Result<Self, TuneError> {
        let base = ConfigEntry::from_toml(&spec.base_text, &spec.base_file)?;
        let input = base.config.input.clone().unwrap_or_default();
        let all: Vec<(&Recording, Metric, &str)> = datasets
            .iter()
            .flat_map(|d| d.recordings.iter().map(move |r| (r, d.metric, d.name.as_str())))
            .collect();
        for (i, (r, _, _)) in all.iter().enumerate() {
            if all[..i].iter().any(|(q, _, _)| q.name == r.name) {
                return Err(TuneError::Data(format!("two recordings are named {:?}", r.name)));
            }
        }
        let loaded: Vec<Result<Recording, TuneError>> = all
            .par_iter()
            .map(|(r, _, _)| {
                let l = r.load(&input).map_err(|e| TuneError::Data(format!("{}: {e}", r.name)))?;
                Ok(Recording {
                    name: r.name.clone(),
                    source: RecordingSource::Memory {
                        description: l.description,
                        records: l.records,
                    },
                    gyro_bias_rad_s: None, // applied by `load`
                })
            })
            .collect();
        let recordings = loaded.into_iter().collect::<Result<Vec<_>, _>>()?;
        let samples = recordings
            .iter()
            .map(|r| match &r.source {
                RecordingSource::Memory { records, .. } => records.len() as u64,
                RecordingSource::File(_) => 0,
            })
            .sum();
        Ok(Self {
            spec,
            metrics: all.iter().map(|(_, m, _)| *m).collect(),
            info: all
                .iter()
                .map(|(r, _, d)| RecordingInfo { name: r.name.clone(), dataset: (*d).to_owned() })
                .collect(),
            recordings,
            samples,
        })
    }

    /// Samples held in memory.
    pub fn samples(&self) -> u64 {
        self.samples
    }
}

impl Objective for FilterObjective<'_> {
    fn recordings(&self) -> &[RecordingInfo] {
        &self.info
    }

    fn evaluate(&self, values: &[f64], subset: &[usize]) -> Result<Vec<RunScore>, TuneError> {
        let penalty = self.spec.failure_penalty_deg;
        let failed = |e: String| vec![RunScore { score: penalty, error: Some(e) }; subset.len()];
        let text = self.spec.config_text(values).map_err(|e| TuneError::Data(e.to_string()))?;
        let source = format!("{} with tuned values", self.spec.base_file);
        let entry = match ConfigEntry::from_toml(&text, &source) {
            Ok(e) => e,
            Err(e) => return Ok(failed(e.to_string())),
        };
        let mut recs = Vec::with_capacity(subset.len());
        for &i in subset {
            let r = self
                .recordings
                .get(i)
                .ok_or_else(|| TuneError::Data(format!("recording index {i} out of range")))?;
            recs.push(r.clone());
        }
        let tyrex = subset.iter().any(|&i| self.metrics.get(i) == Some(&Metric::Tyrex));
        let opts = CompareOptions { tyrex_metric: tyrex, ..Default::default() };
        let report = compare(std::slice::from_ref(&entry), &recs, &opts);
        let scores = subset
            .iter()
            .zip(&report.recordings)
            .map(|(&i, r)| {
                let Some(run) = r.runs.first() else {
                    return RunScore { score: penalty, error: Some("no run".into()) };
                };
                if let Some(e) = &run.error {
                    return RunScore { score: penalty, error: Some(e.clone()) };
                }
                let value = run.stats.as_ref().and_then(|s| match self.metrics[i] {
                    Metric::Broad => s.broad.map(|b| b.total_rmse_deg),
                    Metric::Tyrex => s.tyrex.map(|t| t.mean_angle_deg),
                });
                match value {
                    Some(v) if v.is_finite() => RunScore { score: v, error: None },
                    _ => RunScore {
                        score: penalty,
                        error: Some(
                            "no sample scored (no truth, or the filter never initialised)".into(),
                        ),
                    },
                }
            })
            .collect();
        Ok(scores)
    }
}
